// Collision distances and rows in a control loop: after the first compute(), compute() and
// rows() of the same pairs should allocate nothing (TALOS's self-collision set and an
// obstacle). DISABLED: it fails today with ~900 allocations per compute(), from inside coal's
// distance call (--gtest_also_run_disabled_tests prints where the first comes from); enable it
// once the allocation is removed or worked around.
#include <gtest/gtest.h>

#include "no_alloc.hpp"
#include "robots.hpp"
#include "smoothstack/collision.hpp"

using namespace smoothstack;

TEST(NoAlloc, DISABLED_TalosCollisionComputeAndRows) {
  auto robot = test::talos();
  CollisionDescription d;
  d.urdf = test::robotsDir() + "/talos_data/robots/talos_reduced.urdf";
  d.srdf = test::robotsDir() + "/talos_data/srdf/talos.srdf";
  d.package_dirs = {test::robotsDir() + "/../.."};
  CollisionModel m(robot, d);
  m.addBox("table", Eigen::Vector3d(0.8, 1.2, 0.05),
           pinocchio::SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.6, 0.0, 0.8)));
  VectorXd q = robot->q0();
  robot->update(q);
  m.compute(0.1);
  m.rows(0.01, 0.1, 0.5);
  Index total_rows = 0;
  long news = 0;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const VectorXd qs = test::randomState(*robot, seed).q;
    robot->update(qs);
    pinocchio::SE3 M = m.obstaclePlacement("table");
    NoAlloc guard;
    M.translation().z() += 0.01;
    m.setObstaclePlacement("table", M);
    m.compute(0.1);
    total_rows += m.rows(0.01, 0.1, 0.5);
    news += guard.count();
  }
  EXPECT_GT(total_rows, 0);
  EXPECT_EQ(news, 0) << "operator new calls in compute()/rows(): " << firstAllocationSite();
}
