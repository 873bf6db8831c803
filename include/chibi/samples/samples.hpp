#pragma once
/// @file samples/samples.hpp
/// @brief Built-in sample characters with ground-truth skeletons: a human and a quadruped.
///
/// Each sample is a closed, oriented, genus-0 2-manifold triangle mesh (one component, a few
/// thousand vertices) made deterministically from a smooth implicit solid: the polynomial smooth
/// union of round cones (limbs, neck, tail) and ellipsoids (torso, head, hands, feet, paws, nose,
/// ears), sampled on a regular grid, polygonized by marching tetrahedra and remeshed isotropically
/// onto the implicit surface (detail/implicit_surface.hpp, detail/marching_tetrahedra.hpp,
/// detail/implicit_remesh.hpp). The skeleton is the one the solid is built around: its joints are
/// on the axes of the limb primitives, so they are inside the mesh, and it has exactly the joints,
/// parents, labels and kind of human_template() / quadruped_template(tail), in the same order.
///
/// Conventions (those of skeleton/templates.hpp): +Y up, the character faces +Z, its left is +X,
/// the lowest point of the mesh is at y = 0. "head" is the top of the head (human) or the snout end
/// (quadruped), a little below the surface; "neck" is the base of the head, so
/// |head - neck| is the head length L(B_H) of Eq. 1 (Shen et al. 2012).
///
/// The same parameters always give the same arrays (no randomness, fixed loop orders, all
/// computed in double and cast to Scalar at the end), so float and double samples agree.

#include "chibi/samples/detail/implicit_remesh.hpp"
#include "chibi/samples/detail/implicit_surface.hpp"
#include "chibi/samples/detail/marching_tetrahedra.hpp"
#include "chibi/error.hpp"
#include "chibi/mesh/traits.hpp"
#include "chibi/skeleton/skeleton.hpp"
#include "chibi/skeleton/templates.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace chibi::samples {

/// @brief Parameters of the human sample. Lengths are in the mesh's units; ranges are checked.
///
/// `resolution` sets the density: the implicit solid is sampled with at least `resolution` grid
/// cells along the height (up to twice as many when the thinnest limbs need it; radii are never
/// below 1.3 cells), and the final mesh has edges of about 1.25 height / resolution, shorter on
/// thin or strongly curved parts. The vertex count grows like resolution^2 (defaults: ~4,700 for
/// the human, ~5,500 for the quadruped).
struct HumanParams {
  double height = 1.8;           ///< total height (feet at y = 0, top of the head at y = height); > 0
  double head_ratio = 6.5;       ///< height / head length |head - neck| (the character's rho_H); [1.5, 10]
  double arm_angle_deg = 0;      ///< arms below the horizontal: 0 T-pose, 45 A-pose, 75 arms down; [0, 75]
  double leg_spread_deg = 0;     ///< each leg away from the vertical, in the frontal plane; [0, 30]
  double shoulder_width = 0.22;  ///< distance between the shoulder joints / height; [0.12, 0.4]
  double limb_thickness = 1;     ///< scale of the arm and leg radii; [0.5, 2]
  double body_leg_ratio = 0.55;  ///< body bones (pelvis-spine-chest) / leg bones (hip-knee-ankle), rho_BF; [0.3, 2]
  int resolution = 96;           ///< grid cells along the height (see above); [48, 256]
};

/// @brief Parameters of the quadruped sample. The four proportions are relative lengths: the
/// animal is laid out with them and then scaled uniformly so that its total height is `height`
/// (with the defaults the scale is close to 1, so they are then close to fractions of the height).
struct QuadrupedParams {
  double height = 1.0;        ///< total height (paws at y = 0, top of the head or ears at y = height); > 0
  double body_length = 0.76;  ///< pelvis (hind hips) to chest (shoulders), along z; [0.3, 1.5]
  double leg_length = 0.56;   ///< vertical drop from the hip / shoulder joints to the foot joints; [0.25, 1]
  double neck_length = 0.30;  ///< chest to neck (base of the head); [0.1, 0.6]
  double head_size = 0.28;    ///< head length, neck to snout end; [0.12, 0.5]
  bool tail = true;           ///< add a tail (and the template's "tail" joint)
  double limb_thickness = 1;  ///< scale of the leg and tail radii; [0.5, 2]
  int resolution = 64;        ///< grid cells along the height (see HumanParams); [48, 256]
};

