#pragma once
/// @file embed/detail/quadruped.hpp
/// @brief Fitting the quadruped template (skeleton/templates.hpp) to the curve-skeleton tree.
///        Not API.
///
/// Extremities first: every choice of four feet (paired into two pairs) and a head among the
/// candidate leaves is scored (feet low and in pairs of equal legs, symmetric about the body, the
/// pair nearer the head along the tree is the front pair, the head beyond the front legs, a body
/// between the pairs of plausible length); then the best tail, if any (a leaf hanging from the
/// hind end, pointing away from the head). The body's front is the direction from the hind pair to
/// the front pair. Joints are placed along the paths of the centred shortest-path tree rooted at
/// the snout, as for the human.

#include "chibi/embed/detail/fit.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace chibi::detail {

/// @brief The extremity assignment of a quadruped: fore[2] are the front feet, hind[2] the hind feet.
struct QuadrupedChoice {
  int fore[2] = {-1, -1}, hind[2] = {-1, -1}, head = -1, tail = -1, pelvis = -1, chest = -1;
  double cost = std::numeric_limits<double>::infinity();
  double tail_cost = 0;  ///< part of cost: the tail's, or the price of having none
};

/// @brief Scores a quadruped assignment without tail (lower is better; infinity if impossible).
inline double score_quadruped(const EmbedSpace& s, QuadrupedChoice& c,
                              std::vector<std::pair<const char*, double>>* terms = nullptr,
                              HintCache* hints = nullptr) {
  const double H = s.H, inf = std::numeric_limits<double>::infinity();
  const int a1 = c.fore[0], a2 = c.fore[1], b1 = c.hind[0], b2 = c.hind[1], h = c.head;
  const int C = s.median(a1, a2, h), P = s.median(b1, b2, h);
  if (C == a1 || C == a2 || C == h || P == b1 || P == b2 || P == h) return inf;
  if (s.dist_nodes(h, C) > s.dist_nodes(h, P)) return inf;  // the front pair is the one nearer the head
  c.chest = C;
  c.pelvis = P;
  const Eigen::Vector3d pa1 = s.node_pos(a1), pa2 = s.node_pos(a2), pb1 = s.node_pos(b1), pb2 = s.node_pos(b2),
                        ph = s.node_pos(h), pC = s.node_pos(C), pP = s.node_pos(P);
  const double La1 = s.dist_nodes(a1, C) / H, La2 = s.dist_nodes(a2, C) / H;
  const double Lb1 = s.dist_nodes(b1, P) / H, Lb2 = s.dist_nodes(b2, P) / H;
  const double Lbody = s.dist_nodes(P, C) / H, Lhead = s.dist_nodes(C, h) / H;
  auto detour = [&](int a, int m, int b) { return (s.dist_nodes(a, m) + s.dist_nodes(m, b) - s.dist_nodes(a, b)) / H; };
  // the hind legs join behind the front legs, the front legs between the head and the hind legs;
  // the neck may join the body's line a little behind the front legs' junction (a thick chest, the
  // curve skeleton's branches part inside it): within the chest's radius that is one junction
  const double r_chest = s.radius_at(s.node_pos(C)) / H;
  const double knot = std::max(0.0, detour(h, C, P) - 2.0 * r_chest) + s.dist_nodes(s.median(b1, b2, a1), P) / H +
                      s.dist_nodes(s.median(b1, b2, a2), P) / H + s.dist_nodes(s.median(a1, a2, b1), C) / H +
                      s.dist_nodes(s.median(a1, a2, b2), C) / H;
  // the body's axis from the middle of the hind feet to the middle of the front feet; the pairs
  // straddle it (left-right pairs), and the head is on its vertical plane, in front
  const Eigen::Vector3d ma = 0.5 * (pa1 + pa2), mb = 0.5 * (pb1 + pb2);
  const Eigen::Vector3d axis = horizontal(ma - mb);
  const double axis_len = axis.norm();
  const Eigen::Vector3d fwd = axis_len > 0 ? Eigen::Vector3d(axis / axis_len) : Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d nrm = fwd.cross(Eigen::Vector3d::UnitY());
  const double head_ahead = horizontal(ph - ma).dot(fwd) / H;
  const Eigen::Vector3d sa = horizontal(pa1 - pa2), sb = horizontal(pb1 - pb2);
  const double lateral = (sa.norm() > 0 ? std::abs(sa.normalized().dot(fwd)) : 1.0) +
                         (sb.norm() > 0 ? std::abs(sb.normalized().dot(fwd)) : 1.0);
  const double head_off = std::abs((ph - ma).dot(nrm)) / std::max(0.5 * (sa.norm() + sb.norm()), 0.05 * H);
  double weak = 0;
  for (int l : {a1, a2, b1, b2, h}) weak += std::max(0.0, 1.0 - s.importance[static_cast<std::size_t>(l)] / (0.25 * H));
  // a head has ears, horns or a snout besides: other leaves near it, off the ground
  int ears = 0;
  for (int l : s.leaves) {
    if (l == h || l == a1 || l == a2) continue;
    if ((s.node_pos(l) - ph).norm() < 0.35 * H && s.yrel(s.node_pos(l)) > 0.3) ++ears;
  }
  (void)pC;
  (void)pP;
  const std::pair<const char*, double> t[] = {
      {"feet low", 3.0 * (s.yrel(pa1) + s.yrel(pa2) + s.yrel(pb1) + s.yrel(pb2))},
      {"equal legs", 2.0 * (std::abs(La1 - La2) / (La1 + La2) + std::abs(Lb1 - Lb2) / (Lb1 + Lb2)) +
                         0.5 * std::abs(std::log((La1 + La2) / (Lb1 + Lb2)))},
      {"one junction per pair", 6.0 * knot},
      {"pairs symmetric", 2.0 * lateral + head_off},
      {"proportions", 3.0 * (band_penalty(std::min({La1, La2, Lb1, Lb2}), 0.15, 1.2) + band_penalty(Lbody, 0.2, 2.0) +
                             band_penalty(Lhead, 0.1, 1.5) + band_penalty(axis_len / H, 0.15, 2.0))},
      {"head in front", head_ahead < 0.05 ? 3.0 * (0.05 - head_ahead) / 0.05 : 0.0},
      {"head up", 1.0 * std::max(0.0, 0.6 - s.yrel(ph))},
      {"weak extremities", 1.0 * weak},
      {"head features", 0.6 * std::max(0, 2 - ears)},
      {"hints", hints && !s.hints.empty() ? hint_cost(s, *hints, "head", h) + hint_cost(s, *hints, "forefoot", a1, a2) +
                                                hint_cost(s, *hints, "hindfoot", b1, b2)
                                          : 0.0},
  };
  double e = 0;
  for (const auto& x : t) e += x.second;
  if (terms) terms->assign(std::begin(t), std::end(t));
  return e;
}

