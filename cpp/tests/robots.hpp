// example-robot-data's URDFs for the robot tests (SMOOTHSTACK_ROBOTS_DIR set by CMake).
#pragma once

#include <cstdlib>
#include <memory>
#include <string>

#include "pinocchio_reference.hpp"
#include "smoothstack/robot.hpp"

namespace smoothstack::test {

inline std::string robotsDir() { return SMOOTHSTACK_ROBOTS_DIR; }

/// TALOS as in the paper: free-flyer root, half_sitting from its SRDF.
inline std::shared_ptr<Robot> talos() {
  RobotDescription d;
  d.urdf = robotsDir() + "/talos_data/robots/talos_reduced.urdf";
  d.srdf = robotsDir() + "/talos_data/srdf/talos.srdf";
  d.free_flyer = true;
  return std::make_shared<Robot>(d);
}

inline std::shared_ptr<Robot> ur5() {
  RobotDescription d;
  d.urdf = robotsDir() + "/ur_description/urdf/ur5_robot.urdf";
  return std::make_shared<Robot>(d);
}

inline std::shared_ptr<Robot> solo12() {
  RobotDescription d;
  d.urdf = robotsDir() + "/solo_description/robots/solo12.urdf";
  d.srdf = robotsDir() + "/solo_description/srdf/solo.srdf";
  d.free_flyer = true;
  d.reference = "standing";
  return std::make_shared<Robot>(d);
}

/// TIAGo: continuous wheel joints (nq = 2, nv = 1).
inline std::shared_ptr<Robot> tiago() {
  RobotDescription d;
  d.urdf = robotsDir() + "/tiago_description/robots/tiago.urdf";
  return std::make_shared<Robot>(d);
}

/// A state (q, v) of a robot.
struct State {
  Eigen::VectorXd q, v;
};

/// A seeded random state near q0: q = q0 (+) 0.3 U(-1, 1)^nv, v = U(-1, 1)^nv.
inline State randomState(const Robot& r, unsigned seed) {
  std::srand(seed);
  State s;
  s.q = r.integrate(r.q0(), Eigen::VectorXd::Random(r.nv()) * 0.3, 1.0);
  s.v = Eigen::VectorXd::Random(r.nv());
  return s;
}

/// A frame's Jacobian at q in `rf`, on a scratch Data (independent of the code under test).
inline Eigen::MatrixXd frameJacobianAt(const Robot& r, const Eigen::VectorXd& q,
                                       pinocchio::FrameIndex f, pinocchio::ReferenceFrame rf) {
  pinocchio::Data data(r.model());
  pin::computeJointJacobiansAndFrames(r.model(), data, q);
  return pin::getFrameJacobian(r.model(), data, f, rf);
}

}  // namespace smoothstack::test
