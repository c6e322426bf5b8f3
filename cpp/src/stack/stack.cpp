// The Stack's API: requests from any thread (validated against the requested order, then
// queued for the next step) and the state accessors (consistent snapshots).
#include "smoothstack/stack.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "impl.hpp"
#include "smoothstack/errors.hpp"

namespace smoothstack {

using detail::StackImpl;
using detail::Transition;
using Op = Operation;

namespace detail {

StackImpl::StackImpl(Index nv, StackOptions options) : nv_(nv), options_(options) {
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
  checkNullSpaceFade(options.null_space_fade);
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
  cascade_.setNullSpaceFade(options.null_space_fade);
  branch_.setNullSpaceFade(options.null_space_fade);
  pairJ_.resize(12, nv);
  pairRef_.resize(12);
  qdot_.setZero(nv);
  undamped_first_.setZero(nv);
  undamped_second_.setZero(nv);
  pair_above_.setZero(nv);
  saved_.assign(1, VectorXd::Zero(nv));
  blend_.reserve(16);
  transitions_.reserve(16);
  saturation_.reserve(static_cast<std::size_t>(nv));
  pending_.reserve(16);
  processing_.reserve(16);
  requested_at_step_.reserve(16);
  events_.reserve(std::min<std::size_t>(options.max_events > 0 ? options.max_events : 256, 4096));
}

double StackImpl::checkedDuration(std::optional<double> d) const {
  if (!d) return options_.duration;
  if (!std::isfinite(*d) || *d < 0.0) {
    throw InvalidInput("duration must be finite and >= 0, got " + std::to_string(*d));
  }
  return *d;
}

Index StackImpl::requestedIndex(const std::string& name) const {
  for (std::size_t i = 0; i < requested_order_.size(); ++i) {
    if (requested_order_[i]->name() == name) return static_cast<Index>(i);
  }
  return -1;
}

void StackImpl::checkNewTask(const TaskPtr& task) const {
  if (!task) throw InvalidInput("task is null");
  if (task->cols() != nv_) {
    throw InvalidInput("task '" + task->name() + "': J has " + std::to_string(task->cols()) +
                       " columns, the stack has nv = " + std::to_string(nv_));
  }
  if (task->inequalityRows() > 0 && options_.method == Method::Activation) {
    // Eq. 15's activation weight scales a level's rows: it cannot fade an inequality in.
    throw InvalidInput("task '" + task->name() +
                       "' has inequality rows: the activation method cannot schedule them (use "
                       "the blend method)");
  }
  if (task->inequalityRows() > 0 && fades()) {
    throw InvalidInput("task '" + task->name() +
                       "' has inequality rows: null_space_fade is not implemented for them yet "
                       "(use null_space_fade = 0)");
  }
  if (requestedIndex(task->name()) >= 0) {
    throw DuplicateTask("task '" + task->name() + "' is already in the stack");
  }
  for (const PresentTask& p : present_) {
    // The same object may come back while it is being removed (that reverses the removal);
    // another task of the same name may not.
    if (p.name == task->name() && p.task != task.get()) {
      throw DuplicateTask("task '" + task->name() +
                          "' is still in the stack (being removed); use another name");
    }
  }
}

}  // namespace detail

Stack::Stack(Index nv, StackOptions options) : impl_(std::make_unique<StackImpl>(nv, options)) {}

Stack::~Stack() = default;

Index Stack::nv() const { return impl_->nv_; }
const StackOptions& Stack::options() const { return impl_->options_; }

// ---------------------------------------------------------------- requests (any thread)

void Stack::setBounds(const Eigen::Ref<const VectorXd>& lower,
                      const Eigen::Ref<const VectorXd>& upper) {
  StackImpl& s = *impl_;
  validateBounds(lower, upper, s.nv_);
  std::lock_guard<std::mutex> lock(s.mutex_);
  s.pending_lower_ = lower;
  s.pending_upper_ = upper;
  s.pending_bounds_ = true;
  s.pending_has_ = true;
}

void Stack::clearBounds() {
  std::lock_guard<std::mutex> lock(impl_->mutex_);
  impl_->pending_bounds_ = true;
  impl_->pending_has_ = false;
}

void Stack::push(TaskPtr task, std::optional<double> duration) {
  StackImpl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mutex_);
  const double d = s.checkedDuration(duration);
  s.checkNewTask(task);
  const std::string name = task->name();
  s.requested_order_.push_back(task);
  s.enqueue({Op::Push, std::move(task), name, "", 0, d});
}

