// Fewer details (StylizeParams::detail_reduction): the rest shape the skeleton skins is the input
// low-passed once (mesh/low_pass.hpp), the head less; a slider does not redo it; bad values throw.
#include "support/figures.hpp"
#include "support/fixtures.hpp"
#include "support/radial.hpp"

#include <chibi/mesh/low_pass.hpp>
#include <chibi/samples/samples.hpp>
#include <chibi/skeleton/templates.hpp>
#include <chibi/stylize.hpp>

#include <cmath>
#include <limits>

using namespace chibi;

namespace {

// The sample human and a field of bumps of wavelength about 6% of its height over its surface
// (along the vertex normals of the smooth input), 0.4% of its height high.
struct Bumpy {
  samples::Sample<double> smooth, bumpy;
  Positions<double> bumps;
};

Bumpy bumpy_human() {
  Bumpy b;
  b.smooth = samples::human<double>();
  const auto& V = b.smooth.mesh.V;
  const auto& F = b.smooth.mesh.F;
  Positions<double> N = Positions<double>::Zero(V.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Vec3<double> a = V.row(F(f, 0)), c1 = V.row(F(f, 1)), c2 = V.row(F(f, 2));
    const Vec3<double> n = (c1 - a).cross(c2 - a);
    for (int k = 0; k < 3; ++k) N.row(F(f, k)) += n.transpose();
  }
  const double height = V.col(1).maxCoeff() - V.col(1).minCoeff(), w = 2 * M_PI / (0.06 * height);
  b.bumps = Positions<double>::Zero(V.rows(), 3);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const double n = N.row(i).norm();
    if (n > 0)
      b.bumps.row(i) =
          0.004 * height * std::sin(w * V(i, 0)) * std::sin(w * V(i, 1)) * std::sin(w * V(i, 2)) * N.row(i) / n;
  }
  b.bumpy = b.smooth;
  b.bumpy.mesh.V += b.bumps;
  return b;
}

Eigen::Index head_bone(const Skeleton<double>& s) {
  const auto bones = s.bones();
  for (std::size_t b = 0; b < bones.size(); ++b)
    if (s.joints[std::size_t(bones[b].child)].label == BoneLabel::head) return Eigen::Index(b);
  return -1;
}

}  // namespace

TEST_CASE("detail_reduction: the skinned rest shape keeps the predicted part of the bumps, the head more") {
  const auto b = bumpy_human();
  Stylizer<double> st(b.bumpy.mesh, b.bumpy.skeleton);
  const Eigen::VectorXd wH = st.weights().col(head_bone(b.bumpy.skeleton));
  // the input's own proportions: v* is then the rest shape itself (test_stylize: identity)
  StylizeParams<double> p;
  const auto in = measure_proportions(b.bumpy.skeleton);
  p.proportions.head_ratio = in.head_ratio;
  p.proportions.body_leg_ratio = in.body_leg_ratio;
  p.proportions.shoulder_head_ratio = in.shoulder_head_ratio;
  p.biped_ratio_on_mesh = false;
  p.detail_reduction = 0.01;
  // the part of the bumps v* keeps, over the vertices where the head bone's weight is < 0.1 or > 0.9
  auto kept = [&](const Positions<double>& skinned, bool head) {
    double num = 0, den = 0;
    for (Eigen::Index i = 0; i < skinned.rows(); ++i)
      if (head ? wH(i) > 0.9 : wH(i) < 0.1) {
        num += (skinned.row(i) - b.smooth.mesh.V.row(i)).dot(b.bumps.row(i));
        den += b.bumps.row(i).squaredNorm();
      }
    return num / den;
  };
  p.head_detail_reduction = 1;
  const auto r1 = st.run(p);
  p.head_detail_reduction = 0.5;
  const auto r05 = st.run(p);
  p.detail_reduction = 0;
  const auto r0 = st.run(p);
  MESSAGE("kept of the bumps: body ", kept(r1.skinned, false), ", head ", kept(r1.skinned, true),
          " (head like the body), ", kept(r05.skinned, true), " (head at half the length)");
  CHECK(kept(r0.skinned, false) == doctest::Approx(1.0).epsilon(1e-6));
  // sigma = 0.01 diagonal = 0.0114 height; along one axis the bumps' wavelength 0.06 height would
  // keep 1 / (1 + (2 pi 0.0114 / 0.06)^4) = 0.33, the product of three sines has shorter ones on
  // the surface (measured: 0.19 kept on the body and on the head smoothed like it). At half the
  // length, rho = 1/16, (sigma k)^4 drops 16 times: 1 / (1 + 4.3 / 16) = 0.79 at the head bone's
  // weight 1, less toward the neck (measured: 0.52)
  CHECK(kept(r1.skinned, false) < 0.3);
  CHECK(kept(r1.skinned, true) < 0.3);
  CHECK(kept(r05.skinned, true) > 2 * kept(r1.skinned, true));
  CHECK(r05.V.allFinite());
}

