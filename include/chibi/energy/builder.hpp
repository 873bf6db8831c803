#pragma once
/// @file energy/builder.hpp
/// @brief A small DSL for separable quadratic energies in V' (#V by 3), summed into one SPD system.
///
/// Every term is a least-squares energy that writes its own normal equations: the #V by #V matrix
/// as Eigen triplets (depending only on weights, marks and importance) and rows of the #V by 3
/// right-hand side (depending on targets). EnergySystem gathers every term's triplets into one
/// sparse matrix. As an optimization behind that interface, the iterative solver folds diagonal
/// terms into one diagonal and applies terms that offer a matrix-free product (apply) instead of
/// assembling them; the one-ring Laplacian plus diagonals gets a fused two-thread solver.
/// EnergySystem sums weighted terms and keeps the solver state: when only targets change (a
/// proportion slider), solve() assembles the new right-hand side and re-uses the factorization
/// (direct) or warm-starts from the last solution (iterative), without rebuilding the matrix.
/// A user adds a term by deriving from EnergyTerm and implementing add_matrix, add_rhs and
/// energy; nothing in the library needs to change.

#include "chibi/solver/block_cg.hpp"
#include "chibi/solver/solver.hpp"
#include "chibi/solver/one_ring_cg.hpp"
#include "chibi/geometry/parallel.hpp"
#include "chibi/error.hpp"
#include "chibi/geometry/union_find.hpp"
#include "chibi/mesh/traits.hpp"
#include "chibi/timings.hpp"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

namespace chibi {

/// @brief One quadratic energy term E(X) = sum of squared residuals, X #V by 3, separable in x, y, z.
template <class Scalar>
class EnergyTerm {
 public:
  using SparseMatrix = Eigen::SparseMatrix<Scalar>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  virtual ~EnergyTerm() = default;

  /// @brief Appends this term's normal-matrix entries, multiplied by `weight`.
  virtual void add_matrix(Scalar weight, std::vector<Eigen::Triplet<Scalar>>& triplets) const = 0;
  /// @brief Adds this term's right-hand side, multiplied by `weight`, to rhs (#V by 3).
  virtual void add_rhs(Scalar weight, Positions<Scalar>& rhs) const = 0;
  /// @brief The energy at X (for reports and tests).
  virtual Scalar energy(const Positions<Scalar>& X) const = 0;

  /// @brief True when the term implements the matrix-free product below (used by the iterative solver).
  virtual bool has_apply() const { return false; }
  /// @brief True when the term's matrix is diagonal: the iterative solver then adds add_diagonal()
  /// into one diagonal shared by all such terms instead of applying each term.
  virtual bool is_diagonal() const { return false; }
  /// @brief Y += weight * A_t X (X, Y #V by 3). Only called when has_apply().
  virtual void apply(Scalar /*weight*/, const Positions<Scalar>& /*X*/, Positions<Scalar>& /*Y*/) const {}
  /// @brief Y = diag(d) X + weight * A_t X (Y is sized by the caller). Terms override it to fuse
  /// the diagonal into their own pass; the default is one extra pass. Only called when has_apply().
  virtual void apply_plus_diagonal(Scalar weight, const Positions<Scalar>& X, const Vector& d,
                                   Positions<Scalar>& Y) const {
    Y.noalias() = d.asDiagonal() * X;
    apply(weight, X, Y);
  }
  /// @brief d += weight * diag(A_t). Only called when has_apply() or is_diagonal().
  virtual void add_diagonal(Scalar /*weight*/, Vector& /*d*/) const {}
  /// @brief Terms whose matrix is exactly L^T diag(rho) L (L the uniform one-ring Laplacian)
  /// describe themselves here; the iterative solver then runs a fused two-thread solve. Only
  /// called when has_apply().
  virtual bool one_ring(solver::OneRingView<Scalar>& /*view*/) const { return false; }
  /// @brief Calls f(i, j) for pairs of unknowns the term couples (enough to connect what its matrix
  /// connects). Only called when has_apply(); used to check that the system is anchored.
  virtual void for_each_coupling(const std::function<void(int, int)>& /*f*/) const {}

