#pragma once
/// @file io/detail/gltf.hpp
/// @brief The pieces of chibi's glTF 2.0 writer (chibi/io/gltf.hpp): JSON text, the binary
/// buffer (little-endian, every view 4-byte aligned), base64, image sniffing, the OBJ material
/// library parser, and the skin's weights (at most 4 influences, renormalized).

#include "chibi/error.hpp"
#include "chibi/io/detail/common.hpp"
#include "chibi/io/detail/json.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace chibi::detail::io::gltf {

// === JSON text

using json::valid_utf8;

/// A JSON string literal (json::append_string: quotes, backslashes and control characters escaped;
/// a name that is not valid UTF-8 has its non-ASCII bytes replaced by '_').
inline std::string json_string(std::string_view s) {
  std::string out;
  json::append_string(out, s);
  return out;
}

/// A float as JSON text that reads back to the same float (9 significant digits).
/// @throws chibi::Error (invalid_argument) for a value that does not fit a float (JSON has no inf).
inline std::string json_number(float x) {
  if (!std::isfinite(x))
    fail(ErrorCode::invalid_argument, "write_gltf", "a value does not fit a 32-bit float (its magnitude is over ",
         std::numeric_limits<float>::max(), ")");
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(x));
  return buf;
}

inline std::string json_numbers(const float* x, std::size_t n) {
  std::string s = "[";
  for (std::size_t k = 0; k < n; ++k) s += (k ? "," : "") + json_number(x[k]);
  return s + "]";
}

// === binary buffer

/// The one binary buffer: views appended at 4-byte boundaries, values little-endian whatever the
/// host's byte order.
struct Buffer {
  std::string bytes;

  void pad() {
    while (bytes.size() % 4) bytes.push_back('\0');
  }
  void u8(std::uint8_t v) { bytes.push_back(static_cast<char>(v)); }
  void u16(std::uint16_t v) {
    for (int k = 0; k < 2; ++k) bytes.push_back(static_cast<char>((v >> (8 * k)) & 0xFF));
  }
  void u32(std::uint32_t v) {
    for (int k = 0; k < 4; ++k) bytes.push_back(static_cast<char>((v >> (8 * k)) & 0xFF));
  }
  bool finite = true;  ///< false once a value that does not fit a float was written
  void f32(float v) {
    finite = finite && std::isfinite(v);
    std::uint32_t u = 0;
    std::memcpy(&u, &v, 4);
    u32(u);
  }
};

/// One buffer view (and the JSON of it): where it starts and how long it is.
struct View {
  std::size_t offset = 0, length = 0;
  int target = 0;  ///< 34962 (vertex attributes), 34963 (indices) or 0 (none)
};

// === base64 (the .gltf buffer as a data URI)

inline std::string base64(std::string_view in) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < in.size(); i += 3) {
    const std::uint32_t a = static_cast<unsigned char>(in[i]);
    const std::uint32_t b = i + 1 < in.size() ? static_cast<unsigned char>(in[i + 1]) : 0u;
    const std::uint32_t c = i + 2 < in.size() ? static_cast<unsigned char>(in[i + 2]) : 0u;
    const std::uint32_t t = (a << 16) | (b << 8) | c;
    out += digits[(t >> 18) & 63];
    out += digits[(t >> 12) & 63];
    out += i + 1 < in.size() ? digits[(t >> 6) & 63] : '=';
    out += i + 2 < in.size() ? digits[t & 63] : '=';
  }
  return out;
}

// === images

/// "image/png" or "image/jpeg" from the first bytes, or "" for anything else (glTF 2.0 core
/// takes only these two).
inline const char* image_mime_type(std::string_view bytes) {
  if (bytes.size() >= 8 && bytes.substr(0, 8) == std::string_view("\x89PNG\r\n\x1a\n", 8)) return "image/png";
  if (bytes.size() >= 3 && bytes.substr(0, 3) == std::string_view("\xff\xd8\xff", 3)) return "image/jpeg";
  return "";
}

// === OBJ material libraries (.mtl)

/// One `newmtl` of a material library: what glTF can carry of it.
struct MtlMaterial {
  std::string name;
  std::array<double, 3> kd{{1, 1, 1}};
  bool has_kd = false;
  std::string map_kd;  ///< the texture's file name as written (relative to the library), "" if none
  int line = 0;        ///< where map_Kd was given (for messages)
};

