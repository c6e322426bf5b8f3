// Micro-benchmarks of the smoothstack core, with the floor and the textbook baseline
// measured in the same process (every comparison is a ratio from one run).
//
//   smoothstack_bench_core [--quick] [--out PATH]       timings as JSON (stdout by default)
//   smoothstack_bench_core --callgrind CASE --iters N    runs one case N times with callgrind
//                                                         collection on around the loop only
//
// Timing: see bench_util.hpp (each call timed alone, the cases of a group interleaved).
#include <Eigen/Core>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_util.hpp"
#include "smoothstack/solver.hpp"
#include "smoothstack/stack.hpp"
#include "smoothstack/task.hpp"

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using smoothstack::LevelRef;
using namespace bench;

namespace {

// ------------------------------------------------------------------ problems

struct Problem {
  Index nv = 0;
  std::vector<MatrixXd> J;
  std::vector<VectorXd> ref;
  std::vector<LevelRef> levels;  // views on J and ref
  MatrixXd stacked;              // [J_0; J_1; ...]

  Index rows() const { return stacked.rows(); }
};

// Levels with the given rows; level `deficient` (if >= 0) has rank `deficient_rank`,
// like the head task of the paper (6 rows, 4 joints). Seeded: the same run every time.
Problem makeProblem(Index nv, const std::vector<Index>& rows, Index deficient = -1,
                    Index deficient_rank = 4, unsigned seed = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  auto randn = [&](Index r, Index c) {
    MatrixXd M(r, c);
    for (Index j = 0; j < c; ++j) {
      for (Index i = 0; i < r; ++i) M(i, j) = normal(rng);
    }
    return M;
  };
  Problem p;
  p.nv = nv;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Index m = rows[i];
    if (static_cast<Index>(i) == deficient && deficient_rank < m) {
      p.J.push_back(randn(m, deficient_rank) * randn(deficient_rank, nv));
    } else {
      p.J.push_back(randn(m, nv));
    }
    p.ref.push_back(randn(m, 1));
  }
  Index total = 0;
  for (const auto& J : p.J) total += J.rows();
  p.stacked.resize(total, nv);
  Index r = 0;
  for (const auto& J : p.J) {
    p.stacked.middleRows(r, J.rows()) = J;
    r += J.rows();
  }
  for (std::size_t i = 0; i < p.J.size(); ++i) p.levels.push_back({p.J[i], p.ref[i], -1.0});
  return p;
}

// Dense random levels of 6 rows with a rank-4 level 1, on nv columns (the scaling sweep).
Problem denseProblem(Index nv) { return makeProblem(nv, {6, 6, 6, 6}, 1, 4); }

// The paper's problem: TALOS (38 DOF), waist / head / right hand / left hand, 6 rows each,
// with TALOS's column structure so that the ranks and the conflicts are the paper's:
// columns 0-5 free flyer, 6-17 legs, 18-19 torso, 20-27 left arm + gripper, 28-35 right
// arm + gripper, 36-37 head. The waist moves with the free flyer only; the head depends on
// the torso and head joints only (a 6-row level of rank 4, infeasible); each hand on the
// free flyer, the torso and its arm.
Problem paperProblem() {
  const Index nv = 38;
  Problem p = makeProblem(nv, {6, 6, 6, 6}, -1, 0, 3);
  auto keep = [&](Index level, std::vector<std::pair<Index, Index>> ranges) {
    MatrixXd& J = p.J[level];
    for (Index c = 0; c < nv; ++c) {
      bool in = false;
      for (auto [a, b] : ranges) in = in || (c >= a && c < b);
      if (!in) J.col(c).setZero();
    }
  };
  keep(0, {{0, 6}});
  keep(1, {{18, 20}, {36, 38}});
  keep(2, {{0, 6}, {18, 20}, {28, 35}});
  keep(3, {{0, 6}, {18, 20}, {20, 27}});
  Index r = 0;
  for (const auto& J : p.J) {
    p.stacked.middleRows(r, J.rows()) = J;
    r += J.rows();
  }
  return p;
}

// ------------------------------------------------------------------ the textbook baseline

// The per-level SVD cascade with a null-space basis (as in sot-core): SVD of J K,
// qdot += K (J K)^+ (ref - J qdot), K <- K V_null. Allocates as it goes, like the original.
VectorXd svdCascade(const Problem& p, double rank_threshold = 1e-10) {
  VectorXd qdot = VectorXd::Zero(p.nv);
  MatrixXd K = MatrixXd::Identity(p.nv, p.nv);
  for (std::size_t i = 0; i < p.J.size() && K.cols() > 0; ++i) {
    const MatrixXd& J = p.J[i];
    const MatrixXd A = J * K;
    Eigen::JacobiSVD<MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeFullV);
    const VectorXd& s = svd.singularValues();
    const double tol = rank_threshold * J.norm();
    Index rank = 0;
    while (rank < s.size() && s(rank) > tol) ++rank;
    if (rank == 0) continue;
    const VectorXd b = p.ref[i] - J * qdot;
    const VectorXd c = svd.matrixU().leftCols(rank).transpose() * b;
    const VectorXd u = svd.matrixV().leftCols(rank) * c.cwiseQuotient(s.head(rank));
    qdot += K * u;
    K = K * svd.matrixV().rightCols(K.cols() - rank);
  }
  return qdot;
}

