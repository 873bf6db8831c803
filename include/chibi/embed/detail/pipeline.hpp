#pragma once
/// @file embed/detail/pipeline.hpp
/// @brief The embedding pipeline in the canonical frame (+Y up), in double: voxelization,
///        curve skeleton, template choice and fit, front detection, sides, symmetrization and
///        the checks that refuse an untrustworthy result. Not API (see skeleton/embed.hpp).

#include "chibi/embed/detail/human.hpp"
#include "chibi/embed/detail/quadruped.hpp"
#include "chibi/embed/detail/space.hpp"
#include "chibi/error.hpp"
#include "chibi/geometry/union_find.hpp"
#include "chibi/skeleton/skeleton.hpp"
#include "chibi/timings.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace chibi::detail {

/// @brief What the pipeline needs (canonical frame).
struct EmbedJob {
  TemplateKind kind = TemplateKind::automatic;  ///< automatic, human or quadruped
  int tail = -1;                                ///< -1 automatic, 0 off, 1 on
  std::optional<Eigen::Vector3d> front;         ///< unit, horizontal; detected when empty
  std::vector<std::pair<std::string, Eigen::Vector3d>> hints;
  int resolution = 96;
  bool symmetrize = true;
  double scale = 1;  ///< the mesh's coordinates were multiplied by this (a power of two); messages undo it
};

/// @brief What the pipeline found (canonical frame).
struct EmbedOutcome {
  TemplateKind kind = TemplateKind::human;  ///< human or quadruped
  bool tail = false;
  std::vector<std::pair<std::string, Eigen::Vector3d>> joints;
  std::string why, front_source;
  Eigen::Vector3d front = Eigen::Vector3d::UnitZ(), left = Eigen::Vector3d::UnitX();
  double quality = 0, cost = 0, symmetry = 0;
  bool symmetrized = false;
  std::vector<std::string> warnings;
  double t_tree = 0, t_voxels = 0, t_skeleton = 0, t_fit = 0;  // ms
  std::array<int, 3> grid{{0, 0, 0}};
  std::size_t solid_cells = 0, ambiguous_cells = 0, leaves = 0;
  int pieces = 0;
};

/// @brief Snaps a horizontal unit vector to the nearest of +-X, +-Z when within 15 degrees.
inline Eigen::Vector3d snap_horizontal(const Eigen::Vector3d& f) {
  const Eigen::Vector3d axes[4] = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(),
                                   -Eigen::Vector3d::UnitZ()};
  for (const auto& a : axes)
    if (f.dot(a) > std::cos(15.0 * 3.14159265358979323846 / 180.0)) return a;
  return f;
}

/// @brief Votes for the human's front among +-f0 (f0 horizontal, unit): > 0 means f0. Each cue is
///        a signed offset along f0 relative to the height: the soles reach forward of the ankles,
///        the knees bend forward, relaxed hands hang in front of the shoulders, the face (nose)
///        sticks out further than the back of the head.
inline double human_front_vote(const EmbedSpace& s, const HumanPlacement& p, const Eigen::Vector3d& f0,
                               std::string& cues) {
  const double H = s.H, h = s.h();
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  double feet = 0, knees = 0, hands = 0, face = 0;
  for (int i = 0; i < 2; ++i) {
    Eigen::Vector3d a = p.ankle[i];
    a.y() = s.ymin + 0.6 * h;
    const Eigen::Vector3d sole = s.section_centroid(a, up, 0.08 * H);
    feet += (sole - p.ankle[i]).dot(f0) / H;
    knees += (p.knee[i] - 0.5 * (p.hip[i] + p.ankle[i])).dot(f0) / H;
    hands += (p.wrist[i] - p.shoulder[i]).dot(f0) / H;
  }
  // face: furthest solid along +-f0 from the head's axis, over horizontal sections of the head
  const Eigen::Vector3d axis = p.head - p.neck;
  for (double t = 0.25; t <= 0.75; t += 0.125) {
    const Eigen::Vector3d c = p.neck + t * axis;
    double fwd = 0, back = 0;
    for (double d = 0; d < 0.4 * H; d += 0.5 * h) {
      if (s.voxel_at(c + d * f0) >= 0)
        fwd = d;
      else if (d > fwd + 2 * h)
        break;
    }
    for (double d = 0; d < 0.4 * H; d += 0.5 * h) {
      if (s.voxel_at(c - d * f0) >= 0)
        back = d;
      else if (d > back + 2 * h)
        break;
    }
    face += (fwd - back) / H / 5.0;
  }
  const double vote = 3.0 * feet + 1.0 * knees + 1.0 * hands + 2.0 * face;
  std::ostringstream os;
  os.precision(2);
  os << "feet " << 3.0 * feet << ", knees " << knees << ", hands " << hands << ", face " << 2.0 * face;
  cues = os.str();
  return vote;
}

