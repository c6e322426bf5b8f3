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
      .def_prop_ro("name", &Task::name)
      .def_prop_ro("dim", &Task::rows, "Number of rows of J.")
      .def_prop_ro("nv", &Task::cols, "Number of columns of J.")
      .def_prop_rw("damping", &Task::damping, &Task::setDamping,
                   "Damping of this task's level (None: the stack's).")
      .def_prop_ro(
          "J", [](const Task& t) { return MatrixXd(t.jacobian()); }, "Current Jacobian (copy).")
      .def_prop_ro(
          "ref", [](const Task& t) { return VectorXd(t.reference()); },
          "Current reference e_dot* (copy).");

  nb::class_<LinearTask, Task>(m, "LinearTask",
                               "A task with a constant Jacobian J (dim x nv) and reference ref, "
                               "settable at any time.")
      .def(nb::init<std::string, const MatrixXd&, const VectorXd&>(), "name"_a, "J"_a, "ref"_a)
      .def_prop_rw(
          "J", [](const LinearTask& t) { return MatrixXd(t.jacobian()); },
          [](LinearTask& t, const MatrixXd& J) { t.setJacobian(J); })
      .def_prop_rw(
          "ref", [](const LinearTask& t) { return VectorXd(t.reference()); },
          [](LinearTask& t, const VectorXd& r) { t.setReference(r); })
      .def(
          "set", [](LinearTask& t, const MatrixXd& J, const VectorXd& ref) { t.set(J, ref); },
          "J"_a, "ref"_a, "Sets J and ref together (validated first: on error nothing changes).")
      .def("__repr__", [](const LinearTask& t) {
        return "LinearTask('" + t.name() + "', dim=" + std::to_string(t.rows()) +
               ", nv=" + std::to_string(t.cols()) + ")";
      });

  m.def(
      "set_linear_tasks",
      [](const std::vector<LinearTask*>& tasks, const std::vector<MatrixXd>& Js,
         const std::vector<VectorXd>& refs) {
        // All or nothing: every pair is checked before any task changes.
        if (tasks.size() != Js.size() || tasks.size() != refs.size()) {
          throw smoothstack::InvalidInput("set_linear_tasks: as many J and ref as tasks");
        }
        for (std::size_t i = 0; i < tasks.size(); ++i) {
          const LinearTask& t = *tasks[i];
          if (Js[i].rows() != t.rows() || Js[i].cols() != t.cols() || refs[i].size() != t.rows()) {
            throw smoothstack::InvalidInput(
                "task '" + t.name() + "': J is " + std::to_string(Js[i].rows()) + " x " +
                std::to_string(Js[i].cols()) + " and ref has " + std::to_string(refs[i].size()) +
                " entries, expected " + std::to_string(t.rows()) + " x " +
                std::to_string(t.cols()));
          }
          if (!Js[i].allFinite() || !refs[i].allFinite()) {
            throw smoothstack::InvalidInput("task '" + t.name() + "': NaN or Inf in J or ref");
          }
        }
        for (std::size_t i = 0; i < tasks.size(); ++i) tasks[i]->set(Js[i], refs[i]);
      },
      "tasks"_a, "Js"_a, "refs"_a,
      "Sets several LinearTasks at once; checks them all first (on error none changes).");
}
