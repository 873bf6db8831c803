#pragma once
// The Stylizer's default R_j of Eq. 4 for skin(), built independently of it: s_S on the body, 1 on
// the head, sqrt(s_S) on the limbs (limb_radial_exponent 1/2), and along a neck bone from s_S at
// its parent end to 1 at the head (R_end).
#include <chibi/skeleton/skeleton.hpp>

#include <cmath>
#include <vector>

namespace chibi_test {

template <class T>
void default_radial(const chibi::Skeleton<T>& skel, T s_shoulder, std::vector<T>& R, std::vector<T>& R_end) {
  const auto bones = skel.bones();
  R.assign(skel.bone_count(), s_shoulder);
  for (std::size_t b = 0; b < bones.size(); ++b) {
    const auto l = skel.joints[std::size_t(bones[b].child)].label;
    if (l == chibi::BoneLabel::head) R[b] = T(1);
    if (l == chibi::BoneLabel::hand || l == chibi::BoneLabel::feet) R[b] = std::sqrt(s_shoulder);
  }
  R_end = R;
  for (std::size_t b = 0; b < bones.size(); ++b)
    if (skel.joints[std::size_t(bones[b].child)].label == chibi::BoneLabel::neck) R_end[b] = T(1);
}

}  // namespace chibi_test
