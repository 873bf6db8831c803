#pragma once
/// @file samples/detail/implicit_remesh.hpp
/// @brief Not API. Isotropic remeshing of a closed manifold triangle mesh onto an implicit
/// surface (after Botsch and Kobbelt, "A remeshing approach to multiresolution modeling", 2004):
/// split long edges, collapse short ones, flip towards valence 6, tangential relaxation, and
/// projection of every new or moved vertex onto the surface by Newton steps on the field.
///
/// Every operation keeps the mesh a closed, oriented 2-manifold of the same genus: splits and flips
/// are local re-triangulations (a flip is refused when the new edge exists already), a collapse is
/// done only when the link condition holds. Geometric guards refuse operations that would flip a
/// triangle. All loops run in a fixed order, so the result is deterministic.

#include "chibi/samples/detail/implicit_surface.hpp"
#include "chibi/mesh/traits.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>
#include <vector>

namespace chibi::detail {

/// @brief A minimal half-edge mesh for closed manifold triangle meshes (explicit opposites).
struct RemeshHalfEdges {
  std::vector<Eigen::Vector3d> pos;
  std::vector<int> vout;                 ///< an outgoing half-edge per vertex, -1 if deleted
  std::vector<int> to, next, opp, face;  ///< per half-edge; face -1 when deleted
  std::vector<int> fhe;                  ///< a half-edge per face, -1 if deleted

  int from(int h) const { return to[static_cast<std::size_t>(opp[static_cast<std::size_t>(h)])]; }
  int nx(int h) const { return next[static_cast<std::size_t>(h)]; }
  int op(int h) const { return opp[static_cast<std::size_t>(h)]; }
  int tv(int h) const { return to[static_cast<std::size_t>(h)]; }
  /// next outgoing half-edge around the source of h
  int rotate(int h) const { return op(nx(nx(h))); }
  bool alive_he(int h) const { return face[static_cast<std::size_t>(h)] >= 0; }

  /// @return false if the input is not a closed, consistently oriented manifold
  bool build(const MeshData<double>& m) {
    const std::size_t nv = m.vertex_count(), nf = m.face_count();
    pos.resize(nv);
    for (std::size_t v = 0; v < nv; ++v) pos[v] = m.V.row(static_cast<Eigen::Index>(v)).transpose();
    const std::size_t nh = 3 * nf;
    to.assign(nh, -1);
    next.assign(nh, -1);
    opp.assign(nh, -1);
    face.assign(nh, -1);
    fhe.assign(nf, -1);
    vout.assign(nv, -1);
    for (std::size_t f = 0; f < nf; ++f) {
      for (int k = 0; k < 3; ++k) {
        const std::size_t h = 3 * f + static_cast<std::size_t>(k);
        const int a = m.F(static_cast<Eigen::Index>(f), k), b = m.F(static_cast<Eigen::Index>(f), (k + 1) % 3);
        if (a < 0 || b < 0 || static_cast<std::size_t>(a) >= nv || static_cast<std::size_t>(b) >= nv || a == b)
          return false;
        to[h] = b;
        next[h] = static_cast<int>(3 * f + static_cast<std::size_t>((k + 1) % 3));
        face[h] = static_cast<int>(f);
        vout[static_cast<std::size_t>(a)] = static_cast<int>(h);
      }
      fhe[f] = static_cast<int>(3 * f);
    }
    // outgoing half-edges per vertex (CSR), then the opposite of a->b is the b->a among b's
    std::vector<int> start(nv + 1, 0), items(nh);
    for (std::size_t h = 0; h < nh; ++h) ++start[static_cast<std::size_t>(to[h - h % 3 + (h % 3 + 2) % 3]) + 1];
    for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
    {
      std::vector<int> fill(start.begin(), start.end() - 1);
      for (std::size_t h = 0; h < nh; ++h) {
        const int a = to[h - h % 3 + (h % 3 + 2) % 3];  // source of h = target of its predecessor
        items[static_cast<std::size_t>(fill[static_cast<std::size_t>(a)]++)] = static_cast<int>(h);
      }
    }
    for (std::size_t h = 0; h < nh; ++h) {
      const int a = to[h - h % 3 + (h % 3 + 2) % 3], b = to[h];
      int found = -1, count = 0, same = 0;
      for (int k = start[static_cast<std::size_t>(b)]; k < start[static_cast<std::size_t>(b) + 1]; ++k)
        if (to[static_cast<std::size_t>(items[static_cast<std::size_t>(k)])] == a) {
          found = items[static_cast<std::size_t>(k)];
          ++count;
        }
      for (int k = start[static_cast<std::size_t>(a)]; k < start[static_cast<std::size_t>(a) + 1]; ++k)
        if (to[static_cast<std::size_t>(items[static_cast<std::size_t>(k)])] == b) ++same;
      if (count != 1 || same != 1) return false;  // boundary, non-manifold or inconsistent edge
      opp[h] = found;
    }
    for (std::size_t v = 0; v < nv; ++v) {
      if (vout[v] < 0) return false;  // unused vertex
      // a single fan: the rotation around v meets all its outgoing half-edges
      int n = 0;
      for_each_neighbour(static_cast<int>(v), [&](int) { ++n; });
      if (n != start[v + 1] - start[v]) return false;
    }
    return true;
  }
  int valence(int v) const {
    int n = 0;
    for_each_neighbour(v, [&](int) { ++n; });
    return n;
  }

