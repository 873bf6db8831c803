// Skeleton type, templates, files (chibi format, TGF mapping) and the proportions of Eq. 1-2.
#include "support/fixtures.hpp"

#include <chibi/skeleton/io.hpp>
#include <chibi/skeleton/proportions.hpp>
#include <chibi/skeleton/templates.hpp>

#include <random>

using namespace chibi;

namespace {
// Independent measurement of Eq. 1 straight from the bone lengths, without the library's helpers.
template <class T>
struct Measured {
  double rho_h, rho_bf, delta;
  double head, body, leg, shoulder;  // set lengths (a leg: the feet bones over the number of legs)
};

template <class T>
Measured<T> measure(const Skeleton<T>& s) {
  double head = 0, neck = 0, body = 0, shoulder = 0, feet = 0;
  int legs = 0;
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    const auto& jt = s.joints[j];
    if (jt.parent < 0) continue;
    const double L = double((jt.position - s.joints[std::size_t(jt.parent)].position).norm());
    switch (jt.label) {
      case BoneLabel::head:
        head += L;
        break;
      case BoneLabel::neck:
        neck += L;
        break;
      case BoneLabel::body:
        body += L;
        break;
      case BoneLabel::shoulder:
        shoulder += L;
        break;
      case BoneLabel::feet: {
        feet += L;
        const auto& p = s.joints[std::size_t(jt.parent)];
        if (p.parent < 0 || p.label != BoneLabel::feet) ++legs;
        break;
      }
      default:
        break;
    }
  }
  const double lf = feet / legs;
  return {(head + neck + body + lf) / head, body / lf, shoulder / head, head, body, lf, shoulder};
}

// A random variant of a template: every joint moved by up to `jitter` (relative), mirror pairs kept symmetric.
template <class T>
Skeleton<T> random_variant(TemplateKind kind, std::mt19937& rng, double jitter) {
  auto s = make_template<T>(kind);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  std::vector<Vec3<T>> delta(s.joints.size());
  for (auto& d : delta) d = Vec3<T>(T(u(rng)), T(u(rng)), T(u(rng)));
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    const auto& n = s.joints[j].name;
    if (s.joints[j].side == Side::right) {
      const int l = s.find(n.substr(0, n.size() - 2) + "_l");
      delta[j] = delta[std::size_t(l)];
      delta[j](0) = -delta[j](0);
    } else if (s.joints[j].side == Side::center) {
      delta[j](0) = 0;
    }
  }
  for (std::size_t j = 0; j < s.joints.size(); ++j) s.joints[j].position += delta[j];
  return s;
}
}  // namespace

TEST_CASE_TEMPLATE("templates are valid trees with the documented joints", T, float, double) {
  auto h = human_template<T>();
  h.validate();
  CHECK(h.joint_count() == 17);
  CHECK(leg_count(h) == 2);
  CHECK(h.joints[std::size_t(h.at("shoulder_l"))].side == Side::left);
  CHECK(h.joints[std::size_t(h.at("shoulder_l"))].position(0) > 0);  // left is +X
  CHECK(h.joints[std::size_t(head_joint(h))].name == "head");
  auto q = quadruped_template<T>(true);
  q.validate();
  CHECK(q.joint_count() == 18);
  CHECK(leg_count(q) == 4);
  CHECK(quadruped_template<T>(false).joint_count() == 17);
  CHECK_THROWS_AS(make_template<T>(TemplateKind::custom), InvalidInput);
}

TEST_CASE("validate names the joint at fault") {
  auto s = human_template<double>();
  s.joints[3].position = s.joints[2].position;
  CHECK_THROWS_WITH(s.validate(), doctest::Contains("joint 3 'neck' has zero length"));
  s = human_template<double>();
  s.joints[2].parent = 4;  // chest -> head -> neck -> chest
  CHECK_THROWS_WITH(s.validate(), doctest::Contains("cycle"));
  s = human_template<double>();
  s.joints[5].name = "head";
  CHECK_THROWS_WITH(s.validate(), doctest::Contains("'head' is used twice"));
  s = human_template<double>();
  s.joints[4].label = BoneLabel::neck;
  CHECK_THROWS_WITH(s.validate(), doctest::Contains("labelled head, found 0"));
  s = human_template<double>();
  s.joints[7].position(1) = std::nan("");
  CHECK_THROWS_WITH(s.validate(), doctest::Contains("joint 7 'wrist_l' has a non-finite position"));
}

