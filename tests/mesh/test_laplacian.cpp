// Tests of chibi/mesh/laplacian.hpp: the cotangent Laplacian and mixed Voronoi areas (Meyer et
// al. 2003) and the uniform one-ring adjacency. Checked against independent facts: L * 1 = 0,
// symmetry, -L PSD, linear precision on planar meshes, Dirichlet energy of a linear function,
// the mean-curvature normal of a sphere (2 x), cot 60 on an equilateral grid, areas summing to
// the surface area computed from cross products.
#include "support/figures.hpp"
#include "support/fixtures.hpp"

#include <chibi/mesh/laplacian.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using chibi::MeshData;

// Planar (z = 0) grid of (n+1)^2 vertices on [0, 1]^2, each square split along a diagonal;
// interior vertices jittered by up to `jitter` cells (deterministic).
MeshData<double> planar_grid(int n, double jitter) {
  MeshData<double> m;
  m.V.resize((n + 1) * (n + 1), 3);
  m.F.resize(2 * n * n, 3);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      double x = double(i) / n, y = double(j) / n;
      if (i > 0 && i < n && j > 0 && j < n) {
        x += jitter * u(rng) / n;
        y += jitter * u(rng) / n;
      }
      m.V.row(j * (n + 1) + i) << x, y, 0;
    }
  int f = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      m.F.row(f++) << a, b, d;
      m.F.row(f++) << a, d, c;
    }
  return m;
}

// Equilateral triangle grid (rows offset by half a cell).
MeshData<double> equilateral_grid(int n) {
  MeshData<double> m;
  m.V.resize((n + 1) * (n + 1), 3);
  m.F.resize(2 * n * n, 3);
  const double h = std::sqrt(3.0) / 2;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.V.row(j * (n + 1) + i) << i + 0.5 * j, h * j, 0;
  int f = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      m.F.row(f++) << a, b, c;
      m.F.row(f++) << b, d, c;
    }
  return m;
}

MeshData<double> load_obj(const std::string& path) {
  std::ifstream in(path);
  std::vector<double> v;
  std::vector<int> f;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string tag;
    ss >> tag;
    if (tag == "v") {
      double x, y, z;
      ss >> x >> y >> z;
      v.insert(v.end(), {x, y, z});
    } else if (tag == "f") {
      std::vector<int> idx;
      std::string tok;
      while (ss >> tok) idx.push_back(std::stoi(tok.substr(0, tok.find('/'))) - 1);
      for (std::size_t k = 1; k + 1 < idx.size(); ++k) f.insert(f.end(), {idx[0], idx[k], idx[k + 1]});
    }
  }
  MeshData<double> m;
  m.V.resize(static_cast<Eigen::Index>(v.size() / 3), 3);
  m.F.resize(static_cast<Eigen::Index>(f.size() / 3), 3);
  for (std::size_t i = 0; i < v.size(); ++i)
    m.V(static_cast<Eigen::Index>(i / 3), static_cast<Eigen::Index>(i % 3)) = v[i];
  for (std::size_t i = 0; i < f.size(); ++i)
    m.F(static_cast<Eigen::Index>(i / 3), static_cast<Eigen::Index>(i % 3)) = f[i];
  return m;
}

template <class T>
MeshData<T> cast(const MeshData<double>& m) {
  MeshData<T> r;
  r.V = m.V.cast<T>();
  r.F = m.F;
  return r;
}

// Surface area from cross products (independent of the mixed-area code).
double surface_area(const MeshData<double>& m) {
  double a = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d p0 = m.V.row(m.F(f, 0)), p1 = m.V.row(m.F(f, 1)), p2 = m.V.row(m.F(f, 2));
    a += 0.5 * (p1 - p0).cross(p2 - p0).norm();
  }
  return a;
}

template <class T>
Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> dense(const Eigen::SparseMatrix<T>& L) {
  return Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>(L);
}

// Is vertex i of planar_grid(n, .) on the boundary?
bool is_boundary_vertex(int i, int n) {
  const int gi = i % (n + 1), gj = i / (n + 1);
  return gi == 0 || gj == 0 || gi == n || gj == n;
}

template <class T>
T tol_for(double dbl, double flt) {
  return static_cast<T>(std::is_same_v<T, float> ? flt : dbl);
}

}  // namespace

