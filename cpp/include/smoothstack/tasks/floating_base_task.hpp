// FloatingBaseTask: the unactuated rows of the dynamics, the first rows of level 0.
#pragma once

#include "smoothstack/tasks/dynamics_task.hpp"

namespace smoothstack {

/// The rows of M v_dot + h = S^T tau + J_c^T f that no torque acts on (6 for a free flyer):
///   [M_u  -J_c,u^T] x = -h_u     (N and N.m: the floating base's wrench balance)
/// over every contact of the dynamics: each declared contact's force enters here, so each needs
/// its ContactTask or its ZeroForceTask in the stack (a force no level constrains is free for
/// the lower levels: a phantom support). Exact: its damping is 0 from construction.
class FloatingBaseTask : public DynamicsTask {
 public:
  /// Throws InvalidInput on a null dynamics or a robot without unactuated coordinates (a
  /// fixed base).
  FloatingBaseTask(std::string name, std::shared_ptr<InverseDynamics> dynamics);

 protected:
  void computeRows(MatrixXd& J, VectorXd& ref) override;
};

}  // namespace smoothstack
