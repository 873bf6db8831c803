#pragma once
/// @file embed/detail/space.hpp
/// @brief The voxel solid, its distance field and its curve-skeleton tree in the embedding's
///        canonical frame (+Y up), with the queries the template fitting needs. Not API.

#include "chibi/embed/detail/curve.hpp"
#include "chibi/embed/detail/distance.hpp"
#include "chibi/embed/detail/voxels.hpp"
#include "chibi/geometry/winding.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace chibi::detail {

/// @brief A polyline along voxel centres with arc length.
struct Polyline {
  std::vector<Eigen::Vector3d> p;
  std::vector<double> s;  ///< cumulative arc length, s[0] = 0
  std::vector<float> r;   ///< distance to the surface at each point (world units)

  double length() const { return s.empty() ? 0.0 : s.back(); }
  std::size_t size() const { return p.size(); }
  /// @brief Index of the last point with s <= t.
  std::size_t index_at(double t) const {
    if (p.empty()) return 0;
    const auto it = std::upper_bound(s.begin(), s.end(), t);
    const std::size_t i = it == s.begin() ? 0 : static_cast<std::size_t>(it - s.begin()) - 1;
    return std::min(i, p.size() - 1);
  }
  /// @brief The point at arc length t (clamped), linearly interpolated.
  Eigen::Vector3d at(double t) const {
    if (p.empty()) return Eigen::Vector3d::Zero();
    if (t <= 0) return p.front();
    if (t >= length()) return p.back();
    const std::size_t i = index_at(t);
    if (i + 1 >= p.size()) return p.back();
    const double d = s[i + 1] - s[i];
    const double a = d > 0 ? (t - s[i]) / d : 0.0;
    return (1 - a) * p[i] + a * p[i + 1];
  }
  /// @brief Unit tangent at arc length t, from a window of +- w.
  Eigen::Vector3d tangent(double t, double w) const {
    const Eigen::Vector3d d = at(t + w) - at(t - w);
    const double n = d.norm();
    return n > 0 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::UnitY();
  }
  /// @brief The polyline reversed.
  Polyline reversed() const {
    Polyline q;
    q.p.assign(p.rbegin(), p.rend());
    q.r.assign(r.rbegin(), r.rend());
    q.s.resize(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) q.s[i] = length() - s[p.size() - 1 - i];
    return q;
  }
};

/// @brief Solid, distance field, curve skeleton and node graph (canonical frame, +Y up).
struct EmbedSpace {
  VoxelGrid grid;
  std::vector<float> dist;  ///< per grid cell, in cells
  SolidGraph sg;
  CurveSkeleton cs;
  double ymin = 0, ymax = 0, H = 1;                                            ///< vertical extent of the mesh
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();  ///< mesh bounding box
  int n = 0;                                                                   ///< tree nodes
  std::vector<std::vector<std::pair<int, double>>> adj;                        ///< node adjacency, world lengths
  std::vector<double> D;           ///< all-pairs tree distances, world units (n by n)
  std::vector<int> next;           ///< next[a * n + b]: a's neighbour on the way to b (n by n)
  std::vector<double> importance;  ///< per node: length of the branch it ends (leaves)
  std::vector<int> branch_start;   ///< per node: the node where the branch it ends starts (importance)
  std::vector<int> leaves;
  int joined = 0;  ///< pieces of the solid joined to the largest (join_pieces)
  std::vector<std::pair<std::string, Eigen::Vector3d>> hints;  ///< the user's extremity hints (canonical frame)
  /// the winding-number tree of the mesh the space was built from (set by build_space_voxels; the
  /// caller keeps it alive while the space is used), for queries finer than a cell
  const geometry::WindingTree* tree = nullptr;
  const std::vector<Eigen::Vector3d>* V = nullptr;  ///< the mesh's vertices (set with tree, same lifetime)
  // scratch of section() (so an EmbedSpace is not to be shared between threads)
  mutable std::vector<unsigned> stamp_;
  mutable unsigned stamp_id_ = 0;
  mutable std::vector<int> scratch_;