void Stack::insert(TaskPtr task, Index level, std::optional<double> duration) {
  StackImpl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mutex_);
  const double d = s.checkedDuration(duration);
  s.checkNewTask(task);
  const Index n = static_cast<Index>(s.requested_order_.size());
  if (level < 0 || level > n) {
    throw InvalidInput("insert level " + std::to_string(level) + " out of range [0, " +
                       std::to_string(n) + "]");
  }
  const std::string name = task->name();
  s.requested_order_.insert(s.requested_order_.begin() + level, task);
  s.enqueue({Op::Insert, std::move(task), name, "", level, d});
}

void Stack::remove(const std::string& name, std::optional<double> duration) {
  StackImpl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mutex_);
  const double d = s.checkedDuration(duration);
  const Index i = s.requestedIndex(name);
  if (i < 0) throw UnknownTask("no task '" + name + "' in the stack");
  s.requested_order_.erase(s.requested_order_.begin() + i);
  s.enqueue({Op::Remove, nullptr, name, "", i, d});
}

void Stack::swap(const std::string& a, const std::string& b, std::optional<double> duration) {
  StackImpl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mutex_);
  const double d = s.checkedDuration(duration);
  const Index i = s.requestedIndex(a);
  if (i < 0) throw UnknownTask("no task '" + a + "' in the stack");
  const Index j = s.requestedIndex(b);
  if (j < 0) throw UnknownTask("no task '" + b + "' in the stack");
  if (i == j) throw InvalidInput("cannot swap task '" + a + "' with itself");
  std::swap(s.requested_order_[i], s.requested_order_[j]);
  s.enqueue({Op::Swap, nullptr, a, b, 0, d});
}

void Stack::move(const std::string& name, Index level, std::optional<double> duration) {
  StackImpl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mutex_);
  const double d = s.checkedDuration(duration);
  const Index i = s.requestedIndex(name);
  if (i < 0) throw UnknownTask("no task '" + name + "' in the stack");
  const Index n = static_cast<Index>(s.requested_order_.size());
  if (level < 0 || level >= n) {
    throw InvalidInput("move level " + std::to_string(level) + " out of range [0, " +
                       std::to_string(n - 1) + "]");
  }
  TaskPtr t = s.requested_order_[i];
  s.requested_order_.erase(s.requested_order_.begin() + i);
  s.requested_order_.insert(s.requested_order_.begin() + level, t);
  s.enqueue({Op::Move, nullptr, name, "", level, d});
}

void Stack::clear(std::optional<double> duration) {
  StackImpl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mutex_);
  const double d = s.checkedDuration(duration);
  s.requested_order_.clear();
  s.enqueue({Op::Clear, nullptr, "", "", 0, d});
}

void Stack::replace(const std::string& name, TaskPtr task, std::optional<double> duration) {
  StackImpl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mutex_);
  const double d = s.checkedDuration(duration);
  const Index i = s.requestedIndex(name);
  if (i < 0) throw UnknownTask("no task '" + name + "' in the stack");
  s.checkNewTask(task);
  const std::string new_name = task->name();
  s.requested_order_[i] = task;
  s.enqueue({Op::Replace, std::move(task), new_name, name, i, d});
}

// ---------------------------------------------------------------- control loop

const VectorXd& Stack::step(double dt) { return impl_->step(dt, nullptr); }

const VectorXd& Stack::step(double dt, const Eigen::Ref<const VectorXd>& q) {
  if (!q.allFinite()) throw InvalidInput("q contains NaN or Inf");
  return impl_->step(dt, &q);
}

// ---------------------------------------------------------------- state

std::vector<std::string> Stack::order() const {
  std::lock_guard<std::mutex> lock(impl_->mutex_);
  std::vector<std::string> names;
  names.reserve(impl_->requested_order_.size());
  for (const auto& t : impl_->requested_order_) names.push_back(t->name());
  return names;
}