/// @brief Places the named joints of a fitted human in the canonical frame, sides by `left`.
inline std::vector<std::pair<std::string, Eigen::Vector3d>> human_joints(const HumanPlacement& p,
                                                                         const Eigen::Vector3d& left) {
  std::vector<std::pair<std::string, Eigen::Vector3d>> j = {
      {"pelvis", p.pelvis}, {"spine", p.spine}, {"chest", p.chest}, {"neck", p.neck}, {"head", p.head}};
  const int la = (p.shoulder[0] - p.shoulder[1]).dot(left) > 0 ? 0 : 1;
  const int ll = (p.hip[0] - p.hip[1]).dot(left) > 0 ? 0 : 1;
  for (int side = 0; side < 2; ++side) {
    const int a = side == 0 ? la : 1 - la, l = side == 0 ? ll : 1 - ll;
    const std::string sfx = side == 0 ? "_l" : "_r";
    j.push_back({"shoulder" + sfx, p.shoulder[a]});
    j.push_back({"elbow" + sfx, p.elbow[a]});
    j.push_back({"wrist" + sfx, p.wrist[a]});
    j.push_back({"hip" + sfx, p.hip[l]});
    j.push_back({"knee" + sfx, p.knee[l]});
    j.push_back({"ankle" + sfx, p.ankle[l]});
  }
  return j;
}

/// @brief Places the named joints of a fitted quadruped in the canonical frame, sides by `left`.
inline std::vector<std::pair<std::string, Eigen::Vector3d>> quadruped_joints(const QuadrupedPlacement& p,
                                                                             const Eigen::Vector3d& left) {
  std::vector<std::pair<std::string, Eigen::Vector3d>> j = {
      {"pelvis", p.pelvis}, {"spine", p.spine}, {"chest", p.chest}, {"neck", p.neck}, {"head", p.head}};
  const int lf = (p.shoulder[0] - p.shoulder[1]).dot(left) > 0 ? 0 : 1;
  const int lh = (p.hip[0] - p.hip[1]).dot(left) > 0 ? 0 : 1;
  for (int side = 0; side < 2; ++side) {
    const int a = side == 0 ? lf : 1 - lf, b = side == 0 ? lh : 1 - lh;
    const std::string sfx = side == 0 ? "_l" : "_r";
    j.push_back({"shoulder" + sfx, p.shoulder[a]});
    j.push_back({"elbow" + sfx, p.elbow[a]});
    j.push_back({"forefoot" + sfx, p.forefoot[a]});
    j.push_back({"hip" + sfx, p.hip[b]});
    j.push_back({"knee" + sfx, p.knee[b]});
    j.push_back({"hindfoot" + sfx, p.hindfoot[b]});
  }
  if (p.has_tail) j.push_back({"tail", p.tail});
  return j;
}

inline Eigen::Vector3d& joint_ref(std::vector<std::pair<std::string, Eigen::Vector3d>>& j, const std::string& n) {
  for (auto& x : j)
    if (x.first == n) return x.second;
  return j.front().second;
}

/// @brief Mirrors the left/right pairs onto each other and the centre joints onto the plane, each
///        only where it moves the joints by less than `tol` (an asymmetric pose keeps its limbs).
inline void symmetrize_joints(std::vector<std::pair<std::string, Eigen::Vector3d>>& j, const Eigen::Vector3d& o,
                              const Eigen::Vector3d& n, double tol) {
  auto mirror = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(p - 2.0 * (p - o).dot(n) * n); };
  for (auto& x : j) {
    const std::string& name = x.first;
    if (name.size() > 2 && name.compare(name.size() - 2, 2, "_l") == 0) {
      Eigen::Vector3d& r = joint_ref(j, name.substr(0, name.size() - 2) + "_r");
      if ((x.second - mirror(r)).norm() > 2.0 * tol) continue;
      const Eigen::Vector3d avg = 0.5 * (x.second + mirror(r));
      x.second = avg;
      r = mirror(avg);
    } else if (!(name.size() > 2 && name.compare(name.size() - 2, 2, "_r") == 0)) {
      if (std::abs((x.second - o).dot(n)) < tol) x.second -= (x.second - o).dot(n) * n;
    }
  }
}

