// Test helpers shared by the solver's tests: a hierarchy of dense levels, and the damped
// cascade of eq. 8 computed the textbook way (thresholded SVDs, explicit projectors), an
// independent reference for HierarchicalSolver and the compacted cascade.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "smoothstack/solver.hpp"

namespace smoothstack::tests {

struct Problem {
  std::vector<MatrixXd> J;
  std::vector<VectorXd> ref;
  std::vector<LevelRef> levels() const {
    std::vector<LevelRef> out;
    for (std::size_t i = 0; i < J.size(); ++i) out.push_back({J[i], ref[i], -1.0});
    return out;
  }
};

// Level i: q += (J_i P)^+_damped (ref_i - J_i q), then P projects onto the null space of
// the levels so far (singular values below 1e-10 ||J_i|| count as zero).
inline VectorXd reference(const Problem& p, Index nv, double damping) {
  VectorXd q = VectorXd::Zero(nv);
  MatrixXd P = MatrixXd::Identity(nv, nv);
  for (std::size_t i = 0; i < p.J.size(); ++i) {
    if (p.J[i].rows() == 0) continue;  // an empty level asks nothing (Eigen's SVD needs rows)
    const MatrixXd A = p.J[i] * P;
    Eigen::JacobiSVD<MatrixXd> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double tol = 1e-10 * p.J[i].norm();
    const VectorXd& s = svd.singularValues();
    Index k = 0;
    while (k < s.size() && s(k) > tol) ++k;
    const VectorXd b = p.ref[i] - p.J[i] * q;
    for (Index j = 0; j < k; ++j) {
      q += svd.matrixV().col(j) * (s(j) / (s(j) * s(j) + damping) * svd.matrixU().col(j).dot(b));
    }
    P -= svd.matrixV().leftCols(k) * svd.matrixV().leftCols(k).transpose();
  }
  return q;
}

}  // namespace smoothstack::tests
