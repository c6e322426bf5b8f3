// The inequality evaluator: a step whose blend holds a task with inequality rows. Like the
// bounded evaluator, it blends whole strict laws: the law of a hierarchy with inequalities is
// not affine in what the levels below receive (its active set depends on every level), but a
// convex combination of laws is continuous in the weights, and each law is continuous in its
// data where its levels are damped (docs/architecture.md, "Inequalities at any level"). Each
// law is solved by InequalityCascade, the box above every level; the levels above a transition
// are the same in every law, so they keep what they reach throughout it.
//
// This path is the dense reference method: it allocates, and each law is solved from scratch.
#include <algorithm>
#include <limits>

#include "impl.hpp"

namespace smoothstack::detail {

namespace {
// The level's rows stacked: a task's, or an activation pair's [scale J_1; second_scale J_2].
// An inequality row keeps its bounds whatever its scale (a positive factor does not change
// l <= C x <= u; the activation method, which would need it, refuses inequality tasks).
void stackRows(const BlendLevel& lv, MatrixXd& A, VectorXd& b, MatrixXd& C, VectorXd& lo,
               VectorXd& hi) {
  const Task* t = lv.task;
  const Task* s = lv.second;
  const Index nv = t->cols();
  const Index m1 = t->rows(), m2 = s ? s->rows() : 0;
  const Index p1 = t->inequalityRows(), p2 = s ? s->inequalityRows() : 0;
  A.resize(m1 + m2, nv);
  b.resize(m1 + m2);
  A.topRows(m1) = lv.scale * t->jacobian();
  b.head(m1) = lv.scale * t->reference();
  if (s) {
    A.bottomRows(m2) = lv.second_scale * s->jacobian();
    b.tail(m2) = lv.second_scale * s->reference();
  }
  C.resize(p1 + p2, nv);
  lo.resize(p1 + p2);
  hi.resize(p1 + p2);
  if (p1 > 0) {
    C.topRows(p1) = t->inequalityMatrix();
    lo.head(p1) = t->inequalityLower();
    hi.head(p1) = t->inequalityUpper();
  }
  if (p2 > 0) {
    C.bottomRows(p2) = s->inequalityMatrix();
    lo.tail(p2) = s->inequalityLower();
    hi.tail(p2) = s->inequalityUpper();
  }
}

double violationNorm(const Task& t, const VectorXd& x) {
  if (t.inequalityRows() == 0) return 0.0;
  const VectorXd c = t.inequalityMatrix() * x;
  return ((c - t.inequalityUpper()).cwiseMax(0.0) + (t.inequalityLower() - c).cwiseMax(0.0)).norm();
}
}  // namespace

bool StackImpl::blendHasInequalities() const {
  return std::any_of(blend_.levels().begin(), blend_.levels().end(), [](const BlendLevel& l) {
    return l.task->inequalityRows() > 0 || (l.second && l.second->inequalityRows() > 0);
  });
}

void StackImpl::evaluateInequality() {
  const std::size_t n = lawCount(blend_, true);
  if (inequality_laws_.size() < n) inequality_laws_.resize(n);
  if (inequality_cascade_.qdot().size() != nv_) inequality_cascade_.resize(nv_);
  constexpr double inf = std::numeric_limits<double>::infinity();
  const VectorXd free_lower = VectorXd::Constant(nv_, -inf);
  const VectorXd free_upper = VectorXd::Constant(nv_, inf);
  collectSplits();
  VectorXd& out = cascade_.qdot();
  out.setZero();
  changes_ = 0;
  saturation_.clear();
  std::size_t heaviest = 0;
  for (std::size_t l = 0; l < n; ++l) {
    InequalityLaw& law = inequality_laws_[l];
    law.weight = lawOf(l, true, law.levels, nullptr);
    const std::size_t depth = law.levels.size();
    std::vector<MatrixXd> A(depth), C(depth);
    std::vector<VectorXd> b(depth), lo(depth), hi(depth);
    std::vector<LevelRef> refs;
    std::vector<InequalityRef> rows;
    std::vector<double> dampings(depth);
    refs.reserve(depth);
    rows.reserve(depth);
    for (std::size_t k = 0; k < depth; ++k) {
      const BlendLevel& lv = *law.levels[k];
      stackRows(lv, A[k], b[k], C[k], lo[k], hi[k]);
      refs.push_back({A[k], b[k], -1.0});
      rows.push_back({C[k], lo[k], hi[k]});
      // A pair is one level: it takes the larger of the two tasks' dampings.
      dampings[k] = lv.second ? std::max(damping(lv.task), damping(lv.second)) : damping(lv.task);
    }
    inequality_cascade_.solve(refs, rows, dampings, bounded_ ? lower_ : free_lower,
                              bounded_ ? upper_ : free_upper, options_.rank_threshold);
    law.qdot = inequality_cascade_.qdot();
    law.ranks = inequality_cascade_.ranks();
    law.nullspaces = inequality_cascade_.nullspaceDims();
    for (const InequalityDiagnostics& d : inequality_cascade_.diagnostics()) {
      changes_ += d.iterations;
    }
    out.noalias() += law.weight * law.qdot;
    if (law.weight > inequality_laws_[heaviest].weight) heaviest = l;
  }
  // Round-off of the blend must not leave the box.
  if (bounded_) out = out.cwiseMax(lower_).cwiseMin(upper_);
  judgeSplits(inequality_laws_, n);
  diagnoseLaws(inequality_laws_, n, heaviest, out);
  const std::vector<const Task*>& reported = blend_.reported();
  for (std::size_t i = 0; i < reported.size(); ++i) {
    diagnostics_[i].violation = violationNorm(*reported[i], out);
  }
}

}  // namespace smoothstack::detail
