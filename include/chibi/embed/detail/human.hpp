#pragma once
/// @file embed/detail/human.hpp
/// @brief Fitting the human template (skeleton/templates.hpp) to the curve-skeleton tree. Not API.
///
/// Extremities first: every choice of two feet, two hands and a head among the most important
/// leaves is scored (feet low, head high, legs and arms of equal lengths, hands and feet
/// symmetric about the body, the arms meeting the body between the legs and the head, a neck
/// narrowing between the arms and the head, lengths in wide human bands, arms that are tubes rather
/// than the cones of a box's corners); the best choice fixes the pelvis (where the legs meet) and
/// the chest (where the arms meet). The other joints are put along the tree paths at fixed
/// fractions or at features (the narrowest point of the neck, the height of the ankle, the bend of
/// a limb) and centred in the solid's cross-section.

#include "chibi/embed/detail/fit.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>
#include <vector>

namespace chibi::detail {

/// @brief The extremity assignment of a human.
struct HumanChoice {
  int foot[2] = {-1, -1}, hand[2] = {-1, -1}, head = -1, pelvis = -1, chest = -1, neck_base = -1;
  bool hands_pinned = false;  ///< the hands were fixed by hints (the arm terms are not scored)
  double cost = std::numeric_limits<double>::infinity();
};

/// @brief The body's mid-plane before any extremity is assigned: the solid's best vertical mirror
///        plane through its centroid, any direction, and how far to trust it (`weight`: 0 at an
///        overlap of 0.6 or less, 1 from 0.8). A biped's head is on it and its hands come in a
///        mirror pair about it, whatever the pose; raised hands beside the head are off it. A body
///        of boxes mirrors front to back as well as left to right: the best plane at least 45 degrees
///        from the first, when it mirrors the solid as well (within 0.02), is kept as `alt`, and the
///        terms take the plane that suits the assignment.
struct BodyMidPlane {
  MirrorPlane plane, alt;
  bool has_alt = false;
  double weight = 0;
  mutable std::unordered_map<long long, double> offset;  ///< (chest, head, plane) -> mean |d| of its path's first half
  mutable std::unordered_map<long long, Eigen::Vector3d> leg_middle;  ///< (foot, pelvis) -> middle of the path
  /// @brief Signed distance of p from the plane (`k` 1: the alternative), over the height.
  double d(const EmbedSpace& s, const Eigen::Vector3d& p, int k = 0) const {
    const MirrorPlane& m = k == 0 ? plane : alt;
    return (p - m.point).dot(m.normal) / s.H;
  }
};
inline BodyMidPlane body_mid_plane(const EmbedSpace& s) {
  BodyMidPlane m;
  if (s.sg.size() == 0) return m;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int v = 0; v < s.sg.size(); ++v) c += s.sg.position(v);
  c /= double(s.sg.size());
  // every direction (each 10 degrees) and offsets up to 8 cells on about 1000 cells per trial,
  // then 2 degrees and half a cell about the best on about 2000
  const double deg = 3.14159265358979323846 / 180.0, h = s.h();
  struct Trial {
    double th, off, ov;
  };
  std::vector<Trial> coarse;
  auto search = [&](int stride, double th_lo, double th_hi, double th_step, double off_lo, double off_hi,
                    double off_step, double th0, double off0, std::vector<Trial>* all) {
    double best = -1, bt = th0, bo = off0;
    for (double th = th_lo; th <= th_hi + 1e-9; th += th_step)
      for (double off = off_lo; off <= off_hi + 1e-9 * h; off += off_step) {
        const Eigen::Vector3d n(std::cos(th), 0.0, std::sin(th));
        const double ov = mirror_overlap(s, c + off * n, n, stride);
        if (all) all->push_back({th, off, ov});
        if (ov > best) {
          best = ov;
          bt = th;
          bo = off;
        }
      }
    return Trial{bt, bo, best};
  };
  auto refine = [&](const Trial& t0) {
    const Trial t = search(std::max(5, s.sg.size() / 2000), t0.th - 6 * deg, t0.th + 6 * deg, 2 * deg, t0.off - 1.5 * h,
                           t0.off + 1.5 * h, 0.5 * h, t0.th, t0.off, nullptr);
    MirrorPlane p;
    p.normal = Eigen::Vector3d(std::cos(t.th), 0.0, std::sin(t.th));
    p.point = c + t.off * p.normal;
    p.overlap = mirror_overlap(s, p.point, p.normal);
    return p;
  };
  const Trial first =
      search(std::max(5, s.sg.size() / 1000), 0.0, 170 * deg, 10 * deg, -8 * h, 8 * h, 2 * h, 0.0, 0.0, &coarse);
  m.plane = refine(first);
  m.weight = std::clamp((m.plane.overlap - 0.6) / 0.2, 0.0, 1.0);
  // the best plane at least 45 degrees from the first (directions modulo 180 degrees)
  Trial second{0, 0, -1};
  for (const Trial& t : coarse) {
    const double a = std::abs(std::remainder(t.th - first.th, 180 * deg));
    if (a >= 45 * deg - 1e-9 && t.ov > second.ov) second = t;
  }
  if (second.ov >= first.ov - 0.05) {
    m.alt = refine(second);
    m.has_alt = m.alt.overlap >= m.plane.overlap - 0.02;
  }
  return m;
}

/// The median inscribed radius over the middle half (by length) of a path; 0 for none.
inline double middle_median_radius(const Polyline& q) {
  std::vector<float> r;
  for (std::size_t k = 0; k < q.size(); ++k)
    if (q.s[k] >= 0.25 * q.length() && q.s[k] <= 0.75 * q.length()) r.push_back(q.r[k]);
  if (r.empty()) return 0;
  std::nth_element(r.begin(), r.begin() + static_cast<long>(r.size() / 2), r.end());
  return double(r[r.size() / 2]);
}

