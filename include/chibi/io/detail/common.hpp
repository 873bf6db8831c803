#pragma once
/// @file io/detail/common.hpp
/// @brief Shared machinery of chibi's mesh file readers and writers (not API).
///
/// Locale-independent number parsing (std::from_chars) and shortest round-trip formatting
/// (std::to_chars), text/binary sniffing, error messages that name the file and line, polygon
/// triangulation (ear clipping on the polygon's plane, fan fallback) and area-weighted normals.

#include "chibi/error.hpp"
#include "chibi/io/file.hpp"
#include "chibi/io/number.hpp"
#include "chibi/mesh/traits.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <tuple>
#include <utility>
#include <vector>

namespace chibi::detail::io {

// ------------------------------------------------------------------------------------------------
// Characters, numbers

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }
inline bool is_space_or_nl(char c) { return is_space(c) || c == '\n'; }

inline const char* skip_spaces(const char* p, const char* e) {
  while (p < e && is_space(*p)) ++p;
  return p;
}
inline const char* skip_token(const char* p, const char* e) {
  while (p < e && !is_space_or_nl(*p)) ++p;
  return p;
}
inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}
inline std::string lower(std::string s) {
  for (char& c : s)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return s;
}

/// A token for an error message: at most 40 characters, non-printable bytes escaped.
inline std::string quote(std::string_view t) {
  std::string s = "'";
  const std::size_t n = std::min<std::size_t>(t.size(), 40);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(t[i]);
    if (c < 0x20 || c == 0x7f) {
      const char* hexd = "0123456789abcdef";
      s += "\\x";
      s += hexd[c >> 4];
      s += hexd[c & 15];
    } else {
      s += static_cast<char>(c);
    }
  }
  if (t.size() > n) s += "...";
  return s + "'";
}

/// Result of parsing one number token.
enum class NumberStatus { ok, none, bad, out_of_range };

/// Parses a floating-point token at p (after skipping spaces) up to the next whitespace.
/// `none` when the line ends (or a '#' comment starts) first. Accepts a leading '+'.
/// An underflowing value (1e-400) becomes a signed zero; an overflowing one is out_of_range.
template <class Real>
inline NumberStatus parse_real(const char*& p, const char* e, Real& x) {
  p = skip_spaces(p, e);
  if (p == e || *p == '\n' || *p == '#') return NumberStatus::none;
  const char* end = skip_token(p, e);
  const char* q = p;
  if (*q == '+' && q + 1 < end && *(q + 1) != '-' && *(q + 1) != '+') ++q;
  const auto r = chibi::io::from_chars_real(q, end, x);
  if (r.ec == std::errc::result_out_of_range && r.ptr == end) {
    // underflow when the exponent is negative, else overflow
    const char* ex = q;
    while (ex < end && *ex != 'e' && *ex != 'E') ++ex;
    if (ex + 1 < end && *(ex + 1) == '-') {
      x = (*q == '-') ? -Real(0) : Real(0);
      p = end;
      return NumberStatus::ok;
    }
    return NumberStatus::out_of_range;
  }
  if (r.ec != std::errc() || r.ptr != end) return NumberStatus::bad;
  p = end;
  return NumberStatus::ok;
}

/// Parses an integer token (optional sign) up to the next whitespace or, when stop_at_slash, '/'.
inline NumberStatus parse_integer(const char*& p, const char* e, long long& x, bool stop_at_slash = false) {
  if (p == e || is_space_or_nl(*p) || (stop_at_slash && *p == '/')) return NumberStatus::none;
  const char* q = p;
  if (*q == '+' && q + 1 < e && *(q + 1) >= '0' && *(q + 1) <= '9') ++q;
  const auto r = std::from_chars(q, e, x, 10);
  if (r.ec == std::errc::result_out_of_range) return NumberStatus::out_of_range;
  if (r.ec != std::errc()) return NumberStatus::bad;
  const char* t = r.ptr;
  if (t < e && !is_space_or_nl(*t) && !(stop_at_slash && *t == '/')) return NumberStatus::bad;
  p = t;
  return NumberStatus::ok;
}

