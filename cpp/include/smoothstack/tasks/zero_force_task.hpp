// ZeroForceTask: one candidate contact of an InverseDynamics carries no force (a free frame).
#pragma once

#include "smoothstack/tasks/dynamics_task.hpp"

namespace smoothstack {

/// [0 S_c] x = 0: the contact's force entries f[offset, offset + size) are zero (N, N.m), so
/// its frame moves freely (no acceleration constraint). The counterpart of the ContactTask at
/// the same level for a contact declared but not in use. Exact: damping 0 from construction.
/// J and ref are constant.
class ZeroForceTask : public DynamicsTask {
 public:
  /// Throws InvalidInput (null dynamics), UnknownTask (no such contact).
  ZeroForceTask(std::string name, std::shared_ptr<InverseDynamics> dynamics,
                const std::string& contact);

  const std::string& contact() const { return contact_; }

 protected:
  void computeRows(MatrixXd& /*J*/, VectorXd& /*ref*/) override {}

 private:
  std::string contact_;
};

}  // namespace smoothstack
