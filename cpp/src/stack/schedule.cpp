// The schedule: requests applied to the requested order, the elementary transitions that take
// the stack there (reconcile: one block per rule of docs/architecture.md, "Stack"), their
// lifecycle, the registry of the tasks in use and the event log. No Eigen, no Cascade.
#include <algorithm>
#include <utility>

#include "impl.hpp"
#include "smoothstack/errors.hpp"

namespace smoothstack::detail {

void StackImpl::applyRequest(const Request& r) {
  const std::uint64_t seq = ++seq_;
  auto touch = [&](Task* t) {
    if (RegistryEntry* reg = registered(t)) {
      reg->duration = r.duration;
      reg->seq = seq;
    }
  };
  auto find = [&](const std::string& name) -> Task* {
    for (Task* t : target_order_) {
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
    case Operation::Push:
    case Operation::Insert: {
      Task* t = r.task.get();
      enroll(r.task);
      touch(t);
      const Index level = r.op == Operation::Push
                              ? static_cast<Index>(target_order_.size())
                              : std::min<Index>(r.level, static_cast<Index>(target_order_.size()));
      target_order_.insert(target_order_.begin() + level, t);
      ev.level = level;
      break;
    }
    case Operation::Remove: {
      Task* t = find(r.name);
      if (t) {
        touch(t);
        ev.level = std::find(target_order_.begin(), target_order_.end(), t) - target_order_.begin();
        target_order_.erase(std::find(target_order_.begin(), target_order_.end(), t));
      }
      break;
    }
    case Operation::Swap: {
      Task* a = find(r.name);
      Task* b = find(r.other);
      ev.task = r.name + "," + r.other;
      if (a && b) {
        touch(a);
        touch(b);
        std::iter_swap(std::find(target_order_.begin(), target_order_.end(), a),
                       std::find(target_order_.begin(), target_order_.end(), b));
      }
      break;
    }
    case Operation::Move: {
      Task* t = find(r.name);
      if (t) {
        touch(t);
        target_order_.erase(std::find(target_order_.begin(), target_order_.end(), t));
        const Index level = std::min<Index>(r.level, static_cast<Index>(target_order_.size()));
        target_order_.insert(target_order_.begin() + level, t);
        ev.level = level;
      }
      break;
    }
    case Operation::Clear:
      for (Task* t : target_order_) touch(t);
      target_order_.clear();
      break;
    case Operation::Replace: {
      Task* t = r.task.get();
      Task* old = find(r.other);
      ev.task = r.other + "," + r.name;
      enroll(r.task);
      touch(t);
      if (old) {
        touch(old);
        const auto it = std::find(target_order_.begin(), target_order_.end(), old);
        ev.level = it - target_order_.begin();
        *it = t;
        registered(t)->replaces = old;
      } else {  // not reached: the requested order had it; an insertion at its level then
        const Index level = std::min<Index>(r.level, static_cast<Index>(target_order_.size()));
        target_order_.insert(target_order_.begin() + level, t);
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

void StackImpl::advance(double dt) {
  if (dt <= 0.0) return;
  for (Transition& tr : transitions_) {
    tr.progress = std::clamp(tr.progress + tr.direction * dt / tr.duration, 0.0, 1.0);
  }
}

void StackImpl::finishDue() {
  for (std::size_t i = 0; i < transitions_.size();) {
    Transition& tr = transitions_[i];
    if (tr.direction > 0 && tr.progress >= 1.0 - kEnd) {
      finish(i, true);
    } else if (tr.direction < 0 && tr.progress <= kEnd) {
      finish(i, false);
    } else {
      ++i;
    }
  }
}

void StackImpl::finish(std::size_t index, bool forward) {
  Transition tr = std::move(transitions_[index]);
  transitions_.erase(transitions_.begin() + static_cast<std::ptrdiff_t>(index));
  dirty_ = true;
  const double elapsed = time_ - tr.start_time;
  switch (tr.kind) {
    case TransitionKind::Activation:
      if (forward) {
        log(EventKind::ActivationFinished, tr.task, nullptr, levelIndex(tr.task), elapsed);
      } else {
        log(EventKind::Cancelled, tr.task, nullptr, levelIndex(tr.task), elapsed);
        levels_.erase(levels_.begin() + levelIndex(tr.task));
        releaseIfGone(tr.task);
      }
      break;
    case TransitionKind::Deactivation:
      if (forward) {
        log(EventKind::DeactivationFinished, tr.task, nullptr, levelIndex(tr.task), elapsed);
        levels_.erase(levels_.begin() + levelIndex(tr.task));
        releaseIfGone(tr.task);
      } else {
        log(EventKind::Cancelled, tr.task, nullptr, levelIndex(tr.task), elapsed);
      }
      break;
    case TransitionKind::Swap:
      if (forward) {
        const Index ia = levelIndex(tr.task);
        const Index ib = levelIndex(tr.lower);
        std::swap(levels_[ia], levels_[ib]);
        log(EventKind::SwapFinished, tr.task, tr.lower, std::min(ia, ib), elapsed);
      } else {
        log(EventKind::Cancelled, tr.task, tr.lower, levelIndex(tr.task), elapsed);
      }
      break;
    case TransitionKind::Direct:
      if (forward) {
        levels_ = tr.to;
        for (Task* t : tr.to) {
          if (RegistryEntry* reg = registered(t)) reg->replaces = nullptr;
        }
        log(EventKind::DirectFinished, nullptr, nullptr, -1, elapsed);
        for (Task* t : tr.from) releaseIfGone(t);
      } else {
        levels_ = tr.from;
        log(EventKind::Cancelled, nullptr, nullptr, -1, elapsed);
        for (Task* t : tr.to) releaseIfGone(t);
      }
      break;
  }
}

void StackImpl::startTransition(Transition tr, Index level) {
  tr.start_time = time_;
  const bool instant = options_.mode == Mode::Classic || tr.duration <= 0.0;
  EventKind started = EventKind::ActivationStarted;
  switch (tr.kind) {
    case TransitionKind::Activation:
      started = EventKind::ActivationStarted;
      break;
    case TransitionKind::Deactivation:
      started = EventKind::DeactivationStarted;
      break;
    case TransitionKind::Swap:
      started = EventKind::SwapStarted;
      break;
    case TransitionKind::Direct:
      started = EventKind::DirectStarted;
      break;
  }
  log(started, tr.task, tr.lower, level, instant ? 0.0 : tr.duration);
  if (tr.kind == TransitionKind::Activation) levels_.push_back(tr.task);
  if (instant) {
    tr.progress = 1.0;
    transitions_.push_back(std::move(tr));
    finish(transitions_.size() - 1, true);
  } else {
    transitions_.push_back(std::move(tr));
  }
}

void StackImpl::reconcile() {
  dirty_ = false;
  // Each pass that goes on starts or reverses a transition, and there are finitely many to
  // start: the loop ends long before kMaxPasses.
  for (int pass = 0;; ++pass) {
    if (pass == kMaxPasses) {
      throw NumericalError("the stack's planning loop did not end (a scheduler bug)");
    }
    bool changed = false;
    // 1. Transitions that now go against the requested order run backwards from where
    //    they are (no jump: alpha is continuous).
    for (Transition& tr : transitions_) {
      bool want_forward = true;
      switch (tr.kind) {
        case TransitionKind::Activation:
          // Undone from where it is. Above other levels, the blend method blends them between
          // the stacks with and without it (plan: the fork below it), so the level can vanish
          // without a jump; the activation method would give their null space one: there the level
          // finishes its activation and is removed the normal way.
          want_forward = inTarget(tr.task) || (options_.method == Method::Activation &&
                                               levelIndex(tr.task) + 1 != Index(levels_.size()));
          break;
        case TransitionKind::Deactivation:
          want_forward = !inTarget(tr.task);
          break;
        case TransitionKind::Swap:
          want_forward = desiredRank(tr.lower) < desiredRank(tr.task);
          break;
        case TransitionKind::Direct:
          want_forward = !(target_order_ == tr.from);
          break;
      }
      const int dir = want_forward ? 1 : -1;
      if (dir != tr.direction) {
        tr.direction = dir;
        tr.reversed = dir < 0;
        log(EventKind::Reversed, tr.task, tr.lower, tr.task ? levelIndex(tr.task) : -1,
            tr.duration);
      }
    }
    if (options_.strategy == Strategy::Direct && options_.mode == Mode::Smooth) {
      if (transitions_.empty() && levels_ != target_order_) {
        Transition tr{TransitionKind::Direct};
        tr.from = levels_;
        tr.to = target_order_;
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
      tr.from = levels_;
      tr.to = replacement_;
      tr.duration = 0.0;
      for (std::size_t i = 0; i < levels_.size(); ++i) {
        if (levels_[i] != replacement_[i]) tr.duration = durationFor(replacement_[i], levels_[i]);
      }
      startTransition(std::move(tr), -1);
      continue;
    }
    auto idle = [&](const Task* t) { return transitionOf(t) == nullptr; };
    // 2a. Deactivation of the lowest level, if it is no longer requested.
    if (!levels_.empty()) {
      Task* last = levels_.back();
      if (idle(last) && !inTarget(last)) {
        Transition tr{TransitionKind::Deactivation};
        tr.task = last;
        tr.duration = durationFor(last);
        startTransition(std::move(tr), static_cast<Index>(levels_.size()) - 1);
        changed = true;
      }
    }
    // 2b. Adjacent swaps of idle levels that are in the wrong order (bubble order: the
    //     fewest adjacent swaps, disjoint pairs concurrently).
    for (std::size_t i = 0; i + 1 < levels_.size();) {
      Task* up = levels_[i];
      Task* low = levels_[i + 1];
      if (idle(up) && idle(low) && desiredRank(low) < desiredRank(up)) {
        Transition tr{TransitionKind::Swap};
        tr.task = up;
        tr.lower = low;
        tr.duration = durationFor(up, low);
        tr.test.pending = options_.skip_compatible;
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
    //     that one (plan: the fork below it); a bounded number of such levels, then it waits.
    for (Task* t : target_order_) {
      if (levelIndex(t) >= 0) continue;
      if (!levels_.empty()) {
        const Transition* tr = transitionOf(levels_.back());
        if (tr && tr->kind == TransitionKind::Deactivation) break;
        if (tr && tr->kind == TransitionKind::Activation && options_.method == Method::Blend &&
            forkCount() >= kMaxForks) {
          break;
        }
      }
      Transition tr{TransitionKind::Activation};
      tr.task = t;
      tr.duration = durationFor(t);
      startTransition(std::move(tr), static_cast<Index>(levels_.size()));
      changed = true;
    }
    if (!changed) break;
  }
}

bool StackImpl::replacementsPending(std::vector<Task*>* to) {
  // An entry that left the requested order, with a requested task not in the stack that
  // was asked for in its place.
  bool any = false;
  *to = levels_;
  for (Task*& e : *to) {
    if (inTarget(e)) continue;
    for (const RegistryEntry& reg : registry_) {
      Task* n = reg.task.get();
      if (reg.replaces == e && inTarget(n) && levelIndex(n) < 0) {
        e = n;
        any = true;
        break;
      }
    }
  }
  return any;
}

std::size_t StackImpl::forkCount() const {
  // Levels being (de)activated with levels below them: each one doubles the evaluation of the
  // stack below it (blend method).
  std::size_t n = 0;
  for (std::size_t i = 0; i + 1 < levels_.size(); ++i) {
    const Transition* tr = transitionOf(levels_[i]);
    if (tr && (tr->kind == TransitionKind::Activation || tr->kind == TransitionKind::Deactivation))
      ++n;
  }
  return n;
}

Transition* StackImpl::transitionOf(const Task* t) { return detail::transitionOf(transitions_, t); }

const Transition* StackImpl::transitionOf(const Task* t) const {
  return detail::transitionOf(const_cast<std::vector<Transition>&>(transitions_), t);
}

bool StackImpl::inTarget(const Task* t) const {
  return std::find(target_order_.begin(), target_order_.end(), t) != target_order_.end();
}

Index StackImpl::desiredRank(const Task* t) const {
  // The requested order, then the tasks being removed in their current order (so that they
  // keep their relative order on the way down and leave from the bottom).
  const auto it = std::find(target_order_.begin(), target_order_.end(), t);
  if (it != target_order_.end()) return it - target_order_.begin();
  Index rank = static_cast<Index>(target_order_.size());
  for (const Task* e : levels_) {
    if (e == t) return rank;
    if (!inTarget(e)) ++rank;
  }
  return rank;
}

Index StackImpl::levelIndex(const Task* t) const {
  const auto it = std::find(levels_.begin(), levels_.end(), t);
  return it == levels_.end() ? -1 : it - levels_.begin();
}

StackImpl::RegistryEntry* StackImpl::registered(const Task* t) {
  for (auto& r : registry_) {
    if (r.task.get() == t) return &r;
  }
  return nullptr;
}

double StackImpl::durationFor(const Task* a, const Task* b) {
  // The duration of the most recent operation that named one of the tasks.
  const RegistryEntry* ra = registered(a);
  const RegistryEntry* rb = b ? registered(b) : nullptr;
  if (ra && rb) return ra->seq >= rb->seq ? ra->duration : rb->duration;
  if (ra) return ra->duration;
  if (rb) return rb->duration;
  return options_.duration;
}

bool StackImpl::inUse(const Task* t) const {
  if (inTarget(t) || levelIndex(t) >= 0) return true;
  // A direct blend still evaluates the tasks of both its stacks.
  for (const Transition& tr : transitions_) {
    if (tr.task == t || tr.lower == t) return true;
    if (std::find(tr.from.begin(), tr.from.end(), t) != tr.from.end()) return true;
    if (std::find(tr.to.begin(), tr.to.end(), t) != tr.to.end()) return true;
  }
  return false;
}

bool StackImpl::requested(const Task* t) const {
  return std::find(requested_at_step_.begin(), requested_at_step_.end(), t) !=
         requested_at_step_.end();
}

void StackImpl::dropFailed(Task* t) {
  // Its evaluation failed and its removal is requested: without its J and ref there is no
  // continuous law to leave by, so it leaves at once (logged "dropped"); the transitions it
  // takes part in are cancelled, a direct blend goes on without it.
  const Index level = levelIndex(t);
  for (std::size_t i = transitions_.size(); i-- > 0;) {
    Transition& tr = transitions_[i];
    if (tr.kind == TransitionKind::Direct) {
      tr.from.erase(std::remove(tr.from.begin(), tr.from.end(), t), tr.from.end());
      tr.to.erase(std::remove(tr.to.begin(), tr.to.end(), t), tr.to.end());
    } else if (tr.task == t || tr.lower == t) {
      transitions_.erase(transitions_.begin() + static_cast<std::ptrdiff_t>(i));
    }
  }
  if (level >= 0) levels_.erase(levels_.begin() + level);
  log(EventKind::Dropped, t, nullptr, level, 0.0);
  dirty_ = true;
  releaseIfGone(t);
}

void StackImpl::forget(const Task* t) {
  // A task that leaves the registry is no longer the one a replacement waits for.
  for (auto& reg : registry_) {
    if (reg.replaces == t) reg.replaces = nullptr;
  }
}

void StackImpl::releaseIfGone(Task* t) {
  if (inUse(t)) return;
  forget(t);
  for (std::size_t i = 0; i < registry_.size(); ++i) {
    if (registry_[i].task.get() == t) {
      registry_.erase(registry_.begin() + static_cast<std::ptrdiff_t>(i));
      return;
    }
  }
}

void StackImpl::log(EventKind kind, const Task* t, const Task* other, Index level,
                    double duration) {
  record({time_, kind, t ? t->name() : "", other ? other->name() : "", level, duration});
}

void StackImpl::record(Event ev) {
  // A bounded log: past max_events, the oldest half goes (rare, at a structural change).
  // Every event goes through here, the requests' too (docs/architecture.md, "Bounded logs and
  // queues").
  if (options_.max_events > 0 && events_.size() >= options_.max_events) {
    events_.erase(events_.begin(),
                  events_.begin() + static_cast<std::ptrdiff_t>((events_.size() + 1) / 2));
  }
  events_.push_back(std::move(ev));
}

void StackImpl::syncPresent() {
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

}  // namespace smoothstack::detail
