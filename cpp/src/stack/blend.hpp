// The blend of one step as a value: the weighted strict laws the step mixes (Keith et al.
// 2011, eq. 18-19), built by plan() from the stack's levels and its transitions, and read by
// the two evaluators (evaluate.cpp: affine, evaluate_bounded.cpp: under the bounds) and by
// Stack::blend(). docs/architecture.md, "The blend of a step", lists where each rule is.
//
// The value is a sequence of slots, level 0 first. A slot is one level, or a choice between
// two alternatives, each a run of levels (a swap's two orders, a level being (de)activated
// with and without it, a direct blend's two stacks), with the weights of both. Its laws are
// every combination of the choices: the levels of the slots in order, each choice taking one
// alternative, weighted by the product of the weights taken. Nothing here allocates once the
// vectors have held the stack's size.
#pragma once

#include <cstddef>
#include <vector>

#include "smoothstack/profile.hpp"
#include "smoothstack/stack.hpp"

namespace smoothstack::detail {

struct Transition;

/// One level of a strict law: a task's rows, scaled (eq. 15's activation weight), or two tasks'
/// rows as one level [scale J_task; second_scale J_second] (eq. 15-16's activation pair).
struct BlendLevel {
  Task* task = nullptr;
  double scale = 1.0;
  Task* second = nullptr;
  double second_scale = 0.0;
  Index entry = -1;         ///< the diagnostics row it reports (-1: none)
  Index second_entry = -1;  ///< the pair's second task's row
};

/// A slot: its levels are levels[begin, begin + first) (a plain slot: one level), and for a
/// choice, the second alternative's levels[begin + first, begin + first + second).
struct BlendSlot {
  std::size_t begin = 0;
  std::size_t first = 0;
  std::size_t second = 0;
  bool choice = false;
  double first_weight = 1.0;
  double second_weight = 0.0;
  /// Both alternatives hold the same tasks, so the levels below see the same null space
  /// either way (a swap), or nothing is below (a direct blend): an affine evaluation can
  /// blend right after it and go on once.
  bool rejoins = false;
  /// A swap whose compatibility this choice tests (Section IV-C), else null.
  Transition* test = nullptr;
};

class Blend {
 public:
  void clear();
  void reserve(std::size_t levels);
  /// A plain slot.
  void add(const BlendLevel& level);
  /// A choice; its alternatives' levels follow with addAlternativeLevel, first then second.
  void beginChoice(double first_weight, double second_weight, bool rejoins, Transition* test);
  void addAlternativeLevel(bool second, const BlendLevel& level);

  const std::vector<BlendSlot>& slots() const { return slots_; }
  const std::vector<BlendLevel>& levels() const { return levels_; }
  /// The task of each diagnostics row (active()'s order).
  std::vector<const Task*>& reported() { return reported_; }
  const std::vector<const Task*>& reported() const { return reported_; }
  /// Choices that are not the last slot and do not rejoin: each doubles the evaluation of
  /// the slots below it. bounded: every choice, the last slot's included (under the box,
  /// eq. 19 forks, and so does a swap with an undamped level below it: evaluate.cpp).
  std::size_t forks(bool bounded = false) const;

 private:
  std::vector<BlendSlot> slots_;
  std::vector<BlendLevel> levels_;
  std::vector<const Task*> reported_;
};

/// What plan() reads of the stack.
struct PlanInput {
  const std::vector<Task*>& levels;      ///< the stack as computed, level 0 first
  std::vector<Transition>& transitions;  ///< under way (a tested swap gets its verdict)
  Profile profile;
  Method method;
};

/// Builds the blend of this step (blend.cpp states each rule once).
void plan(const PlanInput& in, Blend& out);

/// The transition a task takes part in, or null (while a direct blend runs: that one, for every
/// task).
Transition* transitionOf(std::vector<Transition>& transitions, const Task* t);

/// The weight of a level's contribution (eq. 19): alpha while activating, 1 - alpha while
/// deactivating, 1 otherwise.
double contributionWeight(const Transition* tr, Profile profile);

// The laws of a blend, enumerated (the bounded and the inequality evaluators, Stack::blend()).

// A choice both of whose alternatives count: it doubles the laws. Otherwise only the one
// with a positive weight is taken (a tested swap shows both orders to the test).
inline bool liveChoice(const BlendSlot& s, bool for_test) {
  return (s.first_weight > 0.0 && s.second_weight > 0.0) || (for_test && s.test);
}

// The levels of one alternative that enter a law (a level scaled by 0 is none).
template <class F>
void forLevels(const std::vector<BlendLevel>& levels, std::size_t begin, std::size_t count, F f) {
  for (std::size_t k = begin; k < begin + count; ++k) {
    const BlendLevel& l = levels[k];
    if (!l.second && !(l.scale > 0.0)) continue;
    f(l);
  }
}

// Calls f(bit, slot, second) for each choice slot, in order: the law index's bit for a live
// choice (0 for the others) and whether law `law` takes its second alternative; f(0, slot,
// false) for a plain slot.
template <class F>
void forSlots(const Blend& b, std::size_t law, bool for_test, F f) {
  std::size_t bit = 1;
  for (const BlendSlot& s : b.slots()) {
    if (!s.choice) {
      f(std::size_t{0}, s, false, 1.0);
    } else if (liveChoice(s, for_test)) {
      const bool second = (law & bit) != 0;
      f(bit, s, second, second ? s.second_weight : s.first_weight);
      bit <<= 1;
    } else {
      f(std::size_t{0}, s, !(s.first_weight > 0.0), 1.0);
    }
  }
}

inline std::size_t lawCount(const Blend& b, bool for_test) {
  std::size_t n = 1;
  for (const BlendSlot& s : b.slots()) n <<= s.choice && liveChoice(s, for_test) ? 1 : 0;
  return n;
}

}  // namespace smoothstack::detail
