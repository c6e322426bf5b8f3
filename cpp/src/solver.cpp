#include "smoothstack/solver.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Householder>
#include <algorithm>
#include <cmath>
#include <string>

#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {
// X <- H X with H = I - tau [1; v] [1; v]^T, column by column. At a cascade's sizes (a few
// columns, tens of rows) this costs a third of Eigen's applyHouseholderOnTheLeft, whose gemv
// and rank-1 update spend more in call overhead than in flops here (callgrind).
template <class Block, class Essential>
void reflect(Block&& X, const Essential& v, double tau) {
  if (tau == 0.0) return;
  const Index t = X.rows() - 1;
  for (Index c = 0; c < X.cols(); ++c) {
    auto col = X.col(c);
    double d = col(0);
    if (t > 0) d += v.dot(col.tail(t));
    d *= tau;
    col(0) -= d;
    if (t > 0) col.tail(t) -= d * v;
  }
}
}  // namespace

Cascade::Cascade(Index nv, Index max_rows) { resize(nv, max_rows); }

void Cascade::resize(Index nv, Index max_rows) {
  if (nv != nv_) {
    has_metric_ = false;
    metric_scale_ = 1.0;
    Z0_.resize(0, 0);
  }
  nv_ = nv;
  map_.resize(nv);
  Zbuf_.resize(nv, nv);
  H_.resize(nv, nv);
  Ztmp_.resize(nv, nv);
  hcoeffs_.resize(nv);
  v_.resize(nv);
  u_.resize(nv);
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
  Jc_.resize(max_rows, nv_);
  tau_.resize(max_rows);
  perm_.resize(max_rows);
  b_.resize(max_rows);
  M_.resize(2 * max_rows, max_rows);
  rhs_.resize(2 * max_rows);
  y_.resize(max_rows);
  mtau_.resize(max_rows);
  if (work_.size() < nv_ + 2 * max_rows) work_.resize(nv_ + 2 * max_rows);
}

void Cascade::setMetric(const MatrixXd& W) {
  // W = L L^T; the basis Z0 = L^{-T} is W-orthonormal: Z0^T W Z0 = I.
  Eigen::LLT<MatrixXd> llt(W);
  Z0_ = MatrixXd::Identity(nv_, nv_);
  llt.matrixU().solveInPlace(Z0_);  // U = L^T, so Z0 = U^{-1} = L^{-T}
  metric_scale_ = Z0_.colwise().norm().maxCoeff();
  metric_ = W;
  has_metric_ = true;
  ++metric_rev_;
  reset();
}

void Cascade::clearMetric() {
  ++metric_rev_;
  has_metric_ = false;
  metric_scale_ = 1.0;
  reset();
}

void Cascade::reset() {
  // The basis starts implicit: Z = Z0 Q(:, K:) with Q the product of the K reflectors kept
  // in H_; nothing to fill here.
  explicit_ = false;
  off_ = 0;
  // No column touched yet: the null space is all of R^nv, outside the compact coordinates.
  // A metric couples the columns: then all of them, from the start.
  map_.clear();
  if (has_metric_) map_.setAll();
  r_ = map_.size();
  nfix_ = 0;
  level_count_ = 0;
  qdot_.setZero();
}

void Cascade::copyStateFrom(const Cascade& other) {
  qdot_ = other.qdot_;
  off_ = other.off_;
  r_ = other.r_;
  explicit_ = other.explicit_;
  map_.copyFrom(other.map_);
  const Index n = map_.size();
  if (explicit_) {
    Zbuf_.block(0, off_, n, r_) = other.Zbuf_.block(0, off_, n, r_);
  } else {
    H_.topLeftCorner(n, off_) = other.H_.topLeftCorner(n, off_);
    hcoeffs_.head(off_) = other.hcoeffs_.head(off_);
  }
  nfix_ = other.nfix_;
  level_count_ = other.level_count_;
  if (nfix_ > 0) {
    D_.leftCols(nfix_) = other.D_.leftCols(nfix_);
    mlevel_.head(nfix_) = other.mlevel_.head(nfix_);
    mvalue_.head(nfix_) = other.mvalue_.head(nfix_);
  }
}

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
  addLevelImpl(E, values, 0.0, 1e-12, 1.0, true);
  // The step this level takes, against its sensitivity: what a damped level below charges
  // for the fixed values (its damping term covers this step too, see addBoundedLevel).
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
  if (nfix_ == 0) return;
  // The implicit last level, min 1/2 ||qdot||_W^2: derivative qdot^T W D.
  auto g = grad_.head(nfix_);
  if (has_metric_) {
    v_.noalias() = metric_ * qdot_;
  } else {
    v_ = qdot_;
  }
  g.noalias() = D_.leftCols(nfix_).transpose() * v_;
  const double scale = v_.norm();
  for (Index j = 0; j < nfix_; ++j) gtol_(j) = 1e-9 * scale * D_.col(j).norm() + 1e-300;
  recordMultipliers(grad_, gtol_, 0.0);
}