  double h() const { return grid.h; }
  double dist_nodes(int a, int b) const {
    return D[static_cast<std::size_t>(a) * static_cast<std::size_t>(n) + static_cast<std::size_t>(b)];
  }
  Eigen::Vector3d node_pos(int a) const { return sg.position(cs.nodes[static_cast<std::size_t>(a)].voxel); }
  double yrel(const Eigen::Vector3d& p) const { return (p.y() - ymin) / H; }
  /// @brief Compact voxel id of the cell containing p (largest piece), or -1.
  int voxel_at(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d g = grid.to_grid(p);
    int c[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = static_cast<int>(std::lround(g[a]));
      if (c[a] < 0 || c[a] >= grid.n[static_cast<std::size_t>(a)]) return -1;
    }
    return sg.id[grid.index(c[0], c[1], c[2])];
  }
  /// @brief How far the mesh's solid (|w| > 1/2) goes from p along the unit vector dir, up to
  ///        `reach`: marched in quarter cells, then bisected to a sixty-fourth of a cell. 0 when p
  ///        is outside or there is no tree. Finer than the cells: a cell centre is up to a cell
  ///        short of the surface (a head's top, a snout's tip, a thin ear).
  double solid_along(const Eigen::Vector3d& p, const Eigen::Vector3d& dir, double reach) const {
    if (!tree || !(std::abs((*tree)(p)) > 0.5)) return 0.0;
    const double step = 0.25 * grid.h;
    double in = 0, out = -1;
    for (double t = step; t <= reach + 1e-12; t += step) {
      if (std::abs((*tree)(p + t * dir)) > 0.5) {
        in = t;
      } else {
        out = t;
        break;
      }
    }
    if (out < 0) return in;
    for (int k = 0; k < 4; ++k) {
      const double m = 0.5 * (in + out);
      (std::abs((*tree)(p + m * dir)) > 0.5 ? in : out) = m;
    }
    return in;
  }
  /// @brief Distance to the surface (world units) at the cell containing p, 0 outside.
  double radius_at(const Eigen::Vector3d& p) const {
    const int v = voxel_at(p);
    return v < 0 ? 0.0 : double(sg.r[static_cast<std::size_t>(v)]) * grid.h;
  }
  /// @brief The median of three nodes of the tree: on the path from a to b, at
  ///        (D(a, b) + D(a, c) - D(b, c)) / 2 from a.
  int median(int a, int b, int c) const {
    const double t = 0.5 * (dist_nodes(a, b) + dist_nodes(a, c) - dist_nodes(b, c));
    int x = a;
    while (x != b && dist_nodes(a, x) < t - 1e-9 * (1 + t))
      x = next[static_cast<std::size_t>(x) * static_cast<std::size_t>(n) + static_cast<std::size_t>(b)];
    return x;
  }
  /// @brief True when node m is on the tree path from a to b.
  bool between(int a, int m, int b) const {
    return std::abs(dist_nodes(a, m) + dist_nodes(m, b) - dist_nodes(a, b)) < 1e-6 * (1 + dist_nodes(a, b));
  }
  /// @brief The voxel-centre polyline from node a to node b.
  Polyline path(int a, int b) const { return line(cs.path(a, b)); }
  /// @brief The polyline through the centres of the given voxels.
  Polyline line(const std::vector<int>& voxels) const {
    Polyline q;
    for (int v : voxels) {
      const Eigen::Vector3d x = sg.position(v);
      q.s.push_back(q.p.empty() ? 0.0 : q.s.back() + (x - q.p.back()).norm());
      q.p.push_back(x);
      q.r.push_back(static_cast<float>(sg.r[static_cast<std::size_t>(v)] * grid.h));
    }
    return q;
  }

