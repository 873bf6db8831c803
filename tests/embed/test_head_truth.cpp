// The embedded head against the hand-made ground truth of ../shared/data/meshes/heads.json
// (issue 14, point 1), on every shared character, with only the template and up given:
//   - the neck joint within 5% of the height of the ground-truth plane at the head's base;
//   - the head joint near head_end: within 15% of the head length along up (bipeds), within 25%
//     of the head length of the snout tip (quadrupeds);
//   - the head bone's length within +-25% of the true head length;
//   - and, in 3D, the neck joint within 0.5 head lengths of neck_point (the centre of the head's
//     base) and the head joint within 0.5 head lengths of head_end or of its mirror image across
//     the character (the plane through neck_point normal to up x front: the tip of the other ear or
//     horn is as good a head top). The plane and the along-up bounds alone pass a head put in a
//     hand raised to head height (armadillo: neck 1.11, head 1.54 head lengths away in 3D, 0.76
//     from the mirror image, yet 5.0% from the plane and 0.17 along up); the characters embedded
//     right measure at most 0.35 (cow's neck) and 0.31 (snoutx10k's head joint between its two
//     helmet spikes, head_end being one of them), so 0.5 leaves 1.4 and 1.6 times room and a head in
//     a hand (at least a head's width away) still fails.
// Characters the embedding is known to get wrong are listed with the bounds they miss and the
// reason; every other bound must hold for them, and at least one listed bound must still fail (a
// fix takes them off the list, and they are then held to all the bounds). Flat characters (woody,
// alligator) must be refused with embedding_failed.
#include "support/fixtures.hpp"

#include <chibi/embed/embed.hpp>
#include <chibi/io/io.hpp>

#include <Eigen/Geometry>

#if CHIBI_HAVE_JSON
#include "support/heads.hpp"
#endif

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <string>

#if CHIBI_HAVE_JSON
namespace {

using V3 = Eigen::Vector3d;

using chibi_test::axis;
using chibi_test::vec;

// The bounds: plane (neck to the plane), top (head joint along up, or to the snout tip), length
// (head bone), neck_3d, head_3d.
struct Miss {
  std::set<std::string> bounds;  // the bounds it misses today
  std::string why;
};
// name -> the bounds the embedding misses on it today and why (see README "Automatic embedding")
const std::map<std::string, Miss> kKnownMisses = {
    {"snoutx10k",
     {{"length"},
      "the head bone is 0.69 of the head length: the neck joint is in the helmet's neck column (0.12 head "
      "lengths from neck_point, 0.8% of the height from the plane) and the head joint on the midline at the "
      "helmet's top between the two "
      "spikes; the helmet's base is tilted 30 degrees, so from neck_point to that top is only 0.70 of "
      "the chin-to-spike length"}},
    {"armadillo",
     {{"length"},
      "the head bone is 0.68 of the head length, and the truth's own neck_point -> head_end is 0.70: the "
      "head juts forward from the shell on a steep base, so the head length along up runs down to a chin "
      "far below the centre of the head's base"}},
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
    // in 3D, in head lengths: the neck joint from the centre of the head's base, the head joint from
    // head_end or its mirror image across the character (the other ear's tip)
    const V3 np = vec(t.at("neck_point"));
    const V3 lat = up.cross(chibi::axis_vector<double>(axis(t.at("front").get<std::string>())));
    const V3 head_end_mirror = head_end - 2.0 * (head_end - np).dot(lat) * lat;
    const double neck_3d = (neck - np).norm() / len,
                 head_3d = std::min((head - head_end).norm(), (head - head_end_mirror).norm()) / len;
    const std::map<std::string, bool> holds = {{"plane", neck_err <= 0.05},
                                               {"top", head_err <= (quadruped ? 0.25 : 0.15)},
                                               {"length", length >= 0.75 && length <= 1.25},
                                               {"neck_3d", neck_3d <= 0.5},
                                               {"head_3d", head_3d <= 0.5}};
    MESSAGE(name << ": neck " << 100 * neck_err << "% of the height from the plane, head joint " << head_err
                 << " head lengths from head_end, head bone " << length << " of the head length; in 3D the neck "
                 << neck_3d << " head lengths from neck_point, the head joint " << head_3d << " from head_end");
    const auto miss = kKnownMisses.find(name);
    bool excused_fails = false;
    for (const auto& [bound, ok] : holds) {
      CAPTURE(bound);
      if (miss != kKnownMisses.end() && miss->second.bounds.count(bound)) {
        excused_fails = excused_fails || !ok;
        continue;
      }
      CHECK(ok);
    }
    if (miss != kKnownMisses.end()) {
      INFO("known miss (" << miss->second.why << "): it now meets the bounds listed, so take it off kKnownMisses");
      CHECK(excused_fails);
    }
    ++checked;
  }
  CHECK(checked >= 8);
}

// homer's neck sections are near-equal from the chin to the crown: a turn of a tenth of a degree
// moved their smallest count 4% of the height up (the neck 5.8% off the plane) until the neck took
// the soft minimum of the sections (fit.hpp narrowest_section)
TEST_CASE("embedding: homer turned a fraction of a degree keeps his neck at the chin") {
  const auto path = chibi_test::real_mesh("heads.json");
  if (path.empty()) return;
  std::ifstream f(path);
  const auto t = nlohmann::json::parse(f).at("homer");
  const auto mesh = chibi::io::read_mesh(chibi_test::meshes_dir() / t.at("file").get<std::string>());
  const V3 pp = vec(t.at("plane").at("p")), pn = vec(t.at("plane").at("n")).normalized();
  const double height = t.at("height").get<double>();
  for (const double deg : {-0.1, 0.5, 1.0, 30.0}) {
    CAPTURE(deg);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(deg * M_PI / 180, V3::UnitY()).toRotationMatrix();
    chibi::MeshData<double> turned{(mesh.V * R.transpose()).eval(), mesh.F};
    const auto s = chibi::embed(turned, chibi::TemplateKind::human).skeleton;
    const V3 neck = R.transpose() * s.joints[std::size_t(s.at("neck"))].position;
    CHECK(std::abs((neck - pp).dot(pn)) / height <= 0.05);
  }
}
#else
TEST_CASE("embedding: the head against heads.json on every shared character") {
  MESSAGE("skipped: built without nlohmann-json (nlohmann-json3-dev), which reads heads.json");
}
#endif
