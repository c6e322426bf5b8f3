#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>

#include <nanobind/stl/vector.h>

#include <vector>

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
      .def_prop_rw("damping", &Task::damping, &Task::setDamping,
                   "Damping delta >= 0 of this task's level [units of J^2] (None: the stack's).")
      .def_prop_ro(
          "J", [](const Task& t) { return MatrixXd(t.jacobian()); },
          "Current Jacobian (dim, nv), a copy (the task's units per unit of qdot).")
      .def_prop_ro(
          "ref", [](const Task& t) { return VectorXd(t.reference()); },
          "Current reference e_dot* (dim,), a copy (the task's units per s).");

  nb::class_<LinearTask, Task>(m, "LinearTask",
                               "A task with a constant Jacobian J (dim x nv) and reference ref, "
                               "settable at any time.")
      .def(nb::init<std::string, const MatrixXd&, const VectorXd&>(), "name"_a, "J"_a, "ref"_a,
           "A task with Jacobian J (dim, nv) and reference ref (dim,).\n\n"
           "Raises:\n    InvalidInputError: an empty name, sizes that differ, a value not "
           "finite.")
      .def_prop_rw(
          "J", [](const LinearTask& t) { return MatrixXd(t.jacobian()); },
          [](LinearTask& t, const MatrixXd& J) { t.setJacobian(J); },
          "The Jacobian (dim, nv), a copy; set: same shape, finite (else InvalidInputError).")
      .def_prop_rw(
          "ref", [](const LinearTask& t) { return VectorXd(t.reference()); },
          [](LinearTask& t, const VectorXd& r) { t.setReference(r); },
          "The reference (dim,), a copy; set: same size, finite (else InvalidInputError).")
      .def(
          "set", [](LinearTask& t, const MatrixXd& J, const VectorXd& ref) { t.set(J, ref); },
          "J"_a, "ref"_a, "Sets J and ref together (validated first: on error nothing changes).")
      .def(
          "__repr__",
          [](const LinearTask& t) {
            return "LinearTask('" + t.name() + "', dim=" + std::to_string(t.rows()) +
                   ", nv=" + std::to_string(t.cols()) + ")";
          },
          "LinearTask('name', dim=..., nv=...).");
}
