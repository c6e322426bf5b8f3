#include "smoothstack/baselines.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <cmath>
#include <string>

#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {
Index validateAll(const std::vector<LevelRef>& levels, Index nv) {
  checkVariables(nv);
  Index rows = 0;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    validateLevel(levels[i].J, levels[i].ref, nv, "level", static_cast<Index>(i));
    rows += levels[i].J.rows();
  }
  return rows;
}
}  // namespace

VectorXd solveWeighted(const std::vector<LevelRef>& levels, Index nv, double epsilon) {
  if (!std::isfinite(epsilon) || epsilon <= 0.0) {
    throw InvalidInput("epsilon must be finite and > 0, got " + std::to_string(epsilon));
  }
  const Index rows = validateAll(levels, nv);
  // Stack sqrt(eps^i) J_i and the final sqrt(eps^n) I (minimum norm, eq. 12).
  MatrixXd A(rows + nv, nv);
  VectorXd b(rows + nv);
  Index row = 0;
  double w = 1.0;
  const double sqrt_eps = std::sqrt(epsilon);
  for (const LevelRef& lv : levels) {
    const Index m = lv.J.rows();
    A.middleRows(row, m) = w * lv.J;
    b.segment(row, m) = w * lv.ref;
    row += m;
    w *= sqrt_eps;
  }
  A.bottomRows(nv) = w * MatrixXd::Identity(nv, nv);
  b.tail(nv).setZero();
  return A.colPivHouseholderQr().solve(b);
}

VectorXd solveActivation(const std::vector<LevelRef>& levels, Index nv,
                         const std::vector<double>& activation, double damping) {
  if (activation.size() != levels.size()) {
    throw InvalidInput("activation has " + std::to_string(activation.size()) + " entries for " +
                       std::to_string(levels.size()) + " levels");
  }
  for (std::size_t i = 0; i < activation.size(); ++i) {
    if (!std::isfinite(activation[i]) || activation[i] < 0.0) {
      throw InvalidInput("activation " + std::to_string(i) + " must be finite and >= 0");
    }
  }
  if (!std::isfinite(damping) || damping < 0.0) {
    throw InvalidInput("damping must be finite and >= 0, got " + std::to_string(damping));
  }
  const Index rows = validateAll(levels, nv);
  if (rows == 0) return VectorXd::Zero(nv);
  MatrixXd HJ(rows, nv);
  VectorXd He(rows);
  Index row = 0;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const Index m = levels[i].J.rows();
    HJ.middleRows(row, m) = activation[i] * levels[i].J;
    He.segment(row, m) = activation[i] * levels[i].ref;
    row += m;
  }
  if (damping > 0.0) {
    MatrixXd G = HJ * HJ.transpose();
    G.diagonal().array() += damping;
    return HJ.transpose() * G.llt().solve(He);
  }
  // The exact pseudo-inverse: a rank-revealing decomposition with a tight threshold, so
  // that a small but non-zero activation still counts (the source of the jump at 0+).
  Eigen::CompleteOrthogonalDecomposition<MatrixXd> cod(HJ.rows(), HJ.cols());
  cod.setThreshold(1e-12);
  cod.compute(HJ);
  return cod.solve(He);
}

}  // namespace smoothstack
