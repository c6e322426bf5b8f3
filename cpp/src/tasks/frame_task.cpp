#include "smoothstack/tasks/frame_task.hpp"

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/spatial/explog.hpp>

#include "smoothstack/errors.hpp"

namespace smoothstack {

void validatePlacement(const pinocchio::SE3& T, const std::string& what) {
  if (!T.rotation().allFinite() || !T.translation().allFinite()) {
    throw InvalidInput(what + " must be finite (got NaN or Inf)");
  }
  const Eigen::Matrix3d R = T.rotation();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      R.determinant() < 0.0) {
    throw InvalidInput(what + " has a rotation that is not in SO(3)");
  }
}

pinocchio::SE3 placementAtQ0(const Robot& robot, pinocchio::FrameIndex frame) {
  pinocchio::Data data(robot.model());
  pinocchio::framesForwardKinematics(robot.model(), data, robot.q0());
  return data.oMf[frame];
}

FrameTask::FrameTask(std::string name, std::shared_ptr<Robot> robot, const std::string& frame,
                     std::optional<pinocchio::SE3> target, PoseError error, const AxisMask& mask,
                     double gain)
    : RobotTask(std::move(name), robot, maskRows(mask, 6).size(), gain),
      frame_id_(robot->frameId(frame)),
      error_type_(error),
      mask_(mask),
      rows_(maskRows(mask, 6)),
      jframe_(MatrixXd::Zero(6, robot->nv())),
      j6_(MatrixXd::Zero(6, robot->nv())) {
  if (target) {
    setTarget(*target);
  } else {
    target_ = currentPlacement();
  }
}

void FrameTask::setTarget(const pinocchio::SE3& target) {
  validatePlacement(target, "task '" + name() + "': target");
  target_ = target;
}

pinocchio::SE3 FrameTask::currentPlacement() const {
  return robot_->isUpdated() ? robot_->framePlacement(frame_id_)
                             : placementAtQ0(*robot_, frame_id_);
}

void FrameTask::computeError(Eigen::Ref<VectorXd> error) {
  const pinocchio::SE3& T = robot_->framePlacement(frame_id_);
  Eigen::Matrix<double, 6, 1> e;
  if (error_type_ == PoseError::Log6) {
    relative_ = target_.actInv(T);
    e = pinocchio::log6(relative_).toVector();
  } else {
    relative_.rotation() = target_.rotation().transpose() * T.rotation();
    e.head<3>() = T.translation() - target_.translation();
    e.tail<3>() = pinocchio::log3(relative_.rotation());
  }
  for (Index i = 0; i < rows_.size(); ++i) error[i] = e[rows_[i]];
}

namespace {
// out = A * jframe, column by column, skipping jframe's zero columns (those outside the
// frame's support: TALOS's legs for a hand, 23 of 38 columns), whose product is zero.
void supportProduct(const Eigen::Matrix<double, 6, 6>& A, const MatrixXd& jframe,
                    Eigen::Ref<MatrixXd> out) {
  // out has 6 rows: its columns, like jframe's, are contiguous (fixed-size products).
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  for (Index c = 0; c < jframe.cols(); ++c) {
    const Eigen::Map<const Vector6> col(jframe.col(c).data());
    Eigen::Map<Vector6> dst(out.col(c).data());
    if (col(0) != 0.0 || col(1) != 0.0 || col(2) != 0.0 || col(3) != 0.0 || col(4) != 0.0 ||
        col(5) != 0.0) {
      dst.noalias() = A * col;
    } else {
      dst.setZero();
    }
  }
}
}  // namespace

void FrameTask::computeJacobian(Eigen::Ref<MatrixXd> J) {
  robot_->frameJacobian(frame_id_, pinocchio::LOCAL, jframe_);
  if (error_type_ == PoseError::Log6) {
    pinocchio::Jlog6(relative_, jlog_);
    if (rows_.size() == 6) {  // every axis: straight into J, no row selection
      supportProduct(jlog_, jframe_, J);
      return;
    }
    supportProduct(jlog_, jframe_, j6_);
  } else {
    const Eigen::Matrix3d& R = robot_->framePlacement(frame_id_).rotation();
    j6_.topRows<3>().noalias() = R * jframe_.topRows<3>();
    Eigen::Matrix3d jlog3;
    pinocchio::Jlog3(relative_.rotation(), jlog3);
    j6_.bottomRows<3>().noalias() = jlog3 * jframe_.bottomRows<3>();
  }
  for (Index i = 0; i < rows_.size(); ++i) J.row(i) = j6_.row(rows_[i]);
}

}  // namespace smoothstack
