#pragma once
/// @file weights/heat.hpp
/// @brief Bone weights by heat equilibrium (Baran & Popovic 2007, "Automatic Rigging and Animation
/// of 3D Characters", Sec. 4), the w_j(v_i) of Shen et al. 2012, Sec. 3.3.1 (used by Eq. 4-12).
///
/// For every bone j, solve (-Delta + H) w_j = H p_j, Delta = M^-1 L the cotangent Laplacian with
/// mixed Voronoi areas (chibi/mesh/laplacian.hpp). Multiplied by M this is the symmetric system
///
///     (-L + M H) w_j = M H p_j,     H_ii = c / d(v_i)^2,
///
/// SPD when every connected component has a vertex with H_ii > 0. d(v_i) is the distance from v_i
/// to the nearest *visible* bone: the segment from v_i to its closest point on the bone does not
/// cross the surface (AABB tree, chibi/geometry/aabb.hpp; the triangles incident to v_i are ignored
/// and the segment start is moved slightly toward the bone). p_j(i) = 1 / t if bone j is one of
/// the t nearest visible bones (ties within a relative tie_tolerance), else 0. A vertex that sees
/// no bone has H_ii = 0. One factorization (sparse LDL^T), one solve with a #V by #bones
/// right-hand side; weights below min_weight are set to 0 and every row is normalised to sum 1.
///
/// **Decisions:**
/// - c = 1 against Meyer's area-normalised Laplacian, the paper's rule (a long cylinder of radius
///   r then gives w = 0.5 exp(-sqrt(c) x / r) across a joint; tested). Pinocchio's code weighs H
///   by the sum of the incident triangle areas, about 3 times the mixed area, so its balance
///   corresponds to heat_constant = 3 here (a little more locality).
/// - The nearest *visible* bone is searched beyond a hidden nearest bone (search_farther, the
///   default); Pinocchio's code only tests the nearest bone and gives H_ii = 0 when it is hidden.
///   On elephant.obj and armadillo.obj the two rules differ by at most 0.14 in any weight.
/// - A connected component none of whose vertices sees a bone would make the system singular (and
///   Eigen's simplicial Cholesky does not reliably report that). Such a component is detected
///   before factorizing; its vertices use the nearest bone ignoring visibility, with a warning.
/// - A vertex whose row is all zero after clamping takes its nearest bone, with a warning.
/// - Distances are floored at 1e-6 of the bounding-box diagonal (a vertex on a bone).
/// - Everything is computed in double precision, whatever Scalar is; W is rounded at the end.
/// Threads: the visibility tests and the solve (columns split) run on HeatWeightsOptions::threads
/// threads (0: chibi::thread_count(), see geometry/parallel.hpp); every vertex and column is computed independently, so
/// W does not depend on it. Units: heat_constant is dimensionless; distances and areas are in the mesh's units.

#include "chibi/geometry/aabb.hpp"
#include "chibi/geometry/parallel.hpp"
#include "chibi/geometry/segment.hpp"
#include "chibi/geometry/union_find.hpp"
#include "chibi/error.hpp"
#include "chibi/mesh/laplacian.hpp"
#include "chibi/mesh/traits.hpp"
#include "chibi/skeleton/skeleton.hpp"
#include "chibi/weights/bone_weights.hpp"
#include "chibi/weights/detail/heat.hpp"

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

