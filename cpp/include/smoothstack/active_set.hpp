// The state of the bounds on qdot of one hierarchy (limits.hpp, cascade.hpp): per level,
// the variables its least squares holds at a bound (the warm start of the next solve), and
// what the last solve did.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace smoothstack {

using Eigen::Index;

/// Which bound of a variable holds it.
enum class BoundSide { Lower, Upper };
/// "lower" or "upper".
const char* toString(BoundSide side) noexcept;

/// A variable held at a bound by the last solve: some level's least squares holds it there,
/// or lower = upper. (A variable that only rests on a bound, e.g. an unused joint at its
/// limit, is not one: the box changes nothing there.)
struct Saturation {
  Index joint = 0;  ///< index in qdot (the tangent space)
  BoundSide side = BoundSide::Upper;
  double value = 0.0;  ///< the bound, = qdot[joint]
  /// The first level whose least squares holds it at the bound (0 = the first task level;
  /// the number of levels = the implicit minimum-norm level); -1: no level pushes it
  /// (lower = upper, or held with a zero multiplier).
  Index level = -1;
  /// That level's multiplier, >= 0: the rate at which its objective (1/2 ||J qdot - ref||^2,
  /// plus damping) would improve per unit the bound moved outward.
  double multiplier = 0.0;
};

/// Per level, the bounds its least squares holds (the warm start of the next solve of the
/// same hierarchy), and the outcome of the last solve. Filled by Cascade in bounded mode.
class ActiveSet {
 public:
  ActiveSet() = default;
  explicit ActiveSet(Index nv) { resize(nv); }
  /// Sizes for nv variables and forgets everything.
  void resize(Index nv);
  /// Takes another's warm start (same nv); allocates only to hold more levels than ever.
  void copyWarmStart(const ActiveSet& other);
  /// Takes another's sets and multipliers of levels [0, levels) (same nv): a hierarchy that
  /// shares those levels with it, solved once. Allocates only to hold more levels than ever.
  void copyLevels(const ActiveSet& other, Index levels);
  Index nv() const { return nv_; }

  /// The variables held at a bound after the last solve, by increasing index.
  const std::vector<Saturation>& saturation() const { return saturation_; }
  /// Bounds added or released by the last solve, over its levels.
  Index changes() const { return changes_; }
  /// Least-squares passes of the last solve beyond one per level.
  Index passes() const { return passes_; }
  /// False if a level of the last solve stopped at the anti-cycling cap (qdot is inside the
  /// box; that level's optimum is not guaranteed).
  bool converged() const { return converged_; }

  // --- used by Cascade ------------------------------------------------------------------
  /// Level `level`'s set (0 free, 1 lower, 2 upper) and multipliers; grows the storage when
  /// the hierarchy is deeper than ever (allocates then only).
  std::vector<signed char>& set(Index level);
  std::vector<double>& rates(Index level);
  Index levels() const { return static_cast<Index>(sets_.size()); }
  void beginSolve();
  void addChanges(Index n) { changes_ += n; }
  void addPasses(Index n) { passes_ += n; }
  void markNotConverged() { converged_ = false; }
  void markHeld() { held_ = true; }
  bool held() const { return held_; }
  std::vector<Saturation>& saturationOut() { return saturation_; }

 private:
  Index nv_ = 0;
  std::vector<std::vector<signed char>> sets_;
  std::vector<std::vector<double>> rates_;
  std::vector<Saturation> saturation_;
  Index changes_ = 0;
  Index passes_ = 0;
  bool converged_ = true;
  bool held_ = false;  // some level held a bound at this solve
};

}  // namespace smoothstack