/// @brief A sample character: a closed manifold mesh and its ground-truth skeleton.
template <class Scalar = double>
struct Sample {
  MeshData<Scalar> mesh;      ///< #V by 3 positions, #F by 3 triangles (counter-clockwise from outside)
  Skeleton<Scalar> skeleton;  ///< same joints, parents, labels and kind as the matching template
};

}  // namespace chibi::samples

#include "chibi/samples/detail/characters.hpp"  // after Sample, which it builds

namespace chibi::samples {

/// @brief The human sample: head, neck, torso, two arms with hands, two legs with feet; standing.
///
/// Layout (H = height, L_H = H / head_ratio): the head joint is 0.05 L_H below the top of the
/// head, the neck joint L_H below it at the chin; the rest of the body (R = neck joint height /
/// 1.05) gives the neck bone 0.12 R, the ankles 0.05 R above the floor, and splits the remainder
/// between the body bones and the leg bones by body_leg_ratio. Arms (upper arm 0.2 R, forearm
/// 0.165 R, hand 0.115 R) hang from shoulder joints shoulder_width * H apart, rotated by
/// arm_angle_deg below the horizontal in the frontal plane. Limb radii scale with R and
/// limb_thickness. The face (nose) points to +Z.
/// @tparam Scalar float or double
/// @param[in] p parameters (see HumanParams for meanings and ranges)
/// @return mesh (#V by 3, #F by 3; a few thousand vertices at the default resolution) and skeleton
/// @throws chibi::InvalidInput (invalid_argument) naming the parameter when one is NaN or out of
///         range, or when the parameters make parts touch at this resolution (message says so).
template <class Scalar = double>
Sample<Scalar> human(const HumanParams& p = {}) {
  namespace si = chibi::detail::sample_impl;
  using si::Vec;
  const char* fn = "samples::human";
  si::check_positive(fn, "HumanParams::height", p.height);
  si::check_range(fn, "HumanParams::head_ratio", p.head_ratio, 1.5, 10);
  si::check_range(fn, "HumanParams::arm_angle_deg", p.arm_angle_deg, 0, 75);
  si::check_range(fn, "HumanParams::leg_spread_deg", p.leg_spread_deg, 0, 30);
  si::check_range(fn, "HumanParams::shoulder_width", p.shoulder_width, 0.12, 0.4);
  si::check_range(fn, "HumanParams::limb_thickness", p.limb_thickness, 0.5, 2);
  si::check_range(fn, "HumanParams::body_leg_ratio", p.body_leg_ratio, 0.3, 2);
  si::check_resolution(fn, "HumanParams::resolution", p.resolution);

  const double H = p.height, t = p.limb_thickness;
  const double Lh = H / p.head_ratio, e = 0.05 * Lh;
  const double y_head = H - e, y_neck = y_head - Lh;
  const double R = y_neck / 1.05, ankle_y = 0.05 * R;
  const double L_N = 0.12 * R, y_chest = y_neck - L_N;
  const double T = y_chest - ankle_y;  // body bones + vertical extent of the legs
  const double s = si::deg(p.leg_spread_deg), cs = std::cos(s), ts = std::tan(s);
  const double knee_fwd = 0.012 * R;
  auto leg_len = [&](double V) { return 2 * std::sqrt((V / (2 * cs)) * (V / (2 * cs)) + knee_fwd * knee_fwd); };
  double v_lo = 0, v_hi = T;  // V + rho_BF * leg_len(V) = T, increasing in V
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (v_lo + v_hi);
    if (mid + p.body_leg_ratio * leg_len(mid) < T)
      v_lo = mid;
    else
      v_hi = mid;
  }
  const double V = 0.5 * (v_lo + v_hi);
  const double y_pelvis = ankle_y + V, L_B = y_chest - y_pelvis;
  // grid: at least `resolution` cells along the height, finer when the thinnest limb needs it;
  // radii are never thinner than the grid resolves
  const double edge = 1.25 * H / p.resolution;
  const double r_thin = std::min({0.022 * R * t, 0.019 * R * (0.6 + 0.4 * t), 0.024 * R * t});
  const double h = std::max(0.5 * H / p.resolution, std::min(H / p.resolution, 0.8 * r_thin));
  const double rmin = 1.3 * h;
  auto rad = [&](double r) { return std::max(r, rmin); };
  const double hip_x = R * (0.06 + 0.035 * t);
  const double r_thigh = rad(0.062 * R * t), r_knee = rad(0.040 * R * t), r_ankle = rad(0.024 * R * t);
  const double r_shoulder = rad(0.043 * R * t), r_elbow = rad(0.031 * R * t), r_wrist = rad(0.022 * R * t);
  const double sw = p.shoulder_width * H;
  const double y_sh = y_chest + 0.3 * L_N;
  const double th = si::deg(p.arm_angle_deg);

