#pragma once
/// @file skeleton/io.hpp
/// @brief Skeleton files: chibi's own text format and libigl's TGF (mapped onto a template).
///
/// chibi format, one joint per line, parents before children:
///     # comment
///     template human            (human | quadruped | custom)
///     joint NAME X Y Z PARENT LABEL
/// PARENT is `-` for the root; LABEL is the label of the bone PARENT -> NAME (head, neck, body,
/// shoulder, hand, feet, other; `-` for the root). Names of sided joints end in `_l` / `_r`.
///
/// TGF (libigl): lines "index x y z" (1-based), a line "#", lines "parent child", a line "#".
/// TGF carries no names or labels, so read_tgf maps its joints onto the human or quadruped
/// template by topology and geometry (see map_to_template).

#include "chibi/io/file.hpp"
#include "chibi/io/number.hpp"
#include "chibi/skeleton/skeleton.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace chibi {
namespace detail {

inline std::string read_text_file(const std::filesystem::path& path, const char* fn,
                                  std::size_t max_bytes = 64u << 20) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > max_bytes)
    detail::fail(ErrorCode::parse_error, fn, "'", path.string(), "' is ", size,
                 " bytes, too large for a skeleton file");
  return chibi::io::read_file(path, fn);
}

inline std::vector<std::string> split_ws(const std::string& line) {
  std::vector<std::string> t;
  std::istringstream is(line);
  std::string w;
  while (is >> w) t.push_back(w);
  return t;
}

}  // namespace detail

