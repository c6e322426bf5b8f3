// The robot tasks (C++, on smoothstack::Robot) and RobotTask, which Python subclasses for
// custom tasks (a trampoline: the slower path, one Python call per evaluation).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>
#include <nanobind/trampoline.h>

#include "arguments.hpp"
#include "bindings.hpp"
#include "se3.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/tasks/com_task.hpp"
#include "smoothstack/tasks/frame_task.hpp"
#include "smoothstack/tasks/joint_task.hpp"
#include "smoothstack/tasks/posture_task.hpp"
#include "smoothstack/tasks/relative_frame_task.hpp"

using namespace nb::literals;
using namespace smoothstack;

namespace {

using Matrix4d = Eigen::Matrix4d;

std::optional<pinocchio::SE3> optionalSE3(const std::optional<Matrix4d>& M) {
  if (!M) return std::nullopt;
  return toSE3(*M, "target");
}

PoseError poseError(const std::string& name) {
  if (name == "log6") return PoseError::Log6;
  if (name == "decoupled") return PoseError::Decoupled;
  throw InvalidInput("error must be 'log6' or 'decoupled', got '" + name + "'");
}

// A task written in Python: compute_error() and compute_jacobian() return numpy arrays.
class PyRobotTask : public RobotTask {
 public:
  NB_TRAMPOLINE(RobotTask);

 protected:
  void computeError(Eigen::Ref<VectorXd> error) override {
    if (rows() == 0) return;  // a task of inequality rows only
    constexpr uint64_t hash = nb::detail::str_hash("compute_error");
    nb::detail::ticket t(nb_trampoline, "compute_error", hash, true);
    call(t, error, "compute_error");
  }
  void computeJacobian(Eigen::Ref<MatrixXd> J) override {
    if (rows() == 0) return;
    constexpr uint64_t hash = nb::detail::str_hash("compute_jacobian");
    nb::detail::ticket t(nb_trampoline, "compute_jacobian", hash, true);
    call(t, J, "compute_jacobian");
  }
  void computeInequalities(Eigen::Ref<MatrixXd> C, Eigen::Ref<VectorXd> lower,
                           Eigen::Ref<VectorXd> upper) override {
    constexpr uint64_t hash = nb::detail::str_hash("compute_inequalities");
    nb::detail::ticket t(nb_trampoline, "compute_inequalities", hash, false);
    if (!t.key.is_valid()) {
      RobotTask::computeInequalities(C, lower, upper);  // throws: it must be implemented
      return;
    }
    const nb::object result = invoke(t, "compute_inequalities");
    nb::tuple rows;
    if (!nb::try_cast(result, rows) || rows.size() != 3) {
      throw InvalidInput("task '" + name() +
                         "': compute_inequalities() must return (C, lower, upper)");
    }
    copyInto(rows[0], C, "compute_inequalities() C");
    copyInto(rows[1], lower, "compute_inequalities() lower");
    copyInto(rows[2], upper, "compute_inequalities() upper");
  }

 private:
  // The Python call, its result checked and copied. An exception raised by the Python code
  // becomes an InvalidInput naming the task (the step then fails with nothing changed).
  template <typename Out>
  void call(const nb::detail::ticket& t, Out& out, const char* what) {
    copyInto(invoke(t, what), out, (std::string(what) + "()").c_str());
  }
  nb::object invoke(const nb::detail::ticket& t, const char* what) {
    try {
      return nb_trampoline.base().attr(t.key)();
    } catch (nb::python_error& e) {
      // "ZeroDivisionError: boom" (the traceback stays with Python's own error reporting).
      const std::string kind = nb::cast<std::string>(e.type().attr("__name__"));
      const std::string message = nb::cast<std::string>(nb::str(e.value()));
      throw InvalidInput("task '" + name() + "': " + what + "() raised " + kind + ": " + message);
    }
  }
  template <typename Out>
  void copyInto(nb::handle result, Out& out, const char* what) {
    using Plain = typename Out::PlainObject;
    Plain value;
    if (!nb::try_cast(result, value)) {
      throw InvalidInput("task '" + name() + "': " + what + " must return a float array");
    }
    if (value.rows() != out.rows() || value.cols() != out.cols()) {
      throw InvalidInput("task '" + name() + "': " + what + " returned shape (" +
                         std::to_string(value.rows()) + ", " + std::to_string(value.cols()) +
                         "), expected (" + std::to_string(out.rows()) + ", " +
                         std::to_string(out.cols()) + ")");
    }
    out = value;
  }
};

}  // namespace

