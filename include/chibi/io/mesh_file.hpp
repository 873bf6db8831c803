#pragma once
/// @file io/mesh_file.hpp
/// @brief chibi::io::MeshFile: what a mesh file (OBJ, OFF, PLY, STL) holds, kept losslessly.
///
/// A MeshFile has the geometry every algorithm needs (V: #V by 3 double positions, F: #F by 3
/// triangles, the polygons they come from) plus what each format needs to be written back
/// unchanged: UVs and normals with their per-corner indices, and a per-format layout (the
/// original text of OBJ/OFF lines, PLY elements and properties, STL facet normals and headers).
///
/// Writing the format a file was read from reproduces it: OBJ and OFF lines whose values did not
/// change are re-emitted byte for byte; PLY and STL are rewritten value for value (equal after
/// re-reading). Writing another format keeps the geometry (positions, polygons) and loses what
/// the target cannot hold or chibi does not translate: OBJ UVs, per-corner normals, groups,
/// materials and comments; PLY extra properties and elements; STL facet normals, attribute bytes
/// and solid names; OFF colours and comments. Per-vertex normals (NOFF, PLY nx ny nz) carry over
/// to OBJ, OFF and PLY.
///
/// Units: whatever the file uses. Indices are 0-based in memory.

#include "chibi/io/detail/common.hpp"
#include "chibi/error.hpp"
#include "chibi/mesh/traits.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <utility>
#include <memory>
#include <string>
#include <vector>

