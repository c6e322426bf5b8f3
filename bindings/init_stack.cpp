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

#include "bindings.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/robot.hpp"
#include "smoothstack/stack.hpp"

using namespace nb::literals;

namespace {
using namespace smoothstack;

// A setting given as its enum or as its name: a bad name raises InvalidInputError (from the
// C++ parser) rather than nanobind's TypeError.
template <class E>
using OrName = std::variant<E, std::string>;
template <class E, class Parse>
E parse(const OrName<E>& v, Parse fromString) {
  return std::holds_alternative<E>(v) ? std::get<E>(v) : fromString(std::get<std::string>(v));
}

template <class T>
auto released(T (Stack::*getter)() const) {
  return [getter](const Stack& s) {
    nb::gil_scoped_release r;
    return (s.*getter)();
  };
}
}  // namespace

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

  const StackOptions defaults;
  nb::class_<Stack>(m, "Stack",
                    "The continuous scheduler: a strict priority order of tasks that changes "
                    "while the robot moves (smoothstack.Stack is the documented wrapper).")
      .def(
          "__init__",
          [](Stack* self, Index nv, double duration, const OrName<Profile>& profile,
             const OrName<Mode>& mode, double damping, const OrName<Strategy>& strategy,
             const OrName<Method>& method, bool skip_compatible, double compatibility_tolerance,
             double rank_threshold, std::size_t max_events, bool joint_limits, double limit_margin,
             double limit_gain, double limit_acceleration) {
            StackOptions o;
            o.duration = duration;
            o.profile = parse(profile, profileFromString);
            o.mode = parse(mode, modeFromString);
            o.damping = damping;
            o.strategy = parse(strategy, strategyFromString);
            o.method = parse(method, methodFromString);
            o.skip_compatible = skip_compatible;
            o.compatibility_tolerance = compatibility_tolerance;
            o.rank_threshold = rank_threshold;
            o.max_events = max_events;
            o.joint_limits = joint_limits;
            o.limit_margin = limit_margin;
            o.limit_gain = limit_gain;
            o.limit_acceleration = limit_acceleration;
            new (self) Stack(nv, o);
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
          "A stack for nv velocity variables. The settings are those of StackOptions (the enums "
          "may be given by name, e.g. mode='smooth').\n\n"
          "Raises:\n    InvalidInputError: a negative or non-finite number, an unknown name.")
      // Every call that takes the stack's locks releases the GIL: the step may call back a
      // task written in Python (which takes the GIL) while holding its state lock, so a thread
      // must never wait for a stack lock while holding the GIL.
      .def("push", &Stack::push, "task"_a, "duration"_a = nb::none(), Release(),
           "Requests task at the lowest priority (activation at the bottom, eq. 19); duration "
           "[s], None: the default.\n\n"
           "Raises:\n    InvalidInputError: a bad duration or task size.\n"
           "    DuplicateTaskError: a task of that name is in the stack.")
      .def("insert", &Stack::insert, "task"_a, "level"_a, "duration"_a = nb::none(), Release(),
           "Requests task at level (0: highest): activation at the bottom, then swaps upward.\n\n"
           "Raises:\n    InvalidInputError: a bad level, duration or task size.\n"
           "    DuplicateTaskError: a task of that name is in the stack.")
      .def("remove", &Stack::remove, "name"_a, "duration"_a = nb::none(), Release(),
           "Requests the removal of a task: swaps downward, then deactivation at the bottom.\n\n"
           "Raises:\n    UnknownTaskError: no such task in the requested order.\n"
           "    InvalidInputError: a bad duration.")
      .def("swap", &Stack::swap, "a"_a, "b"_a, "duration"_a = nb::none(), Release(),
           "Requests the exchange of two tasks' priorities (successive adjacent swaps).\n\n"
           "Raises:\n    UnknownTaskError: a or b not in the requested order.\n"
           "    InvalidInputError: a == b, or a bad duration.")
      .def("move", &Stack::move, "name"_a, "level"_a, "duration"_a = nb::none(), Release(),
           "Requests a task at another level (successive adjacent swaps).\n\n"
           "Raises:\n    UnknownTaskError: no such task.\n"
           "    InvalidInputError: a bad level or duration.")
      .def("clear", &Stack::clear, "duration"_a = nb::none(), Release(),
           "Requests the removal of every task.\n\n"
           "Raises:\n    InvalidInputError: a bad duration.")
      .def("replace", &Stack::replace, "name"_a, "task"_a, "duration"_a = nb::none(), Release(),
           "Requests task at the level of the task name, which leaves: one blend of the stack "
           "with name and the stack with task there (the levels above are undisturbed), over "
           "duration [s] (None: the default). It starts when no other transition runs; "
           "requests made meanwhile wait for it. E.g. a rigid contact that becomes a free "
           "frame, its force going continuously to zero.\n\n"
           "Raises:\n    UnknownTaskError: no task name in the requested order.\n"
           "    DuplicateTaskError: a task named like task is in the stack.\n"
           "    InvalidInputError: a bad duration or task size.")
      .def(
          "step", [](Stack& s, double dt) { return VectorXd(s.step(dt)); }, "dt"_a, Release(),
          "Applies the pending requests, returns qdot (nv,) for the tasks' current J and ref, "
          "then advances the clock by dt [s].\n\n"
          "Raises:\n    InvalidInputError: a bad dt, or a task's J/ref of the wrong size or not "
          "finite; nothing changes.")
      .def(
          "step",
          [](Stack& s, double dt, const nb::DRef<const VectorXd>& q) {
            return VectorXd(s.step(dt, q));
          },
          "dt"_a, "q"_a, Release(),
          "The whole control cycle: the tasks' robots updated at q (nq,) once each, every task "
          "once, the cascade; returns qdot (nv,) and advances the clock by dt [s].\n\n"
          "Raises:\n    InvalidInputError: a bad dt or q, or a bad task output; nothing changes.")
      .def(
          "step_integrate",
          [](Stack& s, double dt, const nb::DRef<const VectorXd>& q, const Robot& robot) {
            // Everything the integration needs is checked before the step: a bad argument
            // raises with nothing changed, and the integration of a valid qdot cannot fail.
            if (robot.nv() != s.nv()) {
              throw InvalidInput("robot has nv = " + std::to_string(robot.nv()) + ", the stack " +
                                 std::to_string(s.nv()));
            }
            robot.validateConfiguration(q);
            if (!std::isfinite(dt)) throw InvalidInput("dt must be finite");
            std::pair<VectorXd, VectorXd> out{s.step(dt, q), VectorXd(robot.nq())};
            robot.integrateInto(q, out.first, dt, out.second);
            return out;
          },
          "dt"_a, "q"_a, "robot"_a, Release(),
          "One control cycle in one call: step(dt, q), then q_next = robot.integrate(q, qdot, "
          "dt); returns (qdot (nv,), q_next (nq,)).\n\n"
          "Raises:\n    InvalidInputError: a bad dt or q, a robot of another nv, or a bad task "
          "output; nothing changes.")
      .def("set_bounds", &Stack::setBounds, "lower"_a, "upper"_a, Release(),
           "Bounds on qdot (nv each, +-inf: none) from the next step on, at level 0 above every "
           "task; intersected with the robot's joint limits where both apply.\n\n"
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
                   "The variables held at a bound at the last step (list of Saturation; during "
                   "a blend, those of its heaviest law).")
      .def_prop_ro("active_set_changes", released(&Stack::activeSetChanges),
                   "Active-set changes of the last step, summed over the laws it blends.")
      .def_prop_ro("order", released(&Stack::order),
                   "The requested priority order (names, level 0 first).")
      .def_prop_ro("busy", released(&Stack::busy),
                   "Whether requests are pending or transitions are under way.")
      .def_prop_ro("time", released(&Stack::time), "The stack's clock [s].")
      .def_prop_ro("active", released(&Stack::active),
                   "The levels as computed at the last step (list of ActiveEntry).")
      .def_prop_ro("transitions", released(&Stack::transitions),
                   "The transitions under way (list of TransitionInfo).")
      .def_prop_ro("events", released(&Stack::events), "The event log (list of Event).")
      .def("clear_events", &Stack::clearEvents, Release(), "Empties the event log.")
      .def_prop_ro("diagnostics", released(&Stack::diagnostics),
                   "Per level of the last step (list of LevelDiagnostics: rank, residual, "
                   "nullspace_dim).")
      .def_prop_ro("qdot", released(&Stack::qdot), "The last step's output (nv,) [rad/s, m/s].")
      .def_prop_ro("nv", &Stack::nv, "Number of velocity variables.")
      .def("task", &Stack::task, "name"_a, Release(),
           "The task named name, requested or still in the stack.\n\n"
           "Raises:\n    UnknownTaskError: no such task.")
      .def("task_names", &Stack::taskNames, Release(),
           "Names of the tasks the next step may read: requested, or still in the stack.")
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
      [](const OrName<Profile>& p, double s) {
        return profileValue(parse(p, profileFromString), s);
      },
      "profile"_a, "s"_a,
      "alpha(s) of a transition profile, s the normalised time (clamped to [0, 1]).\n\n"
      "Raises:\n    InvalidInputError: an unknown profile name.");
  m.def(
      "profile_max_slope",
      [](const OrName<Profile>& p) { return profileMaxSlope(parse(p, profileFromString)); },
      "profile"_a,
      "max |d alpha/ds| of a profile over [0, 1] (1, 3/2, 15/8).\n\n"
      "Raises:\n    InvalidInputError: an unknown profile name.");
}
