// The bounded mode of the Cascade (cascade.hpp) and its state (active_set.hpp): each level's
// least squares under lower <= qdot <= upper by a primal active set (addBoundedLevel), the
// minimum-norm level under the box and the saturation report (finishBounded), and the
// ActiveSet that carries the held bounds from one solve to the next.
#include "smoothstack/active_set.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "smoothstack/cascade.hpp"

namespace smoothstack {

const char* toString(BoundSide side) noexcept {
  return side == BoundSide::Lower ? "lower" : "upper";
}

void Cascade::setBox(const VectorXd* lower, const VectorXd* upper, ActiveSet* state) {
  box_lower_ = lower;
  box_upper_ = upper;
  box_ = state;
  // The fixed levels and the minimum-norm level have up to nv rows: sized once, here.
  if (state) reserveRows(nv_);
}

void Cascade::prepareScratch() {
  // Allocates on first use, or when the sizes grow.
  if (!trial_) trial_ = std::make_unique<Cascade>(nv_, std::max<Index>(max_rows_, 1));
  Cascade& x = *trial_;
  if (x.nv_ != nv_) x.resize(nv_, std::max<Index>(max_rows_, 1));
  x.reserveRows(max_rows_);
  if (x.metric_seen_ != metric_rev_) {
    x.has_metric_ = has_metric_;
    x.metric_scale_ = metric_scale_;
    if (has_metric_) {
      x.Z0_ = Z0_;
      x.metric_ = metric_;
    }
    x.metric_seen_ = metric_rev_;
  }
  if (xcur_.size() != nv_) {  // (proj_ is sized with the cascade: resize)
    xcur_.resize(nv_);
    xprev_.resize(nv_);
    box_idx_.resize(nv_);
    box_val_.resize(nv_);
    tabu_.assign(static_cast<std::size_t>(nv_), 0);
  }
}

bool Cascade::inBox(Index j, double x) const {
  // The bounds' round-off tolerance, relative to each bound (as the tolerance lambda below).
  const double lo = (*box_lower_)(j);
  const double hi = (*box_upper_)(j);
  return x <= hi + 1e-12 * (1.0 + std::abs(hi)) && x >= lo - 1e-12 * (1.0 + std::abs(lo));
}

Index Cascade::addBoundedLevel(const Eigen::Ref<const MatrixXd>& J,
                               const Eigen::Ref<const VectorXd>& ref, double damping,
                               double rank_threshold, bool min_norm) {
  // The level's least squares under the box, in the affine set x_{i-1} + range(Z) the levels
  // above leave -- itself inside the box. A primal active set: the iterate x stays feasible;
  // each pass solves the level with its held variables fixed (an exact level in this null
  // space, then the level: together the equality-constrained least squares, damping
  // included, since the fixed step is orthogonal to the level's), then x moves towards that
  // solution until a bound blocks it (the bound joins the set) or reaches it (a bound whose
  // multiplier has the wrong sign leaves). The levels below get the null space of the level's
  // own rows: their own least squares keep its value J x and meet the box again.
  const VectorXd& lo = *box_lower_;
  const VectorXd& hi = *box_upper_;
  const Index level = level_count_;
  std::vector<signed char>& set = box_->set(level);
  std::vector<double>& rates = box_->rates(level);
  prepareScratch();
  bool any = false;
  for (Index j = 0; j < nv_; ++j) {
    signed char& st = set[j];
    if (lo(j) == hi(j)) st = 1;  // an equality: always held
    if ((st == 1 && !std::isfinite(lo(j))) || (st == 2 && !std::isfinite(hi(j)))) st = 0;
    any = any || st != 0;
    rates[j] = 0.0;
    tabu_[j] = 0;
  }
  auto tolerance = [&](Index j, bool up) { return 1e-12 * (1.0 + std::abs(up ? hi(j) : lo(j))); };
  xprev_ = qdot_;
  if (!any && !min_norm) {  // (the minimum-norm level tried it already: minNormStepInBox)
    // The common case: the level's unbounded solution is inside the box. addLevelImpl
    // commits it only then; a level that adds nothing leaves qdot, which must be inside
    // too (below no level, 0 need not be).
    box_check_ = true;
    box_rejected_ = false;
    const Index k = addLevelImpl(J, ref, damping, rank_threshold, 1.0, false);
    box_check_ = false;
    bool inside = !box_rejected_;
    for (Index j = 0; j < nv_ && inside; ++j) inside = inBox(j, qdot_(j));
    if (inside) {
      ++level_count_;
      return k;
    }
    // Nothing was committed: the state is still the levels above's.
  }
  // A feasible start holding the warm set: x_{i-1} (inside the box below the first level),
  // clamped. A primal active set holds only bounds that hold at its iterate: at the first
  // level (no levels above: any x is in the affine set) the warm set's bounds are put in
  // x; below, a warm bound that x_{i-1} does not sit on is dropped.
  // Below the first level, the warm set is first tried as it is: if the level's solution
  // with it is feasible, that is the start (it holds the set); else the set is cut down.
  xcur_ = xprev_.cwiseMax(lo).cwiseMin(hi);
  const bool first = nullspaceDim() == nv_;
  bool try_warm = false;
  for (Index j = 0; j < nv_; ++j) {
    if (set[j] == 0) continue;
    const double b = set[j] == 1 ? lo(j) : hi(j);
    if (first) {
      xcur_(j) = b;
    } else if (std::abs(xcur_(j) - b) > tolerance(j, set[j] == 2)) {
      try_warm = true;
    }
  }
  const Index cap = 4 * nv_ + 8;
  Index changes = 0;
  Index released = -1;
  Index rank = 0;
  for (Index pass = 0;; ++pass) {
    Index s = 0;
    for (Index j = 0; j < nv_; ++j) {
      if (set[j] == 0) continue;
      box_idx_(s) = static_cast<int>(j);
      box_val_(s) = set[j] == 1 ? lo(j) : hi(j);
      ++s;
    }
    trial_->copyStateFrom(*this);  // the levels above (this is not changed until the commit)
    if (s > 0) trial_->fixVariables(box_idx_.head(s), box_val_.head(s));
    if (min_norm) {
      // min 1/2 ||x||_W^2 in the affine set left: the projection, and the multipliers of
      // the held variables as the unbounded cascade's last level gives them (x^T W D).
      // (On a faded basis, from the point before the fixed level: minNormMultipliers.)
      const VectorXd* anchor = faded_ ? &xprev_ : nullptr;
      trial_->projectMinNorm(proj_, anchor);
      trial_->qdot_ = proj_;
      trial_->minNormMultipliers(anchor);
      rank = trial_->nullspaceDim();
    } else {
      rank = trial_->addLevel(J, ref, damping, rank_threshold, 1.0);
    }
    const VectorXd& target = trial_->qdot_;
    if (try_warm) {
      try_warm = false;
      bool feasible = true;
      for (Index j = 0; j < nv_ && feasible; ++j) {
        feasible = inBox(j, target(j));
        if (set[j] != 0) {
          feasible = feasible && std::abs(target(j) - (set[j] == 1 ? lo(j) : hi(j))) <=
                                     tolerance(j, set[j] == 2);
        }
      }
      if (feasible) {
        xcur_ = target;
      } else {
        for (Index j = 0; j < nv_; ++j) {
          if (set[j] != 0 &&
              std::abs(xcur_(j) - (set[j] == 1 ? lo(j) : hi(j))) > tolerance(j, set[j] == 2))
            set[j] = 0;
        }
        --pass;
        continue;
      }
    }
    if (pass > 0) box_->addPasses(1);
    // The first bound met on the way from xcur_ to target.
    Index block = -1;
    signed char side = 0;
    double t = 1.0, worst = 0.0;
    for (Index j = 0; j < nv_; ++j) {
      if (set[j] != 0) continue;
      const double above = target(j) - hi(j);
      const double below = lo(j) - target(j);
      const bool up = above > below;
      const double viol = up ? above : below;
      if (!(viol > tolerance(j, up))) continue;
      const double room = up ? hi(j) - xcur_(j) : xcur_(j) - lo(j);
      const double tj = std::clamp(room / (viol + room), 0.0, 1.0);
      if (block < 0 || tj < t || (tj == t && viol > worst)) {
        block = j;
        t = tj;
        worst = viol;
        side = up ? 2 : 1;
      }
    }
    if (block >= 0) {
      // Released, then blocked at once without progress: keep it (degenerate multiplier).
      if (block == released && t == 0.0) tabu_[block] = 1;
      released = -1;
      xcur_ += t * (target - xcur_);
      set[block] = side;
      xcur_(block) = side == 2 ? hi(block) : lo(block);
      if (++changes > cap + nv_) {  // not reached: each addition fixes a free variable
        box_->markNotConverged();
        break;
      }
      continue;
    }
    xcur_ = target;
    if (s == 0) break;
    // Multipliers of this level's least squares: d(objective)/d(value) of each held
    // variable, objective 1/2 ||J x - ref||^2 + damping/2 ||x - x_{i-1}||^2 (the damping
    // term's share: the fixed step, see fixVariables). A bound held rightly would improve
    // the objective if moved outward: rate >= 0.
    Index best = -1;
    double best_rate = 0.0;
    for (Index e = 0; e < s; ++e) {
      const Index j = box_idx_(e);
      const double g = trial_->grad_(e) + damping * trial_->fix_rate_(e);
      const double release = set[j] == 2 ? g : -g;  // > 0: moving it inside improves
      rates[j] = std::abs(release) > trial_->gtol_(e) ? -release : 0.0;  // 0: round-off
      if (lo(j) == hi(j) || tabu_[j]) continue;
      if (release > trial_->gtol_(e) && release > best_rate) {
        best = e;
        best_rate = release;
      }
    }
    if (best < 0) break;
    if (changes >= cap) {
      box_->markNotConverged();
      break;
    }
    released = box_idx_(best);
    set[released] = 0;
    ++changes;
  }
  box_->addChanges(changes);
  for (Index j = 0; j < nv_; ++j) {
    if (set[j] != 0 && lo(j) != hi(j)) box_->markHeld();
  }
  // Commit: the null space of the level's own rows (none needed below the minimum-norm
  // level), qdot = the level's solution.
  if (!min_norm) addLevelImpl(J, ref, damping, rank_threshold, 1.0, false);
  qdot_ = xcur_;
  ++level_count_;
  return rank;
}

bool Cascade::minNormStepInBox() {
  // The unbounded minimum-norm level, taken if it stays inside the box.
  projectMinNorm(proj_);
  for (Index j = 0; j < nv_; ++j) {
    if (!inBox(j, proj_(j))) return false;
  }
  qdot_ = proj_;
  return true;
}

void Cascade::finishBounded() {
  const VectorXd& lo = *box_lower_;
  const VectorXd& hi = *box_upper_;
  if ((box_->held() || faded_) && nullspaceDim() > 0) {
    // The implicit last level, min ||qdot||_W, under the box: where a bound held (or on a
    // faded basis, see finishLevels), the levels' steps need not be the minimum norm of the
    // final set any more.
    // Its unbounded solution first: strictly convex, so if inside the box it is the answer
    // (the common case, and no QR of an nv-row level). A cascade may get here without a level
    // of its own (one continuing from another's state): its workspaces are sized here.
    prepareScratch();
    if (minNormStepInBox()) {
      std::vector<signed char>& set = box_->set(level_count_);
      std::vector<double>& rates = box_->rates(level_count_);
      for (Index j = 0; j < nv_; ++j) {
        set[j] = lo(j) == hi(j) ? 1 : 0;
        rates[j] = 0.0;
      }
    } else {
      addBoundedLevel(sel_.topRows(0), u_.head(0), 0.0, 0.0, true);
      --level_count_;  // not one of the caller's levels
    }
  }
  qdot_ = qdot_.cwiseMax(lo).cwiseMin(hi);  // round-off of the fixed levels
  std::vector<Saturation>& out = box_->saturationOut();
  out.clear();
  const Index levels = std::min(box_->levels(), level_count_ + 1);
  for (Index j = 0; j < nv_; ++j) {
    const bool at_hi = std::isfinite(hi(j)) && qdot_(j) >= hi(j) - 1e-12 * (1.0 + std::abs(hi(j)));
    const bool at_lo = std::isfinite(lo(j)) && qdot_(j) <= lo(j) + 1e-12 * (1.0 + std::abs(lo(j)));
    if (!at_hi && !at_lo) continue;
    // A joint that merely rests on a bound no level holds (an unused joint at a limit) is
    // not reported: the box changes nothing there, as in the unbounded solve.
    const signed char held = at_hi ? 2 : 1;
    bool in_set = lo(j) == hi(j);
    for (Index l = 0; l < levels && !in_set; ++l) in_set = box_->set(l)[j] == held;
    if (!in_set) continue;
    Saturation sat;
    sat.joint = j;
    sat.side = at_hi ? BoundSide::Upper : BoundSide::Lower;
    sat.value = at_hi ? hi(j) : lo(j);
    qdot_(j) = sat.value;  // on the bound, not 1e-16 off it
    if (lo(j) != hi(j)) {
      for (Index l = 0; l < levels; ++l) {
        if (box_->set(l)[j] == held && box_->rates(l)[j] > 0.0) {
          sat.level = l;
          sat.multiplier = box_->rates(l)[j];
          break;
        }
      }
    }
    out.push_back(sat);
  }
}

void ActiveSet::resize(Index nv) {
  nv_ = nv;
  sets_.clear();
  rates_.clear();
  saturation_.clear();
  saturation_.reserve(static_cast<std::size_t>(nv));
  changes_ = passes_ = 0;
  converged_ = true;
  held_ = false;
}

void ActiveSet::copyWarmStart(const ActiveSet& other) {
  if (other.nv_ != nv_) resize(other.nv_);
  for (Index l = 0; l < other.levels(); ++l) {
    std::copy(other.sets_[l].begin(), other.sets_[l].end(), set(l).begin());
  }
  for (Index l = other.levels(); l < levels(); ++l) std::fill(sets_[l].begin(), sets_[l].end(), 0);
}

void ActiveSet::copyLevels(const ActiveSet& other, Index levels) {
  for (Index l = 0; l < levels && l < other.levels(); ++l) {
    std::copy(other.sets_[l].begin(), other.sets_[l].end(), set(l).begin());
    std::copy(other.rates_[l].begin(), other.rates_[l].end(), rates_[l].begin());
  }
}

std::vector<signed char>& ActiveSet::set(Index level) {
  while (levels() <= level) {
    sets_.emplace_back(static_cast<std::size_t>(nv_), 0);
    rates_.emplace_back(static_cast<std::size_t>(nv_), 0.0);
  }
  return sets_[static_cast<std::size_t>(level)];
}

std::vector<double>& ActiveSet::rates(Index level) {
  set(level);
  return rates_[static_cast<std::size_t>(level)];
}

void ActiveSet::beginSolve() {
  changes_ = passes_ = 0;
  converged_ = true;
  held_ = false;
}

}  // namespace smoothstack
