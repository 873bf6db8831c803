// The built-in sample characters (chibi/samples/samples.hpp): topology, orientation, size, pose,
// ground-truth skeleton, determinism, scalar types, parameter validation.
// Every fact is computed here independently of the generator (own edge/fan/component/Euler
// checks, signed volume, generalized winding numbers for "inside", point-triangle distances).
#include "support/fixtures.hpp"
#include "support/geometry.hpp"

#include <chibi/mesh/check.hpp>
#include <chibi/samples/samples.hpp>
#include <chibi/skeleton/templates.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

namespace {

using chibi::samples::HumanParams;
using chibi::samples::QuadrupedParams;
using V3 = Eigen::Vector3d;
constexpr double kPi = 3.14159265358979323846;

template <class T>
V3 vtx(const chibi::MeshData<T>& m, int i) {
  return m.V.row(i).transpose().template cast<double>();
}

// ---- independent topology checks -------------------------------------------------------------
struct Topology {
  bool indices_ok = true, finite = true;
  bool edges_two_opposite = true;  // every undirected edge: exactly one a->b and one b->a
  bool vertex_fans = true;         // the link of every vertex is one cycle
  int components = 0;
  long long euler = 0;
  double volume = 0;  // signed
  std::size_t duplicates = 0, tiny_faces = 0;
};

template <class T>
Topology topology(const chibi::MeshData<T>& m, double height) {
  Topology t;
  const int nv = static_cast<int>(m.V.rows()), nf = static_cast<int>(m.F.rows());
  for (int i = 0; i < nv; ++i) t.finite = t.finite && m.V.row(i).allFinite();
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) t.indices_ok = t.indices_ok && m.F(f, k) >= 0 && m.F(f, k) < nv;
  if (!t.indices_ok) return t;
  std::vector<std::pair<int, int>> directed;
  directed.reserve(static_cast<std::size_t>(3 * nf));
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) directed.push_back({m.F(f, k), m.F(f, (k + 1) % 3)});
  std::sort(directed.begin(), directed.end());
  std::size_t undirected = 0;
  for (std::size_t i = 0; i < directed.size(); ++i) {
    if (i + 1 < directed.size() && directed[i + 1] == directed[i]) t.edges_two_opposite = false;  // used twice
    const std::pair<int, int> rev{directed[i].second, directed[i].first};
    if (!std::binary_search(directed.begin(), directed.end(), rev)) t.edges_two_opposite = false;
    if (directed[i].first < directed[i].second) ++undirected;
  }
  // link of v: for faces (v, b, c) the map b -> c must be one cycle through all of v's faces
  std::vector<std::vector<std::pair<int, int>>> link(static_cast<std::size_t>(nv));
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      link[static_cast<std::size_t>(m.F(f, k))].push_back({m.F(f, (k + 1) % 3), m.F(f, (k + 2) % 3)});
  for (int v = 0; v < nv && t.vertex_fans; ++v) {
    auto l = link[static_cast<std::size_t>(v)];
    if (l.size() < 3) {
      t.vertex_fans = false;
      break;
    }
    std::sort(l.begin(), l.end());
    for (std::size_t i = 1; i < l.size(); ++i)
      if (l[i].first == l[i - 1].first) t.vertex_fans = false;
    if (!t.vertex_fans) break;
    auto next = [&](int x) {
      auto it = std::lower_bound(l.begin(), l.end(), std::make_pair(x, std::numeric_limits<int>::min()));
      return (it != l.end() && it->first == x) ? it->second : -1;
    };
    int x = l[0].first;
    std::size_t steps = 0;
    do {
      x = next(x);
      ++steps;
    } while (x >= 0 && x != l[0].first && steps <= l.size());
    if (x < 0 || steps != l.size()) t.vertex_fans = false;
  }
  // components
  std::vector<int> parent(static_cast<std::size_t>(nv));
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x)
      x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    return x;
  };
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = find(m.F(f, k)), b = find(m.F(f, (k + 1) % 3));
      if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }
  for (int v = 0; v < nv; ++v) t.components += find(v) == v ? 1 : 0;
  t.euler = static_cast<long long>(nv) - static_cast<long long>(undirected) + nf;
  for (int f = 0; f < nf; ++f) {
    const V3 a = vtx(m, m.F(f, 0)), b = vtx(m, m.F(f, 1)), c = vtx(m, m.F(f, 2));
    t.volume += a.dot(b.cross(c)) / 6;
    if (!((b - a).cross(c - a).norm() > 1e-12 * height * height)) ++t.tiny_faces;
  }
  std::vector<std::array<double, 3>> pts(static_cast<std::size_t>(nv));
  for (int i = 0; i < nv; ++i)
    pts[static_cast<std::size_t>(i)] = {double(m.V(i, 0)), double(m.V(i, 1)), double(m.V(i, 2))};
  std::sort(pts.begin(), pts.end());
  for (std::size_t i = 1; i < pts.size(); ++i) t.duplicates += pts[i] == pts[i - 1] ? 1 : 0;
  return t;
}

