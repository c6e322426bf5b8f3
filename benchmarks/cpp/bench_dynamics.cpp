// One torque-level control cycle on TALOS (issue 13): the rigid-contact inverse dynamics of
// InverseDynamics, four acceleration tasks and a force regularisation in a strict hierarchy,
// then the joint torques; with its Pinocchio floor timed in the same process.
//
//   smoothstack_bench_dynamics --urdf talos_reduced.urdf --srdf talos.srdf [--quick] [--out PATH]
//
// The problem (also written to the JSON, "problem", for TSID's side in bench_peers.py):
// TALOS with a free flyer at half_sitting, both soles (left_sole_link, right_sole_link) as 6D
// rigid contacts, x = (v_dot, f) with nx = 38 + 12; the levels, strict, highest first:
//   0  the floating-base dynamics rows and the contacts (InverseDynamics::levelZero*)
//   1  CoM (3 rows): c_ddot* = -kp (c - c*) - kd c_dot, target 1 cm forward, 1 cm down
//   2  left hand SE3 (6 rows, frameTaskRows), target 5 cm forward and 3 cm up
//   3  right hand SE3 (6 rows), the same offset
//   4  posture of the 32 actuated joints: v_dot_a* = -kp (q_a - q0_a) - kd v_a
//   5  force regularisation towards half the weight on each sole (forceRegularisationRows)
// kp = 10 /s^2 and kd = 2 sqrt(kp) /s on every task, no damping. The state alternates between
// two (q, v) (v a fixed non-zero velocity, so that every drift term is exercised).
//
// Cases, interleaved:
//   cycle_tasks      compute at (q, v) + Stack(nx)::step over the torque-level Task subclasses
//                    (tasks/*_task.hpp; level 0 as the floating-base rows, then one level per
//                    contact: the same solution) + torque: the "one cycle" reported
//   cycle_stack      rows at (q, v) + LinearTasks set + Stack(nx)::step + torque
//   cycle_solver     rows at (q, v) + HierarchicalSolver::solve + torque
//   pinocchio_floor  the Pinocchio calls of the cycle alone, on a Data of its own
// and the parts, each alone: InverseDynamics::compute, the task rows after it (CoM, hands,
// posture, forces), the strict solve of the 6 levels, LinearTask set + Stack::step, torque.
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/spatial/explog.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_util.hpp"

#include "smoothstack/dynamics.hpp"
#include "smoothstack/robot.hpp"
#include "smoothstack/solver.hpp"
#include "smoothstack/stack.hpp"
#include "smoothstack/task.hpp"
#include "smoothstack/tasks/com_acceleration_task.hpp"
#include "smoothstack/tasks/contact_task.hpp"
#include "smoothstack/tasks/floating_base_task.hpp"
#include "smoothstack/tasks/force_regularisation_task.hpp"
#include "smoothstack/tasks/frame_acceleration_task.hpp"
#include "smoothstack/tasks/posture_acceleration_task.hpp"

using namespace bench;
using namespace smoothstack;

namespace {

constexpr double kDt = 1.0 / 500.0;  // s, between the two states
constexpr double kKp = 10.0;         // 1/s^2, every task
const double kKd = 2.0 * std::sqrt(kKp);
constexpr double kGravity = 9.81;  // m/s^2, Pinocchio's default model gravity
// TSID's weights for its single cost level, decreasing with our priority order (TSID cannot
// order the tasks strictly); only bench_peers.py reads them.
constexpr double kWeightCom = 1.0, kWeightLeft = 1e-1, kWeightRight = 1e-2, kWeightPosture = 1e-3,
                 kWeightForce = 1e-5;

const char* const kFeet[2] = {"left_sole_link", "right_sole_link"};
const char* const kHands[2] = {"gripper_left_base_link", "gripper_right_base_link"};

// The torque-level problem and its rows at (q, v). The one place that builds the tasks: once
// the torque-level Task subclasses exist, rows()/taskRows() and StackProblem's LinearTasks
// are replaced by them (their update() computing what taskRows() computes here).
struct TorqueProblem {
  std::shared_ptr<Robot> robot;
  std::shared_ptr<InverseDynamics> dyn;
  pinocchio::Data com_data;  // the CoM's own Data (InverseDynamics keeps its own private)
  pinocchio::FrameIndex hands[2] = {0, 0};
  FrameAccelerationTarget hand_targets[2];
  Eigen::Vector3d com_target = Eigen::Vector3d::Zero();
  VectorXd q_posture;     // the posture reference (nq), q0
  VectorXd f_reference;   // nf, half the weight on each sole
  VectorXd zero_nv, dq;   // workspaces
  Eigen::Matrix3Xd Jcom;  // 3 x nv
  // The levels' rows, 0 to 5.
  MatrixXd A_com, A_hand[2], A_posture, A_force;
  VectorXd b_com, b_hand[2], b_posture, b_force;

