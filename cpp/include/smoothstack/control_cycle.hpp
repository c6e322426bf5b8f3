// One velocity-level control cycle of a robot stack: the step, then the next configuration.
#pragma once

#include "smoothstack/robot.hpp"
#include "smoothstack/stack.hpp"

namespace smoothstack {

/// qdot = stack.step(dt, q), then q_next = q (+) qdot dt on `robot` (Robot::integrateInto):
/// what a kinematic control loop runs each period. Everything the integration needs is
/// checked before the step (robot.nv() == stack.nv(), q a valid configuration of robot, dt
/// finite, q_next of size nq), so a bad argument throws InvalidInput with nothing changed,
/// and the integration of the valid qdot the step returns cannot fail. Does not allocate
/// (beyond what the step does). q and q_next may not alias.
/// Returns the step's qdot (nv) [rad/s, m/s].
const VectorXd& stepIntegrate(Stack& stack, const Robot& robot, double dt,
                              const Eigen::Ref<const VectorXd>& q, Eigen::Ref<VectorXd> q_next);

}  // namespace smoothstack
