#pragma once
/// @file io/stl.hpp
/// @brief STL reader and writer (ASCII and binary), lossless.
///
/// STL stores each triangle with its own three positions. The reader welds exactly equal
/// positions (-0 and +0 count as equal) into shared vertices, in order of first appearance, so
/// MeshFile::V / F are an indexed mesh for the algorithms; F keeps one triangle per facet in file
/// order, so writing gives back the same number of triangles in the same order with the same
/// positions (a vertex first seen as -0 is written as -0 at all its corners). Facet normals, the
/// binary header and attribute bytes, and ASCII solid names are kept in MeshFile::stl.
/// A file is binary when its size is exactly 84 + 50 * (the triangle count at byte 80), else
/// ASCII if it starts with `solid`; binary positions are float, so positions written to a binary
/// STL are rounded to float.
///
/// Errors (parse_error) name the file and the line (ASCII) or the triangle and byte offset
/// (binary); triangles are 0-based.

#include "chibi/io/detail/common.hpp"
#include "chibi/io/mesh_file.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>
#include "chibi/io/detail/stl.hpp"

namespace chibi::io {

/// @brief Reads STL data (the bytes of a file, ASCII or binary) into a MeshFile.
/// @param[in] data the file's bytes
/// @param[in] name the name used in error messages and MeshFile::source
/// @throws chibi::Error (parse_error) for a binary size that does not match its triangle count
///         (truncated or trailing data), malformed or truncated ASCII (missing keywords, numbers,
///         `endsolid`), non-finite positions, and binary data in an ASCII file.
inline MeshFile read_stl_string(std::string data, const std::string& name = "(string)") {
  return chibi::detail::io::parse_stl(std::move(data), name);
}

/// @brief Reads an STL file.
/// @throws chibi::Error (io_error) if it cannot be read, else as read_stl_string.
inline MeshFile read_stl(const std::filesystem::path& path) {
  return read_stl_string(chibi::io::read_file(path, "read_stl"), path.string());
}

/// @brief The bytes of a MeshFile as STL (what write_stl writes): the triangles of F.
/// @param[in] encoding default: the one read (binary for other sources)
/// @throws chibi::InvalidInput (invalid_argument) if the MeshFile is inconsistent.
inline std::string write_stl_string(const MeshFile& m, std::optional<StlEncoding> encoding = std::nullopt) {
  return chibi::detail::io::stl_to_string(m, chibi::detail::io::geometry_of(m), encoding);
}

/// @brief Writes a MeshFile as STL, atomically (temporary file, then rename).
/// @throws chibi::Error (io_error) naming the path if it cannot be written; nothing partial is left.
inline void write_stl(const std::filesystem::path& path, const MeshFile& m,
                      std::optional<StlEncoding> encoding = std::nullopt) {
  chibi::io::write_file_atomic(path, write_stl_string(m, encoding), "write_stl");
}

}  // namespace chibi::io
