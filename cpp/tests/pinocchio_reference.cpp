#include "pinocchio_reference.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/constrained-dynamics.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/parsers/srdf.hpp>
#include <pinocchio/parsers/urdf.hpp>

namespace smoothstack::test::pin {

void framesForwardKinematics(const Model& model, Data& data, const VectorXd& q) {
  pinocchio::framesForwardKinematics(model, data, q);
}

void computeJointJacobiansAndFrames(const Model& model, Data& data, const VectorXd& q) {
  pinocchio::computeJointJacobians(model, data, q);
  pinocchio::updateFramePlacements(model, data);
}

MatrixXd getFrameJacobian(const Model& model, Data& data, pinocchio::FrameIndex frame,
                          pinocchio::ReferenceFrame rf) {
  MatrixXd J = MatrixXd::Zero(6, model.nv);
  pinocchio::getFrameJacobian(model, data, frame, rf, J);
  return J;
}

VectorXd rnea(const Model& model, Data& data, const VectorXd& q, const VectorXd& v,
              const VectorXd& a) {
  return pinocchio::rnea(model, data, q, v, a);
}

VectorXd aba(const Model& model, Data& data, const VectorXd& q, const VectorXd& v,
             const VectorXd& tau) {
  return pinocchio::aba(model, data, q, v, tau);
}

MatrixXd crba(const Model& model, Data& data, const VectorXd& q) {
  pinocchio::crba(model, data, q, pinocchio::Convention::WORLD);
  return data.M.selfadjointView<Eigen::Upper>();
}

Eigen::Vector3d centerOfMass(const Model& model, Data& data, const VectorXd& q) {
  return pinocchio::centerOfMass(model, data, q);
}

MatrixXd jacobianCenterOfMass(const Model& model, Data& data, const VectorXd& q) {
  return pinocchio::jacobianCenterOfMass(model, data, q);
}

double computeTotalMass(const Model& model) { return pinocchio::computeTotalMass(model); }

VectorXd integrate(const Model& model, const VectorXd& q, const VectorXd& v) {
  return pinocchio::integrate(model, q, v);
}

VectorXd difference(const Model& model, const VectorXd& q0, const VectorXd& q1) {
  return pinocchio::difference(model, q0, q1);
}

VectorXd constraintDynamics(const Model& model, Data& data, const VectorXd& q, const VectorXd& v,
                            const VectorXd& tau, const std::vector<RigidContact>& contacts,
                            VectorXd& lambda) {
  std::vector<pinocchio::RigidConstraintModel> cmodels;
  for (const RigidContact& c : contacts) {
    if (c.six_d) {
      cmodels.emplace_back(pinocchio::CONTACT_6D, model, c.joint, c.placement, pinocchio::LOCAL);
    } else {
      cmodels.emplace_back(pinocchio::CONTACT_3D, model, c.joint, c.placement,
                           pinocchio::LOCAL_WORLD_ALIGNED);
    }
  }
  std::vector<pinocchio::RigidConstraintData> cdatas;
  for (const auto& cm : cmodels) cdatas.emplace_back(cm);
  pinocchio::initConstraintDynamics(model, data, cmodels, cdatas);
  const VectorXd a = pinocchio::constraintDynamics(model, data, q, v, tau, cmodels, cdatas);
  lambda = data.lambda_c;
  return a;
}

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