  /// @brief The solid cross-section through p orthogonal to dir (the cells within half a cell of
  ///        the plane and `reach` of p) connected to the cell nearest p: its centroid (p itself
  ///        when empty) and its number of cells. When `target` is given, also whether the section
  ///        reaches the section's cell nearest it. Flood fill, so it costs the section's size.
  struct Section {
    Eigen::Vector3d centroid;
    int cells = 0;
    bool reached = false;
    double extent = -std::numeric_limits<double>::infinity();  ///< max of (cell - p) . along
  };
  Section section(const Eigen::Vector3d& p, const Eigen::Vector3d& dir, double reach,
                  const Eigen::Vector3d* target = nullptr, const Eigen::Vector3d* along = nullptr) const {
    Section out;
    out.centroid = p;
    const double hh = grid.h;
    auto in_slab = [&](int v) {
      const Eigen::Vector3d d = sg.position(v) - p;
      const double along = d.dot(dir);
      return std::abs(along) <= 0.55 * hh && (d - along * dir).squaredNorm() <= reach * reach;
    };
    // the solid cell of the slab nearest to x, among the cells around x
    auto nearest = [&](const Eigen::Vector3d& x, bool slab) {
      const Eigen::Vector3d g = grid.to_grid(x);
      int best = -1;
      double bd = 1e300;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int c[3] = {static_cast<int>(std::lround(g.x())) + dx, static_cast<int>(std::lround(g.y())) + dy,
                              static_cast<int>(std::lround(g.z())) + dz};
            if (c[0] < 0 || c[1] < 0 || c[2] < 0 || c[0] >= grid.n[0] || c[1] >= grid.n[1] || c[2] >= grid.n[2])
              continue;
            const int v = sg.id[grid.index(c[0], c[1], c[2])];
            if (v < 0 || (slab && !in_slab(v))) continue;
            const double d = (sg.position(v) - x).squaredNorm();
            if (d < bd) {
              bd = d;
              best = v;
            }
          }
      return best;
    };
    const int seed = nearest(p, true);
    if (seed < 0) return out;
    const int goal = target ? nearest(*target, true) : -1;
    if (stamp_.size() != static_cast<std::size_t>(sg.size())) stamp_.assign(static_cast<std::size_t>(sg.size()), 0);
    if (++stamp_id_ == 0) {
      std::fill(stamp_.begin(), stamp_.end(), 0);
      stamp_id_ = 1;
    }
    std::vector<int>& stack = scratch_;
    stack.assign(1, seed);
    stamp_[static_cast<std::size_t>(seed)] = stamp_id_;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      if (v == goal) out.reached = true;
      if (along) out.extent = std::max(out.extent, (sg.position(v) - p).dot(*along));
      sum += sg.position(v);
      ++out.cells;
      sg.for_neighbors(v, [&](int w, float) {
        if (stamp_[static_cast<std::size_t>(w)] == stamp_id_ || !in_slab(w)) return;
        stamp_[static_cast<std::size_t>(w)] = stamp_id_;
        stack.push_back(w);
      });
    }
    out.centroid = sum / double(out.cells);
    return out;
  }
  /// @brief Centroid of the solid cross-section through p orthogonal to dir (see section()).
  Eigen::Vector3d section_centroid(const Eigen::Vector3d& p, const Eigen::Vector3d& dir, double reach) const {
    return section(p, dir, reach).centroid;
  }
};

/// @brief Fraction of (every stride-th of) the solid's cells whose mirror image about the plane
///        through o with unit normal n is solid too (1 for a mirror-symmetric solid).
inline double mirror_overlap(const EmbedSpace& s, const Eigen::Vector3d& o, const Eigen::Vector3d& n, int stride = 5) {
  std::size_t hit = 0, all = 0;
  for (int v = 0; v < s.sg.size(); v += stride) {
    const Eigen::Vector3d p = s.sg.position(v);
    const Eigen::Vector3d m = p - 2.0 * (p - o).dot(n) * n;
    ++all;
    if (s.voxel_at(m) >= 0) ++hit;
  }
  return all ? double(hit) / double(all) : 0.0;
}

/// @brief The vertical plane of best mirror symmetry of the solid near the point o, with a normal
///        within 36 degrees of the horizontal unit vector `guess`: its unit normal, a point on it,
///        and its overlap (see mirror_overlap).
struct MirrorPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX(), point = Eigen::Vector3d::Zero();
  double overlap = 0;
};
inline MirrorPlane mirror_plane(const EmbedSpace& s, const Eigen::Vector3d& o, const Eigen::Vector3d& guess) {
  MirrorPlane best;
  best.point = o;
  const int stride = std::max(5, s.sg.size() / 4000);  // about 4000 cells per trial
  auto eval = [&](double th, double off) {
    const Eigen::Vector3d n(std::cos(th), 0.0, std::sin(th));
    const Eigen::Vector3d p = o + off * n;
    const double ov = mirror_overlap(s, p, n, stride);
    if (ov > best.overlap) {
      best.overlap = ov;
      best.normal = n;
      best.point = p;
    }
  };
  const double deg = 3.14159265358979323846 / 180.0, h = s.h();
  const double g = std::atan2(guess.z(), guess.x());
  for (int a = -36; a <= 36; a += 6)
    for (double off = -4 * h; off <= 4 * h + 1e-12; off += 2 * h) eval(g + a * deg, off);
  // refine angle and offset around the best
  const double th0 = std::atan2(best.normal.z(), best.normal.x());
  const double off0 = (best.point - o).dot(best.normal);
  for (int a = -4; a <= 4; a += 2)
    for (double off = off0 - h; off <= off0 + h + 1e-12; off += 0.5 * h) eval(th0 + a * deg, off);
  best.overlap = mirror_overlap(s, best.point, best.normal);
  return best;
}

