#pragma once
/// @file samples/detail/implicit_surface.hpp
/// @brief Not API. A smooth implicit solid: the polynomial smooth union of round cones and
/// ellipsoids, used to build the sample characters (chibi/samples/samples.hpp).
///
/// The field f is negative inside, positive outside and close to a signed distance near the
/// surface. Primitives are combined in order, f_i = smin(f_{i-1}, d_i, k_i), with the quadratic
/// polynomial smooth minimum smin(a, b, k) = min(a, b) - k h^2 / 4, h = max(k - |a - b|, 0) / k
/// (k = 0 is the plain union), starting from f_0 = cap > 0 (the value far from everything).
/// smin(a, d, k) = a whenever d >= a + k, so a primitive whose distance lower bound (from its
/// bounding capsule) is >= f_{i-1} + k_i is skipped without changing anything: both the point
/// query (which only visits the primitives listed in its spatial bin) and the grid sampling
/// (which visits each primitive's bounding box only) give bit-identical values. The cap blends
/// with a primitive only where no earlier primitive is near it; with cap >= a few grid cells this
/// moves the surface by at most (k - cap)^2 / (4k), a smooth, tiny bulge. Primitives should be
/// added so that each one touches an earlier one.
/// Everything is in double precision; all loops run in a fixed order (deterministic).

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace chibi::detail {

/// @brief One primitive of an ImplicitSolid.
struct ImplicitPrimitive {
  enum class Type { round_cone, ellipsoid };
  Type type = Type::round_cone;
  // round cone: sphere of radius ra at a swept to radius rb at b (|ra - rb| < |b - a|)
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  double ra = 0, rb = 0;
  // ellipsoid: centre, orthonormal axes (columns) and semi-axes along them
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d radii = Eigen::Vector3d::Ones();
  double blend = 0;    ///< k of the smooth union with everything before this primitive
  double feature = 0;  ///< local feature radius (mesh density hint); round cones use ra..rb
  // bounding capsule (segment ba-bb, radius br): a lower bound of the distance
  Eigen::Vector3d ba = Eigen::Vector3d::Zero(), bb = Eigen::Vector3d::Zero();
  double br = 0;
  double inv_l2 = 0;  ///< 1 / |bb - ba|^2 (0 for a point)

  /// Squared distance from p to the bounding segment.
  double bound_distance2(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = bb - ba, w = p - ba;
    double t = w.dot(d) * inv_l2;
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    return (w - t * d).squaredNorm();
  }
};

/// @brief Distance from p to the segment a-b.
inline double segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               double* t_out = nullptr) {
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  double t = l2 > 0 ? (p - a).dot(ab) / l2 : 0.0;
  t = std::min(1.0, std::max(0.0, t));
  if (t_out) *t_out = t;
  return (p - (a + t * ab)).norm();
}

/// @brief Exact signed distance to a round cone (after I. Quilez, "sdRoundCone", arbitrary endpoints).
inline double sd_round_cone(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r1,
                            double r2) {
  const Eigen::Vector3d ba = b - a;
  const double l2 = ba.squaredNorm();
  const double rr = r1 - r2;
  const double a2 = l2 - rr * rr;
  const double il2 = 1.0 / l2;
  const Eigen::Vector3d pa = p - a;
  const double y = pa.dot(ba);
  const double z = y - l2;
  const double x2 = (pa * l2 - ba * y).squaredNorm();
  const double y2 = y * y * l2;
  const double z2 = z * z * l2;
  const double sg = rr > 0 ? 1.0 : (rr < 0 ? -1.0 : 0.0);
  const double k = sg * rr * rr * x2;
  const double sz = z > 0 ? 1.0 : (z < 0 ? -1.0 : 0.0);
  const double sy = y > 0 ? 1.0 : (y < 0 ? -1.0 : 0.0);
  if (sz * a2 * z2 > k) return std::sqrt(x2 + z2) * il2 - r2;
  if (sy * a2 * y2 < k) return std::sqrt(x2 + y2) * il2 - r1;
  return (std::sqrt(x2 * a2 * il2) + y * rr) * il2 - r1;
}

