// The energy builder: assembly, solves against a dense reference, kept factorization, anchoring.
#include "support/fixtures.hpp"
#include "support/terms.hpp"

#include <chibi/energy/terms.hpp>
#include <chibi/mesh/topology.hpp>

#include <Eigen/Dense>

using namespace chibi;
using chibi_test::PullVertex;

namespace {
// A small closed mesh: an octahedron.
MeshData<double> octahedron() {
  MeshData<double> m;
  m.V.resize(6, 3);
  m.V << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  m.F.resize(8, 3);
  m.F << 0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5;
  return m;
}

}  // namespace

TEST_CASE_TEMPLATE("targets + umbrella Laplacian: solve equals the dense normal equations", T, float, double) {
  const auto m = octahedron();
  const Eigen::Index n = 6;
  const auto adj = vertex_adjacency(m.F, 6);
  Eigen::Matrix<T, Eigen::Dynamic, 1> c(n), rho(n);
  c << 1, 2, 0.5, 1, 1, 3;
  rho << 1, 1, 2, 0.5, 1, 1;
  Positions<T> tgt = m.V.cast<T>() * T(1.5);
  tgt(0, 1) += T(0.3);
  auto targets = std::make_shared<WeightedTargets<T>>(c, tgt);
  auto smooth = std::make_shared<UmbrellaLaplacian<T>>(adj, rho);
  for (auto kind : {SolverKind::direct, SolverKind::iterative}) {
    EnergySystem<T> sys(n, kind);
    sys.iterative.tolerance = T(std::is_same_v<T, float> ? 1e-6 : 1e-10);
    sys.add("targets", T(1), targets);
    sys.add("smooth", T(10), smooth);
    const Positions<T> X = sys.solve();
    // independent dense reference: A = diag(c) + 10 L^T diag(rho) L with L = I - D^-1 Adj
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic> L = Eigen::MatrixXd::Identity(n, n);
    for (Eigen::Index i = 0; i < n; ++i)
      for (int j : adj[std::size_t(i)]) L(i, j) = -1.0 / double(adj[std::size_t(i)].size());
    Eigen::MatrixXd A = Eigen::MatrixXd(c.template cast<double>().asDiagonal()) +
                        10 * L.transpose() * rho.template cast<double>().asDiagonal() * L;
    Eigen::MatrixXd b = c.template cast<double>().asDiagonal() * tgt.template cast<double>();
    Eigen::MatrixXd ref = A.ldlt().solve(b);
    CHECK((X.template cast<double>() - ref).norm() < (std::is_same_v<T, double> ? 1e-8 : 1e-3));
    // the minimiser: energy at X is below the energy at perturbed points
    const T e0 = sys.energy(X);
    Positions<T> Y = X;
    Y(2, 0) += T(0.01);
    CHECK(sys.energy(Y) > e0);
  }
}

TEST_CASE_TEMPLATE("the three forms of a term agree: triplets, dense reference L^T R L, matrix-free product", T, float,
                   double) {
  // an irregular mesh: the octahedron with one face split, so degrees differ
  auto m = octahedron();
  m.V.conservativeResize(7, 3);
  m.V.row(6) << 0.3, 0.3, 0.4;
  m.F.row(0) << 0, 2, 6;
  m.F.conservativeResize(10, 3);
  m.F.row(8) << 2, 4, 6;
  m.F.row(9) << 4, 0, 6;
  const auto adj = vertex_adjacency(m.F, 7);
  Eigen::Matrix<T, Eigen::Dynamic, 1> rho(7);
  rho << 1, 0.5, 2, 0, 1, 3, 1;
  UmbrellaLaplacian<T> u(adj, rho);
  std::vector<Eigen::Triplet<T>> trip;
  u.add_matrix(T(2), trip);
  Eigen::SparseMatrix<T> A1(7, 7);
  A1.setFromTriplets(trip.begin(), trip.end());
  // the dense reference 2 L^T diag(rho) L
  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> L = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>::Identity(7, 7);
  for (int i = 0; i < 7; ++i)
    for (int j : adj[std::size_t(i)]) L(i, j) = T(-1) / T(adj[std::size_t(i)].size());
  const Eigen::SparseMatrix<T> A2 = (T(2) * L.transpose() * rho.asDiagonal() * L).sparseView();
  const T tol = std::is_same_v<T, float> ? T(1e-5) : T(1e-12);
  CHECK(Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>(A1 - A2).cwiseAbs().maxCoeff() < tol);
  Positions<T> X = m.V.cast<T>();
  X(3, 2) += T(0.7);
  Positions<T> Y = Positions<T>::Zero(7, 3);
  u.apply(T(2), X, Y);
  CHECK(Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>(Y - A2 * X).cwiseAbs().maxCoeff() < tol);
  Eigen::Matrix<T, Eigen::Dynamic, 1> d = Eigen::Matrix<T, Eigen::Dynamic, 1>::Zero(7);
  u.add_diagonal(T(2), d);
  CHECK((d - A2.diagonal()).cwiseAbs().maxCoeff() < tol);
  // L * 1 = 0 and the energy is |diag(sqrt rho) L X|^2
  CHECK(u.laplacian(Positions<T>::Ones(7, 3)).cwiseAbs().maxCoeff() < tol);
  CHECK(double(u.energy(X)) == doctest::Approx(double((X.transpose() * A2 * X).trace() / T(2))).epsilon(1e-4));
  // a target Laplacian delta: the right-hand side is L^T diag(rho) delta
  Positions<T> delta = Positions<T>::Random(7, 3);
  u.set_delta(delta);
  Positions<T> b = Positions<T>::Zero(7, 3);
  u.add_rhs(T(2), b);
  CHECK((b - T(2) * L.transpose() * rho.asDiagonal() * delta).cwiseAbs().maxCoeff() < tol * 10);
}