/// @brief Scores one human assignment (lower is better); infinity when it is not a human layout.
///        `terms`, when given, receives the weighted cost terms (for diagnostics); `mid` is the
///        body's mid-plane (body_mid_plane; computed here when not given).
inline double score_human(const EmbedSpace& s, HumanChoice& c,
                          std::vector<std::pair<const char*, double>>* terms = nullptr,
                          std::unordered_map<long long, double>* cache = nullptr, HintCache* hints = nullptr,
                          const BodyMidPlane* mid = nullptr) {
  const double H = s.H, inf = std::numeric_limits<double>::infinity();
  BodyMidPlane own;
  if (!mid) {
    own = body_mid_plane(s);
    mid = &own;
  }
  const int f1 = c.foot[0], f2 = c.foot[1], a1 = c.hand[0], a2 = c.hand[1], h = c.head;
  const int P = s.median(f1, f2, h);
  if (P == f1 || P == f2 || P == h) return inf;
  // where each arm joins the central line (pelvis junction -> head)
  const int m1 = s.median(a1, h, P), m2 = s.median(a2, h, P);
  if (!c.hands_pinned && (m1 == a1 || m2 == a2 || m1 == h || m2 == h)) return inf;
  const int C = s.dist_nodes(m1, P) >= s.dist_nodes(m2, P) ? m1 : m2;  // the upper one
  c.pelvis = P;
  c.chest = C;
  c.neck_base = C;
  const Eigen::Vector3d pf1 = s.node_pos(f1), pf2 = s.node_pos(f2), pa1 = s.node_pos(a1), pa2 = s.node_pos(a2),
                        ph = s.node_pos(h), pP = s.node_pos(P), pC = 0.5 * (s.node_pos(m1) + s.node_pos(m2));
  const double Lf1 = s.dist_nodes(f1, P) / H, Lf2 = s.dist_nodes(f2, P) / H;
  const double La1 = s.dist_nodes(a1, m1) / H, La2 = s.dist_nodes(a2, m2) / H;
  const double Lt = 0.5 * (s.dist_nodes(P, m1) + s.dist_nodes(P, m2)) / H, Lh = s.dist_nodes(C, h) / H,
               Lc = s.dist_nodes(m1, m2) / H;
  // the arms' junctions with the central line are one chest when they are within the torso's
  // thickness of each other (curve-skeleton branches of one shoulder girdle part a little apart)
  const double r_chest = std::min(s.radius_at(s.node_pos(m1)), s.radius_at(s.node_pos(m2))) / H;
  // the legs must part below the arms: each foot's path to the head passes the pelvis junction
  const double knot = s.dist_nodes(s.median(f1, f2, a1), P) / H + s.dist_nodes(s.median(f1, f2, a2), P) / H;
  const Eigen::Vector3d ha = horizontal(pa1 - pa2), hf = horizontal(pf1 - pf2);
  const double rise = s.yrel(pC) - s.yrel(pP);
  double neck = 1.0;
  {
    const long long key = static_cast<long long>(C) * s.n + h;
    const auto it = cache ? cache->find(key) : std::unordered_map<long long, double>::iterator{};
    if (cache && it != cache->end()) {
      neck = it->second;
    } else {
      const Polyline q = s.path(C, h);
      neck = narrowing(q, 0.0, q.length());
      if (cache) (*cache)[key] = neck;
    }
  }
  // the body's mid-plane: the hands on its two sides at about equal distances (a mirror pair, in
  // any pose that keeps each hand on its own side); the head's path from the chest near it over its
  // first half (the neck and the skull; ears or horns part from it further on, while the path to a
  // hand raised to the head's height goes out sideways from the start), in chest radii
  // (of two planes that mirror the solid as well, a body of boxes front to back and left to right,
  // the one the legs lie on either side of: the middles of the legs' paths, which a corner leaf
  // of a box's foot does not move; the hands may then not pass for a mirror pair front to back)
  double mirror_hands = 0, mirror_head = 0;
  if (mid->weight > 0) {
    int k0 = 0, k1 = mid->has_alt ? 1 : 0;
    if (mid->has_alt) {
      auto leg_middle = [&](int f) {
        const long long key = static_cast<long long>(f) * s.n + P;
        const auto it = mid->leg_middle.find(key);
        if (it != mid->leg_middle.end()) return it->second;
        const Polyline q = s.path(f, P);
        const Eigen::Vector3d x = q.at(0.5 * q.length());
        mid->leg_middle[key] = x;
        return x;
      };
      const Eigen::Vector3d l1 = leg_middle(f1), l2 = leg_middle(f2);
      const double apart0 = std::abs(mid->d(s, l1, 0) - mid->d(s, l2, 0)),
                   apart1 = std::abs(mid->d(s, l1, 1) - mid->d(s, l2, 1));
      k0 = k1 = apart1 > apart0 ? 1 : 0;
    }
    double best = inf;
    for (int k = k0; k <= k1; ++k) {
      const double d1 = mid->d(s, pa1, k), d2 = mid->d(s, pa2, k);
      const double hands = std::abs(d1 + d2) / std::max(std::abs(d1) + std::abs(d2), 0.05);
      const long long key = (static_cast<long long>(C) * s.n + h) * 2 + k;
      const auto it = mid->offset.find(key);
      double off = 0;
      if (it != mid->offset.end()) {
        off = it->second;
      } else {
        const Polyline q = s.path(C, h);
        std::size_t j = 0;
        for (; j < q.size() && q.s[j] <= 0.5 * q.length(); ++j) off += std::abs(mid->d(s, q.p[j], k));
        off /= double(std::max<std::size_t>(1, j));
        mid->offset[key] = off;
      }
      const double head = std::max(0.0, off / std::max(r_chest, 2.0 * s.h() / H) - 0.5);
      if (hands + head < best) {
        best = hands + head;
        mirror_hands = hands;
        mirror_head = head;
      }
    }
  }
  // limbs carry volume: an arm is not much thinner than a leg (a wing, a cape or a flat accessory
  // ending in a leaf is a plate a cell or two thick); the median inscribed radius of each leaf's
  // own branch (the leaf to its junction), the thinner arm against the thicker leg
  double thin = 0;
  {
    auto branch_r = [&](int l, int j) {  // the median radius over the middle half of the path l -> j
      const long long key = -1 - (static_cast<long long>(l) * s.n + j);
      if (cache) {
        const auto it = cache->find(key);
        if (it != cache->end()) return it->second;
      }
      const double v = middle_median_radius(s.path(l, j));
      if (cache) (*cache)[key] = v;
      return v;
    };
    const double ra = std::min(branch_r(a1, m1), branch_r(a2, m2)), rf = std::max(branch_r(f1, P), branch_r(f2, P));
    if (rf > 0) thin = band_penalty(std::max(ra, 1e-9) / rf, 0.3, 1e9);
  }
  // limbs are tubes: the branch a hand ends (from the hand to where it starts on a longer branch)
  // reaches several of its own radii beyond the radius at its start (the shared bipeds' arms 4.1
  // to 17); a branch that ends at a box's corner is a cone whose radius grows from the tip all the
  // way, reaching about 1.5 of its median radius beyond (a cube's corner: the radius at t along the
  // diagonal is t / sqrt 3); each arm below 2.5 (between the two) pays the log of the shortfall
  double cone = 0;
  {
    auto reach = [&](int l) {  // (length - radius at the start) / median radius over the middle half
      const int j = s.branch_start[static_cast<std::size_t>(l)];
      const long long key = -1 - (static_cast<long long>(s.n) * s.n + l);  // after branch_r's keys
      if (cache) {
        const auto it = cache->find(key);
        if (it != cache->end()) return it->second;
      }
      const Polyline q = s.path(l, j);
      const double rm = middle_median_radius(q);
      const double v = rm > 0 ? (q.length() - double(q.r.back())) / rm : 1e9;
      if (cache) (*cache)[key] = v;
      return v;
    };
    cone = band_penalty(std::max(reach(a1), 1e-9), 2.5, 1e18) + band_penalty(std::max(reach(a2), 1e-9), 2.5, 1e18);
  }
  // (a head's branch counts from the chest: when the head is the thickest part of the solid, the
  // tree's centre, from which the branches are measured, lies inside it, and the head's own branch
  // is only its upper half; a box head deeper than a box torso)
  double weak =
      std::max(0.0, 1.0 - std::max(s.importance[static_cast<std::size_t>(h)], s.dist_nodes(C, h)) / (0.25 * H));
  for (int l : {f1, f2, a1, a2}) weak += std::max(0.0, 1.0 - s.importance[static_cast<std::size_t>(l)] / (0.25 * H));
  const std::pair<const char*, double> t[] = {
      {"feet low", 4.0 * (s.yrel(pf1) + s.yrel(pf2))},
      {"head high", 3.0 * (1.0 - s.yrel(ph))},
      {"equal lengths", 2.0 * (std::abs(Lf1 - Lf2) / (Lf1 + Lf2) + std::abs(La1 - La2) / (La1 + La2))},
      {"one chest", 4.0 * std::max(0.0, Lc - r_chest) + 6.0 * knot},
      {"hands symmetric", horizontal(0.5 * (pa1 + pa2) - pC).norm() / std::max(ha.norm(), 0.05 * H)},
      {"feet symmetric", 0.5 * horizontal(0.5 * (pf1 + pf2) - pP).norm() / std::max(hf.norm(), 0.05 * H)},
      {"proportions",
       3.0 * (band_penalty(std::min(Lf1, Lf2), 0.1, 0.75) + band_penalty(std::min(La1, La2), 0.1, 0.8) +
              band_penalty(Lt, 0.04, 0.55) + band_penalty(Lh, 0.1, 0.75) + band_penalty(s.yrel(pP), 0.08, 0.7))},
      {"chest above pelvis", rise < 0.04 ? 4.0 * (0.04 - rise) / 0.04 : 0.0},
      {"neck", 1.0 * neck},
      {"arms vs legs", 2.0 * band_penalty((La1 + La2) / (Lf1 + Lf2), 0.5, 2.0)},
      {"head vs body", 2.0 * band_penalty(Lh / std::max(Lt, 1e-9), 0.5, 15.0)},
      {"weak extremities", 1.0 * weak},
      {"thin arms", 2.0 * thin},
      {"cone arms", 2.0 * cone},
      {"hands mirrored", 2.0 * mid->weight * mirror_hands},
      {"head on mid-plane", 2.0 * mid->weight * mirror_head},
      {"hints", hints && !s.hints.empty() ? hint_cost(s, *hints, "head", h) + hint_cost(s, *hints, "wrist", a1, a2) +
                                                hint_cost(s, *hints, "ankle", f1, f2)
                                          : 0.0},
  };
  double e = 0;
  for (const auto& x : t) {
    const std::string n = x.first;
    const bool arm_term = n == "one chest" || n == "hands symmetric" || n == "proportions" ||
                          n == "chest above pelvis" || n == "arms vs legs" || n == "head vs body" ||
                          n == "equal lengths" || n == "neck" || n == "hands mirrored" || n == "head on mid-plane" ||
                          n == "thin arms" || n == "cone arms";
    if (c.hands_pinned && arm_term) continue;
    e += x.second;
  }
  if (c.hands_pinned)  // the legs' proportions still count
    e += 3.0 * (band_penalty(std::min(Lf1, Lf2), 0.1, 0.75) + band_penalty(s.yrel(pP), 0.08, 0.7)) +
         2.0 * std::abs(Lf1 - Lf2) / (Lf1 + Lf2);
  if (terms) terms->assign(std::begin(t), std::end(t));
  return e;
}