/// The materials of a .mtl text: `newmtl`, `Kd r g b` and `map_Kd [options] file` (the file is
/// the last token when options are given, else the rest of the line). Other statements are ignored.
inline std::vector<MtlMaterial> parse_mtl(std::string_view text) {
  std::vector<MtlMaterial> out;
  int line_no = 0;
  auto trim = [](std::string_view s) {
    const auto b = s.find_first_not_of(" \t\r");
    if (b == std::string_view::npos) return std::string_view();
    return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
  };
  for (std::size_t b = 0; b <= text.size();) {
    const std::size_t e = std::min(text.find('\n', b), text.size());
    const std::string_view line = trim(text.substr(b, e - b));
    b = e + 1;
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    const std::size_t sp = std::min(line.find_first_of(" \t"), line.size());
    const std::string key = lower(std::string(line.substr(0, sp)));
    const std::string_view rest = trim(line.substr(sp));
    if (key == "newmtl") {
      out.emplace_back();
      out.back().name = std::string(rest);
    } else if (out.empty()) {
      continue;
    } else if (key == "kd") {
      double c[3] = {1, 1, 1};
      if (std::sscanf(std::string(rest).c_str(), "%lf %lf %lf", &c[0], &c[1], &c[2]) == 3 && std::isfinite(c[0]) &&
          std::isfinite(c[1]) && std::isfinite(c[2])) {
        for (int k = 0; k < 3; ++k) out.back().kd[static_cast<std::size_t>(k)] = std::clamp(c[k], 0.0, 1.0);
        out.back().has_kd = true;
      }
    } else if (key == "map_kd" && !rest.empty()) {
      std::string_view file = rest;
      if (rest[0] == '-') file = rest.substr(std::min(rest.find_last_of(" \t"), rest.size() - 1) + 1);
      out.back().map_kd = std::string(trim(file));
      out.back().line = line_no;
    }
  }
  return out;
}

// === skin weights

/// Per vertex, at most 4 (joint, weight) influences from the #V by #bones weights W: the weight
/// of each bone goes to the joint it rotates about (its parent joint, `bone_joint[b]`), the 4
/// largest are kept (ties: the lower joint) and renormalized in float so that they sum to 1 within
/// a float's rounding; unused slots are joint 0, weight 0. A vertex no bone sees (all weights 0)
/// follows `fallback_joint` with weight 1.
inline void skin_influences(const Eigen::MatrixXd& W, const std::vector<int>& bone_joint, int fallback_joint,
                            std::vector<std::array<std::uint16_t, 4>>& joints,
                            std::vector<std::array<float, 4>>& weights) {
  const Eigen::Index nv = W.rows();
  joints.assign(static_cast<std::size_t>(nv), {{0, 0, 0, 0}});
  weights.assign(static_cast<std::size_t>(nv), {{0, 0, 0, 0}});
  std::vector<std::pair<int, double>> acc;
  for (Eigen::Index i = 0; i < nv; ++i) {
    acc.clear();
    for (Eigen::Index b = 0; b < W.cols(); ++b) {
      const double w = W(i, b);
      if (!(w > 0)) continue;
      const int j = bone_joint[static_cast<std::size_t>(b)];
      auto it = std::find_if(acc.begin(), acc.end(), [j](const auto& p) { return p.first == j; });
      if (it == acc.end())
        acc.emplace_back(j, w);
      else
        it->second += w;
    }
    std::sort(acc.begin(), acc.end(), [](const auto& a, const auto& b) {
      return a.second != b.second ? a.second > b.second : a.first < b.first;
    });
    if (acc.size() > 4) acc.resize(4);
    double sum = 0;
    for (const auto& p : acc) sum += p.second;
    if (acc.empty() || !(sum > 0) || !std::isfinite(sum)) acc.assign(1, {fallback_joint, 1.0});
    if (acc.size() == 1) sum = acc[0].second;
    auto& jt = joints[static_cast<std::size_t>(i)];
    auto& wt = weights[static_cast<std::size_t>(i)];
    float rest = 0;
    for (std::size_t k = 0; k < acc.size(); ++k) {
      jt[k] = static_cast<std::uint16_t>(acc[k].first);
      wt[k] = static_cast<float>(acc[k].second / sum);
      if (k > 0) rest += wt[k];
    }
    wt[0] = 1.0f - rest;  // the largest takes the rounding
  }
}

}  // namespace chibi::detail::io::gltf
