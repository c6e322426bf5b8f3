// The torque-level tasks (tasks/*_task.hpp over InverseDynamics) scheduled by the one Stack
// with nv = nx: each task's rows against an independent computation (rnea, the Jacobians of a
// scratch Data, finite differences of velocities for the drifts), the Stack against the SVD
// cascade of reference.hpp, level 0 held through a smooth schedule, static standing, and the
// continuity of the torques (the largest per-step jump halves with the period in smooth mode,
// not in classic mode). On TALOS (two 6D feet) and Solo-12 (four point feet).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <pinocchio/spatial/explog.hpp>

#include "reference.hpp"
#include "robots.hpp"
#include "smoothstack/dynamics.hpp"
#include "smoothstack/errors.hpp"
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

using test::frameJacobianAt;
using test::randomState;
using test::State;

using Vector6 = Eigen::Matrix<double, 6, 1>;

MatrixXd comJacobianAt(const Robot& r, const VectorXd& q) {
  pinocchio::Data data(r.model());
  return test::pin::jacobianCenterOfMass(r.model(), data, q);
}

// d/dt (J(q(t)) v) at t = 0 along q(t) = q (+) v t: Jdot v by central differences, the
// acceleration at v_dot = 0 of whatever J maps v to.
VectorXd driftOf(const Robot& r, const State& s,
                 const std::function<MatrixXd(const VectorXd&)>& J) {
  const double eps = 1e-6;
  return (J(r.integrate(s.q, s.v, eps)) - J(r.integrate(s.q, s.v, -eps))) * s.v / (2 * eps);
}

// A robot with its dynamics: every candidate contact declared.
struct Rig {
  std::shared_ptr<Robot> robot;
  std::shared_ptr<InverseDynamics> dyn;
};

Rig talosOnTwoFeet() {
  Rig s{test::talos(), nullptr};
  s.dyn = std::make_shared<InverseDynamics>(s.robot);
  s.dyn->addContact("left", "left_sole_link", ContactType::Frame6D);
  s.dyn->addContact("right", "right_sole_link", ContactType::Frame6D);
  return s;
}

Rig soloOnFourFeet() {
  Rig s{test::solo12(), nullptr};
  s.dyn = std::make_shared<InverseDynamics>(s.robot);
  for (const char* f : {"FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"}) {
    s.dyn->addContact(f, f, ContactType::Point3D);
  }
  return s;
}

// The residual J x - ref of a task at the dynamics' last compute (its update() first).
VectorXd residual(Task& t, const VectorXd& x) {
  t.update(0.0);
  return t.jacobian() * x - t.reference();
}

double weightOf(const Robot& r) { return test::pin::computeTotalMass(r.model()) * 9.81; }

// The vertical force the contacts carry, in the world (N), at configuration q.
double verticalForce(const Rig& s, const VectorXd& q, const VectorXd& x) {
  pinocchio::Data data(s.robot->model());
  test::pin::framesForwardKinematics(s.robot->model(), data, q);
  double z = 0.0;
  for (const Contact& c : s.dyn->contacts()) {
    const Eigen::Vector3d f = x.segment<3>(s.dyn->nv() + c.offset);
    z += (c.type == ContactType::Frame6D ? Eigen::Vector3d(data.oMf[c.frame].rotation() * f) : f)
             .z();
  }
  return z;
}

}  // namespace