void Cascade::materialize() {
  // Z = Z0 Q [0; I_r]: the kept reflectors applied, last first, to the trailing identity.
  const Index n = map_.size();
  auto E = (has_metric_ ? Ztmp_ : Zbuf_).block(0, off_, n, r_);
  E.setZero();
  E.bottomRows(r_).setIdentity();
  for (Index j = off_ - 1; j >= 0; --j) {
    reflect(E.bottomRows(n - j), H_.col(j).segment(j + 1, n - j - 1), hcoeffs_(j));
  }
  if (has_metric_) Zbuf_.middleCols(off_, r_).noalias() = Z0_ * E;
  explicit_ = true;
}

void Cascade::extendColumns(const Eigen::Ref<const MatrixXd>& J) {
  // A column no level above touched is a direction e_c of their null space, orthogonal to
  // everything they used: appended as the last coordinate, on which the kept reflectors act
  // as the identity (their essential parts are 0 there), explicit bases get e_c as a column.
  const Index n0 = map_.size();
  const Index added = map_.extend(J);
  for (Index c = n0; c < n0 + added; ++c) {
    if (!explicit_) {
      H_.row(c).head(off_).setZero();
    } else {
      Zbuf_.row(c).segment(off_, r_).setZero();
      Zbuf_.col(off_ + r_).head(c).setZero();
      Zbuf_(c, off_ + r_) = 1.0;
    }
    ++r_;
  }
}

Index Cascade::addLevel(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref,
                        double damping, double rank_threshold, double weight) {
  if (box_ && weight == 1.0 && J.rows() > 0) {
    return addBoundedLevel(J, ref, damping, rank_threshold);
  }
  if (nfix_ == 0 || J.rows() == 0) {
    const Index k = addLevelImpl(J, ref, damping, rank_threshold, weight, false);
    ++level_count_;
    return k;
  }
  // With fixed variables: B = -J D, the sensitivity right-hand sides, and, by the envelope
  // theorem, the multipliers d(1/2 ||J qdot - ref||^2)/d(values) = (J D)^T (J qdot - ref)
  // with D taken before this level's contribution and qdot after it.
  const Index m = J.rows();
  const Index s = nfix_;
  reserveRows(m);
  if (B_.rows() < m) B_.resize(std::max(m, nv_), nv_);
  auto B = B_.topLeftCorner(m, s);
  B.noalias() = -J * D_.leftCols(s);
  // A derivative below round-off of J D counts as zero: J D of a level implied by the levels
  // above is round-off, not a preference of that level.
  const double jnorm = J.norm();
  for (Index j = 0; j < s; ++j) gtol_(j) = jnorm * D_.col(j).norm();
  const Index k = addLevelImpl(J, ref, damping, rank_threshold, weight, true);
  // b_ is free again: the level's residual J qdot - ref.
  auto w = b_.head(m);
  w.noalias() = J * qdot_;
  w -= ref;
  // addLevelImpl scaled B = -J D_before by 1 / last_scale_ (with the level): undo it here.
  grad_.head(s).noalias() = B.transpose() * w;
  grad_.head(s) *= -last_scale_;
  const double scale = jnorm * qdot_.norm() + ref.norm();
  for (Index j = 0; j < s; ++j) gtol_(j) = 1e-9 * gtol_(j) * scale + 1e-300;
  recordMultipliers(grad_, gtol_, damping);
  ++level_count_;
  return k;
}

