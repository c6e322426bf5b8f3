// A stack of tasks whose content and order change while the robot moves, with a
// control law that stays continuous (Keith et al. 2011, Sections IV-V, eq. 18-19).
//
// Requests (push, insert, remove, swap, move, clear) may come from any thread; they are
// validated at once against the requested order (and throw before any state changes),
// queued, and applied at the start of the next step(). The stack then plans elementary
// transitions that take its current order to the requested one:
//   * activation at the bottom: the new level's contribution weighted by alpha (eq. 19);
//   * deactivation at the bottom: the same, alpha going to 0;
//   * swap of two adjacent levels: blend of the two control laws (eq. 18), computing only
//     those two levels twice (the levels below see the same null space either way);
// composed as in the paper: an insertion is an activation then swaps upward, a removal swaps
// downward then a deactivation, a distant swap successive adjacent swaps (bubble order).
// Transitions on disjoint levels run concurrently; a transition whose levels are busy waits.
// A request that undoes a transition under way reverses it from its current alpha.
// A level being (de)activated above other levels blends the whole stack below it between
// "with" and "without" that level (docs/architecture.md, "Levels below a level being
// (de)activated"), so that qdot always stays a convex combination of strict laws.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "smoothstack/limits.hpp"
#include "smoothstack/profile.hpp"
#include "smoothstack/solver.hpp"
#include "smoothstack/task.hpp"