/// @brief What a refused embedding's message suggests.
inline const char* embed_advice() {
  return "; try another template (--template / TemplateKind), the right up axis (--up / EmbedOptions::up), "
         "a skeleton file (--skeleton), or joint hints for the parts that were missed (--hint name=x,y,z / "
         "EmbedOptions::hints)";
}

[[noreturn]] inline void embed_fail(const std::string& what, const char* kind) {
  fail(ErrorCode::embedding_failed, "embed", what, " (", kind, ")", embed_advice());
}

/// @brief The reason in a refused embedding's message (without the prefix and the advice).
inline std::string embed_reason(const std::string& msg) {
  std::string r = msg;
  const std::size_t a = r.find(": ");
  if (a != std::string::npos) r = r.substr(a + 2);
  const std::size_t b = r.find(embed_advice());
  if (b != std::string::npos) r = r.substr(0, b);
  return r;
}

/// @brief Why a mesh gives too little solid (or too thin a box) for a skeleton, when its vertices
///        tell: its pieces lie far apart, or a stray vertex lies far from the rest and stretches
///        the bounding box (so the cells outgrow the character). Empty when neither: the faces
///        then enclose no volume (zero-area faces, a sheet, a thin shell). F valid for V; lengths
///        in the message are divided by `scale` (the factor V was multiplied by).
inline std::string sparse_mesh_cause(const std::vector<Eigen::Vector3d>& V, const std::vector<std::array<int, 3>>& F,
                                     double scale = 1) {
  if (F.empty()) return {};
  // === pieces: the largest (by the diagonal of its bounding box) against the whole
  geometry::UnionFind uf(V.size());
  for (const auto& f : F) {
    uf.unite(f[0], f[1]);
    uf.unite(f[1], f[2]);
  }
  std::vector<Eigen::AlignedBox3d> box(V.size());
  std::vector<std::size_t> faces(V.size(), 0);
  std::vector<char> used(V.size(), 0);
  Eigen::AlignedBox3d whole;
  for (const auto& f : F) {
    const std::size_t r = static_cast<std::size_t>(uf.find(f[0]));
    ++faces[r];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& p = V[static_cast<std::size_t>(f[static_cast<std::size_t>(k)])];
      box[r].extend(p);
      whole.extend(p);
      used[static_cast<std::size_t>(f[static_cast<std::size_t>(k)])] = 1;
    }
  }
  const double span = whole.diagonal().norm();
  std::size_t best = 0, pieces = 0;
  for (std::size_t r = 0; r < V.size(); ++r) {
    if (!faces[r]) continue;
    ++pieces;
    if (!faces[best] || box[r].diagonal().norm() > box[best].diagonal().norm()) best = r;
  }
  // the used vertex farthest from a box
  auto farthest = [&](const Eigen::AlignedBox3d& b, double& d) {
    std::size_t far = 0;
    d = -1;
    for (std::size_t i = 0; i < V.size(); ++i)
      if (used[i] && b.exteriorDistance(V[i]) > d) {
        d = b.exteriorDistance(V[i]);
        far = i;
      }
    return far;
  };
  double d = 0;
  const double largest = box[best].diagonal().norm();
  if (pieces > 1 && span > 0 && largest < 0.05 * span) {
    const std::size_t far = farthest(box[best], d);
    return cat("its ", pieces, " pieces lie far apart: together they span ", span / scale, " but the largest (",
               faces[best], " faces) only ", largest / scale, ", and vertex ", far, " is ", d / scale,
               " from it; embed one character at a time, or remove the stray pieces");
  }
  // === a stray vertex: the box of the used vertices without the farthest 1% along each axis
  std::vector<double> c;
  Eigen::AlignedBox3d core;
  for (int a = 0; a < 3; ++a) {
    c.clear();
    for (std::size_t i = 0; i < V.size(); ++i)
      if (used[i]) c.push_back(V[i][a]);
    const std::size_t lo = c.size() / 100, hi = c.size() - 1 - c.size() / 100;
    std::nth_element(c.begin(), c.begin() + static_cast<std::ptrdiff_t>(lo), c.end());
    const double clo = c[lo];
    std::nth_element(c.begin(), c.begin() + static_cast<std::ptrdiff_t>(hi), c.end());
    core.min()[a] = clo;
    core.max()[a] = c[hi];
  }
  const double core_span = core.diagonal().norm();
  if (core_span > 0 && span > 20 * core_span) {
    const std::size_t far = farthest(core, d);
    return cat("vertex ", far, " lies ", d / scale, " from the rest of the mesh, which spans ", core_span / scale,
               ", and stretches the bounding box (so the voxels outgrow the character); remove it");
  }
  return {};
}

