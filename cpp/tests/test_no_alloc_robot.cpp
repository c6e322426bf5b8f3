// A whole robot step -- the robot's kinematics, four frame tasks, the cascade -- does not
// allocate once sizes are fixed: TALOS with the paper's waist, head and hand tasks.
#include <gtest/gtest.h>

#include "no_alloc.hpp"
#include "robots.hpp"
#include "smoothstack/stack.hpp"
#include "smoothstack/tasks/com_task.hpp"
#include "smoothstack/tasks/frame_task.hpp"
#include "smoothstack/tasks/posture_task.hpp"

using namespace smoothstack;

TEST(NoAlloc, TalosRobotStepWithFourFrameTasks) {
  auto robot = test::talos();
  StackOptions o;
  o.duration = 0.05;
  o.damping = 1e-2;
  Stack stack(robot->nv(), o);
  const char* frames[] = {"base_link", "rgbd_link", "gripper_right_base_link",
                          "gripper_left_base_link"};
  for (const char* f : frames) {
    auto t = std::make_shared<FrameTask>(std::string("task_") + f, robot, f);
    pinocchio::SE3 target = t->target();
    target.translation().z() += 0.1;
    t->setTarget(target);
    stack.push(t, 0.0);
  }
  const double dt = 0.002;
  VectorXd q = robot->q0();
  // Warm-up: sizes every workspace.
  for (int k = 0; k < 3; ++k) stack.step(dt, q);
  VectorXd qnext(robot->nq());
  auto steps = [&](int n) {
    NoAlloc guard;
    for (int k = 0; k < n; ++k) {
      const VectorXd& qdot = stack.step(dt, q);
      robot->integrateInto(q, qdot, dt, qnext);
      q.swap(qnext);
    }
    return guard.count();
  };
  EXPECT_EQ(steps(20), 0) << "steady state: " << firstAllocationSite();
  stack.remove("task_rgbd_link");
  stack.step(dt, q);  // starts the removal (logs events: allowed to allocate)
  EXPECT_EQ(steps(10), 0) << "during a swap / deactivation: " << firstAllocationSite();
  EXPECT_GE(robot->revision(), 25u);  // the kinematics really were recomputed
  // In place (out is q), once the first such call has sized the workspace.
  robot->integrateInto(q, stack.step(dt, q), dt, q);
  NoAlloc guard;
  for (int k = 0; k < 10; ++k) robot->integrateInto(q, stack.step(dt, q), dt, q);
  EXPECT_EQ(guard.count(), 0) << "integrateInto in place: " << firstAllocationSite();
}

TEST(NoAlloc, PostureAndComTasksStep) {
  auto robot = test::talos();
  Stack stack(robot->nv());
  auto com = std::make_shared<ComTask>("com", robot);
  stack.push(com, 0.0);
  stack.push(std::make_shared<PostureTask>("posture", robot), 0.0);
  VectorXd q = robot->q0();
  for (int k = 0; k < 3; ++k) stack.step(0.002, q);
  VectorXd qnext(robot->nq());
  NoAlloc guard;
  for (int k = 0; k < 10; ++k) {
    const VectorXd& qdot = stack.step(0.002, q);
    robot->integrateInto(q, qdot, 0.002, qnext);
    q.swap(qnext);
  }
  EXPECT_EQ(guard.count(), 0) << firstAllocationSite();
}

TEST(NoAlloc, TalosStepWithSaturatedJoints) {
  auto robot = test::talos();
  StackOptions o;
  o.duration = 0.05;
  Stack stack(robot->nv(), o);
  // The waist held (the free flyer is never bounded), the hands far out of reach.
  stack.push(std::make_shared<FrameTask>("waist", robot, "base_link"), 0.0);
  const char* frames[] = {"gripper_right_base_link", "gripper_left_base_link"};
  for (const char* f : frames) {
    auto t = std::make_shared<FrameTask>(std::string("task_") + f, robot, f);
    t->setGain(50.0);  // beyond the arms' velocity limits, then their position limits
    pinocchio::SE3 target = t->target();
    target.translation().z() += 1.5;  // far above the head
    t->setTarget(target);
    stack.push(t, 0.0);
  }
  stack.push(std::make_shared<PostureTask>("posture", robot), 0.0);
  const double dt = 0.002;
  VectorXd q = robot->q0(), qnext(robot->nq());
  for (int k = 0; k < 400; ++k) {  // until joints saturate and the set settles
    const VectorXd& qdot = stack.step(dt, q);
    robot->integrateInto(q, qdot, dt, qnext);
    q.swap(qnext);
  }
  ASSERT_FALSE(stack.saturation().empty());
  NoAlloc guard;
  for (int k = 0; k < 50; ++k) {
    const VectorXd& qdot = stack.step(dt, q);
    robot->integrateInto(q, qdot, dt, qnext);
    q.swap(qnext);
  }
  EXPECT_EQ(guard.count(), 0) << firstAllocationSite();
}
