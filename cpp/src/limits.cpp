// The joint limits as bounds on qdot (limits.hpp): velocityBounds and the validators of the
// limit options and of the bounds.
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

void validateBoundValues(const Eigen::Ref<const VectorXd>& lower,
                         const Eigen::Ref<const VectorXd>& upper, const std::string& where) {
  for (Index i = 0; i < lower.size(); ++i) {
    const std::string at = " at index " + std::to_string(i);
    if (std::isnan(lower(i)) || std::isnan(upper(i)))
      throw InvalidInput(where + "bounds contain NaN" + at);
    if (lower(i) == kInf) throw InvalidInput(where + "lower bound is +inf" + at);
    if (upper(i) == -kInf) throw InvalidInput(where + "upper bound is -inf" + at);
    if (lower(i) > upper(i)) {
      throw InvalidInput(where + "lower bound " + std::to_string(lower(i)) + " > upper bound " +
                         std::to_string(upper(i)) + at);
    }
  }
}

void validateBounds(const Eigen::Ref<const VectorXd>& lower,
                    const Eigen::Ref<const VectorXd>& upper, Index nv) {
  if (lower.size() != nv || upper.size() != nv) {
    throw InvalidInput("bounds must have nv = " + std::to_string(nv) + " entries, got lower " +
                       std::to_string(lower.size()) + " and upper " + std::to_string(upper.size()));
  }
  validateBoundValues(lower, upper, "");
}

}  // namespace smoothstack