/// @brief Builds the node graph, all-pairs distances and leaf importances of s.cs.
inline void index_tree(EmbedSpace& s) {
  const auto& nodes = s.cs.nodes;
  s.n = static_cast<int>(nodes.size());
  const std::size_t n = nodes.size();
  s.adj.assign(n, {});
  s.D.clear();
  s.next.clear();
  s.leaves.clear();
  s.importance.clear();
  s.branch_start.clear();
  if (n == 0) return;  // no solid, no tree (run_embedding refuses it)
  for (std::size_t i = 1; i < n; ++i) {
    const int p = nodes[i].parent;
    const double len = nodes[i].length * s.grid.h;
    s.adj[i].push_back({p, len});
    s.adj[static_cast<std::size_t>(p)].push_back({static_cast<int>(i), len});
  }
  s.D.assign(n * n, 0.0);
  s.next.assign(n * n, -1);
  std::vector<int> stack;
  std::vector<char> seen(n);
  for (std::size_t a = 0; a < n; ++a) {
    std::fill(seen.begin(), seen.end(), 0);
    stack.assign(1, static_cast<int>(a));
    seen[a] = 1;
    s.next[a * n + a] = static_cast<int>(a);
    while (!stack.empty()) {
      const int x = stack.back();
      stack.pop_back();
      for (const auto& [y, l] : s.adj[static_cast<std::size_t>(x)])
        if (!seen[static_cast<std::size_t>(y)]) {
          seen[static_cast<std::size_t>(y)] = 1;
          s.D[a * n + static_cast<std::size_t>(y)] = s.D[a * n + static_cast<std::size_t>(x)] + l;
          s.next[static_cast<std::size_t>(y) * n + a] = x;  // from y, towards a, go to x
          stack.push_back(y);
        }
    }
  }
  s.leaves.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (s.adj[i].size() == 1) s.leaves.push_back(static_cast<int>(i));
  // importance: root the tree at its thickest node; each node continues its parent's branch
  // through the child reaching farthest, the other children start new branches there
  int centre = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (s.sg.r[static_cast<std::size_t>(nodes[i].voxel)] >
        s.sg.r[static_cast<std::size_t>(nodes[static_cast<std::size_t>(centre)].voxel)])
      centre = static_cast<int>(i);
  std::vector<int> order, parent(n, -1);
  order.push_back(centre);
  parent[static_cast<std::size_t>(centre)] = centre;
  for (std::size_t k = 0; k < order.size(); ++k)
    for (const auto& e : s.adj[static_cast<std::size_t>(order[k])])
      if (parent[static_cast<std::size_t>(e.first)] < 0) {
        parent[static_cast<std::size_t>(e.first)] = order[k];
        order.push_back(e.first);
      }
  std::vector<double> reach(n, 0.0);
  for (std::size_t k = order.size(); k-- > 1;) {
    const int x = order[k], p = parent[static_cast<std::size_t>(x)];
    reach[static_cast<std::size_t>(p)] =
        std::max(reach[static_cast<std::size_t>(p)], reach[static_cast<std::size_t>(x)] + s.dist_nodes(x, p));
  }
  std::vector<int> start(n, centre);
  for (int x : order) {
    int main_child = -1;
    double best = -1;
    for (const auto& [y, l] : s.adj[static_cast<std::size_t>(x)]) {
      if (parent[static_cast<std::size_t>(y)] != x || y == x) continue;
      if (reach[static_cast<std::size_t>(y)] + l > best) {
        best = reach[static_cast<std::size_t>(y)] + l;
        main_child = y;
      }
    }
    for (const auto& e : s.adj[static_cast<std::size_t>(x)]) {
      const int y = e.first;
      if (parent[static_cast<std::size_t>(y)] != x || y == x) continue;
      start[static_cast<std::size_t>(y)] = (y == main_child && x != centre) ? start[static_cast<std::size_t>(x)] : x;
    }
  }
  s.importance.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) s.importance[i] = s.dist_nodes(static_cast<int>(i), start[i]);
  s.branch_start = start;
}

