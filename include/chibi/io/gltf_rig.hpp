#pragma once
/// @file io/gltf_rig.hpp
/// @brief A glTF skin (chibi::io::GltfSkin, from read_gltf) mapped onto chibi's human or
/// quadruped template, so a rigged character is stylized with its own skeleton and weights, and
/// its whole rig carried to the SD rest pose. Optional header, as chibi/io/gltf.hpp.
///
/// Mapping, tried in this order (the first that places every template joint wins):
/// - VRM humanoid bones (the file's VRMC_vrm / VRM extension, GltfSkin::humanoid);
/// - Mixamo names (`mixamorig:Hips`, any namespace before ':' is dropped);
/// - Blender rigify / metarig names (`DEF-spine.001`, `upper_arm.L`; DEF-, ORG- dropped);
/// - Unity / VRM humanoid names on the nodes (`Hips`, `LeftUpperArm`, case-insensitive);
/// - the joint tree's topology and geometry, as for TGF (chibi::map_to_template; it needs 3 to 5
///   end joints for a human, so a rig with fingers is mapped by names only).
/// Human table (template joint <- Mixamo | rigify | VRM):
///   pelvis <- Hips | spine | hips;  spine <- Spine | spine.001 | spine
///   chest <- Spine2, Spine1 | spine.003, spine.002 | upperChest, chest (the first that is above
///            both shoulders; else the shoulders' nearest common ancestor)
///   neck (the head's base) <- Head | spine.006, spine.005 | head
///   head (the head's top) <- HeadTop_End | - | -  (without one: placed above the neck at the
///            highest vertex the head bone holds most)
///   shoulder_l, elbow_l, wrist_l <- LeftArm, LeftForeArm, LeftHand | upper_arm.L, forearm.L,
///            hand.L | leftUpperArm, leftLowerArm, leftHand   (and _r: Right, .R, right)
///   hip_l, knee_l, ankle_l <- LeftUpLeg, LeftLeg, LeftFoot | thigh.L, shin.L, foot.L |
///            leftUpperLeg, leftLowerLeg, leftFoot
/// A template bone a -> c must run down the rig's tree (c's rig joint below a's).
///
/// Every other joint of the rig (clavicles, extra spine and neck joints, fingers, toes, face,
/// hair, a root above the hips) is kept and follows one template bone, rigidly with that bone's
/// rotation, scale and shift (the similarity taking the bone's rest segment to its SD segment):
/// a joint between a and c of a template bone follows it; any other follows, from its nearest
/// mapped ancestor a, a's only child bone, else the bone into a, else (a is the root) the first
/// bone out of it; a joint above the pelvis moves with the pelvis. Its skin weights fold onto the
/// bone it follows (the Stylizer's bone weights); a vertex the skin leaves unweighted takes the
/// nearest bone.

#include "chibi/error.hpp"
#include "chibi/io/gltf.hpp"
#include "chibi/mesh/traits.hpp"
#include "chibi/skeleton/io.hpp"
#include "chibi/skeleton/skeleton.hpp"
#include "chibi/skeleton/templates.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cctype>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace chibi::io {

/// @brief A glTF skin mapped onto a template (see the file comment).
struct GltfRig {
  Skeleton<double> skeleton;        ///< the template's joints at the rig's positions (labels, names of the template)
  std::vector<int> rig_joint;       ///< per skeleton joint: the rig joint it is, -1 for one chibi placed (a head's top)
  std::vector<int> template_joint;  ///< per rig joint: the skeleton joint it is, -1 for the others
  std::vector<int> follows;  ///< per rig joint: the skeleton bone (index of bones()) it moves with; -1: the pelvis
  std::string convention;    ///< "vrm", "mixamo", "rigify", "humanoid names" or "topology"
  Eigen::MatrixXd W;         ///< #V by #bones: the skin's weights folded onto the bones
};

}  // namespace chibi::io

