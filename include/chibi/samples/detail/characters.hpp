#pragma once
/// @file samples/detail/characters.hpp
/// @brief Not API: the implicit descriptions of the built-in characters behind samples/samples.hpp.

#include "chibi/samples/detail/implicit_remesh.hpp"
#include "chibi/samples/detail/implicit_surface.hpp"
#include "chibi/samples/detail/marching_tetrahedra.hpp"
#include "chibi/error.hpp"
#include "chibi/geometry/union_find.hpp"
#include "chibi/mesh/traits.hpp"
#include "chibi/skeleton/skeleton.hpp"
#include "chibi/skeleton/templates.hpp"
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace chibi::detail::sample_impl {

using chibi::samples::Sample;

using Vec = Eigen::Vector3d;

inline void check_range(const char* fn, const char* name, double v, double lo, double hi) {
  if (!std::isfinite(v) || v < lo || v > hi)
    chibi::detail::fail(ErrorCode::invalid_argument, fn, name, " must be in [", lo, ", ", hi, "] (got ", v, ")");
}

inline void check_positive(const char* fn, const char* name, double v) {
  if (!std::isfinite(v) || !(v > 0))
    chibi::detail::fail(ErrorCode::invalid_argument, fn, name, " must be a finite number > 0 (got ", v, ")");
}

inline void check_resolution(const char* fn, const char* name, int v) {
  if (v < 48 || v > 256)
    chibi::detail::fail(ErrorCode::invalid_argument, fn, name, " must be in [48, 256] (got ", v, ")");
}

/// Orthonormal frame whose first column is `u` and second is as close as possible to `v`.
inline Eigen::Matrix3d frame(const Vec& u, const Vec& v) {
  const Vec a = u.normalized();
  Vec b = v - a * a.dot(v);
  b.normalize();
  Eigen::Matrix3d m;
  m.col(0) = a;
  m.col(1) = b;
  m.col(2) = a.cross(b);
  return m;
}

/// Joint positions of a sample, keyed by the template's names.
struct Layout {
  std::vector<std::pair<std::string, Vec>> joints;
  void set(const std::string& n, const Vec& p) { joints.push_back({n, p}); }
  Vec get(const std::string& n) const {
    for (const auto& j : joints)
      if (j.first == n) return j.second;
    return Vec::Zero();
  }
};

/// Builds the ground-truth skeleton from the template (names, parents, labels, kind, order).
template <class Scalar>
Skeleton<Scalar> skeleton_from(Skeleton<double> s, const Layout& L, const char* fn) {
  for (auto& j : s.joints) {
    bool found = false;
    for (const auto& p : L.joints)
      if (p.first == j.name) {
        j.position = p.second;
        found = true;
      }
    if (!found) chibi::detail::fail(ErrorCode::invalid_argument, fn, "internal: no position for joint '", j.name, "'");
  }
  return s.template cast<Scalar>();
}

/// Sampling, polygonization and remeshing of a solid with grid spacing h.
inline MeshData<double> polygonize(chibi::detail::ImplicitSolid& solid, double h, double max_edge, const char* fn) {
  // at most ~12 million grid nodes (~100 MB of samples): coarser beyond that
  {
    solid.cap = 4 * h;
    Vec lo, hi;
    solid.reach_bounds(lo, hi);
    const Vec ext = hi - lo;
    const double nodes = (ext(0) / h + 3) * (ext(1) / h + 3) * (ext(2) / h + 3);
    if (nodes > 12e6) h *= std::cbrt(nodes / 12e6);
    max_edge = std::max(max_edge, 1.25 * h);
  }
  solid.cap = 4 * h;
  solid.build_bins(3 * h);
  Vec lo, hi;
  solid.reach_bounds(lo, hi);
  // grid symmetric about x = 0 (node on the mid-plane), other axes on multiples of h
  const double xm = std::max(std::abs(lo(0)), std::abs(hi(0)));
  const int mx = static_cast<int>(std::ceil(xm / h)) + 1;
  int n[3];
  Vec origin;
  origin(0) = -h * mx;
  n[0] = 2 * mx + 1;
  for (int k = 1; k < 3; ++k) {
    const int i0 = static_cast<int>(std::floor(lo(k) / h)) - 1;
    const int i1 = static_cast<int>(std::ceil(hi(k) / h)) + 1;
    origin(k) = h * i0;
    n[k] = i1 - i0 + 1;
  }
  const std::vector<double> values = solid.sample(origin, h, n);
  std::vector<Vec> normals;
  const MeshData<double> raw = chibi::detail::marching_tetrahedra(values, n, origin, h, &normals);
  chibi::detail::ImplicitRemeshOptions opt;
  opt.max_length = max_edge;
  opt.min_length = 0.75 * h;
  opt.feature_factor = 0.65;
  opt.flat_radius = 2.5 * max_edge;
  opt.iterations = 6;
  opt.relax = 0.6;
  MeshData<double> out;
  if (raw.face_count() == 0 || !chibi::detail::remesh_onto_implicit(raw, solid, opt, out, normals))
    chibi::detail::fail(ErrorCode::invalid_argument, fn, "internal: the iso-surface is not a closed manifold");
  return out;
}

/// Euler characteristic and component count of a closed mesh (every edge in two faces).
inline void topology(const MeshData<double>& m, long long& euler, int& components) {
  const std::size_t nv = m.vertex_count();
  geometry::UnionFind sets(nv);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) sets.unite(m.F(f, k), m.F(f, (k + 1) % 3));
  components = 0;
  for (std::size_t i = 0; i < nv; ++i) components += sets.find(static_cast<int>(i)) == static_cast<int>(i) ? 1 : 0;
  euler = static_cast<long long>(nv) - static_cast<long long>(m.face_count()) / 2;  // V - E + F, E = 3F/2
}

/// Shifts the mesh and joints so that the lowest vertex is at y = 0, checks the topology, casts.
template <class Scalar>
Sample<Scalar> finish(MeshData<double> mesh, Layout L, const Skeleton<double>& tmpl, const char* fn, const char* what) {
  long long euler = 0;
  int comps = 0;
  topology(mesh, euler, comps);
  if (euler != 2 || comps != 1)
    chibi::detail::fail(ErrorCode::invalid_argument, fn, "these parameters make parts of the ", what,
                        " touch or pinch at this grid size (", comps, " component(s), Euler characteristic ", euler,
                        ", expected 1 and 2); raise the resolution or move the parts apart");
  const double ymin = mesh.V.col(1).minCoeff();
  mesh.V.col(1).array() -= ymin;
  for (auto& j : L.joints) j.second(1) -= ymin;
  Sample<Scalar> s;
  s.mesh.V = mesh.V.cast<Scalar>();
  s.mesh.F = mesh.F;
  s.skeleton = skeleton_from<Scalar>(tmpl, L, fn);
  return s;
}

inline double deg(double d) { return d * 3.14159265358979323846 / 180.0; }

}  // namespace chibi::detail::sample_impl
