#pragma once
/// @file io/obj.hpp
/// @brief Wavefront OBJ reader and writer, lossless.
///
/// Read: `v x y z [w | r g b]`, `vt u [v [w]]`, `vn x y z`, and `f` with corners `v`, `v/vt`,
/// `v//vn`, `v/vt/vn`, positive (1-based) or negative (relative) indices; a backslash at the end
/// of a line continues it. Polygons are kept as read and triangulated into MeshFile::F (fan for
/// convex ones, ear clipping otherwise). Every other line (comments, `mtllib`, `usemtl`, `g`, `o`,
/// `s`, `l`, anything else) is kept verbatim in place; `mtllib`/`usemtl`/`g`/`o` are also listed in
/// MeshFile::obj. Write: every line whose parsed values are unchanged is re-emitted byte for byte;
/// a changed `v`/`vt`/`vn` line gets the new numbers (shortest round-trip text) followed by the
/// rest of its original line (w, colours, comments); a changed `f` line is regenerated.
///
/// Errors (chibi::Error, parse_error) name the file and line; faces and corners in messages are
/// 1-based like OBJ indices, e.g. `chibi::read_obj: face 12 corner 3 references vertex 907 but the
/// file has 900 vertices (file.obj line 1834)`.

#include "chibi/io/detail/common.hpp"
#include "chibi/io/mesh_file.hpp"

#include <filesystem>
#include <string>
#include <unordered_map>
#include <vector>
#include "chibi/io/detail/obj.hpp"

namespace chibi::io {

/// @brief Reads OBJ text (e.g. a file's contents) into a MeshFile.
/// @param[in] text the OBJ text
/// @param[in] name the name used in error messages and MeshFile::source
/// @return what was read; F holds the triangulated polygons
/// @throws chibi::Error (parse_error) naming the line, for malformed numbers, fewer than 3
///         coordinates, non-finite positions, faces with fewer than 3 corners, indices 0, beyond
///         the end or (negative) before the start, and binary data.
inline MeshFile read_obj_string(std::string text, const std::string& name = "(string)") {
  return chibi::detail::io::parse_obj(std::move(text), name);
}

/// @brief Reads an OBJ file.
/// @throws chibi::Error (io_error) if it cannot be read, (parse_error) as read_obj_string.
inline MeshFile read_obj(const std::filesystem::path& path) {
  return read_obj_string(chibi::io::read_file(path, "read_obj"), path.string());
}

/// @brief The OBJ text of a MeshFile (what write_obj writes).
/// @throws chibi::InvalidInput (invalid_argument) if the MeshFile is inconsistent, or was read
///         from an OBJ and its counts (v, vt, vn, f) have changed since.
inline std::string write_obj_string(const MeshFile& m) {
  return chibi::detail::io::obj_to_string(m, chibi::detail::io::geometry_of(m));
}

/// @brief Writes a MeshFile as OBJ, atomically (temporary file, then rename).
/// @throws chibi::Error (io_error) naming the path if it cannot be written; nothing partial is left.
inline void write_obj(const std::filesystem::path& path, const MeshFile& m) {
  chibi::io::write_file_atomic(path, write_obj_string(m), "write_obj");
}

}  // namespace chibi::io
