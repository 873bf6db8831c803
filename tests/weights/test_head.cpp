// Tests of the head's height on the mesh (chibi/weights/head.hpp), against shapes whose answer is
// known in closed form: a sphere's diameter, a trunk hanging below it left out and a wide neck kept,
// a cap cut by a plane between vertices at the plane's height on a mesh and on its subdivision;
// and the Stylizer's use of it: the built-in human's output is as many of its own heads tall as
// asked, its head measured on the output by the input's vertices above the neck joint.
#include "support/figures.hpp"
#include "support/fixtures.hpp"

#include <chibi/mesh/subdivide.hpp>
#include <chibi/samples/samples.hpp>
#include <chibi/stylize.hpp>
#include <chibi/weights/head.hpp>

#include <cmath>
#include <string>
#include <vector>

using namespace chibi;

namespace {

std::vector<double> all_head(const MeshData<double>& m) { return std::vector<double>(m.vertex_count(), 1.0); }

const Vec3<double> kUp(0, 1, 0);

}  // namespace

TEST_CASE("head_span: a sphere's height is its diameter") {
  const auto m = chibi_test::uv_sphere(Eigen::Vector3d(0, 3, 0), 2.0, 16);
  const auto s = head_span(m.V, m.F, all_head(m), kUp);
  CHECK(s.top == doctest::Approx(5.0).epsilon(1e-9));
  CHECK(s.lowest == doctest::Approx(1.0).epsilon(1e-9));
  CHECK(s.height() == doctest::Approx(4.0).epsilon(0.02));
}

TEST_CASE("head_span: a thin trunk hanging below the head is left out, a wide neck is kept") {
  const double R = 1.0;
  SUBCASE("a trunk of a fifth of the radius, 1.5 radii long") {
    const auto m = chibi_test::join(chibi_test::uv_sphere(Eigen::Vector3d::Zero(), R, 16),
                                    chibi_test::open_cylinder(0.2 * R, -0.9 * R, -2.5 * R, 30, 12));
    const auto s = head_span(m.V, m.F, all_head(m), kUp);
    CHECK(s.lowest == doctest::Approx(-2.5 * R));
    CHECK(s.height() == doctest::Approx(2.0 * R).epsilon(0.05));  // not 3.5 R
  }
  SUBCASE("a neck of 0.8 radii: part of the shape, kept") {
    const auto m = chibi_test::join(chibi_test::uv_sphere(Eigen::Vector3d::Zero(), R, 16),
                                    chibi_test::open_cylinder(0.8 * R, -0.6 * R, -2.0 * R, 30, 32));
    const auto s = head_span(m.V, m.F, all_head(m), kUp);
    CHECK(s.height() == doctest::Approx(3.0 * R).epsilon(0.02));
  }
}

TEST_CASE("head_span: the region ends between vertices, the same on a mesh and its subdivision") {
  // margin = y - z0: the head is the cap above z0, cut across the triangles at exactly z0
  const auto m = chibi_test::uv_sphere(Eigen::Vector3d::Zero(), 1.0, 9);
  const double z0 = 0.123;  // between rings
  auto margin = [&](const MeshData<double>& mesh) {
    std::vector<double> g(mesh.vertex_count());
    for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) g[static_cast<std::size_t>(i)] = mesh.V(i, 1) - z0;
    return g;
  };
  const MeshData<double> fine = subdivide_midpoint(subdivide_midpoint(m));
  const auto a = head_span(m.V, m.F, margin(m), kUp), b = head_span(fine.V, fine.F, margin(fine), kUp);
  CHECK(a.lowest == doctest::Approx(z0).epsilon(1e-12));
  CHECK(b.lowest == doctest::Approx(z0).epsilon(1e-12));
  CHECK(a.top == doctest::Approx(1.0));
  CHECK(a.height() == doctest::Approx(1.0 - z0).epsilon(1e-9));
  CHECK(b.height() == doctest::Approx(a.height()).epsilon(1e-9));
  // the margin of a weight matrix: the head bone's weight less the largest other
  Eigen::MatrixXd W(3, 3);
  W << 0.6, 0.3, 0.1, 0.2, 0.5, 0.3, 0.0, 0.0, 1.0;
  const auto g = head_margin<double>(W, 0);
  CHECK(g[0] == doctest::Approx(0.3));
  CHECK(g[1] == doctest::Approx(-0.3));
  CHECK(g[2] == doctest::Approx(-1.0));
}

TEST_CASE("head_span: no region and bad indices give an empty span, never a read out of bounds") {
  const auto m = chibi_test::uv_sphere(Eigen::Vector3d::Zero(), 1.0, 6);
  CHECK(head_span(m.V, m.F, std::vector<double>(m.vertex_count(), -1.0), kUp).height() == 0.0);
  CHECK(head_span(m.V, m.F, std::vector<double>(3, 1.0), kUp).height() == 0.0);  // margin too short
}

TEST_CASE_TEMPLATE("Stylizer: a biped comes out as many of its own heads tall as asked, measured on the output", T,
                   float, double) {
  const auto s = samples::human<T>();
  // the head, independently of chibi's measure: the input's vertices above the neck joint
  T neck_y = 0;
  for (const auto& j : s.skeleton.joints)
    if (j.name == "neck") neck_y = j.position.y();
  std::vector<Eigen::Index> head;
  for (Eigen::Index i = 0; i < s.mesh.V.rows(); ++i)
    if (s.mesh.V(i, 1) > neck_y) head.push_back(i);
  REQUIRE(head.size() > 50);
  Stylizer<T> st(s.mesh, s.skeleton);
  for (const double rho : {2.0, 2.5, 3.5}) {
    CAPTURE(rho);
    StylizeParams<T> p;
    p.proportions.head_ratio = T(rho);
    const auto r = st.run(p);
    const auto& V = r.V;
    T lo = V.col(1).minCoeff(), hi = V.col(1).maxCoeff(), hlo = hi, hhi = lo;
    for (const auto i : head) {
      hlo = std::min(hlo, V(i, 1));
      hhi = std::max(hhi, V(i, 1));
    }
    CHECK(double((hi - lo) / (hhi - hlo)) == doctest::Approx(rho).epsilon(0.08));
    CHECK(double(r.report.achieved.head_ratio) == doctest::Approx(double(r.report.mesh_head_ratio)).epsilon(0.01));
  }
  // asked for more heads than the input has (on the mesh), the body is lengthened: said so
  auto warned = [](const StylizeReport<T>& rep) {
    for (const auto& w : rep.warnings)
      if (w.find("less SD than the input") != std::string::npos) return true;
    return false;
  };
  StylizeParams<T> taller;
  taller.proportions.head_ratio = T(2.5);
  CHECK_FALSE(warned(st.run(taller).report));
  taller.proportions.head_ratio = T(7);
  const auto tall = st.run(taller);
  CHECK(double(tall.report.mesh_input_head_ratio) < 7.0);
  CHECK(warned(tall.report));
  // Eq. 1 as printed counts head-bone lengths on the skeleton
  StylizeParams<T> paper;
  paper.biped_ratio_on_mesh = false;
  paper.proportions.head_ratio = T(2.5);
  const auto r = st.run(paper);
  CHECK(double(r.report.achieved.head_ratio) == doctest::Approx(2.5).epsilon(1e-3));
  CHECK(double(r.report.input.head_ratio) > double(r.report.mesh_input_head_ratio));
}
