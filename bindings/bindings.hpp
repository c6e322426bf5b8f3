// Shared declarations of the nanobind module smoothstack._core (one init_<area> per file).
#pragma once

#include <nanobind/nanobind.h>

#include <cctype>
#include <initializer_list>
#include <string>
#include <utility>

namespace nb = nanobind;

// GIL: a binding reads its Python arguments with the GIL (arguments.hpp), then releases it for
// any call that does O(nv^2) work or more -- Stack.step and its requests (which may wait for a
// step), HierarchicalSolver.solve and the solve functions with bounds or not,
// InverseDynamics.compute, Robot.update -- so that other Python threads run meanwhile; the
// accessors that take the stack's locks release it too (a thread holding the GIL must never
// wait for a stack lock). Cheap getters keep it.

// The Python enums are string enums (enum.StrEnum): a member is the string written in logs and
// files (toString, the one list of names), so it compares equal to it; its name is that string in
// capitals (EventKind.SWAP_STARTED == "swap_started").
template <class E>
inline void bindEnum(nb::module_& m, const char* name, const char* doc,
                     std::initializer_list<std::pair<E, const char*>> values) {
  nb::enum_<E> e(m, name, nb::is_str(), doc);
  for (const auto& [value, value_doc] : values) {
    std::string upper = toString(value);
    for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    e.str_value(upper.c_str(), value, toString(value), value_doc);
  }
  // As enum.StrEnum: str() is the name in files ("swap_started"); nanobind installs
  // Enum.__str__ ("EventKind.SWAP_STARTED"), which numpy and f-strings would then write.
  e.attr("__str__") = nb::handle(reinterpret_cast<PyObject*>(&PyUnicode_Type)).attr("__str__");
}

void init_errors(nb::module_& m);
void init_limits(nb::module_& m);
void init_solver(nb::module_& m);
void init_tasks(nb::module_& m);
void init_stack(nb::module_& m);
void init_robot(nb::module_& m);
void init_robot_tasks(nb::module_& m);
void init_dynamics(nb::module_& m);
void init_collision(nb::module_& m);
void init_inequality_tasks(nb::module_& m);
