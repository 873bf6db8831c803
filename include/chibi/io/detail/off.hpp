#pragma once
/// @file io/detail/off.hpp
/// @brief Not API: the OFF parser and formatter behind io/off.hpp.

#include "chibi/io/detail/common.hpp"
#include "chibi/io/mesh_file.hpp"
#include <filesystem>
#include <string>
#include <vector>

namespace chibi::detail::io {

enum OffLine : unsigned char { off_other, off_header, off_counts, off_vertex, off_face };

/// Walks the lines of an OFF file the same way for the reader and the writer: classifies each
/// line and parses the header, the counts and the vertex/face lines' leading numbers.
struct OffWalker {
  OffWalker(const std::string& n, std::string_view t) : name(n), text(t) {}
  const std::string& name;
  std::string_view text;
  enum State { header, counts, vertices, faces, done } state = header;
  std::string keyword;
  bool normals = false, colors = false;
  long long nv = 0, nf = 0;
  long long iv = 0, jf = 0;  // vertex / face lines seen

  static constexpr const char* fn = "read_off";

  [[noreturn]] void error(std::size_t line, const std::string& what) const {
    fail(ErrorCode::parse_error, fn, what, " (", name, " line ", line, ")");
  }

  static bool parse_keyword(std::string_view k, bool& st, bool& c, bool& n, bool& four, bool& dim) {
    std::size_t i = 0;
    auto eat = [&](std::string_view p) {
      if (k.substr(i, p.size()) == p) return i += p.size(), true;
      return false;
    };
    st = eat("ST");
    c = eat("C");
    n = eat("N");
    four = eat("4");
    dim = eat("n");
    return k.substr(i) == "OFF";
  }

  bool parse_counts(const char*& q, const char* le, const TextLine& L) {
    long long c[3] = {0, 0, 0};
    int k = 0;
    for (; k < 3; ++k) {
      q = skip_spaces(q, le);
      if (q == le || *q == '#') break;
      const char* tok = q;
      const NumberStatus st = parse_integer(q, le, c[k]);
      if (st != NumberStatus::ok || c[k] < 0)
        error(L.line_no, cat("expected the counts '#vertices #faces #edges', got ",
                             quote(std::string_view(tok, static_cast<std::size_t>(skip_token(tok, le) - tok)))));
    }
    if (k == 0) return false;
    if (k < 2) error(L.line_no, "expected the counts '#vertices #faces #edges', got only one number");
    nv = c[0];
    nf = c[1];
    // every vertex and face needs a line of its own: check before anything is allocated
    const char* b = text.data();
    const std::size_t rest_begin = L.next, n = text.size();
    std::size_t rest_lines = static_cast<std::size_t>(std::count(b + rest_begin, b + n, '\n'));
    if (n > rest_begin && b[n - 1] != '\n') ++rest_lines;
    if (static_cast<unsigned long long>(nv) > rest_lines ||
        static_cast<unsigned long long>(nf) > rest_lines - static_cast<std::size_t>(nv))
      error(L.line_no,
            cat("the header declares ", nv, " vertices and ", nf, " faces but only ", rest_lines, " lines follow"));
    if (nv > std::numeric_limits<int>::max() || nf > std::numeric_limits<int>::max())
      error(L.line_no, "too many vertices or faces for int indices");
    state = nv > 0 ? vertices : nf > 0 ? faces : done;
    return true;
  }

  /// Classifies line L; for header/counts lines parses them. q is left after what was consumed.
  unsigned char classify(const TextLine& L, const char*& q) {
    const char* le = L.e;
    q = skip_spaces(L.q, le);
    if (q == le || *q == '#') return off_other;
    switch (state) {
      case header: {
        const char* t = q;
        const std::string_view k = first_token(t, le);
        bool st = false, c = false, n = false, four = false, dim = false;
        if (parse_keyword(k, st, c, n, four, dim)) {
          keyword.assign(k);
          normals = n;
          colors = c;
          if (four || dim)
            fail(ErrorCode::unsupported, fn, "'", keyword, "' (4D or nD OFF) is not supported (", name, " line ",
                 L.line_no, ")");
          const char* u = t;
          if (iequals(first_token(u, le), "BINARY"))
            fail(ErrorCode::unsupported, fn, "binary OFF is not supported (", name, " line ", L.line_no, ")");
          q = t;
          state = counts;
          return parse_counts(q, le, L) ? off_counts : off_header;  // counts on the keyword's line
        }
        if ((*q < '0' || *q > '9') && *q != '+')
          error(L.line_no, cat("not an OFF file: expected 'OFF' or the counts, got ", quote(k)));
        state = counts;
        [[fallthrough]];
      }
      case counts:
        parse_counts(q, le, L);
        return off_counts;
      case vertices:
        if (++iv == nv) state = nf > 0 ? faces : done;
        return off_vertex;
      case faces:
        if (++jf == nf) state = done;
        return off_face;
      case done:
        error(L.line_no, cat("unexpected data after the ", nv, " vertices and ", nf, " faces the header declares"));
    }
    return off_other;
  }