/// @brief Fits template `kind` (1 human, 2 quadruped) to the prepared space and checks the result.
/// @throws chibi::Error (embedding_failed) when the fit is not trustworthy.
inline void fit_template(const EmbedSpace& s, const geometry::WindingTree& tree, const EmbedJob& job, TemplateKind kind,
                         const HumanChoice& hc, const QuadrupedChoice& qc, EmbedOutcome& out) {
  const double H = s.H;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  out.kind = kind;
  if (kind == TemplateKind::human) {
    if (hc.head < 0 || !std::isfinite(hc.cost))
      embed_fail("no two feet, two hands and a head were found in the shape's extremities", "human template");
    if (hc.cost > 8.0)
      embed_fail("the best human layout is implausible (cost " + std::to_string(hc.cost) + ")", "human template");
    out.cost = hc.cost;
    const HumanPlacement p = place_human(s, hc);
    if (!p.legs_part) embed_fail("the two feet found are not on separate legs", "human template");
    // front: given, or voted among the two horizontal normals of the body's lateral axis (the
    // normal of the solid's mirror plane, or the line through the hips and shoulders)
    const Eigen::Vector3d lat = p.lateral;
    Eigen::Vector3d front;
    if (job.front) {
      front = *job.front;
      out.front_source = "given";
    } else {
      const Eigen::Vector3d f0 = lat.cross(up);
      std::string cues;
      const double vote = human_front_vote(s, p, f0, cues);
      if (vote < 0) human_front_vote(s, p, -f0, cues);  // report the cues for the chosen side
      front = snap_horizontal(vote >= 0 ? f0 : Eigen::Vector3d(-f0));
      out.front_source = "detected (" + cues + ")";
      if (std::abs(vote) < 0.01)
        out.warnings.push_back("the front of the character is uncertain (" + cues +
                               "); pass the front axis if left and right are swapped");
    }
    out.front = front;
    out.left = up.cross(front);
    out.joints = human_joints(p, out.left);
  } else {
    if (qc.head < 0 || !std::isfinite(qc.cost))
      embed_fail("no four feet and a head were found in the shape's extremities", "quadruped template");
    if (qc.cost > 6.0)
      embed_fail("the best quadruped layout is implausible (cost " + std::to_string(qc.cost) + ")",
                 "quadruped template");
    out.cost = qc.cost;
    const QuadrupedPlacement p = place_quadruped(s, qc);
    // four separate legs: left from right in each pair, and the front legs from the hind legs
    const double lo = s.ymin + 0.02 * H, extra = 4 * s.h();
    if (!std::isfinite(parting_height(s, p.fore[0], p.fore[1], p.fore[0].p.front().y(), lo, extra)) ||
        !std::isfinite(parting_height(s, p.hind[0], p.hind[1], p.hind[0].p.front().y(), lo, extra)) ||
        !std::isfinite(parting_height(s, p.fore[0], p.hind[0],
                                      std::min(p.fore[0].p.front().y(), p.hind[0].p.front().y()), lo, extra)))
      embed_fail("the four feet found are not on four separate legs", "quadruped template");
    out.tail = p.has_tail;
    Eigen::Vector3d front = horizontal(p.chest - p.pelvis);
    if (job.front) {
      if (front.dot(*job.front) < 0)
        out.warnings.push_back("the given front is opposite the head found; the head was kept");
      front = *job.front;
      out.front_source = "given";
    } else {
      front = snap_horizontal(front.normalized());
      out.front_source = "detected (from the hind legs to the front legs and the head)";
    }
    out.front = front;
    out.left = up.cross(front);
    out.joints = quadruped_joints(p, out.left);
  }
  if (job.tail == 1 && kind == TemplateKind::quadruped && !out.tail)
    embed_fail("no tail was found", "quadruped template with tail");

  // ---- hints: sided hints name the sides (swap left and right if they say so), then the user's
  // positions win
  {
    int agree = 0, disagree = 0;
    for (const auto& [name, pos] : job.hints) {
      const Side sd = side_from_name(name);
      if (sd == Side::center) continue;
      const std::string other = name.substr(0, name.size() - 2) + (sd == Side::left ? "_r" : "_l");
      bool has = false;
      for (const auto& j : out.joints) has = has || j.first == name;
      if (!has) continue;
      const double d_same = (joint_ref(out.joints, name) - pos).norm(),
                   d_other = (joint_ref(out.joints, other) - pos).norm();
      (d_same <= d_other ? agree : disagree) += 1;
    }
    if (disagree > agree) {
      out.front = -out.front;
      out.left = -out.left;
      out.front_source += ", sides from the hints";
      for (auto& j : out.joints) {
        const Side sd = side_from_name(j.first);
        if (sd != Side::center) j.first = j.first.substr(0, j.first.size() - 2) + (sd == Side::left ? "_r" : "_l");
      }
    }
  }
  for (const auto& [name, pos] : job.hints) {
    bool found = false;
    for (auto& j : out.joints)
      if (j.first == name) {
        if ((j.second - pos).norm() > 0.15 * H)
          out.warnings.push_back("hint for '" + name + "' is far from where the joint was found; kept the hint");
        j.second = pos;
        found = true;
      }
    if (!found)
      out.warnings.push_back("hint for '" + name + "' names no joint of the " +
                             std::string(kind == TemplateKind::human ? "human" : "quadruped") + " template; ignored");
  }

  // ---- symmetry: on a mirror-symmetric solid, mirror the pairs onto each other
  {
    const Eigen::Vector3d n = out.left;
    double off = 0;
    int cnt = 0;
    for (const auto& j : out.joints)
      if (side_from_name(j.first) == Side::center) {
        off += j.second.dot(n);
        ++cnt;
      }
    off /= std::max(cnt, 1);
    double best = -1, best_off = off;
    for (double d = -2.0 * s.h(); d <= 2.0 * s.h() + 1e-12; d += 0.25 * s.h()) {
      const double ov = mirror_overlap(s, (off + d) * n, n);
      if (ov > best) {
        best = ov;
        best_off = off + d;
      }
    }
    out.symmetry = best;
    if (job.symmetrize && best > 0.85 && job.hints.empty()) {
      auto sym = out.joints;
      symmetrize_joints(sym, best_off * n, n, 0.04 * H);
      // keep a mirrored joint only where it is still inside the solid
      for (std::size_t k = 0; k < sym.size(); ++k)
        if (s.voxel_at(sym[k].second) >= 0 || s.voxel_at(out.joints[k].second) < 0)
          out.joints[k].second = sym[k].second;
      out.symmetrized = true;
    }
  }

  // ---- every joint inside the mesh (winding number), moved to the nearest inside cell if not
  for (auto& j : out.joints) {
    if (std::abs(tree(j.second)) > 0.5) continue;
    const Eigen::Vector3d g = s.grid.to_grid(j.second);
    double best = 1e300;
    Eigen::Vector3d bp = j.second;
    const int R = 3;
    for (int dz = -R; dz <= R; ++dz)
      for (int dy = -R; dy <= R; ++dy)
        for (int dx = -R; dx <= R; ++dx) {
          const int x = static_cast<int>(std::lround(g.x())) + dx, y = static_cast<int>(std::lround(g.y())) + dy,
                    z = static_cast<int>(std::lround(g.z())) + dz;
          if (x < 0 || y < 0 || z < 0 || x >= s.grid.n[0] || y >= s.grid.n[1] || z >= s.grid.n[2]) continue;
          if (s.sg.id[s.grid.index(x, y, z)] < 0) continue;
          const Eigen::Vector3d c = s.grid.origin + s.h() * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5);
          const double d = (c - j.second).squaredNorm();
          if (d < best && std::abs(tree(c)) > 0.5) {
            best = d;
            bp = c;
          }
        }
    if (best == 1e300)
      embed_fail("joint '" + j.first + "' is outside the mesh and no inside point is near",
                 kind == TemplateKind::human ? "human template" : "quadruped template");
    if (job.hints.empty() || (bp - j.second).norm() > 0) {
      bool hinted = false;
      for (const auto& hnt : job.hints) hinted = hinted || hnt.first == j.first;
      if (hinted)
        out.warnings.push_back("hint for '" + j.first + "' is outside the mesh; moved to the nearest inside point");
    }
    j.second = bp;
  }

  // ---- sanity of the proportions
  auto P = [&](const std::string& n) { return joint_ref(out.joints, n); };
  const char* kname = kind == TemplateKind::human ? "human template" : "quadruped template";
  auto chain = [&](const std::string& a, const std::string& b, const std::string& c) {
    return (P(a) - P(b)).norm() + (P(b) - P(c)).norm();
  };
  for (const auto& j : out.joints)
    for (const auto& k : out.joints)
      if (&j < &k && (j.second - k.second).norm() < 1e-6 * H)
        embed_fail("joints '" + j.first + "' and '" + k.first + "' coincide", kname);
  if (kind == TemplateKind::human) {
    const double ll = chain("hip_l", "knee_l", "ankle_l"), lr = chain("hip_r", "knee_r", "ankle_r");
    const double al = chain("shoulder_l", "elbow_l", "wrist_l"), ar = chain("shoulder_r", "elbow_r", "wrist_r");
    if (std::min(ll, lr) < 0.05 * H) embed_fail("a leg is shorter than 5% of the height", kname);
    if (std::min(al, ar) < 0.04 * H) embed_fail("an arm is shorter than 4% of the height", kname);
    if (std::max(ll, lr) > 1.7 * std::min(ll, lr)) embed_fail("the legs differ in length by more than 70%", kname);
    if (std::max(al, ar) > 2.0 * std::min(al, ar))
      embed_fail("the arms differ in length by a factor of more than 2", kname);
    if (!(P("head").y() > P("neck").y() && P("neck").y() > P("pelvis").y()))
      embed_fail("the head is not above the neck and the pelvis", kname);
    if (s.yrel(P("ankle_l")) > 0.25 || s.yrel(P("ankle_r")) > 0.25)
      embed_fail("the feet are not near the ground", kname);
  } else {
    const double l[4] = {chain("shoulder_l", "elbow_l", "forefoot_l"), chain("shoulder_r", "elbow_r", "forefoot_r"),
                         chain("hip_l", "knee_l", "hindfoot_l"), chain("hip_r", "knee_r", "hindfoot_r")};
    if (*std::min_element(l, l + 4) < 0.08 * H) embed_fail("a leg is shorter than 8% of the height", kname);
    if (*std::max_element(l, l + 4) > 2.5 * *std::min_element(l, l + 4))
      embed_fail("the legs differ in length by a factor of more than 2.5", kname);
    if ((P("chest") - P("pelvis")).norm() < 0.08 * H)
      embed_fail("the body (pelvis to chest) is shorter than 8% of the height", kname);
    for (const char* f : {"forefoot_l", "forefoot_r", "hindfoot_l", "hindfoot_r"})
      if (s.yrel(P(f)) > 0.25) embed_fail(std::string("foot '") + f + "' is not near the ground", kname);
  }
  out.quality = std::exp(-out.cost / 4.0);
}

