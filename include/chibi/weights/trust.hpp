#pragma once
/// @file weights/trust.hpp
/// @brief Whether a skeleton can be trusted to drive its mesh: scale-invariant ratios of the
/// skeleton's bones against the vertices those bones dominate in the bone weights.
///
/// Every proportion of Eq. 1 (Shen et al. 2012) is measured in head lengths, so a head bone that
/// covers a fifth of the head squeezes the body five times too far, and a limb chain that sits
/// inside the torso leaves the limb at its full length. Neither shows in the skeleton alone; both
/// show against the mesh. A vertex is dominated by the bone of its largest weight (the head region
/// of StylizeReport::mesh_input_head_ratio). Four checks, each a ratio with no unit and no
/// per-character constant:
///  - head_ratio:  rho_H = (head + neck + body + leg) / head along the bone chain (Eq. 1), against
///                 what a biped (more than 10 is implausible) or a quadruped (15) can have;
///  - head_extent: the extent, along the head bone, of the vertices the head bone dominates, over
///                 the head bone's length (a short head bone still dominates the whole head);
///  - head_area:   the share of the surface area the head bone dominates (a triangle counts by the
///                 share of its corners), at least 2%: a head is more of a character's skin than
///                 that (a person's head is about 9% of the body's surface); a neck joint put high
///                 inside the head, at an ear's base, leaves the head bone a sliver;
///  - limb_extent: per arm or leg chain (hand or feet bones from the joint where the chain starts),
///                 the farthest vertex its bones dominate, measured from that joint, over the
///                 chain's length (the hand or foot reaches beyond the last joint; bones inside the
///                 torso dominate the whole limb from far too short a chain).
/// The bounds (TrustBounds) and the values measured on the shared characters are in README
/// ("Skeleton trust"). The check reports and never throws for an untrusted skeleton: the caller
/// decides (chibify stops unless --trust-skeleton is given).

#include "chibi/error.hpp"
#include "chibi/mesh/traits.hpp"
#include "chibi/skeleton/proportions.hpp"
#include "chibi/skeleton/skeleton.hpp"
#include "chibi/weights/skin.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace chibi {

/// @brief The three checks of check_skeleton (see the file comment).
enum class TrustCheck { head_ratio, head_extent, limb_extent, head_area };

/// @brief "head_ratio", "head_extent", "limb_extent", "head_area".
inline const char* to_string(TrustCheck c) noexcept {
  switch (c) {
    case TrustCheck::head_ratio:
      return "head_ratio";
    case TrustCheck::head_extent:
      return "head_extent";
    case TrustCheck::limb_extent:
      return "limb_extent";
    case TrustCheck::head_area:
      return "head_area";
  }
  return "head_ratio";
}

/// @brief The plausible ranges of check_skeleton's ratios (inclusive). The defaults are generous:
/// about 1.3 to 1.6 times beyond the values measured on characters whose skeletons are right
/// (README "Skeleton trust").
template <class Scalar>
struct TrustBounds {
  Scalar biped_head_ratio = Scalar(10);      ///< largest rho_H of a human (or custom) skeleton
  Scalar quadruped_head_ratio = Scalar(15);  ///< largest rho_H of a quadruped (a giraffe is about 11)
  Scalar head_extent_low = Scalar(0.5);      ///< head region extent / head bone length, at least
  Scalar head_extent_high = Scalar(2.25);    ///< ... at most
  Scalar limb_extent_low = Scalar(0.5);      ///< farthest dominated vertex / chain length, at least
  Scalar limb_extent_high = Scalar(2.5);     ///< ... at most
  Scalar head_area_low = Scalar(0.02);       ///< share of the surface area the head bone dominates, at least
};

/// @brief One measured ratio, its plausible range and the joint it blames.
template <class Scalar>
struct TrustMeasurement {
  TrustCheck check = TrustCheck::head_ratio;
  std::string joint;         ///< the joint at fault if out of range (neck, head, wrist_l, ...)
  Scalar value = 0;          ///< the ratio measured (0 when the bones dominate no vertex)
  Scalar low = 0, high = 0;  ///< the plausible range, inclusive
  std::string message;       ///< one line naming the joint and the fix; empty when in range
  bool passed() const { return value >= low && value <= high; }  ///< false for NaN
};

/// @brief What check_skeleton found.
template <class Scalar>
struct SkeletonTrust {
  /// every ratio measured: head_ratio, head_extent, limb_extent per chain in joint order, head_area
  std::vector<TrustMeasurement<Scalar>> measurements;
  std::vector<TrustMeasurement<Scalar>> findings;  ///< the measurements out of range, in the same order
  bool trusted() const { return findings.empty(); }
};

