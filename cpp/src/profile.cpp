#include "smoothstack/profile.hpp"

#include <algorithm>
#include <string>

#include "smoothstack/errors.hpp"

namespace smoothstack {

double profileValue(Profile profile, double s) noexcept {
  s = std::clamp(s, 0.0, 1.0);
  switch (profile) {
    case Profile::Linear:
      return s;
    case Profile::Smoothstep:
      return s * s * (3.0 - 2.0 * s);
    case Profile::Quintic:
      return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
  }
  return s;
}

double profileDerivative(Profile profile, double s, int order) {
  if (order < 0 || order > 2) {
    throw InvalidInput("profile derivative: order must be 0, 1 or 2, got " + std::to_string(order));
  }
  if (order == 0) return profileValue(profile, s);
  if (!(s > 0.0 && s < 1.0)) return 0.0;  // alpha is constant outside (0, 1); also NaN
  switch (profile) {
    case Profile::Linear:
      return order == 1 ? 1.0 : 0.0;
    case Profile::Smoothstep:
      return order == 1 ? 6.0 * s * (1.0 - s) : 6.0 - 12.0 * s;
    case Profile::Quintic:
      return order == 1 ? 30.0 * s * s * (1.0 + s * (-2.0 + s))
                        : 60.0 * s * (1.0 + s * (-3.0 + 2.0 * s));
  }
  return 0.0;
}

double profileMaxSlope(Profile profile) noexcept {
  switch (profile) {
    case Profile::Linear:
      return 1.0;
    case Profile::Smoothstep:
      return 1.5;
    case Profile::Quintic:
      return 1.875;
  }
  return 1.0;
}

Profile profileFromString(const std::string& name) {
  if (name == "linear") return Profile::Linear;
  if (name == "smoothstep") return Profile::Smoothstep;
  if (name == "quintic") return Profile::Quintic;
  throw InvalidInput("unknown profile '" + name + "' (expected linear, smoothstep or quintic)");
}

const char* toString(Profile profile) noexcept {
  switch (profile) {
    case Profile::Linear:
      return "linear";
    case Profile::Smoothstep:
      return "smoothstep";
    case Profile::Quintic:
      return "quintic";
  }
  return "linear";
}

}  // namespace smoothstack