namespace chibi::io {

/// @brief The mesh file formats chibi reads and writes.
enum class Format { obj, off, ply, stl };

/// @brief Name of a format ("obj", "off", "ply", "stl").
inline const char* to_string(Format f) noexcept {
  switch (f) {
    case Format::obj:
      return "obj";
    case Format::off:
      return "off";
    case Format::ply:
      return "ply";
    case Format::stl:
      return "stl";
  }
  return "unknown";
}

/// @brief #UV by 2 texture coordinates (u, v).
using TexCoords = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

/// @brief What an OBJ file needs to be written back: its lines as read, and (informative) the
/// groups, objects and materials each polygon was in.
struct ObjLayout {
  std::vector<std::string> material_libraries;  ///< `mtllib` arguments, in file order
  std::vector<std::string> materials;           ///< `usemtl` names, in order of first use
  std::vector<std::string> groups;              ///< `g` arguments, in order of first use
  std::vector<std::string> objects;             ///< `o` names, in order of first use
  std::vector<int> polygon_material;            ///< #P: index into materials (-1 before any usemtl); empty if none
  std::vector<int> polygon_group;               ///< #P: index into groups (-1 before any g); empty if none
  std::vector<int> polygon_object;              ///< #P: index into objects (-1 before any o); empty if none
  /// The file's bytes as read (shared, immutable); null when the MeshFile was not read from an OBJ.
  std::shared_ptr<const std::string> original;
  /// @brief True when this MeshFile was read from an OBJ file.
  bool present() const { return original != nullptr; }
};

/// @brief What an OFF file needs to be written back.
struct OffLayout {
  std::string keyword;       ///< "OFF", "COFF", "NOFF", "CNOFF", "STOFF"... ("" if the file had none)
  bool has_normals = false;  ///< N flag: per-vertex normals follow the positions (MeshFile::N)
  bool has_colors = false;   ///< C flag: per-vertex colours (kept as text, not interpreted)
  /// The file's bytes as read (shared, immutable); null when the MeshFile was not read from an OFF.
  std::shared_ptr<const std::string> original;
  /// @brief True when this MeshFile was read from an OFF file.
  bool present() const { return original != nullptr; }
};

/// @brief PLY data encodings.
enum class PlyEncoding { ascii, binary_little_endian, binary_big_endian };

/// @brief PLY scalar types (8 to 64 bit; `char`/`int8` ... `double`/`float64`).
enum class PlyType { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

/// @brief One PLY property, with its values. All PLY types are exactly representable in double.
struct PlyProperty {
  std::string name;
  PlyType type = PlyType::float32;  ///< type of the value (of each item, for a list)
  bool is_list = false;
  PlyType count_type = PlyType::uint8;  ///< type of a list's length
  std::string type_name;                ///< spelling in the header ("float" or "float32"), kept on write
  std::string count_type_name;          ///< spelling of the count type (lists)
  /// Values: one per record (scalar) or all items of all records concatenated (list).
  /// Empty for `bound` properties, which are written from MeshFile::V, N or the polygons.
  std::vector<double> values;
  std::vector<std::size_t> list_start;  ///< list: #records+1 offsets into values
  bool bound = false;                   ///< vertex x y z / nx ny nz, face vertex_indices
};

/// @brief One PLY element (vertex, face, or any other) with its properties.
struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
  /// @brief The property with this name, or nullptr.
  const PlyProperty* find(const std::string& n) const {
    for (const auto& p : properties)
      if (p.name == n) return &p;
    return nullptr;
  }
};

/// @brief A `comment` or `obj_info` header line and its place among the declarations.
struct PlyHeaderLine {
  std::string text;            ///< the whole line, without its terminator
  std::size_t element = 0;     ///< number of elements declared before it
  std::size_t property = 0;    ///< number of properties of the last of those declared before it
  bool before_format = false;  ///< it came before the `format` line
};

/// @brief What a PLY file needs to be written back: header lines, elements, properties, values.
struct PlyLayout {
  bool read = false;  ///< this MeshFile was read from a PLY file
  PlyEncoding encoding = PlyEncoding::binary_little_endian;
  std::string version = "1.0";
  std::vector<PlyHeaderLine> header_lines;
  std::vector<PlyElement> elements;
  int vertex_element = -1, face_element = -1;  ///< indices into elements, -1 if absent
  /// @brief True when this MeshFile was read from a PLY file.
  bool present() const { return read; }
  /// @brief The element with this name, or nullptr.
  const PlyElement* find(const std::string& n) const {
    for (const auto& e : elements)
      if (e.name == n) return &e;
    return nullptr;
  }
};

/// @brief STL encodings.
enum class StlEncoding { ascii, binary };

/// @brief One `solid ... endsolid` block of an ASCII STL file.
struct StlSolid {
  std::string name;      ///< text after `solid` on its line (trimmed)
  std::string end_name;  ///< text after `endsolid` on its line (trimmed)
  std::size_t first_triangle = 0, triangle_count = 0;
};

/// @brief What an STL file needs to be written back: it has no shared vertices, so F keeps one
/// triangle per facet in file order (exact-duplicate positions welded into shared vertices).
struct StlLayout {
  bool read = false;  ///< this MeshFile was read from an STL file
  StlEncoding encoding = StlEncoding::binary;
  std::string header;                     ///< binary: the 80 header bytes
  std::vector<std::uint16_t> attributes;  ///< binary: #F attribute byte counts (often colours)
  Positions<double> facet_normals;        ///< #F by 3 facet normals as read
  std::vector<StlSolid> solids;           ///< ascii: the solids, covering F in order
  /// Corners (3 * triangle + k) whose own position differs from their welded vertex only in the
  /// sign of a zero (-0 vs +0), with that position: written back while the vertex is unmoved.
  std::vector<std::pair<std::size_t, std::array<double, 3>>> signed_zero_corners;
  /// @brief True when this MeshFile was read from an STL file.
  bool present() const { return read; }
};

/// @brief A mesh file as read, losslessly. See the file comment for what each format keeps.
///
/// Polygons are stored as corners: polygon p has the corners polygon_start[p] ..
/// polygon_start[p+1]-1; corner c is at vertex corner_vertex[c], has texture coordinate
/// corner_uv[c] (row of UV, -1 for none) and normal corner_normal[c] (row of N, -1 for none).
/// corner_uv / corner_normal are empty when no corner has one. Per-vertex normals (NOFF, PLY
/// nx ny nz) have N.rows() == V.rows() and corner_normal empty.
struct MeshFile {
  Format format = Format::obj;           ///< the format it was read from (obj for made ones)
  std::string source;                    ///< path (or name) read, for messages
  Positions<double> V;                   ///< #V by 3 positions
  Triangles F;                           ///< #F by 3 triangles (polygons triangulated), for the algorithms
  std::vector<int> polygon_of_triangle;  ///< #F: the polygon each triangle comes from
  std::vector<int> polygon_start;        ///< #P+1 offsets into the corner arrays (empty: no polygons)
  std::vector<int> corner_vertex;        ///< #C vertex of each corner
  TexCoords UV;                          ///< #UV by 2 texture coordinates (OBJ vt)
  std::vector<int> corner_uv;            ///< #C or empty
  Positions<double> N;                   ///< #N by 3 normals (OBJ vn; per-vertex for OFF, PLY)
  std::vector<int> corner_normal;        ///< #C or empty
  ObjLayout obj;
  OffLayout off;
  PlyLayout ply;
  StlLayout stl;

  /// @brief Number of polygons (faces as written in the file).
  std::size_t polygon_count() const { return polygon_start.empty() ? 0 : polygon_start.size() - 1; }
  /// @brief Number of corners of polygon p.
  int polygon_size(std::size_t p) const { return polygon_start[p + 1] - polygon_start[p]; }
  /// @brief True when the normals are per vertex (N.rows() == V.rows(), no corner indices).
  bool normals_per_vertex() const { return N.rows() > 0 && corner_normal.empty() && N.rows() == V.rows(); }
};

}  // namespace chibi::io