  /// @brief True when the matrix part changed since the last factorization (set by setters).
  bool matrix_changed() const { return matrix_changed_; }
  void clear_matrix_changed() { matrix_changed_ = false; }

 protected:
  void touch_matrix() { matrix_changed_ = true; }

 private:
  bool matrix_changed_ = true;
};

template <class Scalar>
class EnergySystem;

/// @brief A term in an EnergySystem: its name, its weight (settable like a built-in's) and the
/// term itself. Valid while the system lives; an empty handle (default) refers to nothing.
template <class Scalar>
class TermHandle {
 public:
  TermHandle() = default;
  bool valid() const { return sys_ != nullptr; }
  explicit operator bool() const { return valid(); }
  std::size_t index() const { return index_; }
  const std::string& name() const { return sys_->name(index_); }
  Scalar weight() const { return sys_->weight(index_); }
  /// @brief Changes the weight (the matrix is rebuilt at the next solve).
  /// @throws chibi::InvalidInput if the weight is negative or not finite.
  void set_weight(Scalar w) const { sys_->set_weight(index_, w); }
  EnergyTerm<Scalar>& term() const { return sys_->term(index_); }

 private:
  friend class EnergySystem<Scalar>;
  TermHandle(EnergySystem<Scalar>* sys, std::size_t index) : sys_(sys), index_(index) {}
  EnergySystem<Scalar>* sys_ = nullptr;
  std::size_t index_ = 0;
};

/// @brief The weighted sum of energy terms over #V unknown positions, and its solver state.
template <class Scalar>
class EnergySystem {
 public:
  using SparseMatrix = Eigen::SparseMatrix<Scalar>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  explicit EnergySystem(Eigen::Index n = 0, SolverKind kind = SolverKind::direct) : n_(n), kind_(kind) {}

  /// @brief Adds a term with a weight; returns its handle. The system keeps a shared reference.
  /// @throws chibi::InvalidInput if the weight is negative or not finite, the term is null, or
  ///         the name is taken.
  TermHandle<Scalar> add(const std::string& name, Scalar weight, std::shared_ptr<EnergyTerm<Scalar>> term) {
    check_weight(name, weight);
    if (!term) detail::fail(ErrorCode::invalid_argument, "EnergySystem::add", "term '", name, "' is null");
    if (find(name))
      detail::fail(ErrorCode::invalid_argument, "EnergySystem::add", "a term named '", name,
                   "' is already in the system");
    terms_.push_back({name, weight, std::move(term)});
    dirty_ = true;
    return TermHandle<Scalar>(this, terms_.size() - 1);
  }
  /// @brief The handle of the term named `name`, or an empty handle.
  TermHandle<Scalar> find(const std::string& name) {
    for (std::size_t i = 0; i < terms_.size(); ++i)
      if (terms_[i].name == name) return TermHandle<Scalar>(this, i);
    return {};
  }
  /// @brief Changes a term's weight (the matrix is rebuilt at the next solve).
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
  void set_solver(SolverKind k) {
    if (k != kind_) {
      kind_ = k;
      dirty_ = true;
    }
  }
  IterativeOptions<Scalar> iterative;

  /// @brief True when the next solve must rebuild (and, direct, factorize) the matrix.
  bool needs_factorization() const {
    if (dirty_) return true;
    for (const auto& t : terms_)
      if (t.term->matrix_changed()) return true;
    return false;
  }

