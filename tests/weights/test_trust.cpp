// Tests of the skeleton trust check (chibi/weights/trust.hpp) and of the Stylizer's use of it.
// Deliberate corruptions of the built-in samples' skeletons (the neck joint moved up to the eyes,
// the head joint halfway down the head, the head joint far above it, the arm chains shrunk into
// the chest) must be refused with a finding naming the joint; the samples themselves, both scalars,
// and the shared characters whose embedding is right must be trusted. The shared characters whose
// embedding is wrong today are not asserted on: the embedding is being improved.
#include "support/fixtures.hpp"

#include <chibi/embed/embed.hpp>
#include <chibi/io/io.hpp>
#include <chibi/samples/samples.hpp>
#include <chibi/skeleton/io.hpp>
#include <chibi/stylize.hpp>
#include <chibi/weights/heat.hpp>
#include <chibi/weights/trust.hpp>

#include <functional>
#include <limits>
#include <string>
#include <vector>

using namespace chibi;

namespace {

template <class T>
const samples::Sample<T>& human() {
  static const auto s = samples::human<T>();
  return s;
}

template <class T>
const samples::Sample<T>& quadruped() {
  static const auto s = samples::quadruped<T>();
  return s;
}

template <class T>
SkeletonTrust<T> trust_of(const MeshData<T>& mesh, const Skeleton<T>& skel) {
  return check_skeleton(mesh, skel, heat_weights(mesh, skel).W);
}

template <class T>
Vec3<T>& at(Skeleton<T>& s, const char* name) {
  return s.joints[static_cast<std::size_t>(s.at(name))].position;
}

// The findings' joints, in order.
template <class T>
std::vector<std::string> blamed(const SkeletonTrust<T>& t) {
  std::vector<std::string> j;
  for (const auto& f : t.findings) j.push_back(f.joint);
  return j;
}

template <class T>
void check_finding(const TrustMeasurement<T>& f, TrustCheck check, const std::string& joint) {
  CHECK(f.check == check);
  CHECK(f.joint == joint);
  CHECK(!f.passed());
  CHECK(f.low < f.high);
  CHECK(f.message.find('\n') == std::string::npos);
  CHECK(f.message.rfind("joint '" + joint + "': ", 0) == 0);
  CHECK(f.message.find("--hint " + joint + "=X,Y,Z") != std::string::npos);
  CHECK(f.message.find("--skeleton FILE") != std::string::npos);
  CHECK(f.message.find("--trust-skeleton") != std::string::npos);
}

}  // namespace

TEST_CASE_TEMPLATE("check_skeleton: the built-in samples are trusted, with every ratio measured", T, float, double) {
  for (const auto* s : {&human<T>(), &quadruped<T>()}) {
    const auto t = trust_of(s->mesh, s->skeleton);
    CHECK(t.trusted());
    CHECK(t.findings.empty());
    REQUIRE(t.measurements.size() == 7);  // head ratio, head extent, four limb chains, head area
    CHECK(t.measurements[0].check == TrustCheck::head_ratio);
    CHECK(t.measurements[0].joint == "neck");
    CHECK(t.measurements[0].value == doctest::Approx(measure_proportions(s->skeleton).head_ratio));
    CHECK(t.measurements[1].check == TrustCheck::head_extent);
    for (std::size_t k = 2; k < 6; ++k) CHECK(t.measurements[k].check == TrustCheck::limb_extent);
    CHECK(t.measurements[6].check == TrustCheck::head_area);
    CHECK(t.measurements[6].value > T(0.05));  // the samples' heads: about a tenth of the surface
    for (const auto& m : t.measurements) {
      CHECK(m.passed());
      CHECK(m.message.empty());
      // comfortably inside the range, not at its edge
      if (m.check != TrustCheck::head_area) CHECK(m.value < T(0.8) * m.high);
    }
  }
  const auto t = trust_of(human<T>().mesh, human<T>().skeleton);
  CHECK(t.measurements[2].joint == "wrist_l");
  CHECK(t.measurements[5].joint == "ankle_r");
}

TEST_CASE_TEMPLATE("check_skeleton: the human's neck joint moved up to the eyes is refused, naming the neck", T, float,
                   double) {
  auto skel = human<T>().skeleton;
  at(skel, "neck") += T(0.55) * (at(skel, "head") - at(skel, "neck"));
  const auto t = trust_of(human<T>().mesh, skel);
  CHECK(!t.trusted());
  REQUIRE(!t.findings.empty());
  check_finding(t.findings[0], TrustCheck::head_ratio, "neck");
  CHECK(t.findings[0].value > T(10));
  CHECK(t.findings[0].message.find("rho_H") != std::string::npos);
  CHECK(t.findings[0].message.find("biped") != std::string::npos);
}

TEST_CASE("check_skeleton: the quadruped's neck joint moved up the snout is refused, naming the neck") {
  auto skel = quadruped<double>().skeleton;
  at(skel, "neck") += 0.7 * (at(skel, "head") - at(skel, "neck"));
  const auto t = trust_of(quadruped<double>().mesh, skel);
  for (const auto& j : blamed(t)) CHECK(j == "neck");
  check_finding(t.findings[0], TrustCheck::head_ratio, "neck");
  CHECK(t.findings[0].message.find("quadruped") != std::string::npos);
  CHECK(t.findings[0].high == doctest::Approx(15));
}

