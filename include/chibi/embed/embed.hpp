#pragma once
/// @file embed/embed.hpp
/// @brief Automatic skeleton embedding: fits the human or quadruped template of Fig. 3 (Shen et
///        al. 2012; skeleton/templates.hpp) to a mesh, "extremities first".
///
/// How it works: the mesh is voxelized (about 96 cells along its longest side) by the
/// generalized winding number (Jacobson et al. 2013), so holes, several pieces and
/// self-overlaps are fine: per-axis signed crossing counts give the winding number wherever the
/// six axis directions agree, and a Barnes-Hut tree evaluates it where they do not (near holes).
/// A Euclidean distance transform gives each cell its distance to the surface, and a TEASAR-style
/// curve skeleton (Sato et al. 2000: shortest paths that favour the middle of the solid, from the
/// farthest uncovered cell to the skeleton, until every cell is covered) gives a tree whose leaves
/// are the extremities. Every choice of feet, hands and head (human) or four feet, head and tail
/// (quadruped) among the most important leaves is scored against the template (feet low, limbs
/// of equal lengths in pairs, symmetric about the body, a neck, proportions in wide bands); the
/// best one fixes where the limbs meet the body. The other joints are put along the centred paths
/// from the head at features (the crotch, where an arm's section takes in the torso, the narrowest
/// point of the neck, the ankle height, a limb's bend) or at anatomical fractions, and centred in
/// the solid's cross-section. The front is the direction from the hind to the front legs
/// (quadruped) or is voted from the feet, knees, hands and face (human); left = up x front. On a
/// mirror-symmetric mesh the pairs are mirrored onto each other. Every joint is then checked to be
/// inside the mesh (winding number) and the proportions to be sane; otherwise chibi::embed throws.
///
/// Axes: the mesh's own; the result is in mesh coordinates. The templates face +Z with +Y up, so
/// the character's left is up x front (+X for up +Y and front +Z).

#include "chibi/embed/detail/pipeline.hpp"
#include "chibi/error.hpp"
#include "chibi/geometry/axis.hpp"
#include "chibi/mesh/traits.hpp"
#include "chibi/skeleton/skeleton.hpp"
#include "chibi/skeleton/templates.hpp"
#include "chibi/timings.hpp"

#include <Eigen/Core>

#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace chibi {

/// @brief Whether a quadruped gets the template's "tail" joint.
enum class TailMode { automatic, on, off };

/// @brief Options of embed(). Positions are in mesh coordinates.
template <class Scalar>
struct EmbedOptions {
  Axis up = Axis::pos_y;      ///< the character's up
  std::optional<Axis> front;  ///< the way it faces (perpendicular to up); detected when empty
  /// joint name (of the template) -> position the user fixes; the other joints are found
  std::map<std::string, Vec3<Scalar>> hints;
  TailMode tail = TailMode::automatic;  ///< quadruped only: automatic = a tail when one is found
  int resolution = 96;                  ///< voxel cells along the longest side of the bounding box, [32, 256]
  bool symmetrize = true;               ///< on a mirror-symmetric mesh, mirror the left/right joints onto each other
};

/// @brief The result of embed(): the skeleton and how it was found.
template <class Scalar>
struct EmbedResult {
  Skeleton<Scalar> skeleton;  ///< joints, parents and labels of the chosen template, in mesh coordinates
  TemplateKind chosen = TemplateKind::human;
  std::string why;  ///< why this template ("requested" when it was given)
  Vec3<Scalar> up = Vec3<Scalar>::UnitY(), front = Vec3<Scalar>::UnitZ(),
               left = Vec3<Scalar>::UnitX();  ///< unit, mesh coordinates
  std::string front_source;                   ///< "given" or "detected (...)" with the cues
  double quality = 0;                         ///< 0..1, exp(-cost / 4) of the template fit
  double cost = 0;                            ///< the fit's score (lower is better; embed() refuses high ones)
  double symmetry = 0;                        ///< fraction of the solid that mirrors onto itself about the body's plane
  bool symmetrized = false;                   ///< the left/right joints were mirrored onto each other
  std::vector<std::string> warnings;
  /// ms: winding_tree (the winding-number hierarchy), voxelize (inside/outside, distance
  /// transform, solid graph), skeleton (curve skeleton), fit (template choice, joints, checks), total
  Timings timings_ms;
  std::array<int, 3> grid{{0, 0, 0}};  ///< voxel grid size
  std::size_t solid_cells = 0;         ///< inside cells
  std::size_t ambiguous_cells = 0;     ///< cells whose winding number the tree evaluated (holes)
  int pieces = 0;                      ///< separate pieces of the solid
  std::size_t leaves = 0;              ///< extremities of the curve skeleton
};