// Generalized winding number of a closed oriented mesh around p (1 inside, 0 outside).
template <class T>
double winding_number(const chibi::MeshData<T>& m, const V3& p) {
  double w = 0;
  for (int f = 0; f < m.F.rows(); ++f) {
    const V3 a = vtx(m, m.F(f, 0)) - p, b = vtx(m, m.F(f, 1)) - p, c = vtx(m, m.F(f, 2)) - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    w += 2 * std::atan2(num, den);
  }
  return w / (4 * kPi);
}

template <class T>
double surface_distance(const chibi::MeshData<T>& m, const V3& p) {
  double d = std::numeric_limits<double>::infinity();
  for (int f = 0; f < m.F.rows(); ++f)
    d = std::min(d, chibi_test::point_triangle_distance(p, vtx(m, m.F(f, 0)), vtx(m, m.F(f, 1)), vtx(m, m.F(f, 2))));
  return d;
}

// Largest angle (degrees) between the normals of two faces sharing an edge.
template <class T>
double max_dihedral(const chibi::MeshData<T>& m) {
  std::vector<std::array<int, 3>> edges;  // (min, max, face)
  for (int f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = m.F(f, k), b = m.F(f, (k + 1) % 3);
      edges.push_back({std::min(a, b), std::max(a, b), f});
    }
  std::sort(edges.begin(), edges.end());
  auto normal = [&](int f) {
    const V3 a = vtx(m, m.F(f, 0)), b = vtx(m, m.F(f, 1)), c = vtx(m, m.F(f, 2));
    return V3((b - a).cross(c - a).normalized());
  };
  double worst = 0;
  for (std::size_t i = 0; i + 1 < edges.size(); ++i)
    if (edges[i][0] == edges[i + 1][0] && edges[i][1] == edges[i + 1][1]) {
      const double c = normal(edges[i][2]).dot(normal(edges[i + 1][2]));
      worst = std::max(worst, std::acos(std::max(-1.0, std::min(1.0, c))) * 180 / kPi);
    }
  return worst;
}

// Smallest corner angle (degrees) of any triangle.
template <class T>
double min_angle(const chibi::MeshData<T>& m) {
  double worst = 180;
  for (int f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const V3 a = vtx(m, m.F(f, k)), b = vtx(m, m.F(f, (k + 1) % 3)), c = vtx(m, m.F(f, (k + 2) % 3));
      const double cs = (b - a).normalized().dot((c - a).normalized());
      worst = std::min(worst, std::acos(std::max(-1.0, std::min(1.0, cs))) * 180 / kPi);
    }
  return worst;
}

template <class T>
V3 joint(const chibi::Skeleton<T>& s, const std::string& name) {
  return s.joints[static_cast<std::size_t>(s.at(name))].position.template cast<double>();
}

