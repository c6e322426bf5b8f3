// Bounds on qdot at level 0 (limits.hpp) against an independent reference: every assignment
// of the variables to {free, at lower, at upper}, each an equality hierarchy solved with SVD
// pseudo-inverses and explicit projectors, the lexicographically best feasible one kept.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <random>

#include "smoothstack/errors.hpp"
#include "smoothstack/limits.hpp"
#include "smoothstack/solver.hpp"

using namespace smoothstack;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Problem {
  std::vector<MatrixXd> J;
  std::vector<VectorXd> ref;
  VectorXd lower, upper;
  std::vector<LevelRef> levels() const {
    std::vector<LevelRef> out;
    for (std::size_t i = 0; i < J.size(); ++i) out.push_back({J[i], ref[i], -1.0});
    return out;
  }
};

MatrixXd pinv(const MatrixXd& A, double tol) {
  Eigen::JacobiSVD<MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  VectorXd s = svd.singularValues();
  for (Index i = 0; i < s.size(); ++i) s(i) = s(i) > tol ? 1.0 / s(i) : 0.0;
  return svd.matrixV() * s.asDiagonal() * svd.matrixU().transpose();
}

// The equality hierarchy with x[fixed] = values, minimum norm over the free variables.
VectorXd fixedHierarchy(const Problem& p, const std::vector<int>& state) {
  const Index n = p.lower.size();
  VectorXd x = VectorXd::Zero(n);
  MatrixXd P = MatrixXd::Identity(n, n);
  for (Index j = 0; j < n; ++j) {
    if (state[j] == 0) continue;
    x(j) = state[j] == 1 ? p.lower(j) : p.upper(j);
    P(j, j) = 0.0;
  }
  for (std::size_t i = 0; i < p.J.size(); ++i) {
    const MatrixXd A = p.J[i] * P;
    const MatrixXd Ap = pinv(A, 1e-10 * p.J[i].norm());
    x += Ap * (p.ref[i] - p.J[i] * x);
    P -= Ap * A;
  }
  return x;
}

// Lexicographic order of (level residuals..., ||x||), with a relative tolerance.
bool better(const Problem& p, const VectorXd& a, const VectorXd& b) {
  for (std::size_t i = 0; i < p.J.size(); ++i) {
    const double ra = (p.J[i] * a - p.ref[i]).norm();
    const double rb = (p.J[i] * b - p.ref[i]).norm();
    // Tight: a nearly flat level must still rank its candidates (round-off is ~1e-15).
    const double tol = 1e-11 * (1.0 + p.ref[i].norm() + p.J[i].norm() * (a.norm() + b.norm()));
    if (ra < rb - tol) return true;
    if (ra > rb + tol) return false;
  }
  return a.norm() < b.norm() - 1e-8 * (1.0 + a.norm());
}

VectorXd reference(const Problem& p) {
  const Index n = p.lower.size();
  std::vector<int> state(n, 0);
  VectorXd best;
  bool found = false;
  for (;;) {
    bool valid = true;
    for (Index j = 0; j < n; ++j) {
      if ((state[j] == 1 && !std::isfinite(p.lower(j))) ||
          (state[j] == 2 && !std::isfinite(p.upper(j))))
        valid = false;
    }
    if (valid) {
      const VectorXd x = fixedHierarchy(p, state);
      bool feasible = true;
      for (Index j = 0; j < n; ++j) {
        const double tol = 1e-9 * (1.0 + std::abs(x(j)));
        if (x(j) < p.lower(j) - tol || x(j) > p.upper(j) + tol) feasible = false;
      }
      if (feasible && (!found || better(p, x, best))) {
        best = x;
        found = true;
      }
    }
    Index j = 0;
    while (j < n && state[j] == 2) state[j++] = 0;
    if (j == n) break;
    ++state[j];
  }
  return best;
}

