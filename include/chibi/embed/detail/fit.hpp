#pragma once
/// @file embed/detail/fit.hpp
/// @brief Fitting the human and quadruped templates to a curve-skeleton tree: extremity
///        assignment by exhaustive scored search, then joint placement along the tree paths.
///        Canonical frame (+Y up). Not API.

#include "chibi/embed/detail/space.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace chibi::detail {

/// @brief Named joint positions (canonical frame) and what the fit found out.
struct FitOutput {
  std::vector<std::pair<std::string, Eigen::Vector3d>> joints;
  double cost = std::numeric_limits<double>::infinity();
  bool ok = false;
  std::string failure;  ///< why no fit, when !ok
  Eigen::Vector3d front = Eigen::Vector3d::UnitZ(), left = Eigen::Vector3d::UnitX();
  std::string front_source;     ///< how the front was found
  double front_confidence = 0;  ///< 0 (guess) .. 1 (clear)
  std::vector<std::string> warnings;
  std::vector<int> used_leaves;  ///< nodes assigned to extremities (diagnostics)

  void set(const std::string& name, const Eigen::Vector3d& p) {
    for (auto& j : joints)
      if (j.first == name) {
        j.second = p;
        return;
      }
    joints.push_back({name, p});
  }
  Eigen::Vector3d get(const std::string& name) const {
    for (const auto& j : joints)
      if (j.first == name) return j.second;
    return Eigen::Vector3d::Zero();
  }
  bool has(const std::string& name) const {
    for (const auto& j : joints)
      if (j.first == name) return true;
    return false;
  }
};

/// @brief Soft penalty for x (> 0) outside [lo, hi]: the log of the ratio to the nearer bound.
inline double band_penalty(double x, double lo, double hi) {
  if (!(x > 0)) return 10.0;
  if (x < lo) return std::log(lo / x);
  if (x > hi) return std::log(x / hi);
  return 0.0;
}

/// @brief Horizontal part of a vector (canonical frame: y is up).
inline Eigen::Vector3d horizontal(const Eigen::Vector3d& v) { return Eigen::Vector3d(v.x(), 0.0, v.z()); }

/// @brief Arc length on q of the point of q closest to x.
inline double closest_arc(const Polyline& q, const Eigen::Vector3d& x) {
  double best = 1e300, s = 0;
  for (std::size_t i = 0; i + 1 < q.size(); ++i) {
    const Eigen::Vector3d d = q.p[i + 1] - q.p[i];
    const double l2 = d.squaredNorm();
    const double t = l2 > 0 ? std::clamp((x - q.p[i]).dot(d) / l2, 0.0, 1.0) : 0.0;
    const double e = (q.p[i] + t * d - x).squaredNorm();
    if (e < best) {
      best = e;
      s = q.s[i] + t * std::sqrt(l2);
    }
  }
  return s;
}

/// @brief Narrowing along q between arc lengths a and b: with m the widest point of the second
///        half (a head's centre), the narrowest point between a and m over the smaller of the widest
///        radius before it and the radius at m (1 = no narrowing). `where` gets its arc length.
inline double narrowing(const Polyline& q, double a, double b, double* where = nullptr, bool* step = nullptr) {
  const std::size_t i0 = q.index_at(a), i1 = q.index_at(b);
  if (i1 <= i0 + 3) return 1.0;
  std::size_t imax = (i0 + i1) / 2;
  for (std::size_t i = (i0 + i1) / 2; i <= i1; ++i)
    if (q.r[i] > q.r[imax]) imax = i;
  if (imax <= i0 + 1) return 1.0;
  std::size_t im = i0 + 1;
  for (std::size_t i = i0 + 1; i < imax; ++i)
    if (q.r[i] < q.r[im]) im = i;
  // the narrowest radius held over a stretch: a step up from it with no dip (a box head on a box
  // torso: the head's base is where the step is) is its top; a neck of even width, its middle
  {
    std::size_t last = im;
    while (last + 1 < imax && q.r[last + 1] == q.r[im]) ++last;
    if (step) *step = im == i0 + 1;
    if (last > im) im = im == i0 + 1 ? last : (im + last) / 2;
  }
  float before = 0;
  for (std::size_t i = i0; i <= im; ++i) before = std::max(before, q.r[i]);
  if (where) *where = q.s[im];
  const float m = std::min(before, q.r[imax]);
  return m > 0 ? std::min(1.0, double(q.r[im]) / double(m)) : 1.0;
}

