// Regressions found in review: each test names the bug it once demonstrated. Its own executable:
// it counts every allocation of the process (no_alloc.cpp replaces malloc).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <memory>

#include "smoothstack/errors.hpp"
#include "smoothstack/solver.hpp"
#include "smoothstack/stack.hpp"

#include "no_alloc.hpp"

using namespace smoothstack;

namespace {

std::shared_ptr<LinearTask> task1(const std::string& name, double j0, double j1, double ref) {
  MatrixXd J(1, 2);
  J << j0, j1;
  return std::make_shared<LinearTask>(name, J, VectorXd::Constant(1, ref));
}

// A task that counts how often the stack reads it.
class CountingTask : public Task {
 public:
  CountingTask(std::string name, MatrixXd J, VectorXd ref)
      : Task(std::move(name), J.rows(), J.cols()), J_(std::move(J)), ref_(std::move(ref)) {}
  void update(double) override { ++updates; }
  const MatrixXd& jacobian() const override {
    ++reads;
    return J_;
  }
  const VectorXd& reference() const override { return ref_; }
  mutable long reads = 0;
  long updates = 0;

 private:
  MatrixXd J_;
  VectorXd ref_;
};

bool listsTask(const Stack& s, const std::string& name) {
  for (const auto& tr : s.transitions()) {
    for (const auto& n : tr.tasks) {
      if (n == name) return true;
    }
  }
  return false;
}

}  // namespace

// Regression, passes since a87e7b5 (Stack::inUse): a task pushed during a Direct blend and
// removed before the blend ends (the blend then REVERSES, target == from) is still evaluated by
// evaluateDirect() through Transition::to; the stack must keep owning, updating and validating it.
// (The upstream regression test only covers clear(), i.e. the forward case.)
TEST(RegressionDirect, TaskRemovedDuringReversedBlendStaysOwnedWhileBlended) {
  StackOptions o;
  o.strategy = Strategy::Direct;
  o.duration = 1.0;
  o.profile = Profile::Linear;
  Stack s(2, o);
  s.push(task1("a", 1, 0, 1), 0.0);
  s.step(0.01);
  MatrixXd Jb(1, 2);
  Jb << 0, 1;
  auto b = std::make_shared<CountingTask>("b", Jb, VectorXd::Constant(1, 2.0));
  s.push(b, 1.0);
  for (int k = 0; k < 30; ++k) s.step(0.01);  // direct [a] -> [a, b], alpha = 0.3
  s.remove("b");
  s.step(0.01);  // reverses the blend: b is still blended in
  ASSERT_TRUE(listsTask(s, "b"));
  const long reads = b->reads, updates = b->updates;
  const VectorXd q = s.step(0.01);
  EXPECT_GT(b->reads, reads) << "the blend still reads b";
  EXPECT_GT(std::abs(q(1)), 1e-3) << "and b still contributes to qdot";
  EXPECT_GT(b.use_count(), 1) << "the stack reads a task it does not hold (use after free)";
  EXPECT_GT(b->updates, updates) << "a task the step reads was not updated/validated";
  EXPECT_NO_THROW(s.task("b"));
  for (int k = 0; k < 40; ++k) s.step(0.01);
  EXPECT_FALSE(s.busy());
  EXPECT_EQ(b.use_count(), 1) << "released once no blend uses it";
}

// Regression: a level whose solution overflows (finite but absurdly scaled J and ref) used to
// make step() throw NumericalError after the state had changed. Such a level is now dropped
// (rank 0, no contribution): the step stays finite and the stack goes on.
TEST(Regression, OverflowingLevelIsDroppedNotThrown) {
  Stack s(2);
  s.push(task1("a", 1, 0, 1), 0.0);
  s.step(0.01);
  s.push(task1("tiny", 0, 1e-150, 1e200));  // qdot = 1e200 / 1e-150 overflows
  VectorXd q;
  EXPECT_NO_THROW(q = s.step(0.01));
  EXPECT_TRUE(q.allFinite());
  for (int k = 0; k < 40; ++k) q = s.step(0.01);
  EXPECT_TRUE(q.allFinite());
  EXPECT_NEAR(q(0), 1.0, 1e-12);
  EXPECT_EQ(s.diagnostics().at(1).rank, 0);
}