/// @brief Maps an unnamed, unlabelled joint tree onto the human or quadruped template.
///
/// Rules (up = +Y unless given): leaves are found; human: the highest leaf is the head, the two
/// lowest the feet, the other two the hands; quadruped: the four lowest leaves are the feet, of
/// the rest the highest is the head and one more is a tail. The spine is the path root -> head;
/// the joint where the arms (human) or front legs (quadruped) leave it is the chest. Above the
/// chest the last bone is the head, the one before the neck, the rest body; below it body. A
/// limb's first bone is shoulder (arms, front legs) or, if it is more horizontal than vertical,
/// a hip (other); the rest hand (arms) or feet (legs). Left is +X (the character faces +Z).
/// Joints get template names (pelvis, chest, neck, head, shoulder_l, elbow_l, wrist_l, hip_l,
/// knee_l, ankle_l, forefoot_l, hindfoot_l, tail; extra joints spine, spine2, ..., armN_l, legN_l,
/// foot_l, toe_l).
/// @param[in] positions joint positions
/// @param[in] parent    parent index per joint (-1 for the root)
/// @throws chibi::InvalidInput (invalid_skeleton) naming the joints that could not be mapped.
template <class Scalar>
Skeleton<Scalar> map_to_template(const std::vector<Vec3<Scalar>>& positions, const std::vector<int>& parent,
                                 TemplateKind kind, const Vec3<Scalar>& up_in = Vec3<Scalar>::UnitY()) {
  const char* fn = "map_to_template";
  const int n = static_cast<int>(positions.size());
  if (n < 2 || parent.size() != positions.size())
    detail::fail(ErrorCode::invalid_skeleton, fn, "need at least 2 joints with one parent entry each");
  const Vec3<Scalar> up = up_in.normalized();
  std::vector<std::vector<int>> ch(static_cast<std::size_t>(n));
  int root = -1;
  for (int i = 0; i < n; ++i) {
    if (parent[static_cast<std::size_t>(i)] < 0) {
      if (root >= 0)
        detail::fail(ErrorCode::invalid_skeleton, fn, "joints ", root + 1, " and ", i + 1, " both have no parent");
      root = i;
    } else {
      ch[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])].push_back(i);
    }
  }
  if (root < 0) detail::fail(ErrorCode::invalid_skeleton, fn, "no root joint (every joint has a parent)");
  auto h = [&](int j) { return positions[static_cast<std::size_t>(j)].dot(up); };
  std::vector<int> leaves;
  for (int i = 0; i < n; ++i)
    if (ch[static_cast<std::size_t>(i)].empty() && i != root) leaves.push_back(i);
  auto path_to_root = [&](int j) {
    std::vector<int> p;
    for (int k = j, steps = 0; k >= 0 && steps <= n; k = parent[static_cast<std::size_t>(k)], ++steps) p.push_back(k);
    std::reverse(p.begin(), p.end());
    return p;  // root ... j
  };
  auto list = [&](const std::vector<int>& js) {
    std::string s;
    for (int j : js) s += (s.empty() ? "" : ", ") + std::to_string(j + 1);
    return s;
  };
  std::vector<int> by_height = leaves;
  std::sort(by_height.begin(), by_height.end(), [&](int a, int b) { return h(a) < h(b); });
  const std::size_t want_feet = kind == TemplateKind::quadruped ? 4u : 2u;
  const std::size_t max_leaves = kind == TemplateKind::quadruped ? 6u : 5u;
  if (kind == TemplateKind::custom)
    detail::fail(ErrorCode::invalid_argument, fn, "the template must be human or quadruped");
  if (leaves.size() < want_feet + 1 || leaves.size() > max_leaves)
    detail::fail(ErrorCode::invalid_skeleton, fn, "the ", to_string(kind), " template needs ", want_feet + 1, " to ",
                 max_leaves, " end joints but the file has ", leaves.size(), " (joints ", list(leaves),
                 "); could not map them");
  std::vector<int> feet(by_height.begin(), by_height.begin() + static_cast<long>(want_feet));
  std::vector<int> rest(by_height.begin() + static_cast<long>(want_feet), by_height.end());
  const int head_leaf = rest.back();
  rest.pop_back();
  std::vector<int> arms, tail;
  if (kind == TemplateKind::human) {
    arms = rest;
    if (arms.size() != 2)
      detail::fail(ErrorCode::invalid_skeleton, fn, "expected two hand end joints besides head and feet, found ",
                   arms.size(), " (joints ", list(arms), ")");
  } else {
    tail = rest;
  }
  const auto spine = path_to_root(head_leaf);
  std::vector<int> on_spine(static_cast<std::size_t>(n), -1);
  for (std::size_t k = 0; k < spine.size(); ++k) on_spine[static_cast<std::size_t>(spine[k])] = static_cast<int>(k);
  auto branch_of = [&](int leaf) {  // index on the spine where the leaf's path leaves it
    const auto p = path_to_root(leaf);
    int b = 0;
    for (int j : p)
      if (on_spine[static_cast<std::size_t>(j)] >= 0) b = on_spine[static_cast<std::size_t>(j)];
    return b;
  };
  // chest: where the arms (human) or the front pair of feet (quadruped: the two leaving highest up the spine) branch
  std::vector<int> upper = kind == TemplateKind::human ? arms : feet;
  std::vector<int> front, hind;
  if (kind == TemplateKind::quadruped) {
    std::sort(upper.begin(), upper.end(), [&](int a, int b) { return branch_of(a) > branch_of(b); });
    front = {upper[0], upper[1]};
    hind = {upper[2], upper[3]};
    if (branch_of(front[0]) == branch_of(hind[0]))
      detail::fail(ErrorCode::invalid_skeleton, fn, "all four legs (joints ", list(feet),
                   ") branch from the same joint: cannot tell front from hind");
    upper = front;
  }
  const int chest_idx = std::max(branch_of(upper[0]), branch_of(upper[1]));
  if (branch_of(upper[0]) != branch_of(upper[1]))
    detail::fail(ErrorCode::invalid_skeleton, fn, "the two ", kind == TemplateKind::human ? "arms" : "front legs",
                 " (joints ", list(upper), ") branch from different spine joints ",
                 spine[static_cast<std::size_t>(branch_of(upper[0]))] + 1, " and ",
                 spine[static_cast<std::size_t>(branch_of(upper[1]))] + 1);
  const int above = static_cast<int>(spine.size()) - 1 - chest_idx;
  if (above < 1)
    detail::fail(ErrorCode::invalid_skeleton, fn, "no bone between the chest (joint ",
                 spine[static_cast<std::size_t>(chest_idx)] + 1, ") and the head end");

  Skeleton<Scalar> s;
  s.kind = kind;
  std::vector<int> newidx(static_cast<std::size_t>(n), -1);
  std::vector<std::string> names(static_cast<std::size_t>(n));
  std::vector<BoneLabel> labels(static_cast<std::size_t>(n), BoneLabel::other);
  // spine
  int spine_count = 0;
  for (std::size_t k = 0; k < spine.size(); ++k) {
    const int j = spine[k];
    const int kk = static_cast<int>(k);
    if (kk == 0)
      names[static_cast<std::size_t>(j)] = "pelvis";
    else if (kk == static_cast<int>(spine.size()) - 1) {
      names[static_cast<std::size_t>(j)] = "head";
      labels[static_cast<std::size_t>(j)] = BoneLabel::head;
    } else if (kk == static_cast<int>(spine.size()) - 2 && above >= 2) {
      names[static_cast<std::size_t>(j)] = "neck";
      labels[static_cast<std::size_t>(j)] = BoneLabel::neck;
    } else if (kk == chest_idx) {
      names[static_cast<std::size_t>(j)] = "chest";
      labels[static_cast<std::size_t>(j)] = BoneLabel::body;
    } else {
      ++spine_count;
      names[static_cast<std::size_t>(j)] = spine_count == 1 ? "spine" : "spine" + std::to_string(spine_count);
      labels[static_cast<std::size_t>(j)] = BoneLabel::body;
    }
  }
  if (above == 1) labels[static_cast<std::size_t>(spine.back())] = BoneLabel::head;
  const Vec3<Scalar> origin = positions[static_cast<std::size_t>(root)];
  auto side_sfx = [&](int leaf) {
    return (positions[static_cast<std::size_t>(leaf)] - origin)(0) >= 0 ? std::string("_l") : std::string("_r");
  };
  auto map_limb = [&](int leaf, bool is_arm, bool front_leg) {
    const auto p = path_to_root(leaf);
    std::size_t start = 0;  // first joint after the spine
    while (start < p.size() && on_spine[static_cast<std::size_t>(p[start])] >= 0) ++start;
    const std::string sfx = side_sfx(leaf);
    std::vector<int> chain(p.begin() + static_cast<long>(start), p.end());
    if (chain.size() < 2)
      detail::fail(ErrorCode::invalid_skeleton, fn, "the limb ending at joint ", leaf + 1, " has ", chain.size(),
                   " bone(s); at least 2 are needed");
    std::size_t first = 0;
    auto horizontal = [&](int j) {
      const Vec3<Scalar> d = positions[static_cast<std::size_t>(j)] -
                             positions[static_cast<std::size_t>(parent[static_cast<std::size_t>(j)])];
      return std::abs(d.dot(up)) < Scalar(0.5) * d.norm();
    };
    if (is_arm || front_leg) {
      names[static_cast<std::size_t>(chain[0])] = "shoulder" + sfx;
      labels[static_cast<std::size_t>(chain[0])] = BoneLabel::shoulder;
      first = 1;
    } else if (horizontal(chain[0]) && chain.size() >= 3) {
      names[static_cast<std::size_t>(chain[0])] = "hip" + sfx;
      labels[static_cast<std::size_t>(chain[0])] = BoneLabel::other;
      first = 1;
    }
    const BoneLabel lab = is_arm ? BoneLabel::hand : BoneLabel::feet;
    std::vector<int> rest_chain(chain.begin() + static_cast<long>(first), chain.end());
    if (rest_chain.size() < (is_arm ? 1u : 2u))
      detail::fail(ErrorCode::invalid_skeleton, fn, "the limb ending at joint ", leaf + 1,
                   " is too short after its first bone");
    for (int j : rest_chain) labels[static_cast<std::size_t>(j)] = lab;
    // end name; legs: the "ankle" is the first joint near the ground, later joints foot/toe
    std::size_t end = rest_chain.size() - 1;
    if (!is_arm) {
      const Scalar lo = h(leaf), top = h(chain.front());
      for (std::size_t k = 0; k < rest_chain.size(); ++k)
        if (h(rest_chain[k]) - lo <= Scalar(0.12) * std::abs(top - lo)) {
          end = k;
          break;
        }
      end = std::max<std::size_t>(end, 1);
    }
    // middle joint (elbow/knee): nearest to half the chain length before `end`
    std::size_t mid = 0;
    if (end >= 1) {
      std::vector<Scalar> acc(end + 1, Scalar(0));
      Vec3<Scalar> prev = positions[static_cast<std::size_t>(parent[static_cast<std::size_t>(rest_chain[0])])];
      Scalar sum = 0;
      for (std::size_t k = 0; k <= end; ++k) {
        sum += (positions[static_cast<std::size_t>(rest_chain[k])] - prev).norm();
        acc[k] = sum;
        prev = positions[static_cast<std::size_t>(rest_chain[k])];
      }
      Scalar best = std::numeric_limits<Scalar>::max();
      for (std::size_t k = 0; k < end; ++k)
        if (std::abs(acc[k] - sum / 2) < best) {
          best = std::abs(acc[k] - sum / 2);
          mid = k;
        }
    }
    const std::string mid_name = is_arm ? "elbow" : "knee";
    const std::string mid_q = kind == TemplateKind::quadruped && front_leg ? "elbow" : mid_name;
    const std::string end_name =
        is_arm ? "wrist" : (kind == TemplateKind::human ? "ankle" : (front_leg ? "forefoot" : "hindfoot"));
    int extra = 0, after = 0;
    for (std::size_t k = 0; k < rest_chain.size(); ++k) {
      std::string nm;
      if (k == mid && end >= 1)
        nm = mid_q;
      else if (k == end)
        nm = end_name;
      else if (k > end)
        nm = ++after == 1 ? "foot" : (after == 2 ? "toe" : "toe" + std::to_string(after - 1));
      else
        nm = (is_arm ? "arm" : "leg") + std::to_string(++extra);
      names[static_cast<std::size_t>(rest_chain[k])] = nm + sfx;
    }
  };
  if (kind == TemplateKind::human) {
    for (int a : arms) map_limb(a, true, false);
    for (int f : feet) map_limb(f, false, false);
  } else {
    for (int f : front) map_limb(f, false, true);
    for (int f : hind) map_limb(f, false, false);
    for (std::size_t t = 0; t < tail.size(); ++t) {
      const auto p = path_to_root(tail[t]);
      int k = 0;
      for (int j : p)
        if (on_spine[static_cast<std::size_t>(j)] < 0 && names[static_cast<std::size_t>(j)].empty()) {
          names[static_cast<std::size_t>(j)] = k == 0 ? "tail" : "tail" + std::to_string(k + 1);
          ++k;
        }
    }
  }
  // anything unnamed could not be placed
  std::vector<int> unmapped;
  for (int i = 0; i < n; ++i)
    if (names[static_cast<std::size_t>(i)].empty()) unmapped.push_back(i);
  if (!unmapped.empty())
    detail::fail(ErrorCode::invalid_skeleton, fn, "could not map joints ", list(unmapped), " onto the ",
                 to_string(kind), " template");
  // check sides: the two limbs of a pair must be on opposite sides
  std::map<std::string, int> seen;
  for (int i = 0; i < n; ++i) {
    if (seen.count(names[static_cast<std::size_t>(i)]))
      detail::fail(ErrorCode::invalid_skeleton, fn, "joints ", seen[names[static_cast<std::size_t>(i)]] + 1, " and ",
                   i + 1, " both map to '", names[static_cast<std::size_t>(i)],
                   "' (left and right limbs are on the same side; is the character facing +Z with +Y up?)");
    seen[names[static_cast<std::size_t>(i)]] = i;
  }
  // emit parents first
  std::vector<int> order{root};
  for (std::size_t k = 0; k < order.size(); ++k)
    for (int c : ch[static_cast<std::size_t>(order[k])]) order.push_back(c);
  for (int j : order) {
    const int p = parent[static_cast<std::size_t>(j)];
    newidx[static_cast<std::size_t>(j)] =
        s.add(names[static_cast<std::size_t>(j)], positions[static_cast<std::size_t>(j)],
              p < 0 ? -1 : newidx[static_cast<std::size_t>(p)], labels[static_cast<std::size_t>(j)]);
  }
  s.validate();
  return s;
}

