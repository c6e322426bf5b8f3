// The scheduler: eq. 18-19 on the paper's example, continuity, reversal, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "reference.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/profile.hpp"
#include "smoothstack/stack.hpp"

using namespace smoothstack;

namespace {

std::shared_ptr<LinearTask> rowsOfIdentity(const std::string& name, std::vector<int> rows,
                                           const VectorXd& ref, Index nv = 3) {
  MatrixXd J = MatrixXd::Zero(static_cast<Index>(rows.size()), nv);
  for (std::size_t i = 0; i < rows.size(); ++i) J(static_cast<Index>(i), rows[i]) = 1.0;
  return std::make_shared<LinearTask>(name, J, ref);
}

StackOptions linearOptions(double duration) {
  StackOptions o;
  o.duration = duration;
  o.profile = Profile::Linear;
  return o;
}

}  // namespace

// The derivatives are those of the values: central differences agree inside (0, 1), and
// they are 0 outside, where alpha is constant.
TEST(Profile, DerivativesAreThoseOfTheValues) {
  for (Profile p : {Profile::Linear, Profile::Smoothstep, Profile::Quintic}) {
    const double h = 1e-5;
    for (double s = 0.01; s < 1.0; s += 0.0325) {
      const double d1 = (profileValue(p, s + h) - profileValue(p, s - h)) / (2 * h);
      const double d2 = (profileDerivative(p, s + h, 1) - profileDerivative(p, s - h, 1)) / (2 * h);
      EXPECT_NEAR(profileDerivative(p, s, 1), d1, 1e-8) << toString(p) << " s=" << s;
      EXPECT_NEAR(profileDerivative(p, s, 2), d2, 1e-6) << toString(p) << " s=" << s;
      EXPECT_EQ(profileDerivative(p, s, 0), profileValue(p, s));
      EXPECT_LE(std::abs(profileDerivative(p, s, 1)), profileMaxSlope(p) + 1e-12);
    }
    for (double s : {-0.5, 0.0, 1.0, 1.5}) {
      EXPECT_EQ(profileDerivative(p, s, 1), 0.0);
      EXPECT_EQ(profileDerivative(p, s, 2), 0.0);
    }
    EXPECT_THROW(profileDerivative(p, 0.5, 3), InvalidInput);
    EXPECT_THROW(profileDerivative(p, 0.5, -1), InvalidInput);
  }
  // The quintic is C2: its first two derivatives vanish at both ends.
  EXPECT_NEAR(profileDerivative(Profile::Quintic, 1e-9, 2), 0.0, 1e-6);
  EXPECT_NEAR(profileDerivative(Profile::Quintic, 1.0 - 1e-9, 2), 0.0, 1e-6);
}

TEST(Stack, LinearSwapFollowsEq18OnThePaperExample) {
  const double D = 0.1, dt = 0.01;
  Stack s(3, linearOptions(D));
  s.push(rowsOfIdentity("e1", {0, 1}, VectorXd::Constant(2, 1.0)), 0.0);
  s.push(rowsOfIdentity("e2", {0, 2}, VectorXd::Constant(2, 2.0)), 0.0);
  EXPECT_TRUE(s.step(dt).isApprox(Eigen::Vector3d(1, 1, 2)));
  s.swap("e1", "e2");
  const Eigen::Vector3d q12(1, 1, 2), q21(2, 1, 2);
  for (int k = 0; k <= 10; ++k) {
    const double alpha = std::min(1.0, k * dt / D);
    const VectorXd q = s.step(dt);
    EXPECT_LE((q - (alpha * q21 + (1 - alpha) * q12)).norm(), 1e-9) << "step " << k;
  }
  EXPECT_FALSE(s.busy());
  EXPECT_EQ(s.order(), (std::vector<std::string>{"e2", "e1"}));
  EXPECT_TRUE(s.step(dt).isApprox(q21));
}

