// smoothstack::Robot against Pinocchio's own algorithms, and its input checks.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/multibody/joint/joint-composite.hpp>

#include "robots.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/stack.hpp"

using namespace smoothstack;
using smoothstack::test::talos;
using smoothstack::test::tiago;
using smoothstack::test::ur5;

namespace {
VectorXd nearQ0(const Robot& r, unsigned seed) {
  std::srand(seed);
  VectorXd v = VectorXd::Random(r.nv()) * 0.5;
  return r.integrate(r.q0(), v, 1.0);
}
}  // namespace

TEST(Robot, TalosDescription) {
  auto r = talos();
  EXPECT_EQ(r->nq(), 39);
  EXPECT_EQ(r->nv(), 38);
  EXPECT_TRUE(r->freeFlyer());
  EXPECT_EQ(r->jointNames().size(), 32u);
  EXPECT_EQ(r->vIndices().size(), 32);
  EXPECT_EQ(r->vIndices()[0], 6);
  EXPECT_EQ(r->qIndices()[0], 7);
  // half_sitting from the SRDF: the knees are bent.
  const VectorXd& hs = r->configurations().at("half_sitting");
  EXPECT_TRUE(r->q0().isApprox(hs));
  EXPECT_GT(std::abs(r->q0()[r->model().joints[r->jointId("leg_left_4_joint")].idx_q()]), 0.1);
  EXPECT_EQ(r->lowerLimits().size(), 32);
  EXPECT_TRUE((r->lowerLimits().array() <= r->upperLimits().array()).all());
}

