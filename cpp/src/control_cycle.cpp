#include "smoothstack/control_cycle.hpp"

#include <cmath>
#include <string>

#include "smoothstack/errors.hpp"

namespace smoothstack {

const VectorXd& stepIntegrate(Stack& stack, const Robot& robot, double dt,
                              const Eigen::Ref<const VectorXd>& q, Eigen::Ref<VectorXd> q_next) {
  if (robot.nv() != stack.nv()) {
    throw InvalidInput("robot has nv = " + std::to_string(robot.nv()) + ", the stack " +
                       std::to_string(stack.nv()));
  }
  robot.validateConfiguration(q);
  if (!std::isfinite(dt)) throw InvalidInput("dt must be finite");
  if (q_next.size() != robot.nq()) {
    throw InvalidInput("q_next has " + std::to_string(q_next.size()) +
                       " entries, the robot nq = " + std::to_string(robot.nq()));
  }
  const VectorXd& qdot = stack.step(dt, q);
  robot.integrateInto(q, qdot, dt, q_next);
  return qdot;
}

}  // namespace smoothstack
