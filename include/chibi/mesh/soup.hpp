#pragma once
/// @file mesh/soup.hpp
/// @brief Adapter for a point array plus an index buffer (flat or one triple per face).
///
/// Points may be any type with members `.x .y .z` (glm::vec3, a user's struct) or with
/// `operator[]` (std::array<float,3>, Eigen::Vector3f). Indices may be a flat buffer
/// (3 per triangle) or triples with `.x .y .z` or `[i]` (glm::uvec3, std::array<int,3>).

#include "chibi/mesh/traits.hpp"

#include <vector>

namespace chibi {
namespace detail {

template <class P, class = void>
struct has_xyz : std::false_type {};
template <class P>
struct has_xyz<P, std::void_t<decltype(std::declval<const P&>().x), decltype(std::declval<const P&>().y),
                              decltype(std::declval<const P&>().z)>> : std::true_type {};

template <class P, class = void>
struct has_index_op : std::false_type {};
template <class P>
struct has_index_op<P, std::void_t<decltype(std::declval<const P&>()[0])>> : std::true_type {};

template <class P>
auto component(const P& p, int k) {
  if constexpr (has_xyz<P>::value)
    return k == 0 ? p.x : (k == 1 ? p.y : p.z);
  else
    return p[k];
}

template <class P>
void set_component(P& p, int k, double value) {
  using C = std::decay_t<decltype(component(p, 0))>;
  if constexpr (has_xyz<P>::value)
    (k == 0 ? p.x : (k == 1 ? p.y : p.z)) = static_cast<C>(value);
  else
    p[k] = static_cast<C>(value);
}

template <class T>
constexpr bool is_point_like_v = has_xyz<T>::value || has_index_op<T>::value;

}  // namespace detail

/// @brief A non-owning view of points and indices as a mesh. Built by chibi::triangle_soup.
template <class Point, class Index>
struct TriangleSoup {
  std::vector<Point>* points_mut;  ///< non-null when built from a mutable vector
  const std::vector<Point>* points;
  const std::vector<Index>* indices;
};

/// @brief Wraps a point vector and an index vector (flat: 3 per triangle, or one triple per face).
/// @throws chibi::InvalidInput if a flat index buffer's size is not a multiple of 3.
template <class Point, class Index>
TriangleSoup<Point, Index> triangle_soup(const std::vector<Point>& P, const std::vector<Index>& I) {
  static_assert(detail::is_point_like_v<Point>, "chibi::triangle_soup: points need .x .y .z members or operator[]");
  if constexpr (std::is_integral_v<Index>) {
    if (I.size() % 3 != 0)
      detail::fail(ErrorCode::invalid_mesh, "triangle_soup", "flat index buffer has ", I.size(),
                   " entries, not a multiple of 3");
  } else {
    static_assert(detail::is_point_like_v<Index>,
                  "chibi::triangle_soup: indices must be integers (flat) or triples with .x .y .z or []");
  }
  return {nullptr, &P, &I};
}

/// @brief As above, and also allows chibi::set_positions to write into P.
template <class Point, class Index>
TriangleSoup<Point, Index> triangle_soup(std::vector<Point>& P, const std::vector<Index>& I) {
  auto s = triangle_soup(static_cast<const std::vector<Point>&>(P), I);
  s.points_mut = &P;
  return s;
}

template <class Point, class Index>
struct mesh_traits<TriangleSoup<Point, Index>> {
  using M = TriangleSoup<Point, Index>;
  using component_type = std::decay_t<decltype(detail::component(std::declval<const Point&>(), 0))>;
  using scalar_type = std::conditional_t<std::is_same_v<component_type, float>, float, double>;
  static constexpr bool flat = std::is_integral_v<Index>;
  static std::size_t vertex_count(const M& m) { return m.points->size(); }
  static std::size_t face_count(const M& m) { return flat ? m.indices->size() / 3 : m.indices->size(); }
  static std::array<scalar_type, 3> position(const M& m, std::size_t v) {
    const Point& p = (*m.points)[v];
    return {static_cast<scalar_type>(detail::component(p, 0)), static_cast<scalar_type>(detail::component(p, 1)),
            static_cast<scalar_type>(detail::component(p, 2))};
  }
  static std::array<std::size_t, 3> triangle(const M& m, std::size_t f) {
    std::array<std::size_t, 3> t{};
    for (int k = 0; k < 3; ++k) {
      long long x;
      if constexpr (flat)
        x = static_cast<long long>((*m.indices)[3 * f + static_cast<std::size_t>(k)]);
      else
        x = static_cast<long long>(detail::component((*m.indices)[f], k));
      t[static_cast<std::size_t>(k)] = x < 0 ? std::numeric_limits<std::size_t>::max() : static_cast<std::size_t>(x);
    }
    return t;
  }
  static void set_position(M& m, std::size_t v, const std::array<scalar_type, 3>& p) {
    if (!m.points_mut)
      detail::fail(ErrorCode::invalid_argument, "set_positions",
                   "this triangle_soup was built from a const vector; pass a mutable one to write back");
    for (int k = 0; k < 3; ++k) detail::set_component((*m.points_mut)[v], k, p[static_cast<std::size_t>(k)]);
  }
};

}  // namespace chibi
