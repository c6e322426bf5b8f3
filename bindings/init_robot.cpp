// smoothstack::Robot (Pinocchio's C++ model and data). Placements cross as 4 x 4 homogeneous
// matrices; the Python class smoothstack.Robot adds pin.SE3 and example-robot-data on top.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/map.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cmath>

#include "arguments.hpp"
#include "bindings.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/robot.hpp"

using namespace nb::literals;

namespace {
pinocchio::ReferenceFrame referenceFrame(const std::string& name) {
  if (name == "local") return pinocchio::LOCAL;
  if (name == "world") return pinocchio::WORLD;
  if (name == "local_world_aligned") return pinocchio::LOCAL_WORLD_ALIGNED;
  throw smoothstack::InvalidInput(
      "reference frame must be 'local', 'world' or "
      "'local_world_aligned', got '" +
      name + "'");
}

// A read-only array of a copy (what the package hands out for the model's constant tables).
template <class V>
nb::object readOnly(V values) {
  nb::object out = nb::cast(std::move(values));
  out.attr("flags").attr("writeable") = false;
  return out;
}
}  // namespace

void init_robot(nb::module_& m) {
  using namespace smoothstack;
  using Matrix4d = Eigen::Matrix4d;

  nb::class_<Robot>(m, "Robot",
                    "A robot model on Pinocchio's C++ library, updated once per control step "
                    "for every task that reads it.")
      .def(
          "__init__",
          [](Robot* self, const std::string& urdf, const std::string& srdf, bool free_flyer,
             const std::string& reference, const std::vector<std::string>& locked_joints,
             const std::string& name, arg::Flag rotor_parameters, arg::OptionalArray armature) {
            RobotDescription d;
            d.urdf = urdf;
            d.srdf = srdf;
            d.free_flyer = free_flyer;
            d.reference = reference;
            d.locked_joints = locked_joints;
            d.name = name;
            d.rotor_parameters = arg::flag(rotor_parameters, "rotor_parameters");
            if (!armature.h.is_none()) d.armature = arg::vector(armature.h, "armature");
            new (self) Robot(d);
          },
          "urdf"_a, "srdf"_a = "", "free_flyer"_a = false, "reference"_a = "half_sitting",
          "locked_joints"_a = std::vector<std::string>{}, "name"_a = "",
          "rotor_parameters"_a = true, "armature"_a = nb::none(),
          "Builds the model from a URDF and an optional SRDF.\n\n"
          "Args:\n    urdf: The URDF, a path or the XML text.\n"
          "    srdf: The SRDF (path or XML) of the reference configurations; '': none.\n"
          "    free_flyer: Whether to add a free-flyer root joint.\n"
          "    reference: The SRDF configuration that becomes q0 (the neutral one if it is '' or "
          "'half_sitting' and the SRDF has none of that name).\n"
          "    locked_joints: Joints removed from the model at their value in q0.\n"
          "    name: The robot's name ('': the model's).\n"
          "    rotor_parameters: Whether the SRDF's rotor parameters (<rotor_params>: rotor "
          "inertia I_r and gear ratio n per joint) set the armature I_r n^2 of their joints.\n"
          "    armature: The armature of each actuated velocity coordinate (v_indices order, "
          "after locking; one entry: all of them) [kg.m^2 or kg], finite and >= 0, instead of "
          "the SRDF's; None: the SRDF's.\n\n"
          "Raises:\n    InvalidInputError: a file not found, a model that cannot be read, bad "
          "rotor parameters or armature.\n"
          "    UnknownNameError: an unknown locked joint or reference configuration.")
      .def_prop_ro("nq", &Robot::nq, "Dimension of the configuration q.")
      .def_prop_ro("nv", &Robot::nv, "Dimension of the tangent space (velocities).")
      .def_prop_ro("name", &Robot::name, "The robot's name.")
      .def_prop_ro("free_flyer", &Robot::freeFlyer, "Whether the root joint is a free flyer.")
      .def_prop_ro(
          "q0", [](const Robot& r) { return VectorXd(r.q0()); },
          "The default configuration (reference configuration or neutral), a copy.")
      .def("_set_q0", &Robot::setQ0, "q0"_a,
           "Replaces the default configuration (nq,).\n\n"
           "Raises:\n    InvalidInputError: a bad configuration.")
      .def_prop_ro(
          "armature", [](const Robot& r) { return readOnly(r.armature()); },
          "The armature of every velocity coordinate (nv,) [kg.m^2 or kg; 0 on a free-flyer "
          "root], read-only: the motors' inertia at the joints, on the diagonal of the mass "
          "matrix of InverseDynamics (Pinocchio's crba adds it).")
      .def_prop_ro("configurations", &Robot::configurations,
                   "The SRDF reference configurations, name -> q (copies).")
      .def_prop_rw("quaternion_tolerance", &Robot::quaternionTolerance,
                   &Robot::setQuaternionTolerance,
                   "Largest accepted | ||quat|| - 1 | of the quaternions of a configuration.")
      .def_prop_ro("joint_names", &Robot::jointNames,
                   "The actuated joints, in model order (no universe, no free-flyer root).")
      .def_prop_ro(
          "q_indices",
          [](const Robot& r) { return readOnly(r.qIndices().cast<Eigen::Index>().eval()); },
          "Indices in q of the actuated joints' coordinates (read-only, model order).")
      .def_prop_ro(
          "v_indices",
          [](const Robot& r) { return readOnly(r.vIndices().cast<Eigen::Index>().eval()); },
          "Indices in v of the actuated joints' velocities (read-only, model order).")
      .def_prop_ro(
          "lower_limits", [](const Robot& r) { return readOnly(r.lowerLimits()); },
          "Lower position limits of the actuated joints, over q[q_indices] (m or rad).")
      .def_prop_ro(
          "upper_limits", [](const Robot& r) { return readOnly(r.upperLimits()); },
          "Upper position limits of the actuated joints, over q[q_indices] (m or rad).")
      .def_prop_ro(
          "velocity_limits", [](const Robot& r) { return readOnly(r.velocityLimits()); },
          "Velocity limits of the actuated joints, over v[v_indices] (m/s or rad/s).")
      .def_prop_ro(
          "effort_limits", [](const Robot& r) { return readOnly(r.effortLimits()); },
          "Effort limits of the actuated joints, over v[v_indices] (N or N.m).")
      .def(
          "velocity_bounds",
          [](const Robot& r, arg::Array q, arg::Real dt, arg::Real margin, arg::Real gain,
             arg::Real acceleration) {
            const arg::VectorArray qa = arg::vectorView(q.h, "q");
            const LimitOptions o{arg::real(margin, "margin"), arg::real(gain, "gain"),
                                 arg::real(acceleration, "acceleration")};
            VectorXd lo(r.nv()), hi(r.nv());
            r.velocityBounds(arg::map(qa), arg::real(dt, "dt"), o, lo, hi);
            return nb::make_tuple(lo, hi);
          },
          "q"_a, "dt"_a, "margin"_a = smoothstack::LimitOptions{}.margin,
          "gain"_a = smoothstack::LimitOptions{}.gain,
          "acceleration"_a = smoothstack::LimitOptions{}.acceleration,
          "The bounds on qdot that a Stack enforces at q.\n\n"
          "For a joint with position limits [q-, q+] (revolute or prismatic), at the distance "
          "d = q+ - margin - q to its upper limit: u = min(v_max, gain d / dt, sqrt(2 a d)) "
          "(d >= 0), u = max(-v_max, gain d / dt) (d < 0), and the mirror for the lower bound: "
          "with q + dt qdot, a joint inside its range never leaves it and one outside comes "
          "back at bounded speed; continuous in q, never infeasible (lower <= upper). "
          "Free-flyer and continuous joints: +-velocity limit (+-inf where the model has "
          "none).\n\n"
          "Args:\n    q: Configuration (nq,).\n    dt: Control period [s], > 0.\n"
          "    margin: Distance kept from the position limits [rad or m], >= 0.\n"
          "    gain: In (0, 1].\n"
          "    acceleration: Braking deceleration a [rad/s^2], > 0 (inf: none).\n\n"
          "Returns:\n    (lower, upper), each (nv,) [rad/s or m/s].\n\n"
          "Raises:\n    InvalidInputError: a bad q or setting.")
      .def_prop_ro(
          "frame_names",
          [](const Robot& r) {
            std::vector<std::string> out;
            for (const auto& f : r.model().frames) out.push_back(f.name);
            return out;
          },
          "Every frame of the model, by id.")
      .def(
          "joint_id", [](const Robot& r, const std::string& n) { return Index(r.jointId(n)); },
          "name"_a,
          "The Pinocchio joint id of a joint.\n\n"
          "Raises:\n    UnknownNameError: no such joint (with close matches).")
      .def(
          "joint_q_index",
          [](const Robot& r, const std::string& n) {
            return Index(r.model().joints[r.jointId(n)].idx_q());
          },
          "name"_a,
          "Index in q of the first coordinate of a joint.\n\n"
          "Raises:\n    UnknownNameError: no such joint.")
      .def(
          "joint_v_index",
          [](const Robot& r, const std::string& n) {
            return Index(r.model().joints[r.jointId(n)].idx_v());
          },
          "name"_a,
          "Index in v of the first velocity of a joint.\n\n"
          "Raises:\n    UnknownNameError: no such joint.")
      .def(
          "joint_nq",
          [](const Robot& r, const std::string& n) {
            return Index(r.model().joints[r.jointId(n)].nq());
          },
          "name"_a,
          "Number of configuration coordinates of a joint (2 for a continuous joint: cos, "
          "sin).\n\n"
          "Raises:\n    UnknownNameError: no such joint.")
      .def(
          "_frame_id", [](const Robot& r, const std::string& n) { return Index(r.frameId(n)); },
          "name"_a,
          "The Pinocchio id of a frame.\n\n"
          "Raises:\n    UnknownNameError: no such frame (with close matches).")
      .def("_check_frame_id", &Robot::checkFrameId, "id"_a,
           "Checks a frame id.\n\nRaises:\n    InvalidInputError: out of range.")
      .def(
          "validate_configuration",
          [](const Robot& r, arg::Array q, arg::Name what) {
            const std::string w = arg::name(what, "what");
            VectorXd out = arg::vector(q.h, w);
            r.validateConfiguration(out, w.c_str());
            pinocchio::normalize(r.model(), out);
            return out;
          },
          "q"_a, "what"_a = "q",
          "A normalized copy of q (nq,) after checking it.\n\n"
          "Args:\n    q: The configuration (nq,).\n    what: Its name in the error message.\n\n"
          "Raises:\n    InvalidInputError: not of shape (nq,), not finite, or a quaternion (unit "
          "complex) off the unit sphere by more than quaternion_tolerance.")
      .def(
          "update",
          [](Robot& r, arg::Array q) {
            const arg::VectorArray a = arg::vectorView(q.h, "q");
            nb::gil_scoped_release release;
            r.update(arg::map(a));
          },
          "q"_a,
          "Computes the kinematics at q (nq,) once for every task (joint placements and "
          "Jacobians, frame placements; the CoM on request). A bit-identical q is skipped.\n\n"
          "Raises:\n    InvalidInputError: a bad q; the robot is then left unchanged.")
      .def(
          "integrate",
          [](const Robot& r, arg::Array q, arg::Array v, arg::Real dt) {
            const arg::VectorArray qa = arg::vectorView(q.h, "q"), va = arg::vectorView(v.h, "v");
            return arg::newVector(r.integrate(arg::map(qa), arg::map(va), arg::real(dt, "dt")));
          },
          "q"_a, "v"_a, "dt"_a = 1.0,
          "The configuration q (+) v dt (nq,), a new one, as pin.integrate.\n\n"
          "Args:\n    q: A configuration (nq,).\n    v: A velocity (nv,) [rad/s, m/s].\n"
          "    dt: The time it is applied for [s].\n\n"
          "Raises:\n    InvalidInputError: a bad q, v or dt.")
      .def(
          "difference",
          [](const Robot& r, arg::Array q0, arg::Array q1) {
            const arg::VectorArray a = arg::vectorView(q0.h, "q0"), b = arg::vectorView(q1.h, "q1");
            return r.difference(arg::map(a), arg::map(b));
          },
          "q0"_a, "q1"_a,
          "The tangent vector v (nv,) with integrate(q0, v, 1) = q1 (rad, m), as "
          "pin.difference.\n\n"
          "Raises:\n    InvalidInputError: a bad q0 or q1.")
      .def("neutral", &Robot::neutral, "The neutral configuration (nq,) of the model.")
      .def_prop_ro("is_updated", &Robot::isUpdated,
                   "Whether update() has been called (the kinematic queries are valid).")
      .def_prop_ro("revision", &Robot::revision,
                   "Counts the kinematic recomputations; changes whenever the data changes.")
      .def_prop_ro(
          "q",
          [](const Robot& r) -> nb::object {
            if (!r.isUpdated()) return nb::none();
            return nb::cast(VectorXd(r.q()));
          },
          "The configuration of the last update (normalized copy), or None.")
      .def(
          "_frame_placement",
          [](const Robot& r, Index id) {
            r.checkFrameId(id);
            return Matrix4d(r.framePlacement(pinocchio::FrameIndex(id)).toHomogeneousMatrix());
          },
          "id"_a,
          "The placement of frame id in the world at the last update (4 x 4 homogeneous, m).\n\n"
          "Raises:\n    InvalidInputError: a bad id.\n    NotUpdatedError: before update().")
      .def(
          "_frame_jacobian",
          [](const Robot& r, Index id, const std::string& rf) {
            r.checkFrameId(id);
            MatrixXd J(6, r.nv());
            r.frameJacobian(pinocchio::FrameIndex(id), referenceFrame(rf), J);
            return J;
          },
          "id"_a, "reference"_a,
          "The Jacobian (6, nv) of frame id at the last update, in reference 'local', 'world' "
          "or 'local_world_aligned' (linear rows first).\n\n"
          "Raises:\n    InvalidInputError: a bad id or reference.\n"
          "    NotUpdatedError: before update().")
      .def(
          "com", [](const Robot& r) { return Eigen::Vector3d(r.com()); },
          "The centre of mass in the world (3,) (m), computed once per update.")
      .def(
          "com_jacobian", [](const Robot& r) { return MatrixXd(r.comJacobian()); },
          "The CoM Jacobian dc/dv in the world (3, nv) (m per unit of v), computed once per "
          "update.");
}
