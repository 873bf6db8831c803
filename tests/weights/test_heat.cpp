// Tests of the heat bone weights (chibi/weights/heat.hpp, Baran & Popovic 2007) and of the
// geometry they use (chibi/geometry/aabb.hpp, chibi/geometry/segment.hpp).
// Checked against independent facts: the 1D heat solution 0.5 exp(-sqrt(c) |x| / r) on a long
// cylinder (it fixes the balance of H against the area-normalised Laplacian), partition of unity
// and non-negativity on procedural and real meshes (closed, open, several components), mirror
// symmetry, brute-force segment and closest-point queries, and every error message.
#include "support/figures.hpp"
#include "support/fixtures.hpp"

#include <chibi/geometry/aabb.hpp>
#include <chibi/geometry/segment.hpp>
#include <chibi/weights/heat.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

namespace {

using chibi::BoneLabel;
using chibi::MeshData;
using chibi::Skeleton;

constexpr double kPi = 3.14159265358979323846;

// Closed cylinder: the open one plus a centre vertex and a fan at each end.
MeshData<double> closed_cylinder(double r, double y0, double y1, int rings, int seg) {
  MeshData<double> o = chibi_test::open_cylinder(r, y0, y1, rings, seg);
  const Eigen::Index nv = o.V.rows(), nf = o.F.rows();
  MeshData<double> m;
  m.V.resize(nv + 2, 3);
  m.V.topRows(nv) = o.V;
  m.V.row(nv) << 0, y0, 0;
  m.V.row(nv + 1) << 0, y1, 0;
  m.F.resize(nf + 2 * seg, 3);
  m.F.topRows(nf) = o.F;
  const int top = rings * seg;
  for (int s = 0; s < seg; ++s) {
    m.F.row(nf + s) << int(nv), s, (s + 1) % seg;
    m.F.row(nf + seg + s) << int(nv) + 1, top + (s + 1) % seg, top + s;
  }
  return m;
}

// Axis-aligned box [lo, hi], 8 vertices, 12 triangles.
MeshData<double> box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  MeshData<double> m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.V.row(i) << ((i & 1) ? hi.x() : lo.x()), ((i & 2) ? hi.y() : lo.y()), ((i & 4) ? hi.z() : lo.z());
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
  return m;
}

MeshData<double> concat(const MeshData<double>& a, const MeshData<double>& b) {
  MeshData<double> m;
  m.V.resize(a.V.rows() + b.V.rows(), 3);
  m.V << a.V, b.V;
  m.F.resize(a.F.rows() + b.F.rows(), 3);
  m.F.topRows(a.F.rows()) = a.F;
  m.F.bottomRows(b.F.rows()) = b.F.array() + int(a.V.rows());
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

// libigl TGF: "index x y z" lines, "#", "parent child" bone lines (1-based), "#".
Skeleton<double> load_tgf(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  int section = 0;
  std::vector<Eigen::Vector3d> P;
  std::vector<std::pair<int, int>> E;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '#') {
      ++section;
      continue;
    }
    std::istringstream ss(line);
    if (section == 0) {
      int i;
      double x, y, z;
      if (ss >> i >> x >> y >> z) P.emplace_back(x, y, z);
    } else if (section == 1) {
      int a, b;
      if (ss >> a >> b) E.emplace_back(a - 1, b - 1);
    }
  }
  std::vector<int> parent(P.size(), -1);
  for (const auto& e : E) parent[static_cast<std::size_t>(e.second)] = e.first;
  Skeleton<double> s;
  for (std::size_t i = 0; i < P.size(); ++i) s.add("j" + std::to_string(i), P[i], parent[i], BoneLabel::other);
  return s;
}

// A chain of joints along y at the given heights.
Skeleton<double> chain(const std::vector<double>& ys) {
  Skeleton<double> s;
  for (std::size_t i = 0; i < ys.size(); ++i)
    s.add("j" + std::to_string(i), Eigen::Vector3d(0, ys[i], 0), int(i) - 1, BoneLabel::other);
  return s;
}

template <class T>
MeshData<T> cast(const MeshData<double>& m) {
  MeshData<T> r;
  r.V = m.V.cast<T>();
  r.F = m.F;
  return r;
}

// Every entry finite in [0, 1], every row sums to 1.
template <class Derived>
void check_partition_of_unity(const Eigen::MatrixBase<Derived>& W, double tol) {
  REQUIRE(W.allFinite());
  CHECK(double(W.minCoeff()) >= 0.0);
  CHECK(double(W.maxCoeff()) <= 1.0 + tol);
  const Eigen::VectorXd sums = W.template cast<double>().rowwise().sum();
  CHECK((sums.array() - 1.0).abs().maxCoeff() <= tol);
}

