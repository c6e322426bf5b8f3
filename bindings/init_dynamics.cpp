// The torque level: InverseDynamics (level 0, the task rows and the torque map over
// x = (v_dot, f)) and the tasks over x that the one Stack schedules with nv = nx.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "arguments.hpp"
#include "bindings.hpp"
#include "se3.hpp"
#include "smoothstack/dynamics.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/tasks/com_acceleration_task.hpp"
#include "smoothstack/tasks/contact_task.hpp"
#include "smoothstack/tasks/floating_base_task.hpp"
#include "smoothstack/tasks/force_regularisation_task.hpp"
#include "smoothstack/tasks/frame_acceleration_task.hpp"
#include "smoothstack/tasks/posture_acceleration_task.hpp"
#include "smoothstack/tasks/relative_frame_acceleration_task.hpp"
#include "smoothstack/tasks/zero_force_task.hpp"

using namespace nb::literals;
using namespace smoothstack;

namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Dyn = std::shared_ptr<InverseDynamics>;

// A target edited field by field from Python stays valid: each setter checks a copy first.
template <typename F>
void editTarget(FrameAccelerationTarget& t, F&& change) {
  FrameAccelerationTarget copy = t;
  change(copy);
  validateFrameAccelerationTarget(copy);
  t = copy;
}

// The dynamics a task reads (an InverseDynamics), or InvalidInput.
Dyn dynamicsArgument(arg::DynamicsObject h) {
  return arg::shared<InverseDynamics>(h.h, "dynamics must be a smoothstack.InverseDynamics");
}

const FrameAccelerationTarget& targetArgument(arg::TargetObject h) {
  return arg::instance<FrameAccelerationTarget>(
      h.h, "target must be a smoothstack.FrameAccelerationTarget");
}

// ContactTask and ZeroForceTask: (name, dynamics, contact), and the contact's name.
template <class T>
void bindContactRows(nb::module_& m, const char* name, const char* doc, const char* init_doc) {
  static const std::string init = std::string(init_doc) +
                                  "\n\nRaises:\n    UnknownTaskError: no such contact.\n"
                                  "    InvalidInputError: a bad name or dynamics.";
  nb::class_<T, DynamicsTask>(m, name, doc)
      .def(
          "__init__",
          [](T* self, arg::Name task, arg::DynamicsObject dynamics, arg::Name contact) {
            new (self) T(arg::name(task, "a task name"), dynamicsArgument(dynamics),
                         arg::name(contact, "contact"));
          },
          "name"_a, "dynamics"_a, "contact"_a, init.c_str())
      .def_prop_ro("contact", &T::contact, "The contact's name.");
}
}  // namespace

