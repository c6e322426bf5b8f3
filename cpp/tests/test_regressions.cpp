// Regressions found in review: each test names the bug it once demonstrated. Its own executable:
// it replaces malloc for the whole process to count Eigen's allocations too.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <memory>

#include "smoothstack/errors.hpp"
#include "smoothstack/solver.hpp"
#include "smoothstack/stack.hpp"

// ---- a process-wide malloc counter (Eigen allocates with std::malloc, not operator new) ------
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_mallocs{0};
}  // namespace
extern "C" void* malloc(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_mallocs;
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t a, std::size_t b) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_mallocs;
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_mallocs;
  return __libc_realloc(p, n);
}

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
  g_mallocs = 0;
  g_counting = true;
  s.step(0.01);  // 0 < alpha < 1, nothing structural
  s.step(0.01);
  g_counting = false;
  return g_mallocs.load();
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