// Regression (discontinuity, method = Activation): evaluate() uses the pair formula only for
// 0 < alpha < 1 and otherwise solves the two levels in the OLD order with no
// blend (the `!activation` blend is skipped). alpha = profile(s) rounds to
// exactly 1.0 while s < 1 - kEnd (quintic: 1 - s < ~2e-6; smoothstep: < ~6e-9), so that step
// returns the old order's law: a jump there and back. Fix: at alpha >= 1 use the swapped order
// (addTask(low) then addTask(t)), or test `s` rather than alpha, or finish when alpha == 1.
TEST(RegressionActivation, SwapAtAlphaRoundedToOneUsesTheOldOrder) {
  StackOptions o;
  o.method = Method::Activation;
  o.profile = Profile::Quintic;
  o.duration = 1.0;
  Stack s(2, o);
  s.push(task1("u", 1, 0, 1.0), 0.0);
  s.push(task1("l", 1, 0, -1.0), 0.0);  // conflicting: [u|l] gives +1, [l|u] gives -1
  s.step(0.01);
  s.swap("u", "l");
  s.step(0.9999995);                    // starts the swap (alpha = 0), s -> 0.9999995
  const VectorXd q_end = s.step(0.01);  // alpha(0.9999995) == 1.0 in double
  const VectorXd q_after = s.step(0.01);
  EXPECT_NEAR(q_after(0), -1.0, 1e-9);
  EXPECT_NEAR(q_end(0), -1.0, 1e-6) << "the last swap step jumps back to the old order";
}

// Regression: once a task's solution overflowed, every step threw before the clock advanced,
// so its removal could never complete (and 0 * inf = NaN at weight 0). Now it is dropped and
// removed like any other task.
TEST(Regression, OverflowingTaskCanBeRemoved) {
  Stack s(2);
  s.push(task1("a", 1, 0, 1), 0.0);
  auto t = task1("t", 0, 1, 1);
  s.push(t, 0.0);
  s.step(0.01);
  MatrixXd J(1, 2);
  J << 0, 1e-150;
  t->set(J, VectorXd::Constant(1, 1e200));
  EXPECT_TRUE(s.step(0.01).allFinite());
  s.remove("t");
  for (int k = 0; k < 200 && s.busy(); ++k) ASSERT_TRUE(s.step(0.01).allFinite());
  EXPECT_FALSE(s.busy());
  EXPECT_EQ(s.order(), std::vector<std::string>{"a"});
}

// Regression (method = Activation ignores the tasks' own damping during a swap):
// addActivationPair() solves the pair level [(1-a) J_u; a J_l] with options_.damping
//, not the tasks' damping() used everywhere else. With
// the damping set on the tasks only, the swap of two nearly parallel tasks is undamped: q' ~ 1/1e-6
// for the whole swap. Fix: use e.g. max(d_u, d_l) (or a per-row damping) in addActivationPair.
TEST(RegressionActivation, SwapPairIgnoresTheTasksDamping) {
  StackOptions o;
  o.method = Method::Activation;
  o.duration = 0.1;
  o.skip_compatible = false;
  Stack s(2, o);
  auto u = task1("u", 1, 0, 1.0);
  auto l = task1("l", 1, 1e-6, -1.0);
  u->setDamping(0.1);
  l->setDamping(0.1);
  s.push(u, 0.0);
  s.push(l, 0.0);
  double before = s.step(0.01).lpNorm<Eigen::Infinity>();
  s.swap("u", "l");
  double during = 0.0;
  for (int k = 0; k < 12; ++k) during = std::max(during, s.step(0.01).lpNorm<Eigen::Infinity>());
  const double after = s.step(0.01).lpNorm<Eigen::Infinity>();
  EXPECT_LT(before, 2.0);
  EXPECT_LT(after, 2.0);
  EXPECT_LT(during, 10.0) << "the damped tasks are solved undamped during the swap";
}

