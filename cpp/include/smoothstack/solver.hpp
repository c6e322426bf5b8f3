// The strict hierarchy of eq. 5-8 as a solver: a Cascade (cascade.hpp) over the levels,
// optionally under bounds on qdot at level 0 (limits.hpp).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "smoothstack/cascade.hpp"
#include "smoothstack/inequality_cascade.hpp"
#include "smoothstack/limits.hpp"

namespace smoothstack {

/// Options shared by the solvers.
struct SolverOptions {
  double damping = 0.0;           ///< delta of eq. 7, for every level without its own
  double rank_threshold = 1e-10;  ///< singular values below threshold * ||J_i|| count as zero
  /// K of the fading null space (cascade.hpp): a damped level hands its directions with
  /// sigma^2 < K delta down to the levels below, weighted by (1 - sigma^2 / (K delta))^2, so
  /// that q̇ stays continuous when a damped level's rank changes (a bound holding a joint at a
  /// singularity, then releasing it); a pass that fades ends with the minimum-norm level made
  /// explicit (eq. 6 is no longer implicit on a faded basis). 0: off, eq. 8 with the exact
  /// null space. Not yet with inequality rows (InvalidInput).
  double null_space_fade = 0.0;
};

/// The strict hierarchy of eq. 5 (damped: eq. 8), minimum norm (eq. 6) or minimum W-norm.
class HierarchicalSolver {
 public:
  explicit HierarchicalSolver(Index nv, SolverOptions options = {});

  /// Minimum W-norm solution (W symmetric positive definite, nv x nv). Throws InvalidInput.
  void setWeight(const MatrixXd& W);
  void clearWeight();
  void setOptions(const SolverOptions& options);
  const SolverOptions& options() const { return options_; }

  /// Solves the hierarchy; level 0 has the highest priority. Validates the input
  /// first (shapes, finite values, damping >= 0) and throws InvalidInput naming the level.
  const VectorXd& solve(const std::vector<LevelRef>& levels);

  /// The same with the box lower <= qdot <= upper as level 0, strict, above every level
  /// (+-inf: no bound). Throws InvalidInput on bad bounds (validateBounds) as on bad levels.
  /// The active set starts from the last bounded solve's.
  const VectorXd& solve(const std::vector<LevelRef>& levels,
                        const Eigen::Ref<const VectorXd>& lower,
                        const Eigen::Ref<const VectorXd>& upper);

  /// Levels with inequality rows as well: inequalities[i] (C with 0 rows: none) belongs to
  /// levels[i] (J with 0 rows: a level of inequalities only). The lexicographic optimum of
  /// inequality_cascade.hpp, under the box if given (+-inf: no bound). Validates everything
  /// first. Without any inequality row it is the solve above (the fast path).
  const VectorXd& solve(const std::vector<LevelRef>& levels,
                        const std::vector<InequalityRef>& inequalities);
  const VectorXd& solve(const std::vector<LevelRef>& levels,
                        const std::vector<InequalityRef>& inequalities,
                        const Eigen::Ref<const VectorXd>& lower,
                        const Eigen::Ref<const VectorXd>& upper);

  const std::vector<LevelDiagnostics>& diagnostics() const { return diagnostics_; }
  /// Per level of the last solve with inequality rows (empty after any other solve).
  const std::vector<InequalityDiagnostics>& inequalityDiagnostics() const;
  /// The variables held at a bound by the last solve (empty after an unbounded one, and after
  /// one with inequality rows: inequalityDiagnostics() reports those).
  const std::vector<Saturation>& saturation() const;
  /// The active set of the last bounded solve (its changes, passes, convergence).
  const ActiveSet& activeSet() const { return active_set_; }
  Index nv() const { return nv_; }

 private:
  void validate(const std::vector<LevelRef>& levels);
  void addLevels(Cascade& c, const std::vector<LevelRef>& levels);
  void finish(const std::vector<LevelRef>& levels);
  const VectorXd& solveInequalities(const std::vector<LevelRef>& levels,
                                    const std::vector<InequalityRef>& inequalities,
                                    const VectorXd& lower, const VectorXd& upper);

  Index nv_;
  SolverOptions options_;
  Cascade cascade_;
  ActiveSet active_set_;
  VectorXd lower_, upper_;
  bool bounded_ = false;
  InequalityCascade inequality_;
  bool inequality_solved_ = false;  // the last solve had inequality rows
  MatrixXd weight_factor_;          // L of W = L L^T, for inequality_ (0 x 0: no weight)
  std::vector<LevelDiagnostics> diagnostics_;
};

/// Throws InvalidInput if the level does not fit nv or is not finite. `what` names it.
void validateLevel(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref,
                   Index nv, const char* what, Index index);

/// ||J qdot - ref||, row by row (no temporary: usable in a step that must not allocate).
double residualNorm(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref,
                    const VectorXd& qdot);

/// Throws InvalidInput unless W is nv x nv, finite, symmetric and positive definite.
void validateWeight(const MatrixXd& W, Index nv);

}  // namespace smoothstack