// Everything every sample must satisfy.
template <class T>
void check_sample(const chibi::samples::Sample<T>& s, double height, const chibi::Skeleton<double>& tmpl) {
  const auto& m = s.mesh;
  // -- a closed, oriented, genus-0 2-manifold in one piece (own checks)
  const Topology t = topology(m, height);
  REQUIRE(t.indices_ok);
  CHECK(t.finite);
  CHECK(t.edges_two_opposite);
  CHECK(t.vertex_fans);
  CHECK(t.components == 1);
  CHECK(t.euler == 2);
  CHECK(t.volume > 0);  // outward orientation
  CHECK(t.duplicates == 0);
  CHECK(t.tiny_faces == 0);
  // -- and the library's checker agrees
  const auto r = chibi::check(m);
  CHECK(r.closed());
  CHECK(r.manifold());
  CHECK(r.oriented());
  CHECK(r.components == 1);
  CHECK(r.euler_characteristic == 2);
  CHECK(r.degenerate_faces == 0);
  CHECK(r.duplicate_vertices == 0);
  CHECK(r.unused_vertices == 0);
  // -- size and smoothness
  CHECK(m.vertex_count() >= 3000);
  CHECK(m.vertex_count() <= 8000);
  CHECK(max_dihedral(m) < 100.0);  // smooth: no creases, fold-overs or spikes
  CHECK(min_angle(m) > 10.0);      // no slivers
  // -- bounding box: on the floor, requested height
  const double ymin = m.V.col(1).template cast<double>().minCoeff(),
               ymax = m.V.col(1).template cast<double>().maxCoeff();
  CHECK(std::abs(ymin) <= 1e-6 * height);
  CHECK(std::abs((ymax - ymin) - height) <= 0.02 * height);
  // -- skeleton: the template's joints, parents, labels, sides and kind, in order
  const auto& sk = s.skeleton;
  CHECK_NOTHROW(sk.validate());
  CHECK(sk.kind == tmpl.kind);
  REQUIRE(sk.joint_count() == tmpl.joint_count());
  for (std::size_t j = 0; j < tmpl.joint_count(); ++j) {
    INFO("joint " << j << " " << tmpl.joints[j].name);
    CHECK(sk.joints[j].name == tmpl.joints[j].name);
    CHECK(sk.joints[j].parent == tmpl.joints[j].parent);
    CHECK(sk.joints[j].label == tmpl.joints[j].label);
    CHECK(sk.joints[j].side == tmpl.joints[j].side);
  }
  // -- left/right joints mirror (x -> -x), centre joints on x = 0
  for (const auto& j : sk.joints) {
    const V3 p = j.position.template cast<double>();
    if (j.side == chibi::Side::center) {
      CHECK(std::abs(p.x()) <= 1e-9);
    } else if (j.side == chibi::Side::left) {
      INFO("joint " << j.name);
      CHECK(p.x() > 0);  // the character's left is +X
      const V3 q = joint(sk, j.name.substr(0, j.name.size() - 2) + "_r");
      CHECK(std::abs(p.x() + q.x()) <= 1e-9);
      CHECK(std::abs(p.y() - q.y()) <= 1e-9);
      CHECK(std::abs(p.z() - q.z()) <= 1e-9);
    }
  }
  // -- every joint strictly inside the mesh
  for (const auto& j : sk.joints) {
    INFO("joint " << j.name);
    const V3 p = j.position.template cast<double>();
    CHECK(std::abs(winding_number(m, p) - 1.0) < 1e-3);
    CHECK(surface_distance(m, p) > 0.002 * height);
  }
}

double bone_sum(const chibi::Skeleton<double>& s, chibi::BoneLabel label) {
  double sum = 0;
  for (std::size_t j = 0; j < s.joint_count(); ++j)
    if (s.joints[j].parent >= 0 && s.joints[j].label == label) sum += s.bone_length(static_cast<int>(j));
  return sum;
}

