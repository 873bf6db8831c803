#pragma once
/// @file energy/builder.hpp
/// @brief A small DSL for separable quadratic energies in V' (#V by 3), summed into one SPD system.
///
/// Every term is a least-squares energy whose normal equations it writes itself: triplets of the
/// #V by #V matrix (depending only on weights, marks and importance) and rows of the #V by 3
/// right-hand side (depending on targets). EnergySystem sums weighted terms, factorizes once and
/// keeps the factorization: when only targets change (a proportion slider), solve() assembles the
/// new right-hand side and back-substitutes, without rebuilding the matrix.
/// A user adds a term by deriving from EnergyTerm; nothing in the library needs to change.

#include "chibi/error.hpp"
#include "chibi/mesh/traits.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

namespace chibi {

/// @brief One quadratic energy term E(X) = sum of squared residuals, X #V by 3, separable in x, y, z.
template <class Scalar>
class EnergyTerm {
 public:
  virtual ~EnergyTerm() = default;
  /// @brief Appends this term's normal-matrix entries, multiplied by `weight`.
  virtual void add_matrix(Scalar weight, std::vector<Eigen::Triplet<Scalar>>& triplets) const = 0;
  /// @brief Adds this term's right-hand side, multiplied by `weight`, to rhs (#V by 3).
  virtual void add_rhs(Scalar weight, Positions<Scalar>& rhs) const = 0;
  /// @brief The energy at X (for reports and tests).
  virtual Scalar energy(const Positions<Scalar>& X) const = 0;
  /// @brief True when the matrix part changed since the last factorization (set by setters).
  bool matrix_changed() const { return matrix_changed_; }
  void clear_matrix_changed() { matrix_changed_ = false; }

 protected:
  void touch_matrix() { matrix_changed_ = true; }

 private:
  bool matrix_changed_ = true;
};

/// @brief Which linear solver EnergySystem uses.
enum class SolverKind {
  direct,     ///< sparse LDL^T (Eigen SimplicialLDLT, AMD ordering), factorization kept
  iterative   ///< conjugate gradients with Jacobi preconditioner, warm-started
};

/// @brief Options of EnergySystem::solve with the iterative solver.
template <class Scalar>
struct IterativeOptions {
  Scalar tolerance = Scalar(1e-7);  ///< relative residual
  int max_iterations = 2000;
};

/// @brief The weighted sum of energy terms over #V unknown positions, and its solver state.
template <class Scalar>
class EnergySystem {
 public:
  using SparseMatrix = Eigen::SparseMatrix<Scalar>;

  explicit EnergySystem(Eigen::Index n = 0, SolverKind kind = SolverKind::direct) : n_(n), kind_(kind) {}

  /// @brief Adds a term with a weight; returns its index. The system keeps a shared reference.
  /// @throws chibi::InvalidInput if the weight is negative or not finite.
  std::size_t add(const std::string& name, Scalar weight, std::shared_ptr<EnergyTerm<Scalar>> term) {
    check_weight(name, weight);
    if (!term) detail::fail(ErrorCode::invalid_argument, "EnergySystem::add", "term '", name, "' is null");
    terms_.push_back({name, weight, std::move(term)});
    dirty_ = true;
    return terms_.size() - 1;
  }
  /// @brief Changes a term's weight (the matrix is re-factorized at the next solve).
  void set_weight(std::size_t i, Scalar weight) {
    check_weight(terms_.at(i).name, weight);
    if (terms_[i].weight != weight) dirty_ = true;
    terms_[i].weight = weight;
  }
  Scalar weight(std::size_t i) const { return terms_.at(i).weight; }
  const std::string& name(std::size_t i) const { return terms_.at(i).name; }
  std::size_t size() const { return terms_.size(); }
  EnergyTerm<Scalar>& term(std::size_t i) { return *terms_.at(i).term; }
  SolverKind solver() const { return kind_; }
  void set_solver(SolverKind k) { if (k != kind_) { kind_ = k; dirty_ = true; } }
  IterativeOptions<Scalar> iterative;

  /// @brief True when the next solve must (re)assemble and factorize the matrix.
  bool needs_factorization() const {
    if (dirty_) return true;
    for (const auto& t : terms_) if (t.term->matrix_changed()) return true;
    return false;
  }

