// Every stage survives any mesh the readers accept (issue 12 point 1, issue 14 point 3): the
// whole pipeline read -> check -> embed -> heat weights -> stylize -> write, run as chibify runs
// it, on shapes that are not characters or are characters in a hostile form (flat, zero volume,
// degenerate faces, a ball, a torus, many legs, a far vertex, two characters far apart, extreme
// scales). Each case ends in a valid result (finite, written and read back) or in a chibi::Error
// whose code and message name the real cause; a signal, std::bad_alloc or a hang fails the suite.
// The same shapes also go through the weights and the stylization with a skeleton of the user's
// (the human template stretched over the bounding box), which must end the same way.
#include "support/figures.hpp"
#include "support/fixtures.hpp"

#include <chibi/chibi.hpp>
#include <chibi/samples/samples.hpp>

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace {

using V3 = Eigen::Vector3d;
using Mesh = chibi::MeshData<double>;
using chibi_test::join;
using chibi_test::mesh_of;

// ---- shapes

/// A closed axis-aligned box, outward.
Mesh box(const V3& lo, const V3& hi) {
  std::vector<V3> v;
  for (int i = 0; i < 8; ++i) v.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  return mesh_of(v, {{0, 2, 1},
                     {1, 2, 3},
                     {4, 5, 6},
                     {5, 7, 6},
                     {0, 1, 4},
                     {1, 5, 4},
                     {2, 6, 3},
                     {3, 6, 7},
                     {0, 4, 2},
                     {2, 4, 6},
                     {1, 3, 5},
                     {3, 7, 5}});
}

Mesh flat_grid(int k) {
  std::vector<V3> v;
  std::vector<std::array<int, 3>> f;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) v.emplace_back(i, j, 0);
  for (int i = 0; i + 1 < k; ++i)
    for (int j = 0; j + 1 < k; ++j) {
      f.push_back({i * k + j, (i + 1) * k + j, i * k + j + 1});
      f.push_back({(i + 1) * k + j, (i + 1) * k + j + 1, i * k + j + 1});
    }
  return mesh_of(v, f);
}

/// Ten separate triangles along x, each tilted out of the others' plane: a bounding box of
/// 10 by 1 by 1 that encloses nothing.
Mesh line_of_triangles() {
  std::vector<V3> v;
  std::vector<std::array<int, 3>> f;
  for (int i = 0; i < 10; ++i) {
    v.emplace_back(i, 0, 0);
    v.emplace_back(i + 0.5, 1, 0);
    v.emplace_back(i + 0.5, 0, 1);
    f.push_back({3 * i, 3 * i + 1, 3 * i + 2});
  }
  return mesh_of(v, f);
}

/// The corners of a cube, every face of zero area (a repeated corner or three corners on a line).
Mesh only_degenerate_faces() {
  Mesh m = box(V3(0, 0, 0), V3(1, 1, 1));
  m.V.conservativeResize(9, 3);
  m.V.row(8) << 0.5, 0, 0;  // on the edge from corner 0 to corner 1
  m.F.resize(5, 3);
  m.F << 0, 0, 7, 3, 5, 3, 6, 6, 6, 0, 8, 1, 2, 2, 4;
  return m;
}

/// A torus around the y axis (major radius R, minor r), outward.
Mesh torus(double R, double r, int n = 32, int m = 16) {
  const double pi = 3.14159265358979323846;
  std::vector<V3> v;
  std::vector<std::array<int, 3>> f;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double a = 2 * pi * i / n, b = 2 * pi * j / m;
      v.emplace_back((R + r * std::cos(b)) * std::cos(a), r * std::sin(b), (R + r * std::cos(b)) * std::sin(a));
    }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const int a = i * m + j, b = ((i + 1) % n) * m + j, c = ((i + 1) % n) * m + (j + 1) % m, d = i * m + (j + 1) % m;
      f.push_back({a, d, c});
      f.push_back({a, c, b});
    }
  return mesh_of(v, f);
}

/// A centipede: a long box body on ten legs (five a side), overlapping boxes.
Mesh centipede() {
  Mesh m = box(V3(0, 1.0, 0), V3(10, 1.6, 1));
  for (int i = 0; i < 5; ++i)
    for (int side = 0; side < 2; ++side) {
      const double x = 0.8 + 2.0 * i, z = side ? 0.75 : 0.05;
      m = join(m, box(V3(x - 0.15, 0, z), V3(x + 0.15, 1.2, z + 0.2)));
    }
  return m;
}

Mesh human(double scale = 1.0) {
  Mesh m = chibi::samples::human<double>().mesh;
  m.V *= scale;
  return m;
}