// Mallocs counted over two steps in the middle of a swap of two 6-row tasks (nv = 20), after
// the step that starts it (that one logs events and may allocate).
long mallocsDuringSwap(StackOptions o) {
  const Index nv = 20;
  o.duration = 0.1;
  o.skip_compatible = false;
  Stack s(nv, o);
  std::srand(3);
  for (int i = 0; i < 3; ++i) {
    s.push(std::make_shared<LinearTask>("t" + std::to_string(i), MatrixXd::Random(6, nv),
                                        VectorXd::Random(6)),
           0.0);
  }
  for (int k = 0; k < 3; ++k) s.step(0.01);
  s.swap("t0", "t1");
  s.step(0.01);
  NoAlloc guard;
  s.step(0.01);  // 0 < alpha < 1, nothing structural
  s.step(0.01);
  return guard.count();
}

// Regression (allocation in the steady-state step): the Activation method's pair level has
// mu + ml rows, but only max(rows) used to be reserved when tasks were registered, so the
// first step with 0 < alpha < 1 reallocated the cascade's workspaces.
TEST(RegressionAlloc, ActivationMethodSwapAllocatesInAStepWithoutStructuralChange) {
  StackOptions o;
  o.method = Method::Activation;
  o.damping = 1e-3;
  EXPECT_EQ(mallocsDuringSwap(o), 0);
}

// Control for the counter above: the blend method does not allocate during the same swap.
TEST(RegressionAlloc, BlendMethodSwapDoesNotAllocate) { EXPECT_EQ(mallocsDuringSwap({}), 0); }

// Regression (wrong diagnostics, Direct strategy): evaluateDirect() writes {rank, 0.0, nullspace}
// for the `from` levels and returns before the residual loop, so during a
// direct blend every residual reads 0 (and the levels of `to` that are not in `from` are missing).
TEST(RegressionDirect, DiagnosticsResidualsAreZeroDuringTheBlend) {
  StackOptions o;
  o.strategy = Strategy::Direct;
  o.duration = 1.0;
  o.profile = Profile::Linear;
  Stack s(2, o);
  s.push(task1("u", 1, 0, 1.0), 0.0);
  s.push(task1("l", 1, 0, -1.0), 0.0);
  s.step(0.01);
  s.swap("u", "l");
  for (int k = 0; k < 50; ++k) s.step(0.01);  // alpha = 0.49: qdot(0) = 1 - 2 alpha
  const VectorXd q = s.step(0.01);
  const auto d = s.diagnostics();
  ASSERT_EQ(d.size(), 2u);
  EXPECT_NEAR(d[0].residual, std::abs(q(0) - 1.0), 1e-12);
  EXPECT_NEAR(d[1].residual, std::abs(q(0) + 1.0), 1e-12);
}

// Risky path, passes: insert at level 0 while the bottom is being removed waits for the
// deactivation, stays continuous and ends in the requested order.
TEST(RegressionStack, InsertAtTopWhileBottomIsRemoved) {
  StackOptions o;
  o.duration = 0.1;
  Stack s(3, o);
  MatrixXd J(2, 3);
  J << 1, 0, 0, 0, 1, 0;
  s.push(std::make_shared<LinearTask>("a", J, Eigen::Vector2d(1, 1)), 0.0);
  J << 1, 0, 0, 0, 0, 1;
  s.push(std::make_shared<LinearTask>("b", J, Eigen::Vector2d(2, 2)), 0.0);
  VectorXd prev = s.step(0.01);
  s.remove("b");
  s.step(0.01);
  J << 0, 1, 1, 1, 0, 0;
  s.insert(std::make_shared<LinearTask>("c", J, Eigen::Vector2d(-1, 3)), 0);
  double jump = 0.0;
  for (int k = 0; k < 200 && s.busy(); ++k) {
    const VectorXd q = s.step(0.01);
    jump = std::max(jump, (q - prev).lpNorm<Eigen::Infinity>());
    prev = q;
  }
  EXPECT_FALSE(s.busy());
  EXPECT_EQ(s.order(), (std::vector<std::string>{"c", "a"}));
  EXPECT_LT(jump, 0.5);
}