// Human-specific facts that follow from the parameters' documented meaning.
void check_human(const chibi::samples::Sample<double>& s, const HumanParams& p) {
  const auto& m = s.mesh;
  const auto& sk = s.skeleton;
  const double H = p.height;
  const double mesh_height = m.V.col(1).maxCoeff() - m.V.col(1).minCoeff();
  // the head bone gives the requested head ratio (rho_H)
  const double head_len = (joint(sk, "head") - joint(sk, "neck")).norm();
  CHECK(std::abs(mesh_height / head_len - p.head_ratio) <= 0.03 * p.head_ratio);
  // the head joint is the top of the head: only a little of the mesh is above it
  CHECK(joint(sk, "head").y() > H - 0.1 * head_len);
  // facing +Z: the face (nose) sticks out further forward than the back of the head does backwards;
  // the feet point forward
  const double neck_y = joint(sk, "neck").y(), ankle_y = joint(sk, "ankle_l").y();
  double hz_max = -1e9, hz_min = 1e9, fz_max = -1e9, fz_min = 1e9;
  for (int i = 0; i < m.V.rows(); ++i) {
    if (m.V(i, 1) > neck_y) {
      hz_max = std::max(hz_max, m.V(i, 2));
      hz_min = std::min(hz_min, m.V(i, 2));
    }
    if (m.V(i, 1) < ankle_y) {
      fz_max = std::max(fz_max, m.V(i, 2));
      fz_min = std::min(fz_min, m.V(i, 2));
    }
  }
  CHECK(hz_max > 1.05 * -hz_min);
  CHECK(fz_max > 1.5 * -fz_min);
  // the left hand is at +X: the vertex furthest along +X is nearest to a left joint
  Eigen::Index imax = 0;
  m.V.col(0).maxCoeff(&imax);
  const V3 pmax = m.V.row(imax).transpose();
  std::size_t nearest = 0;
  for (std::size_t j = 0; j < sk.joint_count(); ++j)
    if ((sk.joints[j].position - pmax).norm() < (sk.joints[nearest].position - pmax).norm()) nearest = j;
  CHECK(sk.joints[nearest].side == chibi::Side::left);
  CHECK(pmax.x() > joint(sk, "wrist_l").x());
  // pose and proportions
  const V3 sh = joint(sk, "shoulder_l"), wr = joint(sk, "wrist_l");
  CHECK(std::atan2(sh.y() - wr.y(), wr.x() - sh.x()) * 180 / kPi ==
        doctest::Approx(p.arm_angle_deg).epsilon(1e-9).scale(1));
  const V3 hip = joint(sk, "hip_l"), an = joint(sk, "ankle_l");
  CHECK(std::atan2(an.x() - hip.x(), hip.y() - an.y()) * 180 / kPi ==
        doctest::Approx(p.leg_spread_deg).epsilon(1e-9).scale(1));
  CHECK((sh - joint(sk, "shoulder_r")).norm() == doctest::Approx(p.shoulder_width * H).epsilon(1e-9));
  const double legs = bone_sum(sk, chibi::BoneLabel::feet) / chibi::leg_count(sk);
  CHECK(bone_sum(sk, chibi::BoneLabel::body) / legs == doctest::Approx(p.body_leg_ratio).epsilon(1e-6));
  CHECK(chibi::leg_count(sk) == 2);
}

