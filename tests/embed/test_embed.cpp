// Automatic skeleton embedding (chibi/embed/embed.hpp) and its parts: winding numbers,
// voxelization of open meshes, the distance transform, accuracy on the built-in samples against
// their ground truth, and the real test characters (inside, sides, symmetry, head, feet, front).
// Facts are computed here independently: brute-force winding numbers over all triangles,
// brute-force distances, the samples' own skeletons, the known facing of each real mesh.
#include "support/figures.hpp"
#include "support/fixtures.hpp"
#include "support/geometry.hpp"

#include <chibi/embed/detail/curve.hpp>
#include <chibi/embed/detail/distance.hpp>
#include <chibi/embed/detail/space.hpp>
#include <chibi/embed/detail/voxels.hpp>
#include <chibi/geometry/winding.hpp>
#include <chibi/io/io.hpp>
#include <chibi/samples/samples.hpp>
#include <chibi/embed/embed.hpp>
#include <chibi/skeleton/templates.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using V3 = Eigen::Vector3d;
constexpr double kPi = 3.14159265358979323846;

// ---- independent helpers

/// Exact generalized winding number by summing solid angles (l'Huilier-free form of
/// Van Oosterom-Strackee written out here, not the library's).
template <class T>
double winding(const chibi::MeshData<T>& m, const V3& q) {
  double w = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const V3 a = m.V.row(m.F(f, 0)).template cast<double>().transpose() - q;
    const V3 b = m.V.row(m.F(f, 1)).template cast<double>().transpose() - q;
    const V3 c = m.V.row(m.F(f, 2)).template cast<double>().transpose() - q;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double det = a.dot(b.cross(c));
    const double div = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    w += 2.0 * std::atan2(det, div);
  }
  return w / (4.0 * kPi);
}

chibi::MeshData<double> box(const V3& lo, const V3& hi) {
  chibi::MeshData<double> m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.V.row(i) << (i & 1 ? hi.x() : lo.x()), (i & 2 ? hi.y() : lo.y()), (i & 4 ? hi.z() : lo.z());
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  m.F.resize(12, 3);
  for (int i = 0; i < 12; ++i) m.F.row(i) << f[i][0], f[i][1], f[i][2];
  return m;
}

template <class T>
std::vector<V3> verts(const chibi::MeshData<T>& m) {
  std::vector<V3> v;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) v.push_back(m.V.row(i).template cast<double>().transpose());
  return v;
}
template <class T>
std::vector<std::array<int, 3>> faces(const chibi::MeshData<T>& m) {
  std::vector<std::array<int, 3>> f;
  for (Eigen::Index i = 0; i < m.F.rows(); ++i) f.push_back({m.F(i, 0), m.F(i, 1), m.F(i, 2)});
  return f;
}

template <class T>
V3 jpos(const chibi::Skeleton<T>& s, const std::string& n) {
  return s.joints[static_cast<std::size_t>(s.at(n))].position.template cast<double>();
}

/// Same joints, parents, labels, sides and kind as the template, in the template's order.
template <class T>
void check_structure(const chibi::Skeleton<T>& s, const chibi::Skeleton<double>& t) {
  REQUIRE(s.joints.size() == t.joints.size());
  CHECK(s.kind == t.kind);
  for (std::size_t i = 0; i < t.joints.size(); ++i) {
    CHECK(s.joints[i].name == t.joints[i].name);
    CHECK(s.joints[i].parent == t.joints[i].parent);
    CHECK(s.joints[i].label == t.joints[i].label);
    CHECK(s.joints[i].side == t.joints[i].side);
    CHECK(s.joints[i].position.allFinite());
  }
  CHECK_NOTHROW(s.validate());
}

// ---- the sample variants used for accuracy (deterministic)

std::vector<chibi::samples::HumanParams> human_variants() {
  std::vector<chibi::samples::HumanParams> out;
  const double hr[] = {2.5, 4, 6.5, 8, 3, 5.5, 7};
  const double arm[] = {0, 30, 45, 60, 75, 15, 70, 80};
  const double spread[] = {0, 10, 25, 5};
  const double sw[] = {0.22, 0.26, 0.3, 0.2, 0.24};
  const double thick[] = {0.7, 1, 1.2, 0.85, 1.1};
  const double bl[] = {0.4, 0.55, 1.0, 0.7, 1.4, 0.5};
  for (int v = 0; v < 26; ++v) {
    chibi::samples::HumanParams p;
    p.resolution = 56;
    p.head_ratio = hr[v % 7];
    p.arm_angle_deg = arm[(v * 3) % 8];
    p.leg_spread_deg = spread[(v * 5) % 4];
    p.shoulder_width = sw[(v * 2) % 5];
    p.limb_thickness = thick[(v * 3 + 1) % 5];
    p.body_leg_ratio = bl[(v * 5 + 2) % 6];
    p.height = 1.0 + 0.15 * (v % 5);
    out.push_back(p);
  }
  return out;
}

std::vector<chibi::samples::QuadrupedParams> quadruped_variants() {
  std::vector<chibi::samples::QuadrupedParams> out;
  const double body[] = {0.76, 0.4, 1.2, 0.6, 1.0};
  const double leg[] = {0.56, 0.35, 0.8, 0.45, 0.65, 0.3};
  const double neck[] = {0.3, 0.15, 0.5, 0.25};
  const double head[] = {0.28, 0.18, 0.4, 0.22, 0.33};
  const double thick[] = {1, 0.7, 1.5, 1.2, 0.85};
  for (int v = 0; v < 22; ++v) {
    chibi::samples::QuadrupedParams p;
    p.resolution = 48;
    p.body_length = body[v % 5];
    p.leg_length = leg[(v * 3 + 1) % 6];
    p.neck_length = neck[(v * 5) % 4];
    p.head_size = head[(v * 2 + 1) % 5];
    p.limb_thickness = thick[(v * 3) % 5];
    p.tail = v % 3 != 2;
    p.height = 0.8 + 0.2 * (v % 4);
    out.push_back(p);
  }
  return out;
}

