// CollisionModel: distances against finite differences, the broadphase against every pair's
// exact distance, the SRDF's disabled pairs, moving obstacles, the damper's bound, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "robots.hpp"
#include "smoothstack/collision.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/tasks/collision_task.hpp"

using namespace smoothstack;

namespace {

std::string packageDir() { return test::robotsDir() + "/../.."; }

CollisionDescription ur5Description(bool srdf) {
  CollisionDescription d;
  d.urdf = test::robotsDir() + "/ur_description/urdf/ur5_robot.urdf";
  if (srdf) d.srdf = test::robotsDir() + "/ur_description/srdf/ur5.srdf";
  d.package_dirs = {packageDir()};
  return d;
}

CollisionDescription talosDescription(bool srdf) {
  CollisionDescription d;
  d.urdf = test::robotsDir() + "/talos_data/robots/talos_reduced.urdf";
  if (srdf) d.srdf = test::robotsDir() + "/talos_data/srdf/talos.srdf";
  d.package_dirs = {packageDir()};
  return d;
}

std::string meshFile() {
  return test::robotsDir() + "/talos_data/meshes/torso/torso_2_collision.STL";
}

pinocchio::SE3 at(double x, double y, double z, double angle = 0.3) {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(angle, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  return pinocchio::SE3(R, Eigen::Vector3d(x, y, z));
}

// One obstacle of each shape around the UR5's workspace.
void addEveryShape(CollisionModel& m) {
  m.addSphere("sphere", 0.08, at(0.4, 0.2, 0.3));
  m.addBox("box", Eigen::Vector3d(0.2, 0.1, 0.3), at(-0.3, 0.3, 0.4));
  m.addCapsule("capsule", 0.05, 0.3, at(0.2, -0.4, 0.5));
  m.addCylinder("cylinder", 0.06, 0.25, at(-0.3, -0.3, 0.2));
  m.addHalfSpace("floor", Eigen::Vector3d(0, 0, 1), -0.2);
  m.addMesh("mesh", meshFile(), at(0.5, -0.1, 0.7), Eigen::Vector3d::Constant(0.5));
}

struct FdStats {
  int checked = 0;
  int kinks = 0;
  double worst = 0.0;
};

// The row c of every pair against central differences of the distance along a random v.
// Error budget (tol): the central difference's truncation, eps^2 |d'''| / 6 ~ 1e-9, plus the
// distance's precision divided by eps: coal's GJK stops at a relative 1e-6 on these
// polytopes, ~1e-7 m at these sizes -> ~1e-4 m/s at eps = 1e-3; tol = 2e-3 (1 + |cv|) leaves
// room. A pair whose one-sided differences disagree by more than the tolerance is at a kink
// of d (a witness point switching vertex or face, or parallel faces: not unique), where no
// row can match and the pair is skipped; the caller bounds how many are.
FdStats checkRowsAgainstFd(Robot& robot, CollisionModel& m, unsigned seed, double eps, double tol) {
  FdStats s;
  const test::State st = test::randomState(robot, seed);
  robot.update(st.q);
  const auto base = m.computeAll();
  m.compute(1e3);
  const Index n = m.rows(0.0, 1e3, 1.0);
  EXPECT_EQ(static_cast<std::size_t>(n), m.pairs().size());
  const Eigen::MatrixXd C = m.rowMatrix();
  std::map<std::size_t, Index> row_of;
  for (Index r = 0; r < n; ++r) row_of[m.rowPairs()[static_cast<std::size_t>(r)]] = r;
  robot.update(robot.integrate(st.q, st.v, eps));
  const auto plus = m.computeAll();
  robot.update(robot.integrate(st.q, st.v, -eps));
  const auto minus = m.computeAll();
  for (std::size_t i = 0; i < base.size(); ++i) {
    if (base[i].distance < 1e-3) continue;  // touching or penetrating: EPA's normal, skipped
    const double forward = (plus[i].distance - base[i].distance) / eps;
    const double backward = (base[i].distance - minus[i].distance) / eps;
    const double central = 0.5 * (forward + backward);
    const double cv = C.row(row_of.at(i)).dot(st.v);
    const double bound = tol * (1.0 + std::abs(cv));
    if (std::abs(forward - backward) > bound) {
      ++s.kinks;
      continue;
    }
    ++s.checked;
    s.worst = std::max(s.worst, std::abs(cv - central) / (1.0 + std::abs(cv)));
    EXPECT_NEAR(cv, central, bound) << m.firstName(i) << " / " << m.secondName(i) << " seed "
                                    << seed << " d = " << base[i].distance;
  }
  return s;
}

}  // namespace

TEST(Collision, Ur5RowsMatchFiniteDifferencesForEveryShape) {
  auto robot = test::ur5();
  CollisionModel m(robot, ur5Description(false));
  addEveryShape(m);
  FdStats total;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const FdStats s = checkRowsAgainstFd(*robot, m, seed, 1e-3, 2e-3);
    total.checked += s.checked;
    total.kinks += s.kinks;
    total.worst = std::max(total.worst, s.worst);
  }
  EXPECT_GT(total.checked, 20 * static_cast<int>(m.pairs().size()) * 8 / 10);
  EXPECT_LE(total.kinks * 10, total.checked) << "too many pairs at a kink";
  RecordProperty("worst_relative_error", std::to_string(total.worst));
}

