// Once sizes are fixed, a solve and a Stack step (in and out of transitions) do not allocate:
// a count of every malloc and operator new of the process (no_alloc.cpp), around calls into
// the libraries as they are built (the Release libraries that the Python package links).
#include <gtest/gtest.h>

#include <cstdlib>

#include "smoothstack/solver.hpp"
#include "smoothstack/stack.hpp"

#include "no_alloc.hpp"

using namespace smoothstack;

// The guard itself must see allocations (a check that cannot fail proves nothing): a plain
// malloc, an operator new, and an Eigen allocation made inside the library.
TEST(NoAlloc, CounterSeesAnAllocationInsideTheLibrary) {
  long news = 0;
  {
    NoAlloc guard;
    HierarchicalSolver s(40);  // sizes its workspaces: Eigen allocations in the core
    news = guard.count();
  }
  EXPECT_GT(news, 0);
  EXPECT_NE(firstAllocationSite(), "no allocation recorded");
}

#if defined(__GLIBC__)
TEST(NoAlloc, CounterSeesMalloc) {
  const long before = g_news.load();
  void* volatile p = std::malloc(64);
  std::free(p);
  EXPECT_GE(g_news.load() - before, 1);
}
#endif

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
  EXPECT_EQ(news, 0) << firstAllocationSite();
  // Under bounds that hold, with active-set changes (warm start from a different box).
  const VectorXd lo = VectorXd::Constant(nv, -0.05), hi = VectorXd::Constant(nv, 0.05);
  const VectorXd wide = VectorXd::Constant(nv, 10.0), lo2 = 0.5 * lo;
  s.solve(levels, -wide, wide);
  s.solve(levels, lo, hi);
  Index changes = 0;
  {
    NoAlloc guard;
    for (int k = 0; k < 10; ++k) {
      s.solve(levels, k % 2 ? lo : lo2, hi);
      changes += s.activeSet().changes();
    }
    news = guard.count();
  }
  EXPECT_FALSE(s.saturation().empty());
  EXPECT_GT(changes, 0);
  EXPECT_EQ(news, 0) << firstAllocationSite();
}

// The fading null space's path (a damped level with weak directions: its eigendecomposition
// and explicit faded basis), unbounded and under a box that holds.
TEST(NoAlloc, HierarchicalSolveWithAFadingNullSpace) {
  const Index nv = 12;
  std::vector<MatrixXd> J;
  std::vector<VectorXd> r;
  for (int i = 0; i < 3; ++i) {
    J.push_back(MatrixXd::Random(3, nv));
    r.push_back(VectorXd::Random(3));
  }
  J[0].row(2) = J[0].row(1) + 1e-3 * J[0].row(0).reverse();  // a weak direction at delta 0.1
  std::vector<LevelRef> levels;
  for (int i = 0; i < 3; ++i) levels.push_back({J[i], r[i], -1.0});
  HierarchicalSolver s(nv, {1e-1, 1e-10, 1.0});
  const VectorXd lo = VectorXd::Constant(nv, -0.05), hi = VectorXd::Constant(nv, 0.05);
  const VectorXd lo2 = 0.5 * lo;
  s.solve(levels);
  s.solve(levels, lo, hi);
  s.solve(levels, lo2, hi);
  long news = 0;
  {
    NoAlloc guard;
    for (int k = 0; k < 10; ++k) {
      s.solve(levels);
      s.solve(levels, k % 2 ? lo : lo2, hi);
    }
    news = guard.count();
  }
  EXPECT_FALSE(s.saturation().empty());
  EXPECT_EQ(news, 0) << firstAllocationSite();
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
  EXPECT_EQ(steps(20), 0) << "steady state: " << firstAllocationSite();
  s.swap("t1", "t2");
  s.step(dt);  // starts the swap (logs an event: allowed to allocate)
  EXPECT_EQ(steps(10), 0) << "during an adjacent swap: " << firstAllocationSite();
  for (int k = 0; k < 30; ++k) s.step(dt);
  s.remove("t3");
  s.step(dt);
  EXPECT_EQ(steps(10), 0) << "during a deactivation: " << firstAllocationSite();
}