TEST_CASE("changing targets re-uses the factorization; changing coefficients or weights does not") {
  const auto m = octahedron();
  auto targets = std::make_shared<WeightedTargets<double>>(Eigen::VectorXd::Ones(6), m.V);
  auto smooth = std::make_shared<UmbrellaLaplacian<double>>(vertex_adjacency(m.F, 6), Eigen::VectorXd::Ones(6));
  EnergySystem<double> sys(6);
  sys.add("p", 1, targets);
  const auto is = sys.add("s", 10, smooth);
  CHECK(sys.needs_factorization());
  const auto X1 = sys.solve();
  CHECK(!sys.needs_factorization());
  targets->set_targets(m.V * 2.0);
  CHECK(!sys.needs_factorization());
  const auto X2 = sys.solve();
  CHECK(X2.isApprox(2.0 * X1, 1e-12));  // linear in the targets
  is.set_weight(5);
  CHECK(sys.needs_factorization());
  sys.solve();
  targets->set_coefficients(Eigen::VectorXd::Constant(6, 2.0));
  CHECK(sys.needs_factorization());
  smooth->set_importance(Eigen::VectorXd::Constant(6, 0.5));
  CHECK(sys.needs_factorization());
}

TEST_CASE("a user's own term plugs in without touching the library") {
  const auto m = octahedron();
  auto smooth = std::make_shared<UmbrellaLaplacian<double>>(vertex_adjacency(m.F, 6), Eigen::VectorXd::Ones(6));
  EnergySystem<double> sys(6);
  sys.add("s", 1, smooth);
  sys.add("pull", 1e6, std::make_shared<PullVertex>(0, Vec3<double>(5, 0, 0)));
  sys.add("pull2", 1e6, std::make_shared<PullVertex>(1, Vec3<double>(-5, 0, 0)));
  const auto X = sys.solve();
  CHECK(X(0, 0) == doctest::Approx(5).epsilon(1e-4));
  CHECK(X(1, 0) == doctest::Approx(-5).epsilon(1e-4));
  CHECK(std::abs(X(2, 0)) < 5);  // the others are smoothed in between
}

TEST_CASE("an unanchored system is refused, not silently solved") {
  const auto m = octahedron();
  auto smooth = std::make_shared<UmbrellaLaplacian<double>>(vertex_adjacency(m.F, 6), Eigen::VectorXd::Ones(6));
  EnergySystem<double> sys(6);
  sys.add("s", 1, smooth);
  CHECK_THROWS_WITH_AS(sys.solve(), doctest::Contains("no target term"), SolverError);
  // two components, only one anchored
  MeshData<double> two;
  two.V.resize(12, 3);
  two.V << m.V, m.V.array() + 3.0;
  two.F.resize(16, 3);
  two.F << m.F, m.F.array() + 6;
  Eigen::VectorXd c = Eigen::VectorXd::Zero(12);
  c.head(6).setOnes();
  EnergySystem<double> sys2(12);
  sys2.add("p", 1, std::make_shared<WeightedTargets<double>>(c, two.V));
  sys2.add("s", 1, std::make_shared<UmbrellaLaplacian<double>>(vertex_adjacency(two.F, 12), Eigen::VectorXd::Ones(12)));
  CHECK_THROWS_WITH(sys2.solve(), doctest::Contains("unknown 6 belongs to a group with no target term"));
  CHECK_THROWS_AS(sys2.add("bad", -1, std::make_shared<PullVertex>(0, Vec3<double>(0, 0, 0))), InvalidInput);
  CHECK_THROWS_AS(WeightedTargets<double>(Eigen::VectorXd::Constant(2, -1), Positions<double>::Zero(2, 3)),
                  InvalidInput);
}

