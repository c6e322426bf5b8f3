// Joint limits on robots: targets beyond the joint range, the limits never crossed, the
// tasks as good as the box allows, a start outside the limits, no allocation when saturated.
#include <gtest/gtest.h>

#include "robots.hpp"
#include "smoothstack/stack.hpp"
#include "smoothstack/tasks/frame_task.hpp"
#include "smoothstack/tasks/posture_task.hpp"

using namespace smoothstack;

namespace {

// The largest distance past a position limit over the bounded coordinates.
double violation(const Robot& robot, const VectorXd& q) {
  const JointLimits& lim = *robot.jointLimits();
  double worst = 0.0;
  for (Index i = 0; i < lim.nv(); ++i) {
    const int iq = lim.position_index(i);
    if (iq < 0) continue;
    worst = std::max({worst, q(iq) - lim.position_upper(i), lim.position_lower(i) - q(iq)});
  }
  return worst;
}

}  // namespace

TEST(RobotLimits, PostureBeyondTheRangeStopsAtTheLimits) {
  for (auto robot : {test::ur5(), test::talos()}) {
    const JointLimits& lim = *robot->jointLimits();
    auto posture = std::make_shared<PostureTask>("posture", robot);
    posture->setGain(5.0);
    VectorXd target = robot->q0();
    int beyond = 0;
    for (Index i = 0; i < lim.nv(); ++i) {
      const int iq = lim.position_index(i);
      if (iq < 0 || !std::isfinite(lim.position_upper(i))) continue;
      target(iq) = lim.position_upper(i) + 0.5;  // every bounded joint past its upper limit
      ++beyond;
    }
    ASSERT_GT(beyond, 5);
    posture->setTargetConfiguration(target);
    Stack stack(robot->nv());
    stack.push(posture, 0.0);
    const double dt = 0.002;
    VectorXd q = robot->q0(), qnext(robot->nq());
    double worst = 0.0;
    for (int k = 0; k < 3000; ++k) {
      const VectorXd& qdot = stack.step(dt, q);
      ASSERT_TRUE(qdot.allFinite());
      VectorXd lo, hi;
      ASSERT_TRUE(stack.bounds(&lo, &hi));
      ASSERT_TRUE((qdot.array() >= lo.array() - 1e-12).all() &&
                  (qdot.array() <= hi.array() + 1e-12).all());
      robot->integrateInto(q, qdot, dt, qnext);
      q.swap(qnext);
      worst = std::max(worst, violation(*robot, q));
    }
    EXPECT_LE(worst, 1e-12) << robot->name();
    // At the end every such joint rests at its limit, held by the posture task (level 0).
    EXPECT_GE(static_cast<int>(stack.saturation().size()), beyond - 1) << robot->name();
    for (const Saturation& s : stack.saturation()) {
      EXPECT_EQ(s.side, BoundSide::Upper);
      EXPECT_EQ(s.level, 0);
      EXPECT_GE(s.multiplier, 0.0);
    }
    for (Index i = 0; i < lim.nv(); ++i) {
      const int iq = lim.position_index(i);
      if (iq >= 0 && std::isfinite(lim.position_upper(i)) && target(iq) > lim.position_upper(i))
        EXPECT_NEAR(q(iq), lim.position_upper(i), 1e-3) << robot->name() << " joint " << i;
    }
  }
}

TEST(RobotLimits, StartingOutsideComesBackWithoutError) {
  auto robot = test::ur5();
  const JointLimits& lim = *robot->jointLimits();
  auto posture = std::make_shared<PostureTask>("posture", robot);
  posture->setTargetConfiguration(robot->q0());
  Stack stack(robot->nv());
  stack.push(posture, 0.0);
  VectorXd q = robot->q0();
  q(lim.position_index(2)) = lim.position_upper(2) + 0.3;  // the elbow, 0.3 rad outside
  q(lim.position_index(0)) = lim.position_lower(0) - 0.2;
  const double dt = 0.002;
  VectorXd qnext(robot->nq());
  double previous = violation(*robot, q);
  for (int k = 0; k < 2000; ++k) {
    const VectorXd& qdot = stack.step(dt, q);
    ASSERT_TRUE(qdot.allFinite());
    robot->integrateInto(q, qdot, dt, qnext);
    q.swap(qnext);
    const double now = violation(*robot, q);
    ASSERT_LE(now, previous + 1e-12);  // never further out
    previous = now;
  }
  EXPECT_LE(previous, 0.0);
}

TEST(RobotLimits, TheOptionTurnsTheLimitsOff) {
  auto robot = test::ur5();
  auto make = [&](bool limits) {
    StackOptions o;
    o.joint_limits = limits;
    auto s = std::make_unique<Stack>(robot->nv(), o);
    auto t = std::make_shared<FrameTask>("tool", robot, "tool0");
    t->setGain(20.0);
    pinocchio::SE3 target = t->target();
    target.translation().x() += 3.0;  // out of reach, fast: beyond the velocity limits
    t->setTarget(target);
    s->push(t, 0.0);
    return s;
  };
  const VectorXd q = robot->q0();
  VectorXd lo(robot->nv()), hi(robot->nv());
  robot->velocityBounds(q, 0.002, LimitOptions{}, lo, hi);
  auto off = make(false);
  const VectorXd free = off->step(0.002, q);
  EXPECT_FALSE(off->bounds(nullptr, nullptr));
  EXPECT_TRUE((free.array() > hi.array()).any() || (free.array() < lo.array()).any());
  auto on = make(true);
  const VectorXd bounded = on->step(0.002, q);
  VectorXd used_lo, used_hi;
  ASSERT_TRUE(on->bounds(&used_lo, &used_hi));
  EXPECT_TRUE(used_lo.isApprox(lo) && used_hi.isApprox(hi));
  EXPECT_TRUE((bounded.array() <= hi.array() + 1e-12).all() &&
              (bounded.array() >= lo.array() - 1e-12).all());
  EXPECT_FALSE(on->saturation().empty());
}