namespace chibi {

/// @brief Bone weights of every vertex by heat equilibrium (see the file comment).
/// @tparam Scalar float or double (the computation itself is always in double)
/// @param[in] mesh the character: #V by 3 positions, #F by 3 triangles; may be open, have several
///            connected components, degenerate triangles and vertices in no triangle
/// @param[in] skeleton the embedded skeleton; only joint positions and parents are used
/// @param[in] options see HeatWeightsOptions
/// @return W (#V by #bones, column b = skeleton.bones()[b], rows in [0, 1] summing to 1), the
///         warnings of every fallback taken, and stats (counts, stage timings).
/// @throws chibi::InvalidInput (invalid_mesh) for an empty mesh, a non-finite coordinate or an
///         index out of range; (invalid_skeleton) for a skeleton without bones, a joint parent out
///         of range or a non-finite joint; (invalid_argument) for an option out of range.
/// @throws chibi::SolverError if the factorization fails or the solve produces non-finite values.
template <class Scalar>
BoneWeights<Scalar> heat_weights(const MeshData<Scalar>& mesh, const Skeleton<Scalar>& skeleton,
                                 const HeatWeightsOptions<Scalar>& options = {}) {
  static_assert(std::is_floating_point_v<Scalar>, "chibi::heat_weights: Scalar must be float or double");
  const char* fn = "heat_weights";
  detail::require_valid_options(options, fn);
  detail::require_valid_mesh(mesh.V, mesh.F, fn);
  if (mesh.V.rows() == 0) detail::fail(ErrorCode::invalid_mesh, fn, "the mesh has no vertices");
  const int nj = static_cast<int>(skeleton.joints.size());
  for (int j = 0; j < nj; ++j) {
    const auto& jt = skeleton.joints[static_cast<std::size_t>(j)];
    if (!jt.position.allFinite())
      detail::fail(ErrorCode::invalid_skeleton, fn, "joint ", j, " '", jt.name, "' has a non-finite position");
    if (jt.parent < -1 || jt.parent >= nj)
      detail::fail(ErrorCode::invalid_skeleton, fn, "joint ", j, " '", jt.name, "' has parent ", jt.parent,
                   " out of range (", nj, " joints)");
  }
  const auto bones = skeleton.bones();
  if (bones.empty()) detail::fail(ErrorCode::invalid_skeleton, fn, "the skeleton has no bone (", nj, " joints)");
  std::vector<Vec3<double>> A, B;
  A.reserve(bones.size());
  B.reserve(bones.size());
  for (const auto& b : bones) {
    A.push_back(skeleton.joints[static_cast<std::size_t>(b.parent)].position.template cast<double>());
    B.push_back(skeleton.joints[static_cast<std::size_t>(b.child)].position.template cast<double>());
  }
  HeatWeightsOptions<double> o;
  o.heat_constant = static_cast<double>(options.heat_constant);
  o.visibility = options.visibility;
  o.search_farther = options.search_farther;
  o.visibility_shrink = static_cast<double>(options.visibility_shrink);
  o.tie_tolerance = static_cast<double>(options.tie_tolerance);
  o.min_weight = static_cast<double>(options.min_weight);
  o.threads = options.threads;
  // coordinates beyond 2^64 would overflow the squared distances and the areas, below 2^-64 make
  // them underflow; the weights do not depend on the scale, so such a mesh is solved multiplied by
  // a power of two (exact)
  double big = mesh.V.size() ? static_cast<double>(mesh.V.cwiseAbs().maxCoeff()) : 0.0;
  for (std::size_t b = 0; b < A.size(); ++b)
    big = std::max({big, A[b].cwiseAbs().maxCoeff(), B[b].cwiseAbs().maxCoeff()});
  const bool extreme = big > std::ldexp(1.0, 64) || (big > 0 && big < std::ldexp(1.0, -64));
  const double scale = extreme ? std::ldexp(1.0, -std::ilogb(big)) : 1.0;
  for (std::size_t b = 0; b < A.size(); ++b) A[b] *= scale, B[b] *= scale;
  BoneWeights<double> r;
  if constexpr (std::is_same_v<Scalar, double>) {
    if (scale == 1) {
      r = detail::heat_weights_core(mesh.V, mesh.F, A, B, o);
    } else {
      const Positions<double> Vs = mesh.V * scale;
      r = detail::heat_weights_core(Vs, mesh.F, A, B, o);
    }
    return r;
  } else {
    const Positions<double> Vd = mesh.V.template cast<double>() * scale;
    r = detail::heat_weights_core(Vd, mesh.F, A, B, o);
    BoneWeights<Scalar> out;
    out.W = r.W.template cast<Scalar>();
    out.warnings = std::move(r.warnings);
    out.stats = r.stats;
    return out;
  }
}

/// @brief heat_weights of Eigen matrices V (#V by 3) and F (#F by 3), any layout.
/// @throws as heat_weights(mesh, skeleton, options), plus invalid_mesh if V or F is not #. by 3.
template <class DerivedV, class DerivedF>
BoneWeights<typename DerivedV::Scalar> heat_weights(const Eigen::MatrixBase<DerivedV>& V,
                                                    const Eigen::MatrixBase<DerivedF>& F,
                                                    const Skeleton<typename DerivedV::Scalar>& skeleton,
                                                    const HeatWeightsOptions<typename DerivedV::Scalar>& options = {}) {
  using Scalar = typename DerivedV::Scalar;
  static_assert(std::is_floating_point_v<Scalar>, "chibi::heat_weights: V must hold float or double");
  if (V.cols() != 3)
    detail::fail(ErrorCode::invalid_mesh, "heat_weights", "V has ", V.cols(), " columns (expected #V by 3)");
  if (F.cols() != 3)
    detail::fail(ErrorCode::invalid_mesh, "heat_weights", "F has ", F.cols(), " columns (expected #F by 3)");
  return heat_weights(detail::to_canonical<Scalar>(V, F), skeleton, options);
}

/// @brief Checks a user-provided weight matrix.
/// @param[in] W #V by #bones weights
/// @param[in] vertex_count expected #V
/// @param[in] bone_count expected #bones
/// @param[in] tolerance allowed deviation of a row sum from 1
/// @throws chibi::InvalidInput (invalid_argument) if W is not vertex_count by bone_count, or
///         naming the first bad row: a non-finite entry, a negative entry, a row sum off by more
///         than the tolerance.
template <class Derived>
void validate_weights(const Eigen::MatrixBase<Derived>& W, Eigen::Index vertex_count, Eigen::Index bone_count,
                      double tolerance = 1e-4) {
  const char* fn = "validate_weights";
  if (W.rows() != vertex_count || W.cols() != bone_count)
    detail::fail(ErrorCode::invalid_argument, fn, "weights are ", W.rows(), " by ", W.cols(),
                 " (expected #V by #bones = ", vertex_count, " by ", bone_count, ")");
  for (Eigen::Index i = 0; i < W.rows(); ++i) {
    double sum = 0;
    for (Eigen::Index j = 0; j < W.cols(); ++j) {
      const double w = static_cast<double>(W(i, j));
      if (!std::isfinite(w))
        detail::fail(ErrorCode::invalid_argument, fn, "weight of vertex ", i, " for bone ", j, " is not finite (", w,
                     ")");
      if (w < 0)
        detail::fail(ErrorCode::invalid_argument, fn, "weight of vertex ", i, " for bone ", j, " is negative (", w,
                     ")");
      sum += w;
    }
    if (!(std::abs(sum - 1) <= tolerance))
      detail::fail(ErrorCode::invalid_argument, fn, "weights of vertex ", i, " sum to ", sum, " (expected 1 within ",
                   tolerance, ")");
  }
}

/// @brief Makes every row of W a partition of unity: negative entries become 0, rows are divided
/// by their sum.
/// @param[in,out] W #V by #bones weights (a matrix, Map or block)
/// @throws chibi::InvalidInput (invalid_argument), with W unchanged, if an entry is not finite or
///         a row has no positive entry (naming the first such row).
template <class Derived>
void normalize_weights(Eigen::MatrixBase<Derived>& W) {
  using S = typename Derived::Scalar;
  const char* fn = "normalize_weights";
  for (Eigen::Index i = 0; i < W.rows(); ++i) {
    bool positive = false;
    for (Eigen::Index j = 0; j < W.cols(); ++j) {
      const S w = W(i, j);
      if (!std::isfinite(static_cast<double>(w)))
        detail::fail(ErrorCode::invalid_argument, fn, "weight of vertex ", i, " for bone ", j, " is not finite (", w,
                     ")");
      positive = positive || w > S(0);
    }
    if (!positive)
      detail::fail(ErrorCode::invalid_argument, fn, "vertex ", i, " has no positive weight (cannot normalise)");
  }
  for (Eigen::Index i = 0; i < W.rows(); ++i) {
    S sum = S(0);
    for (Eigen::Index j = 0; j < W.cols(); ++j) {
      if (W(i, j) < S(0)) W(i, j) = S(0);
      sum += W(i, j);
    }
    W.row(i) /= sum;
  }
}

}  // namespace chibi
