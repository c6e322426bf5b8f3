// The scheduler under bounds on qdot: the blend of each step solved under the box
// (evaluate_bounded.cpp).
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "reference.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/stack.hpp"

using namespace smoothstack;

namespace {

using tests::kInf;

std::vector<std::shared_ptr<LinearTask>> randomTasks(std::mt19937& rng, Index nv, int count) {
  std::normal_distribution<double> g;
  std::uniform_int_distribution<int> rows(1, 3);
  std::vector<std::shared_ptr<LinearTask>> out;
  for (int i = 0; i < count; ++i) {
    const int m = rows(rng);
    MatrixXd J = MatrixXd::NullaryExpr(m, nv, [&] { return g(rng); });
    VectorXd ref = VectorXd::NullaryExpr(m, [&] { return g(rng); });
    out.push_back(std::make_shared<LinearTask>("t" + std::to_string(i), J, ref));
  }
  return out;
}

// A random schedule of operations on two stacks at once, stepped together: 4 s at a period of
// 0.01 s / sub, an operation every 0.07 s (the same schedule in time for every sub).
template <class Check>
void runSchedule(std::mt19937& rng, Stack& a, Stack& b, Index nv, Check&& check, int sub = 1) {
  auto tasks = randomTasks(rng, nv, 5);
  std::uniform_int_distribution<int> op(0, 9);
  const double dt = 0.01 / sub;
  for (int k = 0; k < 400 * sub; ++k) {
    if (k % (7 * sub) == 0) {
      const auto order = a.order();
      const int o = op(rng);
      try {
        if (o < 3 && order.size() < tasks.size()) {
          const auto present = a.taskNames();
          for (auto& t : tasks) {
            if (std::find(present.begin(), present.end(), t->name()) == present.end()) {
              const Index level = static_cast<Index>(rng() % (order.size() + 1));
              a.insert(t, level, 0.1);
              b.insert(t, level, 0.1);
              break;
            }
          }
        } else if (o < 5 && !order.empty()) {
          const auto& name = order[rng() % order.size()];
          a.remove(name, 0.1);
          b.remove(name, 0.1);
        } else if (o < 8 && order.size() >= 2) {
          const auto& x = order[rng() % order.size()];
          const auto& y = order[rng() % order.size()];
          if (x != y) {
            a.swap(x, y, 0.1);
            b.swap(x, y, 0.1);
          }
        } else if (!order.empty()) {
          const auto& name = order[rng() % order.size()];
          const Index level = static_cast<Index>(rng() % order.size());
          a.move(name, level, 0.1);
          b.move(name, level, 0.1);
        }
      } catch (const DuplicateTask&) {
      }
    }
    const VectorXd qa = a.step(dt);
    const VectorXd qb = b.step(dt);
    check(k, qa, qb);
  }
}

}  // namespace

TEST(StackBounds, WideBoundsGiveTheUnboundedLaw) {
  // The bounded walk forks where the unbounded one blends locally (eq. 19, a swap above an
  // undamped level): with bounds that never hold, both must agree, through every transition.
  for (const Method method : {Method::Blend, Method::Activation}) {
    for (const Strategy strategy : {Strategy::Sequential, Strategy::Direct}) {
      for (int seed = 0; seed < 6; ++seed) {
        std::mt19937 rng(100 + seed);
        const Index nv = 7;
        StackOptions o;
        o.method = method;
        o.strategy = strategy;
        o.damping = seed % 2 ? 1e-3 : 0.0;
        Stack free(nv, o), bounded(nv, o);
        bounded.setBounds(VectorXd::Constant(nv, -1e9), VectorXd::Constant(nv, kInf));
        runSchedule(rng, free, bounded, nv, [&](int k, const VectorXd& qf, const VectorXd& qb) {
          if ((qf - qb).lpNorm<Eigen::Infinity>() >= 1e-9 * (1.0 + qf.norm())) {
            std::string what;
            for (const auto& t : free.transitions()) {
              what += std::string(toString(t.kind)) + "(";
              for (const auto& n : t.tasks) what += n + " ";
              what += "a=" + std::to_string(t.alpha) + " lvl " + std::to_string(t.level) + ") ";
            }
            what += " | entries:";
            for (const auto& e : free.active()) what += " " + e.name + ":" + toString(e.state);
            what += " | bounded entries:";
            for (const auto& e : bounded.active()) what += " " + e.name + ":" + toString(e.state);
            FAIL() << "step " << k << " seed " << seed << " diff "
                   << (qf - qb).lpNorm<Eigen::Infinity>() << " " << what;
          }
        });
        EXPECT_EQ(free.order(), bounded.order());
        EXPECT_TRUE(bounded.saturation().empty());
        EXPECT_TRUE(bounded.bounds(nullptr, nullptr));
        EXPECT_FALSE(free.bounds(nullptr, nullptr));
      }
    }
  }
}

