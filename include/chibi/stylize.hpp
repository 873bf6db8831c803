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

#include "chibi/energy/sd_energy.hpp"
#include "chibi/geometry/parallel.hpp"
#include "chibi/mesh/low_pass.hpp"
#include "chibi/mesh/topology.hpp"
#include "chibi/skeleton/proportions.hpp"
#include "chibi/weights/head.hpp"
#include "chibi/weights/heat.hpp"
#include "chibi/weights/joint.hpp"
#include "chibi/weights/pieces.hpp"
#include "chibi/weights/skin.hpp"
#include "chibi/weights/trust.hpp"
#include "chibi/timings.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace chibi {

/// @brief Everything a user sets for one stylization.
template <class Scalar>
struct StylizeParams {
  ProportionParams<Scalar> proportions;                 ///< rho_H, rho_BF, delta_BH, up axis
  std::optional<Scalar> head_radius;                    ///< r_H of Eq. 7; default: the weighted mean distance
  EnergyWeights<Scalar> weights;                        ///< Eq. 13
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> importance;  ///< rho_v of Eq. 9 (#V, default all 1)
  /// The size of the details E_s smooths away, as a fraction of the bounding-box diagonal: E_s's
  /// weight is scaled by (detail_size * diagonal / h)^4, h the mesh's mean edge length, so the
  /// smoothing is the same on a mesh and on its subdivision (README "Decisions").
  /// 0: the paper's plain Eq. 9 (the same weight at every vertex, whatever the resolution).
  Scalar detail_size = Scalar(0.005);
  /// Fewer details (README decision "fewer details"): the input surface is low-passed once, before
  /// skinning (mesh/low_pass.hpp), with the length sigma = detail_reduction * the bounding-box
  /// diagonal: bumps of wavelength 2 pi sigma keep half their height, finer ones almost none. The
  /// slider's system is not touched. 0 (the default, by measurement: README): off, the input's
  /// details less what E_s smooths; 0.005 takes the armadillo's shell plates and scales away.
  Scalar detail_reduction = Scalar(0);
  /// The head's length as a fraction of the body's (the head bone's weight blends the two, and
  /// rho_v of `importance` scales both): 1 smooths the head like the body, 0 keeps its details.
  Scalar head_detail_reduction = Scalar(0.5);
  std::vector<Emphasis<Scalar>> stretch;      ///< marked sets with stretch factor S (Eq. 10)
  std::vector<Emphasis<Scalar>> enlarge;      ///< marked sets with enlarging factor S_E (Eq. 11-12)
  SolverKind solver = SolverKind::iterative;  ///< default by measurement, see README "Speed"
  /// weights of the user's terms (Stylizer::add_term) by name; a term not named keeps its weight
  std::map<std::string, Scalar> term_weights;
  /// move the pieces no bone passes through (eyes, teeth, a hat) rigidly with the surface they
  /// touch, scaled with it (weights/pieces.hpp); false leaves them to Eq. 13
  bool follow_loose_pieces = true;
  /// quadrupeds: rho_H is the body's length over the head's length along it (README decision),
  /// measured on the mesh like the report's mesh ratio; false: along the bone chain of Eq. 1
  bool quadruped_ratio_along_length = true;
  /// bipeds: rho_H is the height over the head's height, both measured on the mesh (the head:
  /// the vertices the head bone dominates, without what hangs below the chin; README decision),
  /// not over the head bone's length; false: Eq. 1 as printed, in head-bone lengths
  bool biped_ratio_on_mesh = true;
  /// The radial scale of the limb bones (hand and feet labels) is s_S^limb_radial_exponent, s_S the
  /// body's (Eq. 2): 1 is the paper (R_j = s_S on every bone but the head), 0 keeps the limbs'
  /// thickness; the default 1/2 thins them half as much as the body (in log scale), so limbs
  /// shortened more than the body come out stubby, not thin (README decision).
  Scalar limb_radial_exponent = Scalar(0.5);
  /// A limb bone shortened more than it is thinned (s_len / s_rad < 1) keeps the slopes of its
  /// profile: the skinned vertices' distance to the bone, less a line fitted to it along the bone
  /// (the taper), is scaled by (s_len / s_rad)^limb_profile_exponent, so the bumps along a limb
  /// are squashed in height as much as in length, not turned into ripple bands (README
  /// decision). 0: off (the paper).
  Scalar limb_profile_exponent = Scalar(1);
};

/// @brief Timings (ms), proportions and warnings of one run.
template <class Scalar>
struct StylizeReport {
  std::size_t vertices = 0, faces = 0;
  Timings timings_ms;  ///< weights, detail, deform, skin, targets, assemble, factorize, solve
  Proportions<Scalar> input, requested, achieved;  ///< of the skeleton (Eq. 1-2)
  /// The head ratio measured on the meshes: extent / the head's extent, along up (the length axis
  /// for a quadruped). The head is where the head bone's weight is the largest; a biped's without
  /// what hangs below its chin (weights/head.hpp), a quadruped's the whole region (both cut
  /// across the triangles, so a mesh and its subdivision agree).
  /// With rho_H counted on the mesh (the default) these are also input / achieved .head_ratio.
  Scalar mesh_input_head_ratio = 0, mesh_head_ratio = 0;
  SkeletonTrust<Scalar> trust;  ///< the skeleton against the mesh (weights/trust.hpp); findings also in warnings
  std::vector<std::string> warnings;
  bool refactorized = false;  ///< false when the kept factorization was re-used
  /// passes of the solve: 1, or up to 4 while a ratio counted on the mesh misses by > 0.5%
  int passes = 0;
  int iterations = 0;  ///< conjugate-gradient iterations over all passes (0: direct solver)
};

/// @brief The result of a stylization.
template <class Scalar>
struct StylizeResult {
  Positions<Scalar> V;                 ///< #V by 3 new positions (same connectivity)
  Positions<Scalar> skinned;           ///< #V by 3 skeleton-driven positions v* (Eq. 4, then the limb profiles)
  Skeleton<Scalar> deformed_skeleton;  ///< after Eq. 1-2
  std::vector<Scalar> bone_scale;      ///< per bone |B'|/|B|
  StylizeReport<Scalar> report;
};

/// @brief The staged stylizer: holds the mesh, skeleton, weights and the kept solver state.
/// run() follows Sec. 3 of the paper: deform the skeleton (Eq. 1-2), joint weights (Eq. 5 / 10),
/// skin (Eq. 4), the head, limb and enlarge targets (Eq. 7, 8, 11-12), the weights of Eq. 13,
/// one solve for x, y and z.
template <class Scalar>
class Stylizer {
 public:
  using Matrix = VertexBoneMatrix<Scalar>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  /// @brief Computes heat bone weights for the mesh and skeleton.
  /// @throws chibi::InvalidInput for an invalid mesh (empty, non-finite) or skeleton.
  Stylizer(MeshData<Scalar> mesh, Skeleton<Scalar> skeleton, const HeatWeightsOptions<Scalar>& heat = {})
      : mesh_(std::move(mesh)), skeleton_(std::move(skeleton)) {
    validate_inputs();
    const auto t0 = std::chrono::steady_clock::now();
    auto bw = heat_weights(mesh_, skeleton_, heat);
    weights_ms_ = elapsed_ms(t0);
    bone_weights_ = std::move(bw.W);
    weight_warnings_ = std::move(bw.warnings);
    precompute();
  }

