// Pinocchio's URDF and SRDF parsers, the model reference of pinocchio_reference.hpp.
#include <pinocchio/parsers/srdf.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include "pinocchio_reference.hpp"

namespace smoothstack::test::pin {

Model buildModel(const std::string& urdf, bool free_flyer, const std::string& srdf) {
  Model model;
  if (free_flyer) {
    pinocchio::urdf::buildModel(urdf, pinocchio::JointModelFreeFlyer(), model);
  } else {
    pinocchio::urdf::buildModel(urdf, model);
  }
  if (!srdf.empty()) pinocchio::srdf::loadRotorParameters(model, srdf, false);
  return model;
}

}  // namespace smoothstack::test::pin
