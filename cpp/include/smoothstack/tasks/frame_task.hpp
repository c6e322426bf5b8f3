// FrameTask: the placement of a robot frame driven to a target placement.
#pragma once

#include <pinocchio/spatial/se3.hpp>

#include "smoothstack/tasks/robot_task.hpp"

namespace smoothstack {

/// Error conventions of a pose task.
enum class PoseError {
  /// e = log6(T*^-1 T) in R^6 ([v; w], target axes), J = Jlog6(T*^-1 T) J_LOCAL (pink, mink).
  Log6,
  /// e = [p - p*; log3(R*^T R)], J = [R J_LOCAL,v; Jlog3(R*^T R) J_LOCAL,w] (TSID, PlaCo):
  /// the position error in world axes (m), the rotation error in the target's axes (rad).
  Decoupled,
};

/// Drives the placement T(q) = (R, p) of a frame to T* = (R*, p*) (world frame). Rows
/// [x y z roll pitch yaw] = [linear; angular], of which `mask` keeps a subset. Units: m and rad.
class FrameTask : public RobotTask {
 public:
  /// target: in the world; defaults to the frame's placement at the robot's current q (or q0
  /// before the first update). Throws UnknownName, InvalidInput.
  FrameTask(std::string name, std::shared_ptr<Robot> robot, const std::string& frame,
            std::optional<pinocchio::SE3> target = std::nullopt, PoseError error = PoseError::Log6,
            const AxisMask& mask = AxisMask(6, true), double gain = 1.0);

  pinocchio::FrameIndex frameId() const { return frame_id_; }
  const std::string& frame() const { return robot_->frameName(frame_id_); }
  PoseError errorType() const { return error_type_; }
  const AxisMask& mask() const { return mask_; }
  const pinocchio::SE3& target() const { return target_; }
  /// Throws InvalidInput unless the rotation is in SO(3) (1e-6) and every entry finite.
  void setTarget(const pinocchio::SE3& target);
  /// The frame's placement now (at q, or at q0 before the first update).
  pinocchio::SE3 currentPlacement() const;

 protected:
  void computeError(Eigen::Ref<VectorXd> error) override;
  void computeJacobian(Eigen::Ref<MatrixXd> J) override;

 private:
  pinocchio::FrameIndex frame_id_;
  PoseError error_type_;
  AxisMask mask_;
  Eigen::VectorXi rows_;
  pinocchio::SE3 target_;
  pinocchio::SE3 relative_;  // T*^-1 T of the last computeError()
  MatrixXd jframe_;          // LOCAL frame Jacobian, 6 x nv
  MatrixXd j6_;              // the 6 rows before the mask
  Eigen::Matrix<double, 6, 6> jlog_;
};

/// Checks a placement given by a user (SO(3) within 1e-6, finite); `what` names it.
void validatePlacement(const pinocchio::SE3& T, const std::string& what);
/// The placement of a frame at q0 (a scratch Data: the robot's state is not touched).
pinocchio::SE3 placementAtQ0(const Robot& robot, pinocchio::FrameIndex frame);

}  // namespace smoothstack
