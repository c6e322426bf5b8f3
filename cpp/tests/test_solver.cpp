// The strict hierarchy against an independent reference (SVD + explicit projectors, eq. 5/8).
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <random>

#include "reference.hpp"
#include "smoothstack/baselines.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/solver.hpp"
#include "smoothstack/stack.hpp"

using namespace smoothstack;

namespace {

using tests::Problem;
using tests::reference;

Problem randomProblem(std::mt19937& gen, Index nv, int levels, bool deficient) {
  std::normal_distribution<double> n;
  std::uniform_int_distribution<int> rows(1, 6);
  Problem p;
  for (int l = 0; l < levels; ++l) {
    const Index m = rows(gen);
    MatrixXd J = MatrixXd::NullaryExpr(m, nv, [&] { return n(gen); });
    if (deficient && m > 1) {
      const MatrixXd A = MatrixXd::NullaryExpr(m, 1, [&] { return n(gen); });
      const MatrixXd B = MatrixXd::NullaryExpr(1, nv, [&] { return n(gen); });
      J = A * B;  // rank 1
    }
    p.J.push_back(J);
    p.ref.push_back(VectorXd::NullaryExpr(m, [&] { return n(gen); }));
  }
  return p;
}

}  // namespace

TEST(HierarchicalSolver, PaperSectionIIIExample) {
  const MatrixXd I = MatrixXd::Identity(3, 3);
  MatrixXd J1(2, 3), J2(2, 3);
  J1 << I.row(0), I.row(1);
  J2 << I.row(0), I.row(2);
  const VectorXd r1 = VectorXd::Constant(2, 1.0), r2 = VectorXd::Constant(2, 2.0);
  HierarchicalSolver s(3);
  EXPECT_TRUE(s.solve({{J1, r1}, {J2, r2}}).isApprox(Eigen::Vector3d(1, 1, 2)));
  EXPECT_TRUE(s.solve({{J2, r2}, {J1, r1}}).isApprox(Eigen::Vector3d(2, 1, 2)));
}

TEST(HierarchicalSolver, MatchesReferenceOnRandomProblems) {
  std::mt19937 gen(42);
  for (int trial = 0; trial < 200; ++trial) {
    const Index nv = 3 + trial % 20;
    const Problem p = randomProblem(gen, nv, 1 + trial % 6, trial % 3 == 0);
    const double damping = trial % 2 ? 0.0 : 1e-2;
    HierarchicalSolver s(nv, {damping, 1e-10});
    const VectorXd q = s.solve(p.levels());
    const VectorXd expected = reference(p, nv, damping);
    EXPECT_LE((q - expected).norm(), 1e-9 * std::max(1.0, expected.norm())) << "trial " << trial;
  }
}

TEST(HierarchicalSolver, ShadowedLevelHasRankZeroAndNoContribution) {
  std::mt19937 gen(7);
  const Index nv = 6;
  Problem p = randomProblem(gen, nv, 0, false);
  MatrixXd J1 = MatrixXd::Random(4, nv), J2 = MatrixXd::Random(2, nv);
  p.J = {J1, J2, MatrixXd(J1.topRows(2) + J2)};  // level 2 lies in the rows above
  p.ref = {VectorXd::Random(4), VectorXd::Random(2), VectorXd::Random(2)};
  HierarchicalSolver s(nv);
  const VectorXd q = s.solve(p.levels());
  EXPECT_EQ(s.diagnostics()[0].rank, 4);
  EXPECT_EQ(s.diagnostics()[1].rank, 2);
  EXPECT_EQ(s.diagnostics()[2].rank, 0);
  EXPECT_EQ(s.diagnostics()[2].nullspace_dim, 0);
  EXPECT_LT(q.norm(), 1e3);
  const VectorXd q2 = s.solve({{J1, p.ref[0]}, {J2, p.ref[1]}});
  EXPECT_LE((q - q2).norm(), 1e-12);
}

TEST(HierarchicalSolver, LowerLevelsNeverChangeHigherResiduals) {
  std::mt19937 gen(3);
  for (int trial = 0; trial < 50; ++trial) {
    const Index nv = 8;
    const Problem p = randomProblem(gen, nv, 4, trial % 2 == 0);
    HierarchicalSolver s(nv);
    s.solve(p.levels());
    const auto full = s.diagnostics();
    Problem top = p;
    top.J.resize(2);
    top.ref.resize(2);
    s.solve(top.levels());
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(full[i].residual, s.diagnostics()[i].residual, 1e-9) << trial;
    }
  }
}

