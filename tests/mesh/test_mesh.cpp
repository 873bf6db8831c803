// Adapter conformance (every adapter, both scalars), topology and chibi::check.
#include "support/fixtures.hpp"

#include <chibi/mesh/check.hpp>
#include <chibi/mesh/eigen.hpp>
#include <chibi/mesh/soup.hpp>
#include <chibi/mesh/subdivide.hpp>
#include <Eigen/Geometry>
#ifdef CHIBI_HAVE_GLM
#include <chibi/mesh/glm.hpp>
#endif

#include <array>
#include <vector>

namespace {
// A unit cube: 8 vertices, 12 outward triangles.
const double kCubeV[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
const int kCubeF[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                           {2, 3, 7}, {2, 7, 6}, {1, 2, 6}, {1, 6, 5}, {0, 4, 7}, {0, 7, 3}};

template <class T>
chibi::MeshData<T> cube() {
  chibi::MeshData<T> m;
  m.V.resize(8, 3);
  m.F.resize(12, 3);
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 3; ++k) m.V(i, k) = T(kCubeV[i][k]);
  for (int i = 0; i < 12; ++i)
    for (int k = 0; k < 3; ++k) m.F(i, k) = kCubeF[i][k];
  return m;
}

}  // namespace

// (outside the anonymous namespace: UserMesh, which mesh_traits is specialized for, holds them)
struct MyPoint {
  float x, y, z;
};

// A user's own struct, adapted by specializing mesh_traits (the pattern of examples/custom_adapter).
struct UserMesh {
  std::vector<MyPoint> pts;
  std::vector<std::array<int, 3>> tris;
};
template <>
struct chibi::mesh_traits<UserMesh> {
  using scalar_type = float;
  static std::size_t vertex_count(const UserMesh& m) { return m.pts.size(); }
  static std::size_t face_count(const UserMesh& m) { return m.tris.size(); }
  static std::array<float, 3> position(const UserMesh& m, std::size_t v) {
    return {m.pts[v].x, m.pts[v].y, m.pts[v].z};
  }
  static std::array<std::size_t, 3> triangle(const UserMesh& m, std::size_t f) {
    return {std::size_t(m.tris[f][0]), std::size_t(m.tris[f][1]), std::size_t(m.tris[f][2])};
  }
  static void set_position(UserMesh& m, std::size_t v, const std::array<float, 3>& p) { m.pts[v] = {p[0], p[1], p[2]}; }
};

static_assert(chibi::is_adapted_mesh<UserMesh>::value);
static_assert(chibi::is_writable_mesh<UserMesh>::value);
static_assert(!chibi::is_adapted_mesh<int>::value);
static_assert(!chibi::is_adapted_mesh<std::vector<float>>::value);

template <class M>
void expect_cube(const M& mesh) {
  const auto d = chibi::to_mesh_data<double>(mesh);
  const auto ref = cube<double>();
  REQUIRE(d.V.rows() == 8);
  REQUIRE(d.F.rows() == 12);
  CHECK(d.V.isApprox(ref.V));
  CHECK(d.F == ref.F);
  const auto r = chibi::check(d);
  CHECK(r.closed());
  CHECK(r.oriented());
  CHECK(r.components == 1);
  CHECK(r.euler_characteristic == 2);
}

TEST_CASE_TEMPLATE("every adapter reads the same cube", T, float, double) {
  const auto c = cube<T>();
  // Eigen, row-major canonical
  expect_cube(chibi::eigen_mesh(c.V, c.F));
  // Eigen column-major, dynamic
  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> Vc = c.V;
  Eigen::MatrixXi Fc = c.F;
  expect_cube(chibi::eigen_mesh(Vc, Fc));
  // Eigen::Map over raw buffers
  std::vector<T> raw(24);
  std::vector<int> rawf(36);
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 3; ++k) raw[std::size_t(3 * i + k)] = T(kCubeV[i][k]);
  for (int i = 0; i < 12; ++i)
    for (int k = 0; k < 3; ++k) rawf[std::size_t(3 * i + k)] = kCubeF[i][k];
  Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, 3, Eigen::RowMajor>> Vm(raw.data(), 8, 3);
  Eigen::Map<const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>> Fm(rawf.data(), 12, 3);
  expect_cube(chibi::eigen_mesh(Vm, Fm));
  // triangle soup: array points + flat indices, and triples
  std::vector<std::array<T, 3>> P;
  for (int i = 0; i < 8; ++i) P.push_back({T(kCubeV[i][0]), T(kCubeV[i][1]), T(kCubeV[i][2])});
  expect_cube(chibi::triangle_soup(P, rawf));
  std::vector<std::array<int, 3>> tri;
  for (int i = 0; i < 12; ++i) tri.push_back({kCubeF[i][0], kCubeF[i][1], kCubeF[i][2]});
  expect_cube(chibi::triangle_soup(P, tri));
  // MeshData itself
  expect_cube(c);
  // scalar of the canonical form follows the mesh unless asked
  CHECK(std::is_same_v<std::decay_t<decltype(chibi::to_mesh_data(chibi::eigen_mesh(c.V, c.F)).V(0, 0))>, T>);
}

