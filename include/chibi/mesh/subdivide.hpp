#pragma once
/// @file mesh/subdivide.hpp
/// @brief Midpoint subdivision: every triangle into four through its edge midpoints (shared by
/// neighbouring triangles). The surface does not move, so a mesh and its subdivision are the same
/// shape at four times the face count: chibi's resolution checks (chibi-bench --scaling, the
/// quality harness) compare the two. The first #V vertices of the result are the input's.

#include "chibi/mesh/traits.hpp"

#include <algorithm>
#include <unordered_map>
#include <vector>

namespace chibi {

/// @brief One level of midpoint subdivision (see the file comment).
/// @pre the triangles' indices are in range (as to_mesh_data checks)
template <class Scalar>
MeshData<Scalar> subdivide_midpoint(const MeshData<Scalar>& m) {
  const Eigen::Index n = m.V.rows();
  std::unordered_map<long long, int> mid;
  mid.reserve(static_cast<std::size_t>(m.F.rows()) * 2);
  std::vector<Eigen::Matrix<Scalar, 1, 3>> extra;
  auto get = [&](int a, int b) {
    const long long key = static_cast<long long>(std::min(a, b)) * n + std::max(a, b);
    const auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    extra.push_back(Scalar(0.5) * (m.V.row(a) + m.V.row(b)));
    const int id = static_cast<int>(n + static_cast<Eigen::Index>(extra.size()) - 1);
    mid.emplace(key, id);
    return id;
  };
  MeshData<Scalar> out;
  out.F.resize(m.F.rows() * 4, 3);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const int a = m.F(f, 0), b = m.F(f, 1), c = m.F(f, 2);
    const int ab = get(a, b), bc = get(b, c), ca = get(c, a);
    out.F.row(4 * f) << a, ab, ca;
    out.F.row(4 * f + 1) << ab, b, bc;
    out.F.row(4 * f + 2) << ca, bc, c;
    out.F.row(4 * f + 3) << ab, bc, ca;
  }
  out.V.resize(n + static_cast<Eigen::Index>(extra.size()), 3);
  out.V.topRows(n) = m.V;
  for (std::size_t k = 0; k < extra.size(); ++k) out.V.row(n + static_cast<Eigen::Index>(k)) = extra[k];
  return out;
}

}  // namespace chibi
