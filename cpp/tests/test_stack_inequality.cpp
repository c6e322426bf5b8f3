// Tasks with inequality rows in the stack: scheduled like the others (eq. 18-19 blends of
// laws each solved under its own inequalities), the levels above a transition undisturbed,
// continuity that halves with the period, and bad rows refused with nothing changed.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>

#include "reference.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/solver.hpp"
#include "smoothstack/stack.hpp"

using namespace smoothstack;

namespace {

using tests::kInf;
constexpr Index kNv = 4;

using Tasks = std::map<std::string, std::shared_ptr<LinearTask>>;

// reach: x0 + x1 = 1; posture: x = 0 (the last level); floor: x1 >= 0.6 and x2 <= 0.2 (the
// first row binds against the posture: x = (0.4, 0.6, 0, 0) with it, (0.5, 0.5, 0, 0) without).
Tasks scene() {
  Tasks t;
  MatrixXd J = MatrixXd::Zero(1, kNv);
  J << 1, 1, 0, 0;
  t["reach"] = std::make_shared<LinearTask>("reach", J, VectorXd::Ones(1));
  t["posture"] =
      std::make_shared<LinearTask>("posture", MatrixXd::Identity(kNv, kNv), VectorXd::Zero(kNv));
  MatrixXd C = MatrixXd::Zero(2, kNv);
  C(0, 1) = 1.0;
  C(1, 2) = 1.0;
  const Eigen::Vector2d lower(0.6, -kInf), upper(kInf, 0.2);
  t["floor"] = std::make_shared<LinearTask>("floor", MatrixXd::Zero(0, kNv), VectorXd::Zero(0), C,
                                            lower, upper);
  return t;
}

StackOptions options(double duration, double damping = 1e-3) {
  StackOptions o;
  o.duration = duration;
  o.damping = damping;
  o.joint_limits = false;
  return o;
}

// The blend the stack reports, solved law by law by HierarchicalSolver and summed.
VectorXd fromBlend(const Stack& s, const Tasks& tasks) {
  VectorXd q = VectorXd::Zero(kNv);
  VectorXd lower, upper;
  const bool bounded = s.bounds(&lower, &upper);
  for (const BlendLaw& law : s.blend()) {
    std::vector<MatrixXd> A, C;
    std::vector<VectorXd> b, lo, hi;
    for (const BlendLevelInfo& lv : law.levels) {
      EXPECT_EQ(lv.tasks.size(), 1u);  // the blend method: no activation pairs
      const LinearTask& t = *tasks.at(lv.tasks[0]);
      A.push_back(lv.scales[0] * t.jacobian());
      b.push_back(lv.scales[0] * t.reference());
      C.push_back(t.inequalityRows() ? t.inequalityMatrix() : MatrixXd::Zero(0, kNv));
      lo.push_back(t.inequalityLower());
      hi.push_back(t.inequalityUpper());
    }
    std::vector<LevelRef> levels;
    std::vector<InequalityRef> rows;
    for (std::size_t k = 0; k < A.size(); ++k) {
      levels.push_back({A[k], b[k], law.levels[k].damping});
      rows.push_back({C[k], lo[k], hi[k]});
    }
    HierarchicalSolver solver(kNv);
    q += law.weight *
         (bounded ? solver.solve(levels, rows, lower, upper) : solver.solve(levels, rows));
  }
  return q;
}

// The largest per-step |delta qdot| over an insertion of floor at level 1 and its removal,
// checking at each step the blend's oracle and that reach (above) keeps its value.
double insertAndRemove(double dt, double duration) {
  Tasks t = scene();
  Stack s(kNv, options(duration));
  s.push(t["reach"], 0.0);
  s.push(t["posture"], 0.0);
  VectorXd last = s.step(dt);
  const double reached = last(0) + last(1);  // damped: a little short of 1
  double jump = 0.0;
  const auto run = [&](int steps) {
    for (int k = 0; k < steps; ++k) {
      const VectorXd q = s.step(dt);
      EXPECT_LT((q - fromBlend(s, t)).lpNorm<Eigen::Infinity>(), 1e-9) << "step " << k;
      EXPECT_NEAR(q(0) + q(1), reached, 1e-9) << "reach, above the transition, moved";
      jump = std::max(jump, (q - last).lpNorm<Eigen::Infinity>());
      last = q;
    }
  };
  s.insert(t["floor"], 1);
  const int steps = static_cast<int>(std::lround(0.5 / dt));
  run(steps);
  EXPECT_EQ(s.order(), (std::vector<std::string>{"reach", "floor", "posture"}));
  EXPECT_NEAR(last(1), 0.6, 1e-3);  // damped: 1e-3 of the way
  EXPECT_LE(last(2), 0.2 + 1e-9);
  s.remove("floor");
  run(steps);
  EXPECT_EQ(s.order(), (std::vector<std::string>{"reach", "posture"}));
  EXPECT_NEAR(last(1), 0.5, 1e-3);
  return jump;
}

}  // namespace

