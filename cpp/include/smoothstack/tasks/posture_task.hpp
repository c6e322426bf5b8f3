// PostureTask: every actuated joint driven to a reference configuration.
#pragma once

#include "smoothstack/tasks/joint_task.hpp"

namespace smoothstack {

/// e = difference(q*, q)[vIndices], J = I[vIndices] (= [0 I] with a free flyer): dim is the
/// number of actuated velocities (nv - 6 with a free flyer).
class PostureTask : public JointSpaceTask {
 public:
  /// target: a full configuration (its free-flyer part is ignored); default: the robot's q0
  /// (e.g. TALOS's half_sitting). Throws InvalidInput (no actuated joint, a bad target).
  PostureTask(std::string name, std::shared_ptr<Robot> robot,
              std::optional<VectorXd> target = std::nullopt, double gain = 1.0);
};

}  // namespace smoothstack
