#pragma once
/// @file mesh/laplacian.hpp
/// @brief Cotangent Laplacian and mixed Voronoi areas (Meyer, Desbrun, Schroder, Barr 2003,
/// "Discrete Differential-Geometry Operators for Triangulated 2-Manifolds", Eq. 8 and Fig. 4),
/// the Delta of the heat weights (Baran & Popovic 2007, Sec. 4; Shen et al. 2012, Sec. 3.3.1), and
/// the uniform one-ring adjacency of the smoothing energy E_s (Eq. 9 of Shen et al. 2012).
///
/// Conventions (as libigl's cotmatrix / massmatrix(MASSMATRIX_TYPE_VORONOI)):
/// - L is symmetric, L_ij = (cot a_ij + cot b_ij) / 2 for an edge ij (a_ij, b_ij the angles
///   opposite the edge; one of them on a boundary edge), L_ii = -sum_j L_ij, so L * 1 = 0 and L is
///   negative semi-definite. The area-normalised Laplace-Beltrami operator is M^-1 L with
///   M = diag(mixed_voronoi_areas(V, F)); on a smooth surface M^-1 L x ~ -2 H n (mean curvature normal).
/// - Degenerate triangles: every cotangent of a triangle is divided by 2 A' with
///   A' = max(A, 2.5e-6 (l0^2 + l1^2 + l2^2)), one common floor per triangle. This bounds
///   |cot| <= 1e5 and keeps each triangle's contribution negative semi-definite (the identity
///   cot0 cot1 + cot1 cot2 + cot2 cot0 = (A / A')^2 >= 0 still holds), so -L stays PSD and no
///   zero-area triangle produces inf or NaN. Triangles with a repeated vertex index or three
///   coincident corners contribute nothing.
/// Units: L is dimensionless, the areas are in the mesh's units squared.

#include "chibi/error.hpp"
#include "chibi/mesh/topology.hpp"
#include "chibi/mesh/traits.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <vector>

namespace chibi {
namespace detail {

/// Relative area floor of a triangle (see the file comment): |cot| <= 1 / (4 * kCotAreaFloor) = 1e5.
constexpr double kCotAreaFloor = 2.5e-6;

/// @brief Throws InvalidInput naming the first bad element unless (V, F) is a usable mesh:
/// 3 columns each, finite positions, indices in [0, #V).
template <class DerivedV, class DerivedF>
void require_valid_mesh(const Eigen::MatrixBase<DerivedV>& V, const Eigen::MatrixBase<DerivedF>& F, const char* fn) {
  if (V.cols() != 3) fail(ErrorCode::invalid_mesh, fn, "V has ", V.cols(), " columns (expected #V by 3)");
  if (F.cols() != 3) fail(ErrorCode::invalid_mesh, fn, "F has ", F.cols(), " columns (expected #F by 3)");
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(static_cast<double>(V(i, k))))
        fail(ErrorCode::invalid_mesh, fn, "vertex ", i, " has a non-finite coordinate (", V(i, k), ")");
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const auto x = F(f, k);
      if (x < 0 || static_cast<Eigen::Index>(x) >= V.rows())
        fail(ErrorCode::invalid_mesh, fn, "face ", f, " corner ", k, " references vertex ", x, " but the mesh has ",
             V.rows(), " vertices");
    }
}

/// @brief Copies any Eigen V, F into the canonical form (no validation).
template <class Scalar, class DerivedV, class DerivedF>
MeshData<Scalar> to_canonical(const Eigen::MatrixBase<DerivedV>& V, const Eigen::MatrixBase<DerivedF>& F) {
  MeshData<Scalar> m;
  m.V = V.template cast<Scalar>();
  m.F = F.template cast<int>();
  return m;
}

/// @brief Half cotangents of one triangle: c[k] = cot(angle at corner k) / 2, the weight of the
/// edge opposite corner k, with the area floor of the file comment; all 0 for a triangle without
/// extent. (Repeated indices are the caller's business: such faces are skipped.)
/// @return the triangle's area (unfloored)
template <class Scalar>
Scalar face_half_cotangents(const Vec3<Scalar>& p0, const Vec3<Scalar>& p1, const Vec3<Scalar>& p2, Scalar c[3]) {
  const Vec3<Scalar> e01 = p1 - p0, e02 = p2 - p0, e12 = p2 - p1;
  const Scalar l2sum = e01.squaredNorm() + e02.squaredNorm() + e12.squaredNorm();
  const Scalar area = Scalar(0.5) * e01.cross(e02).norm();
  const Scalar floored = std::max(area, static_cast<Scalar>(kCotAreaFloor) * l2sum);
  if (!(floored > Scalar(0))) {
    c[0] = c[1] = c[2] = Scalar(0);
    return area;
  }
  // cot at corner k = dot / (2 A'); half of it = dot / (4 A')
  const Scalar s = Scalar(1) / (Scalar(4) * floored);
  c[0] = e01.dot(e02) * s;
  c[1] = -e01.dot(e12) * s;
  c[2] = e02.dot(e12) * s;
  return area;
}