/// @brief Exhaustive search over the candidate leaves: the `keep` best assignments, best first
///        (each a different set of leaves; fewer when fewer score finite).
inline std::vector<HumanChoice> choose_humans(const EmbedSpace& s, std::size_t keep) {
  std::vector<int> cand = top_leaves(s, 12);
  std::unordered_map<long long, double> neck_cache;  // narrowing of the path chest -> head
  HintCache hint_cache;
  const BodyMidPlane mid = body_mid_plane(s);
  // hints for both wrists pin the hands to the leaves nearest them (an arm lying against the body
  // joins the extraction tree anywhere, so the arm terms would not be fair)
  int pinned[2] = {-1, -1};
  {
    std::size_t hl = s.hints.size(), hr = s.hints.size();
    for (std::size_t k = 0; k < s.hints.size(); ++k) {
      if (s.hints[k].first == "wrist_l") hl = k;
      if (s.hints[k].first == "wrist_r") hr = k;
    }
    if (hl < s.hints.size() && hr < s.hints.size()) {
      for (int side = 0; side < 2; ++side) {
        const std::size_t k = side == 0 ? hl : hr;
        double bd = std::numeric_limits<double>::infinity();
        for (int l : s.leaves) {
          if (l == pinned[0]) continue;
          const double d = hint_cache.get(s, l, k);
          if (d < bd) {
            bd = d;
            pinned[side] = l;
          }
        }
      }
      for (int l : pinned)
        if (l >= 0 && std::find(cand.begin(), cand.end(), l) == cand.end()) cand.push_back(l);
    }
  }
  const bool pin = pinned[0] >= 0 && pinned[1] >= 0;
  std::vector<HumanChoice> best;  // sorted by cost, at most `keep`
  auto offer = [&](const HumanChoice& c) {
    if (!(c.cost < std::numeric_limits<double>::infinity())) return;
    if (best.size() == keep && !(c.cost < best.back().cost)) return;
    const auto at =
        std::upper_bound(best.begin(), best.end(), c.cost, [](double x, const HumanChoice& b) { return x < b.cost; });
    best.insert(at, c);
    if (best.size() > keep) best.pop_back();
  };
  const std::size_t m = cand.size();
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = i + 1; j < m; ++j) {
      const int f1 = cand[i], f2 = cand[j];
      if (s.yrel(s.node_pos(f1)) > 0.3 || s.yrel(s.node_pos(f2)) > 0.3) continue;
      for (std::size_t k = 0; k < m; ++k) {
        const int h = cand[k];
        if (h == f1 || h == f2) continue;
        for (std::size_t a = 0; a < m; ++a)
          for (std::size_t b = a + 1; b < m; ++b) {
            const int a1 = pin ? pinned[0] : cand[a], a2 = pin ? pinned[1] : cand[b];
            if (pin && (a > 0 || b > 1)) continue;  // one pass when the hands are pinned
            if (a1 == f1 || a1 == f2 || a1 == h || a2 == f1 || a2 == f2 || a2 == h) continue;
            HumanChoice c;
            c.foot[0] = f1;
            c.foot[1] = f2;
            c.hand[0] = a1;
            c.hand[1] = a2;
            c.head = h;
            c.hands_pinned = pin;
            c.cost = score_human(s, c, nullptr, &neck_cache, &hint_cache, &mid);
            offer(c);
          }
      }
    }
  return best;
}

