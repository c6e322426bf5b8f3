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
//
// Fading null space (damped levels, opt-in: setNullSpaceFade(K), K > 0; off by default, which
// is eq. 8 with the exact null space). A damped level's kept directions whose
// singular value is weak, sigma^2 < K delta, are not consumed: they are
// handed to the levels below as basis columns scaled by w = (1 - sigma^2 / (K delta))^2,
// which goes from 1 at sigma = 0 (a null direction) to 0 at sigma^2 = K delta (a consumed
// one), C1 in sigma. Z is then no longer orthonormal; a level below still solves the
// problem above in the coordinates u (damping delta ||u||^2), so its step along a weak
// direction costs delta / w^2 per unit and vanishes as w -> 0: the null space handed down,
// and with it qdot, is continuous when the level's rank changes. Strict priority is exact on
// the level's directions with sigma^2 >= K delta; along a weak one the levels below disturb
// it by sigma w per unit of their coordinate (<= 0.29 sqrt(K delta)). Undamped levels, and
// damped levels with no weak direction, are unchanged (the same operations, bit for bit).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "smoothstack/active_set.hpp"

#include "smoothstack/compaction.hpp"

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
/// A suggested K of the fading null space (setNullSpaceFade): a damped level's direction is
/// weak, and handed down with a weight, when sigma^2 < K delta; at K = 1 that is where the
/// damping outweighs the direction's own gain (the level's damped step reaches less than half
/// of what it asks there).
constexpr double kSuggestedNullSpaceFade = 1.0;
/// Throws InvalidInput unless fade is finite and >= 0 (`what` names the option).
void checkNullSpaceFade(double fade, const char* what = "null_space_fade");

/// Throws InvalidInput unless 0 < nv <= kMaxVariables. `what` names the owner ("nv", ...).
void checkVariables(Index nv, const char* what = "nv");
/// Throws InvalidInput unless 0 <= rows <= kMaxTaskRows. `where` prefixes the message.
void checkRows(Index rows, const std::string& where);

/// Per-level result of a solve.
struct LevelDiagnostics {
  Index rank = 0;           ///< rank of the projected Jacobian J_i P_{i-1}
  double residual = 0.0;    ///< ||J_i qdot - ref_i|| for the final qdot
  Index nullspace_dim = 0;  ///< dimension of the null space left after level i
  double violation = 0.0;   ///< ||v|| of level i's inequality rows for the final qdot (0: none)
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

  /// Bounded mode: from the next reset(), every level (of weight 1) is solved as its least
  /// squares under lower <= qdot <= upper in the affine set the levels above leave, with a
  /// primal active set per level (its warm start and outcome in `state`), and
  /// finishLevels() adds the minimum-norm level under the box if a bound held. The vectors
  /// must outlive the pass (validated by the caller). nullptr: unbounded.
  void setBox(const VectorXd* lower, const VectorXd* upper, ActiveSet* state);
  /// The active set of the bounded mode (nullptr: unbounded).
  ActiveSet* boxState() const { return box_; }

  /// Fixes qdot[idx] = values as an exact level in the null space the levels above leave
  /// (the bounded mode does it for the variables a level holds at a bound; idx distinct and
  /// in range, values finite, reachable in that null space: checked by the caller). Through the
  /// levels added next, the cascade then tracks the sensitivity D = d qdot / d values and,
  /// per level, the derivative of the level's objective with respect to each fixed value at
  /// the qdot of the levels above (the envelope theorem makes it the lexicographic multiplier
  /// of the bound). Allocates on first use only.
  void fixVariables(const Eigen::Ref<const Eigen::VectorXi>& idx,
                    const Eigen::Ref<const VectorXd>& values);
  /// Ends a pass. Bounded: the minimum-norm level under the box (if a bound held), then the
  /// saturation report; else the multipliers of the implicit minimum-norm level.
  void finishLevels();
  /// Number of fixed variables of this pass.
  Index fixedCount() const { return nfix_; }
  /// Number of levels added since reset() (the fixed one not counted).
  Index levelCount() const { return level_count_; }
  /// Per fixed variable (first fixedCount() entries): the first level whose objective depends
  /// on its value (0-based; levelCount() after finishLevels() for the minimum norm), or -1.
  const Eigen::VectorXi& multiplierLevel() const { return mlevel_; }
  /// That level's d(objective)/d(value), objective 1/2 ||J qdot - ref||^2 (+ damping term).
  const VectorXd& multiplierValue() const { return mvalue_; }

  const VectorXd& qdot() const { return qdot_; }
  VectorXd& qdot() { return qdot_; }
  Index nv() const { return nv_; }
  /// Dimension of the null space left (untouched columns included, see compaction.hpp; a
  /// damped level's weak directions, handed down with a weight, included).
  Index nullspaceDim() const { return r_ + nv_ - map_.size(); }
  /// True once a damped level of this pass handed weak directions down (Z not orthonormal).
  bool faded() const { return faded_; }
  /// K of the fading null space for the damped levels of the next passes (0: off, eq. 8 with
  /// the exact null space). Throws InvalidInput unless finite and >= 0.
  void setNullSpaceFade(double fade);
  double nullSpaceFade() const { return fade_ratio_; }
  Index maxRows() const { return max_rows_; }