struct Accuracy {
  double sum = 0, worst = 0;
  int count = 0, variants = 0;
  std::string worst_name;
};

template <class T>
void accumulate(Accuracy& a, const chibi::Skeleton<T>& got, const chibi::Skeleton<T>& truth, double H, int v) {
  for (const auto& j : truth.joints) {
    const double e = (jpos(got, j.name) - j.position.template cast<double>()).norm() / H;
    a.sum += e;
    ++a.count;
    if (e > a.worst) {
      a.worst = e;
      a.worst_name = "variant " + std::to_string(v) + " " + j.name;
    }
  }
  ++a.variants;
}

}  // namespace

// ---------------------------------------------------------------- winding numbers, voxels, EDT

TEST_CASE("embed: winding number is 1 inside a closed mesh, 0 outside; the tree agrees with the exact sum") {
  const auto m = chibi_test::uv_sphere(V3(0.1, -0.2, 0.3), 1.0, 12);
  const auto V = verts(m);
  const auto F = faces(m);
  const chibi::geometry::WindingTree tree(V, F);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int i = 0; i < 200; ++i) {
    const V3 q = V3(0.1, -0.2, 0.3) + V3(u(rng), u(rng), u(rng));
    const double d = (q - V3(0.1, -0.2, 0.3)).norm();
    if (std::abs(d - 1.0) < 0.05) continue;  // too near the (faceted) surface
    const double exact = winding(m, q);
    CHECK(exact == doctest::Approx(d < 1.0 ? 1.0 : 0.0).epsilon(0.01));
    CHECK(chibi::geometry::winding_number_exact(V, F, q) == doctest::Approx(exact).epsilon(1e-9));
    CHECK(std::abs(tree(q) - exact) < 0.02);
  }
}

TEST_CASE("embed: voxelization of an open mesh and of two pieces matches the exact winding number") {
  // a box with one face (two triangles) missing, and a second closed box beside it
  auto a = box(V3(0, 0, 0), V3(1, 0.6, 0.8));
  chibi::MeshData<double> m;
  const auto b = box(V3(1.3, 0.1, 0.1), V3(1.8, 0.5, 0.5));
  m.V.resize(16, 3);
  m.V << a.V, b.V;
  m.F.resize(22, 3);
  int r = 0;
  for (int f = 0; f < 12; ++f)
    if (f != 10 && f != 11) m.F.row(r++) = a.F.row(f);  // the +x face of the first box is open
  for (int f = 0; f < 12; ++f) m.F.row(r++) = b.F.row(f).array() + 8;
  const auto V = verts(m);
  const auto F = faces(m);
  const chibi::geometry::WindingTree tree(V, F);
  const auto g = chibi::detail::voxelize(V, F, 0.05, tree);
  CHECK(g.ambiguous > 0);  // the hole is seen along some axes
  std::size_t solid = 0, mismatch = 0;
  for (std::size_t c = 0; c < g.size(); ++c) {
    const double w = std::abs(winding(m, g.center(c)));
    if (std::abs(w - 0.5) < 0.05) continue;  // undecidable by definition
    solid += g.solid[c];
    if ((w > 0.5) != (g.solid[c] != 0)) ++mismatch;
  }
  CHECK(mismatch == 0);
  // both boxes are there: the volume in cells is about the volume of the two boxes
  const double vol = 1.0 * 0.6 * 0.8 + 0.5 * 0.4 * 0.4;
  CHECK(double(solid) * 0.05 * 0.05 * 0.05 == doctest::Approx(vol).epsilon(0.15));
}

TEST_CASE("embed: pieces that overlap are one solid; pieces across a gap stay apart") {
  // a body and an arm made as separate closed pieces: the arm's end poking 0.2 into the body (an
  // overlap: the winding number goes 1 -> 2, never to 0), or 0.01 off it (a gap thinner than a
  // cell: 1 -> 0 -> 1), or poking in with its end left open (a tube inside the body: no count
  // agrees there, the winding number decides)
  const auto body = box(V3(0, 0, 0), V3(1, 2, 1));
  auto pieces = [&](double x0, bool open_end) {
    const auto arm = box(V3(x0, 1.5, 0.3), V3(2, 1.8, 0.7));
    chibi::MeshData<double> m;
    m.V.resize(16, 3);
    m.V << body.V, arm.V;
    m.F.resize(open_end ? 22 : 24, 3);
    int r = 0;
    for (int f = 0; f < 12; ++f) m.F.row(r++) = body.F.row(f);
    for (int f = 0; f < 12; ++f)
      if (!open_end || (f != 8 && f != 9)) m.F.row(r++) = arm.F.row(f).array() + 8;  // 8, 9: the arm's -x end
    const auto V = verts(m);
    const auto F = faces(m);
    const chibi::geometry::WindingTree tree(V, F);
    const auto g = chibi::detail::voxelize(V, F, 0.05, tree);
    const auto sg = chibi::detail::solid_graph(g, chibi::detail::distance_transform(g.solid, g.n));
    return sg.pieces;
  };
  CHECK(pieces(0.8, false) == 1);
  CHECK(pieces(0.8, true) == 1);
  CHECK(pieces(1.01, false) == 2);
}

TEST_CASE("embed: the distance transform equals brute-force distances to the nearest empty cell") {
  std::mt19937 rng(3);
  const std::array<int, 3> n{{11, 9, 7}};
  std::vector<std::uint8_t> solid(static_cast<std::size_t>(n[0] * n[1] * n[2]), 0);
  for (int k = 1; k < n[2] - 1; ++k)
    for (int j = 1; j < n[1] - 1; ++j)
      for (int i = 1; i < n[0] - 1; ++i) solid[static_cast<std::size_t>((k * n[1] + j) * n[0] + i)] = rng() % 5 != 0;
  const auto d = chibi::detail::distance_transform(solid, n);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        double best = 1e9;
        for (int z = 0; z < n[2]; ++z)
          for (int y = 0; y < n[1]; ++y)
            for (int x = 0; x < n[0]; ++x)
              if (!solid[static_cast<std::size_t>((z * n[1] + y) * n[0] + x)])
                best = std::min(best, std::sqrt(double((x - i) * (x - i) + (y - j) * (y - j) + (z - k) * (z - k))));
        CHECK(d[static_cast<std::size_t>((k * n[1] + j) * n[0] + i)] == doctest::Approx(best).epsilon(1e-5));
      }
}

