#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/variant.h>
#include <nanobind/stl/vector.h>

#include <cctype>
#include <cmath>
#include <initializer_list>
#include <string>
#include <utility>
#include <variant>

#include "arguments.hpp"
#include "bindings.hpp"
#include "smoothstack/control_cycle.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/robot.hpp"
#include "smoothstack/stack.hpp"

using namespace nb::literals;

namespace {
using namespace smoothstack;

// A setting given as its enum or by name: an unknown name raises InvalidInputError (from the
// C++ parser), another type InvalidInputError too (not nanobind's TypeError).
using Setting = arg::Object<arg::NameTag>;
template <class E, class Parse>
E parse(Setting v, const char* what, Parse fromString) {
  E out;
  if (nb::try_cast<E>(v.h, out, false)) return out;
  return fromString(arg::name(v, what));
}

// A task of the package (C++, or Python through smoothstack.tasks.Task), else InvalidInput.
TaskPtr taskArgument(nb::handle h) {
  TaskPtr task;
  if (!nb::try_cast<TaskPtr>(h, task, false) || !task) {
    throw InvalidInput(std::string(nb::type_name(h.type()).c_str()) +
                       " is not a task: use smoothstack.LinearTask, a task of "
                       "smoothstack.tasks, or subclass smoothstack.tasks.Task");
  }
  return task;
}

template <class T>
auto released(T (Stack::*getter)() const) {
  return [getter](const Stack& s) {
    nb::gil_scoped_release r;
    return (s.*getter)();
  };
}
}  // namespace

// s of a profile: any finite number (clamped to [0, 1]); NaN and Inf are refused.
static double finiteTime(arg::Real s) {
  const double x = arg::real(s, "s");
  if (!std::isfinite(x)) throw InvalidInput("s must be finite, got " + std::to_string(x));
  return x;
}

