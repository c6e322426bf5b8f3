// ForceRegularisationTask: the contact forces driven to their references (the last level).
#pragma once

#include "smoothstack/tasks/dynamics_task.hpp"

namespace smoothstack {

/// [0 I] x = f_ref over every contact force (nf rows; N and N.m in each contact's axes), f_ref
/// the contacts' references as set on the dynamics (InverseDynamics::setForceReference), read
/// at each update. Below the acceleration tasks it picks the force distribution they leave
/// free (e.g. the internal forces between two feet); the stack's damping applies.
class ForceRegularisationTask : public DynamicsTask {
 public:
  /// Throws InvalidInput (null dynamics, no contacts).
  ForceRegularisationTask(std::string name, std::shared_ptr<InverseDynamics> dynamics);

 protected:
  void computeRows(MatrixXd& J, VectorXd& ref) override;
};

}  // namespace smoothstack
