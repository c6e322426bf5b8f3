#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <string>

#include "bindings.hpp"
#include "smoothstack/baselines.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/solver.hpp"

using namespace nb::literals;
using smoothstack::Index;
using smoothstack::LevelRef;
using smoothstack::MatrixXd;
using smoothstack::VectorXd;

namespace {
std::vector<LevelRef> makeLevels(const std::vector<MatrixXd>& Js, const std::vector<VectorXd>& refs,
                                 const std::vector<double>& dampings) {
  if (Js.size() != refs.size()) throw smoothstack::InvalidInput("as many J as refs are needed");
  std::vector<LevelRef> levels;
  levels.reserve(Js.size());
  for (std::size_t i = 0; i < Js.size(); ++i) {
    const double d = i < dampings.size() ? dampings[i] : -1.0;
    levels.push_back({Js[i], refs[i], d});
  }
  return levels;
}
}  // namespace

void init_solver(nb::module_& m) {
  using smoothstack::HierarchicalSolver;
  using smoothstack::LevelDiagnostics;

  m.attr("MAX_VARIABLES") = smoothstack::kMaxVariables;
  m.attr("MAX_TASK_ROWS") = smoothstack::kMaxTaskRows;

  nb::class_<LevelDiagnostics>(m, "LevelDiagnostics", "Per-level result of a solve.")
      .def_ro("rank", &LevelDiagnostics::rank, "Rank of the projected Jacobian J_i P_{i-1}.")
      .def_ro("residual", &LevelDiagnostics::residual,
              "||J_i qdot - ref_i|| for the final qdot (the level's units per s).")
      .def_ro("nullspace_dim", &LevelDiagnostics::nullspace_dim,
              "Dimension of the null space left after the level.")
      .def(
          "__repr__",
          [](const LevelDiagnostics& d) {
            return "LevelDiagnostics(rank=" + std::to_string(d.rank) +
                   ", residual=" + std::to_string(d.residual) +
                   ", nullspace_dim=" + std::to_string(d.nullspace_dim) + ")";
          },
          "LevelDiagnostics(rank=..., residual=..., nullspace_dim=...).");

  using smoothstack::SolverOptions;
  const SolverOptions defaults;
  nb::class_<SolverOptions>(m, "SolverOptions",
                            "The settings of a HierarchicalSolver and their defaults (the one "
                            "definition: Python's HierarchicalSolver and solve read them here).")
      .def(nb::init<>(), "The default settings.")
      .def_ro("damping", &SolverOptions::damping,
              "delta of eq. 7 for every level without its own [units of J^2].")
      .def_ro("rank_threshold", &SolverOptions::rank_threshold,
              "Singular values below rank_threshold * ||J_i||_F count as zero (relative, "
              "no unit).");

  nb::class_<HierarchicalSolver>(m, "HierarchicalSolver",
                                 "The strict hierarchy solved by successive null-space "
                                 "projections (eq. 4-8), damped or not; reusable buffers.")
      .def(
          "__init__",
          [](HierarchicalSolver* self, Index nv, double damping, double rank_threshold) {
            new (self) HierarchicalSolver(nv, {damping, rank_threshold});
          },
          "nv"_a, "damping"_a = defaults.damping, "rank_threshold"_a = defaults.rank_threshold,
          "A solver for nv variables: damping delta >= 0 of eq. 7-8 for levels without their "
          "own; singular values below rank_threshold * ||J_i||_F count as zero.\n\n"
          "Raises:\n    InvalidInputError: a bad nv, damping or threshold.")
      .def("set_weight", &HierarchicalSolver::setWeight, "W"_a,
           "Sets a positive definite weight W (nv, nv) of the variables' metric.\n\n"
           "Raises:\n    InvalidInputError: a bad shape, or W not symmetric positive definite.")
      .def("clear_weight", &HierarchicalSolver::clearWeight, "Back to the Euclidean metric.")
      .def_prop_ro("nv", &HierarchicalSolver::nv, "Number of variables.")
      .def(
          "solve",
          [](HierarchicalSolver& s, const std::vector<MatrixXd>& Js,
             const std::vector<VectorXd>& refs, const std::vector<double>& dampings) {
            return VectorXd(s.solve(makeLevels(Js, refs, dampings)));
          },
          "Js"_a, "refs"_a, "dampings"_a = std::vector<double>{},
          "qdot (nv,) of the strict hierarchy Js[0] qdot = refs[0] > Js[1] qdot = refs[1] > "
          "...\n\n"
          "Args:\n    Js: The Jacobians (m_i, nv), level 0 first.\n"
          "    refs: The references (m_i,), in the units of J qdot.\n"
          "    dampings: delta_i per level [units of J_i^2] if given (< 0: the solver's "
          "damping).\n\n"
          "Raises:\n    InvalidInputError: sizes that differ, values not finite.")
      .def(
          "solve",
          [](HierarchicalSolver& s, const std::vector<MatrixXd>& Js,
             const std::vector<VectorXd>& refs, const std::vector<double>& dampings,
             const nb::DRef<const VectorXd>& lower, const nb::DRef<const VectorXd>& upper) {
            return VectorXd(s.solve(makeLevels(Js, refs, dampings), lower, upper));
          },
          "Js"_a, "refs"_a, "dampings"_a, "lower"_a, "upper"_a,
          "The same under the box lower <= qdot <= upper (nv each, +-inf: none) as level 0, "
          "strict, above every level; the active set starts from the last bounded solve's.\n\n"
          "Raises:\n    InvalidInputError: bad levels, or bounds of the wrong size, NaN, or "
          "lower > upper.")
      .def_prop_ro("diagnostics", &HierarchicalSolver::diagnostics,
                   "Per level of the last solve: rank, residual, nullspace_dim.")
      .def_prop_ro("saturation", &HierarchicalSolver::saturation,
                   "The variables held at a bound by the last solve (list of Saturation).")
      .def_prop_ro(
          "active_set_changes", [](const HierarchicalSolver& s) { return s.activeSet().changes(); },
          "Active-set changes (bounds added or released) of the last bounded solve.")
      .def_prop_ro(
          "converged", [](const HierarchicalSolver& s) { return s.activeSet().converged(); },
          "False if the last bounded solve stopped at its anti-cycling cap (qdot is then inside "
          "the box, the lexicographic optimum not guaranteed).");

  m.def(
      "solve_weighted",
      [](const std::vector<MatrixXd>& Js, const std::vector<VectorXd>& refs, Index nv,
         double epsilon) {
        return smoothstack::solveWeighted(makeLevels(Js, refs, {}), nv, epsilon);
      },
      "Js"_a, "refs"_a, "nv"_a, "epsilon"_a,
      "The weighted baseline (eq. 12): min sum_i epsilon^i ||J_i qdot - ref_i||^2 + "
      "epsilon^n ||qdot||^2, epsilon > 0 (the hierarchy as epsilon -> 0). Returns qdot (nv,).\n\n"
      "Raises:\n    InvalidInputError: bad sizes or values.");
  m.def(
      "solve_activation",
      [](const std::vector<MatrixXd>& Js, const std::vector<VectorXd>& refs, Index nv,
         const std::vector<double>& activation, double damping) {
        return smoothstack::solveActivation(makeLevels(Js, refs, {}), nv, activation, damping);
      },
      "Js"_a, "refs"_a, "nv"_a, "activation"_a, "damping"_a = 0.0,
      "The activation-matrix baseline (eq. 15/16): one minimisation qdot = (H J)^+ (H ref), "
      "H = blockdiag(activation[i] I), activation[i] >= 0, damped by damping >= 0. Returns "
      "qdot (nv,).\n\n"
      "Raises:\n    InvalidInputError: bad sizes or values.");
}
