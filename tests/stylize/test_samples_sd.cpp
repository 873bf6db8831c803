// The built-in characters made SD: counts and connectivity kept, finite, < 1% flipped faces.
#include "support/fixtures.hpp"
#include "support/measure.hpp"

#include <chibi/mesh/subdivide.hpp>
#include <chibi/samples/samples.hpp>
#include <chibi/stylize.hpp>

using namespace chibi;

using chibi_test::flipped_fraction;

TEST_CASE_TEMPLATE("samples at rho_H 2.5 and 4: valid SD meshes", T, float, double) {
  for (int kind = 0; kind < 2; ++kind) {
    const auto s = kind == 0 ? samples::human<T>() : samples::quadruped<T>();
    Stylizer<T> st(s.mesh, s.skeleton);
    for (double rho : {2.5, 4.0}) {
      StylizeParams<T> p;
      p.proportions.head_ratio = T(rho);
      const auto r = st.run(p);
      CAPTURE(kind);
      CAPTURE(rho);
      REQUIRE(r.V.rows() == s.mesh.V.rows());
      CHECK(r.V.allFinite());
      CHECK(flipped_fraction(s.mesh, r.V) < 0.01);
      CHECK(double(r.report.achieved.head_ratio) == doctest::Approx(rho).epsilon(1e-4));
      // the height shrinks with rho_H, the head part does not: the top of the head stays one head
      // length above the neck joint of the deformed skeleton (within 15%)
      const auto& d = r.deformed_skeleton;
      const T head_len =
          (d.joints[std::size_t(d.at("head"))].position - d.joints[std::size_t(d.at("neck"))].position).norm();
      const T in_len = (s.skeleton.joints[std::size_t(s.skeleton.at("head"))].position -
                        s.skeleton.joints[std::size_t(s.skeleton.at("neck"))].position)
                           .norm();
      CHECK(double(head_len / in_len) == doctest::Approx(1.0).epsilon(1e-4));
    }
  }
}

TEST_CASE("the human sample: the SD height follows rho_H on the mesh") {
  const auto s = samples::human<double>();
  Stylizer<double> st(s.mesh, s.skeleton);
  const double h0 = s.mesh.V.col(1).maxCoeff() - s.mesh.V.col(1).minCoeff();
  const double rho0 = measure_proportions(s.skeleton).head_ratio;
  for (double rho : {2.0, 3.0, 4.0}) {
    StylizeParams<double> p;
    p.proportions.head_ratio = rho;
    const auto r = st.run(p);
    const double h = r.V.col(1).maxCoeff() - r.V.col(1).minCoeff();
    // height in heads: the mesh height scales like the skeleton's (rho_H / rho_H0), within 15%
    CHECK(h / h0 == doctest::Approx(rho / rho0).epsilon(0.15));
  }
}

TEST_CASE("the quadruped sample: rho_H is its length over its head's length, measured on the mesh") {
  // the head: the vertices in front of the neck joint (the sample faces +Z); the ratio: the mesh's
  // extent along Z over theirs
  const auto s = samples::quadruped<double>();
  const double z_neck = s.skeleton.joints[std::size_t(s.skeleton.at("neck"))].position.z();
  auto ratio = [&](const Positions<double>& V) {
    double lo = 1e300, hi = -1e300, hlo = 1e300, hhi = -1e300;
    for (Eigen::Index i = 0; i < V.rows(); ++i) {
      lo = std::min(lo, V(i, 2));
      hi = std::max(hi, V(i, 2));
      if (s.mesh.V(i, 2) <= z_neck) continue;
      hlo = std::min(hlo, V(i, 2));
      hhi = std::max(hhi, V(i, 2));
    }
    return (hi - lo) / (hhi - hlo);
  };
  Stylizer<double> st(s.mesh, s.skeleton);
  for (double rho : {2.0, 2.5, 3.5}) {
    StylizeParams<double> p;
    p.proportions.head_ratio = rho;
    const auto r = st.run(p);
    CAPTURE(rho);
    CHECK(ratio(r.V) == doctest::Approx(rho).epsilon(0.15));
    // the report's own mesh measure (the head bone's region), which the secant step aims at
    CHECK(r.report.mesh_head_ratio == doctest::Approx(rho).epsilon(0.05));
    CHECK(r.report.requested.head_ratio == doctest::Approx(rho));
    CHECK(r.report.achieved.head_ratio == doctest::Approx(rho).epsilon(1e-6));
  }
  // along the bone chain of Eq. 1 instead (the sample's chain ratio is above its length ratio),
  // rho_H 2.5 squeezes the body further
  StylizeParams<double> chain, length;
  chain.proportions.head_ratio = length.proportions.head_ratio = 2.5;
  chain.quadruped_ratio_along_length = false;
  CHECK(measure_proportions(s.skeleton).head_ratio > ratio(s.mesh.V));
  CHECK(ratio(st.run(chain).V) < ratio(st.run(length).V) - 0.1);
}