/// @brief The neck by area: along q between arc lengths a and b, the arc length where the
///        solid's cross-section across q (the connected cells within `reach` of q) is smallest
///        between the start and the largest cross-section of the second half (the skull), or -1
///        when the sections never narrow and widen again by at least a tenth. Areas, unlike the
///        inscribed radius, see a jaw, a snout or a flat skull as the head's mass.
inline double narrowest_section(const EmbedSpace& s, const Polyline& q, double a, double b, double reach) {
  const double step = 2 * s.h();
  if (!(b > a + 4 * step)) return -1.0;
  std::vector<double> arc, area;
  for (double t = a; t <= b; t += step) {
    arc.push_back(t);
    area.push_back(double(s.section(q.at(t), q.tangent(t, step), reach).cells));
  }
  const std::size_t n = arc.size();
  std::size_t imax = n / 4;
  for (std::size_t i = n / 4; i < n; ++i)
    if (area[i] > area[imax]) imax = i;
  if (imax < 2) return -1.0;
  std::size_t imin = 0;
  for (std::size_t i = 1; i < imax; ++i)
    if (area[i] < area[imin]) imin = i;
  double before = 0;
  for (std::size_t i = 0; i <= imin; ++i) before = std::max(before, area[i]);
  if (!(area[imin] < 0.9 * std::min(before, area[imax]))) return -1.0;
  // a soft minimum: cell counts move by several percent when the solid turns a fraction of a
  // degree against the grid, and a neck of near-equal sections has its smallest one anywhere
  // along it (homer's traded places 4% of the height apart at 0.1 degrees); the sections within
  // 10% of the smallest, weighted by how close they come to it, give the arc length
  double sw = 0, sa = 0;
  for (std::size_t i = 0; i < imax; ++i) {
    const double w = std::max(0.0, 1.0 - (area[i] - area[imin]) / (0.1 * area[imin]));
    sw += w;
    sa += w * arc[i];
  }
  return sw > 0 ? sa / sw : arc[imin];
}

/// @brief Arc length where q, going from its narrowest point between a and b towards the widest
///        point of the second half, has risen by `frac` of the difference of their radii.
inline double rise_after_narrowest(const Polyline& q, double a, double b, double frac) {
  const std::size_t i0 = q.index_at(a), i1 = q.index_at(b);
  if (i1 <= i0 + 3) return q.s[i0];
  std::size_t imax = (i0 + i1) / 2;
  for (std::size_t i = (i0 + i1) / 2; i <= i1; ++i)
    if (q.r[i] > q.r[imax]) imax = i;
  std::size_t im = i0;
  for (std::size_t i = i0; i < imax; ++i)
    if (q.r[i] <= q.r[im]) im = i;
  const float thr = q.r[im] + static_cast<float>(frac) * (q.r[imax] - q.r[im]);
  for (std::size_t i = im; i <= imax; ++i)
    if (q.r[i] >= thr) return q.s[i];
  return q.s[imax];
}

/// @brief The base of a head at the end of q (q runs towards the head's tip, `a` bounds the search
///        away from the tip): walking back from the tip, past the widest point of the head
///        (cranium) to the narrowest point of the neck, the arc length where the radius has risen
///        `frac` of the way from that narrowest radius back to the cranium's. Of several dips
///        (a snout's bulge, the skull, the base of a long neck) the deepest relative to the maximum
///        before it is the neck. When the path never narrows and widens again (a head no wider
///        than its neck), -1.
inline double head_base(const Polyline& q, double a, double frac) {
  if (q.size() < 3) return q.length();
  const std::size_t i0 = q.index_at(a);
  // every dip walking back from the tip (a maximum, a fall of 3%, a minimum, a rise of 3% of the
  // maximum); the neck is the deepest one relative to the maximum before it (a snout's bulge or
  // the base of a long neck dip less than the skull into the neck)
  std::size_t imax = q.size() - 1, imin = q.size() - 1, best_max = 0, best_min = 0;
  double best = -1;
  int state = 0;  // 0: rising into a maximum, 1: falling into a minimum
  for (std::size_t i = q.size() - 1; i-- > i0;) {
    const float r = q.r[i];
    if (state == 0) {
      if (r >= q.r[imax])
        imax = i;
      else if (r < 0.97f * q.r[imax]) {
        state = 1;
        imin = i;
      }
    } else {
      if (r <= q.r[imin])
        imin = i;
      else if (r > q.r[imin] + 0.03f * q.r[imax]) {
        const double depth = double(q.r[imax] - q.r[imin]) / double(q.r[imax]);
        if (depth > best) {
          best = depth;
          best_max = imax;
          best_min = imin;
        }
        state = 0;
        imax = i;
      }
    }
  }
  if (best < 0) return -1.0;  // no clear neck
  const float thr = q.r[best_min] + static_cast<float>(frac) * (q.r[best_max] - q.r[best_min]);
  for (std::size_t i = best_min; i <= best_max; ++i)
    if (q.r[i] >= thr) return q.s[i];
  return q.s[best_max];
}