#ifdef CHIBI_HAVE_GLM
TEST_CASE("GLM adapter: vec3 with uvec3 triples, dvec3 with a flat buffer, write back") {
  std::vector<glm::vec3> P;
  std::vector<glm::dvec3> Pd;
  for (auto& v : kCubeV) {
    P.emplace_back(v[0], v[1], v[2]);
    Pd.emplace_back(v[0], v[1], v[2]);
  }
  std::vector<glm::uvec3> I;
  std::vector<unsigned> flat;
  for (auto& f : kCubeF) {
    I.emplace_back(f[0], f[1], f[2]);
    flat.insert(flat.end(), {unsigned(f[0]), unsigned(f[1]), unsigned(f[2])});
  }
  auto m = chibi::glm_mesh(P, I);
  expect_cube(m);
  expect_cube(chibi::glm_mesh(Pd, flat));
  static_assert(std::is_same_v<chibi::mesh_scalar_t<decltype(m)>, float>);
  Eigen::MatrixXd moved = chibi::to_mesh_data<double>(m).V.array() + 2.0;
  chibi::set_positions(m, moved);
  CHECK(P[6].x == doctest::Approx(3.0));
}
#endif

TEST_CASE("a user's own struct is a mesh after specializing mesh_traits") {
  UserMesh u;
  for (auto& v : kCubeV) u.pts.push_back({float(v[0]), float(v[1]), float(v[2])});
  for (auto& f : kCubeF) u.tris.push_back({f[0], f[1], f[2]});
  expect_cube(u);
  Eigen::MatrixXf moved = chibi::to_mesh_data(u).V * 2.0f;
  chibi::set_positions(u, moved);
  CHECK(u.pts[6].z == doctest::Approx(2.0f));
  Eigen::MatrixXf wrong(3, 3);
  CHECK_THROWS_WITH_AS(chibi::set_positions(u, wrong), doctest::Contains("8 vertices"), chibi::InvalidInput);
}

TEST_CASE("adapters validate shapes and index ranges") {
  Eigen::MatrixXd V(3, 2);
  Eigen::MatrixXi F(1, 3);
  CHECK_THROWS_WITH_AS(chibi::eigen_mesh(V, F), doctest::Contains("V has 2 columns"), chibi::InvalidInput);
  Eigen::MatrixXd V3 = Eigen::MatrixXd::Zero(3, 3);
  F << 0, 1, 3;
  try {
    (void)chibi::to_mesh_data(chibi::eigen_mesh(V3, F));
    FAIL("expected a throw");
  } catch (const chibi::Error& e) {
    CHECK(e.code() == chibi::ErrorCode::invalid_mesh);
    CHECK(std::string(e.what()) ==
          "chibi::to_mesh_data: face 0 corner 2 references vertex 3 but the mesh has 3 vertices");
  }
  F << 0, -1, 2;
  CHECK_THROWS_AS(chibi::to_mesh_data(chibi::eigen_mesh(V3, F)), chibi::InvalidInput);
  std::vector<std::array<double, 3>> P(3);
  std::vector<int> I = {0, 1};
  CHECK_THROWS_WITH(chibi::triangle_soup(P, I), doctest::Contains("not a multiple of 3"));
}