/// @brief Mixed Voronoi areas of one triangle's corners (Meyer et al. 2003, Fig. 4), added to a[k].
template <class Scalar>
void face_mixed_areas(const Vec3<Scalar>& p0, const Vec3<Scalar>& p1, const Vec3<Scalar>& p2, Scalar a[3]) {
  const Vec3<Scalar>* p[3] = {&p0, &p1, &p2};
  Scalar l2[3], dot[3];  // l2[k]: squared length of the edge opposite corner k
  for (int k = 0; k < 3; ++k) {
    const Vec3<Scalar>& pk = *p[k];
    const Vec3<Scalar>& pj = *p[(k + 1) % 3];
    const Vec3<Scalar>& pl = *p[(k + 2) % 3];
    l2[k] = (pl - pj).squaredNorm();
    dot[k] = (pj - pk).dot(pl - pk);
  }
  const Scalar area = Scalar(0.5) * (p1 - p0).cross(p2 - p0).norm();
  if (!(area > static_cast<Scalar>(kCotAreaFloor) * (l2[0] + l2[1] + l2[2]))) {
    // (near) degenerate: no reliable angles; split the (tiny) area equally
    for (int k = 0; k < 3; ++k) a[k] += area / Scalar(3);
    return;
  }
  int obtuse = -1;
  for (int k = 0; k < 3; ++k)
    if (dot[k] < Scalar(0)) obtuse = k;
  if (obtuse >= 0) {
    for (int k = 0; k < 3; ++k) a[k] += k == obtuse ? area / Scalar(2) : area / Scalar(4);
    return;
  }
  // Voronoi region: (1/8) sum over the two incident edges of |e|^2 cot(opposite angle),
  // cot = dot / (2 area); edge k-j is opposite corner l, edge k-l opposite corner j
  const Scalar s = Scalar(1) / (Scalar(16) * area);
  for (int k = 0; k < 3; ++k) {
    const int j = (k + 1) % 3, l = (k + 2) % 3;
    a[k] += (l2[l] * dot[l] + l2[j] * dot[j]) * s;
  }
}

/// @brief Core of cotangent_laplacian on the canonical form.
template <class Scalar>
Eigen::SparseMatrix<Scalar> cotangent_laplacian_core(const Positions<Scalar>& V, const Triangles& F) {
  std::vector<Eigen::Triplet<Scalar>> trip;
  trip.reserve(static_cast<std::size_t>(F.rows()) * 12);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int idx[3] = {F(f, 0), F(f, 1), F(f, 2)};
    if (idx[0] == idx[1] || idx[1] == idx[2] || idx[2] == idx[0]) continue;
    Scalar c[3];
    face_half_cotangents<Scalar>(V.row(idx[0]).transpose(), V.row(idx[1]).transpose(), V.row(idx[2]).transpose(), c);
    for (int k = 0; k < 3; ++k) {
      const Scalar w = c[k];
      if (w == Scalar(0)) continue;
      const int a = idx[(k + 1) % 3], b = idx[(k + 2) % 3];
      trip.emplace_back(a, b, w);
      trip.emplace_back(b, a, w);
      trip.emplace_back(a, a, -w);
      trip.emplace_back(b, b, -w);
    }
  }
  Eigen::SparseMatrix<Scalar> L(V.rows(), V.rows());
  L.setFromTriplets(trip.begin(), trip.end());
  return L;
}

/// @brief Core of mixed_voronoi_areas on the canonical form.
template <class Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, 1> mixed_voronoi_areas_core(const Positions<Scalar>& V, const Triangles& F) {
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> A = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>::Zero(V.rows());
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int idx[3] = {F(f, 0), F(f, 1), F(f, 2)};
    if (idx[0] == idx[1] || idx[1] == idx[2] || idx[2] == idx[0]) continue;
    Scalar a[3] = {Scalar(0), Scalar(0), Scalar(0)};
    face_mixed_areas<Scalar>(V.row(idx[0]).transpose(), V.row(idx[1]).transpose(), V.row(idx[2]).transpose(), a);
    for (int k = 0; k < 3; ++k) A(idx[k]) += a[k];
  }
  return A;
}

}  // namespace detail

