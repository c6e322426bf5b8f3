// Pinocchio's constrained forward dynamics, the contact reference of pinocchio_reference.hpp:
// a file of its own because its templates take most of the reference's compile time.
#include <pinocchio/algorithm/constrained-dynamics.hpp>

#include "pinocchio_reference.hpp"

namespace smoothstack::test::pin {

VectorXd constraintDynamics(const Model& model, Data& data, const VectorXd& q, const VectorXd& v,
                            const VectorXd& tau, const std::vector<RigidContact>& contacts,
                            VectorXd& lambda) {
  pinocchio::RigidConstraintModelVector cmodels;
  for (const RigidContact& c : contacts) {
    if (c.six_d) {
      cmodels.emplace_back(pinocchio::CONTACT_6D, model, c.joint, c.placement, pinocchio::LOCAL);
    } else {
      cmodels.emplace_back(pinocchio::CONTACT_3D, model, c.joint, c.placement,
                           pinocchio::LOCAL_WORLD_ALIGNED);
    }
  }
  pinocchio::RigidConstraintDataVector cdatas;
  for (const auto& cm : cmodels) cdatas.emplace_back(cm);
  pinocchio::initConstraintDynamics(model, data, cmodels, cdatas);
  pinocchio::ProximalSettings settings;  // the default: exact, no proximal iteration
  const VectorXd a =
      pinocchio::constraintDynamics(model, data, q, v, tau, cmodels, cdatas, settings);
  lambda = data.lambda_c;
  return a;
}

}  // namespace smoothstack::test::pin
