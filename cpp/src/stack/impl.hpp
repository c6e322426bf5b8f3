// The Stack's internals (not installed). The files of cpp/src/stack/ implement this class
// along its stages: requests (stack.cpp), the step pipeline (step.cpp), the schedule
// (schedule.cpp), the blend of a step (blend.cpp), its two evaluators (evaluate.cpp,
// evaluate_bounded.cpp) and the compatibility test of a swap (compatibility.cpp).
#pragma once

#include <algorithm>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "blend.hpp"
#include "smoothstack/cascade.hpp"
#include "smoothstack/inequality_cascade.hpp"
#include "smoothstack/solver.hpp"
#include "smoothstack/stack.hpp"

namespace smoothstack::detail {

// Progress this close to 0 or 1 ends a transition.
constexpr double kEnd = 1e-9;
// Levels being (de)activated above others, at most: each doubles the cost of the levels below
// it (blend method); past this bound, an activation waits at the bottom.
constexpr std::size_t kMaxForks = 3;
// Bound of the step's skip loop and of reconcile's planning loop: each pass of either makes
// progress (a skipped swap ends a transition; a planning pass starts one), so they end long
// before; reaching it is a bug, reported as NumericalError.
constexpr int kMaxPasses = 4096;

/// What the compatibility test of a swap decided (the weakest over the branches it is met in).
enum class Verdict { Swap, DeactivateInPlace, Skip };

/// The compatibility test of a swap (Section IV-C), made at its first evaluation.
struct SwapTest {
  bool pending = false;               ///< to be made at the next evaluation
  Verdict verdict = Verdict::Swap;    ///< valid once made
  Verdict unbounded = Verdict::Swap;  ///< that of the unbounded laws (bounded steps)
  bool skip = false;                  ///< swap at once (the orders give the same law)
  bool in_place = false;              ///< deactivate the upper task where it is instead
};

/// An elementary transition under way; its kind says which fields it uses.
struct Transition {
  explicit Transition(TransitionKind k) : kind(k) {}
  TransitionKind kind;
  /// Activation, Deactivation: the level. Swap: the upper level at the start.
  Task* task = nullptr;
  /// Swap: the lower level at the start.
  Task* lower = nullptr;
  /// Swap: its compatibility test.
  SwapTest test;
  /// Direct: the stack it blends from and the one it blends to.
  std::vector<Task*> from, to;
  // Its clock: progress in [0, 1], moved by direction * dt / duration at each step.
  double progress = 0.0;
  double progress_used = 0.0;  ///< used by the last evaluation (what the accessors report)
  int direction = 1;           ///< +1 forward, -1 reversing
  double duration = 0.0;
  double start_time = 0.0;
  bool reversed = false;
};

class StackImpl {
 public:
  StackImpl(Index nv, StackOptions options);

  struct Request {
    Operation op;
    TaskPtr task;
    std::string name;
    std::string other;
    Index level = 0;
    double duration = 0.0;
    bool moved_kinematics = false;  // this step updated the task's robot (undone on failure)
  };
  /// A task requested or still in the stack.
  struct RegistryEntry {
    TaskPtr task;
    double duration;                 // duration of the last operation naming it
    std::uint64_t seq;               // order of that operation
    bool moved_kinematics = false;   // this step updated the task's robot (undone on failure)
    bool failed = false;             // its evaluation failed at this step (it is leaving)
    const Task* replaces = nullptr;  // the level this task was requested in place of
  };
  /// A task physically in the stack, by name (the requesters' duplicate check).
  struct PresentTask {
    std::string name;
    const Task* task;
  };

  // --- requests (any thread; stack.cpp) ------------------------------------------------
  double checkedDuration(std::optional<double> d) const;
  Index requestedIndex(const std::string& name) const;  // -1 if absent
  void checkNewTask(const TaskPtr& task) const;
  void enqueue(Request r) { pending_.push_back(std::move(r)); }

  // --- the step (step.cpp) ---------------------------------------------------------------
  const VectorXd& step(double dt, const Eigen::Ref<const VectorXd>* q);
  void validateTasks(const Eigen::Ref<const VectorXd>* q);
  void computeBounds(double dt, const Eigen::Ref<const VectorXd>* q);
  bool applyTests();  // compatible swaps found by the evaluation, done at once; any?

