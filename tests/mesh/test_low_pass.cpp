// Tests of chibi/mesh/low_pass.hpp, against predictions of the continuous filter
// 1 / (1 + rho (sigma k)^4): a cosine bump on a plane (a Neumann eigenfunction of the grid's
// Laplacian) keeps the predicted fraction of its height; a sphere's positions (eigenfunctions of
// -Delta with k^2 = 2 / R^2) shrink by 1 / (1 + 4 (sigma / R)^4); a mesh and its midpoint
// subdivision agree; scaling by 1000 scales the result; rho = 0 keeps the positions; degenerate
// input stays finite; bad parameters throw.
#include "support/figures.hpp"
#include "support/fixtures.hpp"

#include <chibi/mesh/low_pass.hpp>
#include <chibi/mesh/subdivide.hpp>

#include <cmath>
#include <limits>

namespace {

using chibi::MeshData;

// Grid of (nx+1) x (nz+1) vertices on [0, 1] x [0, nz/nx] in the y = 0 plane, squares split along
// one diagonal (the cotangent Laplacian is then the five-point stencil), y = a cos(k x).
MeshData<double> bumpy_strip(int nx, int nz, double a, double k) {
  MeshData<double> m;
  m.V.resize((nx + 1) * (nz + 1), 3);
  m.F.resize(2 * nx * nz, 3);
  const double h = 1.0 / nx;
  for (int j = 0; j <= nz; ++j)
    for (int i = 0; i <= nx; ++i) m.V.row(j * (nx + 1) + i) << i * h, a * std::cos(k * i * h), j * h;
  int f = 0;
  for (int j = 0; j < nz; ++j)
    for (int i = 0; i < nx; ++i) {
      const int v = j * (nx + 1) + i;
      m.F.row(f++) << v, v + nx + 1, v + 1;
      m.F.row(f++) << v + 1, v + nx + 1, v + nx + 2;
    }
  return m;
}

// The amplitude of y against cos(k x) (x of the input), over the middle half of the strip.
double fitted_amplitude(const MeshData<double>& in, const chibi::Positions<double>& out, double k) {
  double num = 0, den = 0;
  for (Eigen::Index i = 0; i < in.V.rows(); ++i) {
    const double x = in.V(i, 0);
    if (x < 0.25 || x > 0.75) continue;
    const double c = std::cos(k * x);
    num += c * out(i, 1);
    den += c * c;
  }
  return num / den;
}

}  // namespace

TEST_CASE("low_pass: a cosine bump keeps 1 / (1 + (sigma k)^4) of its height") {
  const double a = 0.002, k = 8 * M_PI;  // wavelength 1/4; a k = 0.05: the bump is nearly flat
  const auto m = bumpy_strip(128, 32, a, k);
  for (const double sk : {0.5, 1.0, 2.0}) {
    CAPTURE(sk);
    chibi::LowPassReport rep;
    const auto X = chibi::low_pass(m, sk / k, {}, &rep);
    const double predicted = 1.0 / (1.0 + std::pow(sk, 4.0));  // 0.941, 0.5, 0.0588
    CHECK(fitted_amplitude(m, X, k) / a == doctest::Approx(predicted).epsilon(0.02));
    CHECK(rep.iterations < 20);
    CHECK(rep.residual < 1e-5);
  }
  // the painted rho scales the length by rho^(1/4): rho = 1/16 halves it
  const Eigen::VectorXd rho = Eigen::VectorXd::Constant(m.V.rows(), 1.0 / 16);
  CHECK(fitted_amplitude(m, chibi::low_pass(m, 2.0 / k, rho), k) / a == doctest::Approx(0.5).epsilon(0.02));
}

TEST_CASE("low_pass: a sphere of radius R shrinks to R / (1 + 4 (sigma / R)^4)") {
  auto m = chibi_test::icosphere(4);  // 2562 vertices
  m.V *= 3.0;
  const double sigma = 0.3 * 3.0;
  const auto X = chibi::low_pass(m, sigma);
  const double predicted = 3.0 / (1.0 + 4 * std::pow(0.3, 4.0));  // 2.906
  CHECK(X.rowwise().norm().minCoeff() == doctest::Approx(predicted).epsilon(0.003));
  CHECK(X.rowwise().norm().maxCoeff() == doctest::Approx(predicted).epsilon(0.003));
}

