// ComAccelerationTask: the centre of mass's acceleration driven by a PD to a target.
#pragma once

#include <optional>

#include "smoothstack/tasks/dynamics_task.hpp"
#include "smoothstack/tasks/robot_task.hpp"

namespace smoothstack {

/// [J_com 0] x = a_ref - kp (c - c*) - kd (c_dot - c_dot*) - Jdot_com v, the rows of `mask`
/// over [x y z] (world axes): c (m) the CoM, c_dot = J_com v (m/s), Jdot_com v (m/s^2) its
/// acceleration at v_dot = 0 (InverseDynamics::comJacobianAndDrift); c* (m), c_dot* (m/s),
/// a_ref (m/s^2) the target; kp in 1/s^2, kd in 1/s.
class ComAccelerationTask : public DynamicsTask {
 public:
  /// position: c*; default the CoM at the dynamics' last compute() (or at the robot's q0).
  /// Throws InvalidInput (null dynamics, bad target, gains or mask).
  ComAccelerationTask(std::string name, std::shared_ptr<InverseDynamics> dynamics,
                      std::optional<Eigen::Vector3d> position, double kp, double kd,
                      const AxisMask& mask = AxisMask(3, true));

  const AxisMask& mask() const { return mask_; }
  const Eigen::Vector3d& position() const { return position_; }
  const Eigen::Vector3d& velocity() const { return velocity_; }
  const Eigen::Vector3d& acceleration() const { return acceleration_; }
  double kp() const { return kp_; }
  double kd() const { return kd_; }
  /// c*, c_dot*, a_ref, all finite (InvalidInput, nothing changed, otherwise).
  void setTarget(const Eigen::Vector3d& position,
                 const Eigen::Vector3d& velocity = Eigen::Vector3d::Zero(),
                 const Eigen::Vector3d& acceleration = Eigen::Vector3d::Zero());
  /// Finite and >= 0 (InvalidInput, nothing changed, otherwise).
  void setGains(double kp, double kd);

 protected:
  void computeRows(MatrixXd& J, VectorXd& ref) override;

 private:
  AxisMask mask_;
  Eigen::VectorXi rows_;
  Eigen::Vector3d position_, velocity_, acceleration_;
  double kp_ = 0.0, kd_ = 0.0;
  MatrixXd jcom_;  // 3 x nv
};

}  // namespace smoothstack
