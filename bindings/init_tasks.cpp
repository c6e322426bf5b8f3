#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>

#include <nanobind/stl/vector.h>

#include <vector>

#include "arguments.hpp"
#include "bindings.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/task.hpp"

using namespace nb::literals;

void init_tasks(nb::module_& m) {
  using smoothstack::LinearTask;
  using smoothstack::MatrixXd;
  using smoothstack::Task;
  using smoothstack::VectorXd;

  nb::class_<Task>(m, "Task", "A named (J, ref) pair as the stack sees it.")
      .def_prop_ro("name", &Task::name, "The task's name (unique in a stack).")
      .def_prop_ro("dim", &Task::rows, "Number of rows of J.")
      .def_prop_ro("nv", &Task::cols, "Number of columns of J.")
      .def_prop_rw(
          "damping", &Task::damping,
          [](Task& t, arg::OptionalReal d) { t.setDamping(arg::optionalReal(d, "damping")); },
          "Damping delta >= 0 of this task's level [units of J^2] (None: the stack's).")
      .def_prop_ro(
          "J", [](const Task& t) { return MatrixXd(t.jacobian()); },
          "Current Jacobian (dim, nv), a copy (the task's units per unit of qdot).")
      .def_prop_ro(
          "ref", [](const Task& t) { return VectorXd(t.reference()); },
          "Current reference e_dot* (dim,), a copy (the task's units per s).");

  nb::class_<LinearTask, Task>(
      m, "LinearTask", nb::is_weak_referenceable(),
      "A task with a Jacobian J (dim, nv) and a reference e_dot* (dim,) that you set.\n\n"
      "For Jacobians computed outside smoothstack, and for tests. The shapes are fixed at "
      "construction; set() changes both at once (validated first: on error nothing changes).")
      .def(
          "__init__",
          [](LinearTask* self, arg::Name name, arg::Array J, arg::Array ref) {
            new (self) LinearTask(arg::name(name, "a task name"), arg::matrix(J, "J"),
                                  arg::vector(ref, "ref"));
          },
          "name"_a, "J"_a, "ref"_a,
          "A task with Jacobian J (dim, nv) and reference ref (dim,).\n\n"
          "Args:\n    name: Unique name in a stack, a non-empty str.\n"
          "    J: Jacobian, shape (dim, nv), dim <= MAX_TASK_ROWS (1024) and nv <= "
          "MAX_VARIABLES (2048).\n"
          "    ref: Reference velocity e_dot* of the task, shape (dim,).\n\n"
          "Raises:\n    InvalidInputError: a name that is not a non-empty str, J or ref not "
          "numeric arrays (strings refused), of the wrong shapes or sizes, or with NaN/Inf.")
      .def_prop_rw(
          "J", [](const LinearTask& t) { return MatrixXd(t.jacobian()); },
          [](LinearTask& t, arg::Array J) { t.setJacobian(arg::matrix(J, "J")); },
          "The Jacobian (dim, nv), a copy; set: same shape, finite (else InvalidInputError).")
      .def_prop_rw(
          "ref", [](const LinearTask& t) { return VectorXd(t.reference()); },
          [](LinearTask& t, arg::Array r) { t.setReference(arg::vector(r, "ref")); },
          "The reference (dim,), a copy; set: same size, finite (else InvalidInputError).")
      .def(
          "set",
          [](LinearTask& t, arg::Array J, arg::Array ref) {
            t.set(arg::matrix(J, "J"), arg::vector(ref, "ref"));
          },
          "J"_a, "ref"_a, "Sets J and ref together (validated first: on error nothing changes).")
      .def(
          "__repr__",
          [](const LinearTask& t) {
            return "LinearTask('" + t.name() + "', dim=" + std::to_string(t.rows()) +
                   ", nv=" + std::to_string(t.cols()) + ")";
          },
          "LinearTask('name', dim=..., nv=...).");
}