/// @brief The best assignment of choose_humans (cost infinity when there is none).
inline HumanChoice choose_human(const EmbedSpace& s) {
  const std::vector<HumanChoice> c = choose_humans(s, 1);
  return c.empty() ? HumanChoice{} : c.front();
}

/// @brief Joint positions of a human before the sides are named (index 0/1 = the two members of a pair).
struct HumanPlacement {
  Eigen::Vector3d pelvis, spine, chest, neck, head;
  Eigen::Vector3d shoulder[2], elbow[2], wrist[2], hip[2], knee[2], ankle[2];
  Eigen::Vector3d toe[2], hand_tip[2];  ///< the extremity leaves (for the front detection)
  Polyline central, leg[2], arm[2];     ///< crotch -> head top, crotch -> toe, chest -> hand tip
  double crotch_y = 0, r_thigh = 0, s_jump[2] = {0, 0};
  Eigen::Vector3d lateral =
      Eigen::Vector3d::UnitX();          ///< unit, horizontal, from member 1 towards member 0 of the pairs
  MirrorPlane mirror;                    ///< the solid's best vertical mirror plane
  bool legs_part = false;                ///< the two legs are separate somewhere above the ground
  bool arm_on_body[2] = {false, false};  ///< the arm's path ran through the torso (arm lying against it)
  bool arms_on_body = false;             ///< both arms' paths parted low in the torso: placed by the torso
};