namespace {
// Forwards an UmbrellaLaplacian's matrix-free product without describing itself as a one-ring
// operator, so EnergySystem takes the generic block-CG path.
struct OpaqueUmbrella : EnergyTerm<double> {
  std::shared_ptr<UmbrellaLaplacian<double>> u;
  explicit OpaqueUmbrella(std::shared_ptr<UmbrellaLaplacian<double>> x) : u(std::move(x)) {}
  void add_matrix(double w, std::vector<Eigen::Triplet<double>>& t) const override { u->add_matrix(w, t); }
  void add_rhs(double w, Positions<double>& b) const override { u->add_rhs(w, b); }
  double energy(const Positions<double>& X) const override { return u->energy(X); }
  bool has_apply() const override { return true; }
  void apply(double w, const Positions<double>& X, Positions<double>& Y) const override { u->apply(w, X, Y); }
  void add_diagonal(double w, Eigen::VectorXd& d) const override { u->add_diagonal(w, d); }
  void for_each_coupling(const std::function<void(int, int)>& f) const override { u->for_each_coupling(f); }
};

// A strip of quads (two triangles each) with varied valences, plus a separate triangle and an
// isolated vertex: several components and a vertex without neighbours for the renumbering.
MeshData<double> strip_and_pieces(int len) {
  MeshData<double> m;
  const int nv = 2 * (len + 1) + 3 + 1;
  m.V.resize(nv, 3);
  for (int i = 0; i <= len; ++i) {
    m.V.row(2 * i) << i, 0, 0.1 * std::sin(i);
    m.V.row(2 * i + 1) << i, 1, 0.1 * std::cos(i);
  }
  const int t0 = 2 * (len + 1);
  m.V.row(t0) << 0, 5, 0;
  m.V.row(t0 + 1) << 1, 5, 0;
  m.V.row(t0 + 2) << 0, 6, 0;
  m.V.row(t0 + 3) << 9, 9, 9;  // isolated
  m.F.resize(2 * len + 1 + len / 3, 3);
  int f = 0;
  for (int i = 0; i < len; ++i) {
    m.F.row(f++) << 2 * i, 2 * i + 2, 2 * i + 1;
    m.F.row(f++) << 2 * i + 1, 2 * i + 2, 2 * i + 3;
  }
  for (int i = 0; i + 2 < len && f < m.F.rows() - 1; i += 3)
    m.F.row(f++) << 2 * i, 2 * i + 4, 2 * i + 3;  // extra fan edges
  m.F.conservativeResize(f + 1, 3);
  m.F.row(f) << t0, t0 + 1, t0 + 2;
  return m;
}
}  // namespace