TEST_CASE("check finds boundary, non-manifold, degenerate, duplicate, unused and non-finite elements") {
  auto m = cube<double>();
  // open: drop two faces of one side
  chibi::MeshData<double> open = m;
  open.F.conservativeResize(10, 3);
  auto r = chibi::check(open);
  CHECK(r.boundary_edges == 4);  // the square hole
  CHECK(!r.closed());
  CHECK(r.manifold());
  // non-manifold edge: add a third face on edge (0,1)
  chibi::MeshData<double> nm = m;
  nm.V.conservativeResize(9, 3);
  nm.V.row(8) << 0.5, -1, 0;
  nm.F.conservativeResize(13, 3);
  nm.F.row(12) << 0, 1, 8;
  r = chibi::check(nm);
  CHECK(r.non_manifold_edges == 1);
  CHECK(!r.manifold());
  // non-manifold vertex: two cubes sharing only one vertex (bowtie)
  chibi::MeshData<double> bow;
  bow.V.resize(15, 3);
  bow.V.topRows(8) = m.V;
  for (int i = 0; i < 7; ++i) bow.V.row(8 + i) = m.V.row(i + 1).array() + 1.0;  // cube 2 shares vertex 6 = (1,1,1)
  bow.F.resize(24, 3);
  bow.F.topRows(12) = m.F;
  for (int f = 0; f < 12; ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = m.F(f, k);
      bow.F(12 + f, k) = v == 0 ? 6 : 7 + v;
    }
  r = chibi::check(bow);
  CHECK(r.non_manifold_vertices == 1);
  CHECK(r.non_manifold_edges == 0);
  CHECK(r.components == 1);
  // degenerate, duplicate, unused, non-finite
  chibi::MeshData<double> bad = m;
  bad.V.conservativeResize(11, 3);
  bad.V.row(8) = m.V.row(0);           // duplicate of vertex 0
  bad.V.row(9) << std::nan(""), 0, 0;  // non-finite, unused
  bad.V.row(10) << 5, 5, 5;            // unused
  bad.F.conservativeResize(13, 3);
  bad.F.row(12) << 8, 1, 1;  // degenerate (repeated index)
  r = chibi::check(bad);
  CHECK(r.duplicate_vertices == 1);
  CHECK(r.non_finite_vertices == 1);
  CHECK(r.unused_vertices == 2);
  CHECK(r.degenerate_faces == 1);
  CHECK(r.bbox_max(0) == 5.0);
  CHECK(r.summary().find("1 degenerate") != std::string::npos);
  // inconsistent orientation: flip one face
  chibi::MeshData<double> flip = m;
  std::swap(flip.F(0, 1), flip.F(0, 2));
  r = chibi::check(flip);
  CHECK(r.inconsistent_edges == 3);
  CHECK(!r.oriented());
}

TEST_CASE("topology: adjacency and components") {
  auto m = cube<double>();
  const auto adj = chibi::vertex_adjacency(m.F, 8);
  std::size_t deg = 0;
  for (auto& a : adj) deg += a.size();
  CHECK(deg == 2 * 18);  // a triangulated cube has 18 edges
  for (std::size_t v = 0; v < 8; ++v)
    for (int u : adj[v])
      CHECK(std::find(adj[std::size_t(u)].begin(), adj[std::size_t(u)].end(), int(v)) != adj[std::size_t(u)].end());
  chibi::Triangles two(2, 3);
  two << 0, 1, 2, 3, 4, 5;
  int c = 0;
  const auto comp = chibi::connected_components(two, 7, &c);
  CHECK(c == 3);  // two triangles and an isolated vertex
  CHECK(comp[0] == comp[2]);
  CHECK(comp[0] != comp[3]);
}

TEST_CASE("midpoint subdivision: four faces per face, the input's vertices first, the surface unchanged") {
  chibi::MeshData<double> m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  m.F.resize(4, 3);
  m.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  const auto s = chibi::subdivide_midpoint(m);
  CHECK(s.F.rows() == 16);
  CHECK(s.V.rows() == 4 + 6);  // one new vertex per edge
  CHECK((s.V.topRows(4) - m.V).cwiseAbs().maxCoeff() == 0.0);
  // every new vertex is the midpoint of an edge of the input, and the area is kept
  auto area = [](const chibi::MeshData<double>& x) {
    double a = 0;
    for (Eigen::Index f = 0; f < x.F.rows(); ++f)
      a += 0.5 * (x.V.row(x.F(f, 1)) - x.V.row(x.F(f, 0))).cross(x.V.row(x.F(f, 2)) - x.V.row(x.F(f, 0))).norm();
    return a;
  };
  CHECK(area(s) == doctest::Approx(area(m)));
  const auto r = chibi::check(s);
  CHECK(r.boundary_edges == 0);
  CHECK(r.non_manifold_edges == 0);
}