/// @brief Places the human joints for a chosen assignment. All paths are taken in the centred
///        shortest-path tree rooted at the head, so the two arms part at the chest and the two
///        legs at the crotch whatever the shape of the extraction tree.
inline HumanPlacement place_human(const EmbedSpace& s, const HumanChoice& c) {
  HumanPlacement out;
  const double H = s.H, h = s.h();
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  const std::vector<int> par = centred_tree(s.sg, s.cs.nodes[static_cast<std::size_t>(c.head)].voxel);
  auto from_head = [&](int node) {
    std::vector<int> p = path_to_root(par, s.cs.nodes[static_cast<std::size_t>(node)].voxel);
    std::reverse(p.begin(), p.end());
    return p;
  };
  const std::vector<int> F[2] = {from_head(c.foot[0]), from_head(c.foot[1])};
  const std::vector<int> A[2] = {from_head(c.hand[0]), from_head(c.hand[1])};
  const std::size_t kf = std::max<std::size_t>(1, common_prefix(s, F[0], F[1]));
  const std::size_t ka = std::max<std::size_t>(1, common_prefix(s, A[0], A[1]));
  Polyline central =
      s.line(std::vector<int>(F[0].rbegin() + static_cast<long>(F[0].size() - kf), F[0].rend()));  // crotch -> head
  // legs
  double r_thigh = 0;
  Polyline leg[2];
  for (int i = 0; i < 2; ++i) {
    leg[i] = s.line(std::vector<int>(F[i].begin() + static_cast<long>(kf - 1), F[i].end()));
    const Polyline& q = leg[i];
    for (std::size_t k = 0; k < q.size(); ++k)
      if (q.s[k] >= 0.25 * q.length() && q.s[k] <= 0.45 * q.length()) r_thigh = std::max(r_thigh, double(q.r[k]));
    out.toe[i] = q.p.back();
  }
  // crotch: going down from where the leg paths part, the first height at which the two legs are
  // separate in the horizontal section; the hip joints are about a thigh radius higher
  {
    const double y0 = std::min(leg[0].p.front().y(), leg[1].p.front().y());
    const double yp = parting_height(s, leg[0], leg[1], y0, s.ymin + 0.03 * H, 2 * r_thigh + 2 * h);
    out.legs_part = std::isfinite(yp);
    out.crotch_y = out.legs_part ? std::max(yp, s.ymin + 0.08 * H) : s.ymin + 0.08 * H;
  }
  out.r_thigh = r_thigh;
  // the legs' paths may part high above the crotch, running side by side down a torso as wide as
  // both legs (a box: every path across its flat middle is as centred as another); the body's
  // line goes on down to the crotch half way between them
  if (central.size() > 0 && central.p.front().y() > out.crotch_y + 2 * h) {
    Polyline low;
    for (double y = out.crotch_y; y < central.p.front().y() - 0.5 * h; y += h) {
      const Eigen::Vector3d m =
          0.5 * (leg[0].at(arc_from_start_at_height(leg[0], y)) + leg[1].at(arc_from_start_at_height(leg[1], y)));
      low.s.push_back(low.p.empty() ? 0.0 : low.s.back() + (m - low.p.back()).norm());
      low.p.push_back(m);
      low.r.push_back(static_cast<float>(std::max(s.radius_at(m), 0.7 * h)));
    }
    for (std::size_t k = 0; k < central.size(); ++k) {
      low.s.push_back(low.p.empty() ? 0.0 : low.s.back() + (central.p[k] - low.p.back()).norm());
      low.p.push_back(central.p[k]);
      low.r.push_back(central.r[k]);
    }
    central = low;
  }
  // neck: a little above the narrowest point of the central path in its upper part
  const double s_top = central.length();
  double s_narrow = 0.75 * s_top;
  const double y_div = 0.5 * (s.sg.position(A[0][ka - 1]).y() + s.sg.position(A[1][ka - 1]).y());
  // (a step: the narrowest radius held from the window's start up to where it rises, with no dip:
  // a box head on a box torso, whose base is the step; sections across a path that turns towards
  // a box's corner would see a false narrowing there)
  bool step = false;
  narrowing(central, arc_at_height(central, y_div - 0.02 * H), s_top - 0.02 * H, &s_narrow, &step);
  // (the step's foot below the window: a head wider than the torso carries the paths to both arms
  // through itself, so they part above its base and the radius is rising from the window's start;
  // the step's foot is where the radius stops falling, going down)
  if (step) {
    std::size_t k = central.index_at(s_narrow);
    while (k > 0 && central.r[k - 1] < central.r[k]) --k;
    s_narrow = central.s[k];
  }
  // ... and where the cross-section's area is smallest, when the sections show one (a jaw or a
  // skull wider than the neck, which the inscribed radius can miss)
  const double s_area =
      narrowest_section(s, central, arc_at_height(central, y_div - 0.02 * H), s_top - 0.02 * H, 0.15 * H);
  if (s_area >= 0 && !step) s_narrow = s_area;
  const double y_top = std::max(central.p.back().y() + 0.5 * h, central.at(s_narrow).y() + 2 * h);
  const double y_narrow = central.at(s_narrow).y();
  out.neck = central.at(arc_at_height(central, y_narrow + 0.08 * (y_top - y_narrow)));
  const double y_pelvis = out.crotch_y + 0.08 * (out.neck.y() - s.ymin);
  for (int i = 0; i < 2; ++i) {
    const Polyline& q = leg[i];
    // thigh axis from the upper-middle part of the leg, extended up to the pelvis height
    const double sc = arc_from_start_at_height(q, out.crotch_y);
    const double a0 = sc + 0.1 * (q.length() - sc), a1 = sc + 0.35 * (q.length() - sc);
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    int cnt = 0;
    const Eigen::Vector3d d = (q.at(a1) - q.at(a0)).normalized();
    for (std::size_t k = 0; k < q.size(); ++k)
      if (q.s[k] >= a0 && q.s[k] <= a1) {
        m += q.p[k];
        ++cnt;
      }
    m /= std::max(cnt, 1);
    if (std::abs(d.y()) > 0.4) {
      out.hip[i] = m + d * ((y_pelvis - m.y()) / d.y());
    } else {  // no thigh to follow (the body sits on its feet): above the crotch point
      out.hip[i] = q.at(sc);
      const Eigen::Vector3d up_hip(out.hip[i].x(), y_pelvis, out.hip[i].z());
      if (s.voxel_at(up_hip) >= 0) out.hip[i] = up_hip;
    }
  }
  // ankles: on the shin's axis (through the centres of two horizontal sections of the lower leg),
  // at 4% of the height (the foot itself reaches forward of it); knees at the bend or half way
  // between hip and ankle
  for (int i = 0; i < 2; ++i) {
    const Polyline& q = leg[i];
    const double ya = s.ymin + 0.04 * H, span = out.crotch_y - ya;
    auto axis_at = [&](double y) {
      const Eigen::Vector3d p = q.at(arc_from_start_at_height(q, y));
      return s.section_centroid(p, up, std::max(2.0 * s.radius_at(p), 2.5 * h));
    };
    const Eigen::Vector3d c1 = axis_at(ya + 0.2 * span), c2 = axis_at(ya + 0.4 * span);
    const Eigen::Vector3d d = c2 - c1;
    if (span < 0.12 * H)  // legs too short for a shin: straight below the hip
      out.ankle[i] = Eigen::Vector3d(out.hip[i].x(), ya, out.hip[i].z());
    else
      out.ankle[i] = d.y() > 0.5 * d.norm() ? Eigen::Vector3d(c1 + d * ((ya - c1.y()) / d.y()))
                                            : Eigen::Vector3d(c1.x(), ya, c1.z());
    if (s.voxel_at(out.ankle[i]) < 0)
      out.ankle[i] = s.section_centroid(q.at(arc_from_end_at_height(q, ya)), up, 2.5 * h);
    const double sh = closest_arc(q, out.hip[i]), sa = closest_arc(q, out.ankle[i]);
    Eigen::Vector3d k = bend_point(q, sh, sa, 0.5);
    if ((k - q.at(0.5 * (sh + sa))).norm() < 1e-12) {  // no bend: half way between the joints
      const Eigen::Vector3d m = 0.5 * (out.hip[i] + out.ankle[i]);
      k = q.at(closest_arc(q, m));
      k.y() = m.y();
      if (s.voxel_at(k) < 0) k = q.at(closest_arc(q, m));
    }
    out.knee[i] = s.section_centroid(k, q.tangent(closest_arc(q, k), 2 * h), std::max(2.0 * s.radius_at(k), 2.5 * h));
  }
  out.pelvis = 0.5 * (out.hip[0] + out.hip[1]);
  // arms, from where they part; the shoulder is where the section orthogonal to the arm path
  // stops being the arm's (it takes in the torso), the elbow and wrist at arm proportions
  for (int i = 0; i < 2; ++i) {
    const Polyline q = s.line(std::vector<int>(A[i].begin() + static_cast<long>(ka - 1), A[i].end()));
    out.arm[i] = q;
    const double L = q.length();
    out.hand_tip[i] = q.p.back();
    const double reach = 0.15 * H;
    std::vector<int> area;
    for (double t = 0.5 * L; t <= 0.8 * L; t += h) area.push_back(s.section(q.at(t), q.tangent(t, 2 * h), reach).cells);
    std::sort(area.begin(), area.end());
    const double typical = area.empty() ? 1.0 : double(area[area.size() / 2]);
    double s_jump = 0;
    for (double t = 0.5 * L; t > 0; t -= h)
      if (s.section(q.at(t), q.tangent(t, 2 * h), reach).cells > 2.5 * typical) {
        s_jump = t;
        break;
      }
    out.s_jump[i] = s_jump;
    std::vector<float> ra;
    for (std::size_t k = 0; k < q.size(); ++k)
      if (q.s[k] >= s_jump && q.s[k] <= s_jump + 0.3 * (L - s_jump)) ra.push_back(q.r[k]);
    std::sort(ra.begin(), ra.end());
    const double r_arm = ra.empty() ? h : double(ra[ra.size() / 2]);
    double s_sh = std::max(0.0, s_jump - r_arm);
    // an arm that hangs or rises: the path turns at the shoulder, from going out of the chest to
    // going along the arm; take that corner when it is clear and nearer the body
    {
      const Eigen::Vector3d A0 = q.p.front(), B0 = q.at(0.6 * L);
      const Eigen::Vector3d d = B0 - A0;
      double best = 0, bs = -1;
      for (std::size_t k = 0; k < q.size() && q.s[k] < 0.6 * L; ++k) {
        const double t = std::clamp((q.p[k] - A0).dot(d) / d.squaredNorm(), 0.0, 1.0);
        const double e = (A0 + t * d - q.p[k]).norm();
        if (e > best) {
          best = e;
          bs = q.s[k];
        }
      }
      // (the arm beyond the corner steeper than the way to it: not a T-pose arm's path coming
      // down from the neck to the shoulder line)
      const Eigen::Vector3d before = (q.at(bs) - A0).normalized(), after = (B0 - q.at(bs)).normalized();
      if (bs > 0 && best > 0.1 * d.norm() && bs < s_sh && std::abs(after.y()) > std::abs(before.y()) + 0.2) s_sh = bs;
    }
    out.shoulder[i] = q.at(s_sh);
    const double se = s_sh + 0.42 * (L - s_sh), sw = s_sh + 0.76 * (L - s_sh);
    const Eigen::Vector3d e = bend_point(q, s_sh, sw, (se - s_sh) / (sw - s_sh));
    out.elbow[i] = s.section_centroid(e, q.tangent(closest_arc(q, e), 2 * h), std::max(2.0 * s.radius_at(e), 2.5 * h));
    const Eigen::Vector3d w = q.at(sw);
    out.wrist[i] = s.section_centroid(w, q.tangent(sw, 2 * h), std::max(2.0 * s.radius_at(w), 2.5 * h));
    // an arm lying against the body: its path runs through the torso, much thicker than the
    // forearm; then the shoulder is at the outside of the body's horizontal section at the chest
    // (one arm's radius in) and the elbow half way to the wrist
    std::vector<float> rm, rf;
    for (std::size_t k = 0; k < q.size(); ++k) {
      const double t = (q.s[k] - s_sh) / std::max(sw - s_sh, 1e-12);
      if (t >= 0.25 && t <= 0.75) rm.push_back(q.r[k]);
      if (t >= 0.8 && t <= 1.0) rf.push_back(q.r[k]);
    }
    std::sort(rm.begin(), rm.end());
    std::sort(rf.begin(), rf.end());
    if (!rm.empty() && !rf.empty() && rm[rm.size() / 2] > 1.8f * rf[rf.size() / 2]) {
      out.arm_on_body[i] = true;
      const double r_fore = rf[rf.size() / 2];
      Eigen::Vector3d c = q.p.front();
      c.y() -= 0.02 * H;
      Eigen::Vector3d side = horizontal(out.wrist[i] - c);
      if (side.norm() > 0) {
        side.normalize();
        const auto sec = s.section(c, up, 0.35 * H, nullptr, &side);
        if (std::isfinite(sec.extent) && sec.extent > 2.0 * r_fore) {
          const Eigen::Vector3d sh = c + (sec.extent - 1.5 * r_fore) * side;
          if (s.voxel_at(sh) >= 0) out.shoulder[i] = sh;
        }
      }
      Eigen::Vector3d mid = 0.5 * (out.shoulder[i] + out.wrist[i]);
      if (s.voxel_at(mid) < 0) mid = s.section_centroid(mid, up, 0.05 * H);
      if (s.voxel_at(mid) >= 0) out.elbow[i] = mid;
    }
  }
  // the body's lateral axis: the normal of the solid's mirror plane when it has one, else the
  // line through the hips and the shoulders
  {
    Eigen::Vector3d lat = horizontal(out.hip[0] - out.hip[1]);
    const Eigen::Vector3d lat_arm = horizontal(out.shoulder[0] - out.shoulder[1]);
    lat += lat.dot(lat_arm) >= 0 ? lat_arm : Eigen::Vector3d(-lat_arm);
    if (lat.norm() < 1e-12) lat = Eigen::Vector3d::UnitX();
    lat.normalize();
    const MirrorPlane mp = mirror_plane(s, 0.25 * (out.hip[0] + out.hip[1] + out.shoulder[0] + out.shoulder[1]), lat);
    out.mirror = mp;
    if (mp.overlap > 0.75) lat = mp.normal.dot(lat) >= 0 ? mp.normal : Eigen::Vector3d(-mp.normal);
    out.lateral = lat;
  }
  // arms whose centred paths part only low in the torso lie against the body all along: place
  // them by the torso instead (shoulders at the outside of the chest's section, elbows half way
  // to the wrists, wrists a quarter of the arm up from the hand tips)
  out.arms_on_body = y_div < out.crotch_y + 0.5 * (out.neck.y() - out.crotch_y);
  if (out.arms_on_body) {
    const double yc = out.crotch_y + 0.75 * (out.neck.y() - out.crotch_y);
    const Eigen::Vector3d c = central.at(arc_at_height(central, yc));
    for (int i = 0; i < 2; ++i) {
      Eigen::Vector3d side = horizontal(out.hand_tip[i] - c);
      const double dl = side.dot(out.lateral);
      side = dl >= 0 ? out.lateral : Eigen::Vector3d(-out.lateral);
      std::vector<float> rf;
      const Polyline& q = out.arm[i];
      for (std::size_t k = 0; k < q.size(); ++k)
        if (q.s[k] > q.length() - 0.1 * H) rf.push_back(q.r[k]);
      std::sort(rf.begin(), rf.end());
      const double r_fore = rf.empty() ? 2 * h : double(rf[rf.size() / 2]);
      const auto sec = s.section(c, up, 0.4 * H, nullptr, &side);
      Eigen::Vector3d sh = c + std::max(0.0, sec.extent - 1.5 * r_fore) * side;
      if (s.voxel_at(sh) < 0) sh = c + 0.5 * std::max(0.0, sec.extent) * side;
      out.shoulder[i] = sh;
      Eigen::Vector3d w = out.hand_tip[i] + 0.24 * (sh - out.hand_tip[i]);
      if (s.voxel_at(w) < 0) w = q.at(q.length() - 0.24 * (sh - out.hand_tip[i]).norm());
      out.wrist[i] = w;
      Eigen::Vector3d e = 0.5 * (sh + w);
      if (s.voxel_at(e) < 0) e = s.section_centroid(e, up, 0.06 * H);
      out.elbow[i] = e;
    }
  }
  // the shoulders belong to the torso, not to the pose: make them mirror images across the body
  // (same height, same distance out, same depth), where that keeps them inside
  {
    const Eigen::Vector3d lat = out.lateral;
    {
      const Eigen::Vector3d fwd = lat.cross(up);
      Eigen::Vector3d c = 0.5 * (out.hip[0] + out.hip[1]);
      if (out.mirror.overlap > 0.75) c -= (c - out.mirror.point).dot(lat) * lat;  // on the mirror plane
      const double u0 = (out.shoulder[0] - c).dot(lat), u1 = (out.shoulder[1] - c).dot(lat);
      if (u0 * u1 < 0) {
        const double u = 0.5 * (std::abs(u0) - std::abs(u1)) + std::abs(u1);
        const double v = 0.5 * ((out.shoulder[0] - c).dot(fwd) + (out.shoulder[1] - c).dot(fwd));
        const double y = 0.5 * (out.shoulder[0].y() + out.shoulder[1].y());
        Eigen::Vector3d sh[2];
        for (int i = 0; i < 2; ++i) {
          const double ui = (i == 0 ? u0 : u1) > 0 ? u : -u;
          sh[i] = c + ui * lat + v * fwd;
          sh[i].y() = y;
        }
        if (s.voxel_at(sh[0]) >= 0 && s.voxel_at(sh[1]) >= 0) {
          out.shoulder[0] = sh[0];
          out.shoulder[1] = sh[1];
        }
      }
    }
  }
  // chest a little below the shoulders, on the central path
  const double y_sh = 0.5 * (out.shoulder[0].y() + out.shoulder[1].y());
  const double s_pelvis = arc_at_height(central, out.pelvis.y());
  const double y_chest = out.arms_on_body ? y_sh - 0.03 * H : 0.5 * (y_sh - 0.03 * H + y_div - 0.035 * H);
  const double s_chest = std::max(arc_at_height(central, y_chest), s_pelvis + 2 * h);
  out.chest = central.at(s_chest);
  out.spine = 0.5 * (out.pelvis + out.chest);
  out.spine = central.at(arc_at_height(central, out.spine.y()));
  // head: the top of the solid straight above the neck, centred in the section just below it
  double y_head_top = out.neck.y();
  while (y_head_top < s.ymax + h && s.voxel_at(Eigen::Vector3d(out.neck.x(), y_head_top + 0.5 * h, out.neck.z())) >= 0)
    y_head_top += 0.5 * h;
  const double y_top2 = std::max(y_head_top + 0.5 * h, std::min(y_top, out.neck.y() + 2 * h));
  const double lh = y_top2 - out.neck.y();
  Eigen::Vector3d top(out.neck.x(), y_top2 - 0.08 * lh, out.neck.z());
  out.head = s.section_centroid(top, up, 0.5 * lh);
  out.head.y() = y_top2 - 0.05 * lh;
  // the head's top may be off the neck's vertical (ears, horns, a head bent forward): the solid
  // above the neck, connected to it there, reaches higher; the head joint then goes to the highest
  // of its cells that the neck sees along a straight line through the solid (the head bone stays
  // inside the head)
  {
    const int seed = s.voxel_at(out.neck);
    if (seed >= 0) {
      std::vector<char> seen(static_cast<std::size_t>(s.sg.size()), 0);
      std::vector<int> stack{seed}, region;
      seen[static_cast<std::size_t>(seed)] = 1;
      while (!stack.empty()) {
        const int v = stack.back();
        stack.pop_back();
        if (s.sg.position(v).y() > y_top2 - 0.05 * lh + h) region.push_back(v);
        s.sg.for_neighbors(v, [&](int w, float) {
          if (seen[static_cast<std::size_t>(w)] || s.sg.position(w).y() < out.neck.y()) return;
          seen[static_cast<std::size_t>(w)] = 1;
          stack.push_back(w);
        });
      }
      std::sort(region.begin(), region.end(),
                [&](int a, int b) { return s.sg.position(a).y() > s.sg.position(b).y(); });
      auto seen_from_neck = [&](const Eigen::Vector3d& x) {
        const double len = (x - out.neck).norm();
        const int steps = static_cast<int>(std::ceil(len / (0.5 * h)));
        for (int k = 1; k < steps; ++k)
          if (s.voxel_at(out.neck + (double(k) / steps) * (x - out.neck)) < 0) return false;
        return true;
      };
      // of the highest seen cells (within a cell of the highest), the one under the highest point
      // of the mesh itself, and the joint on the way to that point: a cell centre lies up to a
      // cell below the surface, and a thin ear's tip, a crest or spikes rise beyond the cells;
      // the mesh's highest vertices within 3 cells of such a cell, each reached along the straight
      // line from the cell's centre as far as it stays inside, a quarter cell short of the vertex
      std::vector<Eigen::Vector3d> top_cells;
      for (int v : region) {
        const Eigen::Vector3d x = s.sg.position(v);
        if (!top_cells.empty() && x.y() < top_cells.front().y() - 1.01 * h) break;
        if (seen_from_neck(x)) top_cells.push_back(x);
        if (top_cells.size() >= 64) break;
      }
      if (!top_cells.empty()) {
        out.head = top_cells.front();
        if (s.V && s.tree) {
          std::vector<const Eigen::Vector3d*> high;
          for (const Eigen::Vector3d& x : *s.V)
            if (x.y() > top_cells.front().y() - 0.5 * h) high.push_back(&x);
          std::sort(high.begin(), high.end(), [](const auto* a, const auto* b) { return a->y() > b->y(); });
          if (high.size() > 48) high.resize(48);
          for (const Eigen::Vector3d* x : high) {
            if (x->y() <= out.head.y()) break;
            for (const Eigen::Vector3d& c : top_cells) {
              const Eigen::Vector3d d = *x - c;
              const double len = d.norm();
              if (len > 3 * h || d.y() <= 0) continue;
              const int steps = static_cast<int>(std::ceil(8 * len / h));
              Eigen::Vector3d last = c;
              for (int k = 1; k <= steps; ++k) {
                const Eigen::Vector3d q = c + (double(k) / steps) * d;
                if ((*x - q).norm() < 0.25 * h || !(std::abs((*s.tree)(q)) > 0.5)) break;
                last = q;
              }
              if (last.y() > out.head.y()) out.head = last;
            }
          }
        }
      }
    }
  }
  out.central = central;
  out.leg[0] = leg[0];
  out.leg[1] = leg[1];
  return out;
}

}  // namespace chibi::detail
