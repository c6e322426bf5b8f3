// FramePositionBoundTask: a frame's position kept in a box (or a half-space) of a placement.
#pragma once

#include <memory>
#include <string>

#include "smoothstack/robot.hpp"
#include "smoothstack/task.hpp"

namespace smoothstack {

/// The position p of a frame kept in a box of a fixed placement `region` = (R, o) of the world:
/// with y = R^T (p - o) its coordinates there (m), lower <= y <= upper (+-inf: no bound on
/// that side; one bounded side is a half-space: the hand above a table is a region on the
/// table top with lower z = 0). At velocity level, three inequality rows, a velocity damper:
///     -gain (y - lower) <= R^T J_p qdot <= gain (upper - y)      [m/s]
/// with J_p the frame's linear Jacobian in world axes. The bounds are continuous in q, so the
/// law is continuous when a row activates (damped levels); a frame outside its box comes back
/// at speed gain times its distance. Per step of dt, y - lower shrinks at most by the factor
/// (1 - gain dt) (plus the linearisation error), so gain dt < 1 keeps it inside.
class FramePositionBoundTask : public Task {
 public:
  /// Throws UnknownName (frame), InvalidInput (null robot, region not in SE(3), lower > upper,
  /// NaN, lower = +inf or upper = -inf, gain < 0 or not finite).
  FramePositionBoundTask(std::string name, std::shared_ptr<Robot> robot, const std::string& frame,
                         const pinocchio::SE3& region, const Eigen::Vector3d& lower,
                         const Eigen::Vector3d& upper, double gain = 1.0);

  Kinematics* kinematics() const override { return robot_.get(); }
  /// The rows at the robot's last update (NotUpdated before the first). No allocation.
  void update(double time) override;
  const MatrixXd& jacobian() const override { return J_; }
  const VectorXd& reference() const override { return ref_; }
  const MatrixXd& inequalityMatrix() const override { return C_; }
  const VectorXd& inequalityLower() const override { return lower_rate_; }
  const VectorXd& inequalityUpper() const override { return upper_rate_; }

  const std::string& frame() const;
  pinocchio::FrameIndex frameId() const { return frame_id_; }
  const pinocchio::SE3& region() const { return region_; }
  void setRegion(const pinocchio::SE3& region);  ///< validated first
  const Eigen::Vector3d& lower() const { return lower_; }
  const Eigen::Vector3d& upper() const { return upper_; }
  /// Both at once, validated first.
  void setBounds(const Eigen::Vector3d& lower, const Eigen::Vector3d& upper);
  double gain() const { return gain_; }
  void setGain(double gain);  ///< finite, >= 0 [1/s]
  /// y at the last update (m, region coordinates).
  const Eigen::Vector3d& position() const { return y_; }

 private:
  std::shared_ptr<Robot> robot_;
  pinocchio::FrameIndex frame_id_;
  pinocchio::SE3 region_;
  Eigen::Vector3d lower_, upper_, y_;
  double gain_;
  MatrixXd J_;
  VectorXd ref_;
  MatrixXd jframe_, C_;
  VectorXd lower_rate_, upper_rate_;
};

}  // namespace smoothstack
