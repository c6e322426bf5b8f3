// ComTask: the centre of mass driven to a target position.
#pragma once

#include "smoothstack/tasks/robot_task.hpp"

namespace smoothstack {

/// e = (c - c*)[mask], J = J_com[mask], with c and J_com = dc/dq in the world frame (m),
/// computed once per robot update (and only if a task asks for them).
class ComTask : public RobotTask {
 public:
  /// target: world position (m); default: the current CoM (at q, or q0 before an update).
  ComTask(std::string name, std::shared_ptr<Robot> robot,
          std::optional<Eigen::Vector3d> target = std::nullopt,
          const AxisMask& mask = AxisMask(3, true), double gain = 1.0);

  const AxisMask& mask() const { return mask_; }
  const Eigen::Vector3d& target() const { return target_; }
  void setTarget(const Eigen::Vector3d& target);  ///< finite
  Eigen::Vector3d currentCom() const;

 protected:
  void computeError(Eigen::Ref<VectorXd> error) override;
  void computeJacobian(Eigen::Ref<MatrixXd> J) override;

 private:
  AxisMask mask_;
  Eigen::VectorXi rows_;
  Eigen::Vector3d target_;
};

}  // namespace smoothstack
