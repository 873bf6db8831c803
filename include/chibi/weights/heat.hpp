#pragma once
/// @file weights/heat.hpp
/// @brief Bone weights by heat equilibrium (Baran & Popovic 2007, "Automatic Rigging and Animation
/// of 3D Characters", Sec. 4), the w_j(v_i) of Shen et al. 2012, Sec. 3.3.1 (used by Eq. 4-12).
///
/// For every bone j, solve (-Delta + H) w_j = H p_j, Delta = M^-1 L the cotangent Laplacian with
/// mixed Voronoi areas (chibi/mesh/laplacian.hpp). Multiplied by M this is the symmetric system
///
///     (-L + M H) w_j = M H p_j,     H_ii = c / d(v_i)^2,
///
/// SPD when every connected component has a vertex with H_ii > 0. d(v_i) is the distance from v_i
/// to the nearest *visible* bone: the segment from v_i to its closest point on the bone does not
/// cross the surface (AABB tree, chibi/detail/aabb.hpp; the triangles incident to v_i are ignored
/// and the segment start is moved slightly toward the bone). p_j(i) = 1 / t if bone j is one of
/// the t nearest visible bones (ties within a relative tie_tolerance), else 0. A vertex that sees
/// no bone has H_ii = 0. One factorization (sparse LDL^T), one solve with a #V by #bones
/// right-hand side; weights below min_weight are set to 0 and every row is normalised to sum 1.
///
/// **Decisions:**
/// - c = 1 against Meyer's area-normalised Laplacian, the paper's rule (a long cylinder of radius
///   r then gives w = 0.5 exp(-sqrt(c) x / r) across a joint; tested). Pinocchio's code weighs H
///   by the sum of the incident triangle areas, about 3 times the mixed area, so its balance
///   corresponds to heat_constant = 3 here (a little more locality).
/// - The nearest *visible* bone is searched beyond a hidden nearest bone (search_farther, the
///   default); Pinocchio's code only tests the nearest bone and gives H_ii = 0 when it is hidden.
///   On elephant.obj and armadillo.obj the two rules differ by at most 0.14 in any weight.
/// - A connected component none of whose vertices sees a bone would make the system singular (and
///   Eigen's simplicial Cholesky does not reliably report that). Such a component is detected
///   before factorizing; its vertices use the nearest bone ignoring visibility, with a warning.
/// - A vertex whose row is all zero after clamping takes its nearest bone, with a warning.
/// - Distances are floored at 1e-6 of the bounding-box diagonal (a vertex on a bone).
/// - Everything is computed in double precision, whatever Scalar is; W is rounded at the end.
/// Threads: the visibility tests and the solve (columns split) run on HeatWeightsOptions::threads
/// std::threads; every vertex and column is computed independently, so W does not depend on it.
/// Measured on armadillo.obj (43k vertices, 16 bones, 2 cores, -O2): about 165 ms with 2 threads
/// (visibility 75, assemble 12, ordering 30 + factorization 28, solve 20), 245 ms with 1.
/// Units: heat_constant is dimensionless; distances and areas are in the mesh's units.

#include "chibi/detail/aabb.hpp"
#include "chibi/detail/segment.hpp"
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