Index Cascade::addLevelImpl(const Eigen::Ref<const MatrixXd>& J,
                            const Eigen::Ref<const VectorXd>& ref, double damping,
                            double rank_threshold, double weight, bool track) {
  const Index m = J.rows();
  last_scale_ = 1.0;
  if (m == 0) return 0;
  reserveRows(m);
  // The level works on the columns touched so far (its own included): Jc = J(:, map_).
  extendColumns(J);
  const Index n = map_.size();
  const Index r = r_;
  if (r == 0) return 0;
  // Applying K reflectors costs ~4 m K n per level, an explicit basis ~6 m r n: switch once
  // the levels above hold about twice the directions left (keeps the cost linear in levels).
  // Decided here, with this level's new columns counted: no basis is formed that no level uses.
  if (!explicit_ && off_ > 2 * r) materialize();
  const bool whole = map_.identity() && n == nv_;
  if (!whole) map_.gather(J, Jc_.topLeftCorner(m, n));
  const Eigen::Ref<const MatrixXd> Jc(whole ? J
                                            : Eigen::Ref<const MatrixXd>(Jc_.topLeftCorner(m, n)));

  // b = ref - J qdot: what this level still asks of the null space left to it.
  auto b = b_.head(m);
  b.noalias() = ref;
  b.noalias() -= J * qdot_;

  // W = (J Z)^T, r x m. While the levels above used few directions, Z stays implicit:
  // (J Z)^T = rows K.. of Q^T Z0^T J^T, the K kept reflectors applied in order to J^T.
  const Index K = off_;
  if (!explicit_) {
    auto full = W_.topLeftCorner(n, m);
    if (has_metric_) {
      full.noalias() = Z0_.transpose() * J.transpose();  // every column mapped, in order
    } else {
      full = Jc.transpose();
    }
    for (Index j = 0; j < K; ++j) {
      reflect(full.bottomRows(n - j), H_.col(j).segment(j + 1, n - j - 1), hcoeffs_(j));
    }
  } else {
    // Coefficient-based: at these sizes (r, m <= a few tens) cheaper than Eigen's blocked GEMM.
    W_.topLeftCorner(r, m).noalias() =
        Zbuf_.block(0, off_, n, r).transpose().lazyProduct(Jc.transpose());
  }
  auto W = W_.block(explicit_ ? 0 : K, 0, r, m);

  // The QR below squares column norms: for |J| ~ 1e-160 or less they underflow to 0 (the
  // level would be dropped as rank 0), for ~1e160 or more they overflow. So it works on
  // (J Z)^T / s and b / s, s = 2^e ~ max |J_ij|: a power of 2 scales every floating-point
  // operation exactly, so y is unchanged (bit for bit when nothing under/overflows) and the
  // rank decision below is the same for J and c J at any scale c.
  const double jmax = Jc.cwiseAbs().maxCoeff();  // J's other columns are zero
  if (!(jmax > 0.0)) return 0;
  const double inv_scale = std::ldexp(1.0, -std::clamp(std::ilogb(jmax), -1021, 1021));
  W *= inv_scale;
  b *= inv_scale;
  if (track) {
    B_.topLeftCorner(m, nfix_) *= inv_scale;
    last_scale_ = 1.0 / inv_scale;
  }

  // Rank threshold from the unprojected Jacobian: when the levels above consumed all the
  // directions this level needs, (J Z) has round-off singular values that must count as 0.
  // ||J||_F / s as the plain norm of J / s, whose entries are at most 2 in magnitude: nothing
  // to guard against (stableNorm was an eighth of the solve's instructions).
  const double tol = rank_threshold * (Jc * inv_scale).norm() * metric_scale_;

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
      reflect(W.block(j, j + 1, r - j, m - j - 1), W.col(j).segment(j + 1, r - j - 1), tau_(j));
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
      // delta has the units of J^2: scaled with it.
      M.bottomRows(k).diagonal().setConstant(std::sqrt(damping) * inv_scale);
      rhs.tail(k).setZero();
    }
    for (Index i = 0; i < k; ++i) {
      double tau = 0.0;
      double beta = 0.0;
      M.col(i).segment(i, rows - i).makeHouseholderInPlace(tau, beta);
      mtau_(i) = tau;
      M(i, i) = beta;
      auto essential = M.col(i).segment(i + 1, rows - i - 1);
      if (i + 1 < k) {
        reflect(M.block(i, i + 1, rows - i, k - i - 1), essential, tau);
      }
      reflect(rhs.segment(i, rows - i), essential, tau);
    }
    y = rhs.head(k);
    M.topLeftCorner(k, k).triangularView<Eigen::Upper>().solveInPlace(y);
  }

  // The level's contribution Z Q_level [y; 0], computed before anything is committed: a
  // level whose solution is not finite (finite but absurdly scaled J and ref) is dropped,
  // as rank 0, so that the stack's output stays finite.
  if (!y.allFinite()) return 0;
  auto u = u_.head(r);
  u.setZero();
  u.head(k) = y;
  for (Index i = k - 1; i >= 0; --i) {
    reflect(u.segment(i, r - i), W.col(i).segment(i + 1, r - i - 1), tau_(i));
  }
  if (!explicit_) {
    implicitBasisTimes(u);
  } else {
    v_.head(n).noalias() = Zbuf_.block(0, off_, n, r) * u;
  }
  if (!v_.head(n).allFinite()) return 0;
  if (box_check_) {
    // Bounded mode, a level without held bounds: committed only if its solution stays
    // inside the box (else the state is left as it was, for the level's active set; the
    // columns it mapped and a materialised basis change its representation only).
    for (Index i = 0; i < n; ++i) {
      const Index j = map_.column(i);
      if (!inBox(j, qdot_(j) + weight * v_(i))) {
        box_rejected_ = true;
        return k;
      }
    }
  }
  if (track) sensitivity(m, k, r, damping, weight);

  // Commit. Z <- Z Q_level: its first k columns span the level's row space, the others the
  // null space left to the levels below.
  if (!explicit_) {
    // Keep the level's reflectors (global index K + i acts on coordinates K + i ..).
    for (Index i = 0; i < k; ++i) {
      H_.col(K + i).segment(K + i + 1, r - i - 1) = W.col(i).segment(i + 1, r - i - 1);
      hcoeffs_(K + i) = tau_(i);
    }
  } else {
    for (Index i = 0; i < k; ++i) {
      Zbuf_.block(0, off_ + i, n, r - i)
          .applyHouseholderOnTheRight(W.col(i).segment(i + 1, r - i - 1), tau_(i), work_.data());
    }
  }
  if (weight != 0.0) map_.scatterAdd(v_.head(n), weight, qdot_);
  off_ += k;
  r_ -= k;
  return k;
}

