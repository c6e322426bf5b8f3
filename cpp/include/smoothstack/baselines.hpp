// The formulations the paper shows to be inferior, kept as faithful baselines.
#pragma once

#include <vector>

#include "smoothstack/solver.hpp"

namespace smoothstack {

/// Eq. 12: a single weighted least squares approximating the hierarchy,
///   min_qdot sum_i eps^i ||J_i qdot - ref_i||^2 + eps^n ||qdot||^2   (i = 0..n-1).
/// Approaches the strict hierarchy as eps -> 0 but loses the lowest levels to round-off
/// when eps^n is tiny. Requires eps > 0 (eps = 0 is not defined, Section II-C).
VectorXd solveWeighted(const std::vector<LevelRef>& levels, Index nv, double epsilon);

/// Eq. 15 (damping = 0) and eq. 16 (damping > 0): one minimisation with an activation
/// matrix H = blockdiag(h_i I), qdot = (H J)^+ (H ref), damped (HJ)^T (HJ (HJ)^T + delta I)^-1.
/// Discontinuous when the rank of H J changes (Section IV-A.2), as the paper shows.
VectorXd solveActivation(const std::vector<LevelRef>& levels, Index nv,
                         const std::vector<double>& activation, double damping);

}  // namespace smoothstack
