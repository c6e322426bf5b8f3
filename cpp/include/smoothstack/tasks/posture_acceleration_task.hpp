// PostureAccelerationTask: joint accelerations driven by a PD to a reference configuration.
#pragma once

#include <optional>
#include <vector>

#include "smoothstack/tasks/dynamics_task.hpp"

namespace smoothstack {

/// For the task's joints (every actuated joint by default, or the named ones), their velocity
/// rows j:
///   [I_j 0] x = -kp difference(q*, q)_j - kd v_j
/// i.e. v_dot_j = -kp (q - q*)_j - kd v_j (rad/s^2 or m/s^2; the wrapped angle for a
/// continuous joint); kp in 1/s^2, kd in 1/s. On a joint whose tangent space is not Euclidean
/// (spherical) the PD acts on the tangent-space error (no dDifference term).
class PostureAccelerationTask : public DynamicsTask {
 public:
  /// target: a full configuration (nq; only the task's joints matter); default the robot's
  /// q0. joints: empty for every actuated joint. Throws InvalidInput (null dynamics, bad
  /// target or gains, no joint, a repeated joint or one without a velocity), UnknownName.
  PostureAccelerationTask(std::string name, std::shared_ptr<InverseDynamics> dynamics,
                          std::optional<VectorXd> target, double kp, double kd,
                          const std::vector<std::string>& joints = {});

  const Eigen::VectorXi& vIndices() const { return v_rows_; }  ///< the task's rows in v
  const VectorXd& target() const { return target_; }           ///< q* (nq, normalised)
  double kp() const { return kp_; }
  double kd() const { return kd_; }
  /// Validated like Robot::update's q (then normalised): on error nothing changes.
  void setTarget(const Eigen::Ref<const VectorXd>& q);
  /// Finite and >= 0 (InvalidInput, nothing changed, otherwise).
  void setGains(double kp, double kd);

 protected:
  void computeRows(MatrixXd& J, VectorXd& ref) override;

 private:
  Eigen::VectorXi v_rows_;
  VectorXd target_;
  double kp_ = 0.0, kd_ = 0.0;
  VectorXd dq_;  // difference(q*, q), nv
};

}  // namespace smoothstack
