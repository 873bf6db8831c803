#pragma once
/// @file detail/block_cg.hpp
/// @brief Jacobi-preconditioned conjugate gradients for k right-hand sides at once (k independent
/// recurrences sharing one pass over the sparse matrix per iteration), with the matrix-product
/// split over two threads for large systems. Not API: used by EnergySystem's iterative solver.
///
/// The normal matrix of Eq. 13 is diag(>= w_p) + w_s L^T diag(rho) L with L the umbrella
/// operator, whose spectrum lies in [w_p, w_p + 4 w_s max(rho)]: it is well conditioned, so Jacobi
/// CG converges in a few dozen iterations, and a warm start from the previous solution (a slider)
/// in fewer.

#include "chibi/error.hpp"

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <thread>
#include <vector>

namespace chibi::detail {

/// Y = A X for a row-major sparse A (n by n) and dense X (n by k), rows split over `threads`.
template <class Scalar, class DenseX, class DenseY>
void spmm_rows(const Eigen::SparseMatrix<Scalar, Eigen::RowMajor>& A, const DenseX& X, DenseY& Y, int threads) {
  const Eigen::Index n = A.rows(), k = X.cols();
  const auto* outer = A.outerIndexPtr();
  const auto* inner = A.innerIndexPtr();
  const Scalar* val = A.valuePtr();
  auto work = [&](Eigen::Index r0, Eigen::Index r1) {
    for (Eigen::Index r = r0; r < r1; ++r) {
      Scalar acc[4] = {0, 0, 0, 0};
      if (k <= 4) {
        for (auto p = outer[r]; p < outer[r + 1]; ++p) {
          const Scalar v = val[p];
          const auto c = inner[p];
          for (Eigen::Index j = 0; j < k; ++j) acc[j] += v * X(c, j);
        }
        for (Eigen::Index j = 0; j < k; ++j) Y(r, j) = acc[j];
      } else {
        Y.row(r).setZero();
        for (auto p = outer[r]; p < outer[r + 1]; ++p) Y.row(r) += val[p] * X.row(inner[p]);
      }
    }
  };
  if (threads <= 1 || n < 20000) {
    work(0, n);
    return;
  }
  // split by non-zeros, not rows, so both halves cost the same
  const auto half = A.nonZeros() / 2;
  const Eigen::Index mid = static_cast<Eigen::Index>(std::lower_bound(outer, outer + n, half) - outer);
  std::thread t([&] { work(mid, n); });
  work(0, mid);
  t.join();
}

/// Result of block_cg.
struct BlockCgInfo {
  int iterations = 0;       ///< the most iterations any column took
  double max_residual = 0;  ///< largest relative residual at the end
  bool converged = false;
};

/// Solves A X = B (A SPD, given as the product op(P, AP): AP = A P; B and X n by k, k <= 4,
/// row-major) by Jacobi-preconditioned CG per column, starting from X (warm start; zeros for a
/// cold start). Each column stops when |r| <= tol |b|; all stop after max_iter iterations.
/// @param diag the diagonal of A (for the preconditioner)
template <class Scalar, class Op, class Block>
BlockCgInfo block_cg(const Op& op, const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& diag, const Block& B, Block& X, Scalar tol,
                     int max_iter) {
  const Eigen::Index n = B.rows(), k = B.cols();
  if (k > 4 || X.rows() != n || X.cols() != k || diag.rows() != n)
    detail::fail(ErrorCode::invalid_argument, "block_cg", "expected n by k blocks with k <= 4 and a diagonal of n");
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> inv_diag = diag;
  for (Eigen::Index i = 0; i < n; ++i) inv_diag(i) = inv_diag(i) > Scalar(0) ? Scalar(1) / inv_diag(i) : Scalar(1);
  using Row = Eigen::Array<Scalar, 1, Eigen::Dynamic>;
  Block R(n, k), P(n, k), AP(n, k);
  op(X, AP);
  R = B - AP;
  const Row bnorm = B.colwise().norm().array();
  Row thr = tol * bnorm.max(std::numeric_limits<Scalar>::min());
  Eigen::Array<bool, 1, Eigen::Dynamic> done = R.colwise().norm().array() <= thr;
  P = inv_diag.asDiagonal() * R;
  Row rz = R.cwiseProduct(P).colwise().sum().array();
  int it = 0;
  while (!done.all() && it < max_iter) {
    ++it;
    op(P, AP);
    const Row pap = P.cwiseProduct(AP).colwise().sum().array();
    Row alpha = Row::Zero(k);
    for (Eigen::Index j = 0; j < k; ++j) {
      if (done(j)) continue;
      if (!(pap(j) > Scalar(0))) { done(j) = true; continue; }  // breakdown: not SPD here
      alpha(j) = rz(j) / pap(j);
    }
    X.noalias() += P * alpha.matrix().asDiagonal();
    R.noalias() -= AP * alpha.matrix().asDiagonal();
    const Row rr = R.colwise().squaredNorm().array();
    const Row rz_new = (inv_diag.asDiagonal() * R.cwiseProduct(R)).colwise().sum().array();
    Row beta = Row::Zero(k);
    for (Eigen::Index j = 0; j < k; ++j) {
      if (done(j)) continue;
      if (std::sqrt(rr(j)) <= thr(j)) { done(j) = true; continue; }
      beta(j) = rz_new(j) / rz(j);
      rz(j) = rz_new(j);
    }
    Row keep = (!done).template cast<Scalar>();
    P = (inv_diag.asDiagonal() * R) * keep.matrix().asDiagonal() + P * (beta * keep).matrix().asDiagonal();
  }
  BlockCgInfo info;
  info.iterations = it;
  op(X, AP);
  for (Eigen::Index j = 0; j < k; ++j) {
    const Scalar b = std::max(bnorm(j), std::numeric_limits<Scalar>::min());
    info.max_residual = std::max(info.max_residual, static_cast<double>((B.col(j) - AP.col(j)).norm() / b));
  }
  info.converged = info.max_residual <= static_cast<double>(tol) * 10;
  return info;
}

}  // namespace chibi::detail
