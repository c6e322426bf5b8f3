// Bounds on qdot at the top of the hierarchy (issue 11): lower <= qdot <= upper, strict,
// above every task, solved with an active set over the saturated variables.
//
// A saturated variable is fixed at its bound as the cascade's first, exact level, so that
// its column leaves every level below and its value enters their right-hand sides (the way
// LexLS treats a first level of simple bounds). The active-set loop warm-starts from the
// last solve's set, adds the most violated bound, and releases a variable whose
// lexicographic multiplier -- the derivative of the first level whose objective depends on
// the bound's value -- says that level would move it back inside. A cap on the changes
// guards against cycling: past it, bounds are only added, which ends feasible in at most nv
// more passes.
//
// JointLimits and velocityBounds turn a robot's position, velocity and acceleration limits
// into such bounds, continuous in q and always feasible (lower <= upper, also when q starts
// outside its limits).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <vector>

#include "smoothstack/cascade.hpp"

namespace smoothstack {

/// Which bound of a variable holds it.
enum class BoundSide { Lower, Upper };
/// "lower" or "upper".
const char* toString(BoundSide side) noexcept;

/// A variable held at a bound by the last solve.
struct Saturation {
  Index joint = 0;  ///< index in qdot (the tangent space)
  BoundSide side = BoundSide::Upper;
  double value = 0.0;  ///< the bound, = qdot[joint]
  /// First level whose objective depends on the bound's value (0 = the first task level;
  /// the number of levels = the implicit minimum-norm level; -1: none, e.g. a variable
  /// whose lower and upper bounds are equal).
  Index level = -1;
  /// Lexicographic multiplier at that level, >= 0 when the bound rightly holds: the rate at
  /// which that level's objective (1/2 ||J qdot - ref||^2, plus damping) would improve per
  /// unit the bound is moved outward.
  double multiplier = 0.0;
};

/// Settings of the velocity bounds made from a robot's limits (velocityBounds).
struct LimitOptions {
  double margin = 0.0;  ///< distance kept from the position limits [rad or m]
  /// Fraction of the remaining distance a step may cover, in (0, 1]: the bound
  /// gain * (q_max - q) / dt keeps q + dt qdot inside the limits.
  double gain = 0.5;
  /// Braking deceleration [rad/s^2 or m/s^2]: the bound sqrt(2 a (q_max - q)) lets a joint
  /// stop before its limit; +inf: no braking term.
  double acceleration = 10.0;
};

/// Throws InvalidInput unless margin >= 0, 0 < gain <= 1, acceleration > 0 (inf allowed).
void validateLimitOptions(const LimitOptions& options);

/// A robot's limits per velocity coordinate (size nv), Eigen only.
struct JointLimits {
  /// Index in q of the coordinate's position, or -1 where the position is not bounded
  /// (free-flyer, continuous and spherical joints).
  Eigen::VectorXi position_index;
  VectorXd position_lower;  ///< q_min (rad or m); -inf where none
  VectorXd position_upper;  ///< q_max; +inf where none
  VectorXd velocity;        ///< |qdot| limit (rad/s or m/s); +inf where none
  Index nv() const { return velocity.size(); }
};

/// The bounds on qdot at q for a control period dt (> 0). For a coordinate with position
/// limits, d+ = (q_max - margin) - q and d- = q - (q_min + margin):
///   upper = min(v, gain d+ / dt, sqrt(2 a d+))   if d+ >= 0,
///         = max(-v, gain d+ / dt)                 otherwise (back inside at bounded speed),
/// lower the mirror, then lower = min(lower, upper): continuous in q, Lipschitz near the
/// limit (the linear term takes over from the square root there), never infeasible. Without
/// position limits: [-v, v]. Writes lower and upper (nv) without allocating.
void velocityBounds(const JointLimits& limits, const LimitOptions& options,
                    const Eigen::Ref<const VectorXd>& q, double dt, Eigen::Ref<VectorXd> lower,
                    Eigen::Ref<VectorXd> upper);

/// Throws InvalidInput unless lower and upper have nv entries, no NaN (+-inf allowed, not
/// lower = +inf or upper = -inf), and lower <= upper.
void validateBounds(const Eigen::Ref<const VectorXd>& lower,
                    const Eigen::Ref<const VectorXd>& upper, Index nv);

/// The active set over saturated variables of one hierarchy (its warm start is the set of
/// the last solve).
class ActiveSet {
 public:
  ActiveSet() = default;
  explicit ActiveSet(Index nv) { resize(nv); }
  void resize(Index nv);
  /// Forgets the warm start.
  void clear();
  Index nv() const { return static_cast<Index>(state_.size()); }