// ---------------------------------------------------------------- API and errors

TEST_CASE("embed: axes parse and print") {
  CHECK(chibi::parse_axis("y") == chibi::Axis::pos_y);
  CHECK(chibi::parse_axis("+Z") == chibi::Axis::pos_z);
  CHECK(chibi::parse_axis("-x") == chibi::Axis::neg_x);
  CHECK(!chibi::parse_axis("up").has_value());
  CHECK(!chibi::parse_axis("").has_value());
  CHECK(std::string(chibi::to_string(chibi::Axis::neg_y)) == "-y");
  CHECK(chibi::axis_vector(chibi::Axis::neg_z) == Eigen::Vector3d(0, 0, -1));
}

TEST_CASE("embed: invalid input is rejected with a message that names it") {
  chibi::MeshData<double> empty;
  try {
    chibi::embed(empty);
    FAIL("no throw");
  } catch (const chibi::Error& e) {
    CHECK(e.code() == chibi::ErrorCode::invalid_mesh);
    CHECK(std::string(e.what()).find("empty") != std::string::npos);
  }
  const auto m = box(V3(0, 0, 0), V3(1, 2, 1));
  chibi::EmbedOptions<double> o;
  o.resolution = 8;
  CHECK_THROWS_WITH_AS(chibi::embed(m, chibi::TemplateKind::human, o), doctest::Contains("resolution"),
                       chibi::InvalidInput);
  o = {};
  o.front = chibi::Axis::neg_y;
  CHECK_THROWS_WITH_AS(chibi::embed(m, chibi::TemplateKind::human, o), doctest::Contains("perpendicular"),
                       chibi::InvalidInput);
  o = {};
  o.hints["toe_l"] = Eigen::Vector3d(0, 0, 0);
  CHECK_THROWS_WITH_AS(chibi::embed(m, chibi::TemplateKind::human, o), doctest::Contains("toe_l"), chibi::InvalidInput);
  CHECK_THROWS_WITH_AS(chibi::embed(m, chibi::TemplateKind::custom), doctest::Contains("custom"), chibi::InvalidInput);
  auto bad = m;
  bad.F(3, 1) = 99;
  CHECK_THROWS_WITH_AS(chibi::embed(bad), doctest::Contains("face 3"), chibi::InvalidInput);
  bad = m;
  bad.V(2, 0) = std::nan("");
  CHECK_THROWS_WITH_AS(chibi::embed(bad), doctest::Contains("vertex 2"), chibi::InvalidInput);
}

TEST_CASE("embed: shapes that are no character are refused with embedding_failed and advice") {
  for (const auto& m : {box(V3(0, 0, 0), V3(1, 2, 1)), chibi_test::uv_sphere(V3(0, 0, 0), 1.0)}) {
    for (auto kind : {chibi::TemplateKind::human, chibi::TemplateKind::quadruped, chibi::TemplateKind::automatic}) {
      try {
        chibi::embed(m, kind);
        FAIL("a " << m.V.rows() << "-vertex blob was embedded as " << chibi::to_string(kind));
      } catch (const chibi::Error& e) {
        CHECK(e.code() == chibi::ErrorCode::embedding_failed);
        const std::string w = e.what();
        CHECK(w.rfind("chibi::embed: ", 0) == 0);
        CHECK(w.find("--template") != std::string::npos);
        CHECK(w.find("--up") != std::string::npos);
        CHECK(w.find("skeleton") != std::string::npos);
        CHECK(w.find("hint") != std::string::npos);
      }
    }
  }
}

// ---------------------------------------------------------------- accuracy on the samples

TEST_CASE("embed: human samples, 20+ variants: mean joint error < 3% of the height, none > 8%") {
  Accuracy acc;
  int v = 0;
  for (const auto& p : human_variants()) {
    chibi::samples::Sample<double> s;
    try {
      s = chibi::samples::human<double>(p);
    } catch (const chibi::InvalidInput&) {  // parameters the generator cannot make at this resolution
      ++v;
      continue;
    }
    const auto r = chibi::embed(s.mesh, chibi::TemplateKind::automatic);
    INFO("variant " << v << " arm " << p.arm_angle_deg << " head ratio " << p.head_ratio);
    CHECK(r.chosen == chibi::TemplateKind::human);
    check_structure(r.skeleton, chibi::human_template<double>());
    CHECK(r.front.isApprox(Eigen::Vector3d(0, 0, 1)));
    CHECK(r.left.isApprox(Eigen::Vector3d(1, 0, 0)));
    accumulate(acc, r.skeleton, s.skeleton, p.height, v);
    ++v;
  }
  MESSAGE("human samples: " << acc.variants << " variants, mean error " << 100 * acc.sum / acc.count
                            << "% of the height, worst " << 100 * acc.worst << "% (" << acc.worst_name << ")");
  CHECK(acc.variants >= 20);
  CHECK(acc.sum / acc.count < 0.03);
  CHECK(acc.worst < 0.08);
}

TEST_CASE("embed: quadruped samples, 20+ variants: mean joint error < 3% of the height, none > 8%") {
  Accuracy acc;
  int v = 0;
  for (const auto& p : quadruped_variants()) {
    chibi::samples::Sample<double> s;
    try {
      s = chibi::samples::quadruped<double>(p);
    } catch (const chibi::InvalidInput&) {
      ++v;
      continue;
    }
    const auto r = chibi::embed(s.mesh, chibi::TemplateKind::automatic);
    INFO("variant " << v << " tail " << p.tail);
    CHECK(r.chosen == chibi::TemplateKind::quadruped);
    check_structure(r.skeleton, chibi::quadruped_template<double>(p.tail));
    CHECK(r.front.isApprox(Eigen::Vector3d(0, 0, 1)));
    if (r.skeleton.joint_count() == s.skeleton.joint_count()) accumulate(acc, r.skeleton, s.skeleton, p.height, v);
    ++v;
  }
  MESSAGE("quadruped samples: " << acc.variants << " variants, mean error " << 100 * acc.sum / acc.count
                                << "% of the height, worst " << 100 * acc.worst << "% (" << acc.worst_name << ")");
  CHECK(acc.variants >= 20);
  CHECK(acc.sum / acc.count < 0.03);
  CHECK(acc.worst < 0.08);
}