  si::Layout L;
  L.set("pelvis", Vec(0, y_pelvis, 0));
  L.set("spine", Vec(0, y_pelvis + 0.5 * L_B, 0));
  L.set("chest", Vec(0, y_chest, 0));
  L.set("neck", Vec(0, y_neck, 0));
  L.set("head", Vec(0, y_head, 0));
  const double L_ua = 0.2 * R, L_fa = 0.165 * R, L_hand = 0.115 * R;
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1.0 : -1.0;
    const std::string sfx = side == 0 ? "_l" : "_r";
    const Vec sh(sx * 0.5 * sw, y_sh, 0);
    const Vec d(sx * std::cos(th), -std::sin(th), 0);
    L.set("shoulder" + sfx, sh);
    L.set("elbow" + sfx, sh + L_ua * d + Vec(0, 0, -0.008 * R));
    L.set("wrist" + sfx, sh + (L_ua + L_fa) * d);
  }
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1.0 : -1.0;
    const std::string sfx = side == 0 ? "_l" : "_r";
    const Vec hip(sx * hip_x, y_pelvis, 0);
    L.set("hip" + sfx, hip);
    L.set("knee" + sfx, hip + Vec(sx * 0.5 * V * ts, -0.5 * V, knee_fwd));
    L.set("ankle" + sfx, hip + Vec(sx * V * ts, -V, 0));
  }

  chibi::detail::ImplicitSolid S;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  // torso: hips, waist, chest, shoulder line
  S.add_ellipsoid(Vec(0, y_pelvis + 0.02 * R, -0.006 * R), I, Vec(hip_x + 0.3 * r_thigh, 0.11 * R, 0.078 * R), 0,
                  0.075 * R);
  S.add_ellipsoid(Vec(0, y_pelvis + 0.55 * L_B, 0.004 * R), I, Vec(0.1 * R, 0.6 * L_B, 0.072 * R), 0.08 * R, 0.072 * R);
  // the chest leaves room for arms hanging at 75 degrees (upper arm inside x = sw / 2 - 0.055 R)
  const double chest_x = std::max(0.085 * R, 0.5 * sw - 0.055 * R);
  S.add_ellipsoid(Vec(0, y_chest - 0.075 * R, 0.01 * R), I, Vec(chest_x, 0.135 * R, 0.082 * R), 0.06 * R, 0.08 * R);
  const double r_bar = std::max(0.8 * r_shoulder, rad(0.035 * R));
  S.add_round_cone(Vec(-0.5 * sw, y_sh, -0.006 * R), Vec(0.5 * sw, y_sh, -0.006 * R), r_bar, r_bar, 0.04 * R);
  // neck and head
  const double r_neck = rad(std::min(0.045 * R, 0.22 * Lh));
  S.add_round_cone(Vec(0, y_chest - 0.02 * R, 0), Vec(0, y_neck + 0.35 * Lh, -0.02 * Lh), r_neck * 1.1, r_neck,
                   0.04 * R);
  S.add_ellipsoid(Vec(0, H - 0.42 * Lh, 0.02 * Lh), I, Vec(0.38, 0.42, 0.45) * Lh, std::min(0.05 * R, 0.15 * Lh),
                  0.38 * Lh);
  S.add_ellipsoid(Vec(0, y_neck + 0.32 * Lh, 0.07 * Lh), I, Vec(0.30, 0.32, 0.36) * Lh, 0.1 * Lh, 0.3 * Lh);
  S.add_ellipsoid(Vec(0, y_neck + 0.42 * Lh, 0.44 * Lh), I, Vec(0.055, 0.085, 0.07) * Lh, 0.04 * Lh, 0.07 * Lh);
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1.0 : -1.0;
    S.add_ellipsoid(Vec(sx * 0.37 * Lh, y_neck + 0.55 * Lh, -0.02 * Lh), I, Vec(0.05, 0.11, 0.07) * Lh, 0.03 * Lh,
                    0.07 * Lh);
  }
  // arms
  for (int side = 0; side < 2; ++side) {
    const std::string sfx = side == 0 ? "_l" : "_r";
    const Vec sh = L.get("shoulder" + sfx), el = L.get("elbow" + sfx), wr = L.get("wrist" + sfx);
    const Vec d = (wr - sh).normalized();
    S.add_ellipsoid(sh, I, Vec::Constant(r_shoulder), 0.045 * R, r_shoulder);
    S.add_round_cone(sh, el, r_shoulder, r_elbow, 0.055 * R);
    S.add_round_cone(el, wr, 1.05 * r_elbow, r_wrist, 0.015 * R);
    const Eigen::Matrix3d fr = si::frame(d, Vec(0, 0, 1));
    const double hand_w = rad(0.045 * R * (0.75 + 0.25 * t)), hand_t = rad(0.019 * R * (0.6 + 0.4 * t));
    S.add_ellipsoid(wr + 0.5 * L_hand * d, fr, Vec(0.5 * L_hand, hand_w, hand_t), 0.015 * R, hand_t);
  }
  // legs
  for (int side = 0; side < 2; ++side) {
    const std::string sfx = side == 0 ? "_l" : "_r";
    const Vec hip = L.get("hip" + sfx), kn = L.get("knee" + sfx), an = L.get("ankle" + sfx);
    S.add_round_cone(hip, kn, r_thigh, r_knee, 0.05 * R);
    S.add_round_cone(kn, an, r_knee, r_ankle, 0.015 * R);
    const Vec shin = (an - kn).normalized();
    S.add_ellipsoid(kn + 0.3 * (an - kn) + Vec(0, 0, -0.012 * R * t), si::frame(shin, Vec(1, 0, 0)),
                    Vec(0.12 * R, 0.036 * R * t, 0.04 * R * t).cwiseMax(Vec::Constant(rmin)), 0.02 * R, r_knee);
    const double fs = 0.7 + 0.3 * t;
    const double hf = std::max(0.028 * R * fs, rmin);
    S.add_ellipsoid(Vec(an(0), hf, an(2) + 0.045 * R), I, Vec(rad(0.036 * R * fs), hf, 0.09 * R), 0.02 * R, hf);
  }
  const MeshData<double> mesh = si::polygonize(S, h, edge, fn);
  return si::finish<Scalar>(mesh, L, human_template<double>(), fn, "human");
}

