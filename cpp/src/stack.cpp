#include "smoothstack/stack.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {
constexpr double kEnd = 1e-9;  // progress this close to 0 or 1 ends a transition
// Levels being (de)activated above others, at most: each doubles the cost of the levels below
// it (blend method); past this bound, an activation waits at the bottom.
constexpr std::size_t kMaxForks = 3;
}  // namespace

Mode modeFromString(const std::string& name) {
  if (name == "smooth") return Mode::Smooth;
  if (name == "classic") return Mode::Classic;
  throw InvalidInput("unknown mode '" + name + "' (expected smooth or classic)");
}
Strategy strategyFromString(const std::string& name) {
  if (name == "sequential") return Strategy::Sequential;
  if (name == "direct") return Strategy::Direct;
  throw InvalidInput("unknown strategy '" + name + "' (expected sequential or direct)");
}
Method methodFromString(const std::string& name) {
  if (name == "blend") return Method::Blend;
  if (name == "activation") return Method::Activation;
  throw InvalidInput("unknown method '" + name + "' (expected blend or activation)");
}
const char* toString(Mode m) noexcept { return m == Mode::Smooth ? "smooth" : "classic"; }
const char* toString(Strategy s) noexcept {
  return s == Strategy::Sequential ? "sequential" : "direct";
}
const char* toString(Method m) noexcept { return m == Method::Blend ? "blend" : "activation"; }
const char* toString(EntryState s) noexcept {
  static const char* names[] = {"active", "activating", "deactivating", "swapping", "direct"};
  return names[static_cast<int>(s)];
}
const char* toString(TransitionKind k) noexcept {
  static const char* names[] = {"activation", "deactivation", "swap", "direct"};
  return names[static_cast<int>(k)];
}
const char* toString(Operation op) noexcept {
  static const char* names[] = {"push", "insert", "remove", "swap", "move", "clear", "replace"};
  return names[static_cast<int>(op)];
}
const char* toString(EventKind k) noexcept {
  static const char* names[] = {"requested",
                                "activation_started",
                                "activation_finished",
                                "deactivation_started",
                                "deactivation_finished",
                                "swap_started",
                                "swap_finished",
                                "swap_skipped",
                                "direct_started",
                                "direct_finished",
                                "cancelled",
                                "reversed",
                                "dropped"};
  return names[static_cast<int>(k)];
}

Stack::Stack(Index nv, StackOptions options) : nv_(nv), options_(options) {
  checkVariables(nv);
  if (!std::isfinite(options.duration) || options.duration < 0.0) {
    throw InvalidInput("duration must be finite and >= 0, got " + std::to_string(options.duration));
  }
  if (!std::isfinite(options.damping) || options.damping < 0.0) {
    throw InvalidInput("damping must be finite and >= 0, got " + std::to_string(options.damping));
  }
  if (!std::isfinite(options.rank_threshold) || options.rank_threshold < 0.0) {
    throw InvalidInput("rank_threshold must be finite and >= 0");
  }
  if (!std::isfinite(options.compatibility_tolerance) || options.compatibility_tolerance < 0.0) {
    throw InvalidInput("compatibility_tolerance must be finite and >= 0");
  }
  validateLimitOptions(options.limitOptions());
  last_duration_ = options.duration;
  lower_.setZero(nv);
  upper_.setZero(nv);
  robot_lower_.setZero(nv);
  robot_upper_.setZero(nv);
  user_lower_.setZero(nv);
  user_upper_.setZero(nv);
  pending_lower_.setZero(nv);
  pending_upper_.setZero(nv);
  cascade_.resize(nv, 6);
  branch_.resize(nv, 6);
  pairJ_.resize(12, nv);
  pairRef_.resize(12);
  qdot_.setZero(nv);
  undamped_ab_.setZero(nv);
  undamped_ba_.setZero(nv);
  pair_above_.setZero(nv);
  saved_.assign(1, VectorXd::Zero(nv));
  transitions_.reserve(16);
  saturation_.reserve(static_cast<std::size_t>(nv));
  pending_.reserve(16);
  processing_.reserve(16);
  events_.reserve(std::min<std::size_t>(options.max_events > 0 ? options.max_events : 256, 4096));
}

Stack::~Stack() = default;

// ---------------------------------------------------------------- requests (any thread)

double Stack::checkedDuration(std::optional<double> d) const {
  if (!d) return options_.duration;
  if (!std::isfinite(*d) || *d < 0.0) {
    throw InvalidInput("duration must be finite and >= 0, got " + std::to_string(*d));
  }
  return *d;
}

Index Stack::requestedIndex(const std::string& name) const {
  for (std::size_t i = 0; i < requested_.size(); ++i) {
    if (requested_[i]->name() == name) return static_cast<Index>(i);
  }
  return -1;
}

void Stack::checkNewTask(const TaskPtr& task) const {
  if (!task) throw InvalidInput("task is null");
  if (task->cols() != nv_) {
    throw InvalidInput("task '" + task->name() + "': J has " + std::to_string(task->cols()) +
                       " columns, the stack has nv = " + std::to_string(nv_));
  }
  if (requestedIndex(task->name()) >= 0) {
    throw DuplicateTask("task '" + task->name() + "' is already in the stack");
  }
  for (const Present& p : present_) {
    // The same object may come back while it is being removed (that reverses the removal);
    // another task of the same name may not.
    if (p.name == task->name() && p.task != task.get()) {
      throw DuplicateTask("task '" + task->name() +
                          "' is still in the stack (being removed); use another name");
    }
  }
}

void Stack::enqueue(Request r) { pending_.push_back(std::move(r)); }

void Stack::setBounds(const Eigen::Ref<const VectorXd>& lower,
                      const Eigen::Ref<const VectorXd>& upper) {
  validateBounds(lower, upper, nv_);
  std::lock_guard<std::mutex> lock(mutex_);
  pending_lower_ = lower;
  pending_upper_ = upper;
  pending_bounds_ = true;
  pending_has_ = true;
}

void Stack::clearBounds() {
  std::lock_guard<std::mutex> lock(mutex_);
  pending_bounds_ = true;
  pending_has_ = false;
}

void Stack::push(TaskPtr task, std::optional<double> duration) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double d = checkedDuration(duration);
  checkNewTask(task);
  const std::string name = task->name();
  requested_.push_back(task);
  enqueue({Op::Push, std::move(task), name, "", 0, d});
}

void Stack::insert(TaskPtr task, Index level, std::optional<double> duration) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double d = checkedDuration(duration);
  checkNewTask(task);
  const Index n = static_cast<Index>(requested_.size());
  if (level < 0 || level > n) {
    throw InvalidInput("insert level " + std::to_string(level) + " out of range [0, " +
                       std::to_string(n) + "]");
  }
  const std::string name = task->name();
  requested_.insert(requested_.begin() + level, task);
  enqueue({Op::Insert, std::move(task), name, "", level, d});
}

void Stack::remove(const std::string& name, std::optional<double> duration) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double d = checkedDuration(duration);
  const Index i = requestedIndex(name);
  if (i < 0) throw UnknownTask("no task '" + name + "' in the stack");
  requested_.erase(requested_.begin() + i);
  enqueue({Op::Remove, nullptr, name, "", i, d});
}

void Stack::swap(const std::string& a, const std::string& b, std::optional<double> duration) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double d = checkedDuration(duration);
  const Index i = requestedIndex(a);
  if (i < 0) throw UnknownTask("no task '" + a + "' in the stack");
  const Index j = requestedIndex(b);
  if (j < 0) throw UnknownTask("no task '" + b + "' in the stack");
  if (i == j) throw InvalidInput("cannot swap task '" + a + "' with itself");
  std::swap(requested_[i], requested_[j]);
  enqueue({Op::Swap, nullptr, a, b, 0, d});
}

