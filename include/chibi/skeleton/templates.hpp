#pragma once
/// @file skeleton/templates.hpp
/// @brief The human and quadruped skeleton templates of Fig. 3 (Shen et al. 2012), with joint names.
///
/// Coordinates: +Y up, the character faces +Z, its left side is +X, feet at y = 0, height 1.
///
/// Human (17 joints; bone label in brackets is that of the bone from the parent):
///   pelvis (root) -> spine [body] -> chest [body] -> neck [neck] -> head [head]
///   chest -> shoulder_l [shoulder] -> elbow_l [hand] -> wrist_l [hand]   (and _r)
///   pelvis -> hip_l [other] -> knee_l [feet] -> ankle_l [feet]           (and _r)
/// Quadruped (17 joints, 18 with the tail):
///   pelvis (root, at the hind hips) -> spine [body] -> chest [body] -> neck [neck] -> head [head]
///   chest -> shoulder_l [shoulder] -> elbow_l [feet] -> forefoot_l [feet]  (and _r)
///   pelvis -> hip_l [other] -> knee_l [feet] -> hindfoot_l [feet]          (and _r)
///   pelvis -> tail [other]                                                 (optional)
/// "head" is the top of the head (human) or the snout end (quadruped); "neck" is the head's base.
/// The templates are what embedding fits and what the built-in samples are built around; a user's
/// skeleton may have more joints per chain (legs of two bones or more, extra spine joints, toes).

#include "chibi/skeleton/skeleton.hpp"

#include <array>
#include <string>
#include <vector>

namespace chibi {

/// @brief The canonical human template (T-pose, height 1, see the file comment).
template <class Scalar = double>
Skeleton<Scalar> human_template() {
  using V = Vec3<Scalar>;
  auto v = [](double x, double y, double z) { return V(Scalar(x), Scalar(y), Scalar(z)); };
  Skeleton<Scalar> s;
  s.kind = TemplateKind::human;
  const int pelvis = s.add("pelvis", v(0, 0.50, 0), -1, BoneLabel::other);
  const int spine = s.add("spine", v(0, 0.62, 0), pelvis, BoneLabel::body);
  const int chest = s.add("chest", v(0, 0.74, 0), spine, BoneLabel::body);
  const int neck = s.add("neck", v(0, 0.84, 0), chest, BoneLabel::neck);
  s.add("head", v(0, 1.0, 0), neck, BoneLabel::head);
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1.0 : -1.0;
    const std::string sfx = side == 0 ? "_l" : "_r";
    const int sh = s.add("shoulder" + sfx, v(0.17 * x, 0.77, 0), chest, BoneLabel::shoulder);
    const int el = s.add("elbow" + sfx, v(0.40 * x, 0.77, 0), sh, BoneLabel::hand);
    s.add("wrist" + sfx, v(0.62 * x, 0.77, 0), el, BoneLabel::hand);
  }
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1.0 : -1.0;
    const std::string sfx = side == 0 ? "_l" : "_r";
    const int hip = s.add("hip" + sfx, v(0.09 * x, 0.50, 0), pelvis, BoneLabel::other);
    const int kn = s.add("knee" + sfx, v(0.09 * x, 0.27, 0.01), hip, BoneLabel::feet);
    s.add("ankle" + sfx, v(0.09 * x, 0.05, 0), kn, BoneLabel::feet);
  }
  return s;
}

/// @brief The canonical quadruped template (standing, facing +Z, height 1, see the file comment).
template <class Scalar = double>
Skeleton<Scalar> quadruped_template(bool with_tail = true) {
  using V = Vec3<Scalar>;
  auto v = [](double x, double y, double z) { return V(Scalar(x), Scalar(y), Scalar(z)); };
  Skeleton<Scalar> s;
  s.kind = TemplateKind::quadruped;
  const int pelvis = s.add("pelvis", v(0, 0.62, -0.40), -1, BoneLabel::other);
  const int spine = s.add("spine", v(0, 0.64, -0.02), pelvis, BoneLabel::body);
  const int chest = s.add("chest", v(0, 0.64, 0.36), spine, BoneLabel::body);
  const int neck = s.add("neck", v(0, 0.84, 0.58), chest, BoneLabel::neck);
  s.add("head", v(0, 0.86, 0.86), neck, BoneLabel::head);
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1.0 : -1.0;
    const std::string sfx = side == 0 ? "_l" : "_r";
    const int sh = s.add("shoulder" + sfx, v(0.12 * x, 0.60, 0.36), chest, BoneLabel::shoulder);
    const int el = s.add("elbow" + sfx, v(0.12 * x, 0.32, 0.37), sh, BoneLabel::feet);
    s.add("forefoot" + sfx, v(0.12 * x, 0.04, 0.36), el, BoneLabel::feet);
  }
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1.0 : -1.0;
    const std::string sfx = side == 0 ? "_l" : "_r";
    const int hip = s.add("hip" + sfx, v(0.12 * x, 0.60, -0.40), pelvis, BoneLabel::other);
    const int kn = s.add("knee" + sfx, v(0.12 * x, 0.32, -0.42), hip, BoneLabel::feet);
    s.add("hindfoot" + sfx, v(0.12 * x, 0.04, -0.40), kn, BoneLabel::feet);
  }
  if (with_tail) s.add("tail", v(0, 0.55, -0.72), pelvis, BoneLabel::other);
  return s;
}

/// @brief The template of the given kind (custom is not a template: throws).
/// @throws chibi::InvalidInput (invalid_argument) for TemplateKind::custom.
template <class Scalar = double>
Skeleton<Scalar> make_template(TemplateKind kind) {
  if (kind == TemplateKind::human) return human_template<Scalar>();
  if (kind == TemplateKind::quadruped) return quadruped_template<Scalar>();
  detail::fail(ErrorCode::invalid_argument, "make_template",
               "'custom' is not a template (expected human or quadruped)");
}

}  // namespace chibi
