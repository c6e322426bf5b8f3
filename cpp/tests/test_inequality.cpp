// Inequality rows at any level (inequality_cascade.hpp), through HierarchicalSolver: against the
// box's own active set (an independent algorithm: Cascade's bounded mode) where the inequality
// level is the box, the least violation of an infeasible level, the hierarchy property, and
// input refused before anything changes. The cascade of QPs with ProxQP checks the general case
// (tests/python/test_inequalities.py).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "reference.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/solver.hpp"

using namespace smoothstack;
using tests::gaussian;

namespace {

constexpr double kUnbounded = std::numeric_limits<double>::infinity();

struct Hierarchy {
  std::vector<MatrixXd> J, C;
  std::vector<VectorXd> ref, lower, upper;
  std::vector<LevelRef> levels() const {
    std::vector<LevelRef> out;
    for (std::size_t i = 0; i < J.size(); ++i) out.push_back({J[i], ref[i]});
    return out;
  }
  std::vector<InequalityRef> inequalities() const {
    std::vector<InequalityRef> out;
    for (std::size_t i = 0; i < C.size(); ++i) out.push_back({C[i], lower[i], upper[i]});
    return out;
  }
  void add(MatrixXd j, VectorXd r, MatrixXd c, VectorXd lo, VectorXd hi) {
    J.push_back(std::move(j));
    ref.push_back(std::move(r));
    C.push_back(std::move(c));
    lower.push_back(std::move(lo));
    upper.push_back(std::move(hi));
  }
};

TEST(Inequality, TheBoxAsALevelIsTheBoxOfTheFastPath) {
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> half(0.1, 0.8);
  int held = 0;
  for (double damping : {0.0, 1e-3, 1e-1}) {
    for (int trial = 0; trial < 40; ++trial) {
      const Index nv = 4 + trial % 9;
      Hierarchy h;
      const VectorXd hi = VectorXd::NullaryExpr(nv, [&] { return half(gen); });
      h.add(MatrixXd(0, nv), VectorXd(0), MatrixXd::Identity(nv, nv), -hi, hi);
      std::vector<LevelRef> plain;
      Hierarchy eq;
      for (int k = 0; k < 1 + trial % 3; ++k) {
        const Index m = 1 + (trial + k) % (nv - 1);
        eq.add(gaussian(gen, m, nv), 2.0 * gaussian(gen, m, 1), MatrixXd(0, nv), VectorXd(0),
               VectorXd(0));
        h.add(eq.J.back(), eq.ref.back(), MatrixXd(0, nv), VectorXd(0), VectorXd(0));
      }
      HierarchicalSolver fast(nv, {damping});
      const VectorXd expected = fast.solve(eq.levels(), -hi, hi);
      auto levels = h.levels();
      levels[0].damping = 0.0;  // the box level itself, undamped as the fast path's box
      HierarchicalSolver general(nv, {damping});
      const VectorXd qdot = general.solve(levels, h.inequalities());
      EXPECT_LT((qdot - expected).lpNorm<Eigen::Infinity>(), 1e-8)
          << "damping " << damping << " trial " << trial;
      for (Index j = 0; j < nv; ++j) held += std::abs(std::abs(expected(j)) - hi(j)) < 1e-9;
    }
  }
  EXPECT_GT(held, 40);  // the boxes bind
}

TEST(Inequality, AnInfeasibleLevelGetsItsLeastViolationAndTheLevelsBelowRun) {
  // c x >= 1 and c x <= -1 cannot both hold: the least violation is c x = 0 (each row 1 off);
  // the level below then moves x in the null space of c only.
  const Index nv = 3;
  Hierarchy h;
  MatrixXd C(2, nv);
  C << 1, 1, 0, 1, 1, 0;
  h.add(MatrixXd(0, nv), VectorXd(0), C, (VectorXd(2) << 1.0, -kUnbounded).finished(),
        (VectorXd(2) << kUnbounded, -1.0).finished());
  h.add(MatrixXd::Identity(nv, nv), (VectorXd(3) << 2.0, 0.0, 3.0).finished(), MatrixXd(0, nv),
        VectorXd(0), VectorXd(0));
  HierarchicalSolver solver(nv);
  const VectorXd x = solver.solve(h.levels(), h.inequalities());
  EXPECT_NEAR(x(0) + x(1), 0.0, 1e-12);
  EXPECT_NEAR(x(0), 1.0, 1e-12);  // the closest point to (2, 0) on x0 + x1 = 0
  EXPECT_NEAR(x(2), 3.0, 1e-12);
  const auto& d = solver.inequalityDiagnostics();
  ASSERT_EQ(d.size(), 2u);
  EXPECT_NEAR(d[0].violation, std::sqrt(2.0), 1e-12);
  EXPECT_EQ(d[0].active, 2);
  EXPECT_TRUE(d[0].converged && d[1].converged);
}

TEST(Inequality, ALevelBelowNeverChangesTheLevelsAbove) {
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(-1.5, 0.5), w(0.0, 1.0);
  for (double damping : {0.0, 1e-2}) {
    for (int trial = 0; trial < 30; ++trial) {
      const Index nv = 4 + trial % 6;
      Hierarchy h;
      for (int k = 0; k < 4; ++k) {
        const Index m = k % 2, p = 1 + (trial + k) % 4;
        VectorXd lo = VectorXd::NullaryExpr(p, [&] { return u(gen); });
        VectorXd hi = lo + VectorXd::NullaryExpr(p, [&] { return w(gen); });
        h.add(gaussian(gen, m, nv), gaussian(gen, m, 1), gaussian(gen, p, nv), lo, hi);
      }
      const auto levels = h.levels();
      const auto rows = h.inequalities();
      // Each level against its own solve (levels[:i+1]): its equality values are kept below.
      std::vector<VectorXd> own;
      for (std::size_t k = 1; k <= levels.size(); ++k) {
        const std::vector<LevelRef> top(levels.begin(), levels.begin() + k);
        const std::vector<InequalityRef> top_rows(rows.begin(), rows.begin() + k);
        HierarchicalSolver solver(nv, {damping});
        own.push_back(solver.solve(top, top_rows));
      }
      const auto violation = [&](std::size_t i, const VectorXd& x) {
        const VectorXd c = h.C[i] * x;
        return ((c - h.upper[i]).cwiseMax(0.0) + (h.lower[i] - c).cwiseMax(0.0)).norm();
      };
      for (std::size_t k = 1; k <= levels.size(); ++k) {
        for (std::size_t i = 0; i < k; ++i) {
          EXPECT_LT((h.J[i] * (own[k - 1] - own[i])).lpNorm<Eigen::Infinity>(), 1e-7)
              << "trial " << trial << " k " << k << " level " << i;
          // Undamped the violation is unique; damped, a level keeps the slack it reached as a
          // bound, so a level below may reduce it and never increase it.
          const double below = violation(i, own[k - 1]), alone = violation(i, own[i]);
          EXPECT_LE(below, alone + 1e-7) << "trial " << trial << " k " << k << " level " << i;
          if (damping == 0.0) EXPECT_NEAR(below, alone, 1e-7) << "trial " << trial;
        }
      }
    }
  }
}

TEST(Inequality, BadRowsAreRefusedBeforeAnythingChanges) {
  const Index nv = 3;
  const MatrixXd I = MatrixXd::Identity(nv, nv);
  const VectorXd zero = VectorXd::Zero(nv);
  const MatrixXd c = I.topRows(1);
  const VectorXd one = VectorXd::Ones(1);
  const VectorXd half = VectorXd::Constant(1, 0.5);
  HierarchicalSolver solver(nv);
  // The rows share the level with x = 0: their least squares is x0 = 0.25.
  const VectorXd x = solver.solve({{I, zero}}, {{c, half, one}});
  EXPECT_NEAR(x(0), 0.25, 1e-12);
  const VectorXd nan = VectorXd::Constant(1, std::nan(""));
  const VectorXd two = VectorXd::Constant(1, 2.0);
  const MatrixXd wide = MatrixXd::Ones(1, nv + 1);
  EXPECT_THROW(solver.solve({{I, zero}}, {{c, nan, one}}), InvalidInput);
  EXPECT_THROW(solver.solve({{I, zero}}, {{c, two, one}}), InvalidInput);
  EXPECT_THROW(solver.solve({{I, zero}}, {{wide, half, one}}), InvalidInput);
  EXPECT_THROW(solver.solve({{I, zero}}, {{c, zero, one}}), InvalidInput);
  EXPECT_THROW(solver.solve({{I, zero}}, {}), InvalidInput);  // one entry per level
  EXPECT_THROW(solver.solve({{I, zero}}, {{c, half, one}}, -one, one), InvalidInput);
  EXPECT_EQ(solver.inequalityDiagnostics().size(), 1u);
  EXPECT_EQ(solver.inequalityDiagnostics()[0].active, 1);
  EXPECT_TRUE(solver.solve({{I, zero}}, {{c, half, one}}).isApprox(x));
}

}  // namespace