TEST_CASE("low_pass: a mesh and its midpoint subdivision agree to the coarse mesh's sagitta, at any sigma") {
  auto m = chibi_test::icosphere(3);  // 642 vertices, edges of about 0.14, bumps of about 9 edge lengths
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const Eigen::RowVector3d p = m.V.row(i);
    m.V.row(i) *= 1.0 + 0.05 * std::sin(5 * p(0)) * std::cos(4 * p(1)) * std::sin(3 * p(2) + 1);
  }
  const auto fine = chibi::subdivide_midpoint(m);
  const Eigen::Index n = m.V.rows();
  double mean_edge = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) mean_edge += (m.V.row(m.F(f, k)) - m.V.row(m.F(f, (k + 1) % 3))).norm();
  mean_edge /= 3.0 * double(m.F.rows());
  // The subdivision is the same polyhedron; filtered finely, its corners round off toward the
  // smooth surface the coarse mesh samples, which the coarse mesh cannot resolve: the two differ by
  // the sagitta h^2 / (8 R) (0.0025 here), whatever sigma, while the filter's own moves grow with
  // sigma^4 (measured: 0.0021-0.0030 apart from sigma 0.1 to 0.6, moves from 0.0022 to 0.34).
  const double sagitta = mean_edge * mean_edge / 8;
  std::vector<double> apart, moved;
  for (const double sigma : {0.1, 0.3, 0.6}) {
    const auto X = chibi::low_pass(m, sigma), Xf = chibi::low_pass(fine, sigma);
    moved.push_back((X - m.V).rowwise().norm().mean());
    apart.push_back((Xf.topRows(n) - X).rowwise().norm().mean());
    CAPTURE(sigma);
    CHECK(apart.back() < 1.3 * sagitta);
  }
  CHECK(moved.back() > 100 * moved.front());
  CHECK(apart.back() < 1.5 * apart.front());
}

TEST_CASE("low_pass: scaling the mesh and sigma by 1000 scales the result") {
  auto m = chibi_test::icosphere(3);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) m.V.row(i) *= 1.0 + 0.05 * std::sin(7 * m.V(i, 0));
  auto big = m;
  big.V *= 1000.0;
  const auto X = chibi::low_pass(m, 0.1), Xb = chibi::low_pass(big, 100.0);
  CHECK((Xb / 1000.0 - X).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("low_pass: rho = 0 and sigma = 0 keep the positions; degenerate input stays finite") {
  const auto m = bumpy_strip(16, 4, 0.01, 4 * M_PI);
  CHECK((chibi::low_pass(m, 0.0) - m.V).cwiseAbs().maxCoeff() == 0.0);
  CHECK((chibi::low_pass(m, 0.1, Eigen::VectorXd(Eigen::VectorXd::Zero(m.V.rows()))) - m.V).cwiseAbs().maxCoeff() <
        1e-9);
  // zero-area triangles (all corners on a line), a repeated index, a vertex in no triangle
  MeshData<double> d;
  d.V.resize(6, 3);
  d.V << 0, 0, 0, 1, 0, 0, 2, 0, 0, 0, 1, 0, 5, 5, 5, 1, 1, 0;
  d.F.resize(4, 3);
  d.F << 0, 1, 2, 0, 1, 3, 1, 1, 3, 1, 5, 3;
  const auto X = chibi::low_pass(d, 1.0);
  CHECK(X.allFinite());
  CHECK((X.row(4) - d.V.row(4)).norm() == 0.0);  // in no triangle: kept
  // all triangles without area: nothing to filter
  MeshData<double> line;
  line.V.resize(3, 3);
  line.V << 0, 0, 0, 1, 0, 0, 2, 0, 0;
  line.F.resize(1, 3);
  line.F << 0, 1, 2;
  CHECK((chibi::low_pass(line, 1.0) - line.V).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("low_pass: bad parameters throw chibi::Error") {
  const auto m = bumpy_strip(8, 2, 0.01, 4 * M_PI);
  auto code = [&](double sigma, const Eigen::VectorXd& rho) {
    try {
      (void)chibi::low_pass(m, sigma, rho);
    } catch (const chibi::Error& e) {
      return e.code();
    }
    return chibi::ErrorCode::unsupported;  // (no throw)
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(code(-1.0, {}) == chibi::ErrorCode::invalid_argument);
  CHECK(code(nan, {}) == chibi::ErrorCode::invalid_argument);
  CHECK(code(std::numeric_limits<double>::infinity(), {}) == chibi::ErrorCode::invalid_argument);
  CHECK(code(0.1, Eigen::VectorXd(Eigen::VectorXd::Ones(3))) == chibi::ErrorCode::invalid_argument);
  Eigen::VectorXd rho = Eigen::VectorXd::Ones(m.V.rows());
  rho(2) = -1;
  CHECK(code(0.1, rho) == chibi::ErrorCode::invalid_argument);
  rho(2) = nan;
  CHECK(code(0.1, rho) == chibi::ErrorCode::invalid_argument);
  auto bad = m;
  bad.V(3, 1) = nan;
  CHECK_THROWS_AS((void)chibi::low_pass(bad, 0.1), chibi::InvalidInput);
}