TEST(Stack, ClassicJumpsWhereSmoothDoesNot) {
  for (Mode mode : {Mode::Classic, Mode::Smooth}) {
    StackOptions o;
    o.mode = mode;
    o.duration = 0.3;
    Stack s(3, o);
    const double dt = 0.002;
    double max_jump = 0.0;
    VectorXd prev = s.step(dt);
    for (int k = 0; k < 1000; ++k) {
      if (k == 10) s.push(rowsOfIdentity("e1", {0, 1}, VectorXd::Constant(2, 1.0)));
      if (k == 300) s.push(rowsOfIdentity("e2", {0, 2}, VectorXd::Constant(2, 2.0)));
      if (k == 600) s.swap("e1", "e2");
      const VectorXd q = s.step(dt);
      max_jump = std::max(max_jump, (q - prev).lpNorm<Eigen::Infinity>());
      prev = q;
    }
    if (mode == Mode::Classic) {
      EXPECT_GE(max_jump, 0.99);
    } else {
      EXPECT_LE(max_jump, 2.0 * 1.5 * dt / 0.3 + 1e-12);  // |dq| <= max diff * max alpha' * dt
    }
  }
}

TEST(Stack, RemovalWhileInsertingReversesWithoutJump) {
  Stack s(3, linearOptions(0.1));
  s.push(rowsOfIdentity("e1", {0}, VectorXd::Constant(1, 1.0)));
  VectorXd prev = s.step(0.01);
  for (int k = 0; k < 4; ++k) prev = s.step(0.01);  // alpha = 0.4
  s.remove("e1");
  double max_jump = 0.0;
  for (int k = 0; k < 10; ++k) {
    const VectorXd q = s.step(0.01);
    max_jump = std::max(max_jump, (q - prev).norm());
    prev = q;
  }
  EXPECT_LE(max_jump, 0.1 + 1e-9);
  EXPECT_TRUE(prev.isZero());
  EXPECT_FALSE(s.busy());
  bool reversed = false;
  for (const Event& e : s.events()) reversed |= e.kind == EventKind::Reversed;
  EXPECT_TRUE(reversed);
}

TEST(Stack, CompatibleSwapIsSkipped) {
  Stack s(3, linearOptions(0.1));
  s.push(rowsOfIdentity("a", {0}, VectorXd::Constant(1, 1.0)), 0.0);
  s.push(rowsOfIdentity("b", {1}, VectorXd::Constant(1, 2.0)), 0.0);
  s.step(0.01);
  s.swap("a", "b");
  s.step(0.01);
  EXPECT_FALSE(s.busy());
  EXPECT_EQ(s.events().back().kind, EventKind::SwapSkipped);
}

TEST(Stack, BadRequestsThrowAndChangeNothing) {
  Stack s(3);
  auto e1 = rowsOfIdentity("e1", {0}, VectorXd::Constant(1, 1.0));
  s.push(e1);
  EXPECT_THROW(s.push(rowsOfIdentity("e1", {1}, VectorXd::Constant(1, 1.0))), DuplicateTask);
  EXPECT_THROW(s.remove("nope"), UnknownTask);
  EXPECT_THROW(s.swap("e1", "nope"), UnknownTask);
  EXPECT_THROW(s.insert(rowsOfIdentity("x", {1}, VectorXd::Ones(1)), 5), InvalidInput);
  EXPECT_THROW(s.move("e1", 1), InvalidInput);
  EXPECT_THROW(s.push(rowsOfIdentity("y", {1}, VectorXd::Ones(1), 4)), InvalidInput);
  EXPECT_THROW(s.push(rowsOfIdentity("z", {1}, VectorXd::Ones(1)), -1.0), InvalidInput);
  EXPECT_THROW(s.step(-0.1), InvalidInput);
  EXPECT_THROW(s.step(std::nan("")), InvalidInput);
  EXPECT_EQ(s.order(), std::vector<std::string>{"e1"});
  EXPECT_EQ(s.time(), 0.0);
  MatrixXd bad = MatrixXd::Zero(1, 3);
  bad(0, 0) = std::nan("");
  EXPECT_THROW(e1->setJacobian(bad), InvalidInput);
  EXPECT_TRUE(e1->jacobian().allFinite());
}

