// Test helpers shared by the solver's and the stack's tests: seeded Gaussian matrices, a
// hierarchy of dense levels, and two independent references computed the textbook way
// (thresholded SVDs, explicit bases or projectors): the damped cascade (eq. 8 with the fading
// null space of cascade.hpp) for HierarchicalSolver and the compacted cascade, and the
// enumeration of every bound assignment for the bounded solver.
//
// They are compiled once, optimised and never instrumented (reference.cpp, the
// smoothstack_test_support library): what the sanitizers check is the library, and a reference
// at -O0 under ASan cost the suites more than the rest of their tests.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <random>
#include <vector>

#include "smoothstack/solver.hpp"

namespace smoothstack::tests {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// A rows x cols matrix of standard normal entries drawn from gen.
MatrixXd gaussian(std::mt19937& gen, Index rows, Index cols);

struct Problem {
  std::vector<MatrixXd> J;
  std::vector<VectorXd> ref;
  std::vector<LevelRef> levels() const {
    std::vector<LevelRef> out;
    for (std::size_t i = 0; i < J.size(); ++i) out.push_back({J[i], ref[i], -1.0});
    return out;
  }
};

// Level i, in a basis Z of the null space the levels above hand down (Z = I at the start):
// the SVD J_i Z = U S V^T (singular values below 1e-10 ||J_i|| count as zero), q += Z V
// S / (S^2 + damping) U^T (ref_i - J_i q); then Z <- Z [w_j v_j] over the directions of
// weight w_j > 0: 1 for a null direction, (1 - s_j^2 / (K damping))^2 for a kept one (the
// fading null space, K = fade; 0 undamped, with fade = 0 or when s_j^2 >= K damping). With no
// weak direction Z stays orthonormal and this is eq. 8 with the exact projector. With fade > 0,
// the minimum norm is then explicit: q <- q - Z Z^T q (a no-op on an orthonormal Z, to which
// q is orthogonal).
VectorXd reference(const Problem& p, Index nv, double damping, double fade = 0.0);

// Equality levels under a box lower <= x <= upper at level 0 (either side may be infinite).
struct BoxProblem : Problem {
  VectorXd lower, upper;
};

// The lexicographic optimum of an undamped BoxProblem by enumeration: every assignment of the
// variables to {free, at lower, at upper}, each an equality hierarchy with the fixed
// variables' values (SVD pseudo-inverses, explicit projectors, minimum norm over the free
// ones); the best feasible one in the order (level residuals..., ||x||) is kept. 3^n
// hierarchies: for a few variables only.
VectorXd enumerationReference(const BoxProblem& p);

}  // namespace smoothstack::tests