  explicit TorqueProblem(const RobotDescription& description)
      : robot(std::make_shared<Robot>(description)),
        dyn(std::make_shared<InverseDynamics>(robot)),
        com_data(robot->model()) {
    const pinocchio::Model& model = robot->model();
    const Index nv = dyn->nv();
    dyn->addContact("left_foot", kFeet[0], ContactType::Frame6D);
    dyn->addContact("right_foot", kFeet[1], ContactType::Frame6D);
    const Index nx = dyn->nx(), nf = dyn->nf(), na = dyn->na();
    // Half the weight on each sole: [force; moment] in the sole's LOCAL axes (z up at q0).
    double mass = 0.0;
    for (const auto& inertia : model.inertias) mass += inertia.mass();
    Eigen::Matrix<double, 6, 1> half = Eigen::Matrix<double, 6, 1>::Zero();
    half[2] = 0.5 * mass * kGravity;
    dyn->setForceReference("left_foot", half);
    dyn->setForceReference("right_foot", half);
    f_reference = VectorXd::Zero(nf);
    for (const Contact& c : dyn->contacts()) f_reference.segment(c.offset, c.size) = half;

    // Targets from the placements at q0.
    q_posture = robot->q0();
    pinocchio::Data d(model);
    pinocchio::framesForwardKinematics(model, d, q_posture);
    for (int k = 0; k < 2; ++k) {
      hands[k] = robot->frameId(kHands[k]);
      hand_targets[k].placement = d.oMf[hands[k]];
      hand_targets[k].placement.translation() += Eigen::Vector3d(0.05, 0.0, 0.03);
      hand_targets[k].kp = kKp;
      hand_targets[k].kd = kKd;
    }
    com_target = pinocchio::centerOfMass(model, d, q_posture) + Eigen::Vector3d(0.01, 0.0, -0.01);

    zero_nv = VectorXd::Zero(nv);
    dq = VectorXd::Zero(nv);
    Jcom = Eigen::Matrix3Xd::Zero(3, nv);
    A_com = MatrixXd::Zero(3, nx);
    b_com = VectorXd::Zero(3);
    for (int k = 0; k < 2; ++k) {
      A_hand[k] = MatrixXd::Zero(6, nx);
      b_hand[k] = VectorXd::Zero(6);
    }
    // Posture: the actuated coordinates of v_dot (constant rows).
    A_posture = MatrixXd::Zero(na, nx);
    for (Index r = 0; r < na; ++r) A_posture(r, dyn->actuatedIndices()[r]) = 1.0;
    b_posture = VectorXd::Zero(na);
    A_force = MatrixXd::Zero(nf, nx);
    b_force = VectorXd::Zero(nf);
    dyn->forceRegularisationRows(A_force, b_force);  // constant: [0 I], f_ref
  }

  // The dynamics and every task's rows at (q, v).
  void rows(const VectorXd& q, const VectorXd& v) {
    dyn->compute(q, v);
    taskRows(q, v);
  }

  // The tasks' rows, after dyn->compute(q, v).
  void taskRows(const VectorXd& q, const VectorXd& v) {
    const pinocchio::Model& model = robot->model();
    // CoM: c, c_dot and the drift c_ddot(v_dot = 0), then J_com from the same kinematics.
    pinocchio::centerOfMass(model, com_data, q, v, zero_nv);
    const Eigen::Vector3d c = com_data.com[0], c_dot = com_data.vcom[0], drift = com_data.acom[0];
    Jcom = pinocchio::jacobianCenterOfMass(model, com_data, false);
    A_com.leftCols(dyn->nv()) = Jcom;
    b_com = -kKp * (c - com_target) - kKd * c_dot - drift;
    for (int k = 0; k < 2; ++k) dyn->frameTaskRows(hands[k], hand_targets[k], A_hand[k], b_hand[k]);
    pinocchio::difference(model, q_posture, q, dq);
    const Eigen::VectorXi& act = dyn->actuatedIndices();
    for (Index r = 0; r < act.size(); ++r) b_posture[r] = -kKp * dq[act[r]] - kKd * v[act[r]];
  }

