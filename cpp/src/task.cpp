#include "smoothstack/task.hpp"

#include <cmath>

#include "smoothstack/errors.hpp"
#include "smoothstack/inequality_cascade.hpp"
#include "smoothstack/solver.hpp"

namespace smoothstack {

namespace {
std::string shape(Index r, Index c) { return std::to_string(r) + " x " + std::to_string(c); }
}  // namespace

Task::Task(std::string name, Index rows, Index cols, Index inequality_rows)
    : name_(std::move(name)), rows_(rows), cols_(cols), inequality_rows_(inequality_rows) {
  if (name_.empty()) throw InvalidInput("a task needs a non-empty name");
  if (rows < 0 || cols <= 0 || inequality_rows < 0) {
    throw InvalidInput("task '" + name_ + "': invalid size " + shape(rows, cols) + " with " +
                       std::to_string(inequality_rows) + " inequality rows");
  }
  if (rows + inequality_rows == 0) {
    throw InvalidInput("task '" + name_ + "': a task needs at least one row (J or C)");
  }
  checkRows(rows, "task '" + name_ + "': ");
  checkRows(inequality_rows, "task '" + name_ + "': inequality ");
  checkVariables(cols, ("task '" + name_ + "': nv").c_str());
}

namespace {
// What a task without inequality rows returns (never resized).
const MatrixXd& noRows() {
  static const MatrixXd empty;
  return empty;
}
const VectorXd& noBounds() {
  static const VectorXd empty;
  return empty;
}
}  // namespace

const MatrixXd& Task::inequalityMatrix() const { return noRows(); }
const VectorXd& Task::inequalityLower() const { return noBounds(); }
const VectorXd& Task::inequalityUpper() const { return noBounds(); }

void validateTaskInequalities(const Task& task) {
  const Index m = task.inequalityRows();
  if (m == 0) return;
  const std::string where = "task '" + task.name() + "': ";
  const MatrixXd& C = task.inequalityMatrix();
  if (C.rows() != m || C.cols() != task.cols()) {
    throw InvalidInput(where + "C is " + shape(C.rows(), C.cols()) + ", expected " +
                       shape(m, task.cols()));
  }
  validateInequalities({C, task.inequalityLower(), task.inequalityUpper()}, task.cols(), where);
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

LinearTask::LinearTask(std::string name, const MatrixXd& J, const VectorXd& ref, const MatrixXd& C,
                       const VectorXd& lower, const VectorXd& upper)
    : Task(std::move(name), J.rows(), J.cols(), C.rows()) {
  J_.resize(rows(), cols());
  ref_.resize(rows());
  C_.resize(inequalityRows(), cols());
  lower_.resize(inequalityRows());
  upper_.resize(inequalityRows());
  set(J, ref);
  setInequalities(C, lower, upper);
}

void LinearTask::setInequalities(const Eigen::Ref<const MatrixXd>& C,
                                 const Eigen::Ref<const VectorXd>& lower,
                                 const Eigen::Ref<const VectorXd>& upper) {
  const std::string where = "task '" + name() + "': ";
  if (C.rows() != inequalityRows() || C.cols() != cols()) {
    throw InvalidInput(where + "C must be " + shape(inequalityRows(), cols()) + ", got " +
                       shape(C.rows(), C.cols()));
  }
  validateInequalities({C, lower, upper}, cols(), where);
  C_ = C;
  lower_ = lower;
  upper_ = upper;
}

void LinearTask::setInequalityBounds(const Eigen::Ref<const VectorXd>& lower,
                                     const Eigen::Ref<const VectorXd>& upper) {
  setInequalities(C_, lower, upper);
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
