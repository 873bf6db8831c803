#pragma once
/// @file io/detail/ply.hpp
/// @brief Not API: the PLY parser and formatter behind io/ply.hpp.

#include "chibi/io/detail/common.hpp"
#include "chibi/io/mesh_file.hpp"
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace chibi::detail::io {

using chibi::io::PlyElement;
using chibi::io::PlyEncoding;
using chibi::io::PlyProperty;
using chibi::io::PlyType;

inline std::size_t ply_size(PlyType t) {
  switch (t) {
    case PlyType::int8:
    case PlyType::uint8:
      return 1;
    case PlyType::int16:
    case PlyType::uint16:
      return 2;
    case PlyType::int32:
    case PlyType::uint32:
    case PlyType::float32:
      return 4;
    case PlyType::float64:
      return 8;
  }
  return 1;
}
inline bool ply_is_integer(PlyType t) { return t != PlyType::float32 && t != PlyType::float64; }
inline bool ply_type_from_name(std::string_view s, PlyType& t) {
  static const std::pair<const char*, PlyType> names[] = {
      {"char", PlyType::int8},      {"int8", PlyType::int8},       {"uchar", PlyType::uint8},
      {"uint8", PlyType::uint8},    {"short", PlyType::int16},     {"int16", PlyType::int16},
      {"ushort", PlyType::uint16},  {"uint16", PlyType::uint16},   {"int", PlyType::int32},
      {"int32", PlyType::int32},    {"uint", PlyType::uint32},     {"uint32", PlyType::uint32},
      {"float", PlyType::float32},  {"float32", PlyType::float32}, {"double", PlyType::float64},
      {"float64", PlyType::float64}};
  for (const auto& [n, v] : names)
    if (s == n) return t = v, true;
  return false;
}
inline const char* ply_type_name(PlyType t) {
  switch (t) {
    case PlyType::int8:
      return "char";
    case PlyType::uint8:
      return "uchar";
    case PlyType::int16:
      return "short";
    case PlyType::uint16:
      return "ushort";
    case PlyType::int32:
      return "int";
    case PlyType::uint32:
      return "uint";
    case PlyType::float32:
      return "float";
    case PlyType::float64:
      return "double";
  }
  return "?";
}
inline void ply_int_range(PlyType t, long long& lo, long long& hi) {
  switch (t) {
    case PlyType::int8:
      lo = -128, hi = 127;
      return;
    case PlyType::uint8:
      lo = 0, hi = 255;
      return;
    case PlyType::int16:
      lo = -32768, hi = 32767;
      return;
    case PlyType::uint16:
      lo = 0, hi = 65535;
      return;
    case PlyType::int32:
      lo = -2147483648LL, hi = 2147483647LL;
      return;
    case PlyType::uint32:
      lo = 0, hi = 4294967295LL;
      return;
    default:
      lo = hi = 0;
  }
}

/// Reads one binary value (the caller checked that ply_size(t) bytes are there).
inline double ply_get(const unsigned char* p, PlyType t, bool big) {
  const std::size_t n = ply_size(t);
  std::uint64_t u = 0;
  for (std::size_t i = 0; i < n; ++i) u |= static_cast<std::uint64_t>(p[big ? n - 1 - i : i]) << (8 * i);
  switch (t) {
    case PlyType::int8:
      return static_cast<std::int8_t>(static_cast<std::uint8_t>(u));
    case PlyType::uint8:
      return static_cast<std::uint8_t>(u);
    case PlyType::int16:
      return static_cast<std::int16_t>(static_cast<std::uint16_t>(u));
    case PlyType::uint16:
      return static_cast<std::uint16_t>(u);
    case PlyType::int32:
      return static_cast<std::int32_t>(static_cast<std::uint32_t>(u));
    case PlyType::uint32:
      return static_cast<std::uint32_t>(u);
    case PlyType::float32: {
      const auto w = static_cast<std::uint32_t>(u);
      float f;
      std::memcpy(&f, &w, 4);
      return f;
    }
    case PlyType::float64: {
      double d;
      std::memcpy(&d, &u, 8);
      return d;
    }
  }
  return 0;
}

/// Appends one binary value (v already checked to be representable for integer types).
inline void ply_put(std::string& out, double v, PlyType t, bool big) {
  std::uint64_t u = 0;
  switch (t) {
    case PlyType::int8:
    case PlyType::int16:
    case PlyType::int32:
      u = static_cast<std::uint64_t>(static_cast<long long>(v));
      break;
    case PlyType::uint8:
    case PlyType::uint16:
    case PlyType::uint32:
      u = static_cast<std::uint64_t>(v);
      break;
    case PlyType::float32: {
      const float f = static_cast<float>(v);
      std::uint32_t w;
      std::memcpy(&w, &f, 4);
      u = w;
      break;
    }
    case PlyType::float64:
      std::memcpy(&u, &v, 8);
      break;
  }
  const std::size_t n = ply_size(t);
  char b[8];
  for (std::size_t i = 0; i < n; ++i) b[big ? n - 1 - i : i] = static_cast<char>((u >> (8 * i)) & 0xFF);
  out.append(b, n);
}

/// Which MeshFile field a property is written from: 0 none, 1-3 x y z, 4-6 nx ny nz, 7 face corners.
inline int ply_binding(const chibi::io::PlyLayout& lay, std::size_t e, const PlyProperty& p, bool has_normals) {
  if (static_cast<int>(e) == lay.vertex_element) {
    if (p.name == "x") return 1;
    if (p.name == "y") return 2;
    if (p.name == "z") return 3;
    if (has_normals && p.name == "nx") return 4;
    if (has_normals && p.name == "ny") return 5;
    if (has_normals && p.name == "nz") return 6;
  }
  if (static_cast<int>(e) == lay.face_element && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index"))
    return 7;
  return 0;
}

inline chibi::io::MeshFile parse_ply(std::string data, const std::string& name) {
  constexpr const char* fn = "read_ply";
  chibi::io::MeshFile out;
  out.format = chibi::io::Format::ply;
  out.source = name;
  chibi::io::PlyLayout& lay = out.ply;
  const char* const b = data.data();
  const std::size_t n = data.size();

  // ---- header
  std::size_t pos = 0, line_no = 0;
  auto header_fail = [&](const std::string& what) {
    fail(ErrorCode::parse_error, fn, what, " (", name, " header line ", line_no, ")");
  };
  auto next_line = [&](std::string_view& line) {  // false at the end of the data
    if (pos >= n) return false;
    const void* nl = std::memchr(b + pos, '\n', n - pos);
    const std::size_t end = nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - b) : n;
    std::size_t ce = end;
    if (ce > pos && b[ce - 1] == '\r') --ce;
    line = std::string_view(b + pos, ce - pos);
    pos = nl ? end + 1 : n;
    ++line_no;
    for (const char c : line)
      if (static_cast<unsigned char>(c) < 0x20 && c != '\t')
        header_fail("binary data in the header (a missing 'end_header'?)");
    return true;
  };
  std::string_view line;
  {
    const bool got = next_line(line);
    std::size_t k = line.size();
    while (k > 0 && is_space(line[k - 1])) --k;
    if (!got || line.substr(0, k) != "ply")
      fail(ErrorCode::parse_error, fn, "not a PLY file: the first line must be 'ply' (", name, ")");
  }
  bool have_format = false, ended = false;
  while (!ended && next_line(line)) {
    const char* q = line.data();
    const char* le = q + line.size();
    const std::string_view key = first_token(q, le);
    auto token = [&]() { return first_token(q, le); };
    if (key == "comment" || key == "obj_info") {
      chibi::io::PlyHeaderLine h;
      h.text = std::string(line);
      h.element = lay.elements.size();
      h.property = lay.elements.empty() ? 0 : lay.elements.back().properties.size();
      h.before_format = !have_format;
      lay.header_lines.push_back(std::move(h));
    } else if (key == "format") {
      if (have_format) header_fail("a second 'format' line");
      const std::string_view enc = token(), ver = token();
      if (enc == "ascii")
        lay.encoding = PlyEncoding::ascii;
      else if (enc == "binary_little_endian")
        lay.encoding = PlyEncoding::binary_little_endian;
      else if (enc == "binary_big_endian")
        lay.encoding = PlyEncoding::binary_big_endian;
      else
        header_fail(cat("unknown format ", quote(enc), " (expected ascii, binary_little_endian or binary_big_endian)"));
      if (ver.empty()) header_fail("the format line has no version");
      lay.version = std::string(ver);
      have_format = true;
    } else if (key == "element") {
      PlyElement el;
      el.name = std::string(token());
      const char* c = skip_spaces(q, le);
      long long count = -1;
      if (el.name.empty() || parse_integer(c, le, count) != NumberStatus::ok || count < 0 ||
          !first_token(c, le).empty())
        header_fail(cat("expected 'element <name> <count>', got ", quote(line)));
      el.count = static_cast<std::size_t>(count);
      lay.elements.push_back(std::move(el));
    } else if (key == "property") {
      if (lay.elements.empty()) header_fail("a property before any element");
      PlyProperty pr;
      std::string_view t = token();
      if (t == "list") {
        pr.is_list = true;
        const std::string_view ct = token();
        if (!ply_type_from_name(ct, pr.count_type)) header_fail(cat("unknown property type ", quote(ct)));
        if (!ply_is_integer(pr.count_type))
          header_fail(cat("the count type of a list must be an integer type, got ", quote(ct)));
        pr.count_type_name = std::string(ct);
        t = token();
      }
      if (!ply_type_from_name(t, pr.type)) header_fail(cat("unknown property type ", quote(t)));
      pr.type_name = std::string(t);
      pr.name = std::string(token());
      if (pr.name.empty() || !token().empty()) header_fail(cat("expected 'property <type> <name>', got ", quote(line)));
      lay.elements.back().properties.push_back(std::move(pr));
    } else if (key == "end_header") {
      ended = true;
    } else if (key.empty()) {
      header_fail("an empty header line");
    } else {
      header_fail(cat("unknown header keyword ", quote(key)));
    }
  }
  if (!ended) fail(ErrorCode::parse_error, fn, "missing 'end_header' (", name, ", ", line_no, " header lines)");
  if (!have_format) fail(ErrorCode::parse_error, fn, "missing 'format' line in the header (", name, ")");
  const std::size_t data_start = pos;

  // ---- what the geometry is made of
  for (std::size_t e = 0; e < lay.elements.size(); ++e) {
    if (lay.elements[e].name == "vertex" && lay.vertex_element < 0) lay.vertex_element = static_cast<int>(e);
    if (lay.elements[e].name == "face" && lay.face_element < 0) lay.face_element = static_cast<int>(e);
  }
  std::size_t nv = 0;
  bool has_normals = false;
  if (lay.vertex_element >= 0) {
    const PlyElement& ve = lay.elements[static_cast<std::size_t>(lay.vertex_element)];
    for (const char* c : {"x", "y", "z"}) {
      const PlyProperty* p = ve.find(c);
      if (!p || p->is_list)
        fail(ErrorCode::parse_error, fn, "element 'vertex' has no scalar property '", c, "' (", name, ")");
    }
    const PlyProperty *px = ve.find("nx"), *py = ve.find("ny"), *pz = ve.find("nz");
    has_normals = px && py && pz && !px->is_list && !py->is_list && !pz->is_list;
    nv = ve.count;
  }
  if (lay.face_element >= 0) {
    const PlyElement& fe = lay.elements[static_cast<std::size_t>(lay.face_element)];
    const PlyProperty* p = fe.find("vertex_indices");
    if (!p) p = fe.find("vertex_index");
    if (!p || !p->is_list)
      fail(ErrorCode::parse_error, fn, "element 'face' has no list property 'vertex_indices' (", name, ")");
    if (!ply_is_integer(p->type))
      fail(ErrorCode::parse_error, fn, "the face property '", p->name, "' must hold integers, not ", p->type_name, " (",
           name, ")");
  }

  // ---- declared counts against the size of the file, before allocating
  const bool ascii = lay.encoding == PlyEncoding::ascii;
  const bool big = lay.encoding == PlyEncoding::binary_big_endian;
  {
    const std::size_t avail = n - data_start;
    std::size_t budget = ascii ? avail + 1 : avail;
    for (const PlyElement& el : lay.elements) {
      std::size_t rec = 0;  // least bytes (binary) or characters (ascii) a record takes
      for (const PlyProperty& p : el.properties) rec += ascii ? 2 : ply_size(p.is_list ? p.count_type : p.type);
      if (rec == 0) rec = 1;  // an element without properties: at most one record per byte
      if (el.count > budget / rec)
        fail(ErrorCode::parse_error, fn, "element '", el.name, "' declares ", el.count, " records but the ", avail,
             " bytes of data after the header can hold at most ", budget / rec, " (", name, ")");
      budget -= el.count * rec;
    }
    if (nv > static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
        (lay.face_element >= 0 && lay.elements[static_cast<std::size_t>(lay.face_element)].count >
                                      static_cast<std::size_t>(std::numeric_limits<int>::max())))
      fail(ErrorCode::parse_error, fn, "too many vertices or faces for int indices (", name, ")");
  }

  // ---- data
  out.V.resize(static_cast<Eigen::Index>(nv), 3);
  if (has_normals) out.N.resize(static_cast<Eigen::Index>(nv), 3);
  if (lay.face_element >= 0) {
    const std::size_t nf = lay.elements[static_cast<std::size_t>(lay.face_element)].count;
    out.polygon_start.reserve(nf + 1);
    out.corner_vertex.reserve(std::min(3 * nf, n - data_start));
    out.polygon_start.push_back(0);
  }
  const unsigned char* const ub = reinterpret_cast<const unsigned char*>(b);
  std::size_t at = data_start;      // binary: byte offset; ascii: cursor
  std::size_t aline = line_no + 1;  // ascii: current line
  const char* const de = b + n;

  for (std::size_t e = 0; e < lay.elements.size(); ++e) {
    PlyElement& el = lay.elements[e];
    const std::size_t np = el.properties.size();
    std::vector<int> bind(np);
    for (std::size_t k = 0; k < np; ++k) {
      PlyProperty& p = el.properties[k];
      bind[k] = ply_binding(lay, e, p, has_normals);
      p.bound = bind[k] != 0;
      if (!p.bound) {
        if (p.is_list) {
          p.list_start.reserve(el.count + 1);
          p.list_start.push_back(0);
        } else {
          p.values.reserve(el.count);
        }
      }
    }
    if (np == 0) continue;
    for (std::size_t r = 0; r < el.count; ++r) {
      for (std::size_t k = 0; k < np; ++k) {
        PlyProperty& p = el.properties[k];
        auto where = [&]() { return ascii ? cat(name, " line ", aline) : cat(name, " byte offset ", at); };
        auto value_fail = [&](const std::string& what) {
          fail(ErrorCode::parse_error, fn, "element '", el.name, "' record ", r, " property '", p.name, "': ", what,
               " (", where(), ")");
        };
        // reads one value of type t
        auto read = [&](PlyType t) -> double {
          if (!ascii) {
            const std::size_t sz = ply_size(t);
            if (n - at < sz)
              value_fail(cat("the file ends here (truncated: ", n - at, " bytes left, ", sz, " needed)"));
            const double v = ply_get(ub + at, t, big);
            at += sz;
            return v;
          }
          const char* c = b + at;
          while (c < de && is_space_or_nl(*c)) aline += (*c++ == '\n');
          at = static_cast<std::size_t>(c - b);
          if (c == de) value_fail("the file ends here (truncated)");
          const char* te = skip_token(c, de);
          const std::string_view tok(c, static_cast<std::size_t>(te - c));
          double v = 0;
          if (ply_is_integer(t)) {
            long long iv = 0;
            const auto res = std::from_chars(c, te, iv);
            long long lo, hi;
            ply_int_range(t, lo, hi);
            if (res.ec != std::errc() || res.ptr != te)
              value_fail(cat("expected an integer (", ply_type_name(t), "), got ", quote(tok)));
            if (iv < lo || iv > hi) value_fail(cat("value ", iv, " is out of range for ", ply_type_name(t)));
            v = static_cast<double>(iv);
          } else if (t == PlyType::float32) {
            float f = 0;
            const char* cc = c;
            const NumberStatus st = parse_real(cc, te, f);
            if (st != NumberStatus::ok) value_fail(cat("expected a number (float), got ", quote(tok)));
            v = f;
          } else {
            const char* cc = c;
            const NumberStatus st = parse_real(cc, te, v);
            if (st != NumberStatus::ok) value_fail(cat("expected a number (double), got ", quote(tok)));
          }
          at = static_cast<std::size_t>(te - b);
          return v;
        };
        if (!p.is_list) {
          const std::size_t start = at, start_line = aline;
          const double v = read(p.type);
          const int bd = bind[k];
          if (bd == 0) {
            p.values.push_back(v);
          } else if (bd <= 3) {
            if (!std::isfinite(v)) {
              at = start, aline = start_line;
              value_fail(cat("vertex ", r, " has a non-finite coordinate (", v, ")"));
            }
            out.V(static_cast<Eigen::Index>(r), bd - 1) = v;
          } else {
            out.N(static_cast<Eigen::Index>(r), bd - 4) = v;
          }
          continue;
        }
        const double cnt_d = read(p.count_type);
        if (cnt_d < 0) value_fail(cat("negative list length ", cnt_d));
        const auto cnt = static_cast<std::size_t>(cnt_d);
        if (!ascii && cnt > (n - at) / ply_size(p.type))
          value_fail(cat("a list of ", cnt, " ", ply_type_name(p.type), " needs ", cnt * ply_size(p.type),
                         " bytes but only ", n - at, " are left (truncated)"));
        if (bind[k] == 7) {
          if (cnt < 3) value_fail(cat("face ", r, " has ", cnt, " vertices (at least 3 needed)"));
          for (std::size_t c = 0; c < cnt; ++c) {
            const std::size_t start = at, start_line = aline;
            const double v = read(p.type);
            if (v < 0 || v >= static_cast<double>(nv)) {
              at = start, aline = start_line;
              value_fail(
                  cat("face ", r, " corner ", c, " references vertex ", v, " but the file has ", nv, " vertices"));
            }
            out.corner_vertex.push_back(static_cast<int>(v));
          }
          if (out.corner_vertex.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
            value_fail("too many face corners");
          out.polygon_start.push_back(static_cast<int>(out.corner_vertex.size()));
        } else {
          for (std::size_t c = 0; c < cnt; ++c) p.values.push_back(read(p.type));
          p.list_start.push_back(p.values.size());
        }
      }
    }
  }
  // nothing but whitespace may follow the last element
  for (std::size_t i = at; i < n; ++i) {
    if (!is_space_or_nl(b[i]))
      fail(ErrorCode::parse_error, fn, n - at, " bytes of unexpected data after the last element (", name,
           ascii ? cat(" line ", line_of_offset(data, i)) : cat(" byte offset ", i),
           "); do the header's counts match the data?");
  }
  if (out.polygon_start.size() <= 1) out.polygon_start.clear();
  triangulate(out.V, out.polygon_start, out.corner_vertex, out.F, out.polygon_of_triangle);
  lay.read = true;
  return out;
}

/// The layout used to write a MeshFile that was not read from a PLY file: x y z (double),
/// nx ny nz (double) for per-vertex normals, and the face list.
inline chibi::io::PlyLayout default_ply_layout(const chibi::io::MeshFile& m) {
  chibi::io::PlyLayout lay;
  PlyElement ve;
  ve.name = "vertex";
  auto scalar = [](const char* nm, PlyType t) {
    PlyProperty p;
    p.name = nm;
    p.type = t;
    p.type_name = ply_type_name(t);
    p.bound = true;
    return p;
  };
  for (const char* c : {"x", "y", "z"}) ve.properties.push_back(scalar(c, PlyType::float64));
  if (m.normals_per_vertex())
    for (const char* c : {"nx", "ny", "nz"}) ve.properties.push_back(scalar(c, PlyType::float64));
  lay.elements.push_back(std::move(ve));
  lay.vertex_element = 0;
  PlyElement fe;
  fe.name = "face";
  PlyProperty fp = scalar("vertex_indices", PlyType::int32);
  fp.is_list = true;
  int maxn = 3;
  for (std::size_t p = 0; p < m.polygon_count(); ++p) maxn = std::max(maxn, m.polygon_size(p));
  fp.count_type = maxn <= 255 ? PlyType::uint8 : PlyType::int32;
  fp.count_type_name = ply_type_name(fp.count_type);
  fe.properties.push_back(std::move(fp));
  lay.elements.push_back(std::move(fe));
  lay.face_element = 1;
  return lay;
}

inline std::string ply_to_string(const chibi::io::MeshFile& m, const Geometry& g, std::optional<PlyEncoding> encoding) {
  const Positions<double>& V = g.V;
  const Positions<double>& N = g.N;
  constexpr const char* fn = "write_ply";
  validate_for_write(m, g, fn);
  const chibi::io::PlyLayout fresh = m.ply.present() ? chibi::io::PlyLayout{} : default_ply_layout(m);
  const chibi::io::PlyLayout& lay = m.ply.present() ? m.ply : fresh;
  const PlyEncoding enc = encoding ? *encoding : m.ply.present() ? lay.encoding : PlyEncoding::binary_little_endian;
  const bool ascii = enc == PlyEncoding::ascii, big = enc == PlyEncoding::binary_big_endian;
  const bool has_normals = N.rows() > 0 && m.corner_normal.empty() && N.rows() == V.rows();
  const std::size_t np = m.polygon_count();
  const bool tri_only = np == 0 && m.F.rows() > 0;  // faces from F
  const std::size_t nfaces = tri_only ? static_cast<std::size_t>(m.F.rows()) : np;

  // counts, and consistency of the values kept for each property
  std::vector<std::size_t> count(lay.elements.size());
  for (std::size_t e = 0; e < lay.elements.size(); ++e) {
    const PlyElement& el = lay.elements[e];
    count[e] = static_cast<int>(e) == lay.vertex_element ? static_cast<std::size_t>(V.rows())
               : static_cast<int>(e) == lay.face_element ? nfaces
                                                         : el.count;
    for (const PlyProperty& p : el.properties) {
      if (ply_binding(lay, e, p, has_normals)) continue;
      const bool ok = p.is_list ? p.list_start.size() == count[e] + 1 && p.list_start.back() == p.values.size()
                                : p.values.size() == count[e];
      if (!ok)
        fail(ErrorCode::invalid_argument, fn, "element '", el.name, "' has ", count[e], " records but property '",
             p.name, "' holds values for ",
             p.is_list ? (p.list_start.empty() ? 0 : p.list_start.size() - 1) : p.values.size(), " (", m.source,
             "); to write a different mesh, start from make_mesh_file(V, F)");
    }
  }

  std::string o;
  o += "ply\n";
  auto lines_at = [&](std::size_t e, std::size_t k, bool before_format) {
    for (const auto& h : lay.header_lines)
      if (h.before_format == before_format && (before_format || (h.element == e && h.property == k)))
        o += h.text, o += '\n';
  };
  lines_at(0, 0, true);
  o += "format ";
  o += ascii ? "ascii" : big ? "binary_big_endian" : "binary_little_endian";
  o += ' ';
  o += lay.version.empty() ? "1.0" : lay.version;
  o += '\n';
  lines_at(0, 0, false);
  for (std::size_t e = 0; e < lay.elements.size(); ++e) {
    const PlyElement& el = lay.elements[e];
    o += "element " + el.name + " ";
    append_int(o, static_cast<long long>(count[e]));
    o += '\n';
    for (std::size_t k = 0; k < el.properties.size(); ++k) {
      lines_at(e + 1, k, false);
      const PlyProperty& p = el.properties[k];
      o += "property ";
      if (p.is_list) {
        o += "list ";
        o += p.count_type_name.empty() ? ply_type_name(p.count_type) : p.count_type_name;
        o += ' ';
      }
      o += p.type_name.empty() ? ply_type_name(p.type) : p.type_name;
      o += ' ';
      o += p.name;
      o += '\n';
    }
    lines_at(e + 1, el.properties.size(), false);
  }
  o += "end_header\n";

  // data
  std::size_t est = 0;
  for (std::size_t e = 0; e < lay.elements.size(); ++e)
    est += count[e] * lay.elements[e].properties.size() * (ascii ? 10 : 4);
  o.reserve(o.size() + est + 3 * m.corner_vertex.size() * (ascii ? 8 : 4));
  auto put = [&](double v, PlyType t, const PlyElement& el, const PlyProperty& p) {
    if (ply_is_integer(t)) {
      long long lo, hi;
      ply_int_range(t, lo, hi);
      const double r = std::nearbyint(v);
      if (!(r >= static_cast<double>(lo) && r <= static_cast<double>(hi)))
        fail(ErrorCode::invalid_argument, fn, "element '", el.name, "' property '", p.name, "': value ", v,
             " does not fit in ", ply_type_name(t), " (", m.source, ")");
      if (ascii)
        append_int(o, static_cast<long long>(r));
      else
        ply_put(o, r, t, big);
    } else if (ascii) {
      if (t == PlyType::float32)
        append_real(o, static_cast<float>(v));
      else
        append_real(o, v);
    } else {
      ply_put(o, v, t, big);
    }
  };
  for (std::size_t e = 0; e < lay.elements.size(); ++e) {
    const PlyElement& el = lay.elements[e];
    const std::size_t nprop = el.properties.size();
    if (nprop == 0) {
      if (ascii) o.append(count[e], '\n');
      continue;
    }
    std::vector<int> bind(nprop);
    for (std::size_t k = 0; k < nprop; ++k) bind[k] = ply_binding(lay, e, el.properties[k], has_normals);
    for (std::size_t r = 0; r < count[e]; ++r) {
      const auto ri = static_cast<Eigen::Index>(r);
      for (std::size_t k = 0; k < nprop; ++k) {
        const PlyProperty& p = el.properties[k];
        if (ascii && k > 0) o += ' ';
        const int bd = bind[k];
        if (!p.is_list) {
          const double v = bd == 0 ? p.values[r] : bd <= 3 ? V(ri, bd - 1) : N(ri, bd - 4);
          put(v, p.type, el, p);
          continue;
        }
        if (bd == 7) {
          if (tri_only) {
            put(3, p.count_type, el, p);
            for (int c = 0; c < 3; ++c) {
              if (ascii) o += ' ';
              put(m.F(ri, c), p.type, el, p);
            }
          } else {
            const int c0 = m.polygon_start[r], c1 = m.polygon_start[r + 1];
            put(c1 - c0, p.count_type, el, p);
            for (int c = c0; c < c1; ++c) {
              if (ascii) o += ' ';
              put(m.corner_vertex[static_cast<std::size_t>(c)], p.type, el, p);
            }
          }
          continue;
        }
        const std::size_t a = p.list_start[r], z = p.list_start[r + 1];
        put(static_cast<double>(z - a), p.count_type, el, p);
        for (std::size_t i = a; i < z; ++i) {
          if (ascii) o += ' ';
          put(p.values[i], p.type, el, p);
        }
      }
      if (ascii) o += '\n';
    }
  }
  return o;
}

}  // namespace chibi::detail::io
