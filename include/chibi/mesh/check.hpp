#pragma once
/// @file mesh/check.hpp
/// @brief chibi::check(mesh): a report of the conditions algorithms care about.
///
/// Which algorithm needs what: the stylization needs finite coordinates and valid indices and
/// tolerates open meshes, several components and degenerate faces (weights fall back, cotangents
/// are clamped); embedding tolerates holes and several pieces (winding numbers).

#include "chibi/mesh/topology.hpp"

#include <Eigen/Geometry>

#include <sstream>
#include <string>

namespace chibi {

/// @brief What chibi::check found in a mesh. Counts are of elements, not of incidences.
template <class Scalar>
struct MeshReport {
  std::size_t vertices = 0, faces = 0, edges = 0;
  std::size_t boundary_edges = 0;         ///< edges used by one face
  std::size_t non_manifold_edges = 0;     ///< edges used by three or more faces
  std::size_t non_manifold_vertices = 0;  ///< vertices whose faces form more than one fan
  std::size_t inconsistent_edges = 0;     ///< interior edges traversed twice in the same direction
  std::size_t degenerate_faces = 0;       ///< zero area (repeated index or collinear corners)
  std::size_t duplicate_vertices = 0;     ///< vertices at exactly the position of an earlier one
  std::size_t unused_vertices = 0;        ///< referenced by no face
  std::size_t non_finite_vertices = 0;    ///< NaN or inf coordinate
  int components = 0;                     ///< connected components of the used vertices
  long long euler_characteristic = 0;     ///< V - E + F over used vertices
  Vec3<Scalar> bbox_min = Vec3<Scalar>::Zero(), bbox_max = Vec3<Scalar>::Zero();  ///< of finite vertices

