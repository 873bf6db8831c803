#pragma once
/// @file geometry/segment.hpp
/// @brief Closest point of a line segment to a point: proj_j(v) and t_j(v) of Eq. 3-5 (Shen et
/// al. 2012), also the bone distance d(v) of the heat weights [Baran & Popovic 2007].
///
/// Not API: used by weights/heat.hpp and the skinning code.

#include "chibi/mesh/traits.hpp"

#include <algorithm>

namespace chibi::geometry {

/// @brief Result of closest_point_on_segment.
template <class Scalar>
struct SegmentPoint {
  Vec3<Scalar> point;       ///< closest point a + t (b - a) of the segment
  Scalar t;                 ///< its parameter in [0, 1] (0 at a, 1 at b)
  Scalar squared_distance;  ///< |p - point|^2
};

/// @brief Closest point of the segment [a, b] to p, with its parameter t in [0, 1].
/// @param[in] p query point
/// @param[in] a segment start (t = 0)
/// @param[in] b segment end (t = 1)
/// @return the closest point, t and the squared distance. A degenerate segment (a == b) gives t = 0.
///         The end points are returned exactly (t == 0 gives a, t == 1 gives b), so two bones
///         meeting at a joint give bit-identical distances to points whose closest point is that joint.
template <class Scalar>
SegmentPoint<Scalar> closest_point_on_segment(const Vec3<Scalar>& p, const Vec3<Scalar>& a, const Vec3<Scalar>& b) {
  const Vec3<Scalar> ab = b - a;
  const Scalar len2 = ab.squaredNorm();
  Scalar t = Scalar(0);
  if (len2 > Scalar(0)) t = std::clamp((p - a).dot(ab) / len2, Scalar(0), Scalar(1));
  SegmentPoint<Scalar> r;
  r.t = t;
  if (t <= Scalar(0))
    r.point = a;
  else if (t >= Scalar(1))
    r.point = b;
  else
    r.point = a + t * ab;
  r.squared_distance = (p - r.point).squaredNorm();
  return r;
}

}  // namespace chibi::geometry