TEST(Collision, TalosRowsMatchFiniteDifferences) {
  auto robot = test::talos();
  CollisionModel m(robot, talosDescription(true));
  m.addBox("table", Eigen::Vector3d(0.8, 1.2, 0.05), at(0.6, 0.0, 0.8, 0.0));
  m.addSphere("ball", 0.1, at(0.4, 0.3, 1.1));
  m.addHalfSpace("floor", Eigen::Vector3d(0, 0, 1), 0.0);
  FdStats total;
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const FdStats s = checkRowsAgainstFd(*robot, m, seed, 1e-3, 2e-3);
    total.checked += s.checked;
    total.kinks += s.kinks;
  }
  EXPECT_GT(total.checked, 3 * static_cast<int>(m.pairs().size()) * 8 / 10);
  EXPECT_LE(total.kinks * 10, total.checked);
}

TEST(Collision, BroadphaseKeepsEveryPairInReach) {
  auto robot = test::talos();
  CollisionModel m(robot, talosDescription(true));
  m.addBox("table", Eigen::Vector3d(0.8, 1.2, 0.05), at(0.6, 0.0, 0.8, 0.0));
  m.addHalfSpace("floor", Eigen::Vector3d(0, 0, 1), 0.0);
  std::size_t in_reach = 0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    for (double influence : {0.02, 0.1}) {
      robot->update(test::randomState(*robot, seed).q);
      const auto all = m.computeAll();
      std::map<std::size_t, double> expected;
      for (const auto& pd : all) {
        if (pd.distance < influence) expected[pd.pair] = pd.distance;
      }
      const auto& got = m.compute(influence);
      std::map<std::size_t, double> actual;
      for (const auto& pd : got) actual[pd.pair] = pd.distance;
      ASSERT_EQ(actual.size(), expected.size()) << "seed " << seed;
      for (const auto& [pair, d] : expected) {
        ASSERT_TRUE(actual.count(pair)) << m.firstName(pair) << " / " << m.secondName(pair);
        EXPECT_EQ(actual[pair], d);
      }
      in_reach += expected.size();
    }
  }
  EXPECT_GT(in_reach, 0u);                     // the comparison saw pairs in reach
  EXPECT_LT(in_reach, 20 * m.pairs().size());  // and the broadphase had pairs to prune
}

TEST(Collision, SrdfRemovesItsDisabledPairs) {
  auto robot = test::talos();
  CollisionModel with(robot, talosDescription(true));
  CollisionModel without(robot, talosDescription(false));
  EXPECT_LT(with.pairs().size(), without.pairs().size());
  std::ifstream in(test::robotsDir() + "/talos_data/srdf/talos.srdf");
  std::stringstream text;
  text << in.rdbuf();
  const std::string srdf = text.str();
  const std::regex disabled("<disable_collisions\\s+link1=\"([^\"]+)\"\\s+link2=\"([^\"]+)\"");
  std::set<std::pair<std::string, std::string>> off;
  for (auto it = std::sregex_iterator(srdf.begin(), srdf.end(), disabled);
       it != std::sregex_iterator(); ++it) {
    off.insert({(*it)[1], (*it)[2]});
    off.insert({(*it)[2], (*it)[1]});
  }
  ASSERT_GT(off.size(), 100u);
  std::size_t removed = 0;
  for (const auto& p : without.pairs()) {
    if (off.count({without.geometryLink(p.first), without.geometryLink(p.second)})) ++removed;
  }
  EXPECT_GT(removed, 0u);  // the SRDF disables pairs that exist without it
  for (const auto& p : with.pairs()) {
    EXPECT_FALSE(off.count({with.geometryLink(p.first), with.geometryLink(p.second)}))
        << with.geometryLink(p.first) << " / " << with.geometryLink(p.second);
  }
}

