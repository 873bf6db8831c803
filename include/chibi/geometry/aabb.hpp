#pragma once
/// @file geometry/aabb.hpp
/// @brief A bounding-volume hierarchy (axis-aligned boxes) over the triangles of a mesh, with
/// segment-vs-surface intersection and closest-point queries.
///
/// Used for the visibility test of the heat weights [Baran & Popovic 2007, Sec. 4]: "the segment
/// from a vertex to its closest point on a bone does not cross the surface". Not API.
///
/// Build: the triangles are sorted by the Morton (Z-order) code of their centroid; a range is split
/// where its highest differing code bit flips (an octree-like spatial split, as in Karras 2012's
/// linear BVH); ranges of equal codes are halved; leaves hold at most 4 triangles. Every node
/// stores the boxes of its two children (float, rounded outward and padded), so one 64-byte node
/// fetch tests both children. The tree keeps a copy of V and 16 bytes per triangle: little memory,
/// since first-touch page faults are a real cost on the machines measured. Queries are iterative
/// with a fixed stack and never allocate, so several threads can query one tree at once.

#include "chibi/mesh/traits.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace chibi::geometry {

/// @brief AABB tree over the triangles of a mesh (see the file comment).
/// @tparam Scalar float or double; triangle tests are done in this type, boxes are float.
template <class Scalar>
class TriangleTree {
 public:
  using Vec = Vec3<Scalar>;

  /// @brief Result of closest_point.
  struct Closest {
    Scalar squared_distance = std::numeric_limits<Scalar>::infinity();  ///< to the surface
    int face = -1;                                                      ///< closest triangle, -1 if none
    Vec point = Vec::Zero();                                            ///< the closest surface point
  };

  TriangleTree() = default;

  /// @brief Builds the tree over all triangles of (V, F).
  /// @param[in] V #V by 3 positions (finite)
  /// @param[in] F #F by 3 triangle indices into V (in range: callers validate)
  TriangleTree(const Positions<Scalar>& V, const Triangles& F) { build(V, F); }

