// Strict-priority (hierarchical) least squares: the paper's eq. 5-8.
//
// The cascade keeps a basis Z of the null space S_i left by the levels above (Z is
// W-orthonormal: Z^T W Z = I, with W = I for the plain minimum norm): implicit, as the
// Householder reflectors of the levels above, while they used few directions; explicit after.
// Level i solves, in the coordinates u of that basis,
//     min_u 1/2 ||J_i Z u - (ref_i - J_i qdot)||^2 + 1/2 delta ||u||^2
// with a column-pivoted Householder QR of (J_i Z)^T, whose rank is decided with
// an absolute threshold scaled by the *unprojected* J_i, then updates
//     qdot <- qdot + w Z u,    Z <- Z Q2   (Q2: null-space part of the QR's Q).
// No n x n projector is ever formed and nothing is allocated once the workspaces have
// their size.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace smoothstack {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

/// Largest number of variables (nv) of a solver, a stack or a task. Their workspaces hold a
/// few nv x nv matrices (a Stack six: 200 MB at this bound), so a larger nv is refused with
/// InvalidInput rather than left to fail in the allocator.
constexpr Index kMaxVariables = 2048;
/// Largest number of rows of one task or level (workspaces of a few rows x rows and
/// nv x rows matrices).
constexpr Index kMaxTaskRows = 1024;

/// Throws InvalidInput unless 0 < nv <= kMaxVariables. `what` names the owner ("nv", ...).
void checkVariables(Index nv, const char* what = "nv");
/// Throws InvalidInput unless 0 <= rows <= kMaxTaskRows. `where` prefixes the message.
void checkRows(Index rows, const std::string& where);

/// Per-level result of a solve.
struct LevelDiagnostics {
  Index rank = 0;           ///< rank of the projected Jacobian J_i P_{i-1}
  double residual = 0.0;    ///< ||J_i qdot - ref_i|| for the final qdot
  Index nullspace_dim = 0;  ///< dimension of the null space left after level i
};

/// One level of a hierarchy, by reference (no copy).
struct LevelRef {
  Eigen::Ref<const MatrixXd> J;
  Eigen::Ref<const VectorXd> ref;
  double damping = -1.0;  ///< < 0: use the solver's damping
};

/// Workspace of one top-down pass over the levels. Used by HierarchicalSolver and,
/// twice, by the Stack during a swap (the two branches of eq. 18).
class Cascade {
 public:
  Cascade() = default;
  explicit Cascade(Index nv, Index max_rows = 6);

  /// Sizes the workspaces (allocates). Keeps the metric if nv is unchanged.
  void resize(Index nv, Index max_rows);
  /// Grows the row capacity if needed (allocates only when m exceeds it).
  void reserveRows(Index max_rows);
  /// Minimum W-norm instead of the Euclidean norm. W must be SPD (checked by the caller).
  void setMetric(const MatrixXd& W);
  void clearMetric();

  /// Starts a pass: qdot = 0, S = R^nv.
  void reset();

  /// Adds one level; returns the rank of its projected Jacobian.
  /// `weight` scales the level's contribution (eq. 19), not its null-space use.
  /// Preconditions (checked by callers): J is m x nv, ref has m rows, finite values.
  Index addLevel(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref,
                 double damping, double rank_threshold, double weight = 1.0);

  /// Copies the state of another cascade of the same sizes (no allocation).
  void copyStateFrom(const Cascade& other);

  const VectorXd& qdot() const { return qdot_; }
  VectorXd& qdot() { return qdot_; }
  Index nv() const { return nv_; }
  Index nullspaceDim() const { return r_; }
  Index maxRows() const { return max_rows_; }

 private:
  Index nv_ = 0;
  Index max_rows_ = 0;
  void materialize();

  Index off_ = 0;          // directions used by the levels above (K); Z = Z0 Q(:, K:)
  Index r_ = 0;            // dimension of the null space left
  bool explicit_ = false;  // Z held explicitly in Zbuf_.middleCols(off_, r_)
  bool has_metric_ = false;
  double metric_scale_ = 1.0;  // largest column norm of Z0, scales the rank threshold
  MatrixXd Z0_;                // initial basis: W^{-1/2}-like factor L^{-T}
  MatrixXd H_;                 // column j: essential part of reflector j (below row j)
  VectorXd hcoeffs_;           // their coefficients
  MatrixXd Zbuf_;              // the explicit basis, once materialised
  MatrixXd Ztmp_;              // materialisation workspace (weighted norm)
  VectorXd v_;                 // a level's contribution
  VectorXd u_;
  VectorXd qdot_;
  // workspaces
  MatrixXd W_;    // (J Z)^T, then its Householder QR   (nv x max_rows)
  VectorXd tau_;  // Householder coefficients
  Eigen::VectorXi perm_;
  VectorXd b_;  // ref - J qdot, permuted
  MatrixXd M_;  // small least-squares matrix [L; sqrt(delta) I]  ((2 max_rows) x max_rows)
  VectorXd rhs_;
  VectorXd y_;
  VectorXd work_;  // Householder application workspace (size >= nv)
};

/// Options shared by the solvers.
struct SolverOptions {
  double damping = 0.0;           ///< delta of eq. 7, for every level without its own
  double rank_threshold = 1e-10;  ///< singular values below threshold * ||J_i|| count as zero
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

  const std::vector<LevelDiagnostics>& diagnostics() const { return diagnostics_; }
  Index nv() const { return nv_; }

 private:
  Index nv_;
  SolverOptions options_;
  Cascade cascade_;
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
