// What a stack updates once per control step, before its tasks read it (e.g. a robot's
// kinematics). The core knows only this interface; smoothstack::Robot implements it on
// Pinocchio in the smoothstack::robot library.
#pragma once

#include <Eigen/Core>

namespace smoothstack {

class Kinematics {
 public:
  virtual ~Kinematics() = default;
  /// Dimension of the configuration q.
  virtual Eigen::Index nq() const = 0;
  /// Dimension of the tangent space (the tasks' Jacobian columns).
  virtual Eigen::Index nv() const = 0;
  /// Computes, at q, what the tasks read. Throws InvalidInput before any change on a bad q.
  /// Called once per step by Stack::step(dt, q); must not allocate once sized.
  virtual void update(const Eigen::Ref<const Eigen::VectorXd>& q) = 0;
};

}  // namespace smoothstack
