// The iterative solver on its own: Jacobi-preconditioned block CG against a dense solve.
#include "support/fixtures.hpp"

#include <chibi/mesh/traits.hpp>
#include <chibi/solver/block_cg.hpp>

#include <Eigen/Dense>

#include <random>

using namespace chibi;

TEST_CASE_TEMPLATE("block_cg solves an SPD system per column as a dense LDL^T does", T, float, double) {
  const Eigen::Index n = 60;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd M(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) M(i, j) = u(rng);
  const Eigen::MatrixXd A = M.transpose() * M + double(n) * Eigen::MatrixXd::Identity(n, n);
  Positions<double> B(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) B.row(i) << u(rng), u(rng), u(rng);
  const Eigen::MatrixXd ref = A.ldlt().solve(Eigen::MatrixXd(B));

  const Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> At = A.cast<T>();
  const Positions<T> Bt = B.cast<T>();
  Positions<T> X = Positions<T>::Zero(n, 3);
  solver::BlockCgWorkspace<Positions<T>> ws;
  const Eigen::Matrix<T, Eigen::Dynamic, 1> diag = At.diagonal();
  const auto info = solver::block_cg<T>([&](const Positions<T>& P, Positions<T>& AP) { AP = At * P; }, diag, Bt, X,
                                        T(std::is_same_v<T, float> ? 1e-6 : 1e-12), 500, ws);
  CHECK(info.converged);
  CHECK(info.iterations > 0);
  const double tol = std::is_same_v<T, float> ? 1e-4 : 1e-9;
  CHECK((X.template cast<double>() - ref).cwiseAbs().maxCoeff() < tol);
  // warm start from the answer: converged at once
  const auto again = solver::block_cg<T>([&](const Positions<T>& P, Positions<T>& AP) { AP = At * P; }, diag, Bt, X,
                                         T(std::is_same_v<T, float> ? 1e-3 : 1e-8), 500, ws);
  CHECK(again.iterations == 0);
}
