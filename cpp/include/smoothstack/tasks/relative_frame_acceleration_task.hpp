// RelativeFrameAccelerationTask: the pose of a frame A in a frame B driven by a PD, at the
// torque level (the acceleration counterpart of RelativeFrameTask).
#pragma once

#include "smoothstack/tasks/dynamics_task.hpp"
#include "smoothstack/tasks/robot_task.hpp"

namespace smoothstack {

/// With T_BA = T_B^-1 T_A the pose of A in B and T_AB = T_BA^-1, the relative twist of A in
/// its own (LOCAL) axes is nu_rel = nu_A - Ad(T_AB) nu_B = J_rel v, J_rel = J_A - Ad(T_AB) J_B
/// (LOCAL Jacobians), and its derivative
///   d/dt nu_rel = J_rel v_dot + a_A(0) - Ad(T_AB) a_B(0) + nu_A x (Ad(T_AB) nu_B),
/// a_X(0) the frames' LOCAL spatial accelerations at v_dot = 0, x the motion cross product.
/// The rows, of which `mask` keeps a subset:
///   [J_rel 0] x = a_ref - kp e - kd (nu_rel - nu_ref) - drift,   e = log6(T*^-1 T_BA),
/// [linear (m/s^2); angular (rad/s^2)] in A's axes; the target's placement is T*_BA, its
/// velocity and acceleration nu_ref, a_ref of A relative to B (FrameAccelerationTarget).
/// Invariant to motions of A and B together (e.g. the floating base): bimanual holding.
class RelativeFrameAccelerationTask : public DynamicsTask {
 public:
  /// Throws InvalidInput (null dynamics, bad target or mask, frame == reference_frame),
  /// UnknownName (no such frame).
  RelativeFrameAccelerationTask(std::string name, std::shared_ptr<InverseDynamics> dynamics,
                                const std::string& frame, const std::string& reference_frame,
                                const FrameAccelerationTarget& target,
                                const AxisMask& mask = AxisMask(6, true));

  pinocchio::FrameIndex frameId() const { return frame_; }
  pinocchio::FrameIndex referenceFrameId() const { return reference_; }
  const AxisMask& mask() const { return mask_; }
  const FrameAccelerationTarget& target() const { return target_; }
  /// Validated first (validateFrameAccelerationTarget): on error nothing changes.
  void setTarget(const FrameAccelerationTarget& target);

 protected:
  void computeRows(MatrixXd& J, VectorXd& ref) override;

 private:
  pinocchio::FrameIndex frame_;
  pinocchio::FrameIndex reference_;
  AxisMask mask_;
  Eigen::VectorXi rows_;
  FrameAccelerationTarget target_;
  MatrixXd ja_, jb_, jrel_;  // 6 x nv
  Eigen::Matrix<double, 6, 1> da_, db_, nu_a_, nu_b_;
};

}  // namespace smoothstack