// Each task's rows, applied to random x, give the documented residual computed here from
// Pinocchio's rnea, Jacobians of a scratch Data and finite differences of J v.
TEST(DynamicsTasks, RowsMatchIndependentComputations) {
  for (const auto& make : {talosOnTwoFeet, soloOnFourFeet}) {
    Rig s = make();
    const Robot& r = *s.robot;
    const Index nv = r.nv();
    const pinocchio::Model& model = r.model();
    pinocchio::Data data(model);
    const bool talos = s.dyn->contacts()[0].type == ContactType::Frame6D;
    const char* frame = talos ? "gripper_left_base_link" : "HR_FOOT";
    const auto fid = r.frameId(frame);

    FloatingBaseTask fb("base", s.dyn);
    ComAccelerationTask com("com", s.dyn, Eigen::Vector3d(0.01, -0.02, 0.6), 30.0, 7.0);
    com.setTarget(Eigen::Vector3d(0.01, -0.02, 0.6), Eigen::Vector3d(0.1, 0.0, -0.1),
                  Eigen::Vector3d(0.3, -0.2, 0.1));
    ComAccelerationTask com_xy("com_xy", s.dyn, Eigen::Vector3d(0.02, 0.01, 0.0), 9.0, 2.0,
                               {true, true, false});
    FrameAccelerationTarget ft;
    ft.placement = pinocchio::SE3(pinocchio::exp3(Eigen::Vector3d(0.2, -0.1, 0.3)),
                                  Eigen::Vector3d(0.3, 0.2, 0.1));
    ft.velocity = Vector6::Random();
    ft.acceleration = Vector6::Random();
    ft.kp = 50.0;
    ft.kd = 14.0;
    FrameAccelerationTask hand("hand", s.dyn, frame, ft);
    FrameAccelerationTask hand_masked("hand_masked", s.dyn, frame, ft,
                                      {false, true, true, false, false, true});
    const VectorXd q_ref = r.integrate(r.q0(), VectorXd::Random(nv) * 0.2, 1.0);
    PostureAccelerationTask posture("posture", s.dyn, q_ref, 20.0, 3.0);
    ForceRegularisationTask reg("reg", s.dyn);
    VectorXd f_ref = VectorXd::Random(s.dyn->contacts()[0].size);
    s.dyn->setForceReference(s.dyn->contacts()[0].name, f_ref);

    for (unsigned seed = 1; seed <= 3; ++seed) {
      const State st = randomState(r, seed);
      s.dyn->compute(st.q, st.v);
      const VectorXd x = VectorXd::Random(s.dyn->nx()) * 10.0;
      const VectorXd vdot = x.head(nv);
      const VectorXd f = x.tail(s.dyn->nf());

      // The contacts' Jacobians (their axes) and drifts, independently.
      MatrixXd Jc(s.dyn->nf(), nv);
      VectorXd driftc(s.dyn->nf());
      for (const Contact& c : s.dyn->contacts()) {
        const auto rf =
            c.type == ContactType::Frame6D ? pinocchio::LOCAL : pinocchio::LOCAL_WORLD_ALIGNED;
        auto J = [&](const VectorXd& q) {
          return MatrixXd(frameJacobianAt(r, q, c.frame, rf).topRows(c.size));
        };
        Jc.middleRows(c.offset, c.size) = J(st.q);
        driftc.segment(c.offset, c.size) = driftOf(r, st, J);

        ContactTask ct("c_" + c.name, s.dyn, c.name);
        EXPECT_EQ(ct.damping(), std::optional<double>(0.0));
        const VectorXd want = Jc.middleRows(c.offset, c.size) * vdot +
                              driftc.segment(c.offset, c.size);  // the contact's acceleration
        EXPECT_LT((residual(ct, x) - want).norm(), 1e-5 * (1.0 + want.norm())) << c.name;

        ZeroForceTask zf("z_" + c.name, s.dyn, c.name);
        EXPECT_EQ(zf.damping(), std::optional<double>(0.0));
        EXPECT_EQ((residual(zf, x) - f.segment(c.offset, c.size)).norm(), 0.0);
      }

      // Floating base: the unactuated rows of rnea(q, v, v_dot) - J_c^T f (Pinocchio's own
      // inverse dynamics), which the torques cannot act on.
      const VectorXd id = test::pin::rnea(model, data, st.q, st.v, vdot) - Jc.transpose() * f;
      EXPECT_LT((residual(fb, x) - id.head(6)).norm(), 1e-8 * (1.0 + id.norm()));
      EXPECT_EQ(fb.damping(), std::optional<double>(0.0));

      // CoM: its acceleration J_com v_dot + Jdot_com v minus the PD's.
      const MatrixXd Jcom = comJacobianAt(r, st.q);
      const VectorXd acom =
          Jcom * vdot + driftOf(r, st, [&](const VectorXd& q) { return comJacobianAt(r, q); });
      const Eigen::Vector3d c = test::pin::centerOfMass(model, data, st.q);
      const Eigen::Vector3d pd =
          com.acceleration() - 30.0 * (c - com.position()) - 7.0 * (Jcom * st.v - com.velocity());
      EXPECT_LT((residual(com, x) - (acom - pd)).norm(), 1e-5 * (1.0 + acom.norm()));
      const Eigen::Vector3d pd_xy =
          -9.0 * (c - Eigen::Vector3d(0.02, 0.01, 0.0)) - 2.0 * Jcom * st.v;
      EXPECT_LT((residual(com_xy, x) - (acom - pd_xy).head(2)).norm(), 1e-5 * (1.0 + acom.norm()));

      // Frame: its LOCAL acceleration minus the PD's.
      auto JL = [&](const VectorXd& q) { return frameJacobianAt(r, q, fid, pinocchio::LOCAL); };
      const MatrixXd J = JL(st.q);
      const VectorXd a = J * vdot + driftOf(r, st, JL);
      test::pin::framesForwardKinematics(model, data, st.q);
      const Vector6 e = pinocchio::log6(ft.placement.actInv(data.oMf[fid])).toVector();
      const Vector6 want = a - (ft.acceleration - ft.kp * e - ft.kd * (J * st.v - ft.velocity));
      EXPECT_LT((residual(hand, x) - want).norm(), 1e-5 * (1.0 + want.norm()));
      const VectorXd masked = residual(hand_masked, x);
      ASSERT_EQ(masked.size(), 3);
      EXPECT_LT((masked - Eigen::Vector3d(want[1], want[2], want[5])).norm(),
                1e-5 * (1.0 + want.norm()));

      // Posture: every actuated joint's acceleration minus the PD's.
      const VectorXd dq = test::pin::difference(model, q_ref, st.q);
      const VectorXd rp = residual(posture, x);
      ASSERT_EQ(rp.size(), nv - 6);
      for (Index i = 0; i < nv - 6; ++i) {
        EXPECT_NEAR(rp[i], vdot[6 + i] + 20.0 * dq[6 + i] + 3.0 * st.v[6 + i], 1e-9);
      }

      // Force regularisation: f - f_ref (the first contact's reference, the others' 0).
      VectorXd fr = VectorXd::Zero(s.dyn->nf());
      fr.head(f_ref.size()) = f_ref;
      EXPECT_LT((residual(reg, x) - (f - fr)).norm(), 1e-12);
    }
  }
}

