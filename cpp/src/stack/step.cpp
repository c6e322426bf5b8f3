// One control step: hand-off of the requests, the kinematics and task validation (nothing
// changes if it fails), the requests applied, the bounds, the plan and its evaluation, the
// clock and the transitions advanced.
#include <algorithm>
#include <cmath>
#include <utility>

#include "impl.hpp"
#include "smoothstack/errors.hpp"

namespace smoothstack::detail {

const VectorXd& StackImpl::step(double dt, const Eigen::Ref<const VectorXd>* q) {
  if (!std::isfinite(dt) || dt < 0.0) {
    throw InvalidInput("dt must be finite and >= 0, got " + std::to_string(dt));
  }
  std::lock_guard<std::mutex> state_lock(state_mutex_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    processing_.swap(pending_);  // O(1): step never waits on requesters for long
    // The requested order these requests lead to (later ones wait for the next step): what
    // must be evaluable at this step. No allocation once the stack has had its size.
    requested_at_step_.clear();
    for (const TaskPtr& t : requested_order_) requested_at_step_.push_back(t.get());
  }
  validateTasks(q);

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
  // Compatible swaps found by an evaluation are done at once (Section IV-C); the stack is
  // then planned and evaluated again in the same step. Each pass that goes on ends at least
  // one transition, so the loop ends after at most as many passes as there were swaps.
  for (int pass = 0;; ++pass) {
    if (pass == kMaxPasses) {
      throw NumericalError("the stack's skip loop did not end (a scheduler bug)");
    }
    if (dirty_) reconcile();
    evaluate();
    if (!applyTests()) break;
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

void StackImpl::validateTasks(const Eigen::Ref<const VectorXd>* q) {
  // The kinematics every task reads, once per step: a robot shared by several tasks skips
  // the repeated update (its update() returns at once for the q it already has).
  auto updateKinematics = [&](const Task& t) {
    Kinematics* k = t.kinematics();
    if (!k || !q) return false;
    if (q->size() != k->nq()) {
      throw InvalidInput("q has " + std::to_string(q->size()) + " entries, the robot of task '" +
                         t.name() + "' has nq = " + std::to_string(k->nq()));
    }
    return k->update(*q);
  };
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
    validateTaskInequalities(t);
  };
  for (auto& r : registry_) r.moved_kinematics = false;
  for (auto& r : processing_) r.moved_kinematics = false;
  // The rule that keeps a failing task from jamming the stack (docs/architecture.md, "A
  // failing task"): only a task in the requested order must be evaluable. A task already in
  // the stack whose removal is requested and that fails leaves at this step (dropFailed); a
  // task not yet in the stack whose request was undone (pushed, then removed or cleared)
  // never enters, so it is neither updated nor checked. Any other failure fails the step,
  // with nothing changed.
  try {
    for (auto& r : registry_) {
      r.failed = false;
      try {
        r.moved_kinematics = updateKinematics(*r.task);
        check(*r.task);
      } catch (const std::exception&) {
        if (requested(r.task.get())) throw;
        r.failed = true;
      }
    }
    for (auto& r : processing_) {
      if (!r.task || registered(r.task.get()) || !requested(r.task.get())) continue;
      r.moved_kinematics = updateKinematics(*r.task);
      check(*r.task);  // updated once per step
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
}

bool StackImpl::applyTests() {
  bool any = false;
  for (std::size_t i = 0; i < transitions_.size();) {
    Transition& tr = transitions_[i];
    if (!tr.test.skip && !tr.test.in_place) {
      ++i;
      continue;
    }
    Task* up = tr.task;
    Task* low = tr.lower;
    const bool in_place = tr.test.in_place;
    log(EventKind::SwapSkipped, up, low, levelIndex(up), 0.0);
    transitions_.erase(transitions_.begin() + static_cast<std::ptrdiff_t>(i));
    if (in_place) {
      // Damped compatible tasks: the task being removed leaves from where it is; at alpha = 0
      // the law is the one just computed (no jump).
      Transition d{TransitionKind::Deactivation};
      d.task = up;
      d.duration = durationFor(up);
      startTransition(std::move(d), levelIndex(up));
    } else {
      std::swap(levels_[levelIndex(up)], levels_[levelIndex(low)]);
    }
    any = true;
  }
  return any;
}

void StackImpl::computeBounds(double dt, const Eigen::Ref<const VectorXd>* q) {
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

}  // namespace smoothstack::detail
