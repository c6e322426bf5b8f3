// The allocation guard of the no-allocation tests: Eigen's runtime malloc check plus a count of
// every operator new of the process (replaced in test_no_alloc.cpp).
#pragma once

#include <Eigen/Core>
#include <atomic>

extern std::atomic<long> g_news;

struct NoAlloc {
  long before;
  NoAlloc() : before(g_news.load()) { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoAlloc() { Eigen::internal::set_is_malloc_allowed(true); }
  NoAlloc(const NoAlloc&) = delete;
  NoAlloc& operator=(const NoAlloc&) = delete;
  long count() const { return g_news.load() - before; }
};
