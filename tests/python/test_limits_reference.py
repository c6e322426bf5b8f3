"""Joint limits in the solver against an exact, independent reference (issue 11).

The problem (docs of ``smoothstack.solve`` with ``lower`` / ``upper``): the strict
lexicographic least squares whose level 0 is the box ``lower <= qdot <= upper``, then the
given levels in priority order, then the minimum norm of ``qdot``.

The reference below is written from that definition in plain numpy and never calls
smoothstack. For a small ``nv`` (<= 5) it is exact: every variable is assigned to
{free, at its lower bound, at its upper bound}; for each assignment the equality
hierarchy over the free variables (the fixed ones moved to the right-hand side) is solved
by a null-space cascade with SVDs and a rank tolerance, ending with the minimum norm of
the free variables; the feasible candidates are kept, and the lexicographically best one
(level residual norms in priority order, then ``||qdot||``) is the optimum. The optimum
is one of the candidates: with its active set fixed, the optimum is interior in the free
variables, hence optimal (convexity) for the equality hierarchy of that assignment, whose
minimum-norm solution is unique.

The reference is validated first (no bounds and loose bounds give the plain cascade of
``reference.py``; one level matches ``scipy.optimize.lsq_linear``; random feasible
perturbations never do lexicographically better), then ``smoothstack.solve`` and
``HierarchicalSolver.solve`` are compared with it on seeded random problems of several
kinds, with the multipliers reported in ``solver.saturation`` checked against the
reference's value function (relaxing a bound by eps changes the first level whose
multiplier is non-zero at first order, by ``|multiplier| * eps``).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import pytest
import scipy.optimize

import smoothstack
from smoothstack.exceptions import InvalidInputError

RANK_TOL = 1e-10  # singular values below RANK_TOL * ||J_k||_2 count as zero
FEAS_TOL = 1e-10  # a free variable may overshoot its bound by this (scaled) and be feasible
CMP_TOL = 1e-12  # residual norms closer than this (scaled) are ties
BOUND_TOL = 1e-12  # smoothstack's qdot within its bounds to this (scaled)
SOL_TOL = 1e-9  # smoothstack against the reference


# ----------------------------------------------------------------------------- reference


def cascade(levels, nv: int, fixed: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The equality hierarchy with ``x[fixed] = values[fixed]``, minimum norm of the rest.

    A null-space cascade: ``Z`` an orthonormal basis of the free directions still
    available, each level solved in least squares (thresholded SVD) in ``Z``'s span, the
    minimum-norm increment taken, ``Z`` shrunk to the level's null space. The increments
    lie in the row spaces of the projected Jacobians, so the free part of the result is
    orthogonal to the last ``Z``: it is the minimum-norm solution.
    """
    x = np.where(fixed, values, 0.0)
    Z = np.eye(nv)[:, ~fixed]
    for J, r in levels:
        if Z.shape[1] == 0:
            break
        scale = np.linalg.norm(J, 2)
        if scale == 0.0:
            continue
        A = J @ Z
        b = r - J @ x
        U, s, Vt = np.linalg.svd(A, full_matrices=True)
        k = int(np.count_nonzero(s > RANK_TOL * scale))
        y = Vt[:k].T @ ((U[:, :k].T @ b) / s[:k])
        x = x + Z @ y
        Z = Z @ Vt[k:].T
    return x


def residuals(levels, x: np.ndarray) -> np.ndarray:
    return np.array([np.linalg.norm(J @ x - r) for J, r in levels])


def _scales(levels, lower, upper) -> np.ndarray:
    """The magnitude of each compared quantity (residual norms, then ||x||)."""
    finite = np.concatenate([lower[np.isfinite(lower)], upper[np.isfinite(upper)], [0.0]])
    bmax = float(np.abs(finite).max())
    s = [1.0 + np.linalg.norm(r) + np.linalg.norm(J, 2) * (1.0 + bmax) for J, r in levels]
    return np.array(s + [1.0 + bmax + max((np.linalg.norm(r) for _, r in levels), default=0.0)])


