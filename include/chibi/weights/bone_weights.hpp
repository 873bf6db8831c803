#pragma once
/// @file weights/bone_weights.hpp
/// @brief The bone weights type and the options and statistics of heat_weights (weights/heat.hpp).

#include "chibi/timings.hpp"

#include <Eigen/Core>

#include <string>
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
  /// Threads for the visibility tests and the solve (>= 0; 0: chibi::thread_count()). The
  /// result does not depend on it.
  int threads = 0;
};

/// @brief What heat_weights did, for reports and profiling (milliseconds are wall-clock).
struct HeatWeightsStats {
  int vertices_without_visible_bone = 0;  ///< vertices that saw no bone (before any fallback)
  int components = 0;                     ///< connected components (vertices in no face count as one each)
  int fallback_components = 0;            ///< components that saw no bone (nearest bone used)
  int fallback_rows = 0;                  ///< rows all zero after clamping (nearest bone used)
  /// ms: assemble (cotangents, areas, sparse matrix, components, right-hand sides), visibility
  /// (AABB build + nearest visible bone of every vertex), analyze (AMD ordering + symbolic
  /// factorization), factorize (numeric sparse LDL^T), solve (all bones at once), finish
  /// (clamping, normalisation, fallbacks), total (the whole call)
  Timings timings_ms;
};

/// @brief Bone weights: row i holds the weights of vertex i.
template <class Scalar>
struct BoneWeights {
  /// #V by #bones, column b = skeleton.bones()[b]; every entry in [0, 1], every row sums to 1.
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> W;
  std::vector<std::string> warnings;  ///< fallbacks taken (see the file comment)
  HeatWeightsStats stats;
};

}  // namespace chibi
