#include "smoothstack/tasks/com_polygon_task.hpp"

#include <cmath>
#include <limits>

#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {
const std::shared_ptr<Robot>& polygonRobot(const std::shared_ptr<Robot>& robot,
                                           const std::string& name) {
  if (!robot) throw InvalidInput("task '" + name + "': robot is null");
  return robot;
}

Index polygonVertexCount(const MatrixXd& vertices, const std::string& name) {
  if (vertices.cols() != 2 || vertices.rows() < 3) {
    throw InvalidInput("task '" + name + "': vertices must be k x 2 with k >= 3, got " +
                       std::to_string(vertices.rows()) + " x " + std::to_string(vertices.cols()));
  }
  return vertices.rows();
}

void polygonSetting(double value, const std::string& name, const char* what) {
  if (!std::isfinite(value) || value < 0.0) {
    throw InvalidInput("task '" + name + "': " + what + " must be finite and >= 0");
  }
}
}  // namespace

ComPolygonTask::ComPolygonTask(std::string name, std::shared_ptr<Robot> robot,
                               const MatrixXd& vertices, double margin, double gain)
    : Task(name, 0, polygonRobot(robot, name)->nv(), polygonVertexCount(vertices, name)),
      robot_(std::move(robot)),
      margin_(0.0),
      gain_(0.0),
      J_(0, robot_->nv()),
      ref_(0),
      C_(MatrixXd::Zero(vertices.rows(), robot_->nv())),
      lower_(VectorXd::Constant(vertices.rows(), -std::numeric_limits<double>::infinity())),
      upper_(VectorXd::Zero(vertices.rows())),
      distances_(VectorXd::Zero(vertices.rows())) {
  setVertices(vertices);
  setMargin(margin);
  setGain(gain);
}

void ComPolygonTask::setVertices(const MatrixXd& vertices) {
  const Index k = inequalityRows();
  if (vertices.rows() != k || vertices.cols() != 2) {
    throw InvalidInput("task '" + name() + "': vertices must be " + std::to_string(k) +
                       " x 2 (the task's rows are fixed), got " + std::to_string(vertices.rows()) +
                       " x " + std::to_string(vertices.cols()));
  }
  if (!vertices.allFinite()) {
    throw InvalidInput("task '" + name() + "': vertices contain NaN or Inf");
  }
  MatrixXd normals(k, 2);
  VectorXd offsets(k);
  for (Index i = 0; i < k; ++i) {
    const Eigen::Vector2d a = vertices.row(i), b = vertices.row((i + 1) % k),
                          c = vertices.row((i + 2) % k);
    const Eigen::Vector2d e = b - a, f = c - b;
    // Strictly convex and counterclockwise: every turn is a left turn.
    if (e.x() * f.y() - e.y() * f.x() <= 1e-12 * e.norm() * f.norm() || e.norm() == 0.0) {
      throw InvalidInput("task '" + name() +
                         "': vertices must be a strictly convex polygon, counterclockwise "
                         "(vertex " +
                         std::to_string((i + 1) % k) + " is not a left turn)");
    }
    const Eigen::Vector2d n = Eigen::Vector2d(e.y(), -e.x()).normalized();  // outward
    normals.row(i) = n;
    offsets(i) = n.dot(a);
  }
  vertices_ = vertices;
  normals_ = normals;
  offsets_ = offsets;
}

void ComPolygonTask::setMargin(double margin) {
  polygonSetting(margin, name(), "margin");
  margin_ = margin;
}

void ComPolygonTask::setGain(double gain) {
  polygonSetting(gain, name(), "gain");
  gain_ = gain;
}

void ComPolygonTask::update(double /*time*/) {
  robot_->requireUpdated("ComPolygonTask::update");
  const Eigen::Vector3d& c = robot_->com();
  const auto& Jc = robot_->comJacobian();
  C_.noalias() = normals_ * Jc.topRows(2);
  distances_.noalias() = -normals_ * c.head<2>();
  distances_ += offsets_;
  distances_.array() -= margin_;
  upper_ = gain_ * distances_;
}

}  // namespace smoothstack