def lex_better(a: np.ndarray, b: np.ndarray, scales: np.ndarray, tol: float = CMP_TOL) -> bool:
    """``a`` strictly better than ``b`` (tuples of residual norms then the norm)."""
    for ak, bk, sk in zip(a, b, scales, strict=True):
        if abs(ak - bk) > tol * sk:
            return bool(ak < bk)
    return False


@dataclass
class RefSolution:
    x: np.ndarray
    residuals: np.ndarray  # per level
    fixed_lower: np.ndarray  # bool, the optimum's assignment
    fixed_upper: np.ndarray
    candidates: int  # feasible ones


def reference(levels, nv: int, lower=None, upper=None) -> RefSolution:
    """The exact optimum of the box + levels + minimum norm problem, by enumeration."""
    lower = np.full(nv, -np.inf) if lower is None else np.asarray(lower, float)
    upper = np.full(nv, np.inf) if upper is None else np.asarray(upper, float)
    assert nv <= 6 and np.all(lower <= upper)
    levels = [(np.asarray(J, float).reshape(-1, nv), np.asarray(r, float)) for J, r in levels]
    scales = _scales(levels, lower, upper)
    choices = []
    for i in range(nv):
        c = ["free"]
        if np.isfinite(lower[i]):
            c.append("lower")
        if np.isfinite(upper[i]) and upper[i] != lower[i]:
            c.append("upper")
        choices.append(c)
    best, best_key, best_assign, count = None, None, None, 0
    for assign in itertools.product(*choices):
        lo = np.array([a == "lower" for a in assign])
        up = np.array([a == "upper" for a in assign])
        fixed = lo | up
        values = np.where(lo, lower, np.where(up, upper, 0.0))
        x = cascade(levels, nv, fixed, values)
        free = ~fixed
        slack_lo = FEAS_TOL * (1.0 + np.abs(np.where(np.isfinite(lower), lower, 0.0)))
        slack_up = FEAS_TOL * (1.0 + np.abs(np.where(np.isfinite(upper), upper, 0.0)))
        if np.any(x[free] < lower[free] - slack_lo[free]) or np.any(
            x[free] > upper[free] + slack_up[free]
        ):
            continue
        count += 1
        key = np.append(residuals(levels, x), np.linalg.norm(x))
        if best is None or lex_better(key, best_key, scales):
            best, best_key, best_assign = x, key, (lo, up)
    assert best is not None, "the box is never empty: the all-fixed-or-free candidate exists"
    x = np.clip(best, lower, upper)
    return RefSolution(x, residuals(levels, x), best_assign[0], best_assign[1], count)


def plain_cascade(levels, nv: int) -> np.ndarray:
    return cascade(levels, nv, np.zeros(nv, bool), np.zeros(nv))


# ----------------------------------------------------------------------------- problems


def random_level(rng, rows: int, nv: int, rank: int | None = None, scale: float = 1.0):
    if rank is None or rank >= min(rows, nv):
        J = rng.standard_normal((rows, nv))
    else:
        J = rng.standard_normal((rows, rank)) @ rng.standard_normal((rank, nv))
    return scale * J, scale * rng.standard_normal(rows) * 2.0


def random_problem(rng, kind: str):
    """(levels, nv, lower, upper) of one kind; boxes that cut the free optimum."""
    nv = int(rng.integers(2, 6))
    nlev = int(rng.integers(1, 4))
    levels = []
    for _ in range(nlev):
        rows = int(rng.integers(1, nv + 1))
        rank = int(rng.integers(1, rows + 1)) if kind == "rank_deficient" else None
        levels.append(random_level(rng, rows, nv, rank))
    if kind == "conflicting" and nlev >= 1:
        # A lower level asks the opposite of a higher one on the same rows, plus more.
        J, r = levels[0]
        extra = random_level(rng, 1, nv)
        levels.append((np.vstack([J, extra[0]]), np.concatenate([-r, extra[1]])))
    free = plain_cascade(levels, nv)
    width = np.abs(free).max() + 0.5
    # A box around a random centre, narrower than the free optimum needs.
    centre = rng.uniform(-0.3, 0.3, nv) * width
    half = rng.uniform(0.05, 0.6, nv) * width
    lower, upper = centre - half, centre + half
    if kind == "equal_bounds":
        k = rng.choice(nv, size=int(rng.integers(1, nv)), replace=False)
        upper[k] = lower[k]
    if kind == "infinite":
        lower[rng.random(nv) < 0.4] = -np.inf
        upper[rng.random(nv) < 0.4] = np.inf
    if kind == "infeasible_task":
        # Level 0 asks a variable to move far outside its box: it cannot be met.
        j = int(rng.integers(nv))
        e = np.zeros((1, nv))
        e[0, j] = 1.0
        levels.insert(0, (e, np.array([upper[j] + 2.0 + rng.random()])))
    if kind == "excluding_zero":
        # The box does not contain 0: even the minimum-norm level is cut.
        lower = np.abs(lower) + 0.1
        upper = lower + rng.uniform(0.0, 0.5, nv) * width
    return levels, nv, lower, upper


