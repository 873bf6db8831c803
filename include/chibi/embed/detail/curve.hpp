#pragma once
/// @file embed/detail/curve.hpp
/// @brief Curve skeleton of a voxel solid as a tree, TEASAR style (Sato et al. 2000). Not API.
///
/// 1. The largest 26-connected piece of the solid; the root is the cell farthest (geodesically)
///    from the deepest cell, so it is the tip of an extremity.
/// 2. A shortest-path tree from the root where a step into a cell of distance-to-surface r costs
///    length / r^2: its paths run along the middle of the limbs.
/// 3. Repeatedly, the cell geodesically farthest from the root that no branch covers yet is a new
///    tip: its path in that tree up to the skeleton is a branch, and every cell within
///    scale * r + margin of the branch (geodesically) becomes covered. Branches that stick out
///    little beyond their attachment's radius are dropped (surface bumps).
/// The result is compressed into a tree of nodes (tips, junctions, the root) with polylines.

#include "chibi/embed/detail/voxels.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

namespace chibi::detail {

/// @brief The solid cells of the largest piece as a graph (26-neighbourhood).
struct SolidGraph {
  const VoxelGrid* grid = nullptr;
  std::vector<std::size_t> cell;  ///< compact id -> grid index
  std::vector<int> id;            ///< grid index -> compact id or -1
  std::vector<float> r;           ///< distance to the surface in cells, per compact id
  std::array<long long, 26> offset{};
  std::array<float, 26> step{};
  std::size_t solid_total = 0;  ///< solid cells over all pieces
  int pieces = 0;               ///< 26-connected pieces of the solid

  int size() const { return static_cast<int>(cell.size()); }
  std::vector<std::uint32_t> links;  ///< per compact id: bit k set when neighbour k is reachable

  template <class F>
  void for_neighbors(int v, F&& f) const {
    const long long c = static_cast<long long>(cell[static_cast<std::size_t>(v)]);
    const std::uint32_t m = links[static_cast<std::size_t>(v)];
    for (int k = 0; k < 26; ++k) {
      if (!(m >> k & 1u)) continue;
      const int w = id[static_cast<std::size_t>(c + offset[static_cast<std::size_t>(k)])];
      if (w >= 0) f(w, step[static_cast<std::size_t>(k)]);
    }
  }
  Eigen::Vector3d position(int v) const { return grid->center(cell[static_cast<std::size_t>(v)]); }
};

/// @brief Bit mask of the 26 neighbours of grid cell c that are reachable from it: solid, and
///        joined by axis steps (in some order) through solid cells that cross no surface.
inline std::uint32_t cell_links(const VoxelGrid& g, std::size_t c, const std::array<long long, 26>& offset) {
  const std::array<long long, 3> st{{1, static_cast<long long>(g.n[0]), static_cast<long long>(g.n[0]) * g.n[1]}};
  auto free_step = [&](long long from, int a, int dir) {  // one axis step from cell `from`
    const long long to = from + dir * st[static_cast<std::size_t>(a)];
    if (!g.solid[static_cast<std::size_t>(to)]) return false;
    const long long lo = dir > 0 ? from : to;
    return !(g.blocked[static_cast<std::size_t>(lo)] >> a & 1u);
  };
  std::uint32_t m = 0;
  int k = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy && !dz) continue;
        const int d[3] = {dx, dy, dz};
        int axes[3], na = 0;
        for (int a = 0; a < 3; ++a)
          if (d[a]) axes[na++] = a;
        // try every order of the axis steps
        bool ok = false;
        int perm[3] = {0, 1, 2};
        do {
          bool good = true;
          long long x = static_cast<long long>(c);
          for (int q = 0; q < na && good; ++q) {
            const int a = axes[perm[q]];
            if (!free_step(x, a, d[a]))
              good = false;
            else
              x += d[a] * st[static_cast<std::size_t>(a)];
          }
          ok = good;
        } while (!ok && std::next_permutation(perm, perm + na));
        if (ok) m |= 1u << k;
        ++k;
      }
  (void)offset;
  return m;
}

