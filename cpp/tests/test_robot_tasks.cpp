// Every robot task through one finite-difference Jacobian checker, on several robots: TALOS
// (free flyer, 38 dof), a UR5 arm, Solo-12 (free-flyer quadruped) and TIAGo (continuous wheels).
#include <gtest/gtest.h>

#include <functional>

#include "robots.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/stack.hpp"
#include "smoothstack/tasks/com_task.hpp"
#include "smoothstack/tasks/frame_task.hpp"
#include "smoothstack/tasks/joint_task.hpp"
#include "smoothstack/tasks/posture_task.hpp"
#include "smoothstack/tasks/relative_frame_task.hpp"

using namespace smoothstack;

namespace {

VectorXd randomConfiguration(const Robot& r, unsigned seed, double scale = 0.4) {
  std::srand(seed);
  return r.integrate(r.q0(), VectorXd::Random(r.nv()) * scale, 1.0);
}

// The error at q, through the task's own update (what a stack step computes).
VectorXd errorAt(RobotTask& task, Robot& robot, const VectorXd& q) {
  robot.update(q);
  task.update(0.0);
  return task.error();
}

// Central differences along each tangent direction: e(q (+) h e_k) - e(q (+) -h e_k) / 2h.
void expectJacobianMatchesFiniteDifferences(RobotTask& task, Robot& robot, const VectorXd& q,
                                            const std::string& what) {
  robot.update(q);
  task.update(0.0);
  const MatrixXd J = task.jacobian();
  const VectorXd e0 = task.error();
  ASSERT_EQ(J.rows(), task.rows());
  ASSERT_EQ(J.cols(), robot.nv());
  ASSERT_TRUE(J.allFinite() && e0.allFinite()) << what;
  const double h = 1e-6;
  MatrixXd Jfd(J.rows(), J.cols());
  for (Index k = 0; k < robot.nv(); ++k) {
    const VectorXd dir = VectorXd::Unit(robot.nv(), k);
    const VectorXd ep = errorAt(task, robot, robot.integrate(q, dir, h));
    const VectorXd em = errorAt(task, robot, robot.integrate(q, dir, -h));
    Jfd.col(k) = (ep - em) / (2 * h);
  }
  const double scale = std::max(1.0, J.cwiseAbs().maxCoeff());
  EXPECT_LT((J - Jfd).cwiseAbs().maxCoeff(), 1e-6 * scale) << what << "\nJ =\n"
                                                           << J << "\nJfd =\n"
                                                           << Jfd;
  // The reference follows the error: ref = -gain e + feedforward.
  robot.update(q);
  task.update(0.0);
  VectorXd expected = -task.gain() * task.error();
  if (task.feedforward()) expected += *task.feedforward();
  EXPECT_TRUE(task.reference().isApprox(expected)) << what;
}

using Factory = std::function<std::shared_ptr<RobotTask>(std::shared_ptr<Robot>)>;

std::string frameAt(const Robot& r, double fraction) {
  const auto n = r.model().frames.size();
  return r.frameName(std::min<std::size_t>(n - 1, static_cast<std::size_t>(fraction * n)));
}

pinocchio::SE3 placementAt(const Robot& r, const std::string& frame, unsigned seed) {
  Robot scratch(r.model());
  scratch.update(randomConfiguration(r, seed, 0.3));
  return scratch.framePlacement(r.frameId(frame));
}

std::vector<std::pair<std::string, Factory>> factories() {
  std::vector<std::pair<std::string, Factory>> out;
  for (PoseError err : {PoseError::Log6, PoseError::Decoupled}) {
    const std::string name = err == PoseError::Log6 ? "frame/log6" : "frame/decoupled";
    out.emplace_back(name, [err](std::shared_ptr<Robot> r) {
      const std::string f = frameAt(*r, 0.99);
      return std::make_shared<FrameTask>("t", r, f, placementAt(*r, f, 11), err, AxisMask(6, true),
                                         2.0);
    });
    out.emplace_back(name + "/mask", [err](std::shared_ptr<Robot> r) {
      const std::string f = frameAt(*r, 0.6);
      auto t = std::make_shared<FrameTask>("t", r, f, placementAt(*r, f, 12), err,
                                           AxisMask{true, false, true, false, false, true}, 1.5);
      t->setFeedforward(VectorXd::Constant(3, 0.1));
      return t;
    });
  }
  out.emplace_back("relative_frame", [](std::shared_ptr<Robot> r) {
    const std::string a = frameAt(*r, 0.99), b = frameAt(*r, 0.5);
    Robot scratch(r->model());
    scratch.update(randomConfiguration(*r, 13, 0.3));
    const pinocchio::SE3 target =
        scratch.framePlacement(r->frameId(b)).actInv(scratch.framePlacement(r->frameId(a)));
    return std::make_shared<RelativeFrameTask>("t", r, a, b, target, AxisMask(6, true), 1.0);
  });
  out.emplace_back("joint", [](std::shared_ptr<Robot> r) {
    const auto& names = r->jointNames();
    const std::vector<std::string> joints{names.back(), names.front()};
    return std::make_shared<JointTask>("t", r, joints);
  });
  out.emplace_back("posture", [](std::shared_ptr<Robot> r) {
    return std::make_shared<PostureTask>("t", r, randomConfiguration(*r, 14, 0.3));
  });
  out.emplace_back("com", [](std::shared_ptr<Robot> r) {
    return std::make_shared<ComTask>("t", r, Eigen::Vector3d(0.1, -0.05, 0.3),
                                     AxisMask{true, true, false}, 3.0);
  });
  return out;
}

}  // namespace

