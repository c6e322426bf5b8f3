// DynamicsTask: the base of the torque-level tasks, rows over x = (v_dot, f) read from an
// InverseDynamics (dynamics.hpp), for the one Stack with nv = nx.
//
// The cycle, once per control step:
//   dynamics.compute(q, v);        // M, h, J_c, drifts at the measured state
//   x = stack.step(dt);            // every task's update() reads that compute()
//   dynamics.torque(x, tau);       // tau = T x + t (affine in x: blending x blends tau)
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "smoothstack/dynamics.hpp"
#include "smoothstack/task.hpp"

namespace smoothstack {

/// A task of rows rows over x (nx columns) on an InverseDynamics. The dynamics' contacts are
/// fixed when the task is made (nx with them): declare every candidate contact first. update()
/// throws InvalidInput if they changed since, NotUpdated before the first compute(); it reads
/// the last compute() (calling compute() once per step is the user's job) and does not
/// allocate. kinematics() is null: the stack updates no robot for these tasks, so it also puts
/// no joint-limit bounds on x.
class DynamicsTask : public Task {
 public:
  /// Throws InvalidInput on an empty name or a null dynamics.
  DynamicsTask(std::string name, std::shared_ptr<InverseDynamics> dynamics, Index rows);

  const InverseDynamics& dynamics() const { return *dynamics_; }
  const std::shared_ptr<InverseDynamics>& dynamicsPtr() const { return dynamics_; }

  /// Checks the dynamics (structure unchanged, computed), then computeRows().
  void update(double time) override;
  const MatrixXd& jacobian() const override { return J_; }
  const VectorXd& reference() const override { return ref_; }

 protected:
  /// Fills the rows at the last compute(): J (rows x nx, as left by the last call: parts that
  /// never change may be written once in the constructor) and ref (rows).
  virtual void computeRows(MatrixXd& J, VectorXd& ref) = 0;
  InverseDynamics& mutableDynamics() { return *dynamics_; }
  MatrixXd& jacobianStorage() { return J_; }  ///< for a constructor writing a constant part
  Index nv() const { return nv_; }

 private:
  std::shared_ptr<InverseDynamics> dynamics_;
  std::uint64_t revision_;
  Index nv_;
  MatrixXd J_;
  VectorXd ref_;
};

/// The checked dynamics of a task's constructor (InvalidInput if null).
InverseDynamics& checkedDynamics(const std::shared_ptr<InverseDynamics>& dynamics);

}  // namespace smoothstack
