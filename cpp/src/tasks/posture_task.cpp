#include "smoothstack/tasks/posture_task.hpp"

#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {
const std::vector<pinocchio::JointIndex>& actuated(const std::shared_ptr<Robot>& robot) {
  if (!robot) throw InvalidInput("a robot task needs a robot");
  if (robot->jointIds().empty()) {
    throw InvalidInput("robot '" + robot->name() + "' has no actuated joint");
  }
  return robot->jointIds();
}
}  // namespace

PostureTask::PostureTask(std::string name, std::shared_ptr<Robot> robot,
                         std::optional<VectorXd> target, double gain)
    : JointSpaceTask(std::move(name), robot, actuated(robot), gain) {
  if (target) {
    // The free-flyer part of the given configuration is ignored: it is not in the task.
    if (target->size() != robot_->nq()) {
      throw InvalidInput("task '" + this->name() +
                         "': target must have nq = " + std::to_string(robot_->nq()) +
                         " entries, got " + std::to_string(target->size()));
    }
    setJointValues((*target)(qIndices()));
  }
}

}  // namespace smoothstack
