#include "smoothstack/tasks/force_regularisation_task.hpp"

#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {
Index forceRows(const std::shared_ptr<InverseDynamics>& dynamics) {
  const Index nf = checkedDynamics(dynamics).nf();
  if (nf == 0) throw InvalidInput("ForceRegularisationTask: the dynamics has no contacts");
  return nf;
}
}  // namespace

ForceRegularisationTask::ForceRegularisationTask(std::string name,
                                                 std::shared_ptr<InverseDynamics> dynamics)
    : DynamicsTask(std::move(name), dynamics, forceRows(dynamics)) {}

void ForceRegularisationTask::computeRows(MatrixXd& J, VectorXd& ref) {
  dynamics().forceRegularisationRows(J, ref);
}

}  // namespace smoothstack
