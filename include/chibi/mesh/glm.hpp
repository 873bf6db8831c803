#pragma once
/// @file mesh/glm.hpp
/// @brief GLM convenience: `std::vector<glm::vec3>` / `glm::dvec3` points with `glm::uvec3` triples
/// or a flat index vector. Only this header includes GLM.

#include "chibi/mesh/soup.hpp"

#include <glm/glm.hpp>

namespace chibi {

/// @brief Wraps GLM points and triangle triples as a mesh (see triangle_soup).
template <class T, glm::qualifier Q, class U, glm::qualifier QI>
TriangleSoup<glm::vec<3, T, Q>, glm::vec<3, U, QI>> glm_mesh(std::vector<glm::vec<3, T, Q>>& P,
                                                             const std::vector<glm::vec<3, U, QI>>& I) {
  return triangle_soup(P, I);
}

/// @brief Wraps GLM points and a flat index buffer (3 per triangle) as a mesh.
template <class T, glm::qualifier Q, class U, class = std::enable_if_t<std::is_integral_v<U>>>
TriangleSoup<glm::vec<3, T, Q>, U> glm_mesh(std::vector<glm::vec<3, T, Q>>& P, const std::vector<U>& I) {
  return triangle_soup(P, I);
}

}  // namespace chibi