// ------------------------------------------------------------------ stacks

// A Stack of LinearTasks in one of the states of the paper's scenario.
enum class StackState { Steady, Swap, Activation };

struct StackBench {
  std::unique_ptr<smoothstack::Stack> stack;
  std::vector<std::shared_ptr<smoothstack::LinearTask>> tasks;
  double dt = 1e-3;

  void step() { stack->step(dt); }
};

StackBench makeStack(const Problem& p, StackState state, double damping = 0.0) {
  smoothstack::StackOptions opt;
  opt.damping = damping;
  // A swap of compatible tasks is finished at once; the blend is what is measured here.
  opt.skip_compatible = false;
  StackBench b;
  b.stack = std::make_unique<smoothstack::Stack>(p.nv, opt);
  const char* names[] = {"waist", "head", "right_hand", "left_hand", "t4", "t5", "t6", "t7"};
  for (std::size_t i = 0; i < p.J.size(); ++i) {
    b.tasks.push_back(std::make_shared<smoothstack::LinearTask>(
        i < 8 ? names[i] : "t" + std::to_string(i), p.J[i], p.ref[i]));
  }
  // A transition so long (1e6 s) that it stays under way for every measured step.
  constexpr double kForever = 1e6;
  const std::size_t n = b.tasks.size();
  const std::size_t instant = state == StackState::Activation ? n - 1 : n;
  for (std::size_t i = 0; i < instant; ++i) b.stack->push(b.tasks[i], 0.0);
  b.stack->step(b.dt);
  if (state == StackState::Swap) b.stack->swap("head", "right_hand", kForever);
  if (state == StackState::Activation) b.stack->push(b.tasks[n - 1], kForever);
  b.stack->step(b.dt);
  const std::size_t expected = state == StackState::Steady ? 0 : 1;
  if (b.stack->transitions().size() != expected) {
    for (const auto& e : b.stack->events())
      std::fprintf(stderr, "%g %s %s %s\n", e.time, smoothstack::toString(e.kind), e.task.c_str(),
                   e.other.c_str());
    throw std::runtime_error("stack benchmark: unexpected number of transitions");
  }
  return b;
}

// ------------------------------------------------------------------ the cases

// The paper-size cases, by name (also the names accepted by --callgrind).
std::vector<Case> paperCases(const Problem& p) {
  std::vector<Case> cases;
  auto qr = std::make_shared<Eigen::HouseholderQR<MatrixXd>>(p.rows(), p.nv);
  cases.push_back({"qr_floor",
                   [qr, &p] {
                     qr->compute(p.stacked);
                     g_sink = g_sink + qr->matrixQR()(0, 0);
                   },
                   {}});
  // The factorisation a minimum-norm solve of the stacked system needs: QR of J^T.
  auto qrt = std::make_shared<Eigen::HouseholderQR<MatrixXd>>(p.nv, p.rows());
  auto Jt = std::make_shared<MatrixXd>(p.stacked.transpose());
  cases.push_back({"qr_floor_transposed",
                   [qrt, Jt] {
                     qrt->compute(*Jt);
                     g_sink = g_sink + qrt->matrixQR()(0, 0);
                   },
                   {}});
  auto solver = std::make_shared<smoothstack::HierarchicalSolver>(p.nv);
  cases.push_back({"solver", [solver, &p] { sink(solver->solve(p.levels)); }, {}});
  auto damped = std::make_shared<smoothstack::HierarchicalSolver>(
      p.nv, smoothstack::SolverOptions{1e-2, 1e-10});
  cases.push_back({"solver_damped", [damped, &p] { sink(damped->solve(p.levels)); }, {}});
  cases.push_back({"svd_cascade", [&p] { sink(svdCascade(p)); }, {}});
  auto steady = std::make_shared<StackBench>(makeStack(p, StackState::Steady));
  cases.push_back({"stack_steady", [steady] { steady->step(); }, {}});
  auto swap = std::make_shared<StackBench>(makeStack(p, StackState::Swap));
  cases.push_back({"stack_swap", [swap] { swap->step(); }, {}});
  auto act = std::make_shared<StackBench>(makeStack(p, StackState::Activation));
  cases.push_back({"stack_activation", [act] { act->step(); }, {}});
  return cases;
}