// ---- issue 10 -----------------------------------------------------------------------------

namespace {

VectorXd strictLaw(const std::vector<std::shared_ptr<LinearTask>>& order, double damping = 0.0) {
  HierarchicalSolver solver(order.empty() ? 1 : order.front()->cols(), {damping, 1e-10});
  std::vector<LevelRef> levels;
  for (const auto& t : order) levels.push_back({t->jacobian(), t->reference()});
  return solver.solve(levels);
}

double alphaOf(const Stack& s, const std::string& name) {
  for (const auto& tr : s.transitions()) {
    if (!tr.tasks.empty() && tr.tasks.front() == name) return tr.alpha;
  }
  return 1.0;
}

}  // namespace

// Regression (issue 10, section 1): a level activated below one still being activated was solved
// in that level's whole null space while the level above only contributed alpha times its
// correction: qdot = [3e-6, 999.997] where every strict law of the two tasks has |qdot| <= 1.
// Now the lower stack is blended between "with" and "without" the level being added.
TEST(RegressionScheduler, ActivationBelowAnActivatingLevelStaysBetweenTheStrictLaws) {
  for (const double low_duration : {0.0, 0.05}) {
    Stack s(2, StackOptions{1.0});
    auto up = task1("up", 1.0, 0.0, 1.0);
    auto low = task1("low", 1.0, 1e-3, 1.0);
    s.push(up);
    s.step(0.001);
    s.push(low, low_duration);
    const VectorXd with = strictLaw({up, low});
    const VectorXd without = strictLaw({low});
    VectorXd prev = s.qdot();
    double jump = 0.0;
    for (int k = 0; k < 1200; ++k) {
      const VectorXd q = s.step(0.001);
      // Every strict law of these tasks (any order or subset) has |qdot|_inf <= 1.
      ASSERT_LE(q.lpNorm<Eigen::Infinity>(), 1.0 + 1e-9) << "step " << k;
      if (low_duration == 0.0) {
        // Exactly the blend of the two strict laws, by the weight of the level above.
        const double a = alphaOf(s, "up");
        ASSERT_LT((q - (a * with + (1.0 - a) * without)).lpNorm<Eigen::Infinity>(), 1e-9);
      }
      jump = std::max(jump, (q - prev).lpNorm<Eigen::Infinity>());
      prev = q;
    }
    // Over 50 steps, low's activation moves between laws |with - without| <= 1 apart with
    // smoothstep's slope <= 1.5 (and up's weight barely moves). With duration 0 the step at
    // the request jumps, as asked: to the blend above.
    if (low_duration > 0.0) EXPECT_LT(jump, 1.05 * 1.5 / 50);
    EXPECT_FALSE(s.busy());
    EXPECT_LT((s.qdot() - with).lpNorm<Eigen::Infinity>(), 1e-12);
  }
}

// Issue 10, section 1: with duration 0 and nothing else under way, the first step is the classic
// law (for every operation: the stack is at rest before each).
TEST(RegressionScheduler, DurationZeroGivesTheClassicLawAtTheFirstStep) {
  auto a = task1("a", 1.0, 0.0, 1.0);
  auto b = task1("b", 1.0, 1e-3, 1.0);
  StackOptions o;
  o.skip_compatible = false;
  Stack smooth(2, o);
  o.mode = Mode::Classic;
  Stack classic(2, o);
  for (Stack* s : {&smooth, &classic}) {
    s->push(a, 0.0);
    s->step(0.01);
    s->insert(b, 0, 0.0);
  }
  EXPECT_LT((smooth.step(0.01) - classic.step(0.01)).lpNorm<Eigen::Infinity>(), 1e-15);
  for (Stack* s : {&smooth, &classic}) s->swap("a", "b", 0.0);
  EXPECT_LT((smooth.step(0.01) - classic.step(0.01)).lpNorm<Eigen::Infinity>(), 1e-15);
  EXPECT_LT((smooth.qdot() - strictLaw({a, b})).lpNorm<Eigen::Infinity>(), 1e-12);
  for (Stack* s : {&smooth, &classic}) s->remove("a", 0.0);
  EXPECT_LT((smooth.step(0.01) - classic.step(0.01)).lpNorm<Eigen::Infinity>(), 1e-15);
}

