// A contact change at the torque level is a transition: Stack::replace of a rigid contact
// (ContactTask) by its released twin (ZeroForceTask) and back, on TALOS standing on both feet
// along a smooth synthetic trajectory (q(t), v(t)). Checked against two stacks that never
// change (always in contact, always released): x is their blend at every step, the floating-base
// rows hold exactly through it, the released force is zero, and the largest per-step torque
// change halves with the control period in smooth mode and not in classic mode.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "robots.hpp"
#include "smoothstack/dynamics.hpp"
#include "smoothstack/stack.hpp"
#include "smoothstack/tasks/com_acceleration_task.hpp"
#include "smoothstack/tasks/contact_task.hpp"
#include "smoothstack/tasks/floating_base_task.hpp"
#include "smoothstack/tasks/force_regularisation_task.hpp"
#include "smoothstack/tasks/frame_acceleration_task.hpp"
#include "smoothstack/tasks/posture_acceleration_task.hpp"
#include "smoothstack/tasks/zero_force_task.hpp"

using namespace smoothstack;

namespace {

constexpr double kDuration = 0.3;      // s, each transition
constexpr double kRelease = 0.1;       // s, when the left contact is released
constexpr double kMake = 0.6;          // s, when it is made again
constexpr double kEnd = 1.0;           // s
constexpr double kOmega = 2.0 * M_PI;  // rad/s, of the synthetic motion

struct Controller {
  std::shared_ptr<InverseDynamics> dyn;
  Stack stack;
  std::shared_ptr<FloatingBaseTask> base;
  std::shared_ptr<ContactTask> left, right;
  std::shared_ptr<ZeroForceTask> left_free;
  Controller(std::shared_ptr<InverseDynamics> d, StackOptions o, bool released)
      : dyn(std::move(d)), stack(dyn->nx(), o) {
    base = std::make_shared<FloatingBaseTask>("floating_base", dyn);
    left = std::make_shared<ContactTask>("contact:left", dyn, "left");
    right = std::make_shared<ContactTask>("contact:right", dyn, "right");
    left_free = std::make_shared<ZeroForceTask>("released:left", dyn, "left");
    stack.push(base, 0.0);
    if (released) {
      stack.push(left_free, 0.0);
    } else {
      stack.push(left, 0.0);
    }
    stack.push(right, 0.0);
    stack.push(std::make_shared<ComAccelerationTask>("com", dyn, std::nullopt, 40.0, 13.0), 0.0);
    stack.push(std::make_shared<PostureAccelerationTask>("posture", dyn, std::nullopt, 10.0, 6.0),
               0.0);
    stack.push(std::make_shared<ForceRegularisationTask>("force_regularisation", dyn), 0.0);
  }
};

struct Jumps {
  double release = 0.0, make = 0.0;
};

// Runs the schedule at period dt; checks the blend and level 0 at every step.
Jumps run(Mode mode, double dt) {
  auto robot = test::talos();
  auto dyn = std::make_shared<InverseDynamics>(robot);
  dyn->addContact("left", "left_sole_link", ContactType::Frame6D);
  dyn->addContact("right", "right_sole_link", ContactType::Frame6D);
  VectorXd share = VectorXd::Zero(6);
  share(2) = 450.0;  // N, about half of TALOS's weight
  dyn->setForceReference("left", share);
  dyn->setForceReference("right", share);
  StackOptions o;
  o.duration = kDuration;
  o.mode = mode;
  o.damping = 1e-6;
  Controller c(dyn, o, false);
  // The same dynamics read by the two fixed stacks: each step computes it once.
  Controller with(dyn, o, false), without(dyn, o, true);
  const Index nv = robot->nv();
  const Index nu = dyn->nu();
  // A smooth motion of the upper body's joints (the free flyer still): q0 (+) w(t).
  VectorXd direction = VectorXd::Zero(nv);
  for (Index j = 6 + 12; j < nv; ++j) direction(j) = 0.05 * std::cos(0.7 * j);
  VectorXd prev_tau;
  Jumps jumps;
  const int n = static_cast<int>(std::lround(kEnd / dt));
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    if (std::abs(t - kRelease) < 0.5 * dt) c.stack.replace("contact:left", c.left_free);
    if (std::abs(t - kMake) < 0.5 * dt) c.stack.replace("released:left", c.left);
    const VectorXd q = test::pin::integrate(robot->model(), robot->q0(),
                                            VectorXd(direction * std::sin(kOmega * t)));
    const VectorXd v = direction * (kOmega * std::cos(kOmega * t));
    dyn->compute(q, v);
    const VectorXd x = c.stack.step(dt);
    const VectorXd x_with = with.stack.step(dt);
    const VectorXd x_without = without.stack.step(dt);
    // x is the blend of the two strict laws with the progress the step used.
    // A replacement is a direct blend: its tasks are those of the stack it goes to.
    double alpha = -1.0;  // towards the released law
    for (const TransitionInfo& tr : c.stack.transitions()) {
      alpha = tr.tasks.at(1) == "released:left" ? tr.alpha : 1.0 - tr.alpha;
    }
    const double settled = kRelease + (mode == Mode::Smooth ? kDuration : 0.0);
    const bool released = t > settled - 0.5 * dt && t < kMake - 0.5 * dt;
    if (alpha >= 0.0) {
      EXPECT_LE((x - ((1.0 - alpha) * x_with + alpha * x_without)).lpNorm<Eigen::Infinity>(),
                1e-7 * (1.0 + x_with.lpNorm<Eigen::Infinity>()))
          << "t = " << t;
    } else if (released) {
      EXPECT_LE((x - x_without).lpNorm<Eigen::Infinity>(), 1e-7 * (1.0 + x.norm())) << t;
      EXPECT_LE(x.segment(nv, 6).lpNorm<Eigen::Infinity>(), 1e-9) << "t = " << t;
    } else {
      EXPECT_LE((x - x_with).lpNorm<Eigen::Infinity>(), 1e-7 * (1.0 + x.norm())) << t;
    }
    // The floating-base rows hold exactly, whatever the blend (both laws satisfy them).
    const VectorXd r0 = dyn->levelZeroMatrix().topRows(nu) * x - dyn->levelZeroVector().head(nu);
    EXPECT_LE(r0.lpNorm<Eigen::Infinity>(), 1e-7 * (1.0 + dyn->levelZeroVector().norm()))
        << "t = " << t;
    VectorXd tau(dyn->na());
    dyn->torque(x, tau);
    if (prev_tau.size()) {
      const double jump = (tau - prev_tau).lpNorm<Eigen::Infinity>();
      if (t >= kRelease && t <= kRelease + kDuration + 2 * dt)
        jumps.release = std::max(jumps.release, jump);
      if (t >= kMake && t <= kMake + kDuration + 2 * dt) jumps.make = std::max(jumps.make, jump);
    }
    prev_tau = tau;
  }
  EXPECT_FALSE(c.stack.busy());
  EXPECT_EQ(c.stack.order()[1], "contact:left");
  return jumps;
}

}  // namespace

