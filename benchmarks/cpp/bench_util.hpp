// Timing and JSON helpers shared by the C++ benchmarks (std::chrono, no framework).
//
// Timing: each call is timed alone with steady_clock (its overhead, ~20 ns, is < 2% of the
// smallest case). The cases of a group run interleaved in rounds (A B C ... A B C ...), so
// that the noise of a shared machine hits every case alike and their ratios stay stable.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#ifdef SMOOTHSTACK_HAVE_CALLGRIND
#include <valgrind/callgrind.h>
#endif

namespace bench {

using Clock = std::chrono::steady_clock;

struct Stats {
  std::size_t n = 0;
  double median = 0, p99 = 0, mean = 0, min = 0;  // microseconds
};

inline Stats stats(std::vector<double> s) {
  Stats out;
  out.n = s.size();
  if (s.empty()) return out;
  std::sort(s.begin(), s.end());
  auto q = [&](double f) { return s[static_cast<std::size_t>(f * (s.size() - 1) + 0.5)]; };
  out.median = q(0.5);
  out.p99 = q(0.99);
  out.min = s.front();
  double sum = 0;
  for (double v : s) sum += v;
  out.mean = sum / s.size();
  return out;
}

struct Case {
  std::string name;
  std::function<void()> fn;
  std::vector<double> samples;  // microseconds
};

/// Runs `fn` `iters` times inside callgrind's collection (valgrind --tool=callgrind
/// --collect-atstart=no), after 100 warm-up calls outside it; `before` runs untimed first.
inline void collectInstructions(const std::function<void()>& fn, int iters,
                                const std::function<void()>& before = {}) {
  for (int i = 0; i < 100; ++i) fn();
  if (before) before();
#ifdef SMOOTHSTACK_HAVE_CALLGRIND
  CALLGRIND_TOGGLE_COLLECT;
#endif
  for (int i = 0; i < iters; ++i) fn();
#ifdef SMOOTHSTACK_HAVE_CALLGRIND
  CALLGRIND_TOGGLE_COLLECT;
#endif
}

struct Budget {
  int warmup;
  int rounds;
  int chunk;
};

/// Warm-up, then `rounds` rounds of `chunk` timed calls per case, interleaved;
/// `before_round` (if set) runs untimed at the start of every round.
inline void runInterleaved(std::vector<Case>& cases, const Budget& b,
                           const std::function<void()>& before_round = {}) {
  for (auto& c : cases) {
    for (int i = 0; i < b.warmup; ++i) c.fn();
    c.samples.reserve(c.samples.size() + static_cast<std::size_t>(b.rounds) * b.chunk);
  }
  for (int r = 0; r < b.rounds; ++r) {
    if (before_round) before_round();
    for (auto& c : cases) {
      for (int i = 0; i < b.chunk; ++i) {
        const auto t0 = Clock::now();
        c.fn();
        const auto t1 = Clock::now();
        c.samples.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      }
    }
  }
}

/// Samples so that one case of a sweep takes about `seconds` (between lo and hi calls).
inline int samplesFor(const std::function<void()>& fn, double seconds, int lo, int hi) {
  for (int i = 0; i < 3; ++i) fn();
  const auto t0 = Clock::now();
  fn();
  const double t = std::chrono::duration<double>(Clock::now() - t0).count();
  return std::clamp(static_cast<int>(seconds / std::max(t, 1e-9)), lo, hi);
}

/// Keeps a result alive so that the optimiser cannot drop the call.
inline volatile double g_sink = 0.0;
inline void sink(double v) { g_sink = g_sink + v; }
inline void sink(const Eigen::VectorXd& v) { sink(v(0)); }

struct Json {
  std::string s;
  void raw(const std::string& t) { s += t; }
  void str(const std::string& t) { s += '"' + t + '"'; }
  void num(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    s += buf;
  }
};

inline void writeStats(Json& j, const Stats& st) {
  j.raw("{\"n\": " + std::to_string(st.n) + ", \"median_us\": ");
  j.num(st.median);
  j.raw(", \"p99_us\": ");
  j.num(st.p99);
  j.raw(", \"mean_us\": ");
  j.num(st.mean);
  j.raw(", \"min_us\": ");
  j.num(st.min);
  j.raw("}");
}

/// `"name": {stats}` for each case, comma-separated (a leading comma if `leading`).
inline void writeCases(Json& j, const std::vector<Case>& cases, bool leading) {
  for (std::size_t i = 0; i < cases.size(); ++i) {
    if (leading || i) j.raw(", ");
    j.str(cases[i].name);
    j.raw(": ");
    writeStats(j, stats(cases[i].samples));
  }
}

/// The compiler, Eigen and SIMD level, as JSON members (each with a leading comma).
inline void writeBuildInfo(Json& j) {
  j.raw(", \"eigen\": ");
  j.str(std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
        std::to_string(EIGEN_MINOR_VERSION));
#ifdef __VERSION__
  j.raw(", \"compiler\": ");
  j.str(__VERSION__);
#endif
#ifdef __AVX2__
  j.raw(", \"simd\": \"avx2\"");
#elif defined(__SSE2__)
  j.raw(", \"simd\": \"sse2\"");
#endif
}

/// Writes the JSON to path (stdout if empty); 0 on success.
inline int writeOut(const Json& j, const std::string& path) {
  if (path.empty()) {
    std::fputs(j.s.c_str(), stdout);
    return 0;
  }
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "cannot write %s\n", path.c_str());
    return 1;
  }
  std::fputs(j.s.c_str(), f);
  std::fclose(f);
  return 0;
}

}  // namespace bench
