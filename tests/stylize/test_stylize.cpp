// The whole method (Eq. 1-13) through the staged and the one-call API.
#include "support/figures.hpp"
#include "support/fixtures.hpp"
#include "support/measure.hpp"
#include "support/radial.hpp"
#include "support/terms.hpp"

#include <chibi/mesh/eigen.hpp>
#include <chibi/mesh/low_pass.hpp>
#include <chibi/mesh/subdivide.hpp>
#include <chibi/skeleton/templates.hpp>
#include <chibi/samples/samples.hpp>
#include <chibi/stylize.hpp>

#include <cmath>
#include <limits>

using namespace chibi;
using chibi_test::flipped_fraction;
using chibi_test::PullVertex;
using chibi_test::tube_figure;

namespace {
template <class T>
T extent_y(const Positions<T>& V) {
  return V.col(1).maxCoeff() - V.col(1).minCoeff();
}
}  // namespace

TEST_CASE_TEMPLATE("identity parameters with only E_p give back the mesh", T, float, double) {
  const auto skel = human_template<T>();
  const auto mesh = tube_figure(skel);
  Stylizer<T> st(mesh, skel);
  // weights: partition of unity on every vertex (several components here)
  CHECK((st.weights().rowwise().sum().array() - T(1)).abs().maxCoeff() < T(1e-4));
  StylizeParams<T> p;
  // the input's three proportions (the default delta_BH is not the input's: README decisions)
  const auto in = measure_proportions(skel);
  p.proportions.head_ratio = in.head_ratio;
  p.proportions.body_leg_ratio = in.body_leg_ratio;
  p.proportions.shoulder_head_ratio = in.shoulder_head_ratio;
  p.biped_ratio_on_mesh = false;  // the input's rho_H is the skeleton's (Eq. 1 as printed)
  p.weights = {T(1), T(0), T(0), T(0), T(0)};
  p.detail_reduction = 0;  // the input's details (the detail_reduction tests below: the low-passed rest shape)
  const auto r = st.run(p);
  const double tol = std::is_same_v<T, double> ? 1e-9 : 1e-4;
  CHECK((r.V - mesh.V).cwiseAbs().maxCoeff() < tol);
  CHECK((r.skinned - mesh.V).cwiseAbs().maxCoeff() < tol);
}

TEST_CASE_TEMPLATE("head ratio 2.5: the head keeps its size, the body shrinks, the feet stay down", T, float, double) {
  const auto skel = human_template<T>();
  const auto mesh = tube_figure(skel);
  Stylizer<T> st(mesh, skel);
  StylizeParams<T> p;
  p.proportions.head_ratio = T(2.5);
  const auto r = st.run(p);
  REQUIRE(r.V.allFinite());
  CHECK(r.V.rows() == mesh.V.rows());
  CHECK(double(r.report.achieved.head_ratio) == doctest::Approx(2.5).epsilon(1e-4));
  // vertices dominated by the head bone: their extent stays (within 10%)
  const auto bones = skel.bones();
  Eigen::Index hb = 0;
  for (std::size_t b = 0; b < bones.size(); ++b)
    if (skel.joints[std::size_t(bones[b].child)].label == BoneLabel::head) hb = Eigen::Index(b);
  std::vector<int> head;
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
    if (st.weights()(i, hb) > T(0.5) && mesh.V(i, 1) > T(0.9)) head.push_back(int(i));
  REQUIRE(head.size() > 20);
  auto ext = [&](const Positions<T>& V) {
    Vec3<T> lo = V.row(head[0]).transpose(), hi = lo;
    for (int i : head) {
      lo = lo.cwiseMin(V.row(i).transpose());
      hi = hi.cwiseMax(V.row(i).transpose());
    }
    return (hi - lo).norm();
  };
  CHECK(double(ext(r.V) / ext(mesh.V)) == doctest::Approx(1.0).epsilon(0.1));
  // total height: head part kept, the rest scaled; the skeleton predicts the new height
  const T h0 = extent_y(mesh.V), h1 = extent_y(r.V);
  CHECK(h1 < T(0.75) * h0);
  // feet on the ground
  CHECK(double(r.V.col(1).minCoeff()) == doctest::Approx(double(mesh.V.col(1).minCoeff())).epsilon(0.02));
  CHECK(flipped_fraction(mesh, r.V) < 0.01);
}

