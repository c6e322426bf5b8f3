// Pinocchio's algorithms as the robot tests' independent reference, behind plain functions.
//
// Each wrapper calls the Pinocchio algorithm of the same name on concrete Eigen types. They are
// compiled once (pinocchio_reference*.cpp, as the library smoothstack_test_reference), with
// optimisation and never under the sanitizers; where libpinocchio_default holds an explicit
// instantiation, the wrapper names its argument types and calls it. A test that called the
// templates itself instantiated Pinocchio's joint visitors in its own object: under ASan +
// UBSan, TALOS's test_dynamics.cpp took 4 min to compile. The code under test stays in the
// sanitized libraries.
#pragma once

#include <Eigen/Core>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <string>
#include <vector>

namespace smoothstack::test::pin {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using pinocchio::Data;
using pinocchio::Model;

/// data.oMi and data.oMf at q.
void framesForwardKinematics(const Model& model, Data& data, const VectorXd& q);
/// Every joint's Jacobian at q (data.J) and the frames' placements.
void computeJointJacobiansAndFrames(const Model& model, Data& data, const VectorXd& q);
/// A frame's 6 x nv Jacobian in `rf`, from data.J (computeJointJacobiansAndFrames first).
MatrixXd getFrameJacobian(const Model& model, Data& data, pinocchio::FrameIndex frame,
                          pinocchio::ReferenceFrame rf);
/// Inverse dynamics: M(q) a + h(q, v).
VectorXd rnea(const Model& model, Data& data, const VectorXd& q, const VectorXd& v,
              const VectorXd& a);
/// Forward dynamics without contact: M(q)^-1 (tau - h(q, v)).
VectorXd aba(const Model& model, Data& data, const VectorXd& q, const VectorXd& v,
             const VectorXd& tau);
/// The whole (symmetric) joint-space mass matrix at q.
MatrixXd crba(const Model& model, Data& data, const VectorXd& q);
/// The centre of mass at q, and its Jacobian (3 x nv).
Eigen::Vector3d centerOfMass(const Model& model, Data& data, const VectorXd& q);
MatrixXd jacobianCenterOfMass(const Model& model, Data& data, const VectorXd& q);
double computeTotalMass(const Model& model);
/// q (+) v and q1 (-) q0 on the model's configuration space.
VectorXd integrate(const Model& model, const VectorXd& q, const VectorXd& v);
VectorXd difference(const Model& model, const VectorXd& q0, const VectorXd& q1);

/// A rigid contact for constraintDynamics: 6D in the joint frame, or 3D aligned with the world.
struct RigidContact {
  pinocchio::JointIndex joint;
  pinocchio::SE3 placement;  // of the contact frame in the joint's
  bool six_d;
};
/// Pinocchio's constrained forward dynamics: v_dot, and the contact forces in `lambda`.
VectorXd constraintDynamics(const Model& model, Data& data, const VectorXd& q, const VectorXd& v,
                            const VectorXd& tau, const std::vector<RigidContact>& contacts,
                            VectorXd& lambda);

/// A model parsed by Pinocchio alone from a URDF file (free-flyer root or fixed), with the
/// rotor parameters of an SRDF file (Pinocchio's own loader) when `srdf` is not empty.
Model buildModel(const std::string& urdf, bool free_flyer, const std::string& srdf);

}  // namespace smoothstack::test::pin
