// ComPolygonTask: the centre of mass kept above a convex polygon of the ground (a support
// polygon), at velocity level.
#pragma once

#include <memory>
#include <string>

#include "smoothstack/robot.hpp"
#include "smoothstack/task.hpp"

namespace smoothstack {

/// The horizontal position c = (c_x, c_y) of the robot's centre of mass kept inside a convex
/// polygon of the world's xy plane, shrunk by `margin` (m): for each edge i, from vertex v_i to
/// v_{i+1} (counterclockwise) with outward unit normal n_i,
///     n_i^T c <= n_i^T v_i - margin,
/// at velocity level one row per edge, a velocity damper continuous in q:
///     n_i^T J_xy qdot <= gain (n_i^T v_i - margin - n_i^T c)     [m/s]
/// (J_xy the first two rows of the CoM Jacobian). Outside, the CoM comes back at gain times its
/// distance to the edge. A margin larger than the polygon allows makes the rows conflict: the
/// level then gets its least violation, like any infeasible inequality level.
class ComPolygonTask : public Task {
 public:
  /// `vertices` (k x 2, k >= 3, m, world): a strictly convex polygon, counterclockwise. Throws
  /// InvalidInput (null robot, NaN, fewer than 3 vertices, not strictly convex and
  /// counterclockwise, margin < 0, gain < 0 or not finite).
  ComPolygonTask(std::string name, std::shared_ptr<Robot> robot, const MatrixXd& vertices,
                 double margin = 0.0, double gain = 1.0);

  Kinematics* kinematics() const override { return robot_.get(); }
  /// The rows at the robot's last update (NotUpdated before the first). No allocation.
  void update(double time) override;
  const MatrixXd& jacobian() const override { return J_; }
  const VectorXd& reference() const override { return ref_; }
  const MatrixXd& inequalityMatrix() const override { return C_; }
  const VectorXd& inequalityLower() const override { return lower_; }
  const VectorXd& inequalityUpper() const override { return upper_; }

  const MatrixXd& vertices() const { return vertices_; }
  /// A polygon of the same number of vertices (the rows are fixed), validated first.
  void setVertices(const MatrixXd& vertices);
  double margin() const { return margin_; }
  void setMargin(double margin);  ///< finite, >= 0 [m]
  double gain() const { return gain_; }
  void setGain(double gain);  ///< finite, >= 0 [1/s]
  /// Signed distance of c to each shrunk edge at the last update, n_i^T v_i - margin - n_i^T c
  /// (m; >= 0 inside).
  const VectorXd& edgeDistances() const { return distances_; }

 private:
  std::shared_ptr<Robot> robot_;
  MatrixXd vertices_;
  MatrixXd normals_;  // k x 2, outward unit normals
  VectorXd offsets_;  // n_i^T v_i
  double margin_, gain_;
  MatrixXd J_;
  VectorXd ref_;
  MatrixXd C_;
  VectorXd lower_, upper_, distances_;
};

}  // namespace smoothstack
