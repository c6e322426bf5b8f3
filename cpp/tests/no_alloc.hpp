// The allocation guard of the no-allocation tests: a count of every malloc and operator new of
// the process (replaced in test_no_alloc.cpp), so that the shipped libraries are checked as
// they are built, Eigen's, Pinocchio's and the standard library's allocations alike.
#pragma once

#include <atomic>
#include <string>

extern std::atomic<long> g_news;
// Set while a guard is alive: the first allocation then records its caller.
extern std::atomic<bool> g_guarded;
extern std::atomic<void*> g_first_caller;

struct NoAlloc {
  long before;
  NoAlloc() : before(g_news.load()) {
    g_first_caller.store(nullptr);
    g_guarded.store(true);
  }
  ~NoAlloc() { g_guarded.store(false); }
  NoAlloc(const NoAlloc&) = delete;
  NoAlloc& operator=(const NoAlloc&) = delete;
  long count() const { return g_news.load() - before; }
};

// Where the first allocation under the last guard came from (the function that called malloc
// or operator new), for the failure messages.
std::string firstAllocationSite();
