// Per-step time by number of transitions under way, joint limits on and off, in C++ (the
// table of benchmarks/bench_transitions.py without the Python crossing; issue 21).
//
//   smoothstack_bench_transitions --urdf talos_reduced.urdf --srdf talos.srdf
//       [--seconds 30] [--out PATH] [--limits on|off|both|all] [--rate 500] [--worst N]
//
// --worst N prints the N slowest steps of each stack with their active-set changes.
//
// The run: TALOS (free flyer) at 500 Hz, damping 1e-3, a head task, both hands and a posture
// task, targets out of reach (the hands 0.8 m ahead, the head 0.4 m up), so that joints reach
// their limits. The first second is not timed (the tasks leave q0, the limits engage); the
// second has no request (the quiet steps, limits holding); then every 80 ms an operation is
// requested, cycling through removals, insertions,
// swaps and moves of the three frame tasks (0.3 s transitions). The stacks (limits on: the
// bounded evaluator; off: the affine one; with --limits all, the default, also limits on with
// the opt-in null_space_fade = 1) follow the same schedule, interleaved step by step.
// A step's time is Stack::step(dt, q): the robot update, the tasks, the evaluation.
#include <pinocchio/spatial/se3.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "bench_util.hpp"

#include "smoothstack/robot.hpp"
#include "smoothstack/stack.hpp"
#include "smoothstack/tasks/frame_task.hpp"
#include "smoothstack/tasks/posture_task.hpp"

using namespace bench;
using namespace smoothstack;