/// @brief The 26 neighbour offsets of a grid (x fastest) and their lengths in cells.
inline void neighbour_offsets(const VoxelGrid& g, std::array<long long, 26>& offset, std::array<float, 26>& step) {
  int t = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy && !dz) continue;
        offset[static_cast<std::size_t>(t)] =
            dx + static_cast<long long>(g.n[0]) * (dy + static_cast<long long>(g.n[1]) * dz);
        step[static_cast<std::size_t>(t)] = std::sqrt(float(dx * dx + dy * dy + dz * dz));
        ++t;
      }
}

/// @brief The pieces of the solid: per grid cell the label of its 26-connected piece (-1 when
///        empty), joined only through steps that cross no surface (see cell_links), and the sizes
///        of the pieces in cells. `links`, when given, receives each solid cell's link mask.
inline std::vector<std::size_t> solid_pieces(const VoxelGrid& g, const std::array<long long, 26>& offset,
                                             std::vector<int>& label, std::vector<std::uint32_t>* links = nullptr) {
  const std::size_t N = g.size();
  label.assign(N, -1);
  // cells with a surface crossing towards a solid neighbour (a gap thinner than a cell)
  std::vector<std::uint8_t> gap(g.size(), 0);
  {
    const std::size_t st[3] = {1, std::size_t(g.n[0]), std::size_t(g.n[0]) * std::size_t(g.n[1])};
    for (std::size_t c = 0; c + st[2] < g.size(); ++c)
      if (g.solid[c] && g.blocked[c])
        for (int a = 0; a < 3; ++a)
          if ((g.blocked[c] >> a & 1u) && g.solid[c + st[a]]) gap[c] = gap[c + st[a]] = 1;
  }
  auto links_of = [&](std::size_t c) {
    bool near_gap = gap[c] != 0;
    for (int k = 0; k < 26 && !near_gap; ++k)
      near_gap = gap[static_cast<std::size_t>(static_cast<long long>(c) + offset[static_cast<std::size_t>(k)])];
    if (near_gap) return cell_links(g, c, offset);
    std::uint32_t m = 0;
    for (int k = 0; k < 26; ++k)
      if (g.solid[static_cast<std::size_t>(static_cast<long long>(c) + offset[static_cast<std::size_t>(k)])])
        m |= 1u << k;
    return m;
  };
  // every solid cell's links, then only those its neighbour has back: a cell with no gap near it
  // links to every solid neighbour, while that neighbour, next to a gap, may find no way back
  // through solid cells (a diagonal step past a box's corner onto a face that touches it); one-way
  // links would make a touching piece part of the body seen from one side only (not joined, and
  // a path from inside it could never leave)
  std::vector<std::uint32_t> own;
  std::vector<std::uint32_t>& lks = links ? *links : own;
  lks.assign(N, 0);
  for (std::size_t c = 0; c < N; ++c)
    if (g.solid[c]) lks[c] = links_of(c);
  for (std::size_t c = 0; c < N; ++c) {
    if (!g.solid[c]) continue;
    for (int k = 0; k < 26; ++k) {
      if (!(lks[c] >> k & 1u)) continue;
      const std::size_t y = static_cast<std::size_t>(static_cast<long long>(c) + offset[static_cast<std::size_t>(k)]);
      if (!(lks[y] >> (25 - k) & 1u)) lks[c] &= ~(1u << k);  // neighbour 25 - k is the opposite step
    }
  }
  std::vector<std::size_t> stack, sizes;
  for (std::size_t c = 0; c < N; ++c) {
    if (!g.solid[c] || label[c] >= 0) continue;
    const int l = static_cast<int>(sizes.size());
    std::size_t count = 0;
    label[c] = l;
    stack.push_back(c);
    while (!stack.empty()) {
      const std::size_t x = stack.back();
      stack.pop_back();
      ++count;
      const std::uint32_t lk = lks[x];
      for (int k = 0; k < 26; ++k) {
        if (!(lk >> k & 1u)) continue;
        const std::size_t y = static_cast<std::size_t>(static_cast<long long>(x) + offset[static_cast<std::size_t>(k)]);
        if (g.solid[y] && label[y] < 0) {
          label[y] = l;
          stack.push_back(y);
        }
      }
    }
    sizes.push_back(count);
  }
  return sizes;
}

