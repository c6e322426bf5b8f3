#include "smoothstack/tasks/zero_force_task.hpp"

namespace smoothstack {

ZeroForceTask::ZeroForceTask(std::string name, std::shared_ptr<InverseDynamics> dynamics,
                             const std::string& contact)
    : DynamicsTask(std::move(name), dynamics, checkedDynamics(dynamics).contact(contact).size),
      contact_(contact) {
  const Contact& c = this->dynamics().contact(contact);
  jacobianStorage().middleCols(nv() + c.offset, c.size).setIdentity();
  setDamping(0.0);
}

}  // namespace smoothstack