  // --- the schedule (schedule.cpp) -------------------------------------------------------
  void applyRequest(const Request& r);
  void advance(double dt);
  void finishDue();
  void finish(std::size_t index, bool forward);
  void startTransition(Transition tr, Index level);
  void reconcile();
  bool replacementsPending(std::vector<Task*>* to);
  std::size_t forkCount() const;
  Transition* transitionOf(const Task* t);
  const Transition* transitionOf(const Task* t) const;
  bool inTarget(const Task* t) const;
  Index desiredRank(const Task* t) const;
  Index levelIndex(const Task* t) const;
  RegistryEntry* registered(const Task* t);
  double durationFor(const Task* a, const Task* b = nullptr);
  bool inUse(const Task* t) const;  // requested, in the stack, or used by a transition
  void releaseIfGone(Task* t);
  void forget(const Task* t);           // replacements waiting for t wait no more
  bool requested(const Task* t) const;  // in the requested order this step leads to
  void dropFailed(Task* t);
  void log(EventKind kind, const Task* t, const Task* other, Index level, double duration);
  void record(Event ev);  // every event goes through here: the log's bound
  void syncPresent();

  // --- evaluation (evaluate.cpp, evaluate_bounded.cpp, compatibility.cpp) ----------------
  void evaluate();
  Index addLevel(Cascade& c, const BlendLevel& level, double weight = 1.0, bool damped = true);
  void addLevels(Cascade& c, std::size_t begin, std::size_t count, bool diagnose);
  double damping(const Task* t) const { return t->damping().value_or(options_.damping); }
  // affine
  void sizeForks(const Blend& b);
  void walk(std::size_t slot, std::size_t depth, std::size_t forks_above);
  void evaluateChoice(Cascade& c, const BlendSlot& slot, bool last);
  Verdict orderVerdict(double difference) const;  // Skip if the orders' laws agree
  void reportResiduals(const VectorXd& qdot);     // each reported row's ||J qdot - ref||
  bool undampedBelow(std::size_t slot) const;     // a level below this slot is undamped
  bool fades() const { return options_.null_space_fade > 0.0; }  // the fading null space
  bool fadedChoice(const BlendSlot& slot) const;  // its alternatives may hand down different
                                                  // faded null spaces (null_space_fade)
  Cascade& cascadeAt(std::size_t depth) { return depth == 0 ? cascade_ : forks_[depth - 1]; }
  // bounded
  void evaluateBounded();
  void boxCascades(bool on);  // every cascade of the walk in bounded mode, or none
  void inheritBox(Cascade& to, const Cascade& from);
  void countBoxed(const Cascade& done);
  /// Law l of this step's blend: its levels, in order, and for each live choice the level its
  /// slot starts at (forks, if given); returns its weight.
  double lawOf(std::size_t l, bool for_test, std::vector<const BlendLevel*>& levels,
               std::vector<std::size_t>* forks) const;
  /// The swaps under test, each with the bit of its choice in the law index (splits_).
  void collectSplits();
  // inequalities (evaluate_inequality.cpp)
  bool blendHasInequalities() const;
  void evaluateInequality();
  // The inequality evaluator, over the first `count` of its laws (each
  // with levels, ranks, nullspaces, qdot): the verdict of the swaps under test (the laws of
  // both orders must agree), and each row's diagnostics from the heaviest law holding it.
  template <class LawT>
  void judgeSplits(const std::vector<LawT>& laws, std::size_t count);
  template <class LawT>
  void diagnoseLaws(const std::vector<LawT>& laws, std::size_t count, std::size_t heaviest,
                    const VectorXd& qdot);
  // compatibility
  Verdict dampedVerdict(const BlendSlot& slot, bool bottom, const VectorXd& damped_first,
                        const VectorXd& damped_second);
  void undampedOrders(const Cascade& c, const BlendSlot& slot);
  std::vector<BlendLaw> blendLaws() const;

  Index nv_;
  StackOptions options_;

  mutable std::mutex mutex_;  // requests
  // Requests since the last step: emptied by every step (so bounded by what callers ask
  // between two steps; a step applies them all, and their events go through the bounded log).
  std::vector<Request> pending_;
  std::vector<TaskPtr> requested_order_;  // what the requesters asked for, level 0 first
  std::vector<PresentTask> present_;

