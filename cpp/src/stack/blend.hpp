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
  /// the slots below it.
  std::size_t forks() const;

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

}  // namespace smoothstack::detail
