// The stylization on real characters (../shared/data/meshes): the elephant with its TGF skeleton.
#include "support/fixtures.hpp"
#include "support/measure.hpp"

#include <chibi/io/io.hpp>
#include <chibi/skeleton/io.hpp>
#include <chibi/stylize.hpp>

using namespace chibi;

namespace {
struct Box {
  Eigen::Vector3d lo, hi;
  double diag() const { return (hi - lo).norm(); }
  double height() const { return hi.y() - lo.y(); }
};
Box box(const Positions<double>& V, const std::vector<int>& idx) {
  Box b{V.row(idx[0]).transpose(), V.row(idx[0]).transpose()};
  for (int i : idx) {
    b.lo = b.lo.cwiseMin(V.row(i).transpose());
    b.hi = b.hi.cwiseMax(V.row(i).transpose());
  }
  return b;
}
}  // namespace

TEST_CASE("elephant + elephant.tgf: the head keeps its size, the rest follows rho_H") {
  CHIBI_REQUIRE_MESH(obj, "elephant.obj");
  CHIBI_REQUIRE_MESH(tgf, "elephant.tgf");
  const auto file = io::read_mesh(obj);
  const MeshData<double> mesh{file.V, file.F};
  const auto skel = chibi::io::read_skeleton<double>(tgf, TemplateKind::human);
  Stylizer<double> st(mesh, skel);
  CHECK((st.weights().rowwise().sum().array() - 1.0).abs().maxCoeff() < 1e-6);
  CHECK(st.weights().minCoeff() >= 0.0);
  // the head part: vertices dominated by the head bone; the body part: vertices the head bone barely touches
  const auto bones = skel.bones();
  Eigen::Index hb = 0;
  for (std::size_t b = 0; b < bones.size(); ++b)
    if (skel.joints[std::size_t(bones[b].child)].label == BoneLabel::head) hb = Eigen::Index(b);
  std::vector<int> head, body;
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    if (st.weights()(i, hb) > 0.9) head.push_back(int(i));
    if (st.weights()(i, hb) < 0.01) body.push_back(int(i));
  }
  REQUIRE(head.size() > 100);
  REQUIRE(body.size() > 1000);
  const Box head0 = box(mesh.V, head), body0 = box(mesh.V, body);
  const double rho0 = measure_proportions(skel).head_ratio;
  MESSAGE("elephant: input head ratio " << rho0);
  StylizeParams<double> p;
  p.biped_ratio_on_mesh = false;  // Eq. 1 as printed: rho_H in head-bone lengths, as predicted below
  double body_h[2];
  int k = 0;
  for (double rho : {2.0, 4.0}) {
    p.proportions.head_ratio = rho;
    const auto r = st.run(p);
    REQUIRE(r.V.allFinite());
    CHECK(r.V.rows() == mesh.V.rows());
    CHECK(chibi_test::flipped_fraction(mesh, r.V) < 0.01);
    const Box h = box(r.V, head), b = box(r.V, body);
    CHECK(h.diag() == doctest::Approx(head0.diag()).epsilon(0.1));  // the head keeps its size
    body_h[k++] = b.height();
    // the non-head part scales like the skeleton's height-relevant bones below the head
    const double predicted = (rho - 1) / (rho0 - 1);
    CHECK(b.height() / body0.height() == doctest::Approx(predicted).epsilon(0.25));
  }
  CHECK(body_h[0] < body0.height());  // rho_H 2 < input: the body shrinks
  CHECK(body_h[1] > body0.height());  // rho_H 4 > input: it grows
}