KINDS = (
    "generic",
    "rank_deficient",
    "conflicting",
    "infeasible_task",
    "equal_bounds",
    "infinite",
    "excluding_zero",
)


# ----------------------------------------------------------------------------- the reference


def test_reference_without_bounds_is_the_plain_cascade():
    """No bounds, and bounds far away: the reference is the cascade of reference.py."""
    import reference as cascade_reference  # tests/python/reference.py (another numpy reference)

    rng = np.random.default_rng(11)
    for trial in range(40):
        kind = ("generic", "rank_deficient", "conflicting")[trial % 3]
        levels, nv, _, _ = random_problem(rng, kind)
        expected = cascade_reference.hierarchy(levels, nv)
        ref = reference(levels, nv)
        np.testing.assert_allclose(ref.x, expected, atol=1e-9, rtol=1e-9)
        assert ref.candidates == 1
        loose = reference(levels, nv, np.full(nv, -1e3), np.full(nv, 1e3))
        np.testing.assert_allclose(loose.x, expected, atol=1e-9, rtol=1e-9)
        assert not loose.fixed_lower.any() and not loose.fixed_upper.any()


def test_reference_one_level_matches_scipy_lsq_linear():
    rng = np.random.default_rng(12)
    for trial in range(60):
        nv = int(rng.integers(2, 6))
        rows = int(rng.integers(nv, nv + 4)) if trial % 2 == 0 else int(rng.integers(1, nv + 1))
        J, r = random_level(rng, rows, nv)
        lower = rng.uniform(-1.0, 0.2, nv)
        upper = lower + rng.uniform(0.0, 1.0, nv)
        upper[0] = lower[0] + 1e-3  # one nearly fixed variable
        ref = reference([(J, r)], nv, lower, upper)
        sp = scipy.optimize.lsq_linear(J, r, bounds=(lower, upper), tol=1e-14, method="bvls")
        assert np.all(sp.x >= lower - 1e-12) and np.all(sp.x <= upper + 1e-12)
        # The optimal residual is unique; the point too when J has full column rank.
        res_sp = np.linalg.norm(J @ sp.x - r)
        assert abs(ref.residuals[0] - res_sp) <= 1e-9 * (1.0 + res_sp)
        if rows >= nv:
            np.testing.assert_allclose(ref.x, sp.x, atol=1e-8)


def test_reference_two_levels_match_a_heavily_weighted_scipy_problem():
    """Two levels: lsq_linear on [w J1; J2] (and a tiny regulariser) tends to the strict
    optimum as w grows; the reference's level-1 residual is scipy's optimum at level 1."""
    rng = np.random.default_rng(13)
    w = 1e4
    for _ in range(30):
        nv = int(rng.integers(3, 6))
        J1, r1 = random_level(rng, int(rng.integers(1, nv)), nv)
        J2, r2 = random_level(rng, nv, nv)
        lower = rng.uniform(-1.0, 0.0, nv)
        upper = lower + rng.uniform(0.1, 1.0, nv)
        ref = reference([(J1, r1), (J2, r2)], nv, lower, upper)
        first = scipy.optimize.lsq_linear(J1, r1, bounds=(lower, upper), tol=1e-14, method="bvls")
        assert abs(ref.residuals[0] - np.linalg.norm(J1 @ first.x - r1)) <= 1e-8
        A = np.vstack([w * J1, J2, 1e-7 * np.eye(nv)])
        b = np.concatenate([w * r1, r2, np.zeros(nv)])
        sp = scipy.optimize.lsq_linear(A, b, bounds=(lower, upper), tol=1e-15, method="bvls")
        np.testing.assert_allclose(ref.x, sp.x, atol=2e-3)