TEST(HierarchicalSolver, WeightedMinimumNorm) {
  const Index nv = 5;
  MatrixXd J = MatrixXd::Random(2, nv);
  VectorXd r = VectorXd::Random(2);
  MatrixXd A = MatrixXd::Random(nv, nv);
  MatrixXd W = A * A.transpose() + MatrixXd::Identity(nv, nv);
  HierarchicalSolver s(nv);
  s.setWeight(W);
  const VectorXd q = s.solve({{J, r}});
  // Weighted pseudo-inverse: W^-1 J^T (J W^-1 J^T)^-1 r
  const MatrixXd Wi = W.inverse();
  const VectorXd expected = Wi * J.transpose() * (J * Wi * J.transpose()).inverse() * r;
  EXPECT_LE((q - expected).norm(), 1e-9);
}

TEST(HierarchicalSolver, BadInputThrowsNamingTheLevel) {
  HierarchicalSolver s(3);
  MatrixXd J = MatrixXd::Ones(2, 3), Jbad = MatrixXd::Ones(2, 4);
  VectorXd r = VectorXd::Ones(2), r3 = VectorXd::Ones(3);
  EXPECT_THROW(s.solve({{J, r}, {Jbad, r}}), InvalidInput);
  EXPECT_THROW(s.solve({{J, r3}}), InvalidInput);
  J(0, 0) = std::nan("");
  try {
    s.solve({{MatrixXd::Ones(2, 3), r}, {J, r}});
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("level 1"), std::string::npos);
  }
  EXPECT_THROW(HierarchicalSolver(3, {-1.0, 1e-10}), InvalidInput);
  EXPECT_THROW(s.setWeight(-MatrixXd::Identity(3, 3)), InvalidInput);
  EXPECT_TRUE(s.solve({}).isZero());
}

TEST(Baselines, WeightedTendsToHierarchy) {
  std::mt19937 gen(5);
  const Problem p = randomProblem(gen, 7, 3, false);
  HierarchicalSolver s(7);
  const VectorXd strict = s.solve(p.levels());
  double prev = 1e9;
  for (double eps : {1e-2, 1e-4, 1e-6}) {
    const double err = (solveWeighted(p.levels(), 7, eps) - strict).norm();
    EXPECT_LT(err, prev);
    prev = err;
  }
  EXPECT_THROW(solveWeighted(p.levels(), 7, 0.0), InvalidInput);
}

TEST(Baselines, ActivationAtFullWeightIsStackedLeastSquares) {
  MatrixXd J = MatrixXd::Random(3, 5);
  VectorXd r = VectorXd::Random(3);
  const VectorXd q = solveActivation({{J.topRows(1), r.head(1)}, {J.bottomRows(2), r.tail(2)}}, 5,
                                     {1.0, 1.0}, 0.0);
  const VectorXd expected = J.completeOrthogonalDecomposition().solve(r);
  EXPECT_LE((q - expected).norm(), 1e-10);
}

// Many small levels: the basis goes from implicit (reflectors) to explicit mid-cascade.
TEST(HierarchicalSolver, ImplicitAndExplicitBasisAgreeWithReference) {
  std::mt19937 gen(11);
  std::normal_distribution<double> n;
  for (int trial = 0; trial < 40; ++trial) {
    const Index nv = 12 + trial % 7;
    Problem p;
    for (int l = 0; l < 14; ++l) {
      const Index m = 1 + l % 2;
      p.J.push_back(MatrixXd::NullaryExpr(m, nv, [&] { return n(gen); }));
      p.ref.push_back(VectorXd::NullaryExpr(m, [&] { return n(gen); }));
    }
    const double damping = trial % 2 ? 0.0 : 1e-3;
    HierarchicalSolver s(nv, {damping, 1e-10});
    const VectorXd expected = reference(p, nv, damping);
    EXPECT_LE((s.solve(p.levels()) - expected).norm(), 1e-9 * std::max(1.0, expected.norm()));
    // The weighted norm with W = I must give the same.
    s.setWeight(MatrixXd::Identity(nv, nv));
    EXPECT_LE((s.solve(p.levels()) - expected).norm(), 1e-9 * std::max(1.0, expected.norm()));
  }
}

