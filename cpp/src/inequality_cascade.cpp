// InequalityCascade (inequality_cascade.hpp): the lexicographic hierarchy with inequality rows
// at every level, one primal active set per level, dense.
#include "smoothstack/inequality_cascade.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "smoothstack/errors.hpp"
#include "smoothstack/limits.hpp"

namespace smoothstack {

namespace {

constexpr double kUnbounded = std::numeric_limits<double>::infinity();

// A basis of the null space of K (k x n), orthonormal; I for k = 0.
MatrixXd nullspaceBasis(const MatrixXd& K, Index n, double threshold) {
  if (K.rows() == 0 || n == 0) return MatrixXd::Identity(n, n);
  Eigen::ColPivHouseholderQR<MatrixXd> qr(K.transpose());
  qr.setThreshold(threshold);
  const Index rank = qr.rank();
  MatrixXd Q = qr.householderQ() * MatrixXd::Identity(n, n);
  return Q.rightCols(n - rank);
}

Index rankOf(const MatrixXd& K, double threshold) {
  if (K.rows() == 0 || K.cols() == 0) return 0;
  Eigen::ColPivHouseholderQR<MatrixXd> qr(K);
  qr.setThreshold(threshold);
  return qr.rank();
}

// One level: min 1/2 ||M z - t||^2 subject to Ez z = Ez z0 and lo <= G z <= hi, from z = z0
// feasible (the equality rows keep the values they have at z0).
// `state` (one per row of G): 0 free, +1 held at hi, -1 held at lo; it starts empty (every row
// free) and ends as the active set of the solution.
struct LevelProblem {
  const MatrixXd& M;
  const VectorXd& t;
  const MatrixXd& Ez;
  const MatrixXd& G;
  const VectorXd& lo;
  const VectorXd& hi;
  /// M has full column rank (a damped level, the minimum-norm level): M^T M is positive
  /// definite, and the steps come from its Cholesky factor instead of a rank-revealing one.
  bool definite = false;
  /// The norm of each row of G before a reduction to a null space (nullptr: G's own). A row
  /// that the reduction made zero up to round-off (it is a combination of the equalities
  /// above: its value cannot change) is then seen as such, and never held: held, its
  /// round-off would stand for a direction and forbid it.
  const VectorXd* row_scale = nullptr;
};

void solveActiveSet(const LevelProblem& pb, double threshold, VectorXd& z,
                    std::vector<signed char>& state, InequalityDiagnostics& out) {
  const Index nz = z.size();
  const Index rG = pb.G.rows();
  const Index rE = pb.Ez.rows();
  state.assign(static_cast<std::size_t>(rG), 0);
  if (nz == 0) {  // nothing left to move (the levels above fixed everything)
    out.converged = true;
    out.iterations += 1;
    return;
  }
  // A row whose norm here is below the rank threshold of its own is constant to round-off:
  // it never blocks a step, so it is never held.
  VectorXd row_norm(rG);
  std::vector<bool> constant(static_cast<std::size_t>(rG));
  for (Index i = 0; i < rG; ++i) {
    const double here = pb.G.row(i).norm();
    row_norm(i) = pb.row_scale ? (*pb.row_scale)(i) : here;
    constant[static_cast<std::size_t>(i)] = here <= threshold * row_norm(i);
  }
  // Each iteration either adds a row (at most nz independent ones) or releases one with a
  // negative multiplier, which strictly lowers the objective when the next step is not zero:
  // the cap bounds what round-off could make cycle at a degenerate vertex.
  const Index cap = 10 * (nz + rG) + 50;
  out.converged = false;
  Index it = 0;
  std::vector<Index> held;
  const MatrixXd H = pb.definite ? MatrixXd(pb.M.transpose() * pb.M) : MatrixXd();
  for (; it < cap; ++it) {
    held.clear();
    for (Index i = 0; i < rG; ++i)
      if (state[static_cast<std::size_t>(i)] != 0) held.push_back(i);
    const Index k = static_cast<Index>(held.size());
    MatrixXd K(rE + k, nz);
    if (rE > 0) K.topRows(rE) = pb.Ez;
    for (Index j = 0; j < k; ++j) K.row(rE + j) = pb.G.row(held[static_cast<std::size_t>(j)]);

    // The minimum-norm least-squares step in the null space of the held rows (nothing held:
    // the whole space, without a basis).
    const VectorXd r = pb.M * z - pb.t;
    VectorXd p = VectorXd::Zero(nz);
    if (pb.definite) {
      // min 1/2 p^T H p + g^T p over p = N w: (N^T H N) w = -N^T g, H positive definite.
      const VectorXd g = pb.M.transpose() * r;
      if (K.rows() == 0) {
        p = -H.llt().solve(g);
      } else {
        const MatrixXd N = nullspaceBasis(K, nz, threshold);
        if (N.cols() > 0) {
          const MatrixXd HN = H * N;
          const MatrixXd reduced = N.transpose() * HN;
          p = -(N * reduced.llt().solve(N.transpose() * g));
        }
      }
    } else {
      // The threshold decides the rank in compute(): set before it.
      Eigen::CompleteOrthogonalDecomposition<MatrixXd> cod;
      cod.setThreshold(threshold);
      if (K.rows() == 0) {
        cod.compute(pb.M);
        p = -cod.solve(r);
      } else {
        const MatrixXd N = nullspaceBasis(K, nz, threshold);
        if (N.cols() > 0) {
          cod.compute(pb.M * N);
          p = -(N * cod.solve(r));
        }
      }
    }

    // Ratio test: the first free row the step would cross (lowest index on a tie).
    double alpha = 1.0;
    Index block = -1;
    signed char side = 0;
    const double pnorm = p.norm();
    for (Index i = 0; i < rG && pnorm > 0.0; ++i) {
      if (state[static_cast<std::size_t>(i)] != 0 || constant[static_cast<std::size_t>(i)])
        continue;
      const double s = pb.G.row(i).dot(p);
      const double eps = 1e-13 * row_norm(i) * pnorm;
      const double g = pb.G.row(i).dot(z);
      double a = kUnbounded;
      signed char sd = 0;
      if (s > eps && pb.hi(i) < kUnbounded) {
        a = std::max(0.0, (pb.hi(i) - g) / s);
        sd = 1;
      } else if (s < -eps && pb.lo(i) > -kUnbounded) {
        a = std::max(0.0, (pb.lo(i) - g) / s);
        sd = -1;
      }
      if (a < alpha) {
        alpha = a;
        block = i;
        side = sd;
      }
    }
    if (block >= 0) {
      z += alpha * p;
      state[static_cast<std::size_t>(block)] = side;
      continue;
    }
    z += p;

    // At the minimum on the held rows: their multipliers, grad + K^T mu = 0. A row held at
    // its upper bound needs mu >= 0, at its lower bound mu <= 0 (lo = hi: either sign).
    if (k == 0) {
      out.converged = true;
      break;
    }
    const VectorXd grad = pb.M.transpose() * (pb.M * z - pb.t);
    Eigen::CompleteOrthogonalDecomposition<MatrixXd> kkt;
    kkt.setThreshold(threshold);
    kkt.compute(K.transpose());
    const VectorXd mu = kkt.solve(-grad);
    const double tol = 1e-9 * std::max(1.0, grad.lpNorm<Eigen::Infinity>());
    Index worst = -1;
    double worst_value = -tol;
    for (Index j = 0; j < k; ++j) {
      const Index i = held[static_cast<std::size_t>(j)];
      if (pb.lo(i) == pb.hi(i)) continue;
      const double signed_mu = mu(rE + j) * state[static_cast<std::size_t>(i)];
      if (signed_mu < worst_value) {
        worst_value = signed_mu;
        worst = i;
      }
    }
    if (worst < 0) {
      out.converged = true;
      break;
    }
    state[static_cast<std::size_t>(worst)] = 0;
  }
  out.iterations += it + (out.converged ? 1 : 0);
}

// The same problem in the null space of the equalities: z = z0 + Z w, Z (nz x r) an
// orthonormal basis of the null space of Ez, from w = 0. Smaller than the original (r <= nz)
// and without the equality rows in every working set.
void solveInNullspace(const LevelProblem& pb, const MatrixXd& Z, double threshold, VectorXd& z,
                      std::vector<signed char>& state, InequalityDiagnostics& out) {
  const MatrixXd Mz = pb.M * Z;
  const VectorXd tz = pb.t - pb.M * z;
  const MatrixXd Gz = pb.G * Z;
  const VectorXd g0 = pb.G * z;
  const VectorXd lo = pb.lo - g0;
  const VectorXd hi = pb.hi - g0;
  const MatrixXd none(0, Z.cols());
  // Z is orthonormal: a step of w moves z as far, so the rows' own norms scale the ratio test.
  const VectorXd scale = pb.G.rowwise().norm();
  VectorXd w = VectorXd::Zero(Z.cols());
  solveActiveSet({Mz, tz, none, Gz, lo, hi, pb.definite, &scale}, threshold, w, state, out);
  z.noalias() += Z * w;
}
}  // namespace

void validateInequalities(const InequalityRef& rows, Index nv, Index index) {
  validateInequalities(rows, nv, "level " + std::to_string(index) + ": ");
}

void validateInequalities(const InequalityRef& rows, Index nv, const std::string& where) {
  if (rows.C.cols() != nv && rows.C.rows() > 0) {
    throw InvalidInput(where + "C has " + std::to_string(rows.C.cols()) + " columns, expected " +
                       std::to_string(nv) + " (nv)");
  }
  checkRows(rows.C.rows(), where);
  if (rows.lower.size() != rows.C.rows() || rows.upper.size() != rows.C.rows()) {
    throw InvalidInput(where + "C has " + std::to_string(rows.C.rows()) + " rows but lower has " +
                       std::to_string(rows.lower.size()) + " entries and upper " +
                       std::to_string(rows.upper.size()));
  }
  if (!rows.C.allFinite()) throw InvalidInput(where + "C contains NaN or Inf");
  validateBoundValues(rows.lower, rows.upper, where + "inequality rows: ");
}

void InequalityCascade::resize(Index nv) {
  nv_ = nv;
  x_ = VectorXd::Zero(nv);
}

void InequalityCascade::setMetricFactor(const MatrixXd* L) { L_ = L; }

bool InequalityCascade::converged() const {
  return std::all_of(diagnostics_.begin(), diagnostics_.end(),
                     [](const InequalityDiagnostics& d) { return d.converged; });
}

const VectorXd& InequalityCascade::solve(const std::vector<LevelRef>& levels,
                                         const std::vector<InequalityRef>& inequalities,
                                         const std::vector<double>& dampings, const VectorXd& lower,
                                         const VectorXd& upper, double rank_threshold) {
  const Index n = nv_;
  const double threshold = std::max(rank_threshold, 1e-14);
  const std::size_t count = levels.size();
  diagnostics_.assign(count, {});
  ranks_.assign(count, 0);
  nullspace_dims_.assign(count, n);
  slacks_.assign(count, VectorXd());

  // The box: the rows of the identity with a finite bound, above every level. The first level
  // starts from the point of the box nearest 0 (feasible), and its damping is eq. 7's, towards
  // 0, as in Cascade, whether 0 is in the box or not.
  x_ = VectorXd::Zero(n).cwiseMax(lower).cwiseMin(upper);
  E_.resize(0, n);
  Index boxed = 0;
  for (Index j = 0; j < n; ++j) boxed += (lower(j) > -kUnbounded || upper(j) < kUnbounded) ? 1 : 0;
  G_ = MatrixXd::Zero(boxed, n);
  lo_.resize(boxed);
  hi_.resize(boxed);
  for (Index j = 0, i = 0; j < n; ++j) {
    if (lower(j) == -kUnbounded && upper(j) == kUnbounded) continue;
    G_(i, j) = 1.0;
    lo_(i) = lower(j);
    hi_(i) = upper(j);
    ++i;
  }
  const MatrixXd Lt = L_ ? MatrixXd(L_->transpose()) : MatrixXd::Identity(n, n);

  std::vector<signed char> state;
  std::vector<Index> kept;
  MatrixXd N = MatrixXd::Identity(n, n);  // a basis of the null space of E_
  for (std::size_t k = 0; k < count; ++k) {
    const LevelRef& lv = levels[k];
    const InequalityRef& all = inequalities[k];
    const Index m = lv.J.rows();
    // A row unbounded on both sides never binds: it takes no slack and is not kept below.
    kept.clear();
    for (Index i = 0; i < all.C.rows(); ++i) {
      if (all.lower(i) > -kUnbounded || all.upper(i) < kUnbounded) kept.push_back(i);
    }
    const Index p = static_cast<Index>(kept.size());
    MatrixXd C(p, n);
    VectorXd lower_k(p), upper_k(p);
    for (Index j = 0; j < p; ++j) {
      const Index i = kept[static_cast<std::size_t>(j)];
      C.row(j) = all.C.row(i);
      lower_k(j) = all.lower(i);
      upper_k(j) = all.upper(i);
    }
    const Index nz = n + p;
    const double delta = dampings[k];
    const Index damped_rows = delta > 0.0 ? n : 0;

    // z = (x, v); 1/2 ||M z - t||^2 = 1/2 ||A x - b||^2 + 1/2 ||v||^2 + 1/2 delta ||x -
    // x_prev||_W^2.
    MatrixXd M = MatrixXd::Zero(m + p + damped_rows, nz);
    VectorXd t = VectorXd::Zero(M.rows());
    M.topLeftCorner(m, n) = lv.J;
    t.head(m) = lv.ref;
    M.block(m, n, p, p).setIdentity();
    if (damped_rows > 0) {
      const double s = std::sqrt(delta);
      M.bottomLeftCorner(n, n) = s * Lt;
      if (k > 0) t.tail(n) = s * (Lt * x_);  // (k = 0: the anchor 0, t's zeros)
    }
    const MatrixXd Ez(0, nz);  // the equalities above: the null space below takes them
    const Index rG = G_.rows();
    MatrixXd G = MatrixXd::Zero(rG + p, nz);
    G.topLeftCorner(rG, n) = G_;
    G.bottomLeftCorner(p, n) = C;
    G.bottomRightCorner(p, p) = -MatrixXd::Identity(p, p);
    VectorXd lo(rG + p), hi(rG + p);
    lo << lo_, lower_k;
    hi << hi_, upper_k;

    // Start from the level above's solution, each own row's slack its violation there.
    VectorXd z(nz);
    z.head(n) = x_;
    const VectorXd cx = C * x_;
    z.tail(p) = cx - cx.cwiseMax(lower_k).cwiseMin(upper_k);

    ranks_[k] = rankOf(MatrixXd(lv.J * N), threshold);

    InequalityDiagnostics& d = diagnostics_[k];
    // In the null space of the equalities above (N; the slacks are free): z = z0 + Z w.
    MatrixXd Z = MatrixXd::Zero(nz, E_.rows() == 0 ? 0 : N.cols() + p);
    if (E_.rows() > 0) {
      Z.topLeftCorner(n, N.cols()) = N;
      Z.bottomRightCorner(p, p).setIdentity();
    }
    const LevelProblem level{M, t, Ez, G, lo, hi, delta > 0.0};
    if (E_.rows() == 0) {
      solveActiveSet(level, threshold, z, state, d);  // (Z = I)
    } else {
      solveInNullspace(level, Z, threshold, z, state, d);
    }
    x_ = z.head(n);
    const VectorXd v = z.tail(p);
    for (Index i = 0; i < p; ++i) d.active += state[static_cast<std::size_t>(rG + i)] != 0 ? 1 : 0;
    d.violation = v.norm();
    slacks_[k] = VectorXd::Zero(all.C.rows());
    for (Index j = 0; j < p; ++j) slacks_[k](kept[static_cast<std::size_t>(j)]) = v(j);

    // What this level fixes for the levels below.
    E_.conservativeResize(E_.rows() + m, n);
    E_.bottomRows(m) = lv.J;
    G_.conservativeResize(rG + p, n);
    G_.bottomRows(p) = C;
    lo_.conservativeResize(rG + p);
    hi_.conservativeResize(rG + p);
    lo_.tail(p) = lower_k + v;
    hi_.tail(p) = upper_k + v;
    if (m > 0) N = nullspaceBasis(E_, n, threshold);  // (the next level's rank reads it)
    nullspace_dims_[k] = N.cols();
  }

  // The implicit last level: the minimum W-norm under everything above (nothing to do when
  // the equalities above leave no freedom).
  if (N.cols() == 0) return x_;
  const VectorXd zero = VectorXd::Zero(n);
  InequalityDiagnostics last;
  solveInNullspace({Lt, zero, E_, G_, lo_, hi_, true}, N, threshold, x_, state, last);
  if (!last.converged && !diagnostics_.empty()) diagnostics_.back().converged = false;
  return x_;
}

}  // namespace smoothstack