/// @brief The largest radius along leaf l's branch within `reach` (a fraction of the height) of
///        the leaf (a head's cranium, a tail's end).
inline double end_radius(const EmbedSpace& s, int l, double reach) {
  if (s.adj[static_cast<std::size_t>(l)].empty()) return 0.0;
  const Polyline q = s.path(l, s.adj[static_cast<std::size_t>(l)].front().first);
  double best = 0;
  for (std::size_t k = 0; k < q.size() && q.s[k] <= reach * s.H; ++k) best = std::max(best, double(q.r[k]));
  return best;
}

/// @brief Cost of leaf t as the tail of assignment c (infinity if it cannot be one).
inline double score_tail(const EmbedSpace& s, const QuadrupedChoice& c, int t,
                         std::vector<std::pair<const char*, double>>* terms = nullptr) {
  const double H = s.H;
  const int P = c.pelvis, C = c.chest;
  const int T = s.median(t, c.hind[0], c.head);  // where the tail joins the body
  if (T == t) return std::numeric_limits<double>::infinity();
  const Eigen::Vector3d back = horizontal(s.node_pos(P) - s.node_pos(C)).normalized();
  const double behind = horizontal(s.node_pos(t) - s.node_pos(P)).dot(back) / H;
  const double L = s.dist_nodes(t, T) / H;
  const std::pair<const char*, double> x[] = {
      {"hangs from the hind end", 4.0 * s.dist_nodes(T, P) / H + ((!s.between(c.head, P, T) && T != P) ? 2.0 : 0.0)},
      {"points backwards", behind < 0.05 ? 3.0 * (0.05 - behind) / 0.05 : 0.0},
      {"length", 3.0 * band_penalty(L, 0.08, 1.5)},
      {"weak", 1.5 * std::max(0.0, 1.0 - s.importance[static_cast<std::size_t>(t)] / (0.15 * H))},
      {"thinner than the head",
       3.0 * std::max(0.0, end_radius(s, t, 0.1) / std::max(end_radius(s, c.head, 0.2), 1e-9) - 0.7)},
      {"off the ground", 3.0 * std::max(0.0, 0.1 - s.yrel(s.node_pos(t))) / 0.1},
  };
  double e = 0;
  for (const auto& y : x) e += y.second;
  if (terms) terms->assign(std::begin(x), std::end(x));
  return e;
}

