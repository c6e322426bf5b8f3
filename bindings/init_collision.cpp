// smoothstack::CollisionModel: collision distances of a robot (self and with obstacles) and
// the velocity-damper rows. Placements cross as 4 x 4 homogeneous matrices (world, m).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include "arguments.hpp"
#include "bindings.hpp"
#include "se3.hpp"
#include "smoothstack/collision.hpp"
#include "smoothstack/errors.hpp"

using namespace nb::literals;

namespace {

// One pair in reach, with its geometries' names (copied: valid after the model changes).
struct PairDistanceView {
  std::string first, second;
  double distance;
  Eigen::Vector3d p1, p2, normal;
};

std::vector<std::string> links(arg::Names h) {
  return h.h.is_none() ? std::vector<std::string>{} : arg::names(h.h, "links");
}

std::vector<PairDistanceView> views(const smoothstack::CollisionModel& m,
                                    const std::vector<smoothstack::PairDistance>& ds) {
  std::vector<PairDistanceView> out;
  out.reserve(ds.size());
  for (const auto& d : ds) {
    out.push_back({m.firstName(d.pair), m.secondName(d.pair), d.distance, d.p1, d.p2, d.normal});
  }
  return out;
}

}  // namespace

void init_collision(nb::module_& m) {
  using namespace smoothstack;
  using Matrix4d = Eigen::Matrix4d;

  nb::class_<PairDistanceView>(m, "PairDistance",
                               "The distance of one pair of geometries in reach (m, world).")
      .def_ro("first", &PairDistanceView::first, "The first geometry's name.")
      .def_ro("second", &PairDistanceView::second,
              "The second geometry's name (the obstacle in a robot-obstacle pair).")
      .def_ro("distance", &PairDistanceView::distance, "m; negative when penetrating.")
      .def_ro("p1", &PairDistanceView::p1, "Witness point on the first geometry (3,).")
      .def_ro("p2", &PairDistanceView::p2, "Witness point on the second geometry (3,).")
      .def_ro("normal", &PairDistanceView::normal, "Unit normal from the first to the second.")
      .def(
          "__repr__",
          [](const PairDistanceView& v) {
            return "PairDistance('" + v.first + "', '" + v.second + "', " +
                   std::to_string(v.distance) + ")";
          },
          "PairDistance('first', 'second', distance).");

  nb::class_<CollisionModel>(
      m, "CollisionModel",
      "Collision distances of a robot's geometries (self pairs, minus the SRDF's disabled "
      "pairs; without an SRDF, minus adjacent links) and with obstacles in the world, and the "
      "velocity-damper rows c qdot >= -gain (d - safety) / (influence - safety) [m/s] with "
      "c = n^T (J2(p2) - J1(p1)). Meshes are used as their convex hulls. See "
      "docs/architecture.md, 'Collision distances'.")
      .def(
          "__init__",
          [](CollisionModel* self, arg::RobotObject robot, arg::Name urdf, arg::Name srdf,
             arg::Names package_dirs) {
            CollisionDescription d;
            d.urdf = arg::name(urdf, "urdf");
            if (!srdf.h.is_none()) d.srdf = arg::name(srdf, "srdf");
            if (!package_dirs.h.is_none())
              d.package_dirs = arg::names(package_dirs.h, "package_dirs");
            new (self)
                CollisionModel(arg::shared<Robot>(robot.h, "robot must be a smoothstack.Robot"), d);
          },
          "robot"_a, "urdf"_a, "srdf"_a = nb::none(), "package_dirs"_a = nb::none(),
          "Reads the URDF's (path or XML) collision geometry for `robot`; `srdf` (path or XML, "
          "optional) disables pairs; `package_dirs` hold the `package://` meshes.")
      .def(
          "add_sphere",
          [](CollisionModel& c, arg::Name name, arg::Real radius, arg::Any M, arg::Names on) {
            c.addSphere(arg::name(name, "an obstacle name"), arg::real(radius, "radius"),
                        placementArgument(M.h), links(on));
          },
          "name"_a, "radius"_a, "placement"_a, "links"_a = nb::none(),
          "A sphere (radius m) at a placement (4 x 4); paired with every robot geometry, or "
          "with those of `links`.")
      .def(
          "add_box",
          [](CollisionModel& c, arg::Name name, arg::Array size, arg::Any M, arg::Names on) {
            c.addBox(arg::name(name, "an obstacle name"), arg::fixed<3>(size.h, "size"),
                     placementArgument(M.h), links(on));
          },
          "name"_a, "size"_a, "placement"_a, "links"_a = nb::none(),
          "A box of full side lengths `size` (3,) m, centred at the placement.")
      .def(
          "add_capsule",
          [](CollisionModel& c, arg::Name name, arg::Real radius, arg::Real length, arg::Any M,
             arg::Names on) {
            c.addCapsule(arg::name(name, "an obstacle name"), arg::real(radius, "radius"),
                         arg::real(length, "length"), placementArgument(M.h), links(on));
          },
          "name"_a, "radius"_a, "length"_a, "placement"_a, "links"_a = nb::none(),
          "A capsule: a segment of `length` m along the placement's z axis, radius m.")
      .def(
          "add_cylinder",
          [](CollisionModel& c, arg::Name name, arg::Real radius, arg::Real length, arg::Any M,
             arg::Names on) {
            c.addCylinder(arg::name(name, "an obstacle name"), arg::real(radius, "radius"),
                          arg::real(length, "length"), placementArgument(M.h), links(on));
          },
          "name"_a, "radius"_a, "length"_a, "placement"_a, "links"_a = nb::none(),
          "A cylinder of `radius` and `length` m along the placement's z axis, centred.")
      .def(
          "add_half_space",
          [](CollisionModel& c, arg::Name name, arg::Array normal, arg::Real offset, arg::Any M,
             arg::Names on) {
            const pinocchio::SE3 at =
                M.h.is_none() ? pinocchio::SE3::Identity() : placementArgument(M.h);
            c.addHalfSpace(arg::name(name, "an obstacle name"), arg::fixed<3>(normal.h, "normal"),
                           arg::real(offset, "offset"), at, links(on));
          },
          "name"_a, "normal"_a, "offset"_a, "placement"_a = nb::none(), "links"_a = nb::none(),
          "The solid half-space {x : normal . x <= offset} (in the placement's frame).")
      .def(
          "add_mesh",
          [](CollisionModel& c, arg::Name name, arg::Name path, arg::Any M,
             arg::OptionalArray scale, arg::Names on) {
            const Eigen::Vector3d k =
                scale.h.is_none() ? Eigen::Vector3d::Ones() : arg::fixed<3>(scale.h, "scale");
            c.addMesh(arg::name(name, "an obstacle name"), arg::name(path, "a mesh path"),
                      placementArgument(M.h), k, links(on));
          },
          "name"_a, "path"_a, "placement"_a, "scale"_a = nb::none(), "links"_a = nb::none(),
          "A mesh file, scaled per axis, used as its convex hull.")
      .def(
          "set_obstacle_placement",
          [](CollisionModel& c, arg::Name name, arg::Any M) {
            c.setObstaclePlacement(arg::name(name, "an obstacle name"), placementArgument(M.h));
          },
          "name"_a, "placement"_a, "Moves an obstacle (4 x 4 placement in the world).")
      .def(
          "set_obstacle_velocity",
          [](CollisionModel& c, arg::Name name, arg::Array v) {
            c.setObstacleVelocity(arg::name(name, "an obstacle name"),
                                  arg::fixed<3>(v.h, "velocity"));
          },
          "name"_a, "velocity"_a,
          "An obstacle's linear velocity in the world (3,) m/s (default 0): the collision rows "
          "then make the robot give way to it. Moving its placement is the caller's.")
      .def(
          "obstacle_velocity",
          [](const CollisionModel& c, arg::Name name) {
            return Eigen::Vector3d(c.obstacleVelocity(arg::name(name, "an obstacle name")));
          },
          "name"_a, "An obstacle's linear velocity (3,) m/s.")
      .def(
          "obstacle_placement",
          [](const CollisionModel& c, arg::Name name) {
            return homogeneous(c.obstaclePlacement(arg::name(name, "an obstacle name")));
          },
          "name"_a, "An obstacle's placement (4 x 4).")
      .def(
          "remove_obstacle",
          [](CollisionModel& c, arg::Name name) {
            c.removeObstacle(arg::name(name, "an obstacle name"));
          },
          "name"_a, "Removes an obstacle and its pairs.")
      .def_prop_ro("obstacle_names", &CollisionModel::obstacleNames,
                   "The obstacles' names, in the order they were added.")
      .def_prop_ro("geometry_names", &CollisionModel::geometryNames,
                   "The robot's geometries, then the obstacles.")
      .def_prop_ro(
          "pairs",
          [](const CollisionModel& c) {
            std::vector<std::tuple<std::string, std::string>> out;
            for (std::size_t i = 0; i < c.pairs().size(); ++i) {
              out.emplace_back(c.firstName(i), c.secondName(i));
            }
            return out;
          },
          "The watched pairs, as (first, second) geometry names.")
      .def(
          "compute",
          [](CollisionModel& c, arg::Real distance) {
            const double influence = arg::real(distance, "influence");
            {
              nb::gil_scoped_release release;  // every pair's broadphase and distances
              c.compute(influence);
            }
            return views(c, c.distances());
          },
          "influence"_a,
          "The pairs closer than `influence` (m, > 0) at the robot's last update, with their "
          "distance, witness points and normal.")
      .def(
          "compute_all",
          [](CollisionModel& c) {
            std::vector<PairDistance> all;
            {
              nb::gil_scoped_release release;
              all = c.computeAll();
            }
            return views(c, all);
          },
          "Every pair's exact distance, without the broadphase (slower; a reference).")
      .def(
          "rows",
          [](CollisionModel& c, arg::Real safety, arg::Real influence, arg::Real gain) {
            const Index n = c.rows(arg::real(safety, "safety"), arg::real(influence, "influence"),
                                   arg::real(gain, "gain"));
            std::vector<std::tuple<std::string, std::string>> names;
            for (Index r = 0; r < n; ++r) {
              const std::size_t p = c.rowPairs()[static_cast<std::size_t>(r)];
              names.emplace_back(c.firstName(p), c.secondName(p));
            }
            return std::make_tuple(MatrixXd(c.rowMatrix()), VectorXd(c.rowLower()), names);
          },
          "safety"_a, "influence"_a, "gain"_a,
          "The damper rows of the last compute()'s pairs closer than `influence`: (C (k, nv), "
          "lower (k,) m/s, the pairs' names), for C qdot >= lower.");
}
