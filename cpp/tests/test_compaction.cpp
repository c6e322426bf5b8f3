// Columns no level touches (compaction.hpp): the cascade works on the columns touched so
// far. Checked against the uncompacted cascade (a metric W = I maps every column from the
// start, the algorithm as it was) and an SVD + projector reference, on random problems with
// zero columns, rank-deficient and conflicting levels, damping, bounds (0 outside the box on
// an untouched column), and patterns that change between solves and inside a stack.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <algorithm>
#include <random>

#include "reference.hpp"
#include "smoothstack/compaction.hpp"
#include "smoothstack/solver.hpp"
#include "smoothstack/stack.hpp"

using namespace smoothstack;

namespace {

using tests::Problem;
using tests::reference;

// Random levels on a random subset of "live" columns (each level a random part of it, so
// that lower levels bring new columns); the other columns are zero in every level. Some
// levels are rank-deficient, some conflict with a level above, some are entirely zero.
Problem randomProblem(std::mt19937& gen, Index nv, std::vector<bool>* dead) {
  std::normal_distribution<double> g;
  std::uniform_int_distribution<int> rows(1, 6), levels(1, 7), kind(0, 5);
  std::bernoulli_distribution coin(0.35);
  dead->assign(nv, false);
  for (Index c = 0; c < nv; ++c) (*dead)[c] = coin(gen);
  Problem p;
  const int L = levels(gen);
  for (int l = 0; l < L; ++l) {
    const Index m = rows(gen);
    MatrixXd J = MatrixXd::NullaryExpr(m, nv, [&] { return g(gen); });
    const int k = kind(gen);
    if (k == 0 && m > 1) {  // rank 1
      J = VectorXd::NullaryExpr(m, [&] { return g(gen); }) *
          VectorXd::NullaryExpr(nv, [&] { return g(gen); }).transpose();
    }
    if (k == 1 && l > 0) J.row(0) = p.J[0].row(0);  // conflicts with level 0 (other ref)
    if (k == 2) J.setZero();                        // touches nothing
    for (Index c = 0; c < nv; ++c) {
      if ((*dead)[c] || (k != 1 && coin(gen))) J.col(c).setZero();
    }
    p.J.push_back(J);
    p.ref.push_back(VectorXd::NullaryExpr(m, [&] { return g(gen); }));
  }
  return p;
}

// The uncompacted cascade: a metric maps every column, in order, from the start.
HierarchicalSolver uncompacted(Index nv, double damping) {
  HierarchicalSolver s(nv, {damping, 1e-10});
  s.setWeight(MatrixXd::Identity(nv, nv));
  return s;
}

}  // namespace

TEST(ColumnMap, ExtendsWithNewNonzeroColumnsInOrder) {
  ColumnMap map;
  map.resize(5);
  MatrixXd J = MatrixXd::Zero(2, 5);
  J(1, 3) = 1e-300;  // tiny, but not zero: touched
  J(0, 1) = -2.0;
  EXPECT_EQ(map.extend(J), 2);
  EXPECT_EQ(map.size(), 2);
  EXPECT_EQ(map.column(0), 1);
  EXPECT_EQ(map.column(1), 3);
  EXPECT_FALSE(map.identity());
  EXPECT_EQ(map.extend(J), 0);  // already mapped
  MatrixXd out = MatrixXd::Zero(2, 5);
  map.gather(J, out);
  EXPECT_EQ(out(0, 0), -2.0);
  EXPECT_EQ(out(1, 1), 1e-300);
  VectorXd x = VectorXd::Zero(5);
  map.scatterAdd(Eigen::Vector2d(1.0, 2.0), 3.0, x);
  EXPECT_EQ(x, (VectorXd(5) << 0, 3, 0, 6, 0).finished());
  map.clear();
  EXPECT_EQ(map.size(), 0);
  EXPECT_EQ(map.extend(MatrixXd::Ones(1, 5)), 5);
  EXPECT_TRUE(map.identity());
}