/// @brief The solid cells less those on either side of a surface crossing between two solid cells
///        (a gap thinner than a cell), which count as surface for the distance to it.
inline std::vector<std::uint8_t> solid_core(const VoxelGrid& g) {
  std::vector<std::uint8_t> core = g.solid;
  const std::size_t st[3] = {1, std::size_t(g.n[0]), std::size_t(g.n[0]) * std::size_t(g.n[1])};
  for (std::size_t c = 0; c + st[2] < core.size(); ++c) {
    if (!g.solid[c] || !g.blocked[c]) continue;
    for (int a = 0; a < 3; ++a)
      if ((g.blocked[c] >> a & 1u) && g.solid[c + st[a]]) core[c] = core[c + st[a]] = 0;
  }
  return core;
}

/// @brief Joins to the largest piece of the solid the pieces that touch it or lie near it, as a
///        character made of separate parts is one body: boxes for a head, a torso and limbs that
///        only touch (the surfaces between them are cut like any gap thinner than a cell), or an
///        arm modelled a little off the body. A piece is joined when the empty cells between it
///        and the body are no more than its own thickness (twice the largest distance to its
///        surface); it is joined where it comes nearest the body, and of those places only within
///        its thickness below the highest (a limb hangs from its upper end: an arm touching the
///        torso along its length is joined at the shoulder, not along the arm, so it stays a limb).
///        There, the steps towards the body are opened and the empty cells on the way made solid.
///        Repeated from the grown body (the legs join the torso, not each other, when they reach
///        it in the same round). Returns the number of pieces joined; g changes only when > 0.
inline int join_pieces(VoxelGrid& g) {
  std::array<long long, 26> offset{};
  std::array<float, 26> step{};
  neighbour_offsets(g, offset, step);
  std::vector<int> label;
  const std::vector<std::size_t> sizes = solid_pieces(g, offset, label);
  const std::size_t np = sizes.size();
  if (np <= 1) return 0;
  const std::size_t N = g.size();
  const int body = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  std::vector<float> rmax(np, 0.0f);
  {
    const std::vector<float> depth = distance_transform(solid_core(g), g.n);
    for (std::size_t c = 0; c < N; ++c)
      if (label[c] >= 0)
        rmax[static_cast<std::size_t>(label[c])] = std::max(rmax[static_cast<std::size_t>(label[c])], depth[c]);
  }
  const std::array<long long, 3> st{{1, static_cast<long long>(g.n[0]), static_cast<long long>(g.n[0]) * g.n[1]}};
  std::vector<std::uint8_t> in(N, 0), joined(np, 0);
  for (std::size_t c = 0; c < N; ++c) in[c] = label[c] == body;
  joined[static_cast<std::size_t>(body)] = 1;
  int count = 0;
  const float inf = std::numeric_limits<float>::infinity();
  for (;;) {
    std::vector<std::uint8_t> out(N);
    for (std::size_t c = 0; c < N; ++c) out[c] = !in[c];
    const std::vector<float> d = distance_transform(out, g.n);  // cells to the body
    std::vector<float> gap(np, inf);
    for (std::size_t c = 0; c < N; ++c) {
      const int l = label[c];
      if (l >= 0 && !joined[static_cast<std::size_t>(l)])
        gap[static_cast<std::size_t>(l)] = std::min(gap[static_cast<std::size_t>(l)], d[c]);
    }
    std::vector<std::uint8_t> take(np, 0);
    bool any = false;
    for (std::size_t l = 0; l < np; ++l)
      if (!joined[l] && gap[l] - 1.0f <= 2.0f * rmax[l] + 1e-3f) take[l] = 1, any = true;
    if (!any) break;
    std::vector<int> top(np, -1);  // the highest layer of each piece's nearest cells
    auto nearest = [&](std::size_t c) {
      const int l = label[c];
      return l >= 0 && take[static_cast<std::size_t>(l)] && d[c] <= gap[static_cast<std::size_t>(l)] + 0.5f;
    };
    for (std::size_t c = 0; c < N; ++c)
      if (nearest(c))
        top[static_cast<std::size_t>(label[c])] = std::max(top[static_cast<std::size_t>(label[c])], g.coords(c)[1]);
    for (std::size_t c = 0; c < N; ++c) {
      if (!nearest(c)) continue;
      const std::size_t l = static_cast<std::size_t>(label[c]);
      if (double(g.coords(c)[1]) < double(top[l]) - 2.0 * double(rmax[l]) - 1e-6) continue;
      // down the distance to the body, one axis step at a time, opening each step
      std::size_t x = c;
      for (int guard = 0; !in[x] && guard < 3 * (g.n[0] + g.n[1] + g.n[2]); ++guard) {
        std::size_t y = x;
        int ay = -1;
        const auto cx = g.coords(x);
        for (int a = 0; a < 3; ++a)
          for (int sgn = -1; sgn <= 1; sgn += 2) {
            const int k = cx[static_cast<std::size_t>(a)] + sgn;
            if (k < 1 || k >= g.n[static_cast<std::size_t>(a)] - 1) continue;
            const std::size_t z =
                static_cast<std::size_t>(static_cast<long long>(x) + sgn * st[static_cast<std::size_t>(a)]);
            if (d[z] < d[y]) y = z, ay = a;
          }
        if (ay < 0) break;
        g.solid[y] = 1;
        g.blocked[std::min(x, y)] &= static_cast<std::uint8_t>(~(1u << ay));
        x = y;
      }
    }
    for (std::size_t c = 0; c < N; ++c)
      if (label[c] >= 0 && take[static_cast<std::size_t>(label[c])]) in[c] = 1;
    for (std::size_t l = 0; l < np; ++l)
      if (take[l]) joined[l] = 1, ++count;
  }
  return count;
}

