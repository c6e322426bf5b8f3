// The tasks of inequality rows on a robot: CollisionTask (a CollisionModel's damper rows),
// FramePositionBoundTask (a frame kept in a box or a half-space) and ComPolygonTask (the CoM
// above a support polygon).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <limits>

#include "arguments.hpp"
#include "bindings.hpp"
#include "se3.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/tasks/collision_task.hpp"
#include "smoothstack/tasks/com_polygon_task.hpp"
#include "smoothstack/tasks/frame_position_bound_task.hpp"

using namespace nb::literals;

namespace {
// A (3,) bound: None is every side unbounded (-inf for lower, +inf for upper).
Eigen::Vector3d bound3(nb::handle h, const char* what, double none) {
  if (h.is_none()) return Eigen::Vector3d::Constant(none);
  const Eigen::VectorXd v = arg::vector(h, what);
  if (v.size() != 3) {
    throw smoothstack::InvalidInput(std::string(what) + " must have 3 entries (x, y, z), got " +
                                    std::to_string(v.size()));
  }
  return v;
}
}  // namespace

void init_inequality_tasks(nb::module_& m) {
  using namespace smoothstack;
  constexpr double inf = std::numeric_limits<double>::infinity();

  nb::class_<CollisionTask, Task>(
      m, "CollisionTask", nb::is_weak_referenceable(),
      "Collision avoidance as a task of inequality rows: at each step, one velocity-damper row "
      "per pair of the collision model within `influence` (m),\n\n"
      "    n^T (J2(p2) - J1(p1)) qdot >= -gain r / (1 - r) - n^T v   [m/s],\n"
      "    r = (d - safety) / (influence - safety),\n\n"
      "v the obstacle's velocity (0 for a self pair or a still obstacle): 0 at d = safety, the "
      "linear damper's slope -gain / (influence - safety) there (pushing apart below it), -inf "
      "as the pair comes into reach, so a row always enters inactive, whatever the approach "
      "speed, and the law stays continuous. The task has `capacity` rows; the pairs in reach "
      "fill them in pair order, the rest are free rows (never active); with more pairs in reach "
      "than rows, the most restrictive bounds are kept (the closest pairs, and obstacles coming "
      "fastest). Put it above the tasks it must override (level 0 or just below the robot's "
      "limits).")
      .def(
          "__init__",
          [](CollisionTask* self, arg::Name name, arg::RobotObject robot, arg::Any collision,
             arg::Int capacity, arg::Real safety, arg::Real influence, arg::Real gain,
             arg::Name pairs) {
            new (self) CollisionTask(
                arg::name(name, "a task name"),
                arg::shared<Robot>(robot.h, "robot must be a smoothstack.Robot"),
                arg::shared<CollisionModel>(collision.h,
                                            "collision must be a smoothstack.CollisionModel"),
                static_cast<Index>(arg::atLeast(capacity.h, "capacity", 1)),
                arg::real(safety, "safety"), arg::real(influence, "influence"),
                arg::real(gain, "gain"), collisionPairsFromString(arg::name(pairs, "pairs")));
          },
          "name"_a, "robot"_a, "collision"_a, "capacity"_a = 16, "safety"_a = 0.01,
          "influence"_a = 0.05, "gain"_a = 0.5, "pairs"_a = "all",
          "Args:\n    name: Unique name in a stack.\n"
          "    robot: The smoothstack.Robot the model was made for (the stack updates it).\n"
          "    collision: A smoothstack.CollisionModel of that robot (its obstacles may move).\n"
          "    capacity: Rows of the task (pairs in reach at once), >= 1.\n"
          "    safety: Distance d_s kept [m].\n    influence: Distance d_i where a pair's row "
          "appears [m], > safety.\n    gain: Approach speed allowed at d_i [m/s], >= 0.\n"
          "    pairs: The model's pairs taken: 'all', 'self' (self-collision) or 'obstacles'.\n\n"
          "Raises:\n    InvalidInputError: a model of another robot, or bad settings.")
      .def_prop_ro(
          "pairs", [](const CollisionTask& t) { return std::string(toString(t.pairs())); },
          "The pairs taken: 'all', 'self' or 'obstacles'.")
      .def(
          "update",
          [](CollisionTask& t) {
            nb::gil_scoped_release release;
            t.update(0.0);
          },
          "Recomputes the distances and the rows at the robot's last update (the stack does it "
          "each step).\n\nRaises:\n    NotUpdatedError: before the robot's first update.")
      .def_prop_ro("safety", &CollisionTask::safety, "d_s [m].")
      .def_prop_ro("influence", &CollisionTask::influence, "d_i [m].")
      .def_prop_ro("gain", &CollisionTask::gain, "Approach speed allowed at d_i [m/s].")
      .def(
          "set_settings",
          [](CollisionTask& t, arg::Real safety, arg::Real influence, arg::Real gain) {
            t.setSettings(arg::real(safety, "safety"), arg::real(influence, "influence"),
                          arg::real(gain, "gain"));
          },
          "safety"_a, "influence"_a, "gain"_a, "Sets the three, validated first.")
      .def_prop_ro("pairs_in_reach", &CollisionTask::pairsInReach,
                   "Pairs within influence at the last step (rows used: at most capacity).")
      .def_prop_ro("smallest_distance", &CollisionTask::smallestDistance,
                   "The smallest distance over the pairs in reach at the last step [m] (inf: "
                   "none in reach).")
      .def_prop_ro(
          "row_pairs",
          [](const CollisionTask& t) {
            std::vector<std::tuple<std::string, std::string>> names;
            for (std::size_t p : t.rowPairs()) {
              names.emplace_back(t.model().firstName(p), t.model().secondName(p));
            }
            return names;
          },
          "The pair (first, second geometry names) of each row used at the last step.");

  nb::class_<FramePositionBoundTask, Task>(
      m, "FramePositionBoundTask", nb::is_weak_referenceable(),
      "A frame's position kept in a box of a placement `region` (world): with y = R^T (p - o) "
      "its coordinates there [m], lower <= y <= upper (+-inf or None: no bound on that side; "
      "one bounded side is a half-space, e.g. the hand above a table: a region on the table "
      "top with lower z = 0). Three inequality rows, a velocity damper continuous in q:\n\n"
      "    -gain (y - lower) <= R^T J_p qdot <= gain (upper - y)   [m/s],\n\n"
      "J_p the frame's linear Jacobian in world axes. With gain dt < 1 the frame stays inside "
      "(to the linearisation error of a step); outside, it comes back at gain times its "
      "distance.")
      .def(
          "__init__",
          [](FramePositionBoundTask* self, arg::Name name, arg::RobotObject robot, arg::Name frame,
             arg::Any region, arg::OptionalArray lower, arg::OptionalArray upper, arg::Real gain) {
            new (self) FramePositionBoundTask(
                arg::name(name, "a task name"),
                arg::shared<Robot>(robot.h, "robot must be a smoothstack.Robot"),
                arg::name(frame, "a frame name"),
                region.h.is_none() ? pinocchio::SE3::Identity()
                                   : placementArgument(region.h, "region"),
                bound3(lower.h, "lower", -inf), bound3(upper.h, "upper", inf),
                arg::real(gain, "gain"));
          },
          "name"_a, "robot"_a, "frame"_a, "region"_a = nb::none(), "lower"_a = nb::none(),
          "upper"_a = nb::none(), "gain"_a = 1.0,
          "Args:\n    name: Unique name in a stack.\n    robot: A smoothstack.Robot.\n"
          "    frame: The frame whose origin is bounded.\n"
          "    region: The box's placement (pinocchio.SE3 or 4 x 4, world); None: the world.\n"
          "    lower: (3,) lower bounds of y [m], -inf for none; None: none.\n"
          "    upper: (3,) upper bounds of y [m], +inf for none; None: none.\n"
          "    gain: 1/s, >= 0.\n\n"
          "Raises:\n    UnknownNameError: no such frame.\n"
          "    InvalidInputError: a bad region, lower > upper, NaN bounds, a bad gain.")
      .def_prop_ro("frame", &FramePositionBoundTask::frame, "The frame's name.")
      .def(
          "update", [](FramePositionBoundTask& t) { t.update(0.0); },
          "Recomputes y and the rows at the robot's last update (the stack does it each step).\n\n"
          "Raises:\n    NotUpdatedError: before the robot's first update.")
      .def_prop_rw(
          "region", [](const FramePositionBoundTask& t) { return homogeneous(t.region()); },
          [](FramePositionBoundTask& t, arg::Any region) {
            t.setRegion(placementArgument(region.h, "region"));
          },
          "The box's placement (4 x 4, world); set: a pinocchio.SE3 or 4 x 4, validated.")
      .def_prop_ro(
          "position_bounds",
          [](const FramePositionBoundTask& t) {
            return std::make_tuple(Eigen::Vector3d(t.lower()), Eigen::Vector3d(t.upper()));
          },
          "(lower, upper), the position bounds (3,) each [m]; the rows' own bounds on C qdot "
          "[m/s] are the task's lower and upper.")
      .def(
          "set_position_bounds",
          [](FramePositionBoundTask& t, arg::OptionalArray lower, arg::OptionalArray upper) {
            t.setBounds(bound3(lower.h, "lower", -inf), bound3(upper.h, "upper", inf));
          },
          "lower"_a, "upper"_a, "Sets both position bounds (None: unbounded), validated first.")
      .def_prop_rw(
          "gain", &FramePositionBoundTask::gain,
          [](FramePositionBoundTask& t, arg::Real g) { t.setGain(arg::real(g, "gain")); },
          "1/s, finite and >= 0.")
      .def_prop_ro(
          "position", [](const FramePositionBoundTask& t) { return Eigen::Vector3d(t.position()); },
          "y at the last step [m, region coordinates].");

  nb::class_<ComPolygonTask, Task>(
      m, "ComPolygonTask", nb::is_weak_referenceable(),
      "The centre of mass kept above a convex polygon of the ground (a support polygon), "
      "shrunk by `margin` [m]: one row per edge i (outward unit normal n_i, vertex v_i), a "
      "velocity damper continuous in q,\n\n"
      "    n_i^T J_xy qdot <= gain (n_i^T v_i - margin - n_i^T c)   [m/s],\n\n"
      "c the CoM's (x, y) in the world, J_xy its Jacobian's first two rows. Outside, the CoM "
      "comes back at gain times its distance; a margin the polygon cannot hold makes the rows "
      "conflict, and the level gets its least violation.")
      .def(
          "__init__",
          [](ComPolygonTask* self, arg::Name name, arg::RobotObject robot, arg::Array vertices,
             arg::Real margin, arg::Real gain) {
            new (self)
                ComPolygonTask(arg::name(name, "a task name"),
                               arg::shared<Robot>(robot.h, "robot must be a smoothstack.Robot"),
                               arg::matrix(vertices, "vertices"), arg::real(margin, "margin"),
                               arg::real(gain, "gain"));
          },
          "name"_a, "robot"_a, "vertices"_a, "margin"_a = 0.0, "gain"_a = 1.0,
          "Args:\n    name: Unique name in a stack.\n    robot: A smoothstack.Robot.\n"
          "    vertices: (k, 2), k >= 3, the polygon's vertices in the world's xy plane [m], "
          "strictly convex and counterclockwise.\n    margin: m, >= 0.\n    gain: 1/s, >= 0.\n\n"
          "Raises:\n    InvalidInputError: a polygon that is not strictly convex and "
          "counterclockwise, NaN, a bad margin or gain.")
      .def(
          "update", [](ComPolygonTask& t) { t.update(0.0); },
          "Recomputes the rows at the robot's last update (the stack does it each step).\n\n"
          "Raises:\n    NotUpdatedError: before the robot's first update.")
      .def_prop_rw(
          "vertices", [](const ComPolygonTask& t) { return MatrixXd(t.vertices()); },
          [](ComPolygonTask& t, arg::Array v) { t.setVertices(arg::matrix(v, "vertices")); },
          "The polygon (k, 2) [m]; set: as many vertices, validated first (a moving support).")
      .def_prop_rw(
          "margin", &ComPolygonTask::margin,
          [](ComPolygonTask& t, arg::Real v) { t.setMargin(arg::real(v, "margin")); },
          "m, finite and >= 0.")
      .def_prop_rw(
          "gain", &ComPolygonTask::gain,
          [](ComPolygonTask& t, arg::Real g) { t.setGain(arg::real(g, "gain")); },
          "1/s, finite and >= 0.")
      .def_prop_ro(
          "edge_distances", [](const ComPolygonTask& t) { return VectorXd(t.edgeDistances()); },
          "n_i^T v_i - margin - n_i^T c per edge at the last step [m] (>= 0 inside).");
}
