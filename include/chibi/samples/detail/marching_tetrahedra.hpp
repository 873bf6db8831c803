#pragma once
/// @file samples/detail/marching_tetrahedra.hpp
/// @brief Not API. Marching tetrahedra on a regular grid: a closed, consistently oriented
/// 2-manifold iso-surface (used by the sample characters).
///
/// Each cube is split into the 6 Kuhn tetrahedra around its main diagonal; the split is the same in
/// every cube, so the tetrahedra form a conforming mesh and every surface vertex (one per grid edge
/// whose end values have opposite signs) is shared by all tetrahedra around that edge. A node is
/// inside when its value is < 0 and outside otherwise (a value of exactly 0 counts as outside, and
/// crossings are clamped away from the nodes), so there are no ambiguous cases: the result is a
/// closed 2-manifold whenever every node on the grid boundary is outside. Triangles are
/// counter-clockwise seen from outside (from the positive side); the orientation is decided from
/// the edge midpoints, which never degenerate, not from the interpolated crossings.

#include "chibi/mesh/traits.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace chibi::detail {

/// @brief Extracts the zero set of a sampled field.
/// @param values n[0]*n[1]*n[2] node values, x fastest: values[(z*n1 + y)*n0 + x]
/// @param origin position of node (0, 0, 0); @param h grid spacing
/// @param normals if not null, receives per vertex the unit gradient of the field, from central
///        differences at the grid nodes interpolated along the edge (one-sided at the border)
/// @return the triangle mesh (#V by 3, #F by 3); empty when nothing is inside
inline MeshData<double> marching_tetrahedra(const std::vector<double>& values, const int n[3],
                                            const Eigen::Vector3d& origin, double h,
                                            std::vector<Eigen::Vector3d>* normals = nullptr) {
  const std::size_t n0 = static_cast<std::size_t>(n[0]), n1 = static_cast<std::size_t>(n[1]);
  auto node_id = [&](int x, int y, int z) {
    return (static_cast<std::size_t>(z) * n1 + static_cast<std::size_t>(y)) * n0 + static_cast<std::size_t>(x);
  };
  // The 6 Kuhn tetrahedra 0 -> e_i -> e_i + e_j -> (1,1,1) as cube corner indices (bit 0 = x,
  // bit 1 = y, bit 2 = z); a tet edge always goes from a corner to one with more bits set.
  static const int tets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};
  // Vertex ids of the grid edges leaving the nodes of two z-levels (slab z & 1), 7 directions
  // each: direction code = (dx + 2 dy + 4 dz) - 1.
  const std::size_t slab = n0 * n1 * 7;
  std::vector<int> cache(2 * slab, -1);
  std::vector<Eigen::Vector3d> verts;
  std::vector<int> tris;
  if (normals) normals->clear();
  verts.reserve(1 << 15);
  tris.reserve(1 << 16);

  auto grad = [&](int x, int y, int z) {
    const int c[3] = {x, y, z};
    Eigen::Vector3d g;
    for (int k = 0; k < 3; ++k) {
      int lo[3] = {x, y, z}, hi[3] = {x, y, z};
      lo[k] = std::max(0, c[k] - 1);
      hi[k] = std::min(n[k] - 1, c[k] + 1);
      g(k) = (values[node_id(hi[0], hi[1], hi[2])] - values[node_id(lo[0], lo[1], lo[2])]) /
             (h * std::max(1, hi[k] - lo[k]));
    }
    return g;
  };
  auto vertex = [&](int x, int y, int z, int ca, int cb) {
    // grid edge from corner ca to corner cb (cb has all bits of ca) of the cube at (x, y, z)
    const int ax = x + (ca & 1), ay = y + ((ca >> 1) & 1), az = z + ((ca >> 2) & 1);
    const int d = (cb & ~ca);
    const int dx = d & 1, dy = (d >> 1) & 1, dz = (d >> 2) & 1;
    const std::size_t slot = static_cast<std::size_t>(az & 1) * slab +
                             ((static_cast<std::size_t>(ay) * n0 + static_cast<std::size_t>(ax)) * 7) +
                             static_cast<std::size_t>(dx + 2 * dy + 4 * dz - 1);
    int& id = cache[slot];
    if (id < 0) {
      const double f0 = values[node_id(ax, ay, az)];
      const double f1 = values[node_id(ax + dx, ay + dy, az + dz)];
      double t = f0 / (f0 - f1);
      t = std::min(0.99, std::max(0.01, t));
      const Eigen::Vector3d p0(origin(0) + h * ax, origin(1) + h * ay, origin(2) + h * az);
      const Eigen::Vector3d p1(origin(0) + h * (ax + dx), origin(1) + h * (ay + dy), origin(2) + h * (az + dz));
      id = static_cast<int>(verts.size());
      verts.push_back(p0 + t * (p1 - p0));
      if (normals) {
        const Eigen::Vector3d g = (1 - t) * grad(ax, ay, az) + t * grad(ax + dx, ay + dy, az + dz);
        const double l = g.norm();
        normals->push_back(l > 0 ? Eigen::Vector3d(g / l) : Eigen::Vector3d::Zero());
      }
    }
    return id;
  };
  auto corner_pos = [](int c) { return Eigen::Vector3d(c & 1, (c >> 1) & 1, (c >> 2) & 1); };

  for (int z = 0; z + 1 < n[2]; ++z) {
    // level z + 1 reuses the slab of level z - 1
    std::fill(cache.begin() + static_cast<std::ptrdiff_t>(((z + 1) & 1) * slab),
              cache.begin() + static_cast<std::ptrdiff_t>((((z + 1) & 1) + 1) * slab), -1);
    for (int y = 0; y + 1 < n[1]; ++y)
      for (int x = 0; x + 1 < n[0]; ++x) {
        double cv[8];
        int inside = 0;
        for (int c = 0; c < 8; ++c) {
          cv[c] = values[node_id(x + (c & 1), y + ((c >> 1) & 1), z + ((c >> 2) & 1))];
          inside += cv[c] < 0 ? 1 : 0;
        }
        if (inside == 0 || inside == 8) continue;
        for (const auto& tet : tets) {
          bool in[4];
          int nin = 0;
          for (int t = 0; t < 4; ++t) {
            in[t] = cv[tet[t]] < 0;
            nin += in[t] ? 1 : 0;
          }
          if (nin == 0 || nin == 4) continue;
          Eigen::Vector3d cin = Eigen::Vector3d::Zero(), cout = Eigen::Vector3d::Zero();
          for (int t = 0; t < 4; ++t) (in[t] ? cin : cout) += corner_pos(tet[t]) / (in[t] ? nin : 4 - nin);
          const Eigen::Vector3d outward = cout - cin;
          // emits the triangle through the edges (s_k, t_k) of the tet, oriented by edge midpoints
          auto emit = [&](int s0, int t0, int s1, int t1, int s2, int t2) {
            const int c[6] = {tet[s0], tet[t0], tet[s1], tet[t1], tet[s2], tet[t2]};
            const Eigen::Vector3d m0 = corner_pos(c[0]) + corner_pos(c[1]);
            const Eigen::Vector3d m1 = corner_pos(c[2]) + corner_pos(c[3]);
            const Eigen::Vector3d m2 = corner_pos(c[4]) + corner_pos(c[5]);
            const bool flip = (m1 - m0).cross(m2 - m0).dot(outward) < 0;
            int id[3];
            for (int k = 0; k < 3; ++k) {
              const int a = std::min(c[2 * k], c[2 * k + 1]), b = std::max(c[2 * k], c[2 * k + 1]);
              id[k] = vertex(x, y, z, a, b);
            }
            tris.push_back(id[0]);
            tris.push_back(flip ? id[2] : id[1]);
            tris.push_back(flip ? id[1] : id[2]);
          };
          if (nin == 1 || nin == 3) {
            int lone = 0;
            for (int t = 0; t < 4; ++t)
              if (in[t] == (nin == 1)) lone = t;
            int o[3], k = 0;
            for (int t = 0; t < 4; ++t)
              if (t != lone) o[k++] = t;
            emit(lone, o[0], lone, o[1], lone, o[2]);
          } else {
            int a[2], b[2], ka = 0, kb = 0;
            for (int t = 0; t < 4; ++t) {
              if (in[t])
                a[ka++] = t;
              else
                b[kb++] = t;
            }
            // quad (a0 b0) (a0 b1) (a1 b1) (a1 b0): a cycle; split along a diagonal
            emit(a[0], b[0], a[0], b[1], a[1], b[1]);
            emit(a[0], b[0], a[1], b[1], a[1], b[0]);
          }
        }
      }
  }
  MeshData<double> out;
  out.V.resize(static_cast<Eigen::Index>(verts.size()), 3);
  for (std::size_t i = 0; i < verts.size(); ++i) out.V.row(static_cast<Eigen::Index>(i)) = verts[i].transpose();
  out.F.resize(static_cast<Eigen::Index>(tris.size() / 3), 3);
  for (std::size_t i = 0; i < tris.size(); ++i)
    out.F(static_cast<Eigen::Index>(i / 3), static_cast<int>(i % 3)) = tris[i];
  return out;
}

}  // namespace chibi::detail