TEST_CASE_TEMPLATE("embed: float and double give the same skeleton", T, float, double) {
  chibi::samples::HumanParams p;
  p.resolution = 56;
  p.arm_angle_deg = 30;
  const auto s = chibi::samples::human<T>(p);
  const auto sd = chibi::samples::human<double>(p);
  const auto r = chibi::embed(s.mesh);
  const auto rd = chibi::embed(sd.mesh);
  check_structure(r.skeleton, chibi::human_template<double>());
  for (std::size_t j = 0; j < r.skeleton.joints.size(); ++j)
    CHECK((r.skeleton.joints[j].position.template cast<double>() - rd.skeleton.joints[j].position).norm() <
          0.02 * p.height);
}

TEST_CASE("embed: any up axis; a given front; hints are kept; the tail can be turned off") {
  chibi::samples::QuadrupedParams qp;
  qp.resolution = 48;
  const auto q = chibi::samples::quadruped<double>(qp);
  const auto ref = chibi::embed(q.mesh, chibi::TemplateKind::quadruped);
  // the same animal with its up along -x, facing +y (a rotation R: up +Y -> -X, front +Z -> +Y)
  Eigen::Matrix3d R;
  R << 0, -1, 0, 0, 0, 1, -1, 0, 0;
  REQUIRE(R.determinant() == doctest::Approx(1.0));
  REQUIRE((R * V3(0, 1, 0)).isApprox(V3(-1, 0, 0)));
  REQUIRE((R * V3(0, 0, 1)).isApprox(V3(0, 1, 0)));
  chibi::MeshData<double> rot = q.mesh;
  for (Eigen::Index i = 0; i < rot.V.rows(); ++i) rot.V.row(i) = (R * q.mesh.V.row(i).transpose()).transpose();
  chibi::EmbedOptions<double> o;
  o.up = chibi::Axis::neg_x;
  const auto r = chibi::embed(rot, chibi::TemplateKind::quadruped, o);
  CHECK(r.front.isApprox(V3(0, 1, 0)));
  CHECK(r.left.isApprox(R * V3(1, 0, 0)));
  for (const auto& j : ref.skeleton.joints)
    CHECK((jpos(r.skeleton, j.name) - R * j.position).norm() < 0.03 * qp.height);
  // given front, hints, no tail
  o.front = chibi::Axis::pos_y;
  o.tail = chibi::TailMode::off;
  const V3 hint = R * jpos(ref.skeleton, "knee_l") + V3(0.01, 0, 0);
  o.hints["knee_l"] = hint;
  const auto r2 = chibi::embed(rot, chibi::TemplateKind::quadruped, o);
  check_structure(r2.skeleton, chibi::quadruped_template<double>(false));
  CHECK(r2.front_source == "given");
  CHECK(jpos(r2.skeleton, "knee_l").isApprox(hint));
  // a report lists every joint
  const std::string text = chibi::embed_report(r2);
  for (const auto& j : r2.skeleton.joints) CHECK(text.find("\n" + j.name + " ") != std::string::npos);
}

TEST_CASE("embed: hints find hands lying against the body and decide left and right") {
  // narrow shoulders and arms down: the upper arms merge with the chest
  chibi::samples::HumanParams p;
  p.resolution = 56;
  p.head_ratio = 7;
  p.arm_angle_deg = 75;
  p.shoulder_width = 0.15;
  p.body_leg_ratio = 0.4;
  p.height = 1.5;
  const auto s = chibi::samples::human<double>(p);
  const auto V = verts(s.mesh);
  chibi::EmbedOptions<double> o;
  o.hints["wrist_l"] = jpos(s.skeleton, "wrist_l");
  o.hints["wrist_r"] = jpos(s.skeleton, "wrist_r");
  const auto r = chibi::embed(s.mesh, chibi::TemplateKind::human, o);
  check_structure(r.skeleton, chibi::human_template<double>());
  CHECK(r.front.isApprox(V3(0, 0, 1)));
  CHECK(jpos(r.skeleton, "wrist_l").isApprox(o.hints["wrist_l"]));
  for (const auto& j : r.skeleton.joints) {
    INFO(j.name);
    CHECK(winding(s.mesh, j.position) > 0.5);
    if (j.side != chibi::Side::center) CHECK((j.side == chibi::Side::left) == (j.position.x() > 0));
  }
  // the hands were found where the hints are: the elbows hang between shoulders and wrists, and
  // the whole skeleton is near the truth
  for (const char* side : {"_l", "_r"}) {
    const V3 e = jpos(r.skeleton, std::string("elbow") + side), w = jpos(r.skeleton, std::string("wrist") + side);
    CHECK(e.y() > w.y());
    CHECK(std::abs(e.x()) > 0.02 * p.height);
  }
  Accuracy acc;
  accumulate(acc, r.skeleton, s.skeleton, p.height, 0);
  MESSAGE("arms against the body, with wrist hints: mean error "
          << 100 * acc.sum / acc.count << "% of the height, worst " << 100 * acc.worst << "% (" << acc.worst_name
          << ")");
  CHECK(acc.sum / acc.count < 0.05);
  // hints with the sides the other way round: the character is taken to face -z
  chibi::EmbedOptions<double> sw;
  sw.hints["wrist_l"] = jpos(s.skeleton, "wrist_r");
  sw.hints["wrist_r"] = jpos(s.skeleton, "wrist_l");
  const auto r2 = chibi::embed(s.mesh, chibi::TemplateKind::human, sw);
  CHECK(r2.front.isApprox(V3(0, 0, -1)));
  CHECK(r2.left.isApprox(V3(-1, 0, 0)));
  CHECK(jpos(r2.skeleton, "ankle_l").x() < 0);
}