// Regression (issue 10, section 2): "requested" events were appended without the bound: 5553
// events kept with max_events = 10.
TEST(RegressionScheduler, RequestedEventsAreBoundedByMaxEvents) {
  StackOptions o;
  o.max_events = 10;
  Stack s(3, o);
  MatrixXd J = MatrixXd::Identity(3, 3);
  s.push(std::make_shared<LinearTask>("a", J.topRows(1), VectorXd::Ones(1)), 0.0);
  s.push(std::make_shared<LinearTask>("b", J.middleRows(1, 1), VectorXd::Ones(1)), 0.0);
  for (int k = 0; k < 3000; ++k) {
    s.swap("a", "b");
    s.swap("a", "b");
    s.step(0.001);
    ASSERT_LE(s.events().size(), 10u);
  }
  EXPECT_EQ(s.events().back().kind, EventKind::Requested);  // the newest are kept
}

namespace {

// Removes the upper of two damped tasks; returns the events and the largest per-step change.
std::pair<std::vector<Event>, double> removeUpper(std::shared_ptr<LinearTask> up,
                                                  std::shared_ptr<LinearTask> low, double damping) {
  StackOptions o;
  o.duration = 0.2;
  o.damping = damping;
  Stack s(up->cols(), o);
  s.push(up, 0.0);
  s.push(low, 0.0);
  VectorXd prev = s.step(0.01);
  s.clearEvents();
  s.remove(up->name());
  double jump = 0.0;
  for (int k = 0; k < 100 && s.busy(); ++k) {
    const VectorXd q = s.step(0.01);
    jump = std::max(jump, (q - prev).lpNorm<Eigen::Infinity>());
    prev = q;
  }
  EXPECT_FALSE(s.busy());
  EXPECT_LT((s.qdot() - strictLaw({low}, damping)).lpNorm<Eigen::Infinity>(), 1e-12);
  return {s.events(), jump};
}

bool hasEvent(const std::vector<Event>& events, EventKind kind) {
  for (const auto& e : events) {
    if (e.kind == kind) return true;
  }
  return false;
}

}  // namespace

// Regression (issue 10, section 8): with damping, the two orders of compatible tasks differ by
// O(delta), so the absolute test never passed and the removal swapped them first. Compatible
// damped tasks are now recognised on the undamped problem, and the removed task is deactivated
// where it is (no jump).
TEST(RegressionScheduler, DampedCompatibleRemovalSkipsTheSwap) {
  MatrixXd Ja(1, 3), Jb(1, 3);
  Ja << 1.0, 0.5, 0.0;
  Jb << 0.0, 0.5, 1.0;
  auto a = std::make_shared<LinearTask>("a", Ja, VectorXd::Constant(1, 1.0));
  auto b = std::make_shared<LinearTask>("b", Jb, VectorXd::Constant(1, 1.0));
  const double delta = 1e-2;
  // The premise: damped, the orders differ by more than the tolerance; undamped they do not.
  ASSERT_GT((strictLaw({a, b}, delta) - strictLaw({b, a}, delta)).lpNorm<Eigen::Infinity>(), 1e-4);
  ASSERT_LT((strictLaw({a, b}) - strictLaw({b, a})).lpNorm<Eigen::Infinity>(), 1e-12);
  const auto [events, jump] = removeUpper(a, b, delta);
  EXPECT_TRUE(hasEvent(events, EventKind::SwapSkipped));
  EXPECT_FALSE(hasEvent(events, EventKind::SwapFinished));
  EXPECT_TRUE(hasEvent(events, EventKind::DeactivationFinished));
  // Continuous: |qdot| <= 1 here, smoothstep slope 1.5, 20 steps.
  EXPECT_LT(jump, 1.5 / 20);
  // Undamped, the existing test: an instant swap (the laws are equal), then the deactivation.
  const auto [undamped, jump0] = removeUpper(a, b, 0.0);
  EXPECT_TRUE(hasEvent(undamped, EventKind::SwapSkipped));
  EXPECT_LT(jump0, 1.5 / 20);
}

