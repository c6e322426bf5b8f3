// The stack under requests from other threads while it steps: the test that `make
// test-sanitize` runs under ThreadSanitizer (a program of its own, so that the TSan build
// compiles the core and this file only).
#include <gtest/gtest.h>

#include <atomic>
#include <random>
#include <thread>
#include <vector>

#include "smoothstack/errors.hpp"
#include "smoothstack/stack.hpp"
#include "smoothstack/task.hpp"

using namespace smoothstack;

TEST(Stack, RequestsFromOtherThreadsWhileStepping) {
  Stack s(6);
  std::atomic<bool> stop{false};
  std::atomic<int> accepted{0};
  std::atomic<int> done{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 3; ++t) {
    threads.emplace_back([&, t] {
      std::mt19937 gen(t);
      for (int i = 0; i < 2000 && !stop; ++i) {
        const std::string name = "t" + std::to_string(gen() % 5);
        try {
          switch (gen() % 4) {
            case 0:
              s.push(
                  std::make_shared<LinearTask>(name, MatrixXd::Random(2, 6), VectorXd::Random(2)));
              break;
            case 1:
              s.remove(name);
              break;
            case 2:
              s.swap(name, "t" + std::to_string(gen() % 5));
              break;
            default:
              s.move(name, 0);
          }
          ++accepted;
        } catch (const InvalidInput&) {
          // unknown / duplicate names are expected here
        }
      }
      ++done;
    });
  }
  // Step for as long as the requesters run (each makes a bounded number of requests).
  long steps = 0;
  while (done.load() < 3 && steps < 50'000'000) {
    const VectorXd q = s.step(0.001);
    ASSERT_TRUE(q.allFinite());
    ++steps;
  }
  stop = true;
  for (auto& th : threads) th.join();
  s.clear(0.01);
  for (int k = 0; k < 2000 && s.busy(); ++k) s.step(0.01);
  EXPECT_FALSE(s.busy());
  EXPECT_TRUE(s.step(0.01).isZero());
  EXPECT_GT(accepted.load(), 0);
}