void Stack::move(const std::string& name, Index level, std::optional<double> duration) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double d = checkedDuration(duration);
  const Index i = requestedIndex(name);
  if (i < 0) throw UnknownTask("no task '" + name + "' in the stack");
  const Index n = static_cast<Index>(requested_.size());
  if (level < 0 || level >= n) {
    throw InvalidInput("move level " + std::to_string(level) + " out of range [0, " +
                       std::to_string(n - 1) + "]");
  }
  TaskPtr t = requested_[i];
  requested_.erase(requested_.begin() + i);
  requested_.insert(requested_.begin() + level, t);
  enqueue({Op::Move, nullptr, name, "", level, d});
}

void Stack::clear(std::optional<double> duration) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double d = checkedDuration(duration);
  requested_.clear();
  enqueue({Op::Clear, nullptr, "", "", 0, d});
}

std::vector<std::string> Stack::order() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> names;
  names.reserve(requested_.size());
  for (const auto& t : requested_) names.push_back(t->name());
  return names;
}

std::vector<std::string> Stack::taskNames() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> names;
  for (const auto& t : requested_) names.push_back(t->name());
  for (const Present& p : present_) {
    if (std::find(names.begin(), names.end(), p.name) == names.end()) names.push_back(p.name);
  }
  return names;
}

TaskPtr Stack::task(const std::string& name) const {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const Index i = requestedIndex(name);
    if (i >= 0) return requested_[i];
  }
  std::lock_guard<std::mutex> lock(state_mutex_);
  for (const auto& r : registry_) {
    if (r.task->name() == name) return r.task;
  }
  throw UnknownTask("no task '" + name + "' in the stack");
}

// ---------------------------------------------------------------- control loop

const VectorXd& Stack::step(double dt) { return stepImpl(dt, nullptr); }

const VectorXd& Stack::step(double dt, const Eigen::Ref<const VectorXd>& q) {
  if (!q.allFinite()) throw InvalidInput("q contains NaN or Inf");
  return stepImpl(dt, &q);
}

const VectorXd& Stack::stepImpl(double dt, const Eigen::Ref<const VectorXd>* q) {
  if (!std::isfinite(dt) || dt < 0.0) {
    throw InvalidInput("dt must be finite and >= 0, got " + std::to_string(dt));
  }
  std::lock_guard<std::mutex> state_lock(state_mutex_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    processing_.swap(pending_);  // O(1): step never waits on requesters for long
  }
  // The kinematics every task reads, once per step: a robot shared by several tasks skips
  // the repeated update (its update() returns at once for the q it already has).
  auto updateKinematics = [&](const Task& t) {
    Kinematics* k = t.kinematics();
    if (!k) return false;
    if (q->size() != k->nq()) {
      throw InvalidInput("q has " + std::to_string(q->size()) + " entries, the robot of task '" +
                         t.name() + "' has nq = " + std::to_string(k->nq()));
    }
    return k->update(*q);
  };
  for (auto& r : registry_) r.moved_kinematics = false;
  for (auto& r : processing_) r.moved_kinematics = false;
  // Validate every task the step may read before anything changes.
  auto check = [&](Task& t) {
    t.update(time_);
    const MatrixXd& J = t.jacobian();
    const VectorXd& ref = t.reference();
    if (J.rows() != t.rows() || J.cols() != nv_ || ref.size() != t.rows()) {
      throw InvalidInput("task '" + t.name() + "': J is " + std::to_string(J.rows()) + " x " +
                         std::to_string(J.cols()) + " and ref has " + std::to_string(ref.size()) +
                         " entries, expected " + std::to_string(t.rows()) + " x " +
                         std::to_string(nv_));
    }
    if (!J.allFinite() || !ref.allFinite()) {
      throw InvalidInput("task '" + t.name() + "': J or ref contains NaN or Inf");
    }
  };
  try {
    if (q) {
      for (auto& r : registry_) r.moved_kinematics = updateKinematics(*r.task);
      for (auto& r : processing_) {
        if (r.task) r.moved_kinematics = updateKinematics(*r.task);
      }
    }
    for (auto& r : registry_) {
      r.failed = false;
      try {
        check(*r.task);
      } catch (const std::exception&) {
        // A task that can no longer be evaluated must not jam the stack once its removal is
        // requested: it leaves at this step (see dropFailed). Any other task's failure fails
        // the step, with nothing changed.
        if (requested(r.task.get())) throw;
        r.failed = true;
      }
    }
    for (auto& r : processing_) {
      if (r.task && !registered(r.task.get())) check(*r.task);  // updated once per step
    }
  } catch (...) {
    // Nothing may change when a step fails: the robots go back to their last kinematics too.
    for (auto& r : registry_) {
      if (r.moved_kinematics) r.task->kinematics()->revert();
    }
    for (auto& r : processing_) {
      if (r.moved_kinematics) r.task->kinematics()->revert();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    pending_.insert(pending_.begin(), processing_.begin(), processing_.end());
    processing_.clear();
    throw;
  }

  // The step computes qdot at time_ (the requests are applied, and logged, at that time),
  // then the clock and the transitions advance by dt for the next step.
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pending_bounds_) {
      user_bounds_ = pending_has_;
      if (pending_has_) {
        user_lower_ = pending_lower_;
        user_upper_ = pending_upper_;
      }
      pending_bounds_ = false;
    }
  }
  finishDue();
  for (const Request& r : processing_) applyRequest(r);
  if (!processing_.empty()) dirty_ = true;
  processing_.clear();
  for (std::size_t i = 0; i < registry_.size();) {
    if (registry_[i].failed && !inTarget(registry_[i].task.get())) {
      dropFailed(registry_[i].task.get());  // may erase registry_[i]
    } else {
      ++i;
    }
  }
  // After the requests: a task pushed at this step brings its robot's limits already.
  computeBounds(dt, q);
  for (int guard = 0; guard < 4096; ++guard) {
    if (dirty_) reconcile();
    evaluate();
    // Compatible swaps found during the evaluation are done at once (Section IV-C); the
    // stack is then planned and evaluated again in the same step.
    bool skipped = false;
    for (std::size_t i = 0; i < transitions_.size();) {
      Transition& tr = transitions_[i];
      if (tr.skip || tr.in_place) {
        Task* a = tr.a;
        Task* b = tr.b;
        const bool in_place = tr.in_place;
        log(EventKind::SwapSkipped, a, b, entryIndex(a), 0.0);
        transitions_.erase(transitions_.begin() + static_cast<std::ptrdiff_t>(i));
        if (in_place) {
          // Damped compatible tasks: the task being removed leaves from where it is; at
          // alpha = 0 the law is the one just computed (no jump).
          Transition d{TransitionKind::Deactivation};
          d.a = a;
          d.duration = durationFor(a);
          startTransition(std::move(d), entryIndex(a));
        } else {
          std::swap(entries_[entryIndex(a)], entries_[entryIndex(b)]);
        }
        skipped = true;
      } else {
        ++i;
      }
    }
    if (!skipped) break;
    dirty_ = true;
  }
  if (!cascade_.qdot().allFinite()) {
    throw NumericalError("the solve produced a non-finite qdot (check the tasks' scaling)");
  }
  qdot_ = cascade_.qdot();
  time_ += dt;
  advance(dt);
  syncPresent();
  return qdot_;
}

void Stack::replace(const std::string& name, TaskPtr task, std::optional<double> duration) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double d = checkedDuration(duration);
  const Index i = requestedIndex(name);
  if (i < 0) throw UnknownTask("no task '" + name + "' in the stack");
  checkNewTask(task);
  const std::string new_name = task->name();
  requested_[i] = task;
  enqueue({Op::Replace, std::move(task), new_name, name, i, d});
}