  /// @brief Uses the caller's bone weights (#V by #bones, column b = skeleton.bones()[b]).
  /// @throws chibi::InvalidInput if W has the wrong shape, negative/non-finite entries or rows
  ///         that do not sum to 1.
  Stylizer(MeshData<Scalar> mesh, Skeleton<Scalar> skeleton, Matrix W)
      : mesh_(std::move(mesh)), skeleton_(std::move(skeleton)), bone_weights_(std::move(W)) {
    validate_inputs();
    validate_weights(bone_weights_, mesh_.V.rows(), static_cast<Eigen::Index>(skeleton_.bone_count()));
    precompute();
  }

  const MeshData<Scalar>& mesh() const { return mesh_; }
  const Skeleton<Scalar>& skeleton() const { return skeleton_; }
  /// @brief The bone weights (#V by #bones).
  const Matrix& weights() const { return bone_weights_; }
  /// @brief Warnings of the weight computation (fallbacks).
  const std::vector<std::string>& weight_warnings() const { return weight_warnings_; }
  /// @brief Whether the skeleton can be trusted with this mesh (check_skeleton on the bone weights,
  /// computed once here). The Stylizer runs either way: the caller decides.
  const SkeletonTrust<Scalar>& trust() const { return trust_; }
  /// @brief The loose pieces (weights/pieces.hpp) that follow their anchors after the solve.
  const std::vector<LoosePiece>& loose_pieces() const { return loose_pieces_; }
  /// @brief The energy of Eq. 13 (terms, weights, solver state); for inspection and extension.
  SdEnergy<Scalar>& energy() { return *energy_; }
  /// @brief The system behind energy().
  EnergySystem<Scalar>& system() { return energy_->system(); }

  /// @brief Adds a user-defined energy term, kept across runs. Its weight is changed through the
  /// handle or by name in StylizeParams::term_weights, like a built-in's.
  /// @throws as EnergySystem::add.
  TermHandle<Scalar> add_term(const std::string& name, Scalar weight, std::shared_ptr<EnergyTerm<Scalar>> term) {
    return energy_->add_term(name, weight, std::move(term));
  }

  /// @brief Stylizes with the given parameters, re-using the factorization when possible.
  /// @throws chibi::InvalidInput for meaningless parameters; chibi::SolverError if the solve fails.
  StylizeResult<Scalar> run(const StylizeParams<Scalar>& p) {
    StylizeResult<Scalar> res;
    run(p, res);
    return res;
  }

  /// @brief As run(p), into `out`. A slider that passes the same result every time re-uses its
  /// storage (fresh memory is slow to touch).
  /// @throws as run(p); `out` is then unspecified.
  void run(const StylizeParams<Scalar>& p, StylizeResult<Scalar>& out) {
    auto& rep = out.report;
    begin_report(rep);
    check_params(p);
    if (ratio_up_ != p.proportions.up) precompute_head_region(p.proportions.up);
    const double detail_ms = prepare_rest(p);
    const std::size_t warnings = rep.warnings.size();
    SkeletonDeformation<Scalar> def = pass(p, {}, out);
    // rho_H counted on the mesh (a biped's along up, a quadruped's along its length): while the mesh misses it by more
    // than 0.5%, up to three steps on the chain's rho_H (the same factorization, a warm start): the first scales chain
    // - 1 by the miss, the next are secant steps through the last two passes. A tolerance this tight keeps a mesh and
    // its subdivision within it of each other.
    const Scalar want = p.proportions.head_ratio;
    Scalar got = mesh_head_ratio(out.V), chain = def.requested.head_ratio;
    Scalar prev_got = 0, prev_chain = 0;
    for (int step = 0; step < 3; ++step) {
      if (!along_length_ || !std::isfinite(got) || !(got > Scalar(1)) || std::abs(got - want) <= Scalar(0.005) * want)
        break;
      Scalar next = 1 + (chain - 1) * (want - 1) / (got - 1);
      if (step > 0 && std::abs(got - prev_got) > Scalar(1e-3) * want) {
        const Scalar secant = chain + (want - got) * (chain - prev_chain) / (got - prev_got);
        // (a secant through two passes that barely moved the mesh reaches far: not past twice
        // the proportional step)
        if (std::isfinite(secant) && secant > Scalar(1) && std::abs(secant - chain) <= 2 * std::abs(next - chain))
          next = secant;
      }
      const Timings first = rep.timings_ms;
      const bool refactorized = rep.refactorized;
      rep.warnings.resize(warnings);
      prev_got = got;
      prev_chain = chain;
      def = pass(p, next, out);
      for (const auto& [k, v] : first) rep.timings_ms[k] += v;
      rep.refactorized = rep.refactorized || refactorized;
      got = mesh_head_ratio(out.V);
      chain = next;
    }
    rep.timings_ms["detail"] = detail_ms;  // (once, not per pass)
    end_report(def, got, out);
  }

 private:
  /// One pass of run(): Eq. 1-2 (with the chain's rho_H given, or from the parameters), Eq. 4,
  /// the targets, Eq. 13, the solve and the loose pieces.
  SkeletonDeformation<Scalar> pass(const StylizeParams<Scalar>& p, std::optional<Scalar> chain,
                                   StylizeResult<Scalar>& out) {
    auto& rep = out.report;
    auto t = std::chrono::steady_clock::now();
    // === Sec. 3.2: the proportions (Eq. 1-2)
    SkeletonDeformation<Scalar> def = deform(p, chain, rep);
    rep.timings_ms["deform"] = elapsed_ms(t);
    t = std::chrono::steady_clock::now();
    // === Sec. 3.3.1: joint weights (Eq. 5 / 10), then skin (Eq. 4)
    update_joint_weights(p.stretch);
    group_radial_ = {def.s_shoulder, Scalar(1), std::pow(def.s_shoulder, p.limb_radial_exponent)};
    for (const auto& u : neck_u_) {  // the neck from the body's girth to the head's, in log scale
      group_radial_.push_back(std::pow(def.s_shoulder, Scalar(1) - u.first));
      group_radial_.push_back(std::pow(def.s_shoulder, Scalar(1) - u.second));
    }
    skinning_.apply(def.deformed, group_radial_, skinned_);
    rep.timings_ms["skin"] = elapsed_ms(t);
    t = std::chrono::steady_clock::now();
    // === Sec. 3.3.2-3.3.4: targets of E_fH (Eq. 7), E_fL (Eq. 8), E_a (Eq. 11-12)
    head_targets(def.deformed, p.head_radius);
    limb_profile_factors(def, p);
    limb_radii(def.deformed);
    limb_targets();
    enlarge_targets(def, p.enlarge);
    // === Eq. 13: targets, importance and weights into the one system
    set_energy(p);
    rep.timings_ms["targets"] = elapsed_ms(t);
    // === one solve for x, y and z
    solve(out);
    if (p.follow_loose_pieces) follow_loose_pieces(loose_pieces_, rest_, out.V);
    return def;
  }

  // ---- checks