/// @brief Builds the graph of the largest 26-connected piece (voxelize() leaves the grid border empty).
inline SolidGraph solid_graph(const VoxelGrid& g, const std::vector<float>& dist) {
  SolidGraph s;
  s.grid = &g;
  neighbour_offsets(g, s.offset, s.step);
  const std::size_t N = g.size();
  std::vector<int> label;
  std::vector<std::uint32_t> links;
  const std::vector<std::size_t> sizes = solid_pieces(g, s.offset, label, &links);
  s.pieces = static_cast<int>(sizes.size());
  s.id.assign(N, -1);
  if (sizes.empty()) return s;
  const int best = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  for (std::size_t x : sizes) s.solid_total += x;
  for (std::size_t c = 0; c < N; ++c)
    if (label[c] == best) {
      s.id[c] = static_cast<int>(s.cell.size());
      s.cell.push_back(c);
      s.r.push_back(std::max(dist[c], 0.7f));
      s.links.push_back(links[c]);
    }
  return s;
}

/// @brief Single-source Dijkstra; cost(u, v, step) is the price of the step u -> v.
template <class Cost>
void dijkstra(const SolidGraph& s, int src, Cost&& cost, std::vector<float>& d, std::vector<int>* parent) {
  const float inf = std::numeric_limits<float>::infinity();
  d.assign(static_cast<std::size_t>(s.size()), inf);
  if (parent) parent->assign(static_cast<std::size_t>(s.size()), -1);
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  d[static_cast<std::size_t>(src)] = 0;
  q.push({0.0f, src});
  while (!q.empty()) {
    // plain variables, not a structured binding: C++17 forbids a lambda to capture one (clang says so)
    const float du = q.top().first;
    const int u = q.top().second;
    q.pop();
    if (du > d[static_cast<std::size_t>(u)]) continue;
    s.for_neighbors(u, [&](int v, float st) {
      const float nd = du + cost(u, v, st);
      if (nd < d[static_cast<std::size_t>(v)]) {
        d[static_cast<std::size_t>(v)] = nd;
        if (parent) (*parent)[static_cast<std::size_t>(v)] = u;
        q.push({nd, v});
      }
    });
  }
}

/// @brief Price of the step into v in the centred shortest-path trees: length / r^2 (plus a
///        little length, so that thick regions do not make paths wander).
inline float centred_cost(const SolidGraph& s, int v, float step) {
  const float r = s.r[static_cast<std::size_t>(v)];
  return step * (0.002f + 1.0f / (r * r));
}

/// @brief The centred shortest-path tree from src: parent per voxel (-1 at src and unreachable).
inline std::vector<int> centred_tree(const SolidGraph& s, int src) {
  std::vector<float> d;
  std::vector<int> parent;
  dijkstra(
      s, src, [&](int, int v, float st) { return centred_cost(s, v, st); }, d, &parent);
  return parent;
}

/// @brief The voxels from v up to the root of a parent array (v first).
inline std::vector<int> path_to_root(const std::vector<int>& parent, int v) {
  std::vector<int> p;
  for (int x = v; x >= 0 && p.size() <= parent.size(); x = parent[static_cast<std::size_t>(x)]) p.push_back(x);
  return p;
}

/// @brief Geodesic distance from src in the solid (steps of 1, 1.4, 1.7 cells), by Dial's bucket
///        queue on integer weights (10, 14, 17): linear time.
inline void geodesic(const SolidGraph& s, int src, std::vector<float>& d) {
  const std::size_t n = static_cast<std::size_t>(s.size());
  constexpr int kB = 18;
  std::vector<int> dist(n, std::numeric_limits<int>::max());
  std::array<std::vector<int>, kB> bucket;
  dist[static_cast<std::size_t>(src)] = 0;
  bucket[0].push_back(src);
  std::size_t pending = 1;
  for (int cur = 0; pending > 0; ++cur) {
    std::vector<int>& b = bucket[static_cast<std::size_t>(cur % kB)];
    while (!b.empty()) {
      const int u = b.back();
      b.pop_back();
      --pending;
      if (dist[static_cast<std::size_t>(u)] != cur) continue;
      s.for_neighbors(u, [&](int v, float st) {
        const int nd = cur + (st < 1.2f ? 10 : (st < 1.6f ? 14 : 17));
        if (nd < dist[static_cast<std::size_t>(v)]) {
          dist[static_cast<std::size_t>(v)] = nd;
          bucket[static_cast<std::size_t>(nd % kB)].push_back(v);
          ++pending;
        }
      });
    }
  }
  d.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    d[i] = dist[i] == std::numeric_limits<int>::max() ? std::numeric_limits<float>::infinity() : 0.1f * float(dist[i]);
}

