#pragma once
/// @file stylize.hpp
/// @brief The SD stylization of Shen et al. 2012, end to end: the one-call API and the stages.
///
/// Pipeline: skeleton (given or embedded) -> proportions (Eq. 1-2, skeleton/proportions.hpp) ->
/// bone weights (heat, weights/heat.hpp, or the user's) and joint weights (Eq. 5, Eq. 10,
/// weights/joint.hpp) -> skinning v* (Eq. 4) -> energies E_p, E_fH, E_fL, E_s, E_a (Eq. 6-12)
/// summed with the weights of Eq. 13 into one SPD system (energy/) -> one solve for x, y, z.
///
/// Staged use (a slider): build a Stylizer once (weights are computed there), then call run()
/// with new parameters. The normal matrix depends only on the bone weights, the energy weights,
/// the importance rho_v and the set of enlarged vertices; when only rho_H, rho_BF, delta_BH,
/// r_H, S or S_E change, run() re-uses the factorization and only back-substitutes.

#include "chibi/geometry/parallel.hpp"
#include "chibi/energy/builder.hpp"
#include "chibi/energy/terms.hpp"
#include "chibi/mesh/topology.hpp"
#include "chibi/skeleton/proportions.hpp"
#include "chibi/weights/heat.hpp"
#include "chibi/weights/joint.hpp"

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace chibi {

/// @brief The weights of Eq. 13 (defaults are the paper's).
template <class Scalar>
struct EnergyWeights {
  Scalar position = Scalar(1);       ///< w_p, E_p (Eq. 6)
  Scalar head_sphere = Scalar(0.3);  ///< w_fH, E_fH (Eq. 7)
  Scalar limb = Scalar(0.2);         ///< w_fL, E_fL (Eq. 8), summed over hand and feet bones
  Scalar smoothing = Scalar(10);     ///< w_s, E_s (Eq. 9)
  Scalar emphasis = Scalar(1);       ///< w_a, E_a (Eq. 12)
};

/// @brief Everything a user sets for one stylization.
template <class Scalar>
struct StylizeParams {
  ProportionParams<Scalar> proportions;   ///< rho_H, rho_BF, delta_BH, up axis
  std::optional<Scalar> head_radius;      ///< r_H of Eq. 7; default: the weighted mean distance
  EnergyWeights<Scalar> weights;          ///< Eq. 13
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> importance;  ///< rho_v of Eq. 9 (#V, default all 1)
  std::vector<Emphasis<Scalar>> stretch;  ///< marked sets with stretch factor S (Eq. 10)
  std::vector<Emphasis<Scalar>> enlarge;  ///< marked sets with enlarging factor S_E (Eq. 11-12)
  SolverKind solver = SolverKind::iterative;  ///< default by measurement, see README "Speed"
};

/// @brief Timings (ms), proportions and warnings of one run.
template <class Scalar>
struct StylizeReport {
  std::size_t vertices = 0, faces = 0;
  Timings timings_ms;  ///< weights, deform, skin, targets, assemble, factorize, solve
  Proportions<Scalar> input, requested, achieved;
  std::vector<std::string> warnings;
  bool refactorized = false;  ///< false when the kept factorization was re-used
};

/// @brief The result of a stylization.
template <class Scalar>
struct StylizeResult {
  Positions<Scalar> V;                  ///< #V by 3 new positions (same connectivity)
  Positions<Scalar> skinned;            ///< #V by 3 skeleton-driven positions v* (Eq. 4)
  Skeleton<Scalar> deformed_skeleton;   ///< after Eq. 1-2
  std::vector<Scalar> bone_scale;       ///< per bone |B'|/|B|
  StylizeReport<Scalar> report;
};

/// @brief The staged stylizer: holds the mesh, skeleton, weights and the kept factorization.
template <class Scalar>
class Stylizer {
 public:
  using Matrix = VertexBoneMatrix<Scalar>;

  /// @brief Computes heat bone weights for the mesh and skeleton.
  /// @throws chibi::InvalidInput for an invalid mesh (empty, non-finite) or skeleton.
  Stylizer(MeshData<Scalar> mesh, Skeleton<Scalar> skeleton, const HeatWeightsOptions<Scalar>& heat = {})
      : mesh_(std::move(mesh)), skel_(std::move(skeleton)) {
    validate_inputs();
    const auto t0 = std::chrono::steady_clock::now();
    auto bw = heat_weights(mesh_, skel_, heat);
    weights_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    W_ = std::move(bw.W);
    weight_warnings_ = std::move(bw.warnings);
    precompute();
  }

  /// @brief Uses the caller's bone weights (#V by #bones, column b = skeleton.bones()[b]).
  /// @throws chibi::InvalidInput if W has the wrong shape, negative/non-finite entries or rows
  ///         that do not sum to 1.
  Stylizer(MeshData<Scalar> mesh, Skeleton<Scalar> skeleton, Matrix W)
      : mesh_(std::move(mesh)), skel_(std::move(skeleton)), W_(std::move(W)) {
    validate_inputs();
    validate_weights(W_, mesh_.V.rows(), static_cast<Eigen::Index>(skel_.bone_count()));
    precompute();
  }

  const MeshData<Scalar>& mesh() const { return mesh_; }
  const Skeleton<Scalar>& skeleton() const { return skel_; }
  /// @brief The bone weights (#V by #bones).
  const Matrix& weights() const { return W_; }
  /// @brief Warnings of the weight computation (fallbacks).
  const std::vector<std::string>& weight_warnings() const { return weight_warnings_; }
  /// @brief Time the heat weights took (ms; 0 for user weights).
  double weights_ms() const { return weights_ms_; }
  /// @brief The energy system (terms, solver state); for inspection and extension.
  EnergySystem<Scalar>& system() { return *sys_; }

  /// @brief Adds a user-defined energy term (kept across runs). @return its index in system().
  std::size_t add_term(const std::string& name, Scalar weight, std::shared_ptr<EnergyTerm<Scalar>> term) {
    return sys_->add(name, weight, std::move(term));
  }

  /// @brief Stylizes with the given parameters, re-using the factorization when possible.
  /// @throws chibi::InvalidInput for meaningless parameters; chibi::SolverError if the solve fails.
  StylizeResult<Scalar> run(const StylizeParams<Scalar>& p) {
    StylizeResult<Scalar> res;
    run(p, res);
    return res;
  }

  /// @brief As run(p), into `out`. A slider that passes the same result every time re-uses its
  /// storage: fresh memory is slow to touch (page faults cost about 2.5 ms per MB on the machines
  /// measured, about 2.5 ms per result of the 43k-vertex armadillo).
  /// @throws as run(p); `out` is then unspecified.
  void run(const StylizeParams<Scalar>& p, StylizeResult<Scalar>& out) {
    using clock = std::chrono::steady_clock;
    auto ms = [](clock::time_point a, clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
    const char* fn = "stylize";
    const Eigen::Index n = mesh_.V.rows();
    auto& rep = out.report;
    rep = StylizeReport<Scalar>{};
    rep.vertices = mesh_.vertex_count();
    rep.faces = mesh_.face_count();
    rep.warnings = weight_warnings_;
    check_params(p);

    auto t0 = clock::now();
    const auto def = deform_skeleton(skel_, p.proportions);
    for (const auto& w : def.warnings) rep.warnings.push_back(w);
    rep.input = def.input;
    rep.requested = def.requested;
    rep.achieved = def.achieved;
    auto t1 = clock::now();

    // joint weights (Eq. 5 / Eq. 10), cached while the stretch sets are unchanged
    if (!wwe_ready_ || !same_sets(p.stretch, stretch_cache_)) {
      // [W, W o E] per vertex, row-major: v* is then one pass over it (below)
      const Eigen::Index nbw = W_.cols();
      WWE_.resize(W_.rows(), 2 * nbw);
      WWE_.leftCols(nbw) = W_;
      if (p.stretch.empty()) {
        WWE_.rightCols(nbw) = W_.cwiseProduct(E0_);
      } else {
        Matrix E = E0_;
        for (const auto& em : p.stretch) apply_stretch_emphasis(E, mesh_.V, skel_, W_, em);
        WWE_.rightCols(nbw) = W_.cwiseProduct(E);
      }
      wwe_ready_ = true;
      stretch_cache_ = p.stretch;
    }
    // v* of Eq. 4 in matrix form: W A' + (W o E) D' + s_S Q_body + Q_head (rows split over threads)
    const auto bones = skel_.bones();
    const Eigen::Index nb = static_cast<Eigen::Index>(bones.size());
    Eigen::Matrix<Scalar, Eigen::Dynamic, 3> A2(nb, 3), D2(nb, 3);
    for (Eigen::Index b = 0; b < nb; ++b) {
      const auto& a = def.deformed.joints[static_cast<std::size_t>(bones[static_cast<std::size_t>(b)].parent)].position;
      const auto& c = def.deformed.joints[static_cast<std::size_t>(bones[static_cast<std::size_t>(b)].child)].position;
      A2.row(b) = a.transpose();
      D2.row(b) = (c - a).transpose();
    }
    Positions<Scalar>& vstar = vstar_;
    vstar.resize(n, 3);
    {
      Eigen::Matrix<Scalar, Eigen::Dynamic, 3, Eigen::RowMajor> AD(2 * nb, 3);
      AD.topRows(nb) = A2;
      AD.bottomRows(nb) = D2;
      const Scalar ss = def.s_shoulder;
      geometry::parallel_blocks(n, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
        for (Eigen::Index i = b; i < e; ++i) {
          const Scalar* w = WWE_.data() + i * 2 * nb;
          const Scalar* ad = AD.data();
          Scalar v0 = 0, v1 = 0, v2 = 0;
          for (Eigen::Index k = 0; k < 2 * nb; ++k, ad += 3) {
            v0 += w[k] * ad[0];
            v1 += w[k] * ad[1];
            v2 += w[k] * ad[2];
          }
          vstar(i, 0) = v0 + ss * Q_body_(i, 0) + Q_head_(i, 0);
          vstar(i, 1) = v1 + ss * Q_body_(i, 1) + Q_head_(i, 1);
          vstar(i, 2) = v2 + ss * Q_body_(i, 2) + Q_head_(i, 2);
        }
      });
    }
    auto t2 = clock::now();

    // targets of E_fH (Eq. 7)
    const auto& dj = def.deformed.joints;
    const Vec3<Scalar> o = (dj[static_cast<std::size_t>(bones[static_cast<std::size_t>(head_bone_)].parent)].position +
                            dj[static_cast<std::size_t>(bones[static_cast<std::size_t>(head_bone_)].child)].position) / Scalar(2);
    const auto wH = W_.col(head_bone_);
    Scalar rH = 0;
    if (p.head_radius) {
      rH = *p.head_radius;
    } else {
      Scalar sw = 0;
      for (Eigen::Index i = 0; i < n; ++i) { rH += wH(i) * (vstar.row(i).transpose() - o).norm(); sw += wH(i); }
      rH = sw > 0 ? rH / sw : Scalar(0);
    }
    Positions<Scalar>& tH = tH_;
    tH.resize(n, 3);
    geometry::parallel_blocks(n, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
      for (Eigen::Index i = b; i < e; ++i) {
        const Vec3<Scalar> d = vstar.row(i).transpose() - o;
        const Scalar len = d.norm();
        tH.row(i) = wH(i) != Scalar(0) && len > Scalar(0) ? Eigen::Matrix<Scalar, 1, 3>((o + d * (rH / len)).transpose()) : vstar.row(i);
      }
    });
    // targets of E_fL (Eq. 8), combined over limb bones: c = sum w_j, t = sum w_j p^j / c. Each
    // bone uses the vertices where its weight is at least kActiveWeight (the lists of precompute).
    // Pass 1 finds the closest points on the deformed bones and the weighted mean radii r_j
    // (partial sums per fixed chunk, added in chunk order: deterministic), pass 2 the targets.
    const std::size_t nl = limb_bones_.size();
    Positions<Scalar>& tL = tL_;
    tL.resize(n, 3);
    if (nl > 0) {
      std::vector<Vec3<Scalar>> la(nl), lc(nl), lab(nl);
      std::vector<Scalar> linv(nl);
      for (std::size_t lb = 0; lb < nl; ++lb) {
        const auto& bb = bones[static_cast<std::size_t>(limb_bones_[lb])];
        la[lb] = dj[static_cast<std::size_t>(bb.parent)].position;
        lc[lb] = dj[static_cast<std::size_t>(bb.child)].position;
        lab[lb] = lc[lb] - la[lb];
        const Scalar len2 = lab[lb].squaredNorm();
        linv[lb] = len2 > Scalar(0) ? Scalar(1) / len2 : Scalar(0);
      }
      // the closest point of bone lb to v (as geometry::closest_point_on_segment, inlined: the ends exactly)
      auto closest = [&](std::size_t lb, const Vec3<Scalar>& v, Scalar& t) -> Vec3<Scalar> {
        t = std::clamp((v - la[lb]).dot(lab[lb]) * linv[lb], Scalar(0), Scalar(1));
        return t <= Scalar(0) ? la[lb] : (t >= Scalar(1) ? lc[lb] : Vec3<Scalar>(la[lb] + t * lab[lb]));
      };
      constexpr int kChunks = 8;
      limb_t_.resize(limb_w_.size());
      limb_d_.resize(limb_w_.size());
      std::vector<Scalar> part(2 * nl * kChunks, Scalar(0));
      geometry::parallel_chunks(n, kChunks, [&](int chunk, std::ptrdiff_t b, std::ptrdiff_t e) {
        Scalar* pr = &part[2 * nl * static_cast<std::size_t>(chunk)];
        for (Eigen::Index i = b; i < e; ++i) {
          const Vec3<Scalar> v = vstar.row(i).transpose();
          for (int q = limb_off_[static_cast<std::size_t>(i)]; q < limb_off_[static_cast<std::size_t>(i) + 1]; ++q) {
            const auto uq = static_cast<std::size_t>(q);
            const std::size_t lb = static_cast<std::size_t>(limb_lb_[uq]);
            Scalar t;
            const Scalar d = (v - closest(lb, v, t)).norm();
            limb_t_[uq] = t;
            limb_d_[uq] = d;
            pr[2 * lb] += limb_w_[uq] * d;
            pr[2 * lb + 1] += limb_w_[uq];
          }
        }
      });
      std::vector<Scalar> radius(nl, Scalar(0));
      for (std::size_t lb = 0; lb < nl; ++lb) {
        Scalar r = 0, sw = 0;
        for (int c = 0; c < kChunks; ++c) {
          r += part[2 * nl * static_cast<std::size_t>(c) + 2 * lb];
          sw += part[2 * nl * static_cast<std::size_t>(c) + 2 * lb + 1];
        }
        radius[lb] = sw > 0 ? r / sw : Scalar(0);
      }
      geometry::parallel_blocks(n, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
        for (Eigen::Index i = b; i < e; ++i) {
          const Vec3<Scalar> v = vstar.row(i).transpose();
          if (!(limb_c_(i) > Scalar(0))) {
            tL.row(i) = v.transpose();
            continue;
          }
          Vec3<Scalar> acc = Vec3<Scalar>::Zero();
          for (int q = limb_off_[static_cast<std::size_t>(i)]; q < limb_off_[static_cast<std::size_t>(i) + 1]; ++q) {
            const auto uq = static_cast<std::size_t>(q);
            const std::size_t lb = static_cast<std::size_t>(limb_lb_[uq]);
            const Scalar t = limb_t_[uq], d = limb_d_[uq];
            const Vec3<Scalar> c = t <= Scalar(0) ? la[lb] : (t >= Scalar(1) ? lc[lb] : Vec3<Scalar>(la[lb] + t * lab[lb]));
            acc += limb_w_[uq] * (d > Scalar(0) ? Vec3<Scalar>(c + (v - c) * (radius[lb] / d)) : v);
          }
          tL.row(i) = (acc / limb_c_(i)).transpose();
        }
      });
    } else {
      tL = vstar;
    }
    // targets of E_a (Eq. 11-12) for the enlarged sets
    cA_.resize(n);
    cA_.setZero();
    std::vector<Scalar> Rj(bones.size(), def.s_shoulder);
    Rj[static_cast<std::size_t>(head_bone_)] = Scalar(1);
    if (!p.enlarge.empty()) {
      Positions<Scalar> acc = Positions<Scalar>::Zero(n, 3);
      for (const auto& em : p.enlarge) {
        const auto R = emphasis_radii(mesh_.V, skel_, W_, em.vertices);
        for (std::size_t k = 0; k < em.vertices.size(); ++k) {
          const int i = em.vertices[k];
          const Vec3<Scalar> v = mesh_.V.row(i).transpose();
          Vec3<Scalar> sum = Vec3<Scalar>::Zero();
          for (Eigen::Index b = 0; b < nb; ++b) {
            const Scalar w = W_(i, b);
            if (w == Scalar(0)) continue;
            const auto& bb = bones[static_cast<std::size_t>(b)];
            const auto sp = geometry::closest_point_on_segment(v, skel_.joints[static_cast<std::size_t>(bb.parent)].position,
                                                             skel_.joints[static_cast<std::size_t>(bb.child)].position);
            const Vec3<Scalar> a2 = dj[static_cast<std::size_t>(bb.parent)].position, c2 = dj[static_cast<std::size_t>(bb.child)].position;
            sum += w * (a2 + sp.t * (c2 - a2) + Rj[static_cast<std::size_t>(b)] * (em.factor * R(static_cast<Eigen::Index>(k), b) + Scalar(1)) * (v - sp.point));
          }
          acc.row(i) += sum.transpose();
          cA_(i) += Scalar(1);
        }
      }
      Positions<Scalar> tA = vstar;
      for (Eigen::Index i = 0; i < n; ++i) if (cA_(i) > 0) tA.row(i) = acc.row(i) / cA_(i);
      emph_->set_targets(tA);
    }
    // the system: matrix parts change only with weights, importance and marks
    const auto& rho = p.importance.size() ? p.importance : ones_;
    if (!(rho == smooth_->importance())) smooth_->set_importance(rho);
    pos_->set_targets(vstar);
    head_->set_targets(tH);
    limb_->set_targets(tL);
    if (!(cA_ == emph_->coefficients())) emph_->set_coefficients(cA_);
    sys_->set_weight(t_pos_, p.weights.position);
    sys_->set_weight(t_head_, p.weights.head_sphere);
    sys_->set_weight(t_limb_, p.weights.limb);
    sys_->set_weight(t_smooth_, p.weights.smoothing);
    sys_->set_weight(t_emph_, p.weights.emphasis);
    sys_->set_solver(p.solver);
    auto t3 = clock::now();
    rep.refactorized = sys_->needs_factorization();
    if (rep.refactorized) sys_->factorize();
    // warm start (iterative): the last solution moved by the change of v*, else v* itself
    if (last_.rows() == n) out.V = last_ + (vstar - last_skinned_);
    else out.V = vstar;
    sys_->solve_into(out.V);
    if (!out.V.allFinite()) detail::fail(ErrorCode::solver_failure, fn, "the result has non-finite coordinates");
    last_skinned_ = vstar;
    last_ = out.V;

    rep.timings_ms["weights"] = weights_ms_;
    rep.timings_ms["deform"] = ms(t0, t1);
    rep.timings_ms["skin"] = ms(t1, t2);
    rep.timings_ms["targets"] = ms(t2, t3);
    const Timings& sys_ms = sys_->timings_ms();
    rep.timings_ms["assemble"] = rep.refactorized ? sys_ms.at("assemble") : 0.0;
    rep.timings_ms["factorize"] = rep.refactorized ? sys_ms.at("factorize") : 0.0;
    rep.timings_ms["solve"] = sys_ms.at("rhs") + sys_ms.at("solve");
    out.skinned = vstar;
    out.deformed_skeleton = def.deformed;
    out.bone_scale = def.bone_scale;
  }

 private:
  void validate_inputs() {
    const char* fn = "stylize";
    if (mesh_.V.rows() == 0 || mesh_.F.rows() == 0)
      detail::fail(ErrorCode::invalid_mesh, fn, "the mesh is empty (", mesh_.V.rows(), " vertices, ", mesh_.F.rows(), " faces)");
    for (Eigen::Index i = 0; i < mesh_.V.rows(); ++i)
      if (!mesh_.V.row(i).allFinite()) detail::fail(ErrorCode::invalid_mesh, fn, "vertex ", i, " has a non-finite coordinate");
    for (Eigen::Index f = 0; f < mesh_.F.rows(); ++f)
      for (int k = 0; k < 3; ++k)
        if (mesh_.F(f, k) < 0 || mesh_.F(f, k) >= mesh_.V.rows())
          detail::fail(ErrorCode::invalid_mesh, fn, "face ", f, " corner ", k, " references vertex ", mesh_.F(f, k), " but the mesh has ",
                       mesh_.V.rows(), " vertices");
    skel_.validate();
  }

  void check_params(const StylizeParams<Scalar>& p) const {
    const char* fn = "stylize";
    const Eigen::Index n = mesh_.V.rows();
    if (p.importance.size() && p.importance.size() != n)
      detail::fail(ErrorCode::invalid_argument, fn, "importance has ", p.importance.size(), " values but the mesh has ", n, " vertices");
    if (p.head_radius && (!std::isfinite(*p.head_radius) || !(*p.head_radius > 0)))
      detail::fail(ErrorCode::invalid_argument, fn, "head radius r_H must be a number > 0 (got ", *p.head_radius, ")");
    auto check_set = [&](const Emphasis<Scalar>& e, const char* what) {
      if (!std::isfinite(e.factor) || e.factor < 0)
        detail::fail(ErrorCode::invalid_argument, fn, what, " factor must be a number >= 0 (got ", e.factor, ")");
      for (int v : e.vertices)
        if (v < 0 || v >= n) detail::fail(ErrorCode::invalid_argument, fn, what, " set marks vertex ", v, " but the mesh has ", n, " vertices");
    };
    for (const auto& e : p.stretch) check_set(e, "stretch");
    for (const auto& e : p.enlarge) check_set(e, "enlarge");
  }

  void precompute() {
    const auto bones = skel_.bones();
    const Eigen::Index n = mesh_.V.rows(), nb = static_cast<Eigen::Index>(bones.size());
    head_bone_ = -1;
    limb_bones_.clear();
    for (Eigen::Index b = 0; b < nb; ++b) {
      const auto l = skel_.joints[static_cast<std::size_t>(bones[static_cast<std::size_t>(b)].child)].label;
      if (l == BoneLabel::head) head_bone_ = b;
      if (l == BoneLabel::hand || l == BoneLabel::feet) limb_bones_.push_back(b);
    }
    E0_ = joint_weights(mesh_.V, skel_);
    Q_body_ = Positions<Scalar>::Zero(n, 3);
    Q_head_ = Positions<Scalar>::Zero(n, 3);
    for (Eigen::Index b = 0; b < nb; ++b) {
      const auto& bb = bones[static_cast<std::size_t>(b)];
      const Vec3<Scalar> a = skel_.joints[static_cast<std::size_t>(bb.parent)].position;
      const Vec3<Scalar> c = skel_.joints[static_cast<std::size_t>(bb.child)].position;
      auto& Q = b == head_bone_ ? Q_head_ : Q_body_;
      for (Eigen::Index i = 0; i < n; ++i) {
        const Scalar w = W_(i, b);
        if (w == Scalar(0)) continue;
        const Vec3<Scalar> v = mesh_.V.row(i).transpose();
        Q.row(i) += (w * (v - geometry::closest_point_on_segment(v, a, c).point)).transpose();
      }
    }
    // E_fL uses, per limb bone, the vertices with weight >= kActiveWeight: heat weights are nowhere
    // exactly 0, and the rest changes the targets by less than 1e-6 of the bone's radius
    limb_c_ = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>::Zero(n);
    limb_off_.assign(static_cast<std::size_t>(n) + 1, 0);
    limb_lb_.clear();
    limb_w_.clear();
    for (Eigen::Index i = 0; i < n; ++i) {
      for (std::size_t lb = 0; lb < limb_bones_.size(); ++lb) {
        const Scalar w = W_(i, limb_bones_[lb]);
        if (w < kActiveWeight) continue;
        limb_c_(i) += w;
        limb_lb_.push_back(static_cast<int>(lb));
        limb_w_.push_back(w);
      }
      limb_off_[static_cast<std::size_t>(i) + 1] = static_cast<int>(limb_w_.size());
    }
    ones_ = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>::Ones(n);
    // the five terms of Eq. 13, at fixed indices 0-4; user terms come after them
    using Vec = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
    const Positions<Scalar> zero = Positions<Scalar>::Zero(n, 3);
    const EnergyWeights<Scalar> w;
    sys_ = std::make_unique<EnergySystem<Scalar>>(n);
    pos_ = std::make_shared<WeightedTargets<Scalar>>(Vec::Ones(n), zero);
    head_ = std::make_shared<WeightedTargets<Scalar>>(W_.col(head_bone_), zero);
    limb_ = std::make_shared<WeightedTargets<Scalar>>(limb_c_, zero);
    smooth_ = std::make_shared<UmbrellaLaplacian<Scalar>>(vertex_adjacency(mesh_.F, mesh_.vertex_count()), Vec::Ones(n));
    emph_ = std::make_shared<WeightedTargets<Scalar>>(Vec::Zero(n), zero);
    t_pos_ = sys_->add("E_p", w.position, pos_);
    t_head_ = sys_->add("E_fH", w.head_sphere, head_);
    t_limb_ = sys_->add("E_fL", w.limb, limb_);
    t_smooth_ = sys_->add("E_s", w.smoothing, smooth_);
    t_emph_ = sys_->add("E_a", w.emphasis, emph_);
  }

  static bool same_sets(const std::vector<Emphasis<Scalar>>& a, const std::vector<Emphasis<Scalar>>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t k = 0; k < a.size(); ++k)
      if (a[k].factor != b[k].factor || a[k].vertices != b[k].vertices) return false;
    return true;
  }

  MeshData<Scalar> mesh_;
  Skeleton<Scalar> skel_;
  Matrix W_;
  std::vector<std::string> weight_warnings_;
  double weights_ms_ = 0;
  Eigen::Index head_bone_ = -1;
  static constexpr Scalar kActiveWeight = Scalar(1e-6);
  std::vector<Eigen::Index> limb_bones_;
  std::vector<int> limb_off_, limb_lb_;   // per vertex (CSR): the limb bones with weight >= kActiveWeight
  std::vector<Scalar> limb_w_;            // ... and those weights
  std::vector<Scalar> limb_t_, limb_d_;   // per entry: closest point parameter, distance (kept buffers)
  Positions<Scalar> vstar_, tH_, tL_;     // per-run buffers, kept (fresh memory is slow to touch)
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> cA_, ones_;
  Matrix E0_;
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> WWE_;  // [W, W o E] (#V by 2 #bones)
  bool wwe_ready_ = false;
  std::vector<Emphasis<Scalar>> stretch_cache_;
  Positions<Scalar> Q_body_, Q_head_, last_, last_skinned_;
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> limb_c_;
  std::unique_ptr<EnergySystem<Scalar>> sys_;
  std::size_t t_pos_ = 0, t_head_ = 1, t_limb_ = 2, t_smooth_ = 3, t_emph_ = 4;
  std::shared_ptr<WeightedTargets<Scalar>> pos_, head_, limb_, emph_;
  std::shared_ptr<UmbrellaLaplacian<Scalar>> smooth_;
};

/// @brief One call for the common case: heat weights, proportions, energies, one solve.
/// @tparam M any adapted mesh type (see mesh/traits.hpp)
/// @throws chibi::InvalidInput for invalid mesh, skeleton or parameters; chibi::SolverError.
template <class M, class Scalar>
StylizeResult<Scalar> stylize(const M& mesh, const Skeleton<Scalar>& skeleton, const StylizeParams<Scalar>& params = {}) {
  Stylizer<Scalar> s(to_mesh_data<Scalar>(mesh), skeleton);
  return s.run(params);
}

}  // namespace chibi