/// Appends the shortest decimal text that reads back as exactly x.
inline void append_real(std::string& out, double x) { chibi::io::append_number(out, x); }
inline void append_real(std::string& out, float x) { chibi::io::append_number(out, x); }
inline void append_int(std::string& out, long long x) { chibi::io::append_number(out, x); }

/// True when the two doubles have identical bits (so NaN equals itself, -0 differs from +0).
inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

template <class DA, class DB>
inline bool same_row_bits(const Eigen::MatrixBase<DA>& A, Eigen::Index i, const Eigen::MatrixBase<DB>& B,
                          Eigen::Index j) {
  for (Eigen::Index k = 0; k < A.cols(); ++k)
    if (!same_bits(A(i, k), B(j, k))) return false;
  return true;
}

// ------------------------------------------------------------------------------------------------
// Text files: location of a byte, binary sniffing, logical lines

/// 1-based line number of byte offset `at` in the text.
inline std::size_t line_of_offset(std::string_view text, std::size_t at) {
  at = std::min(at, text.size());
  return 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
}

/// Throws parse_error when a text file holds control bytes that never occur in text
/// (NUL, 0x01-0x08, 0x0e-0x1f): binary garbage, or a binary file with a text extension.
inline void check_text(std::string_view text, const char* where, const std::string& source) {
  const auto* b = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  auto bad = [](unsigned char c) {
    return c < 0x20 && !(c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v');
  };
  std::size_t i = 0;
  // 8 bytes at a time: only words holding a byte < 0x20 (newlines, mostly) are looked at closely
  for (; i + 8 <= n; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, b + i, 8);
    if (((w - 0x2020202020202020ull) & ~w & 0x8080808080808080ull) == 0) continue;
    bool any = false;
    for (std::size_t k = 0; k < 8; ++k) any = any || bad(b[i + k]);
    if (any) break;
  }
  for (; i < n; ++i) {
    const unsigned char c = b[i];
    if (bad(c)) {
      const char* hexd = "0123456789abcdef";
      std::string hx = "0x";
      hx += hexd[c >> 4];
      hx += hexd[c & 15];
      fail(ErrorCode::parse_error, where, "binary data (byte ", hx, ") in a text file (", source, " line ",
           line_of_offset(text, i), ", byte offset ", i, ")");
    }
  }
}

/// Length of a UTF-8 byte order mark at the start of text (0 or 3).
inline std::size_t bom_length(std::string_view text) {
  return text.size() >= 3 && static_cast<unsigned char>(text[0]) == 0xEF &&
                 static_cast<unsigned char>(text[1]) == 0xBB && static_cast<unsigned char>(text[2]) == 0xBF
             ? 3
             : 0;
}

/// [begin, end) of a line's content: its text without the "\n" or "\r\n" terminator.
inline std::pair<std::size_t, std::size_t> line_content(std::string_view text, std::size_t begin, std::size_t next) {
  std::size_t end = next;
  if (end > begin && text[end - 1] == '\n') --end;
  if (end > begin && text[end - 1] == '\r') --end;
  return {begin, end};
}

/// Skips n whitespace-separated tokens of [p, e) (a backslash-newline counts as whitespace) and
/// returns where the rest of the line starts (including its leading whitespace).
inline const char* after_tokens(const char* p, const char* e, std::size_t n) {
  auto ws = [&](const char* q) -> const char* {
    for (;;) {
      while (q < e && is_space_or_nl(*q)) ++q;
      if (q + 1 < e && *q == '\\' && (q[1] == '\n' || (q[1] == '\r' && q + 2 < e && q[2] == '\n'))) {
        q += (q[1] == '\n') ? 2 : 3;
        continue;
      }
      return q;
    }
  };
  for (std::size_t i = 0; i < n; ++i) {
    p = ws(p);
    while (p < e && !is_space_or_nl(*p)) {
      if (*p == '\\' && p + 1 < e && (p[1] == '\n' || p[1] == '\r')) break;
      ++p;
    }
  }
  return p;
}