TEST_CASE("a slider re-solve re-uses the factorization and equals a fresh solve") {
  const auto skel = human_template<double>();
  const auto mesh = tube_figure(skel);
  Stylizer<double> st(mesh, skel);
  StylizeParams<double> p;
  p.solver = SolverKind::direct;
  p.proportions.head_ratio = 3;
  const auto r1 = st.run(p);
  CHECK(r1.report.refactorized);
  p.proportions.head_ratio = 2;
  p.proportions.shoulder_head_ratio = 0.8;
  p.head_radius = 0.05;
  const auto r2 = st.run(p);
  CHECK(!r2.report.refactorized);
  Stylizer<double> fresh(mesh, skel);
  const auto r3 = fresh.run(p);
  CHECK((r2.V - r3.V).cwiseAbs().maxCoeff() < 1e-9);
  // the same with the (default) iterative solver, warm-started: equal within its tolerance
  StylizeParams<double> q = p;
  q.solver = SolverKind::iterative;
  Stylizer<double> it(mesh, skel);
  q.proportions.head_ratio = 3;
  it.run(q);
  q.proportions.head_ratio = 2;
  const auto r4 = it.run(q);
  CHECK(!r4.report.refactorized);
  INFO("passes " << r4.report.passes << " / " << r3.report.passes << ", mesh ratio " << r4.report.mesh_head_ratio
                 << " / " << r3.report.mesh_head_ratio << ", chain " << r4.report.achieved.head_ratio << " / "
                 << r3.report.achieved.head_ratio);
  CHECK((r4.V - r3.V).cwiseAbs().maxCoeff() < 1e-5 * extent_y(mesh.V));
  // solved tighter, the kept corrections (IterativeOptions::recycle) must not leave an error
  // the residual hardly sees (weakly held parts): keeping near-copies, normalized, gave 2.5e-3
  Stylizer<double> tight(mesh, skel);
  tight.system().iterative.tolerance = 1e-8;
  tight.system().iterative.recycle = 4;
  StylizeResult<double> r5;
  // (corrections are kept from the third solve on; near-copies come from near-equal values)
  for (double rh : {3.0, 2.5, 2.0, 2.0 + 1e-6, 2.0 + 2e-6, 3.0, 2.0}) {
    q.proportions.head_ratio = rh;
    tight.run(q, r5);
  }
  CHECK(r5.report.iterations > 0);
  CHECK((r5.V - r3.V).cwiseAbs().maxCoeff() < 1e-7 * extent_y(mesh.V));
  // a weight change does re-factorize
  p.weights.smoothing = 5;
  CHECK(st.run(p).report.refactorized);
}

TEST_CASE("the iterative path agrees with the direct solve within 1e-4 of the model size") {
  const auto skel = human_template<double>();
  const auto mesh = tube_figure(skel);
  StylizeParams<double> p;
  p.proportions.head_ratio = 2.5;
  Stylizer<double> a(mesh, skel), b(mesh, skel);
  p.solver = SolverKind::direct;
  const auto ra = a.run(p);
  p.solver = SolverKind::iterative;
  const auto rb = b.run(p);
  const double size = extent_y(mesh.V);
  CHECK((ra.V - rb.V).cwiseAbs().maxCoeff() < 1e-4 * size);
}