TEST(Collision, NoSrdfLeavesOutAdjacentLinks) {
  auto robot = test::ur5();
  CollisionModel m(robot, ur5Description(false));
  const auto& model = robot->model();
  ASSERT_GT(m.pairs().size(), 0u);
  for (const auto& p : m.pairs()) {
    const auto j1 = model.frames[model.getFrameId(m.geometryLink(p.first))].parentJoint;
    const auto j2 = model.frames[model.getFrameId(m.geometryLink(p.second))].parentJoint;
    EXPECT_NE(j1, j2);
    EXPECT_NE(model.parents[j1], j2);
    EXPECT_NE(model.parents[j2], j1);
  }
}

TEST(Collision, MovingAnObstacleMovesItsDistances) {
  auto robot = test::ur5();
  CollisionModel m(robot, ur5Description(false));
  m.addSphere("ball", 0.05, at(0.5, 0.1, 0.4), {"wrist_3_link"});
  robot->update(robot->q0());
  auto before = m.computeAll();
  const PairDistance ball = before.back();  // the obstacle's pairs come last
  ASSERT_EQ(m.secondName(ball.pair), "ball");
  ASSERT_GT(ball.distance, 0.0);
  // Moved away along the normal (from the link to the ball), the distance grows by the step.
  pinocchio::SE3 M = m.obstaclePlacement("ball");
  M.translation() += 0.02 * ball.normal;
  m.setObstaclePlacement("ball", M);
  const auto after = m.computeAll();
  EXPECT_NEAR(after.back().distance, ball.distance + 0.02, 1e-6);
  EXPECT_TRUE((after.back().p2 - ball.p2 - 0.02 * ball.normal).norm() < 1e-6);
  m.removeObstacle("ball");
  EXPECT_TRUE(m.obstacleNames().empty());
  for (const auto& p : m.pairs()) EXPECT_LT(p.second, m.robotGeometryCount());
}

// The row of the pair `pair` in the last rows(), or -1.
Index rowOf(const CollisionModel& m, std::size_t pair) {
  const auto& rp = m.rowPairs();
  const auto it = std::find(rp.begin(), rp.end(), pair);
  return it == rp.end() ? -1 : static_cast<Index>(it - rp.begin());
}

TEST(Collision, DamperBoundEndpointsAndContinuity) {
  auto robot = test::ur5();
  CollisionModel m(robot, ur5Description(false));
  m.addSphere("ball", 0.05, at(0.5, 0.1, 0.4), {"wrist_3_link"});
  robot->update(robot->q0());
  const PairDistance ball = m.computeAll().back();
  ASSERT_EQ(m.secondName(ball.pair), "ball");
  const double d = ball.distance;
  ASSERT_GT(d, 0.01);
  const double gain = 0.3;
  // d = safety: the bound is 0 (the pair may not approach).
  m.compute(d + 0.1);
  m.rows(d, d + 0.1, gain);
  ASSERT_GE(rowOf(m, ball.pair), 0);
  EXPECT_NEAR(m.rowLower()[rowOf(m, ball.pair)], 0.0, 1e-15);
  // d just under influence: the bound tends to -gain (the approach speed allowed there).
  m.compute(d + 1e-9);
  m.rows(0.0, d + 1e-9, gain);
  ASSERT_GE(rowOf(m, ball.pair), 0);
  EXPECT_NEAR(m.rowLower()[rowOf(m, ball.pair)], -gain, 1e-7);
  // d at influence: no row (it enters the problem at the bound -gain, continuously).
  m.compute(d);
  m.rows(0.0, d, gain);
  EXPECT_LT(rowOf(m, ball.pair), 0);
  // Below safety the bound is positive (push apart), and the bound is continuous in d: a
  // small move of the ball changes it by gain / (influence - safety) times the move.
  m.compute(0.5);
  m.rows(d + 0.01, 0.5, gain);
  ASSERT_GE(rowOf(m, ball.pair), 0);
  const double lower0 = m.rowLower()[rowOf(m, ball.pair)];
  EXPECT_GT(lower0, 0.0);
  pinocchio::SE3 M = m.obstaclePlacement("ball");
  M.translation() += 1e-5 * ball.normal;
  m.setObstaclePlacement("ball", M);
  m.compute(0.5);
  m.rows(d + 0.01, 0.5, gain);
  EXPECT_NEAR(m.rowLower()[rowOf(m, ball.pair)] - lower0, -gain * 1e-5 / (0.5 - d - 0.01), 1e-9);
}