/// @brief The cotangent Laplacian of a triangle mesh (Meyer et al. 2003, Eq. 8, without the area).
/// @tparam DerivedV Eigen type of V (float or double scalar)
/// @param[in] V #V by 3 vertex positions
/// @param[in] F #F by 3 triangle indices into V
/// @return #V by #V symmetric sparse matrix: L_ij = (cot a_ij + cot b_ij) / 2 for every edge ij,
///         L_ii = -sum_j L_ij (negative semi-definite, L * 1 = 0; see the file comment for
///         degenerate triangles). Vertices in no triangle have empty rows.
/// @throws chibi::InvalidInput (invalid_mesh) if V or F do not have 3 columns, a coordinate is not
///         finite or an index is out of range (naming the face and corner).
template <class DerivedV, class DerivedF>
Eigen::SparseMatrix<typename DerivedV::Scalar> cotangent_laplacian(const Eigen::MatrixBase<DerivedV>& V,
                                                                   const Eigen::MatrixBase<DerivedF>& F) {
  using Scalar = typename DerivedV::Scalar;
  static_assert(std::is_floating_point_v<Scalar>, "chibi::cotangent_laplacian: V must hold float or double");
  detail::require_valid_mesh(V, F, "cotangent_laplacian");
  const auto m = detail::to_canonical<Scalar>(V, F);
  return detail::cotangent_laplacian_core(m.V, m.F);
}

/// @brief cotangent_laplacian of a MeshData.
template <class Scalar>
Eigen::SparseMatrix<Scalar> cotangent_laplacian(const MeshData<Scalar>& mesh) {
  detail::require_valid_mesh(mesh.V, mesh.F, "cotangent_laplacian");
  return detail::cotangent_laplacian_core(mesh.V, mesh.F);
}

/// @brief Mixed Voronoi area of every vertex (Meyer et al. 2003, Fig. 4): the Voronoi region of
/// the vertex in each non-obtuse triangle, else half (obtuse corner) or a quarter of the triangle.
/// @param[in] V #V by 3 vertex positions
/// @param[in] F #F by 3 triangle indices into V
/// @return #V vector; sums to the surface area. Near-degenerate triangles (see the file comment)
///         split their area in thirds; vertices in no triangle get 0.
/// @throws chibi::InvalidInput (invalid_mesh) as cotangent_laplacian.
template <class DerivedV, class DerivedF>
Eigen::Matrix<typename DerivedV::Scalar, Eigen::Dynamic, 1> mixed_voronoi_areas(const Eigen::MatrixBase<DerivedV>& V,
                                                                                const Eigen::MatrixBase<DerivedF>& F) {
  using Scalar = typename DerivedV::Scalar;
  static_assert(std::is_floating_point_v<Scalar>, "chibi::mixed_voronoi_areas: V must hold float or double");
  detail::require_valid_mesh(V, F, "mixed_voronoi_areas");
  const auto m = detail::to_canonical<Scalar>(V, F);
  return detail::mixed_voronoi_areas_core(m.V, m.F);
}

/// @brief mixed_voronoi_areas of a MeshData.
template <class Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, 1> mixed_voronoi_areas(const MeshData<Scalar>& mesh) {
  detail::require_valid_mesh(mesh.V, mesh.F, "mixed_voronoi_areas");
  return detail::mixed_voronoi_areas_core(mesh.V, mesh.F);
}

/// @brief The one-ring neighbours of every vertex (for the uniform Laplacian of Eq. 9).
/// @param[in] F #F by 3 triangle indices
/// @param[in] vertex_count #V (vertices in no triangle get an empty list)
/// @return #V lists, each sorted ascending without duplicates and without the vertex itself.
/// @throws chibi::InvalidInput (invalid_mesh) if F does not have 3 columns or an index is outside
///         [0, vertex_count); (invalid_argument) if vertex_count < 0.
template <class DerivedF>
std::vector<std::vector<int>> uniform_adjacency(const Eigen::MatrixBase<DerivedF>& F, Eigen::Index vertex_count) {
  const char* fn = "uniform_adjacency";
  if (vertex_count < 0) detail::fail(ErrorCode::invalid_argument, fn, "vertex count ", vertex_count, " is negative");
  if (F.cols() != 3) detail::fail(ErrorCode::invalid_mesh, fn, "F has ", F.cols(), " columns (expected #F by 3)");
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const auto x = F(f, k);
      if (x < 0 || static_cast<Eigen::Index>(x) >= vertex_count)
        detail::fail(ErrorCode::invalid_mesh, fn, "face ", f, " corner ", k, " references vertex ", x,
                     " but the mesh has ", vertex_count, " vertices");
    }
  return vertex_adjacency(Triangles(F.template cast<int>()), static_cast<std::size_t>(vertex_count));
}

}  // namespace chibi
