// The torque-level formulation (InverseDynamics, issue 13 first part) against independent
// references: Pinocchio's rnea, its constrained forward dynamics (constraintDynamics, aba),
// finite differences of the Jacobians, and the textbook SVD cascade of reference.hpp. On TALOS
// (two 6D foot contacts), a UR5 (fixed base, no contact) and Solo-12 (four point contacts).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <functional>
#include <pinocchio/spatial/explog.hpp>

#include "pinocchio_reference.hpp"
#include "reference.hpp"
#include "robots.hpp"
#include "smoothstack/dynamics.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/solver.hpp"

using namespace smoothstack;

namespace {

using test::frameJacobianAt;
using test::randomState;
using test::State;

using Vector6 = Eigen::Matrix<double, 6, 1>;

struct ContactSpec {
  const char* name;
  const char* frame;
  ContactType type;
};

struct Case {
  const char* name;
  std::function<std::shared_ptr<Robot>()> robot;
  std::vector<ContactSpec> contacts;
  std::vector<const char*> task_frames;  // frames of the acceleration tasks of the hierarchy
};

// gtest names a failing case by its robot rather than by its bytes.
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

std::vector<Case> cases() {
  return {
      {"talos",
       test::talos,
       {{"left_foot", "left_sole_link", ContactType::Frame6D},
        {"right_foot", "right_sole_link", ContactType::Frame6D}},
       {"base_link", "gripper_left_base_link", "rgbd_link"}},
      {"ur5", test::ur5, {}, {"tool0", "wrist_1_link"}},
      {"solo12",
       test::solo12,
       {{"fl", "FL_FOOT", ContactType::Point3D},
        {"fr", "FR_FOOT", ContactType::Point3D},
        {"hl", "HL_FOOT", ContactType::Point3D},
        {"hr", "HR_FOOT", ContactType::Point3D}},
       {"base_link", "FL_FOOT"}},
  };
}

std::unique_ptr<InverseDynamics> makeDynamics(const Case& c, std::shared_ptr<Robot> robot) {
  auto dyn = std::make_unique<InverseDynamics>(robot);
  for (const ContactSpec& s : c.contacts) dyn->addContact(s.name, s.frame, s.type);
  return dyn;
}

// A random x with A0 x = b0: the minimum-norm solution plus a random null-space component.
VectorXd randomLevelZeroPoint(const MatrixXd& A0, const VectorXd& b0, unsigned seed) {
  std::srand(seed);
  const Index nx = A0.cols();
  if (A0.rows() == 0) return VectorXd::Random(nx);
  Eigen::JacobiSVD<MatrixXd> svd(A0, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const VectorXd& s = svd.singularValues();
  Index rank = 0;
  while (rank < s.size() && s(rank) > 1e-10 * s(0)) ++rank;
  VectorXd x = VectorXd::Zero(nx);
  for (Index j = 0; j < rank; ++j) {
    x += svd.matrixV().col(j) * (svd.matrixU().col(j).dot(b0) / s(j));
  }
  x += svd.matrixV().rightCols(nx - rank) * VectorXd::Random(nx - rank);
  return x;
}

// d/dt (J(q(t)) v) at t = 0 along q(t) = q (+) v t (constant v): Jdot v, central difference.
Vector6 driftByFiniteDifference(const Robot& r, const State& s, pinocchio::FrameIndex f,
                                pinocchio::ReferenceFrame rf) {
  const double eps = 1e-6;
  const VectorXd qp = r.integrate(s.q, s.v, eps);
  const VectorXd qm = r.integrate(s.q, s.v, -eps);
  return (frameJacobianAt(r, qp, f, rf) - frameJacobianAt(r, qm, f, rf)) * s.v / (2 * eps);
}

class Dynamics : public ::testing::TestWithParam<Case> {};

}  // namespace

// (a) M and h are the mass matrix and the nonlinear effects: rnea(q, v, a) = M a + h.
TEST_P(Dynamics, MassMatrixAndNonlinearEffectsMatchRnea) {
  auto robot = GetParam().robot();
  auto dyn = makeDynamics(GetParam(), robot);
  pinocchio::Data data(robot->model());
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const State s = randomState(*robot, seed);
    dyn->compute(s.q, s.v);
    const MatrixXd& M = dyn->massMatrix();
    EXPECT_LT((M - M.transpose()).norm(), 1e-12 * M.norm());
    for (int k = 0; k < 3; ++k) {
      const VectorXd a = VectorXd::Random(robot->nv()) * 5.0;
      const VectorXd tau = test::pin::rnea(robot->model(), data, s.q, s.v, a);
      EXPECT_LT((M * a + dyn->nonlinearEffects() - tau).norm(), 1e-9 * (1.0 + tau.norm()));
    }
    // Positive definite: a Cholesky factorisation succeeds.
    EXPECT_EQ(Eigen::LLT<MatrixXd>(M).info(), Eigen::Success);
  }
}

