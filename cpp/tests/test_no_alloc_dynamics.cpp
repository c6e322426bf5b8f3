// The torque-level step -- InverseDynamics::compute, the task and force rows, the strict
// hierarchy over x and the torque map -- does not allocate once sized (TALOS on two feet).
#include <gtest/gtest.h>

#include "no_alloc.hpp"
#include "robots.hpp"
#include "smoothstack/dynamics.hpp"
#include "smoothstack/solver.hpp"

using namespace smoothstack;

TEST(NoAlloc, TorqueLevelComputeAndSolve) {
  auto robot = test::talos();
  InverseDynamics dyn(robot);
  dyn.addContact("left", "left_sole_link", ContactType::Frame6D);
  dyn.addContact("right", "right_sole_link", ContactType::Frame6D);
  const pinocchio::FrameIndex frames[] = {robot->frameId("base_link"),
                                          robot->frameId("gripper_left_base_link"),
                                          robot->frameId("rgbd_link")};
  std::vector<MatrixXd> A(3, MatrixXd::Zero(6, dyn.nx()));
  std::vector<VectorXd> b(3, VectorXd::Zero(6));
  MatrixXd Af = MatrixXd::Zero(dyn.nf(), dyn.nx());
  VectorXd bf = VectorXd::Zero(dyn.nf());
  VectorXd tau(dyn.na());
  VectorXd q = robot->q0();
  VectorXd v = VectorXd::Zero(robot->nv());
  dyn.compute(q, v);
  std::vector<LevelRef> levels;
  levels.push_back({dyn.levelZeroMatrix(), dyn.levelZeroVector(), -1.0});
  for (int i = 0; i < 3; ++i) levels.push_back({A[i], b[i], -1.0});
  levels.push_back({Af, bf, -1.0});
  HierarchicalSolver solver(dyn.nx());
  FrameAccelerationTarget target;
  target.kp = 100.0;
  target.kd = 20.0;
  auto step = [&](int k) {
    v.setConstant(0.01 * k);
    dyn.compute(q, v);
    for (int i = 0; i < 3; ++i) {
      target.placement = robot->data().oMf[frames[i]];  // the robot's data: never updated here
      dyn.frameTaskRows(frames[i], target, A[i], b[i]);
    }
    dyn.forceRegularisationRows(Af, bf);
    const VectorXd& x = solver.solve(levels);
    dyn.torque(x, tau);
    return dyn.effortExcess(tau);
  };
  for (int k = 0; k < 3; ++k) step(k);  // warm-up: sizes the solver's workspaces
  double excess = 0.0;
  {
    NoAlloc guard;
    for (int k = 0; k < 10; ++k) excess += step(k);
    EXPECT_EQ(guard.count(), 0);
  }
  EXPECT_TRUE(std::isfinite(excess));
  EXPECT_TRUE(tau.allFinite());
}
