// The allocation counter of the programs that replace malloc (the no-allocation and regression
// tests, no_alloc.hpp): every malloc and operator new of the process is counted, and under a
// NoAlloc guard the first one keeps its caller.
#include "no_alloc.hpp"

#include <cxxabi.h>
#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>
#include <new>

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