  Eigen::Vector3d face_normal_raw(int f) const {
    const int h = fhe[static_cast<std::size_t>(f)];
    const Eigen::Vector3d& a = pos[static_cast<std::size_t>(tv(nx(nx(h))))];
    const Eigen::Vector3d& b = pos[static_cast<std::size_t>(tv(h))];
    const Eigen::Vector3d& c = pos[static_cast<std::size_t>(tv(nx(h)))];
    return (b - a).cross(c - a);
  }

  Eigen::Vector3d vertex_normal(int v) const {
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    const int h0 = vout[static_cast<std::size_t>(v)];
    int h = h0;
    int guard = 0;
    do {
      n += face_normal_raw(face[static_cast<std::size_t>(h)]);
      h = rotate(h);
    } while (h != h0 && ++guard < 1000);
    const double l = n.norm();
    return l > 0 ? Eigen::Vector3d(n / l) : Eigen::Vector3d::Zero();
  }

  /// @brief Splits the edge of h at p (new vertex index returned).
  int split(int h, const Eigen::Vector3d& p) {
    const int h1 = nx(h), h2 = nx(h1);
    const int o = op(h), o1 = nx(o), o2 = nx(o1);
    const int a = tv(h2), b = tv(h), c = tv(h1), d = tv(o1);
    (void)a;
    const int f0 = face[static_cast<std::size_t>(h)], f1 = face[static_cast<std::size_t>(o)];
    const int m = static_cast<int>(pos.size());
    pos.push_back(p);
    vout.push_back(-1);
    const int f2 = static_cast<int>(fhe.size()), f3 = f2 + 1;
    fhe.push_back(-1);
    fhe.push_back(-1);
    const int base = static_cast<int>(to.size());
    const int x0 = base, x1 = base + 1, y0 = base + 2, z0 = base + 3, z1 = base + 4, w0 = base + 5;
    for (int i = 0; i < 6; ++i) {
      to.push_back(-1);
      next.push_back(-1);
      opp.push_back(-1);
      face.push_back(-1);
    }
    auto set = [&](int e, int t, int nxt, int f) {
      to[static_cast<std::size_t>(e)] = t;
      next[static_cast<std::size_t>(e)] = nxt;
      face[static_cast<std::size_t>(e)] = f;
    };
    auto pair = [&](int e1, int e2) {
      opp[static_cast<std::size_t>(e1)] = e2;
      opp[static_cast<std::size_t>(e2)] = e1;
    };
    // f0: a->m (h), m->c (x0), c->a (h2)
    set(h, m, x0, f0);
    set(x0, c, h2, f0);
    next[static_cast<std::size_t>(h2)] = h;
    // f2: m->b (y0), b->c (h1), c->m (x1)
    set(y0, b, h1, f2);
    next[static_cast<std::size_t>(h1)] = x1;
    face[static_cast<std::size_t>(h1)] = f2;
    set(x1, m, y0, f2);
    // f1: b->m (o), m->d (z0), d->b (o2)
    set(o, m, z0, f1);
    set(z0, d, o2, f1);
    next[static_cast<std::size_t>(o2)] = o;
    // f3: m->a (w0), a->d (o1), d->m (z1)
    set(w0, tv(h2), o1, f3);
    next[static_cast<std::size_t>(o1)] = z1;
    face[static_cast<std::size_t>(o1)] = f3;
    set(z1, m, w0, f3);
    pair(h, w0);
    pair(o, y0);
    pair(x0, x1);
    pair(z0, z1);
    fhe[static_cast<std::size_t>(f0)] = h;
    fhe[static_cast<std::size_t>(f1)] = o;
    fhe[static_cast<std::size_t>(f2)] = y0;
    fhe[static_cast<std::size_t>(f3)] = w0;
    vout[static_cast<std::size_t>(m)] = y0;
    // b's outgoing o (b->a) is now b->m: still outgoing from b; a's h (a->m) too
    return m;
  }