namespace chibi::detail::io::rig {

inline std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// A node name without its namespace ("mixamorig:Hips" -> "hips", "Armature|Hips" -> "hips"),
/// lower case; with strip_def, rigify's DEF- / ORG- prefix dropped too.
inline std::string key(const std::string& name, bool strip_def) {
  std::string s = name.substr(std::min(name.size(), name.find_last_of(":|") + 1));
  s = lower(s);
  if (strip_def && (s.rfind("def-", 0) == 0 || s.rfind("org-", 0) == 0)) s = s.substr(4);
  return s;
}

struct Entry {
  const char* joint;                    ///< the template joint (the left one for sided entries)
  std::vector<const char*> candidates;  ///< names in order of preference ("" entries: none)
};

/// The human table of a convention; left names, the right ones made by `right`.
inline std::vector<Entry> human_table(const std::string& convention) {
  if (convention == "mixamo")
    return {{"pelvis", {"hips"}},         {"spine", {"spine"}},      {"chest", {"spine2", "spine1"}},
            {"neck", {"head"}},           {"head", {"headtop_end"}}, {"shoulder_l", {"leftarm"}},
            {"elbow_l", {"leftforearm"}}, {"wrist_l", {"lefthand"}}, {"hip_l", {"leftupleg"}},
            {"knee_l", {"leftleg"}},      {"ankle_l", {"leftfoot"}}};
  if (convention == "rigify")
    return {{"pelvis", {"spine"}},
            {"spine", {"spine.001"}},
            {"chest", {"spine.003", "spine.002"}},
            {"neck", {"spine.006", "spine.005"}},
            {"head", {}},
            {"shoulder_l", {"upper_arm.l"}},
            {"elbow_l", {"forearm.l"}},
            {"wrist_l", {"hand.l"}},
            {"hip_l", {"thigh.l"}},
            {"knee_l", {"shin.l"}},
            {"ankle_l", {"foot.l"}}};
  // vrm and humanoid names
  return {{"pelvis", {"hips"}},
          {"spine", {"spine"}},
          {"chest", {"upperchest", "chest"}},
          {"neck", {"head"}},
          {"head", {}},
          {"shoulder_l", {"leftupperarm"}},
          {"elbow_l", {"leftlowerarm"}},
          {"wrist_l", {"lefthand"}},
          {"hip_l", {"leftupperleg"}},
          {"knee_l", {"leftlowerleg"}},
          {"ankle_l", {"leftfoot"}}};
}

/// The right side's name of a left one in a convention.
inline std::string right_name(const std::string& left, const std::string& convention) {
  std::string s = left;
  if (convention == "rigify") {
    if (s.size() > 2 && s.compare(s.size() - 2, 2, ".l") == 0) s[s.size() - 1] = 'r';
    return s;
  }
  if (s.rfind("left", 0) == 0) return "right" + s.substr(4);
  return s;
}

/// The rig's tree: is a an ancestor of b (or b itself)?
inline bool ancestor_or_self(const std::vector<int>& parent, int a, int b) {
  for (int k = b, steps = 0; k >= 0 && steps <= static_cast<int>(parent.size());
       k = parent[static_cast<std::size_t>(k)], ++steps)
    if (k == a) return true;
  return false;
}

/// Template joint -> rig joint by the names of a convention; empty when a joint has no match.
inline std::vector<int> by_names(const chibi::io::GltfSkin& skin, const Skeleton<double>& templ,
                                 const std::string& convention) {
  const std::size_t nj = skin.names.size();
  std::vector<std::string> keys(nj);
  for (std::size_t j = 0; j < nj; ++j)
    keys[j] = convention == "vrm" ? lower(skin.humanoid.size() == nj ? skin.humanoid[j] : std::string())
                                  : key(skin.names[j], convention == "rigify");
  auto find = [&](const std::string& k) {
    for (std::size_t j = 0; j < nj; ++j)
      if (!k.empty() && keys[j] == k) return static_cast<int>(j);
    return -1;
  };
  std::vector<int> map(templ.joints.size(), -1);
  std::vector<std::vector<std::string>> candidates(templ.joints.size());
  for (const Entry& e : human_table(convention))
    for (int side = 0; side < 2; ++side) {
      std::string name = e.joint;
      const bool sided = name.size() > 2 && name.compare(name.size() - 2, 2, "_l") == 0;
      if (!sided && side == 1) continue;
      if (side == 1) name[name.size() - 1] = 'r';
      const int t = templ.find(name);
      if (t < 0) continue;
      for (const char* c : e.candidates)
        candidates[static_cast<std::size_t>(t)].push_back(side == 1 ? right_name(c, convention) : std::string(c));
    }
  for (std::size_t t = 0; t < map.size(); ++t)
    for (const auto& c : candidates[t]) {
      const int j = find(c);
      // the chest must be above both shoulders: try the candidates in order
      if (j >= 0 && templ.joints[t].name == "chest") {
        const int sl = find(candidates[static_cast<std::size_t>(templ.find("shoulder_l"))].front());
        const int sr = find(candidates[static_cast<std::size_t>(templ.find("shoulder_r"))].front());
        if (sl < 0 || sr < 0 || !ancestor_or_self(skin.parent, j, sl) || !ancestor_or_self(skin.parent, j, sr))
          continue;
      }
      if (j >= 0) {
        map[t] = j;
        break;
      }
    }
  return map;
}

}  // namespace chibi::detail::io::rig

