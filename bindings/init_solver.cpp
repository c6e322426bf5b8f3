#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <string>

#include <cmath>
#include <limits>

#include "arguments.hpp"
#include "bindings.hpp"
#include "smoothstack/baselines.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/solver.hpp"

using namespace nb::literals;
using smoothstack::HierarchicalSolver;
using smoothstack::Index;
using smoothstack::LevelRef;
using smoothstack::MatrixXd;
using smoothstack::VectorXd;

namespace {
// The levels of a Python call, converted and kept for the solve: each a (J, ref) pair, or a
// dict with J and ref and/or C with lower and/or upper (inequality rows; a missing side is
// unbounded).
struct Levels {
  std::vector<MatrixXd> Js;
  std::vector<VectorXd> refs;
  std::vector<MatrixXd> Cs;
  std::vector<VectorXd> lowers, uppers;
  Index nv = 0;
  bool inequalities = false;  // some level has inequality rows

  // nv < 0: taken from the first J or C (an empty list then needs it).
  Levels(nb::handle levels, Index nv_) : nv(nv_) {
    if (!PySequence_Check(levels.ptr()) || PyUnicode_Check(levels.ptr()) ||
        PyBytes_Check(levels.ptr()) || nb::hasattr(levels, "__array__")) {
      throw smoothstack::InvalidInput(
          "levels must be a sequence of (J, ref) pairs or dicts with J, ref, C, lower, upper");
    }
    const Py_ssize_t n = PySequence_Size(levels.ptr());
    std::vector<bool> has_J;
    for (Py_ssize_t i = 0; i < n; ++i) {
      const std::string level = "level " + std::to_string(i) + ": ";
      nb::object item = nb::steal(PySequence_GetItem(levels.ptr(), i));
      if (item.is_valid() && PyDict_Check(item.ptr())) {
        has_J.push_back(readDict(nb::borrow<nb::dict>(item), level));
        continue;
      }
      nb::object pair = nb::steal(item.is_valid() ? PySequence_Tuple(item.ptr()) : nullptr);
      if (!pair.is_valid() || PyTuple_GET_SIZE(pair.ptr()) != 2) {
        PyErr_Clear();
        throw smoothstack::InvalidInput(level +
                                        "expected a (J, ref) pair or a dict with J, ref, C, "
                                        "lower, upper");
      }
      Js.push_back(arg::matrix(pair[0], level + "J"));
      refs.push_back(arg::vector(pair[1], level + "ref"));
      Cs.emplace_back();
      lowers.emplace_back();
      uppers.emplace_back();
      has_J.push_back(true);
      if (nv < 0) nv = Js.back().cols();
    }
    if (nv < 0) {
      throw smoothstack::InvalidInput(
          "an empty list of levels needs nv (use HierarchicalSolver(nv))");
    }
    for (std::size_t i = 0; i < Js.size(); ++i) {
      if (!has_J[i]) Js[i].resize(0, nv);
      if (Cs[i].rows() == 0) Cs[i].resize(0, nv);
    }
  }

  // A dict level; returns whether it has J.
  bool readDict(nb::dict d, const std::string& level) {
    static const char* const keys[] = {"J", "ref", "C", "lower", "upper"};
    for (auto [key, value] : d) {
      const std::string k = nb::isinstance<nb::str>(key) ? nb::cast<std::string>(key) : "";
      if (std::find(std::begin(keys), std::end(keys), k) == std::end(keys)) {
        throw smoothstack::InvalidInput(level + "unknown key " + nb::repr(key).c_str() +
                                        " (a level has J, ref, C, lower, upper)");
      }
    }
    const bool J = d.contains("J"), ref = d.contains("ref"), C = d.contains("C");
    const bool lo = d.contains("lower"), hi = d.contains("upper");
    if (J != ref) throw smoothstack::InvalidInput(level + "J and ref go together");
    if (C != (lo || hi)) {
      throw smoothstack::InvalidInput(level + "C goes with lower and/or upper");
    }
    if (!J && !C) throw smoothstack::InvalidInput(level + "a level needs J and ref, or C");
    Js.push_back(J ? arg::matrix(d["J"], level + "J") : MatrixXd());
    refs.push_back(J ? arg::vector(d["ref"], level + "ref") : VectorXd());
    Cs.push_back(C ? arg::matrix(d["C"], level + "C") : MatrixXd());
    const Index m = Cs.back().rows();
    const double inf = std::numeric_limits<double>::infinity();
    lowers.push_back(lo && !d["lower"].is_none() ? arg::vector(d["lower"], level + "lower")
                                                 : VectorXd::Constant(m, -inf));
    uppers.push_back(hi && !d["upper"].is_none() ? arg::vector(d["upper"], level + "upper")
                                                 : VectorXd::Constant(m, inf));
    if (nv < 0) nv = J ? Js.back().cols() : Cs.back().cols();
    inequalities = inequalities || m > 0;
    return J;
  }