namespace chibi::detail::io {
inline void fill_polygons_from_triangles(chibi::io::MeshFile& m) {
  const auto nf = static_cast<std::size_t>(m.F.rows());
  m.polygon_start.resize(nf + 1);
  m.corner_vertex.resize(3 * nf);
  m.polygon_of_triangle.resize(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    m.polygon_start[f] = static_cast<int>(3 * f);
    m.polygon_of_triangle[f] = static_cast<int>(f);
    for (int k = 0; k < 3; ++k)
      m.corner_vertex[3 * f + static_cast<std::size_t>(k)] = m.F(static_cast<Eigen::Index>(f), k);
  }
  m.polygon_start[nf] = static_cast<int>(3 * nf);
}

/// What a writer takes from outside the MeshFile: positions, normals, STL facet normals (so a
/// write with new positions needs no copy of the whole MeshFile).
struct Geometry {
  const Positions<double>& V;
  const Positions<double>& N;
  const Positions<double>& facet_normals;
};
inline Geometry geometry_of(const chibi::io::MeshFile& m) { return {m.V, m.N, m.stl.facet_normals}; }

/// Throws invalid_argument unless the MeshFile (with geometry g) is consistent enough to be
/// written safely.
inline void validate_for_write(const chibi::io::MeshFile& m, const Geometry& g, const char* where) {
  const Eigen::Index nv = g.V.rows();
  if (nv > std::numeric_limits<int>::max()) fail(ErrorCode::invalid_argument, where, "too many vertices (", nv, ")");
  for (Eigen::Index i = 0; i < nv; ++i)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(g.V(i, k)))
        fail(ErrorCode::invalid_argument, where, "vertex ", i, " has a non-finite coordinate (", g.V(i, k), ")");
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (m.F(f, k) < 0 || m.F(f, k) >= nv)
        fail(ErrorCode::invalid_argument, where, "triangle ", f, " corner ", k, " references vertex ", m.F(f, k),
             " but there are ", nv, " vertices");
  const std::size_t np = m.polygon_count(), nc = m.corner_vertex.size();
  if (!m.polygon_start.empty()) {
    if (m.polygon_start[0] != 0 || static_cast<std::size_t>(m.polygon_start[np]) != nc)
      fail(ErrorCode::invalid_argument, where, "polygon_start must run from 0 to the number of corners (", nc, ")");
    for (std::size_t p = 0; p < np; ++p)
      if (m.polygon_start[p + 1] - m.polygon_start[p] < 3)
        fail(ErrorCode::invalid_argument, where, "polygon ", p, " has ", m.polygon_start[p + 1] - m.polygon_start[p],
             " corners (at least 3 needed)");
  } else if (nc != 0) {
    fail(ErrorCode::invalid_argument, where, "corner_vertex is not empty but polygon_start is");
  }
  for (std::size_t c = 0; c < nc; ++c)
    if (m.corner_vertex[c] < 0 || m.corner_vertex[c] >= nv)
      fail(ErrorCode::invalid_argument, where, "corner ", c, " references vertex ", m.corner_vertex[c],
           " but there are ", nv, " vertices");
  auto check_attr = [&](const std::vector<int>& idx, Eigen::Index rows, const char* what) {
    if (idx.empty()) return;
    if (idx.size() != nc)
      fail(ErrorCode::invalid_argument, where, what, " has ", idx.size(), " entries but there are ", nc, " corners");
    for (std::size_t c = 0; c < nc; ++c)
      if (idx[c] < -1 || idx[c] >= rows)
        fail(ErrorCode::invalid_argument, where, what, "[", c, "] = ", idx[c], " but there are ", rows, " rows");
  };
  check_attr(m.corner_uv, m.UV.rows(), "corner_uv");
  check_attr(m.corner_normal, g.N.rows(), "corner_normal");
}