// (b) Any x on level 0, mapped to tau = T x + t, is what the constrained forward dynamics
// produce from tau: Pinocchio's constraintDynamics (aba without contacts) gives v_dot back,
// and f as its contact forces; and rnea(q, v, v_dot) - J_c^T f is tau on the actuated rows,
// 0 on the floating-base ones.
TEST_P(Dynamics, LevelZeroPointsAreForwardDynamicsSolutions) {
  const Case& c = GetParam();
  auto robot = c.robot();
  auto dyn = makeDynamics(c, robot);
  const pinocchio::Model& model = robot->model();
  pinocchio::Data data(model);
  const Index nv = robot->nv();
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const State s = randomState(*robot, seed);
    dyn->compute(s.q, s.v);
    const VectorXd x =
        randomLevelZeroPoint(dyn->levelZeroMatrix(), dyn->levelZeroVector(), seed + 100);
    ASSERT_LT((dyn->levelZeroMatrix() * x - dyn->levelZeroVector()).norm(),
              1e-9 * (1.0 + dyn->levelZeroVector().norm()));
    const VectorXd vdot = x.head(nv);
    const VectorXd f = x.tail(dyn->nf());
    VectorXd tau_a(dyn->na());
    dyn->torque(x, tau_a);
    VectorXd tau = VectorXd::Zero(nv);  // S^T tau_a: nothing on the unactuated coordinates
    for (Index i = 0; i < dyn->na(); ++i) tau[dyn->actuatedIndices()[i]] = tau_a[i];

    const VectorXd residual =
        test::pin::rnea(model, data, s.q, s.v, vdot) - dyn->contactJacobian().transpose() * f - tau;
    EXPECT_LT(residual.norm(), 1e-8 * (1.0 + tau.norm())) << "seed " << seed;

    if (c.contacts.empty()) {
      const VectorXd a = test::pin::aba(model, data, s.q, s.v, tau);
      EXPECT_LT((a - vdot).norm(), 1e-7 * (1.0 + vdot.norm()));
      continue;
    }
    std::vector<test::pin::RigidContact> contacts;
    for (const Contact& ct : dyn->contacts()) {
      const pinocchio::Frame& frame = model.frames[ct.frame];
      contacts.push_back({frame.parentJoint, frame.placement, ct.type == ContactType::Frame6D});
    }
    VectorXd lambda;
    const VectorXd a = test::pin::constraintDynamics(model, data, s.q, s.v, tau, contacts, lambda);
    EXPECT_LT((a - vdot).norm(), 1e-6 * (1.0 + vdot.norm())) << "seed " << seed;
    EXPECT_LT((lambda - f).norm(), 1e-6 * (1.0 + f.norm())) << "seed " << seed;
  }
}

