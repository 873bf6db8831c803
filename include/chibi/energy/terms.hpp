#pragma once
/// @file energy/terms.hpp
/// @brief The building blocks of Eq. 6-13 (Shen et al. 2012): weighted targets and the uniform
/// Laplacian with per-vertex importance.
///
/// - WeightedTargets: E = sum_i c_i |x_i - t_i|^2. E_p (Eq. 6, c = 1), E_fH (Eq. 7, c = w_H),
///   E_fL (Eq. 8, c = w_j per limb bone) and E_a (Eq. 12, c = sum_j w_j over marked vertices,
///   t the w-weighted mean of the per-bone targets) are all of this form.
/// - UmbrellaLaplacian: E = sum_i rho_i |x_i - mean_{j in N(i)} x_j - delta_i|^2 (Eq. 9 with
///   delta = 0), assembled straight into L^T diag(rho) L from the one-rings.

#include "chibi/solver/one_ring_cg.hpp"
#include "chibi/geometry/parallel.hpp"
#include "chibi/energy/builder.hpp"

#include <Eigen/SparseCore>

#include <algorithm>
#include <functional>
#include <vector>

namespace chibi {

/// @brief E = sum_i c_i |x_i - t_i|^2: diagonal matrix c, right-hand side c_i t_i.
template <class Scalar>
class WeightedTargets : public EnergyTerm<Scalar> {
 public:
  /// @param c #V coefficients (>= 0); @param targets #V by 3
  WeightedTargets(Eigen::Matrix<Scalar, Eigen::Dynamic, 1> c, Positions<Scalar> targets)
      : c_(std::move(c)), t_(std::move(targets)) {
    check();
  }
  /// @brief New targets; the matrix is unchanged (no re-factorization).
  void set_targets(const Positions<Scalar>& t) {
    if (t.rows() != c_.rows())
      detail::fail(ErrorCode::invalid_argument, "WeightedTargets::set_targets", "targets have ", t.rows(),
                   " rows, expected ", c_.rows());
    t_ = t;  // into the kept storage
    if (!t_.allFinite()) detail::fail(ErrorCode::invalid_argument, "WeightedTargets::set_targets", "non-finite target");
  }
  /// @brief New coefficients: the matrix changes.
  void set_coefficients(Eigen::Matrix<Scalar, Eigen::Dynamic, 1> c) {
    c_ = std::move(c);
    check();
    this->touch_matrix();
  }
  const Positions<Scalar>& targets() const { return t_; }
  const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& coefficients() const { return c_; }

  void add_matrix(Scalar w, std::vector<Eigen::Triplet<Scalar>>& trip) const override {
    for (Eigen::Index i = 0; i < c_.rows(); ++i)
      if (c_(i) != Scalar(0)) trip.emplace_back(static_cast<int>(i), static_cast<int>(i), w * c_(i));
  }
  bool is_diagonal() const override { return true; }
  void add_diagonal(Scalar w, Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& d) const override { d += w * c_; }
  void add_rhs(Scalar w, Positions<Scalar>& b) const override {
    for (Eigen::Index i = 0; i < c_.rows(); ++i)
      if (c_(i) != Scalar(0)) b.row(i) += (w * c_(i)) * t_.row(i);
  }
  Scalar energy(const Positions<Scalar>& X) const override {
    return ((X - t_).rowwise().squaredNorm().array() * c_.array()).sum();
  }