  void finish(std::size_t total_lines) const {
    if (state == header) fail(ErrorCode::parse_error, fn, "empty file: no OFF header (", name, ")");
    if (state == counts) error(total_lines, "file ends before the counts '#vertices #faces #edges'");
    if (state == vertices)
      error(total_lines, cat("file ends after ", iv, " of the ", nv, " vertices the header declares (truncated?)"));
    if (state == faces)
      error(total_lines, cat("file ends after ", jf, " of the ", nf, " faces the header declares (truncated?)"));
  }

  /// Parses a vertex line: 3 coordinates (+3 normal components with N). q ends after them.
  void vertex(const char*& q, const char* le, const TextLine& L, double* x, double* nrm) const {
    const int want = normals ? 6 : 3;
    for (int k = 0; k < want; ++k) {
      double& y = k < 3 ? x[k] : nrm[k - 3];
      const NumberStatus st = parse_real(q, le, y);
      if (st == NumberStatus::none)
        error(L.line_no, cat("vertex ", iv - 1, " has ", k, " numbers (expected ", want,
                             normals ? ": x y z nx ny nz)" : ": x y z)"));
      if (st != NumberStatus::ok)
        error(L.line_no, cat("vertex ", iv - 1, ": expected a number, got ",
                             quote(std::string_view(q, static_cast<std::size_t>(skip_token(q, le) - q)))));
      if (k < 3 && !std::isfinite(y))
        error(L.line_no, cat("vertex ", iv - 1, " has a non-finite coordinate (", y, ")"));
    }
  }