TEST(StackBounds, TightBoundsHoldAndTheLawStaysContinuous) {
  // Damped or not, every step inside the box, and the smooth law Lipschitz in time: its
  // largest per-step change halves when the period halves (a jump would not shrink), and it
  // stays below the classic law's jump across the box.
  for (int seed = 0; seed < 8; ++seed) {
    double largest[2] = {0.0, 0.0}, classic_largest = 0.0;
    for (int sub : {1, 2}) {
      std::mt19937 rng(200 + seed);
      const Index nv = 6;
      StackOptions o;
      o.damping = seed % 2 ? 1e-3 : 0.0;
      Stack bounded(nv, o), classic(nv, [&] {
        StackOptions c = o;
        c.mode = Mode::Classic;
        return c;
      }());
      const VectorXd lo = VectorXd::Constant(nv, -0.3), hi = VectorXd::Constant(nv, 0.4);
      bounded.setBounds(lo, hi);
      classic.setBounds(lo, hi);
      VectorXd prev, cprev;
      int saturated_steps = 0;
      double& big = largest[sub - 1];
      runSchedule(
          rng, bounded, classic, nv,
          [&](int k, const VectorXd& q, const VectorXd& qc) {
            ASSERT_TRUE(q.allFinite());
            ASSERT_TRUE((q.array() >= lo.array() - 1e-12).all()) << "step " << k;
            ASSERT_TRUE((q.array() <= hi.array() + 1e-12).all()) << "step " << k;
            ASSERT_TRUE((qc.array() >= lo.array() - 1e-12).all()) << "step " << k;
            ASSERT_TRUE((qc.array() <= hi.array() + 1e-12).all()) << "step " << k;
            saturated_steps += !bounded.saturation().empty();
            if (k > 0) {
              big = std::max(big, (q - prev).lpNorm<Eigen::Infinity>());
              if (sub == 1)
                classic_largest = std::max(classic_largest, (qc - cprev).lpNorm<Eigen::Infinity>());
            }
            prev = q;
            cprev = qc;
          },
          sub);
      EXPECT_GT(saturated_steps, 100 * sub);
    }
    EXPECT_LT(largest[1], 0.65 * largest[0]) << "seed " << seed;
    EXPECT_LT(largest[0], 0.7 * classic_largest) << "seed " << seed;
  }
}

TEST(StackBounds, SetBoundsIsValidatedAndAppliedAtTheNextStep) {
  Stack s(3);
  s.push(std::make_shared<LinearTask>("t", MatrixXd::Identity(3, 3), VectorXd::Constant(3, 2.0)),
         0.0);
  EXPECT_THROW(s.setBounds(VectorXd::Constant(2, -1.0), VectorXd::Constant(3, 1.0)), InvalidInput);
  EXPECT_THROW(s.setBounds(VectorXd::Constant(3, 1.0), VectorXd::Constant(3, -1.0)), InvalidInput);
  EXPECT_TRUE(s.step(0.01).isApprox(VectorXd::Constant(3, 2.0)));
  s.setBounds(VectorXd::Constant(3, -1.0), VectorXd::Constant(3, 1.0));
  EXPECT_TRUE(s.step(0.01).isApprox(VectorXd::Constant(3, 1.0)));
  const auto sat = s.saturation();
  ASSERT_EQ(sat.size(), 3u);
  for (const Saturation& x : sat) {
    EXPECT_EQ(x.side, BoundSide::Upper);
    EXPECT_EQ(x.level, 0);
    EXPECT_GT(x.multiplier, 0.0);
  }
  s.clearBounds();
  EXPECT_TRUE(s.step(0.01).isApprox(VectorXd::Constant(3, 2.0)));
  EXPECT_TRUE(s.saturation().empty());
}