TEST_CASE("the Stylizer's v* is Eq. 4 as skin() computes it, with and without a stretched set") {
  const auto skel = human_template<double>();
  const auto mesh = tube_figure(skel);
  Stylizer<double> st(mesh, skel);
  StylizeParams<double> p;
  p.proportions.head_ratio = 2.4;
  p.proportions.shoulder_head_ratio = 0.7;
  p.biped_ratio_on_mesh = false;  // deform_skeleton() below is asked the same rho_H
  p.limb_profile_exponent = 0;    // Eq. 4 alone (the limb profiles move v* after it)
  p.detail_reduction = 0;         // v* of the input itself (the detail_reduction tests below: of the low-passed input)
  std::vector<int> marked;
  for (int i = 0; i < int(mesh.V.rows()); i += 7) marked.push_back(i);
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) p.stretch.push_back(Emphasis<double>{marked, 1.8});
    const auto r = st.run(p);
    auto E = joint_weights(mesh.V, skel);
    for (const auto& em : p.stretch) apply_stretch_emphasis(E, mesh.V, skel, st.weights(), em);
    const auto def = deform_skeleton(skel, p.proportions);
    std::vector<double> R, R_end;  // R_j (support/radial.hpp)
    chibi_test::default_radial(skel, def.s_shoulder, R, R_end);
    const auto ref = skin(mesh.V, skel, def.deformed, st.weights(), E, R, R_end);
    CHECK((r.skinned - ref).cwiseAbs().maxCoeff() < 1e-10 * extent_y(mesh.V));
  }
}

TEST_CASE("limb profiles: a shortened limb's ripples are squashed by s_len / s_rad, its taper kept") {
  // a tube figure whose shins ripple (4 waves of 15% of the radius) and taper (1 -> 0.7)
  const auto skel = human_template<double>();
  MeshData<double> mesh;
  mesh.V.resize(0, 3);
  mesh.F.resize(0, 3);
  const auto bones = skel.bones();
  std::vector<std::pair<Eigen::Index, Eigen::Index>> shin;  // vertex ranges of the two shins
  for (std::size_t b = 0; b < bones.size(); ++b) {
    const auto& c = skel.joints[std::size_t(bones[b].child)];
    const bool is_shin = c.name == "ankle_l" || c.name == "ankle_r";
    const Eigen::Index first = mesh.V.rows();
    std::function<double(double)> profile;
    if (is_shin) profile = [](double u) { return (1 - 0.3 * u) * (1 + 0.15 * std::sin(8 * M_PI * u)); };
    chibi_test::add_tube<double>(mesh, skel.joints[std::size_t(bones[b].parent)].position, c.position,
                                 c.label == BoneLabel::head ? 0.075 : 0.03, 32, 12, profile);
    if (is_shin) shin.push_back({first, first + 33 * 12});
  }
  Stylizer<double> st(mesh, skel);
  StylizeParams<double> p;
  p.proportions.head_ratio = 2.5;
  // per shin vertex in the bone's middle (u in [0.2, 0.8]): the distance to the deformed bone and
  // its parameter; the RMS residual about the least-squares line and the line's slope
  struct Fit {
    double rms, slope, mean;
  };
  auto fit = [&](const Positions<double>& V, const Skeleton<double>& S, std::pair<Eigen::Index, Eigen::Index> range,
                 const char* ankle) {
    const int j = S.find(ankle);
    const Vec3<double> a = S.joints[std::size_t(S.joints[std::size_t(j)].parent)].position,
                       d = S.joints[std::size_t(j)].position - a;
    std::vector<double> ts, rs;
    for (Eigen::Index i = range.first; i < range.second; ++i) {
      const Vec3<double> v = V.row(i).transpose();
      const double t = (v - a).dot(d) / d.squaredNorm();
      if (t < 0.2 || t > 0.8) continue;
      ts.push_back(t);
      rs.push_back((v - a - t * d).norm());
    }
    const double n = double(ts.size());
    double st_ = 0, sr = 0, stt = 0, str = 0;
    for (std::size_t k = 0; k < ts.size(); ++k) {
      st_ += ts[k], sr += rs[k], stt += ts[k] * ts[k], str += ts[k] * rs[k];
    }
    const double slope = (n * str - st_ * sr) / (n * stt - st_ * st_), icpt = (sr - slope * st_) / n;
    double e = 0;
    for (std::size_t k = 0; k < ts.size(); ++k) e += std::pow(rs[k] - icpt - slope * ts[k], 2);
    return Fit{std::sqrt(e / n), slope, sr / n};
  };
  p.limb_profile_exponent = 0;
  const auto off = st.run(p);
  p.limb_profile_exponent = 1;
  const auto on = st.run(p);
  int b_shin = -1, b_shoulder = -1;
  for (std::size_t b = 0; b < bones.size(); ++b) {
    const auto& n = skel.joints[std::size_t(bones[b].child)].name;
    if (n == "ankle_l") b_shin = int(b);
    if (n == "shoulder_l") b_shoulder = int(b);
  }
  REQUIRE(b_shin >= 0);
  REQUIRE(b_shoulder >= 0);
  // k = s_len / s_rad, s_rad = s_S^(1/2) (limb_radial_exponent), s_S the shoulder bones' factor
  const double k_shin = on.bone_scale[std::size_t(b_shin)] / std::sqrt(on.bone_scale[std::size_t(b_shoulder)]);
  CHECK(k_shin < 0.7);
  for (int side = 0; side < 2; ++side) {
    const char* ankle = side == 0 ? "ankle_l" : "ankle_r";
    const Fit f_off = fit(off.skinned, off.deformed_skeleton, shin[std::size_t(side)], ankle),
              f_on = fit(on.skinned, on.deformed_skeleton, shin[std::size_t(side)], ankle);
    CAPTURE(side);
    CHECK(f_off.rms > 0.05 * f_off.mean);  // the ripples are there without the profiles
    // squashed by k = s_len / s_rad: slopes kept (the shin is shortened far more than thinned)
    CHECK(f_on.rms / f_off.rms == doctest::Approx(k_shin).epsilon(0.15));
    CHECK(f_on.slope == doctest::Approx(f_off.slope).epsilon(0.1));  // the taper is kept
    CHECK(f_on.mean == doctest::Approx(f_off.mean).epsilon(0.05));
    // and on the output
    const Fit o_off = fit(off.V, off.deformed_skeleton, shin[std::size_t(side)], ankle),
              o_on = fit(on.V, on.deformed_skeleton, shin[std::size_t(side)], ankle);
    CHECK(o_on.rms < 0.7 * o_off.rms);
  }
  p.limb_profile_exponent = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(st.run(p), InvalidInput);
}