  void validate_inputs() {
    const char* fn = "stylize";
    if (mesh_.V.rows() == 0 || mesh_.F.rows() == 0)
      detail::fail(ErrorCode::invalid_mesh, fn, "the mesh is empty (", mesh_.V.rows(), " vertices, ", mesh_.F.rows(),
                   " faces)");
    for (Eigen::Index i = 0; i < mesh_.V.rows(); ++i)
      if (!mesh_.V.row(i).allFinite())
        detail::fail(ErrorCode::invalid_mesh, fn, "vertex ", i, " has a non-finite coordinate");
    // the energy squares lengths: beyond sqrt(max) / 1024 (1.3e151 in double, 1.8e16 in float) it
    // overflows (measured: the sample human stylizes at 1e150 and gives inf at 1e154)
    const Scalar limit = std::sqrt(std::numeric_limits<Scalar>::max()) / Scalar(1024);
    for (Eigen::Index i = 0; i < mesh_.V.rows(); ++i)
      if (!(mesh_.V.row(i).cwiseAbs().maxCoeff() <= limit))
        detail::fail(ErrorCode::invalid_mesh, fn, "vertex ", i, " has a coordinate of ",
                     mesh_.V.row(i).cwiseAbs().maxCoeff(), ", beyond the ", limit,
                     " the stylization can square in this precision; scale the mesh down");
    for (Eigen::Index f = 0; f < mesh_.F.rows(); ++f)
      for (int k = 0; k < 3; ++k)
        if (mesh_.F(f, k) < 0 || mesh_.F(f, k) >= mesh_.V.rows())
          detail::fail(ErrorCode::invalid_mesh, fn, "face ", f, " corner ", k, " references vertex ", mesh_.F(f, k),
                       " but the mesh has ", mesh_.V.rows(), " vertices");
    skeleton_.validate();
    for (const auto& j : skeleton_.joints)
      if (!(j.position.cwiseAbs().maxCoeff() <= limit))
        detail::fail(ErrorCode::invalid_skeleton, fn, "joint '", j.name, "' has a coordinate of ",
                     j.position.cwiseAbs().maxCoeff(), ", beyond the ", limit,
                     " the stylization can square in this precision; scale the mesh and skeleton down");
  }

  void check_params(const StylizeParams<Scalar>& p) {
    const char* fn = "stylize";
    const Eigen::Index n = mesh_.V.rows();
    if (p.importance.size() && p.importance.size() != n)
      detail::fail(ErrorCode::invalid_argument, fn, "importance has ", p.importance.size(), " values but the mesh has ",
                   n, " vertices");
    auto check_range = [&](Scalar x, const char* name, const char* range, Scalar hi) {  // [0, hi]
      if (!std::isfinite(x) || x < 0 || x > hi)
        detail::fail(ErrorCode::invalid_argument, fn, name, " must be in ", range, " (got ", x, ")");
    };
    check_range(p.detail_size, "detail_size", "[0, 0.5]", Scalar(0.5));
    check_range(p.limb_radial_exponent, "limb_radial_exponent", "[0, 4]", Scalar(4));
    check_range(p.limb_profile_exponent, "limb_profile_exponent", "[0, 4]", Scalar(4));
    check_range(p.detail_reduction, "detail_reduction", "[0, 0.1]", Scalar(0.1));
    check_range(p.head_detail_reduction, "head_detail_reduction", "[0, 1]", Scalar(1));
    for (Eigen::Index i = 0; i < p.importance.size(); ++i)
      if (!std::isfinite(p.importance(i)) || p.importance(i) < 0)
        detail::fail(ErrorCode::invalid_argument, fn, "importance of vertex ", i, " must be a number >= 0 (got ",
                     p.importance(i), ")");
    if (p.head_radius && (!std::isfinite(*p.head_radius) || !(*p.head_radius > 0)))
      detail::fail(ErrorCode::invalid_argument, fn, "head radius r_H must be a number > 0 (got ", *p.head_radius, ")");
    auto check_set = [&](const Emphasis<Scalar>& e, const char* what) {
      if (!std::isfinite(e.factor) || e.factor < 0)
        detail::fail(ErrorCode::invalid_argument, fn, what, " factor must be a number >= 0 (got ", e.factor, ")");
      for (int v : e.vertices)
        if (v < 0 || v >= n)
          detail::fail(ErrorCode::invalid_argument, fn, what, " set marks vertex ", v, " but the mesh has ", n,
                       " vertices");
    };
    for (const auto& e : p.stretch) check_set(e, "stretch");
    for (const auto& e : p.enlarge) check_set(e, "enlarge");
    for (const auto& [name, w] : p.term_weights)
      if (!energy_->term(name))
        detail::fail(ErrorCode::invalid_argument, fn, "term_weights names '", name,
                     "', which is no term of the system");
  }

  // ---- the stages of run()

  /// Fewer details: the rest shape the skeleton drives (Eq. 4, 5, 10-12) is the input low-passed
  /// with sigma = detail_reduction * diagonal (mesh/low_pass.hpp), rho_v = importance * ((1 - w_H)
  /// + w_H head^4) (the head's length head_detail_reduction times the body's); the loose pieces
  /// keep their input shape (they follow their anchors rigidly). Computed when these parameters
  /// change, so a slider pays nothing; the skinning and the joint weights are rebuilt with it.
  /// @return the time it took (ms; 0 when the kept rest shape was re-used)
  double prepare_rest(const StylizeParams<Scalar>& p) {
    const auto t = std::chrono::steady_clock::now();
    const bool same = rest_.rows() == mesh_.V.rows() && p.detail_reduction == rest_reduction_ &&
                      (p.detail_reduction == Scalar(0) ||
                       (p.head_detail_reduction == rest_head_ && p.importance.size() == rest_importance_.size() &&
                        p.importance == rest_importance_));
    if (same) return 0.0;
    if (p.detail_reduction > Scalar(0)) {
      const Scalar h4 = std::pow(p.head_detail_reduction, Scalar(4));
      Vector rho = Vector::Ones(mesh_.V.rows()) - (Scalar(1) - h4) * bone_weights_.col(head_bone_);
      if (p.importance.size()) rho = rho.cwiseProduct(p.importance);
      rest_ = low_pass(mesh_, p.detail_reduction * diagonal_, Vector(rho.cwiseMax(Scalar(0))));
      for (const auto& piece : loose_pieces_)
        for (int v : piece.vertices) rest_.row(v) = mesh_.V.row(v);
    } else {
      rest_ = mesh_.V;
    }
    rest_reduction_ = p.detail_reduction;
    rest_head_ = p.head_detail_reduction;
    rest_importance_ = p.importance;
    rest_joint_weights_ = joint_weights(rest_, skeleton_);
    skinning_ =
        Skinning<Scalar>(rest_, skeleton_, bone_weights_, rest_joint_weights_, radial_group_, radial_group_end_);
    stretch_cache_.clear();
    return elapsed_ms(t);
  }

  void begin_report(StylizeReport<Scalar>& rep) const {
    rep = StylizeReport<Scalar>{};
    rep.vertices = mesh_.vertex_count();
    rep.faces = mesh_.face_count();
    rep.warnings = weight_warnings_;
    rep.trust = trust_;
    for (const auto& f : trust_.findings) rep.warnings.push_back("untrusted skeleton: " + f.message);
  }

