#pragma once
/// @file solver/block_cg.hpp
/// @brief Jacobi-preconditioned conjugate gradients for k right-hand sides at once (k independent
/// recurrences sharing one pass over the operator per iteration). EnergySystem's
/// iterative solver uses it for systems with user terms; the plain Eq. 13 system goes through the
/// fused two-thread solver of solver/one_ring_cg.hpp.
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
#include <limits>
#include <vector>

namespace chibi::solver {

/// Y += A X for a row-major sparse A (n by n) and dense row-major X, Y (n by k, k <= 4).
template <class Scalar, class DenseX, class DenseY>
void spmm_rows_add(const Eigen::SparseMatrix<Scalar, Eigen::RowMajor>& A, const DenseX& X, DenseY& Y) {
  const Eigen::Index n = A.rows(), k = X.cols();
  const auto* outer = A.outerIndexPtr();
  const auto* inner = A.innerIndexPtr();
  const Scalar* val = A.valuePtr();
  for (Eigen::Index r = 0; r < n; ++r) {
    Scalar acc[4] = {0, 0, 0, 0};
    for (auto p = outer[r]; p < outer[r + 1]; ++p)
      for (Eigen::Index j = 0; j < k; ++j) acc[j] += val[p] * X(inner[p], j);
    for (Eigen::Index j = 0; j < k; ++j) Y(r, j) += acc[j];
  }
}

/// Result of block_cg.
struct BlockCgInfo {
  int iterations = 0;       ///< the most iterations any column took
  double max_residual = 0;  ///< largest relative residual at the end
  bool converged = false;
};

/// Scratch blocks of block_cg, kept by the caller between solves: fresh memory is slow to touch
/// (page faults; README "Speed"), so a slider re-uses them.
template <class Block>
struct BlockCgWorkspace {
  Block R, P, AP;
  Eigen::Matrix<typename Block::Scalar, Eigen::Dynamic, 1> inv_diag;
};

/// Solves A X = B (A SPD, given as the product op(P, AP): AP = A P; B and X n by K, row-major
/// with K = 3 columns fixed at compile time, as Positions) by Jacobi-preconditioned CG per column,
/// starting from X (warm start; zeros for a cold start). Each column stops when |r| <= tol |b|;
/// all stop after max_iter iterations. The vector updates run over the contiguous n*K arrays in
/// two fused passes per iteration.
/// @param diag the diagonal of A (for the preconditioner)
template <class Scalar, class Op, class Block>
BlockCgInfo block_cg(const Op& op, const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& diag, const Block& B, Block& X,
                     Scalar tol, int max_iter, BlockCgWorkspace<Block>& ws) {
  static_assert(Block::IsRowMajor && Block::ColsAtCompileTime != Eigen::Dynamic && Block::ColsAtCompileTime <= 4,
                "block_cg works on row-major blocks with a fixed number (<= 4) of columns, such as chibi::Positions");
  constexpr int k = Block::ColsAtCompileTime;
  const Eigen::Index n = B.rows();
  if (X.rows() != n || diag.rows() != n)
    detail::fail(ErrorCode::invalid_argument, "block_cg", "expected n by ", k, " blocks and a diagonal of n (got ",
                 X.rows(), " and ", diag.rows(), ")");
  auto& inv_diag = ws.inv_diag;
  inv_diag.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) inv_diag(i) = diag(i) > Scalar(0) ? Scalar(1) / diag(i) : Scalar(1);
  ws.R.resize(n, k);
  ws.P.resize(n, k);
  ws.AP.resize(n, k);
  Scalar* x = X.data();
  Scalar* r = ws.R.data();
  Scalar* p = ws.P.data();
  Scalar* ap = ws.AP.data();
  const Scalar* b = B.data();
  const Scalar* m = inv_diag.data();
  op(X, ws.AP);
  Scalar bnorm[k], thr[k], rz[k], rr0[k];
  bool done[k];
  for (int j = 0; j < k; ++j) bnorm[j] = rz[j] = rr0[j] = Scalar(0);
  for (Eigen::Index i = 0; i < n; ++i)
    for (int j = 0; j < k; ++j) {
      const Eigen::Index q = i * k + j;
      const Scalar ri = b[q] - ap[q];
      r[q] = ri;
      p[q] = m[i] * ri;
      rz[j] += ri * p[q];
      rr0[j] += ri * ri;
      bnorm[j] += b[q] * b[q];
    }
  for (int j = 0; j < k; ++j) {
    bnorm[j] = std::sqrt(bnorm[j]);
    thr[j] = tol * std::max(bnorm[j], std::numeric_limits<Scalar>::min());
    done[j] = !(std::sqrt(rr0[j]) > thr[j]);
  }
  auto active = [&] {
    for (int j = 0; j < k; ++j)
      if (!done[j]) return true;
    return false;
  };
  int it = 0;
  while (active() && it < max_iter) {
    ++it;
    op(ws.P, ws.AP);
    Scalar pap[k];
    for (int j = 0; j < k; ++j) pap[j] = Scalar(0);
    for (Eigen::Index i = 0; i < n; ++i)
      for (int j = 0; j < k; ++j) pap[j] += p[i * k + j] * ap[i * k + j];
    Scalar alpha[k];
    for (int j = 0; j < k; ++j) {
      alpha[j] = Scalar(0);
      if (done[j]) continue;
      if (!(pap[j] > Scalar(0))) {
        done[j] = true;
        continue;
      }  // breakdown: not SPD here
      alpha[j] = rz[j] / pap[j];
    }
    Scalar rr[k], rz_new[k];
    for (int j = 0; j < k; ++j) rr[j] = rz_new[j] = Scalar(0);
    for (Eigen::Index i = 0; i < n; ++i)
      for (int j = 0; j < k; ++j) {
        const Eigen::Index q = i * k + j;
        x[q] += alpha[j] * p[q];
        const Scalar ri = r[q] - alpha[j] * ap[q];
        r[q] = ri;
        rr[j] += ri * ri;
        rz_new[j] += ri * ri * m[i];
      }
    Scalar beta[k];
    for (int j = 0; j < k; ++j) {
      beta[j] = Scalar(0);
      if (done[j]) continue;
      if (!(std::sqrt(rr[j]) > thr[j])) {
        done[j] = true;
        continue;
      }
      beta[j] = rz_new[j] / rz[j];
      rz[j] = rz_new[j];
    }
    Scalar keep[k];
    for (int j = 0; j < k; ++j) keep[j] = done[j] ? Scalar(0) : Scalar(1);
    for (Eigen::Index i = 0; i < n; ++i)
      for (int j = 0; j < k; ++j) {
        const Eigen::Index q = i * k + j;
        p[q] = keep[j] * (m[i] * r[q] + beta[j] * p[q]);
      }
  }
  BlockCgInfo info;
  info.iterations = it;
  op(X, ws.AP);
  for (int j = 0; j < k; ++j) {
    Scalar e = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Scalar d = b[i * k + j] - ap[i * k + j];
      e += d * d;
    }
    info.max_residual = std::max(
        info.max_residual, static_cast<double>(std::sqrt(e) / std::max(bnorm[j], std::numeric_limits<Scalar>::min())));
  }
  info.converged = info.max_residual <= static_cast<double>(tol) * 10;
  return info;
}

}  // namespace chibi::solver
