// Joint weights (Eq. 5), emphasis (Eq. 10, Eq. 11) and the skinning of Eq. 4, incl. the Fig. 7 example.
#include "support/fixtures.hpp"

#include <chibi/weights/joint.hpp>

using namespace chibi;

namespace {
// One bone of length L along +Y, labelled head (so the skeleton is valid), and its deformation to 2L.
template <class T>
Skeleton<T> one_bone(T L) {
  Skeleton<T> s;
  s.add("a", Vec3<T>(0, 0, 0), -1, BoneLabel::other);
  s.add("b", Vec3<T>(0, L, 0), 0, BoneLabel::head);
  return s;
}
}  // namespace

TEST_CASE_TEMPLATE("Fig. 7: bone L -> 2L, region 0.3L..0.8L, S = 2", T, float, double) {
  const T L = T(1.7);
  const auto s = one_bone(L), d = one_bone(T(2) * L);
  // vertices on the bone at D = 0, 0.3L, 0.8L, L (and a few between), marked region 0.3L..0.8L
  const std::vector<T> D = {T(0), T(0.3) * L, T(0.5) * L, T(0.8) * L, L};
  Positions<T> V(Eigen::Index(D.size()), 3);
  for (std::size_t i = 0; i < D.size(); ++i) V.row(Eigen::Index(i)) << T(0), D[i], T(0);
  VertexBoneMatrix<T> W = VertexBoneMatrix<T>::Ones(V.rows(), 1);
  const std::vector<T> R = {T(1)};
  const T tol = std::is_same_v<T, double> ? T(1e-12) : T(1e-5);

  // original joint weights: pieces 0.6L, 1L, 0.4L
  auto E = joint_weights(V, s);
  auto P = skin(V, s, d, W, E, R);
  CHECK(double(P(1, 1) - P(0, 1)) == doctest::Approx(double(0.6 * L)).epsilon(tol));
  CHECK(double(P(3, 1) - P(1, 1)) == doctest::Approx(double(1.0 * L)).epsilon(tol));
  CHECK(double(P(4, 1) - P(3, 1)) == doctest::Approx(double(0.4 * L)).epsilon(tol));

  // emphasized (Eq. 10): pieces 0.3L, 1.5L, 0.2L; e = 0.15 at D1 and 0.9 at D2
  Emphasis<T> em;
  em.vertices = {1, 2, 3};
  em.factor = T(2);
  apply_stretch_emphasis(E, V, s, W, em);
  CHECK(double(E(1, 0)) == doctest::Approx(0.15).epsilon(tol));
  CHECK(double(E(3, 0)) == doctest::Approx(0.9).epsilon(tol));
  P = skin(V, s, d, W, E, R);
  CHECK(double(P(1, 1) - P(0, 1)) == doctest::Approx(double(0.3 * L)).epsilon(tol));
  CHECK(double(P(3, 1) - P(1, 1)) == doctest::Approx(double(1.5 * L)).epsilon(tol));
  CHECK(double(P(4, 1) - P(3, 1)) == doctest::Approx(double(0.2 * L)).epsilon(tol));
  CHECK(double(P(4, 1)) == doctest::Approx(double(2 * L)).epsilon(tol));
}

TEST_CASE("Eq. 10 is continuous and monotone") {
  const double l = 2, D1 = 0.5, D2 = 1.2, S = 1.5;
  double prev = -1;
  for (int k = 0; k <= 400; ++k) {
    const double D = l * k / 400.0;
    const double e = emphasized_joint_weight(D, l, D1, D2, S);
    CHECK(e >= prev - 1e-15);
    prev = e;
  }
  CHECK(emphasized_joint_weight(l, l, D1, D2, S) == doctest::Approx(1.0));
  CHECK(emphasized_joint_weight(D1 - 1e-12, l, D1, D2, S) ==
        doctest::Approx(emphasized_joint_weight(D1, l, D1, D2, S)));
  CHECK(emphasized_joint_weight(D2, l, D1, D2, S) ==
        doctest::Approx(emphasized_joint_weight(D2 + 1e-12, l, D1, D2, S)));
}

TEST_CASE("Eq. 4: identity deformation gives back the mesh; radial scale R moves points off the bone") {
  const auto s = one_bone(1.0);
  Positions<double> V(3, 3);
  V << 0.2, 0.1, 0, -0.3, 0.5, 0.1, 0, 0.9, -0.4;
  VertexBoneMatrix<double> W = VertexBoneMatrix<double>::Ones(3, 1);
  auto E = joint_weights(V, s);
  CHECK(skin(V, s, s, W, E, {1.0}).isApprox(V, 1e-14));
  const auto P = skin(V, s, s, W, E, {2.0});
  // distance to the bone doubles, position along it stays
  for (int i = 0; i < 3; ++i) {
    CHECK(P(i, 1) == doctest::Approx(V(i, 1)));
    CHECK(std::hypot(P(i, 0), P(i, 2)) == doctest::Approx(2 * std::hypot(V(i, 0), V(i, 2))));
  }
  CHECK_THROWS_AS(skin(V, s, s, W, E, {1.0, 2.0}), InvalidInput);
}

TEST_CASE("Eq. 11: emphasis radii are 0 at the nearest and 1 at the farthest marked vertex") {
  const auto s = one_bone(1.0);
  Positions<double> V(3, 3);
  V << 0.1, 0.5, 0, 0.3, 0.5, 0, 0.5, 0.5, 0;
  VertexBoneMatrix<double> W = VertexBoneMatrix<double>::Ones(3, 1);
  const auto R = emphasis_radii(V, s, W, {0, 1, 2});
  CHECK(R(0, 0) == doctest::Approx(0));
  CHECK(R(1, 0) == doctest::Approx(0.5));
  CHECK(R(2, 0) == doctest::Approx(1));
  W.setZero();
  CHECK(emphasis_radii(V, s, W, {0, 1, 2}).isZero());
  Emphasis<double> bad{{7}, 1.0};
  auto E = joint_weights(V, s);
  CHECK_THROWS_WITH(apply_stretch_emphasis(E, V, s, W, bad), doctest::Contains("marked vertex 7 is out of range"));
}