void Cascade::sensitivity(Index m, Index k, Index r, double damping, double weight) {
  // The level's solution map applied to the sensitivity right-hand sides B (m x s): the same
  // factorisation as for b, then the same way back to qdot coordinates. D += weight Z Q [Y; 0].
  const Index s = nfix_;
  auto W = W_.block(explicit_ ? 0 : off_, 0, r, m);
  auto Y = Y_.topLeftCorner(r, s);
  Y.setZero();
  if (damping <= 0.0 && k == m) {
    for (Index c = 0; c < m; ++c) Y.row(c) = B_.row(perm_(c)).head(s);
    // Column by column: a matrix right-hand side would allocate Eigen's blocking workspace.
    for (Index j = 0; j < s; ++j) {
      M_.topLeftCorner(k, k).triangularView<Eigen::Lower>().solveInPlace(Y.col(j).head(k));
    }
  } else {
    const Index rows = damping > 0.0 ? m + k : m;
    auto M = M_.topLeftCorner(rows, k);
    if (Rs_.rows() < rows) Rs_.resize(rows, nv_);  // only for a level larger than any before
    auto R = Rs_.topLeftCorner(rows, s);           // [P^T B; 0]
    for (Index c = 0; c < m; ++c) R.row(c) = B_.row(perm_(c)).head(s);
    if (rows > m) R.bottomRows(rows - m).setZero();
    for (Index i = 0; i < k; ++i) {
      reflect(R.bottomRows(rows - i), M.col(i).segment(i + 1, rows - i - 1), mtau_(i));
    }
    Y.topRows(k) = R.topRows(k);
    for (Index j = 0; j < s; ++j) {
      M.topLeftCorner(k, k).triangularView<Eigen::Upper>().solveInPlace(Y.col(j).head(k));
    }
  }
  for (Index i = k - 1; i >= 0; --i) {
    reflect(Y.bottomRows(r - i), W.col(i).segment(i + 1, r - i - 1), tau_(i));
  }
  const Index n = map_.size();
  auto V = V_.topLeftCorner(n, s);
  if (!explicit_) {
    const Index K = off_;
    V.topRows(K).setZero();
    V.bottomRows(r) = Y;
    for (Index j = K - 1; j >= 0; --j) {
      reflect(V.bottomRows(n - j), H_.col(j).segment(j + 1, n - j - 1), hcoeffs_(j));
    }
    if (has_metric_) {  // n = nv
      Y_.topLeftCorner(nv_, s).noalias() = Z0_ * V;
      V = Y_.topLeftCorner(nv_, s);
    }
  } else {
    V.noalias() = Zbuf_.block(0, off_, n, r) * Y;
  }
  map_.scatterAddRows(V, weight, D_.leftCols(s));
}

// ---------------------------------------------------------------- bounded mode

void Cascade::setBox(const VectorXd* lower, const VectorXd* upper, ActiveSet* state) {
  box_lower_ = lower;
  box_upper_ = upper;
  box_ = state;
  // The fixed levels and the minimum-norm level have up to nv rows: sized once, here.
  if (state) reserveRows(nv_);
}