TEST(Collision, AMovingObstacleShiftsItsRowsBoundByItsApproachSpeed) {
  // d' = n^T (v - J1 qdot) for an obstacle moving at v: the row c qdot >= bound - n^T v.
  auto robot = test::ur5();
  CollisionModel m(robot, ur5Description(false));
  m.addSphere("ball", 0.05, at(0.5, 0.1, 0.4), {"wrist_3_link"});
  robot->update(robot->q0());
  const PairDistance ball = m.computeAll().back();
  m.compute(ball.distance + 0.1);
  m.rows(0.0, ball.distance + 0.1, 0.3);
  const Index row = rowOf(m, ball.pair);
  ASSERT_GE(row, 0);
  EXPECT_EQ(m.rowObstacleSpeed()[row], 0.0);  // still
  const double still = m.rowLower()[row];
  const Eigen::Vector3d v(-0.2, 0.1, 0.05);
  m.setObstacleVelocity("ball", v);
  EXPECT_TRUE(m.obstacleVelocity("ball").isApprox(v));
  m.rows(0.0, ball.distance + 0.1, 0.3);
  EXPECT_NEAR(m.rowObstacleSpeed()[row], ball.normal.dot(v), 1e-15);
  EXPECT_EQ(m.rowLower()[row], still);  // the distance term is unchanged
  // The task subtracts it from its (entering) bound: towards the arm, the bound rises.
  auto shared = std::make_shared<CollisionModel>(robot, ur5Description(false));
  shared->addSphere("ball", 0.05, at(0.5, 0.1, 0.4), {"wrist_3_link"});
  CollisionTask task("avoid", robot, shared, 4, 0.0, ball.distance + 0.1, 0.3,
                     CollisionPairs::Obstacles);
  task.update(0.0);
  const double before = task.inequalityLower()(0);
  shared->setObstacleVelocity("ball", v);
  task.update(0.0);
  EXPECT_NEAR(task.inequalityLower()(0), before - ball.normal.dot(v), 1e-12);
  // Bad input: nothing changes.
  EXPECT_THROW(m.setObstacleVelocity("ball", Eigen::Vector3d(0.0, std::nan(""), 0.0)),
               InvalidInput);
  EXPECT_THROW(m.setObstacleVelocity("bal", v), UnknownName);
  EXPECT_TRUE(m.obstacleVelocity("ball").isApprox(v));
}