template <class T>
double tol_for(double dbl, double flt) {
  return std::is_same_v<T, float> ? flt : dbl;
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// geometry: closest point on a segment, AABB tree

TEST_CASE_TEMPLATE("closest_point_on_segment: parameter, clamping and exact end points", T, float, double) {
  using V3 = chibi::Vec3<T>;
  const V3 a(T(1), T(2), T(3)), b(T(3), T(2), T(3));
  auto r = chibi::geometry::closest_point_on_segment(V3(T(1.5), T(5), T(3)), a, b);
  CHECK(double(r.t) == doctest::Approx(0.25));
  CHECK(double(r.squared_distance) == doctest::Approx(9.0));
  CHECK((r.point - V3(T(1.5), T(2), T(3))).norm() <= T(1e-6));
  r = chibi::geometry::closest_point_on_segment(V3(T(-4), T(0), T(0)), a, b);
  CHECK(r.t == T(0));
  CHECK(r.point == a);
  r = chibi::geometry::closest_point_on_segment(V3(T(9), T(1), T(1)), a, b);
  CHECK(r.t == T(1));
  CHECK(r.point == b);
  r = chibi::geometry::closest_point_on_segment(V3(T(0), T(0), T(0)), a, a);  // degenerate segment
  CHECK(r.t == T(0));
  CHECK(double(r.squared_distance) == doctest::Approx(14.0));
  // the residual is perpendicular to the segment for interior parameters
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int k = 0; k < 100; ++k) {
    const V3 p(T(u(rng)), T(u(rng)), T(u(rng))), c(T(u(rng)), T(u(rng)), T(u(rng))), d(T(u(rng)), T(u(rng)), T(u(rng)));
    const auto q = chibi::geometry::closest_point_on_segment(p, c, d);
    if (q.t > T(0) && q.t < T(1)) CHECK(std::abs(double((p - q.point).dot(d - c))) <= tol_for<T>(1e-9, 1e-3));
    for (double s : {0.0, 0.3, 0.7, 1.0})
      CHECK(double(q.squared_distance) <=
            double((p - (c + T(s) * (d - c))).squaredNorm()) * (1 + tol_for<T>(1e-12, 1e-5)) + 1e-9);
  }
}

TEST_CASE("TriangleTree: segment queries agree with a brute-force loop and with inside/outside") {
  const auto m = chibi_test::icosphere(3);
  const chibi::geometry::TriangleTree<double> tree(m.V, m.F);
  CHECK(tree.size() == int(m.F.rows()));
  auto brute = [&](const Eigen::Vector3d& s, const Eigen::Vector3d& e) {
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      const Eigen::Vector3d p0 = m.V.row(m.F(f, 0)), e1 = Eigen::Vector3d(m.V.row(m.F(f, 1))) - p0,
                            e2 = Eigen::Vector3d(m.V.row(m.F(f, 2))) - p0;
      // solve s + t (e - s) = p0 + u e1 + v e2
      Eigen::Matrix3d A;
      A << (s - e), e1, e2;
      const Eigen::Vector3d x = A.fullPivLu().solve(s - p0);
      if (x(0) >= 0 && x(0) <= 1 && x(1) >= 0 && x(2) >= 0 && x(1) + x(2) <= 1) return true;
    }
    return false;
  };
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.6, 1.6);
  int hits = 0, checked = 0;
  for (int k = 0; k < 400; ++k) {
    const Eigen::Vector3d s(u(rng), u(rng), u(rng)), e(u(rng), u(rng), u(rng));
    const bool h = tree.segment_hits(s, e);
    CHECK(h == brute(s, e));
    hits += h;
    // the inscribed sphere of the icosphere has radius > 0.98: well inside vs well outside
    const double rs = s.norm(), re = e.norm();
    if ((rs < 0.95 && re > 1.05) || (rs > 1.05 && re < 0.95)) {
      CHECK(h);
      ++checked;
    }
    if (rs < 0.95 && re < 0.95) CHECK_FALSE(h);  // convex: two inside points never cross
  }
  CHECK(hits > 50);
  CHECK(checked > 50);
  // skip: ignoring every triangle gives no hit; segments through a vertex hit (edge tolerance)
  CHECK_FALSE(
      tree.segment_hits(Eigen::Vector3d::Zero(), Eigen::Vector3d(2, 0.1, 0.2), [](int, const int*) { return true; }));
  const Eigen::Vector3d v0 = m.V.row(0);
  CHECK(tree.segment_hits(Eigen::Vector3d::Zero(), 1.5 * v0));
  // axis-parallel segments (zero direction components)
  CHECK(tree.segment_hits(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 3)));
  CHECK_FALSE(tree.segment_hits(Eigen::Vector3d(0, 0, 1.2), Eigen::Vector3d(0, 0, 3)));
  // an empty tree never hits
  const chibi::geometry::TriangleTree<double> empty(m.V, chibi::Triangles(0, 3));
  CHECK(empty.empty());
  CHECK_FALSE(empty.segment_hits(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 3)));
  CHECK(empty.closest_point(Eigen::Vector3d(0, 0, 0)).face == -1);
}

