#include "smoothstack/tasks/contact_task.hpp"

namespace smoothstack {

ContactTask::ContactTask(std::string name, std::shared_ptr<InverseDynamics> dynamics,
                         const std::string& contact)
    : DynamicsTask(std::move(name), dynamics, checkedDynamics(dynamics).contact(contact).size),
      contact_(contact),
      offset_(dynamics->contact(contact).offset) {
  setDamping(0.0);
}

void ContactTask::computeRows(MatrixXd& J, VectorXd& ref) {
  const InverseDynamics& d = dynamics();
  const Index n = J.rows();
  J.leftCols(nv()) = d.contactJacobian().middleRows(offset_, n);  // the force columns stay 0
  ref = -d.contactDrift().segment(offset_, n);
}

}  // namespace smoothstack