def test_reference_is_lexicographically_optimal_against_feasible_perturbations():
    rng = np.random.default_rng(14)
    for trial in range(40):
        levels, nv, lower, upper = random_problem(rng, KINDS[trial % len(KINDS)])
        ref = reference(levels, nv, lower, upper)
        assert np.all(ref.x >= lower) and np.all(ref.x <= upper)
        key = np.append(ref.residuals, np.linalg.norm(ref.x))
        scales = _scales(levels, lower, upper)
        # Directions that keep the first levels' residuals: their common null spaces.
        nulls = [np.eye(nv)]
        for k in range(1, len(levels)):
            stacked = np.vstack([J for J, _ in levels[:k]])
            _, s, Vt = np.linalg.svd(stacked, full_matrices=True)
            rank = int(np.count_nonzero(s > 1e-10 * s[0]))
            nulls.append(Vt[rank:].T)
        for i in range(300):
            # Steps large enough that a second-order loss at a level shows above the
            # comparison tolerance (a tiny step could trade an invisible loss at one level
            # for a visible gain below it).
            Z = nulls[i % len(nulls)]
            if Z.shape[1] == 0:
                continue
            step = Z @ rng.standard_normal(Z.shape[1]) * 10.0 ** rng.uniform(-3, 0)
            y = np.clip(ref.x + step, lower, upper)
            if np.linalg.norm(y - ref.x) < 1e-4:
                continue  # clipped back to a tiny step
            other = np.append(residuals(levels, y), np.linalg.norm(y))
            assert not lex_better(other, key, scales, tol=1e-13), (trial, y, ref.x)


# ----------------------------------------------------------------------------- smoothstack


def assert_inside(q, lower, upper, context, tol: float = BOUND_TOL) -> None:
    """``lower <= q <= upper`` to ``tol`` relative to each finite bound."""
    assert np.all(np.isfinite(q)), context
    lo_slack = tol * (1.0 + np.abs(np.where(np.isfinite(lower), lower, 0.0)))
    up_slack = tol * (1.0 + np.abs(np.where(np.isfinite(upper), upper, 0.0)))
    assert np.all(q >= lower - lo_slack), context
    assert np.all(q <= upper + up_slack), context


def _check_against_reference(levels, nv, lower, upper, qdot, context):
    ref = reference(levels, nv, lower, upper)
    assert_inside(qdot, lower, upper, (context, qdot, lower, upper))
    res = residuals(levels, qdot)
    scales = _scales(levels, lower, upper)[:-1]
    # The tasks are as good as the box allows, level by level.
    assert np.all(np.abs(res - ref.residuals) <= SOL_TOL * scales), (context, res, ref.residuals)
    sol_scale = 1.0 + np.abs(ref.x).max()
    assert np.abs(qdot - ref.x).max() <= SOL_TOL * sol_scale, (context, qdot, ref.x)
    return ref


@pytest.mark.parametrize("kind", KINDS)
def test_solve_matches_the_reference(kind):
    rng = np.random.default_rng(100 + KINDS.index(kind))
    cut = 0
    for trial in range(40):
        levels, nv, lower, upper = random_problem(rng, kind)
        qdot = smoothstack.solve(levels, lower=lower, upper=upper)
        ref = _check_against_reference(levels, nv, lower, upper, qdot, (kind, trial))
        cut += int(ref.fixed_lower.any() or ref.fixed_upper.any())
    # The generator does what it says: most boxes cut the unconstrained optimum.
    assert cut >= 30