/// Normals after moving the vertices of m to P (see chibi::io::with_positions): N (MeshFile::N)
/// and FN (STL facet normals) start as m's and are updated where the geometry moved.
inline void update_normals(const chibi::io::MeshFile& m, const Positions<double>& P, Positions<double>& N,
                           Positions<double>& FN) {
  if (N.rows() > 0) {
    if (!m.corner_normal.empty())
      recompute_normals(m.V, P, m.polygon_start, m.corner_vertex, m.corner_normal, N);
    else if (N.rows() == m.V.rows())
      recompute_normals(m.V, P, m.polygon_start, m.corner_vertex, m.corner_vertex, N);
  }
  if (m.stl.present() && FN.rows() == m.F.rows()) {
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      bool moved = false;
      for (int k = 0; k < 3; ++k) moved = moved || !same_row_bits(m.V, m.F(f, k), P, m.F(f, k));
      if (!moved || FN.row(f).isZero(0)) continue;
      const Vec3<double> a = P.row(m.F(f, 0)).transpose(), b = P.row(m.F(f, 1)).transpose(),
                         c = P.row(m.F(f, 2)).transpose();
      const Vec3<double> n = cross3(b - a, c - a);
      const double len = n.norm();
      if (len > 0 && std::isfinite(len)) FN.row(f) = (n / len).transpose();
    }
  }
}

/// New positions as double, checked to be #V by 3 and finite (invalid_argument otherwise).
template <class Derived>
Positions<double> checked_positions(const chibi::io::MeshFile& m, const Eigen::MatrixBase<Derived>& P,
                                    const char* where) {
  if (P.rows() != m.V.rows() || P.cols() != 3)
    fail(ErrorCode::invalid_argument, where, "new positions are ", P.rows(), " by ", P.cols(), " but the mesh has ",
         m.V.rows(), " vertices (expected #V by 3)");
  Positions<double> Pd = P.template cast<double>();
  for (Eigen::Index i = 0; i < Pd.rows(); ++i)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(Pd(i, k)))
        fail(ErrorCode::invalid_argument, where, "new position of vertex ", i, " is not finite (", Pd(i, k), ")");
  return Pd;
}
}  // namespace chibi::detail::io

namespace chibi::io {

/// @brief A MeshFile holding just a triangle mesh (no layout), ready to be written in any format.
/// @param[in] V #V by 3 positions (float or double)
/// @param[in] F #F by 3 triangle indices
/// @return a MeshFile whose polygons are the triangles of F
/// @throws chibi::InvalidInput (invalid_mesh) for wrong shapes, non-finite positions or indices out of range.
template <class DV, class DF>
MeshFile make_mesh_file(const Eigen::MatrixBase<DV>& V, const Eigen::MatrixBase<DF>& F) {
  using chibi::detail::fail;
  if (V.cols() != 3) fail(ErrorCode::invalid_mesh, "make_mesh_file", "V has ", V.cols(), " columns (expected #V by 3)");
  if (F.cols() != 3) fail(ErrorCode::invalid_mesh, "make_mesh_file", "F has ", F.cols(), " columns (expected #F by 3)");
  MeshFile m;
  m.source = "(made)";
  m.V = V.template cast<double>();
  if (!m.V.allFinite()) fail(ErrorCode::invalid_mesh, "make_mesh_file", "V has non-finite coordinates");
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || static_cast<Eigen::Index>(F(f, k)) >= V.rows())
        fail(ErrorCode::invalid_mesh, "make_mesh_file", "face ", f, " corner ", k, " references vertex ",
             static_cast<long long>(F(f, k)), " but there are ", V.rows(), " vertices");
  m.F = F.template cast<int>();
  chibi::detail::io::fill_polygons_from_triangles(m);
  return m;
}

/// @brief The canonical mesh (positions and triangles) of a MeshFile, in the scalar of choice.
template <class Scalar = double>
MeshData<Scalar> mesh_data(const MeshFile& m) {
  MeshData<Scalar> d;
  d.V = m.V.template cast<Scalar>();
  d.F = m.F;
  return d;
}

/// @brief A copy of m with new positions; normals that depend on moved vertices are recomputed.
///
/// Normals (OBJ vn, NOFF and PLY nx ny nz) become area-weighted: normal k is the normalized sum of
/// the vector areas of the polygons having a corner that uses k. So per-vertex normals, and OBJ vn
/// indices that follow the v indices, get area-weighted vertex normals; vn shared by a face's
/// corners get the face normal. STL facet normals of moved triangles are recomputed (a zero normal,
/// meaning "none", stays zero). Normals of unmoved geometry keep their value (and their text).
/// @param[in] m what was read
/// @param[in] P #V by 3 new positions (float or double)
/// @throws chibi::InvalidInput (invalid_argument) if P is not #V by 3 or not finite.
template <class Derived>
MeshFile with_positions(const MeshFile& m, const Eigen::MatrixBase<Derived>& P) {
  Positions<double> Pd = chibi::detail::io::checked_positions(m, P, "with_positions");
  chibi::detail::io::validate_for_write(m, chibi::detail::io::geometry_of(m), "with_positions");
  MeshFile out = m;
  chibi::detail::io::update_normals(m, Pd, out.N, out.stl.facet_normals);
  out.V = std::move(Pd);
  return out;
}

}  // namespace chibi::io
