#include "smoothstack/tasks/floating_base_task.hpp"

#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {
Index unactuatedRows(const std::shared_ptr<InverseDynamics>& dynamics) {
  const Index nu = checkedDynamics(dynamics).nu();
  if (nu == 0) {
    throw InvalidInput("FloatingBaseTask: robot '" + dynamics->robot().name() +
                       "' has no unactuated coordinates (a fixed base)");
  }
  return nu;
}
}  // namespace

FloatingBaseTask::FloatingBaseTask(std::string name, std::shared_ptr<InverseDynamics> dynamics)
    : DynamicsTask(std::move(name), dynamics, unactuatedRows(dynamics)) {
  setDamping(0.0);
}

void FloatingBaseTask::computeRows(MatrixXd& J, VectorXd& ref) {
  const InverseDynamics& d = dynamics();
  J = d.levelZeroMatrix().topRows(d.nu());
  ref = d.levelZeroVector().head(d.nu());
}

}  // namespace smoothstack
