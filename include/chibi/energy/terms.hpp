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

#include "chibi/energy/builder.hpp"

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
  void set_targets(Positions<Scalar> t) {
    if (t.rows() != c_.rows()) detail::fail(ErrorCode::invalid_argument, "WeightedTargets::set_targets", "targets have ", t.rows(), " rows, expected ", c_.rows());
    t_ = std::move(t);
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
      detail::fail(ErrorCode::invalid_argument, "WeightedTargets", "coefficients (", c_.rows(), ") and targets (", t_.rows(), ") differ in size");
    for (Eigen::Index i = 0; i < c_.rows(); ++i)
      if (!std::isfinite(c_(i)) || c_(i) < Scalar(0))
        detail::fail(ErrorCode::invalid_argument, "WeightedTargets", "coefficient ", i, " is ", c_(i), " (expected a finite number >= 0)");
    if (!t_.allFinite()) detail::fail(ErrorCode::invalid_argument, "WeightedTargets", "non-finite target");
  }
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> c_;
  Positions<Scalar> t_;
};

/// @brief Uniform one-ring Laplacian energy with importance: sum_i rho_i |(L x)_i - delta_i|^2,
/// (L x)_i = x_i - mean of the neighbours. delta defaults to 0 (Eq. 9: smooth details away).
template <class Scalar>
class UmbrellaLaplacian : public EnergyTerm<Scalar> {
 public:
  /// @param adjacency one-ring neighbour lists (#V); @param rho #V importances (>= 0)
  UmbrellaLaplacian(std::vector<std::vector<int>> adjacency, Eigen::Matrix<Scalar, Eigen::Dynamic, 1> rho)
      : adj_(std::move(adjacency)), rho_(std::move(rho)), delta_(Positions<Scalar>::Zero(static_cast<Eigen::Index>(adj_.size()), 3)) {
    if (static_cast<std::size_t>(rho_.rows()) != adj_.size())
      detail::fail(ErrorCode::invalid_argument, "UmbrellaLaplacian", "importance has ", rho_.rows(), " values for ", adj_.size(), " vertices");
    for (Eigen::Index i = 0; i < rho_.rows(); ++i)
      if (!std::isfinite(rho_(i)) || rho_(i) < Scalar(0))
        detail::fail(ErrorCode::invalid_argument, "UmbrellaLaplacian", "importance of vertex ", i, " is ", rho_(i), " (expected a finite number >= 0)");
  }
  /// @brief New importances rho (#V, >= 0): the matrix changes.
  void set_importance(Eigen::Matrix<Scalar, Eigen::Dynamic, 1> rho) {
    if (rho.rows() != rho_.rows())
      detail::fail(ErrorCode::invalid_argument, "UmbrellaLaplacian::set_importance", "importance has ", rho.rows(), " values for ", rho_.rows(), " vertices");
    for (Eigen::Index i = 0; i < rho.rows(); ++i)
      if (!std::isfinite(rho(i)) || rho(i) < Scalar(0))
        detail::fail(ErrorCode::invalid_argument, "UmbrellaLaplacian::set_importance", "importance of vertex ", i, " is ", rho(i), " (expected a finite number >= 0)");
    rho_ = std::move(rho);
    this->touch_matrix();
  }
  const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& importance() const { return rho_; }
  /// @brief Target Laplacian coordinates (#V by 3); zero smooths, L(V) preserves details.
  void set_delta(Positions<Scalar> d) { delta_ = std::move(d); }

  /// @brief The Laplacian coordinates (L X)_i.
  Positions<Scalar> apply(const Positions<Scalar>& X) const {
    Positions<Scalar> out = X;
    for (std::size_t i = 0; i < adj_.size(); ++i) {
      if (adj_[i].empty()) continue;
      Vec3<Scalar> m = Vec3<Scalar>::Zero();
      for (int j : adj_[i]) m += X.row(j).transpose();
      out.row(static_cast<Eigen::Index>(i)) -= (m / Scalar(adj_[i].size())).transpose();
    }
    return out;
  }

  void add_matrix(Scalar w, std::vector<Eigen::Triplet<Scalar>>& trip) const override {
    // row i of L: +1 at i, -1/deg at each neighbour; L^T diag(rho) L = sum_i rho_i l_i l_i^T
    std::size_t total = 0;
    for (const auto& a : adj_) total += (a.size() + 1) * (a.size() + 1);
    trip.reserve(trip.size() + total);
    std::vector<int> idx;
    std::vector<Scalar> val;
    for (std::size_t i = 0; i < adj_.size(); ++i) {
      const Scalar r = w * rho_(static_cast<Eigen::Index>(i));
      if (r == Scalar(0) || adj_[i].empty()) continue;
      const Scalar inv = Scalar(-1) / Scalar(adj_[i].size());
      idx.assign(1, static_cast<int>(i));
      val.assign(1, Scalar(1));
      for (int j : adj_[i]) { idx.push_back(j); val.push_back(inv); }
      for (std::size_t a = 0; a < idx.size(); ++a)
        for (std::size_t b = 0; b < idx.size(); ++b) trip.emplace_back(idx[a], idx[b], r * val[a] * val[b]);
    }
  }
  void add_rhs(Scalar w, Positions<Scalar>& b) const override {
    if (delta_.isZero(0)) return;
    for (std::size_t i = 0; i < adj_.size(); ++i) {
      const Scalar r = w * rho_(static_cast<Eigen::Index>(i));
      if (r == Scalar(0) || adj_[i].empty()) continue;
      const auto d = delta_.row(static_cast<Eigen::Index>(i));
      b.row(static_cast<Eigen::Index>(i)) += r * d;
      const Scalar inv = Scalar(-1) / Scalar(adj_[i].size());
      for (int j : adj_[i]) b.row(j) += (r * inv) * d;
    }
  }
  Scalar energy(const Positions<Scalar>& X) const override {
    const Positions<Scalar> LX = apply(X) - delta_;
    return (LX.rowwise().squaredNorm().array() * rho_.array()).sum();
  }

 private:
  std::vector<std::vector<int>> adj_;
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> rho_;
  Positions<Scalar> delta_;
};

}  // namespace chibi
