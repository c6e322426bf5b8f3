// RelativeFrameAccelerationTask against an independent computation on TALOS's hands: the
// relative twist by finite differences of the relative placement, its drift by finite
// differences of J_rel(q) v, the PD reference term by term, invariance to the floating base,
// the rows held exactly in a Stack, bad input.
#include <gtest/gtest.h>

#include <pinocchio/spatial/explog.hpp>

#include "robots.hpp"
#include "smoothstack/dynamics.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/stack.hpp"
#include "smoothstack/tasks/com_acceleration_task.hpp"
#include "smoothstack/tasks/contact_task.hpp"
#include "smoothstack/tasks/floating_base_task.hpp"
#include "smoothstack/tasks/force_regularisation_task.hpp"
#include "smoothstack/tasks/posture_acceleration_task.hpp"
#include "smoothstack/tasks/relative_frame_acceleration_task.hpp"

using namespace smoothstack;

namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;
const char* const kA = "gripper_left_base_link";
const char* const kB = "gripper_right_base_link";

// T_BA = T_B^-1 T_A at q, on a Data of its own.
pinocchio::SE3 relativeAt(const Robot& r, const VectorXd& q) {
  pinocchio::Data d(r.model());
  test::pin::framesForwardKinematics(r.model(), d, q);
  return d.oMf[r.frameId(kB)].actInv(d.oMf[r.frameId(kA)]);
}

// J_rel = J_A - Ad(T_AB) J_B (LOCAL) at q, on a Data of its own.
MatrixXd relativeJacobianAt(const Robot& r, const VectorXd& q) {
  pinocchio::Data d(r.model());
  test::pin::computeJointJacobiansAndFrames(r.model(), d, q);
  const MatrixXd ja = test::pin::getFrameJacobian(r.model(), d, r.frameId(kA), pinocchio::LOCAL);
  const MatrixXd jb = test::pin::getFrameJacobian(r.model(), d, r.frameId(kB), pinocchio::LOCAL);
  const pinocchio::SE3 rel = d.oMf[r.frameId(kB)].actInv(d.oMf[r.frameId(kA)]);
  return ja - rel.inverse().toActionMatrix() * jb;
}

struct TwoFeetRig {
  std::shared_ptr<Robot> robot = test::talos();
  std::shared_ptr<InverseDynamics> dyn;
  TwoFeetRig() {
    dyn = std::make_shared<InverseDynamics>(robot);
    dyn->addContact("left", "left_sole_link", ContactType::Frame6D);
    dyn->addContact("right", "right_sole_link", ContactType::Frame6D);
  }
};

FrameAccelerationTarget someTarget() {
  FrameAccelerationTarget t;
  t.placement = pinocchio::SE3(pinocchio::exp3(Eigen::Vector3d(0.1, -0.2, 0.05)),
                               Eigen::Vector3d(0.05, 0.45, -0.02));
  t.velocity << 0.1, -0.05, 0.02, 0.3, 0.0, -0.1;
  t.acceleration << 0.2, 0.1, -0.3, 0.05, 0.4, 0.0;
  t.kp = 30.0;
  t.kd = 11.0;
  return t;
}

}  // namespace

TEST(RelativeFrameAccelerationTask, RowsMatchFiniteDifferencesOfTheRelativePose) {
  TwoFeetRig s;
  const Robot& r = *s.robot;
  const FrameAccelerationTarget target = someTarget();
  RelativeFrameAccelerationTask task("grip", s.dyn, kA, kB, target);
  for (unsigned seed = 1; seed <= 4; ++seed) {
    std::srand(seed);
    const VectorXd q = r.integrate(r.q0(), VectorXd::Random(r.nv()) * 0.3, 1.0);
    const VectorXd v = VectorXd::Random(r.nv());
    s.dyn->compute(q, v);
    task.update(0.0);
    const MatrixXd Jrel = task.jacobian().leftCols(r.nv());
    EXPECT_LE(task.jacobian().rightCols(s.dyn->nf()).norm(), 0.0);
    // The relative twist (A's axes) as the derivative of T_BA along q (+) v t.
    const double eps = 1e-6;
    const pinocchio::SE3 minus = relativeAt(r, r.integrate(q, v, -eps));
    const pinocchio::SE3 plus = relativeAt(r, r.integrate(q, v, eps));
    const Vector6 nu_fd = pinocchio::log6(minus.actInv(plus)).toVector() / (2 * eps);
    const Vector6 nu = Jrel * v;
    EXPECT_LE((nu - nu_fd).norm(), 1e-6 * (1.0 + nu.norm())) << "seed " << seed;
    EXPECT_LE((Jrel - relativeJacobianAt(r, q)).norm(), 1e-10 * Jrel.norm());
    // The drift: d/dt of J_rel(q(t)) v at v_dot = 0.
    const Vector6 drift = (relativeJacobianAt(r, r.integrate(q, v, eps)) * v -
                           relativeJacobianAt(r, r.integrate(q, v, -eps)) * v) /
                          (2 * eps);
    const Vector6 e = pinocchio::log6(target.placement.actInv(relativeAt(r, q))).toVector();
    const Vector6 expected =
        target.acceleration - target.kp * e - target.kd * (nu - target.velocity) - drift;
    EXPECT_LE((task.reference() - expected).norm(), 1e-5 * (1.0 + expected.norm()))
        << "seed " << seed;
    // Moving the floating base moves both hands together: no relative motion.
    EXPECT_LE(Jrel.leftCols(6).norm(), 1e-9 * Jrel.norm());
  }
}