TEST_CASE_TEMPLATE("TriangleTree: closest points agree with a brute-force loop", T, float, double) {
  const auto m0 = chibi_test::icosphere(2);
  const auto m = cast<T>(m0);
  const chibi::geometry::TriangleTree<T> tree(m.V, m.F);
  // brute force: the minimum over triangles of the distance to a dense sampling refined by
  // the tree's own answer cannot beat the exact minimum, so compare against an independent
  // exact point-triangle distance (projection + edges) computed in double
  auto exact = [&](const Eigen::Vector3d& p) {
    double best = 1e300;
    for (Eigen::Index f = 0; f < m0.F.rows(); ++f) {
      const Eigen::Vector3d a = m0.V.row(m0.F(f, 0)), b = m0.V.row(m0.F(f, 1)), c = m0.V.row(m0.F(f, 2));
      const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
      const Eigen::Vector3d q = p - n * n.dot(p - a);
      Eigen::Matrix<double, 3, 2> E;
      E << b - a, c - a;
      const Eigen::Vector2d uv = E.colPivHouseholderQr().solve(q - a);
      if (uv(0) >= 0 && uv(1) >= 0 && uv(0) + uv(1) <= 1) best = std::min(best, (p - q).squaredNorm());
      const Eigen::Vector3d ends[3][2] = {{a, b}, {b, c}, {c, a}};
      for (const auto& e : ends) {
        const auto s = chibi::geometry::closest_point_on_segment<double>(p, e[0], e[1]);
        best = std::min(best, s.squared_distance);
      }
    }
    return best;
  };
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    const auto c = tree.closest_point(p.cast<T>());
    REQUIRE(c.face >= 0);
    CHECK(double(c.squared_distance) == doctest::Approx(exact(p)).epsilon(tol_for<T>(1e-9, 1e-4)).scale(1e-6));
    CHECK(double((c.point - p.cast<T>()).squaredNorm()) ==
          doctest::Approx(double(c.squared_distance)).epsilon(1e-4).scale(1e-6));
  }
  // limited search radius
  const auto far = tree.closest_point(chibi::Vec3<T>(T(3), T(0), T(0)), T(1));
  CHECK(far.face == -1);
}

// ------------------------------------------------------------------------------------------------
// heat weights

TEST_CASE_TEMPLATE("heat_weights: a long cylinder reproduces the 1D heat solution 0.5 exp(-sqrt(c) |y| / r)", T, float,
                   double) {
  // Two bones meet at y = 0 inside a cylinder of radius r: H = c / r^2 on the whole surface and
  // -w'' + (c / r^2)(w - p) = 0 (the surface is flat) gives w_other = 0.5 exp(-sqrt(c) |y| / r).
  // A wrong balance of H against the area-normalised Laplacian (e.g. barycentric areas summed
  // over the one-ring, 3x the mixed area) changes the decay rate and fails this test.
  const double r = 0.2;
  const auto m = cast<T>(chibi_test::open_cylinder(r, -3, 3, 120, 24));
  const auto skel = chain({-3, 0, 3}).cast<T>();
  for (double c : {1.0, 4.0}) {
    chibi::HeatWeightsOptions<T> opt;
    opt.heat_constant = T(c);
    const auto res = chibi::heat_weights(m, skel, opt);
    CHECK(res.warnings.empty());
    REQUIRE(res.W.cols() == 2);
    check_partition_of_unity(res.W, tol_for<T>(1e-12, 1e-6));
    const double k = std::sqrt(c) / r;
    for (int ring = 0; ring <= 120; ++ring) {
      const int i = ring * 24;
      const double y = double(m.V(i, 1));
      if (std::abs(y) > 1.0) continue;
      const double expect = y >= 0 ? 0.5 * std::exp(-k * y) : 1 - 0.5 * std::exp(k * y);
      CHECK(std::abs(double(res.W(i, 0)) - expect) < 3e-3);
    }
  }
}

TEST_CASE_TEMPLATE("heat_weights: capsule with a 3-bone chain", T, float, double) {
  const auto m = cast<T>(closed_cylinder(0.25, -1.5, 1.5, 60, 20));
  const auto skel = chain({-1.3, -0.45, 0.45, 1.3}).cast<T>();
  const auto res = chibi::heat_weights(m, skel);
  CHECK(res.warnings.empty());
  CHECK(res.stats.components == 1);
  REQUIRE(res.W.rows() == m.V.rows());
  REQUIRE(res.W.cols() == 3);
  check_partition_of_unity(res.W, tol_for<T>(1e-12, 1e-6));
  // a vertex beside the middle of a bone is dominated by that bone
  const double mids[3] = {-0.875, 0.0, 0.875};
  for (int b = 0; b < 3; ++b) {
    int best = 0;
    for (Eigen::Index i = 0; i < m.V.rows(); ++i)
      if (std::abs(double(m.V(i, 1)) - mids[b]) < std::abs(double(m.V(best, 1)) - mids[b])) best = int(i);
    Eigen::Index arg = 0;
    res.W.row(best).maxCoeff(&arg);
    CHECK(arg == b);
    CHECK(double(res.W(best, b)) > 0.75);
  }
  // weights fall off monotonically along the axis away from the bone (one column of vertices)
  for (int ring = 1; ring <= 60; ++ring) CHECK(double(res.W(ring * 20, 0)) <= double(res.W((ring - 1) * 20, 0)) + 1e-6);
}