void init_dynamics(nb::module_& m) {
  bindEnum<ContactType>(m, "ContactType", "How a contact holds its frame.",
                        {{ContactType::Frame6D,
                          "The frame's placement is fixed: 6 rows (LOCAL), its force the wrench "
                          "[N; N.m] in the frame's axes."},
                         {ContactType::Point3D,
                          "The frame's origin is fixed: 3 rows, its force (N) in the world "
                          "axes."}});

  nb::class_<Contact>(m, "Contact", "One rigid contact of an InverseDynamics (read-only).")
      .def_ro("name", &Contact::name, "The contact's name.")
      .def_prop_ro(
          "frame_id", [](const Contact& c) { return Index(c.frame); },
          "The Pinocchio id of its frame.")
      .def_ro("type", &Contact::type, "Its ContactType.")
      .def_ro("offset", &Contact::offset, "Its first entry in f (x[nv + offset]).")
      .def_ro("size", &Contact::size, "Its number of force entries (6 or 3).")
      .def_prop_ro(
          "force_reference", [](const Contact& c) { return VectorXd(c.force_reference); },
          "f_ref of the force regularisation (size,), N and N.m in the force's axes.");

  nb::class_<FrameAccelerationTarget>(
      m, "FrameAccelerationTarget",
      "a* = a_ref - kp log6(T*^-1 T) - kd (nu - nu_ref), in the frame's LOCAL axes.")
      .def(
          "__init__",
          [](FrameAccelerationTarget* self, arg::OptionalArray placement, arg::Array velocity,
             arg::Array acceleration, arg::Real kp, arg::Real kd) {
            FrameAccelerationTarget t;
            if (!placement.h.is_none()) t.placement = placementArgument(placement.h, "placement");
            t.velocity = arg::fixed<6>(velocity.h, "velocity");
            t.acceleration = arg::fixed<6>(acceleration.h, "acceleration");
            t.kp = arg::real(kp, "kp");
            t.kd = arg::real(kd, "kd");
            validateFrameAccelerationTarget(t);
            new (self) FrameAccelerationTarget(t);
          },
          "placement"_a = nb::none(), "velocity"_a = Vector6::Zero(),
          "acceleration"_a = Vector6::Zero(), "kp"_a = 0.0, "kd"_a = 0.0,
          "A target: placement T* (4 x 4 homogeneous, world, m; None: identity), velocity "
          "nu_ref (6,) [m/s; rad/s] and acceleration a_ref (6,) [m/s^2; rad/s^2] in the "
          "frame's LOCAL axes, kp >= 0 [1/s^2], kd >= 0 [1/s].\n\n"
          "Raises:\n    InvalidInputError: a value not finite, a placement not rigid, a gain < 0.")
      .def_prop_rw(
          "placement", [](const FrameAccelerationTarget& t) { return homogeneous(t.placement); },
          [](FrameAccelerationTarget& t, arg::Array M) {
            const pinocchio::SE3 T = placementArgument(M.h, "placement");
            editTarget(t, [&](FrameAccelerationTarget& c) { c.placement = T; });
          },
          "T* (4 x 4 homogeneous, world frame, m); set: InvalidInputError unless rigid.")
      .def_prop_rw(
          "velocity", [](const FrameAccelerationTarget& t) { return Vector6(t.velocity); },
          [](FrameAccelerationTarget& t, arg::Array velocity) {
            const Vector6 v = arg::fixed<6>(velocity.h, "velocity");
            editTarget(t, [&](FrameAccelerationTarget& c) { c.velocity = v; });
          },
          "nu_ref (6,) [m/s; rad/s], LOCAL axes; set: finite.")
      .def_prop_rw(
          "acceleration", [](const FrameAccelerationTarget& t) { return Vector6(t.acceleration); },
          [](FrameAccelerationTarget& t, arg::Array acceleration) {
            const Vector6 a = arg::fixed<6>(acceleration.h, "acceleration");
            editTarget(t, [&](FrameAccelerationTarget& c) { c.acceleration = a; });
          },
          "a_ref (6,) [m/s^2; rad/s^2], LOCAL axes; set: finite.")
      .def_prop_rw(
          "kp", [](const FrameAccelerationTarget& t) { return t.kp; },
          [](FrameAccelerationTarget& t, arg::Real gain) {
            const double kp = arg::real(gain, "kp");
            editTarget(t, [&](FrameAccelerationTarget& c) { c.kp = kp; });
          },
          "Stiffness kp >= 0 [1/s^2].")
      .def_prop_rw(
          "kd", [](const FrameAccelerationTarget& t) { return t.kd; },
          [](FrameAccelerationTarget& t, arg::Real gain) {
            const double kd = arg::real(gain, "kd");
            editTarget(t, [&](FrameAccelerationTarget& c) { c.kd = kd; });
          },
          "Damping kd >= 0 [1/s].");

  nb::class_<InverseDynamics>(
      m, "InverseDynamics",
      "The rigid-contact inverse dynamics of a Robot as levels over x = (v_dot, f); compute() "
      "once per step, then the stack's step, then torque(x).")
      .def(
          "__init__",
          [](InverseDynamics* self, arg::RobotObject robot) {
            new (self)
                InverseDynamics(arg::shared<Robot>(robot.h, "robot must be a smoothstack.Robot"));
          },
          "robot"_a,
          "The dynamics of robot (its own Pinocchio data: the robot's kinematics are not "
          "touched).\n\nRaises:\n    InvalidInputError: robot is not a Robot.")
      .def(
          "add_contact",
          [](InverseDynamics& d, arg::Name name, arg::Name frame, arg::Name type) {
            // The enum or its name; anything else is InvalidInputError (not a TypeError).
            ContactType t;
            if (!nb::try_cast<ContactType>(type.h, t, false)) {
              t = contactTypeFromString(arg::name(type, "type"));
            }
            d.addContact(arg::name(name, "name"), arg::name(frame, "frame"), t);
          },
          "name"_a, "frame"_a, "type"_a = ContactType::Frame6D,
          "Adds a contact on a frame (its force entries follow the existing ones). Declare "
          "every candidate contact before making the tasks: they fix nx.\n\n"
          "Raises:\n    UnknownNameError: no such frame.\n"
          "    DuplicateTaskError: a contact of that name exists.\n"
          "    InvalidInputError: an empty name.")
      .def(
          "remove_contact",
          [](InverseDynamics& d, arg::Name name) { d.removeContact(arg::name(name, "name")); },
          "name"_a,
          "Removes a contact (the tasks made before can no longer be evaluated).\n\n"
          "Raises:\n    UnknownTaskError: no such contact.")
      .def_prop_ro(
          "contacts",
          [](const InverseDynamics& d) {
            std::vector<std::string> names;
            for (const Contact& c : d.contacts()) names.push_back(c.name);
            return names;
          },
          "The contacts' names, in the order of their force entries.")
      .def(
          "contact",
          [](const InverseDynamics& d, arg::Name name) {
            return Contact(d.contact(arg::name(name, "name")));
          },
          "name"_a,
          "A copy of the named Contact.\n\nRaises:\n    UnknownTaskError: no such contact.")
      .def(
          "set_force_reference",
          [](InverseDynamics& d, arg::Name name, arg::Array f) {
            d.setForceReference(arg::name(name, "name"), arg::vector(f, "f"));
          },
          "name"_a, "f"_a,
          "f_ref of a contact (size,) [N, N.m], for the force regularisation.\n\n"
          "Raises:\n    UnknownTaskError: no such contact.\n"
          "    InvalidInputError: a wrong size or a value not finite.")
      .def_prop_ro("nv", &InverseDynamics::nv, "Dimension of v_dot (the robot's nv).")
      .def_prop_ro("nf", &InverseDynamics::nf, "Number of contact force entries.")
      .def_prop_ro("nx", &InverseDynamics::nx, "nv + nf: the variables x = (v_dot, f).")
      .def_prop_ro("nu", &InverseDynamics::nu, "Unactuated rows (6 for a free flyer).")
      .def_prop_ro("na", &InverseDynamics::na, "Actuated rows: the number of torques.")
      .def_prop_ro("level_zero_rows", &InverseDynamics::levelZeroRows, "nu + nf.")
      .def_prop_ro(
          "unactuated_indices",
          [](const InverseDynamics& d) { return Eigen::VectorXi(d.unactuatedIndices()); },
          "Indices in v of the unactuated (floating-base) coordinates.")
      .def_prop_ro(
          "actuated_indices",
          [](const InverseDynamics& d) { return Eigen::VectorXi(d.actuatedIndices()); },
          "Indices in v of the actuated coordinates (the order of tau).")
      .def(
          "compute",
          [](InverseDynamics& d, arg::Array q, arg::Array v) {
            const arg::VectorArray qa = arg::vectorView(q.h, "q"), va = arg::vectorView(v.h, "v");
            nb::gil_scoped_release r;  // CRBA + RNEA: O(nv^2) (bindings.hpp, "GIL")
            d.compute(arg::map(qa), arg::map(va));
          },
          "q"_a, "v"_a,
          "Computes M, h, the contact Jacobians and drifts, level 0 and the torque map at "
          "(q (nq,), v (nv,) [m/s, rad/s]).\n\n"
          "Raises:\n    InvalidInputError: a bad q or v (nothing changed).\n"
          "    NumericalError: the model produced a non-finite value.")
      .def_prop_ro("is_computed", &InverseDynamics::isComputed,
                   "Whether compute() ran since the last contact change.")
      .def_prop_ro(
          "mass_matrix", [](const InverseDynamics& d) { return MatrixXd(d.massMatrix()); },
          "M (nv, nv) [kg, kg.m, kg.m^2]; NotUpdatedError before compute().")
      .def_prop_ro(
          "nonlinear_effects",
          [](const InverseDynamics& d) { return VectorXd(d.nonlinearEffects()); },
          "h = C(q, v) v + g(q) (nv,) [N, N.m].")
      .def_prop_ro(
          "contact_jacobian",
          [](const InverseDynamics& d) { return MatrixXd(d.contactJacobian()); },
          "J_c (nf, nv), the contacts' rows stacked.")
      .def_prop_ro(
          "contact_drift", [](const InverseDynamics& d) { return VectorXd(d.contactDrift()); },
          "Jdot_c v (nf,) [m/s^2, rad/s^2].")
      .def_prop_ro(
          "level_zero_matrix",
          [](const InverseDynamics& d) { return MatrixXd(d.levelZeroMatrix()); },
          "A0 (level_zero_rows, nx): [M_u -J_c,u^T; J_c 0].")
      .def_prop_ro(
          "level_zero_vector",
          [](const InverseDynamics& d) { return VectorXd(d.levelZeroVector()); },
          "b0 (level_zero_rows,): [-h_u; -Jdot_c v].")
      .def_prop_ro(
          "torque_matrix", [](const InverseDynamics& d) { return MatrixXd(d.torqueMatrix()); },
          "T (na, nx) of tau = T x + t.")
      .def_prop_ro(
          "torque_offset", [](const InverseDynamics& d) { return VectorXd(d.torqueOffset()); },
          "t = h_a (na,) [N, N.m].")
      .def(
          "torque",
          [](const InverseDynamics& d, arg::Array x) {
            const arg::VectorArray xa = arg::vectorView(x.h, "x");
            VectorXd tau(d.na());
            d.torque(arg::map(xa), tau);
            return tau;
          },
          "x"_a,
          "tau = T x + t (na,) [N, N.m] for x (nx,).\n\n"
          "Raises:\n    NotUpdatedError: before compute().\n"
          "    InvalidInputError: a wrong size or a value not finite.")
      .def_prop_ro(
          "effort_limits", [](const InverseDynamics& d) { return VectorXd(d.effortLimits()); },
          "The model's effort limits on the actuated coordinates (na,) [N, N.m].")
      .def(
          "effort_excess",
          [](const InverseDynamics& d, arg::Array tau) {
            return d.effortExcess(arg::vector(tau, "tau"));
          },
          "tau"_a,
          "max_i (|tau_i| - limit_i) [N, N.m]: <= 0 within the limits.\n\n"
          "Raises:\n    InvalidInputError: a wrong size or a value not finite.")
      .def(
          "com_position", [](InverseDynamics& d) { return Eigen::Vector3d(d.comPosition()); },
          "The centre of mass (3,) in the world [m] at the last compute().")
      .def(
          "com_velocity", [](InverseDynamics& d) { return Eigen::Vector3d(d.comVelocity()); },
          "The CoM velocity J_com v (3,) [m/s] at the last compute().");

  nb::class_<DynamicsTask, Task>(
      m, "DynamicsTask",
      "A task over x = (v_dot, f) on an InverseDynamics (nv = nx columns): it reads the "
      "dynamics' last compute().")
      .def_prop_ro("dynamics", &DynamicsTask::dynamicsPtr, "The InverseDynamics it reads.")
      .def(
          "update", [](DynamicsTask& t) { t.update(0.0); },
          "Recomputes J and ref at the dynamics' last compute() (what the stack does).\n\n"
          "Raises:\n    NotUpdatedError: before compute().\n"
          "    InvalidInputError: the dynamics' contacts changed since the task was made.");

  nb::class_<FloatingBaseTask, DynamicsTask>(
      m, "FloatingBaseTask", "[M_u -J_c,u^T] x = -h_u: the unactuated rows (exact, damping 0).")
      .def(
          "__init__",
          [](FloatingBaseTask* self, arg::Name name, arg::DynamicsObject dynamics) {
            new (self) FloatingBaseTask(arg::name(name, "a task name"), dynamicsArgument(dynamics));
          },
          "name"_a, "dynamics"_a,
          "The floating base's rows (N, N.m).\n\n"
          "Raises:\n    InvalidInputError: no dynamics, a fixed-base robot.");

  // A contact's rows: rigid (its frame does not accelerate) or released (no force).
  bindContactRows<ContactTask>(m, "ContactTask",
                               "[J_c 0] x = -Jdot_c v for one contact (exact, damping 0).",
                               "The contact's frame does not accelerate (m/s^2, rad/s^2).");
  bindContactRows<ZeroForceTask>(
      m, "ZeroForceTask", "[0 S_c] x = 0: one contact carries no force (exact, damping 0).",
      "The contact's force entries are zero (N, N.m): its frame is free.");

  nb::class_<FrameAccelerationTask, DynamicsTask>(
      m, "FrameAccelerationTask",
      "[J_LOCAL 0] x = a* - Jdot v: a frame's LOCAL acceleration driven by a PD.")
      .def(
          "__init__",
          [](FrameAccelerationTask* self, arg::Name name, arg::DynamicsObject dynamics,
             arg::Name frame, arg::TargetObject target, arg::Mask mask) {
            new (self) FrameAccelerationTask(arg::name(name, "a task name"),
                                             dynamicsArgument(dynamics), arg::name(frame, "frame"),
                                             targetArgument(target), arg::mask(mask.h, "mask"));
          },
          "name"_a, "dynamics"_a, "frame"_a, "target"_a, "mask"_a = std::vector<bool>(6, true),
          "The frame's acceleration driven by target (a FrameAccelerationTarget), mask of the "
          "6 rows (x, y, z, rx, ry, rz) kept [m/s^2, rad/s^2].\n\n"
          "Raises:\n    UnknownNameError: no such frame.\n"
          "    InvalidInputError: a bad target or mask.")
      .def_prop_ro(
          "frame_id", [](const FrameAccelerationTask& t) { return Index(t.frameId()); },
          "The frame's Pinocchio id.")
      .def_prop_ro("mask", &FrameAccelerationTask::mask, "The rows kept.")
      .def_prop_rw(
          "target",
          [](const FrameAccelerationTask& t) { return FrameAccelerationTarget(t.target()); },
          [](FrameAccelerationTask& t, arg::TargetObject target) {
            t.setTarget(targetArgument(target));
          },
          "The FrameAccelerationTarget (a copy); set: validated first.");

  nb::class_<RelativeFrameAccelerationTask, DynamicsTask>(
      m, "RelativeFrameAccelerationTask",
      "[J_rel 0] x = a_ref - kp log6(T*^-1 T_BA) - kd (nu_rel - nu_ref) - drift: the pose of "
      "frame A in reference_frame B, in A's LOCAL axes (invariant to the floating base).")
      .def(
          "__init__",
          [](RelativeFrameAccelerationTask* self, arg::Name name, arg::DynamicsObject dynamics,
             arg::Name frame, arg::Name reference_frame, arg::TargetObject target, arg::Mask mask) {
            new (self) RelativeFrameAccelerationTask(
                arg::name(name, "a task name"), dynamicsArgument(dynamics),
                arg::name(frame, "frame"), arg::name(reference_frame, "reference_frame"),
                targetArgument(target), arg::mask(mask.h, "mask"));
          },
          "name"_a, "dynamics"_a, "frame"_a, "reference_frame"_a, "target"_a,
          "mask"_a = std::vector<bool>(6, true),
          "A's pose in B driven by target (its placement: T*_BA; velocity and acceleration: "
          "A's relative to B) [m/s^2, rad/s^2], mask of the 6 rows kept.\n\n"
          "Raises:\n    UnknownNameError: no such frame.\n"
          "    InvalidInputError: the same frame twice, a bad target or mask.")
      .def_prop_ro(
          "frame_id", [](const RelativeFrameAccelerationTask& t) { return Index(t.frameId()); },
          "Frame A's Pinocchio id.")
      .def_prop_ro(
          "reference_frame_id",
          [](const RelativeFrameAccelerationTask& t) { return Index(t.referenceFrameId()); },
          "Frame B's Pinocchio id.")
      .def_prop_ro("mask", &RelativeFrameAccelerationTask::mask, "The rows kept.")
      .def_prop_rw(
          "target",
          [](const RelativeFrameAccelerationTask& t) {
            return FrameAccelerationTarget(t.target());
          },
          [](RelativeFrameAccelerationTask& t, arg::TargetObject target) {
            t.setTarget(targetArgument(target));
          },
          "The FrameAccelerationTarget of T_BA (a copy); set: validated first.");

  nb::class_<ComAccelerationTask, DynamicsTask>(
      m, "ComAccelerationTask",
      "[J_com 0] x = a_ref - kp (c - c*) - kd (c_dot - c_dot*) - Jdot_com v (world axes).")
      .def(
          "__init__",
          [](ComAccelerationTask* self, arg::Name name, arg::DynamicsObject dynamics,
             arg::OptionalArray position, arg::Real kp, arg::Real kd, arg::Mask mask) {
            std::optional<Eigen::Vector3d> c;
            if (!position.h.is_none()) c = arg::fixed<3>(position.h, "position");
            new (self) ComAccelerationTask(arg::name(name, "a task name"),
                                           dynamicsArgument(dynamics), c, arg::real(kp, "kp"),
                                           arg::real(kd, "kd"), arg::mask(mask.h, "mask"));
          },
          "name"_a, "dynamics"_a, "position"_a = nb::none(), "kp"_a = 0.0, "kd"_a = 0.0,
          "mask"_a = std::vector<bool>(3, true),
          "The CoM's acceleration [m/s^2] driven to position c* (3,) [m] (None: the CoM at the "
          "last compute, or at q0), kp >= 0 [1/s^2], kd >= 0 [1/s], mask of x, y, z.\n\n"
          "Raises:\n    InvalidInputError: a bad position, gain or mask.")
      .def_prop_ro(
          "position", [](const ComAccelerationTask& t) { return Eigen::Vector3d(t.position()); },
          "c* (3,) [m].")
      .def_prop_ro(
          "velocity", [](const ComAccelerationTask& t) { return Eigen::Vector3d(t.velocity()); },
          "c_dot* (3,) [m/s].")
      .def_prop_ro(
          "acceleration",
          [](const ComAccelerationTask& t) { return Eigen::Vector3d(t.acceleration()); },
          "a_ref (3,) [m/s^2].")
      .def_prop_ro("kp", &ComAccelerationTask::kp, "kp [1/s^2].")
      .def_prop_ro("kd", &ComAccelerationTask::kd, "kd [1/s].")
      .def(
          "set_target",
          [](ComAccelerationTask& t, arg::Array position, arg::Array velocity,
             arg::Array acceleration) {
            t.setTarget(arg::fixed<3>(position.h, "position"),
                        arg::fixed<3>(velocity.h, "velocity"),
                        arg::fixed<3>(acceleration.h, "acceleration"));
          },
          "position"_a, "velocity"_a = Eigen::Vector3d::Zero(),
          "acceleration"_a = Eigen::Vector3d::Zero(),
          "Sets c* [m], c_dot* [m/s], a_ref [m/s^2].\n\n"
          "Raises:\n    InvalidInputError: a value not finite (nothing changed).")
      .def(
          "set_gains",
          [](ComAccelerationTask& t, arg::Real kp, arg::Real kd) {
            t.setGains(arg::real(kp, "kp"), arg::real(kd, "kd"));
          },
          "kp"_a, "kd"_a,
          "Sets kp [1/s^2] and kd [1/s].\n\n"
          "Raises:\n    InvalidInputError: a gain < 0 or not finite (nothing changed).");

  nb::class_<PostureAccelerationTask, DynamicsTask>(
      m, "PostureAccelerationTask",
      "[I_j 0] x = -kp difference(q*, q)_j - kd v_j over the task's joints.")
      .def(
          "__init__",
          [](PostureAccelerationTask* self, arg::Name name, arg::DynamicsObject dynamics,
             arg::OptionalArray target, arg::Real kp, arg::Real kd, arg::Names joints) {
            std::optional<VectorXd> q;
            if (!target.h.is_none()) q = arg::vector(target.h, "target");
            new (self) PostureAccelerationTask(arg::name(name, "a task name"),
                                               dynamicsArgument(dynamics), q, arg::real(kp, "kp"),
                                               arg::real(kd, "kd"), arg::names(joints.h, "joints"));
          },
          "name"_a, "dynamics"_a, "target"_a = nb::none(), "kp"_a = 0.0, "kd"_a = 0.0,
          "joints"_a = std::vector<std::string>{},
          "The joints' accelerations [rad/s^2, m/s^2] driven to target (nq,) (None: q0), kp "
          ">= 0 [1/s^2], kd >= 0 [1/s]; joints: [] for every actuated joint.\n\n"
          "Raises:\n    UnknownNameError: no such joint.\n"
          "    InvalidInputError: a bad target or gain, a repeated joint.")
      .def_prop_ro(
          "v_indices",
          [](const PostureAccelerationTask& t) { return Eigen::VectorXi(t.vIndices()); },
          "Indices in v of the task's rows.")
      .def_prop_rw(
          "target", [](const PostureAccelerationTask& t) { return VectorXd(t.target()); },
          [](PostureAccelerationTask& t, arg::Array q) { t.setTarget(arg::vector(q, "target")); },
          "q* (nq,), normalised; set: validated like a configuration (InvalidInputError).")
      .def_prop_ro("kp", &PostureAccelerationTask::kp, "kp [1/s^2].")
      .def_prop_ro("kd", &PostureAccelerationTask::kd, "kd [1/s].")
      .def(
          "set_gains",
          [](PostureAccelerationTask& t, arg::Real kp, arg::Real kd) {
            t.setGains(arg::real(kp, "kp"), arg::real(kd, "kd"));
          },
          "kp"_a, "kd"_a,
          "Sets kp [1/s^2] and kd [1/s].\n\n"
          "Raises:\n    InvalidInputError: a gain < 0 or not finite (nothing changed).");

  nb::class_<ForceRegularisationTask, DynamicsTask>(
      m, "ForceRegularisationTask",
      "[0 I] x = f_ref: the contact forces towards the dynamics' references.")
      .def(
          "__init__",
          [](ForceRegularisationTask* self, arg::Name name, arg::DynamicsObject dynamics) {
            new (self)
                ForceRegularisationTask(arg::name(name, "a task name"), dynamicsArgument(dynamics));
          },
          "name"_a, "dynamics"_a,
          "Every contact force towards its reference [N, N.m] (set_force_reference).\n\n"
          "Raises:\n    InvalidInputError: no dynamics, no contacts.");
}
