#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "bindings.hpp"
#include "smoothstack/stack.hpp"

using namespace nb::literals;

void init_stack(nb::module_& m) {
  using namespace smoothstack;
  using Release = nb::call_guard<nb::gil_scoped_release>;

  nb::class_<Event>(m, "Event", "Something that happened in the stack.")
      .def_ro("time", &Event::time)
      .def_ro("kind", &Event::kind)
      .def_ro("task", &Event::task)
      .def_ro("other", &Event::other)
      .def_ro("level", &Event::level)
      .def_ro("duration", &Event::duration)
      .def("__repr__", [](const Event& e) {
        return "Event(time=" + std::to_string(e.time) + ", kind='" + e.kind + "', task='" + e.task +
               "', other='" + e.other + "', level=" + std::to_string(e.level) + ")";
      });
  nb::class_<ActiveEntry>(m, "ActiveEntry", "One level of the stack as computed now.")
      .def_ro("name", &ActiveEntry::name)
      .def_ro("level", &ActiveEntry::level)
      .def_ro("state", &ActiveEntry::state)
      .def_ro("alpha", &ActiveEntry::weight,
              "Weight of the level's contribution at the last step (alpha of eq. 19).")
      .def_ro("weight", &ActiveEntry::weight, "Same as alpha.")
      .def("__repr__", [](const ActiveEntry& e) {
        return "ActiveEntry('" + e.name + "', level=" + std::to_string(e.level) + ", state='" +
               e.state + "', weight=" + std::to_string(e.weight) + ")";
      });
  nb::class_<TransitionInfo>(m, "TransitionInfo", "A transition under way.")
      .def_ro("kind", &TransitionInfo::kind)
      .def_ro("tasks", &TransitionInfo::tasks)
      .def_ro("level", &TransitionInfo::level)
      .def_ro("alpha", &TransitionInfo::alpha)
      .def_ro("progress", &TransitionInfo::progress)
      .def_ro("start_time", &TransitionInfo::start_time)
      .def_ro("duration", &TransitionInfo::duration)
      .def_ro("reversed", &TransitionInfo::reversed)
      .def("__repr__", [](const TransitionInfo& t) {
        std::string names;
        for (const auto& n : t.tasks) names += (names.empty() ? "'" : ", '") + n + "'";
        return "TransitionInfo(kind='" + t.kind + "', tasks=[" + names +
               "], alpha=" + std::to_string(t.alpha) + ")";
      });

  nb::class_<Stack>(m, "Stack")
      .def(
          "__init__",
          [](Stack* self, Index nv, double duration, const std::string& profile,
             const std::string& mode, double damping, const std::string& strategy,
             const std::string& method, bool skip_compatible, double compatibility_tolerance,
             double rank_threshold, std::size_t max_events) {
            StackOptions o;
            o.duration = duration;
            o.profile = profileFromString(profile);
            o.mode = modeFromString(mode);
            o.damping = damping;
            o.strategy = strategyFromString(strategy);
            o.method = methodFromString(method);
            o.skip_compatible = skip_compatible;
            o.compatibility_tolerance = compatibility_tolerance;
            o.rank_threshold = rank_threshold;
            o.max_events = max_events;
            new (self) Stack(nv, o);
          },
          "nv"_a, "duration"_a = 0.3, "profile"_a = "smoothstep", "mode"_a = "smooth",
          "damping"_a = 0.0, "strategy"_a = "sequential", "method"_a = "blend",
          "skip_compatible"_a = true, "compatibility_tolerance"_a = 1e-6,
          "rank_threshold"_a = 1e-10, "max_events"_a = 100000)
      // Every call that takes the stack's locks releases the GIL: the step may call back a
      // task written in Python (which takes the GIL) while holding its state lock, so a thread
      // must never wait for a stack lock while holding the GIL.
      .def("push", &Stack::push, "task"_a, "duration"_a = nb::none(), Release())
      .def("insert", &Stack::insert, "task"_a, "level"_a, "duration"_a = nb::none(), Release())
      .def("remove", &Stack::remove, "name"_a, "duration"_a = nb::none(), Release())
      .def("swap", &Stack::swap, "a"_a, "b"_a, "duration"_a = nb::none(), Release())
      .def("move", &Stack::move, "name"_a, "level"_a, "duration"_a = nb::none(), Release())
      .def("clear", &Stack::clear, "duration"_a = nb::none(), Release())
      .def(
          "step", [](Stack& s, double dt) { return VectorXd(s.step(dt)); }, "dt"_a, Release())
      .def(
          "step",
          [](Stack& s, double dt, const nb::DRef<const VectorXd>& q) {
            return VectorXd(s.step(dt, q));
          },
          "dt"_a, "q"_a, Release(),
          "The whole control cycle: the tasks' robots updated at q once each, every task "
          "once, the cascade; returns qdot.")
      .def_prop_ro("order",
                   [](const Stack& s) {
                     nb::gil_scoped_release r;
                     return s.order();
                   })
      .def_prop_ro("busy",
                   [](const Stack& s) {
                     nb::gil_scoped_release r;
                     return s.busy();
                   })
      .def_prop_ro("time",
                   [](const Stack& s) {
                     nb::gil_scoped_release r;
                     return s.time();
                   })
      .def_prop_ro("active",
                   [](const Stack& s) {
                     nb::gil_scoped_release r;
                     return s.active();
                   })
      .def_prop_ro("transitions",
                   [](const Stack& s) {
                     nb::gil_scoped_release r;
                     return s.transitions();
                   })
      .def_prop_ro("events",
                   [](const Stack& s) {
                     nb::gil_scoped_release r;
                     return s.events();
                   })
      .def("clear_events", &Stack::clearEvents, Release())
      .def_prop_ro("diagnostics",
                   [](const Stack& s) {
                     nb::gil_scoped_release r;
                     return s.diagnostics();
                   })
      .def_prop_ro("qdot",
                   [](const Stack& s) {
                     nb::gil_scoped_release r;
                     return s.qdot();
                   })
      .def_prop_ro("nv", &Stack::nv)
      .def("task", &Stack::task, "name"_a, Release())
      .def("task_names", &Stack::taskNames, Release())
      .def_prop_ro("duration", [](const Stack& s) { return s.options().duration; })
      .def_prop_ro("damping", [](const Stack& s) { return s.options().damping; })
      .def_prop_ro("profile", [](const Stack& s) { return toString(s.options().profile); })
      .def_prop_ro("mode", [](const Stack& s) { return toString(s.options().mode); })
      .def_prop_ro("strategy", [](const Stack& s) { return toString(s.options().strategy); })
      .def_prop_ro("method", [](const Stack& s) { return toString(s.options().method); });

  m.def(
      "profile_value",
      [](const std::string& p, double s) { return profileValue(profileFromString(p), s); },
      "profile"_a, "s"_a, "alpha(s) of a transition profile.");
  m.def(
      "profile_max_slope",
      [](const std::string& p) { return profileMaxSlope(profileFromString(p)); }, "profile"_a,
      "max |d alpha/ds| of a profile.");
}
