// Test helpers shared by the solver's and the stack's tests: seeded Gaussian matrices, a
// hierarchy of dense levels, and the damped
// cascade (eq. 8 with the fading null space of cascade.hpp) computed the textbook way
// (thresholded SVDs, explicit bases), an independent reference for HierarchicalSolver and
// the compacted cascade.
#pragma once

#include <Eigen/Dense>
#include <random>
#include <vector>

#include "smoothstack/solver.hpp"

namespace smoothstack::tests {

// A rows x cols matrix of standard normal entries drawn from gen.
inline MatrixXd gaussian(std::mt19937& gen, Index rows, Index cols) {
  std::normal_distribution<double> n;
  return MatrixXd::NullaryExpr(rows, cols, [&] { return n(gen); });
}

struct Problem {
  std::vector<MatrixXd> J;
  std::vector<VectorXd> ref;
  std::vector<LevelRef> levels() const {
    std::vector<LevelRef> out;
    for (std::size_t i = 0; i < J.size(); ++i) out.push_back({J[i], ref[i], -1.0});
    return out;
  }
};

// Level i, in a basis Z of the null space the levels above hand down (Z = I at the start):
// the SVD J_i Z = U S V^T (singular values below 1e-10 ||J_i|| count as zero), q += Z V
// S / (S^2 + damping) U^T (ref_i - J_i q); then Z <- Z [w_j v_j] over the directions of
// weight w_j > 0: 1 for a null direction, (1 - s_j^2 / (K damping))^2 for a kept one (the
// fading null space, K = fade; 0 undamped, with fade = 0 or when s_j^2 >= K damping). With no
// weak direction Z stays orthonormal and this is eq. 8 with the exact projector. With fade > 0,
// the minimum norm is then explicit: q <- q - Z Z^T q (a no-op on an orthonormal Z, to which
// q is orthogonal).
inline VectorXd reference(const Problem& p, Index nv, double damping, double fade = 0.0) {
  VectorXd q = VectorXd::Zero(nv);
  MatrixXd Z = MatrixXd::Identity(nv, nv);
  for (std::size_t i = 0; i < p.J.size(); ++i) {
    // An empty level asks nothing (Eigen's SVD needs rows); an empty basis leaves nothing.
    if (p.J[i].rows() == 0 || Z.cols() == 0) continue;
    const MatrixXd A = p.J[i] * Z;
    Eigen::JacobiSVD<MatrixXd> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double tol = 1e-10 * p.J[i].norm();
    const VectorXd& s = svd.singularValues();
    Index k = 0;
    while (k < s.size() && s(k) > tol) ++k;
    const VectorXd b = p.ref[i] - p.J[i] * q;
    for (Index j = 0; j < k; ++j) {
      q +=
          Z * svd.matrixV().col(j) * (s(j) / (s(j) * s(j) + damping) * svd.matrixU().col(j).dot(b));
    }
    MatrixXd next(nv, Z.cols());
    Index c = 0;
    for (Index j = 0; j < Z.cols(); ++j) {
      double w = 1.0;
      if (j < k) {
        const double f = damping > 0.0 && fade > 0.0 ? 1.0 - s(j) * s(j) / (fade * damping) : 0.0;
        w = f > 0.0 ? f * f : 0.0;
      }
      if (w > 0.0) next.col(c++) = w * (Z * svd.matrixV().col(j));
    }
    Z = next.leftCols(c);
  }
  if (fade > 0.0 && Z.cols() > 0) q -= Z * (Z.transpose() * q);
  return q;
}

}  // namespace smoothstack::tests
