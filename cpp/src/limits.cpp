#include "smoothstack/limits.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// The bound on qdot towards a limit at distance d (>= 0: inside) [rad or m].
double towards(double d, double v, double gain, double dt, double a) {
  // dt = 0 (a stack step that does not advance): no position term, only the braking one.
  // Outside, it then only stops the joint from going further out.
  const double step = dt > 0.0 ? gain * d / dt : (d >= 0.0 ? kInf : 0.0);
  if (d >= 0.0) {
    double b = std::min(v, step);
    if (std::isfinite(a)) b = std::min(b, std::sqrt(2.0 * a * d));
    return b;
  }
  return std::max(-v, step);  // outside: back at bounded speed
}
}  // namespace

const char* toString(BoundSide side) noexcept {
  return side == BoundSide::Lower ? "lower" : "upper";
}

void validateLimitOptions(const LimitOptions& o) {
  if (!std::isfinite(o.margin) || o.margin < 0.0) {
    throw InvalidInput("limit margin must be finite and >= 0, got " + std::to_string(o.margin));
  }
  if (!std::isfinite(o.gain) || !(o.gain > 0.0) || o.gain > 1.0) {
    throw InvalidInput("limit gain must be in (0, 1], got " + std::to_string(o.gain));
  }
  if (std::isnan(o.acceleration) || !(o.acceleration > 0.0)) {
    throw InvalidInput("limit acceleration must be > 0 (inf: no braking term), got " +
                       std::to_string(o.acceleration));
  }
}

void velocityBounds(const JointLimits& limits, const LimitOptions& options,
                    const Eigen::Ref<const VectorXd>& q, double dt, Eigen::Ref<VectorXd> lower,
                    Eigen::Ref<VectorXd> upper) {
  const Index nv = limits.nv();
  for (Index i = 0; i < nv; ++i) {
    const double v = limits.velocity(i) > 0.0 ? limits.velocity(i) : kInf;
    const int iq = limits.position_index(i);
    if (iq < 0) {
      lower(i) = -v;
      upper(i) = v;
      continue;
    }
    double lo = limits.position_lower(i);
    double hi = limits.position_upper(i);
    // A margin never closes the range: at most a third of it on each side.
    const double margin =
        std::isfinite(hi - lo) ? std::min(options.margin, (hi - lo) / 3.0) : options.margin;
    lo += margin;
    hi -= margin;
    const double x = q(iq);
    upper(i) = std::isfinite(hi) ? towards(hi - x, v, options.gain, dt, options.acceleration) : v;
    lower(i) = std::isfinite(lo) ? -towards(x - lo, v, options.gain, dt, options.acceleration) : -v;
    if (lower(i) > upper(i)) lower(i) = upper(i);
  }
}

void validateBounds(const Eigen::Ref<const VectorXd>& lower,
                    const Eigen::Ref<const VectorXd>& upper, Index nv) {
  if (lower.size() != nv || upper.size() != nv) {
    throw InvalidInput("bounds must have nv = " + std::to_string(nv) + " entries, got lower " +
                       std::to_string(lower.size()) + " and upper " + std::to_string(upper.size()));
  }
  for (Index i = 0; i < nv; ++i) {
    const std::string at = " at index " + std::to_string(i);
    if (std::isnan(lower(i)) || std::isnan(upper(i))) throw InvalidInput("bounds contain NaN" + at);
    if (lower(i) == kInf) throw InvalidInput("lower bound is +inf" + at);
    if (upper(i) == -kInf) throw InvalidInput("upper bound is -inf" + at);
    if (lower(i) > upper(i)) {
      throw InvalidInput("lower bound " + std::to_string(lower(i)) + " > upper bound " +
                         std::to_string(upper(i)) + at);
    }
  }
}

void ActiveSet::resize(Index nv) {
  state_.assign(static_cast<std::size_t>(nv), 0);
  tabu_.assign(static_cast<std::size_t>(nv), 0);
  fixed_.resize(nv);
  values_.resize(nv);
  x_.setZero(nv);
  saturation_.clear();
  saturation_.reserve(static_cast<std::size_t>(nv));
  count_ = 0;
}