TEST_CASE("check_skeleton: a head bone covering only the top of the head is refused by the head region's extent") {
  auto skel = human<double>().skeleton;
  // the head joint pulled down to 40% of the head: the head bone still dominates the whole head
  at(skel, "head") = at(skel, "neck") + 0.4 * (at(skel, "head") - at(skel, "neck"));
  const auto t = trust_of(human<double>().mesh, skel);
  REQUIRE(t.findings.size() == 2);
  check_finding(t.findings[0], TrustCheck::head_ratio, "neck");
  check_finding(t.findings[1], TrustCheck::head_extent, "neck");
  CHECK(t.findings[1].value > 2.25);
  // with a looser rho_H bound only the extent is left
  TrustBounds<double> loose;
  loose.biped_head_ratio = 100;
  const auto t2 = check_skeleton(human<double>().mesh, skel, heat_weights(human<double>().mesh, skel).W, loose);
  REQUIRE(t2.findings.size() == 1);
  check_finding(t2.findings[0], TrustCheck::head_extent, "neck");
}

TEST_CASE("check_skeleton: a head joint far beyond the head is refused, naming the head joint") {
  auto skel = human<double>().skeleton;
  at(skel, "head") = at(skel, "neck") + 3.0 * (at(skel, "head") - at(skel, "neck"));
  const auto t = trust_of(human<double>().mesh, skel);
  REQUIRE(t.findings.size() == 1);
  check_finding(t.findings[0], TrustCheck::head_extent, "head");
  CHECK(t.findings[0].value < 0.5);
  CHECK(t.findings[0].message.find("beyond the head") != std::string::npos);
}

TEST_CASE_TEMPLATE("check_skeleton: arm chains shrunk into the chest are refused, naming each wrist", T, float,
                   double) {
  auto skel = human<T>().skeleton;
  const Vec3<T> chest = at(skel, "chest");
  for (const char* j : {"shoulder_l", "elbow_l", "wrist_l", "shoulder_r", "elbow_r", "wrist_r"})
    at(skel, j) = chest + T(0.3) * (at(skel, j) - chest);
  const auto t = trust_of(human<T>().mesh, skel);
  CHECK(blamed(t) == std::vector<std::string>{"wrist_l", "wrist_r"});
  REQUIRE(t.findings.size() == 2);
  check_finding(t.findings[0], TrustCheck::limb_extent, "wrist_l");
  CHECK(t.findings[0].value > T(2.5));
  CHECK(t.findings[0].message.find("arm chain shoulder_l -> wrist_l") != std::string::npos);
  CHECK(t.findings[0].message.find("inside the body") != std::string::npos);
}

TEST_CASE("check_skeleton: a leg chain that dominates no vertex is refused") {
  const auto& s = human<double>();
  auto W = heat_weights(s.mesh, s.skeleton).W;
  // move every vertex of the left leg's bones onto the pelvis bone (hip_l, column of joint hip_l)
  const auto bones = s.skeleton.bones();
  Eigen::Index hip = -1;
  std::vector<Eigen::Index> leg;
  for (std::size_t b = 0; b < bones.size(); ++b) {
    const auto& name = s.skeleton.joints[static_cast<std::size_t>(bones[b].child)].name;
    if (name == "hip_l") hip = static_cast<Eigen::Index>(b);
    if (name == "knee_l" || name == "ankle_l") leg.push_back(static_cast<Eigen::Index>(b));
  }
  REQUIRE(hip >= 0);
  for (const auto b : leg) {
    W.col(hip) += W.col(b);
    W.col(b).setZero();
  }
  const auto t = check_skeleton(s.mesh, s.skeleton, W);
  REQUIRE(t.findings.size() == 1);
  check_finding(t.findings[0], TrustCheck::limb_extent, "ankle_l");
  CHECK(t.findings[0].value == 0.0);
  CHECK(t.findings[0].message.find("reach only 0 times") != std::string::npos);
}

TEST_CASE("check_skeleton: a user's skeleton from a file goes through the same check, in the Stylizer too") {
  const auto& s = human<double>();
  auto skel = s.skeleton;
  at(skel, "neck") += 0.55 * (at(skel, "head") - at(skel, "neck"));
  const auto from_file = io::read_skeleton_string<double>(io::write_skeleton_string(skel), "user.skel");
  Stylizer<double> st(s.mesh, from_file);
  CHECK(!st.trust().trusted());
  CHECK(blamed(st.trust()) == blamed(trust_of(s.mesh, skel)));
  // the Stylizer reports and runs anyway: the caller decides
  StylizeParams<double> p;
  const auto r = st.run(p);
  CHECK(r.V.allFinite());
  CHECK(!r.report.trust.trusted());
  CHECK(r.report.trust.findings.size() == st.trust().findings.size());
  bool warned = false;
  for (const auto& w : r.report.warnings)
    warned = warned || w == "untrusted skeleton: " + st.trust().findings[0].message;
  CHECK(warned);
  // the untouched sample: trusted, and no such warning
  Stylizer<double> good(s.mesh, s.skeleton);
  CHECK(good.trust().trusted());
  const auto r2 = good.run(p);
  CHECK(r2.report.trust.trusted());
  CHECK(r2.report.trust.measurements.size() == 7);
  for (const auto& w : r2.report.warnings) CHECK(w.find("untrusted skeleton") == std::string::npos);
  // the caller's own weights go through it as well
  Stylizer<double> mine(s.mesh, from_file, heat_weights(s.mesh, from_file).W);
  CHECK(!mine.trust().trusted());
}

