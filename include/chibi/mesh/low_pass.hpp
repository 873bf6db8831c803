#pragma once
/// @file mesh/low_pass.hpp
/// @brief A resolution-independent low-pass of a surface's positions: the minimizer of
///
///     E(x) = integral |x - x0|^2 dA + sigma^4 integral rho |Delta x|^2 dA,
///
/// discretized with the cotangent Laplacian and the mixed Voronoi areas (mesh/laplacian.hpp):
/// (M + sigma^4 K diag(rho / M) K) x = M x0, K = -L the positive semi-definite cotangent matrix,
/// M the lumped mass. On an eigenfunction of the Laplace-Beltrami operator with wavenumber k
/// (wavelength 2 pi / k) the filter multiplies by 1 / (1 + rho (sigma k)^4): bumps of wavelength
/// 2 pi sigma lose half their height, finer ones nearly all of it, coarser ones almost nothing
/// (a fourth-order response: a tube of radius r shrinks by 1 / (1 + (sigma / r)^4), 6% at r = 2
/// sigma, where a second-order (heat) filter with the same half point shrinks it by 18%).
/// It is the discrete version of a continuous operator, so a mesh and its midpoint subdivision
/// give the same surface (to the discretization error); sigma is a length, so scaling the mesh and
/// sigma together scales the result. rho (per vertex, >= 0) lowers the smoothing locally, as the
/// painted importance of Eq. 9 of Shen et al. 2012 does for E_s: the effective length is
/// sigma rho^(1/4).
///
/// Solve: conjugate gradients preconditioned by two solves with the factored second-order
/// operator P = M + sigma^2 K_s (K_s: K with each edge scaled by the mean of sqrt(rho) at its
/// ends), P M^-1 P = M + 2 sigma^2 K_s + sigma^4 K_s M^-1 K_s, whose ratio to the system lies in
/// [1/2, 1] where rho is smooth: a handful of iterations, and one factorization of the one-ring
/// pattern, not of the two-ring one (measured on the 43k-vertex armadillo: the direct LDL^T of the
/// two-ring system took 400 ms).
///
/// No triangle turns over: the cotangent weights of slivers and obtuse triangles (negative
/// weights) can push a corner through the opposite edge, even where sigma is below the edge
/// length (measured: 0.6% of snoutx10k's faces). The corners of a triangle whose normal turned
/// have their moves halved, in rounds until none turns (after 12 rounds, they keep the input's
/// positions).

#include "chibi/error.hpp"
#include "chibi/mesh/laplacian.hpp"
#include "chibi/mesh/traits.hpp"

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <vector>

