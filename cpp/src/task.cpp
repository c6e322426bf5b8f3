#include "smoothstack/task.hpp"

#include <cmath>

#include "smoothstack/errors.hpp"
#include "smoothstack/solver.hpp"

namespace smoothstack {

namespace {
std::string shape(Index r, Index c) { return std::to_string(r) + " x " + std::to_string(c); }
}  // namespace

Task::Task(std::string name, Index rows, Index cols)
    : name_(std::move(name)), rows_(rows), cols_(cols) {
  if (name_.empty()) throw InvalidInput("a task needs a non-empty name");
  if (rows < 0 || cols <= 0) {
    throw InvalidInput("task '" + name_ + "': invalid size " + shape(rows, cols));
  }
  checkRows(rows, "task '" + name_ + "': ");
  checkVariables(cols, ("task '" + name_ + "': nv").c_str());
}

void Task::setDamping(std::optional<double> damping) {
  if (damping && (!std::isfinite(*damping) || *damping < 0.0)) {
    throw InvalidInput("task '" + name_ + "': damping must be finite and >= 0");
  }
  damping_ = damping;
}

LinearTask::LinearTask(std::string name, const MatrixXd& J, const VectorXd& ref)
    : Task(std::move(name), J.rows(), J.cols()) {
  J_.resize(rows(), cols());
  ref_.resize(rows());
  set(J, ref);
}

void LinearTask::set(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref) {
  if (J.rows() != rows() || J.cols() != cols()) {
    throw InvalidInput("task '" + name() + "': J must be " + shape(rows(), cols()) + ", got " +
                       shape(J.rows(), J.cols()));
  }
  if (ref.size() != rows()) {
    throw InvalidInput("task '" + name() + "': ref must have " + std::to_string(rows()) +
                       " entries, got " + std::to_string(ref.size()));
  }
  if (!J.allFinite()) throw InvalidInput("task '" + name() + "': J contains NaN or Inf");
  if (!ref.allFinite()) throw InvalidInput("task '" + name() + "': ref contains NaN or Inf");
  J_ = J;
  ref_ = ref;
}

void LinearTask::setJacobian(const Eigen::Ref<const MatrixXd>& J) { set(J, ref_); }
void LinearTask::setReference(const Eigen::Ref<const VectorXd>& ref) { set(J_, ref); }

}  // namespace smoothstack
