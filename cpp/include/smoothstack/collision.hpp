// Collision distances between the robot's links (self-collision) and between the robot and
// obstacles placed in the world, and the velocity-damper inequality rows built from them.
//
// Units: m, m/s; a row's entries are m/s per unit of the velocity coordinate (m/s or rad/s).
//
// For a pair (1, 2) at distance d (m, negative when the two overlap), with witness points
// p1 on 1 and p2 on 2 (world) and the unit normal n from 1 to 2, the distance changes as
//     d' = n^T (J2(p2) - J1(p1)) qdot = c qdot,
// where Ji(pi) is the 3 x nv linear Jacobian, in world axes, of the point pi moving with its
// body (an obstacle's is zero). The velocity damper (Faverjon and Tournassoud) keeps
//     c qdot >= -gain (d - safety) / (influence - safety)   [m/s]
// for every pair with d < influence: the distance may shrink at `gain` m/s when d = influence,
// ever slower as it nears `safety`, and not at all there (the bound is 0 at d = safety and
// positive below it, pushing the pair apart). The bound is affine, hence continuous, in d.
// An obstacle that moves at velocity v (setObstacleVelocity) adds n^T v to d': the row is then
//     c qdot >= -gain (d - safety) / (influence - safety) - n^T v,
// so that the robot gives way to an obstacle coming at it (rowObstacleSpeed(): n^T v per row).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <pinocchio/spatial/se3.hpp>

#include "smoothstack/robot.hpp"

namespace coal {
class CollisionGeometry;
class ComputeDistance;
}  // namespace coal

namespace smoothstack {

/// Where a robot's collision geometry comes from: the same URDF as its Robot, an optional SRDF
/// whose <disable_collisions> pairs are left out, and the folders where `package://` mesh
/// paths are looked up.
struct CollisionDescription {
  std::string urdf;  ///< path to a .urdf file, or the XML (a string starting with '<')
  std::string srdf;  ///< path (a .srdf file) or XML; empty: none
  /// Folders holding the URDF's packages (for `package://name/...`, the folder that contains
  /// `name`); Pinocchio's defaults (ROS_PACKAGE_PATH, ...) are searched too.
  std::vector<std::string> package_dirs;
};

/// The distance of one pair in reach, after CollisionModel::compute.
struct PairDistance {
  std::size_t pair = 0;    ///< index in CollisionModel::pairs()
  double distance = 0.0;   ///< m; negative when penetrating (the penetration depth)
  Eigen::Vector3d p1;      ///< witness point on the pair's first geometry, world (m)
  Eigen::Vector3d p2;      ///< witness point on the second geometry, world (m)
  Eigen::Vector3d normal;  ///< unit normal from the first geometry to the second, world
};

/// Two geometries whose distance is watched: indices in CollisionModel::geometryNames().
/// In a robot-obstacle pair, the obstacle is second.
struct CollisionPair {
  std::size_t first = 0;
  std::size_t second = 0;
};

/// The collision geometry of a Robot (from its URDF) and obstacles in the world, their
/// distances, and the velocity-damper rows on qdot (see the top of this file for the math).
///
/// Self pairs: every pair of geometries on different joints, minus the SRDF's disabled pairs.
/// Without an SRDF, pairs on a parent and child joint (adjacent links, which usually touch at
/// the joint) are left out as well. Geometries on the same joint never move relative to each
/// other and are never paired.
///
/// Meshes (the robot's and the obstacles') are replaced by their convex hull (computed by
/// coal with Qhull): exact mesh-to-mesh distance is too slow for a control loop, and a hull is
/// conservative (it contains the mesh), so a distance is never overestimated.
///
/// compute() first places every geometry, then prunes pairs with a broadphase: the world
/// axis-aligned box of each geometry (its local box, rotated), inflated by the influence
/// distance; only the pairs whose boxes overlap get the exact distance (coal's GJK/EPA).
///
/// Not thread-safe. After the first compute() with a given set of pairs, compute() and rows()
/// do not allocate. Every method validates its input first: an InvalidInput leaves the model
/// unchanged.
class CollisionModel {
 public:
  /// Reads the URDF's collision geometry for `robot` (which must have been built from the same
  /// URDF). Throws InvalidInput (file not found or not parsed, a mesh not found).
  CollisionModel(std::shared_ptr<const Robot> robot, const CollisionDescription& description);
  ~CollisionModel();
  CollisionModel(const CollisionModel&) = delete;
  CollisionModel& operator=(const CollisionModel&) = delete;

  const Robot& robot() const { return *robot_; }