Problem randomProblem(std::mt19937& rng, Index n) {
  std::normal_distribution<double> g;
  std::uniform_int_distribution<int> levels(1, 3), rows(1, 3), kind(0, 3);
  Problem p;
  const int L = levels(rng);
  for (int i = 0; i < L; ++i) {
    const int m = rows(rng);
    MatrixXd J = MatrixXd::NullaryExpr(m, n, [&] { return g(rng); });
    if (kind(rng) == 0 && m > 1) J.row(m - 1) = J.row(0) * 2.0;  // rank-deficient level
    if (kind(rng) == 0 && i > 0) J.row(0) = p.J[0].row(0);       // conflicts with level 0
    p.J.push_back(J);
    p.ref.push_back(VectorXd::NullaryExpr(m, [&] { return 2.0 * g(rng); }));
  }
  // A box that cuts the unconstrained solution: half-widths around 0.5, some one-sided,
  // some equalities.
  p.lower.resize(n);
  p.upper.resize(n);
  std::uniform_real_distribution<double> u(0.1, 1.0);
  for (Index j = 0; j < n; ++j) {
    p.lower(j) = -u(rng);
    p.upper(j) = u(rng);
    const int k = kind(rng);
    if (k == 1 && j % 2 == 0) p.lower(j) = -kInf;
    if (k == 2 && j % 3 == 0) p.upper(j) = p.lower(j);
  }
  return p;
}

}  // namespace

TEST(BoundedSolver, MatchesTheEnumerationReference) {
  std::mt19937 rng(11);
  int cut = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Index n = 2 + trial % 4;
    const Problem p = randomProblem(rng, n);
    HierarchicalSolver solver(n);
    const VectorXd unbounded = solver.solve(p.levels());
    const VectorXd x = solver.solve(p.levels(), p.lower, p.upper);
    const VectorXd expected = reference(p);
    ASSERT_TRUE(solver.activeSet().converged()) << "trial " << trial;
    for (Index j = 0; j < n; ++j) {
      ASSERT_GE(x(j), p.lower(j) - 1e-12) << "trial " << trial;
      ASSERT_LE(x(j), p.upper(j) + 1e-12) << "trial " << trial;
    }
    for (std::size_t i = 0; i < p.J.size(); ++i) {
      EXPECT_NEAR((p.J[i] * x - p.ref[i]).norm(), (p.J[i] * expected - p.ref[i]).norm(), 1e-8)
          << "trial " << trial << " level " << i;
    }
    EXPECT_LT((x - expected).norm(), 1e-8 * (1.0 + expected.norm()))
        << "trial " << trial << "\n got " << x.transpose() << "\n expected "
        << expected.transpose();
    cut += (unbounded.cwiseMax(p.lower).cwiseMin(p.upper) - unbounded).norm() > 1e-6;
    // Every reported saturation holds its bound rightly: multiplier >= 0.
    for (const Saturation& s : solver.saturation()) {
      EXPECT_DOUBLE_EQ(x(s.joint), s.value);
      if (s.level >= 0) EXPECT_GE(s.multiplier, 0.0) << "trial " << trial;
    }
  }
  EXPECT_GT(cut, 1300);  // the boxes do cut the unconstrained solutions
}

TEST(BoundedSolver, WideBoxesAndWarmStartsChangeNothing) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    const Index n = 3 + trial % 5;
    Problem p = randomProblem(rng, n);
    HierarchicalSolver solver(n);
    const VectorXd free = solver.solve(p.levels());
    const VectorXd wide =
        solver.solve(p.levels(), VectorXd::Constant(n, -1e6), VectorXd::Constant(n, kInf));
    EXPECT_LT((free - wide).norm(), 1e-12 * (1.0 + free.norm()));
    EXPECT_TRUE(solver.saturation().empty());
    // The same bounded problem twice: the warm start gives the same answer, no change.
    const VectorXd first = solver.solve(p.levels(), p.lower, p.upper);
    const VectorXd again = solver.solve(p.levels(), p.lower, p.upper);
    EXPECT_LT((first - again).norm(), 1e-12 * (1.0 + first.norm()));
    EXPECT_EQ(solver.activeSet().changes(), 0);
  }
}