TEST(RegressionScheduler, DampedIncompatibleRemovalIsStillSwappedSmoothly) {
  // Conflicting: both act on q0 only, with different references.
  auto a = task1("a", 1.0, 0.0, 1.0);
  auto b = task1("b", 1.0, 0.0, 2.0);
  const auto [events, jump] = removeUpper(a, b, 1e-2);
  EXPECT_FALSE(hasEvent(events, EventKind::SwapSkipped));
  EXPECT_TRUE(hasEvent(events, EventKind::SwapFinished));
  const double diameter =
      (strictLaw({a, b}, 1e-2) - strictLaw({b, a}, 1e-2)).lpNorm<Eigen::Infinity>();
  EXPECT_GT(diameter, 0.1);
  EXPECT_LT(jump, 1.5 * 2.0 / 20);  // the laws are at most 2 apart
}

TEST(RegressionScheduler, CompatibleOnlyThroughNearSingularDirectionsIsSwapped) {
  // Undamped, both tasks are satisfied by qdot = [1, 1000] in either order; damping removes the
  // near-singular direction that this needs, and the damped orders differ by about 1 rad/s.
  auto a = task1("a", 1.0, 0.0, 1.0);
  auto b = task1("b", 1.0, 1e-3, 2.0);
  ASSERT_LT((strictLaw({a, b}) - strictLaw({b, a})).lpNorm<Eigen::Infinity>(), 1e-6);
  const auto [events, jump] = removeUpper(a, b, 1e-2);
  EXPECT_FALSE(hasEvent(events, EventKind::SwapSkipped));
  EXPECT_TRUE(hasEvent(events, EventKind::SwapFinished));
}

// Issue 10, section 1: the blend of the stacks with and without a level being activated (and a
// damped swap's compatibility test) reuse preallocated cascades: steps in the middle of such
// transitions do not allocate.
TEST(RegressionScheduler, BlendBelowAnActivatingLevelDoesNotAllocate) {
  const Index nv = 20;
  StackOptions o;
  o.duration = 0.1;
  o.damping = 1e-3;
  Stack s(nv, o);
  std::srand(4);
  for (int i = 0; i < 4; ++i) {
    s.push(std::make_shared<LinearTask>("t" + std::to_string(i), MatrixXd::Random(4, nv),
                                        VectorXd::Random(4)));
  }
  s.step(0.01);  // four activations at once: three levels with levels below them
  s.step(0.01);
  ASSERT_EQ(s.transitions().size(), 4u);
  NoAlloc guard;
  s.step(0.01);
  s.step(0.01);
  EXPECT_EQ(guard.count(), 0) << firstAllocationSite();
}

// Issue 10, section 3: a task whose evaluation fails jams nothing once its removal is asked
// for -- the failing step changes nothing, a remove() then lets the next step drop it.
namespace {
struct Breakable : LinearTask {
  using LinearTask::LinearTask;
  bool broken = false;
  void update(double) override {
    if (broken) throw InvalidInput("task '" + name() + "' cannot be evaluated");
  }
};
}  // namespace

