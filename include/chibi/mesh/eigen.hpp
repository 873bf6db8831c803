#pragma once
/// @file mesh/eigen.hpp
/// @brief Adapter for Eigen matrices: V (#V by 3, float or double, any layout, Map) and F (#F by 3 int).

#include "chibi/mesh/traits.hpp"

namespace chibi {

/// @brief A non-owning view of an Eigen V/F pair as a chibi mesh. Built by chibi::eigen_mesh.
/// Holds references: V and F must outlive it.
template <class DerivedV, class DerivedF>
struct EigenMeshRef {
  const Eigen::MatrixBase<DerivedV>& V;
  const Eigen::MatrixBase<DerivedF>& F;
};

/// @brief Wraps Eigen matrices as a mesh without copying.
/// @param[in] V #V by 3 positions (float or double; row- or column-major; Map allowed)
/// @param[in] F #F by 3 integer triangle indices
/// @throws chibi::InvalidInput if V or F does not have 3 columns.
template <class DerivedV, class DerivedF>
EigenMeshRef<DerivedV, DerivedF> eigen_mesh(const Eigen::MatrixBase<DerivedV>& V,
                                            const Eigen::MatrixBase<DerivedF>& F) {
  static_assert(std::is_floating_point_v<typename DerivedV::Scalar>, "chibi::eigen_mesh: V must hold float or double");
  static_assert(std::is_integral_v<typename DerivedF::Scalar>, "chibi::eigen_mesh: F must hold integer indices");
  if (V.cols() != 3)
    detail::fail(ErrorCode::invalid_mesh, "eigen_mesh", "V has ", V.cols(), " columns (expected #V by 3)");
  if (F.cols() != 3)
    detail::fail(ErrorCode::invalid_mesh, "eigen_mesh", "F has ", F.cols(), " columns (expected #F by 3)");
  return {V, F};
}

namespace detail {
/// Traits of any type with Eigen members V (#V by 3) and F (#F by 3 integers): read access.
template <class M, class Scalar>
struct vf_mesh_traits {
  using scalar_type = Scalar;
  static std::size_t vertex_count(const M& m) { return static_cast<std::size_t>(m.V.rows()); }
  static std::size_t face_count(const M& m) { return static_cast<std::size_t>(m.F.rows()); }
  static std::array<Scalar, 3> position(const M& m, std::size_t v) {
    const auto i = static_cast<Eigen::Index>(v);
    return {m.V(i, 0), m.V(i, 1), m.V(i, 2)};
  }
  static std::array<std::size_t, 3> triangle(const M& m, std::size_t f) {
    const auto i = static_cast<Eigen::Index>(f);
    std::array<std::size_t, 3> t{};
    for (int k = 0; k < 3; ++k) {
      const auto x = m.F(i, k);
      // a negative index becomes huge and is rejected by to_mesh_data's range check
      t[static_cast<std::size_t>(k)] = x < 0 ? std::numeric_limits<std::size_t>::max() : static_cast<std::size_t>(x);
    }
    return t;
  }
};
/// ... and write access to the positions.
template <class M, class Scalar>
struct vf_writable_mesh_traits : vf_mesh_traits<M, Scalar> {
  static void set_position(M& m, std::size_t v, const std::array<Scalar, 3>& p) {
    const auto i = static_cast<Eigen::Index>(v);
    for (int k = 0; k < 3; ++k) m.V(i, k) = p[static_cast<std::size_t>(k)];
  }
};
}  // namespace detail

/// @brief An Eigen V/F view is a (read-only) mesh.
template <class DerivedV, class DerivedF>
struct mesh_traits<EigenMeshRef<DerivedV, DerivedF>>
    : detail::vf_mesh_traits<EigenMeshRef<DerivedV, DerivedF>, typename DerivedV::Scalar> {};

/// @brief MeshData is itself a mesh (and writable).
template <class Scalar>
struct mesh_traits<MeshData<Scalar>> : detail::vf_writable_mesh_traits<MeshData<Scalar>, Scalar> {};

}  // namespace chibi