/// @brief How many human layouts are scored for the fallback of fit_human_alternatives, and how
///        much more than the best one the others may cost.
constexpr std::size_t kHumanAlternatives = 12;
constexpr double kHumanAlternativeMargin = 1.0;

/// @brief Fits the best human layout, or when its placement fails the checks (a leaf at a box's
///        corner taken for a hand, so the arms differ in length), the next best with the same head
///        and feet (other hands) whose cost is within kHumanAlternativeMargin of the best's: the
///        score ranks layouts by the leaves alone, the checks see the joints placed. Throws the best
///        layout's failure when none passes.
inline void fit_human_alternatives(const EmbedSpace& s, const geometry::WindingTree& tree, const EmbedJob& job,
                                   const std::vector<HumanChoice>& hcs, EmbedOutcome& out) {
  const HumanChoice none;
  const QuadrupedChoice qc;
  if (hcs.empty()) fit_template(s, tree, job, TemplateKind::human, none, qc, out);  // throws
  std::exception_ptr first;
  const HumanChoice& b = hcs.front();
  auto same_body = [&](const HumanChoice& c) {  // the best's head and feet, other hands
    return c.head == b.head && std::min(c.foot[0], c.foot[1]) == std::min(b.foot[0], b.foot[1]) &&
           std::max(c.foot[0], c.foot[1]) == std::max(b.foot[0], b.foot[1]);
  };
  // (sorted by cost: once the next is beyond the margin, so are the rest)
  auto next_within_margin = [&](std::size_t k) {
    return k + 1 < hcs.size() && hcs[k + 1].cost <= b.cost + kHumanAlternativeMargin;
  };
  for (std::size_t k = 0; k < hcs.size(); ++k) {
    if (k > 0 && !same_body(hcs[k])) {
      if (next_within_margin(k)) continue;
      break;
    }
    EmbedOutcome attempt = out;
    try {
      fit_template(s, tree, job, TemplateKind::human, hcs[k], qc, attempt);
    } catch (const Error&) {
      if (k == 0) first = std::current_exception();
      if (next_within_margin(k)) continue;
      break;
    }
    if (k > 0)
      attempt.warnings.push_back("the best human layout failed its checks; the next best that passes (" +
                                 std::to_string(k + 1) + " of " + std::to_string(hcs.size()) + ", cost " +
                                 std::to_string(hcs[k].cost) + " against " + std::to_string(hcs.front().cost) +
                                 ") was taken");
    out = attempt;
    return;
  }
  std::rethrow_exception(first);  // (set: only a failed best layout gets past it)
}

