// A strict hierarchy whose levels hold inequality rows as well as equality rows: the
// lexicographic optimum of Kanoun, Lamiraux, Wieber (T-RO 2011), with smoothstack's damping.
//
// Level k holds equality rows A_k x ~ b_k and inequality rows l_k <= C_k x <= u_k (either side
// may be infinite). It minimises its violation
//     1/2 ||A_k x - b_k||^2 + 1/2 ||v||^2 + 1/2 delta_k ||x - x_{k-1}||_W^2
//     over (x, v), subject to  l_k <= C_k x - v <= u_k,
// and everything the levels above fixed: their equality rows keep the values they reached
// (A_i x = A_i x_i), their inequality rows keep their optimal slack (l_i + v_i <= C_i x <=
// u_i + v_i: a row satisfied above stays satisfied, a row violated above keeps its least
// violation), and the box lower <= x <= upper, strict above every level. An infeasible
// inequality level is not an error: it gets its least violation and the levels below still
// run. After the last level, the minimum W-norm under the same constraints (eq. 6).
//
// Each level is a convex least-squares problem in z = (x, v) under linear constraints, solved
// with a primal active set: the rows held at a bound are equalities, the step is the
// minimum-norm least-squares step in their null space (a least-squares objective is never
// unbounded there, damped or not), a ratio test stops it at the first row it would cross, and a
// row is released by the sign of its multiplier. A row of the level's own inequalities held
// at a bound is a least-squares row on the bound it violates (its multiplier is its slack).
// The start of each level is the solution of the one above, feasible by construction; it is
// also the anchor x_{k-1} of the level's damping. The first level starts from the point of the
// box nearest 0, and its anchor is 0 (eq. 7's damping, as in Cascade), in the box or not.
//
// This is the dense reference implementation of the method (it allocates, and each iteration
// factorises its working set anew): the joint box alone keeps the fast path of Cascade.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "smoothstack/cascade.hpp"

namespace smoothstack {

/// The inequality rows lower <= C qdot <= upper of one level, by reference (+-inf: no bound on
/// that side). A level without inequalities has C with 0 rows.
struct InequalityRef {
  Eigen::Ref<const MatrixXd> C;
  Eigen::Ref<const VectorXd> lower;
  Eigen::Ref<const VectorXd> upper;
};

/// Throws InvalidInput unless C is m x nv, lower and upper have m finite-or-infinite entries,
/// none NaN, lower <= upper, lower < +inf and upper > -inf. `index` names the level.
void validateInequalities(const InequalityRef& rows, Index nv, Index index);
/// The same, its messages starting with `where` (e.g. "task 'hand': ").
void validateInequalities(const InequalityRef& rows, Index nv, const std::string& where);

/// Per-level result of a solve with inequality rows.
struct InequalityDiagnostics {
  double violation = 0.0;  ///< ||v||, the level's least violation of its inequality rows
  Index active = 0;        ///< its inequality rows held at a bound at the solution
  Index iterations = 0;    ///< active-set iterations of its solve
  bool converged = true;   ///< false: stopped at the anti-cycling cap (feasible, not optimal)
};

/// The dense lexicographic solver. Preconditions (checked by HierarchicalSolver): the levels
/// and inequality rows are valid for nv, one InequalityRef per level, bounds valid.
class InequalityCascade {
 public:
  explicit InequalityCascade(Index nv = 0) { resize(nv); }
  void resize(Index nv);
  /// Minimum W-norm, W = L L^T (L lower triangular, nv x nv); nullptr: the Euclidean norm.
  void setMetricFactor(const MatrixXd* L);

  /// Solves; `dampings` (one per level) replace the levels' own damping fields. The box is the
  /// strict level above every level (+-inf: none).
  const VectorXd& solve(const std::vector<LevelRef>& levels,
                        const std::vector<InequalityRef>& inequalities,
                        const std::vector<double>& dampings, const VectorXd& lower,
                        const VectorXd& upper, double rank_threshold);

  const VectorXd& qdot() const { return x_; }
  /// Per level of the last solve.
  const std::vector<InequalityDiagnostics>& diagnostics() const { return diagnostics_; }
  /// Per level of the last solve: rank of A_k in the null space of the equalities above.
  const std::vector<Index>& ranks() const { return ranks_; }
  /// Per level: dimension of the null space of every equality row so far.
  const std::vector<Index>& nullspaceDims() const { return nullspace_dims_; }
  /// Per level: its slack v (violation of each inequality row, signed; 0 where satisfied).
  const std::vector<VectorXd>& slacks() const { return slacks_; }
  /// False if some level stopped at its anti-cycling cap.
  bool converged() const;

 private:
  Index nv_ = 0;
  const MatrixXd* L_ = nullptr;
  VectorXd x_;
  // What the levels above fixed.
  MatrixXd E_;   // equality rows (in x), each held at the value it reached
  MatrixXd G_;   // inequality rows (in x)
  VectorXd lo_;  // their bounds
  VectorXd hi_;
  std::vector<InequalityDiagnostics> diagnostics_;
  std::vector<Index> ranks_;
  std::vector<Index> nullspace_dims_;
  std::vector<VectorXd> slacks_;
};

}  // namespace smoothstack
