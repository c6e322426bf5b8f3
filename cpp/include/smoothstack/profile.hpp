// Time profiles alpha(s) of a transition, s in [0, 1] the normalised time.
#pragma once

#include <string>

namespace smoothstack {

enum class Profile {
  Linear,      ///< alpha = s (C0: alpha' jumps at both ends)
  Smoothstep,  ///< alpha = 3s^2 - 2s^3 (C1: alpha' = 0 at both ends)
  Quintic,     ///< alpha = 10s^3 - 15s^4 + 6s^5 (C2: alpha' = alpha'' = 0 at both ends)
};

/// alpha(s), clamped to [0, 1] outside [0, 1].
double profileValue(Profile profile, double s) noexcept;

/// d^order alpha / ds^order at s, order 0 (profileValue), 1 or 2; outside [0, 1] alpha is
/// constant (0 or 1), so its derivatives are 0 there. Linear's alpha'' is 0 (its alpha' jumps
/// at the ends, smoothstep's alpha'' does). Throws InvalidInput for another order.
double profileDerivative(Profile profile, double s, int order);

/// max |d alpha / ds| over [0, 1]: 1, 3/2 and 15/8.
double profileMaxSlope(Profile profile) noexcept;

/// "linear", "smoothstep", "quintic"; throws InvalidInput otherwise.
Profile profileFromString(const std::string& name);
const char* toString(Profile profile) noexcept;

}  // namespace smoothstack
