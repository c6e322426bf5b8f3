// Evaluation of the blend of a step. Unbounded, the affine evaluator: the levels below a
// level receive its qdot affinely, so a choice whose alternatives leave the same null space
// (a swap) is blended where it stands and the levels below are computed once; a fork (a level
// being (de)activated above others) evaluates the slots below it twice, in a cascade of its
// own. Bounded (evaluate_bounded.cpp), the same walk with every cascade under the box.
#include <algorithm>

#include "impl.hpp"

namespace smoothstack::detail {

void StackImpl::evaluate() {
  for (Transition& tr : transitions_) tr.progress_used = tr.progress;
  plan({levels_, transitions_, options_.profile, options_.method}, blend_);
  evaluated_ = true;
  sizeForks(blend_);
  const bool direct =
      std::any_of(transitions_.begin(), transitions_.end(),
                  [](const Transition& t) { return t.kind == TransitionKind::Direct; });
  // A swap's compatibility must hold in every branch it is evaluated in: start from the most
  // permissive verdict and keep the weakest.
  bool checking = false;
  for (Transition& tr : transitions_) {
    if (tr.test.pending) {
      tr.test.verdict = Verdict::Skip;
      checking = true;
    }
  }
  if (diagnostics_.size() != blend_.reported().size()) {
    diagnostics_.resize(blend_.reported().size());
  }
  if (blendHasInequalities()) {
    evaluateInequality();
  } else if (bounded_) {
    // The verdict of the unbounded laws decides where no bound holds (the laws are then the
    // same); where one holds, the bounded laws of both orders must agree.
    if (checking && !direct) {
      cascade_.reset();
      walk(0, 0, 0);
      for (Transition& tr : transitions_) {
        tr.test.unbounded = tr.test.verdict;
        if (tr.test.pending) tr.test.verdict = Verdict::Skip;
      }
    }
    evaluateBounded();
    if (checking && !direct && !any_saturated_) {
      for (Transition& tr : transitions_) tr.test.verdict = tr.test.unbounded;
    }
  } else {
    changes_ = 0;
    saturation_.clear();
    cascade_.reset();
    walk(0, 0, 0);
    reportResiduals(cascade_.qdot());
  }
  for (Transition& tr : transitions_) {
    if (!tr.test.pending) continue;
    tr.test.pending = false;
    tr.test.skip = tr.test.verdict == Verdict::Skip;
    tr.test.in_place = tr.test.verdict == Verdict::DeactivateInPlace;
  }
}

Index StackImpl::addLevel(Cascade& c, const BlendLevel& level, double weight, bool damped) {
  const Task* t = level.task;
  const double thr = options_.rank_threshold;
  if (!level.second && level.scale == 1.0) {
    return c.addLevel(t->jacobian(), t->reference(), damped ? damping(t) : 0.0, thr, weight);
  }
  if (!level.second) {
    // Eq. 15 with one task: its rows scaled.
    if (!(level.scale > 0.0)) return 0;
    const Index m = t->rows();
    pairJ_.topRows(m) = level.scale * t->jacobian();
    pairRef_.head(m) = level.scale * t->reference();
    return c.addLevel(pairJ_.topRows(m), pairRef_.head(m), damped ? damping(t) : 0.0, thr, weight);
  }
  // Eq. 15/16 inside the null space of the levels above: one level [s_1 J_1; s_2 J_2]. The
  // pair is one level: it takes the larger of the two tasks' dampings.
  const Task* s = level.second;
  const Index m1 = t->rows();
  const Index m2 = s->rows();
  pairJ_.topRows(m1) = level.scale * t->jacobian();
  pairJ_.middleRows(m1, m2) = level.second_scale * s->jacobian();
  pairRef_.head(m1) = level.scale * t->reference();
  pairRef_.segment(m1, m2) = level.second_scale * s->reference();
  const double d = damped ? std::max(damping(t), damping(s)) : 0.0;
  const Index r0 = c.nullspaceDim();
  c.addLevel(pairJ_.topRows(m1 + m2), pairRef_.head(m1 + m2), d, thr, weight);
  return r0 - c.nullspaceDim();
}

void StackImpl::addLevels(Cascade& c, std::size_t begin, std::size_t count, bool diagnose) {
  const std::vector<BlendLevel>& levels = blend_.levels();
  for (std::size_t k = begin; k < begin + count; ++k) {
    const BlendLevel& l = levels[k];
    const Index rank = addLevel(c, l);
    if (!diagnose) continue;
    if (l.entry >= 0) diagnostics_[l.entry] = {rank, 0.0, c.nullspaceDim()};
    if (l.second_entry >= 0) diagnostics_[l.second_entry] = {0, 0.0, c.nullspaceDim()};
  }
}

Verdict StackImpl::orderVerdict(double difference) const {
  // Section IV-C: the two orders give the same law, to the tolerance.
  return difference <= options_.compatibility_tolerance ? Verdict::Skip : Verdict::Swap;
}

void StackImpl::reportResiduals(const VectorXd& qdot) {
  const std::vector<const Task*>& reported = blend_.reported();
  for (std::size_t i = 0; i < reported.size(); ++i) {
    diagnostics_[i].residual =
        residualNorm(reported[i]->jacobian(), reported[i]->reference(), qdot);
  }
}

void StackImpl::sizeForks(const Blend& b) {
  // Allocates only when the stack's structure needs deeper forks than ever before.
  // Under the box, or with the fading null space, a swap may fork too.
  const std::size_t need = b.forks(bounded_ || fades());
  const Index rows = cascade_.maxRows();
  while (forks_.size() < need) {
    forks_.emplace_back(nv_, rows);
    forks_.back().setNullSpaceFade(options_.null_space_fade);
  }
  while (saved_.size() < need + 1) saved_.emplace_back(VectorXd::Zero(nv_));
  for (Cascade& c : forks_) c.reserveRows(rows);
}

void StackImpl::walk(std::size_t slot, std::size_t depth, std::size_t forks_above) {
  // The slots from `slot` on, into cascadeAt(depth), which holds the slots above. The
  // diagnostics are those of the first alternative of every choice: it is evaluated last.
  Cascade& c = cascadeAt(depth);
  const bool boxed = c.boxState() != nullptr;  // the bounded walk (evaluate_bounded.cpp)
  const std::vector<BlendSlot>& slots = blend_.slots();
  for (std::size_t s = slot; s < slots.size(); ++s) {
    const BlendSlot& sl = slots[s];
    const bool last = s + 1 == slots.size();
    if (!sl.choice) {
      addLevels(c, sl.begin, sl.first, true);
    } else if (sl.rejoins && !(boxed && undampedBelow(s)) && !fadedChoice(sl)) {
      evaluateChoice(c, sl, last);
      if (last && boxed) return;  // each alternative was a whole law, finished
    } else if (last && sl.first == 1 && sl.second == 0 && !boxed && !fades()) {
      // Eq. 19: at the bottom, the blend of the stacks with and without the level is its
      // contribution weighted, one level (under the box, the two laws: a weighted step from
      // inside the box may leave it; with the fading null space too: each law's explicit
      // minimum-norm level is not affine in the weight).
      const BlendLevel& l = blend_.levels()[sl.begin];
      const Index rank = addLevel(c, l, sl.first_weight);
      diagnostics_[l.entry] = {rank, 0.0, c.nullspaceDim()};
    } else {
      // A fork: the second alternative and the slots below it in a cascade of its own (its qdot
      // kept in the fork's own slot: the first alternative's slots below fork again at the same
      // depth), then the first alternative here; blended at the end.
      Cascade& other = cascadeAt(depth + 1);
      other.copyStateFrom(c);
      inheritBox(other, c);
      addLevels(other, sl.begin + sl.first, sl.second, true);
      walk(s + 1, depth + 1, forks_above + 1);
      saved_[forks_above] = other.qdot();
      if (boxed) countBoxed(other);
      addLevels(c, sl.begin, sl.first, true);
      walk(s + 1, depth, forks_above + 1);
      if (sl.test) {
        // (Under the box, a swap with an undamped level below: its two laws compared.)
        const double diff = (c.qdot() - saved_[forks_above]).lpNorm<Eigen::Infinity>();
        sl.test->test.verdict = std::min(sl.test->test.verdict, orderVerdict(diff));
      }
      c.qdot() = sl.first_weight * c.qdot() + sl.second_weight * saved_[forks_above];
      return;
    }
  }
  // Under the box, the implicit last level is the minimum norm under it, where a bound held;
  // on a faded basis it is explicit, boxed or not (Cascade::finishLevels).
  if (boxed || c.faded()) c.finishLevels();
}

bool StackImpl::fadedChoice(const BlendSlot& slot) const {
  // The two orders of a swap leave the same exact null space, not the same faded one (a
  // level's weak directions depend on the levels above it): with the fading null space, a
  // choice with a damped level forks, and the levels below are solved in each alternative.
  if (!fades()) return false;
  const std::vector<BlendLevel>& levels = blend_.levels();
  for (std::size_t k = slot.begin; k < slot.begin + slot.first + slot.second; ++k) {
    const BlendLevel& l = levels[k];
    if (damping(l.task) > 0.0 || (l.second && damping(l.second) > 0.0)) return true;
  }
  return false;
}

bool StackImpl::undampedBelow(std::size_t slot) const {
  // Under the box, a damped level's bounded least squares is Lipschitz in the qdot it starts
  // from; an undamped one's is not (its lexicographic optimum can jump), so a blend swept
  // through it by alpha could jump too.
  const std::vector<BlendSlot>& slots = blend_.slots();
  const std::vector<BlendLevel>& levels = blend_.levels();
  if (slot + 1 >= slots.size()) return false;
  for (std::size_t k = slots[slot + 1].begin; k < levels.size(); ++k) {
    const BlendLevel& l = levels[k];
    if (!l.second && !(l.scale > 0.0)) continue;
    const double d = l.second ? std::max(damping(l.task), damping(l.second)) : damping(l.task);
    if (!(d > 0.0)) return true;
  }
  return false;
}

void StackImpl::evaluateChoice(Cascade& c, const BlendSlot& slot, bool last) {
  // Both alternatives from the same state, blended here (eq. 18; the direct blend).
  Transition* tested = slot.test;
  const bool activation = options_.method == Method::Activation;
  const std::vector<BlendLevel>& levels = blend_.levels();
  bool damped = false;
  for (std::size_t k = slot.begin; k < slot.begin + slot.first; ++k) {
    damped = damped || damping(levels[k].task) > 0.0;
  }
  // (Under the box, the test compares the bounded alternatives only: evaluate().)
  const bool boxed = c.boxState() != nullptr;
  const bool damped_test = tested && damped && !activation && !boxed;
  if (damped_test) {
    undampedOrders(c, slot);
    pair_above_ = c.qdot();  // the pair's contribution is measured from here
  }
  branch_.copyStateFrom(c);
  inheritBox(branch_, c);
  addLevels(branch_, slot.begin + slot.first, slot.second, true);
  addLevels(c, slot.begin, slot.first, true);
  if (last && boxed) {
    // Under the box, at the bottom: each alternative with its minimum-norm level, two whole
    // laws blended (nothing below to solve once from the blend).
    branch_.finishLevels();
    c.finishLevels();
  }
  if (tested) {
    // Compatibility: compare the two leaves of this choice.
    Verdict v = orderVerdict((c.qdot() - branch_.qdot()).lpNorm<Eigen::Infinity>());
    if (v == Verdict::Swap && damped_test) v = dampedVerdict(slot, last, c.qdot(), branch_.qdot());
    tested->test.verdict = std::min(tested->test.verdict, v);
  }
  c.qdot() = slot.first_weight * c.qdot() + slot.second_weight * branch_.qdot();
  if (boxed) {
    // The levels below continue from the blend: where the second alternative held a bound,
    // the minimum-norm level under the box must run too.
    countBoxed(branch_);
    const ActiveSet& set = *branch_.boxState();
    if (set.held()) c.boxState()->markHeld();
    if (!set.converged()) c.boxState()->markNotConverged();
  }
}

}  // namespace smoothstack::detail
