// The whole control cycle in C++ on the paper's TALOS problem, with its two floors timed in
// the same process (every comparison is a ratio from one run).
//
//   smoothstack_bench_robot --urdf talos_reduced.urdf --srdf talos.srdf [--quick] [--out PATH]
//   ... --callgrind CASE --iters N   runs one case N times, callgrind collection on around the
//                                    loop only (instruction counts: noise-free)
//
// The problem: TALOS with a free flyer at half_sitting, four FrameTasks (log6 error, gain 2/s)
// on base_link (held where it is), rgbd_link, gripper_right_base_link and
// gripper_left_base_link (the targets of the paper experiment), damping 1e-2, 500 Hz.
//
// Cases, interleaved:
//   cycle            Stack::step(dt, q) + Robot::integrateInto (what a control loop runs)
//   pinocchio_floor  computeJointJacobians + updateFramePlacements + 4 getFrameJacobian
//   qr_floor         one HouseholderQR (preallocated) of the stacked 24 x 38 Jacobian
// and the parts of the cycle, each alone: Robot::update, the 4 tasks' update(), the
// damped solve of their levels (HierarchicalSolver), Stack::step(dt) without q (tasks +
// solve + the stack's bookkeeping), Stack::step(dt, q) (all of it, the q alternating
// between two configurations), Robot::integrateInto.
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/math/rpy.hpp>

#include <Eigen/QR>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_util.hpp"

#include "smoothstack/robot.hpp"
#include "smoothstack/solver.hpp"
#include "smoothstack/stack.hpp"
#include "smoothstack/tasks/frame_task.hpp"

using namespace bench;
using namespace smoothstack;