  /// Solves the hierarchy under lower <= qdot <= upper (validated by the caller) in `c`:
  /// `levels(c)` must add every level of the hierarchy to c, in priority order (it is called
  /// once per pass). Returns c.qdot(). Does not allocate once sized.
  template <class Levels>
  const VectorXd& solve(Cascade& c, const Eigen::Ref<const VectorXd>& lower,
                        const Eigen::Ref<const VectorXd>& upper, Levels&& levels);

  /// The variables held at a bound by the last solve, by increasing index.
  const std::vector<Saturation>& saturation() const { return saturation_; }
  /// Active-set changes (additions and releases) of the last solve.
  Index changes() const { return changes_; }
  /// Passes of the cascade of the last solve (1 + changes).
  Index passes() const { return passes_; }
  /// False if the last solve hit the anti-cycling cap (its qdot is feasible, the
  /// lexicographic optimum is not guaranteed).
  bool converged() const { return converged_; }
  /// The state of each variable: 0 free, 1 at its lower bound, 2 at its upper bound.
  const std::vector<signed char>& state() const { return state_; }
  void setState(const std::vector<signed char>& state);

 private:
  // One pass with the current set; returns the variable to change (or -1) and its new state.
  void collect(const Eigen::Ref<const VectorXd>& lower, const Eigen::Ref<const VectorXd>& upper);
  // The first bound met on the way from x_ to target (a free variable that target puts
  // outside the box), its side and the step t in [0, 1) to it; -1 if target is inside.
  Index blocking(const VectorXd& target, const Eigen::Ref<const VectorXd>& lower,
                 const Eigen::Ref<const VectorXd>& upper, signed char* side, double* t) const;
  Index releaseCandidate(const Cascade& c, const Eigen::Ref<const VectorXd>& lower,
                         const Eigen::Ref<const VectorXd>& upper) const;
  void report(const Cascade& c, const Eigen::Ref<const VectorXd>& lower,
              const Eigen::Ref<const VectorXd>& upper);

  std::vector<signed char> state_;
  Eigen::VectorXi fixed_;  // indices of the fixed variables (first count_ entries)
  VectorXd values_;        // their values
  Index count_ = 0;
  VectorXd x_;              // the iterate, inside the box
  std::vector<char> tabu_;  // released then blocked at once: not released again
  std::vector<Saturation> saturation_;
  Index changes_ = 0;
  Index passes_ = 0;
  bool converged_ = true;
};

template <class Levels>
const VectorXd& ActiveSet::solve(Cascade& c, const Eigen::Ref<const VectorXd>& lower,
                                 const Eigen::Ref<const VectorXd>& upper, Levels&& levels) {
  // A primal active set: the iterate x stays inside the box; each pass solves the hierarchy
  // with the working set fixed, then x moves towards that solution until a bound blocks it
  // (the blocking bound joins the set) or reaches it (then a wrongly held bound leaves). The
  // first iterate is the first pass's solution clamped to the box.
  const Index n = nv();
  const Index cap = 4 * n + 8;  // changes before releases stop (anti-cycling)
  changes_ = 0;
  passes_ = 0;
  converged_ = false;
  std::fill(tabu_.begin(), tabu_.end(), 0);
  Index released = -1;
  for (;;) {
    collect(lower, upper);
    c.reset();
    c.fixVariables(fixed_.head(count_), values_.head(count_));
    levels(c);
    c.finishLevels();
    const VectorXd& target = c.qdot();
    if (passes_++ == 0) x_ = target.cwiseMax(lower).cwiseMin(upper);
    signed char side = 0;
    double t = 1.0;
    const Index block = blocking(target, lower, upper, &side, &t);
    if (block >= 0) {
      // Released, then blocked at once without progress: the release was wrong (damped
      // levels, whose multipliers ignore the damping the released variable meets). Keep it.
      if (block == released && t == 0.0) tabu_[block] = 1;
      released = -1;
      x_ += t * (target - x_);
      state_[block] = side;
      x_(block) = side == 2 ? upper(block) : lower(block);
      if (++changes_ > cap + n) break;  // not reached: each addition fixes a free variable
      continue;
    }
    x_ = target;
    if (changes_ >= cap) break;
    const Index release = releaseCandidate(c, lower, upper);
    if (release < 0) {
      converged_ = true;
      break;
    }
    released = fixed_(release);
    state_[released] = 0;
    ++changes_;
  }
  report(c, lower, upper);
  c.qdot() = x_;
  return c.qdot();
}

}  // namespace smoothstack
