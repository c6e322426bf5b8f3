// Section IV-C: a swap between compatible tasks need not be blended. The undamped test is a
// comparison of the two leaves of the swap's choice (evaluateChoice, and the bounded laws in
// evaluateBounded); with damping, docs/architecture.md, "Compatible swaps and damping".
#include "impl.hpp"

namespace smoothstack::detail {

void StackImpl::undampedOrders(const Cascade& c, const BlendSlot& slot) {
  // The undamped laws of both orders, from the state of the levels above.
  const std::vector<BlendLevel>& levels = blend_.levels();
  branch_.copyStateFrom(c);
  for (std::size_t k = slot.begin; k < slot.begin + slot.first; ++k) {
    addLevel(branch_, levels[k], 1.0, false);
  }
  undamped_first_ = branch_.qdot();
  branch_.copyStateFrom(c);
  for (std::size_t k = slot.begin + slot.first; k < slot.begin + slot.first + slot.second; ++k) {
    addLevel(branch_, levels[k], 1.0, false);
  }
  undamped_second_ = branch_.qdot();
}

Verdict StackImpl::dampedVerdict(const BlendSlot& slot, bool bottom, const VectorXd& damped_first,
                                 const VectorXd& damped_second) {
  // Damped, the two orders of compatible tasks differ by O(delta): a swap at once would jump
  // by that much. Compatibility is a property of the exact problem (the undamped orders
  // agree), and says something about the damped laws only where damping perturbs them less
  // than the pair's contribution itself. Even then the damped laws differ, so a swap that
  // only brings a task being removed to the bottom becomes its deactivation in place.
  const Task* up = blend_.levels()[slot.begin].task;
  const bool removal = !inTarget(up) && bottom;
  if (!removal || forkCount() >= kMaxForks) return Verdict::Swap;
  const double tol = options_.compatibility_tolerance;
  if ((undamped_first_ - undamped_second_).lpNorm<Eigen::Infinity>() > tol) return Verdict::Swap;
  const VectorXd& above = pair_above_;
  auto perturbation = [&](const VectorXd& d, const VectorXd& u) {
    return (d - u).lpNorm<Eigen::Infinity>() <= (d - above).lpNorm<Eigen::Infinity>();
  };
  if (!perturbation(damped_first, undamped_first_) ||
      !perturbation(damped_second, undamped_second_)) {
    return Verdict::Swap;
  }
  return Verdict::DeactivateInPlace;
}

}  // namespace smoothstack::detail
