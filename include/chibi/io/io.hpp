#pragma once
/// @file io/io.hpp
/// @brief Mesh files in and out: read_mesh / write_mesh by file extension (OBJ, OFF, PLY, STL).
///
/// Reading keeps everything needed to write the file back losslessly (see chibi/io/mesh_file.hpp);
/// writing to the format that was read reproduces the file (unchanged OBJ/OFF lines byte for
/// byte). Writes are atomic: a temporary file in the target's folder, renamed onto the target;
/// on failure nothing partial is left and chibi::Error (io_error) names the path.
///
///     auto file = chibi::io::read_mesh("spot.obj");          // file.V, file.F for the algorithms
///     Positions<double> P = ...;                              // new positions, same vertices
///     chibi::io::write_mesh("spot_chibi.obj", file, P);       // only v (and vn) lines change
///
/// A MeshFile is itself a chibi mesh (mesh_traits specialization below).

#include "chibi/error.hpp"
#include "chibi/io/mesh_file.hpp"
#include "chibi/io/obj.hpp"
#include "chibi/io/off.hpp"
#include "chibi/io/ply.hpp"
#include "chibi/io/stl.hpp"
#include "chibi/mesh/eigen.hpp"
#include "chibi/mesh/traits.hpp"

#include <array>
#include <filesystem>
#include <string>

namespace chibi::io {

/// @brief The format of a path's extension (.obj, .off, .ply, .stl; case-insensitive).
/// @throws chibi::Error (unsupported) for any other extension, naming the path.
inline Format format_from_path(const std::filesystem::path& path) {
  const std::string ext = chibi::detail::io::lower(path.extension().string());
  if (ext == ".obj") return Format::obj;
  if (ext == ".off") return Format::off;
  if (ext == ".ply") return Format::ply;
  if (ext == ".stl") return Format::stl;
  chibi::detail::fail(ErrorCode::unsupported, "format_from_path", "unknown mesh file extension '",
                      path.extension().string(), "' of '", path.string(), "' (expected .obj, .off, .ply or .stl)");
}

/// @brief Reads a mesh file in the format of its extension.
/// @return what was read, losslessly; V and F are ready for the algorithms
/// @throws chibi::Error: unsupported (extension), io_error (cannot read), parse_error (bad file,
///         naming the line or element).
inline MeshFile read_mesh(const std::filesystem::path& path) {
  switch (format_from_path(path)) {
    case Format::obj:
      return read_obj(path);
    case Format::off:
      return read_off(path);
    case Format::ply:
      return read_ply(path);
    case Format::stl:
      return read_stl(path);
  }
  chibi::detail::fail(ErrorCode::unsupported, "read_mesh", "unknown format");
}

/// @brief Writes a mesh file in the format of the path's extension, atomically.
///
/// The format it was read from round-trips losslessly; another format gets the geometry
/// (positions, polygons; STL: triangles) and what it can hold (see chibi/io/mesh_file.hpp).
/// PLY and STL keep the encoding read (binary little endian / binary for other sources).
/// @throws chibi::Error: unsupported (extension), io_error (cannot write; nothing partial is left),
///         chibi::InvalidInput (invalid_argument) if the MeshFile is inconsistent.
inline void write_mesh(const std::filesystem::path& path, const MeshFile& m) {
  switch (format_from_path(path)) {
    case Format::obj:
      return write_obj(path, m);
    case Format::off:
      return write_off(path, m);
    case Format::ply:
      return write_ply(path, m);
    case Format::stl:
      return write_stl(path, m);
  }
}

/// @brief Writes a mesh file with new positions: only positions (and normals, recomputed where
/// the geometry moved; see with_positions) change, everything else is written as read.
/// @param[in] new_positions #V by 3 (float or double)
/// @throws as write_mesh, and chibi::InvalidInput (invalid_argument) if new_positions is not
///         #V by 3 or not finite.
template <class Derived>
void write_mesh(const std::filesystem::path& path, const MeshFile& m, const Eigen::MatrixBase<Derived>& new_positions) {
  namespace dio = chibi::detail::io;
  const Format f = format_from_path(path);  // an unknown extension fails before any work
  const Positions<double> P = dio::checked_positions(m, new_positions, "write_mesh");
  dio::validate_for_write(m, dio::geometry_of(m), "write_mesh");
  Positions<double> N = m.N, FN = m.stl.facet_normals;
  dio::update_normals(m, P, N, FN);
  const dio::Geometry g{P, N, FN};
  switch (f) {
    case Format::obj:
      return chibi::io::write_file_atomic(path, dio::obj_to_string(m, g), "write_obj");
    case Format::off:
      return chibi::io::write_file_atomic(path, dio::off_to_string(m, g), "write_off");
    case Format::ply:
      return chibi::io::write_file_atomic(path, dio::ply_to_string(m, g, std::nullopt), "write_ply");
    case Format::stl:
      return chibi::io::write_file_atomic(path, dio::stl_to_string(m, g, std::nullopt), "write_stl");
  }
}

}  // namespace chibi::io

namespace chibi {

/// @brief A MeshFile is a (writable) chibi mesh: its positions V and triangles F.
template <>
struct mesh_traits<io::MeshFile> : detail::vf_writable_mesh_traits<io::MeshFile, double> {};

}  // namespace chibi
