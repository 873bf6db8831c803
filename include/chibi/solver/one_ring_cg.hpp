#pragma once
/// @file solver/one_ring_cg.hpp
/// @brief Conjugate gradients for the systems of Eq. 13 with the iterative solver: A = diag(d) +
/// w L^T diag(rho) L, L the uniform one-ring Laplacian, three right-hand sides (x, y, z) at once,
/// Jacobi preconditioner. Not API: EnergySystem uses it when the system has exactly this form
/// (the diagonal terms plus one UmbrellaLaplacian), else the generic block_cg.
///
/// The unknowns are renumbered once per operator: breadth-first order, split into two connected
/// halves at half the neighbour entries, each half sorted by degree (stable). Each of two threads
/// owns one half (one region per solve, SPMD, a spinning barrier between the passes), so only the
/// rows along the cut are shared between the cores, and the loops over the neighbours run the same
/// number of times for long stretches (their exit branch is predicted). The dot products are
/// summed from per-half partials in a fixed order, so both threads take the same decisions and the
/// result does not depend on the number of threads; with one thread (small systems, one core) the
/// halves run one after the other. Measured on the armadillo: README "Speed".
///
/// Per iteration: (1) S_i = w rho_i (L p)_i and 1/deg_i; (2) q = A p = d o p + S - sum S_j/deg_j,
/// fused with p.q; (3) x += alpha p, r -= alpha q with r.r and r.M r; (4) p = M r + beta p.

#include "chibi/solver/block_cg.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>
#include <system_error>
#include <thread>
#include <vector>

namespace chibi::solver {

/// The raw one-ring data of an UmbrellaLaplacian: CSR neighbour lists, 1/deg (0 for a vertex
/// without neighbours) and importances.
template <class Scalar>
struct OneRingView {
  Eigen::Index n = 0;
  const int* offset = nullptr;  ///< n + 1 entries
  const int* neighbours = nullptr;
  const Scalar* inv_degree = nullptr;
  const Scalar* rho = nullptr;
};

/// A reusable barrier for two threads (sense-reversing; spins briefly, then yields).
class SpinBarrier2 {
 public:
  explicit SpinBarrier2(int threads) : threads_(threads) {}
  /// Before any thread waits: the number of threads that will.
  void set_threads(int threads) { threads_ = threads; }
  void wait() {
    if (threads_ < 2) return;
    const int sense = sense_.load(std::memory_order_relaxed);
    if (count_.fetch_add(1, std::memory_order_acq_rel) == threads_ - 1) {
      count_.store(0, std::memory_order_relaxed);
      sense_.store(1 - sense, std::memory_order_release);
      return;
    }
    for (long spin = 0; sense_.load(std::memory_order_acquire) == sense; ++spin)
      if (spin > 2000) std::this_thread::yield();
  }