namespace chibi {

/// @brief Parameters of heat_weights.
template <class Scalar>
struct HeatWeightsOptions {
  /// c in H_ii = c / d^2 (> 0). 1 is the paper's; larger values make weights more local.
  Scalar heat_constant = Scalar(1);
  /// Use only bones visible from the vertex (the paper). false: the nearest bone, always.
  bool visibility = true;
  /// When the nearest bone of a vertex is hidden: true looks farther for the nearest bone that is
  /// visible; false gives the vertex no heat source (H_ii = 0), so it gets its weights by
  /// diffusion from its neighbours, as Pinocchio's code does (faster: one visibility test per
  /// vertex instead of up to #bones). Ties with the nearest bone are tested either way.
  bool search_farther = true;
  /// Fraction of the vertex-to-bone segment skipped at the vertex end in the visibility test,
  /// in [0, 1): keeps the segment off the vertex's own one-ring neighbourhood.
  Scalar visibility_shrink = Scalar(1e-3);
  /// Bones whose distance is within this relative tolerance of the nearest share the vertex (>= 0).
  Scalar tie_tolerance = Scalar(1e-6);
  /// Weights below this are set to 0 before normalisation, in [0, 1).
  Scalar min_weight = Scalar(1e-8);
  /// Threads for the visibility tests and the solve (>= 0; 0: the hardware's, at most 8). The
  /// result does not depend on it.
  int threads = 0;
};

/// @brief What heat_weights did, for reports and profiling (milliseconds are wall-clock).
struct HeatWeightsStats {
  int vertices_without_visible_bone = 0;  ///< vertices that saw no bone (before any fallback)
  int components = 0;                     ///< connected components (vertices in no face count as one each)
  int fallback_components = 0;            ///< components that saw no bone (nearest bone used)
  int fallback_rows = 0;                  ///< rows all zero after clamping (nearest bone used)
  double assemble_ms = 0;    ///< cotangents, areas, sparse matrix, components, right-hand sides
  double visibility_ms = 0;  ///< AABB build + nearest visible bone of every vertex
  double analyze_ms = 0;     ///< fill-reducing ordering (AMD) + symbolic factorization
  double factorize_ms = 0;   ///< numeric sparse LDL^T
  double solve_ms = 0;       ///< all #bones right-hand sides at once
  double finish_ms = 0;      ///< clamping, normalisation, fallbacks
  double total_ms = 0;       ///< the whole call (wall clock)
};

/// @brief Bone weights: row i holds the weights of vertex i.
template <class Scalar>
struct BoneWeights {
  /// #V by #bones, column b = skeleton.bones()[b]; every entry in [0, 1], every row sums to 1.
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> W;
  std::vector<std::string> warnings;  ///< fallbacks taken (see the file comment)
  HeatWeightsStats stats;
};

namespace detail {

/// Union-find with path halving.
struct DisjointSets {
  std::vector<int> parent;
  explicit DisjointSets(int n) : parent(static_cast<std::size_t>(n)) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[static_cast<std::size_t>(x)] != x) {
      auto& p = parent[static_cast<std::size_t>(x)];
      p = parent[static_cast<std::size_t>(p)];
      x = p;
    }
    return x;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  }
};

inline double elapsed_ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

/// Distances of one vertex to every bone, and the extraction of bones in increasing distance.
struct BoneDistances {
  std::vector<double> d2;
  std::vector<Vec3<double>> proj;
  std::vector<char> used;
};