/// @brief A node of the compressed skeleton tree.
struct SkelNode {
  int voxel = -1;       ///< compact voxel id
  int parent = -1;      ///< parent node (towards the root), -1 for the root
  std::vector<int> up;  ///< voxels from this node (inclusive) to the parent node (exclusive)
  double length = 0;    ///< length of `up` plus the last step, in cells
  double depth = 0;     ///< distance from the root along the tree, in cells
  std::vector<int> children;
  int degree() const { return static_cast<int>(children.size()) + (parent >= 0 ? 1 : 0); }
};

/// @brief The curve skeleton: a tree over voxels, compressed into nodes.
struct CurveSkeleton {
  std::vector<SkelNode> nodes;  ///< node 0 is the root (a tip)
  std::vector<int> node_of;     ///< compact voxel -> node id, or -1
  std::vector<float> geo;       ///< geodesic distance from the root, per voxel (cells)
  std::vector<int> spt;         ///< the centred shortest-path tree (parent per voxel)
  std::vector<int> link;        ///< parent of each skeleton voxel in the skeleton tree (-1 at the root)

  /// @brief Lowest common ancestor of two nodes.
  int lca(int a, int b) const {
    std::vector<char> mark(nodes.size(), 0);
    for (int x = a; x >= 0; x = nodes[static_cast<std::size_t>(x)].parent) mark[static_cast<std::size_t>(x)] = 1;
    for (int x = b; x >= 0; x = nodes[static_cast<std::size_t>(x)].parent)
      if (mark[static_cast<std::size_t>(x)]) return x;
    return 0;
  }
  /// @brief Tree distance between nodes (cells).
  double distance(int a, int b) const {
    const int c = lca(a, b);
    return nodes[static_cast<std::size_t>(a)].depth + nodes[static_cast<std::size_t>(b)].depth -
           2 * nodes[static_cast<std::size_t>(c)].depth;
  }
  /// @brief The median of three nodes (where their pairwise paths meet).
  int median(int a, int b, int c) const {
    const int x = lca(a, b), y = lca(b, c), z = lca(a, c);
    int best = x;
    if (nodes[static_cast<std::size_t>(y)].depth > nodes[static_cast<std::size_t>(best)].depth) best = y;
    if (nodes[static_cast<std::size_t>(z)].depth > nodes[static_cast<std::size_t>(best)].depth) best = z;
    return best;
  }
  /// @brief The voxel path from node a to node b (both ends included).
  std::vector<int> path(int a, int b) const {
    const int c = lca(a, b);
    std::vector<int> p, q;
    for (int x = a; x != c; x = nodes[static_cast<std::size_t>(x)].parent)
      p.insert(p.end(), nodes[static_cast<std::size_t>(x)].up.begin(), nodes[static_cast<std::size_t>(x)].up.end());
    for (int x = b; x != c; x = nodes[static_cast<std::size_t>(x)].parent)
      q.insert(q.end(), nodes[static_cast<std::size_t>(x)].up.begin(), nodes[static_cast<std::size_t>(x)].up.end());
    p.push_back(nodes[static_cast<std::size_t>(c)].voxel);
    p.insert(p.end(), q.rbegin(), q.rend());
    return p;
  }
  /// @brief Leaves (degree-1 nodes, the root included when it is one).
  std::vector<int> leaves() const {
    std::vector<int> l;
    for (std::size_t i = 0; i < nodes.size(); ++i)
      if (nodes[i].degree() == 1) l.push_back(static_cast<int>(i));
    return l;
  }
};

/// @brief Parameters of the TEASAR extraction.
struct CurveParams {
  double cover_scale = 1.5;     ///< covered: within cover_scale * r + cover_margin of a branch
  double cover_margin = 1.0;    ///< cells
  double min_protrusion = 3.0;  ///< a leaf branch must reach this many cells beyond its junction's radius,
  double prune_ratio = 0.6;     ///< and this many times that radius, or it is pruned
};