  // The baselines have no inequality rows.
  void equalitiesOnly(const char* who) const {
    if (inequalities) {
      throw smoothstack::InvalidInput(std::string(who) +
                                      " takes equality levels only (no C, lower, upper)");
    }
  }

  std::vector<smoothstack::InequalityRef> inequalityRefs() const {
    std::vector<smoothstack::InequalityRef> out;
    out.reserve(Cs.size());
    for (std::size_t i = 0; i < Cs.size(); ++i) out.push_back({Cs[i], lowers[i], uppers[i]});
    return out;
  }

  // One damping per level: None -> fallback; a number for all; or one number per level, each
  // finite and >= 0.
  std::vector<double> dampings(nb::handle damping, double fallback) const {
    std::vector<double> out;
    const bool sequence = PySequence_Check(damping.ptr()) && !PyUnicode_Check(damping.ptr()) &&
                          !PyBytes_Check(damping.ptr());
    if (damping.is_none()) {
      out.assign(Js.size(), fallback);
    } else if (!sequence) {
      out.assign(Js.size(), arg::real(damping, "damping"));
    } else {
      const Py_ssize_t n = PySequence_Size(damping.ptr());
      for (Py_ssize_t i = 0; i < n; ++i) {
        out.push_back(arg::real(nb::steal(PySequence_GetItem(damping.ptr(), i)),
                                "damping " + std::to_string(i)));
      }
      if (out.size() != Js.size()) {
        throw smoothstack::InvalidInput("damping has " + std::to_string(out.size()) +
                                        " entries for " + std::to_string(Js.size()) + " levels");
      }
    }
    for (std::size_t i = 0; i < out.size(); ++i) {
      if (!std::isfinite(out[i]) || out[i] < 0.0) {
        throw smoothstack::InvalidInput("level " + std::to_string(i) +
                                        ": damping must be finite and >= 0, got " +
                                        std::to_string(out[i]));
      }
    }
    return out;
  }

  std::vector<LevelRef> refsFor(const std::vector<double>& dampings) const {
    std::vector<LevelRef> levels;
    levels.reserve(Js.size());
    for (std::size_t i = 0; i < Js.size(); ++i) {
      levels.push_back({Js[i], refs[i], i < dampings.size() ? dampings[i] : -1.0});
    }
    return levels;
  }
};

// q̇ of the hierarchy, bounded when lower or upper is given (the other side then +-inf).
VectorXd solveLevels(HierarchicalSolver& solver, const Levels& levels,
                     const std::vector<double>& dampings, arg::OptionalArray lower,
                     arg::OptionalArray upper) {
  // The arguments are read with the GIL, the solve runs without it (bindings.hpp, "GIL").
  const auto refs = levels.refsFor(dampings);
  const auto inequalities = levels.inequalityRefs();
  if (lower.h.is_none() && upper.h.is_none()) {
    nb::gil_scoped_release r;
    return levels.inequalities ? solver.solve(refs, inequalities) : solver.solve(refs);
  }
  const double inf = std::numeric_limits<double>::infinity();
  const VectorXd lo =
      lower.h.is_none() ? VectorXd::Constant(solver.nv(), -inf) : arg::vector(lower.h, "lower");
  const VectorXd hi =
      upper.h.is_none() ? VectorXd::Constant(solver.nv(), inf) : arg::vector(upper.h, "upper");
  nb::gil_scoped_release r;
  return levels.inequalities ? solver.solve(refs, inequalities, lo, hi)
                             : solver.solve(refs, lo, hi);
}

HierarchicalSolver makeSolver(Index nv, double damping, arg::OptionalArray weight,
                              double rank_threshold, double null_space_fade) {
  if (!std::isfinite(damping) || damping < 0.0) {
    throw smoothstack::InvalidInput("level 0: damping must be finite and >= 0, got " +
                                    std::to_string(damping));
  }
  HierarchicalSolver solver(nv, {damping, rank_threshold, null_space_fade});
  if (!weight.h.is_none()) solver.setWeight(arg::matrix(weight.h, "weight"));
  return solver;
}
}  // namespace