namespace detail {

/// @brief Rotation (a signed permutation) taking mesh coordinates to the canonical frame
///        (up -> +Y, front -> +Z when given).
inline Eigen::Matrix3d embed_frame(Axis up, std::optional<Axis> front) {
  const Eigen::Vector3d u = axis_vector<double>(up);
  Eigen::Vector3d f;
  if (front) {
    f = axis_vector<double>(*front);
  } else {
    // a fixed perpendicular axis (the front is detected later): +Z, or -Y for a Z-up mesh
    const int i = static_cast<int>(up) / 2;
    f = i == 2 ? Eigen::Vector3d(-Eigen::Vector3d::UnitY()) : Eigen::Vector3d::UnitZ();
  }
  Eigen::Matrix3d R;
  R.row(0) = u.cross(f).transpose();  // canonical +X (left)
  R.row(1) = u.transpose();           // canonical +Y (up)
  R.row(2) = f.transpose();           // canonical +Z
  return R;
}

template <class Scalar>
EmbedResult<Scalar> embed_impl(const MeshData<Scalar>& mesh, TemplateKind kind, const EmbedOptions<Scalar>& opts) {
  const auto t0 = std::chrono::steady_clock::now();
  const char* fn = "embed";
  if (mesh.V.rows() == 0 || mesh.F.rows() == 0)
    fail(ErrorCode::invalid_mesh, fn, "the mesh is empty (", mesh.V.rows(), " vertices, ", mesh.F.rows(), " faces)");
  if (opts.resolution < 32 || opts.resolution > 256)
    fail(ErrorCode::invalid_argument, fn, "EmbedOptions::resolution must be in [32, 256] (got ", opts.resolution, ")");
  if (opts.front && static_cast<int>(*opts.front) / 2 == static_cast<int>(opts.up) / 2)
    fail(ErrorCode::invalid_argument, fn, "the front axis (", to_string(*opts.front),
         ") must be perpendicular to the up axis (", to_string(opts.up), ")");
  const Eigen::Matrix3d R = embed_frame(opts.up, opts.front);
  // === validate, into the canonical frame
  std::vector<std::array<int, 3>> F(static_cast<std::size_t>(mesh.F.rows()));
  std::vector<char> used(static_cast<std::size_t>(mesh.V.rows()), 0);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.F(f, k);
      if (v < 0 || v >= mesh.V.rows())
        fail(ErrorCode::invalid_mesh, fn, "face ", f, " corner ", k, " references vertex ", v, " but the mesh has ",
             mesh.V.rows(), " vertices");
      F[static_cast<std::size_t>(f)][static_cast<std::size_t>(k)] = v;
      used[static_cast<std::size_t>(v)] = 1;
    }
  std::vector<Eigen::Vector3d> V(static_cast<std::size_t>(mesh.V.rows()));
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    const Eigen::Vector3d p = mesh.V.row(i).template cast<double>().transpose();
    if (!p.allFinite()) fail(ErrorCode::invalid_mesh, fn, "vertex ", i, " has a non-finite coordinate");
    V[static_cast<std::size_t>(i)] = R * p;
  }
  // a vertex in no face takes no part (it would stretch the boxes below)
  const Eigen::Vector3d first_corner = V[static_cast<std::size_t>(F[0][0])];
  for (std::size_t i = 0; i < V.size(); ++i)
    if (!used[i]) V[i] = first_corner;
  // === scale: by a power of two (exact) when the coordinates are so large or the mesh so small
  // that squares, volumes or cell counts would overflow or underflow; the result is scaled back
  double big = 0;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& p : V) {
    big = std::max(big, p.cwiseAbs().maxCoeff());
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double kLarge = std::ldexp(1.0, 64), kSmall = std::ldexp(1.0, -64);
  const double ext_max = (0.5 * hi - 0.5 * lo).maxCoeff() * 2;  // halves first: no overflow near DBL_MAX
  double scale = 1;
  if (big > kLarge)
    scale = std::ldexp(1.0, -std::ilogb(big));
  else if (ext_max > 0 && ext_max < kSmall)
    scale = std::ldexp(1.0, std::min(-std::ilogb(ext_max), 64 - std::ilogb(big)));  // big > 0 here
  if (scale != 1) {
    for (auto& p : V) p *= scale;
    lo *= scale;
    hi *= scale;
  }
  // a flat (or degenerate) mesh encloses no volume: nothing to voxelize, no inside for the joints
  {
    const Eigen::Vector3d ext = hi - lo;
    if (!(ext.maxCoeff() > 0) || !(ext.minCoeff() > 1e-3 * ext.maxCoeff())) {
      const Eigen::Vector3d e = ext / scale;
      const std::string cause = sparse_mesh_cause(V, F, scale);
      if (!cause.empty())
        fail(ErrorCode::embedding_failed, "embed", "the mesh's bounding box is thin (", e.x(), " by ", e.y(), " by ",
             e.z(), ") because ", cause, embed_advice());
      fail(ErrorCode::embedding_failed, "embed", "the mesh is flat or degenerate (bounding box ", e.x(), " by ", e.y(),
           " by ", e.z(),
           "): it encloses no volume, so no skeleton can be placed inside it; give one with --skeleton (chibify) or "
           "build the Stylizer with your own skeleton");
    }
  }
  EmbedJob job;
  job.kind = kind;
  job.tail = opts.tail == TailMode::automatic ? -1 : (opts.tail == TailMode::on ? 1 : 0);
  job.resolution = opts.resolution;
  job.symmetrize = opts.symmetrize;
  job.scale = scale;
  if (opts.front) job.front = Eigen::Vector3d::UnitZ();
  const Skeleton<double> tmpl_h = human_template<double>(), tmpl_q = quadruped_template<double>(true);
  for (const auto& [name, pos] : opts.hints) {
    if (tmpl_h.find(name) < 0 && tmpl_q.find(name) < 0)
      fail(ErrorCode::invalid_argument, fn, "hint '", name, "' is not a joint of the human or quadruped template");
    const Eigen::Vector3d p = pos.template cast<double>();
    if (!p.allFinite()) fail(ErrorCode::invalid_argument, fn, "hint '", name, "' has a non-finite position");
    job.hints.push_back({name, scale * (R * p)});
  }
  const EmbedOutcome o = run_embedding(V, F, job);

  EmbedResult<Scalar> r;
  const Skeleton<double> tmpl = o.kind == TemplateKind::human ? tmpl_h : quadruped_template<double>(o.tail);
  Skeleton<Scalar> sk = tmpl.template cast<Scalar>();
  for (auto& j : sk.joints) {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (const auto& x : o.joints)
      if (x.first == j.name) p = x.second;
    j.position = (R.transpose() * (p / scale)).template cast<Scalar>();
  }
  sk.validate();
  r.skeleton = sk;
  r.chosen = o.kind;
  r.why = o.why;
  r.up = axis_vector<Scalar>(opts.up);
  r.front = (R.transpose() * o.front).template cast<Scalar>();
  r.left = (R.transpose() * o.left).template cast<Scalar>();
  r.front_source = o.front_source;
  r.quality = o.quality;
  r.cost = o.cost;
  r.symmetry = o.symmetry;
  r.symmetrized = o.symmetrized;
  r.warnings = o.warnings;
  r.timings_ms["winding_tree"] = o.t_tree;
  r.timings_ms["voxelize"] = o.t_voxels;
  r.timings_ms["skeleton"] = o.t_skeleton;
  r.timings_ms["fit"] = o.t_fit;
  r.grid = o.grid;
  r.solid_cells = o.solid_cells;
  r.ambiguous_cells = o.ambiguous_cells;
  r.pieces = o.pieces;
  r.leaves = o.leaves;
  r.timings_ms["total"] = elapsed_ms(t0);
  return r;
}

}  // namespace detail