// (d) The drifts Jdot v (contacts and tasks) are the time derivative of J(q) v along the motion
// (q (+) v t, v constant), by central finite differences on an independent Data.
TEST_P(Dynamics, DriftsMatchFiniteDifferences) {
  const Case& c = GetParam();
  auto robot = c.robot();
  auto dyn = makeDynamics(c, robot);
  MatrixXd J(6, robot->nv());
  Vector6 drift;
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const State s = randomState(*robot, seed);
    dyn->compute(s.q, s.v);
    for (const char* name : c.task_frames) {
      const auto f = robot->frameId(name);
      dyn->frameJacobianAndDrift(f, J, drift);
      EXPECT_LT((J - frameJacobianAt(*robot, s.q, f, pinocchio::LOCAL)).norm(), 1e-10);
      const Vector6 fd = driftByFiniteDifference(*robot, s, f, pinocchio::LOCAL);
      EXPECT_LT((drift - fd).norm(), 1e-5 * (1.0 + fd.norm())) << name;
    }
    for (const Contact& ct : dyn->contacts()) {
      const auto rf =
          ct.type == ContactType::Frame6D ? pinocchio::LOCAL : pinocchio::LOCAL_WORLD_ALIGNED;
      const Vector6 fd = driftByFiniteDifference(*robot, s, ct.frame, rf);
      const VectorXd got = dyn->contactDrift().segment(ct.offset, ct.size);
      EXPECT_LT((got - fd.head(ct.size)).norm(), 1e-5 * (1.0 + fd.norm())) << ct.name;
      const MatrixXd Jref = frameJacobianAt(*robot, s.q, ct.frame, rf).topRows(ct.size);
      EXPECT_LT((dyn->contactJacobian().middleRows(ct.offset, ct.size) - Jref).norm(), 1e-10);
    }
  }
}

// The frame task's rows: A = [J_LOCAL 0], b = a_ref - kp log6(T*^-1 T) - kd (J v - nu_ref) -
// Jdot v, every term computed here independently (Jdot v by finite differences).
TEST_P(Dynamics, FrameTaskRowsFollowTheDocumentedLaw) {
  const Case& c = GetParam();
  auto robot = c.robot();
  auto dyn = makeDynamics(c, robot);
  const State s = randomState(*robot, 7);
  dyn->compute(s.q, s.v);
  pinocchio::Data data(robot->model());
  test::pin::framesForwardKinematics(robot->model(), data, s.q);
  for (const char* name : c.task_frames) {
    const auto f = robot->frameId(name);
    FrameAccelerationTarget target;
    target.placement = data.oMf[f];
    target.placement.translation() += Eigen::Vector3d(0.05, -0.02, 0.03);
    target.placement.rotation() =
        target.placement.rotation() * pinocchio::exp3(Eigen::Vector3d(0.1, 0.2, -0.1));
    target.velocity = Vector6::Random();
    target.acceleration = Vector6::Random();
    target.kp = 30.0;
    target.kd = 11.0;
    MatrixXd A(6, dyn->nx());
    VectorXd b(6);
    dyn->frameTaskRows(f, target, A, b);
    const MatrixXd J = frameJacobianAt(*robot, s.q, f, pinocchio::LOCAL);
    EXPECT_LT((A.leftCols(robot->nv()) - J).norm(), 1e-10);
    EXPECT_EQ(A.rightCols(dyn->nf()).norm(), 0.0);
    const Vector6 e = pinocchio::log6(target.placement.actInv(data.oMf[f])).toVector();
    const Vector6 want = target.acceleration - target.kp * e -
                         target.kd * (J * s.v - target.velocity) -
                         driftByFiniteDifference(*robot, s, f, pinocchio::LOCAL);
    EXPECT_LT((b - want).norm(), 1e-5 * (1.0 + want.norm())) << name;
  }
}

