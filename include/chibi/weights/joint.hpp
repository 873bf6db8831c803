#pragma once
/// @file weights/joint.hpp
/// @brief Joint weights (Eq. 5), emphasis along bones (Eq. 10) and emphasis radii (Eq. 11) of
/// Shen et al. 2012, Sec. 3.3.1 and 3.3.4. The skinning of Eq. 4 that uses them: weights/skin.hpp.
///
/// Conventions: bone b is skeleton.bones()[b], from joint a_b (parent) to b_b (child).
/// W is #V by #bones (bone weights, rows sum to 1); E (joint weights) is #V by #bones in [0, 1].

#include "chibi/geometry/segment.hpp"
#include "chibi/skeleton/skeleton.hpp"
#include "chibi/weights/skin.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace chibi {

/// @brief Parameter t in [0, 1] of the closest point of segment [a, b] to p (t_j(v) of Eq. 5).
template <class Scalar>
Scalar segment_parameter(const Vec3<Scalar>& p, const Vec3<Scalar>& a, const Vec3<Scalar>& b) {
  return geometry::closest_point_on_segment(p, a, b).t;
}

/// @brief A set of marked vertices with a factor: stretch S along bones (Eq. 10) or enlarging S_E
/// across bones (Eq. 11-12).
template <class Scalar>
struct Emphasis {
  std::vector<int> vertices;  ///< marked vertex indices
  Scalar factor = Scalar(1);  ///< S or S_E
};

/// @brief Joint weights e_j(v) = t_j(v) of Eq. 5 for every vertex and bone.
/// @param[in] V #V by 3 original positions
/// @param[in] s the (original) skeleton
/// @return #V by #bones matrix of t in [0, 1]
template <class Scalar>
VertexBoneMatrix<Scalar> joint_weights(const Positions<Scalar>& V, const Skeleton<Scalar>& s) {
  const auto bones = s.bones();
  VertexBoneMatrix<Scalar> E(V.rows(), static_cast<Eigen::Index>(bones.size()));
  for (std::size_t b = 0; b < bones.size(); ++b) {
    const Vec3<Scalar> a = s.joints[static_cast<std::size_t>(bones[b].parent)].position;
    const Vec3<Scalar> c = s.joints[static_cast<std::size_t>(bones[b].child)].position;
    for (Eigen::Index i = 0; i < V.rows(); ++i)
      E(i, static_cast<Eigen::Index>(b)) = segment_parameter<Scalar>(V.row(i).transpose(), a, c);
  }
  return E;
}

/// @brief The emphasized joint weight of Eq. 10 for one vertex.
/// @param D distance along the bone of the vertex's projection, |proj_j(v) - a_j|
/// @param l bone length; @param D1, D2 the marked region [D1, D2] along the bone; @param S stretch
template <class Scalar>
Scalar emphasized_joint_weight(Scalar D, Scalar l, Scalar D1, Scalar D2, Scalar S) {
  const Scalar m = D2 - D1;
  const Scalar denom = l + m * S;
  if (D < D1) return D / denom;
  if (D <= D2) return (D + (D - D1) * S) / denom;
  return (D + m * S) / denom;
}

/// @brief Applies Eq. 10 in place: for every bone j on which some marked vertex has weight
/// w_j >= min_weight, the marked region [D1, D2] is found from the projections of those vertices and
/// the joint weights of all vertices on that bone are recomputed.
/// @param[in,out] E #V by #bones joint weights (from joint_weights)
/// @param[in] W #V by #bones bone weights
/// @throws chibi::InvalidInput if a marked index is out of range or the factor is negative/NaN.
template <class Scalar>
void apply_stretch_emphasis(VertexBoneMatrix<Scalar>& E, const Positions<Scalar>& V, const Skeleton<Scalar>& s,
                            const VertexBoneMatrix<Scalar>& W, const Emphasis<Scalar>& em,
                            Scalar min_weight = Scalar(0.1)) {
  const char* fn = "apply_stretch_emphasis";
  if (!std::isfinite(em.factor) || em.factor < Scalar(0))
    detail::fail(ErrorCode::invalid_argument, fn, "stretch factor S must be a number >= 0 (got ", em.factor, ")");
  const auto bones = s.bones();
  for (int v : em.vertices)
    if (v < 0 || v >= V.rows())
      detail::fail(ErrorCode::invalid_argument, fn, "marked vertex ", v, " is out of range (", V.rows(), " vertices)");
  for (std::size_t b = 0; b < bones.size(); ++b) {
    const Eigen::Index bj = static_cast<Eigen::Index>(b);
    const Vec3<Scalar> a = s.joints[static_cast<std::size_t>(bones[b].parent)].position;
    const Vec3<Scalar> c = s.joints[static_cast<std::size_t>(bones[b].child)].position;
    const Scalar l = (c - a).norm();
    Scalar D1 = std::numeric_limits<Scalar>::max(), D2 = -1;
    for (int v : em.vertices) {
      if (W(v, bj) < min_weight) continue;
      const Scalar D = segment_parameter<Scalar>(V.row(v).transpose(), a, c) * l;
      D1 = std::min(D1, D);
      D2 = std::max(D2, D);
    }
    if (D2 < Scalar(0) || !(l > Scalar(0))) continue;
    for (Eigen::Index i = 0; i < V.rows(); ++i) E(i, bj) = emphasized_joint_weight(E(i, bj) * l, l, D1, D2, em.factor);
  }
}

/// @brief The emphasis radii r_j(v) of Eq. 11 for the marked vertices: normalized distance to each
/// bone over the marked set, 0 where all marked weights of the bone are 0 or dmax = dmin.
/// @return #marked by #bones matrix in [0, 1]
template <class Scalar>
VertexBoneMatrix<Scalar> emphasis_radii(const Positions<Scalar>& V, const Skeleton<Scalar>& s,
                                        const VertexBoneMatrix<Scalar>& W, const std::vector<int>& marked) {
  const auto bones = s.bones();
  VertexBoneMatrix<Scalar> R =
      VertexBoneMatrix<Scalar>::Zero(static_cast<Eigen::Index>(marked.size()), static_cast<Eigen::Index>(bones.size()));
  for (std::size_t b = 0; b < bones.size(); ++b) {
    const Eigen::Index bj = static_cast<Eigen::Index>(b);
    const Vec3<Scalar> a = s.joints[static_cast<std::size_t>(bones[b].parent)].position;
    const Vec3<Scalar> c = s.joints[static_cast<std::size_t>(bones[b].child)].position;
    std::vector<Scalar> d(marked.size());
    Scalar dmin = std::numeric_limits<Scalar>::max(), dmax = -1;
    for (std::size_t k = 0; k < marked.size(); ++k) {
      const Vec3<Scalar> p = V.row(marked[k]).transpose();
      d[k] = std::sqrt(geometry::closest_point_on_segment(p, a, c).squared_distance);
      if (W(marked[k], bj) > Scalar(0)) {
        dmin = std::min(dmin, d[k]);
        dmax = std::max(dmax, d[k]);
      }
    }
    if (!(dmax > dmin)) continue;
    for (std::size_t k = 0; k < marked.size(); ++k)
      R(static_cast<Eigen::Index>(k), bj) = std::clamp((d[k] - dmin) / (dmax - dmin), Scalar(0), Scalar(1));
  }
  return R;
}

}  // namespace chibi