/// @brief Compresses the voxel tree (cells flagged `on`, parents in out.link) into nodes.
inline void compress_tree(const SolidGraph& s, int root, const std::vector<char>& on, CurveSkeleton& out) {
  const int n = s.size();
  out.nodes.clear();
  std::vector<int> nchild(static_cast<std::size_t>(n), 0);
  for (int v = 0; v < n; ++v)
    if (on[static_cast<std::size_t>(v)] && v != root)
      ++nchild[static_cast<std::size_t>(out.link[static_cast<std::size_t>(v)])];
  out.node_of.assign(static_cast<std::size_t>(n), -1);
  auto make_node = [&](int v) {
    out.node_of[static_cast<std::size_t>(v)] = static_cast<int>(out.nodes.size());
    SkelNode nd;
    nd.voxel = v;
    out.nodes.push_back(nd);
  };
  make_node(root);
  for (int v = 0; v < n; ++v)
    if (on[static_cast<std::size_t>(v)] && v != root && nchild[static_cast<std::size_t>(v)] != 1) make_node(v);
  for (std::size_t i = 1; i < out.nodes.size(); ++i) {
    SkelNode& nd = out.nodes[i];
    int v = nd.voxel;
    double len = 0;
    Eigen::Vector3d prev = s.position(v);
    do {
      nd.up.push_back(v);
      v = out.link[static_cast<std::size_t>(v)];
      const Eigen::Vector3d p = s.position(v);
      len += (p - prev).norm() / s.grid->h;
      prev = p;
    } while (out.node_of[static_cast<std::size_t>(v)] < 0);
    nd.parent = out.node_of[static_cast<std::size_t>(v)];
    nd.length = len;
  }
  for (std::size_t i = 1; i < out.nodes.size(); ++i)
    out.nodes[static_cast<std::size_t>(out.nodes[i].parent)].children.push_back(static_cast<int>(i));
  std::vector<int> stack{0};
  while (!stack.empty()) {
    const int x = stack.back();
    stack.pop_back();
    for (int c : out.nodes[static_cast<std::size_t>(x)].children) {
      out.nodes[static_cast<std::size_t>(c)].depth =
          out.nodes[static_cast<std::size_t>(x)].depth + out.nodes[static_cast<std::size_t>(c)].length;
      stack.push_back(c);
    }
  }
}

