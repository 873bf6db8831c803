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
/// Scratch blocks of block_cg, kept by the caller between solves: fresh memory is slow to touch
/// (page faults cost about 2.5 ms per MB on the machines measured), so a slider re-uses them.
template <class Block>
struct BlockCgWorkspace {
  Block R, P, AP;
};

template <class Scalar, class Op, class Block>
BlockCgInfo block_cg(const Op& op, const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& diag, const Block& B, Block& X, Scalar tol,
                     int max_iter, BlockCgWorkspace<Block>& ws) {
  const Eigen::Index n = B.rows(), k = B.cols();
  if (k > 4 || X.rows() != n || X.cols() != k || diag.rows() != n)
    detail::fail(ErrorCode::invalid_argument, "block_cg", "expected n by k blocks with k <= 4 and a diagonal of n");
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> inv_diag = diag;
  for (Eigen::Index i = 0; i < n; ++i) inv_diag(i) = inv_diag(i) > Scalar(0) ? Scalar(1) / inv_diag(i) : Scalar(1);
  ws.R.resize(n, k);
  ws.P.resize(n, k);
  ws.AP.resize(n, k);
  Block& R = ws.R;
  Block& P = ws.P;
  Block& AP = ws.AP;
  // the vector updates are fused into two passes per iteration over the n by k blocks
  op(X, AP);
  R = B - AP;
  Scalar bnorm[4] = {0, 0, 0, 0}, thr[4] = {0, 0, 0, 0}, rz[4] = {0, 0, 0, 0};
  bool done[4] = {true, true, true, true};
  for (Eigen::Index j = 0; j < k; ++j) {
    bnorm[j] = B.col(j).norm();
    thr[j] = tol * std::max(bnorm[j], std::numeric_limits<Scalar>::min());
    done[j] = !(R.col(j).norm() > thr[j]);
  }
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < k; ++j) {
      P(i, j) = inv_diag(i) * R(i, j);
      rz[j] += R(i, j) * P(i, j);
    }
  auto active = [&] {
    for (Eigen::Index j = 0; j < k; ++j)
      if (!done[j]) return true;
    return false;
  };
  int it = 0;
  while (active() && it < max_iter) {
    ++it;
    op(P, AP);
    Scalar pap[4] = {0, 0, 0, 0};
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < k; ++j) pap[j] += P(i, j) * AP(i, j);
    Scalar alpha[4] = {0, 0, 0, 0};
    for (Eigen::Index j = 0; j < k; ++j) {
      if (done[j]) continue;
      if (!(pap[j] > Scalar(0))) { done[j] = true; continue; }  // breakdown: not SPD here
      alpha[j] = rz[j] / pap[j];
    }
    Scalar rr[4] = {0, 0, 0, 0}, rz_new[4] = {0, 0, 0, 0};
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < k; ++j) {
        X(i, j) += alpha[j] * P(i, j);
        const Scalar r = R(i, j) - alpha[j] * AP(i, j);
        R(i, j) = r;
        rr[j] += r * r;
        rz_new[j] += r * r * inv_diag(i);
      }
    Scalar beta[4] = {0, 0, 0, 0};
    for (Eigen::Index j = 0; j < k; ++j) {
      if (done[j]) continue;
      if (!(std::sqrt(rr[j]) > thr[j])) { done[j] = true; continue; }
      beta[j] = rz_new[j] / rz[j];
      rz[j] = rz_new[j];
    }
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < k; ++j) P(i, j) = done[j] ? Scalar(0) : inv_diag(i) * R(i, j) + beta[j] * P(i, j);
  }
  BlockCgInfo info;
  info.iterations = it;
  op(X, AP);
  for (Eigen::Index j = 0; j < k; ++j) {
    const Scalar b = std::max(bnorm[j], std::numeric_limits<Scalar>::min());
    info.max_residual = std::max(info.max_residual, static_cast<double>((B.col(j) - AP.col(j)).norm() / b));
  }
  info.converged = info.max_residual <= static_cast<double>(tol) * 10;
  return info;
}

}  // namespace chibi::detail
