#pragma once
/// @file skeleton/proportions.hpp
/// @brief Skeleton deformation for body proportions: Eq. 1 and Eq. 2 of Shen et al. 2012 (Sec. 3.2).
///
/// Definitions (L = bone length; B_H head bone, B_N neck bones, B_B body, B_S shoulder, B_F feet):
///   l_F      = sum_{B_F} L / (number of legs)        (general form of the paper's 2/|B_F| sum)
///   rho_H    = (L_H + L_N + sum_B + l_F) / L_H        head proportion: height in heads
///   rho_BF   = sum_B / l_F                            body-to-feet
///   delta_BH = sum_S / L_H                            shoulder width in heads
/// The deformation keeps the head bone's length, scales each set by one common factor and the neck
/// like "body + leg", which has the closed form (with X = sum_B' + l_F'):
///   X = (rho_H - 1) L_H / (1 + L_N / (sum_B + l_F)),  l_F' = X / (1 + rho_BF),  sum_B' = rho_BF l_F',
///   s_S = delta_BH L_H / sum_S.
/// Decisions (README, "Decisions"):
///  - Symmetric bones (names differing only in _l/_r) are measured at their average length, so the
///    deformed skeleton is exactly symmetric; the input skeleton itself is not moved.
///  - Hand (arm) bones take the leg factor s_F (stubby limbs); `other` bones that lead to a leg
///    (hips) take the shoulder factor s_S (the body keeps its width with the shoulders); any other
///    `other` bone (tails, extras) takes its parent bone's factor (the body factor at the root).
///    Every factor can be overridden per label.
///  - Bones keep their directions; joints are placed by walking the tree from the root; then the
///    skeleton is translated along the up axis so the lowest foot joint keeps its height.
///  - Unset delta_BH: s_S = sqrt(s_B) (a shortened body comes out chubby: its girth, R_j of Eq. 4,
///    follows s_S), for a human at most the factor that makes delta_BH = human_shoulder_head_cap,
///    but never below min(s_B, 1): the cap does not make a stick of the trunk.
///  - Unset rho_BF: a human keeps it; a quadruped's legs take s_F = sqrt(s_B), solved with Eq. 1's
///    X = sum_B' + l_F' as B q^2 + l_F q = X, q = sqrt(s_B).

#include "chibi/geometry/axis.hpp"
#include "chibi/skeleton/skeleton.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace chibi {

/// @brief The three proportions of Sec. 3 measured on a skeleton.
template <class Scalar>
struct Proportions {
  Scalar head_ratio = 0;           ///< rho_H
  Scalar body_leg_ratio = 0;       ///< rho_BF
  Scalar shoulder_head_ratio = 0;  ///< delta_BH
};

/// @brief Requested proportions. Unset optional values follow the SD defaults below (README "The
/// method and the decisions taken"); give the input's values to keep them as the paper does.
template <class Scalar>
struct ProportionParams {
  Scalar head_ratio = Scalar(2.5);  ///< rho_H, usual range [1.5, 5]; must be > 1
  /// rho_BF, usual range [0.5, 1.5]. Unset: a human keeps the input's; a quadruped's legs scale by
  /// sqrt(s_B), like its girth, so the belly keeps its height over the feet.
  std::optional<Scalar> body_leg_ratio;
  /// delta_BH, usual range [0.3, 1]. Unset: the shoulder factor is s_S = sqrt(s_B), the body's
  /// length factor, capped for a human at human_shoulder_head_cap (README "The method and the
  /// decisions taken"); give the input's value (measure_proportions) to keep it as the paper does.
  std::optional<Scalar> shoulder_head_ratio;
  /// With shoulder_head_ratio unset, a human's delta_BH is at most this: the middle of the paper's
  /// SD range [0.3, 1], where the SD body is narrower than its head (README); 0: no cap. The cap
  /// never takes s_S below min(s_B, 1) (the trunk would thin more than it shortens: a stick).
  Scalar human_shoulder_head_cap = Scalar(0.65);
  /// Optional per-label override of the scale factor (index = BoneLabel); NaN = use the rule.
  std::array<Scalar, 7> label_scale_override{
      {std::numeric_limits<Scalar>::quiet_NaN(), std::numeric_limits<Scalar>::quiet_NaN(),
       std::numeric_limits<Scalar>::quiet_NaN(), std::numeric_limits<Scalar>::quiet_NaN(),
       std::numeric_limits<Scalar>::quiet_NaN(), std::numeric_limits<Scalar>::quiet_NaN(),
       std::numeric_limits<Scalar>::quiet_NaN()}};
  Axis up = Axis::pos_y;  ///< for keeping the feet on the ground
};

