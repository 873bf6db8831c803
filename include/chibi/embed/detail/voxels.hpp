#pragma once
/// @file embed/detail/voxels.hpp
/// @brief Solid voxelization by generalized winding number, for skeleton embedding. Not API.
///
/// A voxel is solid when |w(centre)| > 1/2, w the generalized winding number (Jacobson et al.
/// 2013). Evaluating w at every centre is avoided: for each axis and both directions, signed
/// crossing counts along the grid's columns are accumulated (each triangle is rasterized once per
/// axis onto the column centres, with a top-left tie rule so that a column through a shared edge
/// counts it once). A signed crossing count along a ray is the winding number seen in that one
/// direction; w itself is the average of that count over all directions. Where all six axis
/// directions agree (everywhere for a closed mesh, away from holes for an open one) that common
/// value is w; only the voxels where they disagree get the tree evaluation of w. So closed meshes
/// cost O(#F + #cells) and a hole costs only the cells that see it.

#include "chibi/geometry/winding.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace chibi::detail {

/// @brief A regular grid of cubic cells; cell (i, j, k) has centre origin + (i + 1/2, j + 1/2, k + 1/2) h.
struct VoxelGrid {
  std::array<int, 3> n{{0, 0, 0}};  ///< cells along x, y, z
  double h = 1.0;                   ///< cell size
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::vector<std::uint8_t> solid;  ///< 1 = inside, x fastest
  /// bit a set: the segment from this cell's centre to the next cell's along axis a goes outside
  /// the solid between them (a gap thinner than a cell: two solid cells across it are not
  /// connected). A segment that only crosses into or out of another piece overlapping this one
  /// (the winding number going 1 -> 2 or 2 -> 1 and never to 0) is not blocked: overlapping pieces
  /// are one solid.
  std::vector<std::uint8_t> blocked;
  std::size_t ambiguous = 0;  ///< cells that needed the tree evaluation of w

  std::size_t size() const { return std::size_t(n[0]) * std::size_t(n[1]) * std::size_t(n[2]); }
  std::size_t index(int i, int j, int k) const {
    return (std::size_t(k) * std::size_t(n[1]) + std::size_t(j)) * std::size_t(n[0]) + std::size_t(i);
  }
  std::array<int, 3> coords(std::size_t id) const {
    const int i = static_cast<int>(id % std::size_t(n[0]));
    const std::size_t r = id / std::size_t(n[0]);
    return {{i, static_cast<int>(r % std::size_t(n[1])), static_cast<int>(r / std::size_t(n[1]))}};
  }
  Eigen::Vector3d center(std::size_t id) const {
    const auto c = coords(id);
    return origin + h * Eigen::Vector3d(c[0] + 0.5, c[1] + 0.5, c[2] + 0.5);
  }
  /// @brief Continuous grid coordinates of a point (cell centres at integers).
  Eigen::Vector3d to_grid(const Eigen::Vector3d& p) const { return (p - origin) / h - Eigen::Vector3d::Constant(0.5); }
};