// ---------------------------------------------------------------- the real characters

namespace {

struct RealCase {
  const char* file;
  chibi::TemplateKind kind;
  V3 front;        // the way the character faces (known)
  bool symmetric;  // modelled mirror-symmetric (the test checks this itself, see mirror_fraction)
};

/// Fraction of (sampled) vertices whose mirror image about the plane x . n = d lies within 1.5%
/// of the height of the surface: near 1 for a mirror-symmetric mesh.
double mirror_fraction(const chibi::MeshData<double>& m, const V3& n, double d, double H) {
  int hit = 0, all = 0;
  const Eigen::Index step = std::max<Eigen::Index>(1, m.V.rows() / 200);
  for (Eigen::Index i = 0; i < m.V.rows(); i += step) {
    const V3 p = m.V.row(i).transpose();
    const V3 q = p - 2.0 * (p.dot(n) - d) * n;
    double best = 1e300;
    for (Eigen::Index f = 0; f < m.F.rows() && best > 0.015 * H; ++f)
      best = std::min(
          best, chibi_test::point_triangle_distance(q, m.V.row(m.F(f, 0)).transpose(), m.V.row(m.F(f, 1)).transpose(),
                                                    m.V.row(m.F(f, 2)).transpose()));
    hit += best <= 0.015 * H ? 1 : 0;
    ++all;
  }
  return double(hit) / all;
}

void check_real(const RealCase& c) {
  const auto path = ::chibi_test::real_mesh(c.file);
  if (path.empty()) return;
  const auto file = chibi::io::read_mesh(path);
  chibi::MeshData<double> m;
  m.V = file.V;
  m.F = file.F;
  const double ymin = m.V.col(1).minCoeff(), ymax = m.V.col(1).maxCoeff(), H = ymax - ymin;
  const auto r = chibi::embed(m, chibi::TemplateKind::automatic);
  INFO(c.file << "\n" << chibi::embed_report(r));
  const auto& s = r.skeleton;
  CHECK(r.chosen == c.kind);
  check_structure(s, c.kind == chibi::TemplateKind::human ? chibi::human_template<double>()
                                                          : chibi::quadruped_template<double>(s.find("tail") >= 0));
  // the front is found, left = up x front
  CHECK(r.front.isApprox(c.front, 1e-9));
  const V3 left = V3(0, 1, 0).cross(c.front);
  CHECK(r.left.isApprox(left, 1e-9));
  // every joint inside the mesh (exact winding number over all triangles)
  for (const auto& j : s.joints) {
    INFO(j.name << " at " << j.position.transpose());
    CHECK(winding(m, j.position) > 0.5);
  }
  // left and right on their sides of the body's middle plane (through the middle of the
  // bounding box), mirroring each other when the mesh is mirror-symmetric
  const Eigen::VectorXd lat = m.V * left;
  const double mid = 0.5 * (lat.maxCoeff() + lat.minCoeff());
  if (c.symmetric) {
    const double sym = mirror_fraction(m, left, mid, H);
    INFO("mesh mirror fraction " << sym);
    CHECK(sym > 0.8);
  }
  for (const auto& j : s.joints) {
    if (j.side != chibi::Side::left) continue;
    const std::string base = j.name.substr(0, j.name.size() - 2);
    const V3 l = j.position, rr = jpos(s, base + "_r");
    INFO(base);
    CHECK(l.dot(left) > mid);
    CHECK(rr.dot(left) < mid);
    if (c.symmetric) {
      const V3 mirrored = rr - 2.0 * (rr.dot(left) - mid) * left;
      CHECK((mirrored - l).norm() < 0.04 * H);
    }
  }
  // the head bone runs inside the head
  const V3 head = jpos(s, "head"), neck = jpos(s, "neck");
  for (double t = 0; t <= 1.0; t += 0.1) CHECK(winding(m, neck + t * (head - neck)) > 0.5);
  if (c.kind == chibi::TemplateKind::human) {
    // the head joint is in the top region; the feet reach the ground
    CHECK(head.y() > ymax - 0.12 * H);
    for (const auto& j : s.joints) CHECK(j.position.y() <= head.y() + 0.2 * H);
    const double foot = std::min(jpos(s, "ankle_l").y(), jpos(s, "ankle_r").y());
    CHECK(foot - ymin < 0.08 * H);
    CHECK(std::max(jpos(s, "ankle_l").y(), jpos(s, "ankle_r").y()) - ymin < 0.12 * H);
  } else {
    // the head in front of the body; all four feet reach the ground
    CHECK((head - jpos(s, "chest")).dot(c.front) > 0);
    CHECK((jpos(s, "chest") - jpos(s, "pelvis")).dot(c.front) > 0);
    for (const char* f : {"forefoot_l", "forefoot_r", "hindfoot_l", "hindfoot_r"})
      CHECK(jpos(s, f).y() - ymin < 0.1 * H);
    const double low = std::min(
        {jpos(s, "forefoot_l").y(), jpos(s, "forefoot_r").y(), jpos(s, "hindfoot_l").y(), jpos(s, "hindfoot_r").y()});
    CHECK(low - ymin < 0.06 * H);
  }
}

}  // namespace

TEST_CASE("embed: real humans (knight, homer arms down, elephant, cheburashka, armadillo)") {
  check_real({"decimated-knight.off", chibi::TemplateKind::human, V3(0, 0, 1), true});
  check_real({"homer.obj", chibi::TemplateKind::human, V3(0, 0, 1), true});
  check_real({"elephant.obj", chibi::TemplateKind::human, V3(0, 0, 1), true});
  check_real({"cheburashka.obj", chibi::TemplateKind::human, V3(0, 0, 1), false});  // not modelled mirror-symmetric
  check_real({"armadillo.obj", chibi::TemplateKind::human, V3(0, 0, 1), false});
}