  /// @brief Link condition for collapsing the edge of h: the one-rings of its ends share exactly
  /// the two opposite vertices, and no vertex drops below valence 3.
  bool can_collapse_topologically(int h) {
    const int v0 = from(h), v1 = tv(h);
    const int c = tv(nx(h)), d = tv(nx(op(h)));
    if (c == d) return false;
    if (mark_.size() < pos.size()) mark_.resize(pos.size(), 0);
    ++stamp_;
    int n0 = 0, n1 = 0, common = 0;
    for_each_neighbour(v0, [&](int x) {
      mark_[static_cast<std::size_t>(x)] = stamp_;
      ++n0;
    });
    bool others = false;
    for_each_neighbour(v1, [&](int x) {
      ++n1;
      if (mark_[static_cast<std::size_t>(x)] == stamp_) {
        ++common;
        if (x != c && x != d) others = true;
      }
    });
    if (others || common != 2) return false;
    // (c and d keep valence >= 3: a valence-3 c would give a third common neighbour, except on a
    // tetrahedron, which is never collapsed)
    if (n0 + n1 - 4 < 3 || n0 + n1 == 6) return false;
    return true;
  }

  template <class Fn>
  void for_each_neighbour(int v, Fn&& fn) const {
    const int h0 = vout[static_cast<std::size_t>(v)];
    int h = h0;
    int guard = 0;
    do {
      fn(tv(h));
      h = rotate(h);
    } while (h != h0 && ++guard < 1000);
  }

  std::vector<int> mark_;
  int stamp_ = 0;

  /// @brief Collapses h: removes from(h), moves to(h) to p.
  void collapse(int h, const Eigen::Vector3d& p) {
    const int v0 = from(h), v1 = tv(h);
    const int hn = nx(h), hp = nx(hn);
    const int o = op(h), on = nx(o), opv = nx(on);
    const int c = tv(hn), d = tv(on);
    // redirect half-edges pointing at v0
    {
      const int g0 = vout[static_cast<std::size_t>(v0)];
      int g = g0;
      int guard = 0;
      do {
        to[static_cast<std::size_t>(op(g))] = v1;
        g = rotate(g);
      } while (g != g0 && ++guard < 1000);
    }
    const int a = op(hn), b = op(hp);
    opp[static_cast<std::size_t>(a)] = b;
    opp[static_cast<std::size_t>(b)] = a;
    const int a2 = op(on), b2 = op(opv);
    opp[static_cast<std::size_t>(a2)] = b2;
    opp[static_cast<std::size_t>(b2)] = a2;
    vout[static_cast<std::size_t>(v1)] = b;
    vout[static_cast<std::size_t>(c)] = a;
    vout[static_cast<std::size_t>(d)] = a2;
    fhe[static_cast<std::size_t>(face[static_cast<std::size_t>(h)])] = -1;
    fhe[static_cast<std::size_t>(face[static_cast<std::size_t>(o)])] = -1;
    for (int e : {h, hn, hp, o, on, opv}) {
      face[static_cast<std::size_t>(e)] = -1;
      to[static_cast<std::size_t>(e)] = -1;
    }
    vout[static_cast<std::size_t>(v0)] = -1;
    pos[static_cast<std::size_t>(v1)] = p;
  }

