#pragma once
/// @file weights/skin.hpp
/// @brief The modified linear blend skinning of Eq. 4 (Shen et al. 2012, Sec. 3.3.1), its one
/// home: the kernel behind skin() and behind Stylizer's skinned positions v*.
///
/// Decision (README): Eq. 4 is used in the form
///     v*_i = sum_j w_j(v_i) { a'_j + e_j(v_i) (b'_j - a'_j) + R_j (v_i - proj_j(v_i)) },
/// which equals the printed form when e_j = t_j and is the only one that reproduces Fig. 7 with
/// the emphasized joint weights of Eq. 10. R_j is the radial scale of bone j (the paper: s_S for
/// every bone but the head, 1 for the head).
///
/// Everything that does not depend on the deformed skeleton is computed once (Skinning's
/// constructor): the rows [W, W o E] and, per group of bones sharing a radial scale, the offsets
/// Q_g(i) = sum_{j in g} w_j(v_i) (v_i - proj_j(v_i)). A new deformed skeleton then costs one pass:
///     v*_i = [W, W o E]_i [A'; D'] + sum_g R_g Q_g(i),   A' = joint a'_j per bone, D' = b'_j - a'_j.

#include "chibi/geometry/parallel.hpp"
#include "chibi/geometry/segment.hpp"
#include "chibi/skeleton/skeleton.hpp"

#include <Eigen/Core>

#include <vector>

namespace chibi {

/// @brief Dense per-vertex, per-bone values (#V by #bones).
template <class Scalar>
using VertexBoneMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;

/// @brief One bone's term of Eq. 4 (and of Eq. 11 with radial = R_j (S_E r_j + 1)): the point at
/// parameter e on the deformed bone [a2, b2] plus the scaled offset of the vertex from the bone.
template <class Scalar>
Vec3<Scalar> skinned_bone_point(const Vec3<Scalar>& a2, const Vec3<Scalar>& b2, Scalar e, Scalar radial,
                                const Vec3<Scalar>& offset) {
  return a2 + e * (b2 - a2) + radial * offset;
}

/// @brief Eq. 4 for one rest skeleton and its weights; apply() skins for any deformed skeleton.
template <class Scalar>
class Skinning {
 public:
  Skinning() = default;

  /// @param[in] V #V by 3 rest positions; @param[in] rest the rest skeleton
  /// @param[in] W #V by #bones bone weights; @param[in] E #V by #bones joint weights (Eq. 5 or 10)
  /// @param[in] group per bone, the index of its radial-scale group (0 .. groups-1)
  /// @param[in] group_end optional, per bone: -1, or a second group for the bone's child end. The
  ///            bone's radial scale then runs from its group's at the parent joint to this one's
  ///            at the child joint, linearly in the closest point's parameter t along the bone
  ///            (the offset is split as (1 - t) Q_group + t Q_group_end).
  /// @throws chibi::InvalidInput on a shape mismatch or a group index out of range.
  Skinning(const Positions<Scalar>& V, const Skeleton<Scalar>& rest, const VertexBoneMatrix<Scalar>& W,
           const VertexBoneMatrix<Scalar>& E, const std::vector<int>& group, const std::vector<int>& group_end = {})
      : bones_(rest.bones()) {
    const Eigen::Index nb = static_cast<Eigen::Index>(bones_.size());
    if (W.rows() != V.rows() || W.cols() != nb || group.size() != bones_.size() ||
        (!group_end.empty() && group_end.size() != bones_.size()))
      detail::fail(ErrorCode::invalid_argument, "skin", "shape mismatch: V ", V.rows(), ", W ", W.rows(), "x", W.cols(),
                   ", groups ", group.size(), " and ", group_end.size(), ", bones ", nb);
    int groups = 0;
    const int max_groups = 2 * static_cast<int>(group.size());
    for (std::size_t b = 0; b < group.size(); ++b) {
      const int g = group[b], ge = group_end.empty() ? -1 : group_end[b];
      if (g < 0 || g >= max_groups || ge < -1 || ge >= max_groups)
        detail::fail(ErrorCode::invalid_argument, "skin", "radial group ", g < 0 || g >= max_groups ? g : ge,
                     " of bone ", b, " out of range");
      groups = std::max(groups, std::max(g, ge) + 1);
    }
    Q_.assign(static_cast<std::size_t>(groups), Positions<Scalar>::Zero(V.rows(), 3));
    for (Eigen::Index b = 0; b < nb; ++b) {
      const auto& bb = bones_[static_cast<std::size_t>(b)];
      const Vec3<Scalar> a = rest.joints[static_cast<std::size_t>(bb.parent)].position;
      const Vec3<Scalar> c = rest.joints[static_cast<std::size_t>(bb.child)].position;
      auto& Q = Q_[static_cast<std::size_t>(group[static_cast<std::size_t>(b)])];
      const int ge = group_end.empty() ? -1 : group_end[static_cast<std::size_t>(b)];
      for (Eigen::Index i = 0; i < V.rows(); ++i) {
        const Scalar w = W(i, b);
        if (w == Scalar(0)) continue;
        const Vec3<Scalar> v = V.row(i).transpose();
        const auto sp = geometry::closest_point_on_segment(v, a, c);
        const Vec3<Scalar> off = w * (v - sp.point);
        if (ge < 0) {
          Q.row(i) += off.transpose();
        } else {
          Q.row(i) += ((Scalar(1) - sp.t) * off).transpose();
          Q_[static_cast<std::size_t>(ge)].row(i) += (sp.t * off).transpose();
        }
      }
    }
    set_joint_weights(W, E);
  }

