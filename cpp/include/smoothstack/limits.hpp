// Bounds on qdot at the top of the hierarchy (docs/architecture.md, "Joint limits"): lower <= qdot
// <= upper, strict, above every task, solved with an active set over the saturated variables.
//
// The cascade solves each level as a least squares under the box, in the affine set the
// levels above leave (cascade.hpp, "bounded mode"): a primal active set per level whose
// held variables are fixed as an exact level in that level's null space, warm-started from
// the last solve of the same hierarchy. Undamped, this is the lexicographic optimum whose
// first level is the box; damped, each level is a strictly convex problem. Continuity when a
// bound activates or releases holds for one level, not always below a level that holds a
// bound or across a level's rank change (docs/architecture.md, "Joint limits").
//
// JointLimits and velocityBounds turn a robot's position, velocity and acceleration limits
// into such bounds, continuous in q and always feasible (lower <= upper, also when q starts
// outside its limits).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "smoothstack/active_set.hpp"

namespace smoothstack {
using Eigen::VectorXd;
}

namespace smoothstack {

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
/// The same checks of the values alone (lower and upper of equal sizes); `where` prefixes the
/// message.
void validateBoundValues(const Eigen::Ref<const VectorXd>& lower,
                         const Eigen::Ref<const VectorXd>& upper, const std::string& where);

}  // namespace smoothstack