TEST(Robot, FromXmlStringEqualsFromFile) {
  auto a = ur5();
  std::ifstream f(test::robotsDir() + "/ur_description/urdf/ur5_robot.urdf");
  std::string xml((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  RobotDescription d;
  d.urdf = xml;
  Robot b(d);
  EXPECT_EQ(a->nq(), b.nq());
  EXPECT_EQ(a->jointNames(), b.jointNames());
}

TEST(Robot, KinematicsMatchPinocchio) {
  for (auto r : {talos(), ur5(), tiago()}) {
    const VectorXd q = nearQ0(*r, 3);
    r->update(q);
    pinocchio::Data data(r->model());
    test::pin::framesForwardKinematics(r->model(), data, q);
    for (pinocchio::FrameIndex f = 0; f < r->model().frames.size(); ++f) {
      EXPECT_TRUE(r->framePlacement(f).isApprox(data.oMf[f], 1e-12)) << r->frameName(f);
    }
  }
}

TEST(Robot, UpdateSkipsIdenticalConfigurationsAndCountsRevisions) {
  auto r = ur5();
  EXPECT_FALSE(r->isUpdated());
  EXPECT_THROW(r->q(), NotUpdated);
  const VectorXd q = nearQ0(*r, 1);
  r->update(q);
  const auto rev = r->revision();
  r->update(q);
  EXPECT_EQ(r->revision(), rev);
  VectorXd q2 = q;
  q2[0] += 1e-3;
  r->update(q2);
  EXPECT_EQ(r->revision(), rev + 1);
}

// validateConfiguration checks the unit-norm coordinates directly (not through Pinocchio's
// visitor): the same verdict as pinocchio::isNormalized, joint kind by joint kind, composite
// joints included (Pinocchio's own check then).
TEST(Robot, UnitNormCheckIsPinocchios) {
  for (int with_composite = 0; with_composite < 2; ++with_composite) {
    pinocchio::Model model;
    using namespace pinocchio;
    JointIndex j = model.addJoint(0, JointModelFreeFlyer(), SE3::Identity(), "base");
    j = model.addJoint(j, JointModelSpherical(), SE3::Random(), "ball");
    j = model.addJoint(j, JointModelPlanar(), SE3::Random(), "planar");
    j = model.addJoint(j, JointModelRUBZ(), SE3::Random(), "wheel");
    j = model.addJoint(j,
                       JointModelRevoluteUnboundedUnaligned(Eigen::Vector3d(1, 2, 3).normalized()),
                       SE3::Random(), "axle");
    j = model.addJoint(j, JointModelRX(), SE3::Random(), "hinge");
    if (with_composite) {
      JointModelComposite composite{JointModelRUBX()};
      composite.addJoint(JointModelRY());
      j = model.addJoint(j, composite, SE3::Random(), "composite");
    }
    for (JointIndex k = 1; k < JointIndex(model.njoints); ++k) {
      model.appendBodyToJoint(k, Inertia::Random(), SE3::Identity());
    }
    const Robot robot(model, "");
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> scale(1.0 - 2e-6, 1.0 + 2e-6);
    int refused = 0;
    for (int trial = 0; trial < 400; ++trial) {
      Eigen::VectorXd q = pinocchio::randomConfiguration(model, -Eigen::VectorXd::Ones(model.nq),
                                                         Eigen::VectorXd::Ones(model.nq));
      q *= scale(rng);  // every norm by the same factor: about half off by more than 1e-6
      const bool expected = pinocchio::isNormalized(model, q, robot.quaternionTolerance());
      bool accepted = true;
      try {
        robot.validateConfiguration(q);
      } catch (const InvalidInput&) {
        accepted = false;
      }
      EXPECT_EQ(accepted, expected) << "trial " << trial << " composite " << with_composite;
      refused += accepted ? 0 : 1;
    }
    EXPECT_GT(refused, 40);  // both verdicts are exercised
    EXPECT_LT(refused, 360);
  }
}

// integrateInto with out = q gives what it gives into another vector (free flyer included).
TEST(Robot, IntegrateIntoInPlaceEqualsIntoAnotherVector) {
  auto robot = test::talos();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd q = robot->q0();
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd v(robot->nv());
    for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = u(rng);
    Eigen::VectorXd other(robot->nq());
    robot->integrateInto(q, v, 0.01, other);
    robot->integrateInto(q, v, 0.01, q);
    EXPECT_EQ(q, other) << "trial " << trial;
  }
}

TEST(Robot, BadConfigurationsThrowAndLeaveTheRobotUnchanged) {
  auto r = talos();
  r->update(r->q0());
  const auto rev = r->revision();
  VectorXd nan = r->q0();
  nan[10] = std::nan("");
  VectorXd quat = r->q0();
  quat.segment<4>(3).setConstant(0.9);
  EXPECT_THROW(r->update(VectorXd::Zero(38)), InvalidInput);
  EXPECT_THROW(r->update(nan), InvalidInput);
  EXPECT_THROW(r->update(quat), InvalidInput);
  EXPECT_EQ(r->revision(), rev);
  EXPECT_TRUE(r->q().isApprox(r->q0()));
}

TEST(Robot, IntegrateDifferenceRoundTrip) {
  for (auto r : {talos(), ur5(), tiago()}) {
    const VectorXd q0 = nearQ0(*r, 5);
    const VectorXd v = VectorXd::Random(r->nv()) * 0.3;
    const VectorXd q1 = r->integrate(q0, v, 0.7);
    EXPECT_TRUE(r->difference(q0, q1).isApprox(0.7 * v, 1e-9));
  }
}

TEST(Robot, UnknownNamesSuggestCloseMatches) {
  auto r = ur5();
  try {
    r->frameId("tool");
    FAIL();
  } catch (const UnknownName& e) {
    EXPECT_NE(std::string(e.what()).find("tool0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(r->jointId("universe"), UnknownName);
  EXPECT_THROW(r->jointId("shoulder_pan"), UnknownName);
  RobotDescription d;
  d.urdf = "/nonexistent.urdf";
  EXPECT_THROW(Robot{d}, InvalidInput);
  d.urdf = test::robotsDir() + "/talos_data/robots/talos_reduced.urdf";
  d.srdf = test::robotsDir() + "/talos_data/srdf/talos.srdf";
  d.reference = "half_siting";
  EXPECT_THROW(Robot{d}, UnknownName);
}

TEST(Robot, LockedJointsAreRemovedAtTheirReferenceValue) {
  RobotDescription d;
  d.urdf = test::robotsDir() + "/talos_data/robots/talos_reduced.urdf";
  d.srdf = test::robotsDir() + "/talos_data/srdf/talos.srdf";
  d.free_flyer = true;
  d.locked_joints = {"arm_left_7_joint", "arm_right_7_joint"};
  Robot r(d);
  EXPECT_EQ(r.nv(), 36);
  EXPECT_THROW(r.jointId("arm_left_7_joint"), UnknownName);
}

TEST(Robot, RevertUndoesTheLastUpdateOnce) {
  auto r = ur5();
  const VectorXd q1 = nearQ0(*r, 1), q2 = nearQ0(*r, 2);
  r->update(q1);
  const pinocchio::SE3 at_q1 = r->framePlacement(r->frameId("tool0"));
  r->update(q2);
  r->revert();
  EXPECT_TRUE(r->q().isApprox(q1));
  EXPECT_TRUE(r->framePlacement(r->frameId("tool0")).isApprox(at_q1));
  r->revert();  // a second revert does nothing
  EXPECT_TRUE(r->q().isApprox(q1));
  EXPECT_THROW(r->update(VectorXd::Zero(3)), InvalidInput);
  EXPECT_TRUE(r->q().isApprox(q1));
  EXPECT_TRUE(r->update(q2));
  EXPECT_FALSE(r->update(q2));  // already there: nothing changed
}

namespace {
// A task that reads the robot and fails beyond q[0] = 1.
struct Picky : smoothstack::LinearTask {
  Picky(const std::string& name, std::shared_ptr<Robot> r)
      : LinearTask(name, MatrixXd::Identity(1, r->nv()), VectorXd::Ones(1)), robot(r) {}
  std::shared_ptr<Robot> robot;
  Kinematics* kinematics() const override { return robot.get(); }
  void update(double) override {
    if (robot->q()[0] > 1.0) throw InvalidInput("q[0] > 1");
  }
};
}  // namespace

TEST(Robot, AFailedStackStepPutsTheRobotBack) {
  auto r = ur5();
  smoothstack::Stack stack(r->nv());
  // Two tasks on one robot: the second finds it already at q (no update) and must not make
  // the step forget that the first one moved it.
  stack.push(std::make_shared<Picky>("a", r), 0.0);
  stack.push(std::make_shared<Picky>("b", r), 0.0);
  VectorXd q1 = VectorXd::Zero(6), q2 = VectorXd::Zero(6);
  q1[0] = 0.5;
  q2[0] = 1.5;
  stack.step(0.01, q1);
  const auto revision = r->revision();
  EXPECT_THROW(stack.step(0.01, q2), InvalidInput);
  EXPECT_TRUE(r->q().isApprox(q1));
  EXPECT_GT(r->revision(), revision);  // recomputed at q1, not just relabelled
  EXPECT_DOUBLE_EQ(stack.time(), 0.01);
}