// A posture task on named joints has their velocity rows only.
TEST(DynamicsTasks, PostureOnAJointSubset) {
  Rig s = talosOnTwoFeet();
  const Robot& r = *s.robot;
  PostureAccelerationTask t("arm", s.dyn, std::nullopt, 4.0, 1.0,
                            {"arm_left_2_joint", "torso_1_joint"});
  ASSERT_EQ(t.rows(), 2);
  const State st = randomState(r, 5);
  s.dyn->compute(st.q, st.v);
  const VectorXd x = VectorXd::Random(s.dyn->nx());
  const VectorXd dq = test::pin::difference(r.model(), r.q0(), st.q);
  const VectorXd res = residual(t, x);
  int k = 0;
  for (const char* name : {"arm_left_2_joint", "torso_1_joint"}) {
    const Index j = r.model().joints[r.jointId(name)].idx_v();
    EXPECT_NEAR(res[k++], x[j] + 4.0 * dq[j] + st.v[j], 1e-12) << name;
  }
}

namespace {

struct Hierarchy {
  std::vector<TaskPtr> tasks;
};

// TALOS: [floating base, left, right, CoM, frame, posture, force regularisation].
Hierarchy talosHierarchy(const Rig& s) {
  Hierarchy h;
  h.tasks.push_back(std::make_shared<FloatingBaseTask>("base", s.dyn));
  h.tasks.push_back(std::make_shared<ContactTask>("left", s.dyn, "left"));
  h.tasks.push_back(std::make_shared<ContactTask>("right", s.dyn, "right"));
  h.tasks.push_back(std::make_shared<ComAccelerationTask>(
      "com", s.dyn, Eigen::Vector3d(0.0, 0.02, 0.85), 40.0, 12.0));
  FrameAccelerationTarget t;
  t.placement = pinocchio::SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.4, 0.3, 1.0));
  t.kp = 60.0;
  t.kd = 15.0;
  h.tasks.push_back(
      std::make_shared<FrameAccelerationTask>("hand", s.dyn, "gripper_left_base_link", t));
  h.tasks.push_back(
      std::make_shared<PostureAccelerationTask>("posture", s.dyn, std::nullopt, 10.0, 6.0));
  h.tasks.push_back(std::make_shared<ForceRegularisationTask>("forces", s.dyn));
  return h;
}