  /// Eq. 1-2: the deformed skeleton and its proportions.
  /// Eq. 1-2. rho_H counted on the mesh (the default: a biped's height over its head's height,
  /// a quadruped's length over its head's length along it) becomes the chain's: the parts but the
  /// head scale by k = (rho - 1) / (rho_mesh,in - 1), so the chain asks for
  /// 1 + k (rho_chain,in - 1); the report gives the mesh values back.
  SkeletonDeformation<Scalar> deform(const StylizeParams<Scalar>& p, std::optional<Scalar> chain,
                                     StylizeReport<Scalar>& rep) {
    ProportionParams<Scalar> prop = p.proportions;
    const Scalar chain_in = input_chain_ratio_, len_in = input_mesh_ratio_;
    const bool quad = skeleton_.kind == TemplateKind::quadruped;
    along_length_ = (quad ? p.quadruped_ratio_along_length : p.biped_ratio_on_mesh) && std::isfinite(len_in) &&
                    len_in > Scalar(1) && std::isfinite(chain_in) && chain_in > Scalar(1);
    if (along_length_) prop.head_ratio = chain ? *chain : 1 + (prop.head_ratio - 1) * (chain_in - 1) / (len_in - 1);
    SkeletonDeformation<Scalar> def = deform_skeleton(skeleton_, prop);
    for (const auto& w : def.warnings)  // the range warning is the user's value's, not the chain's
      if (!along_length_ || w.rfind("head ratio ", 0) != 0) rep.warnings.push_back(w);
    const Scalar rho = p.proportions.head_ratio;
    if (along_length_ && (rho < Scalar(1.5) || rho > Scalar(5)))
      rep.warnings.push_back(detail::cat("head ratio ", rho, " is outside the usual range [1.5, 5]"));
    if (along_length_ && rho > len_in)
      rep.warnings.push_back(detail::cat("head ratio ", rho, " is above the input's (", len_in,
                                         " on the mesh): the body is lengthened, the result less SD than the input"));
    rep.input = def.input;
    rep.requested = def.requested;
    rep.achieved = def.achieved;
    if (along_length_) {  // the length values: the chain's achieved one scaled as the chain was asked
      rep.input.head_ratio = len_in;
      rep.requested.head_ratio = p.proportions.head_ratio;
      rep.achieved.head_ratio =
          1 + (def.achieved.head_ratio - 1) * (p.proportions.head_ratio - 1) / (def.requested.head_ratio - 1);
    }
    return def;
  }

  /// Eq. 5, or Eq. 10 for the stretched sets: re-computed only when the sets change.
  void update_joint_weights(const std::vector<Emphasis<Scalar>>& stretch) {
    if (same_sets(stretch, stretch_cache_)) return;
    Matrix E = rest_joint_weights_;
    for (const auto& em : stretch) apply_stretch_emphasis(E, rest_, skeleton_, bone_weights_, em);
    skinning_.set_joint_weights(bone_weights_, E);
    stretch_cache_ = stretch;
  }