void init_solver(nb::module_& m) {
  using smoothstack::HierarchicalSolver;
  using smoothstack::LevelDiagnostics;

  m.attr("MAX_VARIABLES") = smoothstack::kMaxVariables;
  m.attr("MAX_TASK_ROWS") = smoothstack::kMaxTaskRows;

  nb::class_<smoothstack::InequalityDiagnostics>(
      m, "InequalityDiagnostics", "Per-level result of a solve with inequality rows.")
      .def_ro("violation", &smoothstack::InequalityDiagnostics::violation,
              "||v||: the level's least violation of its inequality rows (0: all satisfied).")
      .def_ro("active", &smoothstack::InequalityDiagnostics::active,
              "The level's inequality rows held at a bound at the solution.")
      .def_ro("iterations", &smoothstack::InequalityDiagnostics::iterations,
              "Active-set iterations of the level's solve.")
      .def_ro("converged", &smoothstack::InequalityDiagnostics::converged,
              "False: the level stopped at its anti-cycling cap (feasible, not optimal).")
      .def(
          "__repr__",
          [](const smoothstack::InequalityDiagnostics& d) {
            return "InequalityDiagnostics(violation=" + std::to_string(d.violation) +
                   ", active=" + std::to_string(d.active) +
                   ", iterations=" + std::to_string(d.iterations) +
                   ", converged=" + (d.converged ? "True" : "False") + ")";
          },
          "InequalityDiagnostics(violation=..., active=..., iterations=..., converged=...).");
  nb::class_<LevelDiagnostics>(m, "LevelDiagnostics", "Per-level result of a solve.")
      .def_ro("rank", &LevelDiagnostics::rank, "Rank of the projected Jacobian J_i P_{i-1}.")
      .def_ro("residual", &LevelDiagnostics::residual,
              "||J_i qdot - ref_i|| for the final qdot (the level's units per s).")
      .def_ro("violation", &LevelDiagnostics::violation,
              "||v|| of the level's inequality rows for the final qdot (0: none or satisfied).")
      .def_ro("nullspace_dim", &LevelDiagnostics::nullspace_dim,
              "Dimension of the null space left after the level.")
      .def(
          "__repr__",
          [](const LevelDiagnostics& d) {
            return "LevelDiagnostics(rank=" + std::to_string(d.rank) +
                   ", residual=" + std::to_string(d.residual) +
                   ", nullspace_dim=" + std::to_string(d.nullspace_dim) +
                   ", violation=" + std::to_string(d.violation) + ")";
          },
          "LevelDiagnostics(rank=..., residual=..., nullspace_dim=..., violation=...).");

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
              "no unit).")
      .def_ro("null_space_fade", &SolverOptions::null_space_fade,
              "K of the fading null space of the damped levels (0: off; no unit).");
  m.attr("SUGGESTED_NULL_SPACE_FADE") = smoothstack::kSuggestedNullSpaceFade;

  nb::class_<HierarchicalSolver>(
      m, "HierarchicalSolver", nb::is_weak_referenceable(),
      "Strict-priority least squares (eq. 5), damped (eq. 7-8), minimum (W-)norm (eq. 6).\n\n"
      "Level i solves min_{qdot in S_i} 1/2 ||J_i qdot - e_dot*_i||^2 + 1/2 delta_i "
      "||qdot||_W^2 in the null space S_i of the levels above, so a lower level never changes "
      "the residual of a higher one. The workspaces are kept between calls: once the "
      "problem's shape is fixed, a solve does not allocate in C++.")
      .def(
          "__init__",
          [](HierarchicalSolver* self, arg::Int nv, arg::Real damping, arg::OptionalArray weight,
             arg::Real rank_threshold, arg::Real null_space_fade) {
            new (self)
                HierarchicalSolver(makeSolver(arg::integer(nv, "nv"), arg::real(damping, "damping"),
                                              weight, arg::real(rank_threshold, "rank_threshold"),
                                              arg::real(null_space_fade, "null_space_fade")));
          },
          "nv"_a, "damping"_a = defaults.damping, "weight"_a = nb::none(),
          "rank_threshold"_a = defaults.rank_threshold,
          "null_space_fade"_a = defaults.null_space_fade,
          "A solver for nv variables.\n\n"
          "Args:\n"
          "    nv: Number of velocity variables (columns of every J), 1 to MAX_VARIABLES "
          "(2048); a level has at most MAX_TASK_ROWS (1024) rows.\n"
          "    damping: Default delta >= 0 of eq. 7 (units of J^2, e.g. m^2/rad^2).\n"
          "    weight: Optional SPD matrix W (nv, nv): minimum qdot^T W qdot instead of the "
          "Euclidean norm (the damping term then uses the same norm).\n"
          "    rank_threshold: Singular values of the projected Jacobian below rank_threshold "
          "* ||J_i||_F (the unprojected Jacobian) count as zero, at any scale of J_i from "
          "about 1e-300 to 1e300 (J and s J have the same ranks).\n"
          "    null_space_fade: K >= 0 of the fading null space (0: off, the default). A damped "
          "level then hands its directions of singular value sigma^2 < K delta down to the levels "
          "below with the weight (1 - sigma^2 / (K delta))^2 instead of consuming them, so qdot "
          "stays continuous when the level's rank changes (a joint held at a singular "
          "configuration, then released); priority stays strict along the level's other "
          "directions. 1 is a good value (SUGGESTED_NULL_SPACE_FADE). Not with inequality rows.\n"
          "\nRaises:\n    InvalidInputError: a bad nv, damping, weight, threshold or fade.")
      .def(
          "set_weight",
          [](HierarchicalSolver& s, arg::Array W) { s.setWeight(arg::matrix(W, "W")); }, "W"_a,
          "Sets a positive definite weight W (nv, nv) of the variables' metric.\n\n"
          "Raises:\n    InvalidInputError: a bad shape, or W not symmetric positive definite.")
      .def("clear_weight", &HierarchicalSolver::clearWeight, "Back to the Euclidean metric.")
      .def_prop_ro("nv", &HierarchicalSolver::nv, "Number of variables.")
      .def(
          "solve",
          [](HierarchicalSolver& s, arg::Any levels, arg::Any damping, arg::OptionalArray lower,
             arg::OptionalArray upper) {
            const Levels in(levels.h, s.nv());
            return solveLevels(s, in, in.dampings(damping.h, s.options().damping), lower, upper);
          },
          "levels"_a, "damping"_a = nb::none(), "lower"_a = nb::none(), "upper"_a = nb::none(),
          "Solves the hierarchy; levels[0] has the highest priority.\n\n"
          "With bounds, the box lower <= qdot <= upper is level 0, strict, above every level. "
          "Each level is then its least squares (damped: 1/2 ||J qdot - ref||^2 + damping/2 "
          "||qdot - qdot_above||^2) under the box, in the affine set the levels above leave "
          "(each keeps the J qdot it reached), solved with a primal active set per level "
          "(warm-started from the last bounded solve); then the minimum norm under the box. "
          "Undamped, the lexicographic optimum. See saturation for the variables held and "
          "their multipliers.\n\n"
          "A level may also hold inequality rows lower_i <= C_i qdot <= upper_i (a dict with "
          "'C', 'lower' and/or 'upper', with or without 'J' and 'ref'). Each level then "
          "minimises 1/2 ||J qdot - ref||^2 + 1/2 ||v||^2 (+ damping) subject to lower_i <= "
          "C_i qdot - v <= upper_i and what the levels above fixed: their J qdot, and their "
          "inequality rows within the violation v they reached (a row satisfied above stays "
          "satisfied). An infeasible inequality level gets its least violation; the levels "
          "below still run (Kanoun, Lamiraux, Wieber 2011). See inequality_diagnostics.\n\n"
          "Args:\n"
          "    levels: Sequence of (J, ref) with J of shape (m_i, nv), ref (m_i,), or dicts "
          "with keys J, ref, C (p_i, nv), lower (p_i,) and upper (p_i,) (-inf/inf or a "
          "missing side: unbounded).\n"
          "    damping: Overrides the solver's damping, globally or one value per level.\n"
          "    lower: Lower bounds (nv,) on qdot [rad/s or m/s], -inf for none; None: none.\n"
          "    upper: Upper bounds (nv,), inf for none; None: none.\n\n"
          "Returns:\n    qdot of shape (nv,).\n\n"
          "Raises:\n    InvalidInputError: a shape mismatch, NaN/Inf, or a negative damping, "
          "naming the level; bounds of the wrong size, NaN, or lower > upper; nothing is "
          "computed.")
      .def_prop_ro("diagnostics", &HierarchicalSolver::diagnostics,
                   "Per level of the last solve: rank, residual, nullspace_dim.")
      .def_prop_ro("inequality_diagnostics", &HierarchicalSolver::inequalityDiagnostics,
                   "Per level of the last solve with inequality rows (empty after any other): "
                   "violation (||v||, the level's least violation of its rows), active (its "
                   "rows held at a bound), iterations, converged.")
      .def_prop_ro("saturation", &HierarchicalSolver::saturation,
                   "Variables held at a bound by the last solve (empty after an unbounded "
                   "one). Each Saturation has joint, side ('lower' or 'upper'), value (the "
                   "bound), level (the first level whose objective depends on the bound: "
                   "len(levels) is the implicit minimum-norm level, -1 none) and multiplier "
                   "(>= 0: the rate at which that level would improve per unit the bound moved "
                   "outward).")
      .def_prop_ro(
          "active_set_changes", [](const HierarchicalSolver& s) { return s.activeSet().changes(); },
          "Bounds added or released by the last bounded solve.")
      .def_prop_ro(
          "converged", [](const HierarchicalSolver& s) { return s.activeSet().converged(); },
          "False if the last bounded solve stopped at its anti-cycling cap (qdot is then inside "
          "the box, the lexicographic optimum not guaranteed).");

  m.def(
      "solve",
      [](arg::Any levels, arg::Any damping, arg::OptionalArray weight, arg::Real rank_threshold,
         arg::Any nv, arg::OptionalArray lower, arg::OptionalArray upper,
         arg::Real null_space_fade) {
        const Levels in(levels.h, nv.h.is_none() ? -1 : arg::integer(nv.h, "nv"));
        const std::vector<double> dampings = in.dampings(damping.h, 0.0);
        HierarchicalSolver solver =
            makeSolver(in.nv, 0.0, weight, arg::real(rank_threshold, "rank_threshold"),
                       arg::real(null_space_fade, "null_space_fade"));
        return solveLevels(solver, in, dampings, lower, upper);
      },
      "levels"_a, "damping"_a = defaults.damping, "weight"_a = nb::none(),
      "rank_threshold"_a = defaults.rank_threshold, "nv"_a = nb::none(), "lower"_a = nb::none(),
      "upper"_a = nb::none(), "null_space_fade"_a = defaults.null_space_fade,
      "Solves a strict hierarchy once (see HierarchicalSolver and HierarchicalSolver.solve).\n\n"
      "lower/upper bound qdot at level 0, above every level. nv is taken from the Jacobians; "
      "give it for an empty list of levels (the result is then zeros(nv)) or to check the "
      "Jacobians' width.\n\n"
      "Example:\n"
      "    >>> import numpy as np, smoothstack\n"
      "    >>> I = np.eye(3)\n"
      "    >>> smoothstack.solve([(I[[0, 1]], [1, 1]), (I[[0, 2]], [2, 2])])\n"
      "    array([1., 1., 2.])");
  m.def(
      "solve_weighted",
      [](arg::Any levels, arg::Real epsilon) {
        const Levels in(levels.h, -1);
        in.equalitiesOnly("solve_weighted");
        return smoothstack::solveWeighted(in.refsFor({}), in.nv, arg::real(epsilon, "epsilon"));
      },
      "levels"_a, "epsilon"_a,
      "The weighted approximation of a hierarchy (eq. 12), a baseline.\n\n"
      "min_qdot sum_i epsilon^i ||J_i qdot - e_dot*_i||^2 + epsilon^n ||qdot||^2. Tends to the "
      "strict hierarchy as epsilon -> 0, but the lowest levels are lost to round-off when "
      "epsilon^n is tiny (Section II-C).\n\n"
      "Args:\n    levels: Sequence of (J, ref).\n"
      "    epsilon: Weight ratio between consecutive levels, > 0.\n\n"
      "Raises:\n    InvalidInputError: bad levels or epsilon.");
  m.def(
      "solve_activation",
      [](arg::Any levels, arg::Array activation, arg::Real damping) {
        const Levels in(levels.h, -1);
        in.equalitiesOnly("solve_activation");
        const VectorXd weights = arg::vector(activation, "activation");
        return smoothstack::solveActivation(
            in.refsFor({}), in.nv,
            std::vector<double>(weights.data(), weights.data() + weights.size()),
            arg::real(damping, "damping"));
      },
      "levels"_a, "activation"_a, "damping"_a = 0.0,
      "One minimisation with an activation matrix (eq. 15; damped: eq. 16), a baseline.\n\n"
      "qdot = (H J)^+ H e_dot*, H = blockdiag(activation[i] I). Discontinuous when the rank of "
      "HJ changes (Section IV-A.2).\n\n"
      "Args:\n    levels: Sequence of (J, ref), stacked.\n"
      "    activation: One weight >= 0 per level.\n"
      "    damping: delta >= 0; > 0 gives (HJ)^T (HJ (HJ)^T + delta I)^-1.\n\n"
      "Raises:\n    InvalidInputError: bad levels, activations or damping.");
}