def test_solve_without_bounds_is_unchanged():
    rng = np.random.default_rng(120)
    for _ in range(20):
        levels, nv, _, _ = random_problem(rng, "rank_deficient")
        plain = smoothstack.solve(levels)
        np.testing.assert_array_equal(smoothstack.solve(levels, lower=None, upper=None), plain)
        inf = np.full(nv, np.inf)
        np.testing.assert_allclose(
            smoothstack.solve(levels, lower=-inf, upper=inf), plain, atol=1e-12
        )
        np.testing.assert_allclose(plain, plain_cascade(levels, nv), atol=1e-9)


def test_one_sided_bounds():
    """Only ``lower`` or only ``upper``: the other side unbounded."""
    rng = np.random.default_rng(121)
    for trial in range(20):
        levels, nv, lower, upper = random_problem(rng, "generic")
        inf = np.full(nv, np.inf)
        q = smoothstack.solve(levels, lower=lower)
        _check_against_reference(levels, nv, lower, inf, q, ("lower only", trial))
        q = smoothstack.solve(levels, upper=upper)
        _check_against_reference(levels, nv, -inf, upper, q, ("upper only", trial))


def test_hierarchical_solver_reused_across_problems():
    """One solver, many problems in a row (its active set is warm-started from the last
    solve): every answer is the reference's, and equal to a fresh solver's."""
    rng = np.random.default_rng(122)
    nv = 5
    solver = smoothstack.HierarchicalSolver(nv)
    problems = []
    while len(problems) < 40:
        levels, n, lower, upper = random_problem(rng, KINDS[len(problems) % len(KINDS)])
        if n == nv:
            problems.append((levels, lower, upper))
    for i, (levels, lower, upper) in enumerate(problems + problems[::-1]):
        q = solver.solve(levels, lower=lower, upper=upper)
        _check_against_reference(levels, nv, lower, upper, q, ("reused", i))
        fresh = smoothstack.HierarchicalSolver(nv).solve(levels, lower=lower, upper=upper)
        np.testing.assert_allclose(q, fresh, atol=1e-10)
    # And back to no bounds on the same solver.
    levels = problems[0][0]
    np.testing.assert_allclose(solver.solve(levels), plain_cascade(levels, nv), atol=1e-9)
    assert solver.saturation == []


def test_moving_box_sequence_on_one_solver():
    """A box sliding across the free optimum, one solve per position (active-set changes
    of one or two joints per call, as in a control loop)."""
    rng = np.random.default_rng(123)
    nv = 5
    levels = [random_level(rng, 2, nv), random_level(rng, 3, nv, rank=2), random_level(rng, 5, nv)]
    free = plain_cascade(levels, nv)
    solver = smoothstack.HierarchicalSolver(nv)
    width = np.abs(free).max()
    for k, t in enumerate(np.linspace(0.0, 2 * np.pi, 60)):
        centre = free + 0.8 * width * np.sin(t + np.arange(nv))
        half = 0.4 * width * (1.2 + np.cos(2 * t + np.arange(nv)))
        q = solver.solve(levels, lower=centre - half, upper=centre + half)
        _check_against_reference(levels, nv, centre - half, centre + half, q, ("moving", k))


def _damped_iterates(levels, damping):
    """The damped cascade's q̇ after each level (the solutions of its first k levels)."""
    return [smoothstack.solve(levels[:k], damping=damping) for k in range(1, len(levels) + 1)]


def test_bounds_with_damping_are_still_hard():
    """With damping the levels' optimum changes, the box does not: qdot stays inside, and
    a box that contains every level's damped solution changes nothing. (Each damped level
    is a least squares under the box, so a box that an intermediate level's solution
    leaves does change the result, even if the last level's comes back inside it.)"""
    rng = np.random.default_rng(124)
    for trial in range(30):
        levels, nv, lower, upper = random_problem(rng, KINDS[trial % len(KINDS)])
        q = smoothstack.solve(levels, damping=1e-2, lower=lower, upper=upper)
        assert np.all(np.isfinite(q))
        assert_inside(q, lower, upper, (trial, q))
        damped = smoothstack.solve(levels, damping=1e-2)
        wide = np.max(np.abs(_damped_iterates(levels, 1e-2)), axis=0) + 1.0
        np.testing.assert_allclose(
            smoothstack.solve(levels, damping=1e-2, lower=-wide, upper=wide), damped, atol=1e-12
        )


