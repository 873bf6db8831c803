// The embedded head against the hand-made ground truth of ../shared/data/meshes/heads.json
// (issue 14, point 1), on every shared character, with only the template and up given:
//   - the neck joint within 5% of the height of the ground-truth plane at the head's base;
//   - the head joint near head_end: within 15% of the head length along up (bipeds), within 25%
//     of the head length of the snout tip (quadrupeds);
//   - the head bone's length within +-25% of the true head length;
//   - and, in 3D, the neck joint within 0.5 head lengths of neck_point (the centre of the head's
//     base) and the head joint within 0.5 head lengths of head_end. The plane and the along-up
//     bounds alone pass a head put in a hand raised to head height (armadillo: neck 1.11, head 1.54
//     head lengths away in 3D, yet 5.0% from the plane and 0.17 along up); the characters embedded
//     right measure at most 0.35 (cow's neck) and 0.31 (snoutx10k's head joint between its two
//     helmet spikes, head_end being one of them), so 0.5 leaves 1.4 and 1.6 times room and a head in
//     a hand (at least a head's width away) still fails.
// Characters the embedding is known to get wrong are listed with the reason; for them the test
// checks that they still fail (so a fix must take them off the list and they are then held to
// the bounds). Flat characters (woody, alligator) must be refused with embedding_failed.
#include "support/fixtures.hpp"

#include <chibi/embed/embed.hpp>
#include <chibi/io/io.hpp>

#if CHIBI_HAVE_JSON
#include <nlohmann/json.hpp>
#endif

#include <cmath>
#include <fstream>
#include <map>
#include <string>

#if CHIBI_HAVE_JSON
namespace {

using V3 = Eigen::Vector3d;

V3 vec(const nlohmann::json& a) { return V3(a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>()); }

chibi::Axis axis(const std::string& s) {
  const int sign = s[0] == '-' ? -1 : 1;
  const char c = s.back();
  if (c == 'x') return sign > 0 ? chibi::Axis::pos_x : chibi::Axis::neg_x;
  if (c == 'y') return sign > 0 ? chibi::Axis::pos_y : chibi::Axis::neg_y;
  return sign > 0 ? chibi::Axis::pos_z : chibi::Axis::neg_z;
}

// name -> why the embedding misses its head today (see README "Embedding: where it fails")
const std::map<std::string, std::string> kKnownMisses = {
    {"snoutx10k",
     "the head bone is 0.74 of the head length: the neck joint is in the helmet's neck column (0.14 head "
     "lengths from neck_point) and the head joint on the midline at the helmet's top between the two "
     "spikes; the helmet's base is tilted 30 degrees, so from neck_point to that top is only 0.70 of "
     "the chin-to-spike length"},
    {"armadillo",
     "the head is put in the raised right hand (neck 1.11, head joint 1.54 head lengths from the truth "
     "in 3D): that hand's leaf is taken as the head, the real head's (an ear) and the tail's as the "
     "hands"},
};

}  // namespace

TEST_CASE("embedding: the head against heads.json on every shared character") {
  const auto path = chibi_test::real_mesh("heads.json");
  if (path.empty()) return;
  std::ifstream f(path);
  const auto truth = nlohmann::json::parse(f);
  int checked = 0;
  for (const auto& [name, t] : truth.items()) {
    if (name.empty() || name[0] == '_') continue;
    CAPTURE(name);
    const auto file = chibi_test::meshes_dir() / t.at("file").get<std::string>();
    const auto mesh = chibi::io::read_mesh(file);
    const bool quadruped = t.at("template") == "quadruped";
    const auto kind = quadruped ? chibi::TemplateKind::quadruped : chibi::TemplateKind::human;
    chibi::EmbedOptions<double> opt;
    opt.up = axis(t.at("up").get<std::string>());
    if (name == "woody" || name == "alligator") {  // flat outlines in z = 0: refused, never a crash
      try {
        chibi::embed(mesh, kind, opt);
        FAIL_CHECK("a flat mesh was embedded");
      } catch (const chibi::Error& e) {
        CHECK(e.code() == chibi::ErrorCode::embedding_failed);
      }
      continue;
    }
    const auto r = chibi::embed(mesh, kind, opt);
    const auto& s = r.skeleton;
    const V3 neck = s.joints[std::size_t(s.at("neck"))].position, head = s.joints[std::size_t(s.at("head"))].position;
    const V3 pp = vec(t.at("plane").at("p")), pn = vec(t.at("plane").at("n")).normalized();
    const V3 up = chibi::axis_vector<double>(opt.up);
    const double height = t.at("height").get<double>(), len = t.at("head_length").get<double>();
    const V3 head_end = vec(t.at("head_end"));
    const double neck_err = std::abs((neck - pp).dot(pn)) / height;
    const double head_err = quadruped ? (head - head_end).norm() / len : std::abs((head - head_end).dot(up)) / len;
    const double length = (head - neck).norm() / len;
    // in 3D, in head lengths: the neck joint from the centre of the head's base, the head joint from head_end
    const double neck_3d = (neck - vec(t.at("neck_point"))).norm() / len, head_3d = (head - head_end).norm() / len;
    const bool ok = neck_err <= 0.05 && head_err <= (quadruped ? 0.25 : 0.15) && length >= 0.75 && length <= 1.25 &&
                    neck_3d <= 0.5 && head_3d <= 0.5;
    MESSAGE(name << ": neck " << 100 * neck_err << "% of the height from the plane, head joint " << head_err
                 << " head lengths from head_end, head bone " << length << " of the head length; in 3D the neck "
                 << neck_3d << " head lengths from neck_point, the head joint " << head_3d << " from head_end");
    const auto miss = kKnownMisses.find(name);
    if (miss == kKnownMisses.end()) {
      CHECK(neck_err <= 0.05);
      CHECK(head_err <= (quadruped ? 0.25 : 0.15));
      CHECK(length >= 0.75);
      CHECK(length <= 1.25);
      CHECK(neck_3d <= 0.5);
      CHECK(head_3d <= 0.5);
    } else {
      INFO("known miss (" << miss->second << "): it now passes, so take it off kKnownMisses");
      CHECK_FALSE(ok);
    }
    ++checked;
  }
  CHECK(checked >= 8);
}
#else
TEST_CASE("embedding: the head against heads.json on every shared character") {
  MESSAGE("skipped: built without nlohmann-json (nlohmann-json3-dev), which reads heads.json");
}
#endif