TEST_CASE("check_skeleton: invalid input is refused with chibi::InvalidInput") {
  const auto& s = human<double>();
  const auto W = heat_weights(s.mesh, s.skeleton).W;
  const VertexBoneMatrix<double> short_w = W.topRows(10);
  CHECK(chibi_test::message_of([&] { check_skeleton(s.mesh, s.skeleton, short_w); }) ==
        "chibi::check_skeleton: the weights are 10 by 16 but the mesh has " + std::to_string(s.mesh.V.rows()) +
            " vertices and the skeleton 16 bones");
  auto nan_w = W;
  nan_w(3, 2) = std::numeric_limits<double>::quiet_NaN();
  CHECK(chibi_test::message_of([&] { check_skeleton(s.mesh, s.skeleton, nan_w); }) ==
        "chibi::check_skeleton: the weights have a non-finite entry");
  MeshData<double> empty;
  CHECK(chibi_test::message_of([&] { check_skeleton(empty, s.skeleton, VertexBoneMatrix<double>(0, 16)); }) ==
        "chibi::check_skeleton: the mesh has no vertices");
  auto bad_mesh = s.mesh;
  bad_mesh.V(0, 1) = std::numeric_limits<double>::infinity();
  CHECK(chibi_test::message_of([&] { check_skeleton(bad_mesh, s.skeleton, W); }) ==
        "chibi::check_skeleton: the mesh has a non-finite coordinate");
  auto bad_skel = s.skeleton;
  bad_skel.joints[4].position = bad_skel.joints[3].position;  // the head bone of zero length
  try {
    check_skeleton(s.mesh, bad_skel, W);
    CHECK(false);
  } catch (const InvalidInput& e) {
    CHECK(e.code() == ErrorCode::invalid_skeleton);
    CHECK(std::string(e.what()).find("zero length") != std::string::npos);
  }
}

TEST_CASE("check_skeleton: the shared characters whose embedding is right are trusted") {
  struct Right {
    const char* file;
    TemplateKind kind;
  };
  // heads.json: every one of them is +y up; the embedding is known right on these (README "Skeleton trust")
  const Right right[] = {{"decimated-knight.off", TemplateKind::human}, {"homer.obj", TemplateKind::human},
                         {"elephant.obj", TemplateKind::human},         {"cheburashka.obj", TemplateKind::human},
                         {"cow.obj", TemplateKind::quadruped},          {"spot.obj", TemplateKind::quadruped}};
  for (const auto& c : right) {
    const std::string name = c.file;
    CAPTURE(name);
    CHIBI_REQUIRE_MESH(path, name);
    const auto f = io::read_mesh(path);
    const MeshData<double> mesh{f.V, f.F};
    const auto skel = embed(mesh, c.kind).skeleton;
    const auto t = trust_of(mesh, skel);
    for (const auto& m : t.findings) MESSAGE(name << ": " << m.message);
    CHECK(t.trusted());
  }
  CHIBI_REQUIRE_MESH(obj, "elephant.obj");
  CHIBI_REQUIRE_MESH(tgf, "elephant.tgf");
  const auto f = io::read_mesh(obj);
  const MeshData<double> mesh{f.V, f.F};
  const auto t = trust_of(mesh, io::read_skeleton<double>(tgf, TemplateKind::human));
  CHECK(t.trusted());  // a user's skeleton with toes: legs of three bones
}

TEST_CASE("check_skeleton: a neck joint high in the head leaves the head bone a sliver of the surface: refused") {
  // the neck at 85% of the way to the head joint: the head bone dominates the top of the skull
  // only (under 2% of the surface), the neck bone the rest of the head
  const auto& s = human<double>();
  auto skel = s.skeleton;
  at(skel, "neck") += 0.85 * (at(skel, "head") - at(skel, "neck"));
  const auto t = trust_of(s.mesh, skel);
  bool area = false;
  for (const auto& f : t.findings)
    if (f.check == TrustCheck::head_area) {
      area = true;
      CHECK(f.joint == "neck");
      CHECK(f.value < 0.02);
      CHECK(f.message.find("% of the surface") != std::string::npos);
    }
  CHECK(area);
  // the untouched sample's head bone dominates several times the bound
  const auto good = trust_of(s.mesh, s.skeleton);
  CHECK(good.measurements.back().value > 3 * good.measurements.back().low);
}