namespace chibi {

/// @brief What low_pass did.
struct LowPassReport {
  int iterations = 0;         ///< conjugate-gradient iterations (the largest over x, y, z)
  double residual = 0;        ///< the largest relative residual |b - A x| / |b| at the end
  int kept_from_turning = 0;  ///< rounds in which triangles that turned over had their corners' moves halved
};

namespace detail {

/// The vertices' lumped mass, floored at kMassFloor of the mean (a vertex in no triangle keeps its
/// position: its row of K is empty).
constexpr double kLowPassMassFloor = 1e-3;
constexpr double kLowPassTolerance = 1e-6;
constexpr int kLowPassMaxIterations = 200;
constexpr int kLowPassFlipRounds = 12;  // halvings of a turning triangle's corner moves; then the input

template <class Scalar>
Positions<Scalar> low_pass_core(const MeshData<Scalar>& mesh, Scalar sigma,
                                const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& rho, LowPassReport* report) {
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Sparse = Eigen::SparseMatrix<Scalar>;
  const Eigen::Index n = mesh.V.rows();
  const auto& V = mesh.V;
  const auto& F = mesh.F;
  // === Build K (positive semi-definite cotangent matrix), M, then P = M + sigma^2 K_s
  Vector M = mixed_voronoi_areas_core(V, F);
  // K = -L (mesh/laplacian.hpp), every diagonal entry present (a vertex in no face has none in L);
  // its diagonal, like P's, is set from the row sums below
  Sparse K = -cotangent_laplacian_core(V, F);
  for (Eigen::Index i = 0; i < n; ++i) K.coeffRef(i, i) += Scalar(0);
  K.makeCompressed();
  const Scalar floor = static_cast<Scalar>(kLowPassMassFloor) * (n > 0 ? M.sum() / Scalar(n) : Scalar(0));
  if (!(floor > Scalar(0))) return V;  // no area at all: nothing to filter
  M = M.cwiseMax(floor);
  const Scalar s2 = sigma * sigma, s4 = s2 * s2;
  const Vector root = rho.size() ? Vector(rho.cwiseSqrt()) : Vector::Ones(n);
  Sparse P = K;  // same pattern: K_s's off-diagonals, then both diagonals from the row sums
  for (Eigen::Index j = 0; j < n; ++j) {
    Scalar k_sum = 0, p_sum = 0;
    typename Sparse::InnerIterator kd(K, j), pd(P, j);
    for (typename Sparse::InnerIterator kit(K, j), pit(P, j); kit; ++kit, ++pit) {
      if (kit.row() == j) continue;
      k_sum -= kit.value();
      pit.valueRef() = s2 * kit.value() * (root(kit.row()) + root(j)) / Scalar(2);
      p_sum -= pit.value();
    }
    for (; kd; ++kd, ++pd)
      if (kd.row() == j) {
        kd.valueRef() = k_sum;
        pd.valueRef() = p_sum + M(j);
      }
  }
  const Vector weight = (rho.size() ? rho : Vector::Ones(n)).cwiseQuotient(M) * s4;  // sigma^4 rho / M

  // === Factor the preconditioner P = M + sigma^2 K_s (one-ring pattern)
  Eigen::SimplicialLDLT<Sparse> ldlt(P);
  if (ldlt.info() != Eigen::Success)
    fail(ErrorCode::solver_failure, "low_pass", "the factorization of M + sigma^2 K failed (", n, " vertices)");
  using Block3 = Eigen::Matrix<Scalar, Eigen::Dynamic, 3>;
  auto apply_A = [&](const Block3& x) -> Block3 {  // (M + sigma^4 K diag(rho / M) K) x
    Block3 y = K * x;
    y = K * Block3(weight.asDiagonal() * y);
    return y + M.asDiagonal() * x;
  };
  auto precondition = [&](const Block3& r) -> Block3 {  // (P M^-1 P)^-1 r = P^-1 M P^-1 r
    Block3 z = ldlt.solve(r);
    return ldlt.solve(Block3(M.asDiagonal() * z));
  };

  // === Conjugate gradients, x, y and z together (one solve of three right-hand sides is cheaper
  // than three), from the result of the preconditioner alone (the second-order filter applied twice)
  using Block = Eigen::Matrix<Scalar, Eigen::Dynamic, 3>;
  using Row = Eigen::Matrix<Scalar, 1, 3>;
  const Block B = M.asDiagonal() * V;
  Block X = precondition(B);
  Block R = B - apply_A(X);
  Block Z = precondition(R);
  Block Pd = Z;
  Row rz = R.cwiseProduct(Z).colwise().sum();
  const Row bnorm = B.colwise().norm();
  auto converged = [&]() {
    for (int d = 0; d < 3; ++d)
      if (R.col(d).norm() > static_cast<Scalar>(kLowPassTolerance) * bnorm(d)) return false;
    return true;
  };
  LowPassReport rep;
  while (rep.iterations < kLowPassMaxIterations && !converged()) {
    const Block AP = apply_A(Pd);
    const Row pap = Pd.cwiseProduct(AP).colwise().sum();
    Row alpha;
    for (int d = 0; d < 3; ++d) alpha(d) = pap(d) > Scalar(0) ? rz(d) / pap(d) : Scalar(0);
    X += Pd * alpha.asDiagonal();
    R -= AP * alpha.asDiagonal();
    Z = precondition(R);
    const Row rz_next = R.cwiseProduct(Z).colwise().sum();
    Row beta;
    for (int d = 0; d < 3; ++d) beta(d) = rz(d) > Scalar(0) ? rz_next(d) / rz(d) : Scalar(0);
    Pd = Z + Pd * beta.asDiagonal();
    rz = rz_next;
    ++rep.iterations;
  }
  for (int d = 0; d < 3; ++d)
    rep.residual = std::max(rep.residual, bnorm(d) > 0 ? static_cast<double>(R.col(d).norm() / bnorm(d)) : 0.0);
  if (!X.allFinite())
    fail(ErrorCode::solver_failure, "low_pass", "the filtered positions are not finite (", n, " vertices)");

  // === No triangle turns over: the corners of one that would move half as far, until none does
  Positions<Scalar> out(X);
  auto normal = [&F](const Positions<Scalar>& P, Eigen::Index f) {
    const Vec3<Scalar> a = P.row(F(f, 0)).transpose();
    return Vec3<Scalar>((P.row(F(f, 1)).transpose() - a).cross(P.row(F(f, 2)).transpose() - a));
  };
  std::vector<char> halve(static_cast<std::size_t>(n));
  for (int round = 0; round <= kLowPassFlipRounds; ++round) {
    std::fill(halve.begin(), halve.end(), 0);
    bool any = false;
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const Vec3<Scalar> n0 = normal(V, f);
      if (!(n0.squaredNorm() > Scalar(0)) || n0.dot(normal(out, f)) > Scalar(0)) continue;
      for (int k = 0; k < 3; ++k) halve[static_cast<std::size_t>(F(f, k))] = 1;
      any = true;
    }
    if (!any) break;
    ++rep.kept_from_turning;
    for (Eigen::Index i = 0; i < n; ++i)
      if (halve[static_cast<std::size_t>(i)])
        out.row(i) = round == kLowPassFlipRounds ? V.row(i) : Eigen::Matrix<Scalar, 1, 3>((out.row(i) + V.row(i)) / 2);
  }
  if (report) *report = rep;
  return out;
}

}  // namespace detail