void init_stack(nb::module_& m) {
  using Release = nb::call_guard<nb::gil_scoped_release>;

  bindEnum<Profile>(m, "Profile", "Time profile alpha(s) of a transition, s in [0, 1].",
                    {{Profile::Linear, "alpha = s (C0)."},
                     {Profile::Smoothstep, "alpha = 3s^2 - 2s^3 (C1: alpha' = 0 at both ends)."},
                     {Profile::Quintic, "alpha = 10s^3 - 15s^4 + 6s^5 (C2)."}});
  bindEnum<Mode>(m, "Mode", "How the stack applies its operations.",
                 {{Mode::Smooth, "Continuous transitions (the paper's method)."},
                  {Mode::Classic, "Every operation at once: the discontinuous reference."}});
  bindEnum<Strategy>(
      m, "Strategy", "How a change of order is decomposed.",
      {{Strategy::Sequential, "Adjacent swaps and bottom (de)activations (Section IV)."},
       {Strategy::Direct,
        "One blend between the old and new stacks' laws (disturbs the levels "
        "in between during the blend)."}});
  bindEnum<Method>(m, "Method", "How two orders are blended.",
                   {{Method::Blend, "Interpolate the control laws of both orders (eq. 18)."},
                    {Method::Activation, "One weighted minimisation (eq. 15/16, a baseline)."}});
  bindEnum<EntryState>(m, "EntryState", "How a level of the stack is computed (ActiveEntry.state).",
                       {{EntryState::Active, "Fully in the stack (weight 1)."},
                        {EntryState::Activating, "Entering at the bottom (eq. 19)."},
                        {EntryState::Deactivating, "Leaving at the bottom."},
                        {EntryState::Swapping, "Exchanging priority with a neighbour (eq. 18)."},
                        {EntryState::Direct, "Part of a direct blend of two stacks."}});
  bindEnum<TransitionKind>(m, "TransitionKind", "An elementary transition (TransitionInfo.kind).",
                           {{TransitionKind::Activation, "A task entering at the bottom."},
                            {TransitionKind::Deactivation, "A task leaving at the bottom."},
                            {TransitionKind::Swap, "Two adjacent levels exchanging priority."},
                            {TransitionKind::Direct, "A blend between two whole stacks."}});
  bindEnum<Operation>(m, "Operation",
                      "A request to the stack (the 'other' of a 'requested' event).",
                      {{Operation::Push, "Stack.push."},
                       {Operation::Insert, "Stack.insert."},
                       {Operation::Remove, "Stack.remove."},
                       {Operation::Swap, "Stack.swap."},
                       {Operation::Move, "Stack.move."},
                       {Operation::Clear, "Stack.clear."},
                       {Operation::Replace, "Stack.replace."}});
  bindEnum<EventKind>(
      m, "EventKind", "What an Event records.",
      {{EventKind::Requested, "A request applied at a step ('other': the operation)."},
       {EventKind::ActivationStarted, "An activation began."},
       {EventKind::ActivationFinished, "An activation ended."},
       {EventKind::DeactivationStarted, "A deactivation began."},
       {EventKind::DeactivationFinished, "A deactivation ended (the task left)."},
       {EventKind::SwapStarted, "A swap began."},
       {EventKind::SwapFinished, "A swap ended."},
       {EventKind::SwapSkipped, "Compatible tasks swapped at once (Section IV-C)."},
       {EventKind::DirectStarted, "A direct blend began."},
       {EventKind::DirectFinished, "A direct blend ended."},
       {EventKind::Cancelled, "A reversed transition came back to its start."},
       {EventKind::Reversed, "A transition started running backwards (undoing itself)."},
       {EventKind::Dropped, "A failing task left at once (no continuous law to leave by)."}});

  nb::class_<StackOptions>(m, "StackOptions",
                           "The settings of a Stack and their defaults: the one definition of "
                           "the library's defaults (Python's Stack and the scenario files read "
                           "them from here).")
      .def(nb::init<>(), "The default settings.")
      .def_ro("duration", &StackOptions::duration, "Default transition duration [s].")
      .def_ro("profile", &StackOptions::profile, "Time profile of the transitions.")
      .def_ro("mode", &StackOptions::mode, "Smooth or classic.")
      .def_ro("strategy", &StackOptions::strategy, "Sequential or direct.")
      .def_ro("method", &StackOptions::method, "Blend (eq. 18) or activation (eq. 15/16).")
      .def_ro("damping", &StackOptions::damping,
              "delta of eq. 7-8 for tasks without their own [units of J^2].")
      .def_ro("rank_threshold", &StackOptions::rank_threshold,
              "Relative singular-value threshold of the solver (see HierarchicalSolver).")
      .def_ro("null_space_fade", &StackOptions::null_space_fade,
              "K of the fading null space of the damped levels (0: off; see "
              "HierarchicalSolver).")
      .def_ro("skip_compatible", &StackOptions::skip_compatible,
              "Whether compatible tasks are swapped at once (Section IV-C).")
      .def_ro("compatibility_tolerance", &StackOptions::compatibility_tolerance,
              "||qdot[i|j] - qdot[j|i]||_inf under which a swap is skipped [rad/s or m/s].")
      .def_ro("max_events", &StackOptions::max_events,
              "Bound of the event log (0: unbounded); past it the oldest half goes.")
      .def_ro("joint_limits", &StackOptions::joint_limits,
              "Whether step(dt, q) enforces the joint limits of the tasks' robot (bounds on "
              "qdot at level 0, above every task).")
      .def_ro("limit_margin", &StackOptions::limit_margin,
              "Distance kept from the position limits [rad or m].")
      .def_ro("limit_gain", &StackOptions::limit_gain,
              "Fraction of the distance to a position limit one step may cover, in (0, 1].")
      .def_ro("limit_acceleration", &StackOptions::limit_acceleration,
              "Braking deceleration towards a position limit [rad/s^2 or m/s^2]; inf: none.");

  nb::class_<Event>(m, "Event", "Something that happened in the stack.")
      .def_ro("time", &Event::time, "Stack time of the event [s].")
      .def_ro("kind", &Event::kind, "What happened (an EventKind).")
      .def_ro("task", &Event::task, "The task concerned ('' for a clear or a direct blend).")
      .def_ro("other", &Event::other,
              "The other task of a swap, or the operation of a request ('' otherwise).")
      .def_ro("level", &Event::level, "The level concerned (-1: none).")
      .def_ro("duration", &Event::duration,
              "The transition's duration, or the time it took when it ends [s].")
      .def(
          "__repr__",
          [](const Event& e) {
            return "Event(time=" + std::to_string(e.time) + ", kind='" + toString(e.kind) +
                   "', task='" + e.task + "', other='" + e.other +
                   "', level=" + std::to_string(e.level) + ")";
          },
          "Event(time=..., kind='...', task='...', other='...', level=...).");
  nb::class_<ActiveEntry>(m, "ActiveEntry", "One level of the stack as computed at the last step.")
      .def_ro("name", &ActiveEntry::name, "The task's name.")
      .def_ro("level", &ActiveEntry::level, "Its level (0: highest priority).")
      .def_ro("state", &ActiveEntry::state, "How it is computed (an EntryState).")
      .def_ro("weight", &ActiveEntry::weight,
              "Weight of the level's contribution at the last step, in [0, 1] (alpha of eq. 19 "
              "while activating, 1 - alpha while deactivating, 1 otherwise).")
      .def(
          "__repr__",
          [](const ActiveEntry& e) {
            return "ActiveEntry('" + e.name + "', level=" + std::to_string(e.level) + ", state='" +
                   toString(e.state) + "', weight=" + std::to_string(e.weight) + ")";
          },
          "ActiveEntry('name', level=..., state='...', weight=...).");
  nb::class_<TransitionInfo>(m, "TransitionInfo", "A transition under way.")
      .def_ro("kind", &TransitionInfo::kind, "Its kind (a TransitionKind).")
      .def_ro("tasks", &TransitionInfo::tasks,
              "The tasks it moves (a swap: the upper one at the start first).")
      .def_ro("level", &TransitionInfo::level, "The (upper) level it concerns.")
      .def_ro("alpha", &TransitionInfo::alpha,
              "profile(progress) as used by the last step, in [0, 1].")
      .def_ro("progress", &TransitionInfo::progress,
              "Normalised time s in [0, 1] as used by the last step.")
      .def_ro("start_time", &TransitionInfo::start_time, "Stack time it started at [s].")
      .def_ro("duration", &TransitionInfo::duration, "Its duration [s].")
      .def_ro("reversed", &TransitionInfo::reversed, "Whether it runs backwards (undoing itself).")
      .def(
          "__repr__",
          [](const TransitionInfo& t) {
            std::string names;
            for (const auto& n : t.tasks) names += (names.empty() ? "'" : ", '") + n + "'";
            return std::string("TransitionInfo(kind='") + toString(t.kind) + "', tasks=[" + names +
                   "], alpha=" + std::to_string(t.alpha) + ")";
          },
          "TransitionInfo(kind='...', tasks=[...], alpha=...).");

  nb::class_<BlendLevelInfo>(m, "BlendLevel",
                             "One level of a law of the blend: its tasks' rows, each scaled, "
                             "solved as one level.")
      .def_ro("tasks", &BlendLevelInfo::tasks,
              "Its task names: one, or two (an activation-method pair level).")
      .def_ro("scales", &BlendLevelInfo::scales,
              "The factor of each task's rows (J and ref), as the tasks.")
      .def_ro("damping", &BlendLevelInfo::damping, "The level's damping (delta of eq. 7-8).")
      .def(
          "__repr__",
          [](const BlendLevelInfo& l) {
            std::string out = "BlendLevel(";
            for (std::size_t i = 0; i < l.tasks.size(); ++i) {
              out += (i ? ", '" : "'") + l.tasks[i] + "'";
              if (l.scales[i] != 1.0) out += " x " + std::to_string(l.scales[i]);
            }
            return out + ")";
          },
          "BlendLevel('task' [x scale], ...).");
  nb::class_<BlendLaw>(m, "BlendLaw", "A strict law of a step's blend and its weight.")
      .def_ro("weight", &BlendLaw::weight, "Its weight in the blend, in (0, 1].")
      .def_ro("levels", &BlendLaw::levels, "Its levels (list of BlendLevel), level 0 first.")
      .def(
          "__repr__",
          [](const BlendLaw& l) {
            std::string out = "BlendLaw(weight=" + std::to_string(l.weight) + ", [";
            for (std::size_t i = 0; i < l.levels.size(); ++i) {
              out += i ? ", " : "";
              for (std::size_t k = 0; k < l.levels[i].tasks.size(); ++k) {
                out += (k ? "+" : "") + l.levels[i].tasks[k];
              }
            }
            return out + "])";
          },
          "BlendLaw(weight=..., [levels]).");

  const StackOptions defaults;
  nb::class_<Stack>(
      m, "Stack", nb::is_weak_referenceable(),
      "A strict priority order of tasks that can change while the robot moves.\n\n"
      "Level 0 has the highest priority. Operations are smooth in mode='smooth': an insertion "
      "is an activation at the bottom (eq. 19, the contribution weighted by alpha(t)) followed "
      "by swaps upward; a removal swaps the task downward then deactivates it; a swap of "
      "adjacent levels blends the control laws of both orders (eq. 18). Swaps of compatible "
      "tasks (||qdot[i|j] - qdot[j|i]||_inf <= compatibility_tolerance) are done at once; with "
      "damping the undamped laws are compared (docs/architecture.md, \"Compatible swaps and "
      "damping\").\n\n"
      "Requests may come from any thread; they are checked at once (an error leaves the stack "
      "untouched) and applied at the start of the next step(). With bounds (the robot's "
      "limits, or set_bounds), each law a transition blends (eq. 18/19) is solved under them "
      "with its own active set, and the blend of these feasible laws stays inside the box.\n\n"
      "The defaults are those of StackOptions (smoothstack.stack.DEFAULTS). The enum settings "
      "may be given as their enum (Mode...) or by name; the properties mode, profile, strategy "
      "and method return the enum, a string enum equal to its name (stack.mode == 'smooth').")
      .def(
          "__init__",
          [](Stack* self, arg::Int nv, arg::Real duration, Setting profile, Setting mode,
             arg::Real damping, Setting strategy, Setting method, arg::Flag skip_compatible,
             arg::Real compatibility_tolerance, arg::Real rank_threshold, arg::Int max_events,
             arg::Flag joint_limits, arg::Real limit_margin, arg::Real limit_gain,
             arg::Real limit_acceleration, arg::Real null_space_fade) {
            StackOptions o;
            o.duration = arg::real(duration, "duration");
            o.profile = parse<Profile>(profile, "profile", profileFromString);
            o.mode = parse<Mode>(mode, "mode", modeFromString);
            o.damping = arg::real(damping, "damping");
            o.strategy = parse<Strategy>(strategy, "strategy", strategyFromString);
            o.method = parse<Method>(method, "method", methodFromString);
            o.skip_compatible = arg::flag(skip_compatible, "skip_compatible");
            o.compatibility_tolerance =
                arg::real(compatibility_tolerance, "compatibility_tolerance");
            o.rank_threshold = arg::real(rank_threshold, "rank_threshold");
            o.max_events = static_cast<std::size_t>(arg::atLeast(max_events.h, "max_events", 0));
            o.joint_limits = arg::flag(joint_limits, "joint_limits");
            o.limit_margin = arg::real(limit_margin, "limit_margin");
            o.limit_gain = arg::real(limit_gain, "limit_gain");
            o.limit_acceleration = arg::real(limit_acceleration, "limit_acceleration");
            o.null_space_fade = arg::real(null_space_fade, "null_space_fade");
            new (self) Stack(arg::integer(nv, "nv"), o);
          },
          "nv"_a, "duration"_a = defaults.duration, "profile"_a = defaults.profile,
          "mode"_a = defaults.mode, "damping"_a = defaults.damping,
          "strategy"_a = defaults.strategy, "method"_a = defaults.method,
          "skip_compatible"_a = defaults.skip_compatible,
          "compatibility_tolerance"_a = defaults.compatibility_tolerance,
          "rank_threshold"_a = defaults.rank_threshold, "max_events"_a = defaults.max_events,
          "joint_limits"_a = defaults.joint_limits, "limit_margin"_a = defaults.limit_margin,
          "limit_gain"_a = defaults.limit_gain,
          "limit_acceleration"_a = defaults.limit_acceleration,
          "null_space_fade"_a = defaults.null_space_fade,
          "A stack for nv velocity variables.\n\n"
          "Args:\n"
          "    nv: Number of velocity variables (tangent space of the configuration).\n"
          "    duration: Default transition duration [s] (>= 0; 0 is instantaneous).\n"
          "    profile: alpha profile: 'linear', 'smoothstep' (C1) or 'quintic' (C2).\n"
          "    mode: 'smooth' (the paper's method) or 'classic' (instant, discontinuous).\n"
          "    damping: delta >= 0 of eq. 7-8 for tasks without their own [units of J^2].\n"
          "    strategy: 'sequential' (adjacent swaps, levels in between undisturbed) or "
          "'direct' (one blend between the old and new stacks: faster, but the levels in "
          "between are disturbed during it).\n"
          "    method: 'blend' (eq. 18) or 'activation' (the eq. 15/16 baseline).\n"
          "    skip_compatible: Swap compatible tasks at once (logged as swap_skipped).\n"
          "    compatibility_tolerance: Threshold of that test [rad/s or m/s, as qdot].\n"
          "    rank_threshold: See HierarchicalSolver.\n"
          "    max_events: Bound of the event log (0: unbounded); past it the oldest half goes.\n"
          "    joint_limits: Enforce the joint limits of the tasks' robot (at q, or at the "
          "robot's last update for step(dt)): bounds on qdot at level 0, strict, above every "
          "task (see Robot.velocity_bounds). A joint already past a limit is brought back at "
          "bounded speed; the free flyer is never bounded.\n"
          "    limit_margin: Distance kept from the position limits [rad or m], >= 0.\n"
          "    limit_gain: Fraction of the distance to a position limit one step may cover, in "
          "(0, 1]: the bound gain * (q_max - q) / dt.\n"
          "    limit_acceleration: Braking deceleration [rad/s^2 or m/s^2], > 0: the bound "
          "sqrt(2 a (q_max - q)) lets a joint stop before its limit (inf: none).\n"
          "    null_space_fade: K >= 0 of the fading null space of the damped levels (0: off, "
          "the default; see HierarchicalSolver). Refused (at push) for tasks with inequality "
          "rows.\n\n"
          "Raises:\n    InvalidInputError: a value of the wrong type, negative or not finite, "
          "an unknown name.")
      // Every call that takes the stack's locks releases the GIL once its arguments are read:
      // the step may call back a task written in Python (which takes the GIL) while holding
      // its state lock, so a thread must never wait for a stack lock while holding the GIL.
      .def(
          "push",
          [](Stack& s, arg::TaskObject task, arg::OptionalReal duration) {
            auto t = taskArgument(task.h);
            const auto d = arg::optionalReal(duration, "duration");
            nb::gil_scoped_release r;
            s.push(std::move(t), d);
          },
          "task"_a, "duration"_a = nb::none(),
          "Adds task at the lowest priority (activation at the bottom, eq. 19), over duration "
          "[s] (None: the stack's default).\n\n"
          "Raises:\n    InvalidInputError: a bad duration, not a task, or a task of another nv.\n"
          "    DuplicateTaskError: a task of that name is in the stack.")
      .def(
          "insert",
          [](Stack& s, arg::TaskObject task, arg::Int level, arg::OptionalReal duration) {
            auto t = taskArgument(task.h);
            const Index l = arg::integer(level, "level");
            const auto d = arg::optionalReal(duration, "duration");
            nb::gil_scoped_release r;
            s.insert(std::move(t), l, d);
          },
          "task"_a, "level"_a, "duration"_a = nb::none(),
          "Adds task at level (0: highest): activation at the bottom, then swaps upward.\n\n"
          "Raises:\n    InvalidInputError: a bad level, duration or task.\n"
          "    DuplicateTaskError: a task of that name is in the stack.")
      .def(
          "remove",
          [](Stack& s, arg::Name name, arg::OptionalReal duration) {
            const std::string n = arg::name(name, "name");
            const auto d = arg::optionalReal(duration, "duration");
            nb::gil_scoped_release r;
            s.remove(n, d);
          },
          "name"_a, "duration"_a = nb::none(),
          "Removes a task: swaps downward, then deactivation at the bottom.\n\n"
          "Raises:\n    UnknownTaskError: no such task in the requested order.\n"
          "    InvalidInputError: a bad name or duration.")
      .def(
          "swap",
          [](Stack& s, arg::Name a, arg::Name b, arg::OptionalReal duration) {
            const std::string na = arg::name(a, "a"), nb_ = arg::name(b, "b");
            const auto d = arg::optionalReal(duration, "duration");
            nb::gil_scoped_release r;
            s.swap(na, nb_, d);
          },
          "a"_a, "b"_a, "duration"_a = nb::none(),
          "Exchanges the priorities of two tasks (successive adjacent swaps).\n\n"
          "Raises:\n    UnknownTaskError: a or b not in the requested order.\n"
          "    InvalidInputError: a == b, or a bad name or duration.")
      .def(
          "move",
          [](Stack& s, arg::Name name, arg::Int level, arg::OptionalReal duration) {
            const std::string n = arg::name(name, "name");
            const Index l = arg::integer(level, "level");
            const auto d = arg::optionalReal(duration, "duration");
            nb::gil_scoped_release r;
            s.move(n, l, d);
          },
          "name"_a, "level"_a, "duration"_a = nb::none(),
          "Moves a task to level (successive adjacent swaps).\n\n"
          "Raises:\n    UnknownTaskError: no such task.\n"
          "    InvalidInputError: a bad name, level or duration.")
      .def(
          "clear",
          [](Stack& s, arg::OptionalReal duration) {
            const auto d = arg::optionalReal(duration, "duration");
            nb::gil_scoped_release r;
            s.clear(d);
          },
          "duration"_a = nb::none(),
          "Removes every task.\n\nRaises:\n    InvalidInputError: a bad duration.")
      .def(
          "replace",
          [](Stack& s, arg::Name name, arg::TaskObject task, arg::OptionalReal duration) {
            const std::string n = arg::name(name, "name");
            auto t = taskArgument(task.h);
            const auto d = arg::optionalReal(duration, "duration");
            nb::gil_scoped_release r;
            s.replace(n, std::move(t), d);
          },
          "name"_a, "task"_a, "duration"_a = nb::none(),
          "Puts task at the level of the task name, which leaves.\n\n"
          "One blend of the stack with name and the stack with task at that level, "
          "(1 - alpha) x[..., name, ...] + alpha x[..., task, ...]: the levels above are the "
          "same in both, so they are undisturbed. At the torque level, this is how a rigid "
          "contact becomes a free frame (its force going continuously to zero) and back. The "
          "blend starts when no other transition runs, and requests made meanwhile wait for "
          "it; replacing back while it runs reverses it.\n\n"
          "Args:\n    name: The task that leaves.\n"
          "    task: The task that takes its level (a name not in the stack).\n"
          "    duration: Of the blend [s]; None uses the stack's default.\n\n"
          "Raises:\n    UnknownTaskError: no task name in the requested order.\n"
          "    DuplicateTaskError: a task named like task is in the stack.\n"
          "    InvalidInputError: a bad duration or task.")
      .def(
          "step",
          [](Stack& s, arg::Real dt, arg::OptionalArray q) {
            const double h = arg::real(dt, "dt");
            VectorXd qdot;  // copied while the GIL is released, as the step returns
            if (q.h.is_none()) {
              nb::gil_scoped_release r;
              qdot = s.step(h);
            } else {
              const arg::VectorArray a = arg::vectorView(q.h, "q");
              nb::gil_scoped_release r;
              qdot = s.step(h, arg::map(a));
            }
            return arg::newVector(qdot);
          },
          "dt"_a, "q"_a = nb::none(),
          "Returns qdot (nv,) at the stack's current time, then advances its clock by dt.\n\n"
          "Requests made since the last step are applied (and logged) at the current time; a "
          "transition started now contributes with alpha = 0 at this step, alpha advancing by "
          "dt / duration (through the profile) at each following step.\n\n"
          "Args:\n    dt: Control period [s], finite and >= 0.\n"
          "    q: Configuration (nq,) at which the robot tasks are evaluated: every robot of "
          "the stack's tasks is updated once, then each task once, then the cascade -- the "
          "whole control cycle in one C++ call, with the GIL released (a task written in "
          "Python takes it back for its own evaluation). Without q, robot tasks are evaluated "
          "at their robot's last update.\n\n"
          "Raises:\n    InvalidInputError: bad dt or q, or a task's J/ref of the wrong shape or "
          "not finite; the stack, its clock and its transitions are unchanged.")
      .def(
          "step_integrate",
          [](Stack& s, arg::Real dt, arg::Array q, arg::RobotObject robot, nb::handle out) {
            const double h = arg::real(dt, "dt");
            const arg::VectorArray a = arg::vectorView(q.h, "q");
            const Robot& model = arg::instance<Robot>(robot.h, "robot must be a smoothstack.Robot");
            const Eigen::Map<const VectorXd> qv = arg::map(a);
            if (out.is_none()) {
              VectorXd q_next(model.nq()), qdot;
              {
                nb::gil_scoped_release r;
                qdot = stepIntegrate(s, model, h, qv, q_next);
              }
              return nb::make_tuple(arg::newVector(qdot), arg::newVector(q_next));
            }
            // out = (qdot, q_next): the caller's arrays, written in place (no new array: the
            // allocation-free form of a Python control loop). q_next may be q itself.
            using Out = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
            Out qdot_out, q_out;
            const bool pair = nb::isinstance<nb::tuple>(out) && nb::len(out) == 2;
            if (!pair || !nb::try_cast(out[0], qdot_out, false) ||
                !nb::try_cast(out[1], q_out, false)) {
              throw InvalidInput(
                  "out must be a tuple (qdot, q_next) of two writable, C-contiguous float64 "
                  "numpy arrays of shapes (nv,) and (nq,)");
            }
            if (static_cast<Index>(qdot_out.shape(0)) != s.nv() ||
                static_cast<Index>(q_out.shape(0)) != model.nq()) {
              throw InvalidInput("out must have shapes (" + std::to_string(s.nv()) + ",) and (" +
                                 std::to_string(model.nq()) + ",), got (" +
                                 std::to_string(qdot_out.shape(0)) + ",) and (" +
                                 std::to_string(q_out.shape(0)) + ",)");
            }
            if (qdot_out.data() == q_out.data() || qdot_out.data() == a.data()) {
              throw InvalidInput("out's qdot must be an array of its own (not q or q_next)");
            }
            {
              nb::gil_scoped_release r;
              // q_next may be q itself: Robot::integrateInto handles the aliasing.
              Eigen::Map<VectorXd> q_next(q_out.data(), model.nq());
              Eigen::Map<VectorXd>(qdot_out.data(), s.nv()) =
                  stepIntegrate(s, model, h, qv, q_next);
            }
            return nb::borrow<nb::tuple>(out);
          },
          nb::sig("def step_integrate(self, dt: float, q: ArrayLike, robot: Robot, "
                  "out: tuple[NDArray[numpy.float64], NDArray[numpy.float64]] | None = None) "
                  "-> tuple[NDArray[numpy.float64], NDArray[numpy.float64]]"),
          "dt"_a, "q"_a, "robot"_a, "out"_a = nb::none(),
          "One control cycle in one C++ call: step(dt, q), then the next configuration.\n\n"
          "The same as qdot = stack.step(dt, q); q_next = robot.integrate(q, qdot, dt) "
          "(q_next = q (+) qdot dt), with one crossing into C++ instead of two: what a Python "
          "control loop runs, qdot, q = stack.step_integrate(dt, q, robot).\n\n"
          "Args:\n    dt: Control period [s], finite and >= 0.\n"
          "    q: Configuration (nq,) of robot at which the tasks are evaluated.\n"
          "    robot: The robot whose configuration is integrated (its nv is the stack's).\n"
          "    out: None (new arrays are returned), or a tuple (qdot, q_next) of float64 arrays\n"
          "        (nv,) and (nq,) that are written and returned: a loop that allocates nothing,\n"
          "        e.g. stack.step_integrate(dt, q, robot, out=(qdot, q)) updates q in place.\n\n"
          "Returns:\n    (qdot, q_next): qdot (nv,) [rad/s, m/s] and the configuration (nq,) "
          "after dt (out itself when given).\n\n"
          "Raises:\n    InvalidInputError: bad dt, q or out, a robot of another nv, or a task's "
          "J/ref of the wrong shape or not finite; the stack, its clock, the robots and out are "
          "unchanged.")
      .def(
          "set_bounds",
          [](Stack& s, arg::Array lower, arg::Array upper) {
            const VectorXd lo = arg::vector(lower, "lower"), hi = arg::vector(upper, "upper");
            nb::gil_scoped_release r;
            s.setBounds(lo, hi);
          },
          "lower"_a, "upper"_a,
          "Bounds lower <= qdot <= upper from the next step on, above every task.\n\n"
          "For a stack without a robot, or bounds of one's own (e.g. a velocity budget); with a "
          "robot and joint_limits, they are intersected with its limits (a joint where the two "
          "do not overlap keeps the robot's).\n\n"
          "Args:\n    lower: (nv,) [rad/s or m/s]; -inf for none.\n"
          "    upper: (nv,); inf for none.\n\n"
          "Raises:\n    InvalidInputError: a wrong size, NaN, or lower > upper; nothing "
          "changes.")
      .def("clear_bounds", &Stack::clearBounds, Release(),
           "Removes the bounds of set_bounds at the next step (the robot's limits stay).")
      .def_prop_ro(
          "bounds",
          [](const Stack& s) -> nb::object {
            VectorXd lo, hi;
            bool bounded;
            {
              nb::gil_scoped_release r;
              bounded = s.bounds(&lo, &hi);
            }
            if (!bounded) return nb::none();
            return nb::make_tuple(lo, hi);
          },
          "(lower, upper) used by the last step, or None if it was not bounded.")
      .def_prop_ro("saturation", released(&Stack::saturation),
                   "The joints held at a bound by the last step (list of Saturation: joint, "
                   "side, value, level -- the first level whose objective the bound holds "
                   "back, len(levels) for the minimum-norm level -- and multiplier >= 0; "
                   "during a blend, those held by the first alternative of each transition "
                   "and the levels below).")
      .def_prop_ro("active_set_changes", released(&Stack::activeSetChanges),
                   "Bounds added or released by the last step's active sets, summed over the "
                   "levels it solved under the bounds.")
      .def_prop_ro("order", released(&Stack::order),
                   "The requested priority order (names, level 0 first).")
      .def_prop_ro("busy", released(&Stack::busy),
                   "Whether requests are pending or transitions are under way.")
      .def_prop_ro("time", released(&Stack::time),
                   "The stack's clock [s] (the sum of the dt of every step).")
      .def_prop_ro("active", released(&Stack::active),
                   "The stack as computed at the last step (list of ActiveEntry: name, level, "
                   "state, weight).")
      .def_prop_ro("transitions", released(&Stack::transitions),
                   "The transitions under way (list of TransitionInfo: kind, tasks, alpha...).")
      .def_prop_ro("events", released(&Stack::events),
                   "What happened and when (list of Event: time, kind, task, other...).")
      .def("clear_events", &Stack::clearEvents, Release(),
           "Forgets the event log (it grows with every operation).")
      .def_prop_ro("diagnostics", released(&Stack::diagnostics),
                   "Per level of the last step (list of LevelDiagnostics: rank, residual, "
                   "nullspace_dim).")
      .def_prop_ro("qdot", released(&Stack::qdot), "The last step's output (nv,) [rad/s, m/s].")
      .def("blend", released(&Stack::blend),
           "The strict laws the last step blended (list of BlendLaw), weights summing to 1.\n\n"
           "Unbounded, qdot = sum(law.weight * law's strict hierarchy); bounded, each law is "
           "solved under the bounds. A swap gives its two orders (eq. 18), a level being "
           "(de)activated the stacks with and without it (eq. 19 and its extension), a "
           "direct blend its two stacks; a law is one combination of them. Laws of weight 0 "
           "are left out; empty before the first step.")
      .def_prop_ro("nv", &Stack::nv, "Number of velocity variables.")
      .def(
          "task",
          [](const Stack& s, arg::Name name) {
            const std::string n = arg::name(name, "name");
            nb::gil_scoped_release r;
            return s.task(n);
          },
          "name"_a,
          "The task object named name (as given to push/insert), requested or still in the "
          "stack.\n\n"
          "Raises:\n    UnknownTaskError: no such task.")
      .def("task_names", &Stack::taskNames, Release(),
           "Names of the tasks the next step may read: requested, or still in the stack.")
      // These take the stack's locks too: they read it with the GIL released, then build the
      // Python objects.
      .def_prop_ro(
          "tasks",
          [](const Stack& s) {
            std::vector<std::pair<std::string, TaskPtr>> items;
            {
              nb::gil_scoped_release r;
              for (const std::string& n : s.taskNames()) {
                // A task may leave between the two reads (another thread steps): left out.
                try {
                  items.emplace_back(n, s.task(n));
                } catch (const UnknownTask&) {
                }
              }
            }
            nb::dict out;
            for (const auto& [n, t] : items) out[n.c_str()] = t;
            return out;
          },
          "Tasks requested or still in the stack, by name (a dict; a task that leaves while "
          "another thread steps may be left out).")
      .def(
          "__len__", [](const Stack& s) { return released(&Stack::order)(s).size(); },
          "Number of tasks in the requested order.")
      .def(
          "__iter__", [](const Stack& s) { return nb::iter(nb::cast(released(&Stack::order)(s))); },
          "The names of the requested order, level 0 first.")
      .def(
          "__repr__",
          [](const Stack& s) {
            std::vector<std::string> order;
            bool busy;
            {
              nb::gil_scoped_release r;
              order = s.order();
              busy = s.busy();
            }
            std::string names;
            for (const auto& n : order) names += (names.empty() ? "'" : ", '") + n + "'";
            return "Stack(nv=" + std::to_string(s.nv()) + ", order=[" + names + "], mode='" +
                   toString(s.options().mode) + "', busy=" + (busy ? "True" : "False") + ")";
          },
          "Stack(nv=..., order=[...], mode='...', busy=...).")
      .def_prop_ro(
          "options", [](const Stack& s) { return s.options(); }, "The stack's settings (a copy).")
      .def_prop_ro(
          "duration", [](const Stack& s) { return s.options().duration; },
          "Default transition duration [s].")
      .def_prop_ro(
          "damping", [](const Stack& s) { return s.options().damping; },
          "Damping delta of the tasks without their own [units of J^2].")
      .def_prop_ro(
          "profile", [](const Stack& s) { return s.options().profile; },
          "Transition profile (a Profile).")
      .def_prop_ro(
          "mode", [](const Stack& s) { return s.options().mode; }, "Smooth or classic (a Mode).")
      .def_prop_ro(
          "strategy", [](const Stack& s) { return s.options().strategy; },
          "Sequential or direct (a Strategy).")
      .def_prop_ro(
          "method", [](const Stack& s) { return s.options().method; },
          "Blend or activation (a Method).");

  m.def(
      "profile_value",
      [](Setting p, arg::Real s) {
        return profileValue(parse<Profile>(p, "profile", profileFromString), finiteTime(s));
      },
      "profile"_a, "s"_a,
      "alpha(s) of a transition profile, s the normalised time (clamped to [0, 1]).\n\n"
      "Raises:\n    InvalidInputError: an unknown profile name, s not finite.");
  m.def(
      "profile_derivative",
      [](Setting p, arg::Real s, arg::Int order) {
        const long long k = arg::integer(order, "order");
        if (k < 0 || k > 2) {
          throw InvalidInput("order must be 0, 1 or 2, got " + std::to_string(k));
        }
        return profileDerivative(parse<Profile>(p, "profile", profileFromString), finiteTime(s),
                                 static_cast<int>(k));
      },
      "profile"_a, "s"_a, "order"_a = 1,
      "d^order alpha / ds^order of a transition profile at s (order 0, 1 or 2; 0 outside\n"
      "[0, 1], where alpha is constant).\n\n"
      "Raises:\n    InvalidInputError: an unknown profile name, s not finite, an order other\n"
      "        than 0, 1, 2.");
  m.def(
      "profile_max_slope",
      [](Setting p) { return profileMaxSlope(parse<Profile>(p, "profile", profileFromString)); },
      "profile"_a,
      "max |d alpha/ds| of a profile over [0, 1] (1, 3/2, 15/8).\n\n"
      "Raises:\n    InvalidInputError: an unknown profile name.");
}