/// One logical line of a text file (with continuations, a trailing backslash joins the next line).
struct TextLine {
  std::size_t begin = 0;        ///< byte offset of the line in the text
  std::size_t content_end = 0;  ///< end of its content (before "\n" or "\r\n")
  std::size_t next = 0;         ///< byte offset just after its terminator
  std::size_t line_no = 1;      ///< 1-based physical line number of its start
  std::size_t lines = 1;        ///< physical lines it spans
  const char* q = nullptr;      ///< content to parse: BOM skipped, continuations turned into spaces
  const char* e = nullptr;
};

/// Iterates the logical lines of a text (a file read into memory).
class TextLines {
 public:
  TextLines(std::string_view text, bool continuation) : t_(text), cont_(continuation), bom_(bom_length(text)) {}

  bool next(TextLine& L) {
    const std::size_t n = t_.size();
    if (pos_ >= n) return false;
    const char* b = t_.data();
    L.begin = pos_;
    L.line_no = line_no_;
    L.lines = 1;
    auto step = [&](std::size_t from) {
      const void* nl = std::memchr(b + from, '\n', n - from);
      const std::size_t next = nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - b) + 1 : n;
      std::size_t ce = next;
      if (ce > from && b[ce - 1] == '\n') --ce;
      if (ce > from && b[ce - 1] == '\r') --ce;
      return std::pair<std::size_t, std::size_t>(ce, next);
    };
    auto [ce, next] = step(pos_);
    bool joined = false;
    while (cont_ && ce > L.begin && b[ce - 1] == '\\' && next < n) {
      std::tie(ce, next) = step(next);
      ++L.lines;
      joined = true;
    }
    L.content_end = ce;
    L.next = next;
    const std::size_t skip = (L.begin == 0) ? std::min(bom_, ce) : 0;
    if (!joined) {
      L.q = b + L.begin + skip;
      L.e = b + ce;
    } else {
      joined_.assign(b + L.begin + skip, b + ce);
      for (std::size_t i = 0; i + 1 < joined_.size(); ++i) {
        if (joined_[i] != '\\') continue;
        if (joined_[i + 1] == '\n') {
          joined_[i] = joined_[i + 1] = ' ';
        } else if (joined_[i + 1] == '\r' && i + 2 < joined_.size() && joined_[i + 2] == '\n') {
          joined_[i] = joined_[i + 1] = joined_[i + 2] = ' ';
        }
      }
      L.q = joined_.data();
      L.e = joined_.data() + joined_.size();
    }
    line_no_ += L.lines;
    pos_ = next;
    return true;
  }

 private:
  std::string_view t_;
  bool cont_;
  std::size_t bom_;
  std::size_t pos_ = 0, line_no_ = 1;
  std::string joined_;
};

/// Keyword (first token) of a line's content and the position after it.
inline std::string_view first_token(const char*& q, const char* e) {
  q = skip_spaces(q, e);
  const char* k = q;
  q = skip_token(q, e);
  return std::string_view(k, static_cast<std::size_t>(q - k));
}

// ------------------------------------------------------------------------------------------------
// Geometry helpers