TEST_CASE("the fused one-ring solver: same answer on one or two threads, as the generic and direct paths") {
  const auto m = strip_and_pieces(300);
  const Eigen::Index n = m.V.rows();
  const auto adj = vertex_adjacency(m.F, m.vertex_count());
  Eigen::VectorXd rho = Eigen::VectorXd::Ones(n), c = Eigen::VectorXd::Ones(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    rho(i) = 0.5 + 0.01 * double(i % 37);
    c(i) = 0.2 + 0.1 * double(i % 5);
  }
  Positions<double> tgt = m.V * 1.3;
  tgt.col(1).array() += 0.2;
  auto umb = std::make_shared<UmbrellaLaplacian<double>>(adj, rho);
  solver::OneRingView<double> view;
  REQUIRE(umb->one_ring(view));
  // the operator's diagonal, as EnergySystem builds it
  Eigen::VectorXd diag = c;
  umb->add_diagonal(10.0, diag);
  const Positions<double> B = c.asDiagonal() * tgt;
  solver::OneRingCgWorkspace<double> ws;
  Positions<double> X1 = Positions<double>::Zero(n, 3), X2 = X1;
  const auto i1 = solver::one_ring_cg<double>(view, 10.0, c, diag, B, X1, 1e-10, 1000, ws, 1);
  const auto i2 = solver::one_ring_cg<double>(view, 10.0, c, diag, B, X2, 1e-10, 1000, ws, 2);
  CHECK(i1.converged);
  CHECK(i1.iterations == i2.iterations);
  CHECK((X1 - X2).cwiseAbs().maxCoeff() == 0.0);  // bit for bit: fixed halves, fixed summation order
  // the dense normal equations
  Eigen::MatrixXd L = Eigen::MatrixXd::Identity(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (adj[std::size_t(i)].empty()) L(i, i) = 0;
    for (int j : adj[std::size_t(i)]) L(i, j) = -1.0 / double(adj[std::size_t(i)].size());
  }
  const Eigen::MatrixXd A = Eigen::MatrixXd(c.asDiagonal()) + 10 * L.transpose() * rho.asDiagonal() * L;
  const Eigen::MatrixXd ref = A.ldlt().solve(Eigen::MatrixXd(B));
  CHECK((X1 - ref).cwiseAbs().maxCoeff() < 1e-7);
  // through EnergySystem: fused path (iterative), generic block CG (opaque term) and direct agree
  auto targets = std::make_shared<WeightedTargets<double>>(c, tgt);
  Positions<double> sol[3];
  for (int k = 0; k < 3; ++k) {
    EnergySystem<double> sys(n, k == 2 ? SolverKind::direct : SolverKind::iterative);
    sys.iterative.tolerance = 1e-10;
    sys.add("t", 1, targets);
    if (k == 1)
      sys.add("s", 10, std::make_shared<OpaqueUmbrella>(umb));
    else
      sys.add("s", 10, umb);
    sol[k] = sys.solve();
    // warm start in place from the answer: no iteration needed
    if (k == 0) {
      Positions<double> again = sol[k];
      sys.solve_into(again);
      CHECK(sys.iterations() == 0);
    }
  }
  CHECK((sol[0] - ref).cwiseAbs().maxCoeff() < 1e-7);
  CHECK((sol[1] - ref).cwiseAbs().maxCoeff() < 1e-7);
  CHECK((sol[2] - ref).cwiseAbs().maxCoeff() < 1e-7);
}