  /// @brief Rebuilds the tree over all triangles of (V, F) (same preconditions as the constructor).
  void build(const Positions<Scalar>& V, const Triangles& F) {
    nodes_.clear();
    prims_.clear();
    V_.resize(0, 3);
    const int nf = static_cast<int>(F.rows());
    if (nf == 0) return;
    V_ = V;
    // 1. Morton codes of the centroids, quantised in the vertices' bounding box, sorted.
    float qlo[3], qext[3];
    for (int k = 0; k < 3; ++k) {
      qlo[k] = static_cast<float>(V.col(k).minCoeff());
      qext[k] = static_cast<float>(V.col(k).maxCoeff()) - qlo[k];
    }
    std::vector<std::pair<std::uint64_t, int>> key(static_cast<std::size_t>(nf));
    for (int f = 0; f < nf; ++f) {
      std::uint64_t code = 0;
      for (int k = 0; k < 3; ++k) {
        const float c = static_cast<float>((V(F(f, 0), k) + V(F(f, 1), k) + V(F(f, 2), k)) / Scalar(3));
        const float x = qext[k] > 0 ? (c - qlo[k]) / qext[k] : 0.0f;
        code |= spread_bits(static_cast<std::uint64_t>(std::clamp(x, 0.0f, 1.0f) * 2097151.0f)) << (2 - k);
      }
      key[static_cast<std::size_t>(f)] = {code, f};
    }
    std::sort(key.begin(), key.end());
    // 2. The triangles in that order.
    prims_.resize(static_cast<std::size_t>(nf));
    for (int i = 0; i < nf; ++i) {
      const int f = key[static_cast<std::size_t>(i)].second;
      Prim& p = prims_[static_cast<std::size_t>(i)];
      p.face = f;
      for (int k = 0; k < 3; ++k) p.v[k] = F(f, k);
    }
    // 3. Top-down over ranges; a child range of at most kLeafSize triangles is a leaf stored in
    //    its parent node, a larger one gets a node of its own.
    nodes_.reserve(static_cast<std::size_t>(nf / 2 + 1));
    nodes_.emplace_back();
    struct Task {
      int node, begin, end;
    };
    std::vector<Task> work;
    if (nf <= kLeafSize) {
      set_leaf(nodes_[0], 0, 0, nf);
      set_leaf(nodes_[0], 1, nf, nf);  // empty leaf, empty box
    } else {
      work.push_back({0, 0, nf});
    }
    while (!work.empty()) {
      const Task task = work.back();
      work.pop_back();
      const int count = task.end - task.begin;
      int mid = task.begin + count / 2;
      const std::uint64_t ka = key[static_cast<std::size_t>(task.begin)].first;
      const std::uint64_t kb = key[static_cast<std::size_t>(task.end - 1)].first;
      if (ka != kb) {
        std::uint64_t bit = std::uint64_t(1) << 63;
        while (!((ka ^ kb) & bit)) bit >>= 1;
        const auto it =
            std::partition_point(key.begin() + task.begin, key.begin() + task.end,
                                 [bit](const std::pair<std::uint64_t, int>& x) { return !(x.first & bit); });
        mid = static_cast<int>(it - key.begin());
      }
      const int range[2][2] = {{task.begin, mid}, {mid, task.end}};
      for (int c = 0; c < 2; ++c) {
        const int b = range[c][0], e = range[c][1];
        if (e - b <= kLeafSize) {
          set_leaf(nodes_[static_cast<std::size_t>(task.node)], c, b, e);
        } else {
          const int child = static_cast<int>(nodes_.size());
          nodes_.emplace_back();  // may reallocate: index, never hold references across this
          nodes_[static_cast<std::size_t>(task.node)].child[c] = child;
          nodes_[static_cast<std::size_t>(task.node)].count[c] = 0;
          work.push_back({child, b, e});
        }
      }
    }
    // 4. Boxes of inner children bottom-up (a child always has a larger index than its parent).
    for (std::size_t i = nodes_.size(); i-- > 0;) {
      Node& n = nodes_[i];
      for (int c = 0; c < 2; ++c) {
        if (n.child[c] < 0) continue;
        const Node& ch = nodes_[static_cast<std::size_t>(n.child[c])];
        for (int k = 0; k < 3; ++k) {
          n.lo[c][k] = std::min(ch.lo[0][k], ch.lo[1][k]);
          n.hi[c][k] = std::max(ch.hi[0][k], ch.hi[1][k]);
        }
      }
    }
  }

  /// @brief Number of triangles in the tree.
  int size() const { return static_cast<int>(prims_.size()); }
  /// @brief True when the tree holds no triangle.
  bool empty() const { return prims_.empty(); }

