// JointTask: a subset of joints driven to target values (and the shared joint-space base).
#pragma once

#include <vector>

#include "smoothstack/tasks/robot_task.hpp"

namespace smoothstack {

/// For the task's joints, e = difference(q*, q) on their velocity rows (q - q* for revolute
/// and prismatic joints, the wrapped angle for continuous ones). J is a selection of identity
/// rows for joints whose tangent space is Euclidean or SO(2), Pinocchio's dDifference
/// otherwise (spherical, planar, free flyer). Units: rad or m.
class JointSpaceTask : public RobotTask {
 public:
  const std::vector<std::string>& joints() const { return joint_names_; }
  const Eigen::VectorXi& qIndices() const { return q_cols_; }  ///< target coordinates in q
  const Eigen::VectorXi& vIndices() const { return v_rows_; }  ///< the task's rows in v
  /// The target as a full configuration (nq); only the task's joints matter.
  const VectorXd& targetConfiguration() const { return q_target_; }
  /// Sets the target from a full configuration (validated like Robot::update's q).
  void setTargetConfiguration(const Eigen::Ref<const VectorXd>& q);
  /// The task's joints' target coordinates, concatenated (qIndices().size()).
  VectorXd jointValues() const { return q_target_(q_cols_); }
  /// Sets them; the resulting configuration is validated first (unit quaternions...).
  void setJointValues(const Eigen::Ref<const VectorXd>& values);
  /// Target = the joints' current values (robot's q, or q0 before the first update).
  void setTargetFromCurrent();

 protected:
  JointSpaceTask(std::string name, std::shared_ptr<Robot> robot,
                 const std::vector<pinocchio::JointIndex>& joint_ids, double gain);
  void computeError(Eigen::Ref<VectorXd> error) override;
  void computeJacobian(Eigen::Ref<MatrixXd> J) override;

 private:
  std::vector<std::string> joint_names_;
  Eigen::VectorXi q_cols_;
  Eigen::VectorXi v_rows_;
  bool identity_ = true;
  VectorXd q_target_;
  VectorXd dq_;     // difference(q*, q), nv
  MatrixXd jfull_;  // dDifference, nv x nv (non-Euclidean joints only)
};

/// Joints chosen by name, in the order given.
class JointTask : public JointSpaceTask {
 public:
  /// values: the joints' target coordinates concatenated (nq of each); default: from q0.
  /// Throws UnknownName, InvalidInput (no joint, duplicates, bad values).
  JointTask(std::string name, std::shared_ptr<Robot> robot, const std::vector<std::string>& joints,
            std::optional<VectorXd> values = std::nullopt, double gain = 1.0);
};

}  // namespace smoothstack
