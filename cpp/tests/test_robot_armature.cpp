// The motors' inertia at the joints (armature): Robot reads the SRDF's rotor parameters as
// example-robot-data's loaders do (armature = rotor inertia x gear ratio^2), or takes them given;
// InverseDynamics' mass matrix and torques then are those of the robot with its motors. The
// reference is Pinocchio's own SRDF loader (pinocchio::srdf::loadRotorParameters) on a model
// parsed here, and its crba / rnea.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include "robots.hpp"
#include "smoothstack/dynamics.hpp"
#include "smoothstack/errors.hpp"

using namespace smoothstack;

namespace {

std::string talosUrdf() { return test::robotsDir() + "/talos_data/robots/talos_reduced.urdf"; }
std::string talosSrdf() { return test::robotsDir() + "/talos_data/srdf/talos.srdf"; }

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// TALOS parsed by Pinocchio alone, with its SRDF's rotor parameters (Pinocchio 4's loader adds
// rotor inertia x gear ratio^2 to the armature itself).
pinocchio::Model referenceTalos() { return test::pin::buildModel(talosUrdf(), true, talosSrdf()); }

// A robot of TALOS's files, with an SRDF (the file's text by default) and options.
std::shared_ptr<Robot> talosWith(const std::function<void(RobotDescription&)>& edit) {
  RobotDescription d;
  d.urdf = talosUrdf();
  d.srdf = talosSrdf();
  d.free_flyer = true;
  edit(d);
  return std::make_shared<Robot>(d);
}

// The SRDF's text with its rotor_params element replaced by `rotors`.
std::string talosSrdfWithRotors(const std::string& rotors) {
  std::string text = readFile(talosSrdf());
  const auto begin = text.find("<rotor_params>");
  const std::string close = "</rotor_params>";
  const auto end = text.find(close);
  EXPECT_NE(begin, std::string::npos);
  return text.replace(begin, end + close.size() - begin, rotors);
}

}  // namespace

TEST(RobotArmature, TalosHasTheArmatureOfItsSrdfAsPinocchioReadsIt) {
  auto robot = test::talos();
  const pinocchio::Model reference = referenceTalos();
  ASSERT_EQ(robot->armature().size(), robot->nv());
  EXPECT_EQ(robot->armature(), reference.armature);
  EXPECT_EQ(robot->model().rotorInertia, reference.rotorInertia);
  EXPECT_EQ(robot->model().rotorGearRatio, reference.rotorGearRatio);
  // The 30 joints the SRDF lists (all but the grippers') have 1e-5 kg.m^2 x 100^2; the free
  // flyer and the grippers none.
  EXPECT_EQ(robot->armature().head(6), VectorXd::Zero(6));
  int motors = 0;
  for (const std::string& name : robot->jointNames()) {
    const double a = robot->armature()[robot->model().joints[robot->jointId(name)].idx_v()];
    const bool gripper = name.rfind("gripper", 0) == 0;
    EXPECT_NEAR(a, gripper ? 0.0 : 0.1, 1e-12) << name;
    motors += a > 0.0;
  }
  EXPECT_EQ(motors, 30);
  // The SRDF given as XML text reads the same.
  auto from_text = talosWith([](RobotDescription& d) { d.srdf = readFile(talosSrdf()); });
  EXPECT_EQ(from_text->armature(), reference.armature);
  // Without the rotor parameters: none.
  auto without = talosWith([](RobotDescription& d) { d.rotor_parameters = false; });
  EXPECT_EQ(without->armature(), VectorXd::Zero(robot->nv()));
}

TEST(RobotArmature, MassMatrixAndTorquesAreThoseOfTheRobotWithItsMotors) {
  // Regression: InverseDynamics' M had no armature, so the torques missed I_a v_dot (the
  // simulated robot, example-robot-data's model, has it).
  auto robot = test::talos();
  const pinocchio::Model reference = referenceTalos();
  pinocchio::Data data(reference);
  InverseDynamics dyn(robot);
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const test::State s = test::randomState(*robot, seed);
    dyn.compute(s.q, s.v);
    const MatrixXd M = test::pin::crba(reference, data, s.q);
    EXPECT_LE((dyn.massMatrix() - M).lpNorm<Eigen::Infinity>(),
              1e-10 * M.lpNorm<Eigen::Infinity>());
    // No contact: x = v_dot, tau = the actuated rows of rnea(q, v, v_dot).
    const VectorXd vdot = VectorXd::Random(robot->nv()) * 5.0;
    VectorXd tau(dyn.na());
    dyn.torque(vdot, tau);
    const VectorXd rnea = test::pin::rnea(reference, data, s.q, s.v, vdot);
    EXPECT_LE((tau - rnea(robot->vIndices())).lpNorm<Eigen::Infinity>(),
              1e-9 * (1.0 + rnea.lpNorm<Eigen::Infinity>()));
  }
}