/// @brief Exhaustive search; `tail` is +1 (must have one), 0 (must not) or -1 (if one fits).
inline QuadrupedChoice choose_quadruped(const EmbedSpace& s, int tail) {
  const std::vector<int> cand = top_leaves(s, 14);
  std::vector<int> low;
  for (int l : cand)
    if (s.yrel(s.node_pos(l)) < 0.3) low.push_back(l);
  HintCache hint_cache;
  const double no_tail = tail == 1 ? std::numeric_limits<double>::infinity() : (tail == 0 ? 0.0 : 0.5);
  QuadrupedChoice best;
  const std::size_t m = low.size();
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = i + 1; j < m; ++j)
      for (std::size_t k = j + 1; k < m; ++k)
        for (std::size_t l = k + 1; l < m; ++l) {
          const int f[4] = {low[i], low[j], low[k], low[l]};
          static const int pairing[3][4] = {{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2}};
          for (const auto& pr : pairing)
            for (int front = 0; front < 2; ++front)
              for (int h : cand) {
                if (h == f[0] || h == f[1] || h == f[2] || h == f[3]) continue;
                QuadrupedChoice c;
                const int* A = front == 0 ? pr : pr + 2;
                const int* B = front == 0 ? pr + 2 : pr;
                c.fore[0] = f[A[0]];
                c.fore[1] = f[A[1]];
                c.hind[0] = f[B[0]];
                c.hind[1] = f[B[1]];
                c.head = h;
                const double base = score_quadruped(s, c, nullptr, &hint_cache);
                if (!(base < best.cost)) continue;
                // the best tail for this body (or none)
                double bt = no_tail;
                int bl = -1;
                if (tail != 0)
                  for (int t : cand) {
                    if (t == h || t == f[0] || t == f[1] || t == f[2] || t == f[3]) continue;
                    const double e = score_tail(s, c, t) + hint_cost(s, hint_cache, "tail", t);
                    if (e < bt) {
                      bt = e;
                      bl = t;
                    }
                  }
                if (base + bt < best.cost) {
                  best = c;
                  best.tail = bl;
                  best.tail_cost = bt;
                  best.cost = base + bt;
                }
              }
        }
  // the head joint is the snout: the leaf of the head's part of the tree furthest forward
  if (best.head >= 0) {
    const Eigen::Vector3d pC = s.node_pos(best.chest);
    const Eigen::Vector3d fwd = horizontal(pC - s.node_pos(best.pelvis)).normalized();
    double ahead = horizontal(s.node_pos(best.head) - pC).dot(fwd);
    for (int l : s.leaves) {
      if (l == best.tail || l == best.fore[0] || l == best.fore[1] || l == best.hind[0] || l == best.hind[1]) continue;
      // in the head's part of the tree: nearer the head than the body and the legs along the tree
      const double dh = s.dist_nodes(l, best.head);
      if (!(dh < s.dist_nodes(l, best.pelvis) && dh < s.dist_nodes(l, best.chest) &&
            dh < s.dist_nodes(l, best.fore[0]) && dh < s.dist_nodes(l, best.fore[1])))
        continue;
      const double a = horizontal(s.node_pos(l) - pC).dot(fwd);
      if (a > ahead) {
        ahead = a;
        best.head = l;
      }
    }
  }
  return best;
}

