#include "smoothstack/tasks/com_task.hpp"

#include <pinocchio/algorithm/center-of-mass.hpp>

#include "smoothstack/errors.hpp"

namespace smoothstack {

ComTask::ComTask(std::string name, std::shared_ptr<Robot> robot,
                 std::optional<Eigen::Vector3d> target, const AxisMask& mask, double gain)
    : RobotTask(std::move(name), robot, maskRows(mask, 3).size(), gain),
      mask_(mask),
      rows_(maskRows(mask, 3)) {
  if (target) {
    setTarget(*target);
  } else {
    target_ = currentCom();
  }
}

void ComTask::setTarget(const Eigen::Vector3d& target) {
  if (!target.allFinite()) {
    throw InvalidInput("task '" + name() + "': target must be finite (got NaN or Inf)");
  }
  target_ = target;
}

Eigen::Vector3d ComTask::currentCom() const {
  if (robot_->isUpdated()) return robot_->com();
  pinocchio::Data data(robot_->model());  // scratch: the robot's state is not touched
  return pinocchio::centerOfMass(robot_->model(), data, robot_->q0());
}

void ComTask::computeError(Eigen::Ref<VectorXd> error) {
  const Eigen::Vector3d& c = robot_->com();
  for (Index i = 0; i < rows_.size(); ++i) error[i] = c[rows_[i]] - target_[rows_[i]];
}

void ComTask::computeJacobian(Eigen::Ref<MatrixXd> J) {
  const auto& jc = robot_->comJacobian();
  for (Index i = 0; i < rows_.size(); ++i) J.row(i) = jc.row(rows_[i]);
}

}  // namespace smoothstack
