#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>

#include <nanobind/stl/vector.h>

#include <limits>
#include <vector>

#include "arguments.hpp"
#include "bindings.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/task.hpp"

using namespace nb::literals;

namespace {
// A task's C as an (inequality_dim, nv) array (the base's default is empty).
smoothstack::MatrixXd inequalityMatrix(const smoothstack::Task& t) {
  if (t.inequalityRows() == 0) return smoothstack::MatrixXd::Zero(0, t.cols());
  return t.inequalityMatrix();
}
}  // namespace

void init_tasks(nb::module_& m) {
  using smoothstack::InvalidInput;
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
          "Current reference e_dot* (dim,), a copy (the task's units per s).")
      .def_prop_ro("inequality_dim", &Task::inequalityRows,
                   "Number of inequality rows lower <= C qdot <= upper (0: an equality task).")
      .def_prop_ro(
          "C", [](const Task& t) { return inequalityMatrix(t); },
          "Current inequality matrix (inequality_dim, nv), a copy.")
      .def_prop_ro(
          "lower", [](const Task& t) { return VectorXd(t.inequalityLower()); },
          "Current lower bounds of C qdot (inequality_dim,), -inf where none, a copy.")
      .def_prop_ro(
          "upper", [](const Task& t) { return VectorXd(t.inequalityUpper()); },
          "Current upper bounds of C qdot (inequality_dim,), +inf where none, a copy.");

  nb::class_<LinearTask, Task>(
      m, "LinearTask", nb::is_weak_referenceable(),
      "A task with a Jacobian J (dim, nv) and a reference e_dot* (dim,) that you set.\n\n"
      "For Jacobians computed outside smoothstack, and for tests. The shapes are fixed at "
      "construction; set() changes both at once (validated first: on error nothing changes).")
      .def(
          "__init__",
          [](LinearTask* self, arg::Name name, arg::OptionalArray J, arg::OptionalArray ref,
             arg::OptionalArray C, arg::OptionalArray lower, arg::OptionalArray upper) {
            const std::string n = arg::name(name, "a task name");
            if (C.h.is_none()) {
              if (!lower.h.is_none() || !upper.h.is_none()) {
                throw InvalidInput("task '" + n + "': lower and upper bound C qdot: give C");
              }
              if (J.h.is_none() || ref.h.is_none()) {
                throw InvalidInput("task '" + n + "': give J and ref, or C with its bounds");
              }
              new (self) LinearTask(n, arg::matrix(J.h, "J"), arg::vector(ref.h, "ref"));
              return;
            }
            const MatrixXd c = arg::matrix(C.h, "C");
            if (lower.h.is_none() && upper.h.is_none()) {
              throw InvalidInput("task '" + n + "': C needs lower, upper or both");
            }
            constexpr double inf = std::numeric_limits<double>::infinity();
            const VectorXd lo = lower.h.is_none() ? VectorXd::Constant(c.rows(), -inf)
                                                  : arg::vector(lower.h, "lower");
            const VectorXd hi = upper.h.is_none() ? VectorXd::Constant(c.rows(), inf)
                                                  : arg::vector(upper.h, "upper");
            if (J.h.is_none() != ref.h.is_none()) {
              throw InvalidInput("task '" + n + "': give J and ref together");
            }
            const MatrixXd j = J.h.is_none() ? MatrixXd::Zero(0, c.cols()) : arg::matrix(J.h, "J");
            const VectorXd r = ref.h.is_none() ? VectorXd::Zero(0) : arg::vector(ref.h, "ref");
            new (self) LinearTask(n, j, r, c, lo, hi);
          },
          "name"_a, "J"_a = nb::none(), "ref"_a = nb::none(), nb::kw_only(), "C"_a = nb::none(),
          "lower"_a = nb::none(), "upper"_a = nb::none(),
          "A task with Jacobian J (dim, nv) and reference ref (dim,), and optionally "
          "inequality rows lower <= C qdot <= upper on the same level.\n\n"
          "The level minimises ||J qdot - ref||^2 plus its violation of the inequality rows "
          "squared; the levels below keep what it reaches (a row it satisfies stays satisfied).\n\n"
          "Args:\n    name: Unique name in a stack, a non-empty str.\n"
          "    J: Jacobian, shape (dim, nv), dim <= MAX_TASK_ROWS (1024) and nv <= "
          "MAX_VARIABLES (2048); None (with ref None) for a task of inequality rows only.\n"
          "    ref: Reference velocity e_dot* of the task, shape (dim,).\n"
          "    C: Inequality rows, shape (m, nv), or None.\n"
          "    lower: Lower bounds of C qdot (m,), -inf for none; None: -inf everywhere.\n"
          "    upper: Upper bounds of C qdot (m,), +inf for none; None: +inf everywhere.\n\n"
          "Raises:\n    InvalidInputError: a name that is not a non-empty str, arrays that are "
          "not numeric (strings refused), of the wrong shapes or sizes, J or C with NaN/Inf, "
          "a NaN bound, lower > upper, lower = +inf or upper = -inf, bounds without C, or no "
          "row at all.")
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
          "set_inequalities",
          [](LinearTask& t, arg::Array C, arg::Array lower, arg::Array upper) {
            t.setInequalities(arg::matrix(C, "C"), arg::vector(lower, "lower"),
                              arg::vector(upper, "upper"));
          },
          "C"_a, "lower"_a, "upper"_a,
          "Sets the inequality rows (the shapes of construction), validated first: on error "
          "nothing changes.")
      .def(
          "set_bounds",
          [](LinearTask& t, arg::Array lower, arg::Array upper) {
            t.setInequalityBounds(arg::vector(lower, "lower"), arg::vector(upper, "upper"));
          },
          "lower"_a, "upper"_a,
          "Sets the bounds of the inequality rows (C stays), validated first: on error nothing "
          "changes.")
      .def(
          "__repr__",
          [](const LinearTask& t) {
            return "LinearTask('" + t.name() + "', dim=" + std::to_string(t.rows()) +
                   ", nv=" + std::to_string(t.cols()) +
                   (t.inequalityRows() ? ", inequality_dim=" + std::to_string(t.inequalityRows())
                                       : std::string()) +
                   ")";
          },
          "LinearTask('name', dim=..., nv=...[, inequality_dim=...]).");
}