TEST_CASE("a slider's run into a kept result gives what a fresh result gets") {
  const auto skel = human_template<double>();
  const auto mesh = tube_figure(skel);
  Stylizer<double> a(mesh, skel), b(mesh, skel);
  StylizeParams<double> p;
  StylizeResult<double> out;
  for (double rh : {2.5, 3.0, 2.2}) {
    p.proportions.head_ratio = rh;
    a.run(p, out);
    const auto fresh = b.run(p);
    CHECK(out.V == fresh.V);  // same history, same warm starts: bit for bit
    CHECK(out.skinned == fresh.skinned);
    CHECK(out.report.achieved.head_ratio == doctest::Approx(fresh.report.achieved.head_ratio));
    CHECK(out.report.warnings == fresh.report.warnings);
  }
}

TEST_CASE("one call, user weights, and parameter errors") {
  const auto skel = human_template<double>();
  const auto mesh = tube_figure(skel);
  StylizeParams<double> p;
  p.proportions.head_ratio = 3;
  const auto r = stylize(eigen_mesh(mesh.V, mesh.F), skel, p);
  CHECK(r.V.rows() == mesh.V.rows());
  CHECK(r.report.timings_ms.count("solve") == 1);
  Stylizer<double> st(mesh, skel);
  Stylizer<double> user(mesh, skel, st.weights());
  CHECK((user.run(p).V - st.run(p).V).cwiseAbs().maxCoeff() < 1e-12);
  Eigen::MatrixXd bad = st.weights();
  bad(3, 0) += 0.5;
  CHECK_THROWS_AS(Stylizer<double>(mesh, skel, bad), InvalidInput);
  p.importance = Eigen::VectorXd::Ones(3);
  CHECK_THROWS_WITH(st.run(p), doctest::Contains("importance has 3 values"));
  p.importance.resize(0);
  p.head_radius = -1.0;
  CHECK_THROWS_WITH(st.run(p), doctest::Contains("head radius r_H must be a number > 0"));
  p.head_radius.reset();
  p.enlarge.push_back(Emphasis<double>{{int(mesh.V.rows())}, 0.5});
  CHECK_THROWS_WITH(st.run(p), doctest::Contains("enlarge set marks vertex"));
  MeshData<double> empty;
  CHECK_THROWS_WITH(Stylizer<double>(empty, skel), doctest::Contains("the mesh is empty"));
  auto nanmesh = mesh;
  nanmesh.V(5, 1) = std::nan("");
  CHECK_THROWS_WITH(Stylizer<double>(nanmesh, skel), doctest::Contains("vertex 5 has a non-finite coordinate"));
}