/// @brief Extracts the curve skeleton of the solid graph s.
/// `forced` voxels always end a branch (kept whatever their protrusion); `suggested` ones end a
/// branch that is pruned like any other.
inline CurveSkeleton curve_skeleton(const SolidGraph& s, const CurveParams& prm = {},
                                    const std::vector<int>& forced = {}, const std::vector<int>& suggested = {}) {
  CurveSkeleton out;
  const int n = s.size();
  if (n == 0) return out;
  // deepest cell, then the farthest from it: the root
  int deep = static_cast<int>(std::max_element(s.r.begin(), s.r.end()) - s.r.begin());
  std::vector<float> d;
  geodesic(s, deep, d);
  const int root = static_cast<int>(std::max_element(d.begin(), d.end()) - d.begin());
  geodesic(s, root, out.geo);
  std::vector<float> pen;
  dijkstra(
      s, root, [&](int, int v, float st) { return centred_cost(s, v, st); }, pen, &out.spt);

  std::vector<int> order(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return out.geo[static_cast<std::size_t>(a)] > out.geo[static_cast<std::size_t>(b)]; });
  std::vector<float> slack(static_cast<std::size_t>(n), -1.0f);
  std::vector<char> on(static_cast<std::size_t>(n), 0);
  on[static_cast<std::size_t>(root)] = 1;
  using Item = std::pair<float, int>;
  std::priority_queue<Item> q;
  auto cover = [&](const std::vector<int>& path) {
    for (int v : path) {
      const float sl = static_cast<float>(prm.cover_scale * s.r[static_cast<std::size_t>(v)] + prm.cover_margin);
      if (sl > slack[static_cast<std::size_t>(v)]) {
        slack[static_cast<std::size_t>(v)] = sl;
        q.push({sl, v});
      }
    }
    while (!q.empty()) {
      const float su = q.top().first;
      const int u = q.top().second;
      q.pop();
      if (su < slack[static_cast<std::size_t>(u)]) continue;
      s.for_neighbors(u, [&](int v, float st) {
        const float sv = su - st;
        if (sv >= 0 && sv > slack[static_cast<std::size_t>(v)]) {
          slack[static_cast<std::size_t>(v)] = sv;
          q.push({sv, v});
        }
      });
    }
  };
  cover({root});
  // a new branch stops as soon as it comes near the skeleton (within max(1.5 cells, r / 2) of a
  // skeleton cell), so that paths running side by side through a thick part merge
  out.link.assign(static_cast<std::size_t>(n), -1);
  std::vector<int> near(static_cast<std::size_t>(n), -1);
  std::vector<int> ball;
  auto claim = [&](const std::vector<int>& cells) {
    for (int p : cells) {
      const Eigen::Vector3d c = s.position(p);
      const double rho = std::max(1.5, 0.5 * double(s.r[static_cast<std::size_t>(p)])) * s.grid->h;
      ball.assign(1, p);
      near[static_cast<std::size_t>(p)] = p;
      for (std::size_t k = 0; k < ball.size(); ++k)
        s.for_neighbors(ball[k], [&](int w, float) {
          if (near[static_cast<std::size_t>(w)] >= 0 || (s.position(w) - c).norm() > rho) return;
          near[static_cast<std::size_t>(w)] = p;
          ball.push_back(w);
        });
    }
  };
  claim({root});
  auto trace = [&](int tip, std::vector<int>& path) {  // returns the skeleton cell it attaches to
    path.clear();
    int v = tip;
    while (v >= 0 && near[static_cast<std::size_t>(v)] < 0) {
      path.push_back(v);
      v = out.spt[static_cast<std::size_t>(v)];
    }
    return v < 0 ? -1 : near[static_cast<std::size_t>(v)];
  };
  auto attach = [&](const std::vector<int>& path, int target) {
    for (std::size_t k = 0; k < path.size(); ++k) {
      on[static_cast<std::size_t>(path[k])] = 1;
      out.link[static_cast<std::size_t>(path[k])] = k + 1 < path.size() ? path[k + 1] : target;
    }
    claim(path);
  };
  std::vector<int> path;
  for (int tip : order) {
    if (slack[static_cast<std::size_t>(tip)] >= 0) continue;
    const int v = trace(tip, path);
    if (v < 0 || path.empty()) {  // unreachable (cannot happen in one piece) or already near
      cover(path.empty() ? std::vector<int>{tip} : path);
      continue;
    }
    double len = 0;
    for (std::size_t k = 0; k < path.size(); ++k)
      len += (s.position(path[k]) - s.position(k + 1 < path.size() ? path[k + 1] : v)).norm() / s.grid->h;
    if (len - s.r[static_cast<std::size_t>(v)] >= 1.5) attach(path, v);
    cover(path);
  }
  for (int f : suggested) {
    const int v = trace(f, path);
    if (v >= 0 && !path.empty()) attach(path, v);
  }
  for (int f : forced) {
    const int v = trace(f, path);
    if (v >= 0 && !path.empty()) attach(path, v);
  }
  // prune, least significant first: a leaf branch that reaches less than min_protrusion cells
  // (and prune_ratio times the junction's radius) beyond its junction's radius is a surface bump
  for (;;) {
    compress_tree(s, root, on, out);
    int worst = -1;
    double worst_p = 0;
    for (std::size_t i = 1; i < out.nodes.size(); ++i) {
      const SkelNode& nd = out.nodes[i];
      if (!nd.children.empty()) continue;
      if (std::find(forced.begin(), forced.end(), nd.voxel) != forced.end()) continue;
      const SkelNode& j = out.nodes[static_cast<std::size_t>(nd.parent)];
      if (j.degree() < 3) continue;  // the last branch hanging from the root is never pruned
      const double rj = s.r[static_cast<std::size_t>(j.voxel)];
      const double p = (nd.length - rj) / std::max(prm.min_protrusion, prm.prune_ratio * rj);
      if (p < 1.0 && (worst < 0 || p < worst_p)) {
        worst = static_cast<int>(i);
        worst_p = p;
      }
    }
    if (worst < 0) break;
    for (int v : out.nodes[static_cast<std::size_t>(worst)].up) on[static_cast<std::size_t>(v)] = 0;
  }
  return out;
}

}  // namespace chibi::detail