inline Vec3<double> cross3(const Vec3<double>& a, const Vec3<double>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

/// Vector area of polygon p (sum of fan cross products / 2; its length is the area of a planar polygon).
inline Vec3<double> polygon_vector_area(const Positions<double>& V, const std::vector<int>& start,
                                        const std::vector<int>& corner, std::size_t p) {
  Vec3<double> a = Vec3<double>::Zero();
  const int b = start[p], n = start[p + 1] - b;
  if (n < 3) return a;
  const Vec3<double> o = V.row(corner[static_cast<std::size_t>(b)]).transpose();
  for (int k = 1; k + 1 < n; ++k) {
    const Vec3<double> u = V.row(corner[static_cast<std::size_t>(b + k)]).transpose() - o;
    const Vec3<double> w = V.row(corner[static_cast<std::size_t>(b + k + 1)]).transpose() - o;
    a += cross3(u, w);
  }
  return 0.5 * a;
}

/// Triangulates one polygon (its vertex indices `poly`) into `out` (3 indices per triangle,
/// n-2 triangles, same winding). Triangles and convex polygons give the fan from the first corner;
/// other polygons are ear-clipped on the plane of their vector area; degenerate or
/// self-intersecting ones (no ear found) fall back to the fan of what is left.
inline void triangulate_polygon(const Positions<double>& V, const int* poly, int n, std::vector<int>& out) {
  if (n == 3) {
    out.insert(out.end(), poly, poly + 3);
    return;
  }
  auto fan = [&](const std::vector<int>& ids) {
    for (std::size_t k = 1; k + 1 < ids.size(); ++k) {
      out.push_back(ids[0]);
      out.push_back(ids[k]);
      out.push_back(ids[k + 1]);
    }
  };
  std::vector<int> ids(poly, poly + n);
  if (n > 64) {  // ear clipping is O(n^3) at worst: large polygons are fanned
    fan(ids);
    return;
  }
  // plane: drop the dominant axis of the vector area, keep orientation
  Vec3<double> nrm = Vec3<double>::Zero();
  {
    const Vec3<double> o = V.row(poly[0]).transpose();
    for (int k = 1; k + 1 < n; ++k) nrm += cross3(V.row(poly[k]).transpose() - o, V.row(poly[k + 1]).transpose() - o);
  }
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(nrm[k]) > std::abs(nrm[axis])) axis = k;
  if (!(std::abs(nrm[axis]) > 0)) {
    fan(ids);
    return;
  }
  const int ax = (axis + 1) % 3, ay = (axis + 2) % 3;
  const double sign = nrm[axis] > 0 ? 1.0 : -1.0;
  std::vector<std::array<double, 2>> P(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) P[static_cast<std::size_t>(k)] = {V(poly[k], ax), V(poly[k], ay)};
  std::vector<int> rem(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) rem[static_cast<std::size_t>(k)] = k;
  auto cross = [&](int a, int b, int c) {
    const auto& A = P[static_cast<std::size_t>(a)];
    const auto& B = P[static_cast<std::size_t>(b)];
    const auto& C = P[static_cast<std::size_t>(c)];
    return sign * ((B[0] - A[0]) * (C[1] - A[1]) - (B[1] - A[1]) * (C[0] - A[0]));
  };
  while (rem.size() > 3) {
    bool clipped = false;
    const std::size_t m = rem.size();
    for (std::size_t i = 1; i <= m && !clipped; ++i) {  // start at corner 1: convex -> fan from corner 0
      const std::size_t ii = i % m;
      const int a = rem[(ii + m - 1) % m], b = rem[ii], c = rem[(ii + 1) % m];
      if (!(cross(a, b, c) > 0)) continue;  // reflex or degenerate
      bool inside = false;
      for (std::size_t j = 0; j < m && !inside; ++j) {
        const int q = rem[j];
        if (q == a || q == b || q == c) continue;
        if (P[static_cast<std::size_t>(q)] == P[static_cast<std::size_t>(a)] ||
            P[static_cast<std::size_t>(q)] == P[static_cast<std::size_t>(b)] ||
            P[static_cast<std::size_t>(q)] == P[static_cast<std::size_t>(c)])
          continue;
        inside = cross(a, b, q) >= 0 && cross(b, c, q) >= 0 && cross(c, a, q) >= 0;
      }
      if (inside) continue;
      out.push_back(poly[a]);
      out.push_back(poly[b]);
      out.push_back(poly[c]);
      rem.erase(rem.begin() + static_cast<std::ptrdiff_t>(ii));
      clipped = true;
    }
    if (!clipped) {
      std::vector<int> left;
      for (int r : rem) left.push_back(poly[r]);
      fan(left);
      return;
    }
  }
  out.push_back(poly[rem[0]]);
  out.push_back(poly[rem[1]]);
  out.push_back(poly[rem[2]]);
}

/// Triangulates all polygons: F (#T by 3) and the polygon of each triangle.
/// Faces with more corners are refused: ear clipping is quadratic in the corners (100k corners
/// took 15-18 s), and no character mesh has such faces.
constexpr int kMaxPolygonCorners = 16384;