/// @brief Voxelizes the solid bounded by (V, F) on a grid of cell size h over its bounding box
///        (plus one empty cell of margin on each side).
inline VoxelGrid voxelize(const std::vector<Eigen::Vector3d>& V, const std::vector<std::array<int, 3>>& F, double h,
                          const geometry::WindingTree& tree) {
  VoxelGrid g;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const auto& f : F)
    for (int k = 0; k < 3; ++k) {
      lo = lo.cwiseMin(V[static_cast<std::size_t>(f[static_cast<std::size_t>(k)])]);
      hi = hi.cwiseMax(V[static_cast<std::size_t>(f[static_cast<std::size_t>(k)])]);
    }
  g.h = h;
  for (int a = 0; a < 3; ++a) {
    const int cells = static_cast<int>(std::ceil((hi[a] - lo[a]) / h)) + 1;
    g.n[static_cast<std::size_t>(a)] = cells + 2;
    // centre the box in the grid; the odd 1e-4 offset keeps cell centres off grid-aligned vertices
    g.origin[a] = 0.5 * (lo[a] + hi[a]) - 0.5 * h * (cells + 2) + 1.234e-4 * h * (a + 1);
  }
  const std::size_t N = g.size();
  std::vector<std::int8_t> first(N, 0);
  std::vector<std::uint8_t> amb(N, 0);
  std::vector<std::int16_t> dm(N), dp(N);
  g.blocked.assign(N, 0);
  // the crossings of blocked segments: (lower cell, axis), position along the segment, sign of the
  // normal's component along the axis, and the crossing count from the low end before it
  struct Crossing {
    std::size_t cell;
    float t;
    std::int8_t axis, sign, w0;
  };
  std::vector<Crossing> crossings;
  std::vector<std::int8_t> wcount(N, 0);  // per cell, the crossing count along the current axis
  const std::array<std::size_t, 3> stride{{1, std::size_t(g.n[0]), std::size_t(g.n[0]) * std::size_t(g.n[1])}};

  for (int a = 0; a < 3; ++a) {
    const int u = (a + 1) % 3, v = (a + 2) % 3;
    const int na = g.n[static_cast<std::size_t>(a)], nu = g.n[static_cast<std::size_t>(u)],
              nv = g.n[static_cast<std::size_t>(v)];
    std::fill(dm.begin(), dm.end(), std::int16_t(0));
    std::fill(dp.begin(), dp.end(), std::int16_t(0));
    for (const auto& f : F) {
      double U[3], W[3], T[3];
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d q = g.to_grid(V[static_cast<std::size_t>(f[static_cast<std::size_t>(k)])]);
        U[k] = q[u];
        W[k] = q[v];
        T[k] = q[a];
      }
      const double area = (U[1] - U[0]) * (W[2] - W[0]) - (W[1] - W[0]) * (U[2] - U[0]);
      if (area == 0.0) continue;
      const int s = area > 0 ? 1 : -1;  // sign of the normal's a component
      int o[3] = {0, 1, 2};
      if (area < 0) std::swap(o[1], o[2]);  // counter-clockwise order for the coverage test
      const int u0 = std::max(0, static_cast<int>(std::ceil(std::min({U[0], U[1], U[2]}))));
      const int u1 = std::min(nu - 1, static_cast<int>(std::floor(std::max({U[0], U[1], U[2]}))));
      const int v0 = std::max(0, static_cast<int>(std::ceil(std::min({W[0], W[1], W[2]}))));
      const int v1 = std::min(nv - 1, static_cast<int>(std::floor(std::max({W[0], W[1], W[2]}))));
      const double aa = std::abs(area);
      for (int jv = v0; jv <= v1; ++jv)
        for (int iu = u0; iu <= u1; ++iu) {
          double e[3];
          bool in = true;
          for (int k = 0; k < 3 && in; ++k) {
            const int p0 = o[k], p1 = o[(k + 1) % 3];
            const double du = U[p1] - U[p0], dw = W[p1] - W[p0];
            e[k] = du * (jv - W[p0]) - dw * (iu - U[p0]);
            if (e[k] < 0)
              in = false;
            else if (e[k] == 0 && !(dw < 0 || (dw == 0 && du < 0)))
              in = false;  // top-left rule
          }
          if (!in) continue;
          // barycentric weight of corner o[k+2] is e[k] / area
          const double t = (e[0] * T[o[2]] + e[1] * T[o[0]] + e[2] * T[o[1]]) / aa;
          const std::size_t col = std::size_t(iu) * stride[static_cast<std::size_t>(u)] +
                                  std::size_t(jv) * stride[static_cast<std::size_t>(v)];
          const int after = static_cast<int>(std::floor(t)) + 1;  // first cell with centre beyond t
          if (after >= 1 && after < na) {
            const std::size_t lo_cell = col + std::size_t(after - 1) * stride[static_cast<std::size_t>(a)];
            g.blocked[lo_cell] |= static_cast<std::uint8_t>(1u << a);
            crossings.push_back({lo_cell, static_cast<float>(t - (after - 1)), static_cast<std::int8_t>(a),
                                 static_cast<std::int8_t>(s), 0});
          }
          if (after <= 0) {
            // everything after: contributes to dm everywhere, dp nowhere
            dm[col] = static_cast<std::int16_t>(dm[col] - s);
          } else if (after < na) {
            dm[col + std::size_t(after) * stride[static_cast<std::size_t>(a)]] =
                static_cast<std::int16_t>(dm[col + std::size_t(after) * stride[static_cast<std::size_t>(a)]] - s);
          }
          const int before_end = static_cast<int>(std::ceil(t));  // cells [0, before_end) have centre before t
          if (before_end > 0) {
            dp[col] = static_cast<std::int16_t>(dp[col] + s);
            if (before_end < na)
              dp[col + std::size_t(before_end) * stride[static_cast<std::size_t>(a)]] = static_cast<std::int16_t>(
                  dp[col + std::size_t(before_end) * stride[static_cast<std::size_t>(a)]] - s);
          }
        }
    }
    // prefix sums along a, then compare with the first estimate
    for (int jv = 0; jv < nv; ++jv)
      for (int iu = 0; iu < nu; ++iu) {
        const std::size_t col = std::size_t(iu) * stride[static_cast<std::size_t>(u)] +
                                std::size_t(jv) * stride[static_cast<std::size_t>(v)];
        int sm = 0, sp = 0;
        for (int ia = 0; ia < na; ++ia) {
          const std::size_t id = col + std::size_t(ia) * stride[static_cast<std::size_t>(a)];
          sm += dm[id];
          sp += dp[id];
          const int wm = std::max(-100, std::min(100, sm)), wp = std::max(-100, std::min(100, sp));
          wcount[id] = static_cast<std::int8_t>(wm);
          if (a == 0) {
            first[id] = static_cast<std::int8_t>(wm);
            if (wp != wm) amb[id] = 1;
          } else if (wm != first[id] || wp != first[id]) {
            amb[id] = 1;
          }
        }
      }
    for (auto& x : crossings)
      if (x.axis == a) x.w0 = wcount[x.cell];
  }
  g.solid.assign(N, 0);
  for (std::size_t id = 0; id < N; ++id) {
    const auto c = g.coords(id);
    if (c[0] == 0 || c[1] == 0 || c[2] == 0 || c[0] == g.n[0] - 1 || c[1] == g.n[1] - 1 || c[2] == g.n[2] - 1)
      continue;  // border: empty
    if (amb[id]) {
      ++g.ambiguous;
      g.solid[id] = std::abs(tree(g.center(id))) > 0.5 ? 1 : 0;
    } else {
      g.solid[id] = first[id] != 0 ? 1 : 0;
    }
  }
  // a blocked segment between two solid cells stays blocked only when it leaves the solid between
  // its crossings: where every direction agrees (no hole near), when the crossing count along it,
  // in order, reaches 0; near a hole, when w is at most 1/2 half way between two crossings. A
  // segment that stays inside (1 -> 2 -> 1: a piece poking into another, an arm's cap inside the
  // shoulder, an open tube inside the body) crosses an overlap of pieces, which is one solid.
  crossings.erase(std::remove_if(crossings.begin(), crossings.end(),
                                 [&](const Crossing& x) {
                                   return !g.solid[x.cell] || !g.solid[x.cell + stride[std::size_t(x.axis)]];
                                 }),
                  crossings.end());
  std::sort(crossings.begin(), crossings.end(), [](const Crossing& x, const Crossing& y) {
    return x.cell != y.cell ? x.cell < y.cell : x.axis != y.axis ? x.axis < y.axis : x.t < y.t;
  });
  for (std::size_t i = 0; i < crossings.size();) {
    const std::size_t cell = crossings[i].cell;
    const int a = crossings[i].axis;
    std::size_t j = i;
    while (j < crossings.size() && crossings[j].cell == cell && crossings[j].axis == a) ++j;
    bool outside = false;
    if (!amb[cell] && !amb[cell + stride[std::size_t(a)]]) {
      // crossings at one place (within 1e-5 of a cell: two pieces' faces on one plane, boxes that
      // touch) in the order that leaves first, so a contact is a gap of no thickness
      int w = crossings[i].w0;
      for (std::size_t k = i; k < j && !outside;) {
        std::size_t e = k;
        int down = 0, up = 0;
        for (; e < j && crossings[e].t - crossings[k].t < 1e-5f; ++e) (crossings[e].sign > 0 ? down : up) += 1;
        outside = (w - down <= 0 && 0 <= w + up) || w - down + up == 0;
        w += up - down;
        k = e;
      }
    } else {
      Eigen::Vector3d p = g.center(cell);
      const double p0 = p[a];
      for (std::size_t k = i; k + 1 < j && !outside; ++k) {
        p[a] = p0 + 0.5 * h * (double(crossings[k].t) + double(crossings[k + 1].t));
        outside = std::abs(tree(p)) <= 0.5;
      }
    }
    if (!outside) g.blocked[cell] &= static_cast<std::uint8_t>(~(1u << a));
    i = j;
  }
  return g;
}

}  // namespace chibi::detail