  std::vector<LevelRef> levels() const {
    return {{dyn->levelZeroMatrix(), dyn->levelZeroVector(), -1.0},
            {A_com, b_com, -1.0},
            {A_hand[0], b_hand[0], -1.0},
            {A_hand[1], b_hand[1], -1.0},
            {A_posture, b_posture, -1.0},
            {A_force, b_force, -1.0}};
  }
};

// The same levels as LinearTasks in a Stack over x (nx variables): level 0 first.
struct StackProblem {
  std::unique_ptr<Stack> stack;
  std::vector<std::shared_ptr<LinearTask>> tasks;

  explicit StackProblem(const TorqueProblem& p) {
    StackOptions options;
    options.damping = 0.0;
    options.joint_limits = false;  // the variables are (v_dot, f), not a robot's qdot
    stack = std::make_unique<Stack>(p.dyn->nx(), options);
    const char* names[6] = {"dynamics", "com", "left_hand", "right_hand", "posture", "forces"};
    const std::vector<LevelRef> levels = p.levels();
    for (std::size_t i = 0; i < levels.size(); ++i) {
      tasks.push_back(std::make_shared<LinearTask>(names[i], levels[i].J, levels[i].ref));
      stack->push(tasks.back(), 0.0);
    }
    stack->step(kDt);
    if (stack->busy()) throw std::runtime_error("bench_dynamics: the stack is still busy");
  }

  // Loads the problem's rows (the posture's and the forces' Jacobians are constant).
  const VectorXd& step(const TorqueProblem& p) {
    tasks[0]->set(p.dyn->levelZeroMatrix(), p.dyn->levelZeroVector());
    tasks[1]->set(p.A_com, p.b_com);
    tasks[2]->set(p.A_hand[0], p.b_hand[0]);
    tasks[3]->set(p.A_hand[1], p.b_hand[1]);
    tasks[4]->setReference(p.b_posture);
    return stack->step(kDt);
  }
};

// The same problem as the library's torque-level tasks in a Stack over x: what a user writes.
struct TaskProblem {
  std::unique_ptr<Stack> stack;