  /// @brief Flips the edge of h (caller checks conditions).
  void flip(int h) {
    const int h1 = nx(h), h2 = nx(h1);
    const int o = op(h), o1 = nx(o), o2 = nx(o1);
    const int a = tv(h2), b = tv(h), c = tv(h1), d = tv(o1);
    const int f0 = face[static_cast<std::size_t>(h)], f1 = face[static_cast<std::size_t>(o)];
    // f0 = (c, a, d): h2 (c->a), o1 (a->d), h (d->c); f1 = (d, b, c): o2 (d->b), h1 (b->c), o (c->d)
    to[static_cast<std::size_t>(h)] = c;
    to[static_cast<std::size_t>(o)] = d;
    next[static_cast<std::size_t>(h2)] = o1;
    next[static_cast<std::size_t>(o1)] = h;
    next[static_cast<std::size_t>(h)] = h2;
    next[static_cast<std::size_t>(o2)] = h1;
    next[static_cast<std::size_t>(h1)] = o;
    next[static_cast<std::size_t>(o)] = o2;
    face[static_cast<std::size_t>(h2)] = face[static_cast<std::size_t>(o1)] = face[static_cast<std::size_t>(h)] = f0;
    face[static_cast<std::size_t>(o2)] = face[static_cast<std::size_t>(h1)] = face[static_cast<std::size_t>(o)] = f1;
    fhe[static_cast<std::size_t>(f0)] = h;
    fhe[static_cast<std::size_t>(f1)] = o;
    if (vout[static_cast<std::size_t>(a)] == h) vout[static_cast<std::size_t>(a)] = o1;
    if (vout[static_cast<std::size_t>(b)] == o) vout[static_cast<std::size_t>(b)] = h1;
  }