class TaskJacobians : public ::testing::TestWithParam<std::string> {};

TEST_P(TaskJacobians, MatchFiniteDifferencesOnEveryTask) {
  std::shared_ptr<Robot> robot;
  if (GetParam() == "talos") robot = test::talos();
  if (GetParam() == "ur5") robot = test::ur5();
  if (GetParam() == "solo12") robot = test::solo12();
  if (GetParam() == "tiago") robot = test::tiago();
  ASSERT_TRUE(robot);
  for (const auto& [name, make] : factories()) {
    auto task = make(robot);
    for (unsigned seed : {1u, 2u}) {
      expectJacobianMatchesFiniteDifferences(*task, *robot, randomConfiguration(*robot, seed),
                                             GetParam() + " " + name);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, TaskJacobians,
                         ::testing::Values("talos", "ur5", "solo12", "tiago"));

TEST(RobotTasks, DefaultTargetsAreTheCurrentState) {
  auto r = test::talos();
  FrameTask frame("f", r, "gripper_left_base_link");
  ComTask com("c", r);
  PostureTask posture("p", r);
  r->update(r->q0());
  for (RobotTask* t : std::initializer_list<RobotTask*>{&frame, &com, &posture}) {
    t->update(0.0);
    EXPECT_LT(t->error().norm(), 1e-12) << t->name();
  }
}

TEST(RobotTasks, BadArgumentsThrowBeforeAnyChange) {
  auto r = test::ur5();
  EXPECT_THROW(FrameTask("f", r, "tool"), UnknownName);
  EXPECT_THROW(FrameTask("f", nullptr, "tool0"), InvalidInput);
  EXPECT_THROW(FrameTask("f", r, "tool0", std::nullopt, PoseError::Log6, AxisMask(6, false)),
               InvalidInput);
  EXPECT_THROW(FrameTask("f", r, "tool0", std::nullopt, PoseError::Log6, AxisMask(6, true), -1.0),
               InvalidInput);
  EXPECT_THROW(RelativeFrameTask("r", r, "tool0", "tool0"), InvalidInput);
  EXPECT_THROW(JointTask("j", r, {}), InvalidInput);
  EXPECT_THROW(JointTask("j", r, {"elbow_joint", "elbow_joint"}), InvalidInput);
  EXPECT_THROW(JointTask("j", r, {"elbow"}), UnknownName);
  FrameTask t("f", r, "tool0");
  const pinocchio::SE3 before = t.target();
  pinocchio::SE3 bad = before;
  bad.rotation()(0, 0) = 2.0;
  EXPECT_THROW(t.setTarget(bad), InvalidInput);
  EXPECT_TRUE(t.target().isApprox(before));
  EXPECT_THROW(t.setFeedforward(VectorXd::Zero(5)), InvalidInput);
  EXPECT_THROW(t.update(0.0), NotUpdated);  // the robot was never updated
}

// The paper's experiment in miniature: the stack drives the robot with one call per step,
// and a frame task converges when alone.
TEST(RobotTasks, StackStepDrivesTheRobotToAFrameTarget) {
  auto r = test::ur5();
  VectorXd q = r->q0();
  q[1] -= 0.5;
  q[2] += 0.8;  // away from the UR5's stretched-out singularity
  r->update(q);
  auto task = std::make_shared<FrameTask>("tool", r, "tool0");  // target: the current pose
  pinocchio::SE3 target = task->target();
  target.translation() += Eigen::Vector3d(0.05, -0.03, 0.04);
  task->setTarget(target);
  task->setGain(5.0);
  Stack stack(r->nv());
  stack.push(task, 0.0);
  double e0 = -1.0;
  for (int k = 0; k < 1500; ++k) {
    const VectorXd qdot = stack.step(0.002, q);
    if (k == 0) e0 = task->error().norm();
    q = r->integrate(q, qdot, 0.002);
  }
  EXPECT_GT(e0, 0.05);
  EXPECT_LT(task->error().norm(), 1e-3 * e0);
  EXPECT_THROW(stack.step(0.002, VectorXd::Zero(5)), InvalidInput);
}