TEST_CASE_TEMPLATE("heat_weights: a mirror-symmetric mesh and skeleton give mirrored weights", T, float, double) {
  // A dumbbell (icosphere stretched along x, pinched in the middle, bent up at the ends):
  // exactly symmetric under x -> -x.
  auto m0 = chibi_test::icosphere(3);
  for (Eigen::Index i = 0; i < m0.V.rows(); ++i) {
    const double x = m0.V(i, 0);
    const double pinch = 0.45 + 0.55 * x * x;
    m0.V.row(i) << 2.0 * x, m0.V(i, 1) * pinch + 0.3 * x * x, m0.V(i, 2) * pinch * 0.8;
  }
  // mirror map of the vertices by exact position
  std::map<std::tuple<double, double, double>, int> where;
  for (Eigen::Index i = 0; i < m0.V.rows(); ++i) where[{m0.V(i, 0), m0.V(i, 1), m0.V(i, 2)}] = int(i);
  std::vector<int> mirror(static_cast<std::size_t>(m0.V.rows()));
  for (Eigen::Index i = 0; i < m0.V.rows(); ++i) {
    const auto it = where.find({-m0.V(i, 0), m0.V(i, 1), m0.V(i, 2)});
    REQUIRE(it != where.end());
    mirror[static_cast<std::size_t>(i)] = it->second;
  }
  Skeleton<double> s;
  const int root = s.add("root", {0, 0.1, 0}, -1, BoneLabel::body);
  s.add("up", {0, 0.35, 0}, root, BoneLabel::head);
  const int l = s.add("arm_l", {1.0, 0.25, 0}, root, BoneLabel::hand);
  s.add("hand_l", {1.7, 0.7, 0}, l, BoneLabel::hand);
  const int r = s.add("arm_r", {-1.0, 0.25, 0}, root, BoneLabel::hand);
  s.add("hand_r", {-1.7, 0.7, 0}, r, BoneLabel::hand);
  // bones: 0 up, 1 arm_l, 2 hand_l, 3 arm_r, 4 hand_r
  const int bone_mirror[5] = {0, 3, 4, 1, 2};
  const auto m = cast<T>(m0);
  const auto res = chibi::heat_weights(m, s.cast<T>());
  REQUIRE(res.W.cols() == 5);
  check_partition_of_unity(res.W, tol_for<T>(1e-12, 1e-6));
  double worst = 0;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i)
    for (int b = 0; b < 5; ++b) {
      const double a = double(res.W(i, b)), c = double(res.W(mirror[static_cast<std::size_t>(i)], bone_mirror[b]));
      worst = std::max(worst, std::abs(a - c) / (std::max(std::abs(a), std::abs(c)) + 1e-9));
    }
  CHECK(worst <= 1e-6);
}

TEST_CASE("heat_weights: elephant with its TGF skeleton") {
  CHIBI_REQUIRE_MESH(obj, "elephant.obj");
  CHIBI_REQUIRE_MESH(tgf, "elephant.tgf");
  const auto m = load_obj(obj.string());
  const auto s = load_tgf(tgf.string());
  REQUIRE(s.bone_count() == 24);
  const auto res = chibi::heat_weights(m, s);
  REQUIRE(res.W.rows() == m.V.rows());
  REQUIRE(res.W.cols() == 24);
  check_partition_of_unity(res.W, 1e-12);
  CHECK(res.warnings.empty());
  CHECK(res.stats.fallback_components == 0);
  CHECK(res.stats.fallback_rows == 0);
  // the tip of each limb and of the head follows the bone ending there (the spine bones of this
  // skeleton are buried deep in a wide body and are nowhere the strongest: that is heat weights)
  const auto bones = s.bones();
  for (int tip : {6, 10, 14, 19, 24}) {  // joints 7, 11, 15, 20, 25 (1-based in the file)
    int b = -1;
    for (std::size_t k = 0; k < bones.size(); ++k)
      if (bones[k].child == tip) b = int(k);
    REQUIRE(b >= 0);
    Eigen::Index near = 0;
    (m.V.rowwise() - s.joints[static_cast<std::size_t>(tip)].position.transpose())
        .rowwise()
        .squaredNorm()
        .minCoeff(&near);
    Eigen::Index arg = 0;
    res.W.row(near).maxCoeff(&arg);
    CHECK(arg == b);
  }
  // mirror equivariance: the mirrored mesh with the mirrored skeleton gets the same weights
  // (about a quarter of the vertices do not see their nearest bone here: visibility is exercised)
  CHECK(res.stats.vertices_without_visible_bone > 1000);
  auto mm = m;
  mm.V.col(0) = -mm.V.col(0);
  auto ms = s;
  for (auto& j : ms.joints) j.position.x() = -j.position.x();
  const auto resm = chibi::heat_weights(mm, ms);
  CHECK(resm.stats.vertices_without_visible_bone == res.stats.vertices_without_visible_bone);
  CHECK((resm.W - res.W).cwiseAbs().maxCoeff() <= 1e-9);
  // float gives the same weights to float precision
  const auto resf = chibi::heat_weights(cast<float>(m), s.cast<float>());
  CHECK((resf.W.cast<double>() - res.W).cwiseAbs().maxCoeff() < 1e-5);
}