 private:
  void check() const {
    if (t_.rows() != c_.rows())
      detail::fail(ErrorCode::invalid_argument, "WeightedTargets", "coefficients (", c_.rows(), ") and targets (",
                   t_.rows(), ") differ in size");
    for (Eigen::Index i = 0; i < c_.rows(); ++i)
      if (!std::isfinite(c_(i)) || c_(i) < Scalar(0))
        detail::fail(ErrorCode::invalid_argument, "WeightedTargets", "coefficient ", i, " is ", c_(i),
                     " (expected a finite number >= 0)");
    if (!t_.allFinite()) detail::fail(ErrorCode::invalid_argument, "WeightedTargets", "non-finite target");
  }
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> c_;
  Positions<Scalar> t_;
};

/// @brief Uniform one-ring Laplacian energy with importance: sum_i rho_i |(L x)_i - delta_i|^2,
/// (L x)_i = x_i - mean of the neighbours. delta defaults to 0 (Eq. 9: smooth details away).
/// Triplets of L^T diag(rho) L from the one-rings for the direct solver; matrix-free for the
/// iterative one (two passes over the one-rings per product).
template <class Scalar>
class UmbrellaLaplacian : public EnergyTerm<Scalar> {
 public:
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  /// @param adjacency one-ring neighbour lists (#V, symmetric); @param rho #V importances (>= 0)
  UmbrellaLaplacian(const std::vector<std::vector<int>>& adjacency, Vector rho) : rho_(std::move(rho)) {
    const std::size_t n = adjacency.size();
    if (static_cast<std::size_t>(rho_.rows()) != n)
      detail::fail(ErrorCode::invalid_argument, "UmbrellaLaplacian", "importance has ", rho_.rows(), " values for ", n,
                   " vertices");
    check_rho(rho_, "UmbrellaLaplacian");
    offset_.assign(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) offset_[i + 1] = offset_[i] + static_cast<int>(adjacency[i].size());
    nbr_.reserve(static_cast<std::size_t>(offset_[n]));
    inv_deg_.resize(static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i) {
      for (int j : adjacency[i]) {
        if (j < 0 || static_cast<std::size_t>(j) >= n)
          detail::fail(ErrorCode::invalid_argument, "UmbrellaLaplacian", "vertex ", i, " has neighbour ", j,
                       " out of range (", n, " vertices)");
        nbr_.push_back(j);
      }
      inv_deg_(static_cast<Eigen::Index>(i)) =
          adjacency[i].empty() ? Scalar(0) : Scalar(1) / Scalar(adjacency[i].size());
    }
    delta_ = Positions<Scalar>::Zero(static_cast<Eigen::Index>(n), 3);
  }
  /// @brief New importances rho (#V, >= 0): the matrix changes.
  void set_importance(Vector rho) {
    if (rho.rows() != rho_.rows())
      detail::fail(ErrorCode::invalid_argument, "UmbrellaLaplacian::set_importance", "importance has ", rho.rows(),
                   " values for ", rho_.rows(), " vertices");
    check_rho(rho, "UmbrellaLaplacian::set_importance");
    rho_ = std::move(rho);
    this->touch_matrix();
  }
  const Vector& importance() const { return rho_; }
  /// @brief Target Laplacian coordinates (#V by 3); zero smooths, laplacian(V) preserves details.
  void set_delta(Positions<Scalar> d) { delta_ = std::move(d); }

  /// @brief The Laplacian coordinates (L X)_i (0 for a vertex without neighbours).
  Positions<Scalar> laplacian(const Positions<Scalar>& X) const {
    Positions<Scalar> out;
    laplacian_into(X, out);
    return out;
  }
  /// @brief As laplacian(), into `out` (resized; no allocation when it has the size already).
  void laplacian_into(const Positions<Scalar>& X, Positions<Scalar>& out) const {
    out.resize(X.rows(), 3);
    geometry::parallel_blocks(X.rows(), [&](std::ptrdiff_t b, std::ptrdiff_t e) {
      for (Eigen::Index i = b; i < e; ++i) {
        Eigen::Matrix<Scalar, 1, 3> m = Eigen::Matrix<Scalar, 1, 3>::Zero();
        for (int p = offset_[static_cast<std::size_t>(i)]; p < offset_[static_cast<std::size_t>(i) + 1]; ++p)
          m += X.row(nbr_[static_cast<std::size_t>(p)]);
        out.row(i) =
            empty(i) ? Eigen::Matrix<Scalar, 1, 3>::Zero() : Eigen::Matrix<Scalar, 1, 3>(X.row(i) - inv_deg_(i) * m);
      }
    });
  }

  void add_matrix(Scalar w, std::vector<Eigen::Triplet<Scalar>>& trip) const override {
    // L^T diag(rho) L = sum_i rho_i l_i l_i^T, l_i = row i of L
    for (Eigen::Index i = 0; i < rho_.rows(); ++i) {
      const Scalar r = w * rho_(i);
      if (r == Scalar(0) || empty(i)) continue;
      const int b = offset_[static_cast<std::size_t>(i)], e = offset_[static_cast<std::size_t>(i) + 1];
      auto idx = [&](int k) { return k < 0 ? static_cast<int>(i) : nbr_[static_cast<std::size_t>(k)]; };
      auto val = [&](int k) { return k < 0 ? Scalar(1) : -inv_deg_(i); };
      for (int a = b - 1; a < e; ++a)
        for (int c = b - 1; c < e; ++c)
          trip.emplace_back(idx(a < b ? -1 : a), idx(c < b ? -1 : c), r * val(a < b ? -1 : a) * val(c < b ? -1 : c));
    }
  }

