// The paper's experiment (Section VI) in C++: TALOS with its waist held, then head, right-hand
// and left-hand 6D tasks pushed and removed on a schedule. Prints the largest per-step change
// of qdot, classic against smooth (0.3 s transitions).
//   usage: paper_schedule <talos_reduced.urdf> <talos.srdf>
#include <smoothstack/control_cycle.hpp>
#include <smoothstack/robot.hpp>
#include <smoothstack/stack.hpp>
#include <smoothstack/tasks/frame_task.hpp>

#include <pinocchio/math/rpy.hpp>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

using namespace smoothstack;

namespace {

struct Goal {
  const char* name;
  const char* frame;
  Eigen::Vector3d position;  // m, world
  Eigen::Vector3d rpy;       // rad
  double start, end;         // s
};

double run(const RobotDescription& description, Mode mode) {
  auto robot = std::make_shared<Robot>(description);
  StackOptions options;
  options.mode = mode;
  options.duration = 0.3;
  options.damping = 1e-2;
  Stack stack(robot->nv(), options);

  robot->update(robot->q0());
  auto waist = std::make_shared<FrameTask>("waist", robot, "base_link");  // held where it is
  waist->setGain(2.0);
  const std::vector<Goal> goals = {
      {"head", "rgbd_link", {0.1220, -0.0178, 1.6155}, {0.1693, 0.2925, 0.5350}, 0.5, 2.0},
      {"right_hand",
       "gripper_right_base_link",
       {0.5113, -0.3177, 0.7203},
       {0.4259, 0.1897, 3.1294},
       1.0,
       3.0},
      {"left_hand",
       "gripper_left_base_link",
       {0.5113, 0.3177, 0.7203},
       {0.4259, -0.1897, 0.0122},
       1.5,
       3.5},
  };
  std::vector<std::shared_ptr<FrameTask>> tasks;
  for (const Goal& g : goals) {
    const pinocchio::SE3 target(pinocchio::rpy::rpyToMatrix(g.rpy), g.position);
    tasks.push_back(std::make_shared<FrameTask>(g.name, robot, g.frame, target, PoseError::Log6,
                                                AxisMask(6, true), 2.0));
  }
  stack.push(waist, 0.0);

  const double rate = 500.0, dt = 1.0 / rate;
  VectorXd q = robot->q0(), qnext(robot->nq()), last = VectorXd::Zero(robot->nv());
  double largest = 0.0;
  for (int k = 0; k < static_cast<int>(5.0 * rate); ++k) {
    const double t = k * dt;
    for (std::size_t i = 0; i < goals.size(); ++i) {
      if (std::abs(t - goals[i].start) < 0.5 * dt) stack.push(tasks[i]);
      if (std::abs(t - goals[i].end) < 0.5 * dt) stack.remove(goals[i].name);
    }
    const VectorXd& qdot = smoothstack::stepIntegrate(stack, *robot, dt, q, qnext);
    if (k > 0) largest = std::max(largest, (qdot - last).cwiseAbs().maxCoeff());
    last = qdot;
    q.swap(qnext);
  }
  return largest;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s <talos_reduced.urdf> <talos.srdf>\n", argv[0]);
    return 2;
  }
  RobotDescription description;
  description.urdf = argv[1];
  description.srdf = argv[2];
  description.free_flyer = true;
  const double classic = run(description, Mode::Classic);
  const double smooth = run(description, Mode::Smooth);
  std::printf("largest per-step |dqdot| [rad/s]: classic %.4f, smooth %.4f (%.1fx smaller)\n",
              classic, smooth, classic / smooth);
  return smooth < classic ? 0 : 1;
}