namespace smoothstack {

enum class Mode {
  Smooth,   ///< continuous transitions (the paper's method)
  Classic,  ///< every operation applied at once: the discontinuous reference behaviour
};

enum class Strategy {
  Sequential,  ///< adjacent swaps + bottom (de)activations: levels in between undisturbed
  Direct,      ///< one blend between the old and the new stack's laws: faster, but the
               ///< levels in between are disturbed during the blend (Section IV-C)
};

enum class Method {
  Blend,       ///< eq. 18: interpolate the control laws of both orders
  Activation,  ///< eq. 15/16: one weighted minimisation with an activation matrix (baseline)
};

/// How a level is being computed (ActiveEntry::state).
enum class EntryState {
  Active,        ///< fully in the stack
  Activating,    ///< entering at the bottom (eq. 19, weight rising to 1)
  Deactivating,  ///< leaving at the bottom (weight going to 0)
  Swapping,      ///< exchanging its priority with an adjacent level (eq. 18)
  Direct,        ///< part of a direct blend between two whole stacks
};

/// An elementary transition (TransitionInfo::kind).
enum class TransitionKind { Activation, Deactivation, Swap, Direct };

/// A request to the stack (the `other` field of a `requested` event names it).
enum class Operation { Push, Insert, Remove, Swap, Move, Clear, Replace };

/// What an Event records.
enum class EventKind {
  Requested,  ///< a request was applied (`other`: the operation)
  ActivationStarted,
  ActivationFinished,
  DeactivationStarted,
  DeactivationFinished,
  SwapStarted,
  SwapFinished,
  SwapSkipped,  ///< compatible tasks swapped at once (Section IV-C)
  DirectStarted,
  DirectFinished,
  Cancelled,  ///< a reversed transition came back to its start
  Reversed,   ///< a transition started running backwards (undoing itself)
  Dropped,    ///< a failing task left at once (no continuous law to leave by)
};

/// The settings of a Stack; their defaults are the library's (Python reads them from here).
struct StackOptions {
  double duration = 0.3;  ///< default transition duration [s]
  Profile profile = Profile::Smoothstep;
  Mode mode = Mode::Smooth;
  Strategy strategy = Strategy::Sequential;
  Method method = Method::Blend;
  double damping = SolverOptions{}.damping;  ///< delta of eq. 7-8 for tasks without their own
  double rank_threshold = SolverOptions{}.rank_threshold;  ///< see HierarchicalSolver
  /// K of the fading null space of the damped levels (SolverOptions::null_space_fade; 0: off).
  /// Not yet with tasks that have inequality rows (push refuses them).
  double null_space_fade = SolverOptions{}.null_space_fade;
  bool skip_compatible = true;  ///< swap compatible tasks at once (Section IV-C)
  /// ||qdot[i|j] - qdot[j|i]||_inf [rad/s] under which a swap is skipped; with damping, the
  /// undamped laws are compared (docs/architecture.md, "Compatible swaps and damping").
  double compatibility_tolerance = 1e-6;
  std::size_t max_events = 100000;  ///< event log bound (0: unbounded); the oldest half goes
  /// Enforce the joint limits of the robot the tasks read (at the q of step(dt, q), or of the
  /// robot's last update for step(dt)): bounds on qdot at
  /// level 0, above every task (velocityBounds, limits.hpp).
  bool joint_limits = true;
  // The limit settings' defaults are LimitOptions' (limits.hpp), written once there.
  double limit_margin = LimitOptions{}.margin;  ///< distance kept from the limits [rad or m]
  double limit_gain = LimitOptions{}.gain;      ///< fraction of the distance one step may cover
  double limit_acceleration = LimitOptions{}.acceleration;  ///< braking [rad/s^2]; inf: none
  LimitOptions limitOptions() const { return {limit_margin, limit_gain, limit_acceleration}; }
};

/// Something that happened in the stack, for logs and charts.
struct Event {
  double time = 0.0;  ///< stack time [s]
  EventKind kind = EventKind::Requested;
  std::string task;
  std::string other;  ///< the other task of a swap, or the operation of a request
  Index level = -1;
  double duration = 0.0;
};

/// One level of the stack as computed at the last step.
struct ActiveEntry {
  std::string name;
  Index level = 0;
  EntryState state = EntryState::Active;
  double weight = 1.0;  ///< weight of the level's contribution at the last step (eq. 19)
};

/// A transition under way.
struct TransitionInfo {
  TransitionKind kind = TransitionKind::Activation;
  std::vector<std::string> tasks;
  Index level = 0;
  double alpha = 0.0;     ///< profile(progress), as used by the last step
  double progress = 0.0;  ///< normalised time s in [0, 1], as used by the last step
  double start_time = 0.0;
  double duration = 0.0;
  bool reversed = false;  ///< running backwards (undoing itself)
};

/// One level of a law of the blend (Stack::blend): the rows of its tasks, each scaled, solved
/// as one level of the strict hierarchy with the given damping.
struct BlendLevelInfo {
  std::vector<std::string> tasks;  ///< one task, or two (an activation-method pair level)
  std::vector<double> scales;      ///< the factor of each task's rows (J and ref)
  double damping = 0.0;            ///< delta of eq. 7-8 for this level
};

/// A strict law of the last step's blend and its weight: q̇ = sum of weight * law. Under bounds
/// (joint limits), a swap above damped levels is blended where its two orders rejoin and the
/// levels below are solved once, under the bounds, from the blend: q̇ is then the sum where the
/// levels below hold the same bounds from both orders (docs/architecture.md, "Joint limits").
struct BlendLaw {
  double weight = 0.0;
  std::vector<BlendLevelInfo> levels;  ///< level 0 first
};

using TaskPtr = std::shared_ptr<Task>;

namespace detail {
class StackImpl;
}

class Stack {
 public:
  explicit Stack(Index nv, StackOptions options = {});
  ~Stack();
  Stack(const Stack&) = delete;
  Stack& operator=(const Stack&) = delete;

