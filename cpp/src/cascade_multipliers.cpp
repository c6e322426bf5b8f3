// The Cascade's fixed variables (cascade.hpp): fixVariables, and each fixed value's
// lexicographic multiplier by the envelope theorem (recordMultipliers); finishLevels, which
// ends a pass. The sensitivity D = d qdot / d values that a level carries down is computed in
// cascade.cpp (Cascade::sensitivity, beside the QR it reuses).
#include "smoothstack/cascade.hpp"

#include <algorithm>
#include <cmath>

namespace smoothstack {

void Cascade::fixVariables(const Eigen::Ref<const Eigen::VectorXi>& idx,
                           const Eigen::Ref<const VectorXd>& values) {
  nfix_ = 0;
  const Index s = idx.size();
  if (s == 0) return;
  if (D_.cols() < nv_) {
    // First use: sized for nv fixed variables, never again.
    sel_.setZero(nv_, nv_);
    D_.resize(nv_, nv_);
    B_.resize(std::max(nv_, max_rows_), nv_);
    Y_.resize(nv_, nv_);
    V_.resize(nv_, nv_);
    Rs_.resize(2 * std::max(nv_, max_rows_), nv_);
    mlevel_.resize(nv_);
    mvalue_.resize(nv_);
    grad_.resize(nv_);
    gtol_.resize(nv_);
    fixval_.resize(nv_);
    fix_rate_.resize(nv_);
    xbefore_.resize(nv_);
  }
  reserveRows(nv_);
  auto E = sel_.topRows(s);
  E.setZero();
  for (Index i = 0; i < s; ++i) E(i, idx(i)) = 1.0;
  D_.leftCols(s).setZero();
  mlevel_.head(s).setConstant(-1);
  mvalue_.head(s).setZero();
  nfix_ = s;
  fixval_.head(s) = values;
  // The sensitivity of this level to its own values is the identity.
  B_.topLeftCorner(s, s).setIdentity();
  xbefore_ = qdot_;
  // The step this level takes, against its sensitivity: what a damped level below charges
  // for the fixed values (its damping term covers this step too, see addBoundedLevel). The
  // damping is ||u||^2 in the basis coordinates: on an orthonormal basis that is the step's
  // W-norm, (x after - before)^T W D; on a faded one, u_fixed^T du/dvalues (sensitivity()).
  fix_rate_u_ = faded_;
  if (fix_rate_u_) fix_rate_.head(s).setZero();
  addLevelImpl(E, values, 0.0, 1e-12, 1.0, true);
  if (fix_rate_u_) {
    fix_rate_u_ = false;
    return;
  }
  xbefore_ = qdot_ - xbefore_;
  if (has_metric_) {
    v_.noalias() = metric_ * xbefore_;
    xbefore_ = v_;
  }
  fix_rate_.head(s).noalias() = D_.leftCols(s).transpose() * xbefore_;
}

void Cascade::recordMultipliers(const VectorXd& gradient, const VectorXd& tolerance,
                                double damping) {
  for (Index j = 0; j < nfix_; ++j) {
    if (mlevel_(j) < 0 && std::abs(gradient(j)) > tolerance(j)) {
      mlevel_(j) = static_cast<int>(level_count_);
      // A damped level: released, the variable would be part of this level's step, whose
      // norm the damping charges (1/2 delta x_j^2); fixed, it is not. The rate of the
      // released problem at x_j = value adds delta * value.
      mvalue_(j) = gradient(j) + damping * fixval_(j);
    }
  }
}

void Cascade::finishLevels() {
  if (box_) {
    finishBounded();
    return;
  }
  if (faded_ && nullspaceDim() > 0) {
    // On a faded basis the levels' steps need not be orthogonal to the null space left, so
    // the minimum norm (eq. 6) is no longer implicit: its level, made explicit. Run in every
    // faded pass, bounded or not, so that a bound's activation does not switch it on.
    projectMinNorm(proj_);
    qdot_ = proj_;
  }
  minNormMultipliers(nullptr);
}

void Cascade::minNormMultipliers(const VectorXd* anchor) {
  if (nfix_ == 0) return;
  // The implicit last level, min 1/2 ||qdot||_W^2: derivative qdot^T W D. On a faded basis
  // the level is min_u 1/2 ||u||^2 + (W x0)^T Z u from the point x0 before the fixed level
  // (the same on an orthonormal basis): derivative x0^T W D + u_fixed^T du/dvalues.
  auto g = grad_.head(nfix_);
  const VectorXd& x = anchor ? *anchor : qdot_;
  if (has_metric_) {
    v_.noalias() = metric_ * x;
  } else {
    v_ = x;
  }
  g.noalias() = D_.leftCols(nfix_).transpose() * v_;
  double scale = v_.norm();
  if (anchor) {
    g += fix_rate_.head(nfix_);
    scale += qdot_.norm();
  }
  for (Index j = 0; j < nfix_; ++j) gtol_(j) = 1e-9 * scale * D_.col(j).norm() + 1e-300;
  recordMultipliers(grad_, gtol_, 0.0);
}

}  // namespace smoothstack