TEST_CASE("emphasis: stretching a marked region lengthens it; enlarging pushes it away from the bone") {
  const auto skel = human_template<double>();
  const auto mesh = tube_figure(skel);
  Stylizer<double> st(mesh, skel);
  StylizeParams<double> p;
  p.proportions.head_ratio = 2.5;
  const auto base = st.run(p);
  // mark the vertices of the left forearm tube (between elbow_l and wrist_l)
  const auto e = skel.joints[std::size_t(skel.at("elbow_l"))].position,
             w = skel.joints[std::size_t(skel.at("wrist_l"))].position;
  std::vector<int> marked;
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    const Eigen::Vector3d v = mesh.V.row(i).transpose();
    if (v.x() > e.x() + 0.05 && v.x() < w.x() - 0.05 && std::abs(v.y() - e.y()) < 0.05) marked.push_back(int(i));
  }
  REQUIRE(marked.size() > 10);
  auto span_x = [&](const Positions<double>& V) {
    double lo = 1e9, hi = -1e9;
    for (int i : marked) {
      lo = std::min(lo, V(i, 0));
      hi = std::max(hi, V(i, 0));
    }
    return hi - lo;
  };
  p.stretch.push_back(Emphasis<double>{marked, 2.0});
  const auto st1 = st.run(p);
  CHECK(!st1.report.refactorized);  // stretch changes targets only
  // Eq. 10 with S = 2 predicts (m + mS) / (l + mS) / (m / l) = 1.43 for this region (m = 0.12, l = 0.22)
  CHECK(span_x(st1.V) > 1.25 * span_x(base.V));
  p.stretch.clear();
  p.enlarge.push_back(Emphasis<double>{marked, 2.0});
  const auto en = st.run(p);
  auto radius = [&](const Positions<double>& V, const Skeleton<double>& d) {
    const auto a = d.joints[std::size_t(d.at("elbow_l"))].position, b = d.joints[std::size_t(d.at("wrist_l"))].position;
    double s = 0;
    for (int i : marked)
      s += std::sqrt(geometry::closest_point_on_segment<double>(V.row(i).transpose(), a, b).squared_distance);
    return s / double(marked.size());
  };
  CHECK(radius(en.V, en.deformed_skeleton) > 1.2 * radius(base.V, base.deformed_skeleton));
}