  // --- obstacles (world placement; `links` empty: paired with every robot geometry, else
  // with the geometries of the listed links only) ---------------------------------------
  /// A sphere of `radius` (m) centred at the placement's origin.
  void addSphere(const std::string& name, double radius, const pinocchio::SE3& placement,
                 const std::vector<std::string>& links = {});
  /// A box of full side lengths `size` (m) along the placement's axes, centred at its origin.
  void addBox(const std::string& name, const Eigen::Vector3d& size, const pinocchio::SE3& placement,
              const std::vector<std::string>& links = {});
  /// A capsule: a segment of `length` (m) along the placement's z axis, centred at its origin,
  /// swept by a sphere of `radius`.
  void addCapsule(const std::string& name, double radius, double length,
                  const pinocchio::SE3& placement, const std::vector<std::string>& links = {});
  /// A cylinder of `radius` and `length` (m) along the placement's z axis, centred.
  void addCylinder(const std::string& name, double radius, double length,
                   const pinocchio::SE3& placement, const std::vector<std::string>& links = {});
  /// The solid half-space {x : normal . x <= offset} (normal, offset in the placement's frame;
  /// normal nonzero, normalised here): a floor or a table top seen from above.
  void addHalfSpace(const std::string& name, const Eigen::Vector3d& normal, double offset,
                    const pinocchio::SE3& placement = pinocchio::SE3::Identity(),
                    const std::vector<std::string>& links = {});
  /// A mesh file (STL, OBJ, DAE, ... as coal's loader reads them), scaled per axis by `scale`
  /// (> 0), used as its convex hull.
  void addMesh(const std::string& name, const std::string& path, const pinocchio::SE3& placement,
               const Eigen::Vector3d& scale = Eigen::Vector3d::Ones(),
               const std::vector<std::string>& links = {});
  /// Moves an obstacle (no allocation). Throws UnknownName, InvalidInput (non-finite).
  void setObstaclePlacement(const std::string& name, const pinocchio::SE3& placement);
  const pinocchio::SE3& obstaclePlacement(const std::string& name) const;
  /// The linear velocity of an obstacle in the world (m/s; default 0), read by the rows (the
  /// caller moves its placement). Throws UnknownName, InvalidInput (non-finite).
  void setObstacleVelocity(const std::string& name, const Eigen::Vector3d& velocity);
  const Eigen::Vector3d& obstacleVelocity(const std::string& name) const;
  /// Removes an obstacle and its pairs. Throws UnknownName.
  void removeObstacle(const std::string& name);
  std::vector<std::string> obstacleNames() const;

  // --- geometries and pairs ------------------------------------------------------------
  /// The robot's geometries (the URDF's names, e.g. "arm_left_1_link_0"), then the obstacles.
  const std::vector<std::string>& geometryNames() const { return names_; }
  std::size_t robotGeometryCount() const { return robot_geometries_; }
  /// The link (body frame) a robot geometry is attached to; empty for an obstacle.
  const std::string& geometryLink(std::size_t geometry) const;
  const std::vector<CollisionPair>& pairs() const { return pairs_; }
  const std::string& firstName(std::size_t pair) const { return names_[pairs_[pair].first]; }
  const std::string& secondName(std::size_t pair) const { return names_[pairs_[pair].second]; }

  // --- distances and rows --------------------------------------------------------------
  /// The pairs whose distance is below `influence` (m, finite, > 0), at the robot's last
  /// update(q). Throws NotUpdated before one, InvalidInput. The result is valid until the
  /// next call that changes the model.
  const std::vector<PairDistance>& compute(double influence);
  /// The exact distance of every pair, no broadphase (a reference for tests; allocates).
  std::vector<PairDistance> computeAll();
  /// The last compute()'s pairs in reach.
  const std::vector<PairDistance>& distances() const { return results_; }

  /// One velocity-damper row per pair of the last compute() with distance < `influence`:
  /// row i is c_i qdot >= lower_i with c_i = n^T (J2(p2) - J1(p1)) (1 x nv) and
  /// lower_i = -gain (d_i - safety) / (influence - safety) (m/s). Returns the number of rows;
  /// they are in rowMatrix() / rowLower(), and rowPairs() gives each row's pair index.
  /// Throws InvalidInput unless safety, influence and gain are finite, influence > safety,
  /// gain >= 0, and influence <= the last compute()'s influence (a pair beyond that was not
  /// computed); NotUpdated before a compute(). Reads the Jacobians of the robot's update,
  /// which must be the one compute() used.
  Index rows(double safety, double influence, double gain);
  /// The rows of the last rows() (count x nv), their lower bounds, their pairs.
  Eigen::Ref<const MatrixXd> rowMatrix() const { return C_.topRows(row_count_); }
  Eigen::Ref<const VectorXd> rowLower() const { return lower_.head(row_count_); }
  /// Per row, n^T v of its obstacle's velocity (0 for a self pair or a still obstacle), m/s:
  /// the row's bound is rowLower() minus it.
  Eigen::Ref<const VectorXd> rowObstacleSpeed() const { return speed_.head(row_count_); }
  const std::vector<std::size_t>& rowPairs() const { return row_pairs_; }

 private:
  struct Geometry;
  struct Pair;
  std::size_t obstacleIndex(const std::string& name) const;
  std::vector<std::size_t> linkGeometries(const std::vector<std::string>& links) const;
  void addObstacle(const std::string& name, std::shared_ptr<coal::CollisionGeometry> shape,
                   const pinocchio::SE3& placement, const std::vector<std::string>& links,
                   bool half_space);
  void checkNewObstacle(const std::string& name, const pinocchio::SE3& placement) const;
  void resizeWorkspaces();
  void placeGeometries();
  bool inReach(const Pair& pair, double influence) const;
  void exactDistance(std::size_t pair_index, PairDistance& out) const;
  void addPointJacobian(pinocchio::JointIndex joint, const Eigen::Vector3d& p,
                        const Eigen::Vector3d& n, double sign, Index row);

  std::shared_ptr<const Robot> robot_;
  std::vector<std::unique_ptr<Geometry>> geometries_;
  std::vector<std::string> names_;
  std::size_t robot_geometries_ = 0;
  std::vector<CollisionPair> pairs_;
  std::vector<std::unique_ptr<Pair>> pair_data_;
  std::vector<PairDistance> results_;
  double computed_influence_ = -1.0;     // < 0: no compute() since the pairs last changed
  std::uint64_t computed_revision_ = 0;  // the robot's revision at that compute()
  MatrixXd C_;
  VectorXd lower_;
  VectorXd speed_;
  Index row_count_ = 0;
  std::vector<std::size_t> row_pairs_;
};

}  // namespace smoothstack