void Cascade::prepareScratch() {
  // Allocates on first use, or when the sizes grow.
  if (!trial_) trial_ = std::make_unique<Cascade>(nv_, std::max<Index>(max_rows_, 1));
  Cascade& x = *trial_;
  if (x.nv_ != nv_) x.resize(nv_, std::max<Index>(max_rows_, 1));
  x.reserveRows(max_rows_);
  if (x.metric_seen_ != metric_rev_) {
    x.has_metric_ = has_metric_;
    x.metric_scale_ = metric_scale_;
    if (has_metric_) {
      x.Z0_ = Z0_;
      x.metric_ = metric_;
    }
    x.metric_seen_ = metric_rev_;
  }
  if (xcur_.size() != nv_) {
    proj_.resize(nv_);
    xcur_.resize(nv_);
    xprev_.resize(nv_);
    box_idx_.resize(nv_);
    box_val_.resize(nv_);
    tabu_.assign(static_cast<std::size_t>(nv_), 0);
  }
}

bool Cascade::inBox(Index j, double x) const {
  // The bounds' round-off tolerance, relative to each bound (as the tolerance lambda below).
  const double lo = (*box_lower_)(j);
  const double hi = (*box_upper_)(j);
  return x <= hi + 1e-12 * (1.0 + std::abs(hi)) && x >= lo - 1e-12 * (1.0 + std::abs(lo));
}