/// @brief Embeds the human or quadruped template into a mesh (see the file comment).
/// @tparam M any adapted mesh (see mesh/traits.hpp); Scalar its scalar type
/// @param[in] mesh #V by 3 positions, #F by 3 triangles; may be open, have several pieces or
///            overlap itself (inside is where the generalized winding number exceeds 1/2)
/// @param[in] kind human, quadruped, or automatic to choose from the shape (EmbedResult::why says why)
/// @param[in] opts up axis, optional front axis, joint hints, tail, resolution, symmetrization
/// @return the skeleton (exactly the joints, parents and labels of human_template() or
///         quadruped_template(tail)) in mesh coordinates, with the frame, diagnostics and timings
/// @throws chibi::InvalidInput (invalid_mesh) for an empty mesh, an index out of range or a
///         non-finite vertex; (invalid_argument) for TemplateKind::custom, a resolution out of
///         [32, 256], a front axis not perpendicular to up, or a hint naming no template joint.
/// @throws chibi::Error (embedding_failed) when no trustworthy embedding is found (no plausible
///         layout, a joint outside the mesh, absurd proportions); the message says what to try.
template <class M, class Scalar = mesh_scalar_t<M>>
EmbedResult<Scalar> embed(const M& mesh, TemplateKind kind = TemplateKind::automatic,
                          const EmbedOptions<Scalar>& opts = {}) {
  if (kind == TemplateKind::custom)
    fail(ErrorCode::invalid_argument, "embed",
         "TemplateKind::custom is not a template to embed (use human, quadruped or automatic)");
  if constexpr (std::is_same_v<M, MeshData<Scalar>>)
    return detail::embed_impl(mesh, kind, opts);
  else
    return detail::embed_impl(to_mesh_data<Scalar>(mesh), kind, opts);
}