void Stack::applyRequest(const Request& r) {
  const std::uint64_t seq = ++seq_;
  auto touch = [&](Task* t) {
    if (Registered* reg = registered(t)) {
      reg->duration = r.duration;
      reg->seq = seq;
    }
  };
  auto find = [&](const std::string& name) -> Task* {
    for (Task* t : target_) {
      if (t->name() == name) return t;
    }
    return nullptr;
  };
  auto enroll = [&](const TaskPtr& task) {
    if (registered(task.get())) return;
    registry_.push_back({task, r.duration, seq});
    Index max_rows = 0;
    for (const auto& reg : registry_) max_rows = std::max(max_rows, reg.task->rows());
    // Twice the largest task: the activation method solves two tasks as one level.
    cascade_.reserveRows(2 * max_rows);
    branch_.reserveRows(2 * max_rows);
    if (pairJ_.rows() < 2 * max_rows) {
      pairJ_.resize(2 * max_rows, nv_);
      pairRef_.resize(2 * max_rows);
    }
  };
  Event ev{time_, EventKind::Requested, r.name, toString(r.op), -1, r.duration};
  last_duration_ = r.duration;
  switch (r.op) {
    case Op::Push:
    case Op::Insert: {
      Task* t = r.task.get();
      enroll(r.task);
      touch(t);
      const Index level = r.op == Op::Push
                              ? static_cast<Index>(target_.size())
                              : std::min<Index>(r.level, static_cast<Index>(target_.size()));
      target_.insert(target_.begin() + level, t);
      ev.level = level;
      break;
    }
    case Op::Remove: {
      Task* t = find(r.name);
      if (t) {
        touch(t);
        ev.level = std::find(target_.begin(), target_.end(), t) - target_.begin();
        target_.erase(std::find(target_.begin(), target_.end(), t));
      }
      break;
    }
    case Op::Swap: {
      Task* a = find(r.name);
      Task* b = find(r.other);
      ev.task = r.name + "," + r.other;
      if (a && b) {
        touch(a);
        touch(b);
        std::iter_swap(std::find(target_.begin(), target_.end(), a),
                       std::find(target_.begin(), target_.end(), b));
      }
      break;
    }
    case Op::Move: {
      Task* t = find(r.name);
      if (t) {
        touch(t);
        target_.erase(std::find(target_.begin(), target_.end(), t));
        const Index level = std::min<Index>(r.level, static_cast<Index>(target_.size()));
        target_.insert(target_.begin() + level, t);
        ev.level = level;
      }
      break;
    }
    case Op::Clear:
      for (Task* t : target_) touch(t);
      target_.clear();
      break;
    case Op::Replace: {
      Task* t = r.task.get();
      Task* old = find(r.other);
      ev.task = r.other + "," + r.name;
      enroll(r.task);
      touch(t);
      if (old) {
        touch(old);
        const auto it = std::find(target_.begin(), target_.end(), old);
        ev.level = it - target_.begin();
        *it = t;
        registered(t)->replaces = old;
      } else {  // not reached: the requested order had it; an insertion at its level then
        const Index level = std::min<Index>(r.level, static_cast<Index>(target_.size()));
        target_.insert(target_.begin() + level, t);
        ev.level = level;
      }
      break;
    }
  }
  record(std::move(ev));
  // Tasks neither requested nor present any more (e.g. pushed then removed before a step).
  for (std::size_t i = 0; i < registry_.size();) {
    Task* t = registry_[i].task.get();
    if (!inUse(t)) {
      forget(t);
      registry_.erase(registry_.begin() + static_cast<std::ptrdiff_t>(i));
    } else {
      ++i;
    }
  }
}

void Stack::advance(double dt) {
  if (dt <= 0.0) return;
  for (Transition& tr : transitions_) {
    tr.s = std::clamp(tr.s + tr.dir * dt / tr.duration, 0.0, 1.0);
  }
}

void Stack::finishDue() {
  for (std::size_t i = 0; i < transitions_.size();) {
    Transition& tr = transitions_[i];
    if (tr.dir > 0 && tr.s >= 1.0 - kEnd) {
      finish(i, true);
    } else if (tr.dir < 0 && tr.s <= kEnd) {
      finish(i, false);
    } else {
      ++i;
    }
  }
}

void Stack::finish(std::size_t index, bool forward) {
  Transition tr = std::move(transitions_[index]);
  transitions_.erase(transitions_.begin() + static_cast<std::ptrdiff_t>(index));
  dirty_ = true;
  const double elapsed = time_ - tr.start_time;
  switch (tr.kind) {
    case TransitionKind::Activation:
      if (forward) {
        log(EventKind::ActivationFinished, tr.a, nullptr, entryIndex(tr.a), elapsed);
      } else {
        log(EventKind::Cancelled, tr.a, nullptr, entryIndex(tr.a), elapsed);
        entries_.erase(entries_.begin() + entryIndex(tr.a));
        releaseIfGone(tr.a);
      }
      break;
    case TransitionKind::Deactivation:
      if (forward) {
        log(EventKind::DeactivationFinished, tr.a, nullptr, entryIndex(tr.a), elapsed);
        entries_.erase(entries_.begin() + entryIndex(tr.a));
        releaseIfGone(tr.a);
      } else {
        log(EventKind::Cancelled, tr.a, nullptr, entryIndex(tr.a), elapsed);
      }
      break;
    case TransitionKind::Swap:
      if (forward) {
        const Index ia = entryIndex(tr.a);
        const Index ib = entryIndex(tr.b);
        std::swap(entries_[ia], entries_[ib]);
        log(EventKind::SwapFinished, tr.a, tr.b, std::min(ia, ib), elapsed);
      } else {
        log(EventKind::Cancelled, tr.a, tr.b, entryIndex(tr.a), elapsed);
      }
      break;
    case TransitionKind::Direct:
      if (forward) {
        entries_ = tr.to;
        for (Task* t : tr.to) {
          if (Registered* reg = registered(t)) reg->replaces = nullptr;
        }
        log(EventKind::DirectFinished, nullptr, nullptr, -1, elapsed);
        for (Task* t : tr.from) releaseIfGone(t);
      } else {
        entries_ = tr.from;
        log(EventKind::Cancelled, nullptr, nullptr, -1, elapsed);
        for (Task* t : tr.to) releaseIfGone(t);
      }
      break;
  }
}

bool Stack::startTransition(Transition tr, Index level) {
  tr.start_time = time_;
  const bool instant = options_.mode == Mode::Classic || tr.duration <= 0.0;
  static const EventKind started[] = {EventKind::ActivationStarted, EventKind::DeactivationStarted,
                                      EventKind::SwapStarted, EventKind::DirectStarted};
  log(started[static_cast<int>(tr.kind)], tr.a, tr.b, level, instant ? 0.0 : tr.duration);
  if (tr.kind == TransitionKind::Activation) entries_.push_back(tr.a);
  if (instant) {
    tr.s = 1.0;
    transitions_.push_back(std::move(tr));
    finish(transitions_.size() - 1, true);
  } else {
    transitions_.push_back(std::move(tr));
  }
  return true;
}