/// @brief The extremity hints of a job (positions of joints that end limbs in either template).
inline std::vector<std::pair<std::string, Eigen::Vector3d>> extremity_hints(const EmbedJob& job) {
  static const char* names[] = {"head",       "wrist_l",    "wrist_r",    "ankle_l",    "ankle_r",
                                "forefoot_l", "forefoot_r", "hindfoot_l", "hindfoot_r", "tail"};
  std::vector<std::pair<std::string, Eigen::Vector3d>> out;
  for (const auto& h : job.hints)
    for (const char* n : names)
      if (h.first == n) out.push_back(h);
  return out;
}

/// @brief Runs the pipeline on the canonical mesh (V: +Y up).
/// @throws chibi::Error (embedding_failed) when no trustworthy embedding is found.
inline EmbedOutcome run_embedding(const std::vector<Eigen::Vector3d>& V, const std::vector<std::array<int, 3>>& F,
                                  const EmbedJob& job) {
  using clock = std::chrono::steady_clock;
  EmbedOutcome out;
  auto t0 = clock::now();
  const geometry::WindingTree tree(V, F);
  out.t_tree = elapsed_ms(t0);
  t0 = clock::now();
  EmbedSpace s;
  build_space_voxels(s, V, F, tree, job.resolution);
  out.t_voxels = elapsed_ms(t0);
  // too little solid for a curve skeleton (zero-area faces, an open sheet, a far vertex that
  // makes the cells larger than the character): refused before the skeleton is traced
  if (s.sg.size() < 50) {
    const std::string cause = sparse_mesh_cause(V, F, job.scale);
    embed_fail(
        "the mesh encloses almost no volume at this resolution (" + std::to_string(s.sg.size()) +
            " solid cells in its largest piece): " +
            (cause.empty() ? "its faces enclose nothing (zero-area faces, an open sheet or a thin shell)" : cause),
        "no solid");
  }
  t0 = clock::now();
  const auto ext_hints = extremity_hints(job);
  std::vector<Eigen::Vector3d> tips;
  for (const auto& h : ext_hints) tips.push_back(h.second);
  build_space_skeleton(s, tips);
  s.hints = ext_hints;
  out.t_skeleton = elapsed_ms(t0);
  out.grid = s.grid.n;
  out.ambiguous_cells = s.grid.ambiguous;
  out.solid_cells = s.sg.solid_total;
  out.pieces = s.sg.pieces;
  out.leaves = s.leaves.size();
  if (s.n < 3)
    embed_fail("the shape has no extremities (its curve skeleton has " + std::to_string(s.n) +
                   " nodes: a ball or a blob), so no human or quadruped layout was found",
               "no limbs");
  std::vector<std::string> warnings;
  if (s.sg.pieces > 1 && double(s.sg.size()) < 0.9 * double(s.sg.solid_total))
    warnings.push_back("the solid has " + std::to_string(s.sg.pieces) +
                       " separate pieces; the skeleton is in the largest (" +
                       std::to_string(int(100.0 * s.sg.size() / double(s.sg.solid_total))) + "% of the volume)");
  t0 = clock::now();

  // ---- template choice: the body's axis decides first (upright for a human, level for a
  // quadruped), then the fit costs (the quadruped's without the price of a missing tail); in
  // automatic mode a template whose fit fails its checks gives way to the other
  HumanChoice hc;
  QuadrupedChoice qc;
  std::vector<HumanChoice> hcs;  // the best human layouts, best first
  if (job.kind != TemplateKind::quadruped) {
    hcs = choose_humans(s, kHumanAlternatives);
    if (!hcs.empty()) hc = hcs.front();
  }
  if (job.kind != TemplateKind::human) qc = choose_quadruped(s, job.tail);
  auto spine_rise = [&](int a, int b) {  // |vertical| / length of the segment between two nodes
    if (a < 0 || b < 0) return 0.0;
    const Eigen::Vector3d d = s.node_pos(b) - s.node_pos(a);
    return d.norm() > 0 ? std::abs(d.y()) / d.norm() : 0.0;
  };
  auto degrees = [&](double rise) { return int(std::round(std::asin(std::min(1.0, rise)) * 57.2958)); };
  std::vector<TemplateKind> order;
  std::string why_h, why_q;
  if (job.kind == TemplateKind::automatic) {
    const bool human_ok =
        hc.head >= 0 && std::isfinite(hc.cost) && spine_rise(hc.pelvis, hc.hands_pinned ? hc.head : hc.chest) > 0.8;
    const bool quad_ok = qc.head >= 0 && std::isfinite(qc.cost) && spine_rise(qc.pelvis, qc.chest) < 0.7;
    const double hcost = human_ok ? hc.cost : std::numeric_limits<double>::infinity();
    const double qbase = qc.tail >= 0 ? qc.cost : qc.cost - qc.tail_cost;
    const double qcost = quad_ok ? qbase + 0.5 : std::numeric_limits<double>::infinity();
    if (!human_ok && !quad_ok)
      embed_fail("neither a standing human nor a quadruped on four feet was found", "automatic template");
    std::ostringstream wh, wq;
    wh.precision(3);
    wq.precision(3);
    wh << "human: two feet on the ground, an upright body (pelvis to chest "
       << degrees(spine_rise(hc.pelvis, hc.hands_pinned ? hc.head : hc.chest))
       << " degrees from horizontal), arms and a head; fit cost " << hc.cost;
    if (quad_ok)
      wh << " vs " << qcost << " as a quadruped";
    else
      wh << ", no quadruped layout";
    wq << "quadruped: four feet on the ground, a horizontal body (pelvis to chest "
       << degrees(spine_rise(qc.pelvis, qc.chest)) << " degrees from horizontal), a head in front; fit cost " << qcost;
    if (human_ok)
      wq << " vs " << hc.cost << " as a human";
    else
      wq << ", no human layout";
    why_h = wh.str();
    why_q = wq.str();
    order.push_back(hcost <= qcost ? TemplateKind::human : TemplateKind::quadruped);
    if (order[0] == TemplateKind::human && quad_ok) order.push_back(TemplateKind::quadruped);
    if (order[0] == TemplateKind::quadruped && human_ok) order.push_back(TemplateKind::human);
  } else {
    order.push_back(job.kind);
    why_h = why_q = "requested";
  }
  // a quadruped on more legs than four: leaves down on the ground like its chosen feet, at the
  // end of a branch at least half as long as a foot's and away from every chosen foot (not a toe
  // or a heel of one). Two or more are legs, not a tail or a staff lying on the ground.
  auto extra_feet = [&](TemplateKind k) {
    if (k != TemplateKind::quadruped) return 0;
    const std::vector<int> feet = {qc.fore[0], qc.fore[1], qc.hind[0], qc.hind[1]}, used = {qc.head, qc.tail};
    double top = -1, branch = std::numeric_limits<double>::infinity();
    for (int f : feet) {
      if (f < 0) return 0;
      top = std::max(top, s.yrel(s.node_pos(f)));
      branch = std::min(branch, s.importance[static_cast<std::size_t>(f)]);
    }
    int extra = 0;
    for (int l : s.leaves) {
      if (std::find(feet.begin(), feet.end(), l) != feet.end() || std::find(used.begin(), used.end(), l) != used.end())
        continue;
      if (s.yrel(s.node_pos(l)) > top + 0.05 || s.importance[static_cast<std::size_t>(l)] < 0.5 * branch) continue;
      double near = std::numeric_limits<double>::infinity();
      for (int f : feet) near = std::min(near, (s.node_pos(l) - s.node_pos(f)).norm());
      if (near > 0.1 * s.H) ++extra;
    }
    return extra;
  };
  std::string first_failure;
  for (std::size_t i = 0; i < order.size(); ++i) {
    EmbedOutcome attempt = out;
    attempt.warnings = warnings;
    try {
      if (const int extra = extra_feet(order[i]); extra >= 2)
        fail(ErrorCode::embedding_failed, "embed", "the shape stands on ", extra, " more feet than a ",
             to_string(order[i]), " has: a many-legged shape is not a ", to_string(order[i]), embed_advice());
      if (order[i] == TemplateKind::human)
        fit_human_alternatives(s, tree, job, hcs, attempt);
      else
        fit_template(s, tree, job, order[i], hc, qc, attempt);
    } catch (const Error& e) {
      if (i + 1 == order.size()) {
        if (first_failure.empty()) throw;
        fail(ErrorCode::embedding_failed, "embed", first_failure, "; and ", embed_reason(e.what()), embed_advice());
      }
      first_failure = embed_reason(e.what());
      continue;
    }
    attempt.why = order[i] == TemplateKind::human ? why_h : why_q;
    if (i > 0)
      attempt.why += " (the " + std::string(to_string(order[0])) + " fit failed its checks: " + first_failure + ")";
    attempt.t_fit = elapsed_ms(t0);
    return attempt;
  }
  return out;  // not reached
}

}  // namespace chibi::detail