TEST_CASE("embed: real quadrupeds (cow facing +x, spot facing -z, open camel)") {
  check_real({"cow.obj", chibi::TemplateKind::quadruped, V3(1, 0, 0), true});
  check_real({"spot.obj", chibi::TemplateKind::quadruped, V3(0, 0, -1), true});
  check_real({"camel_b.obj", chibi::TemplateKind::quadruped, V3(0, 0, 1), true});
}

TEST_CASE("embed: holes and extra pieces do not matter (homer with the scalp and a sole cut away, plus a box)") {
  const auto path = ::chibi_test::real_mesh("homer.obj");
  if (path.empty()) return;
  const auto file = chibi::io::read_mesh(path);
  chibi::MeshData<double> closed;
  closed.V = file.V;
  closed.F = file.F;
  const double ymin = closed.V.col(1).minCoeff(), ymax = closed.V.col(1).maxCoeff(), H = ymax - ymin;
  const double xmid = 0.5 * (closed.V.col(0).minCoeff() + closed.V.col(0).maxCoeff());
  // cut: faces above 95% of the height (an open scalp) and under the left foot (its sole)
  std::vector<int> keep;
  for (Eigen::Index f = 0; f < closed.F.rows(); ++f) {
    V3 c = V3::Zero();
    for (int k = 0; k < 3; ++k) c += closed.V.row(closed.F(f, k)).transpose() / 3.0;
    const bool scalp = c.y() > ymax - 0.05 * H, sole = c.y() < ymin + 0.025 * H && c.x() > xmid;
    if (!scalp && !sole) keep.push_back(static_cast<int>(f));
  }
  const auto extra = box(V3(xmid + 0.6 * H, ymin, 0.45), V3(xmid + 0.7 * H, ymin + 0.1 * H, 0.55));
  chibi::MeshData<double> m;
  m.V.resize(closed.V.rows() + 8, 3);
  m.V << closed.V, extra.V;
  m.F.resize(static_cast<Eigen::Index>(keep.size()) + 12, 3);
  for (std::size_t i = 0; i < keep.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = closed.F.row(keep[i]);
  for (int f = 0; f < 12; ++f)
    m.F.row(static_cast<Eigen::Index>(keep.size()) + f) = extra.F.row(f).array() + static_cast<int>(closed.V.rows());
  REQUIRE(m.F.rows() < closed.F.rows());
  const auto r = chibi::embed(m);
  INFO(chibi::embed_report(r));
  CHECK(r.chosen == chibi::TemplateKind::human);
  CHECK(r.ambiguous_cells > 0);  // the holes were seen
  CHECK(r.pieces >= 2);          // and the box
  CHECK(r.front.isApprox(V3(0, 0, 1)));
  for (const auto& j : r.skeleton.joints) {
    INFO(j.name);
    CHECK(winding(closed, j.position) > 0.5);  // inside the intact character
    if (j.side == chibi::Side::left) CHECK(j.position.x() > xmid);
    if (j.side == chibi::Side::right) CHECK(j.position.x() < xmid);
  }
}

TEST_CASE("embed: the elephant's skeleton agrees with its reference skeleton (elephant.tgf)") {
  const auto mpath = ::chibi_test::real_mesh("elephant.obj");
  const auto tpath = ::chibi_test::real_mesh("elephant.tgf");
  if (mpath.empty() || tpath.empty()) return;
  const auto file = chibi::io::read_mesh(mpath);
  chibi::MeshData<double> m;
  m.V = file.V;
  m.F = file.F;
  const double H = m.V.col(1).maxCoeff() - m.V.col(1).minCoeff();
  const auto r = chibi::embed(m, chibi::TemplateKind::human);
  // every embedded joint is near the reference skeleton (its joints and bones)
  std::ifstream in(tpath);
  std::vector<V3> J;
  std::vector<std::pair<int, int>> B;
  std::string line;
  int part = 0;
  while (std::getline(in, line)) {
    if (line.rfind("#", 0) == 0) {
      ++part;
      continue;
    }
    std::istringstream ss(line);
    if (part == 0) {
      int i;
      double x, y, z;
      if (ss >> i >> x >> y >> z) J.push_back(V3(x, y, z));
    } else if (part == 1) {
      int a, b;
      if (ss >> a >> b) B.push_back({a - 1, b - 1});
    }
  }
  REQUIRE(J.size() > 10);
  REQUIRE(B.size() > 10);
  auto dist_to_reference = [&](const V3& p) {
    double best = 1e300;
    for (const auto& [a, b] : B) {
      const V3 d = J[static_cast<std::size_t>(b)] - J[static_cast<std::size_t>(a)];
      const double t = std::clamp((p - J[static_cast<std::size_t>(a)]).dot(d) / d.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (J[static_cast<std::size_t>(a)] + t * d - p).norm());
    }
    return best;
  };
  for (const auto& j : r.skeleton.joints) {
    INFO(j.name);
    CHECK(dist_to_reference(j.position) < 0.1 * H);
  }
}

TEST_CASE("a flat or degenerate mesh is refused with advice, never a crash") {
  chibi::MeshData<double> m;
  SUBCASE("one triangle") {
    m.V.resize(3, 3);
    m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
    m.F.resize(1, 3);
    m.F << 0, 1, 2;
  }
  SUBCASE("a flat grid in z = 0") {
    const int k = 6;
    m.V.resize(k * k, 3);
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < k; ++j) m.V.row(i * k + j) << i, j, 0;
    m.F.resize(2 * (k - 1) * (k - 1), 3);
    int f = 0;
    for (int i = 0; i + 1 < k; ++i)
      for (int j = 0; j + 1 < k; ++j) {
        m.F.row(f++) << i * k + j, (i + 1) * k + j, i * k + j + 1;
        m.F.row(f++) << (i + 1) * k + j, (i + 1) * k + j + 1, i * k + j + 1;
      }
  }
  SUBCASE("all vertices equal") {
    m.V = Eigen::MatrixXd::Ones(4, 3);
    m.F.resize(2, 3);
    m.F << 0, 1, 2, 0, 2, 3;
  }
  for (auto kind : {chibi::TemplateKind::automatic, chibi::TemplateKind::human, chibi::TemplateKind::quadruped}) {
    try {
      chibi::embed(m, kind);
      FAIL("a flat mesh was embedded");
    } catch (const chibi::Error& e) {
      CHECK(e.code() == chibi::ErrorCode::embedding_failed);
      CHECK(std::string(e.what()).find("flat") != std::string::npos);
      CHECK(std::string(e.what()).find("--skeleton") != std::string::npos);
    }
  }
}

