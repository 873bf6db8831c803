#pragma once
/// @file io/detail/stl.hpp
/// @brief Not API: the STL parser and formatter behind io/stl.hpp.

#include "chibi/io/detail/common.hpp"
#include "chibi/io/mesh_file.hpp"
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace chibi::detail::io {

/// Welds exactly equal positions into shared vertices (open addressing on the coordinates' bits).
class Welder {
 public:
  explicit Welder(std::size_t expected) {
    pos_.reserve(3 * expected);
    std::size_t cap = 64;
    while (cap < 2 * expected) cap *= 2;
    table_.assign(cap, -1);
  }
  /// Adds a corner's position; returns its vertex. A position equal to its vertex's but for the
  /// sign of a zero is noted in `signed_zero` (corner, position).
  int add(const double* p, std::size_t corner,
          std::vector<std::pair<std::size_t, std::array<double, 3>>>& signed_zero) {
    const int v = add(p);
    const double* q = pos_.data() + 3 * static_cast<std::size_t>(v);
    if (!same_bits(p[0], q[0]) || !same_bits(p[1], q[1]) || !same_bits(p[2], q[2]))
      signed_zero.push_back({corner, {p[0], p[1], p[2]}});
    return v;
  }
  int add(const double* p) {
    const std::size_t mask = table_.size() - 1;
    for (std::size_t i = hash(p) & mask;; i = (i + 1) & mask) {
      const int v = table_[i];
      if (v < 0) {
        const int nv = static_cast<int>(pos_.size() / 3);
        table_[i] = nv;
        pos_.insert(pos_.end(), p, p + 3);
        if (2 * pos_.size() / 3 > table_.size()) grow();
        return nv;
      }
      const double* q = pos_.data() + 3 * static_cast<std::size_t>(v);
      if (q[0] == p[0] && q[1] == p[1] && q[2] == p[2]) return v;  // -0 == +0
    }
  }
  Positions<double> positions() const {
    Positions<double> V(static_cast<Eigen::Index>(pos_.size() / 3), 3);
    if (!pos_.empty()) std::memcpy(V.data(), pos_.data(), pos_.size() * sizeof(double));
    return V;
  }

 private:
  static std::size_t hash(const double* p) {
    std::uint64_t h = 0x9E3779B97F4A7C15ull;
    for (int k = 0; k < 3; ++k) {
      const double v = p[k] == 0 ? 0.0 : p[k];  // -0 and +0 hash alike
      std::uint64_t x;
      std::memcpy(&x, &v, 8);
      h = (h ^ x) * 0xBF58476D1CE4E5B9ull;
      h ^= h >> 29;
    }
    return static_cast<std::size_t>(h ^ (h >> 32));
  }
  void grow() {
    std::vector<int> t(table_.size() * 2, -1);
    const std::size_t mask = t.size() - 1;
    for (std::size_t v = 0; v < pos_.size() / 3; ++v) {
      std::size_t i = hash(pos_.data() + 3 * v) & mask;
      while (t[i] >= 0) i = (i + 1) & mask;
      t[i] = static_cast<int>(v);
    }
    table_.swap(t);
  }
  std::vector<int> table_;
  std::vector<double> pos_;
};

inline std::uint32_t stl_u32(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
inline float stl_f32(const unsigned char* p) {
  const std::uint32_t u = stl_u32(p);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

inline bool stl_starts_with_solid(std::string_view d) {
  std::size_t i = bom_length(d);
  while (i < d.size() && is_space_or_nl(d[i])) ++i;
  return d.size() - i >= 5 && iequals(d.substr(i, 5), "solid") && (d.size() - i == 5 || is_space_or_nl(d[i + 5]));
}

inline chibi::io::MeshFile parse_stl(std::string data, const std::string& name) {
  constexpr const char* fn = "read_stl";
  chibi::io::MeshFile out;
  out.format = chibi::io::Format::stl;
  out.source = name;
  chibi::io::StlLayout& lay = out.stl;
  lay.read = true;
  const std::size_t n = data.size();
  const auto* ub = reinterpret_cast<const unsigned char*>(data.data());
  const unsigned long long declared = n >= 84 ? stl_u32(ub + 80) : 0;
  const bool binary = n >= 84 && 84ull + 50ull * declared == n;
  std::vector<int> tri;

  if (binary || !stl_starts_with_solid(data)) {
    if (n < 84)
      fail(ErrorCode::parse_error, fn, "not an STL file: ", n,
           " bytes, too short for a binary STL (at least 84) and it does not start with 'solid' (", name, ")");
    if (!binary)
      fail(ErrorCode::parse_error, fn, "binary STL declares ", declared, " triangles (", 84ull + 50ull * declared,
           " bytes) but the file has ", n, " bytes", 84ull + 50ull * declared > n ? " (truncated)" : " (trailing data)",
           " (", name, " byte offset 80)");
    lay.encoding = chibi::io::StlEncoding::binary;
    lay.header = data.substr(0, 80);
    const std::size_t nt = static_cast<std::size_t>(declared);
    if (nt > static_cast<std::size_t>(std::numeric_limits<int>::max()) / 3)
      fail(ErrorCode::parse_error, fn, "too many triangles (", nt, ") for int indices (", name, ")");
    lay.attributes.resize(nt);
    lay.facet_normals.resize(static_cast<Eigen::Index>(nt), 3);
    tri.resize(3 * nt);
    Welder weld(nt / 2 + 16);  // a closed mesh has about half as many vertices as triangles
    for (std::size_t t = 0; t < nt; ++t) {
      const unsigned char* r = ub + 84 + 50 * t;
      for (int k = 0; k < 3; ++k) lay.facet_normals(static_cast<Eigen::Index>(t), k) = stl_f32(r + 4 * k);
      for (int c = 0; c < 3; ++c) {
        double p[3];
        for (int k = 0; k < 3; ++k) {
          p[k] = stl_f32(r + 12 + 12 * c + 4 * k);
          if (!std::isfinite(p[k]))
            fail(ErrorCode::parse_error, fn, "triangle ", t, " vertex ", c, " has a non-finite coordinate (", p[k],
                 ") (", name, " byte offset ", 84 + 50 * t + 12 + 12 * c + 4 * k, ")");
        }
        tri[3 * t + static_cast<std::size_t>(c)] =
            weld.add(p, 3 * t + static_cast<std::size_t>(c), lay.signed_zero_corners);
      }
      lay.attributes[t] = static_cast<std::uint16_t>(r[48] | (r[49] << 8));
    }
    out.V = weld.positions();
  } else {
    lay.encoding = chibi::io::StlEncoding::ascii;
    try {
      check_text(data, fn, name);
    } catch (const chibi::Error& err) {
      if (n < 84) throw;
      fail(ErrorCode::parse_error, fn, "starts with 'solid' but holds binary data, and as a binary STL its ", n,
           " bytes do not match the ", declared, " triangles it declares (", 84ull + 50ull * declared,
           " bytes): truncated or corrupt (", name, "); as text: ", err.what());
    }
    const char* const b = data.data();
    const char* const e = b + n;
    const char* p = b + bom_length(data);
    std::size_t line = 1;
    auto skip_ws = [&]() {
      while (p < e && is_space_or_nl(*p)) line += (*p++ == '\n');
    };
    auto token = [&]() {
      skip_ws();
      const char* t = p;
      p = skip_token(p, e);
      return std::string_view(t, static_cast<std::size_t>(p - t));
    };
    auto rest_of_line = [&]() {
      const char* t = skip_spaces(p, e);
      const char* z = t;
      while (z < e && *z != '\n') ++z;
      p = z;
      while (z > t && is_space(z[-1])) --z;
      return std::string(t, z);
    };
    auto error = [&](const std::string& what) {
      fail(ErrorCode::parse_error, fn, what, " (", name, " line ", line, ")");
    };
    auto expect = [&](const char* kw, const char* context) {
      const std::string_view t = token();
      if (t.empty()) error(cat("the file ends inside ", context, " (truncated?): expected '", kw, "'"));
      if (!iequals(t, kw)) error(cat("expected '", kw, "' in ", context, ", got ", quote(t)));
    };
    const std::size_t estimate = n / 250 + 1;  // an ASCII facet takes ~250 bytes
    Welder weld(estimate);
    tri.reserve(3 * estimate);
    std::vector<double> normals;
    normals.reserve(3 * estimate);
    auto numbers = [&](double* x, std::size_t t, const char* what, bool finite) {
      for (int k = 0; k < 3; ++k) {
        skip_ws();
        const char* tok = p;
        const NumberStatus st = parse_real(p, e, x[k]);
        if (st != NumberStatus::ok)
          error(cat("triangle ", t, " ", what, ": expected a number, got ",
                    quote(std::string_view(tok, static_cast<std::size_t>(skip_token(tok, e) - tok)))));
        if (finite && !std::isfinite(x[k]))
          error(cat("triangle ", t, " ", what, " has a non-finite coordinate (", x[k], ")"));
      }
    };
    for (;;) {
      const std::string_view s = token();
      if (s.empty()) break;
      if (!iequals(s, "solid")) error(cat("expected 'solid', got ", quote(s)));
      chibi::io::StlSolid solid;
      solid.name = rest_of_line();
      solid.first_triangle = tri.size() / 3;
      for (;;) {
        const std::string_view t = token();
        if (t.empty()) error("the file ends without 'endsolid' (truncated?)");
        if (iequals(t, "endsolid")) {
          solid.end_name = rest_of_line();
          break;
        }
        if (!iequals(t, "facet")) error(cat("expected 'facet' or 'endsolid', got ", quote(t)));
        const std::size_t ti = tri.size() / 3;
        if (ti >= static_cast<std::size_t>(std::numeric_limits<int>::max()) / 3) error("too many triangles");
        expect("normal", "a facet");
        double nrm[3];
        numbers(nrm, ti, "normal", false);
        normals.insert(normals.end(), nrm, nrm + 3);
        expect("outer", "a facet");
        expect("loop", "a facet");
        for (int c = 0; c < 3; ++c) {
          expect("vertex", "a facet's loop (a facet has 3 vertices)");
          double x[3];
          numbers(x, ti, c == 0 ? "vertex 0" : c == 1 ? "vertex 1" : "vertex 2", true);
          tri.push_back(weld.add(x, tri.size(), lay.signed_zero_corners));
        }
        expect("endloop", "a facet (a facet has 3 vertices)");
        expect("endfacet", "a facet");
      }
      solid.triangle_count = tri.size() / 3 - solid.first_triangle;
      lay.solids.push_back(std::move(solid));
    }
    if (lay.solids.empty()) fail(ErrorCode::parse_error, fn, "empty file: no 'solid' (", name, ")");
    out.V = weld.positions();
    lay.facet_normals.resize(static_cast<Eigen::Index>(normals.size() / 3), 3);
    if (!normals.empty()) std::memcpy(lay.facet_normals.data(), normals.data(), normals.size() * sizeof(double));
  }
  out.F.resize(static_cast<Eigen::Index>(tri.size() / 3), 3);
  if (!tri.empty()) std::memcpy(out.F.data(), tri.data(), tri.size() * sizeof(int));
  fill_polygons_from_triangles(out);
  return out;
}

inline std::string stl_to_string(const chibi::io::MeshFile& m, const Geometry& g,
                                 std::optional<chibi::io::StlEncoding> encoding) {
  const Positions<double>& V = g.V;
  constexpr const char* fn = "write_stl";
  validate_for_write(m, g, fn);
  const auto& lay = m.stl;
  const bool binary = (encoding        ? *encoding
                       : lay.present() ? lay.encoding
                                       : chibi::io::StlEncoding::binary) == chibi::io::StlEncoding::binary;
  const Eigen::Index nt = m.F.rows();
  const bool keep_normals = lay.present() && g.facet_normals.rows() == nt;
  auto normal = [&](Eigen::Index t, int k) -> double {
    if (keep_normals) return g.facet_normals(t, k);
    const Vec3<double> a = V.row(m.F(t, 0)).transpose(), b = V.row(m.F(t, 1)).transpose(),
                       c = V.row(m.F(t, 2)).transpose();
    const Vec3<double> nn = cross3(b - a, c - a);
    const double len = nn.norm();
    return len > 0 && std::isfinite(len) ? nn[k] / len : 0.0;
  };
  // a corner's own position: its vertex's, or the -0/+0 variant it was read with
  std::size_t next_sz = 0;
  const auto& sz = lay.signed_zero_corners;
  auto corner = [&](Eigen::Index t, int c, int k) -> double {
    const auto ci = 3 * static_cast<std::size_t>(t) + static_cast<std::size_t>(c);
    const double v = V(m.F(t, c), k);
    while (next_sz < sz.size() && sz[next_sz].first < ci) ++next_sz;
    if (next_sz < sz.size() && sz[next_sz].first == ci) {
      const auto& p = sz[next_sz].second;
      const auto row = V.row(m.F(t, c));
      if (p[0] == row(0) && p[1] == row(1) && p[2] == row(2)) return p[static_cast<std::size_t>(k)];
    }
    return v;
  };
  std::string o;
  if (binary) {
    if (static_cast<unsigned long long>(nt) > 0xFFFFFFFFull)
      fail(ErrorCode::invalid_argument, fn, "too many triangles for a binary STL (", nt, ")");
    o.reserve(84 + 50 * static_cast<std::size_t>(nt));
    if (lay.present() && lay.header.size() == 80) {
      o = lay.header;
    } else {
      o = "binary STL written by chibi";
      o.resize(80, '\0');
    }
    auto u32 = [&](std::uint32_t u) {
      for (int i = 0; i < 4; ++i) o += static_cast<char>((u >> (8 * i)) & 0xFF);
    };
    auto f32 = [&](double v) {
      const float f = static_cast<float>(v);
      std::uint32_t u;
      std::memcpy(&u, &f, 4);
      u32(u);
    };
    u32(static_cast<std::uint32_t>(nt));
    const bool keep_attr = lay.present() && lay.attributes.size() == static_cast<std::size_t>(nt);
    for (Eigen::Index t = 0; t < nt; ++t) {
      for (int k = 0; k < 3; ++k) f32(normal(t, k));
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k) f32(corner(t, c, k));
      const std::uint16_t a = keep_attr ? lay.attributes[static_cast<std::size_t>(t)] : 0;
      o += static_cast<char>(a & 0xFF);
      o += static_cast<char>(a >> 8);
    }
    return o;
  }
  std::vector<chibi::io::StlSolid> solids;
  if (lay.present()) {  // keep the solids if they still cover the triangles
    std::size_t next = 0;
    for (const auto& s : lay.solids)
      next = s.first_triangle == next ? next + s.triangle_count : static_cast<std::size_t>(-1);
    if (next == static_cast<std::size_t>(nt)) solids = lay.solids;
  }
  if (solids.empty()) {
    chibi::io::StlSolid s;
    s.name = s.end_name = "chibi";
    s.triangle_count = static_cast<std::size_t>(nt);
    solids.push_back(s);
  }
  o.reserve(static_cast<std::size_t>(nt) * 260 + 64);
  for (const auto& s : solids) {
    o += s.name.empty() ? "solid\n" : "solid " + s.name + "\n";
    for (std::size_t f = s.first_triangle; f < s.first_triangle + s.triangle_count; ++f) {
      const auto t = static_cast<Eigen::Index>(f);
      o += "  facet normal";
      for (int k = 0; k < 3; ++k) o += ' ', append_real(o, normal(t, k));
      o += "\n    outer loop\n";
      for (int c = 0; c < 3; ++c) {
        o += "      vertex";
        for (int k = 0; k < 3; ++k) o += ' ', append_real(o, corner(t, c, k));
        o += '\n';
      }
      o += "    endloop\n  endfacet\n";
    }
    o += s.end_name.empty() ? "endsolid\n" : "endsolid " + s.end_name + "\n";
  }
  return o;
}

}  // namespace chibi::detail::io