  /// Eq. 7: the head's vertices onto the sphere of radius r_H about the deformed head bone's middle.
  void head_targets(const Skeleton<Scalar>& deformed, const std::optional<Scalar>& head_radius) {
    const Eigen::Index n = mesh_.V.rows();
    const auto& hb = bones_[static_cast<std::size_t>(head_bone_)];
    const Vec3<Scalar> o = (deformed.joints[static_cast<std::size_t>(hb.parent)].position +
                            deformed.joints[static_cast<std::size_t>(hb.child)].position) /
                           Scalar(2);
    const auto wH = bone_weights_.col(head_bone_);
    Scalar rH = 0;
    if (head_radius) {
      rH = *head_radius;
    } else {
      Scalar sw = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        rH += wH(i) * (skinned_.row(i).transpose() - o).norm();
        sw += wH(i);
      }
      rH = sw > 0 ? rH / sw : Scalar(0);
    }
    head_targets_.resize(n, 3);
    geometry::parallel_blocks(n, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
      for (Eigen::Index i = b; i < e; ++i) {
        const Vec3<Scalar> d = skinned_.row(i).transpose() - o;
        const Scalar len = d.norm();
        if (wH(i) != Scalar(0) && len > Scalar(0))
          head_targets_.row(i) = (o + d * (rH / len)).transpose();
        else
          head_targets_.row(i) = skinned_.row(i);
      }
    });
  }

  /// Eq. 8, pass 1: the deformed limb bones, each limb vertex's closest point on them, and the
  /// weighted mean radius r_j of every limb bone (partial sums per fixed chunk, added in chunk
  /// order: deterministic). Each bone uses the vertices where its weight is >= kActiveWeight.
  void limb_radii(const Skeleton<Scalar>& deformed) {
    const std::size_t nl = limb_bones_.size();
    limb_start_.resize(nl);
    limb_end_.resize(nl);
    limb_dir_.resize(nl);
    limb_inv_length2_.resize(nl);
    for (std::size_t lb = 0; lb < nl; ++lb) {
      const auto& bb = bones_[static_cast<std::size_t>(limb_bones_[lb])];
      limb_start_[lb] = deformed.joints[static_cast<std::size_t>(bb.parent)].position;
      limb_end_[lb] = deformed.joints[static_cast<std::size_t>(bb.child)].position;
      limb_dir_[lb] = limb_end_[lb] - limb_start_[lb];
      const Scalar len2 = limb_dir_[lb].squaredNorm();
      limb_inv_length2_[lb] = len2 > Scalar(0) ? Scalar(1) / len2 : Scalar(0);
    }
    constexpr int kChunks = 8, kSums = 7;  // per bone: w d, w; the profile line's w, w t, w t^2, w d, w t d
    limb_entry_t_.resize(limb_entry_weight_.size());
    limb_entry_distance_.resize(limb_entry_weight_.size());
    if (profiles_on_) {
      profile_t_.resize(profile_w_.size());
      profile_d_.resize(profile_w_.size());
      profile_phi_.resize(profile_w_.size());
    }
    std::vector<Scalar> part(kSums * nl * kChunks, Scalar(0));
    geometry::parallel_chunks(mesh_.V.rows(), kChunks, [&](int chunk, std::ptrdiff_t b, std::ptrdiff_t e) {
      Scalar* pr = &part[kSums * nl * static_cast<std::size_t>(chunk)];
      for (Eigen::Index i = b; i < e; ++i) {
        const Vec3<Scalar> v = skinned_.row(i).transpose();
        for (int q = limb_entry_offset_[static_cast<std::size_t>(i)];
             q < limb_entry_offset_[static_cast<std::size_t>(i) + 1]; ++q) {
          const auto uq = static_cast<std::size_t>(q);
          const std::size_t lb = static_cast<std::size_t>(limb_entry_bone_[uq]);
          const Vec3<Scalar> rel = v - limb_start_[lb];
          const Scalar tu = rel.dot(limb_dir_[lb]) * limb_inv_length2_[lb];  // on the bone's line
          const Scalar t = std::clamp(tu, Scalar(0), Scalar(1));
          const Scalar d = (rel - t * limb_dir_[lb]).norm();
          limb_entry_t_[uq] = t;
          limb_entry_distance_[uq] = d;
          Scalar* a = pr + kSums * lb;
          a[0] += limb_entry_weight_[uq] * d;
          a[1] += limb_entry_weight_[uq];
          const int slot = profiles_on_ ? profile_slot_[uq] : -1;
          if (slot < 0 || profile_k_[lb] == Scalar(1)) continue;
          const auto us = static_cast<std::size_t>(slot);
          const Scalar du = t == tu ? d : (rel - tu * limb_dir_[lb]).norm();
          const Scalar phi = limb_profile_phi(lb, tu);
          profile_t_[us] = tu;
          profile_d_[us] = du;
          profile_phi_[us] = phi;
          const Scalar w = profile_w_[us] * vertex_area_(i) * phi;
          a[2] += w;
          a[3] += w * tu;
          a[4] += w * tu * tu;
          a[5] += w * du;
          a[6] += w * tu * du;
        }
      }
    });
    limb_radius_.assign(nl, Scalar(0));
    profile_a_.assign(nl, Scalar(0));
    profile_b_.assign(nl, Scalar(0));
    for (std::size_t lb = 0; lb < nl; ++lb) {
      Scalar a[kSums] = {0, 0, 0, 0, 0, 0, 0};
      for (int c = 0; c < kChunks; ++c)
        for (int m = 0; m < kSums; ++m) a[m] += part[kSums * (nl * static_cast<std::size_t>(c) + lb) + m];
      limb_radius_[lb] = a[1] > 0 ? a[0] / a[1] : Scalar(0);
      if (profile_k_[lb] != Scalar(1)) limb_profile_line(lb, a + 2);
    }
  }

  /// The limb profiles (StylizeParams::limb_profile_exponent), part 1: k_j = (s_len / s_rad)^e per
  /// limb bone, at most 1 (1: the bone is left alone). Per limb entry of a vertex the profiles use
  /// t and d, the parameter of its projection on the deformed bone's line and its distance to that
  /// line (not clamped to the bone), and a weight phi(t): 1 inside the bone; at an end joined to
  /// another limb bone (a knee, an elbow) from 1 at the end to 0 a tenth of the bone beyond it, so
  /// the two bones hand over smoothly; at a free end (the limb's root at the body, its tip) from 0
  /// at the end to 1 a tenth of the bone inside, so shoulders, hips, hands and feet keep their
  /// shape. limb_radii fits per bone the line r_j(t) = a + b t to the distances (least squares
  /// weighted by w_j, phi and the vertex's area, so a mesh and its subdivision fit the same line):
  /// the limb's taper, kept. limb_targets then moves each vertex, before its E_fL target, by the
  /// sum over its bones of w_j phi psi (k_j - 1) (d - r_j(t)) along its direction from the line;
  /// psi is 1 within half a radius of the line and 0 from a radius off it (that is another part:
  /// the trunk beside a shoulder, the head by a raised hand). Every factor is continuous in the
  /// positions, so a slider's small step makes a small change.
  void limb_profile_factors(const SkeletonDeformation<Scalar>& def, const StylizeParams<Scalar>& p) {
    const std::size_t nl = limb_bones_.size();
    profile_k_.assign(nl, Scalar(1));
    profiles_on_ = false;
    if (!(p.limb_profile_exponent > Scalar(0))) return;
    const Scalar s_rad = std::pow(def.s_shoulder, p.limb_radial_exponent);
    for (std::size_t lb = 0; lb < nl; ++lb) {
      const Scalar s_len = def.bone_scale[static_cast<std::size_t>(limb_bones_[lb])];
      if (s_rad > Scalar(0) && s_len < s_rad) {
        profile_k_[lb] = std::pow(s_len / s_rad, p.limb_profile_exponent);
        profiles_on_ = true;
      }
    }
  }

  static Scalar smoothstep(Scalar x) {
    x = std::clamp(x, Scalar(0), Scalar(1));
    return x * x * (Scalar(3) - Scalar(2) * x);
  }

  /// A limb entry's bone weight as the limb profiles count it: 0 under 0.01, w from 0.02 on,
  /// smooth between (heat weights reach far: 7.7 limb entries per vertex on the armadillo, 2.5
  /// of them at 0.01 or more; those under move a vertex by under 1% of its bump).
  static Scalar limb_profile_weight(Scalar w) { return w * smoothstep((w - Scalar(0.01)) / Scalar(0.01)); }

  /// A limb entry's phi at parameter t of limb bone lb's line (limb_profile_factors).
  Scalar limb_profile_phi(std::size_t lb, Scalar t) const {
    constexpr Scalar kRamp = Scalar(0.1);
    const Scalar lo = limb_start_shared_[lb] ? smoothstep(Scalar(1) + t / kRamp) : smoothstep(t / kRamp);
    const Scalar hi =
        limb_end_shared_[lb] ? smoothstep(Scalar(1) - (t - Scalar(1)) / kRamp) : smoothstep((Scalar(1) - t) / kRamp);
    return std::min(lo, hi);
  }

  /// The line of limb bone lb from its sums of w, w t, w t^2, w d, w t d (limb_radii).
  void limb_profile_line(std::size_t lb, const Scalar* a) {
    const Scalar det = a[0] * a[2] - a[1] * a[1];
    profile_a_[lb] = profile_b_[lb] = Scalar(0);
    if (!(a[0] > Scalar(0))) {
      profile_k_[lb] = Scalar(1);  // no vertex along the bone: nothing to squash
    } else if (det > Scalar(1e-12) * a[0] * a[0]) {
      profile_b_[lb] = (a[0] * a[4] - a[1] * a[3]) / det;
      profile_a_[lb] = (a[3] - profile_b_[lb] * a[1]) / a[0];
    } else {
      profile_a_[lb] = a[3] / a[0];  // all at one t: a constant
    }
  }

  /// The limb profiles' move of vertex i at v, its v* (limb_profile_factors; t, d and phi as
  /// limb_radii found them there).
  Vec3<Scalar> limb_profile_move(Eigen::Index i, const Vec3<Scalar>& v) const {
    Vec3<Scalar> move = Vec3<Scalar>::Zero();
    for (int q = profile_offset_[static_cast<std::size_t>(i)]; q < profile_offset_[static_cast<std::size_t>(i) + 1];
         ++q) {
      const auto us = static_cast<std::size_t>(q);
      const std::size_t lb = static_cast<std::size_t>(profile_bone_[us]);
      if (profile_k_[lb] == Scalar(1)) continue;
      const Scalar t = profile_t_[us], d = profile_d_[us], phi = profile_phi_[us];  // limb_radii's, at v
      const Scalar r = std::max(Scalar(0), profile_a_[lb] + profile_b_[lb] * t);
      if (!(phi > Scalar(0)) || !(d > Scalar(0)) || !(r > Scalar(0))) continue;
      const Scalar psi = smoothstep(Scalar(2) * (Scalar(1) - std::abs(d - r) / r));
      move += (profile_w_[us] * phi * psi * (profile_k_[lb] - Scalar(1)) * (d - r) / d) *
              (v - limb_start_[lb] - t * limb_dir_[lb]);
    }
    return move;
  }

  /// Eq. 8, pass 2: the targets of E_fL combined over limb bones, t = sum_j w_j p^j / sum_j w_j.
  void limb_targets() {
    const Eigen::Index n = mesh_.V.rows();
    limb_targets_.resize(n, 3);
    geometry::parallel_blocks(n, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
      for (Eigen::Index i = b; i < e; ++i) {
        Vec3<Scalar> v = skinned_.row(i).transpose();
        const Vec3<Scalar> move = profiles_on_ ? limb_profile_move(i, v) : Vec3<Scalar>::Zero();
        const bool moved = !move.isZero(Scalar(0));
        if (moved) {  // the limb profiles move v* before E_fL's target is made from it
          v += move;
          skinned_.row(i) = v.transpose();
        }
        if (!(limb_coefficient_(i) > Scalar(0))) {
          limb_targets_.row(i) = v.transpose();
          continue;
        }
        Vec3<Scalar> acc = Vec3<Scalar>::Zero();
        for (int q = limb_entry_offset_[static_cast<std::size_t>(i)];
             q < limb_entry_offset_[static_cast<std::size_t>(i) + 1]; ++q) {
          const auto uq = static_cast<std::size_t>(q);
          const std::size_t lb = static_cast<std::size_t>(limb_entry_bone_[uq]);
          const Vec3<Scalar> c = limb_point(lb, limb_entry_t_[uq]);
          const Scalar d = moved ? (v - c).norm() : limb_entry_distance_[uq];
          acc += limb_entry_weight_[uq] * (d > Scalar(0) ? Vec3<Scalar>(c + (v - c) * (limb_radius_[lb] / d)) : v);
        }
        limb_targets_.row(i) = (acc / limb_coefficient_(i)).transpose();
      }
    });
  }

  /// Eq. 11-12: per enlarged vertex the mean over its sets of sum_j w_j v^j_i.
  void enlarge_targets(const SkeletonDeformation<Scalar>& def, const std::vector<Emphasis<Scalar>>& enlarge) {
    enlarge_count_.setZero(mesh_.V.rows());
    if (enlarge.empty()) return;
    const Eigen::Index n = mesh_.V.rows(), nb = static_cast<Eigen::Index>(bones_.size());
    enlarge_targets_ = Positions<Scalar>::Zero(n, 3);
    for (const auto& em : enlarge) {
      const auto R = emphasis_radii(rest_, skeleton_, bone_weights_, em.vertices);
      for (std::size_t k = 0; k < em.vertices.size(); ++k) {
        const int i = em.vertices[k];
        const Vec3<Scalar> v = rest_.row(i).transpose();
        for (Eigen::Index b = 0; b < nb; ++b) {
          const Scalar w = bone_weights_(i, b);
          if (w == Scalar(0)) continue;
          const auto& bb = bones_[static_cast<std::size_t>(b)];
          const auto sp =
              geometry::closest_point_on_segment(v, skeleton_.joints[static_cast<std::size_t>(bb.parent)].position,
                                                 skeleton_.joints[static_cast<std::size_t>(bb.child)].position);
          const Scalar radial_scale = bone_radial(static_cast<std::size_t>(b), sp.t);  // R_j of Eq. 4
          const Scalar radial = radial_scale * (em.factor * R(static_cast<Eigen::Index>(k), b) + Scalar(1));
          enlarge_targets_.row(i) +=
              (w * skinned_bone_point<Scalar>(def.deformed.joints[static_cast<std::size_t>(bb.parent)].position,
                                              def.deformed.joints[static_cast<std::size_t>(bb.child)].position, sp.t,
                                              radial, v - sp.point))
                  .transpose();
        }
        enlarge_count_(i) += Scalar(1);
      }
    }
    for (Eigen::Index i = 0; i < n; ++i)
      enlarge_targets_.row(i) = enlarge_count_(i) > 0
                                    ? Eigen::Matrix<Scalar, 1, 3>(enlarge_targets_.row(i) / enlarge_count_(i))
                                    : Eigen::Matrix<Scalar, 1, 3>(skinned_.row(i));
  }

  /// Eq. 13: the targets, rho_v, the enlarged set and the weights (built-in and user terms).
  void set_energy(const StylizeParams<Scalar>& p) {
    smoothing_rho_ = p.importance.size() ? p.importance : ones_;
    if (p.detail_size > Scalar(0) && mean_edge_ > Scalar(0))
      smoothing_rho_ *= std::pow(p.detail_size * diagonal_ / mean_edge_, Scalar(4));
    energy_->set_importance(smoothing_rho_);
    energy_->set_targets(skinned_, head_targets_, limb_targets_);
    if (p.enlarge.empty())
      energy_->clear_enlarge();
    else
      energy_->set_enlarge(enlarge_count_, enlarge_targets_);
    energy_->set_weights(p.weights);
    for (const auto& [name, w] : p.term_weights) energy_->term(name).set_weight(w);
    energy_->system().set_solver(p.solver);
  }

  /// One solve for x, y and z, warm-started (iterative) from the last solution moved by the change of v*.
  void solve(StylizeResult<Scalar>& out) {
    auto& sys = energy_->system();
    auto& rep = out.report;
    rep.refactorized = sys.needs_factorization();
    if (rep.refactorized) sys.factorize();
    ++rep.passes;
    if (last_solution_.rows() == mesh_.V.rows())
      out.V = last_solution_ + (skinned_ - last_skinned_);
    else
      out.V = skinned_;
    sys.solve_into(out.V, &skinned_);
    rep.iterations += sys.iterations();
    if (!out.V.allFinite()) detail::fail(ErrorCode::solver_failure, "stylize", "the result has non-finite coordinates");
    last_skinned_ = skinned_;
    last_solution_ = out.V;
    const Timings& sys_ms = sys.timings_ms();
    rep.timings_ms["assemble"] = rep.refactorized ? sys_ms.at("assemble") : 0.0;
    rep.timings_ms["factorize"] = rep.refactorized ? sys_ms.at("factorize") : 0.0;
    rep.timings_ms["solve"] = sys_ms.at("rhs") + sys_ms.at("solve");
  }

  /// @param mesh_ratio mesh_head_ratio(out.V), measured by run()
  void end_report(const SkeletonDeformation<Scalar>& def, Scalar mesh_ratio, StylizeResult<Scalar>& out) const {
    auto& rep = out.report;
    rep.timings_ms["weights"] = weights_ms_;
    rep.mesh_input_head_ratio = input_mesh_ratio_;
    rep.mesh_head_ratio = mesh_ratio;
    // the mesh ratio is compared with the skeleton's directly, but for a quadruped whose rho_H is
    // along the bone chain of Eq. 1 (not its length), by the change from the input
    const bool biped = skeleton_.kind != TemplateKind::quadruped || along_length_;
    const Scalar skel = biped ? rep.achieved.head_ratio : rep.achieved.head_ratio / rep.input.head_ratio;
    const Scalar mesh = biped ? rep.mesh_head_ratio : rep.mesh_head_ratio / rep.mesh_input_head_ratio;
    if (std::isfinite(mesh) && mesh > 0 && std::abs(mesh - skel) > Scalar(0.1) * skel)
      rep.warnings.push_back(
          detail::cat("the output mesh's head ratio is ", rep.mesh_head_ratio, " (extent over the head's extent) but ",
                      "the skeleton's is ", rep.achieved.head_ratio,
                      ": the mesh did not follow the skeleton; check the head and neck joints (--hint, --skeleton)"));
    out.skinned = skinned_;
    out.deformed_skeleton = def.deformed;
    out.bone_scale = def.bone_scale;
  }

  /// extent / the head's extent along the ratio axis (see StylizeReport): head_span, the region's
  /// surface cut across the triangles; a biped's without what hangs below the chin, a quadruped's
  /// whole.
  Scalar mesh_head_ratio(const Positions<Scalar>& V) const {
    Scalar lo = std::numeric_limits<Scalar>::max(), hi = -lo;
    for (Eigen::Index i = 0; i < V.rows(); ++i) {
      const Scalar t = V.row(i).dot(ratio_axis_.transpose());
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    }
    // (a quadruped's head counted by whole vertices gained, on a mesh's subdivision, the
    // midpoints the head bone dominates beyond its last vertex: sample quadruped 0.42%)
    const HeadSpan<Scalar> s = head_span(V, head_faces_, head_margin_, ratio_axis_);
    const Scalar span = skeleton_.kind != TemplateKind::quadruped ? s.height() : s.top - s.lowest;
    return span > 0 ? (hi - lo) / span : Scalar(0);
  }

  /// The head region (the margin of the head bone's weight over the largest other) and the ratio
  /// axis: up, or for a quadruped the horizontal direction from the root joint to the head joint.
  void precompute_head_region(Axis up) {
    head_margin_ = head_margin<Scalar>(bone_weights_, head_bone_);
    {  // the faces head_span can see (a corner with margin >= 0): it skips the others anyway
      std::vector<Eigen::Index> keep;
      for (Eigen::Index f = 0; f < mesh_.F.rows(); ++f)
        for (int k = 0; k < 3; ++k)
          if (head_margin_[static_cast<std::size_t>(mesh_.F(f, k))] >= 0) {
            keep.push_back(f);
            break;
          }
      head_faces_.resize(static_cast<Eigen::Index>(keep.size()), 3);
      for (std::size_t k = 0; k < keep.size(); ++k)
        head_faces_.row(static_cast<Eigen::Index>(k)) = mesh_.F.row(keep[k]);
    }
    ratio_axis_ = axis_vector<Scalar>(up);
    if (skeleton_.kind == TemplateKind::quadruped) {
      const auto& head =
          skeleton_.joints[static_cast<std::size_t>(bones_[static_cast<std::size_t>(head_bone_)].child)].position;
      Vec3<Scalar> root = skeleton_.joints[0].position;
      for (const auto& j : skeleton_.joints)
        if (j.parent < 0) root = j.position;
      Vec3<Scalar> d = head - root;
      d -= d.dot(ratio_axis_) * ratio_axis_;
      if (d.norm() > Scalar(0)) ratio_axis_ = d.normalized();
    }
    ratio_up_ = up;
    input_mesh_ratio_ = mesh_head_ratio(mesh_.V);
    input_chain_ratio_ = measure_proportions(skeleton_).head_ratio;
  }

  // ---- set-up (once per Stylizer)

  void precompute() {
    bones_ = skeleton_.bones();
    const Eigen::Index n = mesh_.V.rows(), nb = static_cast<Eigen::Index>(bones_.size());
    head_bone_ = -1;
    limb_bones_.clear();
    radial_group_.assign(bones_.size(), kBodyGroup);
    for (Eigen::Index b = 0; b < nb; ++b) {
      const auto l = skeleton_.joints[static_cast<std::size_t>(bones_[static_cast<std::size_t>(b)].child)].label;
      if (l == BoneLabel::head) head_bone_ = b;
      if (l == BoneLabel::hand || l == BoneLabel::feet) {
        limb_bones_.push_back(b);
        radial_group_[static_cast<std::size_t>(b)] = kLimbGroup;
      }
    }
    limb_start_shared_.assign(limb_bones_.size(), 0);  // the ends joined to another limb bone
    limb_end_shared_.assign(limb_bones_.size(), 0);
    for (std::size_t a = 0; a < limb_bones_.size(); ++a)
      for (std::size_t c = 0; c < limb_bones_.size(); ++c) {
        const Bone& ba = bones_[static_cast<std::size_t>(limb_bones_[a])];
        const Bone& bc = bones_[static_cast<std::size_t>(limb_bones_[c])];
        if (a != c && ba.parent == bc.child) limb_start_shared_[a] = 1;
        if (a != c && ba.child == bc.parent) limb_end_shared_[a] = 1;
      }
    if (head_bone_ < 0)
      detail::fail(
          ErrorCode::invalid_skeleton, "stylize",
          "the skeleton has no head bone (no joint labelled head); Eq. 1 measures every proportion in head lengths");
    radial_group_[static_cast<std::size_t>(head_bone_)] = kHeadGroup;
    precompute_neck_groups();
    precompute_limb_entries();
    ones_ = Vector::Ones(n);
    precompute_edge_lengths();
    trust_ = check_skeleton(mesh_, skeleton_, bone_weights_);
    loose_pieces_ = find_loose_pieces(mesh_, skeleton_);
    enlarge_count_ = Vector::Zero(n);
    energy_ = std::make_unique<SdEnergy<Scalar>>(vertex_adjacency(mesh_.F, mesh_.vertex_count()),
                                                 Vector(bone_weights_.col(head_bone_)), limb_coefficient_);
  }

  /// The neck bones' radial scale runs from the body's (s_S) where the neck leaves the body to the
  /// head's (1) where it meets the head, so the head's base keeps the head's size: per neck bone,
  /// the fractions u0, u1 of the neck chain's length at its two ends and two radial groups.
  void precompute_neck_groups() {
    radial_group_end_.assign(bones_.size(), -1);
    neck_u_.clear();
    auto is_neck = [&](int j) {
      return j >= 0 && skeleton_.joints[static_cast<std::size_t>(j)].label == BoneLabel::neck;
    };
    for (std::size_t b = 0; b < bones_.size(); ++b) {
      const int child = bones_[b].child;
      if (!is_neck(child)) continue;
      Scalar before = 0, after = 0;
      for (int j = skeleton_.joints[static_cast<std::size_t>(child)].parent; is_neck(j);
           j = skeleton_.joints[static_cast<std::size_t>(j)].parent)
        before += skeleton_.bone_length(j);
      for (int j = child;;) {  // down the chain of neck bones (the first neck child)
        int next = -1;
        for (int c : skeleton_.children(j))
          if (is_neck(c)) {
            next = c;
            break;
          }
        if (next < 0) break;
        after += skeleton_.bone_length(next);
        j = next;
      }
      const Scalar l = skeleton_.bone_length(child), total = before + l + after;
      if (!(total > Scalar(0))) continue;
      radial_group_[b] = static_cast<int>(kFirstNeckGroup + 2 * neck_u_.size());
      radial_group_end_[b] = radial_group_[b] + 1;
      neck_u_.emplace_back(before / total, (before + l) / total);
    }
  }

  /// R_j of Eq. 4 for bone b at parameter t along it (the last pass's group scales).
  Scalar bone_radial(std::size_t b, Scalar t) const {
    const Scalar r0 = group_radial_[static_cast<std::size_t>(radial_group_[b])];
    if (radial_group_end_[b] < 0) return r0;
    return (Scalar(1) - t) * r0 + t * group_radial_[static_cast<std::size_t>(radial_group_end_[b])];
  }

  /// E_fL uses, per limb bone, the vertices with weight >= kActiveWeight: heat weights are nowhere
  /// exactly 0, and the rest changes the targets by less than 1e-6 of the bone's radius.
  void precompute_limb_entries() {
    const Eigen::Index n = mesh_.V.rows();
    limb_coefficient_ = Vector::Zero(n);
    limb_entry_offset_.assign(static_cast<std::size_t>(n) + 1, 0);
    limb_entry_bone_.clear();
    limb_entry_weight_.clear();
    for (Eigen::Index i = 0; i < n; ++i) {
      for (std::size_t lb = 0; lb < limb_bones_.size(); ++lb) {
        const Scalar w = bone_weights_(i, limb_bones_[lb]);
        if (w < kActiveWeight) continue;
        limb_coefficient_(i) += w;
        limb_entry_bone_.push_back(static_cast<int>(lb));
        limb_entry_weight_.push_back(w);
      }
      limb_entry_offset_[static_cast<std::size_t>(i) + 1] = static_cast<int>(limb_entry_weight_.size());
    }
    // the limb profiles' entries: those of weight 0.01 or more, with their slots
    profile_slot_.assign(limb_entry_weight_.size(), -1);
    profile_offset_.assign(static_cast<std::size_t>(n) + 1, 0);
    profile_bone_.clear();
    profile_w_.clear();
    for (Eigen::Index i = 0; i < n; ++i) {
      for (int q = limb_entry_offset_[static_cast<std::size_t>(i)];
           q < limb_entry_offset_[static_cast<std::size_t>(i) + 1]; ++q) {
        const Scalar w = limb_profile_weight(limb_entry_weight_[static_cast<std::size_t>(q)]);
        if (w == Scalar(0)) continue;
        profile_slot_[static_cast<std::size_t>(q)] = static_cast<int>(profile_w_.size());
        profile_bone_.push_back(limb_entry_bone_[static_cast<std::size_t>(q)]);
        profile_w_.push_back(w);
      }
      profile_offset_[static_cast<std::size_t>(i) + 1] = static_cast<int>(profile_w_.size());
    }
  }

  /// The mean edge length and the bounding-box diagonal, for the resolution-independent E_s; each
  /// vertex's area (a third of its triangles'), for the limb profiles' line fit.
  void precompute_edge_lengths() {
    vertex_area_ = Vector::Zero(mesh_.V.rows());
    for (Eigen::Index f = 0; f < mesh_.F.rows(); ++f) {
      const Vec3<Scalar> a = mesh_.V.row(mesh_.F(f, 0)), b = mesh_.V.row(mesh_.F(f, 1)), c = mesh_.V.row(mesh_.F(f, 2));
      const Scalar third = (b - a).cross(c - a).norm() / Scalar(6);
      for (int k = 0; k < 3; ++k) vertex_area_(mesh_.F(f, k)) += third;
    }
    diagonal_ = (mesh_.V.colwise().maxCoeff() - mesh_.V.colwise().minCoeff()).norm();
    Scalar sum = 0;
    for (Eigen::Index f = 0; f < mesh_.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) sum += (mesh_.V.row(mesh_.F(f, k)) - mesh_.V.row(mesh_.F(f, (k + 1) % 3))).norm();
    mean_edge_ = mesh_.F.rows() > 0 ? sum / Scalar(3 * mesh_.F.rows()) : Scalar(0);
  }

  Vec3<Scalar> limb_point(std::size_t lb, Scalar t) const {
    return t <= Scalar(0) ? limb_start_[lb]
                          : (t >= Scalar(1) ? limb_end_[lb] : Vec3<Scalar>(limb_start_[lb] + t * limb_dir_[lb]));
  }

  static bool same_sets(const std::vector<Emphasis<Scalar>>& a, const std::vector<Emphasis<Scalar>>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t k = 0; k < a.size(); ++k)
      if (a[k].factor != b[k].factor || a[k].vertices != b[k].vertices) return false;
    return true;
  }

  static constexpr Scalar kActiveWeight = Scalar(1e-6);

  // inputs and what is computed once
  MeshData<Scalar> mesh_;
  Skeleton<Scalar> skeleton_;
  std::vector<Bone> bones_;
  Matrix bone_weights_;        // W, #V by #bones
  Matrix rest_joint_weights_;  // E of Eq. 5, #V by #bones
  std::vector<std::string> weight_warnings_;
  SkeletonTrust<Scalar> trust_;           // check_skeleton of the skeleton, mesh and weights
  std::vector<LoosePiece> loose_pieces_;  // find_loose_pieces: moved with their anchors after the solve
  bool along_length_ = false;             // this run's rho_H is a quadruped's along its length (deform())
  Scalar input_mesh_ratio_ = 0;           // mesh_head_ratio of the input (precompute_head_region)
  Scalar input_chain_ratio_ = 0;          // rho_H of the input skeleton along its chain (Eq. 1)
  double weights_ms_ = 0;
  Eigen::Index head_bone_ = -1;
  std::vector<Eigen::Index> limb_bones_;                   // hand and feet bones
  std::vector<char> limb_start_shared_, limb_end_shared_;  // per limb bone: that end meets another limb bone
  std::vector<Scalar> profile_k_, profile_a_, profile_b_;  // per limb bone: the limb profiles' k and line
  bool profiles_on_ = false;                               // a limb bone has k < 1 in this pass
  // the limb profiles' entries (limb entries of weight >= 0.01), per vertex from profile_offset_:
  // bone, weight (limb_profile_weight) and this pass's t, d, phi; profile_slot_: per limb entry, its slot or -1
  std::vector<int> profile_offset_, profile_bone_, profile_slot_;
  std::vector<Scalar> profile_w_, profile_t_, profile_d_, profile_phi_;
  // radial groups of Eq. 4 (R_j): the body s_S, the head 1, the limbs s_S^limb_radial_exponent,
  // then two per neck bone (its parent and child ends); pass() fills group_radial_ in this order
  static constexpr int kBodyGroup = 0, kHeadGroup = 1, kLimbGroup = 2, kFirstNeckGroup = 3;
  std::vector<int> radial_group_;                  // per bone: its group (its parent end's for a neck bone)
  std::vector<int> radial_group_end_;              // per bone: -1, or the neck bone's child-end group
  std::vector<std::pair<Scalar, Scalar>> neck_u_;  // per neck bone: its ends' fractions of the neck
  std::vector<Scalar> group_radial_;               // R_j of each group in the last pass
  Skinning<Scalar> skinning_;                      // Eq. 4
  std::vector<Emphasis<Scalar>> stretch_cache_;
  std::unique_ptr<SdEnergy<Scalar>> energy_;  // Eq. 13
  Vector ones_, smoothing_rho_, vertex_area_;
  // the rest shape Eq. 4 skins (prepare_rest) and the parameters it was made with
  Positions<Scalar> rest_;
  Scalar rest_reduction_ = -1, rest_head_ = -1;
  Vector rest_importance_;
  Scalar diagonal_ = 0, mean_edge_ = 0;
  Triangles head_faces_;             // the faces with a corner where head_margin_ >= 0
  std::vector<Scalar> head_margin_;  // per vertex: the head bone's weight less the largest other
  Vec3<Scalar> ratio_axis_ = Vec3<Scalar>::UnitY();
  std::optional<Axis> ratio_up_;  // the up axis head_margin_ and ratio_axis_ were made for  // of the input:
                                  // bounding-box diagonal, mean edge length
  // E_fL's limb entries (CSR per vertex): the limb bones with weight >= kActiveWeight, their weights
  std::vector<int> limb_entry_offset_, limb_entry_bone_;
  std::vector<Scalar> limb_entry_weight_;
  Vector limb_coefficient_;  // per vertex, the sum of its limb entries' weights
  // per run (kept: fresh memory is slow to touch)
  std::vector<Vec3<Scalar>> limb_start_, limb_end_, limb_dir_;
  std::vector<Scalar> limb_inv_length2_, limb_radius_;
  std::vector<Scalar> limb_entry_t_, limb_entry_distance_;  // closest-point parameter and distance per entry
  Positions<Scalar> skinned_, head_targets_, limb_targets_, enlarge_targets_;
  Vector enlarge_count_;
  Positions<Scalar> last_solution_, last_skinned_;
};

/// @brief One call for the common case: heat weights, proportions, energies, one solve.
/// @tparam M any adapted mesh type (see mesh/traits.hpp)
/// @throws chibi::InvalidInput for invalid mesh, skeleton or parameters; chibi::SolverError.
template <class M, class Scalar>
StylizeResult<Scalar> stylize(const M& mesh, const Skeleton<Scalar>& skeleton,
                              const StylizeParams<Scalar>& params = {}) {
  Stylizer<Scalar> s(to_mesh_data<Scalar>(mesh), skeleton);
  return s.run(params);
}

}  // namespace chibi