// The rank decision is relative to ||J_i||: J and s J give the same hierarchy at any scale s
// whose entries are normal numbers (before the QR worked on unscaled data, squared column
// norms underflowed for s = 1e-300 and the level was dropped as rank 0).
TEST(HierarchicalSolver, ScaleInvariantFrom1em300To1e300) {
  std::mt19937 gen(19);
  const Index nv = 7;
  for (int trial = 0; trial < 6; ++trial) {
    const Problem p = randomProblem(gen, nv, 3, trial % 2 == 0);
    const double damping = trial % 3 == 0 ? 1e-2 : 0.0;
    HierarchicalSolver base(nv, {damping, 1e-10});
    const VectorXd q1 = base.solve(p.levels());
    const auto ranks = base.diagnostics();
    for (double s : {1e-300, 1e-200, 1e-150, 1e-100, 1e100, 1e150, 1e200, 1e300}) {
      // J -> s J, ref -> s ref, delta -> s^2 delta (units of J^2): the same solution.
      Problem ps = p;
      for (auto& J : ps.J) J *= s;
      for (auto& r : ps.ref) r *= s;
      const double ds = damping * s * s;
      if (damping > 0.0 && !(std::isfinite(ds) && ds > 1e-300)) continue;
      HierarchicalSolver scaled(nv, {ds, 1e-10});
      const VectorXd qs = scaled.solve(ps.levels());
      ASSERT_TRUE(qs.allFinite()) << "s = " << s;
      EXPECT_LE((qs - q1).norm(), 1e-9 * std::max(1.0, q1.norm())) << "s = " << s;
      for (std::size_t i = 0; i < ranks.size(); ++i) {
        EXPECT_EQ(scaled.diagnostics()[i].rank, ranks[i].rank) << "s = " << s << ", level " << i;
      }
    }
  }
  // J = s I with ref = 1: q = 1 / s, rank 3, for s from 1e-300 to 1e300.
  for (int e = -300; e <= 300; e += 50) {
    const double s = std::pow(10.0, e);
    HierarchicalSolver solver(3);
    const MatrixXd J = s * MatrixXd::Identity(3, 3);
    const VectorXd q = solver.solve({{J, VectorXd::Ones(3)}});
    EXPECT_EQ(solver.diagnostics()[0].rank, 3) << "s = " << s;
    EXPECT_LE((q * s - VectorXd::Ones(3)).norm(), 1e-14) << "s = " << s;
  }
}

// Sizes above the documented bounds are refused with InvalidInput before any allocation.
TEST(Limits, SizesAboveTheBoundsAreInvalidInput) {
  EXPECT_THROW(HierarchicalSolver(kMaxVariables + 1), InvalidInput);
  EXPECT_THROW(HierarchicalSolver(Index{1} << 40), InvalidInput);
  EXPECT_THROW(Stack(kMaxVariables + 1), InvalidInput);
  EXPECT_THROW(Stack(Index{1000000000000}), InvalidInput);
  EXPECT_THROW(solveWeighted({}, kMaxVariables + 1, 0.1), InvalidInput);
  EXPECT_THROW(LinearTask("wide", MatrixXd::Zero(1, kMaxVariables + 1), VectorXd::Zero(1)),
               InvalidInput);
  EXPECT_THROW(
      LinearTask("tall", MatrixXd::Zero(kMaxTaskRows + 1, 2), VectorXd::Zero(kMaxTaskRows + 1)),
      InvalidInput);
  HierarchicalSolver s(2);
  const MatrixXd tall = MatrixXd::Zero(kMaxTaskRows + 1, 2);
  EXPECT_THROW(s.solve({{tall, VectorXd::Zero(kMaxTaskRows + 1)}}), InvalidInput);
  // At the bounds themselves: accepted.
  EXPECT_NO_THROW(Stack{kMaxVariables});
  EXPECT_NO_THROW(LinearTask("max", MatrixXd::Zero(kMaxTaskRows, 2), VectorXd::Zero(kMaxTaskRows)));
}

// The fading null space (SolverOptions::null_space_fade) against the reference's faded
// cascade, on random problems with rank-deficient levels and dampings large enough that
// kept directions are weak (sigma^2 < K delta), so that the fading changes the result.
TEST(HierarchicalSolver, NullSpaceFadeMatchesTheFadedReference) {
  std::mt19937 gen(5);
  int changed = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const Index nv = 3 + trial % 9;
    const Problem p = randomProblem(gen, nv, 2 + trial % 4, trial % 3 == 0);
    const double damping = trial % 2 ? 1e-1 : 1e-2;
    const double fade = trial % 3 == 2 ? 4.0 : 1.0;
    HierarchicalSolver s(nv, {damping, 1e-10, fade});
    const VectorXd q = s.solve(p.levels());
    const VectorXd expected = reference(p, nv, damping, fade);
    EXPECT_LE((q - expected).norm(), 1e-9 * std::max(1.0, expected.norm())) << "trial " << trial;
    changed += (expected - reference(p, nv, damping)).norm() > 1e-6;
  }
  EXPECT_GT(changed, 10);  // the fading mattered on a fair share of the problems
}

