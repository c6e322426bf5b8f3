#include "smoothstack/profile.hpp"

#include <algorithm>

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