namespace {

constexpr double kDt = 1.0 / 500.0;  // the paper's control rate
constexpr double kDamping = 1e-2;    // the paper experiment's, every level
constexpr double kGain = 2.0;        // 1/s, every task

struct Goal {
  const char* name;
  const char* frame;
  Eigen::Vector3d position;  // m, world
  Eigen::Vector3d rpy;       // rad
};

// The targets of python/smoothstack/experiments/paper.py (the waist is held at q0).
const std::vector<Goal>& goals() {
  static const std::vector<Goal> g = {
      {"head", "rgbd_link", {0.1220, -0.0178, 1.6155}, {0.1693, 0.2925, 0.5350}},
      {"right_hand",
       "gripper_right_base_link",
       {0.5113, -0.3177, 0.7203},
       {0.4259, 0.1897, 3.1294}},
      {"left_hand", "gripper_left_base_link", {0.5113, 0.3177, 0.7203}, {0.4259, -0.1897, 0.0122}},
  };
  return g;
}

struct Problem {
  std::shared_ptr<Robot> robot;
  std::vector<std::shared_ptr<FrameTask>> tasks;  // waist, head, right hand, left hand
  std::unique_ptr<Stack> stack;
  VectorXd q0;
};

Problem makeProblem(const RobotDescription& description, double null_space_fade = 0.0) {
  Problem p;
  p.robot = std::make_shared<Robot>(description);
  p.q0 = p.robot->q0();
  p.robot->update(p.q0);
  auto waist = std::make_shared<FrameTask>("waist", p.robot, "base_link");
  waist->setGain(kGain);
  p.tasks.push_back(waist);
  for (const Goal& g : goals()) {
    const pinocchio::SE3 target(pinocchio::rpy::rpyToMatrix(g.rpy), g.position);
    p.tasks.push_back(std::make_shared<FrameTask>(g.name, p.robot, g.frame, target, PoseError::Log6,
                                                  AxisMask(6, true), kGain));
  }
  StackOptions options;
  options.damping = kDamping;
  options.null_space_fade = null_space_fade;
  p.stack = std::make_unique<Stack>(p.robot->nv(), options);
  for (const auto& t : p.tasks) p.stack->push(t, 0.0);
  p.stack->step(kDt, p.q0);
  if (p.stack->busy()) throw std::runtime_error("bench_robot: the stack is still busy");
  return p;
}

// A configuration that evolves: every call integrates the last qdot, and every round starts
// again at q0 so that all rounds work in the same region of the configuration space.
struct Trajectory {
  VectorXd q, next;
  void reset(const VectorXd& q0) {
    q = q0;
    next.resize(q0.size());
  }
};

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string out_path;
  std::string callgrind_case;
  int iters = 1000;
  RobotDescription description;
  description.free_flyer = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      quick = true;
    } else if (a == "--out" && i + 1 < argc) {
      out_path = argv[++i];
    } else if (a == "--urdf" && i + 1 < argc) {
      description.urdf = argv[++i];
    } else if (a == "--srdf" && i + 1 < argc) {
      description.srdf = argv[++i];
    } else if (a == "--callgrind" && i + 1 < argc) {
      callgrind_case = argv[++i];
    } else if (a == "--iters" && i + 1 < argc) {
      iters = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr,
                   "usage: %s --urdf PATH --srdf PATH [--quick] [--out PATH] "
                   "[--callgrind CASE --iters N]\n",
                   argv[0]);
      return 2;
    }
  }
  if (description.urdf.empty()) {
    std::fprintf(stderr, "%s: --urdf is required\n", argv[0]);
    return 2;
  }

  // Separate problems for the cases that move (each keeps its own trajectory) and for the
  // breakdown (which reads a fixed state).
  Problem cyc = makeProblem(description);
  Problem part = makeProblem(description);
  // The same cycle with the opt-in fading null space (the head level has weak directions).
  Problem faded = makeProblem(description, kSuggestedNullSpaceFade);
  const Robot& robot = *cyc.robot;
  const Index nv = robot.nv();

  Trajectory traj, traj_faded;
  traj.reset(cyc.q0);
  traj_faded.reset(faded.q0);
  auto cycle = [&] {
    const VectorXd& qdot = cyc.stack->step(kDt, traj.q);
    cyc.robot->integrateInto(traj.q, qdot, kDt, traj.next);
    traj.q.swap(traj.next);
  };
  auto cycle_faded = [&] {
    const VectorXd& qdot = faded.stack->step(kDt, traj_faded.q);
    faded.robot->integrateInto(traj_faded.q, qdot, kDt, traj_faded.next);
    traj_faded.q.swap(traj_faded.next);
  };

  // Floor 1: Pinocchio alone, the kinematics the four frame tasks read.
  const pinocchio::Model& model = robot.model();
  pinocchio::Data data(model);
  std::vector<pinocchio::FrameIndex> fids;
  for (const auto& t : cyc.tasks) fids.push_back(t->frameId());
  std::vector<pinocchio::Data::Matrix6x> Jf(fids.size(), pinocchio::Data::Matrix6x::Zero(6, nv));
  const VectorXd q_floor = cyc.q0;
  auto pin_floor = [&] {
    pinocchio::computeJointJacobians(model, data, q_floor);
    pinocchio::updateFramePlacements(model, data);
    for (std::size_t i = 0; i < fids.size(); ++i)
      pinocchio::getFrameJacobian(model, data, fids[i], pinocchio::LOCAL, Jf[i]);
    sink(Jf.back()(0, 0));
  };

  // Floor 2: one Householder QR of the tasks' stacked Jacobian (24 x 38).
  MatrixXd stacked(6 * static_cast<Index>(part.tasks.size()), nv);
  for (std::size_t i = 0; i < part.tasks.size(); ++i)
    stacked.middleRows(6 * static_cast<Index>(i), 6) = part.tasks[i]->jacobian();
  Eigen::HouseholderQR<MatrixXd> qr(stacked.rows(), nv);
  auto qr_floor = [&] {
    qr.compute(stacked);
    sink(qr.matrixQR()(0, 0));
  };

  // The parts. Robot::update skips a bit-identical q: alternate two configurations.
  VectorXd qa = part.q0, qb(part.q0.size());
  part.robot->integrateInto(qa, part.stack->qdot(), kDt, qb);
  const VectorXd* qs[2] = {&qa, &qb};
  int flip = 0;
  auto robot_update = [&] {
    flip ^= 1;
    part.robot->update(*qs[flip]);
  };
  double now = 0.0;
  auto tasks_update = [&] {
    for (const auto& t : part.tasks) t->update(now);
    sink(part.tasks.back()->reference()(0));
  };
  HierarchicalSolver solver(nv, SolverOptions{kDamping, 1e-10});
  std::vector<LevelRef> levels;
  for (const auto& t : part.tasks) levels.push_back({t->jacobian(), t->reference(), -1.0});
  auto solve = [&] { sink(solver.solve(levels)); };
  auto stack_step = [&] { sink(part.stack->step(kDt)); };
  auto stack_step_q = [&] {
    flip ^= 1;
    sink(part.stack->step(kDt, *qs[flip]));
  };
  VectorXd q_int(part.q0.size());
  const VectorXd qdot_int = part.stack->qdot();
  auto integrate = [&] {
    part.robot->integrateInto(part.q0, qdot_int, kDt, q_int);
    sink(q_int(0));
  };

  std::vector<Case> main_cases;
  main_cases.push_back({"cycle", cycle, {}});
  main_cases.push_back({"pinocchio_floor", pin_floor, {}});
  main_cases.push_back({"qr_floor", qr_floor, {}});
  main_cases.push_back({"cycle_faded", cycle_faded, {}});
  std::vector<Case> parts;
  parts.push_back({"robot_update", robot_update, {}});
  parts.push_back({"tasks_update", tasks_update, {}});
  parts.push_back({"solve", solve, {}});
  parts.push_back({"stack_step_without_q", stack_step, {}});
  parts.push_back({"stack_step_q", stack_step_q, {}});
  parts.push_back({"integrate", integrate, {}});

  if (!callgrind_case.empty()) {
    for (auto* group : {&main_cases, &parts}) {
      for (auto& c : *group) {
        if (c.name != callgrind_case) continue;
        collectInstructions(c.fn, iters, [&] {
          traj.reset(cyc.q0);
          traj_faded.reset(faded.q0);
        });
        return 0;
      }
    }
    std::fprintf(stderr, "unknown case '%s'\n", callgrind_case.c_str());
    return 2;
  }

  const Budget budget = quick ? Budget{20, 2, 25} : Budget{1000, 20, 500};
  runInterleaved(main_cases, budget, [&] {
    traj.reset(cyc.q0);
    traj_faded.reset(faded.q0);
  });
  runInterleaved(parts, budget);

  // The levels' ranks at the last step, to show the problem is the paper's.
  HierarchicalSolver check(nv, SolverOptions{kDamping, 1e-10});
  check.solve(levels);
  std::string ranks;
  for (const auto& d : check.diagnostics())
    ranks += (ranks.empty() ? "" : ", ") + std::to_string(d.rank);

  Json j;
  j.raw("{\"schema\": 1, \"quick\": ");
  j.raw(quick ? "true" : "false");
  writeBuildInfo(j);
  j.raw(", \"pinocchio\": ");
  j.str(PINOCCHIO_VERSION);
  j.raw(", \"robot\": ");
  j.str(robot.name());
  j.raw(", \"nq\": " + std::to_string(robot.nq()) + ", \"nv\": " + std::to_string(nv) +
        ", \"rows\": " + std::to_string(stacked.rows()) + ", \"ranks\": [" + ranks +
        "], \"frames\": [");
  for (std::size_t i = 0; i < cyc.tasks.size(); ++i) {
    if (i) j.raw(", ");
    j.str(cyc.tasks[i]->frame());
  }
  j.raw("], \"dt\": ");
  j.num(kDt);
  j.raw(", \"damping\": ");
  j.num(kDamping);
  j.raw(", \"cases\": {");
  writeCases(j, main_cases, false);
  j.raw("}, \"breakdown\": {");
  writeCases(j, parts, false);
  j.raw("}}\n");
  return writeOut(j, out_path);
}