TEST(Compaction, MatchesTheUncompactedSolveAndTheReference) {
  std::mt19937 gen(7);
  int with_dead = 0, explicit_basis = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    const Index nv = 3 + trial % 38;
    const double damping = trial % 3 == 0 ? 0.0 : (trial % 3 == 1 ? 1e-2 : 1.0);
    std::vector<bool> dead;
    const Problem p = randomProblem(gen, nv, &dead);
    HierarchicalSolver compact(nv, {damping, 1e-10});
    HierarchicalSolver full = uncompacted(nv, damping);
    const VectorXd x = compact.solve(p.levels());
    const VectorXd y = full.solve(p.levels());
    const VectorXd expected = reference(p, nv, damping);
    const double scale = 1.0 + expected.norm();
    ASSERT_LT((x - y).norm(), 1e-9 * scale) << "trial " << trial;
    ASSERT_LT((x - expected).norm(), 1e-8 * scale) << "trial " << trial;
    Index rows = 0;
    for (std::size_t i = 0; i < p.J.size(); ++i) {
      EXPECT_EQ(compact.diagnostics()[i].rank, full.diagnostics()[i].rank) << "trial " << trial;
      EXPECT_EQ(compact.diagnostics()[i].nullspace_dim, full.diagnostics()[i].nullspace_dim)
          << "trial " << trial;
      rows += compact.diagnostics()[i].rank;
    }
    // Untouched columns: exactly 0, the minimum norm.
    bool any_dead = false;
    for (Index c = 0; c < nv; ++c) {
      if (!dead[c]) continue;
      any_dead = true;
      EXPECT_EQ(x(c), 0.0) << "trial " << trial;
    }
    with_dead += any_dead;
    explicit_basis += 3 * rows > 2 * nv;  // deep enough for the explicit basis
  }
  EXPECT_GT(with_dead, 1000);
  EXPECT_GT(explicit_basis, 200);
}

TEST(Compaction, BoundedSolveOnUntouchedColumnsIsTheClampOfZero) {
  std::mt19937 gen(13);
  std::uniform_real_distribution<double> u(0.05, 1.0);
  int outside = 0;
  for (int trial = 0; trial < 800; ++trial) {
    const Index nv = 3 + trial % 20;
    const double damping = trial % 2 == 0 ? 0.0 : 1e-2;
    std::vector<bool> dead;
    const Problem p = randomProblem(gen, nv, &dead);
    VectorXd lower(nv), upper(nv);
    for (Index c = 0; c < nv; ++c) {
      lower(c) = -u(gen);
      upper(c) = u(gen);
      // On some untouched columns, 0 outside the box (either side).
      if (dead[c] && c % 3 == 0) lower(c) = u(gen), upper(c) = lower(c) + u(gen);
      if (dead[c] && c % 3 == 1) upper(c) = -u(gen), lower(c) = upper(c) - u(gen);
    }
    HierarchicalSolver compact(nv, {damping, 1e-10});
    HierarchicalSolver full = uncompacted(nv, damping);
    const VectorXd x = compact.solve(p.levels(), lower, upper);
    const VectorXd y = full.solve(p.levels(), lower, upper);
    ASSERT_LT((x - y).norm(), 1e-8 * (1.0 + y.norm())) << "trial " << trial;
    for (Index c = 0; c < nv; ++c) {
      ASSERT_GE(x(c), lower(c) - 1e-12);
      ASSERT_LE(x(c), upper(c) + 1e-12);
      if (!dead[c]) continue;
      EXPECT_EQ(x(c), std::clamp(0.0, lower(c), upper(c))) << "trial " << trial << " col " << c;
      outside += lower(c) > 0.0 || upper(c) < 0.0;
    }
    // Saturations in full indices, as the uncompacted solve reports them.
    const auto& a = compact.saturation();
    const auto& b = full.saturation();
    ASSERT_EQ(a.size(), b.size()) << "trial " << trial;
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].joint, b[i].joint);
      EXPECT_EQ(a[i].side, b[i].side);
      EXPECT_EQ(a[i].level, b[i].level);
      EXPECT_NEAR(a[i].multiplier, b[i].multiplier, 1e-8 * (1.0 + std::abs(b[i].multiplier)));
      if (dead[a[i].joint]) EXPECT_EQ(x(a[i].joint), a[i].value);
    }
  }
  EXPECT_GT(outside, 300);
}

