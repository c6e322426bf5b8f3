#include "smoothstack/tasks/collision_task.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

void collisionSettings(const std::string& name, double safety, double influence, double gain) {
  if (!std::isfinite(safety) || !std::isfinite(influence) || !std::isfinite(gain)) {
    throw InvalidInput("collision task '" + name + "': safety, influence and gain must be finite");
  }
  if (!(influence > safety)) {
    throw InvalidInput("collision task '" + name + "': influence must be above safety");
  }
  if (!(influence > 0.0)) {
    throw InvalidInput("collision task '" + name + "': influence must be > 0");
  }
  if (gain < 0.0) throw InvalidInput("collision task '" + name + "': gain must be >= 0");
}

// The model's damper bound -gain r, r = (d - d_s) / (d_i - d_s) < 1, made -gain r / (1 - r):
// the same slope at d_s (0 there, pushing apart below it), and -inf as the pair comes into
// reach, so that a row always enters inactive, whatever the approach speed (the law stays
// continuous; the linear damper's row enters active, and q jumps, when the pair approaches
// faster than gain at d_i).
double enteringBound(double damper, double gain) {
  if (!(gain > 0.0)) return damper;
  const double r = -damper / gain;
  return -gain * r / (1.0 - r);
}

Index collisionCapacity(const std::string& name, Index capacity) {
  if (capacity < 1) {
    throw InvalidInput("collision task '" + name + "': capacity must be >= 1, got " +
                       std::to_string(capacity));
  }
  return capacity;
}

const std::shared_ptr<Robot>& collisionRobot(const std::shared_ptr<Robot>& robot,
                                             const std::shared_ptr<CollisionModel>& model,
                                             const std::string& name) {
  if (!robot) throw InvalidInput("collision task '" + name + "': robot is null");
  if (!model) throw InvalidInput("collision task '" + name + "': collision model is null");
  if (&model->robot() != robot.get()) {
    throw InvalidInput("collision task '" + name +
                       "': the collision model was made for another robot");
  }
  return robot;
}
}  // namespace

CollisionPairs collisionPairsFromString(const std::string& name) {
  if (name == "all") return CollisionPairs::All;
  if (name == "self") return CollisionPairs::Self;
  if (name == "obstacles") return CollisionPairs::Obstacles;
  throw InvalidInput("pairs must be 'all', 'self' or 'obstacles', got '" + name + "'");
}

const char* toString(CollisionPairs p) noexcept {
  switch (p) {
    case CollisionPairs::Self:
      return "self";
    case CollisionPairs::Obstacles:
      return "obstacles";
    case CollisionPairs::All:
      break;
  }
  return "all";
}

CollisionTask::CollisionTask(std::string name, std::shared_ptr<Robot> robot,
                             std::shared_ptr<CollisionModel> model, Index capacity, double safety,
                             double influence, double gain, CollisionPairs pairs)
    : Task(name, 0, collisionRobot(robot, model, name)->nv(), collisionCapacity(name, capacity)),
      robot_(std::move(robot)),
      model_(std::move(model)),
      safety_(safety),
      influence_(influence),
      gain_(gain),
      pairs_(pairs),
      J_(0, robot_->nv()),
      ref_(0),
      C_(MatrixXd::Zero(capacity, robot_->nv())),
      lower_(VectorXd::Constant(capacity, -kInf)),
      upper_(VectorXd::Constant(capacity, kInf)),
      smallest_(kInf) {
  collisionSettings(this->name(), safety, influence, gain);
  row_pairs_.reserve(static_cast<std::size_t>(capacity));
  order_.reserve(model_->pairs().size());
}

void CollisionTask::setSettings(double safety, double influence, double gain) {
  collisionSettings(name(), safety, influence, gain);
  safety_ = safety;
  influence_ = influence;
  gain_ = gain;
}

void CollisionTask::update(double /*time*/) {
  const std::vector<PairDistance>& in_reach = model_->compute(influence_);
  const Index n = model_->rows(safety_, influence_, gain_);
  const Index capacity = inequalityRows();
  const auto rows = model_->rowMatrix();
  const auto lower = model_->rowLower();
  const auto speed = model_->rowObstacleSpeed();
  const std::vector<std::size_t>& pairs = model_->rowPairs();
  // The rows of the pairs taken; beyond the capacity, those with the most restrictive bounds
  // stay (the highest: the closest pairs, and obstacles coming fastest), in pair order. The
  // ones left out are the farthest, whose rows bind last (at d_i their bound is -inf).
  const auto taken = [&](std::size_t pair) {
    if (pairs_ == CollisionPairs::All) return true;
    const bool obstacle = model_->pairs()[pair].second >= model_->robotGeometryCount();
    return obstacle == (pairs_ == CollisionPairs::Obstacles);
  };
  smallest_ = kInf;
  for (const PairDistance& d : in_reach) {
    if (taken(d.pair)) smallest_ = std::min(smallest_, d.distance);
  }
  order_.clear();
  for (Index i = 0; i < n; ++i) {
    if (taken(pairs[static_cast<std::size_t>(i)])) order_.push_back(i);
  }
  in_reach_ = static_cast<Index>(order_.size());
  if (in_reach_ > capacity) {
    std::nth_element(order_.begin(), order_.begin() + capacity, order_.end(),
                     [&](Index a, Index b) {
                       const double ba = lower(a) - speed(a), bb = lower(b) - speed(b);
                       return ba > bb || (ba == bb && a < b);
                     });
    order_.resize(static_cast<std::size_t>(capacity));
    std::sort(order_.begin(), order_.end());
  }
  row_pairs_.clear();
  C_.setZero();
  lower_.setConstant(-kInf);
  for (std::size_t k = 0; k < order_.size(); ++k) {
    const Index i = order_[k];
    C_.row(static_cast<Index>(k)) = rows.row(i);
    // The obstacle's own approach after the entering shape: still -inf as the row enters.
    lower_(static_cast<Index>(k)) = enteringBound(lower(i), gain_) - speed(i);
    row_pairs_.push_back(pairs[static_cast<std::size_t>(i)]);
  }
}

}  // namespace smoothstack