TEST(StackInequality, InsertionAndRemovalBlendTheLawsAndHalveWithThePeriod) {
  const double coarse = insertAndRemove(0.01, 0.2);
  const double fine = insertAndRemove(0.005, 0.2);
  EXPECT_GT(coarse, 0.0);
  EXPECT_LT(fine, 0.6 * coarse);
  // Classic scheduling jumps by the row's whole effect (0.1 rad/s) at any period.
  EXPECT_NEAR(insertAndRemove(0.005, 0.0), 0.1, 2e-3);
}

TEST(StackInequality, SwapWithAnInequalityTaskFollowsEq18) {
  Tasks t = scene();
  // floor's x1 >= 0.6 against reach x0 + x1 = 1 and a second reach x1 = 0.3 below: the two
  // orders differ, so the swap is not skipped.
  MatrixXd J = MatrixXd::Zero(1, kNv);
  J(0, 1) = 1.0;
  t["low"] = std::make_shared<LinearTask>("low", J, VectorXd::Constant(1, 0.3));
  Stack s(kNv, options(0.1));
  for (const char* n : {"reach", "floor", "low", "posture"}) s.push(t[n], 0.0);
  const VectorXd before = s.step(0.01);
  EXPECT_NEAR(before(1), 0.6, 1e-3);
  s.swap("floor", "low");
  bool blended = false;
  for (int k = 0; k < 20; ++k) {
    const VectorXd q = s.step(0.01);
    EXPECT_LT((q - fromBlend(s, t)).lpNorm<Eigen::Infinity>(), 1e-9);
    EXPECT_NEAR(q(0) + q(1), before(0) + before(1), 1e-9);
    blended = blended || s.blend().size() == 2;
  }
  EXPECT_TRUE(blended);
  EXPECT_EQ(s.order(), (std::vector<std::string>{"reach", "low", "floor", "posture"}));
  EXPECT_NEAR(s.qdot()(1), 0.3, 1e-3);
  // floor now below low: its violation is reported, the least it can get.
  const std::vector<ActiveEntry> active = s.active();
  const std::vector<LevelDiagnostics> d = s.diagnostics();
  for (std::size_t i = 0; i < active.size(); ++i) {
    if (active[i].name == "floor") EXPECT_NEAR(d[i].violation, 0.3, 1e-3);
    if (active[i].name == "reach") EXPECT_EQ(d[i].violation, 0.0);
  }
}