void Stack::reconcile() {
  dirty_ = false;
  for (int guard = 0; guard < 4096; ++guard) {
    bool changed = false;
    // 1. Transitions that now go against the requested order run backwards from where
    //    they are (no jump: alpha is continuous).
    for (Transition& tr : transitions_) {
      bool want_forward = true;
      switch (tr.kind) {
        case TransitionKind::Activation:
          // Undone from where it is. Above other levels, the blend method blends them between
          // the stacks with and without it (evaluateFrom), so the level can vanish without a
          // jump; the activation method would give their null space one: there the level
          // finishes its activation and is removed the normal way.
          want_forward = inTarget(tr.a) || (options_.method == Method::Activation &&
                                            entryIndex(tr.a) + 1 != Index(entries_.size()));
          break;
        case TransitionKind::Deactivation:
          want_forward = !inTarget(tr.a);
          break;
        case TransitionKind::Swap:
          want_forward = desiredRank(tr.b) < desiredRank(tr.a);
          break;
        case TransitionKind::Direct:
          want_forward = !(target_ == tr.from);
          break;
      }
      const int dir = want_forward ? 1 : -1;
      if (dir != tr.dir) {
        tr.dir = dir;
        tr.reversed = dir < 0;
        log(EventKind::Reversed, tr.a, tr.b, tr.a ? entryIndex(tr.a) : -1, tr.duration);
      }
    }
    if (options_.strategy == Strategy::Direct && options_.mode == Mode::Smooth) {
      if (transitions_.empty() && entries_ != target_) {
        Transition tr{TransitionKind::Direct};
        tr.from = entries_;
        tr.to = target_;
        tr.duration = last_duration_;
        startTransition(std::move(tr), -1);
        changed = true;
      }
      if (!changed) break;
      continue;
    }
    // A direct blend (a replacement) sets the whole stack when it ends: nothing else starts
    // meanwhile (it could not be carried into the stack it ends with).
    if (std::any_of(transitions_.begin(), transitions_.end(),
                    [](const Transition& t) { return t.kind == TransitionKind::Direct; })) {
      break;
    }
    // 2. Replacements: one direct blend from the stack as it is to the same stack with each
    //    replaced level's new task, once no other transition runs (until then, nothing else
    //    starts, so the replacement is not postponed indefinitely).
    if (replacementsPending(&replacement_)) {
      if (!transitions_.empty()) break;
      Transition tr{TransitionKind::Direct};
      tr.from = entries_;
      tr.to = replacement_;
      tr.duration = 0.0;
      for (std::size_t i = 0; i < entries_.size(); ++i) {
        if (entries_[i] != replacement_[i]) tr.duration = durationFor(replacement_[i], entries_[i]);
      }
      startTransition(std::move(tr), -1);
      continue;
    }
    auto idle = [&](const Task* t) { return transitionOf(t) == nullptr; };
    // 2a. Deactivation of the lowest level, if it is no longer requested.
    if (!entries_.empty()) {
      Task* last = entries_.back();
      if (idle(last) && !inTarget(last)) {
        Transition tr{TransitionKind::Deactivation};
        tr.a = last;
        tr.duration = durationFor(last);
        startTransition(std::move(tr), static_cast<Index>(entries_.size()) - 1);
        changed = true;
      }
    }
    // 2b. Adjacent swaps of idle levels that are in the wrong order (bubble order: the
    //     fewest adjacent swaps, disjoint pairs concurrently).
    for (std::size_t i = 0; i + 1 < entries_.size();) {
      Task* up = entries_[i];
      Task* low = entries_[i + 1];
      if (idle(up) && idle(low) && desiredRank(low) < desiredRank(up)) {
        Transition tr{TransitionKind::Swap};
        tr.a = up;
        tr.b = low;
        tr.duration = durationFor(up, low);
        tr.check_compat = options_.skip_compatible;
        startTransition(std::move(tr), static_cast<Index>(i));
        changed = true;
        i += 2;
      } else {
        ++i;
      }
    }
    // 2c. Activation at the bottom of requested tasks not yet in the stack; not below a
    //     level being removed. Below one being added, the evaluation blends the new level
    //     (and everything below the one being added) between the stacks with and without
    //     that one (evaluateFrom); a bounded number of such levels, then it waits.
    for (Task* t : target_) {
      if (entryIndex(t) >= 0) continue;
      if (!entries_.empty()) {
        const Transition* tr = transitionOf(entries_.back());
        if (tr && tr->kind == TransitionKind::Deactivation) break;
        if (tr && tr->kind == TransitionKind::Activation && options_.method == Method::Blend &&
            forkCount() >= kMaxForks) {
          break;
        }
      }
      Transition tr{TransitionKind::Activation};
      tr.a = t;
      tr.duration = durationFor(t);
      startTransition(std::move(tr), static_cast<Index>(entries_.size()));
      changed = true;
    }
    if (!changed) break;
  }
  sizeForks();
}

bool Stack::replacementsPending(std::vector<Task*>* to) {
  // An entry that left the requested order, with a requested task not in the stack that
  // was asked for in its place.
  bool any = false;
  *to = entries_;
  for (Task*& e : *to) {
    if (inTarget(e)) continue;
    for (const Registered& reg : registry_) {
      Task* n = reg.task.get();
      if (reg.replaces == e && inTarget(n) && entryIndex(n) < 0) {
        e = n;
        any = true;
        break;
      }
    }
  }
  return any;
}

Index Stack::addTask(Cascade& c, Task* t, double weight, bool damped) {
  const double damping = damped ? t->damping().value_or(options_.damping) : 0.0;
  return c.addLevel(t->jacobian(), t->reference(), damping, options_.rank_threshold, weight);
}

void Stack::addActivationPair(Cascade& c, Task* upper, Task* lower, double alpha) {
  // Eq. 15/16 inside the null space of the levels above: one level [(1-a) J_u; a J_l].
  const Index mu = upper->rows();
  const Index ml = lower->rows();
  pairJ_.topRows(mu) = (1.0 - alpha) * upper->jacobian();
  pairJ_.middleRows(mu, ml) = alpha * lower->jacobian();
  pairRef_.head(mu) = (1.0 - alpha) * upper->reference();
  pairRef_.segment(mu, ml) = alpha * lower->reference();
  // The pair is one level: it takes the larger of the two tasks' dampings.
  const double damping = std::max(upper->damping().value_or(options_.damping),
                                  lower->damping().value_or(options_.damping));
  c.addLevel(pairJ_.topRows(mu + ml), pairRef_.head(mu + ml), damping, options_.rank_threshold);
}

std::size_t Stack::forkCount() const {
  // Levels being (de)activated with levels below them: each one doubles the evaluation of the
  // stack below it (blend method).
  std::size_t n = 0;
  for (std::size_t i = 0; i + 1 < entries_.size(); ++i) {
    const Transition* tr = transitionOf(entries_[i]);
    if (tr && (tr->kind == TransitionKind::Activation || tr->kind == TransitionKind::Deactivation))
      ++n;
  }
  return n;
}

void Stack::sizeForks() {
  // Allocates only when the stack's structure needs deeper branches than ever before.
  const std::size_t need = options_.method == Method::Blend ? forkCount() : 0;
  const Index rows = cascade_.maxRows();
  while (forks_.size() < need) forks_.emplace_back(nv_, rows);
  while (saved_.size() < need + 1) saved_.emplace_back(VectorXd::Zero(nv_));
  for (Cascade& c : forks_) c.reserveRows(rows);
}

void Stack::computeBounds(double dt, const Eigen::Ref<const VectorXd>* q) {
  // The robot's limits: those of the first task's kinematics that has them.
  // Stepped without q, at the configuration the robot was last updated to.
  const JointLimits* limits = nullptr;
  const VectorXd* at = nullptr;
  if (options_.joint_limits) {
    for (const auto& r : registry_) {
      const Kinematics* k = r.task->kinematics();
      if (k && k->jointLimits() && k->jointLimits()->nv() == nv_ && (q || k->configuration())) {
        limits = k->jointLimits();
        at = k->configuration();
        break;
      }
    }
  }
  bounded_ = user_bounds_ || limits;
  if (!bounded_) return;
  if (limits) {
    velocityBounds(*limits, options_.limitOptions(), q ? *q : Eigen::Ref<const VectorXd>(*at), dt,
                   robot_lower_, robot_upper_);
    if (!user_bounds_) {
      lower_ = robot_lower_;
      upper_ = robot_upper_;
      return;
    }
    for (Index j = 0; j < nv_; ++j) {
      lower_(j) = std::max(robot_lower_(j), user_lower_(j));
      upper_(j) = std::min(robot_upper_(j), user_upper_(j));
      if (lower_(j) > upper_(j)) {  // disjoint: the robot's limits win
        lower_(j) = robot_lower_(j);
        upper_(j) = robot_upper_(j);
      }
    }
    return;
  }
  lower_ = user_lower_;
  upper_ = user_upper_;
}

