// The bounded evaluator: with bounds, the blend is taken between whole strict laws, each
// solved under the bounds with its own active set. The law of a hierarchy under a box is not
// affine in the qdot its lower levels receive (the active set depends on every level), so
// the affine evaluator's blends at a choice would leave the box; a convex combination of laws
// inside the box stays inside it, and each law is continuous in the bounds and the tasks.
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

void StackImpl::buildLaws() {
  // The leaves of the blend.
  law_count_ = lawCount(blend_, true);  // at most laws_.size() (evaluateBounded made the room)
  live_choices_ = 0;
  while ((std::size_t{1} << live_choices_) < law_count_) ++live_choices_;
  for (std::size_t l = 0; l < law_count_; ++l) {
    Law& law = laws_[l];
    law.weight = lawOf(l, true, law.levels, &law.forks);
  }
  collectSplits();
}

void StackImpl::evaluateBounded() {
  // Warm starts: each law starts from the active sets of the last step's law with the same
  // levels, else from the last step's heaviest law.
  const std::size_t prev_count = law_count_;
  if (warm_.size() < prev_count) warm_.resize(prev_count);
  for (std::size_t l = 0; l < prev_count; ++l) {
    warm_[l].set.copyWarmStart(laws_[l].set);
    warm_[l].signature = laws_[l].signature;
  }
  const std::size_t prev_heaviest = heaviest_;
  const bool have_prev = prev_count > 0;
  // Room for every law this structure can blend (a choice becomes live once its alpha leaves
  // 0), each with its levels, its minimum-norm level and its warm start: allocated at the step
  // the structure changes, not later in the transitions.
  std::size_t most = 1, choices = 0;
  for (const BlendSlot& s : blend_.slots()) {
    most <<= s.choice ? 1 : 0;
    choices += s.choice ? 1 : 0;
  }
  if (laws_.size() < most) {
    laws_.resize(most);
    warm_.resize(most);
  }
  if (fork_states_.size() < choices) fork_states_.resize(choices);
  for (std::size_t c = 0; c < choices; ++c) {
    Cascade& fc = fork_states_[c].cascade;
    if (fc.nv() != nv_) fc.resize(nv_, 1);
  }
  const std::size_t depth = blend_.levels().size();
  for (std::size_t l = 0; l < most; ++l) {
    Law& law = laws_[l];
    if (law.levels.capacity() >= depth && law.forks.capacity() >= choices && law.set.nv() == nv_)
      continue;
    law.levels.reserve(depth);
    law.forks.reserve(choices);
    law.ranks.reserve(depth);
    law.nullspaces.reserve(depth);
    law.signature.reserve(2 * depth);
    warm_[l].signature.reserve(2 * depth);
    if (law.set.nv() != nv_) law.set.resize(nv_);
    if (warm_[l].set.nv() != nv_) warm_[l].set.resize(nv_);
    law.set.set(static_cast<Index>(depth));
    warm_[l].set.set(static_cast<Index>(depth));
    if (law.qdot.size() != nv_) law.qdot.setZero(nv_);
  }
  buildLaws();
  for (std::size_t l = 0; l < law_count_; ++l) {
    Law& law = laws_[l];
    law.signature.clear();
    for (const BlendLevel* lv : law.levels) {
      law.signature.push_back(lv->task);
      law.signature.push_back(lv->second);
    }
    if (!have_prev) continue;
    std::size_t from = prev_heaviest < prev_count ? prev_heaviest : 0;
    for (std::size_t p = 0; p < prev_count; ++p) {
      if (warm_[p].signature == law.signature) {
        from = p;
        break;
      }
    }
    law.set.copyWarmStart(warm_[from].set);
  }
  // (The room for this step's laws and the next step's copies was made above.)
  for (std::size_t l = 0; l < law_count_; ++l) {
    laws_[l].ranks.resize(laws_[l].levels.size());
    laws_[l].nullspaces.resize(laws_[l].levels.size());
  }
  if (law_cascade_.nv() != nv_) law_cascade_.resize(nv_, cascade_.maxRows());
  law_cascade_.reserveRows(cascade_.maxRows());
  VectorXd& out = cascade_.qdot();
  out.setZero();
  changes_ = 0;
  heaviest_ = 0;
  // The laws share the levels above their first differing choice: solved once. The laws are
  // taken depth first (choice 0 the slowest to change): law i + 1 differs from law i first at
  // the choice of i + 1's lowest set bit, counted from the last, and starts from the state
  // law i left before that choice's slot. A prefix's active sets come from the law that
  // solved it (its warm start): the same optimum, each law still a strict bounded law.
  const std::size_t T = live_choices_;
  std::size_t prev = 0;
  for (std::size_t i = 0; i < law_count_; ++i) {
    std::size_t l = 0;  // i's bits reversed: choice c is bit T - 1 - c of i, bit c of l
    for (std::size_t c = 0; c < T; ++c) l |= ((i >> (T - 1 - c)) & 1U) << c;
    Law& law = laws_[l];
    ActiveSet& set = law.set;
    set.beginSolve();
    std::size_t first = 0;  // the first choice whose state is not the one restored
    std::size_t start = 0;  // the first level to solve
    if (i == 0) {
      law_cascade_.reset();
    } else {
      std::size_t t = 0;
      while (((i >> t) & 1U) == 0) ++t;
      const std::size_t c = T - 1 - t;
      const ForkState& f = fork_states_[c];
      start = law.forks[c];
      law_cascade_.copyStateFrom(f.cascade);
      set.copyLevels(laws_[prev].set, static_cast<Index>(start));
      set.addChanges(f.changes);
      set.addPasses(f.passes);
      if (!f.converged) set.markNotConverged();
      if (f.held) set.markHeld();
      for (std::size_t k = 0; k < start; ++k) {
        law.ranks[k] = laws_[prev].ranks[k];
        law.nullspaces[k] = laws_[prev].nullspaces[k];
      }
      first = c + 1;
    }
    law_cascade_.setBox(&lower_, &upper_, &set);
    for (std::size_t k = start;; ++k) {
      for (; first < T && law.forks[first] <= k; ++first) {
        ForkState& f = fork_states_[first];
        f.cascade.copyStateFrom(law_cascade_);
        f.changes = set.changes();
        f.passes = set.passes();
        f.converged = set.converged();
        f.held = set.held();
      }
      if (k == law.levels.size()) break;
      law.ranks[k] = addLevel(law_cascade_, *law.levels[k]);
      law.nullspaces[k] = law_cascade_.nullspaceDim();
    }
    law_cascade_.finishLevels();
    law_cascade_.setBox(nullptr, nullptr, nullptr);
    law.qdot = law_cascade_.qdot();
    out.noalias() += law.weight * law.qdot;
    changes_ += set.changes();
    if (law.weight > laws_[heaviest_].weight) heaviest_ = l;
    prev = l;
  }
  // Round-off of the blend must not leave the box.
  out = out.cwiseMax(lower_).cwiseMin(upper_);
  saturation_ = laws_[heaviest_].set.saturation();
  any_saturated_ = false;
  for (std::size_t l = 0; l < law_count_; ++l) {
    if (laws_[l].weight > 0.0 || !splits_.empty())
      any_saturated_ = any_saturated_ || !laws_[l].set.saturation().empty();
  }
  // Compatibility of the swaps under test: the bounded laws of both orders must agree.
  judgeSplits(laws_, law_count_);
  diagnoseLaws(laws_, law_count_, heaviest_, out);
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
