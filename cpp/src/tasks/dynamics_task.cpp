#include "smoothstack/tasks/dynamics_task.hpp"

#include "smoothstack/errors.hpp"

namespace smoothstack {

InverseDynamics& checkedDynamics(const std::shared_ptr<InverseDynamics>& dynamics) {
  if (!dynamics) throw InvalidInput("a torque-level task needs an InverseDynamics");
  return *dynamics;
}

DynamicsTask::DynamicsTask(std::string name, std::shared_ptr<InverseDynamics> dynamics, Index rows)
    : Task(std::move(name), rows, checkedDynamics(dynamics).nx()),
      dynamics_(std::move(dynamics)),
      revision_(dynamics_->structureRevision()),
      nv_(dynamics_->nv()),
      J_(MatrixXd::Zero(rows, cols())),
      ref_(VectorXd::Zero(rows)) {}

void DynamicsTask::update(double /*time*/) {
  if (dynamics_->structureRevision() != revision_) {
    throw InvalidInput("task '" + name() +
                       "': the contacts of its InverseDynamics changed since it was made (nx "
                       "was " +
                       std::to_string(cols()) + ", now " + std::to_string(dynamics_->nx()) +
                       "): declare every contact before making the tasks");
  }
  if (!dynamics_->isComputed()) {
    throw NotUpdated("task '" + name() +
                     "': call compute(q, v) on its InverseDynamics before the stack's step");
  }
  computeRows(J_, ref_);
}

}  // namespace smoothstack