  /// @brief Builds the matrix: assembles and factorizes it (direct) or assembles the parts that
  /// are not matrix-free and the Jacobi preconditioner (iterative).
  /// @throws chibi::SolverError if a group of unknowns has no anchoring term (the system would be
  ///         singular) or the factorization fails.
  void factorize() {
    const auto t0 = std::chrono::steady_clock::now();
    if (n_ <= 0) detail::fail(ErrorCode::solver_failure, "EnergySystem::factorize", "the system has no unknowns");
    const bool free = kind_ == SolverKind::iterative;
    // every term's normal equations as triplets into one sparse matrix (the iterative solver
    // leaves out the diagonal and matrix-free terms: it folds or applies them)
    std::vector<Eigen::Triplet<Scalar>> triplets;
    for (const auto& t : terms_) {
      if (t.weight == Scalar(0) || (free && (t.term->has_apply() || t.term->is_diagonal()))) continue;
      const std::size_t first = triplets.size();
      t.term->add_matrix(t.weight, triplets);
      for (std::size_t k = first; k < triplets.size(); ++k) {
        const auto& tr = triplets[k];
        if (tr.row() < 0 || tr.row() >= n_ || tr.col() < 0 || tr.col() >= n_ || !std::isfinite(tr.value()))
          detail::fail(ErrorCode::solver_failure, "EnergySystem::factorize", "term '", t.name, "' wrote entry (",
                       tr.row(), ", ", tr.col(), ") = ", tr.value(), " outside the ", n_, " by ", n_,
                       " system or non-finite");
      }
    }
    SparseMatrix A(n_, n_);
    A.setFromTriplets(triplets.begin(), triplets.end());
    A.makeCompressed();
    for (Eigen::Index k = 0; k < A.nonZeros(); ++k)
      if (!std::isfinite(A.valuePtr()[k]))
        detail::fail(ErrorCode::solver_failure, "EnergySystem::factorize",
                     "the assembled matrix has a non-finite entry");
    A_ = std::move(A);
    if (free) {
      // the operator: diag(fold_) X (all diagonal terms) + matrix-free terms + A_rows_ (the rest)
      fold_ = Vector::Zero(n_);
      for (const auto& t : terms_)
        if (t.weight != Scalar(0) && t.term->is_diagonal()) t.term->add_diagonal(t.weight, fold_);
      diag_ = fold_;
      if (A_.nonZeros() > 0) diag_ += A_.diagonal();
      for (const auto& t : terms_)
        if (matrix_free(t)) t.term->add_diagonal(t.weight, diag_);
      A_rows_ = Eigen::Map<const Eigen::SparseMatrix<Scalar, Eigen::RowMajor>>(
          n_, n_, A_.nonZeros(), A_.outerIndexPtr(), A_.innerIndexPtr(),
          A_.valuePtr());  // A_ is symmetric: its CSC is A's CSR
    }
    check_anchored();
    const auto t1 = std::chrono::steady_clock::now();
    if (!free) {
      if (!has_pattern_ || !pattern_equal(A_, pattern_)) {
        ldlt_.analyzePattern(A_);
        pattern_ = A_;
        has_pattern_ = true;
      }
      ldlt_.factorize(A_);
      if (ldlt_.info() != Eigen::Success)
        detail::fail(ErrorCode::solver_failure, "EnergySystem::factorize",
                     "sparse LDL^T factorization failed (matrix not positive definite?)");
    }
    ring_work_.forget();  // the kept corrections belong to the old matrix
    dirty_ = false;
    for (auto& t : terms_) t.term->clear_matrix_changed();
    const auto t2 = std::chrono::steady_clock::now();
    timings_ms_["assemble"] = std::chrono::duration<double, std::milli>(t1 - t0).count();
    timings_ms_["factorize"] = std::chrono::duration<double, std::milli>(t2 - t1).count();
  }

  /// @brief The right-hand side (#V by 3) of the current targets.
  Positions<Scalar> rhs() const {
    Positions<Scalar> b;
    rhs_into(b);
    return b;
  }
  /// @brief As rhs(), into `b` (no allocation when it has the size already).
  void rhs_into(Positions<Scalar>& b) const {
    b.resize(n_, 3);
    b.setZero();
    for (const auto& t : terms_)
      if (t.weight != Scalar(0)) t.term->add_rhs(t.weight, b);
  }

  /// @brief Y = A X with the current matrix (after factorize).
  void multiply(const Positions<Scalar>& X, Positions<Scalar>& Y) const {
    if (kind_ == SolverKind::direct) {
      Y = A_ * X;
      return;
    }
    Y.resize(X.rows(), 3);
    bool first = true;
    for (const auto& t : terms_) {
      if (!matrix_free(t)) continue;
      if (first)
        t.term->apply_plus_diagonal(t.weight, X, fold_, Y);
      else
        t.term->apply(t.weight, X, Y);
      first = false;
    }
    if (first) Y.noalias() = fold_.asDiagonal() * X;
    if (A_rows_.nonZeros() > 0) solver::spmm_rows_add(A_rows_, X, Y);
  }