 private:
  Index nv_ = 0;
  Index max_rows_ = 0;
  void materialize();
  void extendColumns(const Eigen::Ref<const MatrixXd>& J);
  // min_norm: the minimum-norm level under the box (J, ref unused).
  Index addBoundedLevel(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref,
                        double damping, double rank_threshold, bool min_norm = false);
  void prepareScratch();
  void finishBounded();
  bool minNormStepInBox();
  bool inBox(Index j, double x) const;  // lower_j <= x <= upper_j, to round-off
  void implicitBasisTimes(const Eigen::Ref<const VectorXd>& u);  // v_ = Z u (implicit Z)
  // out = the minimum-norm point of qdot + range(Z): qdot - Z Z^T W anchor, anchor = qdot
  // (nullptr) or the point before the fixed level (a faded basis, see minNormMultipliers).
  void projectMinNorm(VectorXd& out, const VectorXd* anchor = nullptr);
  // The implicit minimum-norm level's multipliers of the fixed variables (anchor as above).
  void minNormMultipliers(const VectorXd* anchor);
  // Weak directions of the level just factorised (k kept, scaled damping): their number,
  // with fade_vec_ / fade_w_ set. 0 without damping or when none is weak.
  // W: the level's QR (its first k rows hold R^T's upper trapezoid, L = R(0:k, :)^T).
  Index weakDirections(const Eigen::Ref<const MatrixXd>& W, Index m, Index k,
                       double scaled_damping);
  int metric_rev_ = 0;    // changes of the metric, for the scratch cascades
  int metric_seen_ = -1;  // (a scratch cascade) the metric revision it holds
  Index addLevelImpl(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref,
                     double damping, double rank_threshold, double weight, bool track);
  void recordMultipliers(const VectorXd& gradient, const VectorXd& tolerance, double damping);
  void sensitivity(Index m, Index k, Index r, double damping, double weight);
  double last_scale_ = 1.0;  // 1 / the power of 2 that scaled the last level

  // Fixed variables and their multipliers (fixVariables)
  Index nfix_ = 0;
  Index level_count_ = 0;
  MatrixXd sel_;  // the fixed level's selection rows (nv x nv)
  MatrixXd D_;    // d qdot / d values (nv x nfix)
  MatrixXd B_;    // a level's sensitivity right-hand sides (rows x nfix)
  MatrixXd Y_;    // their solution in the level's coordinates
  MatrixXd V_;    // their contribution (nv x nfix)
  MatrixXd Rs_;   // the damped least squares' right-hand sides ((2 rows) x nfix)
  Eigen::VectorXi mlevel_;
  VectorXd mvalue_;
  VectorXd grad_, gtol_;  // per fixed variable, one level
  VectorXd fixval_;       // the fixed values
  VectorXd mtau_;         // Householder coefficients of the damped least squares
  MatrixXd metric_;       // W, for the minimum W-norm level's multipliers
  VectorXd fix_rate_;     // per fixed variable: (qdot after - before the fixed level)^T W D
                          // (in the coordinates u: u_fixed^T du/dvalues, a faded basis)
  VectorXd xbefore_;
  bool fix_rate_u_ = false;  // sensitivity(): compute fix_rate_ in the coordinates u

  // Fading null space (weakDirections, commitFaded)
  double fade_ratio_ = 0.0;  // K of the fading null space (0: off)
  bool faded_ = false;       // a weak direction was handed down in this pass
  MatrixXd fade_g_;          // L^T L of the level, then its eigenvectors' rotations (rows x rows)
  MatrixXd fade_vec_;        // its eigenvectors, strong first (rows x rows)
  VectorXd fade_w_;          // the weak ones' weights

  // Bounded mode (setBox)
  const VectorXd* box_lower_ = nullptr;
  const VectorXd* box_upper_ = nullptr;
  ActiveSet* box_ = nullptr;
  bool box_check_ = false;          // addLevelImpl: commit only a solution inside the box
  bool box_rejected_ = false;       // it did not
  std::unique_ptr<Cascade> trial_;  // that level with its held variables fixed
  VectorXd xcur_, xprev_, proj_;    // proj_: a minimum-norm point (projectMinNorm's output)
  Eigen::VectorXi box_idx_;
  VectorXd box_val_;
  std::vector<char> tabu_;

  // The basis, the reflectors and a level's contribution are in the compact coordinates of
  // the columns touched so far (map_, compaction.hpp); qdot_ and D_ in full coordinates.
  ColumnMap map_;
  MatrixXd Jc_;            // a level's J in those coordinates (max_rows x nv)
  Index off_ = 0;          // directions used by the levels above (K); Z = Z0 Q(:, K:)
  Index r_ = 0;            // dimension of the null space left in map_'s coordinates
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
  MatrixXd JZt_;  // (J Z)^T, then its Householder QR   (nv x max_rows)
  VectorXd tau_;  // Householder coefficients
  Eigen::VectorXi perm_;
  VectorXd b_;  // ref - J qdot, permuted
  MatrixXd M_;  // small least-squares matrix [L; sqrt(delta) I]  ((2 max_rows) x max_rows)
  VectorXd rhs_;
  VectorXd y_;
  VectorXd work_;  // Householder application workspace (size >= nv)
};

}  // namespace smoothstack