TEST_CASE_TEMPLATE("Eq. 1-2: random skeletons reach the requested proportions", T, float, double) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> rh(1.6, 6), rbf(0.3, 3), dbh(0.2, 1.5);
  const double tol = std::is_same_v<T, double> ? 1e-9 : 2e-4;
  for (int trial = 0; trial < 40; ++trial) {
    const auto kind = trial % 2 ? TemplateKind::quadruped : TemplateKind::human;
    const auto s = random_variant<T>(kind, rng, 0.03);
    ProportionParams<T> p;
    p.head_ratio = T(rh(rng));
    if (trial % 3) p.body_leg_ratio = T(rbf(rng));
    if (trial % 4) p.shoulder_head_ratio = T(dbh(rng));
    const auto d = deform_skeleton(s, p);
    const auto m = measure(d.deformed);
    const auto in = measure(s);
    CHECK(m.rho_h == doctest::Approx(double(p.head_ratio)).epsilon(tol));
    // unset rho_BF: kept by a human; a quadruped's legs scale by the square root of the body's factor
    const double s_body = m.body / in.body;
    if (p.body_leg_ratio)
      CHECK(m.rho_bf == doctest::Approx(double(*p.body_leg_ratio)).epsilon(tol));
    else if (kind == TemplateKind::human)
      CHECK(m.rho_bf == doctest::Approx(in.rho_bf).epsilon(tol));
    else
      CHECK(m.leg / in.leg == doctest::Approx(std::sqrt(s_body)).epsilon(tol));
    // unset delta_BH: the shoulders scale by sqrt(s_body), a human's at most to human_shoulder_head_cap
    // but never below min(s_body, 1)
    if (p.shoulder_head_ratio) {
      CHECK(m.delta == doctest::Approx(double(*p.shoulder_head_ratio)).epsilon(tol));
    } else {
      double s_shoulder = std::sqrt(s_body);
      if (kind == TemplateKind::human)
        s_shoulder = std::max(std::min(s_shoulder, double(p.human_shoulder_head_cap) * in.head / in.shoulder),
                              std::min(s_body, 1.0));
      CHECK(m.shoulder / in.shoulder == doctest::Approx(s_shoulder).epsilon(tol));
      if (kind == TemplateKind::human) {
        CHECK(m.shoulder / in.shoulder >= std::min(s_body, 1.0) * (1 - tol));
        if (m.shoulder / in.shoulder > std::min(s_body, 1.0) * (1 + tol))
          CHECK(m.delta <= double(p.human_shoulder_head_cap) + tol);
      }
    }
    CHECK(double(d.achieved.head_ratio) == doctest::Approx(m.rho_h).epsilon(tol));
    // bones keep their directions; the head keeps its length; symmetric bones are equal
    for (std::size_t j = 0; j < s.joints.size(); ++j) {
      if (s.joints[j].parent < 0) continue;
      const auto pj = std::size_t(s.joints[j].parent);
      const Vec3<T> a = (s.joints[j].position - s.joints[pj].position).normalized();
      const Vec3<T> b = (d.deformed.joints[j].position - d.deformed.joints[pj].position).normalized();
      CHECK(double(a.dot(b)) == doctest::Approx(1.0).epsilon(tol));
      if (s.joints[j].label == BoneLabel::head)
        CHECK(double(d.deformed.bone_length(int(j))) == doctest::Approx(double(s.bone_length(int(j)))).epsilon(tol));
      if (s.joints[j].side == Side::left) {
        const auto& n = s.joints[j].name;
        const int r = s.find(n.substr(0, n.size() - 2) + "_r");
        CHECK(double(d.deformed.bone_length(int(j))) ==
              doctest::Approx(double(d.deformed.bone_length(r))).epsilon(tol));
      }
    }
    // the lowest foot joint keeps its height
    auto lowest = [](const Skeleton<T>& k) {
      double lo = 1e30;
      for (const auto& j : k.joints)
        if (j.parent >= 0 && j.label == BoneLabel::feet) lo = std::min(lo, double(j.position(1)));
      return lo;
    };
    CHECK(lowest(d.deformed) == doctest::Approx(lowest(s)).epsilon(tol));
  }
}