void Stack::evaluate() {
  for (Transition& tr : transitions_) tr.s_used = tr.s;
  const bool direct =
      std::any_of(transitions_.begin(), transitions_.end(),
                  [](const Transition& t) { return t.kind == TransitionKind::Direct; });
  // A swap's compatibility must hold in every branch it is evaluated in: start from the most
  // permissive verdict and keep the weakest.
  bool checking = false;
  for (Transition& tr : transitions_) {
    if (tr.check_compat) {
      tr.verdict = Verdict::Skip;
      checking = true;
    }
  }
  if (bounded_) {
    // The verdict of the unbounded laws decides where no bound holds (the laws are then the
    // same); where one holds, the bounded laws of both orders must agree.
    if (checking && !direct) {
      if (diagnostics_.size() != entries_.size()) diagnostics_.resize(entries_.size());
      cascade_.reset();
      evaluateFrom(0, 0);
      for (Transition& tr : transitions_) {
        tr.free_verdict = tr.verdict;
        if (tr.check_compat) tr.verdict = Verdict::Skip;
      }
    }
    evaluateBounded();
    if (checking && !direct && !any_saturated_) {
      for (Transition& tr : transitions_) tr.verdict = tr.free_verdict;
    }
  } else {
    changes_ = 0;
    saturation_.clear();
    if (direct) {
      for (const Transition& tr : transitions_) {
        if (tr.kind == TransitionKind::Direct) evaluateDirect(tr);
      }
      return;
    }
    if (diagnostics_.size() != entries_.size()) diagnostics_.resize(entries_.size());
    cascade_.reset();
    evaluateFrom(0, 0);
    const VectorXd& q = cascade_.qdot();
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      diagnostics_[i].residual = residualNorm(entries_[i]->jacobian(), entries_[i]->reference(), q);
    }
  }
  for (Transition& tr : transitions_) {
    if (!tr.check_compat) continue;
    tr.check_compat = false;
    tr.skip = tr.verdict == Verdict::Skip;
    tr.in_place = tr.verdict == Verdict::DeactivateInPlace;
  }
}

double Stack::contributionWeight(const Transition* tr) const {
  // The weight of a level's contribution (eq. 19): alpha while activating, 1 - alpha while
  // deactivating, 1 otherwise.
  if (tr && tr->kind == TransitionKind::Activation) return profileValue(options_.profile, tr->s);
  if (tr && tr->kind == TransitionKind::Deactivation)
    return 1.0 - profileValue(options_.profile, tr->s);
  return 1.0;
}

void Stack::evaluateFrom(std::size_t begin, std::size_t depth) {
  // Levels entries_[begin..] into cascadeAt(depth), which holds the levels above. The
  // diagnostics are those of the branch where every level is present: it is evaluated last.
  Cascade& c = cascadeAt(depth);
  const bool activation = options_.method == Method::Activation;
  for (std::size_t i = begin; i < entries_.size(); ++i) {
    Task* t = entries_[i];
    Transition* tr = transitionOf(t);
    if (tr && tr->kind == TransitionKind::Swap && tr->a == t && i + 1 < entries_.size()) {
      evaluatePair(c, i, *tr);
      ++i;
      continue;
    }
    const double weight = contributionWeight(tr);
    const Index r0 = c.nullspaceDim();
    if (!activation && weight < 1.0 && i + 1 < entries_.size()) {
      // A level being (de)activated above others: the levels below would see its whole null
      // space while its contribution is only weight * (eq. 19), which leaves the strict laws
      // (issue 10, section 1). Blend the whole stack below instead:
      //   qdot = weight * qdot[with it] + (1 - weight) * qdot[without it],
      // two strict laws (or, recursively, convex combinations of them). At the bottom this is
      // eq. 19 exactly.
      // The "without" result is kept in a slot of this entry's own (the forks above it
      // count them): the "with" branch below forks again at the same depth, and would
      // overwrite a slot indexed by depth.
      std::size_t slot = 0;
      for (std::size_t j = 0; j < i; ++j) {
        const Transition* up = transitionOf(entries_[j]);
        slot += up && (up->kind == TransitionKind::Activation ||
                       up->kind == TransitionKind::Deactivation);
      }
      Cascade& without = cascadeAt(depth + 1);
      without.copyStateFrom(c);
      evaluateFrom(i + 1, depth + 1);
      saved_[slot] = without.qdot();
      const Index k = addTask(c, t, 1.0);
      diagnostics_[i] = {k, 0.0, r0 - k};
      evaluateFrom(i + 1, depth);
      c.qdot() = weight * c.qdot() + (1.0 - weight) * saved_[slot];
      return;
    }
    Index k = 0;
    if (activation && weight < 1.0) {
      // Eq. 15 with one task: (a J P)^+ (a e) -- a jump at a = 0+ when undamped.
      if (weight > 0.0) {
        const Index m = t->rows();
        pairJ_.topRows(m) = weight * t->jacobian();
        pairRef_.head(m) = weight * t->reference();
        k = c.addLevel(pairJ_.topRows(m), pairRef_.head(m), t->damping().value_or(options_.damping),
                       options_.rank_threshold);
      }
    } else {
      k = addTask(c, t, weight);
    }
    diagnostics_[i] = {k, 0.0, r0 - k};
  }
}

void Stack::evaluatePair(Cascade& c, std::size_t i, Transition& tr) {
  Task* t = entries_[i];
  Task* low = entries_[i + 1];
  const bool activation = options_.method == Method::Activation;
  const double alpha = profileValue(options_.profile, tr.s);
  const bool damped = t->damping().value_or(options_.damping) > 0.0 ||
                      low->damping().value_or(options_.damping) > 0.0;
  if (tr.check_compat && damped && !activation) {
    // The undamped laws of both orders, from the same state (the compatibility test).
    branch_.copyStateFrom(c);
    addTask(branch_, t, 1.0, false);
    addTask(branch_, low, 1.0, false);
    undamped_ab_ = branch_.qdot();
    branch_.copyStateFrom(c);
    addTask(branch_, low, 1.0, false);
    addTask(branch_, t, 1.0, false);
    undamped_ba_ = branch_.qdot();
    // The pair's contribution is measured from the qdot of the levels above.
    pair_above_ = c.qdot();
  }
  const bool need_branch = tr.check_compat || !activation;
  if (need_branch) {
    // Eq. 18: both orders from the same state; the levels below are affine in the qdot
    // they receive and see the same null space, so blending here blends the whole law.
    branch_.copyStateFrom(c);
    addTask(branch_, low, 1.0);
    addTask(branch_, t, 1.0);
  }
  const Index r0 = c.nullspaceDim();
  if (activation && alpha > 0.0 && alpha < 1.0) {
    addActivationPair(c, t, low, alpha);
    diagnostics_[i] = {r0 - c.nullspaceDim(), 0.0, c.nullspaceDim()};
    diagnostics_[i + 1] = {0, 0.0, c.nullspaceDim()};
  } else {
    // The strict law of one order: the current one, or (activation method, alpha
    // rounded to 1 before the end) the swapped one, its limit.
    const bool swapped = activation && alpha >= 1.0;
    Task* first = swapped ? low : t;
    Task* second = swapped ? t : low;
    const Index k1 = addTask(c, first, 1.0);
    const Index k2 = addTask(c, second, 1.0);
    diagnostics_[i] = {swapped ? k2 : k1, 0.0, swapped ? r0 - k1 - k2 : r0 - k1};
    diagnostics_[i + 1] = {swapped ? k1 : k2, 0.0, swapped ? r0 - k1 : r0 - k1 - k2};
  }
  if (tr.check_compat) {
    Verdict v = Verdict::Swap;
    const double diff = (c.qdot() - branch_.qdot()).lpNorm<Eigen::Infinity>();
    if (diff <= options_.compatibility_tolerance) {
      v = Verdict::Skip;
    } else if (damped && !activation) {
      v = compatibility(i, tr, c.qdot(), branch_.qdot());
    }
    tr.verdict = std::min(tr.verdict, v);
  }
  if (!activation) c.qdot() = (1.0 - alpha) * c.qdot() + alpha * branch_.qdot();
}

