// The Cascade's core (cascade.hpp): its workspaces and metric, the basis of the null space
// left (implicit as reflectors, or explicit), one level's column-pivoted QR and least squares
// (addLevel), the sensitivity of a level's solution to the fixed values, and the minimum-norm
// point of the affine set left (projectMinNorm). The fixed variables and their multipliers are
// in cascade_multipliers.cpp, the bounded mode in bounded_level.cpp. sensitivity stays here,
// beside addLevelImpl, its only caller: in cascade_multipliers.cpp GCC 12 inlined Eigen's
// helpers differently into addLevelImpl and the paper-size solve ran 8-10% slower
// (smoothstack_bench_core, same instruction count).
#include "smoothstack/cascade.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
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

// Cyclic Jacobi eigendecomposition of the symmetric A (k x k), with Eigen's rotations: A's
// diagonal ends as the eigenvalues, V's columns as the eigenvectors. Allocation-free for any
// k, accurate to round-off of ||A|| (what the fading weights need: they depend on sigma^2 =
// the eigenvalues of L^T L). Eigen's SelfAdjointEigenSolver would allocate for a size that
// changes from level to level.
template <class MA, class MV>
void jacobiEigen(MA&& A, MV&& V) {
  const Index k = A.rows();
  V.setIdentity();
  Eigen::JacobiRotation<double> rot;
  for (int sweep = 0; sweep < 64; ++sweep) {
    double off = 0.0;
    for (Index q = 1; q < k; ++q) off += A.col(q).head(q).squaredNorm();
    if (!(off > 1e-32 * A.diagonal().squaredNorm())) break;
    for (Index p = 0; p + 1 < k; ++p) {
      for (Index q = p + 1; q < k; ++q) {
        if (A(p, q) == 0.0 || !rot.makeJacobi(A, p, q)) continue;
        A.applyOnTheLeft(p, q, rot.adjoint());  // A <- G^T A G, zeroing A(p, q)
        A.applyOnTheRight(p, q, rot);
        V.applyOnTheRight(p, q, rot);  // V <- V G
        A(p, q) = 0.0;
        A(q, p) = 0.0;
      }
    }
  }
}
}  // namespace

Cascade::Cascade(Index nv, Index max_rows) { resize(nv, max_rows); }

void checkNullSpaceFade(double fade, const char* what) {
  if (!(std::isfinite(fade) && fade >= 0.0)) {
    throw InvalidInput(std::string(what) + " must be finite and >= 0, got " + std::to_string(fade));
  }
}

void Cascade::setNullSpaceFade(double fade) {
  checkNullSpaceFade(fade);
  fade_ratio_ = fade;
}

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
  proj_.resize(nv);
  qdot_.setZero(nv);
  work_.resize(std::max<Index>(nv, 1) + 2 * std::max<Index>(max_rows, 1));
  max_rows_ = 0;
  reserveRows(max_rows);
  reset();
}

void Cascade::reserveRows(Index max_rows) {
  if (max_rows <= max_rows_) return;
  max_rows_ = max_rows;
  JZt_.resize(nv_, max_rows);
  Jc_.resize(max_rows, nv_);
  tau_.resize(max_rows);
  perm_.resize(max_rows);
  b_.resize(max_rows);
  M_.resize(2 * max_rows, max_rows);
  rhs_.resize(2 * max_rows);
  y_.resize(max_rows);
  mtau_.resize(max_rows);
  fade_g_.resize(max_rows, max_rows);
  fade_vec_.resize(max_rows, max_rows);
  fade_w_.resize(max_rows);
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
  faded_ = false;
  qdot_.setZero();
}

