// Once sizes are fixed, a solve and a Stack step (in and out of transitions) do not allocate:
// Eigen's runtime guard (this target compiles the core with EIGEN_RUNTIME_NO_MALLOC) and a
// count of every operator new of the process.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "smoothstack/solver.hpp"
#include "smoothstack/stack.hpp"

namespace {
std::atomic<long> g_news{0};
}

void* operator new(std::size_t n) {
  ++g_news;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace smoothstack;

namespace {
struct NoAlloc {
  long before;
  NoAlloc() : before(g_news.load()) { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoAlloc() { Eigen::internal::set_is_malloc_allowed(true); }
  long count() const { return g_news.load() - before; }
};
}  // namespace

// The guard itself must be live in this build (a check that cannot fail proves nothing).
TEST(NoAllocDeathTest, GuardCatchesAnEigenAllocation) {
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        VectorXd v(1000);
        v.setZero();
      },
      "");
}

TEST(NoAlloc, CounterSeesOperatorNew) {
  const long before = g_news.load();
  auto* p = new std::vector<int>(10);
  delete p;
  EXPECT_GE(g_news.load() - before, 2);
}

TEST(NoAlloc, HierarchicalSolve) {
  const Index nv = 38;
  std::vector<MatrixXd> J;
  std::vector<VectorXd> r;
  for (int i = 0; i < 4; ++i) {
    J.push_back(MatrixXd::Random(6, nv));
    r.push_back(VectorXd::Random(6));
  }
  J[1].row(5) = J[1].row(4);  // a rank-deficient level
  std::vector<LevelRef> levels;
  for (int i = 0; i < 4; ++i) levels.push_back({J[i], r[i], i == 2 ? 1e-3 : -1.0});
  HierarchicalSolver s(nv);
  s.solve(levels);  // sizes the workspaces
  long news = 0;
  {
    NoAlloc guard;
    for (int k = 0; k < 10; ++k) s.solve(levels);
    news = guard.count();
  }
  EXPECT_EQ(news, 0);
}

TEST(NoAlloc, StackStepInAndOutOfTransitions) {
  const Index nv = 38;
  StackOptions o;
  o.duration = 0.05;
  o.damping = 1e-4;
  Stack s(nv, o);
  std::vector<std::shared_ptr<LinearTask>> tasks;
  for (int i = 0; i < 4; ++i) {
    tasks.push_back(std::make_shared<LinearTask>("t" + std::to_string(i), MatrixXd::Random(6, nv),
                                                 VectorXd::Random(6)));
    s.push(tasks.back(), 0.0);
  }
  const double dt = 0.002;
  s.step(dt);
  s.step(dt);
  auto steps = [&](int n) {
    NoAlloc guard;
    for (int k = 0; k < n; ++k) s.step(dt);
    return guard.count();
  };
  EXPECT_EQ(steps(20), 0) << "steady state";
  s.swap("t1", "t2");
  s.step(dt);  // starts the swap (logs an event: allowed to allocate)
  EXPECT_EQ(steps(10), 0) << "during an adjacent swap";
  for (int k = 0; k < 30; ++k) s.step(dt);
  s.remove("t3");
  s.step(dt);
  EXPECT_EQ(steps(10), 0) << "during a deactivation";
}
