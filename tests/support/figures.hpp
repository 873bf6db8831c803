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
#include <algorithm>
#include <map>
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

/// A mesh of the points v and the triangles f.
inline chibi::MeshData<double> mesh_of(const std::vector<Eigen::Vector3d>& v,
                                       const std::vector<std::array<int, 3>>& f) {
  chibi::MeshData<double> m;
  m.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  for (std::size_t i = 0; i < f.size(); ++i)
    for (int k = 0; k < 3; ++k) m.F(static_cast<Eigen::Index>(i), k) = f[i][static_cast<std::size_t>(k)];
  return m;
}

/// An icosphere of radius 1: the icosahedron subdivided `levels` times, each midpoint projected
/// back to the sphere (exactly mirror-symmetric in x: the construction commutes with x -> -x).
inline chibi::MeshData<double> icosphere(int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(((v[static_cast<std::size_t>(a)] + v[static_cast<std::size_t>(b)]) / 2).normalized());
      const int id = static_cast<int>(v.size()) - 1;
      mid[key] = id;
      return id;
    };
    std::vector<std::array<int, 3>> g;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f = g;
  }
  return mesh_of(v, f);
}

/// An open cylinder of radius r about the y axis: rings + 1 rings of seg vertices from y = y0 to y1.
inline chibi::MeshData<double> open_cylinder(double r, double y0, double y1, int rings, int seg) {
  chibi::MeshData<double> m;
  m.V.resize((rings + 1) * seg, 3);
  m.F.resize(2 * rings * seg, 3);
  for (int k = 0; k <= rings; ++k)
    for (int s = 0; s < seg; ++s) {
      const double t = 2 * M_PI * s / seg;
      m.V.row(k * seg + s) << r * std::cos(t), y0 + (y1 - y0) * k / rings, r * std::sin(t);
    }
  int f = 0;
  for (int k = 0; k < rings; ++k)
    for (int s = 0; s < seg; ++s) {
      const int a = k * seg + s, b = k * seg + (s + 1) % seg, c = a + seg, d = b + seg;
      m.F.row(f++) << a, c, b;
      m.F.row(f++) << b, c, d;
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