// ---- the pipeline, as chibify runs it

struct Outcome {
  bool ok = false;
  std::string stage;  ///< where it ended: "read", "check", "embed", "weights", "stylize", "write", "done"
  chibi::ErrorCode code = chibi::ErrorCode::invalid_argument;
  std::string message;
};

std::string write_obj(const Mesh& m, const std::string& tag) {
  const auto dir = chibi_test::temp_dir("degenerate_" + tag);
  const std::string path = (dir / "in.obj").string();
  chibi::io::write_mesh(path, chibi::io::make_mesh_file(m.V, m.F));
  return path;
}

/// Weights, one stylization and the write of the result (checked finite and read back).
void stylize_and_write(const Mesh& mesh, const chibi::io::MeshFile& file, const chibi::Skeleton<double>& skel,
                       const std::string& out_path, Outcome& o) {
  o.stage = "weights";
  chibi::Stylizer<double> st(mesh, skel);
  o.stage = "stylize";
  chibi::StylizeParams<double> p;
  p.proportions.head_ratio = 2.5;
  const auto r = st.run(p);
  REQUIRE(r.V.rows() == mesh.V.rows());
  CHECK(r.V.allFinite());
  o.stage = "write";
  chibi::io::write_mesh(out_path, file, r.V);
  const auto back = chibi::io::read_mesh(out_path);
  CHECK(back.V.rows() == mesh.V.rows());
  o.stage = "done";
  o.ok = true;
}

/// read -> check -> embed (automatic, then human and quadruped when automatic refuses) -> weights
/// -> stylize -> write. Only a chibi::Error may stop it.
Outcome run_file(const std::string& path, chibi::EmbedOptions<double> eo = {}) {
  Outcome o;
  try {
    o.stage = "read";
    const auto file = chibi::io::read_mesh(path);
    o.stage = "check";
    const Mesh mesh = chibi::to_mesh_data<double>(file);
    (void)chibi::check(mesh);
    o.stage = "embed";
    chibi::Skeleton<double> skel;
    bool embedded = false;
    for (auto kind : {chibi::TemplateKind::automatic, chibi::TemplateKind::human, chibi::TemplateKind::quadruped}) {
      try {
        skel = chibi::embed(mesh, kind, eo).skeleton;
        embedded = true;
        break;
      } catch (const chibi::Error& e) {
        if (kind == chibi::TemplateKind::automatic) o.code = e.code(), o.message = e.what();  // report the first
        if (kind == chibi::TemplateKind::quadruped) throw chibi::Error(o.code, o.message);
      }
    }
    REQUIRE(embedded);
    stylize_and_write(mesh, file, skel, path + ".sd.obj", o);
  } catch (const chibi::Error& e) {
    o.ok = false;
    o.code = e.code();
    o.message = e.what();
  }
  return o;
}

Outcome run_mesh(const Mesh& m, const std::string& tag, chibi::EmbedOptions<double> eo = {}) {
  return run_file(write_obj(m, tag), eo);
}

/// The weights and the stylization with a skeleton of the user's: the human template stretched
/// over the mesh's bounding box (any stage may refuse, with a chibi::Error).
Outcome run_with_template(const Mesh& m, const std::string& tag) {
  Outcome o;
  try {
    auto skel = chibi::human_template<double>();
    V3 lo = m.V.colwise().minCoeff().transpose(), hi = m.V.colwise().maxCoeff().transpose();
    V3 tlo = V3::Constant(1e300), thi = -tlo;
    for (const auto& j : skel.joints) tlo = tlo.cwiseMin(j.position), thi = thi.cwiseMax(j.position);
    for (auto& j : skel.joints)
      for (int a = 0; a < 3; ++a)
        j.position[a] = lo[a] + (hi[a] - lo[a]) * (j.position[a] - tlo[a]) / (thi[a] - tlo[a]);
    const std::string path = write_obj(m, tag + "_skel");
    stylize_and_write(m, chibi::io::make_mesh_file(m.V, m.F), skel, path + ".sd.obj", o);
  } catch (const chibi::Error& e) {
    o.ok = false;
    o.code = e.code();
    o.message = e.what();
  }
  return o;
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

/// A refused embedding with advice whose message holds `why`.
void check_refused(const Outcome& o, const std::string& why) {
  CHECK_FALSE(o.ok);
  CHECK(o.stage == "embed");
  CHECK(o.code == chibi::ErrorCode::embedding_failed);
  CHECK_MESSAGE(has(o.message, why), o.message);
  CHECK_MESSAGE(has(o.message, "--skeleton"), o.message);
}

}  // namespace