inline void triangulate(const Positions<double>& V, const std::vector<int>& start, const std::vector<int>& corner,
                        Triangles& F, std::vector<int>& polygon_of_triangle) {
  const std::size_t np = start.empty() ? 0 : start.size() - 1;
  std::size_t nt = 0;
  for (std::size_t p = 0; p < np; ++p) nt += static_cast<std::size_t>(std::max(0, start[p + 1] - start[p] - 2));
  if (nt > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    fail(ErrorCode::unsupported, "triangulate", "too many triangles (", nt, ") for int indices");
  std::vector<int> tri;
  tri.reserve(3 * nt);
  std::vector<int> pot;
  pot.reserve(nt);
  for (std::size_t p = 0; p < np; ++p) {
    const int n = start[p + 1] - start[p];
    if (n < 3) continue;
    if (n > kMaxPolygonCorners)
      fail(ErrorCode::unsupported, "triangulate", "face ", p, " has ", n, " corners; faces of more than ",
           kMaxPolygonCorners,
           " corners are refused (ear clipping takes time quadratic in the corners): triangulate or split it first");
    const std::size_t before = tri.size();
    triangulate_polygon(V, corner.data() + start[p], n, tri);
    pot.insert(pot.end(), (tri.size() - before) / 3, static_cast<int>(p));
  }
  F.resize(static_cast<Eigen::Index>(pot.size()), 3);
  if (!tri.empty()) std::memcpy(F.data(), tri.data(), tri.size() * sizeof(int));
  polygon_of_triangle = std::move(pot);
}

/// Recomputes, in place, the normals N whose polygons moved between Vold and Vnew: normal k gets
/// the normalized sum of the vector areas (area-weighted normals) of the polygons having a corner
/// with normal index k (corner_normal, e.g. OBJ vn indices or the vertex indices for per-vertex
/// normals). Normals with no moved polygon, no polygon, or a zero sum keep their value.
inline void recompute_normals(const Positions<double>& Vold, const Positions<double>& Vnew,
                              const std::vector<int>& start, const std::vector<int>& corner_vertex,
                              const std::vector<int>& corner_normal, Positions<double>& N) {
  const std::size_t np = start.empty() ? 0 : start.size() - 1;
  const Eigen::Index nn = N.rows();
  std::vector<char> moved(static_cast<std::size_t>(Vnew.rows()), 0);
  bool any = false;
  for (Eigen::Index i = 0; i < Vnew.rows(); ++i)
    if (i >= Vold.rows() || !same_row_bits(Vold, i, Vnew, i)) moved[static_cast<std::size_t>(i)] = 1, any = true;
  if (!any) return;
  std::vector<char> dirty(static_cast<std::size_t>(nn), 0);
  for (std::size_t p = 0; p < np; ++p) {
    bool m = false;
    for (int c = start[p]; c < start[p + 1] && !m; ++c)
      m = moved[static_cast<std::size_t>(corner_vertex[static_cast<std::size_t>(c)])];
    if (!m) continue;
    for (int c = start[p]; c < start[p + 1]; ++c) {
      const int k = corner_normal[static_cast<std::size_t>(c)];
      if (k >= 0 && k < nn) dirty[static_cast<std::size_t>(k)] = 1;
    }
  }
  Positions<double> acc = Positions<double>::Zero(nn, 3);
  for (std::size_t p = 0; p < np; ++p) {
    bool need = false;
    for (int c = start[p]; c < start[p + 1] && !need; ++c) {
      const int k = corner_normal[static_cast<std::size_t>(c)];
      need = k >= 0 && k < nn && dirty[static_cast<std::size_t>(k)];
    }
    if (!need) continue;
    const Vec3<double> a = polygon_vector_area(Vnew, start, corner_vertex, p);
    for (int c = start[p]; c < start[p + 1]; ++c) {
      const int k = corner_normal[static_cast<std::size_t>(c)];
      if (k >= 0 && k < nn && dirty[static_cast<std::size_t>(k)]) acc.row(k) += a.transpose();
    }
  }
  for (Eigen::Index k = 0; k < nn; ++k) {
    if (!dirty[static_cast<std::size_t>(k)]) continue;
    const double len = acc.row(k).norm();
    if (len > 0 && std::isfinite(len)) N.row(k) = acc.row(k) / len;
  }
}

}  // namespace chibi::detail::io