  bool has_apply() const override { return true; }
  /// Y += w L^T diag(rho) L X, in two passes over the one-rings.
  void apply(Scalar w, const Positions<Scalar>& X, Positions<Scalar>& Y) const override { product(w, X, nullptr, Y); }
  bool one_ring(solver::OneRingView<Scalar>& v) const override {
    v.n = rho_.rows();
    v.offset = offset_.data();
    v.neighbours = nbr_.data();
    v.inv_degree = inv_deg_.data();
    v.rho = rho_.data();
    return true;
  }
  /// Y = diag(d) X + w L^T diag(rho) L X, the diagonal fused into the second pass.
  void apply_plus_diagonal(Scalar w, const Positions<Scalar>& X, const Vector& d, Positions<Scalar>& Y) const override {
    if (d.rows() != X.rows())
      detail::fail(ErrorCode::invalid_argument, "UmbrellaLaplacian::apply_plus_diagonal", "diagonal has ", d.rows(),
                   " values for ", X.rows(), " rows");
    product(w, X, &d, Y);
  }
  void add_diagonal(Scalar w, Vector& d) const override {
    // (L^T R L)_aa = rho_a [a has neighbours] + sum_{i in N(a)} rho_i / deg_i^2
    for (Eigen::Index a = 0; a < rho_.rows(); ++a) {
      Scalar s = empty(a) ? Scalar(0) : rho_(a);
      for (int p = offset_[static_cast<std::size_t>(a)]; p < offset_[static_cast<std::size_t>(a) + 1]; ++p) {
        const int i = nbr_[static_cast<std::size_t>(p)];
        s += rho_(i) * inv_deg_(i) * inv_deg_(i);
      }
      d(a) += w * s;
    }
  }
  void for_each_coupling(const std::function<void(int, int)>& f) const override {
    for (Eigen::Index i = 0; i < rho_.rows(); ++i)
      if (rho_(i) != Scalar(0))
        for (int p = offset_[static_cast<std::size_t>(i)]; p < offset_[static_cast<std::size_t>(i) + 1]; ++p)
          f(static_cast<int>(i), nbr_[static_cast<std::size_t>(p)]);
  }

  void add_rhs(Scalar w, Positions<Scalar>& b) const override {
    if (delta_.isZero(0)) return;
    Positions<Scalar> T = delta_;
    for (Eigen::Index i = 0; i < T.rows(); ++i) T.row(i) *= empty(i) ? Scalar(0) : w * rho_(i);
    for (Eigen::Index a = 0; a < T.rows(); ++a) {
      b.row(a) += T.row(a);
      for (int p = offset_[static_cast<std::size_t>(a)]; p < offset_[static_cast<std::size_t>(a) + 1]; ++p) {
        const int i = nbr_[static_cast<std::size_t>(p)];
        b.row(a) -= inv_deg_(i) * T.row(i);
      }
    }
  }
  Scalar energy(const Positions<Scalar>& X) const override {
    const Positions<Scalar> LX = laplacian(X) - delta_;
    return (LX.rowwise().squaredNorm().array() * rho_.array()).sum();
  }

 private:
  bool empty(Eigen::Index i) const {
    return offset_[static_cast<std::size_t>(i)] == offset_[static_cast<std::size_t>(i) + 1];
  }

  // Y = diag(d) X + w L^T R L X (d given) or Y += w L^T R L X (d null), with the kernels of the
  // fused solver (solver/one_ring_cg.hpp). The scratch is kept between calls (fresh memory is
  // slow to touch), so this is not thread-safe.
  void product(Scalar w, const Positions<Scalar>& X, const Vector* d, Positions<Scalar>& Y) const {
    const Eigen::Index n = rho_.rows();
    if (X.rows() != n || Y.rows() != n)
      detail::fail(ErrorCode::invalid_argument, "UmbrellaLaplacian::apply", "blocks have ", X.rows(), " and ", Y.rows(),
                   " rows for ", n, " vertices");
    scratch_.resize(static_cast<std::size_t>(5 * n));
    Scalar* S = scratch_.data();
    Scalar* f = S + 4 * n;
    for (Eigen::Index i = 0; i < n; ++i) f[i] = empty(i) ? Scalar(0) : w * rho_(i);
    solver::one_ring_scaled_laplacian(offset_.data(), nbr_.data(), f, inv_deg_.data(), X.data(), S, 0, n);
    Scalar dot[3];
    solver::one_ring_gather(offset_.data(), nbr_.data(), S, d ? d->data() : nullptr, X.data(), Y.data(), 0, n,
                            d ? dot : nullptr);
  }

  static void check_rho(const Vector& rho, const char* fn) {
    for (Eigen::Index i = 0; i < rho.rows(); ++i)
      if (!std::isfinite(rho(i)) || rho(i) < Scalar(0))
        detail::fail(ErrorCode::invalid_argument, fn, "importance of vertex ", i, " is ", rho(i),
                     " (expected a finite number >= 0)");
  }
  std::vector<int> offset_, nbr_;
  Vector inv_deg_;
  mutable std::vector<Scalar> scratch_;
  Vector rho_;
  Positions<Scalar> delta_;
};

}  // namespace chibi