TEST_CASE("degenerate: a single triangle is refused as flat; with a skeleton of the user's it stylizes") {
  const Mesh m = mesh_of({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}});
  check_refused(run_mesh(m, "triangle"), "flat or degenerate (bounding box 1 by 1 by 0)");
  CHECK(run_with_template(m, "triangle").ok);
}

TEST_CASE("degenerate: a flat grid is refused as flat; with a skeleton of the user's it stylizes") {
  const Mesh m = flat_grid(6);
  check_refused(run_mesh(m, "grid"), "flat or degenerate (bounding box 5 by 5 by 0)");
  CHECK(run_with_template(m, "grid").ok);
}

TEST_CASE("degenerate: a line of triangles encloses nothing") {
  const Mesh m = line_of_triangles();
  const auto o = run_mesh(m, "line");
  check_refused(o, "encloses almost no volume");
  CHECK(has(o.message, "its faces enclose nothing"));
  CHECK(run_with_template(m, "line").ok);
}

TEST_CASE("degenerate: a mesh of only degenerate faces encloses nothing (was a crash in index_tree)") {
  const Mesh m = only_degenerate_faces();
  const auto o = run_mesh(m, "degfaces");
  check_refused(o, "encloses almost no volume at this resolution (0 solid cells");
  CHECK(has(o.message, "zero-area faces"));
  CHECK(run_with_template(m, "degfaces").ok);
}

TEST_CASE("degenerate: all four vertices equal") {
  const Mesh m = mesh_of({{1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}}, {{0, 1, 2}, {0, 2, 3}});
  check_refused(run_mesh(m, "equal"), "bounding box 0 by 0 by 0");
  // the template stretched over a point has bones of zero length
  const auto t = run_with_template(m, "equal");
  CHECK(t.code == chibi::ErrorCode::invalid_skeleton);
  CHECK(has(t.message, "zero length"));
}