/// @brief The deformed skeleton and everything the skinning needs about it.
template <class Scalar>
struct SkeletonDeformation {
  Skeleton<Scalar> deformed;       ///< same joints, names and labels; new positions
  std::vector<Scalar> bone_scale;  ///< per bone (skeleton.bones() order): |B'| / |B|
  Scalar s_head = 1, s_neck = 1, s_body = 1, s_shoulder = 1, s_feet = 1;  ///< the set factors
  Proportions<Scalar> input, requested, achieved;
  std::vector<std::string> warnings;
};

namespace detail {

/// Index of the mirror partner of every joint (by _l/_r name), or -1.
template <class Scalar>
std::vector<int> mirror_partners(const Skeleton<Scalar>& s) {
  std::vector<int> m(s.joints.size(), -1);
  for (std::size_t i = 0; i < s.joints.size(); ++i) {
    const std::string& n = s.joints[i].name;
    if (s.joints[i].side == Side::center) continue;
    const std::string other = n.substr(0, n.size() - 2) + (s.joints[i].side == Side::left ? "_r" : "_l");
    m[i] = s.find(other);
  }
  return m;
}

/// Bone lengths (per joint, 0 at the root) with mirror pairs set to their average.
template <class Scalar>
std::vector<Scalar> symmetric_lengths(const Skeleton<Scalar>& s) {
  const auto m = mirror_partners(s);
  std::vector<Scalar> L(s.joints.size(), Scalar(0));
  for (std::size_t i = 0; i < s.joints.size(); ++i) L[i] = s.bone_length(static_cast<int>(i));
  std::vector<Scalar> out = L;
  for (std::size_t i = 0; i < s.joints.size(); ++i)
    if (m[i] >= 0 && s.joints[static_cast<std::size_t>(m[i])].label == s.joints[i].label)
      out[i] = (L[i] + L[static_cast<std::size_t>(m[i])]) / Scalar(2);
  return out;
}

template <class Scalar>
struct SetLengths {
  Scalar head = 0, neck = 0, body = 0, shoulder = 0, feet = 0;
  int legs = 0;
  Scalar leg() const { return legs > 0 ? feet / Scalar(legs) : Scalar(0); }
};

template <class Scalar>
SetLengths<Scalar> set_lengths(const Skeleton<Scalar>& s, const std::vector<Scalar>& L) {
  SetLengths<Scalar> r;
  for (std::size_t i = 0; i < s.joints.size(); ++i) {
    if (s.joints[i].parent < 0) continue;
    switch (s.joints[i].label) {
      case BoneLabel::head:
        r.head += L[i];
        break;
      case BoneLabel::neck:
        r.neck += L[i];
        break;
      case BoneLabel::body:
        r.body += L[i];
        break;
      case BoneLabel::shoulder:
        r.shoulder += L[i];
        break;
      case BoneLabel::feet:
        r.feet += L[i];
        break;
      default:
        break;
    }
  }
  r.legs = leg_count(s);
  return r;
}

template <class Scalar>
Proportions<Scalar> proportions_from(const SetLengths<Scalar>& l) {
  Proportions<Scalar> p;
  p.head_ratio = (l.head + l.neck + l.body + l.leg()) / l.head;
  p.body_leg_ratio = l.leg() > 0 ? l.body / l.leg() : Scalar(0);
  p.shoulder_head_ratio = l.shoulder / l.head;
  return p;
}

/// True when bone j (an `other` bone) has a feet bone below it: a hip.
template <class Scalar>
bool leads_to_leg(const Skeleton<Scalar>& s, int j) {
  for (int c : s.children(j)) {
    const auto& cj = s.joints[static_cast<std::size_t>(c)];
    if (cj.label == BoneLabel::feet) return true;
    if (cj.label == BoneLabel::other && leads_to_leg(s, c)) return true;
  }
  return false;
}

}  // namespace detail

/// @brief Measures rho_H, rho_BF and delta_BH on a skeleton (symmetric pairs averaged).
/// @throws chibi::InvalidInput (invalid_skeleton) if the skeleton is invalid or has no head bone.
template <class Scalar>
Proportions<Scalar> measure_proportions(const Skeleton<Scalar>& s) {
  s.validate();
  return detail::proportions_from(detail::set_lengths(s, detail::symmetric_lengths(s)));
}

