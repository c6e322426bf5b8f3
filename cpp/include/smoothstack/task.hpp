// The task contract of the core: a named (J, ref) pair, ref = e_dot* (eq. 1-2).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "smoothstack/kinematics.hpp"

namespace smoothstack {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

/// A task as the stack sees it: a Jacobian J (rows x nv) and a reference velocity
/// ref = e_dot* (rows) valid for the current control step. Subclasses compute them in
/// update(); the stack calls update() once per step, then reads jacobian() and reference().
class Task {
 public:
  Task(std::string name, Index rows, Index cols);
  virtual ~Task() = default;
  Task(const Task&) = delete;
  Task& operator=(const Task&) = delete;

  const std::string& name() const { return name_; }
  Index rows() const { return rows_; }
  Index cols() const { return cols_; }

  /// Called by the stack at the start of each step, with the time of that step [s], from the
  /// thread that calls step(). It must not call the stack (the step holds its state lock).
  virtual void update(double /*time*/) {}
  virtual const MatrixXd& jacobian() const = 0;
  /// The kinematics this task reads (a robot), updated by Stack::step(dt, q) before
  /// update(); nullptr for a task that reads none.
  virtual Kinematics* kinematics() const { return nullptr; }
  virtual const VectorXd& reference() const = 0;

  /// Damping of this task's level; empty: the stack's.
  const std::optional<double>& damping() const { return damping_; }
  /// Throws InvalidInput if negative or not finite.
  void setDamping(std::optional<double> damping);

 private:
  std::string name_;
  Index rows_;
  Index cols_;
  std::optional<double> damping_;
};

/// A task with a Jacobian and a reference set by its user (constant between calls).
class LinearTask : public Task {
 public:
  /// Throws InvalidInput on an empty name, mismatched shapes or non-finite values.
  LinearTask(std::string name, const MatrixXd& J, const VectorXd& ref);

  const MatrixXd& jacobian() const override { return J_; }
  const VectorXd& reference() const override { return ref_; }

  /// Sets both at once; shapes must match the task's (rows x cols, rows). Validated first:
  /// on error nothing changes.
  void set(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref);
  void setJacobian(const Eigen::Ref<const MatrixXd>& J);
  void setReference(const Eigen::Ref<const VectorXd>& ref);

 private:
  MatrixXd J_;
  VectorXd ref_;
};

}  // namespace smoothstack