// ---------------------------------------------------------------- low-poly box characters

namespace {

/// A character made of separate boxes (each its own closed piece, faces touching or a little
/// apart, as low-poly game models are often built), with the boxes kept as the ground truth.
struct BoxMan {
  chibi::MeshData<double> mesh;
  std::vector<std::pair<std::string, Eigen::AlignedBox3d>> parts;
  void add(const std::string& role, const V3& centre, const V3& size) {
    const auto b = box(centre - 0.5 * size, centre + 0.5 * size);
    const Eigen::Index v0 = mesh.V.rows(), f0 = mesh.F.rows();
    mesh.V.conservativeResize(v0 + 8, 3);
    mesh.F.conservativeResize(f0 + 12, 3);
    mesh.V.bottomRows(8) = b.V;
    mesh.F.bottomRows(12) = b.F.array() + static_cast<int>(v0);
    parts.push_back({role, Eigen::AlignedBox3d(centre - 0.5 * size, centre + 0.5 * size)});
  }
  const Eigen::AlignedBox3d& part(const std::string& role) const {
    for (const auto& p : parts)
      if (p.first == role) return p.second;
    return parts.front().second;
  }
};

/// Height 7.6 (head 1.6): head, torso and legs touching; the arms as given.
BoxMan box_man(const V3& arm_centre, const V3& arm_size) {
  BoxMan m;
  m.add("head", V3(0, 6.8, 0), V3(1.4, 1.6, 1.4));
  m.add("torso", V3(0, 4.5, 0), V3(2.0, 3.0, 1.0));
  m.add("arm_l", V3(arm_centre.x(), arm_centre.y(), arm_centre.z()), arm_size);
  m.add("arm_r", V3(-arm_centre.x(), arm_centre.y(), arm_centre.z()), arm_size);
  m.add("leg_l", V3(0.5, 1.5, 0), V3(0.8, 3.0, 0.8));
  m.add("leg_r", V3(-0.5, 1.5, 0), V3(0.8, 3.0, 0.8));
  return m;
}

/// Minecraft proportions (head 8 by 8 by 8, torso 8 wide, 12 tall and 4 deep, arms and legs 4 by 12
/// by 4), every box touching the next: the head is as wide as the torso and twice as deep, so its
/// top corners end branches of the curve skeleton as long as the arms' own beyond the body.
BoxMan minecraft_man(bool t_pose) {
  BoxMan m;
  m.add("head", V3(0, 28, 0), V3(8, 8, 8));
  m.add("torso", V3(0, 18, 0), V3(8, 12, 4));
  for (double side : {1.0, -1.0})
    m.add(side > 0 ? "arm_l" : "arm_r", t_pose ? V3(10 * side, 22, 0) : V3(6 * side, 18, 0),
          t_pose ? V3(12, 4, 4) : V3(4, 12, 4));
  m.add("leg_l", V3(2, 6, 0), V3(4, 12, 4));
  m.add("leg_r", V3(-2, 6, 0), V3(4, 12, 4));
  return m;
}

/// Every joint in the box it belongs to (within `tol` of the height), the neck within 5% of the
/// height of the head box's base, the head joint in the head's upper part. The man is built +Y up;
/// `turn` (degrees about up) and `z_up` (up = +Z, the figure's +Y taken to +Z) place it in the
/// mesh's frame, and the joints are taken back before they are checked.
void check_box_man(const BoxMan& m, double turn = 0, bool z_up = false) {
  const Eigen::Matrix3d R =
      (z_up ? Eigen::Matrix3d(Eigen::AngleAxisd(0.5 * kPi, V3::UnitX())) : Eigen::Matrix3d::Identity()) *
      Eigen::AngleAxisd(turn * kPi / 180, V3::UnitY()).toRotationMatrix();
  chibi::MeshData<double> mesh = m.mesh;
  mesh.V = (m.mesh.V * R.transpose()).eval();
  chibi::EmbedOptions<double> opts;
  opts.up = z_up ? chibi::Axis::pos_z : chibi::Axis::pos_y;
  const auto r = chibi::embed(mesh, chibi::TemplateKind::human, opts);
  INFO(chibi::embed_report(r));
  const double H = m.mesh.V.col(1).maxCoeff() - m.mesh.V.col(1).minCoeff(), tol = 0.02 * H;
  auto at = [&](const std::string& joint) { return V3(R.transpose() * jpos(r.skeleton, joint)); };
  auto in = [&](const std::string& joint, const std::string& part) {
    Eigen::AlignedBox3d b = m.part(part);
    b.extend(b.min() - V3::Constant(tol)).extend(b.max() + V3::Constant(tol));
    INFO(joint << " in " << part << ": " << at(joint).transpose());
    CHECK(b.contains(at(joint)));
  };
  const Eigen::AlignedBox3d head = m.part("head");
  INFO("neck " << at("neck").transpose());
  CHECK(std::abs(at("neck").y() - head.min().y()) < 0.05 * H);
  in("head", "head");
  CHECK(at("head").y() > head.max().y() - 0.15 * head.sizes().y());
  in("chest", "torso");
  in("spine", "torso");
  in("pelvis", "torso");
  // the arms and legs: each wrist and elbow in one arm box, each knee and ankle in one leg box,
  // the two sides in different boxes
  for (const char* limb : {"arm", "leg"}) {
    const bool arm = limb[0] == 'a';
    const std::string a = arm ? "wrist" : "ankle", b = arm ? "elbow" : "knee";
    int box_of[2] = {-1, -1};
    for (int side = 0; side < 2; ++side) {
      const std::string sfx = side == 0 ? "_l" : "_r";
      for (int k = 0; k < 2; ++k) {
        Eigen::AlignedBox3d bx = m.part(std::string(limb) + (k == 0 ? "_l" : "_r"));
        bx.extend(bx.min() - V3::Constant(tol)).extend(bx.max() + V3::Constant(tol));
        if (bx.contains(at(a + sfx)) && bx.contains(at(b + sfx))) box_of[side] = k;
      }
      INFO(a << sfx << " " << at(a + sfx).transpose() << ", " << b << sfx << " " << at(b + sfx).transpose());
      CHECK(box_of[side] >= 0);
    }
    CHECK(box_of[0] != box_of[1]);
  }
}

}  // namespace