TEST_CASE_TEMPLATE("cotangent_laplacian: symmetric, rows sum to zero, negative semi-definite", T, float, double) {
  for (const auto& m0 : {chibi_test::icosphere(2), planar_grid(8, 0.3)}) {
    const auto m = cast<T>(m0);
    const Eigen::SparseMatrix<T> L = chibi::cotangent_laplacian(m);
    REQUIRE(L.rows() == m.V.rows());
    REQUIRE(L.cols() == m.V.rows());
    const auto D = dense(L);
    CHECK((D - D.transpose()).cwiseAbs().maxCoeff() == T(0));
    const T scale = D.cwiseAbs().maxCoeff();
    CHECK((D.rowwise().sum()).cwiseAbs().maxCoeff() <= tol_for<T>(1e-12, 1e-5) * scale);
    // off-diagonal entries only on mesh edges
    const auto adj = chibi::uniform_adjacency(m.F, m.V.rows());
    for (Eigen::Index i = 0; i < D.rows(); ++i)
      for (Eigen::Index j = 0; j < D.cols(); ++j)
        if (i != j && D(i, j) != T(0))
          CHECK(std::binary_search(adj[static_cast<std::size_t>(i)].begin(), adj[static_cast<std::size_t>(i)].end(),
                                   int(j)));
    // x^T L x <= 0 for random x
    std::mt19937 rng(3);
    std::normal_distribution<double> g;
    for (int r = 0; r < 5; ++r) {
      Eigen::Matrix<T, Eigen::Dynamic, 1> x(m.V.rows());
      for (Eigen::Index i = 0; i < x.size(); ++i) x(i) = static_cast<T>(g(rng));
      CHECK(x.dot(L * x) <= tol_for<T>(1e-10, 1e-3) * scale * x.squaredNorm());
    }
  }
}

TEST_CASE_TEMPLATE("cotangent_laplacian: a linear function is harmonic at interior vertices of a planar mesh", T, float,
                   double) {
  const int n = 10;
  for (double jitter : {0.0, 0.35}) {
    const auto m = cast<T>(planar_grid(n, jitter));
    const Eigen::SparseMatrix<T> L = chibi::cotangent_laplacian(m);
    Eigen::Matrix<T, Eigen::Dynamic, 1> f =
        T(2) * m.V.col(0) - T(3) * m.V.col(1) + Eigen::Matrix<T, Eigen::Dynamic, 1>::Constant(m.V.rows(), T(0.5));
    const Eigen::Matrix<T, Eigen::Dynamic, 1> Lf = L * f;
    for (Eigen::Index i = 0; i < Lf.size(); ++i)
      if (!is_boundary_vertex(int(i), n)) CHECK(std::abs(Lf(i)) <= tol_for<T>(1e-12, 1e-4));
    // Dirichlet energy: -f^T L f = |grad f|^2 * area (here 13 * 1), boundary included
    CHECK(-f.dot(Lf) == doctest::Approx(13.0).epsilon(tol_for<T>(1e-10, 1e-4)));
  }
}

TEST_CASE("cotangent_laplacian: an equilateral grid has edge weights cot(60 deg)") {
  const auto m = equilateral_grid(4);
  const Eigen::SparseMatrix<double> L = chibi::cotangent_laplacian(m);
  // vertex (1,1) is interior: its six edges each have two 60 degree opposite angles
  const int i = 1 * 5 + 1;
  int edges = 0;
  for (Eigen::SparseMatrix<double>::InnerIterator it(L, i); it; ++it) {
    if (it.row() == i) {
      CHECK(it.value() == doctest::Approx(-6.0 / std::sqrt(3.0)));
      continue;
    }
    CHECK(it.value() == doctest::Approx(1.0 / std::sqrt(3.0)));
    ++edges;
  }
  CHECK(edges == 6);
}

TEST_CASE("cotangent_laplacian and mixed areas: mean curvature normal of the unit sphere is 2 x") {
  const auto m = chibi_test::icosphere(4);
  const Eigen::SparseMatrix<double> L = chibi::cotangent_laplacian(m);
  const Eigen::VectorXd A = chibi::mixed_voronoi_areas(m);
  const Eigen::MatrixXd LV = -(L * m.V);
  double worst = 0;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) worst = std::max(worst, (LV.row(i) / A(i) - 2 * m.V.row(i)).norm());
  CHECK(worst < 0.02);
}