/// @brief Voxelizes (V, F) with `resolution` cells along the longest side of its bounding box and
///        computes the distance field and the solid graph; V in the canonical frame (+Y up).
inline void build_space_voxels(EmbedSpace& s, const std::vector<Eigen::Vector3d>& V,
                               const std::vector<std::array<int, 3>>& F, const geometry::WindingTree& tree,
                               int resolution) {
  s.lo = Eigen::Vector3d::Constant(1e300);
  s.hi = -s.lo;
  for (const auto& f : F)
    for (int k = 0; k < 3; ++k) {
      s.lo = s.lo.cwiseMin(V[static_cast<std::size_t>(f[static_cast<std::size_t>(k)])]);
      s.hi = s.hi.cwiseMax(V[static_cast<std::size_t>(f[static_cast<std::size_t>(k)])]);
    }
  s.ymin = s.lo.y();
  s.ymax = s.hi.y();
  s.H = s.ymax - s.ymin;
  // cells along the longest side, fewer for a bulky shape: at most about 70k solid cells (by the
  // mesh's volume), but never under 64 along the longest side
  double vol = 0;
  for (const auto& f : F) {
    const Eigen::Vector3d& a = V[static_cast<std::size_t>(f[0])];
    vol += a.dot(V[static_cast<std::size_t>(f[1])].cross(V[static_cast<std::size_t>(f[2])])) / 6.0;
  }
  const double ext = (s.hi - s.lo).maxCoeff();
  double h = ext / resolution;
  const double h_cap = std::cbrt(std::abs(vol) / 70000.0);
  if (h_cap > h) h = std::min(h_cap, ext / std::min(64, resolution));
  s.grid = voxelize(V, F, h, tree);
  s.tree = &tree;
  s.V = &V;
  s.joined = join_pieces(s.grid);
  s.dist = distance_transform(solid_core(s.grid), s.grid.n);
  s.sg = solid_graph(s.grid, s.dist);
}