namespace detail {

inline std::string trust_number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

/// A finding's message: the joint, what is wrong, the range, the fix (one line).
inline std::string trust_message(const std::string& joint, const std::string& what, double low, double high,
                                 const char* where) {
  return cat("joint '", joint, "': ", what, " (plausible ", trust_number(low), " to ", trust_number(high),
             "); fix: --hint ", joint, "=X,Y,Z ", where, ", or --skeleton FILE (--trust-skeleton to use it anyway)");
}

/// The bones of the limb chain starting at joint j (j and its descendants through bones of the
/// same label), its length along the longest path and the joint that path ends at.
template <class Scalar>
void limb_chain(const Skeleton<Scalar>& s, int j, std::vector<char>& in_chain, Scalar& length, int& end) {
  in_chain[static_cast<std::size_t>(j)] = 1;
  Scalar best = 0;
  int best_end = j;
  for (int c : s.children(j)) {
    if (s.joints[static_cast<std::size_t>(c)].label != s.joints[static_cast<std::size_t>(j)].label) continue;
    Scalar l = 0;
    int e = c;
    limb_chain(s, c, in_chain, l, e);
    if (l > best) {
      best = l;
      best_end = e;
    }
  }
  length = s.bone_length(j) + best;
  end = best_end;
}

}  // namespace detail