// (c) The strict hierarchy over x on HierarchicalSolver: level 0, the acceleration tasks, the
// force regularisation (towards the weight shared by the contacts), then the minimum norm.
// Level 0 holds to round-off and x is the textbook SVD cascade's (reference.hpp), so every
// level's residual is the reference's.
TEST_P(Dynamics, StrictHierarchyOverXMatchesTheSvdCascade) {
  const Case& c = GetParam();
  auto robot = c.robot();
  auto dyn = makeDynamics(c, robot);
  const double weight = test::pin::computeTotalMass(robot->model()) * 9.81;
  const State s = randomState(*robot, 11);
  dyn->compute(s.q, s.v);
  pinocchio::Data data(robot->model());
  test::pin::framesForwardKinematics(robot->model(), data, s.q);
  // f_ref: the weight shared by the contacts, vertical, in each force's axes.
  const double share = c.contacts.empty() ? 0.0 : weight / c.contacts.size();
  for (const Contact& ct : dyn->contacts()) {
    const Eigen::Vector3d up(0.0, 0.0, share);
    VectorXd fref = VectorXd::Zero(ct.size);
    fref.head<3>() = ct.type == ContactType::Frame6D
                         ? Eigen::Vector3d(data.oMf[ct.frame].rotation().transpose() * up)
                         : up;
    dyn->setForceReference(ct.name, fref);
  }
  // The SVD reference skips an empty level 0 (UR5: no floating base, no contact), a no-op.
  tests::Problem p;
  const bool has_level_zero = dyn->levelZeroRows() > 0;
  if (has_level_zero) {
    p.J.push_back(dyn->levelZeroMatrix());
    p.ref.push_back(dyn->levelZeroVector());
  }
  const std::size_t first_task = has_level_zero ? 1 : 0;
  for (const char* name : c.task_frames) {
    const auto f = robot->frameId(name);
    FrameAccelerationTarget target;
    target.placement = data.oMf[f];
    target.placement.translation().z() += 0.05;
    target.kp = 100.0;
    target.kd = 20.0;
    MatrixXd A(6, dyn->nx());
    VectorXd b(6);
    dyn->frameTaskRows(f, target, A, b);
    p.J.push_back(A);
    p.ref.push_back(b);
  }
  if (dyn->nf() > 0) {
    MatrixXd A(dyn->nf(), dyn->nx());
    VectorXd b(dyn->nf());
    dyn->forceRegularisationRows(A, b);
    p.J.push_back(A);
    p.ref.push_back(b);
  }
  std::vector<LevelRef> levels;
  if (!has_level_zero) levels.push_back({dyn->levelZeroMatrix(), dyn->levelZeroVector(), -1.0});
  for (const LevelRef& l : p.levels()) levels.push_back(l);
  HierarchicalSolver solver(dyn->nx());
  const VectorXd x = solver.solve(levels);
  const VectorXd xref = tests::reference(p, dyn->nx(), 0.0);
  EXPECT_LT((x - xref).norm(), 1e-7 * (1.0 + xref.norm()));
  EXPECT_LT((dyn->levelZeroMatrix() * x - dyn->levelZeroVector()).norm(),
            1e-9 * (1.0 + dyn->levelZeroVector().norm()))
      << "level 0";
  for (std::size_t i = first_task; i < p.J.size(); ++i) {
    const double r = (p.J[i] * x - p.ref[i]).norm();
    const double rref = (p.J[i] * xref - p.ref[i]).norm();
    EXPECT_NEAR(r, rref, 1e-7 * (1.0 + p.ref[i].norm())) << "level " << i;
  }
  // The first task is reachable under level 0 on every robot here: it holds exactly.
  EXPECT_LT((p.J[first_task] * x - p.ref[first_task]).norm(),
            1e-8 * (1.0 + p.ref[first_task].norm()));
  // tau from x is the inverse dynamics of the solution.
  VectorXd tau(dyn->na());
  dyn->torque(x, tau);
  EXPECT_LT((dyn->torqueMatrix() * x + dyn->torqueOffset() - tau).norm(), 1e-12 * tau.norm());
  VectorXd full = VectorXd::Zero(robot->nv());
  for (Index i = 0; i < dyn->na(); ++i) full[dyn->actuatedIndices()[i]] = tau[i];
  const VectorXd res = test::pin::rnea(robot->model(), data, s.q, s.v, x.head(robot->nv())) -
                       dyn->contactJacobian().transpose() * x.tail(dyn->nf()) - full;
  EXPECT_LT(res.norm(), 1e-8 * (1.0 + full.norm()));
}