 private:
  int threads_;
  std::atomic<int> count_{0};
  std::atomic<int> sense_{0};
};

/// Pass 1 of the product with w L^T diag(rho) L, rows [i0, i1): S_i = f_i (v_i - inv_i sum of
/// v_j over the neighbours), S_i[3] = inv_i, with f_i = w rho_i (0 without neighbours) and
/// inv_i = 1/deg_i. v: 3 values per row, S: 4.
template <class Scalar>
void one_ring_scaled_laplacian(const int* off, const int* nb, const Scalar* f, const Scalar* inv, const Scalar* v,
                               Scalar* S, Eigen::Index i0, Eigen::Index i1) {
  for (Eigen::Index i = i0; i < i1; ++i) {
    Scalar s0 = 0, s1 = 0, s2 = 0;
    for (int k = off[i]; k < off[i + 1]; ++k) {
      const Scalar* vj = v + 3 * static_cast<Eigen::Index>(nb[k]);
      s0 += vj[0];
      s1 += vj[1];
      s2 += vj[2];
    }
    const Scalar* vi = v + 3 * i;
    Scalar* si = S + 4 * i;
    si[0] = f[i] * (vi[0] - inv[i] * s0);
    si[1] = f[i] * (vi[1] - inv[i] * s1);
    si[2] = f[i] * (vi[2] - inv[i] * s2);
    si[3] = inv[i];
  }
}

/// Pass 2, rows [i0, i1): (L^T T)_a = T_a - sum of T_j / deg_j over the neighbours, T from pass 1.
/// With a diagonal d: out_a = d_a v_a + (L^T T)_a and dot = v . out per column; without (d and
/// dot null): out_a += (L^T T)_a.
template <class Scalar>
void one_ring_gather(const int* off, const int* nb, const Scalar* S, const Scalar* d, const Scalar* v, Scalar* out,
                     Eigen::Index i0, Eigen::Index i1, Scalar* dot) {
  Scalar d0 = 0, d1 = 0, d2 = 0;
  for (Eigen::Index a = i0; a < i1; ++a) {
    const Scalar* sa = S + 4 * a;
    Scalar m0 = sa[0], m1 = sa[1], m2 = sa[2];
    for (int k = off[a]; k < off[a + 1]; ++k) {
      const Scalar* sj = S + 4 * static_cast<Eigen::Index>(nb[k]);
      m0 -= sj[3] * sj[0];
      m1 -= sj[3] * sj[1];
      m2 -= sj[3] * sj[2];
    }
    Scalar* oa = out + 3 * a;
    if (d) {
      const Scalar* va = v + 3 * a;
      oa[0] = d[a] * va[0] + m0;
      oa[1] = d[a] * va[1] + m1;
      oa[2] = d[a] * va[2] + m2;
      d0 += va[0] * oa[0];
      d1 += va[1] * oa[1];
      d2 += va[2] * oa[2];
    } else {
      oa[0] += m0;
      oa[1] += m1;
      oa[2] += m2;
    }
  }
  if (dot) {
    dot[0] = d0;
    dot[1] = d1;
    dot[2] = d2;
  }
}

/// Kept between solves (fresh memory is slow to touch), with the renumbering of the operator.
template <class Scalar>
struct OneRingCgWorkspace {
  std::vector<Scalar> x, b, r, p, q, s, m, f, d, o;
  std::vector<int> perm, off, nbr;  // perm[new] = old; off, nbr: the one-rings in new numbering
  std::vector<Scalar> inv;          // 1/deg in new numbering
  const int* key_offset = nullptr;
  const int* key_neighbours = nullptr;
  Eigen::Index key_n = -1;
  Eigen::Index half = 0;
  /// earlier corrections (new numbering, 3 values per row as x), A-orthonormal per column, each
  /// slot allocated when first filled; slot basis_next is replaced next once all are full.
  /// forget() when the operator changes.
  std::vector<std::vector<Scalar>> basis, abasis;  // the corrections q_k and A q_k
  int basis_count = 0, basis_next = 0;
  int solves = 0;  ///< since the last forget(): corrections are kept from the third on
  void forget() { basis_count = basis_next = solves = 0; }
};

/// Renumbers the one-rings of L into ws (once per operator; see the file comment).
template <class Scalar>
void one_ring_renumber(const OneRingView<Scalar>& L, OneRingCgWorkspace<Scalar>& ws) {
  if (ws.key_offset == L.offset && ws.key_neighbours == L.neighbours && ws.key_n == L.n) return;
  ws.forget();
  const Eigen::Index n = L.n;
  const std::size_t N = static_cast<std::size_t>(n);
  // breadth-first order (each component in turn): a prefix of it is a connected region
  ws.perm.clear();
  ws.perm.reserve(N);
  {
    std::vector<char> seen(N, 0);
    for (std::size_t s0 = 0; s0 < N; ++s0) {
      if (seen[s0]) continue;
      seen[s0] = 1;
      std::size_t head = ws.perm.size();
      ws.perm.push_back(static_cast<int>(s0));
      while (head < ws.perm.size()) {
        const int a = ws.perm[head++];
        for (int e = L.offset[a]; e < L.offset[a + 1]; ++e) {
          const int b = L.neighbours[e];
          if (!seen[static_cast<std::size_t>(b)]) {
            seen[static_cast<std::size_t>(b)] = 1;
            ws.perm.push_back(b);
          }
        }
      }
    }
  }
  // split where half the neighbour entries lie before; sort each half by degree (stable)
  {
    const long total = L.offset[n];
    long acc = 0;
    std::size_t h = 0;
    while (h < N && acc * 2 < total) {
      acc += L.offset[ws.perm[h] + 1] - L.offset[ws.perm[h]];
      ++h;
    }
    ws.half = static_cast<Eigen::Index>(h);
    auto deg = [&](int a, int b) { return L.offset[a + 1] - L.offset[a] < L.offset[b + 1] - L.offset[b]; };
    std::stable_sort(ws.perm.begin(), ws.perm.begin() + static_cast<std::ptrdiff_t>(h), deg);
    std::stable_sort(ws.perm.begin() + static_cast<std::ptrdiff_t>(h), ws.perm.end(), deg);
  }
  std::vector<int> inv(N);
  for (std::size_t k = 0; k < N; ++k) inv[static_cast<std::size_t>(ws.perm[k])] = static_cast<int>(k);
  ws.inv.resize(N);
  for (std::size_t k = 0; k < N; ++k) ws.inv[k] = L.inv_degree[ws.perm[k]];
  ws.off.assign(N + 1, 0);
  ws.nbr.resize(static_cast<std::size_t>(L.offset[n]));
  for (std::size_t k = 0; k < N; ++k) {
    const int o = ws.perm[k];
    int at = ws.off[k];
    for (int e = L.offset[o]; e < L.offset[o + 1]; ++e)
      ws.nbr[static_cast<std::size_t>(at++)] = inv[static_cast<std::size_t>(L.neighbours[e])];
    ws.off[k + 1] = at;
  }
  ws.key_offset = L.offset;
  ws.key_neighbours = L.neighbours;
  ws.key_n = n;
}

/// Solves (diag(d) + w L^T diag(rho) L) X = B for n by 3 row-major X, B (X holds the warm start).
/// @param diag the diagonal of A (preconditioner)
/// @param recycle how many earlier corrections (solution - offset) ws keeps (0: none), from the
///        third solve since ws.forget() on. The warm start is first moved by the A-orthogonal
///        projection of its error onto them (Galerkin: the best change within their span in the
///        energy norm), the residual updated with their kept products with A; the correction
///        joins them afterwards, A-orthogonalized against the others (one more product). The
///        caller calls ws.forget() when the operator changes.
/// @param offset what the kept corrections are measured from (n by 3, null: 0). The Stylizer
///        gives v*: its warm start is v* plus the last correction, and a value met before starts
///        at its own solution. (Kept solutions instead, recombined with one weight per column
///        for the whole mesh, left errors of 2e-3 of the size in weakly held parts, where the
///        residual hardly sees them.)
template <class Scalar, class Block>
BlockCgInfo one_ring_cg(const OneRingView<Scalar>& L, Scalar w, const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& d,
                        const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& diag, const Block& B, Block& X, Scalar tol,
                        int max_iter, OneRingCgWorkspace<Scalar>& ws, int threads, int recycle = 0,
                        const Block* offset = nullptr) {
  static_assert(Block::IsRowMajor && Block::ColsAtCompileTime == 3,
                "one_ring_cg works on n by 3 row-major blocks (chibi::Positions)");
  const Eigen::Index n = L.n;
  if (B.rows() != n || X.rows() != n || d.rows() != n || diag.rows() != n)
    detail::fail(ErrorCode::invalid_argument, "one_ring_cg", "blocks of ", B.rows(), " and ", X.rows(), " rows for ", n,
                 " unknowns");
  const std::size_t N = static_cast<std::size_t>(n);
  one_ring_renumber(L, ws);
  for (auto* v : {&ws.x, &ws.b, &ws.r, &ws.p, &ws.q}) v->resize(3 * N);
  ws.s.resize(4 * N);
  for (auto* v : {&ws.m, &ws.f, &ws.d}) v->resize(N);
  if (offset && offset->rows() != n)
    detail::fail(ErrorCode::invalid_argument, "one_ring_cg", "an offset of ", offset->rows(), " rows for ", n,
                 " unknowns");
  ws.o.resize(offset ? 3 * N : 0);
  constexpr int kMaxRecycle = 8;
  recycle = std::clamp(recycle, 0, kMaxRecycle);
  if (!ws.basis.empty() && ws.basis.front().size() != 3 * N) {  // slots of another system's size
    ws.forget();
    ws.basis.clear();
    ws.abasis.clear();
  }
  if (ws.basis_count > recycle) ws.forget();
  if (ws.basis_count == 0) {
    ws.basis.resize(std::min<std::size_t>(ws.basis.size(), static_cast<std::size_t>(recycle)));
    ws.abasis.resize(ws.basis.size());
  }
  const int* off = ws.off.data();
  const int* nb = ws.nbr.data();
  const int* perm = ws.perm.data();
  const Scalar* inv = ws.inv.data();
  Scalar* x = ws.x.data();
  Scalar* b = ws.b.data();
  Scalar* r = ws.r.data();
  Scalar* p = ws.p.data();
  Scalar* q = ws.q.data();
  Scalar* S = ws.s.data();
  Scalar* m = ws.m.data();
  Scalar* f = ws.f.data();
  Scalar* dd = ws.d.data();
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Index o = perm[k];
    m[k] = diag(o) > Scalar(0) ? Scalar(1) / diag(o) : Scalar(1);
    f[k] = L.offset[o] == L.offset[o + 1] ? Scalar(0) : w * L.rho[o];
    dd[k] = d(o);
    for (int j = 0; j < 3; ++j) {
      x[3 * k + j] = X(o, j);
      b[3 * k + j] = B(o, j);
      if (offset) ws.o[3 * k + j] = (*offset)(o, j);
    }
  }
  // two fixed halves, balanced by neighbour count
  const Eigen::Index half = ws.half;
  const Eigen::Index lo[2] = {0, half}, hi[2] = {half, n};
  int nt = threads >= 2 ? 2 : 1;
  SpinBarrier2 barrier(nt);