@pytest.mark.parametrize(
    "damping",
    [
        0.0,
        1e-2,
    ],
)
def test_solution_continuous_in_the_bounds_at_activation(damping):
    """A bound moved across the value the unbounded solution gives its variable: qdot is
    continuous there (the issue's premise for continuity in the control loop: continuous
    bounds and a unique optimum, by damping or by the minimum-norm level). Moving the bound
    by 2 eps must move qdot by O(eps), not by a jump."""
    rng = np.random.default_rng(125)
    eps = 1e-7
    worst = 0.0
    for trial in range(30):
        levels, nv, _, _ = random_problem(rng, ("generic", "rank_deficient")[trial % 2])
        free = smoothstack.solve(levels, damping=damping)
        j = int(rng.integers(nv))
        qs = []
        for shift in (eps, -eps):
            upper = np.full(nv, np.inf)
            upper[j] = free[j] + shift
            qs.append(smoothstack.solve(levels, damping=damping, upper=upper))
        # Not active yet -- if no level's solution goes beyond it on the way (damped, each
        # level's least squares meets the box, see test_bounds_with_damping_are_still_hard).
        if max(x[j] for x in _damped_iterates(levels, damping)) <= free[j] + eps:
            np.testing.assert_allclose(qs[0], free, atol=1e-12)
        jump = float(np.abs(qs[1] - qs[0]).max())
        worst = max(worst, jump)
        assert jump <= 1e3 * eps * (1.0 + np.abs(free).max()), (trial, damping, j, jump)
    assert worst > 0.0


# ----------------------------------------------------------------------------- saturation


def _relaxed_change(levels, nv, lower, upper, joint, side, ref, eps):
    """(first level whose optimum changes when the bound is relaxed by eps, and the
    change of that level's 0.5 * residual^2 (or 0.5 * ||x||^2) per unit eps)."""
    lo, up = lower.copy(), upper.copy()
    if side == "upper":
        up[joint] += eps
    else:
        lo[joint] -= eps
    relaxed = reference(levels, nv, lo, up)
    before = np.append(ref.residuals, np.linalg.norm(ref.x))
    after = np.append(relaxed.residuals, np.linalg.norm(relaxed.x))
    for k in range(len(before)):
        slope = 0.5 * (after[k] ** 2 - before[k] ** 2) / eps
        # Round-off in the difference of squares: ~1e-16 * before^2 / eps = 1e-10 before^2.
        if abs(slope) > 1e-7 * (1.0 + before[k] ** 2):
            return k, slope
    return -1, 0.0


def test_saturation_reports_the_active_bounds_and_their_first_levels():
    rng = np.random.default_rng(130)
    checked = {"upper": 0, "lower": 0, "min_norm": 0}
    signs: dict[str, set] = {"upper": set(), "lower": set()}
    for trial in range(60):
        kind = ("generic", "rank_deficient", "conflicting", "infeasible_task", "excluding_zero")[
            trial % 5
        ]
        levels, nv, lower, upper = random_problem(rng, kind)
        solver = smoothstack.HierarchicalSolver(nv)
        q = solver.solve(levels, lower=lower, upper=upper)
        ref = _check_against_reference(levels, nv, lower, upper, q, (kind, trial))
        reported = {(s.joint, s.side): s for s in solver.saturation}
        for s in solver.saturation:
            bound = upper[s.joint] if s.side == "upper" else lower[s.joint]
            assert s.side in ("upper", "lower")
            assert s.value == bound and q[s.joint] == bound, (trial, s, q)
            assert -1 <= s.level <= len(levels)
            assert math.isfinite(s.multiplier)
            assert (s.level == -1) == (s.multiplier == 0.0), s
        for j in range(nv):
            for side, mask in (("upper", ref.fixed_upper), ("lower", ref.fixed_lower)):
                if not mask[j] or lower[j] == upper[j]:
                    continue
                eps = 1e-6 * (1.0 + abs(upper[j] if side == "upper" else lower[j]))
                level, slope = _relaxed_change(levels, nv, lower, upper, j, side, ref, eps)
                if level < 0 or abs(slope) < 1e-5:
                    continue  # a weakly active bound: nothing to check
                # Relaxing a bound the optimum holds on improves that level at first order.
                assert slope < 0.0
                assert (j, side) in reported, (trial, j, side, solver.saturation)
                s = reported[(j, side)]
                assert s.level == level, (trial, s, level)
                assert abs(abs(s.multiplier) - abs(slope)) <= 1e-3 * (1.0 + abs(slope)), (
                    trial,
                    s,
                    slope,
                )
                signs[side].add(np.sign(s.multiplier))
                checked["min_norm" if level == len(levels) else side] += 1
    assert checked["upper"] >= 10 and checked["lower"] >= 10 and checked["min_norm"] >= 3
    # The documented convention: >= 0 on both sides when the bound rightly holds (the rate
    # at which its level improves per unit of relaxation) -- a bound that pushes outward;
    # a negative one would be a bound whose release helps, i.e. a wrong active set.
    assert signs == {"upper": {1.0}, "lower": {1.0}}, signs