TEST_CASE("the fused one-ring solver starts from its earlier solutions: a revisited right-hand side at once") {
  // a slider's family of right-hand sides, B(s) = c o targets(s), the targets moving with s and s^3
  const auto m = strip_and_pieces(300);
  const Eigen::Index n = m.V.rows();
  const auto adj = vertex_adjacency(m.F, m.vertex_count());
  Eigen::VectorXd rho = Eigen::VectorXd::Ones(n), c = Eigen::VectorXd::Ones(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    rho(i) = 0.5 + 0.01 * double(i % 37);
    c(i) = 0.05 + 0.1 * double(i % 5);
  }
  auto umb = std::make_shared<UmbrellaLaplacian<double>>(adj, rho);
  solver::OneRingView<double> view;
  REQUIRE(umb->one_ring(view));
  Eigen::VectorXd diag = c;
  umb->add_diagonal(10.0, diag);
  auto targets = [&](double s) {
    Positions<double> t = m.V;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double u = m.V(i, 0) / 300.0;
      t.row(i) << m.V(i, 0) * (1 + 0.3 * s * u + 0.1 * s * s * s * std::sin(9 * u)),
          m.V(i, 1) + 5 * s * std::sin(20 * u) + 5 * s * s * s * std::cos(30 * u),
          m.V(i, 2) + 5 * s * s * std::sin(7 * u) + 5 * s * s * s * std::cos(11 * u);
    }
    return t;
  };
  auto rhs = [&](double s) { return Positions<double>(c.asDiagonal() * targets(s)); };
  // the dense reference
  Eigen::MatrixXd L = Eigen::MatrixXd::Identity(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (adj[std::size_t(i)].empty()) L(i, i) = 0;
    for (int j : adj[std::size_t(i)]) L(i, j) = -1.0 / double(adj[std::size_t(i)].size());
  }
  const Eigen::MatrixXd A = Eigen::MatrixXd(c.asDiagonal()) + 10 * L.transpose() * rho.asDiagonal() * L;
  const auto ldlt = A.ldlt();
  const double tol = 1e-8;
  // the same moves with and without kept corrections, measured from the targets (as the
  // Stylizer's from v*); the warm start as a slider's: the targets plus the last correction
  solver::OneRingCgWorkspace<double> kept, none, kept2;
  Positions<double> Xk = Positions<double>::Zero(n, 3), Xn = Xk, Xk2 = Xk, last = Xk;
  const double moves[] = {0, 1, 0, 1, 0, 1, 0.5, 0.7, 0.6};
  int with = 0, without = 0;
  for (std::size_t k = 0; k < std::size(moves); ++k) {
    const Positions<double> B = rhs(moves[k]), offset = targets(moves[k]);
    if (k > 0) {
      Xk = offset + (Xk - last);
      Xn = offset + (Xn - last);
      Xk2 = offset + (Xk2 - last);
    }
    last = offset;
    const auto ik = solver::one_ring_cg<double>(view, 10.0, c, diag, B, Xk, tol, 1000, kept, 1, 4, &offset);
    const auto in = solver::one_ring_cg<double>(view, 10.0, c, diag, B, Xn, tol, 1000, none, 1, 0);
    const auto ik2 = solver::one_ring_cg<double>(view, 10.0, c, diag, B, Xk2, tol, 1000, kept2, 2, 4, &offset);
    INFO("move " << k << " s = " << moves[k] << ": " << ik.iterations << " iterations kept, " << in.iterations
                 << " without");
    CHECK(ik.converged);
    CHECK(in.converged);
    CHECK(ik.iterations == ik2.iterations);  // two threads: bit for bit, as without
    CHECK((Xk - Xk2).cwiseAbs().maxCoeff() == 0.0);
    const Eigen::MatrixXd ref = ldlt.solve(Eigen::MatrixXd(B));
    const double size = ref.cwiseAbs().maxCoeff();
    CHECK((Xk - ref).cwiseAbs().maxCoeff() < 1e-6 * size);
    CHECK((Xn - ref).cwiseAbs().maxCoeff() < 1e-6 * size);
    if (k == 1) CHECK(kept.basis_count == 0);         // a one-off run and its first change keep nothing
    if (k == 4 || k == 5) CHECK(ik.iterations == 0);  // its own correction is kept
    if (k == 5) CHECK(kept.basis_count == 2);         // and not kept twice
    if (k >= 4) {
      with += ik.iterations;
      without += in.iterations;
    }
  }
  CHECK(with < without / 2);
  // forgotten (a new operator): a revisited value has only its warm start
  kept.forget();
  kept.solves = 2;  // as if a slider had moved
  const Positions<double> t0 = targets(0), t1 = targets(1);
  Positions<double> X = Positions<double>(ldlt.solve(Eigen::MatrixXd(rhs(0)))) - t0 + t1;
  const auto first = solver::one_ring_cg<double>(view, 10.0, c, diag, rhs(1), X, tol, 1000, kept, 1, 4, &t1);
  CHECK(first.iterations > 0);
  // the same workspace on a larger system (its own renumbering): kept slots of the old size
  // are dropped, not written past their end
  const auto big = strip_and_pieces(400);
  const Eigen::Index nb = big.V.rows();
  const auto adj2 = vertex_adjacency(big.F, big.vertex_count());
  Eigen::VectorXd rho2 = Eigen::VectorXd::Ones(nb), c2 = Eigen::VectorXd::Ones(nb);
  auto umb2 = std::make_shared<UmbrellaLaplacian<double>>(adj2, rho2);
  solver::OneRingView<double> view2;
  REQUIRE(umb2->one_ring(view2));
  Eigen::VectorXd diag2 = c2;
  umb2->add_diagonal(10.0, diag2);
  Eigen::MatrixXd L2 = Eigen::MatrixXd::Identity(nb, nb);
  for (Eigen::Index i = 0; i < nb; ++i) {
    if (adj2[std::size_t(i)].empty()) L2(i, i) = 0;
    for (int j : adj2[std::size_t(i)]) L2(i, j) = -1.0 / double(adj2[std::size_t(i)].size());
  }
  const Eigen::MatrixXd A2 = Eigen::MatrixXd(c2.asDiagonal()) + 10 * L2.transpose() * L2;
  for (int k = 0; k < 4; ++k) {
    const Positions<double> t2 = big.V * (1.0 + 0.1 * k), B2 = c2.asDiagonal() * t2;
    Positions<double> X2 = t2;
    const auto info = solver::one_ring_cg<double>(view2, 10.0, c2, diag2, B2, X2, tol, 1000, kept, 1, 4, &t2);
    CHECK(info.converged);
    const Eigen::MatrixXd ref2 = A2.ldlt().solve(Eigen::MatrixXd(B2));
    CHECK((X2 - ref2).cwiseAbs().maxCoeff() < 1e-6 * ref2.cwiseAbs().maxCoeff());
  }
  CHECK(kept.basis.front().size() == std::size_t(3 * nb));
}
