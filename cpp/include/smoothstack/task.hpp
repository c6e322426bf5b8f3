// The task contract of the core: a named (J, ref) pair, ref = e_dot* (eq. 1-2), and optional
// inequality rows lower <= C qdot <= upper on the same level (Kanoun et al. 2011).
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
///
/// A task may also hold inequality rows lower <= C qdot <= upper (inequalityRows() of them,
/// fixed at construction; +-inf: no bound on that side), solved on the same level as its
/// equality rows: the level minimises its equality residual and its violation of the
/// inequalities together, and every level below keeps what it reached (docs/architecture.md,
/// "Inequalities at any level"). A task with inequality rows overrides the three accessors.
class Task {
 public:
  Task(std::string name, Index rows, Index cols, Index inequality_rows = 0);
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

  /// Number of inequality rows (0: an equality task).
  Index inequalityRows() const { return inequality_rows_; }
  /// C (inequalityRows x cols); the default, for a task without inequality rows, is empty.
  virtual const MatrixXd& inequalityMatrix() const;
  /// lower (inequalityRows), -inf where unbounded below.
  virtual const VectorXd& inequalityLower() const;
  /// upper (inequalityRows), +inf where unbounded above.
  virtual const VectorXd& inequalityUpper() const;

  /// Damping of this task's level; empty: the stack's.
  const std::optional<double>& damping() const { return damping_; }
  /// Throws InvalidInput if negative or not finite.
  void setDamping(std::optional<double> damping);

 private:
  std::string name_;
  Index rows_;
  Index cols_;
  Index inequality_rows_;
  std::optional<double> damping_;
};

/// A task with a Jacobian and a reference set by its user (constant between calls), and
/// optionally inequality rows lower <= C qdot <= upper.
class LinearTask : public Task {
 public:
  /// Throws InvalidInput on an empty name, mismatched shapes or non-finite values.
  LinearTask(std::string name, const MatrixXd& J, const VectorXd& ref);
  /// With inequality rows (J may have 0 rows: an inequality task). Throws InvalidInput on the
  /// above, C not m x J.cols(), bounds of another size, NaN, lower > upper, lower = +inf or
  /// upper = -inf.
  LinearTask(std::string name, const MatrixXd& J, const VectorXd& ref, const MatrixXd& C,
             const VectorXd& lower, const VectorXd& upper);

  const MatrixXd& jacobian() const override { return J_; }
  const VectorXd& reference() const override { return ref_; }
  const MatrixXd& inequalityMatrix() const override { return C_; }
  const VectorXd& inequalityLower() const override { return lower_; }
  const VectorXd& inequalityUpper() const override { return upper_; }

  /// Sets both at once; shapes must match the task's (rows x cols, rows). Validated first:
  /// on error nothing changes.
  void set(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref);
  void setJacobian(const Eigen::Ref<const MatrixXd>& J);
  void setReference(const Eigen::Ref<const VectorXd>& ref);
  /// Sets the inequality rows (shapes as at construction), validated first.
  void setInequalities(const Eigen::Ref<const MatrixXd>& C, const Eigen::Ref<const VectorXd>& lower,
                       const Eigen::Ref<const VectorXd>& upper);
  /// Sets the bounds only (the rows' C stays).
  void setInequalityBounds(const Eigen::Ref<const VectorXd>& lower,
                           const Eigen::Ref<const VectorXd>& upper);

 private:
  MatrixXd J_;
  VectorXd ref_;
  MatrixXd C_;
  VectorXd lower_;
  VectorXd upper_;
};

/// Throws InvalidInput naming the task unless its inequality rows are inequalityRows() x
/// cols(), not NaN, lower <= upper, lower < +inf and upper > -inf (the stack's check at each
/// step; a no-op for a task without inequality rows).
void validateTaskInequalities(const Task& task);

}  // namespace smoothstack