TEST(Collision, BadInputThrowsAndChangesNothing) {
  auto robot = test::ur5();
  CollisionModel m(robot, ur5Description(true));
  m.addSphere("ball", 0.05, at(0.5, 0.1, 0.4));
  const std::size_t pairs = m.pairs().size();
  const pinocchio::SE3 M = at(0.1, 0.2, 0.3);
  pinocchio::SE3 nan = M;
  nan.translation().x() = std::nan("");
  pinocchio::SE3 inf = M;
  inf.rotation()(0, 0) = INFINITY;
  EXPECT_THROW(m.addSphere("a", 0.1, M, {"wrist_3_lnk"}), UnknownName);
  EXPECT_THROW(m.addSphere("ball", 0.1, M), InvalidInput);
  EXPECT_THROW(m.addSphere("a", 0.0, M), InvalidInput);
  EXPECT_THROW(m.addSphere("a", -1.0, M), InvalidInput);
  EXPECT_THROW(m.addBox("a", Eigen::Vector3d(0.1, 0.0, 0.1), M), InvalidInput);
  EXPECT_THROW(m.addCapsule("a", 0.1, -0.2, M), InvalidInput);
  EXPECT_THROW(m.addCylinder("a", std::nan(""), 0.2, M), InvalidInput);
  EXPECT_THROW(m.addHalfSpace("a", Eigen::Vector3d::Zero(), 0.0), InvalidInput);
  EXPECT_THROW(m.addMesh("a", "/no/such/mesh.stl", M), InvalidInput);
  EXPECT_THROW(m.addMesh("a", meshFile(), M, Eigen::Vector3d(1, 0, 1)), InvalidInput);
  EXPECT_THROW(m.addSphere("a", 0.1, nan), InvalidInput);
  EXPECT_THROW(m.addSphere("a", 0.1, inf), InvalidInput);
  EXPECT_EQ(m.pairs().size(), pairs);
  EXPECT_EQ(m.obstacleNames(), std::vector<std::string>{"ball"});
  const pinocchio::SE3 ball = m.obstaclePlacement("ball");
  EXPECT_THROW(m.setObstaclePlacement("ball", nan), InvalidInput);
  EXPECT_THROW(m.setObstaclePlacement("bal", M), UnknownName);
  EXPECT_THROW(m.removeObstacle("bal"), UnknownName);
  EXPECT_TRUE(m.obstaclePlacement("ball").isApprox(ball));
  EXPECT_THROW(m.compute(0.1), NotUpdated);  // before the robot's first update
  robot->update(robot->q0());
  EXPECT_THROW(m.rows(0.01, 0.1, 1.0), NotUpdated);  // before a compute
  EXPECT_THROW(m.compute(0.0), InvalidInput);
  EXPECT_THROW(m.compute(std::nan("")), InvalidInput);
  const std::size_t reach = m.compute(0.1).size();
  EXPECT_THROW(m.rows(0.1, 0.1, 1.0), InvalidInput);   // influence <= safety
  EXPECT_THROW(m.rows(0.1, 0.05, 1.0), InvalidInput);  // influence < safety
  EXPECT_THROW(m.rows(0.01, 0.1, -1.0), InvalidInput);
  EXPECT_THROW(m.rows(0.01, INFINITY, 1.0), InvalidInput);
  EXPECT_THROW(m.rows(0.01, 0.2, 1.0), InvalidInput);  // beyond the computed influence
  EXPECT_EQ(m.distances().size(), reach);
  EXPECT_THROW(CollisionModel(robot, CollisionDescription{"/no/such.urdf", "", {}}), InvalidInput);
  CollisionDescription bad_srdf = ur5Description(false);
  bad_srdf.srdf = "/no/such.srdf";
  EXPECT_THROW(CollisionModel(robot, bad_srdf), InvalidInput);
}