  /// Parses a face line's `n i_0 ... i_n-1`, calling sink(index) per corner; returns n.
  template <class Sink>
  int face(const char*& q, const char* le, const TextLine& L, Sink&& sink) const {
    const long long f = jf - 1;
    long long n = 0;
    q = skip_spaces(q, le);
    const char* tok = q;
    if (parse_integer(q, le, n) != NumberStatus::ok)
      error(L.line_no, cat("face ", f, ": expected the number of vertices, got ",
                           quote(std::string_view(tok, static_cast<std::size_t>(skip_token(tok, le) - tok)))));
    if (n < 3) error(L.line_no, cat("face ", f, " has ", n, " vertices (at least 3 needed)"));
    for (long long k = 0; k < n; ++k) {
      q = skip_spaces(q, le);
      long long i = 0;
      tok = q;
      const NumberStatus st = (q == le || *q == '#') ? NumberStatus::none : parse_integer(q, le, i);
      if (st == NumberStatus::none) error(L.line_no, cat("face ", f, " declares ", n, " vertices but lists ", k));
      if (st != NumberStatus::ok)
        error(L.line_no, cat("face ", f, " corner ", k, ": expected a vertex index, got ",
                             quote(std::string_view(tok, static_cast<std::size_t>(skip_token(tok, le) - tok)))));
      if (i < 0 || i >= nv)
        error(L.line_no,
              cat("face ", f, " corner ", k, " references vertex ", i, " but the file has ", nv, " vertices"));
      sink(static_cast<int>(i));
    }
    return static_cast<int>(n);
  }
};

inline chibi::io::MeshFile parse_off(std::string text, const std::string& name) {
  check_text(text, "read_off", name);
  auto original = std::make_shared<std::string>(std::move(text));
  const std::string& s = *original;
  chibi::io::MeshFile out;
  out.format = chibi::io::Format::off;
  out.source = name;
  OffWalker w(name, s);
  TextLines lines(s, false);
  TextLine L;
  std::size_t total = 0;
  while (lines.next(L)) {
    total = L.line_no;
    const char* q = nullptr;
    const unsigned char kind = w.classify(L, q);
    if (kind == off_counts) {
      out.V.resize(static_cast<Eigen::Index>(w.nv), 3);
      if (w.normals) out.N.resize(static_cast<Eigen::Index>(w.nv), 3);
      out.polygon_start.reserve(static_cast<std::size_t>(w.nf) + 1);
      out.polygon_start.assign(1, 0);
      out.corner_vertex.reserve(3 * static_cast<std::size_t>(w.nf));
    } else if (kind == off_vertex) {
      const Eigen::Index i = w.iv - 1;
      w.vertex(q, L.e, L, out.V.data() + 3 * i, w.normals ? out.N.data() + 3 * i : nullptr);
    } else if (kind == off_face) {
      w.face(q, L.e, L, [&](int v) { out.corner_vertex.push_back(v); });
      out.polygon_start.push_back(static_cast<int>(out.corner_vertex.size()));
    }
  }
  w.finish(total);
  if (out.polygon_start.size() <= 1) out.polygon_start.clear();
  out.off.keyword = w.keyword;
  out.off.has_normals = w.normals;
  out.off.has_colors = w.colors;
  triangulate(out.V, out.polygon_start, out.corner_vertex, out.F, out.polygon_of_triangle);
  out.off.original = std::move(original);
  return out;
}

inline std::string off_to_string(const chibi::io::MeshFile& m, const Geometry& g) {
  const Positions<double>& V = g.V;
  const Positions<double>& N = g.N;
  constexpr const char* fn = "write_off";
  validate_for_write(m, g, fn);
  std::string o;
  const std::size_t np = m.polygon_count();
  if (const std::string* orig = m.off.original.get()) {
    const std::string& t = *orig;
    o.reserve(t.size() + t.size() / 16);
    OffWalker w(m.source, t);
    const bool normals = m.off.has_normals;
    auto mismatch = [&]() {
      fail(ErrorCode::invalid_argument, fn, "the mesh no longer matches the OFF it was read from (", m.source,
           "): it has ", V.rows(), " vertices and ", np,
           " faces; to write a different mesh, start from make_mesh_file(V, F)");
    };
    if (normals && N.rows() != V.rows()) mismatch();
    TextLines lines(t, false);
    TextLine L;
    std::vector<int> corners;
    while (lines.next(L)) {
      const char* q = nullptr;
      const unsigned char kind = w.classify(L, q);
      const char* raw_b = t.data() + L.begin + ((L.begin == 0) ? std::min(bom_length(t), L.content_end) : 0);
      const char* raw_e = t.data() + L.content_end;
      auto keep = [&]() { o.append(t, L.begin, L.next - L.begin); };
      auto finish = [&](const char* rest) {  // rest: where the consumed numbers end in L.q
        o.append(raw_b + (rest - L.q), raw_e);
        o.append(t, L.content_end, L.next - L.content_end);
      };
      if (kind == off_counts && (w.nv != V.rows() || static_cast<std::size_t>(w.nf) != np)) mismatch();
      if (kind == off_vertex) {
        const Eigen::Index i = w.iv - 1;
        double x[3], n[3] = {0, 0, 0};
        w.vertex(q, L.e, L, x, n);
        bool same = same_bits(x[0], V(i, 0)) && same_bits(x[1], V(i, 1)) && same_bits(x[2], V(i, 2));
        for (int k = 0; normals && k < 3; ++k) same = same && same_bits(n[k], N(i, k));
        if (same) {
          keep();
        } else {
          o.append(t.data() + L.begin, raw_b);
          for (int k = 0; k < 3; ++k) append_real(o, V(i, k)), o += k < 2 ? " " : "";
          for (int k = 0; normals && k < 3; ++k) o += ' ', append_real(o, N(i, k));
          finish(q);
        }
      } else if (kind == off_face) {
        const std::size_t p = static_cast<std::size_t>(w.jf - 1);
        corners.clear();
        w.face(q, L.e, L, [&](int v) { corners.push_back(v); });
        const int c0 = m.polygon_start[p];
        bool same = static_cast<int>(corners.size()) == m.polygon_start[p + 1] - c0;
        for (std::size_t k = 0; same && k < corners.size(); ++k)
          same = corners[k] == m.corner_vertex[static_cast<std::size_t>(c0) + k];
        if (same) {
          keep();
        } else {
          o.append(t.data() + L.begin, raw_b);
          append_int(o, m.polygon_start[p + 1] - c0);
          for (int c = c0; c < m.polygon_start[p + 1]; ++c)
            o += ' ', append_int(o, m.corner_vertex[static_cast<std::size_t>(c)]);
          finish(q);
        }
      } else {
        keep();
      }
    }
    return o;
  }
  const bool normals = N.rows() > 0 && m.corner_normal.empty() && N.rows() == V.rows();
  o += normals ? "NOFF\n" : "OFF\n";
  const auto nfaces = np > 0 ? np : static_cast<std::size_t>(m.F.rows());
  append_int(o, V.rows());
  o += ' ';
  append_int(o, static_cast<long long>(nfaces));
  o += " 0\n";
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    for (int k = 0; k < 3; ++k) append_real(o, V(i, k)), o += k < 2 ? " " : "";
    for (int k = 0; normals && k < 3; ++k) o += ' ', append_real(o, N(i, k));
    o += '\n';
  }
  if (np > 0) {
    for (std::size_t p = 0; p < np; ++p) {
      append_int(o, m.polygon_start[p + 1] - m.polygon_start[p]);
      for (int c = m.polygon_start[p]; c < m.polygon_start[p + 1]; ++c)
        o += ' ', append_int(o, m.corner_vertex[static_cast<std::size_t>(c)]);
      o += '\n';
    }
  } else {
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      o += '3';
      for (int k = 0; k < 3; ++k) o += ' ', append_int(o, m.F(f, k));
      o += '\n';
    }
  }
  return o;
}

}  // namespace chibi::detail::io