void check_quadruped(const chibi::samples::Sample<double>& s, const QuadrupedParams& p) {
  const auto& m = s.mesh;
  const auto& sk = s.skeleton;
  // the head is at +Z: snout, then neck, chest, pelvis backwards; the most forward vertex is on the head
  const V3 head = joint(sk, "head"), neck = joint(sk, "neck"), chest = joint(sk, "chest"), pelvis = joint(sk, "pelvis");
  CHECK(head.z() > neck.z());
  CHECK(neck.z() > chest.z());
  CHECK(chest.z() > pelvis.z());
  Eigen::Index imax = 0;
  m.V.col(2).maxCoeff(&imax);
  CHECK((V3(m.V.row(imax).transpose()) - head).norm() < (head - neck).norm());
  CHECK(m.V(imax, 1) > chest.y());
  // proportions (relative lengths, see QuadrupedParams)
  const double leg = joint(sk, "shoulder_l").y() - joint(sk, "forefoot_l").y();
  CHECK(joint(sk, "hip_l").y() - joint(sk, "hindfoot_l").y() == doctest::Approx(leg).epsilon(1e-9));
  CHECK((chest.z() - pelvis.z()) / leg == doctest::Approx(p.body_length / p.leg_length).epsilon(1e-9));
  CHECK((neck - chest).norm() / leg == doctest::Approx(p.neck_length / p.leg_length).epsilon(1e-9));
  CHECK((head - neck).norm() / leg == doctest::Approx(p.head_size / p.leg_length).epsilon(1e-9));
  CHECK(chibi::leg_count(sk) == 4);
  CHECK((sk.find("tail") >= 0) == p.tail);
  if (p.tail) CHECK(joint(sk, "tail").z() < pelvis.z());
}

void check_human_variants(const std::vector<std::pair<const char*, HumanParams>>& vs) {
  for (const auto& v : vs) {
    INFO("variant: " << v.first);
    const auto s = chibi::samples::human(v.second);
    check_sample(s, v.second.height, chibi::human_template<double>());
    check_human(s, v.second);
  }
}

HumanParams human_with(void (*f)(HumanParams&)) {
  HumanParams p;
  f(p);
  return p;
}

void check_quadruped_variants(const std::vector<std::pair<const char*, QuadrupedParams>>& vs) {
  for (const auto& v : vs) {
    INFO("variant: " << v.first);
    const auto s = chibi::samples::quadruped(v.second);
    check_sample(s, v.second.height, chibi::quadruped_template<double>(v.second.tail));
    check_quadruped(s, v.second);
  }
}

QuadrupedParams quadruped_with(void (*f)(QuadrupedParams&)) {
  QuadrupedParams p;
  f(p);
  return p;
}

}  // namespace

TEST_CASE("sample human: default is a closed genus-0 character with its ground-truth skeleton") {
  const HumanParams p;
  const auto s = chibi::samples::human(p);
  check_sample(s, p.height, chibi::human_template<double>());
  check_human(s, p);
  CHECK(p.arm_angle_deg == 0);  // the default is the T-pose of the template
}

TEST_CASE("sample human: poses (A-pose, arms down, legs spread)") {
  check_human_variants({
      {"A-pose", human_with([](HumanParams& p) { p.arm_angle_deg = 45; })},
      {"arms down 70", human_with([](HumanParams& p) { p.arm_angle_deg = 70; })},
      {"legs spread", human_with([](HumanParams& p) {
         p.leg_spread_deg = 20;
         p.arm_angle_deg = 60;
       })},
  });
}

TEST_CASE("sample human: head ratios") {
  check_human_variants({
      {"head ratio 3 (chibi)", human_with([](HumanParams& p) { p.head_ratio = 3; })},
      {"head ratio 8", human_with([](HumanParams& p) {
         p.head_ratio = 8;
         p.arm_angle_deg = 30;
       })},
  });
}

TEST_CASE("sample human: limb thickness") {
  check_human_variants({
      {"thin limbs", human_with([](HumanParams& p) { p.limb_thickness = 0.6; })},
      {"thick limbs", human_with([](HumanParams& p) {
         p.limb_thickness = 1.6;
         p.arm_angle_deg = 20;
       })},
  });
}