TEST(Compaction, PatternChangesBetweenSolvesAndWarmStarts) {
  // One solver (and its active set's warm start) through problems whose zero columns change
  // at every call, beside an uncompacted one through the same calls (the same warm starts):
  // they must agree at every call. Undamped, the bounded optimum is unique, so each solve
  // must also equal a fresh one.
  std::mt19937 gen(21);
  const Index nv = 12;
  VectorXd lower = VectorXd::Constant(nv, -0.3), upper = VectorXd::Constant(nv, 0.4);
  upper(5) = -0.1;  // 0 outside the box of column 5, touched in some problems only
  lower(5) = -0.2;
  for (double damping : {0.0, 1e-2}) {
    HierarchicalSolver compact(nv, {damping, 1e-10});
    HierarchicalSolver full = uncompacted(nv, damping);
    for (int trial = 0; trial < 400; ++trial) {
      std::vector<bool> dead;
      const Problem p = randomProblem(gen, nv, &dead);
      const bool bounded = trial % 3 != 0;
      const VectorXd x =
          bounded ? compact.solve(p.levels(), lower, upper) : compact.solve(p.levels());
      const VectorXd y = bounded ? full.solve(p.levels(), lower, upper) : full.solve(p.levels());
      ASSERT_LT((x - y).norm(), 1e-8 * (1.0 + y.norm())) << "trial " << trial;
      if (damping > 0.0) continue;
      HierarchicalSolver fresh(nv);
      const VectorXd z = bounded ? fresh.solve(p.levels(), lower, upper) : fresh.solve(p.levels());
      ASSERT_LT((x - z).norm(), 1e-8 * (1.0 + z.norm())) << "trial " << trial;
    }
  }
}

TEST(Compaction, StackSwapWithDifferentColumnsPerTaskFollowsEq18) {
  // Two tasks on different (partly shared) columns, a third on others, through a swap: the
  // cascades are copied (copyStateFrom) with their maps, and each order touches the columns
  // in another order. The law must be the blend of the two strict laws (eq. 18).
  const Index nv = 10;
  std::mt19937 gen(3);
  std::normal_distribution<double> g;
  auto onColumns = [&](const std::string& name, Index m, std::vector<int> cols) {
    MatrixXd J = MatrixXd::Zero(m, nv);
    for (int c : cols) J.col(c) = VectorXd::NullaryExpr(m, [&] { return g(gen); });
    return std::make_shared<LinearTask>(name, J, VectorXd::NullaryExpr(m, [&] { return g(gen); }));
  };
  auto a = onColumns("a", 3, {0, 1, 2, 6});
  auto b = onColumns("b", 4, {2, 3, 4, 6, 7});
  auto c = onColumns("c", 2, {1, 8});
  StackOptions o;
  o.duration = 0.1;
  o.profile = Profile::Linear;
  o.damping = 1e-2;
  o.skip_compatible = false;
  Stack s(nv, o);
  s.push(a, 0.0);
  s.push(b, 0.0);
  s.push(c, 0.0);
  auto strict = [&](std::vector<const LinearTask*> order) {
    Problem p;
    for (const LinearTask* t : order) {
      p.J.push_back(t->jacobian());
      p.ref.push_back(t->reference());
    }
    HierarchicalSolver full = uncompacted(nv, 1e-2);
    return VectorXd(full.solve(p.levels()));
  };
  const VectorXd ab = strict({a.get(), b.get(), c.get()});
  const VectorXd ba = strict({b.get(), a.get(), c.get()});
  const double dt = 0.01;
  EXPECT_LT((s.step(dt) - ab).norm(), 1e-9);
  s.swap("a", "b");
  for (int k = 0; k <= 10; ++k) {
    const double alpha = std::min(1.0, k * dt / 0.1);
    const VectorXd q = s.step(dt);
    EXPECT_LT((q - ((1 - alpha) * ab + alpha * ba)).norm(), 1e-9) << "step " << k;
    EXPECT_EQ(q(5), 0.0);  // no task touches column 5
    EXPECT_EQ(q(9), 0.0);
  }
}
