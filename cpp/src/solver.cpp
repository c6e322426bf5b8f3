// HierarchicalSolver (solver.hpp): a Cascade over validated levels, optionally under bounds
// on qdot; the validators of levels, weights and sizes, and residualNorm.
#include "smoothstack/solver.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "smoothstack/errors.hpp"

namespace smoothstack {

double residualNorm(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref,
                    const VectorXd& qdot) {
  double sq = 0.0;
  for (Index row = 0; row < J.rows(); ++row) {
    const double e = J.row(row).dot(qdot) - ref(row);
    sq += e * e;
  }
  return std::sqrt(sq);
}

void checkVariables(Index nv, const char* what) {
  if (nv <= 0)
    throw InvalidInput(std::string(what) + " must be positive, got " + std::to_string(nv));
  if (nv > kMaxVariables) {
    throw InvalidInput(std::string(what) + " = " + std::to_string(nv) + " is above the limit of " +
                       std::to_string(kMaxVariables) +
                       " variables (the workspaces grow as nv^2: smoothstack::kMaxVariables)");
  }
}

void checkRows(Index rows, const std::string& where) {
  if (rows < 0) throw InvalidInput(where + "negative number of rows " + std::to_string(rows));
  if (rows > kMaxTaskRows) {
    throw InvalidInput(where + std::to_string(rows) + " rows are above the limit of " +
                       std::to_string(kMaxTaskRows) + " rows per task (smoothstack::kMaxTaskRows)");
  }
}

void validateLevel(const Eigen::Ref<const MatrixXd>& J, const Eigen::Ref<const VectorXd>& ref,
                   Index nv, const char* what, Index index) {
  const std::string where = std::string(what) + " " + std::to_string(index) + ": ";
  if (J.cols() != nv) {
    throw InvalidInput(where + "J has " + std::to_string(J.cols()) + " columns, expected " +
                       std::to_string(nv) + " (nv)");
  }
  checkRows(J.rows(), where);
  if (J.rows() != ref.size()) {
    throw InvalidInput(where + "J has " + std::to_string(J.rows()) + " rows but ref has " +
                       std::to_string(ref.size()) + " entries");
  }
  if (!J.allFinite()) throw InvalidInput(where + "J contains NaN or Inf");
  if (!ref.allFinite()) throw InvalidInput(where + "ref contains NaN or Inf");
}

namespace {
void validateOptions(const SolverOptions& o) {
  if (!std::isfinite(o.damping) || o.damping < 0.0) {
    throw InvalidInput("damping must be finite and >= 0, got " + std::to_string(o.damping));
  }
  if (!std::isfinite(o.rank_threshold) || o.rank_threshold < 0.0) {
    throw InvalidInput("rank_threshold must be finite and >= 0, got " +
                       std::to_string(o.rank_threshold));
  }
  checkNullSpaceFade(o.null_space_fade);
}
}  // namespace

HierarchicalSolver::HierarchicalSolver(Index nv, SolverOptions options)
    : nv_(nv), options_(options) {
  checkVariables(nv);
  validateOptions(options);
  cascade_.resize(nv, 6);
  cascade_.setNullSpaceFade(options.null_space_fade);
}

void HierarchicalSolver::setOptions(const SolverOptions& options) {
  validateOptions(options);
  options_ = options;
  cascade_.setNullSpaceFade(options.null_space_fade);
}

void validateWeight(const MatrixXd& W, Index nv) {
  if (W.rows() != nv || W.cols() != nv) {
    throw InvalidInput("weight must be " + std::to_string(nv) + " x " + std::to_string(nv) +
                       ", got " + std::to_string(W.rows()) + " x " + std::to_string(W.cols()));
  }
  if (!W.allFinite()) throw InvalidInput("weight contains NaN or Inf");
  if ((W - W.transpose()).norm() > 1e-12 * std::max(1.0, W.norm())) {
    throw InvalidInput("weight must be symmetric");
  }
  Eigen::LLT<MatrixXd> llt(W);
  if (llt.info() != Eigen::Success) throw InvalidInput("weight must be positive definite");
  const double dmin = llt.matrixL().toDenseMatrix().diagonal().cwiseAbs().minCoeff();
  const double dmax = llt.matrixL().toDenseMatrix().diagonal().cwiseAbs().maxCoeff();
  if (!(dmin > 1e-8 * dmax))
    throw InvalidInput("weight must be positive definite (ill-conditioned)");
}

void HierarchicalSolver::setWeight(const MatrixXd& W) {
  validateWeight(W, nv_);
  cascade_.setMetric(W);
  weight_factor_ = Eigen::LLT<MatrixXd>(W).matrixL();
}

void HierarchicalSolver::clearWeight() {
  cascade_.clearMetric();
  weight_factor_.resize(0, 0);
}

void HierarchicalSolver::validate(const std::vector<LevelRef>& levels) {
  Index max_rows = 0;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const LevelRef& lv = levels[i];
    validateLevel(lv.J, lv.ref, nv_, "level", static_cast<Index>(i));
    if (!std::isfinite(lv.damping)) {
      throw InvalidInput("level " + std::to_string(i) + ": damping must be finite");
    }
    max_rows = std::max(max_rows, lv.J.rows());
  }
  cascade_.reserveRows(max_rows);
  if (diagnostics_.size() != levels.size()) diagnostics_.resize(levels.size());
}