  /// @brief Solves for X (#V by 3); builds/factorizes the matrix first if needed.
  /// @param[in] guess optional warm start for the iterative solver (#V by 3)
  /// @throws chibi::SolverError if the solve fails or gives non-finite values.
  Positions<Scalar> solve(const Positions<Scalar>* guess = nullptr) {
    Positions<Scalar> X;
    if (guess && guess->rows() == n_ && guess->allFinite())
      X = *guess;
    else
      X = Positions<Scalar>::Zero(n_, 3);
    solve_into(X);
    return X;
  }

  /// @brief As solve(), in place: X (#V by 3) holds the warm start on entry (iterative; zeros
  /// are used when it has the wrong size or non-finite values; ignored by the direct solver) and
  /// the solution on exit. Re-uses X's storage. `offset` (#V by 3, optional): what the iterative
  /// solver's kept corrections (IterativeOptions::recycle) are measured from; the Stylizer gives v*.
  /// @throws chibi::SolverError if the solve fails or gives non-finite values.
  void solve_into(Positions<Scalar>& X, const Positions<Scalar>* offset = nullptr) {
    if (needs_factorization()) factorize();
    const auto t0 = std::chrono::steady_clock::now();
    rhs_into(b_);
    const Positions<Scalar>& b = b_;
    if (!b.allFinite())
      detail::fail(ErrorCode::solver_failure, "EnergySystem::solve", "the right-hand side has non-finite values");
    const auto t1 = std::chrono::steady_clock::now();
    iterations_ = 0;
    if (kind_ == SolverKind::direct) {
      X = ldlt_.solve(Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>(b));
      if (ldlt_.info() != Eigen::Success)
        detail::fail(ErrorCode::solver_failure, "EnergySystem::solve", "back-substitution failed");
    } else {
      if (X.rows() != n_ || !X.allFinite()) X = Positions<Scalar>::Zero(n_, 3);
      // the fused path when the system is the diagonal terms plus one one-ring Laplacian
      const Entry* ring = nullptr;
      int free_terms = 0;
      for (const auto& t : terms_)
        if (matrix_free(t)) {
          ++free_terms;
          ring = &t;
        }
      solver::OneRingView<Scalar> view;
      const bool fused = free_terms == 1 && A_rows_.nonZeros() == 0 && ring->term->one_ring(view) && view.n == n_;
      const auto info =
          fused
              ? solver::one_ring_cg<Scalar>(view, ring->weight, fold_, diag_, b, X, iterative.tolerance,
                                            iterative.max_iterations, ring_work_,
                                            n_ >= 20000 ? std::min(2, thread_count()) : 1, iterative.recycle,
                                            offset && offset->rows() == n_ ? offset : nullptr)
              : solver::block_cg<Scalar>([this](const Positions<Scalar>& P, Positions<Scalar>& AP) { multiply(P, AP); },
                                         diag_, b, X, iterative.tolerance, iterative.max_iterations, cg_work_);
      iterations_ = info.iterations;
      if (!info.converged)
        detail::fail(ErrorCode::solver_failure, "EnergySystem::solve", "conjugate gradients did not converge in ",
                     info.iterations, " iterations (relative residual ", info.max_residual, ", tolerance ",
                     iterative.tolerance, ")");
    }
    if (!X.allFinite())
      detail::fail(ErrorCode::solver_failure, "EnergySystem::solve", "the solution has non-finite values");
    const auto t2 = std::chrono::steady_clock::now();
    timings_ms_["rhs"] = std::chrono::duration<double, std::milli>(t1 - t0).count();
    timings_ms_["solve"] = std::chrono::duration<double, std::milli>(t2 - t1).count();
  }

  /// @brief The total weighted energy at X.
  Scalar energy(const Positions<Scalar>& X) const {
    Scalar e = 0;
    for (const auto& t : terms_) e += t.weight * t.term->energy(X);
    return e;
  }

  /// @brief The assembled matrix (after factorize; iterative: only the terms without apply).
  const SparseMatrix& matrix() const { return A_; }
  /// @brief ms of the last factorize() (assemble, factorize) and solve (rhs, solve).
  const Timings& timings_ms() const { return timings_ms_; }
  int iterations() const { return iterations_; }