/// @brief The quadruped sample: body, neck, head with snout and ears, four legs with paws, and an
/// optional tail; standing, facing +Z.
///
/// Layout (design units, then scaled uniformly to `height`): foot joints 0.045 above the floor,
/// hip and shoulder joints leg_length above them, pelvis at the hind hips (z = -body_length / 2),
/// chest at the shoulders (z = +body_length / 2), the neck rising 48 degrees forward to the base of
/// the head, the head bone nearly horizontal to the snout end, the tail rising backwards.
/// @tparam Scalar float or double
/// @param[in] p parameters (see QuadrupedParams for meanings and ranges)
/// @return mesh (#V by 3, #F by 3) and skeleton (quadruped_template(p.tail)'s joints)
/// @throws chibi::InvalidInput (invalid_argument) naming the parameter when one is NaN or out of
///         range, or when the parameters make parts touch at this resolution (message says so).
template <class Scalar = double>
Sample<Scalar> quadruped(const QuadrupedParams& p = {}) {
  namespace si = chibi::detail::sample_impl;
  using si::Vec;
  const char* fn = "samples::quadruped";
  si::check_positive(fn, "QuadrupedParams::height", p.height);
  si::check_range(fn, "QuadrupedParams::body_length", p.body_length, 0.3, 1.5);
  si::check_range(fn, "QuadrupedParams::leg_length", p.leg_length, 0.25, 1);
  si::check_range(fn, "QuadrupedParams::neck_length", p.neck_length, 0.1, 0.6);
  si::check_range(fn, "QuadrupedParams::head_size", p.head_size, 0.12, 0.5);
  si::check_range(fn, "QuadrupedParams::limb_thickness", p.limb_thickness, 0.5, 2);
  si::check_resolution(fn, "QuadrupedParams::resolution", p.resolution);

  // ---- design units
  const double t = p.limb_thickness, hs = p.head_size;
  const double foot_y = 0.045;
  const double y_hip = foot_y + p.leg_length;
  const double zp = -0.5 * p.body_length, zc = 0.5 * p.body_length;
  const double leg_x = 0.1 + 0.02 * t;
  const double na = si::deg(48), ha = si::deg(4), ta = si::deg(35);
  si::Layout L;
  const Vec pelvis(0, y_hip + 0.02, zp), chest(0, y_hip + 0.04, zc);
  const Vec neck = chest + p.neck_length * Vec(0, std::sin(na), std::cos(na));
  const Vec hdir(0, std::sin(ha), std::cos(ha));
  const Vec head = neck + hs * hdir;
  L.set("pelvis", pelvis);
  L.set("spine", Vec(0, y_hip + 0.05, 0.5 * (zp + zc)));
  L.set("chest", chest);
  L.set("neck", neck);
  L.set("head", head);
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1.0 : -1.0;
    const std::string sfx = side == 0 ? "_l" : "_r";
    L.set("shoulder" + sfx, Vec(sx * leg_x, y_hip, zc));
    L.set("elbow" + sfx, Vec(sx * leg_x, y_hip - 0.5 * p.leg_length, zc + 0.015));
    L.set("forefoot" + sfx, Vec(sx * leg_x, foot_y, zc));
  }
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1.0 : -1.0;
    const std::string sfx = side == 0 ? "_l" : "_r";
    L.set("hip" + sfx, Vec(sx * leg_x, y_hip, zp));
    L.set("knee" + sfx, Vec(sx * leg_x, y_hip - 0.5 * p.leg_length, zp - 0.03));
    L.set("hindfoot" + sfx, Vec(sx * leg_x, foot_y, zp));
  }
  const Vec tail_base(0, y_hip + 0.07, zp - 0.08);
  const Vec tail_dir = Vec(0, std::sin(ta), -std::cos(ta));
  const double tail_len = 0.32;
  if (p.tail) L.set("tail", tail_base + tail_len * tail_dir);

  // primitives in design units, scaled below
  chibi::detail::ImplicitSolid D;
  auto cone = [&](const Vec& a, const Vec& b, double ra, double rb, double k) { D.add_round_cone(a, b, ra, rb, k); };
  auto ell = [&](const Vec& c, const Eigen::Matrix3d& ax, const Vec& r, double k, double feature) {
    D.add_ellipsoid(c, ax, r, k, feature);
  };
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  // body: rump, barrel, deep chest
  ell(Vec(0, y_hip + 0.03, zp + 0.01), I, Vec(leg_x + 0.02, 0.12, 0.14), 0, 0.12);
  cone(Vec(0, y_hip + 0.04, zp + 0.05), Vec(0, y_hip + 0.03, zc - 0.02), 0.12, 0.135, 0.08);
  ell(Vec(0, y_hip + 0.01, zc), I, Vec(leg_x + 0.025, 0.15, 0.15), 0.08, 0.13);
  // neck, cranium, snout, nose, ears
  const double r_neck_top = 0.25 * hs;
  cone(chest + Vec(0, -0.02, -0.02), neck + 0.12 * hs * hdir, 0.1, r_neck_top, 0.06);
  const Vec cran = neck + 0.25 * hs * hdir + Vec(0, 0.09 * hs, 0);
  ell(cran, I, Vec(0.34, 0.32, 0.36) * hs, 0.25 * hs, 0.32 * hs);
  const double r_tip = 0.13 * hs;
  const Vec snout_end = head - 0.5 * r_tip * hdir;
  cone(cran + Vec(0, -0.06 * hs, 0.05 * hs), snout_end, 0.23 * hs, r_tip, 0.12 * hs);
  ell(snout_end + 0.75 * r_tip * hdir + Vec(0, 0.45 * r_tip, 0), I, Vec::Constant(0.45 * r_tip), 0.3 * r_tip, r_tip);
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1.0 : -1.0;
    const Vec up = Vec(sx * 0.35, 1, -0.15).normalized();
    const Eigen::Matrix3d fr = si::frame(up, Vec(0, 0, 1));
    ell(cran + Vec(sx * 0.19 * hs, 0.3 * hs, -0.1 * hs), fr, Vec(0.2, 0.12, 0.05) * hs, 0.06 * hs, 0.07 * hs);
  }
  // legs and paws
  for (int side = 0; side < 2; ++side) {
    const std::string sfx = side == 0 ? "_l" : "_r";
    const Vec sh = L.get("shoulder" + sfx), el = L.get("elbow" + sfx), ff = L.get("forefoot" + sfx);
    cone(sh + Vec(0, 0.03, 0), el, 0.065 * t, 0.038 * t, 0.05);
    cone(el, ff, 0.038 * t, 0.03 * t, 0.02);
    const double ps = 0.7 + 0.3 * t;
    ell(Vec(ff(0), 0.04, ff(2) + 0.025), I, Vec(0.042 * ps, 0.04, 0.06 * ps), 0.02, 0.04);
  }
  for (int side = 0; side < 2; ++side) {
    const std::string sfx = side == 0 ? "_l" : "_r";
    const Vec hp = L.get("hip" + sfx), kn = L.get("knee" + sfx), hf = L.get("hindfoot" + sfx);
    cone(hp + Vec(0, 0.03, 0), kn, 0.08 * t, 0.042 * t, 0.05);
    cone(kn, hf, 0.042 * t, 0.03 * t, 0.02);
    const double ps = 0.7 + 0.3 * t;
    ell(Vec(hf(0), 0.04, hf(2) + 0.025), I, Vec(0.042 * ps, 0.04, 0.06 * ps), 0.02, 0.04);
  }
  if (p.tail) cone(tail_base, L.get("tail") + 0.02 * tail_dir, 0.045 * t, 0.025 * t, 0.04);

  // ---- scale to the requested height (top of the primitives; paws rest on y = 0)
  const double sc = p.height / D.top();
  const double edge = 1.25 * p.height / p.resolution;
  const double h = std::max(0.5 * p.height / p.resolution, std::min(p.height / p.resolution, 0.8 * sc * 0.025 * t));
  chibi::detail::ImplicitSolid S = D.scaled(sc, 1.3 * h);
  for (auto& j : L.joints) j.second *= sc;
  const MeshData<double> mesh = si::polygonize(S, h, edge, fn);
  return si::finish<Scalar>(mesh, L, quadruped_template<double>(p.tail), fn, "quadruped");
}

}  // namespace chibi::samples
