#pragma once
// Procedural test figures: a closed tube (capped cylinder) around every bone of a skeleton, as
// separate components; a UV sphere; two meshes joined into one. Cheap, exact, and independent from
// the sample generator.
#include <chibi/mesh/traits.hpp>
#include <chibi/skeleton/skeleton.hpp>

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <functional>
#include <vector>

namespace chibi_test {

/// Appends a closed tube from a to b with the given radius (rings x segments quads, capped); with
/// `profile`, ring r's radius is radius * profile(r / rings).
template <class T>
void add_tube(chibi::MeshData<T>& m, const chibi::Vec3<T>& a, const chibi::Vec3<T>& b, T radius, int rings = 8,
              int seg = 12, const std::function<T(T)>& profile = {}) {
  using V3 = chibi::Vec3<T>;
  const V3 axis = (b - a).normalized();
  V3 u = axis.unitOrthogonal(), w = axis.cross(u);
  const Eigen::Index base = m.V.rows();
  const Eigen::Index nv = Eigen::Index(rings + 1) * seg + 2;
  m.V.conservativeResize(base + nv, 3);
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s < seg; ++s) {
      const T ang = T(2 * M_PI * s / seg);
      const T rad = profile ? radius * profile(T(r) / T(rings)) : radius;
      const V3 p = a + (b - a) * (T(r) / T(rings)) + rad * (std::cos(ang) * u + std::sin(ang) * w);
      m.V.row(base + r * seg + s) = p.transpose();
    }
  const Eigen::Index ca = base + (rings + 1) * seg, cb = ca + 1;
  m.V.row(ca) = (a - axis * radius * T(0.5)).transpose();
  m.V.row(cb) = (b + axis * radius * T(0.5)).transpose();
  const Eigen::Index fbase = m.F.rows();
  m.F.conservativeResize(fbase + Eigen::Index(rings) * seg * 2 + 2 * seg, 3);
  Eigen::Index f = fbase;
  auto id = [&](int r, int s) { return int(base + r * seg + (s % seg)); };
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < seg; ++s) {
      m.F.row(f++) << id(r, s), id(r, s + 1), id(r + 1, s + 1);
      m.F.row(f++) << id(r, s), id(r + 1, s + 1), id(r + 1, s);
    }
  for (int s = 0; s < seg; ++s) {
    m.F.row(f++) << int(ca), id(0, s + 1), id(0, s);
    m.F.row(f++) << int(cb), id(rings, s), id(rings, s + 1);
  }
}

/// A tube figure around every bone of the skeleton; radius relative to the skeleton's height.
template <class T>
chibi::MeshData<T> tube_figure(const chibi::Skeleton<T>& s, T radius = T(0.03)) {
  chibi::MeshData<T> m;
  m.V.resize(0, 3);
  m.F.resize(0, 3);
  for (const auto& b : s.bones()) {
    const auto& a = s.joints[std::size_t(b.parent)].position;
    const auto& c = s.joints[std::size_t(b.child)].position;
    const T r = s.joints[std::size_t(b.child)].label == chibi::BoneLabel::head ? radius * T(2.5) : radius;
    add_tube(m, a, c, r);
  }
  return m;
}

/// A closed UV sphere about c (outward), poles on the y axis at c +- r: n rings, 2n segments.
inline chibi::MeshData<double> uv_sphere(const Eigen::Vector3d& c, double r, int n = 16) {
  using V3 = Eigen::Vector3d;
  chibi::MeshData<double> m;
  const int rings = n, segs = 2 * n;
  m.V.resize(2 + (rings - 1) * segs, 3);
  m.V.row(0) = (c + V3(0, r, 0)).transpose();
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segs; ++j) {
      const double th = M_PI * i / rings, ph = 2 * M_PI * j / segs;
      m.V.row(1 + (i - 1) * segs + j) =
          (c + r * V3(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph))).transpose();
    }
  const int south = 1 + (rings - 1) * segs;
  m.V.row(south) = (c - V3(0, r, 0)).transpose();
  std::vector<std::array<int, 3>> F;
  for (int j = 0; j < segs; ++j) F.push_back({0, 1 + (j + 1) % segs, 1 + j});
  for (int i = 1; i < rings - 1; ++i)
    for (int j = 0; j < segs; ++j) {
      const int a = 1 + (i - 1) * segs + j, b = 1 + (i - 1) * segs + (j + 1) % segs, cc = a + segs, d = b + segs;
      F.push_back({a, b, d});
      F.push_back({a, d, cc});
    }
  for (int j = 0; j < segs; ++j)
    F.push_back({south, 1 + (rings - 2) * segs + j, 1 + (rings - 2) * segs + (j + 1) % segs});
  m.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (std::size_t i = 0; i < F.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) << F[i][0], F[i][1], F[i][2];
  return m;
}

/// a and b as one mesh (b's indices shifted).
template <class T>
chibi::MeshData<T> join(const chibi::MeshData<T>& a, const chibi::MeshData<T>& b) {
  chibi::MeshData<T> m;
  m.V.resize(a.V.rows() + b.V.rows(), 3);
  m.V << a.V, b.V;
  m.F.resize(a.F.rows() + b.F.rows(), 3);
  m.F << a.F, (b.F.array() + static_cast<int>(a.V.rows())).matrix();
  return m;
}

}  // namespace chibi_test