TEST(RobotArmature, AGivenArmatureReplacesTheSrdfs) {
  auto robot = test::talos();
  const Index na = robot->vIndices().size();
  VectorXd given = VectorXd::LinSpaced(na, 0.01, 0.32);
  auto each = talosWith([&](RobotDescription& d) { d.armature = given; });
  VectorXd expected = VectorXd::Zero(robot->nv());
  expected(robot->vIndices()) = given;
  EXPECT_EQ(each->armature(), expected);
  auto all = talosWith([](RobotDescription& d) { d.armature = VectorXd::Constant(1, 0.5); });
  expected.setZero();
  expected(robot->vIndices()).setConstant(0.5);
  EXPECT_EQ(all->armature(), expected);
  // The mass matrix has it on its diagonal: M(given) - M(none) = diag(armature).
  auto none = talosWith([](RobotDescription& d) { d.rotor_parameters = false; });
  InverseDynamics with(each), without(none);
  const test::State s = test::randomState(*robot, 7);
  with.compute(s.q, s.v);
  without.compute(s.q, s.v);
  const MatrixXd diff = with.massMatrix() - without.massMatrix();
  EXPECT_LE((diff - MatrixXd(each->armature().asDiagonal())).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(RobotArmature, LockedJointsKeepTheArmatureOfTheOthers) {
  auto reduced = talosWith(
      [](RobotDescription& d) { d.locked_joints = {"arm_left_1_joint", "head_1_joint"}; });
  auto full = test::talos();
  ASSERT_EQ(reduced->nv(), full->nv() - 2);
  for (const std::string& name : reduced->jointNames()) {
    const int iv = reduced->model().joints[reduced->jointId(name)].idx_v();
    const int full_iv = full->model().joints[full->jointId(name)].idx_v();
    EXPECT_EQ(reduced->armature()[iv], full->armature()[full_iv]) << name;
  }
  // A given armature is over the reduced model's actuated coordinates.
  EXPECT_THROW(talosWith([&](RobotDescription& d) {
                 d.locked_joints = {"head_1_joint"};
                 d.armature = VectorXd::Zero(full->vIndices().size());
               }),
               InvalidInput);
}

TEST(RobotArmature, BadArmatureOrRotorParametersAreRefused) {
  const Index na = test::talos()->vIndices().size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const VectorXd& bad :
       {VectorXd(VectorXd::Zero(na + 1)), VectorXd(VectorXd::Zero(2)), VectorXd(VectorXd()),
        VectorXd(VectorXd::Constant(na, -0.1)), VectorXd(VectorXd::Constant(1, nan)),
        VectorXd(VectorXd::Constant(1, std::numeric_limits<double>::infinity()))}) {
    EXPECT_THROW(talosWith([&](RobotDescription& d) { d.armature = bad; }), InvalidInput)
        << bad.transpose();
  }
  const char* bad_rotors[] = {
      R"(<rotor_params><joint name="arm_left_1_joint" mass="-1e-5" gear_ratio="100"/></rotor_params>)",
      R"(<rotor_params><joint name="arm_left_1_joint" mass="nan" gear_ratio="100"/></rotor_params>)",
      R"(<rotor_params><joint name="arm_left_1_joint" mass="1e-5"/></rotor_params>)",
      R"(<rotor_params><joint name="arm_left_1_joint" mass="heavy" gear_ratio="1"/></rotor_params>)",
      R"(<rotor_params><joint mass="1e-5" gear_ratio="100"/></rotor_params>)",
      R"(<rotor_params><joint name="root_joint" mass="1e-5" gear_ratio="100"/></rotor_params>)",
      R"(<rotor_params><joint name="arm_left_1_joint" mass="1e-5" gear_ratio="inf"/></rotor_params>)",
  };
  for (const char* rotors : bad_rotors) {
    const std::string srdf = talosSrdfWithRotors(rotors);
    EXPECT_THROW(talosWith([&](RobotDescription& d) { d.srdf = srdf; }), InvalidInput) << rotors;
    // Not read, they are no error.
    EXPECT_NO_THROW(talosWith([&](RobotDescription& d) {
      d.srdf = srdf;
      d.rotor_parameters = false;
    }));
  }
  // A joint the model lacks is skipped (as Pinocchio's loader does: an SRDF serves several
  // models of a robot); the others are read.
  auto skipped = talosWith([](RobotDescription& d) {
    d.srdf = talosSrdfWithRotors(
        R"(<rotor_params><joint name="no_such_joint" mass="1" gear_ratio="2"/>)"
        R"(<joint name="head_1_joint" mass="2e-5" gear_ratio="50"/></rotor_params>)");
  });
  VectorXd expected = VectorXd::Zero(skipped->nv());
  expected[skipped->model().joints[skipped->jointId("head_1_joint")].idx_v()] = 2e-5 * 2500.0;
  EXPECT_LE((skipped->armature() - expected).lpNorm<Eigen::Infinity>(), 1e-15);
  // A model built by the caller keeps its armature, which must be finite and >= 0.
  pinocchio::Model model = referenceTalos();
  EXPECT_EQ(Robot(model).armature(), model.armature);
  model.armature[7] = nan;
  EXPECT_THROW(Robot{model}, InvalidInput);
  model.armature[7] = -1.0;
  EXPECT_THROW(Robot{model}, InvalidInput);
}
