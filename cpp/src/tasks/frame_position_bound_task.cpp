#include "smoothstack/tasks/frame_position_bound_task.hpp"

#include <cmath>
#include <limits>

#include "smoothstack/errors.hpp"
#include "smoothstack/limits.hpp"
#include "smoothstack/tasks/frame_task.hpp"

namespace smoothstack {

namespace {
const std::shared_ptr<Robot>& boundRobot(const std::shared_ptr<Robot>& robot,
                                         const std::string& name) {
  if (!robot) throw InvalidInput("task '" + name + "': robot is null");
  return robot;
}

void boundGain(double gain, const std::string& name) {
  if (!std::isfinite(gain) || gain < 0.0) {
    throw InvalidInput("task '" + name + "': gain must be finite and >= 0");
  }
}
}  // namespace

FramePositionBoundTask::FramePositionBoundTask(std::string name, std::shared_ptr<Robot> robot,
                                               const std::string& frame,
                                               const pinocchio::SE3& region,
                                               const Eigen::Vector3d& lower,
                                               const Eigen::Vector3d& upper, double gain)
    : Task(name, 0, boundRobot(robot, name)->nv(), 3),
      robot_(std::move(robot)),
      frame_id_(robot_->frameId(frame)),
      region_(pinocchio::SE3::Identity()),
      lower_(lower),
      upper_(upper),
      y_(Eigen::Vector3d::Zero()),
      gain_(gain),
      J_(0, robot_->nv()),
      ref_(0),
      jframe_(MatrixXd::Zero(6, robot_->nv())),
      C_(MatrixXd::Zero(3, robot_->nv())),
      lower_rate_(VectorXd::Constant(3, -std::numeric_limits<double>::infinity())),
      upper_rate_(VectorXd::Constant(3, std::numeric_limits<double>::infinity())) {
  setRegion(region);
  setBounds(lower, upper);
  setGain(gain);
}

const std::string& FramePositionBoundTask::frame() const { return robot_->frameName(frame_id_); }

void FramePositionBoundTask::setRegion(const pinocchio::SE3& region) {
  validatePlacement(region, "task '" + name() + "': region");
  region_ = region;
}

void FramePositionBoundTask::setBounds(const Eigen::Vector3d& lower, const Eigen::Vector3d& upper) {
  validateBoundValues(lower, upper, "task '" + name() + "': position bounds: ");
  lower_ = lower;
  upper_ = upper;
}

void FramePositionBoundTask::setGain(double gain) {
  boundGain(gain, name());
  gain_ = gain;
}

void FramePositionBoundTask::update(double /*time*/) {
  robot_->requireUpdated("FramePositionBoundTask::update");
  const pinocchio::SE3& T = robot_->framePlacement(frame_id_);
  const Eigen::Matrix3d& R = region_.rotation();
  y_.noalias() = R.transpose() * (T.translation() - region_.translation());
  // The linear rows of LOCAL_WORLD_ALIGNED: the frame origin's velocity in world axes.
  robot_->frameJacobian(frame_id_, pinocchio::LOCAL_WORLD_ALIGNED, jframe_);
  C_.noalias() = R.transpose() * jframe_.topRows(3);
  for (Index a = 0; a < 3; ++a) {
    // -inf - finite stays -inf, +inf likewise: an unbounded side stays unbounded.
    lower_rate_(a) = std::isfinite(lower_(a)) ? -gain_ * (y_(a) - lower_(a)) : lower_(a);
    upper_rate_(a) = std::isfinite(upper_(a)) ? gain_ * (upper_(a) - y_(a)) : upper_(a);
  }
}

}  // namespace smoothstack
