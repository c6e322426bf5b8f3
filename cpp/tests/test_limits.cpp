// Bounds on qdot at level 0 (limits.hpp) against an independent reference: every assignment
// of the variables to {free, at lower, at upper}, each an equality hierarchy solved with SVD
// pseudo-inverses and explicit projectors, the lexicographically best feasible one kept
// (tests::enumerationReference, reference.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "reference.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/limits.hpp"
#include "smoothstack/solver.hpp"

using namespace smoothstack;

namespace {

using tests::kInf;

tests::BoxProblem randomBoxProblem(std::mt19937& rng, Index n) {
  std::normal_distribution<double> g;
  std::uniform_int_distribution<int> levels(1, 3), rows(1, 3), kind(0, 3);
  tests::BoxProblem p;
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
    const tests::BoxProblem p = randomBoxProblem(rng, n);
    HierarchicalSolver solver(n);
    const VectorXd unbounded = solver.solve(p.levels());
    const VectorXd x = solver.solve(p.levels(), p.lower, p.upper);
    const VectorXd expected = tests::enumerationReference(p);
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
    tests::BoxProblem p = randomBoxProblem(rng, n);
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
    const tests::BoxProblem p = randomBoxProblem(rng, n);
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
    const VectorXd expected = tests::enumerationReference(p);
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