/// @brief A multi-line text report of an embedding: template and why, frame, warnings, timings,
///        then one "name x y z" line per joint (for inspection and debugging).
template <class Scalar>
std::string embed_report(const EmbedResult<Scalar>& r) {
  std::ostringstream os;
  os.precision(6);
  os << "template " << to_string(r.chosen) << " (" << r.why << ")\n";
  os << "up " << r.up.transpose() << "  front " << r.front.transpose() << " [" << r.front_source << "]  left "
     << r.left.transpose() << "\n";
  os << "quality " << r.quality << "  cost " << r.cost << "  symmetry " << r.symmetry
     << (r.symmetrized ? " (mirrored)" : "") << "\n";
  os << "grid " << r.grid[0] << "x" << r.grid[1] << "x" << r.grid[2] << "  solid " << r.solid_cells << "  ambiguous "
     << r.ambiguous_cells << "  pieces " << r.pieces << "  leaves " << r.leaves << "\n";
  os << "ms:";
  for (const auto& [stage, ms] : r.timings_ms) os << " " << stage << " " << ms;
  os << "\n";
  for (const auto& w : r.warnings) os << "warning: " << w << "\n";
  for (const auto& j : r.skeleton.joints)
    os << j.name << " " << j.position.x() << " " << j.position.y() << " " << j.position.z() << "\n";
  return os.str();
}

}  // namespace chibi