void ActiveSet::clear() { std::fill(state_.begin(), state_.end(), 0); }

void ActiveSet::setState(const std::vector<signed char>& state) {
  if (state.size() != state_.size()) return;
  state_ = state;
}

void ActiveSet::collect(const Eigen::Ref<const VectorXd>& lower,
                        const Eigen::Ref<const VectorXd>& upper) {
  count_ = 0;
  for (Index j = 0; j < nv(); ++j) {
    signed char& st = state_[j];
    if (lower(j) == upper(j)) st = 1;  // an equality: always fixed
    if (st == 1 && !std::isfinite(lower(j))) st = 0;
    if (st == 2 && !std::isfinite(upper(j))) st = 0;
    if (st == 0) continue;
    fixed_(count_) = static_cast<int>(j);
    values_(count_) = st == 1 ? lower(j) : upper(j);
    ++count_;
  }
}

Index ActiveSet::blocking(const VectorXd& target, const Eigen::Ref<const VectorXd>& lower,
                          const Eigen::Ref<const VectorXd>& upper, signed char* side,
                          double* t) const {
  Index best = -1;
  double best_t = 1.0;
  double best_viol = 0.0;
  for (Index j = 0; j < nv(); ++j) {
    if (state_[j] != 0) continue;
    const double above = target(j) - upper(j);
    const double below = lower(j) - target(j);
    const bool up = above > below;
    const double viol = up ? above : below;
    // Round-off of a variable that sits on its bound is not a violation.
    if (!(viol > 1e-12 * (1.0 + std::abs(up ? upper(j) : lower(j))))) continue;
    const double room = up ? upper(j) - x_(j) : x_(j) - lower(j);  // >= 0: x_ is inside
    const double tj = std::clamp(room / (viol + room), 0.0, 1.0);
    if (best < 0 || tj < best_t || (tj == best_t && viol > best_viol)) {
      best = j;
      best_t = tj;
      best_viol = viol;
      *side = up ? 2 : 1;
    }
  }
  *t = best_t;
  return best;
}

Index ActiveSet::releaseCandidate(const Cascade& c, const Eigen::Ref<const VectorXd>& lower,
                                  const Eigen::Ref<const VectorXd>& upper) const {
  // A bound is rightly active when, at the first level whose objective depends on its value,
  // moving it outward would improve that level (multiplier >= 0). Release the wrongly active
  // one of the highest level first, the largest rate among them.
  Index best = -1;
  Index best_level = 0;
  double best_rate = 0.0;
  for (Index e = 0; e < count_; ++e) {
    const Index j = fixed_(e);
    const Index level = c.multiplierLevel()(e);
    if (level < 0 || lower(j) == upper(j) || tabu_[j]) continue;  // an equality stays
    const double g = c.multiplierValue()(e);                      // d objective / d value
    const bool at_upper = state_[j] == 2;
    // Upper: releasing lowers the value, an improvement if g > 0. Lower: if g < 0.
    const double rate = at_upper ? g : -g;
    if (!(rate > 0.0)) continue;
    if (best < 0 || level < best_level || (level == best_level && rate > best_rate)) {
      best = e;
      best_level = level;
      best_rate = rate;
    }
  }
  return best;
}

void ActiveSet::report(const Cascade& c, const Eigen::Ref<const VectorXd>& lower,
                       const Eigen::Ref<const VectorXd>& upper) {
  saturation_.clear();
  for (Index e = 0; e < count_; ++e) {
    const Index j = fixed_(e);
    Saturation s;
    s.joint = j;
    s.side = state_[j] == 2 ? BoundSide::Upper : BoundSide::Lower;
    s.value = s.side == BoundSide::Upper ? upper(j) : lower(j);
    if (lower(j) != upper(j)) {
      s.level = c.multiplierLevel()(e);
      const double g = c.multiplierValue()(e);
      s.multiplier = s.level < 0 ? 0.0 : (s.side == BoundSide::Upper ? -g : g);
    }
    saturation_.push_back(s);
  }
}

}  // namespace smoothstack