TEST_CASE("degenerate: equal face corners and a vertex in no face (was std::bad_alloc in voxelize)") {
  // the box of all vertices is not flat, the box of the faces is a point
  const Mesh m = mesh_of({{1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {5, 6, 7}}, {{0, 1, 2}});
  check_refused(run_mesh(m, "equal_unused"), "bounding box 0 by 0 by 0");
  CHECK(run_with_template(m, "equal_unused").ok);
}

TEST_CASE("degenerate: a concave polygon and four coplanar vertices, from OBJ files, are refused as flat") {
  const auto dir = chibi_test::temp_dir("degenerate_obj");
  std::ofstream(dir / "concave.obj") << "v 0 0 0\nv 4 0 0\nv 4 4 0\nv 2 1 0\nv 0 4 0\nf 1 2 3 4 5\n";
  std::ofstream(dir / "coplanar.obj") << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\nf 1 2 4\n";
  check_refused(run_file((dir / "concave.obj").string()), "flat or degenerate (bounding box 4 by 4 by 0)");
  check_refused(run_file((dir / "coplanar.obj").string()), "flat or degenerate (bounding box 1 by 1 by 0)");
}

TEST_CASE("degenerate: a closed sphere finds no layout; it is not said to enclose no volume") {
  for (int res : {32, 48, 96}) {
    chibi::EmbedOptions<double> eo;
    eo.resolution = res;
    for (int levels : {1, 3}) {
      const auto o = run_mesh(chibi_test::icosphere(levels), "sphere", eo);
      INFO("resolution " << res << ", " << levels << " subdivisions: " << o.message);
      check_refused(o, "");
      CHECK_FALSE(has(o.message, "no solid"));
      CHECK_FALSE(has(o.message, "volume"));
      CHECK((has(o.message, "no human or quadruped layout was found") ||
             has(o.message, "neither a standing human nor a quadruped")));
    }
  }
  // at 32 cells the one-subdivision sphere's skeleton is a single branch: named as such
  chibi::EmbedOptions<double> eo;
  eo.resolution = 32;
  CHECK(has(run_mesh(chibi_test::icosphere(1), "sphere", eo).message, "the shape has no extremities"));
}

TEST_CASE("degenerate: a cube, a torus and a ten-legged centipede are not characters") {
  for (const auto& [m, tag] : {std::pair<Mesh, std::string>{box(V3(0, 0, 0), V3(1, 1, 1)), "cube"},
                               {torus(1.0, 0.3), "torus"},
                               {centipede(), "centipede"}}) {
    const auto o = run_mesh(m, tag);
    INFO(tag);
    check_refused(o, "");
    CHECK_FALSE(has(o.message, "no solid"));
  }
}

TEST_CASE("degenerate: the sample human plus one vertex at 1e30 (was a crash in index_tree)") {
  const Mesh h = human();
  const int far = static_cast<int>(h.V.rows());
  // the far vertex in a triangle of its own, then in a face with two of the character's vertices
  const auto a = run_mesh(join(h, mesh_of({{1e30, 1e30, 1e30}, {0, 0, 0}, {0, 0.01, 0}}, {{0, 1, 2}})), "far_piece");
  Mesh m = h;
  m.V.conservativeResize(m.V.rows() + 1, 3);
  m.V.row(far) << 1e30, 1e30, 1e30;
  m.F.conservativeResize(m.F.rows() + 1, 3);
  m.F.row(m.F.rows() - 1) << 0, 1, far;
  const auto b = run_mesh(m, "far_vertex");
  for (const auto& o : {a, b}) {
    check_refused(o, "vertex " + std::to_string(far) + " lies 1.73");
    CHECK(has(o.message, "e+30 from the rest of the mesh"));
    CHECK(has(o.message, "remove it"));
  }
}

TEST_CASE("degenerate: two sample humans 1000 apart in one mesh (was a crash; then 'flat')") {
  Mesh a = human(), b = human();
  b.V.col(0).array() += 1000.0;
  const auto o = run_mesh(join(a, b), "two_humans");
  check_refused(o, "its 2 pieces lie far apart");
  CHECK(has(o.message, "embed one character at a time"));
  CHECK_FALSE(has(o.message, "flat"));
}

TEST_CASE("degenerate: the sample human at 1e-6, 1 and 1e6 goes through the whole pipeline") {
  for (double s : {1e-6, 1.0, 1e6}) {
    INFO("scale " << s);
    CHECK(run_mesh(human(s), "human_scale").ok);
  }
}

TEST_CASE("degenerate: huge coordinates (1e300) are embedded, then refused by name by the stylization") {
  const auto o = run_mesh(human(1e300), "human_1e300");
  CHECK_FALSE(o.ok);
  CHECK(o.stage == "weights");  // the Stylizer's constructor, before the weights
  CHECK(o.code == chibi::ErrorCode::invalid_mesh);
  CHECK(has(o.message, "beyond the 1.309356243e+151 the stylization can square"));
  CHECK(has(o.message, "scale the mesh down"));
  // a unit cube moved to 1e300: its corners round to one point
  Mesh c = box(V3(0, 0, 0), V3(1, 1, 1));
  c.V.array() += 1e300;
  check_refused(run_mesh(c, "cube_1e300"), "bounding box 0 by 0 by 0");
}

TEST_CASE("degenerate: embedding and heat weights do not depend on a power-of-two scale up to 1e300") {
  const Mesh h = human();
  const auto r1 = chibi::embed(h);
  const auto w1 = chibi::heat_weights(h, r1.skeleton);
  for (double s : {std::ldexp(1.0, 900), std::ldexp(1.0, -400), std::ldexp(1.0, 70)}) {
    INFO("scale " << s);
    Mesh m = h;
    m.V *= s;
    const auto r = chibi::embed(m);
    REQUIRE(r.skeleton.joints.size() == r1.skeleton.joints.size());
    for (std::size_t j = 0; j < r.skeleton.joints.size(); ++j)
      CHECK((r.skeleton.joints[j].position / s - r1.skeleton.joints[j].position).norm() < 1e-9);
    auto sk = r1.skeleton;
    for (auto& j : sk.joints) j.position *= s;
    const auto w = chibi::heat_weights(m, sk);
    REQUIRE(w.W.rows() == w1.W.rows());
    CHECK((w.W - w1.W).cwiseAbs().maxCoeff() < 1e-9);
  }
}

TEST_CASE("degenerate: the stylization takes 1e150 and refuses 1e200 by name, in double and float") {
  auto smp = chibi::samples::human<double>();
  chibi::StylizeParams<double> p;
  p.proportions.head_ratio = 2.5;
  for (double s : {1e150, 1e200}) {
    Mesh m = smp.mesh;
    m.V *= s;
    auto sk = smp.skeleton;
    for (auto& j : sk.joints) j.position *= s;
    if (s < 1e151) {
      chibi::Stylizer<double> st(m, sk);
      CHECK(st.run(p).V.allFinite());
    } else {
      CHECK_THROWS_WITH_AS(chibi::Stylizer<double>(m, sk), doctest::Contains("scale the mesh down"),
                           chibi::InvalidInput);
    }
  }
  auto f = chibi::samples::human<float>();
  f.mesh.V *= 1e18f;
  CHECK_THROWS_WITH_AS(chibi::Stylizer<float>(f.mesh, f.skeleton), doctest::Contains("beyond the 1.8"),
                       chibi::InvalidInput);
}