TEST(BoundedSolver, DampedLevelsStayInsideTheBox) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 100; ++trial) {
    const Index n = 3 + trial % 4;
    const Problem p = randomProblem(rng, n);
    HierarchicalSolver solver(n, {1e-2, 1e-10});
    const VectorXd x = solver.solve(p.levels(), p.lower, p.upper);
    ASSERT_TRUE(x.allFinite());
    EXPECT_TRUE(solver.activeSet().converged());
    for (Index j = 0; j < n; ++j) {
      EXPECT_GE(x(j), p.lower(j) - 1e-12);
      EXPECT_LE(x(j), p.upper(j) + 1e-12);
    }
    // Vanishing damping: the strict bounded optimum.
    HierarchicalSolver light(n, {1e-12, 1e-10});
    const VectorXd expected = reference(p);
    const VectorXd y = light.solve(p.levels(), p.lower, p.upper);
    EXPECT_LT((y - expected).norm(), 1e-4 * (1.0 + expected.norm())) << "trial " << trial;
  }
}

TEST(BoundedSolver, BadBoundsAreInvalidInputAndChangeNothing) {
  HierarchicalSolver solver(3);
  const MatrixXd J = MatrixXd::Identity(3, 3);
  const VectorXd ref = VectorXd::Constant(3, 2.0);
  const std::vector<LevelRef> levels{{J, ref, -1.0}};
  const VectorXd lo = VectorXd::Constant(3, -1.0), hi = VectorXd::Constant(3, 1.0);
  const VectorXd x = solver.solve(levels, lo, hi);
  EXPECT_TRUE(x.isApprox(VectorXd::Constant(3, 1.0)));
  VectorXd bad = hi;
  bad(1) = std::nan("");
  EXPECT_THROW(solver.solve(levels, lo, bad), InvalidInput);
  bad(1) = -2.0;  // below lower
  EXPECT_THROW(solver.solve(levels, lo, bad), InvalidInput);
  EXPECT_THROW(solver.solve(levels, lo, VectorXd::Constant(2, 1.0)), InvalidInput);
  bad = lo;
  bad(0) = kInf;
  EXPECT_THROW(solver.solve(levels, bad, hi), InvalidInput);
  EXPECT_EQ(solver.saturation().size(), 3u);
}

TEST(VelocityBounds, ContinuousFeasibleAndBringBackInside) {
  JointLimits lim;
  lim.position_index = Eigen::VectorXi::LinSpaced(3, 0, 2);
  lim.position_index(2) = -1;  // e.g. a continuous joint
  lim.position_lower = VectorXd::Constant(3, -1.0);
  lim.position_upper = VectorXd::Constant(3, 1.0);
  lim.velocity = VectorXd::Constant(3, 2.0);
  LimitOptions o;
  const double dt = 0.01;
  VectorXd lo(3), hi(3), plo(3), phi(3);
  VectorXd q = VectorXd::Zero(3);
  for (int i = 0; i <= 4000; ++i) {
    q(0) = -1.5 + 3.0 * i / 4000.0;  // from outside below to outside above
    q(1) = 0.999;
    velocityBounds(lim, o, q, dt, lo, hi);
    ASSERT_TRUE((lo.array() <= hi.array()).all());
    EXPECT_EQ(lo(2), -2.0);
    EXPECT_EQ(hi(2), 2.0);
    if (q(0) > 1.0) EXPECT_LT(hi(0), 0.0);   // outside above: must come back
    if (q(0) < -1.0) EXPECT_GT(lo(0), 0.0);  // outside below: the same
    EXPECT_GE(hi(0), -2.0);
    EXPECT_LE(lo(0), 2.0);
    if (q(0) <= 1.0) EXPECT_LE(q(0) + dt * hi(0), 1.0 + 1e-15);
    if (q(0) >= -1.0) EXPECT_GE(q(0) + dt * lo(0), -1.0 - 1e-15);
    // Lipschitz in q: the linear term takes over from the square root near the limit.
    if (i > 0) EXPECT_LE(std::abs(hi(0) - phi(0)), o.gain / dt * 3.0 / 4000.0 + 1e-12);
    plo = lo;
    phi = hi;
  }
  EXPECT_THROW(validateLimitOptions({-1.0, 0.5, 10.0}), InvalidInput);
  EXPECT_THROW(validateLimitOptions({0.0, 1.5, 10.0}), InvalidInput);
  EXPECT_THROW(validateLimitOptions({0.0, 0.5, 0.0}), InvalidInput);
  EXPECT_NO_THROW(validateLimitOptions({0.0, 0.5, kInf}));
}