namespace chibi::io {

/// @brief Maps a glTF skin onto the human (names or topology) or quadruped (topology) template.
/// @param[in] skin the skin, its positions in the frame of V (+Y up)
/// @param[in] V #V by 3 the mesh the skin's weights are for (skin.W is #V by #joints)
/// @param[in] kind human or quadruped
/// @return the template skeleton at the rig's joints, which rig joint each is, what the others
///         follow, and the bone weights (#V by #bones, rows summing to 1)
/// @throws chibi::InvalidInput (invalid_skeleton) when no convention nor the topology places every
///         template joint, naming the joints missing; or the rig has several roots.
inline GltfRig map_gltf_rig(const GltfSkin& skin, const Positions<double>& V, TemplateKind kind = TemplateKind::human) {
  namespace r = chibi::detail::io::rig;
  const char* fn = "map_gltf_rig";
  const int nj = static_cast<int>(skin.names.size());
  if (nj < 2 || skin.parent.size() != skin.names.size() || skin.positions.rows() != nj || skin.W.cols() != nj ||
      skin.W.rows() != V.rows())
    fail(ErrorCode::invalid_argument, fn, "the skin's sizes do not match (", nj, " joints, W ", skin.W.rows(), " by ",
         skin.W.cols(), ", ", V.rows(), " vertices)");
  for (int j = 0; j < nj; ++j) {  // parents in range, no cycle
    int k = j, steps = 0;
    for (; k >= 0 && steps <= nj; ++steps) {
      const int p = skin.parent[static_cast<std::size_t>(k)];
      if (p < -1 || p >= nj)
        fail(ErrorCode::invalid_skeleton, fn, "joint ", j, " '", skin.names[static_cast<std::size_t>(j)],
             "' has parent ", p, " but the skin has ", nj, " joints");
      k = p;
    }
    if (k >= 0)
      fail(ErrorCode::invalid_skeleton, fn, "joint ", j, " '", skin.names[static_cast<std::size_t>(j)],
           "' is on a cycle");
  }
  if (!skin.positions.allFinite() || !skin.W.allFinite() || !V.allFinite())
    fail(ErrorCode::invalid_argument, fn, "a joint position, weight or vertex is not finite");
  if (std::count(skin.parent.begin(), skin.parent.end(), -1) != 1)
    fail(ErrorCode::invalid_skeleton, fn, "the skin has ", std::count(skin.parent.begin(), skin.parent.end(), -1),
         " root joints (one is needed)");
  GltfRig out;
  // === template joint -> rig joint
  Skeleton<double> templ =
      kind == TemplateKind::quadruped ? quadruped_template<double>(false) : human_template<double>();
  std::vector<int> map;
  std::string missing;
  if (kind == TemplateKind::human)
    for (const char* convention : {"vrm", "mixamo", "rigify", "humanoid names"}) {
      std::vector<int> m = r::by_names(skin, templ, convention);
      std::string miss;
      for (std::size_t t = 0; t < m.size(); ++t)
        if (m[t] < 0 && templ.joints[t].name != "head") miss += (miss.empty() ? "" : ", ") + templ.joints[t].name;
      // every template bone runs down the rig's tree
      for (std::size_t t = 0; t < m.size() && miss.empty(); ++t) {
        const int p = templ.joints[t].parent;
        if (p >= 0 && m[t] >= 0 &&
            (m[static_cast<std::size_t>(p)] == m[t] ||
             !r::ancestor_or_self(skin.parent, m[static_cast<std::size_t>(p)], m[t])))
          miss = templ.joints[t].name + " (not below " + templ.joints[static_cast<std::size_t>(p)].name + ")";
      }
      if (miss.empty()) {
        map = std::move(m);
        out.convention = convention;
        break;
      }
      if (missing.empty() && std::count(m.begin(), m.end(), -1) < static_cast<long>(m.size()) - 2)
        missing = std::string(convention) + " names miss " + miss;
    }
  if (map.empty()) {  // the topology, as for TGF
    std::vector<Vec3<double>> pos;
    for (int j = 0; j < nj; ++j) pos.push_back(skin.positions.row(j).transpose());
    Skeleton<double> mapped;
    try {
      mapped = map_to_template<double>(pos, skin.parent, kind);
    } catch (const Error& e) {
      fail(ErrorCode::invalid_skeleton, fn, "the skin's joints could not be mapped onto the ", to_string(kind),
           " template: ", missing.empty() ? std::string() : missing + "; ", "by topology: ", e.what());
    }
    // map_to_template lists the joints breadth first from the root, children in index order
    std::vector<std::vector<int>> ch(static_cast<std::size_t>(nj));
    int root = 0;
    for (int j = 0; j < nj; ++j) {
      if (skin.parent[static_cast<std::size_t>(j)] < 0)
        root = j;
      else
        ch[static_cast<std::size_t>(skin.parent[static_cast<std::size_t>(j)])].push_back(j);
    }
    std::vector<int> order{root};
    for (std::size_t k = 0; k < order.size(); ++k)
      for (int c : ch[static_cast<std::size_t>(order[k])]) order.push_back(c);
    if (kind == TemplateKind::quadruped && mapped.find("tail") >= 0) templ = quadruped_template<double>(true);
    map.assign(templ.joints.size(), -1);
    for (std::size_t t = 0; t < templ.joints.size(); ++t) {
      const int k = mapped.find(templ.joints[t].name);
      if (k < 0) fail(ErrorCode::invalid_skeleton, fn, "by topology, no joint became ", templ.joints[t].name);
      map[t] = order[static_cast<std::size_t>(k)];
    }
    out.convention = "topology";
  }
  // === the skeleton: the template at the rig's joints
  Skeleton<double> s = templ;
  const auto bones = s.bones();
  std::vector<int> bone_of(s.joints.size(), -1);  // skeleton joint -> the bone stored on it
  for (std::size_t b = 0; b < bones.size(); ++b)
    bone_of[static_cast<std::size_t>(bones[b].child)] = static_cast<int>(b);
  out.template_joint.assign(static_cast<std::size_t>(nj), -1);
  for (std::size_t t = 0; t < map.size(); ++t) {
    if (map[t] >= 0) {
      s.joints[t].position = skin.positions.row(map[t]).transpose();
      out.template_joint[static_cast<std::size_t>(map[t])] = static_cast<int>(t);
    }
  }
  // === what each rig joint follows (and where its weights go)
  const std::vector<int>& parent = skin.parent;
  out.follows.assign(static_cast<std::size_t>(nj), -1);
  for (int j = 0; j < nj; ++j) {
    int a = j;
    while (a >= 0 && out.template_joint[static_cast<std::size_t>(a)] < 0) a = parent[static_cast<std::size_t>(a)];
    if (a < 0) continue;  // above the pelvis
    const int ta = out.template_joint[static_cast<std::size_t>(a)];
    const auto kids = s.children(ta);
    int follow = -1;
    for (const int c : kids)
      if (j != a && map[static_cast<std::size_t>(c)] >= 0 &&
          r::ancestor_or_self(parent, j, map[static_cast<std::size_t>(c)]))
        follow = bone_of[static_cast<std::size_t>(c)];
    if (follow < 0) {
      if (kids.size() == 1)
        follow = bone_of[static_cast<std::size_t>(kids[0])];
      else if (s.joints[static_cast<std::size_t>(ta)].parent >= 0)
        follow = bone_of[static_cast<std::size_t>(ta)];
      else
        follow = bone_of[static_cast<std::size_t>(kids.front())];
    }
    out.follows[static_cast<std::size_t>(j)] = follow;
  }
  // === the bone weights: each joint's weight on the bone it follows (above the pelvis: the first bone)
  const Eigen::Index nv = V.rows();
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(nv, static_cast<Eigen::Index>(bones.size()));
  for (int j = 0; j < nj; ++j) {
    const int b = std::max(out.follows[static_cast<std::size_t>(j)], 0);
    W.col(b) += skin.W.col(j);
  }
  // === the head's top when the rig has none: above the neck, at the highest vertex the head bone holds most
  const int head = s.find("head"), neck = s.find("neck"), chest = s.find("chest");
  if (head >= 0 && map[static_cast<std::size_t>(head)] < 0) {
    const Eigen::Vector3d base = s.joints[static_cast<std::size_t>(neck)].position;
    Eigen::Vector3d up = base - s.joints[static_cast<std::size_t>(chest)].position;
    const double neck_length = up.norm();
    up = neck_length > 0 ? Eigen::Vector3d(up / neck_length) : Eigen::Vector3d::UnitY();
    const int hb = bone_of[static_cast<std::size_t>(head)];
    double top = 0;
    for (Eigen::Index v = 0; v < nv; ++v) {
      Eigen::Index best = 0;
      W.row(v).maxCoeff(&best);
      if (best == hb && W(v, hb) > 0) top = std::max(top, (V.row(v).transpose() - base).dot(up));
    }
    if (!(top > 0)) top = neck_length > 0 ? neck_length : 1;
    s.joints[static_cast<std::size_t>(head)].position = base + top * up;
  }
  // a vertex no joint holds: the nearest bone
  for (Eigen::Index v = 0; v < nv; ++v) {
    const double sum = W.row(v).sum();
    if (sum > 0) {
      W.row(v) /= sum;
      continue;
    }
    double best = std::numeric_limits<double>::max();
    Eigen::Index bb = 0;
    for (std::size_t b = 0; b < bones.size(); ++b) {
      const Eigen::Vector3d a = s.joints[static_cast<std::size_t>(bones[b].parent)].position,
                            c = s.joints[static_cast<std::size_t>(bones[b].child)].position, x = V.row(v).transpose();
      const double len2 = (c - a).squaredNorm();
      const double t = len2 > 0 ? std::clamp((x - a).dot(c - a) / len2, 0.0, 1.0) : 0.0;
      const double d = (x - (a + t * (c - a))).squaredNorm();
      if (d < best) best = d, bb = static_cast<Eigen::Index>(b);
    }
    W(v, bb) = 1;
  }
  s.validate();
  out.rig_joint = map;
  out.skeleton = std::move(s);
  out.W = std::move(W);
  return out;
}

/// @brief The rig's joints in the SD rest pose: a template joint where the deformed skeleton puts
/// it, every other one moved with the bone it follows (see the file comment).
/// @param[in] deformed the deformed skeleton (StylizeResult::deformed_skeleton) of rig.skeleton
/// @return #J by 3 joint positions, in the rig's joint order
/// @throws chibi::InvalidInput (invalid_argument) when `deformed` does not match rig.skeleton.
inline Positions<double> carry_gltf_rig(const GltfRig& rig, const GltfSkin& skin, const Skeleton<double>& deformed) {
  const auto& s = rig.skeleton;
  if (deformed.joints.size() != s.joints.size() || skin.names.size() != rig.follows.size() ||
      rig.template_joint.size() != rig.follows.size() ||
      skin.positions.rows() != static_cast<Eigen::Index>(skin.names.size()))
    fail(ErrorCode::invalid_argument, "carry_gltf_rig", "the deformed skeleton has ", deformed.joints.size(),
         " joints, the rig's ", s.joints.size());
  const auto bones = s.bones();
  const int pelvis = s.root();
  Positions<double> P(static_cast<Eigen::Index>(skin.names.size()), 3);
  for (std::size_t j = 0; j < skin.names.size(); ++j) {
    const Eigen::Vector3d x = skin.positions.row(static_cast<Eigen::Index>(j)).transpose();
    const int t = rig.template_joint[j];
    Eigen::Vector3d y;
    if (t >= 0) {
      y = deformed.joints[static_cast<std::size_t>(t)].position;
    } else if (rig.follows[j] < 0) {
      y = x + deformed.joints[static_cast<std::size_t>(pelvis)].position -
          s.joints[static_cast<std::size_t>(pelvis)].position;
    } else {
      const Bone& b = bones[static_cast<std::size_t>(rig.follows[j])];
      const Eigen::Vector3d a = s.joints[static_cast<std::size_t>(b.parent)].position,
                            c = s.joints[static_cast<std::size_t>(b.child)].position,
                            a2 = deformed.joints[static_cast<std::size_t>(b.parent)].position,
                            c2 = deformed.joints[static_cast<std::size_t>(b.child)].position;
      const double l = (c - a).norm(), l2 = (c2 - a2).norm();
      const double scale = l > 0 ? l2 / l : 1.0;
      const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(c - a, c2 - a2);
      y = a2 + scale * (q * (x - a));
    }
    if (!y.allFinite())
      fail(ErrorCode::invalid_argument, "carry_gltf_rig", "joint ", j, " '", skin.names[j], "' is not finite");
    P.row(static_cast<Eigen::Index>(j)) = y.transpose();
  }
  return P;
}

/// @brief The SD rig as glTF joints: the input's rest rotations and scales, the SD positions, and
/// the input's clips retargeted to it.
struct GltfSdRig {
  Skeleton<double> joints;    ///< the rig's joints (names, parents) at their SD rest positions (carry_gltf_rig)
  Eigen::MatrixX4d rotation;  ///< #J by 4 rest rotations, the input's (GltfOptions::joint_rotations)
  Positions<double> scale;    ///< #J by 3 rest scales, the input's (GltfOptions::joint_scales)
  std::vector<GltfAnimation> animations;  ///< the clips on the SD rig (GltfOptions::animations)
  double leg_scale = 1;                   ///< the SD legs' length over the input's
};

/// @brief Puts the rig and its clips in SD form for write_gltf: each joint keeps the input's rest
/// rotation and scale and gets the translation that puts it at its SD position, so a clip's
/// rotations mean what they meant on the input. Rotation and scale channels are copied as they
/// are; translations are scaled about the rest: the root's and every joint's down to the pelvis by
/// the leg scale (the SD legs' length over the input's: the bones labelled feet), so a walk still
/// touches the ground and its stride fits the legs; any other joint's by its offset's scale (SD
/// length over the input's), so a constant channel gives the SD offset.
/// @param[in] rig, skin the mapped skin (map_gltf_rig) and the skin it was mapped from
/// @param[in] deformed the deformed skeleton (StylizeResult::deformed_skeleton) of rig.skeleton
/// @param[in] clips the skin's animations (GltfModel::animations), values relative to the parent joints
/// @throws chibi::InvalidInput (invalid_argument) when the sizes do not match.
inline GltfSdRig sd_gltf_rig(const GltfRig& rig, const GltfSkin& skin, const Skeleton<double>& deformed,
                             const std::vector<GltfAnimation>& clips = {}) {
  namespace g = chibi::detail::io::gltf;
  const Positions<double> P = carry_gltf_rig(rig, skin, deformed);
  const std::size_t nj = skin.names.size();
  const auto nje = static_cast<Eigen::Index>(nj);
  if ((skin.rotation.rows() != 0 && skin.rotation.rows() != nje) || skin.scale.rows() != skin.rotation.rows() ||
      skin.translation.rows() != skin.rotation.rows())
    fail(ErrorCode::invalid_argument, "sd_gltf_rig", "the skin's rest transforms have ", skin.rotation.rows(),
         " rows for ", nj, " joints");
  GltfSdRig out;
  for (std::size_t j = 0; j < nj; ++j)
    out.joints.add(skin.names[j], P.row(static_cast<Eigen::Index>(j)).transpose(), skin.parent[j], BoneLabel::other);
  out.rotation = skin.rotation;
  out.scale = skin.scale;
  if (out.rotation.rows() == 0) {
    out.rotation = Eigen::MatrixX4d::Zero(nje, 4);
    out.rotation.col(3).setOnes();
    out.scale = Positions<double>::Ones(nje, 3);
  }
  // === the leg scale: the bones labelled feet (a human's legs, a quadruped's four)
  const auto bones = rig.skeleton.bones();
  double in_length = 0, sd_length = 0;
  for (const Bone& b : bones)
    if (rig.skeleton.joints[static_cast<std::size_t>(b.child)].label == BoneLabel::feet) {
      const auto p = static_cast<std::size_t>(b.parent), c = static_cast<std::size_t>(b.child);
      in_length += (rig.skeleton.joints[c].position - rig.skeleton.joints[p].position).norm();
      sd_length += (deformed.joints[c].position - deformed.joints[p].position).norm();
    }
  out.leg_scale = in_length > 0 && sd_length > 0 ? sd_length / in_length : 1.0;
  // === the translation channels' scale per joint, about the rest
  const Positions<double> T = g::joint_translations(out.joints, out.rotation, out.scale);
  Skeleton<double> rest;  // the input's joints, for the rest offsets of a skin without rest transforms
  for (std::size_t j = 0; j < nj; ++j)
    rest.add(skin.names[j], skin.positions.row(static_cast<Eigen::Index>(j)).transpose(), skin.parent[j],
             BoneLabel::other);
  const Positions<double> T0 =
      skin.translation.rows() ? skin.translation : g::joint_translations(rest, out.rotation, out.scale);
  const int pelvis = rig.skeleton.root();
  std::vector<double> k(nj, 1.0);
  for (std::size_t j = 0; j < nj; ++j) {
    const auto r = static_cast<Eigen::Index>(j);
    const bool hips = rig.template_joint[j] == pelvis || rig.follows[j] < 0;
    const double l0 = T0.row(r).norm(), l1 = T.row(r).norm();
    k[j] = hips ? out.leg_scale : (l0 > 1e-12 * std::max(1.0, l1) ? l1 / l0 : 1.0);
  }
  for (const GltfAnimation& clip : clips) {
    GltfAnimation c2;
    c2.name = clip.name;
    for (GltfChannel ch : clip.channels) {
      if (ch.joint < 0 || ch.joint >= nje)
        fail(ErrorCode::invalid_argument, "sd_gltf_rig", "a channel animates joint ", ch.joint, " of ", nj);
      if (ch.path == "translation") {
        const auto j = static_cast<std::size_t>(ch.joint);
        const bool cubic = ch.interpolation == "CUBICSPLINE";
        for (Eigen::Index e = 0; e < ch.values.rows(); ++e) {
          if (cubic && e % 3 != 1)
            ch.values.row(e) *= k[j];  // a tangent
          else
            ch.values.row(e) = T.row(ch.joint) + k[j] * (ch.values.row(e) - T0.row(ch.joint));
        }
      }
      c2.channels.push_back(std::move(ch));
    }
    out.animations.push_back(std::move(c2));
  }
  return out;
}

/// @brief Turns a skin and its clips by a rotation R (the input's frame to a working frame): the
/// joint positions, and the root's rest transform and channels (every other joint is relative to
/// its parent, so it does not change).
inline void rotate_gltf_skin(GltfSkin& skin, std::vector<GltfAnimation>& clips, const Eigen::Matrix3d& R) {
  skin.positions = (skin.positions * R.transpose()).eval();
  const auto root = std::find(skin.parent.begin(), skin.parent.end(), -1) - skin.parent.begin();
  if (root >= static_cast<long>(skin.parent.size())) return;
  const Eigen::Quaterniond qr(R);
  auto turn = [&](auto&& x) {
    const Eigen::Quaterniond q = qr * Eigen::Quaterniond(x(3), x(0), x(1), x(2));
    x(0) = q.x(), x(1) = q.y(), x(2) = q.z(), x(3) = q.w();
  };
  if (skin.rotation.rows() > root) {
    skin.translation.row(root) = (R * skin.translation.row(root).transpose()).transpose();
    turn(skin.rotation.row(root));
  }
  for (GltfAnimation& clip : clips)
    for (GltfChannel& ch : clip.channels) {
      if (ch.joint != root) continue;
      for (Eigen::Index e = 0; e < ch.values.rows(); ++e) {
        if (ch.path == "translation")
          ch.values.row(e) = (R * ch.values.row(e).transpose()).transpose();
        else if (ch.path == "rotation")
          turn(ch.values.row(e));
      }
    }
}

}  // namespace chibi::io