  /// @brief No boundary and no non-manifold edges or vertices.
  bool closed() const { return boundary_edges == 0 && manifold(); }
  /// @brief Every edge used by at most two faces and every vertex a single fan.
  bool manifold() const { return non_manifold_edges == 0 && non_manifold_vertices == 0; }
  /// @brief Consistently oriented (adjacent faces agree).
  bool oriented() const { return inconsistent_edges == 0; }
  /// @brief Multi-line human-readable summary, for a CLI.
  std::string summary() const {
    std::ostringstream os;
    os << vertices << " vertices, " << faces << " faces, " << components << " component(s)\n"
       << (closed() ? "closed" : "open") << ", " << (manifold() ? "manifold" : "NOT manifold") << ", "
       << (oriented() ? "consistently oriented" : "inconsistently oriented") << "\n";
    auto line = [&](std::size_t n, const char* what) {
      if (n) os << "  " << n << " " << what << "\n";
    };
    line(boundary_edges, "boundary edges");
    line(non_manifold_edges, "non-manifold edges");
    line(non_manifold_vertices, "non-manifold vertices");
    line(inconsistent_edges, "inconsistently oriented edges");
    line(degenerate_faces, "degenerate (zero-area) faces");
    line(duplicate_vertices, "duplicate vertices");
    line(unused_vertices, "unused vertices");
    line(non_finite_vertices, "non-finite vertices");
    os << "  bounding box (" << bbox_min.transpose() << ") - (" << bbox_max.transpose() << ")\n";
    return os.str();
  }
};

/// @brief Checks a mesh in canonical form (indices must be in range).
/// @throws chibi::InvalidInput (invalid_mesh) if an index is out of range.
template <class Scalar>
MeshReport<Scalar> check(const MeshData<Scalar>& m) {
  MeshReport<Scalar> r;
  const std::size_t n = m.vertex_count();
  r.vertices = n;
  r.faces = m.face_count();
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (m.F(f, k) < 0 || static_cast<std::size_t>(m.F(f, k)) >= n)
        detail::fail(ErrorCode::invalid_mesh, "check", "face ", f, " corner ", k, " references vertex ", m.F(f, k),
                     " but the mesh has ", n, " vertices");
  // vertices
  bool any = false;
  for (std::size_t v = 0; v < n; ++v) {
    const auto p = m.V.row(static_cast<Eigen::Index>(v)).transpose();
    if (!p.allFinite()) {
      ++r.non_finite_vertices;
      continue;
    }
    if (!any) {
      r.bbox_min = r.bbox_max = p;
      any = true;
    }
    r.bbox_min = r.bbox_min.cwiseMin(p);
    r.bbox_max = r.bbox_max.cwiseMax(p);
  }
  {
    std::vector<int> idx(n);
    std::iota(idx.begin(), idx.end(), 0);
    auto row = [&](int i) { return m.V.row(i); };
    std::sort(idx.begin(), idx.end(), [&](int a, int b) {
      for (int k = 0; k < 3; ++k) {
        if (row(a)(k) < row(b)(k)) return true;
        if (row(b)(k) < row(a)(k)) return false;
      }
      return a < b;
    });
    for (std::size_t i = 1; i < idx.size(); ++i)
      if (row(idx[i]) == row(idx[i - 1]) && row(idx[i]).allFinite()) ++r.duplicate_vertices;
  }
  std::vector<char> used(n, 0);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const int a = m.F(f, 0), b = m.F(f, 1), c = m.F(f, 2);
    used[static_cast<std::size_t>(a)] = used[static_cast<std::size_t>(b)] = used[static_cast<std::size_t>(c)] = 1;
    const Vec3<Scalar> e1 = (m.V.row(b) - m.V.row(a)).transpose(), e2 = (m.V.row(c) - m.V.row(a)).transpose();
    if (a == b || b == c || a == c || !(e1.cross(e2).norm() > Scalar(0))) ++r.degenerate_faces;
  }
  std::size_t n_used = 0;
  for (char u : used) n_used += u ? 1 : 0;
  r.unused_vertices = n - n_used;
  // edges
  const auto edges = edge_uses(m.F);
  r.edges = edges.size();
  for (const auto& e : edges) {
    if (e.faces == 1) ++r.boundary_edges;
    if (e.faces > 2) ++r.non_manifold_edges;
    if (e.faces == 2 && e.forward != 1) ++r.inconsistent_edges;
  }
  // vertex fans: faces around v connected through edges containing v
  {
    std::vector<std::vector<int>> vf(n);
    for (Eigen::Index f = 0; f < m.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) vf[static_cast<std::size_t>(m.F(f, k))].push_back(static_cast<int>(f));
    geometry::UnionFind fans_of_v;
    for (std::size_t v = 0; v < n; ++v) {
      const auto& fs = vf[v];
      if (fs.size() < 2) continue;
      // union faces sharing another vertex besides v (they share an edge through v)
      fans_of_v.reset(fs.size());
      for (std::size_t i = 0; i < fs.size(); ++i)
        for (std::size_t j = i + 1; j < fs.size(); ++j) {
          bool share = false;
          for (int a = 0; a < 3 && !share; ++a) {
            const int x = m.F(fs[i], a);
            if (x == static_cast<int>(v)) continue;
            for (int b = 0; b < 3; ++b)
              if (m.F(fs[j], b) == x) {
                share = true;
                break;
              }
          }
          if (share) fans_of_v.unite(static_cast<int>(i), static_cast<int>(j));
        }
      int fans = 0;
      for (std::size_t i = 0; i < fs.size(); ++i)
        fans += fans_of_v.find(static_cast<int>(i)) == static_cast<int>(i) ? 1 : 0;
      if (fans > 1) ++r.non_manifold_vertices;
    }
  }
  int comps = 0;
  const auto comp = connected_components(m.F, n, &comps);
  std::vector<char> seen(static_cast<std::size_t>(comps), 0);
  int used_comps = 0;
  for (std::size_t v = 0; v < n; ++v)
    if (used[v] && !seen[static_cast<std::size_t>(comp[v])]) {
      seen[static_cast<std::size_t>(comp[v])] = 1;
      ++used_comps;
    }
  r.components = used_comps;
  r.euler_characteristic =
      static_cast<long long>(n_used) - static_cast<long long>(r.edges) + static_cast<long long>(r.faces);
  return r;
}

/// @brief Checks any adapted mesh (reads it into canonical form first).
template <class M, class = std::enable_if_t<is_adapted_mesh<M>::value>>
auto check(const M& mesh) {
  return check(to_mesh_data(mesh));
}

}  // namespace chibi