void Cascade::copyStateFrom(const Cascade& other) {
  qdot_ = other.qdot_;
  off_ = other.off_;
  r_ = other.r_;
  explicit_ = other.explicit_;
  faded_ = other.faded_;
  fade_ratio_ = other.fade_ratio_;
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

  // W = (J Z)^T, r x m, a block of the workspace JZt_. While the levels above used few
  // directions, Z stays implicit: (J Z)^T = rows K.. of Q^T Z0^T J^T, the K kept reflectors
  // applied in order to J^T.
  const Index K = off_;
  if (!explicit_) {
    auto full = JZt_.topLeftCorner(n, m);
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
    JZt_.topLeftCorner(r, m).noalias() =
        Zbuf_.block(0, off_, n, r).transpose().lazyProduct(Jc.transpose());
  }
  auto W = JZt_.block(explicit_ ? 0 : K, 0, r, m);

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

  // Fading null space: the level's weak directions (sigma^2 < K delta), handed down below.
  // None without damping (nothing computed: undamped levels are unchanged, bit for bit).
  const Index weak = damping > 0.0 && fade_ratio_ > 0.0
                         ? weakDirections(W, m, k, damping * inv_scale * inv_scale)
                         : 0;

  // Commit. Z <- Z Q_level: its first k columns span the level's row space, the others the
  // null space left to the levels below.
  if (weak > 0) {
    // Z becomes Z Q_level [V_strong, V_weak diag(w), I]: explicit (reflectors keep Z
    // orthonormal), the level's k columns rotated to its singular directions, strong first;
    // the weak ones, scaled by their weights, join the null space left below.
    if (!explicit_) materialize();
    for (Index i = 0; i < k; ++i) {
      Zbuf_.block(0, off_ + i, n, r - i)
          .applyHouseholderOnTheRight(W.col(i).segment(i + 1, r - i - 1), tau_(i), work_.data());
    }
    auto Zk = Zbuf_.block(0, off_, n, k);
    auto T = Ztmp_.topLeftCorner(n, k);
    T.noalias() = Zk.lazyProduct(fade_vec_.topLeftCorner(k, k));
    Zk = T;
    for (Index j = 0; j < weak; ++j) Zk.col(k - weak + j) *= fade_w_(j);
    if (weight != 0.0) map_.scatterAdd(v_.head(n), weight, qdot_);
    off_ += k - weak;
    r_ -= k - weak;
    faded_ = true;
    return k;
  }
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

Index Cascade::weakDirections(const Eigen::Ref<const MatrixXd>& W, Index m, Index k,
                              double scaled_damping) {
  // In the level's QR coordinates it reads L y = c, L = R(0:k, :)^T (m x k): its singular
  // values are those of J Z (scaled by the power of 2 of addLevelImpl, as the damping).
  const double bound = fade_ratio_ * scaled_damping;
  if (k == 0 || !(bound > 0.0)) return 0;
  auto G = fade_g_.topLeftCorner(k, k);  // L^T L = R R^T
  for (Index i = 0; i < k; ++i) {
    for (Index j = 0; j <= i; ++j) {
      double sum = 0.0;
      for (Index c = i; c < m; ++c) sum += W(i, c) * W(j, c);
      G(i, j) = sum;
      G(j, i) = sum;
    }
  }
  // The common case first: L^T L - K delta I positive definite (its Cholesky, in place in
  // fade_vec_, succeeds), no weak direction.
  {
    Eigen::Ref<MatrixXd> C = fade_vec_.topLeftCorner(k, k);
    C = G;
    C.diagonal().array() -= bound;
    const Eigen::LLT<Eigen::Ref<MatrixXd>> llt(C);
    if (llt.info() == Eigen::Success) return 0;
  }
  auto V = fade_vec_.topLeftCorner(k, k);
  // Up to 8 rows (every frame task), Eigen's tridiagonal QR on storage of fixed capacity (no
  // allocation; about 4x cheaper than the cyclic Jacobi on 6 x 6); the Jacobi above beyond.
  using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 8, 8>;
  bool solved = false;
  if (k <= 8) {
    Eigen::SelfAdjointEigenSolver<Small> eig(Small(G), Eigen::ComputeEigenvectors);
    if (eig.info() == Eigen::Success) {
      V = eig.eigenvectors();
      G.setZero();
      G.diagonal() = eig.eigenvalues();
      solved = true;
    }
  }
  if (!solved) jacobiEigen(G, V);
  // Strong first (eigenvalues descending), the weak ones last with their weights.
  for (Index i = 0; i < k; ++i) {
    Index best = i;
    for (Index j = i + 1; j < k; ++j) {
      if (G(j, j) > G(best, best)) best = j;
    }
    if (best != i) {
      std::swap(G(i, i), G(best, best));
      V.col(i).swap(V.col(best));
    }
  }
  Index weak = 0;
  while (weak < k && G(k - 1 - weak, k - 1 - weak) < bound) ++weak;
  for (Index j = 0; j < weak; ++j) {
    const double f = 1.0 - std::max(G(k - weak + j, k - weak + j), 0.0) / bound;
    fade_w_(j) = f * f;
  }
  return weak;
}

void Cascade::sensitivity(Index m, Index k, Index r, double damping, double weight) {
  // The level's solution map applied to the sensitivity right-hand sides B (m x s): the same
  // factorisation as for b, then the same way back to qdot coordinates. D += weight Z Q [Y; 0].
  const Index s = nfix_;
  auto W = JZt_.block(explicit_ ? 0 : off_, 0, r, m);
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
  // (fixVariables on a faded basis) d(1/2 ||u_fixed||^2)/d(values) = (du/dvalues)^T u: in
  // the level's QR coordinates, Y^T y (Q orthogonal).
  if (fix_rate_u_) fix_rate_.head(s).noalias() = Y.topRows(k).transpose() * y_.head(k);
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

void Cascade::projectMinNorm(VectorXd& out, const VectorXd* anchor) {
  // The minimum W-norm point of qdot + range(Z): qdot - Z Z^T W qdot (Z^T W Z = I). Z is
  // the null space left on the mapped columns and every unmapped column e_c (set to 0).
  // With a metric every column is mapped, in order.
  const Index K = off_;
  const Index r = r_;
  const Index n = map_.size();
  auto u = u_.head(r);
  // (A faded basis: Z Z^T W qdot moves a weak direction of weight w by w^2 of the way, the
  // minimum of 1/2 ||u||^2 + (W qdot)^T Z u; from the anchor, see minNormMultipliers.)
  const VectorXd& x = anchor ? *anchor : qdot_;
  auto g = out.head(n);  // W x, or x on the mapped columns
  if (has_metric_) {
    g.noalias() = metric_ * x;
  } else {
    for (Index i = 0; i < n; ++i) g(i) = x(map_.column(i));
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

}  // namespace smoothstack
