// CollisionTask: a CollisionModel's velocity-damper rows as the inequality rows of one level.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "smoothstack/collision.hpp"
#include "smoothstack/task.hpp"

namespace smoothstack {

/// The pairs a CollisionTask takes from its model.
enum class CollisionPairs {
  All,        ///< self pairs and robot-obstacle pairs
  Self,       ///< the robot's self pairs only
  Obstacles,  ///< robot-obstacle pairs only
};
CollisionPairs collisionPairsFromString(const std::string& name);  ///< "all", "self", "obstacles"
const char* toString(CollisionPairs p) noexcept;

/// Collision avoidance as a task of inequality rows (issue 23). At each update, the model's
/// pairs within `influence` (m) of each other get one row each,
///     n^T (J2(p2) - J1(p1)) qdot >= -gain r / (1 - r) - n^T v,
///     r = (d - safety) / (influence - safety), v: the obstacle's velocity (0: still, or a self
///     pair; CollisionModel::setObstacleVelocity)
/// [m/s] (the rows of CollisionModel::rows, their bound made smooth at entry): 0 at
/// d = safety, the linear damper's slope -gain / (influence - safety) there (and pushing apart
/// below it), -inf as the pair comes into reach. So a row always enters inactive, whatever the
/// approach speed, and the law stays continuous (the linear damper, mink's and PlaCo's, enters
/// active when a pair approaches faster than its gain, and qdot jumps). The task has
/// `capacity` rows, fixed; the pairs in reach fill them in pair order and the rest are free
/// rows (C = 0, bounds +-inf, never active). With more pairs in reach than rows, the
/// `capacity` most restrictive bounds are kept (the closest pairs, and obstacles coming
/// fastest; size capacity for the scene: pairsInReach() says how many there were). gain = 0 keeps
/// the linear damper's 0: no approach at all within influence.
class CollisionTask : public Task {
 public:
  /// Throws InvalidInput on an empty name, a null robot or model, a model on another robot,
  /// capacity < 1 (or above MAX_TASK_ROWS), or settings that CollisionModel::rows refuses
  /// (finite, influence > safety, gain >= 0).
  CollisionTask(std::string name, std::shared_ptr<Robot> robot,
                std::shared_ptr<CollisionModel> model, Index capacity, double safety = 0.01,
                double influence = 0.05, double gain = 0.5,
                CollisionPairs pairs = CollisionPairs::All);

  Kinematics* kinematics() const override { return robot_.get(); }
  /// model.compute(influence), then its rows into the task's (preallocated).
  void update(double time) override;
  const MatrixXd& jacobian() const override { return J_; }
  const VectorXd& reference() const override { return ref_; }
  const MatrixXd& inequalityMatrix() const override { return C_; }
  const VectorXd& inequalityLower() const override { return lower_; }
  const VectorXd& inequalityUpper() const override { return upper_; }

  const CollisionModel& model() const { return *model_; }
  double safety() const { return safety_; }
  double influence() const { return influence_; }
  double gain() const { return gain_; }
  CollisionPairs pairs() const { return pairs_; }
  /// Sets the three at once, validated first.
  void setSettings(double safety, double influence, double gain);
  /// Pairs taken within influence at the last update (the rows used: min(this, capacity)).
  Index pairsInReach() const { return in_reach_; }
  /// Each used row's pair index in model().pairs() (the first min(pairsInReach, capacity)).
  const std::vector<std::size_t>& rowPairs() const { return row_pairs_; }
  /// The smallest distance over the pairs in reach at the last update [m] (+inf: none).
  double smallestDistance() const { return smallest_; }

 private:
  std::shared_ptr<Robot> robot_;
  std::shared_ptr<CollisionModel> model_;
  double safety_, influence_, gain_;
  CollisionPairs pairs_;
  MatrixXd J_;
  VectorXd ref_;
  MatrixXd C_;
  VectorXd lower_, upper_;
  Index in_reach_ = 0;
  double smallest_;
  std::vector<std::size_t> row_pairs_;
  std::vector<Index> order_;  // the rows of the model, closest first (when they overflow)
};

}  // namespace smoothstack