std::vector<std::string> Stack::taskNames() const {
  std::lock_guard<std::mutex> lock(impl_->mutex_);
  std::vector<std::string> names;
  for (const auto& t : impl_->requested_order_) names.push_back(t->name());
  for (const StackImpl::PresentTask& p : impl_->present_) {
    if (std::find(names.begin(), names.end(), p.name) == names.end()) names.push_back(p.name);
  }
  return names;
}

TaskPtr Stack::task(const std::string& name) const {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex_);
    const Index i = impl_->requestedIndex(name);
    if (i >= 0) return impl_->requested_order_[i];
  }
  std::lock_guard<std::mutex> lock(impl_->state_mutex_);
  for (const auto& r : impl_->registry_) {
    if (r.task->name() == name) return r.task;
  }
  throw UnknownTask("no task '" + name + "' in the stack");
}

bool Stack::busy() const {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex_);
    if (!impl_->pending_.empty()) return true;
  }
  std::lock_guard<std::mutex> lock(impl_->state_mutex_);
  return !impl_->transitions_.empty() || impl_->levels_ != impl_->target_order_;
}

double Stack::time() const {
  std::lock_guard<std::mutex> lock(impl_->state_mutex_);
  return impl_->time_;
}

std::vector<ActiveEntry> Stack::active() const {
  const StackImpl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.state_mutex_);
  const Profile profile = s.options_.profile;
  std::vector<ActiveEntry> out;
  for (const Transition& tr : s.transitions_) {
    if (tr.kind != TransitionKind::Direct) continue;
    const double alpha = profileValue(profile, tr.progress_used);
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
  for (std::size_t i = 0; i < s.levels_.size(); ++i) {
    const Task* t = s.levels_[i];
    const Transition* tr = s.transitionOf(t);
    ActiveEntry e{t->name(), static_cast<Index>(i), EntryState::Active, 1.0};
    if (tr) {
      const double alpha = profileValue(profile, tr->progress_used);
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
  const StackImpl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.state_mutex_);
  std::vector<TransitionInfo> out;
  for (const Transition& tr : s.transitions_) {
    TransitionInfo info;
    info.kind = tr.kind;
    if (tr.task) info.tasks.push_back(tr.task->name());
    if (tr.lower) info.tasks.push_back(tr.lower->name());
    if (tr.kind == TransitionKind::Direct) {
      for (const Task* t : tr.to) info.tasks.push_back(t->name());
    }
    info.level = tr.task ? s.levelIndex(tr.task) : 0;
    info.alpha = profileValue(s.options_.profile, tr.progress_used);
    info.progress = tr.progress_used;
    info.start_time = tr.start_time;
    info.duration = tr.duration;
    info.reversed = tr.reversed;
    out.push_back(std::move(info));
  }
  return out;
}

std::vector<Event> Stack::events() const {
  std::lock_guard<std::mutex> lock(impl_->state_mutex_);
  return impl_->events_;
}

void Stack::clearEvents() {
  std::lock_guard<std::mutex> lock(impl_->state_mutex_);
  impl_->events_.clear();
}

std::vector<LevelDiagnostics> Stack::diagnostics() const {
  std::lock_guard<std::mutex> lock(impl_->state_mutex_);
  return impl_->diagnostics_;
}

VectorXd Stack::qdot() const {
  std::lock_guard<std::mutex> lock(impl_->state_mutex_);
  return impl_->qdot_;
}

bool Stack::bounds(VectorXd* lower, VectorXd* upper) const {
  std::lock_guard<std::mutex> lock(impl_->state_mutex_);
  if (impl_->bounded_) {
    if (lower) *lower = impl_->lower_;
    if (upper) *upper = impl_->upper_;
  }
  return impl_->bounded_;
}

std::vector<Saturation> Stack::saturation() const {
  std::lock_guard<std::mutex> lock(impl_->state_mutex_);
  return impl_->saturation_;
}

Index Stack::activeSetChanges() const {
  std::lock_guard<std::mutex> lock(impl_->state_mutex_);
  return impl_->changes_;
}

std::vector<BlendLaw> Stack::blend() const {
  std::lock_guard<std::mutex> lock(impl_->state_mutex_);
  return impl_->blendLaws();
}

}  // namespace smoothstack
