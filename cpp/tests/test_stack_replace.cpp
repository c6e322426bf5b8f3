// Stack::replace: one task takes the level of another through a blend of the two stacks,
// checked against the SVD cascade of tests/reference.hpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "reference.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/stack.hpp"

using namespace smoothstack;
using smoothstack::tests::Problem;

namespace {

std::shared_ptr<LinearTask> randomTask(std::mt19937& gen, const std::string& name, Index rows,
                                       Index nv) {
  std::normal_distribution<double> n(0.0, 1.0);
  MatrixXd J(rows, nv);
  VectorXd ref(rows);
  for (Index i = 0; i < rows; ++i) {
    ref(i) = n(gen);
    for (Index j = 0; j < nv; ++j) J(i, j) = n(gen);
  }
  return std::make_shared<LinearTask>(name, J, ref);
}

// The strict law of an order of tasks, by the reference cascade.
VectorXd lawOf(const std::vector<std::shared_ptr<LinearTask>>& order, Index nv, double damping) {
  Problem p;
  for (const auto& t : order) {
    p.J.push_back(t->jacobian());
    p.ref.push_back(t->reference());
  }
  return tests::reference(p, nv, damping);
}

StackOptions linear(double duration, double damping = 0.0) {
  StackOptions o;
  o.duration = duration;
  o.profile = Profile::Linear;
  o.damping = damping;
  return o;
}

bool hasEvent(const Stack& s, EventKind kind, const std::string& other = "") {
  for (const Event& e : s.events()) {
    if (e.kind == kind && (other.empty() || e.other == other)) return true;
  }
  return false;
}

}  // namespace

TEST(StackReplace, BlendsTheTwoStacksAndSparesTheLevelsAbove) {
  // Conflicting tasks (3 + 2 + 3 rows on 6 variables): the replaced level and the one below
  // it share the null space of level 0 with different tasks.
  for (double damping : {0.0, 1e-2}) {
    std::mt19937 gen(7);
    const Index nv = 6;
    auto top = randomTask(gen, "top", 3, nv);
    auto old = randomTask(gen, "old", 2, nv);
    auto fresh = randomTask(gen, "new", 2, nv);
    auto below = randomTask(gen, "below", 3, nv);
    const double D = 0.1, dt = 0.01;
    Stack s(nv, linear(D, damping));
    s.push(top, 0.0);
    s.push(old, 0.0);
    s.push(below, 0.0);
    s.step(dt);
    const VectorXd with_old = lawOf({top, old, below}, nv, damping);
    const VectorXd with_new = lawOf({top, fresh, below}, nv, damping);
    ASSERT_GT((with_old - with_new).norm(), 0.1);  // the two laws differ
    EXPECT_LE((s.qdot() - with_old).norm(), 1e-9);
    s.replace("old", fresh);
    EXPECT_EQ(s.order(), (std::vector<std::string>{"top", "new", "below"}));
    for (int k = 0; k <= 10; ++k) {
      const double alpha = std::min(1.0, k * dt / D);
      const VectorXd q = s.step(dt);
      EXPECT_LE((q - ((1.0 - alpha) * with_old + alpha * with_new)).norm(), 1e-9) << "step " << k;
      // Level 0 is the same in both stacks: its residual is the strict one at every step.
      const VectorXd r = top->jacobian() * q - top->reference();
      EXPECT_LE((r - (top->jacobian() * with_old - top->reference())).norm(), 1e-9);
    }
    EXPECT_FALSE(s.busy());
    // Released once the blend ended.
    EXPECT_EQ(s.taskNames(), (std::vector<std::string>{"top", "new", "below"}));
    EXPECT_TRUE(hasEvent(s, EventKind::Requested, "replace"));
    EXPECT_TRUE(hasEvent(s, EventKind::DirectStarted));
    EXPECT_TRUE(hasEvent(s, EventKind::DirectFinished));
    EXPECT_LE((s.step(dt) - with_new).norm(), 1e-9);
  }
}