TEST(NoAlloc, StackStepWithAFadingNullSpace) {
  // null_space_fade on, levels with a weak direction each: a swap (a fork with the fade) and an
  // activation at the bottom (eq. 19, a fork too) under way, with and without bounds that
  // hold: no step allocates once they have begun.
  const Index nv = 12;
  for (const bool bounded : {false, true}) {
    StackOptions o;
    o.duration = 0.05;
    o.damping = 1e-1;
    o.null_space_fade = kSuggestedNullSpaceFade;
    Stack s(nv, o);
    std::vector<std::shared_ptr<LinearTask>> tasks;
    for (int i = 0; i < 4; ++i) {
      MatrixXd J = MatrixXd::Random(3, nv);
      J.row(2) = J.row(1) + 1e-3 * J.row(0).reverse();  // sigma^2 << K delta: a weak direction
      tasks.push_back(
          std::make_shared<LinearTask>("t" + std::to_string(i), J, VectorXd::Random(3) * 4.0));
      if (i < 3) s.push(tasks.back(), 0.0);
    }
    if (bounded) s.setBounds(VectorXd::Constant(nv, -0.3), VectorXd::Constant(nv, 0.3));
    const double dt = 0.002;
    for (int k = 0; k < 3; ++k) s.step(dt);
    if (bounded) ASSERT_FALSE(s.saturation().empty()) << "the bounds must hold";
    s.swap("t0", "t1");
    s.push(tasks[3]);
    s.step(dt);  // starts them (logs events, sizes the forks: allowed to allocate)
    s.step(dt);
    long news = 0;
    for (int k = 0; k < 10; ++k) {
      NoAlloc guard;
      s.step(dt);
      news += guard.count();
    }
    EXPECT_EQ(s.transitions().size(), 2U);
    EXPECT_EQ(news, 0) << (bounded ? "bounded: " : "unbounded: ") << firstAllocationSite();
  }
}

TEST(NoAlloc, BoundedStepWithConcurrentTransitions) {
  // Bounds that hold, and three transitions under way at once (activations above other
  // levels: forks, eight laws; swaps: blended where they rejoin, under the box): no step of
  // them allocates once they have begun.
  const Index nv = 20;
  StackOptions o;
  o.duration = 0.05;
  o.damping = 1e-3;
  Stack s(nv, o);
  std::vector<std::shared_ptr<LinearTask>> tasks;
  for (int i = 0; i < 7; ++i) {
    // 6 rows each on 20 variables: the tasks conflict, so no swap is skipped as compatible.
    tasks.push_back(std::make_shared<LinearTask>("t" + std::to_string(i), MatrixXd::Random(6, nv),
                                                 VectorXd::Random(6) * 4.0));
    if (i < 4) s.push(tasks.back(), 0.0);
  }
  s.setBounds(VectorXd::Constant(nv, -0.2), VectorXd::Constant(nv, 0.2));
  const double dt = 0.002;
  for (int k = 0; k < 3; ++k) s.step(dt);
  ASSERT_FALSE(s.saturation().empty()) << "the bounds must hold for this test to mean anything";
  s.insert(tasks[4], 0);
  s.insert(tasks[5], 2);
  s.insert(tasks[6], 4);
  s.step(dt);  // starts them (logs events, sizes the laws: allowed to allocate)
  s.step(dt);
  long news = 0;
  std::size_t most_laws = 0, most_transitions = 0;
  for (int k = 0; k < 15; ++k) {
    {
      NoAlloc guard;
      s.step(dt);
      news += guard.count();
    }
    most_laws = std::max(most_laws, s.blend().size());  // (blend() allocates its copy)
    most_transitions = std::max(most_transitions, s.transitions().size());
  }
  EXPECT_EQ(news, 0) << firstAllocationSite();
  EXPECT_FALSE(s.saturation().empty());
  EXPECT_EQ(most_transitions, 3U);
  EXPECT_GE(most_laws, 8U);
}