TEST_CASE("heat_weights: camel_b.obj is open (486 boundary edges) and still gets full weights") {
  CHIBI_REQUIRE_MESH(obj, "camel_b.obj");
  const auto m = load_obj(obj.string());
  Skeleton<double> s;  // Y up, facing +Z, placed by hand inside the mesh
  auto add = [&](const char* name, double x, double y, double z, const char* parent, BoneLabel l) {
    return s.add(name, {x, y, z}, parent ? s.at(parent) : -1, l);
  };
  add("pelvis", 0, 18.5, -14.75, nullptr, BoneLabel::other);
  add("spine", 0, 17.2, 1.7, "pelvis", BoneLabel::body);
  add("chest", 0, 15.9, 15.4, "spine", BoneLabel::body);
  add("neck", 0, 29.6, 29.1, "chest", BoneLabel::neck);
  add("head", 0, 40.6, 31.9, "neck", BoneLabel::neck);
  add("snout", 0, 40.6, 41.5, "head", BoneLabel::head);
  for (double sx : {1.0, -1.0}) {
    const std::string sfx = sx > 0 ? "_l" : "_r";
    add(("shoulder" + sfx).c_str(), 4.5 * sx, 10, 9.5, "chest", BoneLabel::shoulder);
    add(("elbow" + sfx).c_str(), 1.9 * sx, -12, 7.5, ("shoulder" + sfx).c_str(), BoneLabel::feet);
    add(("forefoot" + sfx).c_str(), 4.0 * sx, -27, 9.5, ("elbow" + sfx).c_str(), BoneLabel::feet);
    add(("hip" + sfx).c_str(), 4.0 * sx, 10, -19, "pelvis", BoneLabel::other);
    add(("knee" + sfx).c_str(), 2.3 * sx, -10, -30.8, ("hip" + sfx).c_str(), BoneLabel::feet);
    add(("hindfoot" + sfx).c_str(), 4.5 * sx, -27, -28, ("knee" + sfx).c_str(), BoneLabel::feet);
  }
  // boundary edges: an edge used by one face
  std::map<std::pair<int, int>, int> edge_use;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) ++edge_use[std::minmax(m.F(f, k), m.F(f, (k + 1) % 3))];
  int boundary = 0;
  for (const auto& e : edge_use) boundary += e.second == 1;
  CHECK(boundary == 486);
  for (int threads : {1, 2}) {
    chibi::HeatWeightsOptions<double> opt;
    opt.threads = threads;
    const auto res = chibi::heat_weights(m, s, opt);
    check_partition_of_unity(res.W, 1e-12);
    CHECK(res.stats.fallback_rows == 0);
    // the legs follow their own bones: the lowest vertex of each foot is dominated by its leg
    for (const char* foot : {"forefoot_l", "forefoot_r", "hindfoot_l", "hindfoot_r"}) {
      const int j = s.at(foot);
      const auto bones = s.bones();
      int b = -1;
      for (std::size_t k = 0; k < bones.size(); ++k)
        if (bones[k].child == j) b = int(k);
      const Eigen::Vector3d p = s.joints[static_cast<std::size_t>(j)].position;
      Eigen::Index near = 0;
      (m.V.rowwise() - p.transpose()).rowwise().squaredNorm().minCoeff(&near);
      CHECK(res.W(near, b) > 0.5);
    }
  }
}

TEST_CASE_TEMPLATE("heat_weights: a component that sees no bone gets its nearest bone and a warning", T, float,
                   double) {
  const auto capsule = closed_cylinder(0.25, -1.5, 1.5, 30, 12);
  const auto far_box = box({4, -0.5, -0.5}, {5, 0.5, 0.5});
  const auto m = cast<T>(concat(capsule, far_box));
  const auto skel = chain({-1.3, 0.2, 1.3}).cast<T>();
  const int first_box = int(capsule.V.rows());
  const auto res = chibi::heat_weights(m, skel);
  check_partition_of_unity(res.W, tol_for<T>(1e-12, 1e-6));
  CHECK(res.stats.components == 2);
  CHECK(res.stats.fallback_components == 1);
  REQUIRE(res.warnings.size() == 1);
  CHECK(res.warnings[0] == "heat_weights: connected component 1 of 2 (8 vertices, first vertex " +
                               std::to_string(first_box) +
                               ") sees no bone; its vertices take the nearest bone ignoring visibility");
  // the nearest bone of a box vertex: bone 0 (y in [-1.3, 0.2]) for y = -0.5, bone 1 for y = 0.5
  // (the heat source, the fallback; diffusion inside the box then mixes the two)
  for (int i = first_box; i < first_box + 8; ++i) {
    const double y = double(m.V(i, 1));
    CHECK(double(res.W(i, y > 0.2 ? 1 : 0)) > 0.5);
  }
  // without visibility every vertex has a bone: no warning
  chibi::HeatWeightsOptions<T> opt;
  opt.visibility = false;
  const auto res2 = chibi::heat_weights(m, skel, opt);
  CHECK(res2.warnings.empty());
  check_partition_of_unity(res2.W, tol_for<T>(1e-12, 1e-6));
}

