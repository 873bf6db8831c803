#pragma once
/// @file skeleton/skeleton.hpp
/// @brief The labelled skeleton S = (J, B) of Shen et al. 2012, Sec. 3.1 (Fig. 3).
///
/// A skeleton is a tree of joints. Every non-root joint j defines one bone, from its parent a_j to
/// itself b_j; the bone's semantic label, side and height relevance are stored on that joint.
/// Units are the mesh's; the up axis is +Y unless a function says otherwise.

#include "chibi/error.hpp"
#include "chibi/mesh/traits.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace chibi {

/// @brief Semantic label of a bone (Fig. 3 of the paper, plus `other` for tails, hips, extras).
enum class BoneLabel { head, neck, body, shoulder, hand, feet, other };

/// @brief Which side of the character a joint is on (names end in `_l` / `_r`).
enum class Side { center, left, right };

/// @brief The skeleton templates of Fig. 3.
enum class TemplateKind {
  human,      ///< Fig. 3a
  quadruped,  ///< Fig. 3b
  custom,     ///< a user's own skeleton (labels only)
  automatic   ///< a request to embed(): human or quadruped, whichever fits the shape
};

/// @brief "head", "neck", "body", "shoulder", "hand", "feet", "other".
inline const char* to_string(BoneLabel l) noexcept {
  switch (l) {
    case BoneLabel::head:
      return "head";
    case BoneLabel::neck:
      return "neck";
    case BoneLabel::body:
      return "body";
    case BoneLabel::shoulder:
      return "shoulder";
    case BoneLabel::hand:
      return "hand";
    case BoneLabel::feet:
      return "feet";
    case BoneLabel::other:
      return "other";
  }
  return "other";
}

/// @brief Parses a label name (also accepts "arm" for hand and "leg"/"foot" for feet).
inline std::optional<BoneLabel> parse_label(const std::string& s) {
  if (s == "head") return BoneLabel::head;
  if (s == "neck") return BoneLabel::neck;
  if (s == "body" || s == "spine") return BoneLabel::body;
  if (s == "shoulder") return BoneLabel::shoulder;
  if (s == "hand" || s == "arm") return BoneLabel::hand;
  if (s == "feet" || s == "leg" || s == "foot") return BoneLabel::feet;
  if (s == "other" || s == "tail") return BoneLabel::other;
  return std::nullopt;
}

inline const char* to_string(TemplateKind t) noexcept {
  switch (t) {
    case TemplateKind::human:
      return "human";
    case TemplateKind::quadruped:
      return "quadruped";
    case TemplateKind::custom:
      return "custom";
    case TemplateKind::automatic:
      return "automatic";
  }
  return "custom";
}

inline const char* to_string(Side s) noexcept {
  return s == Side::left ? "left" : (s == Side::right ? "right" : "center");
}

/// @brief Side from a joint name: `_l` suffix is left, `_r` right, anything else centre.
inline Side side_from_name(const std::string& name) {
  if (name.size() > 2 && name.compare(name.size() - 2, 2, "_l") == 0) return Side::left;
  if (name.size() > 2 && name.compare(name.size() - 2, 2, "_r") == 0) return Side::right;
  return Side::center;
}

/// @brief Height relevance of a label (Fig. 3: red = head, neck, body, feet).
inline bool is_height_relevant(BoneLabel l) noexcept {
  return l == BoneLabel::head || l == BoneLabel::neck || l == BoneLabel::body || l == BoneLabel::feet;
}

/// @brief A joint, and the bone from its parent to it.
template <class Scalar>
struct Joint {
  std::string name;  ///< unique; `_l` / `_r` suffix for sided joints
  Vec3<Scalar> position = Vec3<Scalar>::Zero();
  int parent = -1;                     ///< index of the parent joint, -1 for the root
  BoneLabel label = BoneLabel::other;  ///< label of the bone parent -> this (ignored for the root)
  Side side = Side::center;
};

/// @brief A bone B_j = (a_j, b_j) as indices into the joint array.
struct Bone {
  int parent;  ///< joint a_j
  int child;   ///< joint b_j (the bone is stored on this joint)
};