  explicit TaskProblem(const TorqueProblem& p) {
    StackOptions options;
    options.damping = 0.0;
    stack = std::make_unique<Stack>(p.dyn->nx(), options);
    const auto& dyn = p.dyn;
    stack->push(std::make_shared<FloatingBaseTask>("floating_base", dyn), 0.0);
    stack->push(std::make_shared<ContactTask>("left_foot", dyn, "left_foot"), 0.0);
    stack->push(std::make_shared<ContactTask>("right_foot", dyn, "right_foot"), 0.0);
    stack->push(std::make_shared<ComAccelerationTask>("com", dyn, p.com_target, kKp, kKd), 0.0);
    const char* hands[2] = {"left_hand", "right_hand"};
    for (int k = 0; k < 2; ++k) {
      stack->push(
          std::make_shared<FrameAccelerationTask>(hands[k], dyn, kHands[k], p.hand_targets[k]),
          0.0);
    }
    stack->push(std::make_shared<PostureAccelerationTask>("posture", dyn, p.q_posture, kKp, kKd),
                0.0);
    stack->push(std::make_shared<ForceRegularisationTask>("forces", dyn), 0.0);
    stack->step(kDt);
    if (stack->busy()) throw std::runtime_error("bench_dynamics: the stack is still busy");
  }
};

// The two states the cycles alternate between.
struct States {
  VectorXd q[2], v[2];
  int k = 0;
  explicit States(const Robot& robot) {
    const Index nv = robot.nv();
    v[0].resize(nv);
    for (Index i = 0; i < nv; ++i) v[0][i] = 0.05 * std::sin(1.3 * static_cast<double>(i) + 0.4);
    v[1] = 0.9 * v[0];
    q[0] = robot.q0();
    q[1].resize(q[0].size());
    robot.integrateInto(q[0], v[0], kDt, q[1]);
  }
  void next() { k ^= 1; }
};

void writeVector(Json& j, const Eigen::Ref<const VectorXd>& v) {
  j.raw("[");
  char buf[32];
  for (Index i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.17g", i ? ", " : "", v[i]);
    j.raw(buf);
  }
  j.raw("]");
}

void writePlacement(Json& j, const pinocchio::SE3& M) {
  const Eigen::Matrix4d T = M.toHomogeneousMatrix();
  j.raw("[");
  for (int r = 0; r < 4; ++r) {
    if (r) j.raw(", ");
    writeVector(j, T.row(r).transpose());
  }
  j.raw("]");
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  int iters = 0;  // > 0: this many calls per case and round, 2 rounds (a smoke run)
  std::string out_path;
  RobotDescription description;
  description.free_flyer = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      quick = true;
    } else if (a == "--iters" && i + 1 < argc) {
      iters = std::atoi(argv[++i]);
    } else if (a == "--out" && i + 1 < argc) {
      out_path = argv[++i];
    } else if (a == "--urdf" && i + 1 < argc) {
      description.urdf = argv[++i];
    } else if (a == "--srdf" && i + 1 < argc) {
      description.srdf = argv[++i];
    } else {
      std::fprintf(stderr, "usage: %s --urdf PATH --srdf PATH [--quick | --iters N] [--out PATH]\n",
                   argv[0]);
      return 2;
    }
  }
  if (description.urdf.empty()) {
    std::fprintf(stderr, "%s: --urdf is required\n", argv[0]);
    return 2;
  }

  TorqueProblem cyc(description);
  States states(*cyc.robot);
  cyc.rows(states.q[0], states.v[0]);
  StackProblem stacked(cyc);
  HierarchicalSolver solver(cyc.dyn->nx(), SolverOptions{0.0, 1e-10});
  const std::vector<LevelRef> levels = cyc.levels();  // views of cyc's buffers
  VectorXd tau(cyc.dyn->na());

  TorqueProblem cyc_tasks(description);
  States states_tasks(*cyc_tasks.robot);
  cyc_tasks.dyn->compute(states_tasks.q[0], states_tasks.v[0]);
  TaskProblem tasked(cyc_tasks);
  auto cycle_tasks = [&] {
    states_tasks.next();
    cyc_tasks.dyn->compute(states_tasks.q[states_tasks.k], states_tasks.v[states_tasks.k]);
    cyc_tasks.dyn->torque(tasked.stack->step(kDt), tau);
    sink(tau[0]);
  };
  auto cycle_stack = [&] {
    states.next();
    cyc.rows(states.q[states.k], states.v[states.k]);
    cyc.dyn->torque(stacked.step(cyc), tau);
    sink(tau[0]);
  };
  auto cycle_solver = [&] {
    states.next();
    cyc.rows(states.q[states.k], states.v[states.k]);
    cyc.dyn->torque(solver.solve(levels), tau);
    sink(tau[0]);
  };

  // The floor: the Pinocchio calls of the cycle (compute's, the CoM's, the four frames'),
  // without the assembly of the rows, the solve or the torque.
  const pinocchio::Model& model = cyc.robot->model();
  pinocchio::Data data(model), data_com(model);
  const Index nv = cyc.dyn->nv();
  const VectorXd zero = VectorXd::Zero(nv);
  VectorXd dq(nv);
  pinocchio::FrameIndex frames[4] = {cyc.robot->frameId(kFeet[0]), cyc.robot->frameId(kFeet[1]),
                                     cyc.hands[0], cyc.hands[1]};
  pinocchio::Data::Matrix6x J = pinocchio::Data::Matrix6x::Zero(6, nv);
  auto pinocchio_floor = [&] {
    states.next();
    const VectorXd& q = states.q[states.k];
    const VectorXd& v = states.v[states.k];
    // q as the Eigen::Ref that libpinocchio_default instantiates crba for (InverseDynamics
    // calls it so): a VectorXd would instantiate the algorithm here (20 s of compile time).
    pinocchio::crba(model, data, Eigen::Ref<const VectorXd>(q), pinocchio::Convention::WORLD);
    pinocchio::nonLinearEffects(model, data, q, v);
    pinocchio::forwardKinematics(model, data, q, v, zero);
    pinocchio::computeJointJacobians(model, data);
    pinocchio::updateFramePlacements(model, data);
    double s = 0.0;
    for (const pinocchio::FrameIndex f : frames) {
      J.setZero();
      pinocchio::getFrameJacobian(model, data, f, pinocchio::LOCAL, J);
      s += pinocchio::getFrameAcceleration(model, data, f, pinocchio::LOCAL).linear()[0];
    }
    for (int k = 2; k < 4; ++k) {
      s += pinocchio::getFrameVelocity(model, data, frames[k], pinocchio::LOCAL).linear()[0];
      s += pinocchio::log6(cyc.hand_targets[k - 2].placement.actInv(data.oMf[frames[k]]))
               .linear()[0];
    }
    pinocchio::centerOfMass(model, data_com, q, v, zero);
    s += pinocchio::jacobianCenterOfMass(model, data_com, false)(0, 0);
    pinocchio::difference(model, cyc.q_posture, q, dq);
    sink(s + J(0, 0) + data.M(0, 0) + data.nle[0] + dq[0]);
  };

  // The parts, on a problem of their own.
  TorqueProblem part(description);
  States part_states(*part.robot);
  part.rows(part_states.q[0], part_states.v[0]);
  StackProblem part_stack(part);
  HierarchicalSolver part_solver(part.dyn->nx(), SolverOptions{0.0, 1e-10});
  const std::vector<LevelRef> part_levels = part.levels();
  VectorXd x_part = part_solver.solve(part_levels);
  auto compute = [&] {
    part_states.next();
    part.dyn->compute(part_states.q[part_states.k], part_states.v[part_states.k]);
    sink(part.dyn->levelZeroVector()[0]);
  };
  auto rows = [&] {
    part_states.next();
    part.rows(part_states.q[part_states.k], part_states.v[part_states.k]);
    sink(part.b_com[0]);
  };
  auto task_rows = [&] {
    // What the tasks add to the dynamics (at a fixed state, after compute()).
    part.taskRows(part_states.q[part_states.k], part_states.v[part_states.k]);
    sink(part.b_posture[0]);
  };
  auto solve = [&] { sink(part_solver.solve(part_levels)); };
  auto stack_step = [&] { sink(part_stack.step(part)); };
  auto torque = [&] {
    part.dyn->torque(x_part, tau);
    sink(tau[0]);
  };

  std::vector<Case> main_cases;
  main_cases.push_back({"cycle_tasks", cycle_tasks, {}});
  main_cases.push_back({"cycle_stack", cycle_stack, {}});
  main_cases.push_back({"cycle_solver", cycle_solver, {}});
  main_cases.push_back({"pinocchio_floor", pinocchio_floor, {}});
  std::vector<Case> parts;
  parts.push_back({"compute", compute, {}});
  parts.push_back({"rows", rows, {}});
  parts.push_back({"task_rows", task_rows, {}});
  parts.push_back({"solve", solve, {}});
  parts.push_back({"stack_step", stack_step, {}});
  parts.push_back({"torque", torque, {}});

  Budget budget = quick ? Budget{20, 2, 25} : Budget{500, 20, 250};
  if (iters > 0) budget = Budget{2, 2, iters};
  runInterleaved(main_cases, budget);
  runInterleaved(parts, budget);

  // What the cycle computes at the first state, to show it solves the problem: level 0's
  // residual (the dynamics and the contacts hold exactly), the two variants agree, the ranks.
  TorqueProblem check(description);
  States check_states(*check.robot);
  check.rows(check_states.q[0], check_states.v[0]);
  StackProblem check_stack(check);
  HierarchicalSolver check_solver(check.dyn->nx(), SolverOptions{0.0, 1e-10});
  const VectorXd x = check_solver.solve(check.levels());
  const VectorXd x_stack = check_stack.step(check);
  VectorXd tau0(check.dyn->na());
  check.dyn->torque(x, tau0);
  const double residual0 =
      (check.dyn->levelZeroMatrix() * x - check.dyn->levelZeroVector()).lpNorm<Eigen::Infinity>();
  const double scale0 = check.dyn->levelZeroVector().lpNorm<Eigen::Infinity>();
  const double stack_vs_solver = (x_stack - x).lpNorm<Eigen::Infinity>();
  check.dyn->compute(check_states.q[0], check_states.v[0]);
  TaskProblem check_tasks(check);
  const double tasks_vs_solver = (check_tasks.stack->step(kDt) - x).lpNorm<Eigen::Infinity>();
  std::string ranks, rows_per_level;
  for (const auto& d : check_solver.diagnostics())
    ranks += (ranks.empty() ? "" : ", ") + std::to_string(d.rank);
  for (const LevelRef& l : check.levels())
    rows_per_level += (rows_per_level.empty() ? "" : ", ") + std::to_string(l.J.rows());

  Json j;
  j.raw("{\"schema\": 1, \"quick\": ");
  j.raw(quick || iters > 0 ? "true" : "false");
  writeBuildInfo(j);
  j.raw(", \"pinocchio\": ");
  j.str(PINOCCHIO_VERSION);
  j.raw(", \"robot\": ");
  j.str(check.robot->name());
  j.raw(", \"nq\": " + std::to_string(check.robot->nq()) + ", \"nv\": " + std::to_string(nv) +
        ", \"nx\": " + std::to_string(check.dyn->nx()) + ", \"nf\": " +
        std::to_string(check.dyn->nf()) + ", \"na\": " + std::to_string(check.dyn->na()) +
        ", \"rows\": [" + rows_per_level + "], \"ranks\": [" + ranks + "]");
  j.raw(", \"check\": {\"level0_residual\": ");
  j.num(residual0);
  j.raw(", \"level0_scale\": ");
  j.num(scale0);
  j.raw(", \"stack_vs_solver\": ");
  j.num(stack_vs_solver);
  j.raw(", \"tasks_vs_solver\": ");
  j.num(tasks_vs_solver);
  j.raw(", \"x_scale\": ");
  j.num(x.lpNorm<Eigen::Infinity>());
  j.raw(", \"effort_excess\": ");
  j.num(check.dyn->effortExcess(tau0));
  j.raw(", \"tau\": ");
  writeVector(j, tau0);
  j.raw(", \"forces\": ");
  writeVector(j, x.tail(check.dyn->nf()));
  j.raw("}");
  // The problem, for TSID's side (bench_peers.py --dynamics).
  j.raw(", \"problem\": {\"urdf\": ");
  j.str(description.urdf);
  j.raw(", \"q\": [");
  writeVector(j, check_states.q[0]);
  j.raw(", ");
  writeVector(j, check_states.q[1]);
  j.raw("], \"v\": [");
  writeVector(j, check_states.v[0]);
  j.raw(", ");
  writeVector(j, check_states.v[1]);
  j.raw("], \"feet\": [");
  j.str(kFeet[0]);
  j.raw(", ");
  j.str(kFeet[1]);
  j.raw("], \"hands\": [");
  j.str(kHands[0]);
  j.raw(", ");
  j.str(kHands[1]);
  j.raw("], \"hand_targets\": [");
  writePlacement(j, check.hand_targets[0].placement);
  j.raw(", ");
  writePlacement(j, check.hand_targets[1].placement);
  j.raw("], \"com_target\": ");
  writeVector(j, check.com_target);
  j.raw(", \"q_posture\": ");
  writeVector(j, check.q_posture);
  j.raw(", \"force_reference\": ");
  writeVector(j, check.f_reference.head(6));
  j.raw(", \"kp\": ");
  j.num(kKp);
  j.raw(", \"kd\": ");
  j.num(kKd);
  j.raw(", \"weights\": {\"com\": ");
  j.num(kWeightCom);
  j.raw(", \"left_hand\": ");
  j.num(kWeightLeft);
  j.raw(", \"right_hand\": ");
  j.num(kWeightRight);
  j.raw(", \"posture\": ");
  j.num(kWeightPosture);
  j.raw(", \"forces\": ");
  j.num(kWeightForce);
  j.raw("}}, \"cases\": {");
  writeCases(j, main_cases, false);
  j.raw("}, \"breakdown\": {");
  writeCases(j, parts, false);
  j.raw("}}\n");
  return writeOut(j, out_path);
}