// Solo-12 on three feet, the fourth declared and free: a ZeroForceTask at its level.
Hierarchy soloHierarchy(const Rig& s) {
  Hierarchy h;
  h.tasks.push_back(std::make_shared<FloatingBaseTask>("base", s.dyn));
  for (const char* f : {"FL_FOOT", "FR_FOOT", "HL_FOOT"}) {
    h.tasks.push_back(std::make_shared<ContactTask>(f, s.dyn, f));
  }
  h.tasks.push_back(std::make_shared<ZeroForceTask>("HR_free", s.dyn, "HR_FOOT"));
  h.tasks.push_back(std::make_shared<ComAccelerationTask>(
      "com", s.dyn, Eigen::Vector3d(0.0, 0.01, 0.2), 40.0, 12.0));
  FrameAccelerationTarget t;
  t.placement = pinocchio::SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.2, -0.15, 0.05));
  t.kp = 60.0;
  t.kd = 15.0;
  h.tasks.push_back(std::make_shared<FrameAccelerationTask>(
      "foot", s.dyn, "HR_FOOT", t, AxisMask{true, true, true, false, false, false}));
  h.tasks.push_back(
      std::make_shared<PostureAccelerationTask>("posture", s.dyn, std::nullopt, 10.0, 6.0));
  h.tasks.push_back(std::make_shared<ForceRegularisationTask>("forces", s.dyn));
  return h;
}

}  // namespace