TEST_CASE("Eq. 1 by hand on the human template") {
  // The template: head 0.16, neck 0.10, body 0.24, legs: |hip-knee| + |knee-ankle| each.
  const auto s = human_template<double>();
  const auto in = measure_proportions(s);
  const double leg = (Vec3<double>(0, 0.23, -0.01).norm() + Vec3<double>(0, 0.22, 0.01).norm());
  CHECK(in.head_ratio == doctest::Approx((0.16 + 0.10 + 0.24 + leg) / 0.16).epsilon(1e-12));
  CHECK(in.body_leg_ratio == doctest::Approx(0.24 / leg).epsilon(1e-12));
  CHECK(in.shoulder_head_ratio == doctest::Approx(2 * std::hypot(0.17, 0.03) / 0.16).epsilon(1e-12));
  ProportionParams<double> p;
  p.head_ratio = 2;
  const auto d = deform_skeleton(s, p);
  // X = (rho_H - 1) L_H / (1 + L_N / (B + l_F))
  const double X = 1.0 * 0.16 / (1 + 0.10 / (0.24 + leg));
  CHECK(d.s_neck == doctest::Approx(X / (0.24 + leg)).epsilon(1e-12));
  CHECK(d.s_feet * leg + d.s_body * 0.24 == doctest::Approx(X).epsilon(1e-12));
  // delta_BH unset: s_S = sqrt(s_B), at most the factor that makes the shoulders 0.65 head lengths wide
  const double sum_s = 2 * std::hypot(0.17, 0.03);
  CHECK(p.human_shoulder_head_cap == 0.65);
  CHECK(d.s_shoulder == doctest::Approx(std::min(std::sqrt(d.s_body), 0.65 * 0.16 / sum_s)).epsilon(1e-12));
  CHECK(d.s_shoulder == doctest::Approx(0.65 * 0.16 / sum_s).epsilon(1e-12));  // the cap binds: 0.30 < sqrt(0.20)
  p.human_shoulder_head_cap = 0;                                               // no cap: the square root alone
  CHECK(deform_skeleton(s, p).s_shoulder == doctest::Approx(std::sqrt(d.s_body)).epsilon(1e-12));
  p.human_shoulder_head_cap = 0.65;
  {  // the cap never makes a stick: at rho_H 3.5 s_B = 0.51 > the cap's 0.30, so s_S = s_B (the
     // trunk keeps its width over its height); lengthened (rho_H 8 > the input's 5.3) s_S = 1 at least
    ProportionParams<double> q;
    q.head_ratio = 3.5;
    const auto d35 = deform_skeleton(s, q);
    const double s_b = 2.5 * 0.16 / (1 + 0.10 / (0.24 + leg)) / (0.24 + leg);
    CHECK(d35.s_body == doctest::Approx(s_b).epsilon(1e-12));
    CHECK(d35.s_shoulder == doctest::Approx(s_b).epsilon(1e-12));
    q.head_ratio = 8;
    const auto d8 = deform_skeleton(s, q);
    CHECK(d8.s_body > 1);
    CHECK(d8.s_shoulder == doctest::Approx(1.0).epsilon(1e-12));
  }
  // decisions: arms take the leg factor, hips the shoulder factor
  const auto bones = s.bones();
  for (std::size_t b = 0; b < bones.size(); ++b) {
    const auto& j = s.joints[std::size_t(bones[b].child)];
    if (j.label == BoneLabel::hand) CHECK(d.bone_scale[b] == doctest::Approx(d.s_feet));
    if (j.name == "hip_l") CHECK(d.bone_scale[b] == doctest::Approx(d.s_shoulder));
  }
}