TEST_CASE_TEMPLATE("mixed_voronoi_areas: positive and summing to the surface area", T, float, double) {
  for (const auto& m0 : {chibi_test::icosphere(3), planar_grid(9, 0.4), equilateral_grid(5)}) {
    const auto m = cast<T>(m0);
    const Eigen::Matrix<T, Eigen::Dynamic, 1> A = chibi::mixed_voronoi_areas(m);
    REQUIRE(A.size() == m.V.rows());
    CHECK(A.minCoeff() > T(0));
    CHECK(double(A.sum()) == doctest::Approx(surface_area(m0)).epsilon(tol_for<T>(1e-12, 1e-5)));
  }
  // an obtuse triangle: the obtuse corner gets half, the others a quarter
  MeshData<T> tri;
  tri.V.resize(3, 3);
  tri.V << T(0), T(0), T(0), T(4), T(0), T(0), T(2), T(0.5), T(0);
  tri.F.resize(1, 3);
  tri.F << 0, 1, 2;
  const auto a = chibi::mixed_voronoi_areas(tri);
  CHECK(double(a(2)) == doctest::Approx(0.5));
  CHECK(double(a(0)) == doctest::Approx(0.25));
  CHECK(double(a(1)) == doctest::Approx(0.25));
  // a right isosceles triangle is not obtuse: Voronoi regions 1/4 at the right angle, 1/8 at the others
  tri.V << T(0), T(0), T(0), T(1), T(0), T(0), T(0), T(1), T(0);
  const auto b = chibi::mixed_voronoi_areas(tri);
  CHECK(double(b(0)) == doctest::Approx(0.25));
  CHECK(double(b(1)) == doctest::Approx(0.125));
  CHECK(double(b(2)) == doctest::Approx(0.125));
}

TEST_CASE("mixed_voronoi_areas: real closed meshes") {
  for (const char* name : {"elephant.obj", "armadillo.obj"}) {
    CHIBI_REQUIRE_MESH(path, name);
    const auto m = load_obj(path.string());
    const Eigen::VectorXd A = chibi::mixed_voronoi_areas(m);
    CHECK(A.sum() == doctest::Approx(surface_area(m)).epsilon(1e-10));
    CHECK(A.minCoeff() >= 0);
    const Eigen::SparseMatrix<double> L = chibi::cotangent_laplacian(m);
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(m.V.rows());
    CHECK((L * ones).cwiseAbs().maxCoeff() <= 1e-9 * Eigen::VectorXd(L.diagonal()).cwiseAbs().maxCoeff());
    CHECK(Eigen::VectorXd(L.diagonal()).maxCoeff() <= 0);
  }
}

TEST_CASE_TEMPLATE("cotangent_laplacian: degenerate triangles give bounded, finite entries", T, float, double) {
  MeshData<T> m;
  m.V.resize(6, 3);
  m.V << T(0), T(0), T(0),  // 0
      T(1), T(0), T(0),     // 1
      T(2), T(0), T(0),     // 2: collinear with 0 and 1
      T(0), T(1), T(0),     // 3
      T(0), T(1), T(0),     // 4: same position as 3
      T(5), T(5), T(5);     // 5: in no triangle
  m.F.resize(5, 3);
  m.F << 0, 1, 3,  // a good triangle
      0, 2, 1,     // zero area (collinear)
      0, 3, 4,     // two coincident corners
      1, 1, 3,     // a repeated index
      3, 4, 3;     // repeated index again
  const Eigen::SparseMatrix<T> L = chibi::cotangent_laplacian(m);
  const auto D = dense(L);
  CHECK(D.allFinite());
  CHECK(D.cwiseAbs().maxCoeff() <= T(3e5));
  CHECK((D - D.transpose()).cwiseAbs().maxCoeff() == T(0));
  CHECK(D.rowwise().sum().cwiseAbs().maxCoeff() <= tol_for<T>(1e-9, 1e-1));
  CHECK(D.row(5).cwiseAbs().sum() == T(0));
  // -L stays positive semi-definite
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(D.template cast<double>());
  CHECK(es.eigenvalues().maxCoeff() <= 1e-6 * es.eigenvalues().cwiseAbs().maxCoeff());
  const auto A = chibi::mixed_voronoi_areas(m);
  CHECK(A.allFinite());
  CHECK(double(A.sum()) == doctest::Approx(0.5));
  CHECK(A(5) == T(0));
}

TEST_CASE("cotangent_laplacian: any Eigen layout gives the same matrix") {
  const auto m = chibi_test::icosphere(1);
  const Eigen::MatrixXd Vc = m.V;  // column-major
  const Eigen::MatrixXi Fc = m.F;
  const Eigen::SparseMatrix<double> L1 = chibi::cotangent_laplacian(m);
  const Eigen::SparseMatrix<double> L2 = chibi::cotangent_laplacian(Vc, Fc);
  const Eigen::Map<const Eigen::MatrixXd> Vm(Vc.data(), Vc.rows(), Vc.cols());
  const Eigen::SparseMatrix<double> L3 = chibi::cotangent_laplacian(Vm, Fc);
  CHECK((dense(L1) - dense(L2)).cwiseAbs().maxCoeff() == 0);
  CHECK((dense(L1) - dense(L3)).cwiseAbs().maxCoeff() == 0);
  CHECK((chibi::mixed_voronoi_areas(Vc, Fc) - chibi::mixed_voronoi_areas(m)).cwiseAbs().maxCoeff() == 0);
  // float and double agree
  const Eigen::SparseMatrix<float> Lf = chibi::cotangent_laplacian(cast<float>(m));
  CHECK((dense(Lf).cast<double>() - dense(L1)).cwiseAbs().maxCoeff() <= 1e-5 * dense(L1).cwiseAbs().maxCoeff());
}

