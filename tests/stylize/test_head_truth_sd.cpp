// The SD output of every shared character against the hand-made head ground truth of
// ../shared/data/meshes/heads.json (issue 11, point 2), measured on the OUTPUT MESH with the
// truth's own head region (the vertices on the head side of its plane, inside its sphere when it
// has one), not with anything chibi computes: at rho_H 2.5 with the defaults (template and up from
// heads.json, the skeleton embedded),
//   - the mesh head ratio (extent along up, a quadruped's along its front, over the head region's)
//     within 10% of 2.5;
//   - the head region's size (RMS distance from its centroid) within 10% of the input's;
//   - under 0.5% of the faces flipped.
// Characters known to miss a bound are listed with the bound and the reason; every other bound
// must hold for them, and a listed bound must still fail (a fix takes them off the list).
#include "support/fixtures.hpp"
#include "support/measure.hpp"

#include <chibi/embed/embed.hpp>
#include <chibi/io/io.hpp>
#include <chibi/stylize.hpp>

#if CHIBI_HAVE_JSON
#include "support/heads.hpp"
#endif

#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#if CHIBI_HAVE_JSON
namespace {

using V3 = Eigen::Vector3d;

using chibi_test::axis;

double extent(const chibi::Positions<double>& V, const V3& ax, const std::vector<char>* only = nullptr) {
  double lo = 1e300, hi = -1e300;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    if (only && !(*only)[static_cast<std::size_t>(i)]) continue;
    const double t = V.row(i).dot(ax.transpose());
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  return hi > lo ? hi - lo : 0.0;
}

double rms_size(const chibi::Positions<double>& V, const std::vector<char>& only) {
  V3 c = V3::Zero();
  double k = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (only[static_cast<std::size_t>(i)]) {
      c += V.row(i).transpose();
      ++k;
    }
  if (k == 0) return 0;
  c /= k;
  double s = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (only[static_cast<std::size_t>(i)]) s += (V.row(i).transpose() - c).squaredNorm();
  return std::sqrt(s / k);
}

// name -> the bound it misses today ("ratio", "head") and why (README "Quality")
const std::map<std::string, std::pair<std::string, std::string>> kKnownMisses = {
    {"elephant",
     {"ratio",
      "2.76 for 2.5: the head chibi measures leaves out the trunk but keeps the ear lobes hanging beside the "
      "neck, which heads.json leaves out, so the head counts 15% taller than the truth's"}},
};

}  // namespace

TEST_CASE("the SD output against heads.json: mesh head ratio, head size, flipped faces at rho_H 2.5") {
  const auto path = chibi_test::real_mesh("heads.json");
  if (path.empty()) return;
  std::ifstream f(path);
  const auto truth = nlohmann::json::parse(f);
  int checked = 0;
  for (const auto& [name, t] : truth.items()) {
    if (name.empty() || name[0] == '_' || !t.is_object() || !t.contains("plane")) continue;
    const auto file = chibi_test::real_mesh(t.at("file").get<std::string>());
    if (file.empty()) continue;
    const auto m = chibi::io::read_mesh(file);
    const chibi::MeshData<double> mesh{m.V, m.F};
    const bool quad = t.at("template").get<std::string>() == "quadruped";
    chibi::EmbedOptions<double> eo;
    eo.up = axis(t.at("up").get<std::string>());
    chibi::Skeleton<double> skel;
    try {
      skel = chibi::embed(mesh, quad ? chibi::TemplateKind::quadruped : chibi::TemplateKind::human, eo).skeleton;
    } catch (const chibi::Error&) {
      continue;  // the flat outlines: refused by the embedding (test_head_truth checks that)
    }
    CAPTURE(name);
    const auto head = chibi_test::truth_head_region(mesh.V, t);  // the truth's head region
    const V3 ax = chibi::axis_vector<double>(axis(t.at(quad ? "front" : "up").get<std::string>()));
    chibi::StylizeParams<double> prm;
    prm.proportions.up = eo.up;
    prm.proportions.head_ratio = 2.5;
    const auto r = chibi::Stylizer<double>(mesh, skel).run(prm);
    REQUIRE(r.V.allFinite());
    const double ratio = extent(r.V, ax) / extent(r.V, ax, &head);
    const double size = rms_size(r.V, head) / rms_size(mesh.V, head);
    const double flipped = chibi_test::flipped_fraction(mesh, r.V);
    MESSAGE(name << ": mesh head ratio " << ratio << " for 2.5, head size " << size << ", flipped " << 100.0 * flipped
                 << "%");
    const bool ratio_ok = std::abs(ratio - 2.5) <= 0.1 * 2.5, head_ok = std::abs(size - 1.0) <= 0.1;
    CHECK(flipped < 0.005);
    const auto miss = kKnownMisses.find(name);
    if (miss == kKnownMisses.end()) {
      CHECK(ratio_ok);
      CHECK(head_ok);
    } else {
      INFO("known miss: " << miss->second.second);
      const bool listed_ok = miss->second.first == "ratio" ? ratio_ok : head_ok;
      const bool other_ok = miss->second.first == "ratio" ? head_ok : ratio_ok;
      CHECK(other_ok);
      CHECK_FALSE(listed_ok);  // fixed? then take it off kKnownMisses
    }
    ++checked;
  }
  CHECK(checked >= 8);
}
#endif