TEST(DynamicsContactChange, ReleaseAndMakeAreBlendsWhoseTorquesAreLipschitzInTime) {
  // Periods of 4 and 2 ms (75 and 150 steps per transition): the sanitizer build runs this too.
  const Jumps smooth = run(Mode::Smooth, 4e-3);
  const Jumps smooth_half = run(Mode::Smooth, 2e-3);
  const Jumps classic = run(Mode::Classic, 4e-3);
  const Jumps classic_half = run(Mode::Classic, 2e-3);
  EXPECT_LT(smooth_half.release / smooth.release, 0.7);
  EXPECT_LT(smooth_half.make / smooth.make, 0.7);
  EXPECT_GT(classic_half.release / classic.release, 0.9);
  EXPECT_GT(classic_half.make / classic.make, 0.9);
  EXPECT_GT(classic.release, 10.0 * smooth.release);
  EXPECT_GT(classic.make, 10.0 * smooth.make);
}

namespace {

// Every operation of the stack on torque-level tasks, one after the other, each given time to
// finish before the next: the largest per-step |Δtau| in each operation's window.
std::vector<double> jumpsPerOperation(Mode mode, double dt) {
  auto robot = test::talos();
  auto dyn = std::make_shared<InverseDynamics>(robot);
  dyn->addContact("left", "left_sole_link", ContactType::Frame6D);
  dyn->addContact("right", "right_sole_link", ContactType::Frame6D);
  VectorXd share = VectorXd::Zero(6);
  share(2) = 450.0;
  dyn->setForceReference("left", share);
  dyn->setForceReference("right", share);
  StackOptions o;
  o.duration = 0.1;
  o.mode = mode;
  o.damping = 1e-6;
  Controller c(dyn, o, false);
  dyn->compute(robot->q0(), VectorXd::Zero(robot->nv()));
  // Two hand tasks whose targets need the torso (no chest task here): they conflict.
  auto hand = [&](const char* name, const char* frame, const Eigen::Vector3d& offset) {
    FrameAccelerationTarget t;
    pinocchio::Data d(robot->model());
    test::pin::framesForwardKinematics(robot->model(), d, robot->q0());
    t.placement = d.oMf[robot->frameId(frame)];
    t.placement.translation() += offset;
    t.kp = 30.0;
    t.kd = 11.0;
    auto task = std::make_shared<FrameAccelerationTask>(name, dyn, frame, t);
    task->setDamping(1e-3);
    return task;
  };
  auto left_hand = hand("left_hand", "gripper_left_base_link", {0.15, 0.1, 0.1});
  auto right_hand = hand("right_hand", "gripper_right_base_link", {0.15, 0.1, -0.1});
  const std::vector<double> times = {0.05, 0.40, 0.75, 0.90, 1.05, 1.45, 1.60, 1.80};
  std::vector<std::function<void()>> ops = {
      [&] { c.stack.insert(left_hand, 4); },   // above the posture: activation, 2 swaps
      [&] { c.stack.insert(right_hand, 5); },  // below the left hand
      [&] { c.stack.swap("left_hand", "right_hand"); },
      [&] { c.stack.move("left_hand", 3); },  // above the CoM
      [&] { c.stack.remove("right_hand"); },
      [&] { c.stack.replace("contact:left", c.left_free); },
      [&] { c.stack.replace("released:left", c.left); },
  };
  VectorXd direction = VectorXd::Zero(robot->nv());
  for (Index j = 6 + 12; j < robot->nv(); ++j) direction(j) = 0.05 * std::cos(0.7 * j);
  std::vector<double> jumps(ops.size(), 0.0);
  VectorXd prev;
  const int n = static_cast<int>(std::lround(times.back() / dt));
  std::size_t next = 0;
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    if (next < ops.size() && t >= times[next] - 0.5 * dt) ops[next++]();
    const VectorXd q = test::pin::integrate(robot->model(), robot->q0(),
                                            VectorXd(direction * std::sin(kOmega * t)));
    dyn->compute(q, direction * (kOmega * std::cos(kOmega * t)));
    const VectorXd& x = c.stack.step(dt);
    const VectorXd r0 =
        dyn->levelZeroMatrix().topRows(dyn->nu()) * x - dyn->levelZeroVector().head(dyn->nu());
    EXPECT_LE(r0.lpNorm<Eigen::Infinity>(), 1e-7 * (1.0 + dyn->levelZeroVector().norm()));
    VectorXd tau(dyn->na());
    dyn->torque(x, tau);
    if (prev.size() && next > 0) {
      jumps[next - 1] = std::max(jumps[next - 1], (tau - prev).lpNorm<Eigen::Infinity>());
    }
    prev = tau;
  }
  EXPECT_FALSE(c.stack.busy());
  EXPECT_EQ(c.stack.order(),
            (std::vector<std::string>{"floating_base", "contact:left", "contact:right", "left_hand",
                                      "com", "posture", "force_regularisation"}));
  return jumps;
}

}  // namespace

TEST(DynamicsContactChange, EveryOperationIsLipschitzInTimeInSmoothModeOnly) {
  const char* names[] = {"insert", "insert below", "swap", "move", "remove", "release", "make"};
  // Periods of 4 and 2 ms (25 and 50 steps per transition).
  const auto smooth = jumpsPerOperation(Mode::Smooth, 4e-3);
  const auto smooth_half = jumpsPerOperation(Mode::Smooth, 2e-3);
  const auto classic = jumpsPerOperation(Mode::Classic, 4e-3);
  const auto classic_half = jumpsPerOperation(Mode::Classic, 2e-3);
  for (std::size_t i = 0; i < smooth.size(); ++i) {
    EXPECT_LT(smooth_half[i] / smooth[i], 0.7) << names[i];
    EXPECT_GT(classic_half[i] / classic[i], 0.9) << names[i];
    EXPECT_GT(classic[i], 3.0 * smooth[i]) << names[i];
  }
}
