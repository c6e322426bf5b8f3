#include "smoothstack/tasks/relative_frame_task.hpp"

#include <pinocchio/spatial/explog.hpp>

#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {
pinocchio::FrameIndex distinct(const Robot& robot, const std::string& a, const std::string& b) {
  const pinocchio::FrameIndex ia = robot.frameId(a);
  if (ia == robot.frameId(b)) throw InvalidInput("a RelativeFrameTask needs two different frames");
  return ia;
}
}  // namespace

RelativeFrameTask::RelativeFrameTask(std::string name, std::shared_ptr<Robot> robot,
                                     const std::string& frame, const std::string& reference_frame,
                                     std::optional<pinocchio::SE3> target, const AxisMask& mask,
                                     double gain)
    : RobotTask(std::move(name), robot, maskRows(mask, 6).size(), gain),
      frame_id_(distinct(*robot, frame, reference_frame)),
      reference_id_(robot->frameId(reference_frame)),
      mask_(mask),
      rows_(maskRows(mask, 6)),
      ja_(MatrixXd::Zero(6, robot->nv())),
      jb_(MatrixXd::Zero(6, robot->nv())),
      jrel_(MatrixXd::Zero(6, robot->nv())),
      j6_(MatrixXd::Zero(6, robot->nv())) {
  if (target) {
    setTarget(*target);
  } else {
    target_ = currentRelative();
  }
}

void RelativeFrameTask::setTarget(const pinocchio::SE3& target) {
  validatePlacement(target, "task '" + name() + "': target");
  target_ = target;
}

pinocchio::SE3 RelativeFrameTask::currentRelative() const {
  if (robot_->isUpdated()) {
    return robot_->framePlacement(reference_id_).actInv(robot_->framePlacement(frame_id_));
  }
  return placementAtQ0(*robot_, reference_id_).actInv(placementAtQ0(*robot_, frame_id_));
}

void RelativeFrameTask::computeError(Eigen::Ref<VectorXd> error) {
  rel_ = robot_->framePlacement(reference_id_).actInv(robot_->framePlacement(frame_id_));
  error_se3_ = target_.actInv(rel_);
  const Eigen::Matrix<double, 6, 1> e = pinocchio::log6(error_se3_).toVector();
  for (Index i = 0; i < rows_.size(); ++i) error[i] = e[rows_[i]];
}

void RelativeFrameTask::computeJacobian(Eigen::Ref<MatrixXd> J) {
  robot_->frameJacobian(frame_id_, pinocchio::LOCAL, ja_);
  robot_->frameJacobian(reference_id_, pinocchio::LOCAL, jb_);
  const Eigen::Matrix<double, 6, 6> ad = rel_.inverse().toActionMatrix();
  jrel_ = ja_;
  jrel_.noalias() -= ad * jb_;
  pinocchio::Jlog6(error_se3_, jlog_);
  if (rows_.size() == 6) {  // every axis: straight into J, no row selection
    J.noalias() = jlog_ * jrel_;
    return;
  }
  j6_.noalias() = jlog_ * jrel_;
  for (Index i = 0; i < rows_.size(); ++i) J.row(i) = j6_.row(rows_[i]);
}

}  // namespace smoothstack
