#pragma once
/// @file geometry/winding.hpp
/// @brief Generalized winding number of a triangle soup (Jacobson et al. 2013), exact and fast.
///
/// w(q) = 1/(4 pi) sum_t Omega_t(q), Omega_t the signed solid angle of triangle t seen from q
/// (Van Oosterom and Strackee 1983). w is 1 inside a closed outward-oriented mesh, 0 outside,
/// and degrades gracefully for holes, several pieces and self-overlaps. The fast evaluation is a
/// Barnes-Hut style tree walk (after Barill et al. 2018): a cluster of triangles far from q
/// (distance > beta times its radius) is replaced by its first-order (dipole) term
/// N . (c - q) / (4 pi |c - q|^3), with N the cluster's area-weighted normal and c its centroid.
/// Not API.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace chibi::geometry {

/// @brief Signed solid angle of triangle (a, b, c) seen from q, divided by 4 pi.
inline double triangle_winding(const Eigen::Vector3d& q, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c) {
  const Eigen::Vector3d x = a - q, y = b - q, z = c - q;
  const double lx = x.norm(), ly = y.norm(), lz = z.norm();
  const double num = x.dot(y.cross(z));
  const double den = lx * ly * lz + x.dot(y) * lz + x.dot(z) * ly + y.dot(z) * lx;
  if (num == 0.0 && den <= 0.0) return 0.0;  // q on the triangle's plane outside it, or on it
  return std::atan2(num, den) / (2.0 * 3.14159265358979323846);
}

/// @brief Exact winding number of the soup (V, F) at q: O(#F).
inline double winding_number_exact(const std::vector<Eigen::Vector3d>& V, const std::vector<std::array<int, 3>>& F,
                                   const Eigen::Vector3d& q) {
  double w = 0.0;
  for (const auto& f : F)
    w += triangle_winding(q, V[static_cast<std::size_t>(f[0])], V[static_cast<std::size_t>(f[1])],
                          V[static_cast<std::size_t>(f[2])]);
  return w;
}

/// @brief A bounding-sphere hierarchy over the triangles with dipole moments, for fast w(q).
class WindingTree {
 public:
  /// @brief Builds the tree (O(#F log #F)); V and F must outlive the tree.
  WindingTree(const std::vector<Eigen::Vector3d>& V, const std::vector<std::array<int, 3>>& F, double beta = 2.0)
      : V_(V), F_(F), beta_(beta) {
    const std::size_t nf = F.size();
    order_.resize(nf);
    centroid_.resize(nf);
    for (std::size_t t = 0; t < nf; ++t) {
      order_[t] = static_cast<int>(t);
      centroid_[t] = (p(t, 0) + p(t, 1) + p(t, 2)) / 3.0;
    }
    nodes_.reserve(2 * nf / kLeaf + 2);
    if (nf > 0) build(0, static_cast<int>(nf));
  }

  /// @brief Approximate winding number at q (exact within leaves and near clusters).
  double operator()(const Eigen::Vector3d& q) const {
    if (nodes_.empty()) return 0.0;
    double w = 0.0;
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes_[static_cast<std::size_t>(stack[--top])];
      const Eigen::Vector3d d = n.c - q;
      const double dist2 = d.squaredNorm();
      if (dist2 > beta_ * beta_ * n.r * n.r) {
        const double dist = std::sqrt(dist2);
        w += n.N.dot(d) / (4.0 * 3.14159265358979323846 * dist2 * dist);
      } else if (n.left < 0 || top > 120) {
        for (int k = n.begin; k < n.end; ++k) {
          const std::size_t t = static_cast<std::size_t>(order_[static_cast<std::size_t>(k)]);
          w += triangle_winding(q, p(t, 0), p(t, 1), p(t, 2));
        }
      } else {
        stack[top++] = n.left;
        stack[top++] = n.right;
      }
    }
    return w;
  }

 private:
  static constexpr int kLeaf = 8;
  struct Node {
    Eigen::Vector3d c, N;  // area-weighted centroid, sum of area-weighted normals
    double r = 0;          // radius about c enclosing all corners
    int left = -1, right = -1, begin = 0, end = 0;
  };

  const Eigen::Vector3d& p(std::size_t t, int k) const {
    return V_[static_cast<std::size_t>(F_[t][static_cast<std::size_t>(k)])];
  }

  int build(int begin, int end) {
    const int id = static_cast<int>(nodes_.size());
    nodes_.emplace_back();
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo, N = Eigen::Vector3d::Zero(),
                    c = Eigen::Vector3d::Zero();
    double area = 0.0;
    for (int k = begin; k < end; ++k) {
      const std::size_t t = static_cast<std::size_t>(order_[static_cast<std::size_t>(k)]);
      const Eigen::Vector3d n = 0.5 * (p(t, 1) - p(t, 0)).cross(p(t, 2) - p(t, 0));
      const double a = n.norm();
      N += n;
      c += a * centroid_[t];
      area += a;
      lo = lo.cwiseMin(centroid_[t]);
      hi = hi.cwiseMax(centroid_[t]);
    }
    if (area > 0) {
      c /= area;
    } else {
      c.setZero();
      for (int k = begin; k < end; ++k) c += centroid_[static_cast<std::size_t>(order_[static_cast<std::size_t>(k)])];
      c /= double(end - begin);
    }
    double r2 = 0.0;
    for (int k = begin; k < end; ++k)
      for (int j = 0; j < 3; ++j)
        r2 = std::max(r2, (p(static_cast<std::size_t>(order_[static_cast<std::size_t>(k)]), j) - c).squaredNorm());
    Node& n = nodes_[static_cast<std::size_t>(id)];
    n.c = c;
    n.N = N;
    n.r = std::sqrt(r2);
    n.begin = begin;
    n.end = end;
    if (end - begin > kLeaf) {
      int axis = 0;
      (hi - lo).maxCoeff(&axis);
      const int mid = (begin + end) / 2;
      std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end, [&](int a, int b) {
        return centroid_[static_cast<std::size_t>(a)][axis] < centroid_[static_cast<std::size_t>(b)][axis];
      });
      const int l = build(begin, mid);
      const int r = build(mid, end);
      nodes_[static_cast<std::size_t>(id)].left = l;
      nodes_[static_cast<std::size_t>(id)].right = r;
    }
    return id;
  }

  const std::vector<Eigen::Vector3d>& V_;
  const std::vector<std::array<int, 3>>& F_;
  double beta_;
  std::vector<int> order_;
  std::vector<Eigen::Vector3d> centroid_;
  std::vector<Node> nodes_;
};

}  // namespace chibi::geometry