// A direct blend keeps evaluating the tasks of its target stack: a clear() during the blend
// must not release them (it used to: use after free).
TEST(Stack, ClearDuringADirectBlendKeepsTheBlendedTasksAlive) {
  StackOptions o;
  o.strategy = Strategy::Direct;
  o.duration = 0.3;
  Stack s(3, o);
  std::weak_ptr<LinearTask> watch;
  {
    auto a = rowsOfIdentity("a", {0}, VectorXd::Constant(1, 1.0));
    auto b = rowsOfIdentity("b", {1}, VectorXd::Constant(1, 2.0));
    watch = b;
    s.push(a);
    s.step(0.05);
    s.step(0.05);
    s.push(b);  // second blend starts once the first is over
    for (int k = 0; k < 6; ++k) s.step(0.05);
  }
  s.clear();
  VectorXd prev = s.step(0.05);  // applies the clear while the blend toward {a, b} is under way
  EXPECT_FALSE(watch.expired());
  double jump = 0.0;
  for (int k = 0; k < 40; ++k) {
    const VectorXd q = s.step(0.05);
    ASSERT_TRUE(q.allFinite());
    jump = std::max(jump, (q - prev).lpNorm<Eigen::Infinity>());
    prev = q;
  }
  EXPECT_LE(jump, 2.0 * 1.5 * 0.05 / 0.3 + 1e-9);
  EXPECT_FALSE(s.busy());
  EXPECT_TRUE(s.qdot().isZero());
  EXPECT_TRUE(watch.expired());  // released once no blend uses it
}

// Issue 10: concurrent activations (levels below levels being activated), removals of damped
// compatible tasks (deactivated in place), reversals of both, then a clear: every step stays
// within the componentwise bounds of the strict laws of these tasks, and the stack settles in
// the requested order. Also the sanitizers' run over the branches of the evaluation.
TEST(Stack, BranchesBelowLevelsBeingActivatedAndInPlaceRemovals) {
  const Index nv = 6;
  StackOptions o;
  o.duration = 0.1;
  o.damping = 1e-2;
  Stack s(nv, o);
  std::mt19937 gen(5);
  std::normal_distribution<double> n01;
  std::vector<std::shared_ptr<LinearTask>> tasks;
  for (int i = 0; i < 5; ++i) {
    MatrixXd J(1, nv);
    for (Index c = 0; c < nv; ++c) J(0, c) = n01(gen);
    tasks.push_back(
        std::make_shared<LinearTask>("t" + std::to_string(i), J, VectorXd::Constant(1, n01(gen))));
  }
  // Bounds of every strict law (all orders of all subsets, 5 tasks: 325 laws).
  VectorXd lo = VectorXd::Zero(nv), hi = VectorXd::Zero(nv);
  HierarchicalSolver solver(nv, {1e-2, 1e-10});
  std::vector<int> idx(5);
  for (int mask = 1; mask < 32; ++mask) {
    std::vector<int> sub;
    for (int i = 0; i < 5; ++i) {
      if (mask & (1 << i)) sub.push_back(i);
    }
    do {
      std::vector<LevelRef> levels;
      for (int i : sub) levels.push_back({tasks[i]->jacobian(), tasks[i]->reference()});
      const VectorXd& q = solver.solve(levels);
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    } while (std::next_permutation(sub.begin(), sub.end()));
  }
  const double slack = 1e-9 * (1.0 + std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff()));
  std::size_t most_transitions = 0;
  bool in_place = false;
  auto step = [&] {
    const VectorXd q = s.step(0.01);
    ASSERT_TRUE(((q.array() >= lo.array() - slack) && (q.array() <= hi.array() + slack)).all());
    const auto trs = s.transitions();
    most_transitions = std::max(most_transitions, trs.size());
    for (const auto& tr : trs) {
      in_place |= tr.kind == TransitionKind::Deactivation &&
                  tr.level + 1 < static_cast<Index>(s.active().size());
    }
  };
  for (const auto& t : tasks) s.push(t, 0.05 + 0.01 * static_cast<double>(t->name()[1] - '0'));
  for (int k = 0; k < 3; ++k) step();
  s.remove("t1");  // still activating above others: finishes, then leaves
  for (int k = 0; k < 15; ++k) step();
  s.remove("t0");  // at rest above t2: swapped down, or deactivated in place
  for (int k = 0; k < 3; ++k) step();
  s.push(tasks[0]);  // reverses that removal
  s.insert(tasks[1], 0, 0.0);
  for (int k = 0; k < 60 && s.busy(); ++k) step();
  EXPECT_FALSE(s.busy());
  EXPECT_EQ(s.order(), (std::vector<std::string>{"t1", "t2", "t3", "t4", "t0"}));
  s.remove("t4");  // above the lowest level, t0: compatible (one row each, nv = 6)
  for (int k = 0; k < 4; ++k) step();
  s.clear();
  for (int k = 0; k < 100 && s.busy(); ++k) step();
  EXPECT_FALSE(s.busy());
  EXPECT_TRUE(s.active().empty());
  EXPECT_EQ(s.qdot().lpNorm<Eigen::Infinity>(), 0.0);
  EXPECT_EQ(most_transitions, 4u);  // t0..t3 at once; t4 waited (3 levels above others)
  EXPECT_TRUE(in_place);
}