  auto laplace = [&](const Scalar* v, Eigen::Index i0, Eigen::Index i1) {
    one_ring_scaled_laplacian(off, nb, f, inv, v, S, i0, i1);
  };
  auto gather = [&](const Scalar* v, Scalar* out, Eigen::Index i0, Eigen::Index i1, Scalar* dot) {
    one_ring_gather(off, nb, S, dd, v, out, i0, i1, dot);
  };

  // per-half partial sums, combined in half order by both threads
  Scalar part[2][9] = {};
  Scalar proj[2][3 * (kMaxRecycle + 1)] = {};
  const int nbasis = ws.basis_count;
  // a one-off run and its first change keep nothing (keeping costs about two products; measured
  // on the armadillo, a first rho_H change 17.5 -> 22 ms): a slider's later moves do
  const bool keep_this = ++ws.solves > 2;
  const Scalar* o = offset ? ws.o.data() : nullptr;
  // a correction whose energy outside the others' span is below this fraction of its own is not
  // kept: normalized, its rounding and its solve's own error in weakly held parts (small
  // eigenvalues, hardly seen by the residual) are magnified by 1/sqrt(fraction). At 1e3
  // epsilons (2e-13) a figure of tubes solved to 1e-8 came out 2.5e-3 of its size off; 1e-8 to
  // 1e-6 were right to 3e-9; 1e-6 keeps the margin (README "Speed")
  const Scalar kSpan = std::max(Scalar(1e-6), Scalar(1000) * std::numeric_limits<Scalar>::epsilon());
  auto basis_at = [&](int k) -> const Scalar* { return ws.basis[static_cast<std::size_t>(k)].data(); };
  auto abasis_at = [&](int k) -> const Scalar* { return ws.abasis[static_cast<std::size_t>(k)].data(); };
  BlockCgInfo info;
  Scalar bnorm[3] = {0, 0, 0}, final_rr[3] = {0, 0, 0};
  auto body = [&](int tid) {
    auto halves = [&](auto&& fn) {  // this thread's halves
      for (int h = 0; h < 2; ++h)
        if (nt == 1 || h == tid) fn(h);
    };
    auto sum = [&](int k) { return part[0][k] + part[1][k]; };
    auto psum = [&](int k) { return proj[0][k] + proj[1][k]; };
    halves([&](int h) { laplace(x, lo[h], hi[h]); });
    barrier.wait();
    // r = b - A x; with kept corrections q_k (A-orthonormal, A q_k kept too) first x += sum_k
    // c_k q_k and r -= sum_k c_k A q_k, c_k = q_k . r: the error's A-orthogonal projection onto
    // them (no further product)
    halves([&](int h) {
      Scalar dot[3];
      gather(x, q, lo[h], hi[h], dot);
      Scalar c[3 * kMaxRecycle] = {};
      for (Eigen::Index i = lo[h]; i < hi[h]; ++i)
        for (int j = 0; j < 3; ++j) {
          const Eigen::Index t = 3 * i + j;
          r[t] = b[t] - q[t];
          for (int k = 0; k < nbasis; ++k) c[3 * k + j] += basis_at(k)[t] * r[t];
        }
      for (int k = 0; k < 3 * nbasis; ++k) proj[h][k] = c[k];
    });
    if (nbasis > 0) barrier.wait();
    Scalar c[3 * kMaxRecycle] = {};
    for (int k = 0; k < 3 * nbasis; ++k) c[k] = psum(k);
    // p = M r
    halves([&](int h) {
      Scalar rz[3] = {0, 0, 0}, rr[3] = {0, 0, 0}, bb[3] = {0, 0, 0};
      for (Eigen::Index i = lo[h]; i < hi[h]; ++i)
        for (int j = 0; j < 3; ++j) {
          const Eigen::Index t = 3 * i + j;
          Scalar ri = r[t];
          if (nbasis > 0) {
            Scalar xi = x[t];
            for (int k = 0; k < nbasis; ++k) {
              xi += c[3 * k + j] * basis_at(k)[t];
              ri -= c[3 * k + j] * abasis_at(k)[t];
            }
            x[t] = xi;
            r[t] = ri;
          }
          p[t] = m[i] * ri;
          rz[j] += ri * p[t];
          rr[j] += ri * ri;
          bb[j] += b[t] * b[t];
        }
      for (int j = 0; j < 3; ++j) {
        part[h][j] = rz[j];
        part[h][3 + j] = rr[j];
        part[h][6 + j] = bb[j];
      }
    });
    barrier.wait();
    Scalar rz[3], thr[3], res2[3];
    bool done[3];
    for (int j = 0; j < 3; ++j) {
      rz[j] = sum(j);
      res2[j] = sum(3 + j);
      const Scalar bn = std::sqrt(sum(6 + j));
      if (tid == 0) bnorm[j] = bn;
      thr[j] = tol * std::max(bn, std::numeric_limits<Scalar>::min());
      done[j] = !(std::sqrt(sum(3 + j)) > thr[j]);
    }
    barrier.wait();  // everyone has read part
    int it = 0;
    while (!(done[0] && done[1] && done[2]) && it < max_iter) {
      ++it;
      halves([&](int h) { laplace(p, lo[h], hi[h]); });
      barrier.wait();
      halves([&](int h) { gather(p, q, lo[h], hi[h], part[h]); });
      barrier.wait();
      Scalar alpha[3];
      for (int j = 0; j < 3; ++j) {
        const Scalar pq = sum(j);
        alpha[j] = Scalar(0);
        if (done[j]) continue;
        if (!(pq > Scalar(0))) {
          done[j] = true;
          continue;
        }  // breakdown: not SPD here
        alpha[j] = rz[j] / pq;
      }
      barrier.wait();  // everyone has read part
      halves([&](int h) {
        Scalar rr[3] = {0, 0, 0}, rzn[3] = {0, 0, 0};
        for (Eigen::Index i = lo[h]; i < hi[h]; ++i)
          for (int j = 0; j < 3; ++j) {
            const Eigen::Index t = 3 * i + j;
            x[t] += alpha[j] * p[t];
            const Scalar ri = r[t] - alpha[j] * q[t];
            r[t] = ri;
            rr[j] += ri * ri;
            rzn[j] += ri * ri * m[i];
          }
        for (int j = 0; j < 3; ++j) {
          part[h][j] = rr[j];
          part[h][3 + j] = rzn[j];
        }
      });
      barrier.wait();
      Scalar beta[3], keep[3];
      for (int j = 0; j < 3; ++j) {
        beta[j] = Scalar(0);
        res2[j] = sum(j);
        if (!done[j]) {
          if (!(std::sqrt(sum(j)) > thr[j]))
            done[j] = true;
          else {
            const Scalar rzn = sum(3 + j);
            beta[j] = rzn / rz[j];
            rz[j] = rzn;
          }
        }
        keep[j] = done[j] ? Scalar(0) : Scalar(1);
      }
      barrier.wait();  // everyone has read part
      halves([&](int h) {
        for (Eigen::Index i = lo[h]; i < hi[h]; ++i)
          for (int j = 0; j < 3; ++j) {
            const Eigen::Index t = 3 * i + j;
            p[t] = keep[j] * (m[i] * r[t] + beta[j] * p[t]);
          }
      });
      barrier.wait();
    }
    if (recycle > 0 && it > 0 && keep_this) {
      // the correction v = x - offset joins the kept ones, A-orthogonalized against them and
      // A-normalized per column (A v computed: one more product); when all are full it replaces
      // the oldest (slot basis_next), which is left out of the orthogonalization
      const int slot = ws.basis_count < recycle ? ws.basis_count : ws.basis_next;
      halves([&](int h) {
        for (Eigen::Index i = lo[h]; i < hi[h]; ++i)
          for (int j = 0; j < 3; ++j) p[3 * i + j] = x[3 * i + j] - (o ? o[3 * i + j] : Scalar(0));
      });
      barrier.wait();
      halves([&](int h) { laplace(p, lo[h], hi[h]); });
      barrier.wait();
      halves([&](int h) {
        Scalar acc[3 * (kMaxRecycle + 1)] = {};
        gather(p, q, lo[h], hi[h], acc + 3 * kMaxRecycle);  // q = A v, v . A v
        for (int k = 0; k < nbasis; ++k) {
          if (k == slot) continue;
          const Scalar* qk = basis_at(k);
          for (Eigen::Index i = lo[h]; i < hi[h]; ++i)
            for (int j = 0; j < 3; ++j) acc[3 * k + j] += qk[3 * i + j] * q[3 * i + j];
        }
        for (int k = 0; k < 3 * (kMaxRecycle + 1); ++k) proj[h][k] = acc[k];
      });
      barrier.wait();
      Scalar hk[3 * kMaxRecycle] = {}, scale[3];
      for (int j = 0; j < 3; ++j) {
        const Scalar vav = psum(3 * kMaxRecycle + j);
        Scalar left = vav;
        for (int k = 0; k < nbasis; ++k)
          if (k != slot) {
            hk[3 * k + j] = psum(3 * k + j);
            left -= hk[3 * k + j] * hk[3 * k + j];
          }
        // a column already (nearly) in the span of the others is left at zero
        scale[j] = vav > Scalar(0) && left > kSpan * vav ? Scalar(1) / std::sqrt(left) : Scalar(0);
      }
      const bool fresh = scale[0] > Scalar(0) || scale[1] > Scalar(0) || scale[2] > Scalar(0);
      if (fresh && tid == 0 && ws.basis.size() <= static_cast<std::size_t>(slot)) {
        ws.basis.emplace_back(3 * N);
        ws.abasis.emplace_back(3 * N);
      }
      barrier.wait();  // the slot exists
      Scalar* qs = fresh ? ws.basis[static_cast<std::size_t>(slot)].data() : nullptr;
      Scalar* aqs = fresh ? ws.abasis[static_cast<std::size_t>(slot)].data() : nullptr;
      if (fresh)
        halves([&](int h) {
          for (Eigen::Index i = lo[h]; i < hi[h]; ++i)
            for (int j = 0; j < 3; ++j) {
              const Eigen::Index t = 3 * i + j;
              Scalar v = p[t], av = q[t];
              for (int k = 0; k < nbasis; ++k)
                if (k != slot) {
                  v -= hk[3 * k + j] * basis_at(k)[t];
                  av -= hk[3 * k + j] * abasis_at(k)[t];
                }
              qs[t] = scale[j] * v;
              aqs[t] = scale[j] * av;
            }
        });
      barrier.wait();
      if (tid == 0 && fresh) {
        if (ws.basis_count < recycle)
          ++ws.basis_count;
        else
          ws.basis_next = (ws.basis_next + 1) % recycle;
      }
    }
    if (tid == 0) {
      info.iterations = it;
      // the recurrence's residual, as Eigen's ConjugateGradient reports it (a true residual cost
      // one more product); the caller checks that the result is finite
      for (int j = 0; j < 3; ++j) final_rr[j] = res2[j];
    }
  };
  std::thread worker;
  if (nt == 2) {
    try {
      worker = std::thread([&] { body(1); });
    } catch (const std::system_error&) {  // no thread to be had: both halves on this one
      nt = 1;
      barrier.set_threads(1);
    }
  }
  body(0);
  if (worker.joinable()) worker.join();
  for (Eigen::Index k = 0; k < n; ++k)
    for (int j = 0; j < 3; ++j) X(perm[k], j) = x[3 * k + j];
  for (int j = 0; j < 3; ++j)
    info.max_residual =
        std::max(info.max_residual,
                 static_cast<double>(std::sqrt(final_rr[j]) / std::max(bnorm[j], std::numeric_limits<Scalar>::min())));
  info.converged = info.max_residual <= static_cast<double>(tol) * 10;
  return info;
}

}  // namespace chibi::solver