TEST(StackReplace, SmoothIsLipschitzInTimeAndClassicJumps) {
  // The largest per-step change halves with the period in smooth mode; classic keeps the jump.
  std::mt19937 gen(11);
  const Index nv = 5;
  auto top = randomTask(gen, "top", 2, nv);
  auto old = randomTask(gen, "old", 2, nv);
  auto fresh = randomTask(gen, "new", 2, nv);
  const VectorXd gap = lawOf({top, old}, nv, 0.0) - lawOf({top, fresh}, nv, 0.0);
  auto largestJump = [&](Mode mode, double dt) {
    StackOptions o;
    o.mode = mode;
    o.duration = 0.3;
    Stack s(nv, o);
    s.push(top, 0.0);
    s.push(old, 0.0);
    VectorXd prev = s.step(dt);
    double jump = 0.0;
    const int n = static_cast<int>(std::lround(1.0 / dt));
    for (int k = 0; k < n; ++k) {
      if (k == n / 4) s.replace("old", fresh);
      const VectorXd q = s.step(dt);
      jump = std::max(jump, (q - prev).lpNorm<Eigen::Infinity>());
      prev = q;
    }
    EXPECT_EQ(s.order(), (std::vector<std::string>{"top", "new"}));
    return jump;
  };
  const double smooth = largestJump(Mode::Smooth, 0.004);
  const double smooth_half = largestJump(Mode::Smooth, 0.002);
  EXPECT_LT(smooth_half / smooth, 0.6);
  EXPECT_LE(smooth, gap.lpNorm<Eigen::Infinity>() * 1.5 * 0.004 / 0.3 + 1e-9);  // max alpha'
  const double classic = largestJump(Mode::Classic, 0.004);
  const double classic_half = largestJump(Mode::Classic, 0.002);
  EXPECT_GE(classic, 0.99 * gap.lpNorm<Eigen::Infinity>());
  EXPECT_GT(classic_half / classic, 0.9);
}

TEST(StackReplace, ReplacingBackReversesWhereItIs) {
  std::mt19937 gen(3);
  const Index nv = 4;
  auto old = randomTask(gen, "old", 2, nv);
  auto fresh = randomTask(gen, "new", 2, nv);
  auto below = randomTask(gen, "below", 1, nv);
  const double dt = 0.01;
  Stack s(nv, linear(0.1));
  s.push(old, 0.0);
  s.push(below, 0.0);
  s.step(dt);
  s.replace("old", fresh);
  VectorXd prev = s.step(dt);
  for (int k = 0; k < 4; ++k) prev = s.step(dt);  // alpha = 0.4 at the last step
  const double step_size =
      (lawOf({old, below}, nv, 0.0) - lawOf({fresh, below}, nv, 0.0)).lpNorm<Eigen::Infinity>() *
      dt / 0.1;
  s.replace("new", old);
  EXPECT_EQ(s.order(), (std::vector<std::string>{"old", "below"}));
  for (int k = 0; k < 20; ++k) {
    const VectorXd q = s.step(dt);
    EXPECT_LE((q - prev).lpNorm<Eigen::Infinity>(), step_size + 1e-9) << "step " << k;
    prev = q;
  }
  EXPECT_FALSE(s.busy());
  EXPECT_TRUE(hasEvent(s, EventKind::Reversed));
  EXPECT_TRUE(hasEvent(s, EventKind::Cancelled));
  EXPECT_EQ(s.taskNames(), (std::vector<std::string>{"old", "below"}));
  EXPECT_LE((s.qdot() - lawOf({old, below}, nv, 0.0)).norm(), 1e-9);
}

TEST(StackReplace, WaitsForTheTransitionsUnderWayAndHoldsTheOthersBack) {
  std::mt19937 gen(5);
  const Index nv = 6;
  auto a = randomTask(gen, "a", 1, nv);
  // b conflicts with a (the same row, another reference): their swap is not skipped.
  auto b = std::make_shared<LinearTask>("b", a->jacobian(), a->reference().array() + 1.0);
  auto c = randomTask(gen, "c", 2, nv);
  auto d = randomTask(gen, "d", 1, nv);
  auto fresh = randomTask(gen, "new", 2, nv);
  const double dt = 0.01;
  Stack s(nv, linear(0.1));
  s.push(a, 0.0);
  s.push(b, 0.0);
  s.push(c, 0.0);
  s.step(dt);
  s.swap("a", "b");
  s.step(dt);
  s.replace("c", fresh);
  s.push(d);  // requested after the replacement: waits for it
  for (int k = 0; k < 9; ++k) {
    s.step(dt);
    for (const TransitionInfo& t : s.transitions()) EXPECT_EQ(t.kind, TransitionKind::Swap);
  }
  bool direct_seen = false;
  for (int k = 0; k < 12; ++k) {
    s.step(dt);
    const auto running = s.transitions();
    const bool direct = std::any_of(running.begin(), running.end(), [](const TransitionInfo& t) {
      return t.kind == TransitionKind::Direct;
    });
    direct_seen = direct_seen || direct;
    if (direct) EXPECT_EQ(running.size(), 1u) << "step " << k;  // d waits for the blend
  }
  EXPECT_TRUE(direct_seen);
  for (int k = 0; k < 40 && s.busy(); ++k) s.step(dt);
  EXPECT_FALSE(s.busy());
  std::vector<std::string> names;
  for (const ActiveEntry& e : s.active()) names.push_back(e.name);
  EXPECT_EQ(names, (std::vector<std::string>{"b", "a", "new", "d"}));
  EXPECT_LE((s.qdot() - lawOf({b, a, fresh, d}, nv, 0.0)).norm(), 1e-9);
}

