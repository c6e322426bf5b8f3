#include "smoothstack/tasks/robot_task.hpp"

#include <cmath>
#include <limits>

#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {
const std::shared_ptr<Robot>& checked(const std::shared_ptr<Robot>& robot) {
  if (!robot) throw InvalidInput("a robot task needs a robot");
  return robot;
}
}  // namespace

RobotTask::RobotTask(std::string name, std::shared_ptr<Robot> robot, Index rows, double gain,
                     Index inequality_rows)
    : Task(std::move(name), rows, checked(robot)->nv(), inequality_rows),
      robot_(std::move(robot)),
      gain_(0.0) {
  setGain(gain);
  error_.setZero(rows);
  J_.setZero(rows, cols());
  ref_.setZero(rows);
  C_.setZero(inequality_rows, cols());
  lower_.setConstant(inequality_rows, -std::numeric_limits<double>::infinity());
  upper_.setConstant(inequality_rows, std::numeric_limits<double>::infinity());
}

void RobotTask::computeInequalities(Eigen::Ref<MatrixXd> /*C*/, Eigen::Ref<VectorXd> /*lower*/,
                                    Eigen::Ref<VectorXd> /*upper*/) {
  throw InvalidInput("task '" + name() + "' has " + std::to_string(inequalityRows()) +
                     " inequality rows but does not compute them (computeInequalities)");
}

void RobotTask::setGain(double gain) {
  if (!std::isfinite(gain) || gain < 0.0) {
    throw InvalidInput("task '" + name() + "': gain must be finite and >= 0, got " +
                       std::to_string(gain));
  }
  gain_ = gain;
}

void RobotTask::setFeedforward(std::optional<VectorXd> feedforward) {
  if (feedforward) {
    if (feedforward->size() != rows()) {
      throw InvalidInput("task '" + name() + "': feedforward must have " + std::to_string(rows()) +
                         " entries, got " + std::to_string(feedforward->size()));
    }
    if (!feedforward->allFinite()) {
      throw InvalidInput("task '" + name() + "': feedforward must be finite (got NaN or Inf)");
    }
  }
  feedforward_ = std::move(feedforward);
}

void RobotTask::update(double /*time*/) {
  if (!robot_->isUpdated()) {
    throw NotUpdated("task '" + name() + "' evaluated before the first update(q) of robot '" +
                     robot_->name() + "'");
  }
  computeError(error_);
  computeJacobian(J_);
  if (inequalityRows() > 0) computeInequalities(C_, lower_, upper_);
  ref_.noalias() = -gain_ * error_;
  if (feedforward_) ref_ += *feedforward_;
}

Eigen::VectorXi maskRows(const AxisMask& mask, std::size_t axes) {
  if (mask.size() != axes) {
    throw InvalidInput("a mask has " + std::to_string(axes) + " entries, got " +
                       std::to_string(mask.size()));
  }
  Eigen::VectorXi rows(static_cast<Index>(axes));
  Index n = 0;
  for (std::size_t i = 0; i < axes; ++i) {
    if (mask[i]) rows[n++] = static_cast<int>(i);
  }
  if (n == 0) throw InvalidInput("a mask must select at least one axis");
  return rows.head(n);
}

}  // namespace smoothstack