TEST(RelativeFrameAccelerationTask, AMaskKeepsRowsAndAStackHoldsThem) {
  TwoFeetRig s;
  const Robot& r = *s.robot;
  std::srand(7);
  const VectorXd q = r.q0();
  const VectorXd v = VectorXd::Random(r.nv()) * 0.2;
  s.dyn->compute(q, v);
  RelativeFrameAccelerationTask full("full", s.dyn, kA, kB, someTarget());
  auto masked = std::make_shared<RelativeFrameAccelerationTask>(
      "grip", s.dyn, kA, kB, someTarget(), AxisMask{true, false, true, false, false, true});
  full.update(0.0);
  masked->update(0.0);
  ASSERT_EQ(masked->rows(), 3);
  const int kept[3] = {0, 2, 5};
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(masked->jacobian().row(i), full.jacobian().row(kept[i]));
    EXPECT_EQ(masked->reference()[i], full.reference()[kept[i]]);
  }
  Stack stack(s.dyn->nx());
  stack.push(std::make_shared<FloatingBaseTask>("base", s.dyn), 0.0);
  stack.push(std::make_shared<ContactTask>("left", s.dyn, "left"), 0.0);
  stack.push(std::make_shared<ContactTask>("right", s.dyn, "right"), 0.0);
  auto grip = std::make_shared<RelativeFrameAccelerationTask>("grip6", s.dyn, kA, kB, someTarget());
  stack.push(grip, 0.0);
  stack.push(std::make_shared<ComAccelerationTask>("com", s.dyn, std::nullopt, 40.0, 13.0), 0.0);
  stack.push(std::make_shared<PostureAccelerationTask>("posture", s.dyn, std::nullopt, 10.0, 6.0),
             0.0);
  stack.push(std::make_shared<ForceRegularisationTask>("forces", s.dyn), 0.0);
  const VectorXd x = stack.step(1e-3);
  // Two arms reach any relative pose acceleration: the task holds exactly below level 0.
  EXPECT_LE((grip->jacobian() * x - grip->reference()).norm(),
            1e-8 * (1.0 + grip->reference().norm()));
}

TEST(RelativeFrameAccelerationTask, BadInputThrowsBeforeAnyChange) {
  TwoFeetRig s;
  const FrameAccelerationTarget good = someTarget();
  EXPECT_THROW(RelativeFrameAccelerationTask("g", s.dyn, kA, kA, good), InvalidInput);
  EXPECT_THROW(RelativeFrameAccelerationTask("g", s.dyn, "no_frame", kB, good), UnknownName);
  EXPECT_THROW(RelativeFrameAccelerationTask("g", s.dyn, kA, "no_frame", good), UnknownName);
  EXPECT_THROW(RelativeFrameAccelerationTask("g", nullptr, kA, kB, good), InvalidInput);
  EXPECT_THROW(RelativeFrameAccelerationTask("g", s.dyn, kA, kB, good, AxisMask(6, false)),
               InvalidInput);
  FrameAccelerationTarget bad = good;
  bad.kd = -1.0;
  EXPECT_THROW(RelativeFrameAccelerationTask("g", s.dyn, kA, kB, bad), InvalidInput);
  RelativeFrameAccelerationTask task("g", s.dyn, kA, kB, good);
  EXPECT_THROW(task.update(0.0), NotUpdated);  // before any compute
  bad = good;
  bad.acceleration[3] = std::nan("");
  EXPECT_THROW(task.setTarget(bad), InvalidInput);
  EXPECT_EQ(task.target().acceleration, good.acceleration);
}
