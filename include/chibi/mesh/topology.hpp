#pragma once
/// @file mesh/topology.hpp
/// @brief Mesh connectivity: undirected edges with their faces, one-rings, connected components.
///
/// All functions take the canonical triangle matrix F (#F by 3, 0-based) and the vertex count,
/// and assume indices are in range (to_mesh_data validates them).

#include "chibi/geometry/union_find.hpp"
#include "chibi/mesh/traits.hpp"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

namespace chibi {

/// @brief An undirected edge (v0 < v1) with the faces that use it.
struct EdgeUse {
  int v0, v1;
  int faces;    ///< number of faces using this edge
  int forward;  ///< how many of them traverse it as v0 -> v1
};

/// @brief All undirected edges of F, sorted by (v0, v1), with their use counts.
inline std::vector<EdgeUse> edge_uses(const Triangles& F) {
  std::vector<std::pair<std::uint64_t, int>> e;  // key, +1 if forward
  e.reserve(static_cast<std::size_t>(F.rows()) * 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      if (a == b) continue;
      const auto lo = static_cast<std::uint64_t>(std::min(a, b)), hi = static_cast<std::uint64_t>(std::max(a, b));
      e.emplace_back((lo << 32) | hi, a < b ? 1 : 0);
    }
  std::sort(e.begin(), e.end());
  std::vector<EdgeUse> out;
  for (std::size_t i = 0; i < e.size();) {
    std::size_t j = i;
    int fwd = 0;
    while (j < e.size() && e[j].first == e[i].first) fwd += e[j++].second;
    out.push_back(
        {static_cast<int>(e[i].first >> 32), static_cast<int>(e[i].first & 0xffffffffu), static_cast<int>(j - i), fwd});
    i = j;
  }
  return out;
}

/// @brief One-ring neighbours of every vertex (sorted, unique), from the triangles.
/// @param[in] F #F by 3 triangles
/// @param[in] n number of vertices
/// @return n lists of neighbour indices
inline std::vector<std::vector<int>> vertex_adjacency(const Triangles& F, std::size_t n) {
  std::vector<std::vector<int>> adj(n);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      if (a == b) continue;
      adj[static_cast<std::size_t>(a)].push_back(b);
      adj[static_cast<std::size_t>(b)].push_back(a);
    }
  for (auto& a : adj) {
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
  }
  return adj;
}

/// @brief Connected components of the vertices through the triangles' edges.
/// @return per vertex its component id in [0, count); isolated (unused) vertices get their own id
inline std::vector<int> connected_components(const Triangles& F, std::size_t n, int* count = nullptr) {
  geometry::UnionFind sets(n);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 1; k < 3; ++k) sets.unite(F(f, 0), F(f, k));
  std::vector<int> id(n, -1), comp(n);
  int c = 0;
  for (std::size_t v = 0; v < n; ++v) {
    const int r = sets.find(static_cast<int>(v));
    if (id[static_cast<std::size_t>(r)] < 0) id[static_cast<std::size_t>(r)] = c++;
    comp[v] = id[static_cast<std::size_t>(r)];
  }
  if (count) *count = c;
  return comp;
}

}  // namespace chibi
