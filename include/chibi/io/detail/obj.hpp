#pragma once
/// @file io/detail/obj.hpp
/// @brief Not API: the OBJ parser and formatter behind io/obj.hpp.

#include "chibi/io/detail/common.hpp"
#include "chibi/io/mesh_file.hpp"
#include <filesystem>
#include <string>
#include <unordered_map>
#include <vector>

namespace chibi::detail::io {

/// A face corner: vertex, texture coordinate and normal indices, 0-based, -1 when absent.
struct ObjCorner {
  int v = -1, t = -1, n = -1;
};

/// Parses the corners of an `f` line (q: after the keyword) and calls sink(corner, has_vt, has_vn)
/// for each. counts: v, vt, vn lines so far (to resolve negative indices). Positive indices are
/// returned unchecked (forward references are checked by the caller against the final counts).
/// @return the number of corners (>= 3)
template <class Sink>
int parse_obj_corners(const char* q, const char* le, const long long counts[3], std::size_t face,
                      const std::string& name, std::size_t line_no, Sink&& sink) {
  constexpr const char* fn = "read_obj";
  int corners = 0;
  for (;;) {
    q = skip_spaces(q, le);
    if (q == le || *q == '#') break;
    ++corners;
    const char* tok = q;
    auto corner_fail = [&](const char* msg) {
      const std::string_view t(tok, static_cast<std::size_t>(skip_token(tok, le) - tok));
      fail(ErrorCode::parse_error, fn, "face ", face, " corner ", corners, " ", quote(t), ": ", msg, " (", name,
           " line ", line_no, ")");
    };
    long long idx[3] = {0, 0, 0};
    bool has[3] = {false, false, false};
    for (int slot = 0; slot < 3; ++slot) {
      if (slot > 0) {
        if (q == le || *q != '/') break;
        ++q;  // the '/'
      }
      const NumberStatus st = parse_integer(q, le, idx[slot], true);
      if (st == NumberStatus::ok) {
        has[slot] = true;
      } else if (st == NumberStatus::none) {
        if (slot == 0) corner_fail("expected a vertex index");
        if (slot == 1 && (q == le || *q != '/')) corner_fail("expected a texture coordinate index after '/'");
        if (slot == 2) corner_fail("expected a normal index after the second '/'");
      } else if (st == NumberStatus::out_of_range) {
        corner_fail("index out of range");
      } else {
        corner_fail("expected v, v/vt, v//vn or v/vt/vn");
      }
    }
    if (q < le && !is_space(*q)) corner_fail("expected v, v/vt, v//vn or v/vt/vn");
    static const char* const what[3] = {"vertex", "texture coordinate", "normal"};
    static const char* const plural[3] = {"vertices", "texture coordinates", "normals"};
    int res[3] = {-1, -1, -1};
    for (int slot = 0; slot < 3; ++slot) {
      if (!has[slot]) continue;
      const long long i = idx[slot];
      if (i == 0)
        fail(ErrorCode::parse_error, fn, "face ", face, " corner ", corners, " references ", what[slot],
             " 0 (OBJ indices start at 1) (", name, " line ", line_no, ")");
      if (i < 0) {
        if (-i > counts[slot])
          fail(ErrorCode::parse_error, fn, "face ", face, " corner ", corners, " references ", what[slot], " ", i,
               " (relative) but only ", counts[slot], " ", plural[slot], " precede it (", name, " line ", line_no, ")");
        res[slot] = static_cast<int>(counts[slot] + i);
      } else {
        if (i > std::numeric_limits<int>::max())
          fail(ErrorCode::parse_error, fn, "face ", face, " corner ", corners, " references ", what[slot], " ", i,
               " which is too large (", name, " line ", line_no, ")");
        res[slot] = static_cast<int>(i - 1);
      }
    }
    sink(ObjCorner{res[0], res[1], res[2]}, has[1], has[2]);
  }
  if (corners < 3)
    fail(ErrorCode::parse_error, fn, "face ", face, " has ", corners, " vertices (at least 3 needed) (", name, " line ",
         line_no, ")");
  return corners;
}

/// Parses up to `want` numbers of a v/vt/vn line into x; returns how many were found.
/// Throws for a token that is not a number; `need` is the minimum count.
inline int parse_obj_numbers(const char* q, const char* le, double* x, int want, int need, const char* what,
                             std::size_t index, const std::string& name, std::size_t line_no) {
  constexpr const char* fn = "read_obj";
  int k = 0;
  for (; k < want; ++k) {
    const NumberStatus st = parse_real(q, le, x[k]);
    if (st == NumberStatus::none) break;
    if (st != NumberStatus::ok) {
      const std::string_view tok(q, static_cast<std::size_t>(skip_token(q, le) - q));
      fail(ErrorCode::parse_error, fn, what, " ", index, " component ", k + 1, ": ",
           st == NumberStatus::out_of_range ? "number out of range " : "expected a number, got ", quote(tok), " (",
           name, " line ", line_no, ")");
    }
  }
  if (k < need)
    fail(ErrorCode::parse_error, fn, what, " ", index, " has ", k, " components (expected ", need, ") (", name,
         " line ", line_no, ")");
  return k;
}

/// 1-based line of the face-th `f` line (error messages only).
inline std::size_t obj_face_line(std::string_view text, std::size_t face) {
  TextLines lines(text, true);
  TextLine L;
  std::size_t k = 0;
  while (lines.next(L)) {
    const char* q = L.q;
    if (first_token(q, L.e) == "f" && ++k == face) return L.line_no;
  }
  return 0;
}

inline chibi::io::MeshFile parse_obj(std::string text, const std::string& name) {
  constexpr const char* fn = "read_obj";
  check_text(text, fn, name);
  auto original = std::make_shared<std::string>(std::move(text));
  const std::string& s = *original;
  const char* const b = s.data();
  const char* const e = b + s.size();

  chibi::io::MeshFile out;
  out.format = chibi::io::Format::obj;
  out.source = name;
  auto& lay = out.obj;

  // count the lines of each kind first, so that nothing is reallocated while parsing
  std::size_t n_v = 0, n_f = 0;
  for (const char* c = b; c < e;) {
    const char* t = c;
    while (t < e && (*t == ' ' || *t == '\t')) ++t;
    if (t + 1 < e && (t[1] == ' ' || t[1] == '\t')) {
      if (*t == 'v')
        ++n_v;
      else if (*t == 'f')
        ++n_f;
    }
    const void* nl = std::memchr(t, '\n', static_cast<std::size_t>(e - t));
    c = nl ? static_cast<const char*>(nl) + 1 : e;
  }
  Positions<double>& V = out.V;  // parsed in place (grown if the count above was short)
  V.resize(static_cast<Eigen::Index>(n_v), 3);
  std::size_t nv = 0;
  std::vector<double> uvs, nrm;
  std::vector<int>& pstart = out.polygon_start;
  std::vector<int>& cv = out.corner_vertex;
  std::vector<int>& cuv = out.corner_uv;
  std::vector<int>& cn = out.corner_normal;
  pstart.reserve(n_f + 1);
  cv.reserve(3 * n_f);
  pstart.push_back(0);
  bool any_uv = false, any_normal = false;
  std::unordered_map<std::string, int> mat_id, group_id, object_id;
  int cur_mat = -1, cur_group = -1, cur_object = -1;

  auto intern = [](std::unordered_map<std::string, int>& ids, std::vector<std::string>& names, std::string v) {
    auto it = ids.find(v);
    if (it != ids.end()) return it->second;
    const int id = static_cast<int>(names.size());
    ids.emplace(v, id);
    names.push_back(std::move(v));
    return id;
  };
  auto tag = [&](std::vector<int>& per_polygon, int cur) {  // empty until the first tag is set
    if (cur < 0 && per_polygon.empty()) return;
    per_polygon.resize(pstart.size() - 1, -1);
    per_polygon.push_back(cur);
  };

  TextLines lines(s, true);
  TextLine L;
  while (lines.next(L)) {
    const char* q = L.q;
    const char* le = L.e;
    const std::string_view key = first_token(q, le);
    if (key.empty() || key[0] == '#') continue;
    if (key == "v") {
      if (nv == static_cast<std::size_t>(V.rows())) V.conservativeResize(static_cast<Eigen::Index>(2 * nv + 16), 3);
      double* row = V.data() + 3 * nv;
      parse_obj_numbers(q, le, row, 3, 3, "vertex", nv + 1, name, L.line_no);
      for (int k = 0; k < 3; ++k)
        if (!std::isfinite(row[k]))
          fail(ErrorCode::parse_error, fn, "vertex ", nv + 1, " has a non-finite coordinate (", row[k], ") (", name,
               " line ", L.line_no, ")");
      ++nv;
    } else if (key == "vt") {
      double t[3] = {0, 0, 0};
      parse_obj_numbers(q, le, t, 3, 1, "texture coordinate", uvs.size() / 2 + 1, name, L.line_no);
      uvs.push_back(t[0]);
      uvs.push_back(t[1]);
    } else if (key == "vn") {
      double t[3] = {0, 0, 0};
      parse_obj_numbers(q, le, t, 3, 3, "normal", nrm.size() / 3 + 1, name, L.line_no);
      nrm.insert(nrm.end(), t, t + 3);
    } else if (key == "f") {
      const long long counts[3] = {static_cast<long long>(nv), static_cast<long long>(uvs.size() / 2),
                                   static_cast<long long>(nrm.size() / 3)};
      parse_obj_corners(q, le, counts, pstart.size(), name, L.line_no, [&](const ObjCorner& c, bool ht, bool hn) {
        cv.push_back(c.v);
        // corner_uv / corner_normal stay empty until a corner has a vt / vn
        if (ht && !any_uv) cuv.assign(cv.size() - 1, -1), any_uv = true;
        if (any_uv) cuv.push_back(c.t);
        if (hn && !any_normal) cn.assign(cv.size() - 1, -1), any_normal = true;
        if (any_normal) cn.push_back(c.n);
      });
      if (cv.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
        fail(ErrorCode::parse_error, fn, "too many face corners (", name, " line ", L.line_no, ")");
      tag(lay.polygon_material, cur_mat);
      tag(lay.polygon_group, cur_group);
      tag(lay.polygon_object, cur_object);
      pstart.push_back(static_cast<int>(cv.size()));
    } else if (key == "usemtl" || key == "g" || key == "o" || key == "mtllib") {
      const char* a = skip_spaces(q, le);
      const char* z = le;
      while (z > a && is_space(z[-1])) --z;
      std::string arg(a, z);
      if (key == "usemtl")
        cur_mat = intern(mat_id, lay.materials, std::move(arg));
      else if (key == "g")
        cur_group = intern(group_id, lay.groups, std::move(arg));
      else if (key == "o")
        cur_object = intern(object_id, lay.objects, std::move(arg));
      else
        lay.material_libraries.push_back(std::move(arg));
    }
  }

  const std::size_t nt = uvs.size() / 2, nn = nrm.size() / 3;
  constexpr auto imax = static_cast<std::size_t>(std::numeric_limits<int>::max());
  if (nv > imax || nt > imax || nn > imax)
    fail(ErrorCode::parse_error, fn, "too many vertices for int indices (", name, ")");
  // forward references: every corner against the final counts
  const std::size_t np = pstart.size() - 1;
  const std::size_t cnt[3] = {nv, nt, nn};
  static const char* const what[3] = {"vertex", "texture coordinate", "normal"};
  static const char* const plural[3] = {"vertices", "texture coordinates", "normals"};
  for (std::size_t f = 0; f < np; ++f) {
    for (int c = pstart[f]; c < pstart[f + 1]; ++c) {
      const auto cc = static_cast<std::size_t>(c);
      const int idx[3] = {cv[cc], any_uv ? cuv[cc] : -1, any_normal ? cn[cc] : -1};
      for (int slot = 0; slot < 3; ++slot)
        if (idx[slot] >= 0 && static_cast<std::size_t>(idx[slot]) >= cnt[slot])
          fail(ErrorCode::parse_error, fn, "face ", f + 1, " corner ", c - pstart[f] + 1, " references ", what[slot],
               " ", idx[slot] + 1, " but the file has ", cnt[slot], " ", plural[slot], " (", name, " line ",
               obj_face_line(s, f + 1), ")");
    }
  }
  if (static_cast<std::size_t>(V.rows()) != nv) V.conservativeResize(static_cast<Eigen::Index>(nv), 3);
  out.UV.resize(static_cast<Eigen::Index>(nt), 2);
  if (nt) std::memcpy(out.UV.data(), uvs.data(), uvs.size() * sizeof(double));
  out.N.resize(static_cast<Eigen::Index>(nn), 3);
  if (nn) std::memcpy(out.N.data(), nrm.data(), nrm.size() * sizeof(double));
  if (np == 0) pstart.clear();
  triangulate(out.V, pstart, cv, out.F, out.polygon_of_triangle);
  lay.original = std::move(original);
  return out;
}

/// Appends face p as an `f` line body ("f a/b/c ...", 1-based), without a terminator.
/// per_vertex_normals: corners use the normal of their vertex (N has one normal per vertex).
inline void append_obj_face(std::string& o, const chibi::io::MeshFile& m, std::size_t p, bool per_vertex_normals) {
  o += 'f';
  for (int c = m.polygon_start[p]; c < m.polygon_start[p + 1]; ++c) {
    const auto cc = static_cast<std::size_t>(c);
    o += ' ';
    append_int(o, m.corner_vertex[cc] + 1);
    const int t = m.corner_uv.empty() ? -1 : m.corner_uv[cc];
    const int n = per_vertex_normals ? m.corner_vertex[cc] : m.corner_normal.empty() ? -1 : m.corner_normal[cc];
    if (t >= 0 || n >= 0) {
      o += '/';
      if (t >= 0) append_int(o, t + 1);
      if (n >= 0) {
        o += '/';
        append_int(o, n + 1);
      }
    }
  }
}

inline std::string obj_to_string(const chibi::io::MeshFile& m, const Geometry& g) {
  const Positions<double>& V = g.V;
  const Positions<double>& N = g.N;
  constexpr const char* fn = "write_obj";
  validate_for_write(m, g, fn);
  std::string o;
  const std::size_t np = m.polygon_count();
  if (const std::string* orig = m.obj.original.get()) {
    // Re-walk the file as read: a line whose values are unchanged is copied byte for byte.
    const std::string& t = *orig;
    o.reserve(t.size() + t.size() / 16);
    Eigen::Index iv = 0, it = 0, in = 0;
    std::size_t ip = 0;
    auto mismatch = [&]() {
      fail(ErrorCode::invalid_argument, fn, "the mesh no longer matches the OBJ it was read from (", m.source,
           "): it has ", V.rows(), " v, ", m.UV.rows(), " vt, ", N.rows(), " vn, ", np,
           " f, the file more or fewer; to write a different mesh, start from make_mesh_file(V, F)");
    };
    std::vector<ObjCorner> corners;
    TextLines lines(t, true);
    TextLine L;
    while (lines.next(L)) {
      const char* q = L.q;
      const std::string_view key = first_token(q, L.e);
      const char* raw_b = t.data() + L.begin + ((L.begin == 0) ? std::min(bom_length(t), L.content_end) : 0);
      const char* raw_e = t.data() + L.content_end;
      auto keep = [&]() { o.append(t, L.begin, L.next - L.begin); };
      auto start = [&]() { o.append(t.data() + L.begin, raw_b); };  // a BOM, if any
      auto finish = [&](std::size_t tokens) {                       // the rest of the original line and its terminator
        const char* rest = after_tokens(raw_b, raw_e, tokens);
        o.append(rest, raw_e);
        o.append(t, L.content_end, L.next - L.content_end);
      };
      if (key == "v") {
        if (iv >= V.rows()) mismatch();
        double x[3];
        parse_obj_numbers(q, L.e, x, 3, 3, "vertex", static_cast<std::size_t>(iv) + 1, m.source, L.line_no);
        if (same_bits(x[0], V(iv, 0)) && same_bits(x[1], V(iv, 1)) && same_bits(x[2], V(iv, 2))) {
          keep();
        } else {
          start();
          o += 'v';
          for (int k = 0; k < 3; ++k) o += ' ', append_real(o, V(iv, k));
          finish(4);
        }
        ++iv;
      } else if (key == "vt") {
        if (it >= m.UV.rows()) mismatch();
        double x[3] = {0, 0, 0};
        const int nc = parse_obj_numbers(q, L.e, x, 3, 1, "texture coordinate", static_cast<std::size_t>(it) + 1,
                                         m.source, L.line_no);
        if (same_bits(x[0], m.UV(it, 0)) && same_bits(x[1], m.UV(it, 1))) {
          keep();
        } else {
          start();
          o += "vt";
          for (int k = 0; k < 2; ++k) o += ' ', append_real(o, m.UV(it, k));
          finish(1 + static_cast<std::size_t>(std::min(nc, 2)));
        }
        ++it;
      } else if (key == "vn") {
        if (in >= N.rows()) mismatch();
        double x[3];
        parse_obj_numbers(q, L.e, x, 3, 3, "normal", static_cast<std::size_t>(in) + 1, m.source, L.line_no);
        if (same_bits(x[0], N(in, 0)) && same_bits(x[1], N(in, 1)) && same_bits(x[2], N(in, 2))) {
          keep();
        } else {
          start();
          o += "vn";
          for (int k = 0; k < 3; ++k) o += ' ', append_real(o, N(in, k));
          finish(4);
        }
        ++in;
      } else if (key == "f") {
        if (ip >= np) mismatch();
        corners.clear();
        const long long counts[3] = {iv, it, in};
        parse_obj_corners(q, L.e, counts, ip + 1, m.source, L.line_no,
                          [&](const ObjCorner& c, bool, bool) { corners.push_back(c); });
        const int c0 = m.polygon_start[ip];
        bool same = static_cast<int>(corners.size()) == m.polygon_start[ip + 1] - c0;
        for (std::size_t k = 0; same && k < corners.size(); ++k) {
          const auto c = static_cast<std::size_t>(c0) + k;
          same = corners[k].v == m.corner_vertex[c] && corners[k].t == (m.corner_uv.empty() ? -1 : m.corner_uv[c]) &&
                 corners[k].n == (m.corner_normal.empty() ? -1 : m.corner_normal[c]);
        }
        if (same) {
          keep();
        } else {
          start();
          append_obj_face(o, m, ip, false);
          finish(1 + corners.size());
        }
        ++ip;
      } else {
        keep();
      }
    }
    if (iv != V.rows() || it != m.UV.rows() || in != N.rows() || ip != np) mismatch();
    return o;
  }
  // a mesh not read from OBJ: geometry, UVs, normals
  const bool per_vertex_n = N.rows() > 0 && m.corner_normal.empty() && N.rows() == V.rows();
  o.reserve(static_cast<std::size_t>(V.rows()) * 40 + np * 24);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    o += 'v';
    for (int k = 0; k < 3; ++k) o += ' ', append_real(o, V(i, k));
    o += '\n';
  }
  for (Eigen::Index i = 0; i < m.UV.rows(); ++i) {
    o += "vt";
    for (int k = 0; k < 2; ++k) o += ' ', append_real(o, m.UV(i, k));
    o += '\n';
  }
  for (Eigen::Index i = 0; i < N.rows(); ++i) {
    o += "vn";
    for (int k = 0; k < 3; ++k) o += ' ', append_real(o, N(i, k));
    o += '\n';
  }
  for (std::size_t p = 0; p < np; ++p) append_obj_face(o, m, p, per_vertex_n), o += '\n';
  if (np == 0) {  // triangles without polygons
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      o += 'f';
      for (int k = 0; k < 3; ++k) o += ' ', append_int(o, m.F(f, k) + 1);
      o += '\n';
    }
  }
  return o;
}

}  // namespace chibi::detail::io