TEST_CASE("uniform_adjacency: sorted unique one-rings") {
  const auto m = planar_grid(3, 0);
  const auto adj = chibi::uniform_adjacency(m.F, m.V.rows() + 1);  // one extra isolated vertex
  REQUIRE(adj.size() == std::size_t(17));
  CHECK(adj[16].empty());
  // interior vertex (1,1) = 5: neighbours on the grid plus the two diagonal ones (a-d diagonals)
  CHECK(adj[5] == std::vector<int>{0, 1, 4, 6, 9, 10});
  for (std::size_t i = 0; i < adj.size(); ++i) {
    CHECK(std::is_sorted(adj[i].begin(), adj[i].end()));
    CHECK(std::adjacent_find(adj[i].begin(), adj[i].end()) == adj[i].end());
    for (int j : adj[i]) {
      CHECK(j != int(i));
      CHECK(
          std::binary_search(adj[static_cast<std::size_t>(j)].begin(), adj[static_cast<std::size_t>(j)].end(), int(i)));
    }
  }
  // a face with a repeated index adds no self loop
  Eigen::Matrix<int, 1, 3> F;
  F << 0, 0, 1;
  const auto a2 = chibi::uniform_adjacency(F, 2);
  CHECK(a2[0] == std::vector<int>{1});
  CHECK(a2[1] == std::vector<int>{0});
}

TEST_CASE("laplacian: invalid input is reported with the element at fault") {
  MeshData<double> m = planar_grid(1, 0);
  m.F(1, 2) = 7;
  auto msg = [](auto&& f) {
    try {
      f();
    } catch (const chibi::InvalidInput& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  CHECK(msg([&] { chibi::cotangent_laplacian(m); }) ==
        "chibi::cotangent_laplacian: face 1 corner 2 references vertex 7 but the mesh has 4 vertices");
  CHECK(msg([&] { chibi::mixed_voronoi_areas(m); }) ==
        "chibi::mixed_voronoi_areas: face 1 corner 2 references vertex 7 but the mesh has 4 vertices");
  CHECK(msg([&] { chibi::uniform_adjacency(m.F, 4); }) ==
        "chibi::uniform_adjacency: face 1 corner 2 references vertex 7 but the mesh has 4 vertices");
  CHECK(msg([&] { chibi::uniform_adjacency(m.F, -1); }) == "chibi::uniform_adjacency: vertex count -1 is negative");
  m.F(1, 2) = -1;
  CHECK(msg([&] { chibi::cotangent_laplacian(m); }) ==
        "chibi::cotangent_laplacian: face 1 corner 2 references vertex -1 but the mesh has 4 vertices");
  m = planar_grid(1, 0);
  m.V(2, 1) = std::numeric_limits<double>::quiet_NaN();
  CHECK(msg([&] { chibi::cotangent_laplacian(m); }) ==
        "chibi::cotangent_laplacian: vertex 2 has a non-finite coordinate (nan)");
  const Eigen::MatrixXd V2 = Eigen::MatrixXd::Zero(3, 2);
  const Eigen::MatrixXi F2 = Eigen::MatrixXi::Zero(1, 3);
  CHECK(msg([&] { chibi::cotangent_laplacian(V2, F2); }) ==
        "chibi::cotangent_laplacian: V has 2 columns (expected #V by 3)");
  const Eigen::MatrixXd V3 = Eigen::MatrixXd::Zero(3, 3);
  const Eigen::MatrixXi F3 = Eigen::MatrixXi::Zero(1, 4);
  CHECK(msg([&] { chibi::mixed_voronoi_areas(V3, F3); }) ==
        "chibi::mixed_voronoi_areas: F has 4 columns (expected #F by 3)");
  CHECK(msg([&] { chibi::uniform_adjacency(F3, 3); }) ==
        "chibi::uniform_adjacency: F has 4 columns (expected #F by 3)");
  try {
    chibi::cotangent_laplacian(V2, F2);
  } catch (const chibi::Error& e) {
    CHECK(e.code() == chibi::ErrorCode::invalid_mesh);
  }
}