/// @brief Approximate signed distance to an axis-aligned ellipsoid centred at 0 (exact on the
/// surface, a bound elsewhere; after I. Quilez, "sdEllipsoid").
inline double sd_ellipsoid(const Eigen::Vector3d& q, const Eigen::Vector3d& r) {
  const double k0 = q.cwiseQuotient(r).norm();
  const double k1 = q.cwiseQuotient(r.cwiseProduct(r)).norm();
  if (!(k1 > 1e-300)) return -r.minCoeff();
  return k0 * (k0 - 1.0) / k1;
}

/// @brief Quadratic polynomial smooth minimum (k = 0: min).
inline double smooth_min(double a, double b, double k) {
  if (!(k > 0)) return std::min(a, b);
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

/// @brief An ordered smooth union of primitives.
class ImplicitSolid {
 public:
  double cap = 1.0;  ///< the field far from every primitive (see the file comment); > 0

  /// @brief Adds a round cone from (a, ra) to (b, rb), blended with radius k.
  void add_round_cone(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double ra, double rb, double k) {
    ImplicitPrimitive p;
    p.type = ImplicitPrimitive::Type::round_cone;
    p.a = a;
    p.b = b;
    // the SDF needs |ra - rb| < |b - a|: a cone swallowed by its end sphere degenerates to a sphere
    const double len = (b - a).norm();
    const double lim = 0.999 * len;
    if (ra - rb > lim) rb = ra - lim;
    if (rb - ra > lim) ra = rb - lim;
    p.ra = ra;
    p.rb = rb;
    p.blend = k;
    p.ba = a;
    p.bb = b;
    p.br = std::max(ra, rb);
    finish_bound(p);
    prims_.push_back(p);
  }

  /// @brief Adds an ellipsoid with the given centre, orthonormal axes (columns), semi-axes.
  void add_ellipsoid(const Eigen::Vector3d& c, const Eigen::Matrix3d& axes, const Eigen::Vector3d& radii, double k,
                     double feature) {
    ImplicitPrimitive p;
    p.type = ImplicitPrimitive::Type::ellipsoid;
    p.center = c;
    p.axes = axes;
    p.radii = radii;
    p.blend = k;
    p.feature = feature;
    // bounding capsule along the longest axis
    int i = 0;
    radii.maxCoeff(&i);
    double others = 0;
    for (int j = 0; j < 3; ++j)
      if (j != i) others = std::max(others, radii(j));
    const double half = std::max(0.0, radii(i) - others);
    p.ba = c - half * axes.col(i);
    p.bb = c + half * axes.col(i);
    p.br = others;
    if (half == 0.0) p.br = radii.maxCoeff();
    finish_bound(p);
    prims_.push_back(p);
  }

  /// @brief The same solid scaled by s about the origin, every radius at least rmin.
  ImplicitSolid scaled(double s, double rmin) const {
    ImplicitSolid out;
    out.cap = s * cap;
    for (const auto& q : prims_) {
      if (q.type == ImplicitPrimitive::Type::round_cone)
        out.add_round_cone(s * q.a, s * q.b, std::max(rmin, s * q.ra), std::max(rmin, s * q.rb), s * q.blend);
      else
        out.add_ellipsoid(s * q.center, q.axes, (s * q.radii).cwiseMax(Eigen::Vector3d::Constant(rmin)), s * q.blend,
                          std::max(rmin, s * q.feature));
    }
    return out;
  }

  /// @brief Highest point of the primitives (not of the blends).
  double top() const {
    double t = -std::numeric_limits<double>::infinity();
    for (const auto& q : prims_) {
      if (q.type == ImplicitPrimitive::Type::round_cone) {
        t = std::max(t, std::max(q.a(1) + q.ra, q.b(1) + q.rb));
      } else {
        double e2 = 0;  // support of the ellipsoid along +y
        for (int k = 0; k < 3; ++k) e2 += (q.axes(1, k) * q.radii(k)) * (q.axes(1, k) * q.radii(k));
        t = std::max(t, q.center(1) + std::sqrt(e2));
      }
    }
    return t;
  }

  /// @brief Largest blend radius.
  double max_blend() const {
    double k = 0;
    for (const auto& q : prims_) k = std::max(k, q.blend);
    return k;
  }

  const std::vector<ImplicitPrimitive>& primitives() const { return prims_; }
  std::vector<ImplicitPrimitive>& primitives() { return prims_; }

  /// @brief Signed distance to one primitive.
  static double primitive_distance(const ImplicitPrimitive& q, const Eigen::Vector3d& p) {
    if (q.type == ImplicitPrimitive::Type::round_cone) return sd_round_cone(p, q.a, q.b, q.ra, q.rb);
    return sd_ellipsoid(q.axes.transpose() * (p - q.center), q.radii);
  }

  /// @brief True when the lower bound of the distance to primitive i (from its bounding capsule)
  /// is >= v, i.e. |p - segment| >= v + br.
  bool bound_at_least(std::size_t i, const Eigen::Vector3d& p, double v) const {
    const auto& q = prims_[i];
    const double r = v + q.br;
    return r <= 0 || q.bound_distance2(p) >= r * r;
  }

  /// @brief Lower bound of the distance to primitive i (from its bounding capsule).
  double lower_bound(std::size_t i, const Eigen::Vector3d& p) const {
    const auto& q = prims_[i];
    return segment_distance(p, q.ba, q.bb) - q.br;
  }

  /// @brief One step of the chain: accumulates primitive i into the running value acc at p.
  /// @return the primitive's distance, or +infinity when it was skipped (it cannot change acc)
  double accumulate(std::size_t i, const Eigen::Vector3d& p, double& acc) const {
    const auto& q = prims_[i];
    if (bound_at_least(i, p, acc + q.blend)) return std::numeric_limits<double>::infinity();
    const double d = primitive_distance(q, p);
    acc = smooth_min(acc, d, q.blend);
    return d;
  }

  /// @brief Builds the spatial bins used by value() (call after the last primitive and the cap).
  void build_bins(double size) {
    bin_size_ = size;
    Eigen::Vector3d lo, hi;
    reach_bounds(lo, hi);
    bin_origin_ = lo;
    for (int k = 0; k < 3; ++k) bin_n_[k] = std::max(1, static_cast<int>(std::ceil((hi(k) - lo(k)) / size)));
    const std::size_t nb =
        static_cast<std::size_t>(bin_n_[0]) * static_cast<std::size_t>(bin_n_[1]) * static_cast<std::size_t>(bin_n_[2]);
    bin_start_.assign(nb + 1, 0);
    bin_items_.clear();
    const double half_diag = 0.5 * std::sqrt(3.0) * size;
    for (int z = 0; z < bin_n_[2]; ++z)
      for (int y = 0; y < bin_n_[1]; ++y)
        for (int x = 0; x < bin_n_[0]; ++x) {
          const std::size_t b =
              (static_cast<std::size_t>(z) * static_cast<std::size_t>(bin_n_[1]) + static_cast<std::size_t>(y)) *
                  static_cast<std::size_t>(bin_n_[0]) +
              static_cast<std::size_t>(x);
          const Eigen::Vector3d c = lo + size * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5);
          for (std::size_t i = 0; i < prims_.size(); ++i)
            if (lower_bound(i, c) - half_diag < cap + prims_[i].blend) bin_items_.push_back(static_cast<int>(i));
          bin_start_[b + 1] = bin_items_.size();
        }
  }

  /// @brief The field at p; optionally the index of the primitive nearest to p (-1 if none near).
  double value(const Eigen::Vector3d& p, int* nearest = nullptr) const {
    double acc = cap, best = std::numeric_limits<double>::infinity();
    int near = -1;
    auto visit = [&](std::size_t i) {
      const double d = accumulate(i, p, acc);
      if (d < best) {
        best = d;
        near = static_cast<int>(i);
      }
    };
    if (bin_size_ > 0) {
      int c[3];
      bool inside = true;
      for (int k = 0; k < 3; ++k) {
        const double u = (p(k) - bin_origin_(k)) / bin_size_;
        if (!(u >= 0 && u < bin_n_[k])) {
          inside = false;
          break;
        }
        c[k] = std::min(bin_n_[k] - 1, static_cast<int>(u));
      }
      // outside the bins every primitive is skipped: the value is the cap
      if (inside) {
        const std::size_t b =
            (static_cast<std::size_t>(c[2]) * static_cast<std::size_t>(bin_n_[1]) + static_cast<std::size_t>(c[1])) *
                static_cast<std::size_t>(bin_n_[0]) +
            static_cast<std::size_t>(c[0]);
        for (std::size_t k = bin_start_[b]; k < bin_start_[b + 1]; ++k) visit(static_cast<std::size_t>(bin_items_[k]));
      }
    } else {
      for (std::size_t i = 0; i < prims_.size(); ++i) visit(i);
    }
    if (nearest) *nearest = near;
    return acc;
  }

  /// @brief Forward-difference gradient of the field with step eps, given f = value(p).
  Eigen::Vector3d gradient(const Eigen::Vector3d& p, double f, double eps) const {
    Eigen::Vector3d g;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d a = p;
      a(k) += eps;
      g(k) = (value(a) - f) / eps;
    }
    return g;
  }

  /// @brief Local feature radius at p (radius of the nearest primitive there), or `fallback`.
  double feature_radius(const Eigen::Vector3d& p, double fallback) const {
    int near = -1;
    value(p, &near);
    if (near < 0) return fallback;
    const auto& q = prims_[static_cast<std::size_t>(near)];
    if (q.type == ImplicitPrimitive::Type::ellipsoid) return q.feature;
    double t = 0;
    segment_distance(p, q.a, q.b, &t);
    return q.ra + t * (q.rb - q.ra);
  }

  /// @brief Moves p onto the zero set by damped Newton steps along the gradient.
  /// @param normal if not null, receives the unit gradient at (or next to) the result
  Eigen::Vector3d project(Eigen::Vector3d p, double eps, double max_step, int iterations = 2,
                          Eigen::Vector3d* normal = nullptr) const {
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    bool have_g = false;
    for (int it = 0; it < iterations; ++it) {
      const double f = value(p);
      if (std::abs(f) < 0.1 * eps) break;
      g = gradient(p, f, eps);
      have_g = true;
      const double g2 = g.squaredNorm();
      if (!(g2 > 1e-12)) break;
      Eigen::Vector3d step = (f / g2) * g;
      const double n = step.norm();
      if (n > max_step) step *= max_step / n;
      p -= step;
    }
    if (normal) {
      if (!have_g) g = gradient(p, value(p), eps);
      const double l = g.norm();
      *normal = l > 0 ? Eigen::Vector3d(g / l) : Eigen::Vector3d::Zero();
    }
    return p;
  }

  /// @brief Unit gradient of the field at p (zero where it vanishes).
  Eigen::Vector3d normal(const Eigen::Vector3d& p, double eps) const {
    const Eigen::Vector3d g = gradient(p, value(p), eps);
    const double l = g.norm();
    return l > 0 ? Eigen::Vector3d(g / l) : Eigen::Vector3d::Zero();
  }

  /// @brief Axis-aligned box containing every primitive (not the blends), expanded by `margin`.
  void bounds(Eigen::Vector3d& lo, Eigen::Vector3d& hi, double margin) const {
    lo.setConstant(std::numeric_limits<double>::infinity());
    hi.setConstant(-std::numeric_limits<double>::infinity());
    for (const auto& q : prims_) {
      lo = lo.cwiseMin(q.ba.cwiseMin(q.bb) - Eigen::Vector3d::Constant(q.br));
      hi = hi.cwiseMax(q.ba.cwiseMax(q.bb) + Eigen::Vector3d::Constant(q.br));
    }
    lo -= Eigen::Vector3d::Constant(margin);
    hi += Eigen::Vector3d::Constant(margin);
  }

  /// @brief Box outside which every primitive is skipped (lower bound >= cap + blend).
  void reach_bounds(Eigen::Vector3d& lo, Eigen::Vector3d& hi) const {
    lo.setConstant(std::numeric_limits<double>::infinity());
    hi.setConstant(-std::numeric_limits<double>::infinity());
    for (const auto& q : prims_) {
      const double r = q.br + cap + q.blend;
      lo = lo.cwiseMin(q.ba.cwiseMin(q.bb) - Eigen::Vector3d::Constant(r));
      hi = hi.cwiseMax(q.ba.cwiseMax(q.bb) + Eigen::Vector3d::Constant(r));
    }
  }

  /// @brief Samples the field on the grid origin + h (i, j, k), 0 <= i < n[0] ... (i fastest).
  /// Nodes that no primitive reaches get `cap`. Bit-identical to value() at every node.
  std::vector<double> sample(const Eigen::Vector3d& origin, double h, const int n[3]) const {
    const std::size_t total =
        static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(n[1]) * static_cast<std::size_t>(n[2]);
    std::vector<double> acc(total, cap);
    for (std::size_t i = 0; i < prims_.size(); ++i) {
      const auto& q = prims_[i];
      const Eigen::Vector3d lo = q.ba.cwiseMin(q.bb) - Eigen::Vector3d::Constant(q.br + cap + q.blend);
      const Eigen::Vector3d hi = q.ba.cwiseMax(q.bb) + Eigen::Vector3d::Constant(q.br + cap + q.blend);
      int i0[3], i1[3];
      for (int k = 0; k < 3; ++k) {
        i0[k] = std::max(0, static_cast<int>(std::floor((lo(k) - origin(k)) / h)) - 1);
        i1[k] = std::min(n[k] - 1, static_cast<int>(std::ceil((hi(k) - origin(k)) / h)) + 1);
      }
      for (int z = i0[2]; z <= i1[2]; ++z)
        for (int y = i0[1]; y <= i1[1]; ++y)
          for (int x = i0[0]; x <= i1[0]; ++x) {
            const std::size_t id =
                (static_cast<std::size_t>(z) * static_cast<std::size_t>(n[1]) + static_cast<std::size_t>(y)) *
                    static_cast<std::size_t>(n[0]) +
                static_cast<std::size_t>(x);
            const Eigen::Vector3d p = node(origin, h, x, y, z);
            accumulate(i, p, acc[id]);
          }
    }
    return acc;
  }

  /// @brief Position of grid node (x, y, z).
  static Eigen::Vector3d node(const Eigen::Vector3d& origin, double h, int x, int y, int z) {
    return Eigen::Vector3d(origin(0) + h * x, origin(1) + h * y, origin(2) + h * z);
  }

 private:
  static void finish_bound(ImplicitPrimitive& p) {
    const double l2 = (p.bb - p.ba).squaredNorm();
    p.inv_l2 = l2 > 0 ? 1.0 / l2 : 0.0;
  }
  std::vector<ImplicitPrimitive> prims_;
  double bin_size_ = 0;
  Eigen::Vector3d bin_origin_ = Eigen::Vector3d::Zero();
  int bin_n_[3] = {0, 0, 0};
  std::vector<std::size_t> bin_start_;
  std::vector<int> bin_items_;
};

}  // namespace chibi::detail