/// @brief Extracts the curve skeleton of the solid graph and indexes its tree.
inline void build_space_skeleton(EmbedSpace& s, const std::vector<Eigen::Vector3d>& tips = {}) {
  const double h = s.grid.h;
  // the top of the solid and its four horizontal extremes always end branches (the top of a head
  // without a protrusion, a snout between two nostrils)
  std::vector<int> forced, suggested;  // suggested: pruned like other branches (a blunt rump goes)
  if (s.sg.size() > 0) {
    // the middle of the solid's extreme layer along d (the top of a head, a snout, a tail end)
    auto extreme = [&](const Eigen::Vector3d& d) {
      double top = -1e300;
      for (int v = 0; v < s.sg.size(); ++v) top = std::max(top, s.sg.position(v).dot(d));
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      int cnt = 0;
      for (int v = 0; v < s.sg.size(); ++v)
        if (s.sg.position(v).dot(d) > top - 0.5 * h) {
          c += s.sg.position(v);
          ++cnt;
        }
      c /= cnt;
      int best = -1;
      for (int v = 0; v < s.sg.size(); ++v)
        if (s.sg.position(v).dot(d) > top - 0.5 * h &&
            (best < 0 || (s.sg.position(v) - c).squaredNorm() < (s.sg.position(best) - c).squaredNorm()))
          best = v;
      return best;
    };
    const int best = extreme(Eigen::Vector3d::UnitY());
    forced.push_back(best);
    for (const Eigen::Vector3d& d :
         {Eigen::Vector3d(Eigen::Vector3d::UnitX()), Eigen::Vector3d(-Eigen::Vector3d::UnitX()),
          Eigen::Vector3d(Eigen::Vector3d::UnitZ()), Eigen::Vector3d(-Eigen::Vector3d::UnitZ())}) {
      const int e = extreme(d);
      if (std::find(suggested.begin(), suggested.end(), e) == suggested.end()) suggested.push_back(e);
    }
    // standing on two feet: the top of the solid on the plane half way between them (the top of a
    // head between raised hands or big ears)
    std::vector<int> bottom, label(static_cast<std::size_t>(s.sg.size()), -1);
    for (int v = 0; v < s.sg.size(); ++v)
      if (s.sg.position(v).y() < s.ymin + 0.03 * s.H + h) bottom.push_back(v);
    std::vector<std::pair<std::size_t, Eigen::Vector3d>> clusters;  // size, centroid
    for (int v : bottom) {
      if (label[static_cast<std::size_t>(v)] >= 0) continue;
      std::vector<int> st{v};
      label[static_cast<std::size_t>(v)] = static_cast<int>(clusters.size());
      Eigen::Vector3d c0 = Eigen::Vector3d::Zero();
      std::size_t n0 = 0;
      while (!st.empty()) {
        const int x = st.back();
        st.pop_back();
        c0 += s.sg.position(x);
        ++n0;
        s.sg.for_neighbors(x, [&](int y, float) {
          if (label[static_cast<std::size_t>(y)] < 0 && s.sg.position(y).y() < s.ymin + 0.03 * s.H + h) {
            label[static_cast<std::size_t>(y)] = label[static_cast<std::size_t>(v)];
            st.push_back(y);
          }
        });
      }
      clusters.push_back({n0, c0 / double(n0)});
    }
    std::sort(clusters.begin(), clusters.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    if (clusters.size() >= 2 && (clusters.size() == 2 || clusters[2].first < clusters[1].first / 4)) {
      Eigen::Vector3d lat = clusters[0].second - clusters[1].second;
      lat.y() = 0;
      if (lat.norm() > 2 * h) {
        lat.normalize();
        const Eigen::Vector3d mid = 0.5 * (clusters[0].second + clusters[1].second);
        const double band = std::max(1.5 * h, 0.03 * s.H);
        int top = -1;
        for (int v = 0; v < s.sg.size(); ++v)
          if (std::abs((s.sg.position(v) - mid).dot(lat)) < band &&
              (top < 0 || s.sg.position(v).y() > s.sg.position(top).y()))
            top = v;
        if (top >= 0 && top != best) forced.push_back(top);
      }
    }
  }
  // the user's extremity hints end branches too (a hand lying against the body)
  for (const Eigen::Vector3d& t : tips) {
    int best = -1;
    double bd = 1e300;
    for (int v = 0; v < s.sg.size(); ++v) {
      const double d = (s.sg.position(v) - t).squaredNorm();
      if (d < bd) {
        bd = d;
        best = v;
      }
    }
    if (best >= 0 && std::find(forced.begin(), forced.end(), best) == forced.end()) forced.push_back(best);
  }
  s.cs = curve_skeleton(s.sg, CurveParams{}, forced, suggested);
  index_tree(s);
}

/// @brief build_space_voxels then build_space_skeleton.
inline void build_space(EmbedSpace& s, const std::vector<Eigen::Vector3d>& V, const std::vector<std::array<int, 3>>& F,
                        const geometry::WindingTree& tree, int resolution) {
  build_space_voxels(s, V, F, tree, resolution);
  build_space_skeleton(s);
}

}  // namespace chibi::detail
