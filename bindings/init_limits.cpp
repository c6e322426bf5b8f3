// Bounds on qdot at level 0: the saturation diagnostics and the bound settings.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>

#include <string>

#include "bindings.hpp"
#include "smoothstack/limits.hpp"

using namespace nb::literals;

void init_limits(nb::module_& m) {
  using smoothstack::BoundSide;
  using smoothstack::Saturation;
  bindEnum<BoundSide>(m, "BoundSide", "Which bound of a variable holds it.",
                      {{BoundSide::Lower, "Held at its lower bound."},
                       {BoundSide::Upper, "Held at its upper bound."}});
  nb::class_<Saturation>(m, "Saturation", "A variable held at a bound by the last solve or step.")
      .def_ro("joint", &Saturation::joint, "Its index in qdot (the tangent space).")
      .def_ro("side", &Saturation::side, "Which bound holds it (a BoundSide).")
      .def_ro("value", &Saturation::value, "The bound, = qdot[joint] [rad/s or m/s].")
      .def_ro("level", &Saturation::level,
              "First level whose objective depends on the bound's value (0: the first task "
              "level; the number of levels: the implicit minimum-norm level; -1: none).")
      .def_ro("multiplier", &Saturation::multiplier,
              "Lexicographic multiplier at that level, >= 0 when the bound rightly holds: the "
              "rate at which that level's objective 1/2 ||J qdot - ref||^2 would improve per "
              "unit the bound moved outward.")
      .def(
          "__repr__",
          [](const Saturation& s) {
            return "Saturation(joint=" + std::to_string(s.joint) + ", side='" + toString(s.side) +
                   "', value=" + std::to_string(s.value) + ", level=" + std::to_string(s.level) +
                   ", multiplier=" + std::to_string(s.multiplier) + ")";
          },
          "Saturation(joint=..., side='...', value=..., level=..., multiplier=...).");
}