/// @brief Joint positions of a quadruped before the sides are named (pair members 0/1).
struct QuadrupedPlacement {
  Eigen::Vector3d pelvis, spine, chest, neck, head, tail;
  bool has_tail = false;
  Eigen::Vector3d shoulder[2], elbow[2], forefoot[2], hip[2], knee[2], hindfoot[2];
  Eigen::Vector3d neck_bend, neck_dip;
  Polyline central, fore[2], hind[2];  ///< hind divergence -> snout; chest -> fore foot; pelvis -> hind foot
};

/// @brief Places the joints of a leg hanging from the top of `q` (divergence -> foot tip): the
///        top joint above the centre of the leg's horizontal section just below the belly, at the
///        body's height y_top, the foot joint on the axis just above the
///        paw at 4.5% of the height, the middle joint at the leg's bend or half way.
inline void place_quadruped_leg(const EmbedSpace& s, const Polyline& q, double y_top, double y_belly,
                                Eigen::Vector3d& top, Eigen::Vector3d& mid, Eigen::Vector3d& foot) {
  const double H = s.H, h = s.h();
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  auto axis_at = [&](double y) {
    const Eigen::Vector3d p = q.at(arc_from_start_at_height(q, y));
    return s.section_centroid(p, up, std::max(2.0 * s.radius_at(p), 2.5 * h));
  };
  const Eigen::Vector3d f = axis_at(s.ymin + 0.09 * H);
  foot = f;
  foot.y() = s.ymin + 0.045 * H;
  const double y_leg = std::max(y_belly, s.ymin + 0.2 * H);
  const Eigen::Vector3d c2 = axis_at(s.ymin + 0.85 * (y_leg - s.ymin));
  top = Eigen::Vector3d(c2.x(), y_top, c2.z());
  const double s0 = closest_arc(q, top), sf = closest_arc(q, foot);
  const Eigen::Vector3d k = bend_point(q, s0, sf, 0.5);
  mid = s.section_centroid(k, q.tangent(closest_arc(q, k), 2 * h), std::max(2.0 * s.radius_at(k), 2.5 * h));
}

