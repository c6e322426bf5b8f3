// A contact change at the torque level is a transition: Stack::replace of a rigid contact
// (ContactTask) by its released twin (ZeroForceTask) and back, on TALOS standing on both feet
// along a smooth synthetic trajectory (q(t), v(t)). Checked against two stacks that never
// change (always in contact, always released): x is their blend at every step, the floating-base
// rows hold exactly through it, the released force is zero, and the largest per-step torque
// change halves with the control period in smooth mode and not in classic mode.
#include <gtest/gtest.h>

#include <cmath>
#include <pinocchio/algorithm/joint-configuration.hpp>

#include "robots.hpp"
#include "smoothstack/dynamics.hpp"
#include "smoothstack/stack.hpp"
#include "smoothstack/tasks/com_acceleration_task.hpp"
#include "smoothstack/tasks/contact_task.hpp"
#include "smoothstack/tasks/floating_base_task.hpp"
#include "smoothstack/tasks/force_regularisation_task.hpp"
#include "smoothstack/tasks/posture_acceleration_task.hpp"
#include "smoothstack/tasks/zero_force_task.hpp"

using namespace smoothstack;

namespace {

constexpr double kDuration = 0.3;     // s, each transition
constexpr double kRelease = 0.1;      // s, when the left contact is released
constexpr double kMake = 0.6;         // s, when it is made again
constexpr double kEnd = 1.0;          // s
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
    const VectorXd q = pinocchio::integrate(robot->model(), robot->q0(),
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
  const Jumps smooth = run(Mode::Smooth, 2e-3);
  const Jumps smooth_half = run(Mode::Smooth, 1e-3);
  const Jumps classic = run(Mode::Classic, 2e-3);
  const Jumps classic_half = run(Mode::Classic, 1e-3);
  EXPECT_LT(smooth_half.release / smooth.release, 0.7);
  EXPECT_LT(smooth_half.make / smooth.make, 0.7);
  EXPECT_GT(classic_half.release / classic.release, 0.9);
  EXPECT_GT(classic_half.make / classic.make, 0.9);
  EXPECT_GT(classic.release, 10.0 * smooth.release);
  EXPECT_GT(classic.make, 10.0 * smooth.make);
}