TEST_CASE("detail_reduction: v* skins the low-passed input; a slider does not redo it") {
  const auto skel = human_template<double>();
  const auto mesh = chibi_test::tube_figure(skel);
  Stylizer<double> st(mesh, skel);
  StylizeParams<double> p;
  p.proportions.head_ratio = 2.4;
  p.biped_ratio_on_mesh = false;  // deform_skeleton() below is asked the same rho_H
  p.limb_profile_exponent = 0;    // Eq. 4 alone (the limb profiles move v* after it)
  p.detail_reduction = 0.01;
  p.head_detail_reduction = 0.5;
  auto r = st.run(p);
  CHECK(r.report.timings_ms.at("detail") > 0.0);
  // the rest shape: low_pass with sigma = 0.01 diagonal and rho = 1 - (1 - 0.5^4) w_H
  const Eigen::VectorXd rho = Eigen::VectorXd::Ones(mesh.V.rows()) - (1 - 0.0625) * st.weights().col(head_bone(skel));
  const double diag = (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm();
  const auto rest = low_pass(mesh, 0.01 * diag, rho);
  const auto def = deform_skeleton(skel, p.proportions);
  std::vector<double> R, R_end;
  chibi_test::default_radial(skel, def.s_shoulder, R, R_end);
  const auto ref = skin(rest, skel, def.deformed, st.weights(), joint_weights(rest, skel), R, R_end);
  const double size = mesh.V.col(1).maxCoeff() - mesh.V.col(1).minCoeff();
  CHECK((r.skinned - ref).cwiseAbs().maxCoeff() < 1e-10 * size);
  CHECK((rest - mesh.V).cwiseAbs().maxCoeff() > 1e-4 * size);  // the filter did move the tubes
  // a slider (rho_H, delta_BH) keeps the rest shape and the factorization
  p.proportions.head_ratio = 2.8;
  st.run(p, r);
  CHECK(r.report.timings_ms.at("detail") == 0.0);
  CHECK_FALSE(r.report.refactorized);
  // 0 is off: v* skins the input itself
  p.detail_reduction = 0;
  p.proportions.head_ratio = 2.4;
  r = st.run(p);
  const auto ref0 = skin(mesh.V, skel, def.deformed, st.weights(), joint_weights(mesh.V, skel), R, R_end);
  CHECK((r.skinned - ref0).cwiseAbs().maxCoeff() < 1e-10 * size);
}

TEST_CASE("detail_reduction: scaling the character by 1000 scales the result") {
  const auto s = bumpy_human().bumpy;
  auto big = s.mesh;
  big.V *= 1000.0;
  auto big_skel = s.skeleton;
  for (auto& j : big_skel.joints) j.position *= 1000.0;
  StylizeParams<double> p;
  p.proportions.head_ratio = 2.5;
  p.detail_reduction = 0.01;
  p.solver = SolverKind::direct;
  const auto a = Stylizer<double>(s.mesh, s.skeleton).run(p).V;
  const auto b = Stylizer<double>(big, big_skel).run(p).V;
  const double size = a.col(1).maxCoeff() - a.col(1).minCoeff();
  CHECK((b / 1000.0 - a).cwiseAbs().maxCoeff() < 1e-7 * size);
}

TEST_CASE("detail_reduction: values out of range throw chibi::Error") {
  const auto skel = human_template<double>();
  const auto mesh = chibi_test::tube_figure(skel);
  Stylizer<double> st(mesh, skel);
  auto code = [&](double reduction, double head) {
    StylizeParams<double> p;
    p.detail_reduction = reduction;
    p.head_detail_reduction = head;
    try {
      (void)st.run(p);
    } catch (const Error& e) {
      return e.code();
    }
    return ErrorCode::unsupported;  // (no throw)
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(code(-0.01, 0.5) == ErrorCode::invalid_argument);
  CHECK(code(nan, 0.5) == ErrorCode::invalid_argument);
  CHECK(code(0.2, 0.5) == ErrorCode::invalid_argument);
  CHECK(code(0.005, -1) == ErrorCode::invalid_argument);
  CHECK(code(0.005, 1.5) == ErrorCode::invalid_argument);
  CHECK(code(0.005, nan) == ErrorCode::invalid_argument);
  CHECK(code(0.005, 0.0) == ErrorCode::unsupported);  // 0: the head keeps its details
}