Stack::Verdict Stack::compatibility(std::size_t i, const Transition& tr, const VectorXd& damped_ab,
                                    const VectorXd& damped_ba) {
  // Damped tasks (issue 10, section 8). With damping, qdot[i|j] and qdot[j|i] of compatible
  // tasks differ by O(delta), so the two applied laws never agree to the tolerance, and
  // swapping at once would jump by that much. Compatibility is a property of the exact
  // problem: the undamped laws of both orders agree. It says something about the applied
  // (damped) laws only where damping is a perturbation of the exact ones: it must change the
  // pair's contribution by less than that contribution itself (otherwise the exact laws are
  // driven by near-singular directions that damping removes, and the orders do differ).
  // Even then the damped laws differ, so the swap is not done at once: a swap that only
  // brings a task being removed to the bottom is replaced by its deactivation in place, a
  // continuous blend between the stacks with and without it (see evaluateFrom).
  const Task* up = tr.a;
  const bool removal = !inTarget(up) && i + 2 == entries_.size();
  if (!removal || forkCount() >= kMaxForks) return Verdict::Swap;
  const double tol = options_.compatibility_tolerance;
  if ((undamped_ab_ - undamped_ba_).lpNorm<Eigen::Infinity>() > tol) return Verdict::Swap;
  const VectorXd& above = pair_above_;
  auto perturbation = [&](const VectorXd& d, const VectorXd& u) {
    return (d - u).lpNorm<Eigen::Infinity>() <= (d - above).lpNorm<Eigen::Infinity>();
  };
  if (!perturbation(damped_ab, undamped_ab_) || !perturbation(damped_ba, undamped_ba_)) {
    return Verdict::Swap;
  }
  return Verdict::DeactivateInPlace;
}

void Stack::evaluateDirect(const Transition& tr) {
  // One blend of the two stacks' laws. Diagnostics follow active(): the tasks of the new
  // stack (their ranks in it), then those only in the old one (their ranks in that one).
  const double alpha = profileValue(options_.profile, tr.s);
  std::size_t n = tr.to.size();
  for (Task* t : tr.from) n += std::find(tr.to.begin(), tr.to.end(), t) == tr.to.end();
  if (diagnostics_.size() != n) diagnostics_.resize(n);
  auto run = [&](Cascade& c, const std::vector<Task*>& order, bool only_absent_from_to) {
    c.reset();
    std::size_t out = tr.to.size();
    for (std::size_t i = 0; i < order.size(); ++i) {
      Task* t = order[i];
      const Index k = c.addLevel(t->jacobian(), t->reference(),
                                 t->damping().value_or(options_.damping), options_.rank_threshold);
      if (!only_absent_from_to) {
        diagnostics_[i] = {k, 0.0, c.nullspaceDim()};
      } else if (std::find(tr.to.begin(), tr.to.end(), t) == tr.to.end()) {
        diagnostics_[out++] = {k, 0.0, c.nullspaceDim()};
      }
    }
  };
  run(cascade_, tr.from, true);
  run(branch_, tr.to, false);
  cascade_.qdot() = (1.0 - alpha) * cascade_.qdot() + alpha * branch_.qdot();
  const VectorXd& q = cascade_.qdot();
  std::size_t out = 0;
  auto residual = [&](const Task* t) {
    diagnostics_[out++].residual = residualNorm(t->jacobian(), t->reference(), q);
  };
  for (const Task* t : tr.to) residual(t);
  for (const Task* t : tr.from) {
    if (std::find(tr.to.begin(), tr.to.end(), t) == tr.to.end()) residual(t);
  }
}

// ---------------------------------------------------------------- bounded evaluation
//
// With bounds, the blends of eq. 18/19 are taken between whole strict laws, each solved
// under the bounds with its own active set: the law of a hierarchy under a box is not affine
// in the qdot its lower levels receive (the active set depends on every level), so the
// local blends of evaluatePair/evaluateFrom would leave the box. A convex combination of
// laws inside the box stays inside it, and each law is continuous in the bounds and tasks.
// A step with T transitions under way blends up to 2^T laws.

namespace {
bool inList(const std::vector<Task*>& list, const Task* t) {
  return std::find(list.begin(), list.end(), t) != list.end();
}
}  // namespace

void Stack::splitLaws(double weight_other) {
  // Every law so far is doubled: its copy (index + law_count_) takes the other branch.
  const std::size_t n = law_count_;
  if (laws_.size() < 2 * n) laws_.resize(2 * n);
  for (std::size_t l = 0; l < n; ++l) {
    Law& copy = laws_[l + n];
    copy.levels.assign(laws_[l].levels.begin(), laws_[l].levels.end());
    copy.weight = laws_[l].weight * weight_other;
    laws_[l].weight *= 1.0 - weight_other;
  }
  law_count_ = 2 * n;
}

void Stack::buildLaws() {
  splits_.clear();
  if (laws_.empty()) laws_.resize(1);
  laws_[0].weight = 1.0;
  laws_[0].levels.clear();
  law_count_ = 1;
  auto append = [&](std::size_t first, std::size_t count, const LevelSpec& spec) {
    for (std::size_t l = first; l < first + count; ++l) laws_[l].levels.push_back(spec);
  };
  for (const Transition& tr : transitions_) {
    if (tr.kind != TransitionKind::Direct) continue;
    const double alpha = profileValue(options_.profile, tr.s);
    for (std::size_t i = 0; i < tr.from.size(); ++i)
      append(0, 1, {tr.from[i], 1.0, nullptr, 0.0, i});
    splitLaws(alpha);
    laws_[1].levels.clear();
    for (std::size_t i = 0; i < tr.to.size(); ++i) append(1, 1, {tr.to[i], 1.0, nullptr, 0.0, i});
    return;
  }
  const bool activation = options_.method == Method::Activation;
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    Task* t = entries_[i];
    Transition* tr = transitionOf(t);
    const std::size_t n = law_count_;
    if (tr && tr->kind == TransitionKind::Swap && tr->a == t && i + 1 < entries_.size()) {
      Task* low = entries_[i + 1];
      const double alpha = profileValue(options_.profile, tr->s);
      if (activation) {
        if (alpha > 0.0 && alpha < 1.0) {
          append(0, n, {t, 1.0 - alpha, low, alpha, i});
        } else if (alpha >= 1.0) {
          append(0, n, {low, 1.0, nullptr, 0.0, i + 1});
          append(0, n, {t, 1.0, nullptr, 0.0, i});
        } else {
          append(0, n, {t, 1.0, nullptr, 0.0, i});
          append(0, n, {low, 1.0, nullptr, 0.0, i + 1});
        }
      } else if ((alpha > 0.0 && alpha < 1.0) || tr->check_compat) {
        splitLaws(alpha);
        if (tr->check_compat) splits_.push_back({tr, n});
        append(0, n, {t, 1.0, nullptr, 0.0, i});
        append(0, n, {low, 1.0, nullptr, 0.0, i + 1});
        append(n, n, {low, 1.0, nullptr, 0.0, i + 1});
        append(n, n, {t, 1.0, nullptr, 0.0, i});
      } else if (alpha >= 1.0) {
        append(0, n, {low, 1.0, nullptr, 0.0, i + 1});
        append(0, n, {t, 1.0, nullptr, 0.0, i});
      } else {
        append(0, n, {t, 1.0, nullptr, 0.0, i});
        append(0, n, {low, 1.0, nullptr, 0.0, i + 1});
      }
      ++i;
      continue;
    }
    const double weight = contributionWeight(tr);
    if (weight >= 1.0) {
      append(0, n, {t, 1.0, nullptr, 0.0, i});
    } else if (weight <= 0.0) {
      continue;  // not in any law yet (or any more)
    } else if (activation) {
      append(0, n, {t, weight, nullptr, 0.0, i});  // eq. 15 with one task
    } else {
      // Eq. 19 (and its extension above other levels): with it, weight; without, 1 - weight.
      splitLaws(1.0 - weight);
      append(0, n, {t, 1.0, nullptr, 0.0, i});
    }
  }
}