// CollisionTask: the model's rows as its inequality rows, the free rows after them, the closest
// pairs kept when they overflow the capacity, bad settings refused.
TEST(CollisionTask, ItsRowsAreTheModelsClosestFirstWhenTheyOverflow) {
  auto robot = test::ur5();
  auto m = std::make_shared<CollisionModel>(robot, ur5Description(false));
  addEveryShape(*m);
  const double safety = 0.01, influence = 0.6, gain = 0.5;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    robot->update(test::randomState(*robot, seed).q);
    m->compute(influence);
    const Index n = m->rows(safety, influence, gain);
    ASSERT_GT(n, 2);
    const MatrixXd C = m->rowMatrix();
    const VectorXd lower = m->rowLower();
    const std::vector<std::size_t> pairs = m->rowPairs();
    for (Index capacity : {n + 3, n - 2}) {
      CollisionTask t("c", robot, m, capacity, safety, influence, gain);
      t.update(0.0);
      validateTaskInequalities(t);
      EXPECT_EQ(t.pairsInReach(), n);
      const Index used = std::min(n, capacity);
      ASSERT_EQ(static_cast<Index>(t.rowPairs().size()), used);
      // The rows kept: the closest pairs (no obstacle moves: the highest bounds), in pair order.
      std::map<std::size_t, double> distance;
      for (const PairDistance& d : m->distances()) distance[d.pair] = d.distance;
      std::vector<double> sorted;
      for (Index i = 0; i < n; ++i)
        sorted.push_back(distance.at(pairs[static_cast<std::size_t>(i)]));
      std::sort(sorted.begin(), sorted.end());
      for (Index k = 0; k < used; ++k) {
        const auto it = std::find(pairs.begin(), pairs.end(), t.rowPairs()[k]);
        ASSERT_NE(it, pairs.end());
        const Index i = it - pairs.begin();
        EXPECT_TRUE(t.inequalityMatrix().row(k).isApprox(C.row(i)));
        // The damper's bound -gain r made -gain r / (1 - r): the same at d_s, -inf at entry.
        const double r = -lower(i) / gain;
        EXPECT_NEAR(t.inequalityLower()(k), -gain * r / (1.0 - r), 1e-12 * (1.0 + 1.0 / (1.0 - r)));
        EXPECT_LE(t.inequalityLower()(k), lower(i) + 1e-15);
        EXPECT_LE(distance.at(t.rowPairs()[k]), sorted[static_cast<std::size_t>(used - 1)]);
        EXPECT_GE(lower(i), -gain * (sorted[static_cast<std::size_t>(used - 1)] - safety) /
                                    (influence - safety) -
                                1e-12);
        if (k > 0) EXPECT_LT(t.rowPairs()[k - 1], t.rowPairs()[k]);
      }
      for (Index k = used; k < capacity; ++k) {
        EXPECT_TRUE(t.inequalityMatrix().row(k).isZero());
        EXPECT_EQ(t.inequalityLower()(k), -INFINITY);
        EXPECT_EQ(t.inequalityUpper()(k), INFINITY);
      }
      double smallest = INFINITY;
      for (const PairDistance& d : m->distances()) smallest = std::min(smallest, d.distance);
      EXPECT_EQ(t.smallestDistance(), smallest);
    }
  }
  // The pairs taken: self pairs only, obstacle pairs only; together, all of them.
  for (unsigned seed = 1; seed <= 5; ++seed) {
    robot->update(test::randomState(*robot, seed).q);
    CollisionTask all("all", robot, m, 64, safety, influence, gain, CollisionPairs::All);
    CollisionTask self("self", robot, m, 64, safety, influence, gain, CollisionPairs::Self);
    CollisionTask world("world", robot, m, 64, safety, influence, gain, CollisionPairs::Obstacles);
    all.update(0.0);
    self.update(0.0);
    world.update(0.0);
    EXPECT_EQ(self.pairsInReach() + world.pairsInReach(), all.pairsInReach());
    EXPECT_GT(world.pairsInReach(), 0);
    for (std::size_t p : self.rowPairs()) EXPECT_LT(m->pairs()[p].second, m->robotGeometryCount());
    for (std::size_t p : world.rowPairs()) EXPECT_GE(m->pairs()[p].second, m->robotGeometryCount());
    EXPECT_EQ(std::min(self.smallestDistance(), world.smallestDistance()), all.smallestDistance());
  }
  EXPECT_EQ(collisionPairsFromString("obstacles"), CollisionPairs::Obstacles);
  EXPECT_THROW(collisionPairsFromString("world"), InvalidInput);
  auto other = test::ur5();
  EXPECT_THROW(CollisionTask("c", other, m, 4), InvalidInput);
  EXPECT_THROW(CollisionTask("c", robot, nullptr, 4), InvalidInput);
  EXPECT_THROW(CollisionTask("c", robot, m, 0), InvalidInput);
  EXPECT_THROW(CollisionTask("c", robot, m, 4, 0.1, 0.05), InvalidInput);
  EXPECT_THROW(CollisionTask("c", robot, m, 4, 0.01, 0.05, -1.0), InvalidInput);
  EXPECT_THROW(CollisionTask("c", robot, m, 4, std::nan(""), 0.05), InvalidInput);
  CollisionTask t("c", robot, m, 4);
  EXPECT_THROW(t.setSettings(0.0, 0.0, 1.0), InvalidInput);
  EXPECT_EQ(t.influence(), 0.05);
}
