#include "smoothstack/collision.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

#include <coal/BVH/BVH_model.h>
#include <coal/collision_data.h>
#include <coal/distance.h>
#include <coal/mesh_loader/loader.h>
#include <coal/shape/geometric_shapes.h>
#include <pinocchio/multibody/geometry.hpp>
#include <pinocchio/parsers/srdf.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include "description_source.hpp"
#include "smoothstack/errors.hpp"

namespace smoothstack {

struct CollisionModel::Geometry {
  std::shared_ptr<coal::CollisionGeometry> shape;
  pinocchio::JointIndex joint = 0;  // 0: fixed in the world (an obstacle, or the robot's base)
  std::string link;                 // the link (body frame) it belongs to; empty for obstacles
  pinocchio::SE3 placement;         // in its joint's frame (an obstacle's: in the world)
  bool obstacle = false;
  bool half_space = false;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // an obstacle's, world (m/s)
  Eigen::Vector3d local_normal = Eigen::Vector3d::Zero();  // half-space, placement frame
  double local_offset = 0.0;
  // Refreshed by placeGeometries():
  coal::Transform3s world;
  Eigen::Vector3d box_centre = Eigen::Vector3d::Zero();  // world AABB
  Eigen::Vector3d box_half = Eigen::Vector3d::Zero();
  Eigen::Vector3d world_normal = Eigen::Vector3d::Zero();  // half-space only
  double world_offset = 0.0;
};

struct CollisionModel::Pair {
  std::size_t first, second;
  std::unique_ptr<coal::ComputeDistance> distance;  // caches the shape pair's dispatch
  mutable coal::DistanceResult result;
};

namespace {

std::string num(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}

void requirePositive(const std::string& obstacle, const char* what, double x) {
  if (!std::isfinite(x) || x <= 0.0) {
    throw InvalidInput("obstacle '" + obstacle + "': the " + what +
                       " must be finite and > 0 (m), got " + num(x));
  }
}

void checkPlacement(const std::string& what, const pinocchio::SE3& M) {
  if (!M.rotation().allFinite() || !M.translation().allFinite()) {
    throw InvalidInput(what + ": the placement has a non-finite entry");
  }
  const double err = (M.rotation().transpose() * M.rotation() - Eigen::Matrix3d::Identity()).norm();
  if (err > 1e-6 || M.rotation().determinant() < 0.0) {
    throw InvalidInput(
        what + ": the placement's rotation is not a rotation matrix (|R^T R - I| = " + num(err) +
        ")");
  }
}

coal::Transform3s toCoal(const pinocchio::SE3& M) {
  return coal::Transform3s(M.rotation(), M.translation());
}

// A mesh is replaced by its convex hull (see the class comment); other shapes are kept.
std::shared_ptr<coal::CollisionGeometry> convexOf(std::shared_ptr<coal::CollisionGeometry> g,
                                                  const std::string& name) {
  auto* bvh = dynamic_cast<coal::BVHModelBase*>(g.get());
  if (bvh == nullptr) {
    g->computeLocalAABB();
    return g;
  }
  bvh->buildConvexHull(false, "Qt");  // returns whether the mesh was convex already
  if (!bvh->convex) {
    throw InvalidInput("geometry '" + name + "': coal could not build the mesh's convex hull");
  }
  std::shared_ptr<coal::CollisionGeometry> hull = bvh->convex;
  hull->computeLocalAABB();
  return hull;
}

}  // namespace

CollisionModel::CollisionModel(std::shared_ptr<const Robot> robot, const CollisionDescription& d)
    : robot_(std::move(robot)) {
  if (!robot_) throw InvalidInput("CollisionModel: no robot");
  const pinocchio::Model& model = robot_->model();
  pinocchio::GeometryModel geom;
  const bool xml = detail::looksLikeXml(d.urdf);
  if (!xml && !detail::fileExists(d.urdf))
    throw InvalidInput("URDF file not found: '" + d.urdf + "'");
  try {
    if (xml) {
      std::istringstream in(d.urdf);
      pinocchio::urdf::buildGeom(model, in, pinocchio::COLLISION, geom, d.package_dirs,
                                 coal::MeshLoaderPtr());
    } else {
      pinocchio::urdf::buildGeom(model, d.urdf, pinocchio::COLLISION, geom, d.package_dirs,
                                 coal::MeshLoaderPtr());
    }
  } catch (const std::exception& e) {
    throw InvalidInput(std::string("cannot load the URDF's collision geometry") +
                       (xml ? "" : " '" + d.urdf + "'") + ": " + e.what());
  }
  geom.addAllCollisionPairs();
  const bool has_srdf = !d.srdf.empty();
  if (has_srdf) {
    const bool srdf_xml = detail::looksLikeXml(d.srdf);
    if (!srdf_xml && !detail::fileExists(d.srdf))
      throw InvalidInput("SRDF file not found: '" + d.srdf + "'");
    try {
      if (srdf_xml) {
        pinocchio::srdf::removeCollisionPairsFromXML(model, geom, d.srdf, false);
      } else {
        pinocchio::srdf::removeCollisionPairs(model, geom, d.srdf, false);
      }
    } catch (const std::exception& e) {
      throw InvalidInput(std::string("cannot read the SRDF's disabled collision pairs: ") +
                         e.what());
    }
  }
  for (const auto& object : geom.geometryObjects) {
    auto g = std::make_unique<Geometry>();
    g->shape = convexOf(object.geometry, object.name);
    g->joint = object.parentJoint;
    g->link = model.frames[object.parentFrame].name;
    g->placement = object.placement;
    names_.push_back(object.name);
    geometries_.push_back(std::move(g));
  }
  robot_geometries_ = geometries_.size();
  for (const auto& cp : geom.collisionPairs) {
    const auto& a = *geometries_[cp.first];
    const auto& b = *geometries_[cp.second];
    if (a.joint == b.joint) continue;  // rigidly attached: the distance never changes
    const bool adjacent = model.parents[a.joint] == b.joint || model.parents[b.joint] == a.joint;
    if (!has_srdf && adjacent) continue;
    pairs_.push_back({std::min(cp.first, cp.second), std::max(cp.first, cp.second)});
  }
  std::sort(pairs_.begin(), pairs_.end(), [](const CollisionPair& x, const CollisionPair& y) {
    return x.first != y.first ? x.first < y.first : x.second < y.second;
  });
  resizeWorkspaces();
}

CollisionModel::~CollisionModel() = default;

void CollisionModel::resizeWorkspaces() {
  pair_data_.clear();
  pair_data_.reserve(pairs_.size());
  for (const auto& p : pairs_) {
    auto data = std::make_unique<Pair>();
    data->first = p.first;
    data->second = p.second;
    data->distance = std::make_unique<coal::ComputeDistance>(geometries_[p.first]->shape.get(),
                                                             geometries_[p.second]->shape.get());
    pair_data_.push_back(std::move(data));
  }
  results_.clear();
  results_.reserve(pairs_.size());
  row_pairs_.clear();
  row_pairs_.reserve(pairs_.size());
  C_.setZero(static_cast<Index>(pairs_.size()), robot_->nv());
  lower_.setZero(static_cast<Index>(pairs_.size()));
  speed_.setZero(static_cast<Index>(pairs_.size()));
  row_count_ = 0;
  computed_influence_ = -1.0;
}

// --- obstacles -------------------------------------------------------------------------

std::size_t CollisionModel::obstacleIndex(const std::string& name) const {
  for (std::size_t i = robot_geometries_; i < geometries_.size(); ++i) {
    if (names_[i] == name) return i;
  }
  throw UnknownName(closeMatchesMessage("obstacle", name, obstacleNames()));
}

const std::string& CollisionModel::geometryLink(std::size_t geometry) const {
  if (geometry >= geometries_.size()) {
    throw InvalidInput("geometry index " + std::to_string(geometry) + " out of range (" +
                       std::to_string(geometries_.size()) + " geometries)");
  }
  return geometries_[geometry]->link;
}

std::vector<std::string> CollisionModel::obstacleNames() const {
  return std::vector<std::string>(names_.begin() + static_cast<std::ptrdiff_t>(robot_geometries_),
                                  names_.end());
}

std::vector<std::size_t> CollisionModel::linkGeometries(
    const std::vector<std::string>& links) const {
  std::vector<std::size_t> out;
  if (links.empty()) {
    for (std::size_t i = 0; i < robot_geometries_; ++i) out.push_back(i);
    return out;
  }
  std::vector<std::string> known;
  for (std::size_t i = 0; i < robot_geometries_; ++i) {
    if (std::find(known.begin(), known.end(), geometries_[i]->link) == known.end()) {
      known.push_back(geometries_[i]->link);
    }
  }
  for (const auto& link : links) {
    if (std::find(known.begin(), known.end(), link) == known.end()) {
      if (robot_->model().existFrame(link)) {
        throw InvalidInput("link '" + link + "' has no collision geometry");
      }
      throw UnknownName(closeMatchesMessage("link", link, known));
    }
    for (std::size_t i = 0; i < robot_geometries_; ++i) {
      if (geometries_[i]->link == link && std::find(out.begin(), out.end(), i) == out.end()) {
        out.push_back(i);
      }
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

void CollisionModel::checkNewObstacle(const std::string& name,
                                      const pinocchio::SE3& placement) const {
  if (name.empty()) throw InvalidInput("an obstacle needs a name");
  if (std::find(names_.begin(), names_.end(), name) != names_.end()) {
    throw InvalidInput("a geometry named '" + name + "' already exists");
  }
  checkPlacement("obstacle '" + name + "'", placement);
}

void CollisionModel::addObstacle(const std::string& name,
                                 std::shared_ptr<coal::CollisionGeometry> shape,
                                 const pinocchio::SE3& placement,
                                 const std::vector<std::string>& links, bool half_space) {
  const std::vector<std::size_t> partners = linkGeometries(links);  // may throw: nothing added
  auto g = std::make_unique<Geometry>();
  if (half_space) {
    const auto& hs = static_cast<const coal::Halfspace&>(*shape);
    g->local_normal = hs.n;
    g->local_offset = hs.d;
  } else {
    shape->computeLocalAABB();
  }
  g->shape = std::move(shape);
  g->placement = placement;
  g->obstacle = true;
  g->half_space = half_space;
  const std::size_t index = geometries_.size();
  geometries_.push_back(std::move(g));
  names_.push_back(name);
  for (std::size_t r : partners) pairs_.push_back({r, index});
  resizeWorkspaces();
}

void CollisionModel::addSphere(const std::string& name, double radius,
                               const pinocchio::SE3& placement,
                               const std::vector<std::string>& links) {
  checkNewObstacle(name, placement);
  requirePositive(name, "radius", radius);
  addObstacle(name, std::make_shared<coal::Sphere>(radius), placement, links, false);
}

void CollisionModel::addBox(const std::string& name, const Eigen::Vector3d& size,
                            const pinocchio::SE3& placement,
                            const std::vector<std::string>& links) {
  checkNewObstacle(name, placement);
  for (int i = 0; i < 3; ++i) requirePositive(name, "box size", size[i]);
  addObstacle(name, std::make_shared<coal::Box>(size), placement, links, false);
}

void CollisionModel::addCapsule(const std::string& name, double radius, double length,
                                const pinocchio::SE3& placement,
                                const std::vector<std::string>& links) {
  checkNewObstacle(name, placement);
  requirePositive(name, "radius", radius);
  requirePositive(name, "length", length);
  addObstacle(name, std::make_shared<coal::Capsule>(radius, length), placement, links, false);
}

void CollisionModel::addCylinder(const std::string& name, double radius, double length,
                                 const pinocchio::SE3& placement,
                                 const std::vector<std::string>& links) {
  checkNewObstacle(name, placement);
  requirePositive(name, "radius", radius);
  requirePositive(name, "length", length);
  addObstacle(name, std::make_shared<coal::Cylinder>(radius, length), placement, links, false);
}

void CollisionModel::addHalfSpace(const std::string& name, const Eigen::Vector3d& normal,
                                  double offset, const pinocchio::SE3& placement,
                                  const std::vector<std::string>& links) {
  checkNewObstacle(name, placement);
  if (!normal.allFinite() || normal.norm() < 1e-12 || !std::isfinite(offset)) {
    throw InvalidInput("obstacle '" + name +
                       "': a half-space needs a finite nonzero normal and a finite offset");
  }
  addObstacle(name, std::make_shared<coal::Halfspace>(normal.normalized(), offset), placement,
              links, true);
}

void CollisionModel::addMesh(const std::string& name, const std::string& path,
                             const pinocchio::SE3& placement, const Eigen::Vector3d& scale,
                             const std::vector<std::string>& links) {
  checkNewObstacle(name, placement);
  for (int i = 0; i < 3; ++i) requirePositive(name, "mesh scale", scale[i]);
  if (!detail::fileExists(path))
    throw InvalidInput("obstacle '" + name + "': mesh file not found: '" + path + "'");
  linkGeometries(links);  // validate before the (slow) load
  std::shared_ptr<coal::CollisionGeometry> mesh;
  try {
    coal::MeshLoader loader;
    mesh = loader.load(path, scale);
  } catch (const std::exception& e) {
    throw InvalidInput("obstacle '" + name + "': cannot load the mesh '" + path + "': " + e.what());
  }
  addObstacle(name, convexOf(mesh, name), placement, links, false);
}

void CollisionModel::setObstaclePlacement(const std::string& name,
                                          const pinocchio::SE3& placement) {
  const std::size_t i = obstacleIndex(name);
  checkPlacement("obstacle '" + name + "'", placement);
  geometries_[i]->placement = placement;
}

const pinocchio::SE3& CollisionModel::obstaclePlacement(const std::string& name) const {
  return geometries_[obstacleIndex(name)]->placement;
}

void CollisionModel::setObstacleVelocity(const std::string& name, const Eigen::Vector3d& velocity) {
  const std::size_t i = obstacleIndex(name);
  if (!velocity.allFinite()) {
    throw InvalidInput("obstacle '" + name + "': the velocity must be finite");
  }
  geometries_[i]->velocity = velocity;
}

const Eigen::Vector3d& CollisionModel::obstacleVelocity(const std::string& name) const {
  return geometries_[obstacleIndex(name)]->velocity;
}

void CollisionModel::removeObstacle(const std::string& name) {
  const std::size_t index = obstacleIndex(name);
  geometries_.erase(geometries_.begin() + static_cast<std::ptrdiff_t>(index));
  names_.erase(names_.begin() + static_cast<std::ptrdiff_t>(index));
  std::vector<CollisionPair> kept;
  for (const auto& p : pairs_) {
    if (p.first == index || p.second == index) continue;
    kept.push_back(
        {p.first > index ? p.first - 1 : p.first, p.second > index ? p.second - 1 : p.second});
  }
  pairs_ = std::move(kept);
  resizeWorkspaces();
}

// --- distances -------------------------------------------------------------------------

void CollisionModel::placeGeometries() {
  const pinocchio::Data& data = robot_->data();
  for (auto& gp : geometries_) {
    Geometry& g = *gp;
    const pinocchio::SE3 M = g.obstacle ? g.placement : data.oMi[g.joint] * g.placement;
    g.world = toCoal(M);
    if (g.half_space) {
      g.world_normal = M.rotation() * g.local_normal;
      g.world_offset = g.local_offset + g.world_normal.dot(M.translation());
      continue;
    }
    // The local box, rotated: a conservative world box, cheaper than the shape's exact one.
    const coal::AABB& box = g.shape->aabb_local;
    const Eigen::Vector3d centre = 0.5 * (box.min_ + box.max_);
    const Eigen::Vector3d half = 0.5 * (box.max_ - box.min_);
    g.box_centre = M.act(centre);
    g.box_half = M.rotation().cwiseAbs() * half;
  }
}

bool CollisionModel::inReach(const Pair& pair, double influence) const {
  const Geometry& a = *geometries_[pair.first];
  const Geometry& b = *geometries_[pair.second];
  if (b.half_space) {  // the lowest point of a's box over the plane
    const double lowest = b.world_normal.dot(a.box_centre) -
                          b.world_normal.cwiseAbs().dot(a.box_half) - b.world_offset;
    return lowest < influence;
  }
  return ((a.box_centre - b.box_centre).cwiseAbs() - a.box_half - b.box_half).maxCoeff() <
         influence;
}

void CollisionModel::exactDistance(std::size_t pair_index, PairDistance& out) const {
  const Pair& pair = *pair_data_[pair_index];
  coal::DistanceRequest request(true, true);
  pair.result.clear();
  const double d = (*pair.distance)(geometries_[pair.first]->world, geometries_[pair.second]->world,
                                    request, pair.result);
  out.pair = pair_index;
  out.distance = d;
  out.p1 = pair.result.nearest_points[0];
  out.p2 = pair.result.nearest_points[1];
  out.normal = pair.result.normal;
  const double norm = out.normal.norm();
  if (std::isfinite(norm) && norm > 0.0) out.normal /= norm;
}

const std::vector<PairDistance>& CollisionModel::compute(double influence) {
  robot_->requireUpdated("CollisionModel::compute");
  if (!std::isfinite(influence) || influence <= 0.0) {
    throw InvalidInput(
        "CollisionModel::compute: the influence distance must be finite and > 0 "
        "(m), got " +
        num(influence));
  }
  placeGeometries();
  results_.clear();
  PairDistance pd;
  for (std::size_t i = 0; i < pair_data_.size(); ++i) {
    if (!inReach(*pair_data_[i], influence)) continue;
    exactDistance(i, pd);
    if (pd.distance < influence) results_.push_back(pd);
  }
  computed_influence_ = influence;
  computed_revision_ = robot_->revision();
  row_count_ = 0;
  row_pairs_.clear();
  return results_;
}

std::vector<PairDistance> CollisionModel::computeAll() {
  robot_->requireUpdated("CollisionModel::computeAll");
  placeGeometries();
  std::vector<PairDistance> all(pair_data_.size());
  for (std::size_t i = 0; i < pair_data_.size(); ++i) exactDistance(i, all[i]);
  return all;
}

// --- rows ------------------------------------------------------------------------------

void CollisionModel::addPointJacobian(pinocchio::JointIndex joint, const Eigen::Vector3d& p,
                                      const Eigen::Vector3d& n, double sign, Index row) {
  // A point p of the body moves at v + w x p for the world-frame twist (v, w) of a column of
  // data.J, so n . (v + w x p) = n . v + (p x n) . w.
  const pinocchio::Model& model = robot_->model();
  const pinocchio::Data& data = robot_->data();
  const Eigen::Vector3d pxn = p.cross(n);
  for (pinocchio::JointIndex k = joint; k > 0; k = model.parents[k]) {
    const int first = model.joints[k].idx_v();
    const int count = model.joints[k].nv();
    for (int c = first; c < first + count; ++c) {
      C_(row, c) += sign * (n.dot(data.J.col(c).head<3>()) + pxn.dot(data.J.col(c).tail<3>()));
    }
  }
}

Index CollisionModel::rows(double safety, double influence, double gain) {
  if (!std::isfinite(safety) || !std::isfinite(influence) || !std::isfinite(gain)) {
    throw InvalidInput("CollisionModel::rows: safety, influence and gain must be finite, got " +
                       num(safety) + ", " + num(influence) + ", " + num(gain));
  }
  if (influence <= safety) {
    throw InvalidInput("CollisionModel::rows: the influence distance (" + num(influence) +
                       " m) must be greater than the safety distance (" + num(safety) + " m)");
  }
  if (gain < 0.0) {
    throw InvalidInput("CollisionModel::rows: the gain must be >= 0 (m/s), got " + num(gain));
  }
  if (computed_influence_ < 0.0) {
    throw NotUpdated("CollisionModel::rows: call compute(influence) first");
  }
  if (influence > computed_influence_) {
    throw InvalidInput("CollisionModel::rows: influence " + num(influence) +
                       " m exceeds the last compute()'s " + num(computed_influence_) +
                       " m: pairs beyond it were not computed");
  }
  if (robot_->revision() != computed_revision_) {
    throw NotUpdated(
        "CollisionModel::rows: the robot was updated after compute(): call "
        "compute() again");
  }
  row_pairs_.clear();
  Index r = 0;
  for (const PairDistance& pd : results_) {
    if (!(pd.distance < influence)) continue;
    const Geometry& a = *geometries_[pairs_[pd.pair].first];
    const Geometry& b = *geometries_[pairs_[pd.pair].second];
    C_.row(r).setZero();
    addPointJacobian(b.obstacle ? 0 : b.joint, pd.p2, pd.normal, 1.0, r);
    addPointJacobian(a.joint, pd.p1, pd.normal, -1.0, r);
    lower_[r] = -gain * (pd.distance - safety) / (influence - safety);
    speed_[r] = b.obstacle ? pd.normal.dot(b.velocity) : 0.0;
    row_pairs_.push_back(pd.pair);
    ++r;
  }
  row_count_ = r;
  return r;
}

}  // namespace smoothstack