TEST_CASE("proportion parameters: meaningless values throw, unusual ones warn") {
  const auto s = human_template<double>();
  ProportionParams<double> p;
  p.head_ratio = 1.0;
  CHECK_THROWS_WITH_AS(deform_skeleton(s, p), doctest::Contains("rho_H must be a number > 1 (got 1)"), InvalidInput);
  p.head_ratio = std::nan("");
  CHECK_THROWS_AS(deform_skeleton(s, p), InvalidInput);
  p.head_ratio = 3;
  p.body_leg_ratio = -1.0;
  CHECK_THROWS_WITH(deform_skeleton(s, p), doctest::Contains("rho_BF must be a number > 0"));
  p.body_leg_ratio.reset();
  p.shoulder_head_ratio = 0.0;
  CHECK_THROWS_WITH(deform_skeleton(s, p), doctest::Contains("delta_BH must be a number > 0"));
  p.shoulder_head_ratio = 0.2;
  p.head_ratio = 7;
  const auto d = deform_skeleton(s, p);
  REQUIRE(d.warnings.size() == 2);
  CHECK(d.warnings[0].find("head ratio 7") != std::string::npos);
  CHECK(d.warnings[1].find("shoulder-to-head ratio 0.2") != std::string::npos);
  auto nolegs = s;
  for (auto& j : nolegs.joints)
    if (j.label == BoneLabel::feet) j.label = BoneLabel::other;
  CHECK_THROWS_WITH(deform_skeleton(nolegs, ProportionParams<double>{}), doctest::Contains("no bone labelled feet"));
}

TEST_CASE_TEMPLATE("chibi skeleton format round-trips", T, float, double) {
  const auto s = quadruped_template<T>(true);
  const auto text = chibi::io::write_skeleton_string(s);
  const auto r = chibi::io::read_skeleton_string<T>(text, "mem");
  REQUIRE(r.joint_count() == s.joint_count());
  CHECK(r.kind == TemplateKind::quadruped);
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    CHECK(r.joints[j].name == s.joints[j].name);
    CHECK(r.joints[j].parent == s.joints[j].parent);
    CHECK(r.joints[j].label == s.joints[j].label);
    CHECK(r.joints[j].side == s.joints[j].side);
    CHECK((r.joints[j].position - s.joints[j].position).norm() < T(1e-6));
  }
  const auto dir = chibi_test::temp_dir("skel");
  chibi::io::write_skeleton(dir / "q.skel", s);
  CHECK(chibi::io::read_skeleton<T>(dir / "q.skel").joint_count() == 18);
}

TEST_CASE("chibi skeleton format: every error names the line") {
  CHECK_THROWS_WITH(chibi::io::read_skeleton_string<double>("joint a 0 0 0 - -\njoint b 0 1 0 a hed\n", "f.skel"),
                    doctest::Contains("unknown label 'hed' (f.skel line 2"));
  CHECK_THROWS_WITH(chibi::io::read_skeleton_string<double>("joint a 0 0 0 - -\njoint b 0 x 0 a head\n", "f.skel"),
                    doctest::Contains("bad coordinate 'x' (f.skel line 2)"));
  CHECK_THROWS_WITH(chibi::io::read_skeleton_string<double>("joint a 0 0 0 - -\njoint b 0 1 0 c head\n", "f.skel"),
                    doctest::Contains("parent 'c' of joint 'b' is not defined before it (f.skel line 2)"));
  CHECK_THROWS_WITH(chibi::io::read_skeleton_string<double>("# x\n\njoint a 0 0 0 -\n", "f.skel"),
                    doctest::Contains("7 fields, got 6 (f.skel line 3)"));
  CHECK_THROWS_WITH(chibi::io::read_skeleton_string<double>("bone a b\n", "f.skel"),
                    doctest::Contains("unknown keyword 'bone' (f.skel line 1)"));
  CHECK_THROWS_WITH(chibi::io::read_skeleton_string<double>("template robot\n", "f.skel"),
                    doctest::Contains("unknown template 'robot'"));
  CHECK_THROWS_WITH(chibi::io::read_skeleton_string<double>("joint a 0 0 0 - -\njoint a 0 1 0 a head\n", "f.skel"),
                    doctest::Contains("defined twice"));
  CHECK_THROWS_WITH(chibi::io::read_skeleton_string<double>("", "f.skel"), doctest::Contains("defines no joints"));
  CHECK_THROWS_WITH(chibi::io::read_skeleton_string<double>("joint a 0 0 0 - -\njoint b 0 0 0 a head\n", "f.skel"),
                    doctest::Contains("zero length"));
  CHECK_THROWS_AS(chibi::io::read_skeleton<double>("/nonexistent/dir/x.skel"), Error);
}