void Stack::addSpec(Cascade& c, LevelSpec& spec) {
  const Index r0 = c.nullspaceDim();
  if (!spec.b && spec.sa == 1.0) {
    spec.rank = addTask(c, spec.a, 1.0);
  } else if (!spec.b) {
    const Index m = spec.a->rows();
    pairJ_.topRows(m) = spec.sa * spec.a->jacobian();
    pairRef_.head(m) = spec.sa * spec.a->reference();
    spec.rank = c.addLevel(pairJ_.topRows(m), pairRef_.head(m),
                           spec.a->damping().value_or(options_.damping), options_.rank_threshold);
  } else {
    addActivationPair(c, spec.a, spec.b, spec.sb);
    spec.rank = r0 - c.nullspaceDim();
  }
  spec.nullspace = c.nullspaceDim();
}

void Stack::evaluateBounded() {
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
  buildLaws();
  for (std::size_t l = 0; l < law_count_; ++l) {
    Law& law = laws_[l];
    law.signature.clear();
    for (const LevelSpec& spec : law.levels) {
      law.signature.push_back(spec.a);
      law.signature.push_back(spec.b);
    }
    if (law.set.nv() != nv_) law.set.resize(nv_);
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
  // Room for the next step's copies, now (a step whose structure changed may allocate).
  if (warm_.size() < law_count_) warm_.resize(law_count_);
  for (std::size_t l = 0; l < law_count_; ++l) {
    warm_[l].signature.reserve(laws_[l].signature.size());
    // Levels of the law and its minimum-norm level.
    const Index depth = static_cast<Index>(laws_[l].levels.size());
    if (warm_[l].set.nv() != nv_) warm_[l].set.resize(nv_);
    warm_[l].set.set(depth);
    laws_[l].set.set(depth);
  }
  if (law_cascade_.nv() != nv_) law_cascade_.resize(nv_, cascade_.maxRows());
  law_cascade_.reserveRows(cascade_.maxRows());
  for (std::size_t l = 0; l < law_count_; ++l) {
    if (laws_[l].qdot.size() != nv_) laws_[l].qdot.setZero(nv_);
  }
  VectorXd& out = cascade_.qdot();
  out.setZero();
  changes_ = 0;
  heaviest_ = 0;
  for (std::size_t l = 0; l < law_count_; ++l) {
    Law& law = laws_[l];
    if (law.weight <= 0.0 && splits_.empty()) continue;  // no compatibility test needs it
    ActiveSet& set = law.set;
    set.beginSolve();
    law_cascade_.setBox(&lower_, &upper_, &set);
    law_cascade_.reset();
    for (LevelSpec& spec : law.levels) addSpec(law_cascade_, spec);
    law_cascade_.finishLevels();
    law_cascade_.setBox(nullptr, nullptr, nullptr);
    law.qdot = law_cascade_.qdot();
    out.noalias() += law.weight * law.qdot;
    changes_ += set.changes();
    if (law.weight > laws_[heaviest_].weight) heaviest_ = l;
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
  for (const Split& sp : splits_) {
    double diff = 0.0;
    for (std::size_t l = 0; l < law_count_; ++l) {
      if ((l / sp.bit) % 2 == 0) {
        diff = std::max(diff, (laws_[l].qdot - laws_[l + sp.bit].qdot).lpNorm<Eigen::Infinity>());
      }
    }
    const Verdict v = diff <= options_.compatibility_tolerance ? Verdict::Skip : Verdict::Swap;
    sp.tr->verdict = std::min(sp.tr->verdict, v);
  }
  // Diagnostics per entry, from the heaviest law that holds it; for a direct blend, as
  // evaluateDirect: the new stack's tasks, then those only in the old one.
  const Transition* direct = nullptr;
  for (const Transition& tr : transitions_) {
    if (tr.kind == TransitionKind::Direct) direct = &tr;
  }
  const VectorXd& q = out;
  auto residual = [&](const Task* t) { return residualNorm(t->jacobian(), t->reference(), q); };
  if (direct) {
    std::size_t n = direct->to.size();
    for (Task* t : direct->from) n += !inList(direct->to, t);
    if (diagnostics_.size() != n) diagnostics_.resize(n);
    for (std::size_t i = 0; i < direct->to.size(); ++i) {
      const LevelSpec& spec = laws_[1].levels[i];
      diagnostics_[i] = {spec.rank, residual(spec.a), spec.nullspace};
    }
    std::size_t o = direct->to.size();
    for (std::size_t i = 0; i < direct->from.size(); ++i) {
      if (inList(direct->to, direct->from[i])) continue;
      const LevelSpec& spec = laws_[0].levels[i];
      diagnostics_[o++] = {spec.rank, residual(spec.a), spec.nullspace};
    }
    return;
  }
  if (diagnostics_.size() != entries_.size()) diagnostics_.resize(entries_.size());
  for (LevelDiagnostics& d : diagnostics_) d = {0, 0.0, 0};
  for (std::size_t pass = 0; pass < 2; ++pass) {
    for (std::size_t l = 0; l < law_count_; ++l) {
      if ((pass == 0) == (l == heaviest_)) continue;  // the heaviest law last
      for (const LevelSpec& spec : laws_[l].levels) {
        diagnostics_[spec.entry] = {spec.rank, 0.0, spec.nullspace};
        if (spec.b) diagnostics_[spec.entry + 1] = {0, 0.0, spec.nullspace};
      }
    }
  }
  for (std::size_t i = 0; i < entries_.size(); ++i)
    diagnostics_[i].residual = residual(entries_[i]);
}

// ---------------------------------------------------------------- helpers

Stack::Transition* Stack::transitionOf(const Task* t) {
  return const_cast<Transition*>(std::as_const(*this).transitionOf(t));
}

const Stack::Transition* Stack::transitionOf(const Task* t) const {
  for (const Transition& tr : transitions_) {
    if (tr.a == t || tr.b == t || tr.kind == TransitionKind::Direct) return &tr;
  }
  return nullptr;
}

bool Stack::inTarget(const Task* t) const {
  return std::find(target_.begin(), target_.end(), t) != target_.end();
}

Index Stack::desiredRank(const Task* t) const {
  // The requested order, then the tasks being removed in their current order (so that they
  // keep their relative order on the way down and leave from the bottom).
  const auto it = std::find(target_.begin(), target_.end(), t);
  if (it != target_.end()) return it - target_.begin();
  Index rank = static_cast<Index>(target_.size());
  for (const Task* e : entries_) {
    if (e == t) return rank;
    if (!inTarget(e)) ++rank;
  }
  return rank;
}

Index Stack::entryIndex(const Task* t) const {
  const auto it = std::find(entries_.begin(), entries_.end(), t);
  return it == entries_.end() ? -1 : it - entries_.begin();
}

Stack::Registered* Stack::registered(const Task* t) {
  for (auto& r : registry_) {
    if (r.task.get() == t) return &r;
  }
  return nullptr;
}

double Stack::durationFor(const Task* a, const Task* b) {
  // The duration of the most recent operation that named one of the tasks.
  const Registered* ra = registered(a);
  const Registered* rb = b ? registered(b) : nullptr;
  if (ra && rb) return ra->seq >= rb->seq ? ra->duration : rb->duration;
  if (ra) return ra->duration;
  if (rb) return rb->duration;
  return options_.duration;
}

bool Stack::inUse(const Task* t) const {
  if (inTarget(t) || entryIndex(t) >= 0) return true;
  // A direct blend still evaluates the tasks of both its stacks.
  for (const Transition& tr : transitions_) {
    if (tr.a == t || tr.b == t) return true;
    if (std::find(tr.from.begin(), tr.from.end(), t) != tr.from.end()) return true;
    if (std::find(tr.to.begin(), tr.to.end(), t) != tr.to.end()) return true;
  }
  return false;
}

bool Stack::requested(const Task* t) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& r : requested_) {
    if (r.get() == t) return true;
  }
  return false;
}

