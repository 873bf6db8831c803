#pragma once
/// @file tests/support/heads.hpp
/// @brief Reading ../shared/data/meshes/heads.json (the hand-made head ground truth of the shared
/// characters) in tests: vectors, axes and the truth's head region. Needs nlohmann-json
/// (CHIBI_HAVE_JSON).
#include <chibi/geometry/axis.hpp>
#include <chibi/mesh/traits.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace chibi_test {

/// @brief A JSON array of three numbers.
inline Eigen::Vector3d vec(const nlohmann::json& a) {
  return Eigen::Vector3d(a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>());
}

/// @brief "+x", "-z", ... as an axis.
inline chibi::Axis axis(const std::string& s) {
  const int sign = s[0] == '-' ? -1 : 1;
  const char c = s.back();
  if (c == 'x') return sign > 0 ? chibi::Axis::pos_x : chibi::Axis::neg_x;
  if (c == 'y') return sign > 0 ? chibi::Axis::pos_y : chibi::Axis::neg_y;
  return sign > 0 ? chibi::Axis::pos_z : chibi::Axis::neg_z;
}

/// @brief Per vertex of V, 1 when it is in the truth `t`'s head region: on the head side of its
///        plane and, when it has a sphere, inside the sphere.
inline std::vector<char> truth_head_region(const chibi::Positions<double>& V, const nlohmann::json& t) {
  const Eigen::Vector3d p = vec(t.at("plane").at("p")), n = vec(t.at("plane").at("n"));
  const bool sphere = t.contains("sphere") && t.at("sphere").is_object();
  const Eigen::Vector3d c = sphere ? vec(t.at("sphere").at("c")) : Eigen::Vector3d::Zero();
  const double r = sphere ? t.at("sphere").at("r").get<double>() : 0.0;
  std::vector<char> head(static_cast<std::size_t>(V.rows()), 0);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const Eigen::Vector3d v = V.row(i).transpose();
    head[static_cast<std::size_t>(i)] = (v - p).dot(n) > 0 && (!sphere || (v - c).norm() < r) ? 1 : 0;
  }
  return head;
}

}  // namespace chibi_test