// The one Stack over x (nv = nx) computes the strict hierarchy of these tasks: x equals the
// textbook SVD cascade (reference.hpp) on the tasks' rows, on random states; level 0 exact.
TEST(DynamicsTasks, StackMatchesTheSvdCascade) {
  for (int robot = 0; robot < 2; ++robot) {
    Rig s = robot == 0 ? talosOnTwoFeet() : soloOnFourFeet();
    Hierarchy h = robot == 0 ? talosHierarchy(s) : soloHierarchy(s);
    const double weight = weightOf(*s.robot);
    for (const Contact& c : s.dyn->contacts()) {
      VectorXd fr = VectorXd::Zero(c.size);
      fr[2] = weight / static_cast<double>(s.dyn->contacts().size());
      s.dyn->setForceReference(c.name, fr);
    }
    StackOptions o;
    o.mode = Mode::Classic;  // every push applied at once
    o.damping = 0.0;
    Stack stack(s.dyn->nx(), o);
    for (const TaskPtr& t : h.tasks) stack.push(t);
    const std::size_t zero_rows = robot == 0 ? 3 : 5;  // the tasks of level 0
    for (unsigned seed = 1; seed <= 4; ++seed) {
      const State st = randomState(*s.robot, 20 + seed + 10 * robot);
      s.dyn->compute(st.q, st.v);
      const VectorXd x = stack.step(1e-3);
      tests::Problem p;
      for (const TaskPtr& t : h.tasks) {  // the rows the step read
        p.J.push_back(t->jacobian());
        p.ref.push_back(t->reference());
      }
      const VectorXd xref = tests::reference(p, s.dyn->nx(), 0.0);
      EXPECT_LT((x - xref).norm(), 1e-6 * (1.0 + xref.norm())) << robot << " seed " << seed;
      for (std::size_t i = 0; i < zero_rows; ++i) {
        EXPECT_LT((p.J[i] * x - p.ref[i]).norm(), 1e-9 * (1.0 + p.ref[i].norm()))
            << h.tasks[i]->name();
      }
      for (std::size_t i = zero_rows; i < p.J.size(); ++i) {
        EXPECT_NEAR((p.J[i] * x - p.ref[i]).norm(), (p.J[i] * xref - p.ref[i]).norm(),
                    1e-6 * (1.0 + p.ref[i].norm()))
            << h.tasks[i]->name();
      }
      // The floating-base and contact tasks together are the dynamics' level 0.
      EXPECT_LT((s.dyn->levelZeroMatrix() * x - s.dyn->levelZeroVector())
                    .head(s.dyn->nu() + (robot == 0 ? 12 : 9))
                    .norm(),
                1e-9 * (1.0 + s.dyn->levelZeroVector().norm()));
    }
  }
}

namespace {

// A simulated run: TALOS on both feet, the stack's x integrated (semi-implicit Euler), a
// hand task inserted, a head task inserted, the two swapped, both removed. Records the
// largest per-step |delta tau| and level 0's worst residual at every step.
struct RunResult {
  double max_dtau = 0.0;
  double max_level0 = 0.0;  // relative residual of the floating-base and contact rows
  double min_vertical = 1e300, max_vertical = 0.0;
  int steps = 0;
};

RunResult simulate(Mode mode, double dt, bool with_swap) {
  Rig s = talosOnTwoFeet();
  Hierarchy h = talosHierarchy(s);
  StackOptions o;
  o.mode = mode;
  o.duration = 0.1;
  Stack stack(s.dyn->nx(), o);
  const Robot& r = *s.robot;
  VectorXd q = r.q0();
  VectorXd v = VectorXd::Zero(r.nv());
  s.dyn->compute(q, v);
  // The initial stack at once: base, feet, CoM at its current place, posture, forces.
  auto com = std::make_shared<ComAccelerationTask>("com", s.dyn, std::nullopt, 40.0, 12.0);
  for (const TaskPtr& t :
       {h.tasks[0], h.tasks[1], h.tasks[2], TaskPtr(com), h.tasks[5], h.tasks[6]}) {
    stack.push(t, 0.0);
  }
  // The hand 10 cm forward of where it is, the head turned by 0.3 rad.
  pinocchio::Data data(r.model());
  test::pin::framesForwardKinematics(r.model(), data, q);
  FrameAccelerationTarget ht;
  ht.placement = data.oMf[r.frameId("gripper_left_base_link")];
  ht.placement.translation() += Eigen::Vector3d(0.1, 0.0, 0.05);
  ht.kp = 60.0;
  ht.kd = 15.0;
  auto hand = std::make_shared<FrameAccelerationTask>("hand", s.dyn, "gripper_left_base_link", ht);
  FrameAccelerationTarget gt;
  gt.placement = data.oMf[r.frameId("rgbd_link")];
  gt.placement.rotation() = gt.placement.rotation() * pinocchio::exp3(Eigen::Vector3d(0, 0, 0.3));
  gt.kp = 60.0;
  gt.kd = 15.0;
  auto head = std::make_shared<FrameAccelerationTask>(
      "head", s.dyn, "rgbd_link", gt, AxisMask{false, false, false, true, true, true});
  RunResult out;
  VectorXd tau(s.dyn->na()), last_tau(s.dyn->na());
  // Insertions at level 4 and 5 (an activation at the bottom, then swaps up) and removals
  // (swaps down, then a deactivation) of 0.1 s per elementary transition.
  const double end = with_swap ? 1.6 : 0.8;
  const int n = static_cast<int>(std::lround(end / dt));
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    auto at = [&](double when) { return std::abs(t - when) < 0.5 * dt; };
    if (at(0.05)) stack.insert(hand, 4);  // above the posture, done at 0.35
    if (with_swap) {
      if (at(0.4)) stack.insert(head, 5);  // done at 0.7
      if (at(0.75)) stack.swap("hand", "head");
      if (at(0.9)) stack.remove("hand");  // from level 5: done at 1.2
      if (at(1.25)) stack.remove("head");
    } else if (at(0.4)) {
      stack.remove("hand");  // done at 0.7
    }
    s.dyn->compute(q, v);
    const VectorXd x = stack.step(dt);
    s.dyn->torque(x, tau);
    const VectorXd& b0 = s.dyn->levelZeroVector();
    out.max_level0 =
        std::max(out.max_level0, (s.dyn->levelZeroMatrix() * x - b0).norm() / (1.0 + b0.norm()));
    const double vertical = verticalForce(s, q, x);
    out.min_vertical = std::min(out.min_vertical, vertical);
    out.max_vertical = std::max(out.max_vertical, vertical);
    if (k > 0) out.max_dtau = std::max(out.max_dtau, (tau - last_tau).cwiseAbs().maxCoeff());
    last_tau = tau;
    v += x.head(r.nv()) * dt;  // semi-implicit Euler
    q = r.integrate(q, v, dt);
    ++out.steps;
  }
  EXPECT_FALSE(stack.busy());
  return out;
}

}  // namespace