TEST_CASE("TGF: elephant.tgf maps onto the human template") {
  CHIBI_REQUIRE_MESH(path, "elephant.tgf");
  const auto s = chibi::io::read_skeleton<double>(path);
  CHECK(s.joint_count() == 25);
  // Independent facts from the file: joint 1 is the root, 7 the highest (head top), 4 the arms' branch.
  CHECK(s.joints[std::size_t(s.at("pelvis"))].position(1) == doctest::Approx(28.650100708));
  CHECK(s.joints[std::size_t(s.at("head"))].position(1) == doctest::Approx(123.488189333));
  CHECK(s.joints[std::size_t(s.at("chest"))].position(1) == doctest::Approx(47.6756548824));
  CHECK(s.joints[std::size_t(s.at("neck"))].position(1) == doctest::Approx(72.2891613183));
  CHECK(s.joints[std::size_t(s.at("shoulder_l"))].position(0) == doctest::Approx(7.27294141054));  // +X is left
  CHECK(s.joints[std::size_t(s.at("shoulder_r"))].position(0) == doctest::Approx(-6.70783919096));
  CHECK(s.joints[std::size_t(s.at("hip_l"))].label == BoneLabel::other);
  CHECK(s.joints[std::size_t(s.at("knee_l"))].label == BoneLabel::feet);
  CHECK(s.joints[std::size_t(s.at("ankle_l"))].position(1) == doctest::Approx(-2.55081930074));
  CHECK(s.joints[std::size_t(s.at("wrist_l"))].label == BoneLabel::hand);
  CHECK(leg_count(s) == 2);
  CHECK(head_joint(s) == s.at("head"));
  const auto p = measure_proportions(s);
  CHECK(p.head_ratio > 1.5);
}

TEST_CASE("TGF: ambiguous or broken files say which joints could not be mapped") {
  // a chain with a single end: no feet, no arms
  CHECK_THROWS_WITH(
      chibi::io::read_tgf_string<double>("1 0 0 0\n2 0 1 0\n3 0 2 0\n#\n1 2\n2 3\n#\n", TemplateKind::human, "c.tgf"),
      doctest::Contains("end joints but the file has 1 (joints 3)"));
  CHECK_THROWS_WITH(chibi::io::read_tgf_string<double>("1 0 0 0\n2 0 1 x\n#\n", TemplateKind::human, "c.tgf"),
                    doctest::Contains("c.tgf line 2"));
  CHECK_THROWS_WITH(chibi::io::read_tgf_string<double>("1 0 0 0\n2 0 1 0\n#\n1 9\n#\n", TemplateKind::human, "c.tgf"),
                    doctest::Contains("names an undefined joint (c.tgf line 4)"));
  // indices that are not integers a long holds (found by tools/fuzz.sh: 1e39 was cast to long)
  CHECK_THROWS_WITH(chibi::io::read_tgf_string<double>("1111111111111111111111111111111111111111 0 1 0\n#\n",
                                                       TemplateKind::human, "c.tgf"),
                    doctest::Contains("integer index (c.tgf line 1)"));
  CHECK_THROWS_WITH(chibi::io::read_tgf_string<double>("1 0 0 0\n2 0 1 0\n#\n1 2.5\n", TemplateKind::human, "c.tgf"),
                    doctest::Contains("joint indices (c.tgf line 4)"));
  CHECK_THROWS_WITH(chibi::io::read_tgf_string<double>("1 0 0 0\n2 0 1 0\n#\n1 1e300\n", TemplateKind::human, "c.tgf"),
                    doctest::Contains("joint indices (c.tgf line 4)"));
  // a human whose two arms sit on the same side
  const std::string same_side =
      "1 0 1 0\n2 0 2 0\n3 0 2.5 0\n4 0 3 0\n5 1 2 0\n6 2 2 0\n7 1 2.1 0\n8 2 2.1 0\n9 0.5 0.5 0\n10 0.5 0 0\n11 -0.5 "
      "0.5 0\n12 -0.5 0 0\n"
      "#\n1 2\n2 3\n3 4\n2 5\n5 6\n2 7\n7 8\n1 9\n9 10\n1 11\n11 12\n#\n";
  CHECK_THROWS_WITH(chibi::io::read_tgf_string<double>(same_side, TemplateKind::human, "s.tgf"),
                    doctest::Contains("same side"));
}
