// The reference kinematics and dynamics (pinocchio_reference.hpp).
#include "pinocchio_reference.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea.hpp>

namespace smoothstack::test::pin {

namespace {
// The argument types of the instantiations compiled into libpinocchio_default: naming them
// here calls those, instead of instantiating the algorithms again in this file.
using RefV = Eigen::Ref<const VectorXd>;
}  // namespace

void framesForwardKinematics(const Model& model, Data& data, const VectorXd& q) {
  pinocchio::framesForwardKinematics(model, data, q);
}

void computeJointJacobiansAndFrames(const Model& model, Data& data, const VectorXd& q) {
  pinocchio::computeJointJacobians(model, data, q);
  pinocchio::updateFramePlacements(model, data);
}

MatrixXd getFrameJacobian(const Model& model, Data& data, pinocchio::FrameIndex frame,
                          pinocchio::ReferenceFrame rf) {
  Data::Matrix6x J = Data::Matrix6x::Zero(6, model.nv);
  pinocchio::getFrameJacobian(model, data, frame, rf, J);
  return J;
}

VectorXd rnea(const Model& model, Data& data, const VectorXd& q, const VectorXd& v,
              const VectorXd& a) {
  return pinocchio::rnea<double, 0, pinocchio::JointCollectionDefaultTpl, RefV, RefV, RefV>(
      model, data, RefV(q), RefV(v), RefV(a));
}

VectorXd aba(const Model& model, Data& data, const VectorXd& q, const VectorXd& v,
             const VectorXd& tau) {
  return pinocchio::aba<double, 0, pinocchio::JointCollectionDefaultTpl, RefV, RefV, RefV>(
      model, data, RefV(q), RefV(v), RefV(tau), pinocchio::Convention::WORLD);
}

MatrixXd crba(const Model& model, Data& data, const VectorXd& q) {
  pinocchio::crba<double, 0, pinocchio::JointCollectionDefaultTpl, RefV>(
      model, data, RefV(q), pinocchio::Convention::WORLD);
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

}  // namespace smoothstack::test::pin