Index Cascade::addBoundedLevel(const Eigen::Ref<const MatrixXd>& J,
                               const Eigen::Ref<const VectorXd>& ref, double damping,
                               double rank_threshold, bool min_norm) {
  // The level's least squares under the box, in the affine set x_{i-1} + range(Z) the levels
  // above leave -- itself inside the box. A primal active set: the iterate x stays feasible;
  // each pass solves the level with its held variables fixed (an exact level in this null
  // space, then the level: together the equality-constrained least squares, damping
  // included, since the fixed step is orthogonal to the level's), then x moves towards that
  // solution until a bound blocks it (the bound joins the set) or reaches it (a bound whose
  // multiplier has the wrong sign leaves). The levels below get the null space of the level's
  // own rows: their own least squares keep its value J x and meet the box again.
  const VectorXd& lo = *box_lower_;
  const VectorXd& hi = *box_upper_;
  const Index level = level_count_;
  std::vector<signed char>& set = box_->set(level);
  std::vector<double>& rates = box_->rates(level);
  prepareScratch();
  bool any = false;
  for (Index j = 0; j < nv_; ++j) {
    signed char& st = set[j];
    if (lo(j) == hi(j)) st = 1;  // an equality: always held
    if ((st == 1 && !std::isfinite(lo(j))) || (st == 2 && !std::isfinite(hi(j)))) st = 0;
    any = any || st != 0;
    rates[j] = 0.0;
    tabu_[j] = 0;
  }
  auto tolerance = [&](Index j, bool up) { return 1e-12 * (1.0 + std::abs(up ? hi(j) : lo(j))); };
  xprev_ = qdot_;
  if (!any && !min_norm) {  // (the minimum-norm level tried it already: minNormStepInBox)
    // The common case: the level's unbounded solution is inside the box. addLevelImpl
    // commits it only then; a level that adds nothing leaves qdot, which must be inside
    // too (below no level, 0 need not be).
    box_check_ = true;
    box_rejected_ = false;
    const Index k = addLevelImpl(J, ref, damping, rank_threshold, 1.0, false);
    box_check_ = false;
    bool inside = !box_rejected_;
    for (Index j = 0; j < nv_ && inside; ++j) inside = inBox(j, qdot_(j));
    if (inside) {
      ++level_count_;
      return k;
    }
    // Nothing was committed: the state is still the levels above's.
  }
  // A feasible start holding the warm set: x_{i-1} (inside the box below the first level),
  // clamped. A primal active set holds only bounds that hold at its iterate: at the first
  // level (no levels above: any x is in the affine set) the warm set's bounds are put in
  // x; below, a warm bound that x_{i-1} does not sit on is dropped.
  // Below the first level, the warm set is first tried as it is: if the level's solution
  // with it is feasible, that is the start (it holds the set); else the set is cut down.
  xcur_ = xprev_.cwiseMax(lo).cwiseMin(hi);
  const bool first = nullspaceDim() == nv_;
  bool try_warm = false;
  for (Index j = 0; j < nv_; ++j) {
    if (set[j] == 0) continue;
    const double b = set[j] == 1 ? lo(j) : hi(j);
    if (first) {
      xcur_(j) = b;
    } else if (std::abs(xcur_(j) - b) > tolerance(j, set[j] == 2)) {
      try_warm = true;
    }
  }
  const Index cap = 4 * nv_ + 8;
  Index changes = 0;
  Index released = -1;
  Index rank = 0;
  for (Index pass = 0;; ++pass) {
    Index s = 0;
    for (Index j = 0; j < nv_; ++j) {
      if (set[j] == 0) continue;
      box_idx_(s) = static_cast<int>(j);
      box_val_(s) = set[j] == 1 ? lo(j) : hi(j);
      ++s;
    }
    trial_->copyStateFrom(*this);  // the levels above (this is not changed until the commit)
    if (s > 0) trial_->fixVariables(box_idx_.head(s), box_val_.head(s));
    if (min_norm) {
      // min 1/2 ||x||_W^2 in the affine set left: the projection, and the multipliers of
      // the held variables as the unbounded cascade's last level gives them (x^T W D).
      trial_->projectMinNorm(proj_);
      trial_->qdot_ = proj_;
      trial_->finishLevels();
      rank = trial_->nullspaceDim();
    } else {
      rank = trial_->addLevel(J, ref, damping, rank_threshold, 1.0);
    }
    const VectorXd& target = trial_->qdot_;
    if (try_warm) {
      try_warm = false;
      bool feasible = true;
      for (Index j = 0; j < nv_ && feasible; ++j) {
        feasible = inBox(j, target(j));
        if (set[j] != 0) {
          feasible = feasible && std::abs(target(j) - (set[j] == 1 ? lo(j) : hi(j))) <=
                                     tolerance(j, set[j] == 2);
        }
      }
      if (feasible) {
        xcur_ = target;
      } else {
        for (Index j = 0; j < nv_; ++j) {
          if (set[j] != 0 &&
              std::abs(xcur_(j) - (set[j] == 1 ? lo(j) : hi(j))) > tolerance(j, set[j] == 2))
            set[j] = 0;
        }
        --pass;
        continue;
      }
    }
    if (pass > 0) box_->addPasses(1);
    // The first bound met on the way from xcur_ to target.
    Index block = -1;
    signed char side = 0;
    double t = 1.0, worst = 0.0;
    for (Index j = 0; j < nv_; ++j) {
      if (set[j] != 0) continue;
      const double above = target(j) - hi(j);
      const double below = lo(j) - target(j);
      const bool up = above > below;
      const double viol = up ? above : below;
      if (!(viol > tolerance(j, up))) continue;
      const double room = up ? hi(j) - xcur_(j) : xcur_(j) - lo(j);
      const double tj = std::clamp(room / (viol + room), 0.0, 1.0);
      if (block < 0 || tj < t || (tj == t && viol > worst)) {
        block = j;
        t = tj;
        worst = viol;
        side = up ? 2 : 1;
      }
    }
    if (block >= 0) {
      // Released, then blocked at once without progress: keep it (degenerate multiplier).
      if (block == released && t == 0.0) tabu_[block] = 1;
      released = -1;
      xcur_ += t * (target - xcur_);
      set[block] = side;
      xcur_(block) = side == 2 ? hi(block) : lo(block);
      if (++changes > cap + nv_) {  // not reached: each addition fixes a free variable
        box_->markNotConverged();
        break;
      }
      continue;
    }
    xcur_ = target;
    if (s == 0) break;
    // Multipliers of this level's least squares: d(objective)/d(value) of each held
    // variable, objective 1/2 ||J x - ref||^2 + damping/2 ||x - x_{i-1}||^2 (the damping
    // term's share: the fixed step, see fixVariables). A bound held rightly would improve
    // the objective if moved outward: rate >= 0.
    Index best = -1;
    double best_rate = 0.0;
    for (Index e = 0; e < s; ++e) {
      const Index j = box_idx_(e);
      const double g = trial_->grad_(e) + damping * trial_->fix_rate_(e);
      const double release = set[j] == 2 ? g : -g;  // > 0: moving it inside improves
      rates[j] = std::abs(release) > trial_->gtol_(e) ? -release : 0.0;  // 0: round-off
      if (lo(j) == hi(j) || tabu_[j]) continue;
      if (release > trial_->gtol_(e) && release > best_rate) {
        best = e;
        best_rate = release;
      }
    }
    if (best < 0) break;
    if (changes >= cap) {
      box_->markNotConverged();
      break;
    }
    released = box_idx_(best);
    set[released] = 0;
    ++changes;
  }
  box_->addChanges(changes);
  for (Index j = 0; j < nv_; ++j) {
    if (set[j] != 0 && lo(j) != hi(j)) box_->markHeld();
  }
  // Commit: the null space of the level's own rows (none needed below the minimum-norm
  // level), qdot = the level's solution.
  if (!min_norm) addLevelImpl(J, ref, damping, rank_threshold, 1.0, false);
  qdot_ = xcur_;
  ++level_count_;
  return rank;
}