/// @brief Compares a skeleton with the mesh it drives (see the file comment).
/// @tparam Scalar float or double
/// @param[in] mesh   #V by 3 positions, #F by 3 triangles (in range)
/// @param[in] skel   the skeleton (validated); a quadruped's kind selects its rho_H bound
/// @param[in] W      #V by #bones bone weights, column b = skel.bones()[b] (e.g. heat_weights)
/// @param[in] bounds the plausible ranges
/// @return every measurement, and those out of range as findings with a one-line message
/// @throws chibi::InvalidInput (invalid_skeleton) for an invalid skeleton, (invalid_mesh) for an
///         empty mesh or a non-finite position, (invalid_argument) for W of the wrong shape or with a
///         non-finite entry. An untrusted skeleton is reported, not thrown.
template <class Scalar>
SkeletonTrust<Scalar> check_skeleton(const MeshData<Scalar>& mesh, const Skeleton<Scalar>& skel,
                                     const VertexBoneMatrix<Scalar>& W, const TrustBounds<Scalar>& bounds = {}) {
  const char* fn = "check_skeleton";
  skel.validate();
  const Eigen::Index n = mesh.V.rows();
  const auto bones = skel.bones();
  const auto nb = static_cast<Eigen::Index>(bones.size());
  if (n == 0) detail::fail(ErrorCode::invalid_mesh, fn, "the mesh has no vertices");
  if (!mesh.V.allFinite()) detail::fail(ErrorCode::invalid_mesh, fn, "the mesh has a non-finite coordinate");
  if (W.rows() != n || W.cols() != nb)
    detail::fail(ErrorCode::invalid_argument, fn, "the weights are ", W.rows(), " by ", W.cols(), " but the mesh has ",
                 n, " vertices and the skeleton ", nb, " bones");
  if (!W.allFinite()) detail::fail(ErrorCode::invalid_argument, fn, "the weights have a non-finite entry");
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (mesh.F(f, k) < 0 || mesh.F(f, k) >= n)
        detail::fail(ErrorCode::invalid_mesh, fn, "face ", f, " corner ", k, " references vertex ", mesh.F(f, k),
                     " but the mesh has ", n, " vertices");

  // === the bone that dominates each vertex, per bone the joint it is stored on
  std::vector<int> dominant(static_cast<std::size_t>(n), 0);  // joint index of the dominant bone
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Index b = 0;
    W.row(i).maxCoeff(&b);
    dominant[static_cast<std::size_t>(i)] = bones[static_cast<std::size_t>(b)].child;
  }
  SkeletonTrust<Scalar> out;
  auto add = [&](TrustCheck check, const std::string& joint, Scalar value, Scalar low, Scalar high,
                 const std::string& what, const char* where) {
    TrustMeasurement<Scalar> m{check, joint, value, low, high, {}};
    if (!m.passed()) m.message = detail::trust_message(joint, what, double(low), double(high), where);
    out.measurements.push_back(m);
    if (!m.passed()) out.findings.push_back(m);
  };

  // === head_ratio: rho_H of Eq. 1 against a biped's or a quadruped's
  const int head = head_joint(skel);
  const auto& head_j = skel.joints[static_cast<std::size_t>(head)];
  const std::string neck_name = skel.joints[static_cast<std::size_t>(head_j.parent)].name;
  const bool quadruped = skel.kind == TemplateKind::quadruped;
  const Scalar rho = measure_proportions(skel).head_ratio;
  add(TrustCheck::head_ratio, neck_name, rho, Scalar(1),
      quadruped ? bounds.quadruped_head_ratio : bounds.biped_head_ratio,
      detail::cat("the skeleton's head ratio rho_H is ", detail::trust_number(rho), " for a ",
                  quadruped ? "quadruped" : "biped", ": its head bone ", neck_name, " -> ", head_j.name,
                  " is too short for the body"),
      quadruped ? "where the head meets the neck" : "at the base of the head");

  // === head_extent: the head region along the head bone, over the bone's length
  const Vec3<Scalar> a = skel.joints[static_cast<std::size_t>(head_j.parent)].position, h = head_j.position;
  const Scalar length = (h - a).norm();
  const Vec3<Scalar> dir = (h - a) / length;
  Scalar lo = std::numeric_limits<Scalar>::max(), hi = -lo;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (dominant[static_cast<std::size_t>(i)] != head) continue;
    const Scalar t = (mesh.V.row(i).transpose() - a).dot(dir);
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  const Scalar extent = hi >= lo ? (hi - lo) / length : Scalar(0);
  const bool long_region = extent > bounds.head_extent_high;
  add(TrustCheck::head_extent, long_region ? neck_name : head_j.name, extent, bounds.head_extent_low,
      bounds.head_extent_high,
      detail::cat("the vertices the head bone dominates reach ", long_region ? "" : "only ",
                  detail::trust_number(extent), " times its length along it: ",
                  long_region ? "the head bone covers only part of the head" : "the head joint lies beyond the head"),
      long_region ? "at the base of the head" : (quadruped ? "at the snout tip" : "at the top of the head"));

  // === limb_extent: per arm or leg chain, the farthest vertex it dominates over its length
  std::vector<char> in_chain(skel.joints.size(), 0);
  for (std::size_t j = 0; j < skel.joints.size(); ++j) {
    const auto& jt = skel.joints[j];
    if (jt.parent < 0 || (jt.label != BoneLabel::hand && jt.label != BoneLabel::feet)) continue;
    const auto& root = skel.joints[static_cast<std::size_t>(jt.parent)];
    if (root.parent >= 0 && root.label == jt.label) continue;  // inside a chain, not its start
    std::fill(in_chain.begin(), in_chain.end(), 0);
    Scalar chain = 0;
    int end = static_cast<int>(j);
    detail::limb_chain(skel, static_cast<int>(j), in_chain, chain, end);
    Scalar far = 0;
    for (Eigen::Index i = 0; i < n; ++i)
      if (in_chain[static_cast<std::size_t>(dominant[static_cast<std::size_t>(i)])])
        far = std::max(far, (mesh.V.row(i).transpose() - root.position).norm());
    const Scalar ratio = far / chain;
    const char* limb = jt.label == BoneLabel::hand ? "arm" : "leg";
    const std::string& end_name = skel.joints[static_cast<std::size_t>(end)].name;
    const bool short_chain = ratio > bounds.limb_extent_high;
    add(TrustCheck::limb_extent, end_name, ratio, bounds.limb_extent_low, bounds.limb_extent_high,
        detail::cat("the vertices the ", limb, " chain ", root.name, " -> ", end_name, " dominates reach ",
                    short_chain ? "" : "only ", detail::trust_number(ratio), " times its length from ", root.name, ": ",
                    short_chain ? "the bones are too short or inside the body" : "the chain runs past the limb"),
        jt.label == BoneLabel::hand ? "at the wrist" : "at the ankle");
  }
  // === head_area: the share of the surface the head bone dominates
  {
    Scalar all = 0, mine = 0;
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
      const Vec3<Scalar> p0 = mesh.V.row(mesh.F(f, 0)).transpose(), p1 = mesh.V.row(mesh.F(f, 1)).transpose(),
                         p2 = mesh.V.row(mesh.F(f, 2)).transpose();
      const Scalar area = (p1 - p0).cross(p2 - p0).norm();
      int k = 0;
      for (int c = 0; c < 3; ++c) k += dominant[static_cast<std::size_t>(mesh.F(f, c))] == head ? 1 : 0;
      all += area;
      mine += area * Scalar(k) / Scalar(3);
    }
    const Scalar share = all > 0 ? mine / all : Scalar(0);
    add(TrustCheck::head_area, neck_name, share, bounds.head_area_low, Scalar(1),
        detail::cat("the head bone ", neck_name, " -> ", head_j.name, " dominates only ",
                    detail::trust_number(Scalar(100) * share), "% of the surface: the neck joint is inside the head"),
        quadruped ? "where the head meets the neck" : "at the base of the head");
  }

  return out;
}

}  // namespace chibi