int runCallgrind(const std::string& name, int iters) {
  const Problem p = paperProblem();
  auto cases = paperCases(p);
  for (auto& c : cases) {
    if (c.name != name) continue;
    collectInstructions(c.fn, iters);
    return 0;
  }
  std::fprintf(stderr, "unknown case '%s'\n", name.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string out_path;
  std::string callgrind_case;
  int iters = 1000;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      quick = true;
    } else if (a == "--out" && i + 1 < argc) {
      out_path = argv[++i];
    } else if (a == "--callgrind" && i + 1 < argc) {
      callgrind_case = argv[++i];
    } else if (a == "--iters" && i + 1 < argc) {
      iters = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: %s [--quick] [--out PATH] [--callgrind CASE --iters N]\n",
                   argv[0]);
      return 2;
    }
  }
  if (!callgrind_case.empty()) return runCallgrind(callgrind_case, iters);

  const Budget paper_budget = quick ? Budget{20, 2, 25} : Budget{2000, 20, 500};
  const double sweep_seconds = quick ? 0.002 : 0.15;
  const int sweep_lo = quick ? 5 : 200;
  const int sweep_hi = quick ? 20 : 3000;

  Json j;
  j.raw("{\"schema\": 1, \"quick\": ");
  j.raw(quick ? "true" : "false");
  writeBuildInfo(j);

  // 1-3. The paper's size: the core, the floor and the textbook baseline, interleaved.
  {
    const Problem p = paperProblem();
    auto cases = paperCases(p);
    runInterleaved(cases, paper_budget);
    smoothstack::HierarchicalSolver check(p.nv);
    check.solve(p.levels);
    std::string ranks;
    for (const auto& d : check.diagnostics())
      ranks += (ranks.empty() ? "" : ", ") + std::to_string(d.rank);
    j.raw(", \"paper\": {\"nv\": " + std::to_string(p.nv) +
          ", \"levels\": 4, \"rows\": 24, \"ranks\": [" + ranks + "], \"cases\": {");
    writeCases(j, cases, false);
    j.raw("}}");
  }

  // 4a. Scaling with the DOF: the paper's four 6-row levels (head rank 4) on nv columns.
  // Below nv = 22 the levels above use up every direction and the lowest levels get rank 0.
  {
    const std::vector<Index> dofs =
        quick ? std::vector<Index>{10, 38}
              : std::vector<Index>{10, 15, 20, 30, 38, 50, 75, 100, 150, 200};
    j.raw(", \"scaling_dof\": {\"levels\": 4, \"rows\": 6, \"points\": [");
    for (std::size_t k = 0; k < dofs.size(); ++k) {
      const Problem p = denseProblem(dofs[k]);
      smoothstack::HierarchicalSolver solver(p.nv);
      Eigen::HouseholderQR<MatrixXd> qr(p.rows(), p.nv);
      std::vector<Case> cases;
      cases.push_back({"solver", [&] { sink(solver.solve(p.levels)); }, {}});
      cases.push_back({"qr_floor", [&] { qr.compute(p.stacked); }, {}});
      cases.push_back({"svd_cascade", [&] { sink(svdCascade(p)); }, {}});
      // The SVD cascade is much slower at large nv: give it its own sample count.
      for (auto& c : cases) {
        const int n = samplesFor(c.fn, sweep_seconds, sweep_lo, sweep_hi);
        std::vector<Case> one{std::move(c)};
        runInterleaved(one, Budget{std::max(n / 10, 3), 1, n});
        c = std::move(one[0]);
      }
      if (k) j.raw(", ");
      j.raw("{\"nv\": " + std::to_string(p.nv));
      writeCases(j, cases, true);
      j.raw("}");
    }
    j.raw("]}");
  }

  // 4b. Scaling with the number of levels at a fixed DOF, rows per level drawn in 1..6 (the
  // same sequence for every count, so each problem extends the previous one). nv = 150 is
  // large enough that no level runs out of null space (at most 120 rows).
  {
    const Index nv = 150;
    std::mt19937_64 rng(7);
    std::uniform_int_distribution<int> rows_dist(1, 6);
    std::vector<Index> all_rows;
    for (int i = 0; i < 20; ++i) all_rows.push_back(rows_dist(rng));
    const std::vector<int> counts =
        quick ? std::vector<int>{1, 4}
              : std::vector<int>{1, 2, 3, 4, 5, 6, 8, 10, 12, 14, 16, 18, 20};
    j.raw(", \"scaling_levels\": {\"nv\": " + std::to_string(nv) + ", \"points\": [");
    for (std::size_t k = 0; k < counts.size(); ++k) {
      const std::vector<Index> rows(all_rows.begin(), all_rows.begin() + counts[k]);
      const Problem p = makeProblem(nv, rows, -1, 0, 11);
      smoothstack::HierarchicalSolver solver(nv);
      Eigen::HouseholderQR<MatrixXd> qr(p.rows(), nv);
      std::vector<Case> cases;
      cases.push_back({"solver", [&] { sink(solver.solve(p.levels)); }, {}});
      cases.push_back({"qr_floor", [&] { qr.compute(p.stacked); }, {}});
      const int n = samplesFor(cases[0].fn, sweep_seconds, sweep_lo, sweep_hi);
      runInterleaved(cases, Budget{std::max(n / 10, 3), 4, std::max(n / 4, 1)});
      if (k) j.raw(", ");
      j.raw("{\"levels\": " + std::to_string(counts[k]) +
            ", \"rows\": " + std::to_string(p.rows()));
      writeCases(j, cases, true);
      j.raw("}");
    }
    j.raw("]}");
  }
  j.raw("}\n");

  return writeOut(j, out_path);
}