void Stack::dropFailed(Task* t) {
  // Its evaluation failed and its removal is requested: without its J and ref there is no
  // continuous law to leave by, so it leaves at once (logged "dropped"); the transitions it
  // takes part in are cancelled, a direct blend goes on without it.
  const Index level = entryIndex(t);
  for (std::size_t i = transitions_.size(); i-- > 0;) {
    Transition& tr = transitions_[i];
    if (tr.kind == TransitionKind::Direct) {
      tr.from.erase(std::remove(tr.from.begin(), tr.from.end(), t), tr.from.end());
      tr.to.erase(std::remove(tr.to.begin(), tr.to.end(), t), tr.to.end());
    } else if (tr.a == t || tr.b == t) {
      transitions_.erase(transitions_.begin() + static_cast<std::ptrdiff_t>(i));
    }
  }
  if (level >= 0) entries_.erase(entries_.begin() + level);
  log(EventKind::Dropped, t, nullptr, level, 0.0);
  dirty_ = true;
  releaseIfGone(t);
}

void Stack::forget(const Task* t) {
  // A task that leaves the registry is no longer the one a replacement waits for.
  for (auto& reg : registry_) {
    if (reg.replaces == t) reg.replaces = nullptr;
  }
}

void Stack::releaseIfGone(Task* t) {
  if (inUse(t)) return;
  forget(t);
  for (std::size_t i = 0; i < registry_.size(); ++i) {
    if (registry_[i].task.get() == t) {
      registry_.erase(registry_.begin() + static_cast<std::ptrdiff_t>(i));
      return;
    }
  }
}

void Stack::log(EventKind kind, const Task* t, const Task* other, Index level, double duration) {
  record({time_, kind, t ? t->name() : "", other ? other->name() : "", level, duration});
}

void Stack::record(Event ev) {
  // A bounded log: past max_events, the oldest half goes (rare, at a structural change).
  // Every event goes through here, the requests' too (issue 10, section 2).
  if (options_.max_events > 0 && events_.size() >= options_.max_events) {
    events_.erase(events_.begin(),
                  events_.begin() + static_cast<std::ptrdiff_t>((events_.size() + 1) / 2));
  }
  events_.push_back(std::move(ev));
}

void Stack::syncPresent() {
  // Names physically present, for the requesters' duplicate check. Only rewritten when the
  // structure changed (compared by pointer, no allocation otherwise).
  std::lock_guard<std::mutex> lock(mutex_);
  bool same = present_.size() == registry_.size();
  for (std::size_t i = 0; same && i < registry_.size(); ++i) {
    same = present_[i].task == registry_[i].task.get();
  }
  if (same) return;
  present_.clear();
  for (const auto& r : registry_) present_.push_back({r.task->name(), r.task.get()});
}

// ---------------------------------------------------------------- state

bool Stack::busy() const {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!pending_.empty()) return true;
  }
  std::lock_guard<std::mutex> lock(state_mutex_);
  return !transitions_.empty() || entries_ != target_;
}

double Stack::time() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return time_;
}

std::vector<ActiveEntry> Stack::active() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  std::vector<ActiveEntry> out;
  for (const Transition& tr : transitions_) {
    if (tr.kind != TransitionKind::Direct) continue;
    const double alpha = profileValue(options_.profile, tr.s_used);
    for (std::size_t i = 0; i < tr.to.size(); ++i) {
      const bool kept = std::find(tr.from.begin(), tr.from.end(), tr.to[i]) != tr.from.end();
      out.push_back(
          {tr.to[i]->name(), static_cast<Index>(i), EntryState::Direct, kept ? 1.0 : alpha});
    }
    for (std::size_t i = 0; i < tr.from.size(); ++i) {
      if (std::find(tr.to.begin(), tr.to.end(), tr.from[i]) != tr.to.end()) continue;
      out.push_back({tr.from[i]->name(), static_cast<Index>(i), EntryState::Direct, 1.0 - alpha});
    }
    return out;
  }
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const Task* t = entries_[i];
    const Transition* tr = transitionOf(t);
    ActiveEntry e{t->name(), static_cast<Index>(i), EntryState::Active, 1.0};
    if (tr) {
      const double alpha = profileValue(options_.profile, tr->s_used);
      switch (tr->kind) {
        case TransitionKind::Activation:
          e.state = EntryState::Activating;
          e.weight = alpha;
          break;
        case TransitionKind::Deactivation:
          e.state = EntryState::Deactivating;
          e.weight = 1.0 - alpha;
          break;
        case TransitionKind::Swap:
          e.state = EntryState::Swapping;
          break;
        case TransitionKind::Direct:
          e.state = EntryState::Direct;
          break;
      }
    }
    out.push_back(e);
  }
  return out;
}

std::vector<TransitionInfo> Stack::transitions() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  std::vector<TransitionInfo> out;
  for (const Transition& tr : transitions_) {
    TransitionInfo info;
    info.kind = tr.kind;
    if (tr.a) info.tasks.push_back(tr.a->name());
    if (tr.b) info.tasks.push_back(tr.b->name());
    if (tr.kind == TransitionKind::Direct) {
      for (const Task* t : tr.to) info.tasks.push_back(t->name());
    }
    info.level = tr.a ? entryIndex(tr.a) : 0;
    info.alpha = profileValue(options_.profile, tr.s_used);
    info.progress = tr.s_used;
    info.start_time = tr.start_time;
    info.duration = tr.duration;
    info.reversed = tr.reversed;
    out.push_back(std::move(info));
  }
  return out;
}

std::vector<Event> Stack::events() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return events_;
}

void Stack::clearEvents() {
  std::lock_guard<std::mutex> lock(state_mutex_);
  events_.clear();
}

std::vector<LevelDiagnostics> Stack::diagnostics() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return diagnostics_;
}

VectorXd Stack::qdot() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return qdot_;
}

bool Stack::bounds(VectorXd* lower, VectorXd* upper) const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  if (bounded_) {
    if (lower) *lower = lower_;
    if (upper) *upper = upper_;
  }
  return bounded_;
}

std::vector<Saturation> Stack::saturation() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return saturation_;
}

Index Stack::activeSetChanges() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return changes_;
}

}  // namespace smoothstack