namespace io {

/// @brief Parses chibi's skeleton format from text. `source` names the file in messages.
/// @throws chibi::Error (parse_error) naming the line for unknown keywords, bad numbers, unknown
///         parents or labels; (invalid_skeleton) if the result is not a valid skeleton.
template <class Scalar = double>
Skeleton<Scalar> read_skeleton_string(const std::string& text, const std::string& source = "<string>") {
  const char* fn = "read_skeleton";
  Skeleton<Scalar> s;
  std::istringstream in(text);
  std::string line;
  int ln = 0;
  while (std::getline(in, line)) {
    ++ln;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    const auto t = detail::split_ws(line);
    if (t.empty()) continue;
    if (t[0] == "template") {
      if (t.size() != 2)
        detail::fail(ErrorCode::parse_error, fn, "expected 'template human|quadruped|custom' (", source, " line ", ln,
                     ")");
      if (t[1] == "human")
        s.kind = TemplateKind::human;
      else if (t[1] == "quadruped")
        s.kind = TemplateKind::quadruped;
      else if (t[1] == "custom")
        s.kind = TemplateKind::custom;
      else
        detail::fail(ErrorCode::parse_error, fn, "unknown template '", t[1], "' (", source, " line ", ln, ")");
    } else if (t[0] == "joint") {
      if (t.size() != 7)
        detail::fail(ErrorCode::parse_error, fn, "expected 'joint NAME X Y Z PARENT LABEL' with 7 fields, got ",
                     t.size(), " (", source, " line ", ln, ")");
      Vec3<Scalar> p;
      for (int k = 0; k < 3; ++k)
        if (!chibi::io::parse_number(t[static_cast<std::size_t>(2 + k)], p(k)))
          detail::fail(ErrorCode::parse_error, fn, "bad coordinate '", t[static_cast<std::size_t>(2 + k)], "' (",
                       source, " line ", ln, ")");
      if (s.find(t[1]) >= 0)
        detail::fail(ErrorCode::parse_error, fn, "joint '", t[1], "' defined twice (", source, " line ", ln, ")");
      int parent = -1;
      BoneLabel label = BoneLabel::other;
      if (t[5] != "-") {
        parent = s.find(t[5]);
        if (parent < 0)
          detail::fail(ErrorCode::parse_error, fn, "parent '", t[5], "' of joint '", t[1],
                       "' is not defined before it (", source, " line ", ln, ")");
        const auto l = parse_label(t[6]);
        if (!l)
          detail::fail(ErrorCode::parse_error, fn, "unknown label '", t[6], "' (", source, " line ", ln,
                       "; expected head, neck, body, shoulder, hand, feet or other)");
        label = *l;
      }
      s.add(t[1], p, parent, label);
    } else {
      detail::fail(ErrorCode::parse_error, fn, "unknown keyword '", t[0], "' (", source, " line ", ln, ")");
    }
  }
  if (s.joints.empty()) detail::fail(ErrorCode::parse_error, fn, source, " defines no joints");
  s.validate();
  return s;
}

/// @brief Writes a skeleton in chibi's format (parents are written before children).
template <class Scalar>
std::string write_skeleton_string(const Skeleton<Scalar>& s0) {
  Skeleton<Scalar> s = s0;
  bool ordered = true;
  for (std::size_t i = 0; i < s.joints.size(); ++i) ordered = ordered && s.joints[i].parent < static_cast<int>(i);
  if (!ordered) sort_topologically(s);  // keep the caller's order when it already lists parents first
  std::ostringstream os;
  os.precision(9);
  os << "# chibi skeleton: joint NAME X Y Z PARENT LABEL (LABEL is that of the bone PARENT -> NAME)\n";
  os << "template " << to_string(s.kind) << "\n";
  for (const auto& j : s.joints) {
    os << "joint " << j.name << ' ' << j.position(0) << ' ' << j.position(1) << ' ' << j.position(2) << ' ';
    if (j.parent < 0)
      os << "- -\n";
    else
      os << s.joints[static_cast<std::size_t>(j.parent)].name << ' ' << to_string(j.label) << "\n";
  }
  return os.str();
}

/// @brief Writes a skeleton file in chibi's format, atomically.
/// @throws chibi::Error (io_error) if the file cannot be written.
template <class Scalar>
void write_skeleton(const std::filesystem::path& path, const Skeleton<Scalar>& s) {
  chibi::io::write_file_atomic(path, write_skeleton_string(s), "write_skeleton");
}

/// @brief Parses TGF text and maps it onto a template (see map_to_template).
/// @throws chibi::Error (parse_error) naming the line; (invalid_skeleton) if it cannot be mapped.
template <class Scalar = double>
Skeleton<Scalar> read_tgf_string(const std::string& text, TemplateKind kind = TemplateKind::human,
                                 const std::string& source = "<string>",
                                 const Vec3<Scalar>& up = Vec3<Scalar>::UnitY()) {
  const char* fn = "read_tgf";
  std::istringstream in(text);
  std::string line;
  int ln = 0, section = 0;
  std::map<long, int> index_of;
  std::vector<Vec3<Scalar>> pos;
  std::vector<std::pair<long, long>> edges;
  std::vector<int> edge_line;
  // a joint index: an integer of at most 15 digits (exact in a double, fits a long)
  auto index = [](const std::string& tok, long& out) {
    double v = 0;
    if (!chibi::io::parse_number(tok, v) || !(std::abs(v) <= 1e15) || v != std::floor(v)) return false;
    out = static_cast<long>(v);
    return true;
  };
  while (std::getline(in, line)) {
    ++ln;
    const auto t = detail::split_ws(line);
    if (t.empty()) continue;
    if (t[0] == "#") {
      ++section;
      continue;
    }
    if (section == 0) {
      long id = 0;
      if (t.size() < 4 || !index(t[0], id))
        detail::fail(ErrorCode::parse_error, fn, "expected 'index x y z' with an integer index (", source, " line ", ln,
                     ")");
      Vec3<Scalar> p;
      for (int k = 0; k < 3; ++k)
        if (!chibi::io::parse_number(t[static_cast<std::size_t>(1 + k)], p(k)))
          detail::fail(ErrorCode::parse_error, fn, "bad coordinate '", t[static_cast<std::size_t>(1 + k)], "' (",
                       source, " line ", ln, ")");
      if (index_of.count(id))
        detail::fail(ErrorCode::parse_error, fn, "joint index ", id, " defined twice (", source, " line ", ln, ")");
      index_of[id] = static_cast<int>(pos.size());
      pos.push_back(p);
    } else if (section == 1) {
      long a = 0, b = 0;
      if (t.size() < 2 || !index(t[0], a) || !index(t[1], b))
        detail::fail(ErrorCode::parse_error, fn, "expected 'parent child' joint indices (", source, " line ", ln, ")");
      edges.emplace_back(a, b);
      edge_line.push_back(ln);
    }
  }
  if (pos.empty()) detail::fail(ErrorCode::parse_error, fn, source, " has no joints");
  std::vector<int> parent(pos.size(), -1);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const auto a = index_of.find(edges[e].first), b = index_of.find(edges[e].second);
    if (a == index_of.end() || b == index_of.end())
      detail::fail(ErrorCode::parse_error, fn, "bone ", edges[e].first, " -> ", edges[e].second,
                   " names an undefined joint (", source, " line ", edge_line[e], ")");
    if (parent[static_cast<std::size_t>(b->second)] >= 0)
      detail::fail(ErrorCode::parse_error, fn, "joint ", edges[e].second, " has two parents (", source, " line ",
                   edge_line[e], ")");
    parent[static_cast<std::size_t>(b->second)] = a->second;
  }
  return map_to_template<Scalar>(pos, parent, kind, up);
}

/// @brief Reads a skeleton file: `.tgf` as TGF (mapped onto `kind`), anything else as chibi's format.
/// @throws chibi::Error (io_error, parse_error, invalid_skeleton) naming the file and line.
template <class Scalar = double>
Skeleton<Scalar> read_skeleton(const std::filesystem::path& path, TemplateKind kind = TemplateKind::human,
                               const Vec3<Scalar>& up = Vec3<Scalar>::UnitY()) {
  const std::string text = detail::read_text_file(path, "read_skeleton");
  auto ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".tgf") return read_tgf_string<Scalar>(text, kind, path.string(), up);
  return read_skeleton_string<Scalar>(text, path.string());
}

}  // namespace io
}  // namespace chibi