/// @brief The low-passed positions of a surface (see the file comment).
/// @param[in] mesh the surface (#V by 3 positions, #F by 3 triangles)
/// @param[in] sigma the length (in the mesh's units) of the details removed: wavelength 2 pi sigma
///            keeps half its amplitude; 0 returns the positions unchanged
/// @param[in] rho empty (1 everywhere) or #V values >= 0 that scale the smoothing per vertex
/// @param[out] report optional: iterations and the final residual
/// @return #V by 3 positions, same connectivity
/// @throws chibi::InvalidInput (invalid_mesh) for an invalid mesh, (invalid_argument) for sigma
///         not finite or < 0, or rho of the wrong size or with a value not finite or < 0;
///         chibi::SolverError if the factorization fails or the result is not finite.
template <class Scalar>
Positions<Scalar> low_pass(const MeshData<Scalar>& mesh, Scalar sigma,
                           const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& rho = {}, LowPassReport* report = nullptr) {
  static_assert(std::is_floating_point_v<Scalar>, "chibi::low_pass: the positions must be float or double");
  const char* fn = "low_pass";
  detail::require_valid_mesh(mesh.V, mesh.F, fn);
  if (!std::isfinite(sigma) || sigma < Scalar(0))
    detail::fail(ErrorCode::invalid_argument, fn, "sigma must be a finite length >= 0 (got ", sigma, ")");
  if (rho.size() && rho.size() != mesh.V.rows())
    detail::fail(ErrorCode::invalid_argument, fn, "rho has ", rho.size(), " values but the mesh has ", mesh.V.rows(),
                 " vertices");
  for (Eigen::Index i = 0; i < rho.size(); ++i)
    if (!std::isfinite(rho(i)) || rho(i) < Scalar(0))
      detail::fail(ErrorCode::invalid_argument, fn, "rho at vertex ", i, " must be a number >= 0 (got ", rho(i), ")");
  if (report) *report = LowPassReport{};
  if (sigma == Scalar(0) || mesh.V.rows() == 0) return mesh.V;
  return detail::low_pass_core(mesh, sigma, rho, report);
}

}  // namespace chibi
