#pragma once
/// @file weights/detail/heat.hpp
/// @brief Not API: the heat-weights core of weights/heat.hpp (Baran and Popovic 2007), in double precision.

#include "chibi/geometry/aabb.hpp"
#include "chibi/geometry/parallel.hpp"
#include "chibi/geometry/segment.hpp"
#include "chibi/geometry/union_find.hpp"
#include "chibi/error.hpp"
#include "chibi/mesh/laplacian.hpp"
#include "chibi/mesh/traits.hpp"
#include "chibi/skeleton/skeleton.hpp"
#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "chibi/weights/bone_weights.hpp"

namespace chibi::detail {

/// Distances of one vertex to every bone, and the extraction of bones in increasing distance.
struct BoneDistances {
  std::vector<double> d2;
  std::vector<Vec3<double>> proj;
  std::vector<char> used;
};

/// The nearest bones of vertex i, visible ones only if `tree` is given. Fills `ties` with the
/// nearest bones within the tolerance; returns the squared distance, or -1 if none qualifies.
inline double nearest_bones(const Positions<double>& V, int i, const std::vector<Vec3<double>>& A,
                            const std::vector<Vec3<double>>& B, const geometry::TriangleTree<double>* tree,
                            double shrink, double tol2, bool search_farther, BoneDistances& work,
                            std::vector<int>& ties) {
  const std::size_t nb = A.size();
  work.d2.resize(nb);
  work.proj.resize(nb);
  work.used.assign(nb, 0);
  const Vec3<double> v = V.row(i).transpose();
  for (std::size_t j = 0; j < nb; ++j) {
    const auto s = geometry::closest_point_on_segment(v, A[j], B[j]);
    work.d2[j] = s.squared_distance;
    work.proj[j] = s.point;
  }
  ties.clear();
  double best = -1, nearest = 0;
  const auto skip = [i](int, const int* f) { return f[0] == i || f[1] == i || f[2] == i; };
  for (std::size_t n = 0; n < nb; ++n) {
    std::size_t j = nb;
    for (std::size_t k = 0; k < nb; ++k)
      if (!work.used[k] && (j == nb || work.d2[k] < work.d2[j])) j = k;
    work.used[j] = 1;
    if (best >= 0 && work.d2[j] > best * tol2) break;
    if (!search_farther && n > 0 && work.d2[j] > nearest * tol2) break;
    if (n == 0) nearest = work.d2[j];
    bool visible = true;
    if (tree) {
      const Vec3<double> start = v + shrink * (work.proj[j] - v);
      visible = !tree->segment_hits(start, work.proj[j], skip);
    }
    if (!visible) continue;
    if (best < 0) best = work.d2[j];
    ties.push_back(static_cast<int>(j));
  }
  return best;
}

/// The core, in double precision, on validated input.
inline BoneWeights<double> heat_weights_core(const Positions<double>& V, const Triangles& F,
                                             const std::vector<Vec3<double>>& A, const std::vector<Vec3<double>>& B,
                                             const HeatWeightsOptions<double>& opt) {
  using Clock = std::chrono::steady_clock;
  const auto t_begin = Clock::now();
  const char* fn = "heat_weights";
  const int n = static_cast<int>(V.rows());
  const int nf = static_cast<int>(F.rows());
  const int nb = static_cast<int>(A.size());
  const int threads = thread_count(opt.threads);
  BoneWeights<double> out;
  auto& st = out.stats;

  // Bounding-box diagonal: scale of the distance and mass floors.
  Vec3<double> lo = V.colwise().minCoeff().transpose(), hi = V.colwise().maxCoeff().transpose();
  for (int j = 0; j < nb; ++j) {
    lo = lo.cwiseMin(A[static_cast<std::size_t>(j)]).cwiseMin(B[static_cast<std::size_t>(j)]);
    hi = hi.cwiseMax(A[static_cast<std::size_t>(j)]).cwiseMax(B[static_cast<std::size_t>(j)]);
  }
  const double diag = (hi - lo).norm();
  const double dmin2 = diag > 0 ? (1e-6 * diag) * (1e-6 * diag) : 1e-300;
  const double tol2 = (1 + opt.tie_tolerance) * (1 + opt.tie_tolerance);
  const auto set_source = [&](Eigen::MatrixXd& R, Eigen::VectorXd& H, int i, double d2, const std::vector<int>& ties) {
    H(i) = opt.heat_constant / std::max(d2, dmin2);
    for (int j : ties) R(i, j) = 1.0 / static_cast<double>(ties.size());
  };

  // --- assemble -L (lower triangle, compressed columns built directly), the mixed areas M and
  //     the connected components: none of it depends on the bones
  auto t0 = Clock::now();
  Eigen::VectorXd M = Eigen::VectorXd::Zero(n);
  Eigen::SparseMatrix<double> Amat(n, n);
  geometry::UnionFind ds(static_cast<std::size_t>(n));
  std::vector<char> in_face(static_cast<std::size_t>(n), 0);
  {
    Eigen::VectorXd D = Eigen::VectorXd::Zero(n);  // diagonal of -L
    std::vector<int> start(static_cast<std::size_t>(n) + 1, 0);
    std::vector<int> erow(3 * static_cast<std::size_t>(nf)), ecol(3 * static_cast<std::size_t>(nf));
    std::vector<double> eval(3 * static_cast<std::size_t>(nf));
    std::size_t ne = 0;
    for (int f = 0; f < nf; ++f) {
      const int idx[3] = {F(f, 0), F(f, 1), F(f, 2)};
      for (int k = 0; k < 3; ++k) in_face[static_cast<std::size_t>(idx[k])] = 1;
      ds.unite(idx[0], idx[1]);
      ds.unite(idx[0], idx[2]);
      if (idx[0] == idx[1] || idx[1] == idx[2] || idx[2] == idx[0]) continue;
      const Vec3<double> p0 = V.row(idx[0]).transpose(), p1 = V.row(idx[1]).transpose(), p2 = V.row(idx[2]).transpose();
      double c[3], a[3] = {0, 0, 0};
      face_half_cotangents(p0, p1, p2, c);
      face_mixed_areas(p0, p1, p2, a);
      for (int k = 0; k < 3; ++k) {
        M(idx[k]) += a[k];
        const int u = idx[(k + 1) % 3], v = idx[(k + 2) % 3];
        D(u) += c[k];
        D(v) += c[k];
        erow[ne] = std::max(u, v);
        ecol[ne] = std::min(u, v);
        eval[ne] = -c[k];
        ++start[static_cast<std::size_t>(ecol[ne]) + 1];
        ++ne;
      }
    }
    for (int j = 0; j < n; ++j) start[static_cast<std::size_t>(j) + 1] += start[static_cast<std::size_t>(j)];
    // bucket the entries by column, then per column: the diagonal first, then the rows > j
    // ascending with duplicates (an edge of two faces) summed
    std::vector<std::pair<int, double>> bucket(ne);
    {
      std::vector<int> fill(start.begin(), start.end() - 1);
      for (std::size_t e = 0; e < ne; ++e)
        bucket[static_cast<std::size_t>(fill[static_cast<std::size_t>(ecol[e])]++)] = {erow[e], eval[e]};
    }
    std::vector<int>().swap(erow);
    std::vector<int>().swap(ecol);
    std::vector<double>().swap(eval);
    Amat.resizeNonZeros(static_cast<Eigen::Index>(ne) + n);  // upper bound; trimmed below
    int* outer = Amat.outerIndexPtr();
    int* inner = Amat.innerIndexPtr();
    double* value = Amat.valuePtr();
    int nz = 0;
    for (int j = 0; j < n; ++j) {
      outer[j] = nz;
      inner[nz] = j;
      value[nz] = D(j);
      ++nz;
      const auto b0 = bucket.begin() + start[static_cast<std::size_t>(j)];
      const auto b1 = bucket.begin() + start[static_cast<std::size_t>(j) + 1];
      std::sort(b0, b1,
                [](const std::pair<int, double>& x, const std::pair<int, double>& y) { return x.first < y.first; });
      for (auto it = b0; it != b1; ++it) {
        if (inner[nz - 1] == it->first) {
          value[nz - 1] += it->second;
        } else {
          inner[nz] = it->first;
          value[nz] = it->second;
          ++nz;
        }
      }
    }
    outer[n] = nz;
    Amat.data().resize(nz);
  }
  {
    const double mean = M.sum() / n;
    const double floor = 1e-8 * (mean > 0 ? mean : (diag > 0 ? diag * diag : 1.0));
    for (int i = 0; i < n; ++i) M(i) = std::max(M(i), floor);
  }
  st.timings_ms["assemble"] = elapsed_ms(t0);

  // --- fill-reducing ordering and symbolic factorization (the pattern only). (Running it on a
  //     thread of its own during the visibility tests was measured: no gain on 2 cores.)
  t0 = Clock::now();
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> solver;
  solver.analyzePattern(Amat);
  st.timings_ms["analyze"] = elapsed_ms(t0);

  // --- visibility: nearest visible bone(s) of every vertex -> H (without the mass) and p in R
  t0 = Clock::now();
  geometry::TriangleTree<double> tree;
  const geometry::TriangleTree<double>* tree_ptr = opt.visibility ? &tree : nullptr;
  if (opt.visibility) tree.build(V, F);
  Eigen::VectorXd H = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(n, nb);  // p now, M H p later
  geometry::parallel_chunks(
      n, (n + 127) / 128,
      [&](int, std::ptrdiff_t begin, std::ptrdiff_t end) {
        BoneDistances work;
        std::vector<int> ties;
        for (int i = static_cast<int>(begin); i < end; ++i) {
          const double d2 =
              nearest_bones(V, i, A, B, tree_ptr, opt.visibility_shrink, tol2, opt.search_farther, work, ties);
          if (d2 >= 0) set_source(R, H, i, d2, ties);
        }
      },
      0, threads);
  st.vertices_without_visible_bone = static_cast<int>((H.array() == 0).count());
  st.timings_ms["visibility"] = elapsed_ms(t0);

  // --- components that see no bone, then the heat terms M H on the diagonal and in R
  t0 = Clock::now();
  std::vector<int> comp(static_cast<std::size_t>(n));
  std::vector<int> comp_size, comp_first;
  std::vector<char> comp_anchored;
  {
    std::vector<int> id(static_cast<std::size_t>(n), -1);
    for (int i = 0; i < n; ++i) {
      const int r = ds.find(i);
      if (id[static_cast<std::size_t>(r)] < 0) {
        id[static_cast<std::size_t>(r)] = static_cast<int>(comp_size.size());
        comp_size.push_back(0);
        comp_first.push_back(i);
        comp_anchored.push_back(0);
      }
      const int c = id[static_cast<std::size_t>(r)];
      comp[static_cast<std::size_t>(i)] = c;
      ++comp_size[static_cast<std::size_t>(c)];
      if (H(i) > 0) comp_anchored[static_cast<std::size_t>(c)] = 1;
    }
  }
  st.components = static_cast<int>(comp_size.size());
  {
    const int isolated = static_cast<int>(std::count(in_face.begin(), in_face.end(), char(0)));
    if (isolated > 0) {
      int first = 0;
      while (in_face[static_cast<std::size_t>(first)]) ++first;
      out.warnings.push_back(
          cat(fn, ": ", isolated, " vertices (first ", first, ") are in no triangle; each takes its nearest bone"));
    }
  }
  // A component that sees no bone would leave the system singular (and Eigen's simplicial
  // Cholesky does not reliably say so): its vertices take the nearest bone ignoring visibility.
  {
    std::vector<int> bad;
    for (std::size_t c = 0; c < comp_size.size(); ++c)
      if (!comp_anchored[c]) bad.push_back(static_cast<int>(c));
    st.fallback_components = static_cast<int>(bad.size());
    if (!bad.empty()) {
      BoneDistances work;
      std::vector<int> ties;
      for (int i = 0; i < n; ++i) {
        if (comp_anchored[static_cast<std::size_t>(comp[static_cast<std::size_t>(i)])]) continue;
        const double d2 = nearest_bones(V, i, A, B, nullptr, 0, tol2, true, work, ties);
        R.row(i).setZero();
        set_source(R, H, i, d2, ties);
      }
      const std::size_t shown = std::min<std::size_t>(bad.size(), 10);
      for (std::size_t k = 0; k < shown; ++k) {
        const auto c = static_cast<std::size_t>(bad[k]);
        out.warnings.push_back(cat(fn, ": connected component ", c, " of ", comp_size.size(), " (", comp_size[c],
                                   " vertices, first vertex ", comp_first[c],
                                   ") sees no bone; its vertices take the nearest bone ignoring visibility"));
      }
      if (bad.size() > shown)
        out.warnings.push_back(cat(fn, ": ", bad.size() - shown, " more components see no bone (same fallback)"));
    }
  }
  {
    double* value = Amat.valuePtr();
    const int* outer = Amat.outerIndexPtr();
    for (int i = 0; i < n; ++i) {
      const double mh = M(i) * H(i);
      value[outer[i]] += mh;  // the diagonal is the first entry of its column
      if (mh != 0) R.row(i) *= mh;
    }
  }
  st.timings_ms["assemble"] += elapsed_ms(t0);

  // --- numeric factorization
  t0 = Clock::now();
  solver.factorize(Amat);
  if (solver.info() != Eigen::Success)
    fail(ErrorCode::solver_failure, fn, "factorization of the ", n, " by ", n, " heat matrix failed (",
         solver.info() == Eigen::NumericalIssue ? "numerical issue" : "invalid input", ")");
  st.timings_ms["factorize"] = elapsed_ms(t0);

  // --- solve all bones at once (columns split between threads: each column is independent)
  t0 = Clock::now();
  Eigen::MatrixXd W(n, nb);
  {
    const int groups = std::min(threads, nb);
    const int per = (nb + groups - 1) / groups;
    geometry::parallel_chunks(
        nb, (nb + per - 1) / per,
        [&](int, std::ptrdiff_t b0, std::ptrdiff_t b1) {
          W.middleCols(b0, b1 - b0) = solver.solve(R.middleCols(b0, b1 - b0));
        },
        0, threads);
  }
  if (!W.allFinite())
    fail(ErrorCode::solver_failure, fn, "solving the heat system for ", nb, " bones produced non-finite values");
  st.timings_ms["solve"] = elapsed_ms(t0);
  Eigen::MatrixXd().swap(R);

  // --- clamp, fall back, normalise
  t0 = Clock::now();
  {
    int bad = 0, first = -1;
    BoneDistances work;
    std::vector<int> ties;
    for (int i = 0; i < n; ++i) {
      double sum = 0;
      for (int j = 0; j < nb; ++j) {
        double& w = W(i, j);
        if (!(w >= opt.min_weight)) w = 0;
        sum += w;
      }
      if (sum > 0) {
        W.row(i) /= sum;
        continue;
      }
      ++bad;
      if (first < 0) first = i;
      // the nearest visible bone(s) if any, else the nearest
      if (nearest_bones(V, i, A, B, tree_ptr, opt.visibility_shrink, tol2, true, work, ties) < 0)
        nearest_bones(V, i, A, B, nullptr, 0, tol2, true, work, ties);
      for (int j : ties) W(i, j) = 1.0 / static_cast<double>(ties.size());
    }
    st.fallback_rows = bad;
    if (bad > 0)
      out.warnings.push_back(cat(fn, ": ", bad, " vertices (first ", first,
                                 ") had no weight left after clamping; each takes its nearest bone"));
  }
  st.timings_ms["finish"] = elapsed_ms(t0);
  out.W = std::move(W);
  st.timings_ms["total"] = elapsed_ms(t_begin);
  return out;
}

template <class Scalar>
void require_valid_options(const HeatWeightsOptions<Scalar>& o, const char* fn) {
  if (!(std::isfinite(o.heat_constant) && o.heat_constant > 0))
    fail(ErrorCode::invalid_argument, fn, "heat_constant must be finite and > 0 (got ", o.heat_constant, ")");
  if (!(o.visibility_shrink >= 0 && o.visibility_shrink < 1))
    fail(ErrorCode::invalid_argument, fn, "visibility_shrink must be in [0, 1) (got ", o.visibility_shrink, ")");
  if (!(std::isfinite(o.tie_tolerance) && o.tie_tolerance >= 0))
    fail(ErrorCode::invalid_argument, fn, "tie_tolerance must be finite and >= 0 (got ", o.tie_tolerance, ")");
  if (!(o.min_weight >= 0 && o.min_weight < 1))
    fail(ErrorCode::invalid_argument, fn, "min_weight must be in [0, 1) (got ", o.min_weight, ")");
  if (o.threads < 0) fail(ErrorCode::invalid_argument, fn, "threads must be >= 0 (got ", o.threads, ")");
}

}  // namespace chibi::detail