void Cascade::implicitBasisTimes(const Eigen::Ref<const VectorXd>& u) {
  // Z = Z0 Q(:, K:), Q the reflectors kept so far: v = Z u = Z0 Q [0; u], last reflector
  // first. (u may be a view of u_, which the metric case overwrites after reading it.)
  const Index K = off_;
  const Index n = map_.size();
  v_.head(K).setZero();
  v_.segment(K, u.size()) = u;
  for (Index j = K - 1; j >= 0; --j) {
    reflect(v_.segment(j, n - j), H_.col(j).segment(j + 1, n - j - 1), hcoeffs_(j));
  }
  if (has_metric_) {
    u_.noalias() = Z0_ * v_;
    v_ = u_;
  }
}

void Cascade::projectMinNorm(VectorXd& out) {
  // The minimum W-norm point of qdot + range(Z): qdot - Z Z^T W qdot (Z^T W Z = I). Z is
  // the null space left on the mapped columns and every unmapped column e_c (set to 0).
  // With a metric every column is mapped, in order.
  const Index K = off_;
  const Index r = r_;
  const Index n = map_.size();
  auto u = u_.head(r);
  auto g = out.head(n);  // W qdot, or qdot on the mapped columns
  if (has_metric_) {
    g.noalias() = metric_ * qdot_;
  } else {
    for (Index i = 0; i < n; ++i) g(i) = qdot_(map_.column(i));
  }
  if (explicit_) {
    u.noalias() = Zbuf_.block(0, off_, n, r).transpose() * g;
    v_.head(n).noalias() = Zbuf_.block(0, off_, n, r) * u;
  } else {
    // Z^T g = rows K.. of Q^T Z0^T g; Z u = Z0 Q [0; u].
    if (has_metric_) {
      v_.noalias() = Z0_.transpose() * g;
    } else {
      v_.head(n) = g;
    }
    for (Index j = 0; j < K; ++j) {
      reflect(v_.segment(j, n - j), H_.col(j).segment(j + 1, n - j - 1), hcoeffs_(j));
    }
    u = v_.segment(K, r);
    implicitBasisTimes(u);
  }
  out.setZero();  // the unmapped columns: 0
  for (Index i = 0; i < n; ++i) {
    const Index j = map_.column(i);
    out(j) = qdot_(j) - v_(i);
  }
}

bool Cascade::minNormStepInBox() {
  // The unbounded minimum-norm level, taken if it stays inside the box.
  projectMinNorm(proj_);
  for (Index j = 0; j < nv_; ++j) {
    if (!inBox(j, proj_(j))) return false;
  }
  qdot_ = proj_;
  return true;
}

void Cascade::finishBounded() {
  const VectorXd& lo = *box_lower_;
  const VectorXd& hi = *box_upper_;
  if (box_->held() && nullspaceDim() > 0) {
    // The implicit last level, min ||qdot||_W, under the box: where a bound held, the
    // levels' steps need not be the minimum norm of the final set any more.
    // Its unbounded solution first: strictly convex, so if inside the box it is the answer
    // (the common case, and no QR of an nv-row level).
    if (minNormStepInBox()) {
      std::vector<signed char>& set = box_->set(level_count_);
      std::vector<double>& rates = box_->rates(level_count_);
      for (Index j = 0; j < nv_; ++j) {
        set[j] = lo(j) == hi(j) ? 1 : 0;
        rates[j] = 0.0;
      }
    } else {
      addBoundedLevel(sel_.topRows(0), u_.head(0), 0.0, 0.0, true);
      --level_count_;  // not one of the caller's levels
    }
  }
  qdot_ = qdot_.cwiseMax(lo).cwiseMin(hi);  // round-off of the fixed levels
  std::vector<Saturation>& out = box_->saturationOut();
  out.clear();
  const Index levels = std::min(box_->levels(), level_count_ + 1);
  for (Index j = 0; j < nv_; ++j) {
    const bool at_hi = std::isfinite(hi(j)) && qdot_(j) >= hi(j) - 1e-12 * (1.0 + std::abs(hi(j)));
    const bool at_lo = std::isfinite(lo(j)) && qdot_(j) <= lo(j) + 1e-12 * (1.0 + std::abs(lo(j)));
    if (!at_hi && !at_lo) continue;
    // A joint that merely rests on a bound no level holds (an unused joint at a limit) is
    // not reported: the box changes nothing there, as in the unbounded solve.
    const signed char held = at_hi ? 2 : 1;
    bool in_set = lo(j) == hi(j);
    for (Index l = 0; l < levels && !in_set; ++l) in_set = box_->set(l)[j] == held;
    if (!in_set) continue;
    Saturation sat;
    sat.joint = j;
    sat.side = at_hi ? BoundSide::Upper : BoundSide::Lower;
    sat.value = at_hi ? hi(j) : lo(j);
    qdot_(j) = sat.value;  // on the bound, not 1e-16 off it
    if (lo(j) != hi(j)) {
      for (Index l = 0; l < levels; ++l) {
        if (box_->set(l)[j] == held && box_->rates(l)[j] > 0.0) {
          sat.level = l;
          sat.multiplier = box_->rates(l)[j];
          break;
        }
      }
    }
    out.push_back(sat);
  }
}