TEST_CASE("sample human: body and leg proportions, shoulders, scale") {
  check_human_variants({
      {"long body, short legs", human_with([](HumanParams& p) {
         p.body_leg_ratio = 1.2;
         p.shoulder_width = 0.3;
       })},
      {"short body, long legs, small", human_with([](HumanParams& p) {
         p.body_leg_ratio = 0.35;
         p.height = 0.02;
         p.shoulder_width = 0.15;
       })},
  });
}

TEST_CASE("sample quadruped: default, with and without tail") {
  double zmin[2] = {0, 0};
  for (bool tail : {true, false}) {
    INFO("tail: " << tail);
    QuadrupedParams p;
    p.tail = tail;
    const auto s = chibi::samples::quadruped(p);
    check_sample(s, p.height, chibi::quadruped_template<double>(tail));
    check_quadruped(s, p);
    zmin[tail ? 0 : 1] = s.mesh.V.col(2).minCoeff();
  }
  // the tail really is geometry behind the rump
  CHECK(zmin[0] < zmin[1] - 0.1);
}

TEST_CASE("sample quadruped: long and short legs") {
  check_quadruped_variants({
      {"long legs", quadruped_with([](QuadrupedParams& p) { p.leg_length = 0.9; })},
      {"short legs", quadruped_with([](QuadrupedParams& p) {
         p.leg_length = 0.35;
         p.tail = false;
       })},
  });
}

TEST_CASE("sample quadruped: neck, head, body and limb proportions") {
  check_quadruped_variants({
      {"long neck, big head", quadruped_with([](QuadrupedParams& p) {
         p.neck_length = 0.5;
         p.head_size = 0.45;
       })},
      {"long body, thin limbs", quadruped_with([](QuadrupedParams& p) {
         p.body_length = 1.2;
         p.limb_thickness = 0.6;
       })},
      {"short body, thick limbs, tall", quadruped_with([](QuadrupedParams& p) {
         p.body_length = 0.45;
         p.limb_thickness = 1.6;
         p.height = 3;
       })},
  });
}

TEST_CASE("samples are deterministic, and float samples are the double ones rounded") {
  const auto a = chibi::samples::human<double>(), b = chibi::samples::human<double>();
  CHECK(a.mesh.V == b.mesh.V);
  CHECK(a.mesh.F == b.mesh.F);
  for (std::size_t j = 0; j < a.skeleton.joint_count(); ++j)
    CHECK(a.skeleton.joints[j].position == b.skeleton.joints[j].position);
  const auto hf = chibi::samples::human<float>();
  CHECK(hf.mesh.V == a.mesh.V.cast<float>());
  CHECK(hf.mesh.F == a.mesh.F);
  REQUIRE(hf.skeleton.joint_count() == a.skeleton.joint_count());
  for (std::size_t j = 0; j < a.skeleton.joint_count(); ++j)
    CHECK(hf.skeleton.joints[j].position == a.skeleton.joints[j].position.cast<float>());
  check_sample(hf, 1.8, chibi::human_template<double>());

  const auto c = chibi::samples::quadruped<double>(), d = chibi::samples::quadruped<double>();
  CHECK(c.mesh.V == d.mesh.V);
  CHECK(c.mesh.F == d.mesh.F);
  for (std::size_t j = 0; j < c.skeleton.joint_count(); ++j)
    CHECK(c.skeleton.joints[j].position == d.skeleton.joints[j].position);
  const auto qf = chibi::samples::quadruped<float>();
  CHECK(qf.mesh.V == c.mesh.V.cast<float>());
  CHECK(qf.mesh.F == c.mesh.F);
  check_sample(qf, 1.0, chibi::quadruped_template<double>(true));
}