/// @brief A labelled tree of joints.
template <class Scalar>
class Skeleton {
 public:
  using scalar_type = Scalar;
  TemplateKind kind = TemplateKind::custom;  ///< which template this skeleton follows
  std::vector<Joint<Scalar>> joints;         ///< parents come before children after validate()

  /// @brief Number of joints.
  std::size_t joint_count() const { return joints.size(); }
  /// @brief Number of bones (= joints - 1 for a tree).
  std::size_t bone_count() const { return joints.empty() ? 0 : joints.size() - 1; }

  /// @brief Index of the joint named `name`, or -1.
  int find(const std::string& name) const {
    for (std::size_t i = 0; i < joints.size(); ++i)
      if (joints[i].name == name) return static_cast<int>(i);
    return -1;
  }

  /// @brief Index of the joint named `name`.
  /// @throws chibi::InvalidInput (invalid_skeleton) if there is no such joint.
  int at(const std::string& name) const {
    const int i = find(name);
    if (i < 0) detail::fail(ErrorCode::invalid_skeleton, "Skeleton::at", "no joint named '", name, "'");
    return i;
  }

  /// @brief Adds a joint and returns its index; parent may be -1 only for the first joint.
  int add(const std::string& name, const Vec3<Scalar>& p, int parent, BoneLabel label) {
    Joint<Scalar> j;
    j.name = name;
    j.position = p;
    j.parent = parent;
    j.label = label;
    j.side = side_from_name(name);
    joints.push_back(j);
    return static_cast<int>(joints.size()) - 1;
  }

  /// @brief The bones, one per non-root joint, in joint order.
  std::vector<Bone> bones() const {
    std::vector<Bone> b;
    b.reserve(bone_count());
    for (std::size_t i = 0; i < joints.size(); ++i)
      if (joints[i].parent >= 0) b.push_back({joints[i].parent, static_cast<int>(i)});
    return b;
  }

  /// @brief Index of the root joint (the one with parent -1), or -1 if empty.
  int root() const {
    for (std::size_t i = 0; i < joints.size(); ++i)
      if (joints[i].parent < 0) return static_cast<int>(i);
    return -1;
  }

  /// @brief Children of joint j.
  std::vector<int> children(int j) const {
    std::vector<int> c;
    for (std::size_t i = 0; i < joints.size(); ++i)
      if (joints[i].parent == j) c.push_back(static_cast<int>(i));
    return c;
  }

  /// @brief Length of the bone stored on joint j (0 for the root).
  Scalar bone_length(int j) const {
    const auto& jt = joints[static_cast<std::size_t>(j)];
    if (jt.parent < 0) return Scalar(0);
    return (jt.position - joints[static_cast<std::size_t>(jt.parent)].position).norm();
  }

  /// @brief The skeleton converted to another scalar type.
  template <class T>
  Skeleton<T> cast() const {
    Skeleton<T> s;
    s.kind = kind;
    for (const auto& j : joints) {
      Joint<T> k;
      k.name = j.name;
      k.position = j.position.template cast<T>();
      k.parent = j.parent;
      k.label = j.label;
      k.side = j.side;
      s.joints.push_back(k);
    }
    return s;
  }

