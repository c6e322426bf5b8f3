#include "smoothstack/solver.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Householder>
#include <algorithm>
#include <cmath>
#include <string>

#include "smoothstack/errors.hpp"

namespace smoothstack {

Cascade::Cascade(Index nv, Index max_rows) { resize(nv, max_rows); }

void Cascade::resize(Index nv, Index max_rows) {
  if (nv != nv_) {
    has_metric_ = false;
    metric_scale_ = 1.0;
    Z0_.resize(0, 0);
  }
  nv_ = nv;
  Zbuf_.resize(nv, nv);
  qdot_.setZero(nv);
  work_.resize(std::max<Index>(nv, 1) + 2 * std::max<Index>(max_rows, 1));
  max_rows_ = 0;
  reserveRows(max_rows);
  reset();
}

void Cascade::reserveRows(Index max_rows) {
  if (max_rows <= max_rows_) return;
  max_rows_ = max_rows;
  W_.resize(nv_, max_rows);
  tau_.resize(max_rows);
  perm_.resize(max_rows);
  b_.resize(max_rows);
  M_.resize(2 * max_rows, max_rows);
  rhs_.resize(2 * max_rows);
  y_.resize(max_rows);
  if (work_.size() < nv_ + 2 * max_rows) work_.resize(nv_ + 2 * max_rows);
}

void Cascade::setMetric(const MatrixXd& W) {
  // W = L L^T; the basis Z0 = L^{-T} is W-orthonormal: Z0^T W Z0 = I.
  Eigen::LLT<MatrixXd> llt(W);
  Z0_ = MatrixXd::Identity(nv_, nv_);
  llt.matrixU().solveInPlace(Z0_);  // U = L^T, so Z0 = U^{-1} = L^{-T}
  metric_scale_ = Z0_.colwise().norm().maxCoeff();
  has_metric_ = true;
  reset();
}

void Cascade::clearMetric() {
  has_metric_ = false;
  metric_scale_ = 1.0;
  reset();
}

void Cascade::reset() {
  if (has_metric_) {
    Zbuf_ = Z0_;
  } else {
    Zbuf_.setIdentity();
  }
  identity_ = !has_metric_;
  off_ = 0;
  r_ = nv_;
  qdot_.setZero();
}

void Cascade::copyStateFrom(const Cascade& other) {
  qdot_ = other.qdot_;
  off_ = other.off_;
  r_ = other.r_;
  identity_ = other.identity_;
  Zbuf_.middleCols(off_, r_) = other.Zbuf_.middleCols(off_, r_);
}

Index Cascade::addLevel(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref,
                        double damping, double rank_threshold, double weight) {
  const Index m = J.rows();
  const Index r = r_;
  if (m == 0 || r == 0) return 0;
  reserveRows(m);

  // b = ref - J qdot: what this level still asks of the null space left to it.
  auto b = b_.head(m);
  b.noalias() = ref;
  b.noalias() -= J * qdot_;

  // W = (J Z)^T, r x m.
  auto W = W_.topLeftCorner(r, m);
  if (identity_) {
    W = J.transpose();
  } else {
    W.noalias() = Zbuf_.middleCols(off_, r).transpose() * J.transpose();
  }

  // Rank threshold from the unprojected Jacobian: when the levels above consumed all the
  // directions this level needs, (J Z) has round-off singular values that must count as 0.
  const double tol = rank_threshold * J.norm() * metric_scale_;

  // Column-pivoted Householder QR of W: W P = Q R, stopped at the numerical rank.
  for (Index j = 0; j < m; ++j) perm_(j) = static_cast<int>(j);
  Index k = 0;
  const Index kmax = std::min(r, m);
  for (Index j = 0; j < kmax; ++j) {
    Index best = j;
    double best_norm = -1.0;
    for (Index c = j; c < m; ++c) {
      const double nrm = W.col(c).segment(j, r - j).squaredNorm();
      if (nrm > best_norm) {
        best_norm = nrm;
        best = c;
      }
    }
    if (!(std::sqrt(best_norm) > tol)) break;
    if (best != j) {
      W.col(j).swap(W.col(best));
      std::swap(perm_(j), perm_(best));
    }
    double beta = 0.0;
    W.col(j).segment(j, r - j).makeHouseholderInPlace(tau_(j), beta);
    W(j, j) = beta;
    if (j + 1 < m) {
      W.block(j, j + 1, r - j, m - j - 1)
          .applyHouseholderOnTheLeft(W.col(j).segment(j + 1, r - j - 1), tau_(j), work_.data());
    }
    ++k;
  }
  if (k == 0) return 0;

  // In the QR coordinates the level reads L y = c with L = R(0:k, :)^T (m x k, full column
  // rank) and c = P^T b. Damped (eq. 7): min ||L y - c||^2 + delta ||y||^2, solved as the
  // least squares of [L; sqrt(delta) I] for accuracy (no normal equations).
  auto y = y_.head(k);
  if (damping <= 0.0 && k == m) {
    // Full row rank, undamped: L is square lower triangular.
    auto L = M_.topLeftCorner(k, k);
    for (Index i = 0; i < k; ++i) {
      for (Index c = 0; c < k; ++c) L(c, i) = c >= i ? W(i, c) : 0.0;
    }
    for (Index c = 0; c < m; ++c) y(c) = b(perm_(c));
    L.triangularView<Eigen::Lower>().solveInPlace(y);
  } else {
    const Index rows = damping > 0.0 ? m + k : m;
    auto M = M_.topLeftCorner(rows, k);
    auto rhs = rhs_.head(rows);
    for (Index i = 0; i < k; ++i) {
      for (Index c = 0; c < m; ++c) M(c, i) = c >= i ? W(i, c) : 0.0;
    }
    for (Index c = 0; c < m; ++c) rhs(c) = b(perm_(c));
    if (damping > 0.0) {
      M.bottomRows(k).setZero();
      M.bottomRows(k).diagonal().setConstant(std::sqrt(damping));
      rhs.tail(k).setZero();
    }
    for (Index i = 0; i < k; ++i) {
      double tau = 0.0;
      double beta = 0.0;
      M.col(i).segment(i, rows - i).makeHouseholderInPlace(tau, beta);
      M(i, i) = beta;
      auto essential = M.col(i).segment(i + 1, rows - i - 1);
      if (i + 1 < k) {
        M.block(i, i + 1, rows - i, k - i - 1)
            .applyHouseholderOnTheLeft(essential, tau, work_.data());
      }
      rhs.segment(i, rows - i).applyHouseholderOnTheLeft(essential, tau, work_.data());
    }
    y = rhs.head(k);
    M.topLeftCorner(k, k).triangularView<Eigen::Upper>().solveInPlace(y);
  }

  // Z <- Z Q: the first k columns span the level's row space (where y lives), the
  // others the null space left to the levels below.
  for (Index i = 0; i < k; ++i) {
    Zbuf_.middleCols(off_ + i, r - i)
        .applyHouseholderOnTheRight(W.col(i).segment(i + 1, r - i - 1), tau_(i), work_.data());
  }
  qdot_.noalias() += weight * (Zbuf_.middleCols(off_, k) * y);
  off_ += k;
  r_ -= k;
  identity_ = false;
  return k;
}

void validateLevel(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref,
                   Index nv, const char* what, Index index) {
  const std::string where = std::string(what) + " " + std::to_string(index) + ": ";
  if (J.cols() != nv) {
    throw InvalidInput(where + "J has " + std::to_string(J.cols()) + " columns, expected " +
                       std::to_string(nv) + " (nv)");
  }
  if (J.rows() != ref.size()) {
    throw InvalidInput(where + "J has " + std::to_string(J.rows()) + " rows but ref has " +
                       std::to_string(ref.size()) + " entries");
  }
  if (!J.allFinite()) throw InvalidInput(where + "J contains NaN or Inf");
  if (!ref.allFinite()) throw InvalidInput(where + "ref contains NaN or Inf");
}

namespace {
void validateOptions(const SolverOptions& o) {
  if (!std::isfinite(o.damping) || o.damping < 0.0) {
    throw InvalidInput("damping must be finite and >= 0, got " + std::to_string(o.damping));
  }
  if (!std::isfinite(o.rank_threshold) || o.rank_threshold < 0.0) {
    throw InvalidInput("rank_threshold must be finite and >= 0, got " +
                       std::to_string(o.rank_threshold));
  }
}
}  // namespace

HierarchicalSolver::HierarchicalSolver(Index nv, SolverOptions options)
    : nv_(nv), options_(options) {
  if (nv <= 0) throw InvalidInput("nv must be positive, got " + std::to_string(nv));
  validateOptions(options);
  cascade_.resize(nv, 6);
}

void HierarchicalSolver::setOptions(const SolverOptions& options) {
  validateOptions(options);
  options_ = options;
}

void validateWeight(const MatrixXd& W, Index nv) {
  if (W.rows() != nv || W.cols() != nv) {
    throw InvalidInput("weight must be " + std::to_string(nv) + " x " + std::to_string(nv) +
                       ", got " + std::to_string(W.rows()) + " x " + std::to_string(W.cols()));
  }
  if (!W.allFinite()) throw InvalidInput("weight contains NaN or Inf");
  if ((W - W.transpose()).norm() > 1e-12 * std::max(1.0, W.norm())) {
    throw InvalidInput("weight must be symmetric");
  }
  Eigen::LLT<MatrixXd> llt(W);
  if (llt.info() != Eigen::Success) throw InvalidInput("weight must be positive definite");
  const double dmin = llt.matrixL().toDenseMatrix().diagonal().cwiseAbs().minCoeff();
  const double dmax = llt.matrixL().toDenseMatrix().diagonal().cwiseAbs().maxCoeff();
  if (!(dmin > 1e-8 * dmax))
    throw InvalidInput("weight must be positive definite (ill-conditioned)");
}

void HierarchicalSolver::setWeight(const MatrixXd& W) {
  validateWeight(W, nv_);
  cascade_.setMetric(W);
}

void HierarchicalSolver::clearWeight() { cascade_.clearMetric(); }

const VectorXd& HierarchicalSolver::solve(const std::vector<LevelRef>& levels) {
  Index max_rows = 0;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const LevelRef& lv = levels[i];
    validateLevel(lv.J, lv.ref, nv_, "level", static_cast<Index>(i));
    if (!std::isfinite(lv.damping)) {
      throw InvalidInput("level " + std::to_string(i) + ": damping must be finite");
    }
    max_rows = std::max(max_rows, lv.J.rows());
  }
  cascade_.reserveRows(max_rows);
  if (diagnostics_.size() != levels.size()) diagnostics_.resize(levels.size());
  cascade_.reset();
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const LevelRef& lv = levels[i];
    const double damping = lv.damping >= 0.0 ? lv.damping : options_.damping;
    diagnostics_[i].rank = cascade_.addLevel(lv.J, lv.ref, damping, options_.rank_threshold);
    diagnostics_[i].nullspace_dim = cascade_.nullspaceDim();
  }
  const VectorXd& qdot = cascade_.qdot();
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const LevelRef& lv = levels[i];
    double sq = 0.0;
    for (Index row = 0; row < lv.J.rows(); ++row) {
      const double e = lv.J.row(row).dot(qdot) - lv.ref(row);
      sq += e * e;
    }
    diagnostics_[i].residual = std::sqrt(sq);
  }
  return qdot;
}

}  // namespace smoothstack