TEST_CASE("heat_weights: vertices in no triangle, degenerate triangles, clamping fallback") {
  auto m = closed_cylinder(0.25, -1.5, 1.5, 30, 12);
  const auto skel = chain({-1.3, 0.2, 1.3});
  // a lone vertex beside the top bone, a zero-area triangle on an existing edge, a face with a
  // repeated index
  const Eigen::Index nv = m.V.rows(), nf = m.F.rows();
  m.V.conservativeResize(nv + 2, 3);
  m.V.row(nv) << 0.1, 1.0, 0;  // lone vertex (inside the capsule, near bone 1)
  const int a = m.F(0, 0), b = m.F(0, 1);
  m.V.row(nv + 1) = 0.5 * (m.V.row(a) + m.V.row(b));
  m.F.conservativeResize(nf + 2, 3);
  m.F.row(nf) << a, int(nv) + 1, b;
  m.F.row(nf + 1) << a, a, b;
  const auto res = chibi::heat_weights(m, skel);
  check_partition_of_unity(res.W, 1e-12);
  REQUIRE(res.warnings.size() == 1);
  CHECK(res.warnings[0] ==
        "heat_weights: 1 vertices (first " + std::to_string(nv) + ") are in no triangle; each takes its nearest bone");
  CHECK(res.W(nv, 1) == doctest::Approx(1.0));
  // min_weight near 1: rows without a dominant bone end all zero and fall back to their bone
  chibi::HeatWeightsOptions<double> opt;
  opt.min_weight = 0.999;
  const auto res2 = chibi::heat_weights(m, skel, opt);
  check_partition_of_unity(res2.W, 1e-12);
  CHECK(res2.stats.fallback_rows > 0);
  REQUIRE(res2.warnings.size() == 2);
  CHECK(res2.warnings[1].find("had no weight left after clamping; each takes its nearest bone") != std::string::npos);
  for (Eigen::Index i = 0; i < res2.W.rows(); ++i) {
    const double mx = res2.W.row(i).maxCoeff();
    CHECK((mx == 1.0 || mx == 0.5));  // one bone, or a tie between two
  }
}

TEST_CASE("heat_weights: the result does not depend on the thread count or the input layout") {
  const auto m = closed_cylinder(0.25, -1.5, 1.5, 40, 16);
  const auto skel = chain({-1.3, -0.4, 0.4, 1.3});
  chibi::HeatWeightsOptions<double> o1, o2;
  o1.threads = 1;
  o2.threads = 3;
  const auto r1 = chibi::heat_weights(m, skel, o1);
  const auto r2 = chibi::heat_weights(m, skel, o2);
  CHECK((r1.W - r2.W).cwiseAbs().maxCoeff() == 0.0);
  const Eigen::MatrixXd Vc = m.V;  // column-major
  const Eigen::MatrixXi Fc = m.F;
  const auto r3 = chibi::heat_weights(Vc, Fc, skel, o1);
  CHECK((r1.W - r3.W).cwiseAbs().maxCoeff() == 0.0);
  // a vertex order permutation permutes the rows
  std::vector<int> perm(static_cast<std::size_t>(m.V.rows()));
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(11));
  MeshData<double> p;  // vertex i of m is vertex perm[i] of p
  p.V.resize(m.V.rows(), 3);
  for (std::size_t i = 0; i < perm.size(); ++i) p.V.row(perm[i]) = m.V.row(Eigen::Index(i));
  p.F = m.F;
  for (Eigen::Index f = 0; f < p.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) p.F(f, k) = perm[static_cast<std::size_t>(m.F(f, k))];
  const auto r4 = chibi::heat_weights(p, skel, o1);
  double worst = 0;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i)
    worst = std::max(worst, (r4.W.row(perm[static_cast<std::size_t>(i)]) - r1.W.row(i)).cwiseAbs().maxCoeff());
  CHECK(worst < 1e-9);
}