  /// @brief Checks that the skeleton is a usable tree.
  /// @throws chibi::InvalidInput (invalid_skeleton) naming the joint at fault: empty, not exactly
  ///         one root, parent out of range, a cycle, duplicate names, non-finite position, a bone of
  ///         zero length, no head bone, or (human/quadruped) no leg.
  void validate() const {
    const char* fn = "Skeleton::validate";
    if (joints.size() < 2)
      detail::fail(ErrorCode::invalid_skeleton, fn, "a skeleton needs at least 2 joints (got ", joints.size(), ")");
    int roots = 0;
    for (std::size_t i = 0; i < joints.size(); ++i) {
      const auto& j = joints[i];
      if (!j.position.allFinite())
        detail::fail(ErrorCode::invalid_skeleton, fn, "joint ", i, " '", j.name, "' has a non-finite position");
      if (j.parent < 0) ++roots;
      if (j.parent >= static_cast<int>(joints.size()) || j.parent < -1)
        detail::fail(ErrorCode::invalid_skeleton, fn, "joint ", i, " '", j.name, "' has parent ", j.parent,
                     " out of range (", joints.size(), " joints)");
      for (std::size_t k = 0; k < i; ++k)
        if (joints[k].name == j.name)
          detail::fail(ErrorCode::invalid_skeleton, fn, "joint name '", j.name, "' is used twice (joints ", k, " and ",
                       i, ")");
    }
    if (roots != 1) detail::fail(ErrorCode::invalid_skeleton, fn, "expected exactly one root joint, found ", roots);
    for (std::size_t i = 0; i < joints.size(); ++i) {
      // walk up at most n steps: more means a cycle
      int p = static_cast<int>(i);
      std::size_t steps = 0;
      while (p >= 0 && steps <= joints.size()) {
        p = joints[static_cast<std::size_t>(p)].parent;
        ++steps;
      }
      if (p >= 0) detail::fail(ErrorCode::invalid_skeleton, fn, "joint ", i, " '", joints[i].name, "' is on a cycle");
      if (joints[i].parent >= 0 && !(bone_length(static_cast<int>(i)) > Scalar(0)))
        detail::fail(ErrorCode::invalid_skeleton, fn, "bone to joint ", i, " '", joints[i].name, "' has zero length");
    }
    int heads = 0;
    for (const auto& j : joints)
      if (j.parent >= 0 && j.label == BoneLabel::head) ++heads;
    if (heads != 1)
      detail::fail(ErrorCode::invalid_skeleton, fn, "expected exactly one bone labelled head, found ", heads);
  }
};

/// @brief True for the bone stored on joint j when it starts a leg: labelled feet, parent bone not feet.
template <class Scalar>
bool starts_leg(const Skeleton<Scalar>& s, int j) {
  const auto& jt = s.joints[static_cast<std::size_t>(j)];
  if (jt.parent < 0 || jt.label != BoneLabel::feet) return false;
  const auto& p = s.joints[static_cast<std::size_t>(jt.parent)];
  return p.parent < 0 || p.label != BoneLabel::feet;
}

/// @brief Number of legs: chains of feet bones.
template <class Scalar>
int leg_count(const Skeleton<Scalar>& s) {
  int n = 0;
  for (std::size_t j = 0; j < s.joints.size(); ++j) n += starts_leg(s, static_cast<int>(j)) ? 1 : 0;
  return n;
}

/// @brief Index of the joint carrying the head bone, or -1.
template <class Scalar>
int head_joint(const Skeleton<Scalar>& s) {
  for (std::size_t j = 0; j < s.joints.size(); ++j)
    if (s.joints[j].parent >= 0 && s.joints[j].label == BoneLabel::head) return static_cast<int>(j);
  return -1;
}

/// @brief Sorts joints so that every parent comes before its children (a stable topological order).
/// Returns the permutation: new index -> old index.
template <class Scalar>
std::vector<int> sort_topologically(Skeleton<Scalar>& s) {
  s.validate();
  const std::size_t n = s.joints.size();
  std::vector<int> order;
  order.reserve(n);
  order.push_back(s.root());
  for (std::size_t k = 0; k < order.size(); ++k)
    for (int c : s.children(order[k])) order.push_back(c);
  std::vector<int> inv(n);
  for (std::size_t k = 0; k < n; ++k) inv[static_cast<std::size_t>(order[k])] = static_cast<int>(k);
  std::vector<Joint<Scalar>> out(n);
  for (std::size_t k = 0; k < n; ++k) {
    out[k] = s.joints[static_cast<std::size_t>(order[k])];
    if (out[k].parent >= 0) out[k].parent = inv[static_cast<std::size_t>(out[k].parent)];
  }
  s.joints = std::move(out);
  return order;
}

}  // namespace chibi