TEST_CASE("the quadruped sample: its head counted on the mesh does not depend on the resolution") {
  // the head region is cut between vertices (weights/head.hpp), so a midpoint subdivision, the same
  // surface, has the same head length; by whole vertices it gained the midpoints the head bone
  // dominates beyond its last vertex (measured: input ratio 0.42% lower, 1x/4x mean 0.29% of the height)
  const auto s = samples::quadruped<double>();
  const auto fine = subdivide_midpoint(s.mesh);
  Stylizer<double> coarse_st(s.mesh, s.skeleton), fine_st(fine, s.skeleton);
  StylizeParams<double> p;
  p.proportions.head_ratio = 2.5;
  const auto a = coarse_st.run(p), b = fine_st.run(p);
  CHECK(b.report.mesh_input_head_ratio == doctest::Approx(a.report.mesh_input_head_ratio).epsilon(0.002));
  const double h = a.V.col(1).maxCoeff() - a.V.col(1).minCoeff();
  double mean = 0;
  for (Eigen::Index i = 0; i < s.mesh.V.rows(); ++i) mean += (a.V.row(i) - b.V.row(i)).norm();
  mean /= double(s.mesh.V.rows()) * h;
  CHECK(mean < 0.002);  // measured 0.094%
}

namespace {
// the vertices whose largest bone weight is a bone of one of the labels
std::vector<char> dominated_by(const Stylizer<double>& st, const Skeleton<double>& s, std::vector<BoneLabel> labels) {
  const auto bones = s.bones();
  const auto& W = st.weights();
  std::vector<char> in(std::size_t(W.rows()), 0);
  for (Eigen::Index i = 0; i < W.rows(); ++i) {
    Eigen::Index b = 0;
    W.row(i).maxCoeff(&b);
    const auto l = s.joints[std::size_t(bones[std::size_t(b)].child)].label;
    in[std::size_t(i)] = std::find(labels.begin(), labels.end(), l) != labels.end() ? 1 : 0;
  }
  return in;
}
double extent_of(const Positions<double>& V, int axis, const std::vector<char>& only) {
  double lo = 1e300, hi = -1e300;
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (only[std::size_t(i)]) {
      lo = std::min(lo, V(i, axis));
      hi = std::max(hi, V(i, axis));
    }
  return hi - lo;
}
double lowest(const Positions<double>& V, const std::vector<char>& only) {
  double lo = 1e300;
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (only[std::size_t(i)]) lo = std::min(lo, V(i, 1));
  return lo;
}
// RMS distance of the vertices beyond the plane through `p` with normal `n` from their centroid
double head_size(const Positions<double>& V, const Positions<double>& rest, const Vec3<double>& p,
                 const Vec3<double>& n) {
  Vec3<double> c = Vec3<double>::Zero();
  int k = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if ((rest.row(i).transpose() - p).dot(n) > 0) {
      c += V.row(i).transpose();
      ++k;
    }
  c /= k;
  double s = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if ((rest.row(i).transpose() - p).dot(n) > 0) s += (V.row(i).transpose() - c).squaredNorm();
  return std::sqrt(s / k);
}
}  // namespace

TEST_CASE("SD defaults, on the output mesh: the human's head is its widest part, not the torso") {
  // the sample human faces +Z, so its width is along X; the torso: the vertices the body bones dominate
  const auto s = samples::human<double>();
  Stylizer<double> st(s.mesh, s.skeleton);
  const auto head = dominated_by(st, s.skeleton, {BoneLabel::head});
  const auto torso = dominated_by(st, s.skeleton, {BoneLabel::body});
  StylizeParams<double> sd, keep;
  sd.proportions.head_ratio = keep.proportions.head_ratio = 2.5;
  keep.proportions.shoulder_head_ratio = measure_proportions(s.skeleton).shoulder_head_ratio;  // the paper's "keep"
  const auto a = st.run(sd), b = st.run(keep);
  CHECK(extent_of(s.mesh.V, 0, torso) > extent_of(s.mesh.V, 0, head));  // the input: torso wider than the head
  CHECK(extent_of(b.V, 0, torso) > extent_of(b.V, 0, head));            // keep: still a slab
  CHECK(extent_of(a.V, 0, head) > extent_of(a.V, 0, torso));            // the default: the head is wider
  // and chubby, not a stick: the torso is wider for its height than in the input
  CHECK(extent_of(a.V, 0, torso) / extent_of(a.V, 1, torso) >
        1.2 * extent_of(s.mesh.V, 0, torso) / extent_of(s.mesh.V, 1, torso));
}

TEST_CASE("SD defaults, on the output mesh: a quadruped's legs stay visible and its head keeps its size") {
  const auto s = samples::quadruped<double>();
  Stylizer<double> st(s.mesh, s.skeleton);
  const auto body = dominated_by(st, s.skeleton, {BoneLabel::body});
  const auto& j = s.skeleton.joints;
  const Vec3<double> neck = j[std::size_t(s.skeleton.at("neck"))].position,
                     axis = (j[std::size_t(s.skeleton.at("head"))].position - neck).normalized();
  StylizeParams<double> sd, kept;
  sd.proportions.head_ratio = kept.proportions.head_ratio = 2.0;
  kept.proportions.body_leg_ratio = measure_proportions(s.skeleton).body_leg_ratio;  // legs like the body
  const auto a = st.run(sd), b = st.run(kept);
  auto clearance = [&](const Positions<double>& V) {  // the belly's height over the feet, over the height
    return (lowest(V, body) - V.col(1).minCoeff()) / (V.col(1).maxCoeff() - V.col(1).minCoeff());
  };
  const double in = clearance(s.mesh.V);
  CAPTURE(in);
  CHECK(clearance(a.V) > 0.6 * in);
  CHECK(clearance(a.V) > clearance(b.V) + 0.05);
  // the head (beyond the plane across the neck bone at the neck joint) keeps its size within 5%
  CHECK(head_size(a.V, s.mesh.V, neck, axis) / head_size(s.mesh.V, s.mesh.V, neck, axis) ==
        doctest::Approx(1.0).epsilon(0.05));
}