  // --- requests: any thread; validated now, applied at the next step -------------------
  void push(TaskPtr task, std::optional<double> duration = std::nullopt);
  void insert(TaskPtr task, Index level, std::optional<double> duration = std::nullopt);
  void remove(const std::string& name, std::optional<double> duration = std::nullopt);
  void swap(const std::string& a, const std::string& b,
            std::optional<double> duration = std::nullopt);
  void move(const std::string& name, Index level, std::optional<double> duration = std::nullopt);
  void clear(std::optional<double> duration = std::nullopt);
  /// Puts `task` at the level of the task named `name`, which leaves: a blend of the stack
  /// with `name` and the stack with `task` at that level (the levels above are the same in
  /// both, so they are undisturbed), over `duration`. It is how a rigid contact becomes a free
  /// frame (torque level: ContactTask -> ZeroForceTask, the contact force going continuously to
  /// zero) and back. The blend starts when no other transition is under way, and transitions
  /// requested meanwhile wait for it (a direct blend); replacing back while it runs reverses it
  /// from where it is. Throws UnknownTask (name), DuplicateTask, InvalidInput (duration, size).
  void replace(const std::string& name, TaskPtr task,
               std::optional<double> duration = std::nullopt);

  // --- bounds on qdot (level 0, above every task) ------------------------------------------
  /// Bounds for the steps to come (nv each, +-inf: none), applied at the next step; validated
  /// now (validateBounds). They are intersected with the robot's limits where both exist (a
  /// joint where they do not overlap keeps the robot's).
  void setBounds(const Eigen::Ref<const VectorXd>& lower, const Eigen::Ref<const VectorXd>& upper);
  /// Removes them at the next step (the robot's limits stay, if enabled).
  void clearBounds();

  // --- control loop ----------------------------------------------------------------------
  /// Applies queued requests at the current time, returns qdot for the tasks' current
  /// Jacobians and references, then advances the clock and the transitions by dt [s]. Throws
  /// (before any state change) on a bad dt or a task whose J or ref has the wrong size or is not
  /// finite. Does not allocate once the sizes are fixed, outside steps where the stack's structure
  /// changes.
  const VectorXd& step(double dt);
  /// The same, after updating at q (nq) the kinematics (robot) of every task that reads one,
  /// once per robot: the whole control cycle in one call. Throws (before any state change) on
  /// a bad q as well.
  const VectorXd& step(double dt, const Eigen::Ref<const VectorXd>& q);

  // --- state (any thread; a consistent snapshot) -----------------------------------------
  std::vector<std::string> order() const;  ///< requested priority order, level 0 first
  bool busy() const;                       ///< requests pending or transitions under way
  double time() const;
  std::vector<ActiveEntry> active() const;
  std::vector<TransitionInfo> transitions() const;
  std::vector<Event> events() const;
  void clearEvents();
  std::vector<LevelDiagnostics> diagnostics() const;  ///< per active entry, last step
  VectorXd qdot() const;                              ///< last step's output
  /// Whether the last step was bounded, and its bounds (lower, upper).
  bool bounds(VectorXd* lower, VectorXd* upper) const;
  /// The variables held at a bound at the last step (during a blend, by the levels of the
  /// first alternative of each choice and the levels below).
  std::vector<Saturation> saturation() const;
  /// Active-set changes of the last step, summed over the levels it solved under the bounds.
  Index activeSetChanges() const;
  /// The strict laws the last step blended, with their weights (summing to 1): eq. 18 for a
  /// swap, eq. 19 and its extension for a level being (de)activated, the direct blend, each
  /// law the levels of one combination of the transitions' alternatives. Laws of weight 0 are
  /// left out. Empty before the first step.
  std::vector<BlendLaw> blend() const;
  TaskPtr task(const std::string& name) const;  ///< requested or still present
  /// Names of the tasks the next step may read: requested, or still in the stack.
  std::vector<std::string> taskNames() const;
  Index nv() const;
  const StackOptions& options() const;

 private:
  std::unique_ptr<detail::StackImpl> impl_;
};

Mode modeFromString(const std::string& name);
Strategy strategyFromString(const std::string& name);
Method methodFromString(const std::string& name);
const char* toString(Mode m) noexcept;
const char* toString(Strategy s) noexcept;
const char* toString(Method m) noexcept;
// The names of the enums above as written in logs, files and Python (e.g. "swap_started").
const char* toString(EntryState s) noexcept;
const char* toString(TransitionKind k) noexcept;
const char* toString(Operation op) noexcept;
const char* toString(EventKind k) noexcept;

}  // namespace smoothstack
