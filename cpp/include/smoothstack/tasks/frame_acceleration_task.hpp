// FrameAccelerationTask: a frame's LOCAL spatial acceleration driven by a PD to a placement.
#pragma once

#include "smoothstack/tasks/dynamics_task.hpp"
#include "smoothstack/tasks/robot_task.hpp"

namespace smoothstack {

/// The rows of InverseDynamics::frameTaskRows, of which `mask` keeps a subset:
///   [J_LOCAL 0] x = a_ref - kp e - kd (nu - nu_ref) - Jdot v,   e = log6(T*^-1 T),
/// rows [x y z roll pitch yaw] = [linear (m/s^2); angular (rad/s^2)] in the frame's LOCAL
/// axes, nu = J_LOCAL v [m/s; rad/s]; kp in 1/s^2, kd in 1/s (FrameAccelerationTarget).
class FrameAccelerationTask : public DynamicsTask {
 public:
  /// Throws InvalidInput (null dynamics, bad target or mask), UnknownName (no such frame).
  FrameAccelerationTask(std::string name, std::shared_ptr<InverseDynamics> dynamics,
                        const std::string& frame, const FrameAccelerationTarget& target,
                        const AxisMask& mask = AxisMask(6, true));

  pinocchio::FrameIndex frameId() const { return frame_; }
  const AxisMask& mask() const { return mask_; }
  const FrameAccelerationTarget& target() const { return target_; }
  /// Validated first (validateFrameAccelerationTarget): on error nothing changes.
  void setTarget(const FrameAccelerationTarget& target);

 protected:
  void computeRows(MatrixXd& J, VectorXd& ref) override;

 private:
  pinocchio::FrameIndex frame_;
  AxisMask mask_;
  Eigen::VectorXi rows_;
  FrameAccelerationTarget target_;
  MatrixXd A6_;  // the 6 rows before the mask
  VectorXd b6_;
};

}  // namespace smoothstack