  /// @brief Compacts into a MeshData (deleted elements removed, order kept).
  /// @param remap_out if not null, receives old vertex index -> new index (-1 if deleted)
  MeshData<double> extract(std::vector<int>* remap_out = nullptr) const {
    std::vector<int> remap(pos.size(), -1);
    int nv = 0;
    for (std::size_t v = 0; v < pos.size(); ++v)
      if (vout[v] >= 0) remap[v] = nv++;
    int nf = 0;
    for (int f : fhe) nf += f >= 0 ? 1 : 0;
    MeshData<double> m;
    m.V.resize(nv, 3);
    m.F.resize(nf, 3);
    for (std::size_t v = 0; v < pos.size(); ++v)
      if (remap[v] >= 0) m.V.row(remap[v]) = pos[v].transpose();
    int k = 0;
    for (std::size_t f = 0; f < fhe.size(); ++f) {
      const int h = fhe[f];
      if (h < 0) continue;
      m.F(k, 0) = remap[static_cast<std::size_t>(tv(nx(nx(h))))];
      m.F(k, 1) = remap[static_cast<std::size_t>(tv(h))];
      m.F(k, 2) = remap[static_cast<std::size_t>(tv(nx(h)))];
      ++k;
    }
    if (remap_out) *remap_out = remap;
    return m;
  }
};

/// @brief Options of remesh_onto_implicit.
struct ImplicitRemeshOptions {
  double max_length = 1;        ///< target edge length on flat, thick parts
  double min_length = 0.5;      ///< lower limit of the target length on thin parts
  double feature_factor = 0.6;  ///< target length <= feature_factor * local feature radius
  double flat_radius = 3;       ///< curvature radius from which on max_length is used (chord rule)
  int iterations = 6;
  double relax = 0.5;  ///< tangential relaxation step (0..1)
};

/// @brief Remeshes the closed manifold mesh m (roughly on the zero set of `solid`) into an
/// isotropic mesh on that surface, with edge lengths following the local feature size and
/// curvature.
///
/// Every vertex carries the unit field gradient at its position, and no operation may create a
/// triangle whose normal is more than acos(0.4) away from the mean of its corners' gradients, so
/// the result has no fold-overs. The first iteration only decimates the (dense) input with midpoint
/// collapses (projected by the relaxation that follows).
/// @param normals optional unit field gradients at m's vertices (computed from the solid if empty)
/// @return false if m is not a closed oriented manifold (then `out` is untouched)
inline bool remesh_onto_implicit(const MeshData<double>& m, const ImplicitSolid& solid,
                                 const ImplicitRemeshOptions& opt, MeshData<double>& out,
                                 const std::vector<Eigen::Vector3d>& normals = {}) {
  using V3 = Eigen::Vector3d;
  auto sz = [](int v) { return static_cast<std::size_t>(v); };
  RemeshHalfEdges M;
  if (!M.build(m)) return false;
  const double eps = 1e-3 * opt.min_length;
  const double max_step = opt.max_length;
  const double tiny = 1e-10 * opt.min_length * opt.min_length;
  const double cos_limit = 0.4;

  std::vector<V3> nrm = normals;  // unit field gradient per vertex
  if (nrm.size() != M.pos.size()) {
    nrm.resize(M.pos.size());
    for (std::size_t v = 0; v < M.pos.size(); ++v) nrm[v] = solid.normal(M.pos[v], eps);
  }
  auto face_ok = [&](const V3& x, const V3& y, const V3& z, const V3& nx, const V3& ny, const V3& nz) {
    const V3 f = (y - x).cross(z - x);
    const double lf = f.norm();
    if (!(lf > tiny)) return false;
    const V3 s = nx + ny + nz;
    const double ls = s.norm();
    return ls > 0 && f.dot(s) > cos_limit * lf * ls;
  };

  auto target_at = [&](const V3& p) {
    const double r = solid.feature_radius(p, opt.max_length / opt.feature_factor);
    return std::min(opt.max_length, std::max(opt.min_length, opt.feature_factor * r));
  };
  std::vector<double> target(M.pos.size());
  // per-vertex target: the feature rule, and the chord rule L = sqrt(8 r tol) on the largest
  // normal curvature 1/r estimated from the one-ring (kappa_ij = 2 |n_i . (p_j - p_i)| / |p_j - p_i|^2)
  const double tol = opt.max_length * opt.max_length / (8 * opt.flat_radius);
  auto refresh_targets = [&]() {
    target.resize(M.pos.size());
    for (std::size_t v = 0; v < M.pos.size(); ++v) {
      if (M.vout[v] < 0) continue;
      double t = target_at(M.pos[v]);
      const V3& n = nrm[v];
      double kappa = 0;
      M.for_each_neighbour(static_cast<int>(v), [&](int x) {
        const V3 e = M.pos[sz(x)] - M.pos[v];
        const double l2 = e.squaredNorm();
        if (l2 > 0) kappa = std::max(kappa, 2 * std::abs(n.dot(e)) / l2);
      });
      if (kappa > 0) t = std::min(t, std::max(opt.min_length, std::sqrt(8 * tol / kappa)));
      target[v] = t;
    }
  };
  auto edge_target = [&](int a, int b) { return 0.5 * (target[sz(a)] + target[sz(b)]); };
  auto len = [&](int h) { return (M.pos[sz(M.tv(h))] - M.pos[sz(M.from(h))]).norm(); };

  refresh_targets();
  for (int iter = 0; iter < opt.iterations; ++iter) {
    // 1. split edges longer than 4/3 of the target (longest first)
    if (iter > 0) {
      std::vector<std::pair<double, int>> cand;
      for (std::size_t hh = 0; hh < M.to.size(); ++hh) {
        const int h = static_cast<int>(hh);
        if (!M.alive_he(h) || M.op(h) < h) continue;
        const double r = len(h) / edge_target(M.from(h), M.tv(h));
        if (r > 4.0 / 3.0) cand.push_back({-r, h});
      }
      std::sort(cand.begin(), cand.end());
      for (const auto& c : cand) {
        const int h = c.second;
        const int a = M.from(h), b = M.tv(h), cc = M.tv(M.nx(h)), d = M.tv(M.nx(M.op(h)));
        const V3 &pa = M.pos[sz(a)], &pb = M.pos[sz(b)], &pc = M.pos[sz(cc)], &pd = M.pos[sz(d)];
        const V3 &na = nrm[sz(a)], &nb = nrm[sz(b)], &nc = nrm[sz(cc)], &nd = nrm[sz(d)];
        const V3 mid = 0.5 * (pa + pb);
        V3 n;
        V3 p = solid.project(mid, eps, 0.5 * len(h), 2, &n);
        auto all_ok = [&](const V3& q, const V3& nq) {
          return face_ok(pa, q, pc, na, nq, nc) && face_ok(q, pb, pc, nq, nb, nc) && face_ok(pb, q, pd, nb, nq, nd) &&
                 face_ok(q, pa, pd, nq, na, nd);
        };
        if (!all_ok(p, n)) {
          p = mid;  // the planar split changes nothing geometrically
          n = (na + nb).normalized();
          if (!all_ok(p, n)) continue;
        }
        M.split(h, p);
        nrm.push_back(n);
        target.push_back(std::min(target_at(p), std::min(target[sz(a)], target[sz(b)])));
      }
    }
    // 2. collapse edges shorter than 4/5 of the target, shortest first (sorted passes; the first
    //    iteration repeats them while they still remove many vertices)
    for (int pass = 0; pass < (iter == 0 ? 6 : 1); ++pass) {
      std::vector<std::pair<double, int>> cand;
      for (std::size_t hh = 0; hh < M.to.size(); ++hh) {
        const int h = static_cast<int>(hh);
        if (!M.alive_he(h) || M.op(h) < h) continue;
        const double r = len(h) / edge_target(M.from(h), M.tv(h));
        if (r < 0.8) cand.push_back({r, h});
      }
      std::sort(cand.begin(), cand.end());
      std::size_t done = 0;
      for (const auto& c : cand) {
        const int h = c.second;
        if (!M.alive_he(h)) continue;
        const int a = M.from(h), b = M.tv(h);
        const double t = edge_target(a, b);
        if (!(len(h) < 0.8 * t)) continue;
        if (!M.can_collapse_topologically(h)) continue;
        const V3 mid = 0.5 * (M.pos[sz(a)] + M.pos[sz(b)]);
        // (the first iteration only decimates the dense input: its midpoints are projected later)
        V3 n = (nrm[sz(a)] + nrm[sz(b)]).normalized();
        const V3 p = iter > 0 ? solid.project(mid, eps, len(h), 2, &n) : mid;
        // every face around a and b except the two that vanish, with its corner a or b moved to p
        const int fa = M.face[sz(h)], fb = M.face[sz(M.op(h))];
        bool ok = true;
        for (int v : {a, b}) {
          const int g0 = M.vout[sz(v)];
          int g = g0;
          int guard = 0;
          do {
            const int f = M.face[sz(g)];
            if (f != fa && f != fb) {
              const int x = M.tv(g), y = M.tv(M.nx(g));
              const V3 &px = M.pos[sz(x)], &py = M.pos[sz(y)];
              if ((px - p).norm() > 4.0 / 3.0 * t)
                ok = false;
              else
                ok = face_ok(p, px, py, n, nrm[sz(x)], nrm[sz(y)]);
            }
            if (!ok) break;
            g = M.rotate(g);
          } while (g != g0 && ++guard < 1000);
          if (!ok) break;
        }
        if (!ok) continue;
        M.collapse(h, p);
        nrm[sz(b)] = n;
        target[sz(b)] = std::min(target_at(p), std::min(target[sz(a)], target[sz(b)]));
        ++done;
      }
      if (done < cand.size() / 8) break;
    }
    if (iter == 0) {
      // drop the many deleted elements of the decimation (compact arrays, same order)
      std::vector<int> remap;
      const MeshData<double> tmp = M.extract(&remap);
      std::vector<V3> n2(tmp.vertex_count());
      std::vector<double> t2(tmp.vertex_count());
      for (std::size_t v = 0; v < remap.size(); ++v)
        if (remap[v] >= 0) {
          n2[sz(remap[v])] = nrm[v];
          t2[sz(remap[v])] = target[v];
        }
      if (!M.build(tmp)) return false;
      nrm = std::move(n2);
      target = std::move(t2);
    }
    // 3. flips towards valence 6
    {
      std::vector<int> val(M.pos.size(), 0);
      for (std::size_t h = 0; h < M.to.size(); ++h)
        if (M.alive_he(static_cast<int>(h))) ++val[sz(M.tv(static_cast<int>(h)))];
      for (std::size_t hh = 0; hh < M.to.size(); ++hh) {
        const int h = static_cast<int>(hh);
        if (!M.alive_he(h) || M.op(h) < h) continue;
        const int a = M.from(h), b = M.tv(h), c = M.tv(M.nx(h)), d = M.tv(M.nx(M.op(h)));
        if (c == d) continue;
        const int va = val[sz(a)], vb = val[sz(b)], vc = val[sz(c)], vd = val[sz(d)];
        if (va <= 3 || vb <= 3) continue;
        const int before = (va - 6) * (va - 6) + (vb - 6) * (vb - 6) + (vc - 6) * (vc - 6) + (vd - 6) * (vd - 6);
        const int after = (va - 7) * (va - 7) + (vb - 7) * (vb - 7) + (vc - 5) * (vc - 5) + (vd - 5) * (vd - 5);
        if (after >= before) continue;
        bool exists = false;  // the new edge c-d must not exist
        M.for_each_neighbour(c, [&](int nb) { exists = exists || nb == d; });
        if (exists) continue;
        const V3 &pa = M.pos[sz(a)], &pb = M.pos[sz(b)], &pc = M.pos[sz(c)], &pd = M.pos[sz(d)];
        // nearly planar pair only (keeps the shape), and valid new triangles (c, a, d), (d, b, c)
        const V3 n_old0 = (pb - pa).cross(pc - pa), n_old1 = (pa - pb).cross(pd - pb);
        if (n_old0.dot(n_old1) < 0.7 * n_old0.norm() * n_old1.norm()) continue;
        if (!face_ok(pc, pa, pd, nrm[sz(c)], nrm[sz(a)], nrm[sz(d)]) ||
            !face_ok(pd, pb, pc, nrm[sz(d)], nrm[sz(b)], nrm[sz(c)]))
          continue;
        M.flip(h);
        --val[sz(a)];
        --val[sz(b)];
        ++val[sz(c)];
        ++val[sz(d)];
      }
    }
    // 3b. flip the edge opposite a very obtuse angle (caps), whatever the valences
    for (std::size_t hh = 0; hh < M.to.size(); ++hh) {
      const int h = static_cast<int>(hh);
      if (!M.alive_he(h) || M.op(h) < h) continue;
      const int a = M.from(h), b = M.tv(h), c = M.tv(M.nx(h)), d = M.tv(M.nx(M.op(h)));
      if (c == d) continue;
      const V3 &pa = M.pos[sz(a)], &pb = M.pos[sz(b)], &pc = M.pos[sz(c)], &pd = M.pos[sz(d)];
      auto angle_cos = [](const V3& apex, const V3& x, const V3& y) {
        const V3 u = x - apex, w = y - apex;
        const double l = u.norm() * w.norm();
        return l > 0 ? u.dot(w) / l : 1.0;
      };
      const double cos_obtuse = -0.77;  // 140 degrees
      if (!(angle_cos(pc, pa, pb) < cos_obtuse || angle_cos(pd, pa, pb) < cos_obtuse)) continue;
      if (M.valence(a) <= 3 || M.valence(b) <= 3) continue;
      bool exists = false;
      M.for_each_neighbour(c, [&](int nb) { exists = exists || nb == d; });
      if (exists) continue;
      if (!face_ok(pc, pa, pd, nrm[sz(c)], nrm[sz(a)], nrm[sz(d)]) ||
          !face_ok(pd, pb, pc, nrm[sz(d)], nrm[sz(b)], nrm[sz(c)]))
        continue;
      M.flip(h);
    }
    // 4. tangential relaxation towards the one-ring centroid, then projection (a move is kept
    //    only if every face around the vertex stays valid)
    {
      std::vector<V3> np(M.pos.size());
      for (std::size_t v = 0; v < M.pos.size(); ++v) {
        if (M.vout[v] < 0) continue;
        V3 c = V3::Zero();
        double k = 0;
        M.for_each_neighbour(static_cast<int>(v), [&](int x) {
          c += M.pos[sz(x)];
          k += 1;
        });
        c /= k;
        const V3& n = nrm[v];
        V3 u = c - M.pos[v];
        u -= n * n.dot(u);
        np[v] = M.pos[v] + opt.relax * u;
      }
      for (std::size_t v = 0; v < M.pos.size(); ++v) {
        if (M.vout[v] < 0) continue;
        V3 n;
        const V3 q = solid.project(np[v], eps, max_step, 2, &n);
        bool ok = true;
        const int g0 = M.vout[v];
        int g = g0;
        int guard = 0;
        do {
          const int x = M.tv(g), y = M.tv(M.nx(g));
          ok = face_ok(q, M.pos[sz(x)], M.pos[sz(y)], n, nrm[sz(x)], nrm[sz(y)]);
          g = M.rotate(g);
        } while (ok && g != g0 && ++guard < 1000);
        if (ok) {
          M.pos[v] = q;
          nrm[v] = n;
        }
      }
      refresh_targets();
    }
  }
  out = M.extract();
  return true;
}

}  // namespace chibi::detail
