// ContactTask: one rigid contact of an InverseDynamics, the frame held in place.
#pragma once

#include "smoothstack/tasks/dynamics_task.hpp"

namespace smoothstack {

/// The contact's rows of level 0: its frame does not accelerate,
///   [J_c 0] x = -Jdot_c v     (size rows: 6 for Frame6D, LOCAL [m/s^2; rad/s^2]; 3 for
///                              Point3D, the origin's classical acceleration in world axes)
/// with J_c and Jdot_c v that contact's rows only. Its force is left to the dynamics (the
/// FloatingBaseTask) and the levels below. Exact: damping 0 from construction.
class ContactTask : public DynamicsTask {
 public:
  /// contact: the name of one of the dynamics' contacts. Throws InvalidInput (null dynamics),
  /// UnknownTask (no such contact).
  ContactTask(std::string name, std::shared_ptr<InverseDynamics> dynamics,
              const std::string& contact);

  const std::string& contact() const { return contact_; }

 protected:
  void computeRows(MatrixXd& J, VectorXd& ref) override;

 private:
  std::string contact_;
  Index offset_;  // the contact's first force entry (its rows in J_c)
};

}  // namespace smoothstack