TEST_CASE("a user's term: its handle and StylizeParams::term_weights set its weight like a built-in's") {
  const auto skel = human_template<double>();
  const auto mesh = tube_figure(skel);
  Stylizer<double> st(mesh, skel);
  StylizeParams<double> p;
  p.biped_ratio_on_mesh = false;  // one pass per run: the runs compare within the CG tolerance
  const auto base = st.run(p);
  const Vec3<double> far = base.V.row(0).transpose() + Vec3<double>(0, 0, 1.0);
  const auto h = st.add_term("pull", 0.0, std::make_shared<PullVertex>(0, far));
  CHECK(h.name() == "pull");
  CHECK(st.energy().term("pull").weight() == 0.0);
  CHECK(st.energy().term("E_s").weight() == 10.0);  // the built-ins are terms like any other
  const auto off = st.run(p);
  CHECK((off.V - base.V).cwiseAbs().maxCoeff() < 1e-5 * extent_y(mesh.V));  // weight 0: no effect (within CG tolerance)
  h.set_weight(1e4);
  const auto on = st.run(p);
  CHECK((on.V.row(0).transpose() - far).norm() < 0.05);  // pulled to its target
  CHECK(on.report.refactorized);
  p.term_weights["pull"] = 0.0;
  const auto again = st.run(p);
  CHECK(h.weight() == 0.0);
  CHECK((again.V - base.V).cwiseAbs().maxCoeff() < 1e-5 * extent_y(mesh.V));
  p.term_weights["E_p"] = 2.0;  // a built-in by name works too, and wins over p.weights
  st.run(p);
  CHECK(st.energy().term("E_p").weight() == 2.0);
  p.term_weights = {{"no_such_term", 1.0}};
  CHECK_THROWS_WITH_AS(st.run(p), doctest::Contains("no_such_term"), InvalidInput);
  CHECK_THROWS_AS(st.add_term("pull", 1.0, std::make_shared<PullVertex>(1, far)), InvalidInput);  // name taken
}

TEST_CASE("E_s does not depend on the resolution: a mesh and its subdivision give the same shape") {
  const auto skel = human_template<double>();
  const auto mesh = tube_figure(skel);
  const auto fine = subdivide_midpoint(mesh);
  auto deviation = [&](double detail_size) {
    StylizeParams<double> p;
    p.proportions.head_ratio = 2.5;
    p.detail_size = detail_size;
    p.solver = SolverKind::direct;
    // E_s alone: rho_H on the skeleton (counted on the mesh, it follows the heat weights' head
    // region, which on these overlapping tubes moves with the resolution; chibi-quality's res
    // column measures that on the real characters)
    p.biped_ratio_on_mesh = false;
    const auto a = Stylizer<double>(mesh, skel).run(p).V;
    const auto b = Stylizer<double>(fine, skel).run(p).V;
    double mean = 0;
    for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) mean += (a.row(i) - b.row(i)).norm();
    return mean / double(mesh.V.rows()) / extent_y(a);
  };
  const double scaled = deviation(0.005), plain = deviation(0.0);  // 0: the paper's Eq. 9 as printed
  MESSAGE("1x vs 4x faces, mean deviation / height: detail_size 0.005 " << scaled << ", plain Eq. 9 " << plain);
  CHECK(scaled < 0.005);
  CHECK(scaled < 0.5 * plain);
}

TEST_CASE("the report measures the output mesh's head ratio, and warns when the mesh does not follow the skeleton") {
  const auto skel = human_template<double>();
  const auto mesh = tube_figure(skel);
  Stylizer<double> st(mesh, skel);
  StylizeParams<double> p;
  p.proportions.head_ratio = 3.0;
  const auto r = st.run(p);
  // an independent measure: extent along y over the extent of the vertices nearest the head bone
  CHECK(r.report.mesh_input_head_ratio > 1.0);
  CHECK(r.report.mesh_head_ratio < r.report.mesh_input_head_ratio);  // the head grew relative to the body
  CHECK(r.report.mesh_head_ratio == doctest::Approx(r.report.achieved.head_ratio).epsilon(0.25));
  // a mesh that cannot follow: a huge position weight pins every vertex where it was
  StylizeParams<double> pinned = p;
  pinned.weights.position = 1;
  pinned.weights.smoothing = 1e6;  // smoothing dominates: the output is a blob, not the skeleton's proportions
  const auto w = st.run(pinned);
  bool warned = false;
  for (const auto& s : w.report.warnings) warned = warned || s.find("did not follow the skeleton") != std::string::npos;
  CHECK(warned ==
        (std::abs(w.report.mesh_head_ratio - w.report.achieved.head_ratio) > 0.1 * w.report.achieved.head_ratio));
}

// ---- Fewer details (StylizeParams::detail_reduction): the rest shape the skeleton skins is the input
// low-passed once (mesh/low_pass.hpp), the head less; a slider does not redo it; bad values throw.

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