/// @brief Deforms a skeleton to the requested proportions (Eq. 1-2, closed form).
/// @param[in] s      the embedded skeleton (validated; needs a head bone, body bones and legs)
/// @param[in] params requested proportions; unset ones keep the input's
/// @return the deformed skeleton, per-bone scale factors and the measured proportions
/// @throws chibi::InvalidInput (invalid_argument) for meaningless parameters (rho_H <= 1,
///         rho_BF <= 0, delta_BH <= 0, NaN), (invalid_skeleton) for a skeleton without body or feet
///         bones. Values outside the paper's usual ranges only warn.
template <class Scalar>
SkeletonDeformation<Scalar> deform_skeleton(const Skeleton<Scalar>& s, const ProportionParams<Scalar>& params) {
  const char* fn = "deform_skeleton";
  s.validate();
  const auto L = detail::symmetric_lengths(s);
  const auto sets = detail::set_lengths(s, L);
  if (sets.legs == 0 || !(sets.feet > 0))
    detail::fail(ErrorCode::invalid_skeleton, fn, "the skeleton has no bone labelled feet (legs are needed for Eq. 1)");
  if (!(sets.body > 0))
    detail::fail(ErrorCode::invalid_skeleton, fn, "the skeleton has no bone labelled body (needed for Eq. 1)");
  SkeletonDeformation<Scalar> out;
  out.input = detail::proportions_from(sets);

  const Scalar rho_h = params.head_ratio;
  Scalar rho_bf = params.body_leg_ratio.value_or(out.input.body_leg_ratio);           // the rule's below if unset
  Scalar delta = params.shoulder_head_ratio.value_or(out.input.shoulder_head_ratio);  // set below if unset
  if (!std::isfinite(rho_h) || !(rho_h > Scalar(1)))
    detail::fail(ErrorCode::invalid_argument, fn, "head ratio rho_H must be a number > 1 (got ", rho_h, ")");
  if (!std::isfinite(rho_bf) || !(rho_bf > Scalar(0)))
    detail::fail(ErrorCode::invalid_argument, fn, "body-to-leg ratio rho_BF must be a number > 0 (got ", rho_bf, ")");
  if (params.shoulder_head_ratio && (!std::isfinite(delta) || !(delta > Scalar(0))))
    detail::fail(ErrorCode::invalid_argument, fn, "shoulder-to-head ratio delta_BH must be a number > 0 (got ", delta,
                 ")");
  if (rho_h < Scalar(1.5) || rho_h > Scalar(5))
    out.warnings.push_back(detail::cat("head ratio ", rho_h, " is outside the usual range [1.5, 5]"));
  if (params.body_leg_ratio && (rho_bf < Scalar(0.5) || rho_bf > Scalar(1.5)))
    out.warnings.push_back(detail::cat("body-to-leg ratio ", rho_bf, " is outside the usual range [0.5, 1.5]"));
  if (params.shoulder_head_ratio && (delta < Scalar(0.3) || delta > Scalar(1)))
    out.warnings.push_back(detail::cat("shoulder-to-head ratio ", delta, " is outside the usual range [0.3, 1]"));

  const Scalar X = (rho_h - Scalar(1)) * sets.head / (Scalar(1) + sets.neck / (sets.body + sets.leg()));
  Scalar leg_new = X / (Scalar(1) + rho_bf), body_new = rho_bf * leg_new;
  if (!params.body_leg_ratio && s.kind == TemplateKind::quadruped) {
    // the default for a quadruped: the legs follow the body's girth, s_F = sqrt(s_B) (as s_S),
    // not its length, so the belly keeps its height over the feet and the legs stay visible
    // (README): B s_B + F sqrt(s_B) = X, a quadratic in q = sqrt(s_B)
    const Scalar B = sets.body, F = sets.leg();
    const Scalar q = (std::sqrt(F * F + Scalar(4) * B * X) - F) / (Scalar(2) * B);
    body_new = B * q * q;
    leg_new = F * q;
    rho_bf = body_new / leg_new;
  }
  out.s_head = Scalar(1);
  out.s_neck = X / (sets.body + sets.leg());
  out.s_body = body_new / sets.body;
  out.s_feet = leg_new / sets.leg();
  if (params.shoulder_head_ratio) {
    out.s_shoulder = sets.shoulder > 0 ? delta * sets.head / sets.shoulder : Scalar(1);
    if (!(sets.shoulder > 0)) out.warnings.push_back("the skeleton has no shoulder bones: delta_BH is ignored");
  } else {
    // the default: the shoulders (and with them the girth, R_j of Eq. 4) follow the body's length
    // half way in log scale, s_S = sqrt(s_B): a shortened body comes out chubby, neither a slab
    // that keeps its width nor a stick that thins like its length; a human's shoulders at most
    // human_shoulder_head_cap head lengths wide (README "The method and the decisions taken")
    // The cap never makes a stick: it thins the trunk at most as much as the body is shortened
    // (s_S >= s_B, the trunk keeps its width over its height) and never below the input's width.
    out.s_shoulder = std::sqrt(out.s_body);
    if (s.kind == TemplateKind::human && params.human_shoulder_head_cap > Scalar(0) && sets.shoulder > 0)
      out.s_shoulder = std::max(std::min(out.s_shoulder, params.human_shoulder_head_cap * sets.head / sets.shoulder),
                                std::min(out.s_body, Scalar(1)));
    if (sets.shoulder > 0) delta = out.s_shoulder * sets.shoulder / sets.head;
  }
  // per-joint factor by label, in an order where parents come first
  const std::size_t n = s.joints.size();
  std::vector<Scalar> f(n, Scalar(1));
  std::vector<int> order;
  order.push_back(s.root());
  for (std::size_t k = 0; k < order.size(); ++k)
    for (int c : s.children(order[k])) order.push_back(c);
  for (int j : order) {
    const auto& jt = s.joints[static_cast<std::size_t>(j)];
    if (jt.parent < 0) continue;
    Scalar fac = Scalar(1);
    switch (jt.label) {
      case BoneLabel::head:
        fac = out.s_head;
        break;
      case BoneLabel::neck:
        fac = out.s_neck;
        break;
      case BoneLabel::body:
        fac = out.s_body;
        break;
      case BoneLabel::shoulder:
        fac = out.s_shoulder;
        break;
      case BoneLabel::feet:
        fac = out.s_feet;
        break;
      case BoneLabel::hand:
        fac = out.s_feet;
        break;
      case BoneLabel::other: {
        const auto& p = s.joints[static_cast<std::size_t>(jt.parent)];
        if (detail::leads_to_leg(s, j))
          fac = out.s_shoulder;
        else if (p.parent < 0)
          fac = out.s_body;
        else
          fac = f[static_cast<std::size_t>(jt.parent)];
        break;
      }
    }
    const Scalar o = params.label_scale_override[static_cast<std::size_t>(jt.label)];
    if (!std::isnan(o)) {
      if (!std::isfinite(o) || !(o > 0))
        detail::fail(ErrorCode::invalid_argument, fn, "scale override for label ", to_string(jt.label),
                     " must be > 0 (got ", o, ")");
      fac = o;
    }
    f[static_cast<std::size_t>(j)] = fac;
  }

  Skeleton<Scalar> d = s;
  for (int j : order) {
    const auto& jt = s.joints[static_cast<std::size_t>(j)];
    if (jt.parent < 0) continue;
    const Vec3<Scalar> dir = (jt.position - s.joints[static_cast<std::size_t>(jt.parent)].position).normalized();
    d.joints[static_cast<std::size_t>(j)].position =
        d.joints[static_cast<std::size_t>(jt.parent)].position +
        dir * (f[static_cast<std::size_t>(j)] * L[static_cast<std::size_t>(j)]);
  }
  // keep the lowest foot joint's height
  const Vec3<Scalar> up = axis_vector<Scalar>(params.up);
  Scalar low_in = std::numeric_limits<Scalar>::max(), low_out = std::numeric_limits<Scalar>::max();
  for (std::size_t j = 0; j < n; ++j)
    if (s.joints[j].parent >= 0 && s.joints[j].label == BoneLabel::feet) {
      low_in = std::min(low_in, s.joints[j].position.dot(up));
      low_out = std::min(low_out, d.joints[j].position.dot(up));
    }
  for (auto& j : d.joints) j.position += up * (low_in - low_out);

  out.bone_scale.clear();
  for (std::size_t j = 0; j < n; ++j)
    if (s.joints[j].parent >= 0)
      out.bone_scale.push_back(d.bone_length(static_cast<int>(j)) / s.bone_length(static_cast<int>(j)));
  out.requested = {rho_h, rho_bf, delta};
  if (!(sets.shoulder > 0)) out.requested.shoulder_head_ratio = out.input.shoulder_head_ratio;
  out.achieved = detail::proportions_from(detail::set_lengths(d, detail::symmetric_lengths(d)));
  for (const auto& j : d.joints)
    if (!j.position.allFinite())
      detail::fail(ErrorCode::invalid_argument, fn, "the deformation produced a non-finite joint '", j.name, "'");
  out.deformed = std::move(d);
  return out;
}

}  // namespace chibi