void HierarchicalSolver::addLevels(Cascade& c, const std::vector<LevelRef>& levels) {
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const LevelRef& lv = levels[i];
    const double damping = lv.damping >= 0.0 ? lv.damping : options_.damping;
    diagnostics_[i].rank = c.addLevel(lv.J, lv.ref, damping, options_.rank_threshold);
    diagnostics_[i].nullspace_dim = c.nullspaceDim();
  }
}

void HierarchicalSolver::finish(const std::vector<LevelRef>& levels) {
  const VectorXd& qdot = cascade_.qdot();
  for (std::size_t i = 0; i < levels.size(); ++i) {
    diagnostics_[i].residual = residualNorm(levels[i].J, levels[i].ref, qdot);
  }
}

const VectorXd& HierarchicalSolver::solve(const std::vector<LevelRef>& levels) {
  validate(levels);
  bounded_ = false;
  inequality_solved_ = false;
  cascade_.reset();
  addLevels(cascade_, levels);
  if (cascade_.faded()) cascade_.finishLevels();  // the minimum-norm level, explicit there
  finish(levels);
  return cascade_.qdot();
}

const VectorXd& HierarchicalSolver::solve(const std::vector<LevelRef>& levels,
                                          const Eigen::Ref<const VectorXd>& lower,
                                          const Eigen::Ref<const VectorXd>& upper) {
  validate(levels);
  validateBounds(lower, upper, nv_);
  if (active_set_.nv() != nv_) active_set_.resize(nv_);
  lower_ = lower;
  upper_ = upper;
  bounded_ = true;
  inequality_solved_ = false;
  active_set_.beginSolve();
  cascade_.setBox(&lower_, &upper_, &active_set_);
  cascade_.reset();
  addLevels(cascade_, levels);
  cascade_.finishLevels();
  cascade_.setBox(nullptr, nullptr, nullptr);
  finish(levels);
  return cascade_.qdot();
}

namespace {
bool anyRow(const std::vector<InequalityRef>& inequalities) {
  return std::any_of(inequalities.begin(), inequalities.end(),
                     [](const InequalityRef& r) { return r.C.rows() > 0; });
}

void validateInequalityLevels(const std::vector<LevelRef>& levels,
                              const std::vector<InequalityRef>& inequalities, Index nv) {
  if (inequalities.size() != levels.size()) {
    throw InvalidInput("inequalities: " + std::to_string(inequalities.size()) + " entries for " +
                       std::to_string(levels.size()) + " levels (one per level)");
  }
  for (std::size_t i = 0; i < inequalities.size(); ++i) {
    validateInequalities(inequalities[i], nv, static_cast<Index>(i));
  }
}
}  // namespace

const VectorXd& HierarchicalSolver::solve(const std::vector<LevelRef>& levels,
                                          const std::vector<InequalityRef>& inequalities) {
  validate(levels);
  validateInequalityLevels(levels, inequalities, nv_);
  if (!anyRow(inequalities)) return solve(levels);
  const VectorXd none = VectorXd::Constant(nv_, std::numeric_limits<double>::infinity());
  return solveInequalities(levels, inequalities, -none, none);
}

const VectorXd& HierarchicalSolver::solve(const std::vector<LevelRef>& levels,
                                          const std::vector<InequalityRef>& inequalities,
                                          const Eigen::Ref<const VectorXd>& lower,
                                          const Eigen::Ref<const VectorXd>& upper) {
  validate(levels);
  validateInequalityLevels(levels, inequalities, nv_);
  validateBounds(lower, upper, nv_);
  if (!anyRow(inequalities)) return solve(levels, lower, upper);
  return solveInequalities(levels, inequalities, lower, upper);
}

const VectorXd& HierarchicalSolver::solveInequalities(
    const std::vector<LevelRef>& levels, const std::vector<InequalityRef>& inequalities,
    const VectorXd& lower, const VectorXd& upper) {
  if (options_.null_space_fade > 0.0) {
    throw InvalidInput(
        "null_space_fade is not implemented for levels with inequality rows yet (use "
        "null_space_fade = 0)");
  }
  std::vector<double> dampings(levels.size());
  for (std::size_t i = 0; i < levels.size(); ++i) {
    dampings[i] = levels[i].damping >= 0.0 ? levels[i].damping : options_.damping;
  }
  if (inequality_.qdot().size() != nv_) inequality_.resize(nv_);
  inequality_.setMetricFactor(weight_factor_.size() > 0 ? &weight_factor_ : nullptr);
  bounded_ = false;
  inequality_solved_ = true;
  const VectorXd& qdot =
      inequality_.solve(levels, inequalities, dampings, lower, upper, options_.rank_threshold);
  for (std::size_t i = 0; i < levels.size(); ++i) {
    diagnostics_[i].rank = inequality_.ranks()[i];
    diagnostics_[i].nullspace_dim = inequality_.nullspaceDims()[i];
    diagnostics_[i].residual = residualNorm(levels[i].J, levels[i].ref, qdot);
  }
  return qdot;
}

const std::vector<InequalityDiagnostics>& HierarchicalSolver::inequalityDiagnostics() const {
  static const std::vector<InequalityDiagnostics> none;
  return inequality_solved_ ? inequality_.diagnostics() : none;
}

const std::vector<Saturation>& HierarchicalSolver::saturation() const {
  static const std::vector<Saturation> none;
  return bounded_ ? active_set_.saturation() : none;
}

}  // namespace smoothstack
