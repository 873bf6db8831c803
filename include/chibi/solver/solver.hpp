#pragma once
/// @file solver/solver.hpp
/// @brief The two solvers of the one SPD system of Eq. 13, chosen by EnergySystem::set_solver:
/// direct (sparse LDL^T, factorization kept for a slider) and iterative (matrix-free block CG,
/// solver/block_cg.hpp, and its fused one-ring form, solver/one_ring_cg.hpp, warm-started).

namespace chibi {

/// @brief Which linear solver EnergySystem uses.
enum class SolverKind {
  direct,    ///< sparse LDL^T (Eigen SimplicialLDLT, AMD ordering), factorization kept
  iterative  ///< matrix-free conjugate gradients, Jacobi preconditioner, 3 columns per pass, warm-started
};

/// @brief Options of the iterative solver.
template <class Scalar>
struct IterativeOptions {
  /// relative residual |b - A x| / |b| per column; 1e-5 keeps the result within about 1e-5 of
  /// the model's size of the direct solve (README "Speed"); the bound asked is 1e-4
  Scalar tolerance = Scalar(1e-5);
  int max_iterations = 2000;
  /// earlier corrections (solution - v*) kept, up to 8, while the matrix stays the same: a solve
  /// starts from its warm start moved by the A-orthogonal projection of its error onto them (the
  /// fused one-ring path; README "Speed"); a value met before starts at its own solution. Each
  /// costs 48 bytes per vertex (the correction and its product with A); 0 (the default) turns it
  /// off: measured on every shared character, keeping made the Stylizer's re-solves slower (its
  /// passes on a ratio counted on the mesh and the limb profiles change the corrections), the
  /// armadillo's first rho_H change 39.5 -> 31.6 ms without (README "Speed")
  int recycle = 0;
};

}  // namespace chibi