INSTANTIATE_TEST_SUITE_P(Robots, Dynamics, ::testing::ValuesIn(cases()),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(DynamicsStructure, SizesFollowTheContacts) {
  auto robot = test::talos();
  InverseDynamics dyn(robot);
  EXPECT_EQ(dyn.nu(), 6);
  EXPECT_EQ(dyn.na(), robot->nv() - 6);
  EXPECT_EQ(dyn.nf(), 0);
  dyn.addContact("left", "left_sole_link", ContactType::Frame6D);
  dyn.addContact("right", "right_sole_link", ContactType::Point3D);
  EXPECT_EQ(dyn.nf(), 9);
  EXPECT_EQ(dyn.nx(), robot->nv() + 9);
  EXPECT_EQ(dyn.contact("right").offset, 6);
  dyn.compute(robot->q0(), VectorXd::Zero(robot->nv()));
  EXPECT_EQ(dyn.levelZeroMatrix().rows(), 6 + 9);
  EXPECT_EQ(dyn.levelZeroMatrix().cols(), robot->nv() + 9);
  EXPECT_EQ(dyn.torqueMatrix().rows(), robot->nv() - 6);
  dyn.removeContact("left");
  EXPECT_EQ(dyn.nf(), 3);
  EXPECT_EQ(dyn.contact("right").offset, 0);
  EXPECT_FALSE(dyn.isComputed());  // the matrices of the old structure are gone
  EXPECT_THROW(dyn.levelZeroMatrix(), NotUpdated);
  dyn.compute(robot->q0(), VectorXd::Zero(robot->nv()));
  EXPECT_EQ(dyn.levelZeroMatrix().cols(), robot->nv() + 3);
  // UR5: fixed base, every coordinate actuated, an empty level 0.
  InverseDynamics arm(test::ur5());
  EXPECT_EQ(arm.nu(), 0);
  EXPECT_EQ(arm.na(), arm.nv());
  EXPECT_EQ(arm.levelZeroRows(), 0);
}

TEST(DynamicsStructure, StaticStandingNeedsTheWeightFromTheFeet) {
  // At rest on two feet, level 0 with v_dot = 0 forces the feet to carry the whole weight:
  // the vertical components of the contact forces (world axes) sum to m g.
  auto robot = test::talos();
  InverseDynamics dyn(robot);
  dyn.addContact("left", "left_sole_link", ContactType::Frame6D);
  dyn.addContact("right", "right_sole_link", ContactType::Frame6D);
  dyn.compute(robot->q0(), VectorXd::Zero(robot->nv()));
  // v_dot = 0 as a strict level on top of level 0: the remaining unknowns are the forces.
  tests::Problem p;
  p.J.push_back(dyn.levelZeroMatrix());
  p.ref.push_back(dyn.levelZeroVector());
  MatrixXd S = MatrixXd::Zero(robot->nv(), dyn.nx());
  S.leftCols(robot->nv()).setIdentity();
  p.J.push_back(S);
  p.ref.push_back(VectorXd::Zero(robot->nv()));
  HierarchicalSolver solver(dyn.nx());
  const VectorXd x = solver.solve(p.levels());
  pinocchio::Data data(robot->model());
  test::pin::framesForwardKinematics(robot->model(), data, robot->q0());
  double vertical = 0.0;
  for (const Contact& c : dyn.contacts()) {
    vertical += (data.oMf[c.frame].rotation() * x.segment<3>(robot->nv() + c.offset)).z();
  }
  const double weight = test::pin::computeTotalMass(robot->model()) * 9.81;
  EXPECT_NEAR(vertical, weight, 1e-6 * weight);
  EXPECT_LT(x.head(robot->nv()).norm(), 1e-9);
}

TEST(DynamicsStructure, EffortExcessAgainstTheModelLimits) {
  auto robot = test::ur5();
  InverseDynamics dyn(robot);
  const VectorXd limits = dyn.effortLimits();
  ASSERT_EQ(limits.size(), dyn.na());
  ASSERT_GT(limits.minCoeff(), 0.0);
  VectorXd tau = 0.5 * limits;
  EXPECT_NEAR(dyn.effortExcess(tau), -0.5 * limits.minCoeff(), 1e-12);
  tau[2] = -(limits[2] + 3.0);  // one joint beyond its limit by 3 N.m, the sign ignored
  EXPECT_NEAR(dyn.effortExcess(tau), 3.0, 1e-12);
}

// (f) Bad input throws before any change.
TEST(DynamicsStructure, BadInputThrowsBeforeAnyChange) {
  EXPECT_THROW(InverseDynamics(nullptr), InvalidInput);
  auto robot = test::talos();
  InverseDynamics dyn(robot);
  dyn.addContact("left", "left_sole_link", ContactType::Frame6D);
  EXPECT_THROW(dyn.levelZeroMatrix(), NotUpdated);
  EXPECT_THROW(dyn.addContact("left", "right_sole_link", ContactType::Frame6D), DuplicateTask);
  EXPECT_THROW(dyn.addContact("x", "no_such_frame", ContactType::Point3D), UnknownName);
  EXPECT_THROW(dyn.addContact("", "right_sole_link", ContactType::Point3D), InvalidInput);
  EXPECT_THROW(dyn.removeContact("nope"), UnknownTask);
  EXPECT_EQ(dyn.nf(), 6);
  EXPECT_EQ(dyn.contacts().size(), 1u);

  const State s = randomState(*robot, 3);
  dyn.compute(s.q, s.v);
  const VectorXd b0 = dyn.levelZeroVector();
  const MatrixXd A0 = dyn.levelZeroMatrix();
  VectorXd bad_q = s.q;
  bad_q[10] = std::nan("");
  EXPECT_THROW(dyn.compute(bad_q, s.v), InvalidInput);
  VectorXd bad_v = s.v;
  bad_v[3] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(dyn.compute(s.q, bad_v), InvalidInput);
  EXPECT_THROW(dyn.compute(s.q.head(5), s.v), InvalidInput);
  EXPECT_THROW(dyn.compute(s.q, s.v.head(5)), InvalidInput);
  VectorXd unnormalised = s.q;
  unnormalised.segment<4>(3) *= 2.0;  // the free flyer's quaternion
  EXPECT_THROW(dyn.compute(unnormalised, s.v), InvalidInput);
  ASSERT_TRUE(dyn.isComputed());
  EXPECT_EQ((dyn.levelZeroVector() - b0).norm(), 0.0);
  EXPECT_EQ((dyn.levelZeroMatrix() - A0).norm(), 0.0);

  EXPECT_THROW(dyn.setForceReference("left", VectorXd::Zero(3)), InvalidInput);
  VectorXd fnan = VectorXd::Zero(6);
  fnan[0] = std::nan("");
  EXPECT_THROW(dyn.setForceReference("left", fnan), InvalidInput);
  EXPECT_THROW(dyn.setForceReference("nope", VectorXd::Zero(6)), UnknownTask);
  EXPECT_EQ(dyn.contact("left").force_reference.norm(), 0.0);

  const auto f = robot->frameId("base_link");
  FrameAccelerationTarget target;
  MatrixXd A = MatrixXd::Constant(6, dyn.nx(), 7.0);
  VectorXd b = VectorXd::Constant(6, 7.0);
  MatrixXd wrong(6, dyn.nx() - 1);
  EXPECT_THROW(dyn.frameTaskRows(f, target, wrong, b), InvalidInput);
  EXPECT_THROW(dyn.frameTaskRows(static_cast<pinocchio::FrameIndex>(100000), target, A, b),
               InvalidInput);
  FrameAccelerationTarget bad = target;
  bad.kp = -1.0;
  EXPECT_THROW(dyn.frameTaskRows(f, bad, A, b), InvalidInput);
  bad = target;
  bad.kd = std::nan("");
  EXPECT_THROW(dyn.frameTaskRows(f, bad, A, b), InvalidInput);
  bad = target;
  bad.acceleration[0] = std::nan("");
  EXPECT_THROW(dyn.frameTaskRows(f, bad, A, b), InvalidInput);
  bad = target;
  bad.placement.rotation() *= 2.0;  // not a rotation
  EXPECT_THROW(dyn.frameTaskRows(f, bad, A, b), InvalidInput);
  EXPECT_EQ((A.array() == 7.0).count(), A.size());  // nothing written
  EXPECT_EQ((b.array() == 7.0).count(), b.size());

  VectorXd x = VectorXd::Zero(dyn.nx());
  VectorXd tau(dyn.na());
  EXPECT_THROW(dyn.torque(x.head(3), tau), InvalidInput);
  VectorXd small(2);
  EXPECT_THROW(dyn.torque(x, small), InvalidInput);
  x[0] = std::nan("");
  EXPECT_THROW(dyn.torque(x, tau), InvalidInput);
  EXPECT_THROW(dyn.effortExcess(small), InvalidInput);
  MatrixXd Af(dyn.nf() + 1, dyn.nx());
  VectorXd bf(dyn.nf());
  EXPECT_THROW(dyn.forceRegularisationRows(Af, bf), InvalidInput);
}
