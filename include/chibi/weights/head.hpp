#pragma once
/// @file weights/head.hpp
/// @brief The head's height on the mesh, from the bone weights: the surface where the head bone's
/// weight is the largest, measured along an axis (up for a biped), without what hangs below the
/// chin. The Stylizer counts a biped's rho_H with it (StylizeParams::biped_ratio_on_mesh) and
/// the report's mesh ratio uses it.
///
/// - The region is cut between vertices: on each triangle the margin m = w_head - (the largest
///   other weight) is linear, and the region is {m >= 0}, so a mesh and its subdivision give the
///   same region (the vertex-wise rule "the head bone dominates this vertex" moves by an edge).
/// - The chin leaves out a trunk, a beard, hair or ear lobes hanging below the head: the region's
///   area per unit of height, in 40 bins from its lowest point to its highest, going up from the
///   lowest, first reaches a quarter of the median bin's there. A sphere has the same area in every
///   bin (Archimedes' hat-box theorem), so a round head keeps its whole height; a trunk of a fifth
///   of the skull's radius has a fifth of its area per unit of height. The crossing is interpolated
///   across the bin below it, so the chin moves continuously with the mesh.

#include "chibi/mesh/traits.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <limits>
#include <vector>

namespace chibi {

/// @brief The head's extent along an axis: its highest point, its chin and its lowest point.
template <class Scalar>
struct HeadSpan {
  Scalar top = 0, chin = 0, lowest = 0;  ///< positions along the axis
  /// @brief top - chin (0 when there is no head region).
  Scalar height() const { return top - chin; }
};

/// @brief Per vertex, the weight of bone `head` less the largest weight of any other bone
///        (>= 0 where the head bone dominates). W is #V by #bones.
template <class Scalar, class DerivedW>
std::vector<Scalar> head_margin(const Eigen::MatrixBase<DerivedW>& W, Eigen::Index head) {
  std::vector<Scalar> m(static_cast<std::size_t>(W.rows()), Scalar(0));
  for (Eigen::Index i = 0; i < W.rows(); ++i) {
    Scalar other = 0;
    for (Eigen::Index b = 0; b < W.cols(); ++b)
      if (b != head) other = std::max(other, Scalar(W(i, b)));
    m[static_cast<std::size_t>(i)] = Scalar(W(i, head)) - other;
  }
  return m;
}

/// @brief The head's span along the unit vector `axis` (see the file comment). `margin` is per
///        vertex (head_margin); V may be a deformed copy of the mesh the margin was made on.
///        All zero when no triangle reaches the region.
template <class Scalar>
HeadSpan<Scalar> head_span(const Positions<Scalar>& V, const Triangles& F, const std::vector<Scalar>& margin,
                           const Vec3<Scalar>& axis) {
  struct Piece {
    double area, t0, t1;
  };
  std::vector<Piece> pieces;
  const Eigen::Vector3d ax = axis.template cast<double>();
  double lo = std::numeric_limits<double>::max(), hi = -lo;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    Eigen::Vector3d p[3];
    double g[3];
    int inside = 0;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Index v = F(f, k);
      if (v < 0 || v >= V.rows() || static_cast<std::size_t>(v) >= margin.size()) return {};
      p[k] = V.row(v).transpose().template cast<double>();
      g[k] = double(margin[static_cast<std::size_t>(v)]);
      inside += g[k] >= 0 ? 1 : 0;
    }
    if (inside == 0) continue;
    // the polygon {g >= 0} of the triangle: the triangle, a triangle or a quadrilateral
    Eigen::Vector3d poly[4];
    int n = 0;
    for (int k = 0; k < 3; ++k) {
      const int l = (k + 1) % 3;
      if (g[k] >= 0) poly[n++] = p[k];
      if ((g[k] >= 0) != (g[l] >= 0)) poly[n++] = p[k] + (g[k] / (g[k] - g[l])) * (p[l] - p[k]);
    }
    Piece q{0.0, std::numeric_limits<double>::max(), -std::numeric_limits<double>::max()};
    for (int k = 1; k + 1 < n; ++k) q.area += 0.5 * (poly[k] - poly[0]).cross(poly[k + 1] - poly[0]).norm();
    for (int k = 0; k < n; ++k) {
      q.t0 = std::min(q.t0, poly[k].dot(ax));
      q.t1 = std::max(q.t1, poly[k].dot(ax));
    }
    lo = std::min(lo, q.t0);
    hi = std::max(hi, q.t1);
    pieces.push_back(q);
  }
  if (!(hi > lo)) return {};
  constexpr int B = 40;
  std::array<double, B> dens{};
  const double w = (hi - lo) / B;
  for (const Piece& q : pieces) {  // each piece's area spread evenly over its range along the axis
    const double t0 = q.t0 - lo, t1 = q.t1 - lo;
    const int k0 = std::clamp(static_cast<int>(t0 / w), 0, B - 1), k1 = std::clamp(static_cast<int>(t1 / w), 0, B - 1);
    for (int k = k0; k <= k1; ++k) {
      const double s0 = std::max(t0, k * w), s1 = std::min(t1, (k + 1) * w);
      dens[static_cast<std::size_t>(k)] += k0 == k1 ? q.area : s1 > s0 ? q.area * (s1 - s0) / (t1 - t0) : 0.0;
    }
  }
  std::array<double, B> sorted = dens;
  std::nth_element(sorted.begin(), sorted.begin() + B / 2, sorted.end());
  const double thr = 0.25 * sorted[B / 2];
  double chin = 0;
  if (thr > 0 && dens[0] < thr) {
    int k = 1;
    while (k < B - 1 && dens[static_cast<std::size_t>(k)] < thr) ++k;
    const double d0 = dens[static_cast<std::size_t>(k - 1)], d1 = dens[static_cast<std::size_t>(k)];
    chin = (k - 1 + (d1 > d0 ? std::clamp((thr - d0) / (d1 - d0), 0.0, 1.0) : 0.0)) * w;
  }
  return {static_cast<Scalar>(hi), static_cast<Scalar>(lo + chin), static_cast<Scalar>(lo)};
}

}  // namespace chibi