  /// @brief Assembles the matrix and factorizes it (direct) or prepares the preconditioner.
  /// @throws chibi::SolverError if a group of unknowns has no anchoring term (the system would be
  ///         singular) or the factorization fails.
  void factorize() {
    auto t0 = std::chrono::steady_clock::now();
    std::vector<Eigen::Triplet<Scalar>> trip;
    for (const auto& t : terms_) {
      if (t.weight == Scalar(0)) continue;
      t.term->add_matrix(t.weight, trip);
    }
    for (const auto& tr : trip)
      if (tr.row() < 0 || tr.row() >= n_ || tr.col() < 0 || tr.col() >= n_ || !std::isfinite(tr.value()))
        detail::fail(ErrorCode::solver_failure, "EnergySystem::factorize", "a term wrote entry (", tr.row(), ", ", tr.col(), ") = ", tr.value(),
                     " outside the ", n_, " by ", n_, " system or non-finite");
    SparseMatrix A(n_, n_);
    A.setFromTriplets(trip.begin(), trip.end());
    A.makeCompressed();
    check_anchored(A);
    auto t1 = std::chrono::steady_clock::now();
    const bool same_pattern = has_pattern_ && A.nonZeros() == A_.nonZeros() && pattern_equal(A, A_);
    A_ = std::move(A);
    if (kind_ == SolverKind::direct) {
      if (!same_pattern || !has_pattern_direct_) { ldlt_.analyzePattern(A_); has_pattern_direct_ = true; }
      ldlt_.factorize(A_);
      if (ldlt_.info() != Eigen::Success)
        detail::fail(ErrorCode::solver_failure, "EnergySystem::factorize", "sparse LDL^T factorization failed (matrix not positive definite?)");
    } else {
      cg_.compute(A_);
    }
    has_pattern_ = true;
    dirty_ = false;
    for (auto& t : terms_) t.term->clear_matrix_changed();
    auto t2 = std::chrono::steady_clock::now();
    assemble_ms_ = std::chrono::duration<double, std::milli>(t1 - t0).count();
    factorize_ms_ = std::chrono::duration<double, std::milli>(t2 - t1).count();
  }

  /// @brief The right-hand side (#V by 3) of the current targets.
  Positions<Scalar> rhs() const {
    Positions<Scalar> b = Positions<Scalar>::Zero(n_, 3);
    for (const auto& t : terms_)
      if (t.weight != Scalar(0)) t.term->add_rhs(t.weight, b);
    return b;
  }

  /// @brief Solves for X (#V by 3); factorizes first if needed.
  /// @param[in] guess optional warm start for the iterative solver (#V by 3)
  /// @throws chibi::SolverError if the solve fails or gives non-finite values.
  Positions<Scalar> solve(const Positions<Scalar>* guess = nullptr) {
    if (needs_factorization()) factorize();
    auto t0 = std::chrono::steady_clock::now();
    const Positions<Scalar> b = rhs();
    auto t1 = std::chrono::steady_clock::now();
    Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> X(n_, 3);
    iterations_ = 0;
    if (kind_ == SolverKind::direct) {
      X = ldlt_.solve(Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>(b));
      if (ldlt_.info() != Eigen::Success) detail::fail(ErrorCode::solver_failure, "EnergySystem::solve", "back-substitution failed");
    } else {
      cg_.setTolerance(iterative.tolerance);
      cg_.setMaxIterations(iterative.max_iterations);
      for (int k = 0; k < 3; ++k) {
        Eigen::Matrix<Scalar, Eigen::Dynamic, 1> bk = b.col(k);
        if (guess && guess->rows() == n_) X.col(k) = cg_.solveWithGuess(bk, Eigen::Matrix<Scalar, Eigen::Dynamic, 1>(guess->col(k)));
        else X.col(k) = cg_.solve(bk);
        iterations_ += static_cast<int>(cg_.iterations());
        if (cg_.info() != Eigen::Success)
          detail::fail(ErrorCode::solver_failure, "EnergySystem::solve", "conjugate gradients did not converge for column ", k, " in ",
                       cg_.iterations(), " iterations (error ", cg_.error(), ")");
      }
    }
    if (!X.allFinite()) detail::fail(ErrorCode::solver_failure, "EnergySystem::solve", "the solution has non-finite values");
    auto t2 = std::chrono::steady_clock::now();
    rhs_ms_ = std::chrono::duration<double, std::milli>(t1 - t0).count();
    solve_ms_ = std::chrono::duration<double, std::milli>(t2 - t1).count();
    return X;
  }