/// @brief Places the quadruped joints for a chosen assignment (paths from the snout).
inline QuadrupedPlacement place_quadruped(const EmbedSpace& s, const QuadrupedChoice& c) {
  QuadrupedPlacement out;
  const double H = s.H;
  const std::vector<int> par = centred_tree(s.sg, s.cs.nodes[static_cast<std::size_t>(c.head)].voxel);
  auto from_head = [&](int node) {
    std::vector<int> p = path_to_root(par, s.cs.nodes[static_cast<std::size_t>(node)].voxel);
    std::reverse(p.begin(), p.end());
    return p;
  };
  const std::vector<int> A[2] = {from_head(c.fore[0]), from_head(c.fore[1])};
  const std::vector<int> B[2] = {from_head(c.hind[0]), from_head(c.hind[1])};
  const std::size_t ka = std::max<std::size_t>(1, common_prefix(s, A[0], A[1]));
  const std::size_t kb = std::max<std::size_t>(1, common_prefix(s, B[0], B[1]));
  out.central =
      s.line(std::vector<int>(B[0].begin(), B[0].begin() + static_cast<long>(kb)));  // snout -> hind divergence
  // the body's height at the chest and the pelvis: the middle of the vertical run of solid
  // through the point where the leg paths part
  auto body_run = [&](const Eigen::Vector3d& p, double& lo, double& hi) {
    lo = p.y();
    hi = p.y();
    const double hh = s.h();
    while (lo > s.ymin && s.voxel_at(Eigen::Vector3d(p.x(), lo - hh, p.z())) >= 0) lo -= hh;
    while (hi < s.ymax && s.voxel_at(Eigen::Vector3d(p.x(), hi + hh, p.z())) >= 0) hi += hh;
  };
  const Eigen::Vector3d dC = s.sg.position(A[0][ka - 1]), dP = s.sg.position(B[0][kb - 1]);
  double loC, hiC, loP, hiP;
  body_run(dC, loC, hiC);
  body_run(dP, loP, hiP);
  const double yC = 0.5 * (loC + hiC), yP = 0.5 * (loP + hiP);
  for (int i = 0; i < 2; ++i) {
    out.fore[i] = s.line(std::vector<int>(A[i].begin() + static_cast<long>(ka - 1), A[i].end()));
    out.hind[i] = s.line(std::vector<int>(B[i].begin() + static_cast<long>(kb - 1), B[i].end()));
    place_quadruped_leg(s, out.fore[i], yC, loC, out.shoulder[i], out.elbow[i], out.forefoot[i]);
    place_quadruped_leg(s, out.hind[i], yP, loP, out.hip[i], out.knee[i], out.hindfoot[i]);
  }
  out.chest = 0.5 * (out.shoulder[0] + out.shoulder[1]);
  out.pelvis = 0.5 * (out.hip[0] + out.hip[1]);
  const double sC = closest_arc(out.central, out.chest), sP = closest_arc(out.central, out.pelvis);
  out.spine = out.central.at(0.5 * (sC + sP));
  // neck (the head's base): where the path, past the narrowest point of the neck, widens into the head
  const Polyline head_path = out.central.reversed();  // hind divergence -> snout
  const double hC = head_path.length() - sC;
  out.neck_bend = bend_point(head_path, hC, head_path.length(), 0.5, 0.4);
  const double s_dip = head_base(head_path, hC + 0.02 * H, 0.3);
  // (no clear neck: between the bend and 30% of the way from the chest to the snout)
  const double L = head_path.length();
  out.neck_dip =
      s_dip >= 0 ? head_path.at(s_dip) : Eigen::Vector3d(0.5 * (out.neck_bend + head_path.at(hC + 0.3 * (L - hC))));
  out.neck = (out.neck_dip - out.neck_bend).norm() > 0.12 * H ? out.neck_bend : out.neck_dip;
  // head: the snout's end, the solid's furthest point forward near the middle plane, off the
  // ground (a snout between two nostril leaves, a nose beside horns), a cell inside
  {
    const Eigen::Vector3d ph = out.central.p.front();
    Eigen::Vector3d fwd = horizontal(out.chest - out.pelvis);
    fwd = fwd.norm() > 0 ? Eigen::Vector3d(fwd.normalized()) : Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d lat = fwd.cross(Eigen::Vector3d::UnitY());
    const Eigen::Vector3d mid = 0.5 * (out.chest + out.pelvis);
    double best = -1e300;
    Eigen::Vector3d tip = ph;
    for (int v = 0; v < s.sg.size(); ++v) {
      const Eigen::Vector3d x = s.sg.position(v);
      if (x.y() < s.ymin + 0.25 * H || (x - out.chest).dot(fwd) < 0) continue;
      const double off = std::abs((x - mid).dot(lat));
      if (off > 0.08 * H) continue;
      const double score = (x - out.chest).dot(fwd) - 0.5 * off;
      if (score > best) {
        best = score;
        tip = x;
      }
    }
    // the joint a quarter cell inside the mesh's own tip beyond that cell (a cell centre lies up
    // to a cell short of the surface)
    const double beyond = s.solid_along(tip, fwd, 2 * s.h());
    out.head = tip + std::max(0.0, beyond - 0.25 * s.h()) * fwd;
  }
  if (c.tail >= 0) {
    // the tail joint at the centre of the tail's end, about its radius in from the tip
    std::vector<int> T = from_head(c.tail);
    std::reverse(T.begin(), T.end());
    const Polyline q = s.line(T);
    double r_end = 0;
    for (std::size_t k = 0; k < q.size() && q.s[k] < 0.05 * H; ++k) r_end = std::max(r_end, double(q.r[k]));
    out.tail = q.at(std::min(r_end, 0.3 * q.length()));
    out.has_tail = true;
  }
  return out;
}

}  // namespace chibi::detail