  /// @brief Does the closed segment [s, e] intersect a triangle for which skip(face, v) is false?
  /// @param[in] s, e segment end points
  /// @param[in] skip callable `bool(int face, const int* v)` (v: the face's 3 vertex indices);
  ///            return true to ignore that triangle (e.g. the triangles incident to the query vertex)
  /// @return true at the first non-skipped hit (traversal stops there).
  /// Triangles coplanar with the segment are not hits; hits on edges and vertices are (barycentric
  /// tolerance 1e-9), so a segment cannot slip between two triangles through their common edge.
  template <class Skip>
  bool segment_hits(const Vec& s, const Vec& e, Skip&& skip) const {
    if (nodes_.empty()) return false;
    const Vec d = e - s;
    Scalar inv[3];
    for (int k = 0; k < 3; ++k)
      inv[k] = std::abs(d[k]) > std::numeric_limits<Scalar>::min() ? Scalar(1) / d[k]
                                                                   : Scalar(1) / std::numeric_limits<Scalar>::min();
    int stack[kStackSize];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes_[static_cast<std::size_t>(stack[--top])];
      for (int c = 0; c < 2; ++c) {
        if (!(segment_box(s, inv, n.lo[c], n.hi[c]) <= Scalar(1))) continue;
        if (n.child[c] >= 0) {
          stack[top++] = n.child[c];
          continue;
        }
        const int first = -1 - n.child[c];
        for (int i = first; i < first + n.count[c]; ++i) {
          const Prim& p = prims_[static_cast<std::size_t>(i)];
          if (segment_triangle(s, d, p) && !skip(p.face, p.v)) return true;
        }
      }
    }
    return false;
  }

  /// @brief Does the closed segment [s, e] intersect any triangle?
  bool segment_hits(const Vec& s, const Vec& e) const {
    return segment_hits(s, e, [](int, const int*) { return false; });
  }

  /// @brief Closest point of the surface to p.
  /// @param[in] p query point
  /// @param[in] max_squared_distance only look closer than this (infinity: everywhere)
  /// @return squared distance, face and point; face == -1 if the tree is empty or nothing is
  ///         closer than max_squared_distance.
  Closest closest_point(const Vec& p, Scalar max_squared_distance = std::numeric_limits<Scalar>::infinity()) const {
    Closest best;
    best.squared_distance = max_squared_distance;
    if (nodes_.empty()) return best;
    // stack of (node, squared distance to its box) so that stale entries are pruned on pop
    std::pair<int, Scalar> stack[kStackSize];
    int top = 0;
    stack[top++] = {0, Scalar(0)};
    while (top > 0) {
      const auto [ni, nd] = stack[--top];
      if (!(nd < best.squared_distance)) continue;
      const Node& n = nodes_[static_cast<std::size_t>(ni)];
      Scalar dc[2];
      for (int c = 0; c < 2; ++c) dc[c] = box_squared_distance(p, n.lo[c], n.hi[c]);
      const int order[2] = {dc[0] <= dc[1] ? 0 : 1, dc[0] <= dc[1] ? 1 : 0};
      // leaves now (nearer first); inner children pushed farther first, so the nearer pops first
      int inner[2];
      int ni2 = 0;
      for (int o = 0; o < 2; ++o) {
        const int c = order[o];
        if (!(dc[c] < best.squared_distance)) continue;
        if (n.child[c] >= 0) {
          inner[ni2++] = c;
          continue;
        }
        const int first = -1 - n.child[c];
        for (int i = first; i < first + n.count[c]; ++i) {
          const Prim& t = prims_[static_cast<std::size_t>(i)];
          const Vec q = closest_on_triangle(p, t);
          const Scalar d2 = (p - q).squaredNorm();
          if (d2 < best.squared_distance) {
            best.squared_distance = d2;
            best.face = t.face;
            best.point = q;
          }
        }
      }
      for (int k = ni2 - 1; k >= 0; --k) stack[top++] = {n.child[inner[k]], dc[inner[k]]};
    }
    return best;
  }

 private:
  static constexpr int kLeafSize = 4;
  // depth <= 63 code bits + 31 halvings of equal codes; each level pushes at most 2 entries
  static constexpr int kStackSize = 2 * 96;
  static constexpr double kBoxPad = 1e-6;
  static constexpr Scalar kBaryTol = Scalar(1e-9);

  struct alignas(64) Node {
    float lo[2][3], hi[2][3];  ///< boxes of the two children (conservative)
    int child[2] = {0, 0};     ///< >= 0: index of an inner child node; < 0: leaf, first = -1 - child
    int count[2] = {0, 0};     ///< leaf: number of triangles (0: empty)
  };
  struct Prim {
    int v[3];  ///< vertex indices
    int face;  ///< index in F
  };

  // 21-bit integer -> every third bit of a 63-bit Morton code
  static std::uint64_t spread_bits(std::uint64_t x) {
    x &= 0x1fffffULL;
    x = (x | (x << 32)) & 0x1f00000000ffffULL;
    x = (x | (x << 16)) & 0x1f0000ff0000ffULL;
    x = (x | (x << 8)) & 0x100f00f00f00f00fULL;
    x = (x | (x << 4)) & 0x10c30c30c30c30c3ULL;
    x = (x | (x << 2)) & 0x1249249249249249ULL;
    return x;
  }
  static float round_down(Scalar x) {
    float f = static_cast<float>(x);
    if (static_cast<Scalar>(f) > x) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
    return f;
  }
  static float round_up(Scalar x) {
    float f = static_cast<float>(x);
    if (static_cast<Scalar>(f) < x) f = std::nextafter(f, std::numeric_limits<float>::infinity());
    return f;
  }

  // Makes child c of n the leaf of triangles [b, e), with its padded box (empty range: empty box).
  void set_leaf(Node& n, int c, int b, int e) const {
    n.child[c] = -1 - b;
    n.count[c] = e - b;
    Scalar lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::numeric_limits<Scalar>::infinity();
      hi[k] = -std::numeric_limits<Scalar>::infinity();
    }
    for (int i = b; i < e; ++i) {
      const Prim& p = prims_[static_cast<std::size_t>(i)];
      for (int k = 0; k < 3; ++k) {
        const Scalar x0 = V_(p.v[0], k), x1 = V_(p.v[1], k), x2 = V_(p.v[2], k);
        lo[k] = std::min({lo[k], x0, x1, x2});
        hi[k] = std::max({hi[k], x0, x1, x2});
      }
    }
    for (int k = 0; k < 3; ++k) {
      if (b == e) {
        n.lo[c][k] = std::numeric_limits<float>::infinity();
        n.hi[c][k] = -std::numeric_limits<float>::infinity();
        continue;
      }
      // relative pad (also covers the rounding to float) so that the tolerant triangle test is
      // never pruned by its box
      const Scalar pad = static_cast<Scalar>(kBoxPad) * (std::abs(lo[k]) + std::abs(hi[k]) + (hi[k] - lo[k]));
      n.lo[c][k] = round_down(lo[k] - pad);
      n.hi[c][k] = round_up(hi[k] + pad);
    }
  }

  // Slab test of the segment s + t d, t in [0, 1], against a box, branch-free: inv[k] = 1 / d[k],
  // or a huge finite value for a (near) zero d[k], for which a point outside the slab gives an
  // empty interval and a point inside gives no constraint.
  // @return the entry parameter in [0, 1], or infinity if the segment misses the box
  static Scalar segment_box(const Vec& s, const Scalar* inv, const float* lo, const float* hi) {
    Scalar t0 = Scalar(0), t1 = Scalar(1);
    for (int k = 0; k < 3; ++k) {
      const Scalar a = (static_cast<Scalar>(lo[k]) - s[k]) * inv[k];
      const Scalar b = (static_cast<Scalar>(hi[k]) - s[k]) * inv[k];
      t0 = std::max(t0, std::min(a, b));
      t1 = std::min(t1, std::max(a, b));
    }
    return t0 <= t1 ? t0 : std::numeric_limits<Scalar>::infinity();
  }

  Vec corner(const Prim& p, int k) const { return V_.row(p.v[k]).transpose(); }

  // Moller-Trumbore restricted to t in [0, 1]
  bool segment_triangle(const Vec& s, const Vec& d, const Prim& p) const {
    const Vec p0 = corner(p, 0), e1 = corner(p, 1) - p0, e2 = corner(p, 2) - p0;
    const Vec pvec = d.cross(e2);
    const Scalar det = e1.dot(pvec);
    if (det == Scalar(0) || !std::isfinite(det)) return false;  // parallel or degenerate triangle
    const Scalar inv = Scalar(1) / det;
    const Vec tvec = s - p0;
    const Scalar u = tvec.dot(pvec) * inv;
    if (u < -kBaryTol || u > Scalar(1) + kBaryTol) return false;
    const Vec qvec = tvec.cross(e1);
    const Scalar v = d.dot(qvec) * inv;
    if (v < -kBaryTol || u + v > Scalar(1) + kBaryTol) return false;
    const Scalar t = e2.dot(qvec) * inv;
    return t >= Scalar(0) && t <= Scalar(1);
  }

  static Scalar box_squared_distance(const Vec& p, const float* lo, const float* hi) {
    Scalar d2 = Scalar(0);
    for (int k = 0; k < 3; ++k) {
      const Scalar l = static_cast<Scalar>(lo[k]), h = static_cast<Scalar>(hi[k]);
      if (!(l <= h)) return std::numeric_limits<Scalar>::infinity();  // empty box
      const Scalar e = p[k] < l ? l - p[k] : (p[k] > h ? p[k] - h : Scalar(0));
      d2 += e * e;
    }
    return d2;
  }

  // Closest point on a triangle (Ericson, Real-Time Collision Detection, Sec. 5.1.5).
  Vec closest_on_triangle(const Vec& p, const Prim& t) const {
    const Vec a = corner(t, 0);
    const Vec ab = corner(t, 1) - a;
    const Vec ac = corner(t, 2) - a;
    const Vec ap = p - a;
    const Scalar d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= Scalar(0) && d2 <= Scalar(0)) return a;
    const Vec bp = ap - ab;
    const Scalar d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= Scalar(0) && d4 <= d3) return a + ab;
    const Scalar vc = d1 * d4 - d3 * d2;
    if (vc <= Scalar(0) && d1 >= Scalar(0) && d3 <= Scalar(0)) {
      const Scalar den = d1 - d3;
      return den > Scalar(0) ? Vec(a + (d1 / den) * ab) : a;
    }
    const Vec cp = ap - ac;
    const Scalar d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= Scalar(0) && d5 <= d6) return a + ac;
    const Scalar vb = d5 * d2 - d1 * d6;
    if (vb <= Scalar(0) && d2 >= Scalar(0) && d6 <= Scalar(0)) {
      const Scalar den = d2 - d6;
      return den > Scalar(0) ? Vec(a + (d2 / den) * ac) : a;
    }
    const Scalar va = d3 * d6 - d5 * d4;
    if (va <= Scalar(0) && (d4 - d3) >= Scalar(0) && (d5 - d6) >= Scalar(0)) {
      const Scalar den = (d4 - d3) + (d5 - d6);
      return den > Scalar(0) ? Vec(a + ab + ((d4 - d3) / den) * (ac - ab)) : Vec(a + ab);
    }
    const Scalar sum = va + vb + vc;
    if (!(sum > Scalar(0))) {
      // degenerate triangle: the best point of its three edges
      Vec best = a;
      Scalar bd = ap.squaredNorm();
      const Vec ends[3][2] = {{a, Vec(a + ab)}, {a, Vec(a + ac)}, {Vec(a + ab), Vec(a + ac)}};
      for (const auto& e : ends) {
        const Vec dir = e[1] - e[0];
        const Scalar l2 = dir.squaredNorm();
        const Scalar s = l2 > Scalar(0) ? std::clamp((p - e[0]).dot(dir) / l2, Scalar(0), Scalar(1)) : Scalar(0);
        const Vec q = e[0] + s * dir;
        const Scalar qd = (p - q).squaredNorm();
        if (qd < bd) {
          bd = qd;
          best = q;
        }
      }
      return best;
    }
    const Scalar denom = Scalar(1) / sum;
    return a + (vb * denom) * ab + (vc * denom) * ac;
  }

  std::vector<Node> nodes_;  ///< nodes_[0] is the root
  Positions<Scalar> V_;      ///< copy of the positions
  std::vector<Prim> prims_;  ///< triangles in leaf order
};

}  // namespace chibi::geometry