  mutable std::mutex state_mutex_;  // everything below
  std::vector<Request> processing_;
  std::vector<const Task*> requested_at_step_;  // requested_order_ when processing_ was taken
  std::vector<RegistryEntry> registry_;         // tasks requested or still present
  std::vector<Task*> target_order_;             // the requested order, on the control side
  std::vector<Task*> levels_;                   // the stack as computed, level 0 first
  std::vector<Task*> replacement_;  // reconcile's scratch: levels_ with replacements made
  std::vector<Transition> transitions_;
  std::vector<Event> events_;
  std::vector<LevelDiagnostics> diagnostics_;
  std::uint64_t seq_ = 0;
  double time_ = 0.0;
  double last_duration_ = 0.0;
  bool dirty_ = false;

  Blend blend_;             // this step's
  bool evaluated_ = false;  // a step has planned one
  Cascade cascade_;
  Cascade branch_;
  std::vector<Cascade> forks_;   // the second alternatives of the forks, per depth
  std::vector<VectorXd> saved_;  // their qdot, per fork
  VectorXd undamped_first_, undamped_second_, pair_above_;  // compatibility test
  MatrixXd pairJ_;
  VectorXd pairRef_;
  VectorXd qdot_;

  // bounds (mutex_ for the pending ones)
  bool pending_bounds_ = false;  // a setBounds/clearBounds to apply at the next step
  bool pending_has_ = false;
  VectorXd pending_lower_, pending_upper_;
  bool user_bounds_ = false;
  VectorXd user_lower_, user_upper_;
  bool bounded_ = false;  // this step
  VectorXd lower_, upper_, robot_lower_, robot_upper_;

  // The bounded walk: the active set of cascade_, branch_ and each fork's cascade (their warm
  // starts; a cascade is under the box while the walk runs).
  std::vector<ActiveSet> box_sets_;
  struct Split {
    Transition* tr;  // a swap whose compatibility is tested: laws l and l + bit differ by it
    std::size_t bit;
  };
  std::vector<Split> splits_;
  bool any_saturated_ = false;  // a bound held in the last bounded step (any of its cascades)
  // The inequality evaluator's laws (a step whose blend holds inequality rows).
  struct InequalityLaw {
    double weight = 1.0;
    std::vector<const BlendLevel*> levels;
    std::vector<Index> ranks, nullspaces;
    VectorXd qdot;
  };
  std::vector<InequalityLaw> inequality_laws_;
  InequalityCascade inequality_cascade_;
  Index changes_ = 0;
  std::vector<Saturation> saturation_;
};

template <class LawT>
void StackImpl::judgeSplits(const std::vector<LawT>& laws, std::size_t count) {
  for (const Split& sp : splits_) {
    double diff = 0.0;
    for (std::size_t l = 0; l < count; ++l) {
      if ((l / sp.bit) % 2 == 0) {
        diff = std::max(diff,
                        (laws[l].qdot - laws[l + sp.bit].qdot).template lpNorm<Eigen::Infinity>());
      }
    }
    sp.tr->test.verdict = std::min(sp.tr->test.verdict, orderVerdict(diff));
  }
}

template <class LawT>
void StackImpl::diagnoseLaws(const std::vector<LawT>& laws, std::size_t count, std::size_t heaviest,
                             const VectorXd& qdot) {
  for (LevelDiagnostics& d : diagnostics_) d = {};
  // The heaviest law is written last: a row takes its diagnostics where it has them.
  for (std::size_t pass = 0; pass < 2; ++pass) {
    for (std::size_t l = 0; l < count; ++l) {
      if ((pass == 0) == (l == heaviest)) continue;
      const LawT& law = laws[l];
      for (std::size_t k = 0; k < law.levels.size(); ++k) {
        const BlendLevel& lv = *law.levels[k];
        if (lv.entry >= 0) diagnostics_[lv.entry] = {law.ranks[k], 0.0, law.nullspaces[k]};
        if (lv.second_entry >= 0) diagnostics_[lv.second_entry] = {0, 0.0, law.nullspaces[k]};
      }
    }
  }
  reportResiduals(qdot);
}

}  // namespace smoothstack::detail