TEST_CASE("heat_weights: Pinocchio's rule (search_farther = false) still gives a partition of unity") {
  const auto m = closed_cylinder(0.25, -1.5, 1.5, 30, 12);
  const auto skel = chain({-1.3, 0.2, 1.3});
  chibi::HeatWeightsOptions<double> opt;
  opt.search_farther = false;
  const auto res = chibi::heat_weights(m, skel, opt);
  check_partition_of_unity(res.W, 1e-12);
  const auto ref = chibi::heat_weights(m, skel);
  // a convex capsule: every nearest bone is visible, both rules agree
  CHECK((res.W - ref.W).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("heat_weights: invalid input is reported") {
  const auto m = closed_cylinder(0.25, -1.5, 1.5, 4, 6);
  const auto skel = chain({-1.3, 0.2, 1.3});
  CHECK(chibi_test::message_of([&] { chibi::heat_weights(MeshData<double>{}, skel); }) ==
        "chibi::heat_weights: the mesh has no vertices");
  auto bad = m;
  bad.F(3, 1) = 999;
  CHECK(chibi_test::message_of([&] { chibi::heat_weights(bad, skel); }) ==
        "chibi::heat_weights: face 3 corner 1 references vertex 999 but the mesh has " + std::to_string(m.V.rows()) +
            " vertices");
  bad = m;
  bad.V(2, 0) = std::numeric_limits<double>::infinity();
  CHECK(chibi_test::message_of([&] { chibi::heat_weights(bad, skel); }) ==
        "chibi::heat_weights: vertex 2 has a non-finite coordinate (inf)");
  CHECK(chibi_test::message_of([&] { chibi::heat_weights(m, chain({0.0})); }) ==
        "chibi::heat_weights: the skeleton has no bone (1 joints)");
  auto s2 = skel;
  s2.joints[1].parent = 7;
  CHECK(chibi_test::message_of([&] { chibi::heat_weights(m, s2); }) ==
        "chibi::heat_weights: joint 1 'j1' has parent 7 out of range (3 joints)");
  s2 = skel;
  s2.joints[2].position.y() = std::nan("");
  CHECK(chibi_test::message_of([&] { chibi::heat_weights(m, s2); }) ==
        "chibi::heat_weights: joint 2 'j2' has a non-finite position");
  auto opt_msg = [&](auto set) {
    chibi::HeatWeightsOptions<double> o;
    set(o);
    return chibi_test::message_of([&] { chibi::heat_weights(m, skel, o); });
  };
  CHECK(opt_msg([](auto& o) { o.heat_constant = 0; }) ==
        "chibi::heat_weights: heat_constant must be finite and > 0 (got 0)");
  CHECK(opt_msg([](auto& o) { o.heat_constant = std::nan(""); }) ==
        "chibi::heat_weights: heat_constant must be finite and > 0 (got nan)");
  CHECK(opt_msg([](auto& o) { o.visibility_shrink = 1; }) ==
        "chibi::heat_weights: visibility_shrink must be in [0, 1) (got 1)");
  CHECK(opt_msg([](auto& o) { o.tie_tolerance = -1; }) ==
        "chibi::heat_weights: tie_tolerance must be finite and >= 0 (got -1)");
  CHECK(opt_msg([](auto& o) { o.min_weight = 1; }) == "chibi::heat_weights: min_weight must be in [0, 1) (got 1)");
  CHECK(opt_msg([](auto& o) { o.threads = -2; }) == "chibi::heat_weights: threads must be >= 0 (got -2)");
  const Eigen::MatrixXd V2 = Eigen::MatrixXd::Zero(3, 2);
  const Eigen::MatrixXi F2 = Eigen::MatrixXi::Zero(1, 3);
  CHECK(chibi_test::message_of([&] { chibi::heat_weights(V2, F2, skel); }) ==
        "chibi::heat_weights: V has 2 columns (expected #V by 3)");
  try {
    chibi::heat_weights(m, chain({0.0}));
  } catch (const chibi::Error& e) {
    CHECK(e.code() == chibi::ErrorCode::invalid_skeleton);
  }
}

TEST_CASE_TEMPLATE("validate_weights and normalize_weights", T, float, double) {
  using M = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
  M W(3, 2);
  W << T(0.25), T(0.75), T(1), T(0), T(0.5), T(0.5);
  CHECK_NOTHROW(chibi::validate_weights(W, 3, 2));
  CHECK(chibi_test::message_of([&] { chibi::validate_weights(W, 4, 2); }) ==
        "chibi::validate_weights: weights are 3 by 2 (expected #V by #bones = 4 by 2)");
  CHECK(chibi_test::message_of([&] { chibi::validate_weights(W, 3, 3); }) ==
        "chibi::validate_weights: weights are 3 by 2 (expected #V by #bones = 3 by 3)");
  M bad = W;
  bad(1, 1) = std::numeric_limits<T>::quiet_NaN();
  CHECK(chibi_test::message_of([&] { chibi::validate_weights(bad, 3, 2); }) ==
        "chibi::validate_weights: weight of vertex 1 for bone 1 is not finite (nan)");
  bad = W;
  bad(2, 0) = T(-0.25);
  bad(2, 1) = T(1.25);
  CHECK(chibi_test::message_of([&] { chibi::validate_weights(bad, 3, 2); }) ==
        "chibi::validate_weights: weight of vertex 2 for bone 0 is negative (-0.25)");
  bad = W;
  bad(1, 0) = T(0.5);
  CHECK(chibi_test::message_of([&] { chibi::validate_weights(bad, 3, 2); }) ==
        "chibi::validate_weights: weights of vertex 1 sum to 0.5 (expected 1 within 0.0001)");
  bad(1, 0) = T(1.00001);  // within the tolerance
  CHECK_NOTHROW(chibi::validate_weights(bad, 3, 2));
  try {
    chibi::validate_weights(bad, 2, 2);
  } catch (const chibi::Error& e) {
    CHECK(e.code() == chibi::ErrorCode::invalid_argument);
  }

  M N(3, 3);
  N << T(1), T(3), T(0), T(-1), T(2), T(2), T(0), T(0), T(5);
  chibi::normalize_weights(N);
  CHECK_NOTHROW(chibi::validate_weights(N, 3, 3, 1e-6));
  CHECK(double(N(0, 1)) == doctest::Approx(0.75));
  CHECK(N(1, 0) == T(0));
  CHECK(double(N(1, 1)) == doctest::Approx(0.5));
  CHECK(N(2, 2) == T(1));
  M Z(2, 2);
  Z << T(1), T(1), T(0), T(-1);
  const M Z0 = Z;
  CHECK(chibi_test::message_of([&] { chibi::normalize_weights(Z); }) ==
        "chibi::normalize_weights: vertex 1 has no positive weight (cannot normalise)");
  CHECK(Z == Z0);  // unchanged
  Z(0, 0) = std::numeric_limits<T>::infinity();
  CHECK(chibi_test::message_of([&] { chibi::normalize_weights(Z); }) ==
        "chibi::normalize_weights: weight of vertex 0 for bone 0 is not finite (inf)");
  // the heat weights pass validation
  const auto m = cast<T>(closed_cylinder(0.25, -1.5, 1.5, 10, 8));
  const auto res = chibi::heat_weights(m, chain({-1.3, 0.2, 1.3}).cast<T>());
  CHECK_NOTHROW(chibi::validate_weights(res.W, m.V.rows(), 2));
}

TEST_CASE("heat_weights: armadillo timing (43k vertices, human skeleton)") {
  CHIBI_REQUIRE_MESH(obj, "armadillo.obj");
  const auto m = load_obj(obj.string());
  // a human skeleton placed inside the armadillo (Y up, facing +Z)
  Skeleton<double> s;
  auto add = [&](const char* name, double x, double y, double z, const char* parent, BoneLabel l) {
    return s.add(name, {x, y, z}, parent ? s.at(parent) : -1, l);
  };
  add("pelvis", 0.007, -0.125, -0.06, nullptr, BoneLabel::other);
  add("spine", 0.007, 0.0, -0.06, "pelvis", BoneLabel::body);
  add("chest", 0.007, 0.134, -0.04, "spine", BoneLabel::body);
  add("neck", 0.0, 0.2, 0.0, "chest", BoneLabel::neck);
  add("head", -0.005, 0.30, 0.18, "neck", BoneLabel::head);
  add("shoulder_l", 0.134, 0.16, -0.02, "chest", BoneLabel::shoulder);
  add("elbow_l", 0.263, 0.147, 0.08, "shoulder_l", BoneLabel::hand);
  add("wrist_l", 0.31, 0.22, 0.18, "elbow_l", BoneLabel::hand);
  add("shoulder_r", -0.159, 0.16, -0.02, "chest", BoneLabel::shoulder);
  add("elbow_r", -0.29, 0.15, 0.07, "shoulder_r", BoneLabel::hand);
  add("wrist_r", -0.355, 0.24, 0.17, "elbow_r", BoneLabel::hand);
  add("hip_l", 0.08, -0.125, -0.06, "pelvis", BoneLabel::other);
  add("knee_l", 0.19, -0.297, -0.05, "hip_l", BoneLabel::feet);
  add("ankle_l", 0.185, -0.46, -0.09, "knee_l", BoneLabel::feet);
  add("hip_r", -0.06, -0.125, -0.06, "pelvis", BoneLabel::other);
  add("knee_r", -0.174, -0.297, -0.06, "hip_r", BoneLabel::feet);
  add("ankle_r", -0.18, -0.45, -0.09, "knee_r", BoneLabel::feet);
  const auto res = chibi::heat_weights(m, s);
  check_partition_of_unity(res.W, 1e-12);
  CHECK(res.warnings.empty());
  const auto& st = res.stats;
  MESSAGE("armadillo heat weights (ms): assemble "
          << st.timings_ms.at("assemble") << ", analyze " << st.timings_ms.at("analyze") << ", visibility "
          << st.timings_ms.at("visibility") << ", factorize " << st.timings_ms.at("factorize") << ", solve "
          << st.timings_ms.at("solve") << ", finish " << st.timings_ms.at("finish") << ", total "
          << st.timings_ms.at("total"));
}
