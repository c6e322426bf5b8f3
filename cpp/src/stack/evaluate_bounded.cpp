// The bounded evaluator: the blend of a step under the bounds on qdot, and the laws of the
// blend as a value (Stack::blend(), the inequality evaluator). The law of a hierarchy under a
// box is not affine in the qdot its lower levels receive, so a blend of two laws and the levels
// below solved from a blend differ where the levels below hold different bounds in the two;
// the walk takes the second (one bounded solve of the levels below, whatever the number of
// transitions): a law of its own, inside the box, continuous in the weights.
#include <algorithm>

#include "impl.hpp"

namespace smoothstack::detail {

double StackImpl::lawOf(std::size_t l, bool for_test, std::vector<const BlendLevel*>& levels,
                        std::vector<std::size_t>* forks) const {
  // Law l takes, at the k-th live choice, its second alternative if bit k of l is set; its
  // weight is the product of the weights it takes.
  double weight = 1.0;
  levels.clear();
  if (forks) forks->clear();
  const std::vector<BlendLevel>& all = blend_.levels();
  forSlots(blend_, l, for_test, [&](std::size_t bit, const BlendSlot& s, bool second, double w) {
    if (bit) {
      weight *= w;
      if (forks) forks->push_back(levels.size());
    }
    const std::size_t begin = second ? s.begin + s.first : s.begin;
    const std::size_t count = second ? s.second : s.first;
    forLevels(all, begin, count, [&](const BlendLevel& lv) { levels.push_back(&lv); });
  });
  return weight;
}

void StackImpl::collectSplits() {
  splits_.clear();
  forSlots(blend_, 0, true, [&](std::size_t bit, const BlendSlot& s, bool, double) {
    if (bit && s.test) splits_.push_back({s.test, bit});
  });
}

void StackImpl::inheritBox(Cascade& to, const Cascade& from) {
  // A cascade that continues from another's state: the bounds its levels held, and whether
  // one held (the minimum-norm level under the box then runs).
  ActiveSet* t = to.boxState();
  const ActiveSet* f = from.boxState();
  if (!t || !f) return;
  t->beginSolve();
  t->copyLevels(*f, from.levelCount());
  if (f->held()) t->markHeld();
  if (!f->converged()) t->markNotConverged();
}

void StackImpl::boxCascades(bool on) {
  // Every cascade of the walk, each with its own active set (its warm start from one step to
  // the next: the same slot of the blend solves the same levels).
  const VectorXd* lo = on ? &lower_ : nullptr;
  const VectorXd* hi = on ? &upper_ : nullptr;
  if (on) {
    if (box_sets_.size() < forks_.size() + 2) box_sets_.resize(forks_.size() + 2);
    for (ActiveSet& s : box_sets_) {
      if (s.nv() != nv_) s.resize(nv_);
    }
  }
  cascade_.setBox(lo, hi, on ? &box_sets_[0] : nullptr);
  branch_.setBox(lo, hi, on ? &box_sets_[1] : nullptr);
  for (std::size_t d = 0; d < forks_.size(); ++d) {
    forks_[d].setBox(lo, hi, on ? &box_sets_[d + 2] : nullptr);
  }
}

void StackImpl::evaluateBounded() {
  // The affine evaluator's walk, each cascade under the box: a choice whose alternatives
  // rejoin (a swap, a direct blend) is blended where it rejoins, and the levels below are
  // solved once under the box from the blend; a fork's two paths are whole bounded laws,
  // blended at the end. Every level's least squares is solved under the box, so each
  // alternative and each blend of them is inside it; the levels below a blend keep what the
  // levels above reach (they move in the null space of their rows), so a transition leaves
  // the levels above it undisturbed. docs/architecture.md, "Joint limits".
  boxCascades(true);
  changes_ = 0;
  any_saturated_ = false;
  box_sets_[0].beginSolve();
  cascade_.reset();
  walk(0, 0, 0);
  countBoxed(cascade_);
  saturation_ = box_sets_[0].saturation();
  any_saturated_ = any_saturated_ || !saturation_.empty();
  boxCascades(false);
  VectorXd& out = cascade_.qdot();
  // Round-off of a blend must not leave the box.
  out = out.cwiseMax(lower_).cwiseMin(upper_);
  reportResiduals(out);
}

void StackImpl::countBoxed(const Cascade& done) {
  // A cascade of the walk that has solved its levels: its active-set changes, and whether a
  // bound held in it (the unbounded compatibility verdict then no longer applies).
  const ActiveSet& set = *done.boxState();
  changes_ += set.changes();
  any_saturated_ = any_saturated_ || set.held();
}

std::vector<BlendLaw> StackImpl::blendLaws() const {
  std::vector<BlendLaw> out;
  if (!evaluated_) return out;  // no step yet (after one, an empty stack blends one empty law)
  const std::size_t n = lawCount(blend_, false);
  std::vector<const BlendLevel*> levels;
  for (std::size_t l = 0; l < n; ++l) {
    BlendLaw law;
    law.weight = lawOf(l, false, levels, nullptr);
    for (const BlendLevel* lv : levels) {
      BlendLevelInfo info;
      info.tasks.push_back(lv->task->name());
      info.scales.push_back(lv->scale);
      info.damping = damping(lv->task);
      if (lv->second) {
        info.tasks.push_back(lv->second->name());
        info.scales.push_back(lv->second_scale);
        info.damping = std::max(info.damping, damping(lv->second));
      }
      law.levels.push_back(std::move(info));
    }
    if (law.weight > 0.0) out.push_back(std::move(law));
  }
  return out;
}

}  // namespace smoothstack::detail