// Through a smooth insertion, swap and removal of acceleration tasks, every x the stack returns
// satisfies the floating-base and contact rows to round-off (a blend of strict laws that all
// satisfy them), and the feet keep carrying a positive load.
TEST(DynamicsTasks, LevelZeroHoldsThroughASmoothSchedule) {
  const RunResult r = simulate(Mode::Smooth, 2e-3, true);
  EXPECT_LT(r.max_level0, 1e-9);
  EXPECT_GT(r.min_vertical, 0.0);
}

// The continuity claim at the torque level: over a smooth insertion and removal the largest
// per-step |delta tau| halves when the period halves; in classic mode it is the jump, whatever
// the period.
TEST(DynamicsTasks, TorqueJumpsHalveWithThePeriodInSmoothModeOnly) {
  const double smooth =
      simulate(Mode::Smooth, 1e-3, false).max_dtau / simulate(Mode::Smooth, 2e-3, false).max_dtau;
  const double classic =
      simulate(Mode::Classic, 1e-3, false).max_dtau / simulate(Mode::Classic, 2e-3, false).max_dtau;
  EXPECT_LT(smooth, 0.7);
  EXPECT_GT(classic, 0.9);
}

// At rest in half_sitting on both feet, with the CoM and the posture held where they are, the
// stack asks for no acceleration and the feet carry the weight m g.
TEST(DynamicsTasks, StandingAtRestTheFeetCarryTheWeight) {
  Rig s = talosOnTwoFeet();
  const Robot& r = *s.robot;
  const VectorXd q = r.q0();
  const VectorXd v = VectorXd::Zero(r.nv());
  s.dyn->compute(q, v);
  Stack stack(s.dyn->nx());
  stack.push(std::make_shared<FloatingBaseTask>("base", s.dyn), 0.0);
  stack.push(std::make_shared<ContactTask>("left", s.dyn, "left"), 0.0);
  stack.push(std::make_shared<ContactTask>("right", s.dyn, "right"), 0.0);
  stack.push(std::make_shared<ComAccelerationTask>("com", s.dyn, std::nullopt, 40.0, 12.0), 0.0);
  stack.push(std::make_shared<PostureAccelerationTask>("posture", s.dyn, std::nullopt, 10.0, 6.0),
             0.0);
  stack.push(std::make_shared<ForceRegularisationTask>("forces", s.dyn), 0.0);
  const VectorXd x = stack.step(1e-3);
  const double weight = weightOf(r);
  EXPECT_NEAR(verticalForce(s, q, x), weight, 1e-6 * weight);
  EXPECT_LT(x.head(r.nv()).norm(), 1e-9);
}

