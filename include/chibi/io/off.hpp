#pragma once
/// @file io/off.hpp
/// @brief Geomview OFF reader and writer (ASCII), lossless.
///
/// Read: an optional header keyword `[ST][C][N]OFF` (N: per-vertex normals after each position,
/// read into MeshFile::N; C colours and ST texture coordinates are kept as text), the counts
/// `#V #F [#E]` (on the keyword's line or the next), one vertex per line, one face per line
/// (`n i_0 ... i_n-1 [colour]`, 0-based), `#` comments and blank lines anywhere. Polygons are
/// triangulated into MeshFile::F. Binary OFF and 4D/nD OFF are not supported (unsupported).
/// Write: lines whose values are unchanged are re-emitted byte for byte; a changed vertex line
/// gets the new numbers followed by the rest of its original line (colours, comments).
///
/// Errors (parse_error) name the file and line; faces, corners and vertices in messages are
/// 0-based like OFF indices.

#include "chibi/io/detail/common.hpp"
#include "chibi/io/mesh_file.hpp"

#include <filesystem>
#include <string>
#include <vector>
#include "chibi/io/detail/off.hpp"

namespace chibi::io {

/// @brief Reads OFF text into a MeshFile.
/// @param[in] text the OFF text
/// @param[in] name the name used in error messages and MeshFile::source
/// @throws chibi::Error (parse_error) naming the line, for a missing or malformed header, counts
///         larger than the file can hold, missing (truncated) or extra vertex/face lines, malformed
///         or non-finite coordinates, faces with fewer than 3 vertices or indices out of range,
///         and binary data; (unsupported) for binary or nD OFF.
inline MeshFile read_off_string(std::string text, const std::string& name = "(string)") {
  return chibi::detail::io::parse_off(std::move(text), name);
}

/// @brief Reads an OFF file.
/// @throws chibi::Error (io_error) if it cannot be read, else as read_off_string.
inline MeshFile read_off(const std::filesystem::path& path) {
  return read_off_string(chibi::io::read_file(path, "read_off"), path.string());
}

/// @brief The OFF text of a MeshFile (what write_off writes).
/// @throws chibi::InvalidInput (invalid_argument) if the MeshFile is inconsistent, or was read
///         from an OFF and its vertex or face count has changed since.
inline std::string write_off_string(const MeshFile& m) {
  return chibi::detail::io::off_to_string(m, chibi::detail::io::geometry_of(m));
}

/// @brief Writes a MeshFile as OFF, atomically (temporary file, then rename).
/// @throws chibi::Error (io_error) naming the path if it cannot be written; nothing partial is left.
inline void write_off(const std::filesystem::path& path, const MeshFile& m) {
  chibi::io::write_file_atomic(path, write_off_string(m), "write_off");
}

}  // namespace chibi::io
