#include "blend.hpp"

#include <algorithm>

#include "impl.hpp"

namespace smoothstack::detail {

void Blend::clear() {
  slots_.clear();
  levels_.clear();
  reported_.clear();
}

void Blend::reserve(std::size_t levels) {
  // A slot holds at most two alternatives of two levels, or a direct blend's two stacks.
  slots_.reserve(levels);
  levels_.reserve(2 * levels);
  reported_.reserve(levels);
}

void Blend::add(const BlendLevel& level) {
  BlendSlot s;
  s.begin = levels_.size();
  s.first = 1;
  slots_.push_back(s);
  levels_.push_back(level);
}

void Blend::beginChoice(double first_weight, double second_weight, bool rejoins, Transition* test) {
  BlendSlot s;
  s.begin = levels_.size();
  s.choice = true;
  s.first_weight = first_weight;
  s.second_weight = second_weight;
  s.rejoins = rejoins;
  s.test = test;
  slots_.push_back(s);
}

void Blend::addAlternativeLevel(bool second, const BlendLevel& level) {
  BlendSlot& s = slots_.back();
  levels_.push_back(level);
  (second ? s.second : s.first) += 1;
}

std::size_t Blend::forks(bool bounded) const {
  std::size_t n = 0;
  const std::size_t end = bounded ? slots_.size() : (slots_.empty() ? 0 : slots_.size() - 1);
  for (std::size_t i = 0; i < end; ++i) n += slots_[i].choice && (bounded || !slots_[i].rejoins);
  return n;
}

Transition* transitionOf(std::vector<Transition>& transitions, const Task* t) {
  for (Transition& tr : transitions) {
    if (tr.task == t || tr.lower == t || tr.kind == TransitionKind::Direct) return &tr;
  }
  return nullptr;
}

double contributionWeight(const Transition* tr, Profile profile) {
  if (tr && tr->kind == TransitionKind::Activation) return profileValue(profile, tr->progress);
  if (tr && tr->kind == TransitionKind::Deactivation)
    return 1.0 - profileValue(profile, tr->progress);
  return 1.0;
}

namespace {
bool contains(const std::vector<Task*>& list, const Task* t) {
  return std::find(list.begin(), list.end(), t) != list.end();
}
}  // namespace

void plan(const PlanInput& in, Blend& out) {
  out.clear();
  const std::vector<Task*>& levels = in.levels;
  const bool activation = in.method == Method::Activation;

  // The direct blend (a replacement, or the direct strategy): one choice between the two
  // whole stacks, (1 - alpha) q̇[from] + alpha q̇[to]. Diagnostics rows: the tasks of the new
  // stack, then those only in the old one.
  for (const Transition& tr : in.transitions) {
    if (tr.kind != TransitionKind::Direct) continue;
    const double alpha = profileValue(in.profile, tr.progress);
    out.beginChoice(1.0 - alpha, alpha, true, nullptr);
    Index row = static_cast<Index>(tr.to.size());
    for (Task* t : tr.from) {
      const bool kept = contains(tr.to, t);
      out.addAlternativeLevel(false, {t, 1.0, nullptr, 0.0, kept ? -1 : row, -1});
      if (!kept) ++row;
    }
    for (std::size_t i = 0; i < tr.to.size(); ++i) {
      out.addAlternativeLevel(true, {tr.to[i], 1.0, nullptr, 0.0, static_cast<Index>(i), -1});
      out.reported().push_back(tr.to[i]);
    }
    for (Task* t : tr.from) {
      if (!contains(tr.to, t)) out.reported().push_back(t);
    }
    return;
  }

  for (std::size_t i = 0; i < levels.size(); ++i) {
    Task* t = levels[i];
    const Index row = static_cast<Index>(i);
    out.reported().push_back(t);
    Transition* tr = transitionOf(in.transitions, t);
    if (tr && tr->kind == TransitionKind::Swap && tr->task == t && i + 1 < levels.size()) {
      Task* low = levels[i + 1];
      out.reported().push_back(low);
      const double alpha = profileValue(in.profile, tr->progress);
      const bool tested = tr->test.pending;
      if (!activation || tested) {
        // Eq. 18: (1 - alpha) q̇[t|low] + alpha q̇[low|t]. Both orders hold the same rows, so
        // the levels below see the same null space in either (the choice rejoins). A swap
        // under test shows both orders to the test (at its first step, alpha = 0).
        out.beginChoice(1.0 - alpha, alpha, true, tested ? tr : nullptr);
        out.addAlternativeLevel(false, {t, 1.0, nullptr, 0.0, row, -1});
        out.addAlternativeLevel(false, {low, 1.0, nullptr, 0.0, row + 1, -1});
        out.addAlternativeLevel(true, {low, 1.0, nullptr, 0.0, row + 1, -1});
        out.addAlternativeLevel(true, {t, 1.0, nullptr, 0.0, row, -1});
      } else if (alpha > 0.0 && alpha < 1.0) {
        // Eq. 15/16 (the activation method, a baseline): one level [(1-a) J_t; a J_low].
        out.add({t, 1.0 - alpha, low, alpha, row, row + 1});
      } else {
        // Its ends: one strict order (alpha rounded to 1 before the end: the swapped one).
        const bool swapped = alpha >= 1.0;
        out.add({swapped ? low : t, 1.0, nullptr, 0.0, swapped ? row + 1 : row, -1});
        out.add({swapped ? t : low, 1.0, nullptr, 0.0, swapped ? row : row + 1, -1});
      }
      ++i;
      continue;
    }
    const double weight = contributionWeight(tr, in.profile);
    if (weight >= 1.0) {
      out.add({t, 1.0, nullptr, 0.0, row, -1});
    } else if (activation) {
      // Eq. 15 with one task: its rows scaled by the weight (a jump at 0+ when undamped).
      out.add({t, weight, nullptr, 0.0, row, -1});
    } else {
      // Eq. 19, and its extension above other levels (docs/architecture.md, "Levels below a
      // level being (de)activated"): weight q̇[with it] + (1 - weight) q̇[without it], two
      // strict laws; at the bottom, the level's contribution weighted by the weight.
      out.beginChoice(weight, 1.0 - weight, false, nullptr);
      out.addAlternativeLevel(false, {t, 1.0, nullptr, 0.0, row, -1});
    }
  }
}

}  // namespace smoothstack::detail
