#pragma once
/// @file io/ply.hpp
/// @brief Stanford PLY reader and writer (ascii, binary_little_endian, binary_big_endian), lossless.
///
/// Every element, property (scalar or list, all eight PLY types under either spelling), comment
/// and obj_info line is kept and written back in its place. The `vertex` element's x y z (any
/// scalar type) become MeshFile::V and nx ny nz (if all three are there) MeshFile::N; the `face`
/// element's `vertex_indices` (or `vertex_index`) list becomes the polygons, triangulated into
/// MeshFile::F. All other values are kept in MeshFile::ply (as double, which holds every PLY value
/// exactly) and written back with their own type: re-reading gives the same values. Positions
/// written into float properties are rounded to float.
///
/// Declared counts are checked against the file size before anything is allocated. Errors
/// (parse_error) name the file and the header line, or the element, record and property with the
/// line (ascii) or byte offset (binary); elements and records are 0-based.

#include "chibi/io/detail/common.hpp"
#include "chibi/io/mesh_file.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>
#include "chibi/io/detail/ply.hpp"

namespace chibi::io {

/// @brief Reads PLY data (the bytes of a file, ascii or binary) into a MeshFile.
/// @param[in] data the file's bytes
/// @param[in] name the name used in error messages and MeshFile::source
/// @throws chibi::Error (parse_error) for a missing 'ply' line, 'format' or 'end_header', unknown
///         keywords or property types, counts the file cannot hold, truncated or malformed data,
///         trailing data, non-finite positions, faces with fewer than 3 vertices or indices out of
///         range; naming the header line, or element, record, property and line / byte offset.
inline MeshFile read_ply_string(std::string data, const std::string& name = "(string)") {
  return chibi::detail::io::parse_ply(std::move(data), name);
}

/// @brief Reads a PLY file.
/// @throws chibi::Error (io_error) if it cannot be read, else as read_ply_string.
inline MeshFile read_ply(const std::filesystem::path& path) {
  return read_ply_string(chibi::io::read_file(path, "read_ply"), path.string());
}

/// @brief The bytes of a MeshFile as PLY (what write_ply writes).
/// @param[in] m the mesh file
/// @param[in] encoding the encoding; default: the one read (binary_little_endian for other sources)
/// @throws chibi::InvalidInput (invalid_argument) if the MeshFile is inconsistent (e.g. a kept
///         property's values no longer match its element's count, or do not fit their type).
inline std::string write_ply_string(const MeshFile& m, std::optional<PlyEncoding> encoding = std::nullopt) {
  return chibi::detail::io::ply_to_string(m, chibi::detail::io::geometry_of(m), encoding);
}

/// @brief Writes a MeshFile as PLY, atomically (temporary file, then rename).
/// @throws chibi::Error (io_error) naming the path if it cannot be written; nothing partial is left.
inline void write_ply(const std::filesystem::path& path, const MeshFile& m,
                      std::optional<PlyEncoding> encoding = std::nullopt) {
  chibi::io::write_file_atomic(path, write_ply_string(m, encoding), "write_ply");
}

}  // namespace chibi::io