TEST(StackReplace, RemovedBeforeItEndsLeavesNeitherTask) {
  std::mt19937 gen(9);
  const Index nv = 4;
  auto old = randomTask(gen, "old", 2, nv);
  auto fresh = randomTask(gen, "new", 2, nv);
  auto keep = randomTask(gen, "keep", 1, nv);
  Stack s(nv, linear(0.05));
  s.push(keep, 0.0);
  s.push(old, 0.0);
  s.step(0.01);
  s.replace("old", fresh);
  s.step(0.01);
  s.step(0.01);
  s.remove("new");
  for (int k = 0; k < 50 && s.busy(); ++k) s.step(0.01);
  EXPECT_FALSE(s.busy());
  EXPECT_EQ(s.taskNames(), (std::vector<std::string>{"keep"}));
  EXPECT_LE((s.step(0.01) - lawOf({keep}, nv, 0.0)).norm(), 1e-9);
}

TEST(StackReplace, StaysInsideTheBoundsAndWorksWithTheDirectStrategy) {
  std::mt19937 gen(13);
  const Index nv = 5;
  auto old = randomTask(gen, "old", 2, nv);
  auto fresh = randomTask(gen, "new", 2, nv);
  for (Strategy strategy : {Strategy::Sequential, Strategy::Direct}) {
    StackOptions o = linear(0.1);
    o.strategy = strategy;
    Stack s(nv, o);
    const VectorXd lo = VectorXd::Constant(nv, -0.3), hi = VectorXd::Constant(nv, 0.3);
    s.setBounds(lo, hi);
    s.push(old, 0.0);
    s.step(0.01);
    s.replace("old", fresh);
    VectorXd prev = s.step(0.01);
    for (int k = 0; k < 15; ++k) {
      const VectorXd q = s.step(0.01);
      EXPECT_TRUE((q.array() >= lo.array() - 1e-12).all() &&
                  (q.array() <= hi.array() + 1e-12).all());
      EXPECT_LE((q - prev).lpNorm<Eigen::Infinity>(), 0.6 * 0.01 / 0.1 + 1e-9);  // box width
      prev = q;
    }
    EXPECT_EQ(s.order(), (std::vector<std::string>{"new"}));
    EXPECT_FALSE(s.busy());
  }
}

TEST(StackReplace, BadRequestsThrowAndChangeNothing) {
  std::mt19937 gen(1);
  const Index nv = 3;
  auto a = randomTask(gen, "a", 1, nv);
  auto b = randomTask(gen, "b", 1, nv);
  Stack s(nv, linear(0.1));
  s.push(a, 0.0);
  s.push(b, 0.0);
  const VectorXd q = s.step(0.01);
  EXPECT_THROW(s.replace("nope", randomTask(gen, "c", 1, nv)), UnknownTask);
  EXPECT_THROW(s.replace("a", b), DuplicateTask);
  EXPECT_THROW(s.replace("a", randomTask(gen, "c", 1, nv + 1)), InvalidInput);
  EXPECT_THROW(s.replace("a", randomTask(gen, "c", 1, nv), -1.0), InvalidInput);
  EXPECT_THROW(s.replace("a", nullptr), InvalidInput);
  EXPECT_EQ(s.order(), (std::vector<std::string>{"a", "b"}));
  EXPECT_FALSE(s.busy());
  EXPECT_LE((s.step(0.01) - q).norm(), 1e-12);
}

TEST(StackReplace, AReplacementOfTheIncomingTaskWaitsForTheBlend) {
  // Found by the schedule fuzzer: the incoming task of a blend under way replaced again, then
  // everything cleared. The second replacement used to start an activation beside the blend,
  // which the blend's end then dropped from the stack (heap corruption).
  std::mt19937 gen(17);
  const Index nv = 3;
  auto a = randomTask(gen, "a", 3, nv);
  auto b = randomTask(gen, "b", 3, nv);
  auto c = randomTask(gen, "c", 2, nv);
  Stack s(nv, linear(0.1));
  s.push(a, 0.0);
  s.step(0.01);
  s.replace("a", b);
  for (int k = 0; k < 5; ++k) s.step(0.01);
  s.replace("b", c, 0.05);
  for (int k = 0; k < 4; ++k) {
    s.step(0.01);
    const auto running = s.transitions();
    ASSERT_EQ(running.size(), 1u);
    EXPECT_EQ(running[0].kind, TransitionKind::Direct);
  }
  for (int k = 0; k < 30 && s.busy(); ++k) s.step(0.01);
  EXPECT_EQ(s.taskNames(), (std::vector<std::string>{"c"}));
  EXPECT_LE((s.step(0.01) - lawOf({c}, nv, 0.0)).norm(), 1e-9);
  s.replace("c", a);
  s.step(0.01);
  s.clear(0.05);
  for (int k = 0; k < 40 && s.busy(); ++k) s.step(0.01);
  EXPECT_FALSE(s.busy());
  EXPECT_TRUE(s.taskNames().empty());
  EXPECT_LE(s.step(0.01).norm(), 1e-12);
}