TEST(HierarchicalSolver, NullSpaceFadeMatchesTheFadedReferenceOnTallLevels) {
  // Levels of 9 to 14 rows of full rank with one weak direction each: the eigendecomposition
  // of more than 8 rows (the Jacobi path; a robot's posture level) against the reference.
  std::mt19937 gen(8);
  std::normal_distribution<double> n;
  const double damping = 1e-1;
  for (int trial = 0; trial < 12; ++trial) {
    const Index nv = 30;
    Problem p;
    for (int l = 0; l < 2; ++l) {
      const Index m = 9 + (trial + 3 * l) % 6;
      const MatrixXd A = MatrixXd::NullaryExpr(m, nv, [&] { return n(gen); });
      Eigen::JacobiSVD<MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
      VectorXd s = svd.singularValues();
      s(m - 1) = 0.3 * std::sqrt(damping);  // sigma^2 < K delta: weak
      p.J.push_back(svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose());
      p.ref.push_back(VectorXd::NullaryExpr(m, [&] { return n(gen); }));
    }
    HierarchicalSolver s(nv, {damping, 1e-10, kSuggestedNullSpaceFade});
    const VectorXd q = s.solve(p.levels());
    const VectorXd expected = reference(p, nv, damping, kSuggestedNullSpaceFade);
    EXPECT_LE((q - expected).norm(), 1e-9 * std::max(1.0, expected.norm())) << "trial " << trial;
    EXPECT_GT((expected - reference(p, nv, damping)).norm(), 1e-6) << "trial " << trial;
  }
}

TEST(HierarchicalSolver, NullSpaceFadeIsOffByDefaultAndNothingUndamped) {
  std::mt19937 gen(6);
  for (int trial = 0; trial < 30; ++trial) {
    const Index nv = 4 + trial % 6;
    const Problem p = randomProblem(gen, nv, 3, trial % 2 == 0);
    HierarchicalSolver plain(nv, {1e-1, 1e-10});
    HierarchicalSolver off(nv, {1e-1, 1e-10, 0.0});
    EXPECT_EQ(plain.options().null_space_fade, 0.0);
    EXPECT_TRUE(plain.solve(p.levels()) == off.solve(p.levels()));  // bit for bit
    HierarchicalSolver undamped(nv, {0.0, 1e-10});
    HierarchicalSolver faded_undamped(nv, {0.0, 1e-10, 1.0});
    EXPECT_TRUE(undamped.solve(p.levels()) == faded_undamped.solve(p.levels()));
  }
}

TEST(HierarchicalSolver, NullSpaceFadeContinuousThroughARankChange) {
  // Level 0 = [e1; t e2] (its second singular value t), level 1 wants x2 = 1. Exact null space:
  // at t = 0 level 1 gets x2 = 1, at any t above the rank threshold it gets nothing (x2 is
  // level 0's damped t * 0 / (t^2 + delta) = 0): a jump of 1. Faded: x2(t) -> 1 as t -> 0.
  const double delta = 1e-2;
  auto solveAt = [&](double t, double fade) {
    MatrixXd J0 = MatrixXd::Zero(2, 3), J1 = MatrixXd::Zero(1, 3);
    J0(0, 0) = 1.0;
    J0(1, 1) = t;
    J1(0, 1) = 1.0;
    const VectorXd r0 = VectorXd::Constant(2, 0.5), r1 = VectorXd::Constant(1, 1.0);
    HierarchicalSolver s(3, {delta, 1e-10, fade});
    return VectorXd(s.solve({{J0, r0}, {J1, r1}}));
  };
  EXPECT_NEAR(solveAt(0.0, 0.0)(1), 1.0 / (1.0 + delta), 1e-12);           // level 1 damped too
  EXPECT_GT(std::abs(solveAt(1e-6, 0.0)(1) - solveAt(0.0, 0.0)(1)), 0.9);  // the jump
  double previous = 0.0;
  for (double t : {1e-2, 5e-3, 2.5e-3, 1.25e-3}) {
    const double change = (solveAt(t, 1.0) - solveAt(0.0, 1.0)).lpNorm<Eigen::Infinity>();
    if (previous > 0.0) {
      EXPECT_LT(change, 0.6 * previous) << "t " << t;  // Lipschitz: halves with t
    }
    previous = change;
  }
  // Past sigma^2 = K delta the level consumes the direction, as without fading.
  EXPECT_TRUE(solveAt(0.2, 1.0).isApprox(solveAt(0.2, 0.0), 1e-14));
}

TEST(HierarchicalSolver, NullSpaceFadeRefusesBadValuesAndInequalityRows) {
  for (double bad : {-1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(HierarchicalSolver(3, {0.0, 1e-10, bad}), InvalidInput);
    StackOptions o;
    o.null_space_fade = bad;
    EXPECT_THROW(Stack(3, o), InvalidInput);
  }
  HierarchicalSolver s(3, {1e-2, 1e-10, 1.0});
  const MatrixXd J = MatrixXd::Identity(1, 3), C = MatrixXd::Identity(1, 3);
  const VectorXd r = VectorXd::Ones(1), lo = VectorXd::Zero(1), hi = VectorXd::Ones(1);
  EXPECT_THROW(s.solve({{J, r}}, {{C, lo, hi}}), InvalidInput);
}