 private:
  struct Entry {
    std::string name;
    Scalar weight;
    std::shared_ptr<EnergyTerm<Scalar>> term;
  };

  // a term the iterative solver applies through its own product (not folded, not assembled)
  static bool matrix_free(const Entry& t) {
    return t.weight != Scalar(0) && t.term->has_apply() && !t.term->is_diagonal();
  }

  static void check_weight(const std::string& name, Scalar w) {
    if (!std::isfinite(w) || w < Scalar(0))
      detail::fail(ErrorCode::invalid_argument, "EnergySystem", "weight of term '", name,
                   "' must be a finite number >= 0 (got ", w, ")");
  }

  static bool pattern_equal(const SparseMatrix& a, const SparseMatrix& b) {
    if (a.outerSize() != b.outerSize() || a.nonZeros() != b.nonZeros()) return false;
    for (Eigen::Index k = 0; k <= a.outerSize(); ++k)
      if (a.outerIndexPtr()[k] != b.outerIndexPtr()[k]) return false;
    for (Eigen::Index k = 0; k < a.nonZeros(); ++k)
      if (a.innerIndexPtr()[k] != b.innerIndexPtr()[k]) return false;
    return true;
  }

  // Every connected group of unknowns needs a row whose entries do not sum to ~0 (a target):
  // terms built from targets and constant-annihilating operators are otherwise singular, and
  // Eigen's simplicial Cholesky does not reliably report that.
  void check_anchored() const {
    const Eigen::Index n = n_;
    geometry::UnionFind sets(static_cast<std::size_t>(n));
    auto find = [&](int x) { return sets.find(x); };
    auto unite = [&](int i, int j) { sets.unite(i, j); };
    for (Eigen::Index k = 0; k < A_.outerSize(); ++k)
      for (typename SparseMatrix::InnerIterator it(A_, k); it; ++it)
        if (it.row() != it.col() && it.value() != Scalar(0))
          unite(static_cast<int>(it.row()), static_cast<int>(it.col()));
    const bool free = kind_ == SolverKind::iterative;
    if (free)
      for (const auto& t : terms_)
        if (matrix_free(t)) t.term->for_each_coupling(unite);
    // row sums = A * 1
    Positions<Scalar> ones = Positions<Scalar>::Ones(n, 3), rows(n, 3);
    if (free)
      multiply(ones, rows);
    else
      rows = A_ * ones;
    Vector diag = free ? diag_ : Vector(A_.diagonal());
    const Scalar maxdiag = n > 0 ? diag.maxCoeff() : Scalar(0);
    const Scalar eps = std::sqrt(std::numeric_limits<Scalar>::epsilon()) * maxdiag;
    std::vector<char> anchored(static_cast<std::size_t>(n), 0);
    for (Eigen::Index i = 0; i < n; ++i)
      if (rows(i, 0) > eps) anchored[static_cast<std::size_t>(find(static_cast<int>(i)))] = 1;
    for (Eigen::Index i = 0; i < n; ++i)
      if (!anchored[static_cast<std::size_t>(find(static_cast<int>(i)))])
        detail::fail(ErrorCode::solver_failure, "EnergySystem::factorize", "unknown ", i,
                     " belongs to a group with no target term (the system is singular; give w_p > 0 or anchor it)");
  }

  Eigen::Index n_;
  SolverKind kind_;
  std::vector<Entry> terms_;
  bool dirty_ = true;
  bool has_pattern_ = false;
  SparseMatrix A_, pattern_;
  Eigen::SparseMatrix<Scalar, Eigen::RowMajor> A_rows_;
  Vector diag_;
  Vector fold_;          // iterative: the summed diagonal terms
  Positions<Scalar> b_;  // the right-hand side (kept: fresh memory is slow to touch)
  solver::BlockCgWorkspace<Positions<Scalar>> cg_work_;
  solver::OneRingCgWorkspace<Scalar> ring_work_;
  Eigen::SimplicialLDLT<SparseMatrix> ldlt_;
  Timings timings_ms_{{"assemble", 0.0}, {"factorize", 0.0}, {"rhs", 0.0}, {"solve", 0.0}};
  int iterations_ = 0;
};

}  // namespace chibi