/// @brief The point of q between arc lengths a and b farthest from the chord q(a) q(b), or the
///        point at fraction `frac` of [a, b] when the path is nearly straight there.
inline Eigen::Vector3d bend_point(const Polyline& q, double a, double b, double frac, double window = 0.2) {
  const Eigen::Vector3d A = q.at(a), B = q.at(b);
  const double chord = (B - A).norm();
  const double lo = a + (0.5 - window) * (b - a), hi = a + (0.5 + window) * (b - a);
  double best = -1, bs = a + frac * (b - a);
  for (std::size_t i = 0; i < q.size(); ++i) {
    if (q.s[i] < lo || q.s[i] > hi) continue;
    const Eigen::Vector3d x = q.p[i];
    const Eigen::Vector3d d = B - A;
    const double t = chord > 0 ? std::clamp((x - A).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    const double e = (A + t * d - x).norm();
    if (e > best) {
      best = e;
      if (e > std::max(0.1 * chord, 2.5 * (q.size() > 1 ? q.s[1] - q.s[0] : 0.0))) bs = q.s[i];
    }
  }
  return q.at(bs);
}

/// @brief First arc length from the far end of q (going back) where the height reaches y.
inline double arc_from_end_at_height(const Polyline& q, double y) {
  for (std::size_t i = q.size(); i-- > 0;)
    if (q.p[i].y() >= y) return q.s[i];
  return 0.0;
}

/// @brief Arc length on q where the height first drops to y (q descending), clamped.
inline double arc_from_start_at_height(const Polyline& q, double y) {
  for (std::size_t i = 0; i + 1 < q.size(); ++i)
    if (q.p[i + 1].y() <= y) {
      const double dy = q.p[i].y() - q.p[i + 1].y();
      const double t = dy > 0 ? std::clamp((q.p[i].y() - y) / dy, 0.0, 1.0) : 0.0;
      return q.s[i] + t * (q.s[i + 1] - q.s[i]);
    }
  return q.length();
}

/// @brief Arc length on q where the height first reaches y (q rising), clamped.
inline double arc_at_height(const Polyline& q, double y) {
  for (std::size_t i = 0; i + 1 < q.size(); ++i)
    if (q.p[i + 1].y() >= y) {
      const double dy = q.p[i + 1].y() - q.p[i].y();
      const double t = dy > 0 ? std::clamp((y - q.p[i].y()) / dy, 0.0, 1.0) : 0.0;
      return q.s[i] + t * (q.s[i + 1] - q.s[i]);
    }
  return q.length();
}

/// @brief Scanning down from y0 to y1 one cell at a time, the first height at which the two
///        descending paths a and b lie in different pieces of the solid's horizontal section
///        (within `extra` beyond their distance); -infinity when they never do.
inline double parting_height(const EmbedSpace& s, const Polyline& a, const Polyline& b, double y0, double y1,
                             double extra) {
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  for (double y = y0; y > y1; y -= s.h()) {
    const Eigen::Vector3d p0 = a.at(arc_from_start_at_height(a, y)), p1 = b.at(arc_from_start_at_height(b, y));
    if (!s.section(p0, up, (p1 - p0).norm() + extra, &p1).reached) return y;
  }
  return -std::numeric_limits<double>::infinity();
}

/// @brief Where two paths from the same root part: the number of leading voxels of a that stay
///        within max(1.5 cells, r / 2) of b (so parallel paths through thick parts count as one),
///        at most b's length (callers index both paths with it).
inline std::size_t common_prefix(const EmbedSpace& s, const std::vector<int>& a, const std::vector<int>& b) {
  std::size_t k = 0;
  std::size_t j0 = 0;  // b is searched from about where the last match was
  for (; k < a.size(); ++k) {
    const Eigen::Vector3d x = s.sg.position(a[k]);
    const double tol = std::max(1.5 * s.h(), 0.5 * double(s.sg.r[static_cast<std::size_t>(a[k])]) * s.h());
    double best = 1e300;
    std::size_t bj = j0;
    for (std::size_t j = j0; j < b.size(); ++j) {
      const double d = (s.sg.position(b[j]) - x).norm();
      if (d < best) {
        best = d;
        bj = j;
      }
    }
    if (best > tol) break;
    j0 = bj;
  }
  return std::min(k, b.size());
}

/// @brief Distance from p to leaf l's branch (the path from the leaf to its junction).
inline double branch_distance(const EmbedSpace& s, int l, const Eigen::Vector3d& p) {
  double best = (s.node_pos(l) - p).norm();
  if (s.adj[static_cast<std::size_t>(l)].empty()) return best;
  const Polyline q = s.path(l, s.adj[static_cast<std::size_t>(l)].front().first);
  for (const auto& x : q.p) best = std::min(best, (x - p).norm());
  return best;
}

/// @brief Cost of the user's hints for extremity roles: 20 * (distance / height) from each hinted
///        joint to the branch of the leaf given that role; a left/right pair of leaves takes the
///        better of its two matchings. `roles` maps a joint name without side to the leaf (or pair).
struct HintCache {
  std::unordered_map<long long, double> d;  // (leaf, hint index) -> branch distance
  double get(const EmbedSpace& s, int leaf, std::size_t hint) {
    const long long key = static_cast<long long>(leaf) * 64 + static_cast<long long>(hint);
    const auto it = d.find(key);
    if (it != d.end()) return it->second;
    return d[key] = branch_distance(s, leaf, s.hints[hint].second);
  }
};
inline double hint_cost(const EmbedSpace& s, HintCache& cache, const std::string& role, int a, int b = -1) {
  double e = 0;
  double dl = -1, dr = -1, dl2 = -1, dr2 = -1;
  for (std::size_t k = 0; k < s.hints.size(); ++k) {
    const std::string& n = s.hints[k].first;
    if (b < 0) {
      if (n == role) e += 20.0 * cache.get(s, a, k) / s.H;
      continue;
    }
    if (n == role + "_l") {
      dl = cache.get(s, a, k);
      dl2 = cache.get(s, b, k);
    }
    if (n == role + "_r") {
      dr = cache.get(s, b, k);
      dr2 = cache.get(s, a, k);
    }
  }
  if (b >= 0) {
    // matching a -> left, b -> right, or the other way
    const double m1 = (dl >= 0 ? dl : 0) + (dr >= 0 ? dr : 0), m2 = (dl2 >= 0 ? dl2 : 0) + (dr2 >= 0 ? dr2 : 0);
    e += 20.0 * std::min(m1, m2) / s.H;
  }
  return e;
}

/// @brief Candidate leaves: the k most important, plus the extreme leaf in each of 14 directions
///        (axes and diagonals; a hand hanging by the body is the most lateral leaf even when the
///        extraction tree splits its arm into short branches).
inline std::vector<int> top_leaves(const EmbedSpace& s, std::size_t k) {
  std::vector<int> c = s.leaves;
  std::sort(c.begin(), c.end(), [&](int a, int b) {
    return s.importance[static_cast<std::size_t>(a)] > s.importance[static_cast<std::size_t>(b)];
  });
  if (c.size() > k) c.resize(k);
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        const int nz = (dx != 0) + (dy != 0) + (dz != 0);
        if (nz != 1 && nz != 3) continue;
        const Eigen::Vector3d d(dx, dy, dz);
        int best = -1;
        for (int l : s.leaves)
          if (best < 0 || s.node_pos(l).dot(d) > s.node_pos(best).dot(d)) best = l;
        if (best >= 0 && std::find(c.begin(), c.end(), best) == c.end()) c.push_back(best);
      }
  return c;
}

}  // namespace chibi::detail
