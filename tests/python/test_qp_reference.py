"""The cascade-of-QPs reference (``qp_reference.py``), validated, then smoothstack's bounded
solver against it on problems larger than the enumeration reference can take (issue 21, and the
reference issue 23's inequality levels will be checked against).

The reference is validated on what is known independently: without inequalities it is the
numpy cascade of eq. 5-8 (``reference.py``), undamped and damped; with a box and few variables
it is the exact enumeration of ``test_limits_reference.py``; a level of inequalities alone is
feasible when it can be, and otherwise its least violation is what ``scipy.optimize.lsq_linear``
finds for the violated rows; and a level below never changes what the levels above reached.
"""

from __future__ import annotations

import numpy as np
import pytest
import reference as ref
import scipy.optimize
from qp_reference import Level, lexicographic
from test_limits_reference import KINDS, random_problem
from test_limits_reference import reference as enumeration

import smoothstack

TOL = 1e-8  # smoothstack and the numpy references against the polished QP cascade


def _eq_levels(levels, damping=0.0):
    return [Level(A=J, b=r, damping=damping) for J, r in levels]


def _random_hierarchy(rng, nv, nlev, rank_deficient=False):
    levels = []
    for _ in range(nlev):
        m = int(rng.integers(1, nv))
        if rank_deficient:
            k = int(rng.integers(1, m + 1))
            J = rng.standard_normal((m, k)) @ rng.standard_normal((k, nv))
        else:
            J = rng.standard_normal((m, nv))
        levels.append((J, 2.0 * rng.standard_normal(m)))
    return levels


# ----------------------------------------------------------------------------- the reference


@pytest.mark.parametrize("damping", [0.0, 1e-2])
@pytest.mark.parametrize("rank_deficient", [False, True])
def test_without_inequalities_it_is_the_numpy_cascade(damping, rank_deficient):
    rng = np.random.default_rng(11 + int(rank_deficient))
    for _ in range(10):
        nv = int(rng.integers(4, 12))
        levels = _random_hierarchy(rng, nv, int(rng.integers(1, 5)), rank_deficient)
        x = lexicographic(_eq_levels(levels, damping), nv).x
        expected = ref.hierarchy(levels, nv, damping=damping)
        np.testing.assert_allclose(x, expected, atol=TOL * (1.0 + np.abs(expected).max()))


@pytest.mark.parametrize("kind", KINDS)
def test_with_a_box_it_is_the_exact_enumeration(kind):
    rng = np.random.default_rng(3 + KINDS.index(kind))
    for _ in range(8):
        levels, nv, lower, upper = random_problem(rng, kind)
        x = lexicographic(_eq_levels(levels), nv, lower, upper).x
        np.testing.assert_allclose(x, enumeration(levels, nv, lower, upper).x, atol=1e-7)


def test_an_inequality_level_alone_is_feasible_or_least_violated():
    rng = np.random.default_rng(5)
    nv = 6
    for trial in range(20):
        C = rng.standard_normal((4, nv))
        lo = rng.uniform(-1.0, 0.0, 4)
        hi = lo + rng.uniform(0.1, 1.0, 4)
        x = lexicographic([Level(C=C, lower=lo, upper=hi)], nv).x
        tol = 1e-9 * (1.0 + np.abs(C @ x))
        assert np.all(C @ x >= lo - tol) and np.all(C @ x <= hi + tol), trial
        # Feasible with 0 in it: the minimum norm below picks the smallest feasible x.
        if np.all(lo <= 0.0) and np.all(hi >= 0.0):
            np.testing.assert_allclose(x, 0.0, atol=1e-9)
    # Infeasible: two opposite one-sided rows on the same direction.
    c = rng.standard_normal(nv)
    C = np.vstack([c, -c])
    x = lexicographic([Level(C=C, lower=[1.0, 1.0], upper=[np.inf, np.inf])], nv).x
    # c x >= 1 and -c x >= 1 cannot both hold: the least violation splits it, c x = 0.
    assert abs(c @ x) < 1e-8
    # Against scipy: with the violated rows known, the violation is a linear least squares.
    res = scipy.optimize.lsq_linear(C, np.array([1.0, 1.0]))
    viol = np.maximum(1.0 - C @ x, 0.0)
    np.testing.assert_allclose(np.linalg.norm(viol), np.linalg.norm(C @ res.x - 1.0), atol=1e-8)


def _violation(level: Level, nv: int, x: np.ndarray) -> tuple[np.ndarray, float]:
    """A level's equality values A x and the norm of its inequality violation at x."""
    A, _, C, lo, hi = level.rows(nv)
    return A @ x, float(np.linalg.norm(np.maximum(C @ x - hi, 0) + np.maximum(lo - C @ x, 0)))


def test_a_level_below_never_changes_the_levels_above():
    """Levels with equalities and inequalities (some infeasible) under a box: the solution of
    the first k levels and that of all of them give every one of the first k levels the same
    equality values and the same violation."""
    rng = np.random.default_rng(8)
    nv = 8
    infeasible = 0
    for trial in range(15):
        levels = []
        for _ in range(3):
            lo = rng.uniform(-2.0, 0.5, 3)
            levels.append(
                Level(
                    A=rng.standard_normal((2, nv)),
                    b=rng.standard_normal(2),
                    C=rng.standard_normal((3, nv)),
                    lower=lo,
                    upper=lo + rng.uniform(0.0, 1.0, 3),
                )
            )
        box = np.full(nv, 0.6)
        full = lexicographic(levels, nv, -box, box).x
        for k in range(1, 3):
            part = lexicographic(levels[:k], nv, -box, box).x
            for i in range(k):
                values_part, viol_part = _violation(levels[i], nv, part)
                values_full, viol_full = _violation(levels[i], nv, full)
                np.testing.assert_allclose(values_full, values_part, atol=1e-7)
                assert abs(viol_full - viol_part) <= 1e-7, (trial, k, i)
                infeasible += viol_part > 1e-6
    assert infeasible > 0, "some inequality levels must be infeasible for this to mean anything"


# ----------------------------------------------------------------------------- smoothstack


@pytest.mark.parametrize("damping", [0.0, 1e-3, 1e-1])
def test_bounded_solve_matches_the_qp_cascade_on_larger_problems(damping):
    """``smoothstack.solve`` under a box, 10-24 variables, against the cascade of QPs: the
    per-level damped semantics of the bounded solver (each level the damped least squares under
    the box in the affine set the levels above leave, ``J x`` of each level kept below) are the
    reference's."""
    rng = np.random.default_rng(int(damping * 1e4) + 17)
    held = 0
    for trial in range(30):
        nv = int(rng.integers(10, 25))
        levels = _random_hierarchy(rng, nv, int(rng.integers(2, 5)), rank_deficient=trial % 2 == 1)
        free = ref.hierarchy(levels, nv, damping=damping)
        half = rng.uniform(0.2, 0.9, nv) * (np.abs(free).max() + 0.1)
        lower, upper = -half, half
        lower[rng.random(nv) < 0.2] = -np.inf
        qdot = smoothstack.solve(levels, damping=damping, lower=lower, upper=upper)
        expected = lexicographic(_eq_levels(levels, damping), nv, lower, upper).x
        np.testing.assert_allclose(qdot, expected, atol=1e-7, err_msg=f"trial {trial}")
        held += int(np.sum(np.isclose(qdot, upper) | np.isclose(qdot, lower)))
    assert held > 30, "the boxes must bind for the comparison to mean anything"
