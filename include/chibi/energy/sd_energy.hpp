#pragma once
/// @file energy/sd_energy.hpp
/// @brief Eq. 13 of Shen et al. 2012 in one type: the five SD terms and their weights,
///     E = w_p E_p + w_fH E_fH + w_fL sum_limbs E_fL + w_s E_s + w_a E_a,
/// in one EnergySystem, plus any terms a user adds (with weights set like the built-ins').
///
/// The terms (energy/terms.hpp): E_p (Eq. 6) pulls every vertex to its skinned position v*;
/// E_fH (Eq. 7) pulls the head's vertices, weighted by the head bone's weight w_H, onto a sphere;
/// E_fL (Eq. 8) pulls each limb's vertices onto a cylinder, the limb bones combined into one
/// WeightedTargets with c = sum_j w_j and t = sum_j w_j p^j / c (the same normal equations);
/// E_s (Eq. 9) is the uniform one-ring Laplacian with importance rho; E_a (Eq. 12) pulls the
/// enlarged vertices to their Eq. 11 targets. The matrix depends only on the bone weights, the
/// energy weights, rho and the set of enlarged vertices, so new targets (a proportion slider)
/// re-use the factorization (direct) or warm-start the solve (iterative).

#include "chibi/energy/builder.hpp"
#include "chibi/energy/terms.hpp"

#include <memory>
#include <string>
#include <vector>

namespace chibi {

/// @brief The weights of Eq. 13 (defaults are the paper's).
template <class Scalar>
struct EnergyWeights {
  Scalar position = Scalar(1);       ///< w_p, E_p (Eq. 6)
  Scalar head_sphere = Scalar(0.3);  ///< w_fH, E_fH (Eq. 7)
  Scalar limb = Scalar(0.2);         ///< w_fL, E_fL (Eq. 8), summed over hand and feet bones
  Scalar smoothing = Scalar(10);     ///< w_s, E_s (Eq. 9)
  Scalar emphasis = Scalar(1);       ///< w_a, E_a (Eq. 12)
};

/// @brief The energy of Eq. 13 over #V unknown positions.
template <class Scalar>
class SdEnergy {
 public:
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  /// @param[in] adjacency one-ring neighbour lists (#V) for E_s
  /// @param[in] head_weight #V bone weights of the head bone (E_fH's coefficients)
  /// @param[in] limb_weight #V sums of the limb bones' weights (E_fL's coefficients)
  /// @throws chibi::InvalidInput if the sizes differ or a coefficient is negative or not finite.
  SdEnergy(const std::vector<std::vector<int>>& adjacency, const Vector& head_weight, const Vector& limb_weight)
      : sys_(static_cast<Eigen::Index>(adjacency.size())) {
    const Eigen::Index n = static_cast<Eigen::Index>(adjacency.size());
    const Positions<Scalar> zero = Positions<Scalar>::Zero(n, 3);
    position_ = std::make_shared<WeightedTargets<Scalar>>(Vector::Ones(n), zero);
    head_ = std::make_shared<WeightedTargets<Scalar>>(head_weight, zero);
    limb_ = std::make_shared<WeightedTargets<Scalar>>(limb_weight, zero);
    smoothing_ = std::make_shared<UmbrellaLaplacian<Scalar>>(adjacency, Vector::Ones(n));
    emphasis_ = std::make_shared<WeightedTargets<Scalar>>(Vector::Zero(n), zero);
    const EnergyWeights<Scalar> w;
    handles_[0] = sys_.add("E_p", w.position, position_);
    handles_[1] = sys_.add("E_fH", w.head_sphere, head_);
    handles_[2] = sys_.add("E_fL", w.limb, limb_);
    handles_[3] = sys_.add("E_s", w.smoothing, smoothing_);
    handles_[4] = sys_.add("E_a", w.emphasis, emphasis_);
  }
  SdEnergy(const SdEnergy&) = delete;  // the handles point into this object's system
  SdEnergy& operator=(const SdEnergy&) = delete;

  /// @brief The targets of E_p (v*, Eq. 6), E_fH (Eq. 7) and E_fL (Eq. 8), each #V by 3.
  void set_targets(const Positions<Scalar>& skinned, const Positions<Scalar>& head, const Positions<Scalar>& limb) {
    position_->set_targets(skinned);
    head_->set_targets(head);
    limb_->set_targets(limb);
  }
  /// @brief E_a (Eq. 12): per vertex the number of enlarged sets it is in (0: not enlarged) and
  /// the mean of its Eq. 11 targets. A change of the coefficients changes the matrix.
  void set_enlarge(const Vector& coefficients, const Positions<Scalar>& targets) {
    if (!(coefficients == emphasis_->coefficients())) emphasis_->set_coefficients(coefficients);
    emphasis_->set_targets(targets);
  }
  /// @brief No enlarged vertices: E_a's coefficients all zero (the matrix changes if they were not).
  void clear_enlarge() {
    if (!emphasis_->coefficients().isZero(0))
      emphasis_->set_coefficients(Vector::Zero(emphasis_->coefficients().rows()));
  }
  /// @brief E_s's per-vertex importance rho (Eq. 9, #V values >= 0); the matrix changes with it.
  void set_importance(const Vector& rho) {
    if (!(rho == smoothing_->importance())) smoothing_->set_importance(rho);
  }
  /// @brief The weights of Eq. 13.
  void set_weights(const EnergyWeights<Scalar>& w) {
    handles_[0].set_weight(w.position);
    handles_[1].set_weight(w.head_sphere);
    handles_[2].set_weight(w.limb);
    handles_[3].set_weight(w.smoothing);
    handles_[4].set_weight(w.emphasis);
  }
  /// @brief Adds a user's term; its weight is set through the handle (or by name, see term()).
  /// @throws as EnergySystem::add.
  TermHandle<Scalar> add_term(const std::string& name, Scalar weight, std::shared_ptr<EnergyTerm<Scalar>> term) {
    return sys_.add(name, weight, std::move(term));
  }
  /// @brief The handle of a term by name: "E_p", "E_fH", "E_fL", "E_s", "E_a" or a user's.
  TermHandle<Scalar> term(const std::string& name) { return sys_.find(name); }

  /// @brief The system behind it (solver choice and options, timings, energy).
  EnergySystem<Scalar>& system() { return sys_; }
  const EnergySystem<Scalar>& system() const { return sys_; }

 private:
  EnergySystem<Scalar> sys_;
  std::shared_ptr<WeightedTargets<Scalar>> position_, head_, limb_, emphasis_;
  std::shared_ptr<UmbrellaLaplacian<Scalar>> smoothing_;
  TermHandle<Scalar> handles_[5];
};

}  // namespace chibi