  /// @brief The total weighted energy at X.
  Scalar energy(const Positions<Scalar>& X) const {
    Scalar e = 0;
    for (const auto& t : terms_) e += t.weight * t.term->energy(X);
    return e;
  }

  /// @brief The assembled matrix (after factorize).
  const SparseMatrix& matrix() const { return A_; }
  double assemble_ms() const { return assemble_ms_; }
  double factorize_ms() const { return factorize_ms_; }
  double rhs_ms() const { return rhs_ms_; }
  double solve_ms() const { return solve_ms_; }
  int iterations() const { return iterations_; }

 private:
  struct Entry {
    std::string name;
    Scalar weight;
    std::shared_ptr<EnergyTerm<Scalar>> term;
  };

  static void check_weight(const std::string& name, Scalar w) {
    if (!std::isfinite(w) || w < Scalar(0))
      detail::fail(ErrorCode::invalid_argument, "EnergySystem", "weight of term '", name, "' must be a finite number >= 0 (got ", w, ")");
  }

  static bool pattern_equal(const SparseMatrix& a, const SparseMatrix& b) {
    if (a.outerSize() != b.outerSize()) return false;
    for (Eigen::Index k = 0; k <= a.outerSize(); ++k)
      if (a.outerIndexPtr()[k] != b.outerIndexPtr()[k]) return false;
    for (Eigen::Index k = 0; k < a.nonZeros(); ++k)
      if (a.innerIndexPtr()[k] != b.innerIndexPtr()[k]) return false;
    return true;
  }

  // Every connected group of unknowns needs a row whose entries do not sum to ~0 (a target):
  // terms built from targets and constant-annihilating operators are otherwise singular, and
  // Eigen's simplicial Cholesky does not reliably report that.
  void check_anchored(const SparseMatrix& A) const {
    const Eigen::Index n = A.rows();
    if (n == 0) detail::fail(ErrorCode::solver_failure, "EnergySystem::factorize", "the system has no unknowns");
    std::vector<Eigen::Index> parent(static_cast<std::size_t>(n));
    std::iota(parent.begin(), parent.end(), Eigen::Index(0));
    auto find = [&](Eigen::Index x) {
      while (parent[static_cast<std::size_t>(x)] != x) x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
      return x;
    };
    Scalar maxdiag = 0;
    std::vector<Scalar> rowsum(static_cast<std::size_t>(n), Scalar(0)), diag(static_cast<std::size_t>(n), Scalar(0));
    for (Eigen::Index k = 0; k < A.outerSize(); ++k)
      for (typename SparseMatrix::InnerIterator it(A, k); it; ++it) {
        rowsum[static_cast<std::size_t>(it.row())] += it.value();
        if (it.row() == it.col()) diag[static_cast<std::size_t>(it.row())] = it.value();
        else if (it.value() != Scalar(0)) {
          const auto a = find(it.row()), b = find(it.col());
          if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
        }
      }
    for (Scalar d : diag) maxdiag = std::max(maxdiag, d);
    const Scalar eps = std::sqrt(std::numeric_limits<Scalar>::epsilon()) * maxdiag;
    std::vector<char> anchored(static_cast<std::size_t>(n), 0);
    for (Eigen::Index i = 0; i < n; ++i)
      if (rowsum[static_cast<std::size_t>(i)] > eps) anchored[static_cast<std::size_t>(find(i))] = 1;
    for (Eigen::Index i = 0; i < n; ++i)
      if (!anchored[static_cast<std::size_t>(find(i))])
        detail::fail(ErrorCode::solver_failure, "EnergySystem::factorize", "unknown ", i,
                     " belongs to a group with no target term (the system is singular; give w_p > 0 or anchor it)");
  }

  Eigen::Index n_;
  SolverKind kind_;
  std::vector<Entry> terms_;
  bool dirty_ = true;
  bool has_pattern_ = false, has_pattern_direct_ = false;
  SparseMatrix A_;
  Eigen::SimplicialLDLT<SparseMatrix> ldlt_;
  Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper, Eigen::DiagonalPreconditioner<Scalar>> cg_;
  double assemble_ms_ = 0, factorize_ms_ = 0, rhs_ms_ = 0, solve_ms_ = 0;
  int iterations_ = 0;
};

}  // namespace chibi