TEST(StackInequality, TheBoxStaysAboveTheInequalityLevels) {
  Tasks t = scene();
  Stack s(kNv, options(0.0));
  for (const char* n : {"reach", "floor", "posture"}) s.push(t[n], 0.0);
  s.setBounds(VectorXd::Constant(kNv, -0.55), VectorXd::Constant(kNv, 0.55));
  const VectorXd q = s.step(0.01);
  EXPECT_LE(q.cwiseAbs().maxCoeff(), 0.55 + 1e-12);
  EXPECT_NEAR(q(1), 0.55, 1e-9);  // floor wants 0.6: the box wins, the least violation
  EXPECT_LT((q - fromBlend(s, t)).lpNorm<Eigen::Infinity>(), 1e-9);
}

namespace {
// A task whose rows its user can break (as a bad sensor would).
class Breakable : public Task {
 public:
  Breakable() : Task("breakable", 0, kNv, 1), C_(MatrixXd::Ones(1, kNv)), lo_(1), hi_(1) {
    lo_ << -kInf;
    hi_ << 0.1;
  }
  const MatrixXd& jacobian() const override { return J_; }
  const VectorXd& reference() const override { return ref_; }
  const MatrixXd& inequalityMatrix() const override { return C_; }
  const VectorXd& inequalityLower() const override { return lo_; }
  const VectorXd& inequalityUpper() const override { return hi_; }
  MatrixXd J_ = MatrixXd::Zero(0, kNv);
  VectorXd ref_ = VectorXd::Zero(0);
  MatrixXd C_;
  VectorXd lo_, hi_;
};
}  // namespace

TEST(StackInequality, BadRowsAreRefusedBeforeAnythingChanges) {
  Tasks t = scene();
  const MatrixXd C = MatrixXd::Ones(1, kNv);
  const VectorXd J0 = VectorXd::Zero(0);
  const MatrixXd none = MatrixXd::Zero(0, kNv);
  const VectorXd one = VectorXd::Ones(1), two = VectorXd::Constant(1, 2.0);
  EXPECT_THROW(LinearTask("x", none, J0, C, two, one), InvalidInput);  // lower > upper
  EXPECT_THROW(LinearTask("x", none, J0, C, VectorXd::Constant(1, NAN), one), InvalidInput);
  EXPECT_THROW(LinearTask("x", none, J0, MatrixXd::Ones(1, kNv + 1), one, two), InvalidInput);
  EXPECT_THROW(LinearTask("x", none, J0, C, VectorXd::Ones(2), two), InvalidInput);
  EXPECT_THROW(LinearTask("x", none, J0, none, J0, J0), InvalidInput);  // no row at all
  LinearTask ok("ok", none, J0, C, one, two);
  EXPECT_THROW(ok.setInequalityBounds(two, one), InvalidInput);
  EXPECT_EQ(ok.inequalityLower()(0), 1.0);

  StackOptions activation = options(0.1);
  activation.method = Method::Activation;
  Stack a(kNv, activation);
  EXPECT_THROW(a.push(t["floor"]), InvalidInput);
  EXPECT_TRUE(a.order().empty());

  Stack s(kNv, options(0.0));
  auto b = std::make_shared<Breakable>();
  b->setDamping(0.0);  // undamped: it reaches its bound exactly
  s.push(t["reach"], 0.0);
  s.push(b, 0.0);
  s.push(t["posture"], 0.0);
  const VectorXd good = s.step(0.01);
  EXPECT_LE(good.sum(), 0.1 + 1e-6);
  b->hi_(0) = NAN;
  EXPECT_THROW(s.step(0.01), InvalidInput);
  b->hi_(0) = 0.1;
  b->lo_(0) = 0.5;  // lower > upper
  EXPECT_THROW(s.step(0.01), InvalidInput);
  b->lo_(0) = -kInf;
  b->C_.resize(2, kNv);  // the wrong number of rows
  b->C_.setOnes();
  EXPECT_THROW(s.step(0.01), InvalidInput);
  b->C_.resize(1, kNv);
  b->C_.setOnes();
  EXPECT_NEAR(s.time(), 0.01, 1e-15);
  EXPECT_TRUE(s.step(0.01).isApprox(good, 1e-12));
}
