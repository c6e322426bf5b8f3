// What a stack updates once per control step, before its tasks read it (e.g. a robot's
// kinematics). The core knows only this interface; smoothstack::Robot implements it on
// Pinocchio in the smoothstack::robot library.
#pragma once

#include <Eigen/Core>

namespace smoothstack {

struct JointLimits;

class Kinematics {
 public:
  virtual ~Kinematics() = default;
  /// Dimension of the configuration q.
  virtual Eigen::Index nq() const = 0;
  /// Dimension of the tangent space (the tasks' Jacobian columns).
  virtual Eigen::Index nv() const = 0;
  /// Computes, at q, what the tasks read; returns whether anything changed (false: already at
  /// q). Throws InvalidInput before any change on a bad q. Called by Stack::step(dt, q) for
  /// each task that reads it; must not allocate once sized.
  virtual bool update(const Eigen::Ref<const Eigen::VectorXd>& q) = 0;
  /// Undoes the last update() that changed something (a step that failed after it must leave
  /// no change behind); a second call does nothing.
  virtual void revert() {}
  /// The limits a Stack enforces by default when it steps this kinematics (nullptr: none).
  virtual const JointLimits* jointLimits() const { return nullptr; }
};

}  // namespace smoothstack
