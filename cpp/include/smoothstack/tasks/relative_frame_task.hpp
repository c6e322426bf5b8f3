// RelativeFrameTask: the pose of a frame A in a frame B driven to a target.
#pragma once

#include <pinocchio/spatial/se3.hpp>

#include "smoothstack/tasks/frame_task.hpp"

namespace smoothstack {

/// Drives T_BA = T_B^-1 T_A to T*: e = log6(T*^-1 T_BA) (target axes; m, rad) and, with the
/// LOCAL Jacobians (dT_X = T_X exp(J_X dq)), J = Jlog6(T*^-1 T_BA) (J_A - Ad(T_BA^-1) J_B).
/// Invariant to motions that move A and B together (e.g. the free flyer): bimanual holding.
class RelativeFrameTask : public RobotTask {
 public:
  /// target: the desired T_BA; defaults to the current one. Throws UnknownName, InvalidInput
  /// (also for A == B).
  RelativeFrameTask(std::string name, std::shared_ptr<Robot> robot, const std::string& frame,
                    const std::string& reference_frame,
                    std::optional<pinocchio::SE3> target = std::nullopt,
                    const AxisMask& mask = AxisMask(6, true), double gain = 1.0);

  pinocchio::FrameIndex frameId() const { return frame_id_; }
  pinocchio::FrameIndex referenceFrameId() const { return reference_id_; }
  const std::string& frame() const { return robot_->frameName(frame_id_); }
  const std::string& referenceFrame() const { return robot_->frameName(reference_id_); }
  const AxisMask& mask() const { return mask_; }
  const pinocchio::SE3& target() const { return target_; }
  void setTarget(const pinocchio::SE3& target);
  /// T_BA now (at q, or q0 before the first update).
  pinocchio::SE3 currentRelative() const;

 protected:
  void computeError(Eigen::Ref<VectorXd> error) override;
  void computeJacobian(Eigen::Ref<MatrixXd> J) override;

 private:
  pinocchio::FrameIndex frame_id_;
  pinocchio::FrameIndex reference_id_;
  AxisMask mask_;
  Eigen::VectorXi rows_;
  pinocchio::SE3 target_;
  pinocchio::SE3 rel_;        // T_BA of the last computeError()
  pinocchio::SE3 error_se3_;  // T*^-1 T_BA
  MatrixXd ja_, jb_, jrel_, j6_;
  Eigen::Matrix<double, 6, 6> jlog_;
};

}  // namespace smoothstack