TEST_CASE("embed: the links between solid cells go both ways (a box man turned 30 degrees, its boxes touching)") {
  // turned, the head's and the arms' corners overhang the torso's edges: a torso cell with no cut
  // step near it linked diagonally to every solid neighbour, while the head's cell beside it, next
  // to the cut faces, found no way back through solid cells. The head and the arms were then part
  // of the torso's piece seen from the torso only: never joined, and a path from the head could
  // not leave it (the legs were not found apart)
  const BoxMan m = box_man(V3(1.3, 4.3, 0), V3(0.6, 2.8, 0.6));
  chibi::MeshData<double> mesh = m.mesh;
  mesh.V = (m.mesh.V * Eigen::AngleAxisd(kPi / 6, V3::UnitY()).toRotationMatrix().transpose()).eval();
  const auto V = verts(mesh);
  const auto F = faces(mesh);
  const chibi::geometry::WindingTree tree(V, F);
  chibi::detail::EmbedSpace s;
  chibi::detail::build_space_voxels(s, V, F, tree, 96);
  CHECK(s.joined == 5);  // the head, two arms and two legs, each its own piece, joined to the torso
  std::size_t links = 0, one_way = 0;
  for (int u = 0; u < s.sg.size(); ++u)
    s.sg.for_neighbors(u, [&](int v, float) {
      bool back = false;
      s.sg.for_neighbors(v, [&](int w, float) { back = back || w == u; });
      ++links;
      one_way += !back;
    });
  CHECK(links > 0);
  CHECK(one_way == 0);
  // every cell is reached from the top of the head (the centred paths leave it)
  const int top = s.voxel_at(V3(Eigen::AngleAxisd(kPi / 6, V3::UnitY()) * V3(0, m.part("head").max().y() - 0.1, 0)));
  REQUIRE(top >= 0);
  const std::vector<int> par = chibi::detail::centred_tree(s.sg, top);
  std::size_t reached = 1;
  for (int x : par) reached += x >= 0;
  CHECK(reached == std::size_t(s.sg.size()));
}

TEST_CASE("embed: low-poly box men (separate touching boxes, T-pose, arms against the body, wings)") {
  SUBCASE("T-pose: the arms' boxes touch the torso's sides, the head's and the legs' touch it too") {
    // each box is its own piece; the faces that touch are cut like a gap thinner than a cell and the
    // pieces joined again where they meet the body; the head's base is the step from the torso's
    // section to the head's (there is no narrower neck)
    check_box_man(box_man(V3(2.2, 5.6, 0), V3(2.4, 0.6, 0.6)));
  }
  SUBCASE("arms hanging, their boxes touching the torso along their whole length") {
    // joined at the top of the contact (the shoulder), so the arms stay limbs
    const BoxMan m = box_man(V3(1.3, 4.3, 0), V3(0.6, 2.8, 0.6));
    check_box_man(m);
    // turned 30 degrees: the boxes mirror front to back as well as left to right, and an arm box's
    // top corner and the other arm's hand passed for a mirror pair front to back; the plane the
    // hands are mirrored about is the one the legs lie on either side of
    check_box_man(m, 30);
    check_box_man(m, 30, true);
  }
  SUBCASE(
      "arms hanging a little off a box torso narrower in depth than the head (blocky_down), facing +Z, turned, Z up") {
    // the head box (1.4 deep) is the solid's thickest part, so the tree's centre, from which the
    // branches are measured, is inside it and the head's own branch is short: it counts from the
    // chest (a corner of the torso's top was taken for the head, the neck 6.5% of the height low)
    const BoxMan m = box_man(V3(1.5, 4.4, 0), V3(0.6, 2.6, 0.6));
    check_box_man(m);
    check_box_man(m, 90);
    check_box_man(m, 0, true);
    // turned 30 degrees, the best layout has a hand on the top inner corner of an arm box (its
    // branch enters the torso through the join at the arm's top) and is refused for arms of
    // unequal length; the next best with the same head and feet has the hands at the arms' ends
    check_box_man(m, 30);
    check_box_man(m, 30, true);
  }
  SUBCASE("wings: two thin plates a little behind the back, wider than the arms, which hang a little off the body") {
    // the plates end in leaves like the hands; an arm is not much thinner than a leg, a plate is
    BoxMan m = box_man(V3(1.6, 4.6, 0), V3(0.6, 2.4, 0.6));
    m.add("wing", V3(1.8, 6.0, -0.8), V3(3.0, 2.0, 0.15));
    m.add("wing", V3(-1.8, 6.0, -0.8), V3(3.0, 2.0, 0.15));
    check_box_man(m);
  }
}

TEST_CASE("embed: Minecraft-like men (head wider than the torso), T-pose and arms down, turned, Z up") {
  // the head box's top corners end branches as long as the arms' beyond the body; an arm is a tube
  // (it reaches several of its own radii beyond its branch's start), a box corner a cone (about 1.5);
  // the paths to both arms part inside the head, above its base, so the neck is the foot of the
  // radius's step up to the head below that; and the boxes mirror front to back as well as left to
  // right, so the hands are tested against the mirror plane that suits them
  for (const bool t_pose : {true, false}) {
    const BoxMan m = minecraft_man(t_pose);
    for (const double turn : {0.0, 30.0, 90.0})
      for (const bool z_up : {false, true}) {
        if (z_up && turn == 90.0) continue;
        CAPTURE(t_pose);
        CAPTURE(turn);
        CAPTURE(z_up);
        check_box_man(m, turn, z_up);
      }
  }
}
