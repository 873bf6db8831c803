// Loose pieces (weights/pieces.hpp): which components are loose, what they follow, and that they
// move as a scaled rigid copy that stays on the surface it touched.
#include <doctest/doctest.h>

#include <chibi/samples/samples.hpp>
#include <chibi/stylize.hpp>
#include <chibi/weights/pieces.hpp>

#include <cmath>

using namespace chibi;

namespace {

/// Appends a closed octahedron of radius r at c to the mesh; returns its first vertex index.
template <class T>
int add_octahedron(MeshData<T>& m, const Vec3<T>& c, T r) {
  const int base = static_cast<int>(m.V.rows());
  const T d[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const int f[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  m.V.conservativeResize(base + 6, 3);
  for (int i = 0; i < 6; ++i) m.V.row(base + i) = (c + r * Vec3<T>(d[i][0], d[i][1], d[i][2])).transpose();
  const auto nf = m.F.rows();
  m.F.conservativeResize(nf + 8, 3);
  for (int i = 0; i < 8; ++i) m.F.row(nf + i) << base + f[i][0], base + f[i][1], base + f[i][2];
  return base;
}

/// The human sample's frontmost head vertex (the face points to +Z).
template <class T>
Vec3<T> face_point(const samples::Sample<T>& s) {
  const Vec3<T> head = s.skeleton.joints[std::size_t(s.skeleton.at("head"))].position;
  const Vec3<T> neck = s.skeleton.joints[std::size_t(s.skeleton.at("neck"))].position;
  const T ym = T(0.5) * (head.y() + neck.y());
  Eigen::Index best = -1;
  for (Eigen::Index i = 0; i < s.mesh.V.rows(); ++i) {
    const Vec3<T> p = s.mesh.V.row(i).transpose();
    if (std::abs(p.y() - ym) > T(0.02) || std::abs(p.x() - head.x()) > T(0.02)) continue;
    if (best < 0 || p.z() > s.mesh.V(best, 2)) best = i;
  }
  REQUIRE(best >= 0);
  return s.mesh.V.row(best).transpose();
}

}  // namespace

TEST_CASE("find_loose_pieces: a one-piece mesh has none") {
  const auto s = samples::human<double>();
  CHECK(find_loose_pieces(s.mesh, s.skeleton).empty());
}

TEST_CASE_TEMPLATE("find_loose_pieces: a piece no bone passes through is loose, one around a joint is not", T, float,
                   double) {
  auto s = samples::human<T>();
  const auto body = static_cast<int>(s.mesh.V.rows());
  const int eye = add_octahedron(s.mesh, face_point(s), T(0.02));
  const Vec3<T> wrist = s.skeleton.joints[std::size_t(s.skeleton.at("wrist_l"))].position;
  add_octahedron(s.mesh, wrist, T(0.05));  // a bracelet-sized closed piece around the wrist joint: driven
  const auto pieces = find_loose_pieces(s.mesh, s.skeleton);
  REQUIRE(pieces.size() == 1);
  CHECK(pieces[0].vertices == std::vector<int>{eye, eye + 1, eye + 2, eye + 3, eye + 4, eye + 5});
  REQUIRE(pieces[0].anchors.size() >= 4);
  // the anchors span at least half the eye's bounding-box diagonal (0.04 * sqrt(3))
  Vec3<T> alo = s.mesh.V.row(pieces[0].anchors[0]).transpose(), ahi = alo;
  for (int a : pieces[0].anchors) {
    alo = alo.cwiseMin(s.mesh.V.row(a).transpose());
    ahi = ahi.cwiseMax(s.mesh.V.row(a).transpose());
  }
  CHECK(double((ahi - alo).norm()) >= 0.5 * 0.04 * std::sqrt(3.0) - 1e-6);
  for (int a : pieces[0].anchors) CHECK(a < body);  // anchors on the body
  // the anchors are where the eye touches: all within a few eye radii of it
  for (int a : pieces[0].anchors) CHECK((s.mesh.V.row(a).transpose() - face_point(s)).norm() < T(0.1));
}

TEST_CASE("follow_loose_pieces: anchors moved by a scale and a shift move the piece the same way") {
  Positions<double> rest(5, 3), V(5, 3);
  rest << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0.3, 0.3, 0.3;
  const Eigen::RowVector3d shift(2, -1, 0.5);
  for (int i = 0; i < 5; ++i) V.row(i) = 1.5 * rest.row(i) + shift;
  V.row(4) << 100, 100, 100;  // the piece's own solve result is replaced
  const std::vector<LoosePiece> pieces{{{4}, {0, 1, 2, 3}}};
  follow_loose_pieces(pieces, rest, V);
  CHECK((V.row(4) - (1.5 * rest.row(4) + shift)).norm() < 1e-12);
  Positions<double> wrong(4, 3);
  CHECK_THROWS_AS(follow_loose_pieces(pieces, rest, wrong), chibi::Error);
  const std::vector<LoosePiece> bad{{{7}, {0}}};
  CHECK_THROWS_AS(follow_loose_pieces(bad, rest, V), chibi::Error);
}

TEST_CASE_TEMPLATE("Stylizer: a separate eye stays on the face as a scaled copy of itself", T, float, double) {
  auto s = samples::human<T>();
  const Vec3<T> at = face_point(s);
  const int eye = add_octahedron(s.mesh, at, T(0.02));
  Stylizer<T> st(s.mesh, s.skeleton);
  REQUIRE(st.loose_pieces().size() == 1);
  StylizeParams<T> p;
  p.proportions.head_ratio = T(2.5);
  const auto r = st.run(p);
  // a scaled rigid copy: every pair of its vertices keeps its distance times one common factor
  const T scale = (r.V.row(eye) - r.V.row(eye + 1)).norm() / (s.mesh.V.row(eye) - s.mesh.V.row(eye + 1)).norm();
  CHECK(double(scale) > 0.6);  // the head keeps its size in SD (within the smoothing)
  CHECK(double(scale) < 1.6);
  for (int a = 0; a < 6; ++a)
    for (int b = a + 1; b < 6; ++b) {
      const T d0 = (s.mesh.V.row(eye + a) - s.mesh.V.row(eye + b)).norm(),
              d1 = (r.V.row(eye + a) - r.V.row(eye + b)).norm();
      CHECK(double(d1 / d0) == doctest::Approx(double(scale)).epsilon(1e-3));
    }
  // on the face: the eye's centre is as near the output body as it was to the input body (it
  // was centred on a face vertex), give or take an eye radius
  Vec3<T> c = Vec3<T>::Zero();
  for (int a = 0; a < 6; ++a) c += r.V.row(eye + a).transpose() / T(6);
  T nearest = std::numeric_limits<T>::infinity();
  for (Eigen::Index i = 0; i < eye; ++i) nearest = std::min(nearest, (r.V.row(i).transpose() - c).norm());
  CHECK(double(nearest) < 0.02 * double(scale));
  // and in front of the head, not fallen to the chest: above the deformed neck joint
  const auto& d = r.deformed_skeleton;
  CHECK(c.y() > d.joints[std::size_t(d.at("neck"))].position.y());
}