double residualNorm(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref,
                    const VectorXd& qdot) {
  double sq = 0.0;
  for (Index row = 0; row < J.rows(); ++row) {
    const double e = J.row(row).dot(qdot) - ref(row);
    sq += e * e;
  }
  return std::sqrt(sq);
}

void checkVariables(Index nv, const char* what) {
  if (nv <= 0)
    throw InvalidInput(std::string(what) + " must be positive, got " + std::to_string(nv));
  if (nv > kMaxVariables) {
    throw InvalidInput(std::string(what) + " = " + std::to_string(nv) + " is above the limit of " +
                       std::to_string(kMaxVariables) +
                       " variables (the workspaces grow as nv^2: smoothstack::kMaxVariables)");
  }
}

void checkRows(Index rows, const std::string& where) {
  if (rows < 0) throw InvalidInput(where + "negative number of rows " + std::to_string(rows));
  if (rows > kMaxTaskRows) {
    throw InvalidInput(where + std::to_string(rows) + " rows are above the limit of " +
                       std::to_string(kMaxTaskRows) + " rows per task (smoothstack::kMaxTaskRows)");
  }
}

void validateLevel(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref,
                   Index nv, const char* what, Index index) {
  const std::string where = std::string(what) + " " + std::to_string(index) + ": ";
  if (J.cols() != nv) {
    throw InvalidInput(where + "J has " + std::to_string(J.cols()) + " columns, expected " +
                       std::to_string(nv) + " (nv)");
  }
  checkRows(J.rows(), where);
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
  checkVariables(nv);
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

void HierarchicalSolver::validate(const std::vector<LevelRef>& levels) {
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
}

void HierarchicalSolver::addLevels(Cascade& c, const std::vector<LevelRef>& levels) {
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const LevelRef& lv = levels[i];
    const double damping = lv.damping >= 0.0 ? lv.damping : options_.damping;
    diagnostics_[i].rank = c.addLevel(lv.J, lv.ref, damping, options_.rank_threshold);
    diagnostics_[i].nullspace_dim = c.nullspaceDim();
  }
}

void HierarchicalSolver::finish(const std::vector<LevelRef>& levels) {
  const VectorXd& qdot = cascade_.qdot();
  for (std::size_t i = 0; i < levels.size(); ++i) {
    diagnostics_[i].residual = residualNorm(levels[i].J, levels[i].ref, qdot);
  }
}

const VectorXd& HierarchicalSolver::solve(const std::vector<LevelRef>& levels) {
  validate(levels);
  bounded_ = false;
  cascade_.reset();
  addLevels(cascade_, levels);
  finish(levels);
  return cascade_.qdot();
}

const VectorXd& HierarchicalSolver::solve(const std::vector<LevelRef>& levels,
                                          const Eigen::Ref<const VectorXd>& lower,
                                          const Eigen::Ref<const VectorXd>& upper) {
  validate(levels);
  validateBounds(lower, upper, nv_);
  if (active_set_.nv() != nv_) active_set_.resize(nv_);
  lower_ = lower;
  upper_ = upper;
  bounded_ = true;
  active_set_.beginSolve();
  cascade_.setBox(&lower_, &upper_, &active_set_);
  cascade_.reset();
  addLevels(cascade_, levels);
  cascade_.finishLevels();
  cascade_.setBox(nullptr, nullptr, nullptr);
  finish(levels);
  return cascade_.qdot();
}

const std::vector<Saturation>& HierarchicalSolver::saturation() const {
  static const std::vector<Saturation> none;
  return bounded_ ? active_set_.saturation() : none;
}

}  // namespace smoothstack
