#pragma once
// Measures of an output mesh shared by the stylization tests, written out independently of the library.
#include <chibi/mesh/traits.hpp>

#include <Eigen/Geometry>

namespace chibi_test {

/// The fraction of faces whose normal turned by more than 90 degrees from `before` to `after`.
template <class T>
double flipped_fraction(const chibi::MeshData<T>& before, const chibi::Positions<T>& after) {
  int flipped = 0;
  for (Eigen::Index f = 0; f < before.F.rows(); ++f) {
    auto n = [&](const chibi::Positions<T>& V) {
      const chibi::Vec3<T> a = V.row(before.F(f, 0)).transpose(), b = V.row(before.F(f, 1)).transpose(),
                           c = V.row(before.F(f, 2)).transpose();
      return chibi::Vec3<T>((b - a).cross(c - a));
    };
    if (n(before.V).dot(n(after)) < 0) ++flipped;
  }
  return double(flipped) / double(before.F.rows());
}

}  // namespace chibi_test
