#pragma once
/// @file mesh/traits.hpp
/// @brief How chibi reads any mesh type: the mesh_traits customization point and the canonical form.
///
/// A type `M` is a mesh for chibi when `chibi::mesh_traits<M>` is specialized with:
///
///     using scalar_type = ...;                        // float or double
///     static std::size_t vertex_count(const M&);
///     static std::size_t face_count(const M&);        // triangles
///     static std::array<scalar_type, 3> position(const M&, std::size_t v);
///     static std::array<std::size_t, 3> triangle(const M&, std::size_t f);
///   optional, for writing results back in place:
///     static void set_position(M&, std::size_t v, const std::array<scalar_type, 3>&);
///
/// Public algorithms read a mesh once through the traits into the canonical form
/// (`MeshData<Scalar>`: #V by 3 row-major positions, #F by 3 int triangles) and run a core
/// templated on the scalar only, so adapting a new type costs one small struct and no new
/// instantiation of the algorithms.

#include "chibi/error.hpp"

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <type_traits>

namespace chibi {

/// @brief Canonical #V by 3 row-major positions.
template <class Scalar>
using Positions = Eigen::Matrix<Scalar, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// @brief Canonical #F by 3 row-major triangle indices (0-based).
using Triangles = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// @brief A 3-vector of the given scalar.
template <class Scalar>
using Vec3 = Eigen::Matrix<Scalar, 3, 1>;

/// @brief The canonical form of a triangle mesh: positions and triangles.
template <class Scalar>
struct MeshData {
  Positions<Scalar> V;  ///< #V by 3 vertex positions
  Triangles F;          ///< #F by 3 vertex indices, counter-clockwise seen from outside
  std::size_t vertex_count() const { return static_cast<std::size_t>(V.rows()); }
  std::size_t face_count() const { return static_cast<std::size_t>(F.rows()); }
};

/// @brief Customization point: specialize for your mesh type (see the file comment and README).
/// The primary template is deliberately empty.
template <class Mesh, class Enable = void>
struct mesh_traits {};

/// @brief True when mesh_traits<M> has been specialized with the required members.
template <class M, class = void>
struct is_adapted_mesh : std::false_type {};
template <class M>
struct is_adapted_mesh<M, std::void_t<typename mesh_traits<M>::scalar_type,
                                      decltype(mesh_traits<M>::vertex_count(std::declval<const M&>())),
                                      decltype(mesh_traits<M>::face_count(std::declval<const M&>())),
                                      decltype(mesh_traits<M>::position(std::declval<const M&>(), std::size_t{})),
                                      decltype(mesh_traits<M>::triangle(std::declval<const M&>(), std::size_t{}))>>
    : std::true_type {};

/// @brief True when mesh_traits<M> also supports set_position.
template <class M, class = void>
struct is_writable_mesh : std::false_type {};
template <class M>
struct is_writable_mesh<M, std::void_t<decltype(mesh_traits<M>::set_position(
                               std::declval<M&>(), std::size_t{},
                               std::declval<const std::array<typename mesh_traits<M>::scalar_type, 3>&>()))>>
    : std::true_type {};

#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
/// @brief C++20 concept equivalent of is_adapted_mesh.
template <class M>
concept Mesh = is_adapted_mesh<M>::value;
#endif

namespace detail {
template <class M>
struct mesh_scalar {
  using type = typename mesh_traits<M>::scalar_type;
};
}  // namespace detail

/// @brief The scalar type of an adapted mesh.
template <class M>
using mesh_scalar_t = typename detail::mesh_scalar<M>::type;

/// @brief Reads any adapted mesh into the canonical form, validating indices.
/// @tparam Scalar scalar of the result (defaults to the mesh's own)
/// @throws chibi::InvalidInput (invalid_mesh) if a triangle references a vertex out of range or
///         the mesh has more elements than an int index can address.
template <class Scalar = void, class M>
auto to_mesh_data(const M& mesh) {
  if constexpr (!is_adapted_mesh<M>::value) {
    static_assert(is_adapted_mesh<M>::value,
                  "chibi: no chibi::mesh_traits<M>; use chibi::eigen_mesh(V, F), "
                  "chibi::triangle_soup(P, I), or specialize mesh_traits (see README)");
    return MeshData<double>{};
  } else {
    using T = mesh_traits<M>;
    using S = std::conditional_t<std::is_void_v<Scalar>, typename T::scalar_type, Scalar>;
    static_assert(std::is_floating_point_v<S>, "chibi: the mesh scalar type must be float or double");
    const std::size_t nv = T::vertex_count(mesh), nf = T::face_count(mesh);
    const std::size_t imax = static_cast<std::size_t>(std::numeric_limits<int>::max());
    if (nv > imax || nf > imax)
      detail::fail(ErrorCode::invalid_mesh, "to_mesh_data", "mesh too large for int indices (", nv, " vertices, ", nf,
                   " faces)");
    MeshData<S> out;
    out.V.resize(static_cast<Eigen::Index>(nv), 3);
    out.F.resize(static_cast<Eigen::Index>(nf), 3);
    for (std::size_t v = 0; v < nv; ++v) {
      const auto p = T::position(mesh, v);
      for (int k = 0; k < 3; ++k) out.V(static_cast<Eigen::Index>(v), k) = static_cast<S>(p[k]);
    }
    for (std::size_t f = 0; f < nf; ++f) {
      const auto t = T::triangle(mesh, f);
      for (int k = 0; k < 3; ++k) {
        const auto idx = static_cast<std::size_t>(t[k]);
        if (idx >= nv)
          detail::fail(ErrorCode::invalid_mesh, "to_mesh_data", "face ", f, " corner ", k, " references vertex ", idx,
                       " but the mesh has ", nv, " vertices");
        out.F(static_cast<Eigen::Index>(f), k) = static_cast<int>(idx);
      }
    }
    return out;
  }
}

/// @brief Writes new positions (#V by 3) back into a writable adapted mesh.
/// @throws chibi::InvalidInput if the row count differs from the mesh's vertex count.
template <class M, class Derived>
void set_positions(M& mesh, const Eigen::MatrixBase<Derived>& V) {
  static_assert(is_writable_mesh<M>::value,
                "chibi: mesh_traits<M> has no set_position; copy the result matrix instead");
  using T = mesh_traits<M>;
  using S = typename T::scalar_type;
  if (static_cast<std::size_t>(V.rows()) != T::vertex_count(mesh) || V.cols() != 3)
    detail::fail(ErrorCode::invalid_argument, "set_positions", "positions are ", V.rows(), " by ", V.cols(),
                 " but the mesh has ", T::vertex_count(mesh), " vertices (expected #V by 3)");
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    T::set_position(mesh, static_cast<std::size_t>(i),
                    {static_cast<S>(V(i, 0)), static_cast<S>(V(i, 1)), static_cast<S>(V(i, 2))});
}

}  // namespace chibi
