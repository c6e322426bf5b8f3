// The contract of a robot task: an error e(q) in R^m with its Jacobian J = de/dq in the
// tangent space (e(q (+) dq) = e(q) + J dq + o(dq)), and the reference
//     e_dot* = -gain e + feedforward,
// so that a task realised exactly (J qdot = e_dot*) converges as e(t) = e(0) exp(-gain t).
// Gain in 1/s, feedforward in the error's units per second.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "smoothstack/robot.hpp"
#include "smoothstack/task.hpp"

namespace smoothstack {

/// Base of the tasks on a Robot. Subclasses implement computeError() and computeJacobian()
/// on the robot's last update, writing into preallocated storage; update() (called by the
/// stack once per step) runs both and keeps the error, the Jacobian and the reference as state
/// for whoever reads them after the step (a runner, a report).
class RobotTask : public Task {
 public:
  /// Throws InvalidInput on an empty name, a null robot or a bad gain. A task with
  /// `inequality_rows` > 0 implements computeInequalities() too.
  RobotTask(std::string name, std::shared_ptr<Robot> robot, Index rows, double gain = 1.0,
            Index inequality_rows = 0);

  const Robot& robot() const { return *robot_; }
  const std::shared_ptr<Robot>& robotPtr() const { return robot_; }
  Kinematics* kinematics() const override { return robot_.get(); }

  double gain() const { return gain_; }
  void setGain(double gain);  ///< finite, >= 0 [1/s]
  /// Optional e_dot_ff (rows); empty: zero. Throws InvalidInput on a wrong size or NaN.
  const std::optional<VectorXd>& feedforward() const { return feedforward_; }
  void setFeedforward(std::optional<VectorXd> feedforward);

  /// Recomputes error, Jacobian and reference at the robot's last update (NotUpdated before
  /// the first). No allocation.
  void update(double time) override;
  /// The state of the last update().
  const VectorXd& error() const { return error_; }
  const MatrixXd& jacobian() const override { return J_; }
  const VectorXd& reference() const override { return ref_; }
  const MatrixXd& inequalityMatrix() const override { return C_; }
  const VectorXd& inequalityLower() const override { return lower_; }
  const VectorXd& inequalityUpper() const override { return upper_; }

 protected:
  /// e at the robot's last update, into error (rows).
  virtual void computeError(Eigen::Ref<VectorXd> error) = 0;
  /// J at the robot's last update, into J (rows x nv). Called after computeError() in a step,
  /// so it may reuse what that computed.
  virtual void computeJacobian(Eigen::Ref<MatrixXd> J) = 0;
  /// The inequality rows lower <= C qdot <= upper at the robot's last update (inequalityRows()
  /// of them; +-inf: no bound on that side), after computeJacobian(). Called only for a task
  /// with inequality rows; the default throws (such a task must implement it).
  virtual void computeInequalities(Eigen::Ref<MatrixXd> C, Eigen::Ref<VectorXd> lower,
                                   Eigen::Ref<VectorXd> upper);

  std::shared_ptr<Robot> robot_;

 private:
  double gain_;
  std::optional<VectorXd> feedforward_;
  VectorXd error_;
  MatrixXd J_;
  VectorXd ref_;
  MatrixXd C_;
  VectorXd lower_, upper_;
};

/// A selection of the axes [x y z roll pitch yaw] (or [x y z]) of a task; at least one.
using AxisMask = std::vector<bool>;
/// The selected axes' indices; throws InvalidInput on a wrong size or an empty selection.
Eigen::VectorXi maskRows(const AxisMask& mask, std::size_t axes);

}  // namespace smoothstack