// The contacts are fixed when the tasks are made: a task made before a contact was added
// refuses to evaluate (so does a step reading it), and one made after works.
TEST(DynamicsTasks, ATaskMadeBeforeAContactChangeThrowsAtUpdate) {
  auto robot = test::talos();
  auto dyn = std::make_shared<InverseDynamics>(robot);
  dyn->addContact("left", "left_sole_link", ContactType::Frame6D);
  auto base = std::make_shared<FloatingBaseTask>("base", dyn);
  auto left = std::make_shared<ContactTask>("left", dyn, "left");
  dyn->compute(robot->q0(), VectorXd::Zero(robot->nv()));
  EXPECT_NO_THROW(base->update(0.0));
  dyn->addContact("right", "right_sole_link", ContactType::Frame6D);
  dyn->compute(robot->q0(), VectorXd::Zero(robot->nv()));
  EXPECT_THROW(base->update(0.0), InvalidInput);
  EXPECT_THROW(left->update(0.0), InvalidInput);
  Stack stale(robot->nv() + 6);
  stale.push(base);
  EXPECT_THROW(stale.step(1e-3), InvalidInput);
  // Removing a contact and adding one of the same size keeps nx but is still a change.
  auto right = std::make_shared<ContactTask>("right", dyn, "right");
  dyn->removeContact("right");
  dyn->addContact("right", "right_sole_link", ContactType::Frame6D);
  dyn->compute(robot->q0(), VectorXd::Zero(robot->nv()));
  EXPECT_THROW(right->update(0.0), InvalidInput);
  FloatingBaseTask fresh("fresh", dyn);
  EXPECT_NO_THROW(fresh.update(0.0));
  EXPECT_EQ(fresh.cols(), dyn->nx());
}