TEST(RegressionScheduler, AFailingTaskCanStillBeRemoved) {
  for (const double duration : {0.0, 0.2}) {
    StackOptions o;
    o.duration = 0.2;
    Stack s(3, o);
    auto a =
        std::make_shared<LinearTask>("a", MatrixXd::Identity(3, 3).topRows(1), VectorXd::Ones(1));
    auto b = std::make_shared<Breakable>("b", MatrixXd::Identity(3, 3).middleRows(1, 1),
                                         VectorXd::Ones(1));
    auto c = std::make_shared<LinearTask>("c", MatrixXd::Identity(3, 3).bottomRows(1),
                                          VectorXd::Ones(1));
    s.push(a, 0.0);
    s.push(b, 0.0);
    s.push(c, 0.0);
    s.step(0.01);
    b->broken = true;
    const double t = s.time();
    EXPECT_THROW(s.step(0.01), InvalidInput);
    EXPECT_DOUBLE_EQ(s.time(), t);  // nothing changed
    s.remove("b", duration);
    const VectorXd qdot = s.step(0.01);
    EXPECT_TRUE(qdot.allFinite());
    EXPECT_TRUE(qdot.isApprox(Eigen::Vector3d(1.0, 0.0, 1.0)));  // a and c, b gone at once
    for (int k = 0; k < 50; ++k) s.step(0.01);
    EXPECT_EQ(s.order(), (std::vector<std::string>{"a", "c"}));
    EXPECT_FALSE(s.busy());
    bool dropped = false;
    for (const Event& e : s.events())
      dropped = dropped || (e.kind == EventKind::Dropped && e.task == "b");
    EXPECT_TRUE(dropped);
  }
}

// A task not yet in the stack that fails at the step that would add it: the step fails with
// nothing changed, and undoing the request (remove, remove at once, clear, or removing the
// task that replaces another) gives back a working stack; the queue never jams.
TEST(RegressionReliability, AFailingRequestNeverJamsTheStack) {
  enum class Undo { Remove, RemoveAtOnce, Clear, RemoveReplacement };
  for (const Undo undo : {Undo::Remove, Undo::RemoveAtOnce, Undo::Clear, Undo::RemoveReplacement}) {
    StackOptions o;
    o.duration = 0.1;
    Stack s(3, o);
    auto a =
        std::make_shared<LinearTask>("a", MatrixXd::Identity(3, 3).topRows(1), VectorXd::Ones(1));
    auto c = std::make_shared<LinearTask>("c", MatrixXd::Identity(3, 3).bottomRows(1),
                                          VectorXd::Ones(1));
    auto b = std::make_shared<Breakable>("b", MatrixXd::Identity(3, 3).middleRows(1, 1),
                                         VectorXd::Ones(1));
    b->broken = true;
    s.push(a, 0.0);
    s.push(c, 0.0);
    const VectorXd before = s.step(0.01);
    if (undo == Undo::RemoveReplacement) {
      s.replace("c", b);
    } else {
      s.push(b);
    }
    const double t = s.time();
    for (int k = 0; k < 3; ++k) EXPECT_THROW(s.step(0.01), InvalidInput);
    EXPECT_DOUBLE_EQ(s.time(), t);  // nothing changed
    EXPECT_TRUE(s.qdot().isApprox(before));
    switch (undo) {
      case Undo::Remove:
      case Undo::RemoveReplacement:
        s.remove("b");
        break;
      case Undo::RemoveAtOnce:
        s.remove("b", 0.0);
        break;
      case Undo::Clear:
        s.clear(0.0);
        break;
    }
    for (int k = 0; k < 30; ++k) EXPECT_TRUE(s.step(0.01).allFinite());
    EXPECT_FALSE(s.busy());
    std::vector<std::string> expected{"a", "c"};
    if (undo == Undo::Clear) expected.clear();
    if (undo == Undo::RemoveReplacement) expected = {"a"};  // c was replaced, then b removed
    EXPECT_EQ(s.order(), expected);
    if (undo == Undo::Remove || undo == Undo::RemoveAtOnce) {
      EXPECT_TRUE(s.qdot().isApprox(before));  // b never entered
    }
    for (const Event& e : s.events()) {
      EXPECT_FALSE(e.kind == EventKind::ActivationStarted && e.task == "b");
    }
  }
}