// An activation undone above other levels reverses from its alpha (blend method): the levels
// below are blended between the stacks with and without it, so it can vanish without a jump;
// it used to finish its activation, then be swapped down and deactivated.
TEST(Stack, ActivationAboveOthersIsReversedWhereItIs) {
  Stack s(3, linearOptions(0.1));
  auto a = rowsOfIdentity("a", {0}, VectorXd::Constant(1, 1.0));
  MatrixXd J(1, 3);
  J << 1.0, 1.0, 0.0;
  auto b = std::make_shared<LinearTask>("b", J, VectorXd::Constant(1, 1.0));
  s.push(a);
  s.push(b, 0.0);  // below a, whose activation is under way
  VectorXd prev = s.step(0.01);
  for (int k = 0; k < 4; ++k) prev = s.step(0.01);  // alpha(a) = 0.4
  s.remove("a");
  double jump = 0.0;
  for (int k = 0; k < 20 && s.busy(); ++k) {
    const VectorXd q = s.step(0.01);
    jump = std::max(jump, (q - prev).lpNorm<Eigen::Infinity>());
    prev = q;
  }
  EXPECT_FALSE(s.busy());
  EXPECT_EQ(s.order(), (std::vector<std::string>{"b"}));
  // The blend moves between q[a, b] = [1, 0, 0] and q[b] = [0.5, 0.5, 0], linearly over 0.1 s.
  EXPECT_LE(jump, 0.5 * 0.01 / 0.1 + 1e-9);
  EXPECT_LT((s.qdot() - Eigen::Vector3d(0.5, 0.5, 0.0)).lpNorm<Eigen::Infinity>(), 1e-12);
  bool reversed = false, cancelled = false, swapped = false;
  for (const Event& e : s.events()) {
    reversed |= e.kind == EventKind::Reversed && e.task == "a";
    cancelled |= e.kind == EventKind::Cancelled && e.task == "a";
    swapped |= e.kind == EventKind::SwapStarted;
  }
  EXPECT_TRUE(reversed);
  EXPECT_TRUE(cancelled);
  EXPECT_FALSE(swapped);
  // Removed after 0.4 of its activation: reversed over 0.04 s, 4 steps (plus the last one).
  EXPECT_LE(s.time(), 0.05 + 0.06 + 1e-9);
}