def test_saturation_empty_when_the_box_is_not_touched():
    rng = np.random.default_rng(131)
    levels, nv, _, _ = random_problem(rng, "generic")
    free = plain_cascade(levels, nv)
    solver = smoothstack.HierarchicalSolver(nv)
    solver.solve(levels, lower=free - 1.0, upper=free + 1.0)
    assert solver.saturation == []


# ----------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "lower, upper",
    [
        (np.zeros(2), np.ones(3)),  # wrong size
        (np.zeros(3), np.ones(4)),
        (np.zeros((3, 1)), np.ones(3)),  # wrong shape
        (np.array([0.0, np.nan, 0.0]), np.ones(3)),  # NaN
        (np.zeros(3), np.array([1.0, 1.0, np.nan])),
        (np.array([0.0, 2.0, 0.0]), np.ones(3)),  # lower > upper
        (np.array([np.inf, 0.0, 0.0]), np.full(3, np.inf)),  # lower = +inf: empty
        (np.zeros(3), np.array([-np.inf, 1.0, 1.0])),  # upper = -inf: empty
        ("abc", np.ones(3)),
    ],
)
def test_bad_bounds_raise_invalid_input(lower, upper):
    levels = [(np.eye(3), np.ones(3))]
    with pytest.raises(InvalidInputError):
        smoothstack.solve(levels, lower=lower, upper=upper)
    solver = smoothstack.HierarchicalSolver(3)
    with pytest.raises(InvalidInputError):
        solver.solve(levels, lower=lower, upper=upper)
    # The solver still works after the refused call.
    q = solver.solve(levels, lower=np.zeros(3), upper=np.full(3, 0.5))
    np.testing.assert_allclose(q, np.full(3, 0.5), atol=1e-12)


# ----------------------------------------------------------------------------- Stack


def _linear_stack(levels, nv, **options):
    stack = smoothstack.Stack(nv, damping=0.0, **options)
    for i, (J, r) in enumerate(levels):
        stack.push(smoothstack.LinearTask(f"t{i}", J, r), duration=0.0)
    stack.step(0.01)
    return stack


def test_stack_set_bounds_applies_at_the_next_step_and_clear_bounds_removes_them():
    rng = np.random.default_rng(140)
    done = 0
    while done < 15:
        levels, nv, lower, upper = random_problem(rng, "generic")
        stack = _linear_stack(levels, nv)
        free = stack.step(0.01)
        np.testing.assert_allclose(free, plain_cascade(levels, nv), atol=1e-9)
        assert stack.bounds is None
        stack.set_bounds(lower, upper)
        np.testing.assert_array_equal(stack.qdot, free)  # nothing before the next step
        q = stack.step(0.01)
        ref = _check_against_reference(levels, nv, lower, upper, q, ("stack", done))
        lo, up = stack.bounds
        np.testing.assert_array_equal(lo, lower)
        np.testing.assert_array_equal(up, upper)
        if ref.fixed_lower.any() or ref.fixed_upper.any():
            assert stack.saturation, "a box that holds the optimum shows in stack.saturation"
        # The bounds stay for the following steps, until cleared.
        np.testing.assert_allclose(stack.step(0.01), q, atol=1e-12)
        stack.clear_bounds()
        np.testing.assert_allclose(stack.step(0.01), free, atol=1e-9)
        assert stack.bounds is None and stack.saturation == []
        done += 1