void init_robot_tasks(nb::module_& m) {
  nb::class_<RobotTask, Task, PyRobotTask>(
      m, "RobotTask",
      "Base of the tasks on a Robot: e(q), J = de/dq and e_dot* = -gain e + feedforward. "
      "Subclass it in Python with compute_error() and compute_jacobian() for a custom task.")
      .def(
          "__init__",
          [](RobotTask* self, arg::Name name, std::shared_ptr<Robot> robot, arg::Int dim,
             arg::Real gain, arg::Int inequality_dim) {
            new (self) PyRobotTask(arg::name(name, "a task name"), std::move(robot),
                                   arg::integer(dim, "dim"), arg::real(gain, "gain"),
                                   arg::integer(inequality_dim, "inequality_dim"));
          },
          "name"_a, "robot"_a, "dim"_a, "gain"_a = 1.0, "inequality_dim"_a = 0,
          "A task of dim rows on robot, gain lambda >= 0 [1/s], and inequality_dim inequality "
          "rows (compute_inequalities() returns (C, lower, upper) for lower <= C qdot <= upper; "
          "dim may then be 0, and compute_error/compute_jacobian are not called).\n\n"
          "Raises:\n    InvalidInputError: an empty name, a bad dim, no robot, a gain < 0 or not "
          "finite.")
      .def_prop_ro("robot", &RobotTask::robotPtr, "The robot the task reads.")
      .def_prop_rw(
          "gain", &RobotTask::gain,
          [](RobotTask& t, arg::Real gain) { t.setGain(arg::real(gain, "gain")); },
          "lambda >= 0 (1/s) in e_dot* = -lambda e + e_dot_ff.")
      .def_prop_rw(
          "feedforward", &RobotTask::feedforward,
          [](RobotTask& t, arg::OptionalArray ff) {
            std::optional<VectorXd> value;
            if (!ff.h.is_none()) value = arg::vector(ff.h, "feedforward of '" + t.name() + "'");
            t.setFeedforward(std::move(value));
          },
          "The feedforward e_dot_ff (dim,) added to the reference (a copy), or None (zero); "
          "set: InvalidInputError on a bad size or a non-finite value.")
      .def_prop_ro(
          "last_error", [](const RobotTask& t) { return VectorXd(t.error()); },
          "The error e (dim,) at the last update (the stack's step, or update()); m and rad.")
      .def(
          "update", [](RobotTask& t) { t.update(0.0); },
          "Recomputes e, J and e_dot* at the robot's last update (NotUpdatedError before).")
      .def(
          "compute_error",
          [](RobotTask& t) {
            t.update(0.0);
            return VectorXd(t.error());
          },
          "e(q), shape (dim,), at the robot's last update (the task's units: m, rad).")
      .def(
          "compute_jacobian",
          [](RobotTask& t) {
            t.update(0.0);
            return MatrixXd(t.jacobian());
          },
          "J = de/dq in the tangent space, shape (dim, nv).")
      .def(
          "compute_reference",
          [](RobotTask& t) {
            t.update(0.0);
            return VectorXd(t.reference());
          },
          "e_dot* = -gain e + feedforward, shape (dim,) (the task's units per s).")
      .def(
          "compute",
          [](RobotTask& t) {
            t.update(0.0);
            return std::make_pair(MatrixXd(t.jacobian()), VectorXd(t.reference()));
          },
          "(J, e_dot*) together: what the stack reads at each step.");

  nb::class_<FrameTask, RobotTask>(m, "FrameTask",
                                   "The placement of a frame driven to a target placement.")
      .def(
          "__init__",
          [](FrameTask* self, arg::Name name, std::shared_ptr<Robot> robot,
             const std::string& frame, const std::optional<Matrix4d>& target,
             const std::string& error, const std::vector<bool>& mask, arg::Real gain) {
            new (self)
                FrameTask(arg::name(name, "a task name"), std::move(robot), frame,
                          optionalSE3(target), poseError(error), mask, arg::real(gain, "gain"));
          },
          "name"_a, "robot"_a, "frame"_a, "target"_a = nb::none(), "error"_a = "log6",
          "mask"_a = std::vector<bool>(6, true), "gain"_a = 1.0,
          "The frame's placement driven to target (4 x 4 homogeneous, world; None: the "
          "placement at the robot's q0), error 'log6' or 'decoupled', mask of the 6 rows "
          "(x, y, z, rx, ry, rz) kept.\n\n"
          "Raises:\n    UnknownNameError: no such frame.\n"
          "    InvalidInputError: a bad target, error, mask or gain.")
      .def_prop_ro("frame", &FrameTask::frame, "The frame's name.")
      .def_prop_ro(
          "frame_id", [](const FrameTask& t) { return Index(t.frameId()); },
          "The frame's Pinocchio id.")
      .def_prop_ro(
          "error",
          [](const FrameTask& t) {
            return t.errorType() == PoseError::Log6 ? "log6" : "decoupled";
          },
          "The error convention, 'log6' or 'decoupled'.")
      .def_prop_ro("_mask", &FrameTask::mask, "The rows kept, over (x, y, z, rx, ry, rz).")
      .def(
          "_target", [](const FrameTask& t) { return homogeneous(t.target()); },
          "The target placement (4 x 4 homogeneous, world frame; m).")
      .def(
          "_set_target", [](FrameTask& t, const Matrix4d& M) { t.setTarget(toSE3(M, "target")); },
          "target"_a,
          "Sets the target placement (4 x 4 homogeneous).\n\n"
          "Raises:\n    InvalidInputError: not finite, not a rigid transform.")
      .def(
          "_current", [](const FrameTask& t) { return homogeneous(t.currentPlacement()); },
          "The frame's placement at the robot's last update (4 x 4 homogeneous).");

  nb::class_<RelativeFrameTask, RobotTask>(m, "RelativeFrameTask",
                                           "The pose of a frame A in a frame B driven to a target.")
      .def(
          "__init__",
          [](RelativeFrameTask* self, arg::Name name, std::shared_ptr<Robot> robot,
             const std::string& frame, const std::string& reference_frame,
             const std::optional<Matrix4d>& target, const std::vector<bool>& mask, arg::Real gain) {
            new (self) RelativeFrameTask(arg::name(name, "a task name"), std::move(robot), frame,
                                         reference_frame, optionalSE3(target), mask,
                                         arg::real(gain, "gain"));
          },
          "name"_a, "robot"_a, "frame"_a, "reference_frame"_a, "target"_a = nb::none(),
          "mask"_a = std::vector<bool>(6, true), "gain"_a = 1.0,
          "The pose of frame in reference_frame driven to target (4 x 4 homogeneous; None: "
          "the relative pose at q0), mask of the 6 rows kept.\n\n"
          "Raises:\n    UnknownNameError: no such frame.\n"
          "    InvalidInputError: a bad target, mask or gain.")
      .def_prop_ro("frame", &RelativeFrameTask::frame, "Frame A's name.")
      .def_prop_ro("reference_frame", &RelativeFrameTask::referenceFrame, "Frame B's name.")
      .def_prop_ro("_mask", &RelativeFrameTask::mask, "The rows kept, over (x, y, z, rx, ry, rz).")
      .def(
          "_target", [](const RelativeFrameTask& t) { return homogeneous(t.target()); },
          "The target pose of A in B (4 x 4 homogeneous; m).")
      .def(
          "_set_target",
          [](RelativeFrameTask& t, const Matrix4d& M) { t.setTarget(toSE3(M, "target")); },
          "target"_a,
          "Sets the target pose of A in B (4 x 4 homogeneous).\n\n"
          "Raises:\n    InvalidInputError: not finite, not a rigid transform.")
      .def(
          "_current", [](const RelativeFrameTask& t) { return homogeneous(t.currentRelative()); },
          "The pose of A in B at the robot's last update (4 x 4 homogeneous).");

  nb::class_<JointSpaceTask, RobotTask>(m, "JointSpaceTask",
                                        "Joints driven to target values (JointTask, PostureTask).")
      .def_prop_ro("joints", &JointSpaceTask::joints, "The task's joints, in row order.")
      .def_prop_ro(
          "q_indices", [](const JointSpaceTask& t) { return Eigen::VectorXi(t.qIndices()); },
          "Indices in q of the joints' coordinates (target order).")
      .def_prop_ro(
          "v_indices", [](const JointSpaceTask& t) { return Eigen::VectorXi(t.vIndices()); },
          "Indices in v of the task's rows.")
      .def_prop_ro(
          "target_configuration",
          [](const JointSpaceTask& t) { return VectorXd(t.targetConfiguration()); },
          "The target as a full configuration (nq); only the task's joints matter.")
      .def("_set_target_configuration", &JointSpaceTask::setTargetConfiguration, "q"_a,
           "Sets the target from a full configuration (nq,).\n\n"
           "Raises:\n    InvalidInputError: a bad size or value.")
      .def("_joint_values", &JointSpaceTask::jointValues,
           "The target values of the task's joints (their coordinates, in row order; rad, m).")
      .def("_set_joint_values", &JointSpaceTask::setJointValues, "values"_a,
           "Sets the target values of the task's joints (coordinates, in row order).\n\n"
           "Raises:\n    InvalidInputError: a bad size or value.")
      .def("set_target_from_current", &JointSpaceTask::setTargetFromCurrent,
           "Sets the target to the joints' current values (robot.q, or q0).");

  nb::class_<JointTask, JointSpaceTask>(m, "JointTask", "A subset of joints driven to targets.")
      .def(
          "__init__",
          [](JointTask* self, arg::Name name, std::shared_ptr<Robot> robot,
             const std::vector<std::string>& joints, std::optional<VectorXd> values,
             arg::Real gain) {
            new (self) JointTask(arg::name(name, "a task name"), std::move(robot), joints,
                                 std::move(values), arg::real(gain, "gain"));
          },
          "name"_a, "robot"_a, "joints"_a, "values"_a = nb::none(), "gain"_a = 1.0,
          "The named joints driven to values (their coordinates, in order; None: q0).\n\n"
          "Raises:\n    UnknownNameError: no such joint.\n"
          "    InvalidInputError: no joints, a repeated joint, bad values or gain.");

  nb::class_<PostureTask, JointSpaceTask>(m, "PostureTask",
                                          "Every actuated joint driven to a configuration.")
      .def(
          "__init__",
          [](PostureTask* self, arg::Name name, std::shared_ptr<Robot> robot,
             std::optional<VectorXd> target, arg::Real gain) {
            new (self) PostureTask(arg::name(name, "a task name"), std::move(robot),
                                   std::move(target), arg::real(gain, "gain"));
          },
          "name"_a, "robot"_a, "target"_a = nb::none(), "gain"_a = 1.0,
          "Every actuated joint driven to target (a configuration (nq,); None: q0).\n\n"
          "Raises:\n    InvalidInputError: a bad target or gain.");

  nb::class_<ComTask, RobotTask>(m, "ComTask", "The centre of mass driven to a target.")
      .def(
          "__init__",
          [](ComTask* self, arg::Name name, std::shared_ptr<Robot> robot,
             std::optional<Eigen::Vector3d> target, const AxisMask& mask, arg::Real gain) {
            new (self) ComTask(arg::name(name, "a task name"), std::move(robot), target, mask,
                               arg::real(gain, "gain"));
          },
          "name"_a, "robot"_a, "target"_a = nb::none(), "mask"_a = std::vector<bool>(3, true),
          "gain"_a = 1.0,
          "The centre of mass driven to target (3,) in the world [m] (None: the CoM at q0), "
          "mask of the x, y, z rows kept.\n\n"
          "Raises:\n    InvalidInputError: a bad target, mask or gain.")
      .def_prop_ro("_mask", &ComTask::mask, "The rows kept, over (x, y, z).")
      .def(
          "_target", [](const ComTask& t) { return Eigen::Vector3d(t.target()); },
          "The target CoM (3,) in the world [m].")
      .def("_set_target", &ComTask::setTarget, "target"_a,
           "Sets the target CoM (3,) [m].\n\nRaises:\n    InvalidInputError: not finite.")
      .def("_current_com", &ComTask::currentCom, "The CoM (3,) at the robot's last update [m].");
}
