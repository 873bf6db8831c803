#pragma once
/// @file geometry/axis.hpp
/// @brief chibi's one axis type: a signed coordinate axis, parsed from and formatted as "+y",
/// "-z", ... It names the up axis of the proportions (feet on the ground) and of the embedding,
/// the embedding's front, and chibify's --up and --front.

#include "chibi/mesh/traits.hpp"

#include <optional>
#include <string>

namespace chibi {

/// @brief A signed coordinate axis.
enum class Axis { pos_x, neg_x, pos_y, neg_y, pos_z, neg_z };

/// @brief "+x", "-x", "+y", "-y", "+z", "-z".
inline const char* to_string(Axis a) noexcept {
  switch (a) {
    case Axis::pos_x:
      return "+x";
    case Axis::neg_x:
      return "-x";
    case Axis::pos_y:
      return "+y";
    case Axis::neg_y:
      return "-y";
    case Axis::pos_z:
      return "+z";
    case Axis::neg_z:
      return "-z";
  }
  return "+y";
}

/// @brief Parses "x", "+x", "-X", "+Y", ... (case-insensitive; no sign means +).
inline std::optional<Axis> parse_axis(const std::string& s) {
  if (s.empty() || s.size() > 2) return std::nullopt;
  bool neg = false;
  char c = s[0];
  if (s.size() == 2) {
    if (s[0] != '+' && s[0] != '-') return std::nullopt;
    neg = s[0] == '-';
    c = s[1];
  }
  switch (c) {
    case 'x':
    case 'X':
      return neg ? Axis::neg_x : Axis::pos_x;
    case 'y':
    case 'Y':
      return neg ? Axis::neg_y : Axis::pos_y;
    case 'z':
    case 'Z':
      return neg ? Axis::neg_z : Axis::pos_z;
    default:
      return std::nullopt;
  }
}

/// @brief The unit vector of an axis.
template <class Scalar = double>
Vec3<Scalar> axis_vector(Axis a) {
  const int i = static_cast<int>(a) / 2;
  Vec3<Scalar> v = Vec3<Scalar>::Zero();
  v[i] = static_cast<int>(a) % 2 ? Scalar(-1) : Scalar(1);
  return v;
}

}  // namespace chibi