TEST(DynamicsTasks, BadInputThrowsBeforeAnyChange) {
  Rig s = talosOnTwoFeet();
  const Robot& r = *s.robot;
  // Before any compute: NotUpdated at update.
  FloatingBaseTask early("early", s.dyn);
  EXPECT_THROW(early.update(0.0), NotUpdated);
  // Constructors.
  EXPECT_THROW(FloatingBaseTask("b", nullptr), InvalidInput);
  EXPECT_THROW(ContactTask("c", s.dyn, "nope"), UnknownTask);
  EXPECT_THROW(ZeroForceTask("z", s.dyn, "nope"), UnknownTask);
  EXPECT_THROW(ContactTask("", s.dyn, "left"), InvalidInput);
  FrameAccelerationTarget good;
  good.kp = 10.0;
  EXPECT_THROW(FrameAccelerationTask("f", s.dyn, "no_such_frame", good), UnknownName);
  EXPECT_THROW(FrameAccelerationTask("f", s.dyn, "base_link", good, AxisMask(6, false)),
               InvalidInput);
  EXPECT_THROW(FrameAccelerationTask("f", s.dyn, "base_link", good, AxisMask(3, true)),
               InvalidInput);
  EXPECT_THROW(ComAccelerationTask("c", s.dyn, std::nullopt, -1.0, 0.0), InvalidInput);
  EXPECT_THROW(ComAccelerationTask("c", s.dyn, Eigen::Vector3d(std::nan(""), 0, 0), 1.0, 0.0),
               InvalidInput);
  EXPECT_THROW(PostureAccelerationTask("p", s.dyn, std::nullopt, 1.0, std::nan("")), InvalidInput);
  EXPECT_THROW(PostureAccelerationTask("p", s.dyn, VectorXd::Zero(3), 1.0, 1.0), InvalidInput);
  EXPECT_THROW(PostureAccelerationTask("p", s.dyn, std::nullopt, 1.0, 1.0, {"nope_joint"}),
               UnknownName);
  EXPECT_THROW(PostureAccelerationTask("p", s.dyn, std::nullopt, 1.0, 1.0,
                                       {"torso_1_joint", "torso_1_joint"}),
               InvalidInput);
  auto arm = std::make_shared<InverseDynamics>(test::ur5());
  EXPECT_THROW(FloatingBaseTask("b", arm), InvalidInput);         // a fixed base
  EXPECT_THROW(ForceRegularisationTask("f", arm), InvalidInput);  // no contact

  // Setters: validated first, nothing changed on error.
  FrameAccelerationTask frame("f", s.dyn, "base_link", good);
  for (int k = 0; k < 4; ++k) {
    FrameAccelerationTarget bad = good;
    if (k == 0) bad.kp = -1.0;
    if (k == 1) bad.kd = std::numeric_limits<double>::infinity();
    if (k == 2) bad.velocity[3] = std::nan("");
    if (k == 3) bad.placement.rotation() *= 1.5;  // not in SO(3)
    EXPECT_THROW(frame.setTarget(bad), InvalidInput) << k;
    EXPECT_EQ(frame.target().kp, 10.0);
    EXPECT_TRUE(frame.target().placement.isIdentity());
    EXPECT_EQ(frame.target().velocity.norm(), 0.0);
  }
  ComAccelerationTask com("c", s.dyn, Eigen::Vector3d(1, 2, 3), 4.0, 5.0);
  EXPECT_THROW(com.setGains(1.0, -2.0), InvalidInput);
  EXPECT_THROW(com.setGains(std::nan(""), 2.0), InvalidInput);
  EXPECT_THROW(com.setTarget(Eigen::Vector3d::Zero(),
                             Eigen::Vector3d(0, std::numeric_limits<double>::infinity(), 0)),
               InvalidInput);
  EXPECT_EQ(com.kp(), 4.0);
  EXPECT_EQ(com.kd(), 5.0);
  EXPECT_EQ(com.position(), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(com.velocity().norm(), 0.0);
  PostureAccelerationTask posture("p", s.dyn, std::nullopt, 1.0, 2.0);
  VectorXd bad_q = r.q0();
  bad_q.segment<4>(3) *= 2.0;  // the free flyer's quaternion, not unit
  EXPECT_THROW(posture.setTarget(bad_q), InvalidInput);
  bad_q = r.q0();
  bad_q[9] = std::nan("");
  EXPECT_THROW(posture.setTarget(bad_q), InvalidInput);
  EXPECT_THROW(posture.setGains(-1.0, 0.0), InvalidInput);
  EXPECT_EQ((posture.target() - r.q0()).norm(), 0.0);
  EXPECT_EQ(posture.kp(), 1.0);
  EXPECT_EQ(posture.kd(), 2.0);
  // A bad compute leaves the last one: the tasks still read it.
  const State st = randomState(r, 9);
  s.dyn->compute(st.q, st.v);
  posture.update(0.0);
  const VectorXd ref = posture.reference();
  VectorXd nan_v = st.v;
  nan_v[0] = std::nan("");
  EXPECT_THROW(s.dyn->compute(st.q, nan_v), InvalidInput);
  posture.update(0.0);
  EXPECT_EQ((posture.reference() - ref).norm(), 0.0);
}
