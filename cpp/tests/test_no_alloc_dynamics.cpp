// The torque-level step -- InverseDynamics::compute, the task and force rows, the strict
// hierarchy over x and the torque map -- does not allocate once sized (TALOS on two feet).
#include <gtest/gtest.h>

#include "no_alloc.hpp"
#include "robots.hpp"
#include "smoothstack/dynamics.hpp"
#include "smoothstack/solver.hpp"
#include "smoothstack/stack.hpp"
#include "smoothstack/tasks/com_acceleration_task.hpp"
#include "smoothstack/tasks/contact_task.hpp"
#include "smoothstack/tasks/floating_base_task.hpp"
#include "smoothstack/tasks/force_regularisation_task.hpp"
#include "smoothstack/tasks/frame_acceleration_task.hpp"
#include "smoothstack/tasks/posture_acceleration_task.hpp"
#include "smoothstack/tasks/relative_frame_acceleration_task.hpp"
#include "smoothstack/tasks/zero_force_task.hpp"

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
    EXPECT_EQ(guard.count(), 0) << firstAllocationSite();
  }
  EXPECT_TRUE(std::isfinite(excess));
  EXPECT_TRUE(tau.allFinite());
}

// The torque-level tasks on the one Stack (nv = nx): compute + step + torque allocates nothing
// once the stack's structure is set, at rest and during a transition (a frame task being
// inserted), every task type's update() included.
TEST(NoAlloc, TorqueLevelTasksOnTheStack) {
  auto robot = test::talos();
  auto dyn = std::make_shared<InverseDynamics>(robot);
  dyn->addContact("left", "left_sole_link", ContactType::Frame6D);
  dyn->addContact("right", "right_sole_link", ContactType::Frame6D);
  dyn->addContact("hand", "gripper_left_base_link", ContactType::Point3D);  // a free candidate
  StackOptions options;
  options.duration = 0.1;
  Stack stack(dyn->nx(), options);
  stack.push(std::make_shared<FloatingBaseTask>("base", dyn), 0.0);
  stack.push(std::make_shared<ContactTask>("left", dyn, "left"), 0.0);
  stack.push(std::make_shared<ContactTask>("right", dyn, "right"), 0.0);
  stack.push(std::make_shared<ZeroForceTask>("hand_free", dyn, "hand"), 0.0);
  stack.push(std::make_shared<ComAccelerationTask>("com", dyn, std::nullopt, 40.0, 12.0), 0.0);
  stack.push(std::make_shared<PostureAccelerationTask>("posture", dyn, std::nullopt, 10.0, 6.0),
             0.0);
  FrameAccelerationTarget grip;  // the hands held together as they are
  grip.kp = 30.0;
  grip.kd = 11.0;
  stack.push(std::make_shared<RelativeFrameAccelerationTask>("grip", dyn, "gripper_left_base_link",
                                                             "gripper_right_base_link", grip),
             0.0);
  stack.push(std::make_shared<ForceRegularisationTask>("forces", dyn), 0.0);
  FrameAccelerationTarget target;
  target.placement.translation() = Eigen::Vector3d(0.3, 0.3, 1.0);
  target.kp = 50.0;
  target.kd = 14.0;
  auto head = std::make_shared<FrameAccelerationTask>(
      "head", dyn, "rgbd_link", target, AxisMask{false, false, false, true, true, true});
  VectorXd q = robot->q0();
  VectorXd v = VectorXd::Zero(robot->nv());
  VectorXd tau(dyn->na());
  double excess = 0.0;
  auto step = [&](int k) {
    v.setConstant(1e-3 * k);
    dyn->compute(q, v);
    const VectorXd& x = stack.step(1e-3);
    dyn->torque(x, tau);
    excess += dyn->effortExcess(tau);
  };
  for (int k = 0; k < 3; ++k) step(k);  // warm-up: the structure and the workspaces
  {
    NoAlloc guard;
    for (int k = 0; k < 10; ++k) step(k);
    EXPECT_EQ(guard.count(), 0) << "at rest: " << firstAllocationSite();
  }
  stack.insert(head, 5);  // its activation starts at the next step (which may allocate)
  step(0);
  step(1);
  ASSERT_TRUE(stack.busy());
  {
    NoAlloc guard;
    for (int k = 0; k < 10; ++k) step(k);
    EXPECT_EQ(guard.count(), 0) << "during the activation: " << firstAllocationSite();
  }
  ASSERT_TRUE(stack.busy());
  EXPECT_TRUE(std::isfinite(excess));
  EXPECT_TRUE(tau.allFinite());
}
