#include "smoothstack/tasks/frame_acceleration_task.hpp"

namespace smoothstack {

FrameAccelerationTask::FrameAccelerationTask(std::string name,
                                             std::shared_ptr<InverseDynamics> dynamics,
                                             const std::string& frame,
                                             const FrameAccelerationTarget& target,
                                             const AxisMask& mask)
    : DynamicsTask(std::move(name), dynamics, maskRows(mask, 6).size()),
      frame_(dynamics->robot().frameId(frame)),
      mask_(mask),
      rows_(maskRows(mask, 6)),
      A6_(MatrixXd::Zero(6, dynamics->nx())),
      b6_(VectorXd::Zero(6)) {
  setTarget(target);
}

void FrameAccelerationTask::setTarget(const FrameAccelerationTarget& target) {
  validateFrameAccelerationTarget(target);
  target_ = target;
}

void FrameAccelerationTask::computeRows(MatrixXd& J, VectorXd& ref) {
  if (rows_.size() == 6) {
    mutableDynamics().frameTaskRows(frame_, target_, J, ref);
    return;
  }
  mutableDynamics().frameTaskRows(frame_, target_, A6_, b6_);
  for (Index i = 0; i < rows_.size(); ++i) {
    J.row(i) = A6_.row(rows_[i]);
    ref[i] = b6_[rows_[i]];
  }
}

}  // namespace smoothstack