namespace {

constexpr double kDamping = 1e-3;
constexpr double kEvery = 0.08;  // s between two requests
constexpr double kSettle = 1.0;  // s first, not timed: the tasks leave q0 and limits engage
constexpr double kQuiet = 2.0;   // s without requests first: the quiet steps' sample
constexpr int kBins = 5;         // 0, 1, 2, 3, 4+ transitions under way

struct Reach {
  const char* name;
  const char* frame;
  Eigen::Vector3d offset;  // m, world, from the pose at q0
};

const std::vector<Reach>& reaches() {
  static const std::vector<Reach> r = {
      {"head", "head_2_link", {0.3, 0.0, 0.4}},
      {"right", "gripper_right_base_link", {0.8, -0.3, 0.4}},
      {"left", "gripper_left_base_link", {0.8, 0.3, 0.4}},
  };
  return r;
}

struct Run {
  std::shared_ptr<Robot> robot;
  std::vector<TaskPtr> frames;  // head, right, left
  TaskPtr posture;
  std::unique_ptr<Stack> stack;
  VectorXd q, next, last_qdot;
  double largest_change = 0.0;  // rad/s, the largest per-step |delta qdot| (inf norm)
  double largest_at = 0.0;      // s, when
  double largest_moving = 0.0;  // the same over the steps with transitions under way
  std::vector<double> times[kBins];
  std::vector<double> all;
  std::vector<long> changes;  // active-set changes of each step
};

void build(Run& run, const RobotDescription& description, bool limits, double fade) {
  run.robot = std::make_shared<Robot>(description);
  Robot& robot = *run.robot;
  robot.update(robot.q0());
  for (const Reach& r : reaches()) {
    pinocchio::SE3 target = robot.framePlacement(robot.frameId(r.frame));
    target.translation() += r.offset;
    run.frames.push_back(std::make_shared<FrameTask>(r.name, run.robot, r.frame, target,
                                                     PoseError::Log6, AxisMask(6, true), 2.0));
  }
  run.posture = std::make_shared<PostureTask>("posture", run.robot, std::nullopt, 1.0);
  StackOptions options;
  options.damping = kDamping;
  options.joint_limits = limits;
  options.null_space_fade = fade;
  options.duration = 0.3;
  run.stack = std::make_unique<Stack>(robot.nv(), options);
  for (const TaskPtr& t : run.frames) run.stack->push(t, 0.0);
  run.stack->push(run.posture, 0.0);
  run.q = robot.q0();
  run.next.resize(run.q.size());
}

// The k-th operation of the schedule (benchmarks/bench_transitions.py's request()).
void request(Run& run, long k) {
  Stack& stack = *run.stack;
  const std::vector<std::string> order = stack.order();
  std::vector<std::string> frames;
  std::vector<TaskPtr> absent;
  for (const TaskPtr& t : run.frames) {
    if (std::find(order.begin(), order.end(), t->name()) != order.end())
      frames.push_back(t->name());
    else
      absent.push_back(t);
  }
  const long n = static_cast<long>(order.size());
  const long kind = k % 4;
  if (kind == 0 && frames.size() > 1) {
    stack.remove(frames[static_cast<std::size_t>(k) % frames.size()]);
  } else if (kind == 1 && !absent.empty()) {
    stack.insert(absent.front(), static_cast<Index>(k % (n + 1)));
  } else if (kind == 2 && n > 1) {
    const long i = k % (n - 1);
    stack.swap(order[static_cast<std::size_t>(i)], order[static_cast<std::size_t>(i + 1)]);
  } else if (n > 1) {
    stack.move(order[static_cast<std::size_t>(k % n)], static_cast<Index>((k + 1) % n));
  } else if (!absent.empty()) {
    stack.push(absent.front());
  }
}

void step(Run& run, double dt, bool timed) {
  const std::size_t under_way = run.stack->transitions().size();  // not timed (it allocates)
  const auto t0 = Clock::now();
  const VectorXd& qdot = run.stack->step(dt, run.q);
  const auto t1 = Clock::now();
  // The transitions under way during the step: those it started with or that it began.
  const std::size_t n = std::max(under_way, run.stack->transitions().size());
  if (run.last_qdot.size() == qdot.size() && timed) {
    const double change = (qdot - run.last_qdot).lpNorm<Eigen::Infinity>();
    if (n > 0) run.largest_moving = std::max(run.largest_moving, change);
    if (change > run.largest_change) {
      run.largest_change = change;
      run.largest_at = run.stack->time();
    }
  }
  run.last_qdot = qdot;
  run.robot->integrateInto(run.q, qdot, dt, run.next);
  run.q.swap(run.next);
  if (!timed) return;
  const double us = std::chrono::duration<double, std::micro>(t1 - t0).count();
  run.times[std::min<std::size_t>(n, kBins - 1)].push_back(us);
  run.all.push_back(us);
  run.changes.push_back(static_cast<long>(run.stack->activeSetChanges()));
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 30.0, rate = 500.0;  // s, Hz
  int worst_steps = 0;
  std::string out_path, which = "all";
  RobotDescription description;
  description.free_flyer = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else if (a == "--out" && i + 1 < argc) {
      out_path = argv[++i];
    } else if (a == "--urdf" && i + 1 < argc) {
      description.urdf = argv[++i];
    } else if (a == "--srdf" && i + 1 < argc) {
      description.srdf = argv[++i];
    } else if (a == "--rate" && i + 1 < argc) {
      rate = std::atof(argv[++i]);
    } else if (a == "--worst" && i + 1 < argc) {
      worst_steps = std::atoi(argv[++i]);
    } else if (a == "--limits" && i + 1 < argc) {
      which = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: %s --urdf PATH --srdf PATH [--seconds S] [--out PATH] "
                   "[--limits on|off|both|all] [--rate HZ] [--worst N]\n",
                   argv[0]);
      return 2;
    }
  }
  if (description.urdf.empty() || !(seconds > 0.0) || !(rate > 0.0) || worst_steps < 0 ||
      (which != "on" && which != "off" && which != "both" && which != "all")) {
    std::fprintf(stderr,
                 "%s: --urdf is required, --seconds > 0, --rate > 0, --worst >= 0, "
                 "--limits on|off|both|all\n",
                 argv[0]);
    return 2;
  }
  struct Case {
    std::string name;
    bool limits;
    double fade;
  };
  std::vector<Case> cases;
  if (which != "off") cases.push_back({"limits_on", true, 0.0});
  if (which != "on") cases.push_back({"limits_off", false, 0.0});
  if (which == "all") cases.push_back({"limits_on_faded", true, kSuggestedNullSpaceFade});
  std::vector<Run> runs(cases.size());
  for (std::size_t c = 0; c < cases.size(); ++c)
    build(runs[c], description, cases[c].limits, cases[c].fade);

  const long steps = static_cast<long>(seconds * rate + 0.5);
  const long every = static_cast<long>(kEvery * rate + 0.5);
  const long quiet = static_cast<long>(kQuiet * rate + 0.5);
  const long settle = static_cast<long>(kSettle * rate + 0.5);
  for (long k = 0; k < steps; ++k) {
    for (Run& run : runs) {
      if (k > quiet && (k - quiet) % every == 0) request(run, (k - quiet) / every);
      step(run, 1.0 / rate, k >= settle);
    }
  }

  std::printf(
      "TALOS, head + hands + posture, %.0f Hz, damping %g, an operation every %.0f ms, "
      "%.0f s (the first %.0f s untimed, the next %.0f s quiet; C++)\n",
      rate, kDamping, kEvery * 1e3, seconds, kSettle, kQuiet - kSettle);
  std::printf("%-15s transitions | steps | median    max (us) | x quiet median\n", "");
  Json j;
  j.raw("{\"schema\": 1, \"seconds\": " + std::to_string(seconds) + ", \"cases\": {");
  for (std::size_t c = 0; c < runs.size(); ++c) {
    Run& run = runs[c];
    const Stats quiet = stats(run.times[0]);
    if (c) j.raw(", ");
    j.str(cases[c].name);
    j.raw(": {");
    for (int b = 0; b < kBins; ++b) {
      const Stats s = stats(run.times[b]);
      if (b) j.raw(", ");
      j.raw("\"" + std::to_string(b) + "\": {\"steps\": " + std::to_string(s.n));
      if (s.n) {
        const double worst = *std::max_element(run.times[b].begin(), run.times[b].end());
        j.raw(", \"median_us\": " + std::to_string(s.median) +
              ", \"max_us\": " + std::to_string(worst));
        std::printf("%-15s %10d%s | %5zu | %7.1f %8.1f | %5.2fx\n", cases[c].name.c_str(), b,
                    b == kBins - 1 ? "+" : " ", s.n, s.median, worst,
                    quiet.n ? s.median / quiet.median : 0.0);
      }
      j.raw("}");
    }
    const Stats a = stats(run.all);
    const double worst = *std::max_element(run.all.begin(), run.all.end());
    j.raw(", \"all\": {\"steps\": " + std::to_string(a.n) +
          ", \"median_us\": " + std::to_string(a.median) +
          ", \"p99_us\": " + std::to_string(a.p99) + ", \"max_us\": " + std::to_string(worst) +
          "}, \"largest_change\": " + std::to_string(run.largest_change) +
          ", \"largest_change_in_transitions\": " + std::to_string(run.largest_moving) + "}");
    std::printf(
        "%-15s whole run: median %.1f, p99 %.1f, worst %.1f us (%.1fx the quiet median); "
        "largest per-step change of qdot %.3f rad/s (t = %.3f s), %.3f with transitions "
        "under way\n",
        cases[c].name.c_str(), a.median, a.p99, worst, quiet.n ? worst / quiet.median : 0.0,
        run.largest_change, run.largest_at, run.largest_moving);
  }
  j.raw("}}");
  // The slowest steps and their active-set changes: a slow step with none is the machine's.
  for (std::size_t c = 0; c < runs.size() && worst_steps > 0; ++c) {
    std::vector<std::size_t> idx(runs[c].all.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::sort(idx.begin(), idx.end(),
              [&](std::size_t a, std::size_t b) { return runs[c].all[a] > runs[c].all[b]; });
    for (std::size_t i = 0; i < static_cast<std::size_t>(worst_steps) && i < idx.size(); ++i)
      std::printf("%s slowest: timed step %zu, %.0f us, %ld active-set changes\n",
                  cases[c].name.c_str(), idx[i], runs[c].all[idx[i]], runs[c].changes[idx[i]]);
  }
  if (!out_path.empty()) {
    std::ofstream f(out_path);
    f << j.s << "\n";
  }
  return 0;
}