  /// @brief New joint weights (a changed stretch set, Eq. 10); the bone weights stay.
  /// @throws chibi::InvalidInput on a shape mismatch.
  void set_joint_weights(const VertexBoneMatrix<Scalar>& W, const VertexBoneMatrix<Scalar>& E) {
    const Eigen::Index nb = static_cast<Eigen::Index>(bones_.size());
    if (E.rows() != W.rows() || E.cols() != nb || W.cols() != nb)
      detail::fail(ErrorCode::invalid_argument, "skin", "shape mismatch: W ", W.rows(), "x", W.cols(), ", E ", E.rows(),
                   "x", E.cols(), ", bones ", nb);
    WWE_.resize(W.rows(), 2 * nb);
    WWE_.leftCols(nb) = W;
    WWE_.rightCols(nb) = W.cwiseProduct(E);
  }

  /// @brief v* of Eq. 4 for the deformed skeleton (same joints as the rest one) and the radial
  /// scale of every group, into `out` (#V by 3; its storage is re-used).
  void apply(const Skeleton<Scalar>& deformed, const std::vector<Scalar>& group_scale, Positions<Scalar>& out) const {
    const Eigen::Index nb = static_cast<Eigen::Index>(bones_.size()), n = WWE_.rows();
    if (group_scale.size() != Q_.size())
      detail::fail(ErrorCode::invalid_argument, "skin", "expected ", Q_.size(), " radial scales, got ",
                   group_scale.size());
    Eigen::Matrix<Scalar, Eigen::Dynamic, 3, Eigen::RowMajor> AD(2 * nb, 3);  // [A'; D']
    for (Eigen::Index b = 0; b < nb; ++b) {
      const auto& bb = bones_[static_cast<std::size_t>(b)];
      const Vec3<Scalar> a = deformed.joints.at(static_cast<std::size_t>(bb.parent)).position;
      const Vec3<Scalar> c = deformed.joints.at(static_cast<std::size_t>(bb.child)).position;
      AD.row(b) = a.transpose();
      AD.row(nb + b) = (c - a).transpose();
    }
    out.resize(n, 3);
    geometry::parallel_blocks(n, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
      for (Eigen::Index i = begin; i < end; ++i) {
        const Scalar* w = WWE_.data() + i * 2 * nb;
        const Scalar* ad = AD.data();
        Scalar v0 = 0, v1 = 0, v2 = 0;
        for (Eigen::Index k = 0; k < 2 * nb; ++k, ad += 3) {
          v0 += w[k] * ad[0];
          v1 += w[k] * ad[1];
          v2 += w[k] * ad[2];
        }
        for (std::size_t g = 0; g < Q_.size(); ++g) {
          v0 += group_scale[g] * Q_[g](i, 0);
          v1 += group_scale[g] * Q_[g](i, 1);
          v2 += group_scale[g] * Q_[g](i, 2);
        }
        out(i, 0) = v0;
        out(i, 1) = v1;
        out(i, 2) = v2;
      }
    });
  }

 private:
  std::vector<Bone> bones_;
  std::vector<Positions<Scalar>> Q_;                                            // per radial group
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> WWE_;  // [W, W o E], #V by 2 #bones
};

/// @brief Skeleton-driven positions v* of Eq. 4 (second form, see the file comment).
/// @param[in] V  #V by 3 original positions
/// @param[in] s  original skeleton; @param[in] d deformed skeleton (same joints)
/// @param[in] W  #V by #bones bone weights; @param[in] E #V by #bones joint weights
/// @param[in] R  per-bone radial scale R_j (the paper: s_S for every bone but the head, 1 there)
/// @param[in] R_end optional per-bone radial scale at the bone's child joint: R_j then runs
///            linearly from R at the parent joint to R_end at the child (empty: constant R)
/// @return #V by 3 positions v*
/// @throws chibi::InvalidInput on a shape mismatch.
template <class Scalar>
Positions<Scalar> skin(const Positions<Scalar>& V, const Skeleton<Scalar>& s, const Skeleton<Scalar>& d,
                       const VertexBoneMatrix<Scalar>& W, const VertexBoneMatrix<Scalar>& E,
                       const std::vector<Scalar>& R, const std::vector<Scalar>& R_end = {}) {
  const std::size_t nb = s.bones().size();
  if (R.size() != nb || (!R_end.empty() && R_end.size() != nb) || d.joints.size() != s.joints.size() ||
      E.rows() != V.rows())
    detail::fail(ErrorCode::invalid_argument, "skin", "shape mismatch: V ", V.rows(), ", W ", W.rows(), "x", W.cols(),
                 ", E ", E.rows(), "x", E.cols(), ", R ", R.size(), " and ", R_end.size(), ", bones ", nb);
  // one radial group per distinct value; a bone with an end value has a second group
  std::vector<int> group(nb), group_end(R_end.empty() ? 0 : nb, -1);
  std::vector<Scalar> scale;
  auto group_of = [&](Scalar r) {
    std::size_t g = 0;
    while (g < scale.size() && scale[g] != r) ++g;
    if (g == scale.size()) scale.push_back(r);
    return static_cast<int>(g);
  };
  for (std::size_t b = 0; b < nb; ++b) {
    group[b] = group_of(R[b]);
    if (!R_end.empty() && R_end[b] != R[b]) group_end[b] = group_of(R_end[b]);
  }
  Positions<Scalar> out;
  Skinning<Scalar>(V, s, W, E, group, group_end).apply(d, scale, out);
  return out;
}

}  // namespace chibi
