// Collision distances on TALOS's full self-collision set (the SRDF's pairs): compute() (the
// broadphase, then coal's exact distance on convex hulls) + rows(), at q0 and in a bent posture;
// also every pair exact without the broadphase, and Pinocchio's computeDistances on the raw
// meshes (what the hulls replace).
//
//   smoothstack_bench_collision --robots DIR [--quick] [--out PATH]
//
// DIR is example-robot-data's robots/ folder. Prints a table; --out writes JSON.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <pinocchio/algorithm/geometry.hpp>
#include <pinocchio/collision/distance.hpp>
#include <pinocchio/parsers/srdf.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include "bench_util.hpp"
#include "smoothstack/collision.hpp"

using namespace smoothstack;

namespace {

// Knees and hips bent, torso pitched, elbows folded: links close to each other.
Eigen::VectorXd bentPosture(const Robot& robot) {
  Eigen::VectorXd q = robot.q0();
  auto set = [&](const char* joint, double value) {
    q[robot.model().joints[robot.jointId(joint)].idx_q()] = value;
  };
  for (const char* side : {"left", "right"}) {
    const std::string s = side;
    set(("leg_" + s + "_3_joint").c_str(), -1.0);
    set(("leg_" + s + "_4_joint").c_str(), 2.0);
    set(("leg_" + s + "_5_joint").c_str(), -1.0);
    set(("arm_" + s + "_4_joint").c_str(), -2.0);
  }
  set("torso_2_joint", 0.6);
  set("arm_left_1_joint", 0.6);
  set("arm_right_1_joint", -0.6);
  return q;
}

}  // namespace

int main(int argc, char** argv) {
  std::string robots, out_path;
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--robots" && i + 1 < argc) {
      robots = argv[++i];
    } else if (a == "--out" && i + 1 < argc) {
      out_path = argv[++i];
    } else if (a == "--quick") {
      quick = true;
    } else {
      std::fprintf(stderr, "usage: %s --robots DIR [--quick] [--out PATH]\n", argv[0]);
      return 2;
    }
  }
  if (robots.empty()) {
    std::fprintf(stderr, "%s: --robots is required\n", argv[0]);
    return 2;
  }
  RobotDescription rd;
  rd.urdf = robots + "/talos_data/robots/talos_reduced.urdf";
  rd.srdf = robots + "/talos_data/srdf/talos.srdf";
  rd.free_flyer = true;
  auto robot = std::make_shared<Robot>(rd);
  CollisionDescription cd;
  cd.urdf = rd.urdf;
  cd.srdf = rd.srdf;
  cd.package_dirs = {robots + "/../.."};
  CollisionModel collision(robot, cd);
  const double safety = 0.01, influence = 0.05, gain = 0.5;

  const Eigen::VectorXd q0 = robot->q0();
  const Eigen::VectorXd bent = bentPosture(*robot);
  std::printf("TALOS: %zu geometries, %zu pairs (SRDF), nv %ld\n", collision.robotGeometryCount(),
              collision.pairs().size(), static_cast<long>(robot->nv()));
  for (const auto* q : {&q0, &bent}) {
    robot->update(*q);
    const auto& reach = collision.compute(influence);
    std::printf("  %s: %zu pairs within %.2f m, %ld rows\n", q == &q0 ? "q0" : "bent", reach.size(),
                influence, static_cast<long>(collision.rows(safety, influence, gain)));
  }

  std::vector<bench::Case> cases;
  cases.push_back({"compute_rows_q0",
                   [&] {
                     robot->update(q0);
                     collision.compute(influence);
                     collision.rows(safety, influence, gain);
                   },
                   {}});
  cases.push_back({"compute_rows_bent",
                   [&] {
                     robot->update(bent);
                     collision.compute(influence);
                     collision.rows(safety, influence, gain);
                   },
                   {}});
  cases.push_back({"all_pairs_exact_q0",
                   [&] {
                     robot->update(q0);
                     collision.computeAll();
                   },
                   {}});
  // update() skips a bit-identical q, so a case's calls after its first pay compute() and
  // rows() alone (the robot's kinematics are the control step's, not the collisions').
  const bench::Budget budget = quick ? bench::Budget{5, 5, 20} : bench::Budget{20, 20, 50};
  bench::runInterleaved(cases, budget);

  // Pinocchio's computeDistances on the raw meshes, same pairs, a few calls (it is slow).
  pinocchio::GeometryModel geom;
  pinocchio::urdf::buildGeom(robot->model(), rd.urdf, pinocchio::COLLISION, geom, cd.package_dirs);
  geom.addAllCollisionPairs();
  pinocchio::srdf::removeCollisionPairs(robot->model(), geom, rd.srdf);
  pinocchio::GeometryData gdata(geom);
  pinocchio::Data data(robot->model());
  bench::Case meshes{"pinocchio_meshes_q0",
                     [&] { pinocchio::computeDistances(robot->model(), data, geom, gdata, q0); },
                     {}};
  for (int i = 0; i < (quick ? 2 : 5); ++i) {
    const auto t0 = bench::Clock::now();
    meshes.fn();
    meshes.samples.push_back(
        std::chrono::duration<double, std::micro>(bench::Clock::now() - t0).count());
  }
  cases.push_back(meshes);

  std::printf("%-22s %10s %10s %10s  (us)\n", "case", "median", "p99", "worst");
  std::string json =
      "{\n  \"pairs\": " + std::to_string(collision.pairs().size()) + ",\n  \"cases\": {";
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto& c = cases[i];
    const bench::Stats s = bench::stats(c.samples);
    const double worst = *std::max_element(c.samples.begin(), c.samples.end());
    std::printf("%-22s %10.1f %10.1f %10.1f\n", c.name.c_str(), s.median, s.p99, worst);
    char line[256];
    std::snprintf(line, sizeof line,
                  "%s\n    \"%s\": {\"median_us\": %.2f, \"p99_us\": %.2f, "
                  "\"worst_us\": %.2f, \"n\": %zu}",
                  i ? "," : "", c.name.c_str(), s.median, s.p99, worst, s.n);
    json += line;
  }
  json += "\n  }\n}\n";
  if (!out_path.empty()) {
    std::FILE* f = std::fopen(out_path.c_str(), "w");
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", out_path.c_str());
      return 1;
    }
    std::fputs(json.c_str(), f);
    std::fclose(f);
  }
  return 0;
}