// With the fading null space, q̇ is the blend of the faded laws (reference.hpp, fade = K) at
// every step of a swap, an activation at the bottom and a removal under way: the forks the
// fade needs (a swap of damped levels, eq. 19 at the bottom) evaluate each law whole.
TEST(Stack, FadingNullSpaceBlendsTheFadedLaws) {
  const Index nv = 6;
  const double damping = 0.1;
  std::mt19937 gen(4);
  StackOptions o;
  o.duration = 0.05;
  o.damping = damping;
  o.null_space_fade = kSuggestedNullSpaceFade;
  o.skip_compatible = false;
  Stack s(nv, o);
  std::map<std::string, std::pair<MatrixXd, VectorXd>> data;
  std::vector<std::shared_ptr<LinearTask>> tasks;
  for (int i = 0; i < 4; ++i) {
    MatrixXd J = tests::gaussian(gen, 2, nv);
    J.row(1) = J.row(0) + 1e-2 * J.row(1);  // sigma^2 well below K delta: a weak direction
    const VectorXd ref = tests::gaussian(gen, 2, 1);
    const std::string name = "t" + std::to_string(i);
    data[name] = {J, ref};
    tasks.push_back(std::make_shared<LinearTask>(name, J, ref));
    if (i < 3) s.push(tasks.back(), 0.0);
  }
  s.step(0.01);
  s.swap("t0", "t1");
  s.push(tasks[3]);
  double largest_fade_effect = 0.0;
  for (int k = 0; k < 20; ++k) {
    if (k == 8) s.remove("t2");
    const VectorXd q = s.step(0.01);
    VectorXd expected = VectorXd::Zero(nv), exact = VectorXd::Zero(nv);
    for (const BlendLaw& law : s.blend()) {
      tests::Problem p;
      for (const BlendLevelInfo& level : law.levels) {
        ASSERT_EQ(level.damping, damping);
        MatrixXd J(0, nv);
        VectorXd r(0);
        for (std::size_t t = 0; t < level.tasks.size(); ++t) {
          const auto& [Jt, rt] = data.at(level.tasks[t]);
          MatrixXd J2(J.rows() + Jt.rows(), nv);
          J2 << J, level.scales[t] * Jt;
          VectorXd r2(r.size() + rt.size());
          r2 << r, level.scales[t] * rt;
          J = J2;
          r = r2;
        }
        p.J.push_back(J);
        p.ref.push_back(r);
      }
      expected += law.weight * tests::reference(p, nv, damping, kSuggestedNullSpaceFade);
      exact += law.weight * tests::reference(p, nv, damping);
    }
    ASSERT_TRUE(q.allFinite());
    EXPECT_LT((q - expected).lpNorm<Eigen::Infinity>(), 1e-9) << "step " << k;
    largest_fade_effect =
        std::max(largest_fade_effect, (expected - exact).lpNorm<Eigen::Infinity>());
  }
  EXPECT_GT(largest_fade_effect, 1e-3);  // the fading changes these laws
  EXPECT_EQ(s.order(), (std::vector<std::string>{"t1", "t0", "t3"}));
}

// The same kind of schedule under bounds that hold, with the fading null space: every step
// finite and inside the box, the bounds held (the faded bounded forks, run under the
// sanitizers by this suite).
TEST(Stack, FadingNullSpaceUnderBoundsStaysInsideThem) {
  const Index nv = 8;
  StackOptions o;
  o.duration = 0.05;
  o.damping = 0.1;
  o.null_space_fade = kSuggestedNullSpaceFade;
  Stack s(nv, o);
  std::mt19937 gen(7);
  std::vector<std::shared_ptr<LinearTask>> tasks;
  for (int i = 0; i < 4; ++i) {
    MatrixXd J = tests::gaussian(gen, 3, nv);
    J.row(2) = J.row(1) + 1e-3 * J.row(0);  // a weak direction
    const VectorXd ref = 4.0 * tests::gaussian(gen, 3, 1);
    tasks.push_back(std::make_shared<LinearTask>("t" + std::to_string(i), J, ref));
    if (i < 3) s.push(tasks.back(), 0.0);
  }
  const VectorXd lo = VectorXd::Constant(nv, -0.3), hi = VectorXd::Constant(nv, 0.3);
  s.setBounds(lo, hi);
  s.step(0.01);
  s.swap("t0", "t2");
  s.push(tasks[3]);
  bool held = false;
  for (int k = 0; k < 40; ++k) {
    if (k == 15) s.remove("t1");
    const VectorXd q = s.step(0.01);
    ASSERT_TRUE(q.allFinite()) << "step " << k;
    EXPECT_TRUE((q.array() >= lo.array() - 1e-12).all() && (q.array() <= hi.array() + 1e-12).all())
        << "step " << k;
    held = held || !s.saturation().empty();
  }
  EXPECT_TRUE(held) << "the bounds must hold for this test to mean anything";
  EXPECT_FALSE(s.busy());
  EXPECT_EQ(s.order(), (std::vector<std::string>{"t2", "t0", "t3"}));
}