/// The nearest bones of vertex i, visible ones only if `tree` is given. Fills `ties` with the
/// nearest bones within the tolerance; returns the squared distance, or -1 if none qualifies.
inline double nearest_bones(const Positions<double>& V, int i, const std::vector<Vec3<double>>& A,
                            const std::vector<Vec3<double>>& B, const TriangleTree<double>* tree,
                            double shrink, double tol2, bool search_farther, BoneDistances& work,
                            std::vector<int>& ties) {
  const std::size_t nb = A.size();
  work.d2.resize(nb);
  work.proj.resize(nb);
  work.used.assign(nb, 0);
  const Vec3<double> v = V.row(i).transpose();
  for (std::size_t j = 0; j < nb; ++j) {
    const auto s = closest_point_on_segment(v, A[j], B[j]);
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

/// Runs fn(begin, end) over [0, n) in chunks of `chunk`, on `threads` threads (the calling one
/// included) taking chunks in turn. Results are deterministic when fn's work per index is
/// independent. Exceptions thrown by fn are rethrown here (the first one).
template <class Fn>
void parallel_chunks(int n, int threads, int chunk, Fn&& fn) {
  const int nchunks = (n + chunk - 1) / chunk;
  threads = std::max(1, std::min(threads, nchunks));
  if (threads == 1) {
    if (n > 0) fn(0, n);
    return;
  }
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&]() {
    try {
      for (int c = next++; c < nchunks; c = next++) fn(c * chunk, std::min(n, (c + 1) * chunk));
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      next = nchunks;
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads - 1));
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

/// Number of threads to use for an option value (0: the hardware's, at most 8).
inline int thread_count(int requested) {
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return static_cast<int>(std::clamp(hw, 1u, 8u));
}

/// The core, in double precision, on validated input.
inline BoneWeights<double> heat_weights_core(const Positions<double>& V, const Triangles& F,
                                             const std::vector<Vec3<double>>& A,
                                             const std::vector<Vec3<double>>& B,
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
  DisjointSets ds(n);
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
      std::sort(b0, b1, [](const std::pair<int, double>& x, const std::pair<int, double>& y) { return x.first < y.first; });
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
  st.assemble_ms = elapsed_ms(t0);

  // --- fill-reducing ordering and symbolic factorization (the pattern only). (Running it on a
  //     thread of its own during the visibility tests was measured: no gain on 2 cores.)
  t0 = Clock::now();
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> solver;
  solver.analyzePattern(Amat);
  st.analyze_ms = elapsed_ms(t0);

  // --- visibility: nearest visible bone(s) of every vertex -> H (without the mass) and p in R
  t0 = Clock::now();
  TriangleTree<double> tree;
  const TriangleTree<double>* tree_ptr = opt.visibility ? &tree : nullptr;
  if (opt.visibility) tree.build(V, F);
  Eigen::VectorXd H = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(n, nb);  // p now, M H p later
  parallel_chunks(n, threads, 128, [&](int begin, int end) {
    BoneDistances work;
    std::vector<int> ties;
    for (int i = begin; i < end; ++i) {
      const double d2 = nearest_bones(V, i, A, B, tree_ptr, opt.visibility_shrink, tol2, opt.search_farther, work, ties);
      if (d2 >= 0) set_source(R, H, i, d2, ties);
    }
  });
  st.vertices_without_visible_bone = static_cast<int>((H.array() == 0).count());
  st.visibility_ms = elapsed_ms(t0);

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
      out.warnings.push_back(cat(fn, ": ", isolated, " vertices (first ", first,
                                 ") are in no triangle; each takes its nearest bone"));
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
  st.assemble_ms += elapsed_ms(t0);

  // --- numeric factorization
  t0 = Clock::now();
  solver.factorize(Amat);
  if (solver.info() != Eigen::Success)
    fail(ErrorCode::solver_failure, fn, "factorization of the ", n, " by ", n, " heat matrix failed (",
         solver.info() == Eigen::NumericalIssue ? "numerical issue" : "invalid input", ")");
  st.factorize_ms = elapsed_ms(t0);

  // --- solve all bones at once (columns split between threads: each column is independent)
  t0 = Clock::now();
  Eigen::MatrixXd W(n, nb);
  {
    const int groups = std::min(threads, nb);
    const int per = (nb + groups - 1) / groups;
    parallel_chunks(nb, groups, per, [&](int b0, int b1) {
      W.middleCols(b0, b1 - b0) = solver.solve(R.middleCols(b0, b1 - b0));
    });
  }
  if (!W.allFinite())
    fail(ErrorCode::solver_failure, fn, "solving the heat system for ", nb, " bones produced non-finite values");
  st.solve_ms = elapsed_ms(t0);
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
  st.finish_ms = elapsed_ms(t0);
  out.W = std::move(W);
  st.total_ms = elapsed_ms(t_begin);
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

}  // namespace detail

/// @brief Bone weights of every vertex by heat equilibrium (see the file comment).
/// @tparam Scalar float or double (the computation itself is always in double)
/// @param[in] mesh the character: #V by 3 positions, #F by 3 triangles; may be open, have several
///            connected components, degenerate triangles and vertices in no triangle
/// @param[in] skeleton the embedded skeleton; only joint positions and parents are used
/// @param[in] options see HeatWeightsOptions
/// @return W (#V by #bones, column b = skeleton.bones()[b], rows in [0, 1] summing to 1), the
///         warnings of every fallback taken, and stats (counts, stage timings).
/// @throws chibi::InvalidInput (invalid_mesh) for an empty mesh, a non-finite coordinate or an
///         index out of range; (invalid_skeleton) for a skeleton without bones, a joint parent out
///         of range or a non-finite joint; (invalid_argument) for an option out of range.
/// @throws chibi::SolverError if the factorization fails or the solve produces non-finite values.
template <class Scalar>
BoneWeights<Scalar> heat_weights(const MeshData<Scalar>& mesh, const Skeleton<Scalar>& skeleton,
                                 const HeatWeightsOptions<Scalar>& options = {}) {
  static_assert(std::is_floating_point_v<Scalar>, "chibi::heat_weights: Scalar must be float or double");
  const char* fn = "heat_weights";
  detail::require_valid_options(options, fn);
  detail::require_valid_mesh(mesh.V, mesh.F, fn);
  if (mesh.V.rows() == 0) detail::fail(ErrorCode::invalid_mesh, fn, "the mesh has no vertices");
  const int nj = static_cast<int>(skeleton.joints.size());
  for (int j = 0; j < nj; ++j) {
    const auto& jt = skeleton.joints[static_cast<std::size_t>(j)];
    if (!jt.position.allFinite())
      detail::fail(ErrorCode::invalid_skeleton, fn, "joint ", j, " '", jt.name, "' has a non-finite position");
    if (jt.parent < -1 || jt.parent >= nj)
      detail::fail(ErrorCode::invalid_skeleton, fn, "joint ", j, " '", jt.name, "' has parent ", jt.parent,
                   " out of range (", nj, " joints)");
  }
  const auto bones = skeleton.bones();
  if (bones.empty()) detail::fail(ErrorCode::invalid_skeleton, fn, "the skeleton has no bone (", nj, " joints)");
  std::vector<Vec3<double>> A, B;
  A.reserve(bones.size());
  B.reserve(bones.size());
  for (const auto& b : bones) {
    A.push_back(skeleton.joints[static_cast<std::size_t>(b.parent)].position.template cast<double>());
    B.push_back(skeleton.joints[static_cast<std::size_t>(b.child)].position.template cast<double>());
  }
  HeatWeightsOptions<double> o;
  o.heat_constant = static_cast<double>(options.heat_constant);
  o.visibility = options.visibility;
  o.search_farther = options.search_farther;
  o.visibility_shrink = static_cast<double>(options.visibility_shrink);
  o.tie_tolerance = static_cast<double>(options.tie_tolerance);
  o.min_weight = static_cast<double>(options.min_weight);
  o.threads = options.threads;
  BoneWeights<double> r;
  if constexpr (std::is_same_v<Scalar, double>) {
    r = detail::heat_weights_core(mesh.V, mesh.F, A, B, o);
    return r;
  } else {
    const Positions<double> Vd = mesh.V.template cast<double>();
    r = detail::heat_weights_core(Vd, mesh.F, A, B, o);
    BoneWeights<Scalar> out;
    out.W = r.W.template cast<Scalar>();
    out.warnings = std::move(r.warnings);
    out.stats = r.stats;
    return out;
  }
}

/// @brief heat_weights of Eigen matrices V (#V by 3) and F (#F by 3), any layout.
/// @throws as heat_weights(mesh, skeleton, options), plus invalid_mesh if V or F is not #. by 3.
template <class DerivedV, class DerivedF>
BoneWeights<typename DerivedV::Scalar> heat_weights(
    const Eigen::MatrixBase<DerivedV>& V, const Eigen::MatrixBase<DerivedF>& F,
    const Skeleton<typename DerivedV::Scalar>& skeleton,
    const HeatWeightsOptions<typename DerivedV::Scalar>& options = {}) {
  using Scalar = typename DerivedV::Scalar;
  static_assert(std::is_floating_point_v<Scalar>, "chibi::heat_weights: V must hold float or double");
  if (V.cols() != 3) detail::fail(ErrorCode::invalid_mesh, "heat_weights", "V has ", V.cols(), " columns (expected #V by 3)");
  if (F.cols() != 3) detail::fail(ErrorCode::invalid_mesh, "heat_weights", "F has ", F.cols(), " columns (expected #F by 3)");
  return heat_weights(detail::to_canonical<Scalar>(V, F), skeleton, options);
}

/// @brief Checks a user-provided weight matrix.
/// @param[in] W #V by #bones weights
/// @param[in] vertex_count expected #V
/// @param[in] bone_count expected #bones
/// @param[in] tolerance allowed deviation of a row sum from 1
/// @throws chibi::InvalidInput (invalid_argument) if W is not vertex_count by bone_count, or
///         naming the first bad row: a non-finite entry, a negative entry, a row sum off by more
///         than the tolerance.
template <class Derived>
void validate_weights(const Eigen::MatrixBase<Derived>& W, Eigen::Index vertex_count, Eigen::Index bone_count,
                      double tolerance = 1e-4) {
  const char* fn = "validate_weights";
  if (W.rows() != vertex_count || W.cols() != bone_count)
    detail::fail(ErrorCode::invalid_argument, fn, "weights are ", W.rows(), " by ", W.cols(), " (expected #V by #bones = ",
                 vertex_count, " by ", bone_count, ")");
  for (Eigen::Index i = 0; i < W.rows(); ++i) {
    double sum = 0;
    for (Eigen::Index j = 0; j < W.cols(); ++j) {
      const double w = static_cast<double>(W(i, j));
      if (!std::isfinite(w))
        detail::fail(ErrorCode::invalid_argument, fn, "weight of vertex ", i, " for bone ", j, " is not finite (", w, ")");
      if (w < 0)
        detail::fail(ErrorCode::invalid_argument, fn, "weight of vertex ", i, " for bone ", j, " is negative (", w, ")");
      sum += w;
    }
    if (!(std::abs(sum - 1) <= tolerance))
      detail::fail(ErrorCode::invalid_argument, fn, "weights of vertex ", i, " sum to ", sum, " (expected 1 within ",
                   tolerance, ")");
  }
}

/// @brief Makes every row of W a partition of unity: negative entries become 0, rows are divided
/// by their sum.
/// @param[in,out] W #V by #bones weights (a matrix, Map or block)
/// @throws chibi::InvalidInput (invalid_argument), with W unchanged, if an entry is not finite or
///         a row has no positive entry (naming the first such row).
template <class Derived>
void normalize_weights(Eigen::MatrixBase<Derived>& W) {
  using S = typename Derived::Scalar;
  const char* fn = "normalize_weights";
  for (Eigen::Index i = 0; i < W.rows(); ++i) {
    bool positive = false;
    for (Eigen::Index j = 0; j < W.cols(); ++j) {
      const S w = W(i, j);
      if (!std::isfinite(static_cast<double>(w)))
        detail::fail(ErrorCode::invalid_argument, fn, "weight of vertex ", i, " for bone ", j, " is not finite (", w, ")");
      positive = positive || w > S(0);
    }
    if (!positive) detail::fail(ErrorCode::invalid_argument, fn, "vertex ", i, " has no positive weight (cannot normalise)");
  }
  for (Eigen::Index i = 0; i < W.rows(); ++i) {
    S sum = S(0);
    for (Eigen::Index j = 0; j < W.cols(); ++j) {
      if (W(i, j) < S(0)) W(i, j) = S(0);
      sum += W(i, j);
    }
    W.row(i) /= sum;
  }
}

}  // namespace chibi