TEST_CASE("sample parameters are validated, the message names the parameter") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto expect_human = [](const char* name, auto&& f) {
    HumanParams p;
    f(p);
    INFO("parameter: " << name);
    try {
      (void)chibi::samples::human(p);
      FAIL("no exception");
    } catch (const chibi::InvalidInput& e) {
      CHECK(e.code() == chibi::ErrorCode::invalid_argument);
      CHECK(std::string(e.what()).find(std::string("chibi::samples::human: HumanParams::") + name) == 0);
    }
  };
  expect_human("height", [](HumanParams& p) { p.height = 0; });
  expect_human("height", [&](HumanParams& p) { p.height = nan; });
  expect_human("height", [](HumanParams& p) { p.height = -1; });
  expect_human("head_ratio", [](HumanParams& p) { p.head_ratio = 1; });
  expect_human("head_ratio", [&](HumanParams& p) { p.head_ratio = nan; });
  expect_human("head_ratio", [](HumanParams& p) { p.head_ratio = 11; });
  expect_human("arm_angle_deg", [](HumanParams& p) { p.arm_angle_deg = -5; });
  expect_human("arm_angle_deg", [](HumanParams& p) { p.arm_angle_deg = 90; });
  expect_human("leg_spread_deg", [](HumanParams& p) { p.leg_spread_deg = 40; });
  expect_human("leg_spread_deg", [&](HumanParams& p) { p.leg_spread_deg = nan; });
  expect_human("shoulder_width", [](HumanParams& p) { p.shoulder_width = 0.05; });
  expect_human("limb_thickness", [](HumanParams& p) { p.limb_thickness = 0; });
  expect_human("limb_thickness", [](HumanParams& p) { p.limb_thickness = std::numeric_limits<double>::infinity(); });
  expect_human("body_leg_ratio", [](HumanParams& p) { p.body_leg_ratio = 0.1; });
  expect_human("resolution", [](HumanParams& p) { p.resolution = 10; });
  expect_human("resolution", [](HumanParams& p) { p.resolution = 257; });

  auto expect_quad = [](const char* name, auto&& f) {
    QuadrupedParams p;
    f(p);
    INFO("parameter: " << name);
    try {
      (void)chibi::samples::quadruped(p);
      FAIL("no exception");
    } catch (const chibi::InvalidInput& e) {
      CHECK(e.code() == chibi::ErrorCode::invalid_argument);
      CHECK(std::string(e.what()).find(std::string("chibi::samples::quadruped: QuadrupedParams::") + name) == 0);
    }
  };
  expect_quad("height", [](QuadrupedParams& p) { p.height = -2; });
  expect_quad("body_length", [](QuadrupedParams& p) { p.body_length = 0.1; });
  expect_quad("leg_length", [&](QuadrupedParams& p) { p.leg_length = nan; });
  expect_quad("leg_length", [](QuadrupedParams& p) { p.leg_length = 2; });
  expect_quad("neck_length", [](QuadrupedParams& p) { p.neck_length = 0; });
  expect_quad("head_size", [](QuadrupedParams& p) { p.head_size = 0.9; });
  expect_quad("limb_thickness", [](QuadrupedParams& p) { p.limb_thickness = 3; });
  expect_quad("resolution", [](QuadrupedParams& p) { p.resolution = 0; });
}

TEST_CASE("sample human: parts that would touch at this grid size are refused, not returned broken") {
  HumanParams p;
  p.limb_thickness = 2;
  p.arm_angle_deg = 60;
  p.shoulder_width = 0.25;  // thick forearms and hands end up a thin gap away from the hips
  try {
    (void)chibi::samples::human(p);
    FAIL("expected a refusal");
  } catch (const chibi::InvalidInput& e) {
    CHECK(e.code() == chibi::ErrorCode::invalid_argument);
    CHECK(std::string(e.what()).find("chibi::samples::human: these parameters make parts of the human touch") == 0);
  }
  // the same arms in a T-pose are fine
  p.arm_angle_deg = 0;
  const auto s = chibi::samples::human(p);
  CHECK(chibi::check(s.mesh).closed());
  CHECK(chibi::check(s.mesh).euler_characteristic == 2);
}
