// Once sizes are fixed, a solve and a Stack step (in and out of transitions) do not allocate:
// a count of every malloc and operator new of the process, around calls into the libraries as
// they are built (the Release libraries that the Python package links).
#include <cxxabi.h>
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <new>

#include "smoothstack/solver.hpp"
#include "smoothstack/stack.hpp"

#include "no_alloc.hpp"

std::atomic<long> g_news{0};
std::atomic<bool> g_guarded{false};
std::atomic<void*> g_first_caller{nullptr};

namespace {
// Counts an allocation; under a guard, the first one keeps its caller.
inline void counted(void* caller) {
  ++g_news;
  void* none = nullptr;
  if (g_guarded.load(std::memory_order_relaxed))
    g_first_caller.compare_exchange_strong(none, caller);
}
}  // namespace

std::string firstAllocationSite() {
  void* at = g_first_caller.load();
  if (!at) return "no allocation recorded";
  Dl_info info{};
  char buf[64];
  std::snprintf(buf, sizeof buf, "%p", at);
  std::string out = std::string("first allocation called from ") + buf;
  if (dladdr(at, &info) && info.dli_sname) {
    int status = 0;
    char* name = abi::__cxa_demangle(info.dli_sname, nullptr, nullptr, &status);
    out += std::string(" in ") + (status == 0 && name ? name : info.dli_sname);
    std::free(name);
  }
  if (info.dli_fname) out += std::string(" (") + info.dli_fname + ")";
  return out;
}

#if defined(__GLIBC__)
// Every malloc of the process: Eigen's allocations in the libraries (compiled without its
// runtime guard) and in Pinocchio's precompiled algorithms, and the standard library's. glibc
// lets a program interpose malloc and forward to its __libc_ functions.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
void* malloc(std::size_t n) {
  counted(__builtin_return_address(0));
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  counted(__builtin_return_address(0));
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  counted(__builtin_return_address(0));
  return __libc_realloc(p, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  counted(__builtin_return_address(0));
  return __libc_memalign(alignment, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  counted(__builtin_return_address(0));
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  counted(__builtin_return_address(0));
  *out = __libc_memalign(alignment, n);
  return *out ? 0 : 12;  // ENOMEM
}
void free(void* p) { __libc_free(p); }
}
#endif

void* operator new(std::size_t n) {
  counted(__builtin_return_address(0));
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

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
  EXPECT_EQ(steps(20), 0) << "steady state" << ": " << firstAllocationSite();
  s.swap("t1", "t2");
  s.step(dt);  // starts the swap (logs an event: allowed to allocate)
  EXPECT_EQ(steps(10), 0) << "during an adjacent swap" << ": " << firstAllocationSite();
  for (int k = 0; k < 30; ++k) s.step(dt);
  s.remove("t3");
  s.step(dt);
  EXPECT_EQ(steps(10), 0) << "during a deactivation" << ": " << firstAllocationSite();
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