def test_stack_set_bounds_validated_at_once():
    nv = 3
    stack = _linear_stack([(np.eye(3), np.ones(3))], nv)
    stack.set_bounds(np.zeros(3), np.full(3, 0.5))
    stack.step(0.01)
    for lower, upper in (
        (np.zeros(2), np.ones(2)),
        (np.array([0.0, np.nan, 0.0]), np.ones(3)),
        (np.array([0.0, 2.0, 0.0]), np.ones(3)),
    ):
        with pytest.raises(InvalidInputError):
            stack.set_bounds(lower, upper)
    # The refused calls changed nothing: the last good bounds still hold.
    np.testing.assert_allclose(stack.step(0.01), np.full(3, 0.5), atol=1e-12)


def test_stack_transitions_under_a_box_stay_inside_it():
    """Insertions, swaps and removals blend feasible laws: every step is inside the box
    (convex), and the steps are as continuous as without the box (no jump at activation
    or release of a bound beyond the transitions' own)."""
    rng = np.random.default_rng(141)
    nv = 5
    levels = [random_level(rng, 2, nv), random_level(rng, 3, nv), random_level(rng, 2, nv)]
    free = plain_cascade(levels, nv)
    lower, upper = free - 0.3 * np.abs(free).max(), free + 0.05 * np.abs(free).max()
    stack = _linear_stack(levels[:2], nv, skip_compatible=False)
    stack.set_bounds(lower, upper)
    dt = 0.01
    plan = {
        5: lambda: stack.push(smoothstack.LinearTask("t2", *levels[2]), duration=0.2),
        40: lambda: stack.swap("t0", "t2", duration=0.2),
        80: lambda: stack.remove("t1", duration=0.2),
    }
    qs = []
    for k in range(130):
        if k in plan:
            plan[k]()
        q = stack.step(dt)
        assert_inside(q, lower, upper, (k, q))
        qs.append(q)
        if not stack.busy:
            # Outside transitions, the stack is the bounded hierarchy of its order.
            order = [levels[int(n[1:])] for n in stack.order]
            _check_against_reference(order, nv, lower, upper, q, ("steady", k))
    # Continuity: the largest step change over the blends is of the order of dt / duration.
    jumps = np.abs(np.diff(np.array(qs), axis=0)).max(axis=1)
    assert jumps.max() < 0.25 * np.abs(free).max() + 1.0, jumps.max()


def test_minimum_w_norm_under_the_box_is_the_scaled_problem():
    """weight=W, diagonal: in y = sqrt(W) x the minimum W-norm problem is the plain one,
    with J / sqrt(w) and the box times sqrt(w) (still a box). Both solved under the box,
    undamped and damped (the damping acts in the W-orthonormal coordinates, i.e. on y)."""
    rng = np.random.default_rng(77)
    compared = 0
    for trial in range(120):
        levels, nv, lower, upper = random_problem(rng, KINDS[trial % len(KINDS)])
        w = np.exp(rng.uniform(-1.5, 1.5, nv))
        s = np.sqrt(w)
        scaled = [(np.asarray(J) / s, np.asarray(r)) for J, r in levels]
        for damping in (0.0, 1e-2):
            x = smoothstack.solve(
                levels, damping=damping, weight=np.diag(w), lower=lower, upper=upper
            )
            y = smoothstack.solve(scaled, damping=damping, lower=lower * s, upper=upper * s)
            assert_inside(x, lower, upper, (trial, damping))
            np.testing.assert_allclose(
                x, y / s, atol=1e-8 * (1 + np.abs(x).max()), err_msg=str((trial, damping))
            )
            compared += 1
    assert compared == 240
