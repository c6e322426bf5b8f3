"""Inequality rows at any level of the strict hierarchy (issue 23): ``smoothstack.solve`` with
levels ``{"J", "ref", "C", "lower", "upper"}`` against the cascade of QPs of ``qp_reference.py``
(Kanoun, Lamiraux, Wieber 2011, solved by ProxQP and polished), on seeded random hierarchies:
rank-deficient, conflicting, infeasible inequality levels, degenerate vertices, damped and not.
Then the properties: a level below never changes the levels above, the box as an inequality
level is the box of the fast path, a weight is the scaled problem, damped solutions are
Lipschitz in the data, and bad input is refused before anything changes.
"""

from __future__ import annotations

import numpy as np
import pytest
from qp_reference import Level, lexicographic
from random_hierarchies import as_dict as _as_dict
from random_hierarchies import random_hierarchy as _random_hierarchy

import smoothstack

TOL = 1e-7  # smoothstack against the polished QP cascade (both about 1e-10 on these sizes)


def _solve(levels, nv, lower=None, upper=None, **kwargs):
    solver = smoothstack.HierarchicalSolver(nv, **kwargs)
    dampings = [lv.damping for lv in levels]
    x = solver.solve([_as_dict(lv) for lv in levels], damping=dampings, lower=lower, upper=upper)
    return x, solver


def _level_values(level: Level, nv: int, x: np.ndarray) -> tuple[np.ndarray, float]:
    """A level's equality values A x and its inequality violation ||v|| at x."""
    A, _, C, lo, hi = level.rows(nv)
    v = np.maximum(C @ x - hi, 0.0) + np.maximum(lo - C @ x, 0.0)
    return A @ x, float(np.linalg.norm(v))


# ----------------------------------------------------------------------------- the reference


@pytest.mark.parametrize("damping", [0.0, 1e-3, 1e-1])
def test_random_hierarchies_match_the_cascade_of_qps(damping):
    rng = np.random.default_rng(int(damping * 1e4) + 23)
    active = infeasible = 0
    for trial in range(60):
        nv = int(rng.integers(3, 13))
        levels = _random_hierarchy(rng, nv, int(rng.integers(1, 5)), damping)
        box = None
        if trial % 3 == 0:
            box = rng.uniform(0.3, 1.5, nv)
        lower, upper = (None, None) if box is None else (-box, box)
        x, solver = _solve(levels, nv, lower, upper)
        expected = lexicographic(levels, nv, lower, upper)
        np.testing.assert_allclose(x, expected.x, atol=TOL, err_msg=f"trial {trial}")
        diags = solver.inequality_diagnostics
        if all(lv.C is None for lv in levels):
            assert diags == []  # equalities alone: the fast path
            continue
        assert len(diags) == len(levels)
        for k, d in enumerate(diags):
            assert d.converged, (trial, k)
            assert d.violation == pytest.approx(np.linalg.norm(expected.slacks[k]), abs=TOL), (
                trial,
                k,
            )
            active += d.active
            infeasible += d.violation > 1e-6
        assert all(np.isfinite(x))
    assert active > 40 and infeasible > 5, "rows must bind and levels be infeasible"


def test_degenerate_vertices_match_the_cascade_of_qps():
    """More rows through one point than variables (several rows active at one vertex), some of
    them redundant, at two levels."""
    rng = np.random.default_rng(31)
    for trial in range(25):
        nv = int(rng.integers(2, 6))
        point = rng.standard_normal(nv)
        C = rng.standard_normal((nv + 3, nv))
        C[-1] = C[0] + C[1]
        target = point + 2.0 * rng.standard_normal(nv)  # pulls x against the vertex
        levels = [
            Level(C=C, lower=np.full(nv + 3, -np.inf), upper=C @ point),
            Level(A=np.eye(nv), b=target),
            Level(C=C[:2], lower=C[:2] @ point, upper=np.full(2, np.inf)),
        ]
        x, solver = _solve(levels, nv)
        np.testing.assert_allclose(x, lexicographic(levels, nv).x, atol=TOL, err_msg=f"{trial}")
        assert all(d.converged for d in solver.inequality_diagnostics)


def test_rows_the_levels_above_made_constant_never_hold_a_direction():
    """Inequality rows that are combinations of a lower level's equality rows: in that level's
    null space they are zero up to round-off, and active. Held, their round-off stood for a
    direction and forbade it: the levels below stopped short of their optimum (6 of the first
    100 problems; on TALOS a self-collision row did it to the posture level, and the legs moved).
    Damped only: on these degenerate vertices, undamped, the reference's QP solver takes up to
    a minute a problem."""
    for seed in range(200):
        rng = np.random.default_rng(seed + 500)
        nv = int(rng.integers(4, 9))
        damping = (1e-3, 1e-2)[seed % 2]
        J1, r1 = rng.standard_normal((2, nv)), rng.standard_normal(2)
        x1 = np.linalg.lstsq(J1, r1, rcond=None)[0]
        C = np.vstack([rng.standard_normal((3, 2)) @ J1, rng.standard_normal((2, nv))])
        lower = C @ x1 - np.r_[0.0, 0.0, 0.0, rng.uniform(0.0, 0.3, 2)]  # three rows active
        levels = [
            Level(C=C, lower=lower, upper=np.full(5, np.inf), damping=damping),
            Level(A=J1, b=r1, damping=damping),
            Level(A=np.eye(nv), b=3.0 * rng.standard_normal(nv), damping=damping),
        ]
        x, solver = _solve(levels, nv)
        np.testing.assert_allclose(x, lexicographic(levels, nv).x, atol=TOL, err_msg=f"{seed}")
        assert all(d.converged for d in solver.inequality_diagnostics)


def test_the_papers_example_with_loose_inequalities_is_unchanged():
    """Section III: qdot[1|2] = [1 1 2]; rows that never bind change nothing."""
    eye = np.eye(3)
    loose = {"C": np.ones((1, 3)), "lower": [-10.0], "upper": [10.0]}
    first = {"J": eye[[0, 1]], "ref": [1.0, 1.0], **loose}
    x = smoothstack.solve([first, (eye[[0, 2]], [2.0, 2.0])])
    np.testing.assert_allclose(x, [1.0, 1.0, 2.0], atol=1e-12)
    # A binding row below the first level: x0 + x1 + x2 <= 3 at level 1 takes what it can.
    tight = {"C": np.ones((1, 3)), "lower": [-np.inf], "upper": [3.0]}
    x = smoothstack.solve([(eye[[0, 1]], [1.0, 1.0]), tight, (eye[[0, 2]], [2.0, 2.0])])
    np.testing.assert_allclose(x, [1.0, 1.0, 1.0], atol=1e-12)


# ----------------------------------------------------------------------------- properties


@pytest.mark.parametrize("damping", [0.0, 1e-2])
def test_a_level_below_never_changes_the_levels_above(damping):
    rng = np.random.default_rng(41)
    for trial in range(30):
        nv = int(rng.integers(4, 10))
        levels = _random_hierarchy(rng, nv, 4, damping)
        box = rng.uniform(0.4, 1.2, nv)
        own = [_solve(levels[: i + 1], nv, -box, box)[0] for i in range(len(levels))]
        for k in range(1, len(levels) + 1):
            x, _ = _solve(levels[:k], nv, -box, box)
            for i in range(k):
                values_own, viol_own = _level_values(levels[i], nv, own[i])
                values, viol = _level_values(levels[i], nv, x)
                np.testing.assert_allclose(values, values_own, atol=1e-7)
                # Undamped the violation is unique; damped, a level keeps the slack it reached
                # as a bound, so a level below may reduce it, never increase it.
                assert viol <= viol_own + 1e-7, (trial, k, i)
                if damping == 0.0:
                    assert abs(viol - viol_own) <= 1e-7, (trial, k, i)
        full = own[-1]
        assert np.all(full >= -box - 1e-9) and np.all(full <= box + 1e-9)


@pytest.mark.parametrize("damping", [0.0, 1e-3, 1e-1])
def test_the_box_as_an_inequality_level_is_the_box_of_the_fast_path(damping):
    rng = np.random.default_rng(int(damping * 1e3) + 51)
    held = 0
    for trial in range(30):
        nv = int(rng.integers(4, 16))
        levels = []
        for _ in range(int(rng.integers(1, 4))):
            m = int(rng.integers(1, nv))
            levels.append((rng.standard_normal((m, nv)), 2.0 * rng.standard_normal(m)))
        half = rng.uniform(0.1, 0.8, nv)
        fast = smoothstack.solve(levels, damping=damping, lower=-half, upper=half)
        # The same box as level 0 of inequality rows, undamped (it is feasible: 0 is inside).
        box = {"C": np.eye(nv), "lower": -half, "upper": half}
        general = smoothstack.solve([box, *levels], damping=[0.0] + [damping] * len(levels))
        np.testing.assert_allclose(general, fast, atol=1e-8, err_msg=f"trial {trial}")
        held += int(np.sum(np.isclose(np.abs(fast), half)))
    assert held > 20


@pytest.mark.parametrize("damping", [1e-3, 1e-1])
def test_a_box_without_zero_gives_both_paths_one_law(damping):
    """A box that excludes 0 (a joint past its limit is sent back: both its bounds of one sign).
    The first level's damping is towards 0 on both paths: the joint box's fast path and the
    inequality cascade (a loose inequality row takes the stack there) give one law, the cascade
    of QPs's. It used to be towards the box's point nearest 0 on the second path only."""
    rng = np.random.default_rng(int(damping * 1e4) + 61)
    for trial in range(30):
        nv = int(rng.integers(3, 9))
        levels = [
            (rng.standard_normal((int(rng.integers(1, nv)), nv)), rng.standard_normal(1))
            for _ in range(int(rng.integers(1, 3)))
        ]
        levels = [(J, rng.standard_normal(J.shape[0])) for J, _ in levels]
        lower, upper = -np.ones(nv), np.ones(nv)
        lower[0], upper[0] = 0.05, 0.6  # 0 outside, on joint 0
        fast = smoothstack.solve(levels, damping=damping, lower=lower, upper=upper)
        loose = {"J": np.zeros((0, nv)), "ref": [], "C": np.ones((1, nv))}
        loose |= {"lower": [-1e3], "upper": [1e3]}
        general = smoothstack.solve([*levels, loose], damping=damping, lower=lower, upper=upper)
        expected = lexicographic(
            [Level(A=J, b=r, damping=damping) for J, r in levels], nv, lower, upper
        )
        np.testing.assert_allclose(fast, expected.x, atol=TOL, err_msg=f"trial {trial}")
        np.testing.assert_allclose(general, fast, atol=1e-9, err_msg=f"trial {trial}")


def test_a_weight_is_the_scaled_problem():
    """min ||x||_W with W = L L^T is min ||y|| with y = L^T x: J x = (J L^-T) y."""
    rng = np.random.default_rng(61)
    for trial in range(15):
        nv = int(rng.integers(3, 9))
        R = rng.standard_normal((nv, nv))
        W = R @ R.T + nv * np.eye(nv)
        L = np.linalg.cholesky(W)
        T = np.linalg.inv(L.T)  # x = T y
        levels = _random_hierarchy(rng, nv, 3, damping=1e-2 if trial % 2 else 0.0)
        scaled = [
            Level(
                A=None if lv.A is None else lv.A @ T,
                b=lv.b,
                C=None if lv.C is None else lv.C @ T,
                lower=lv.lower,
                upper=lv.upper,
                damping=lv.damping,
            )
            for lv in levels
        ]
        x, _ = _solve(levels, nv, weight=W)
        np.testing.assert_allclose(x, T @ lexicographic(scaled, nv).x, atol=TOL, err_msg=f"{trial}")


def test_damped_solutions_are_lipschitz_in_the_data():
    """Rows activate and release along a smooth path of the targets: damped, the largest
    change per step halves when the step halves (it would not at a jump)."""
    rng = np.random.default_rng(71)
    nv = 6
    C = rng.standard_normal((4, nv))
    A1 = rng.standard_normal((3, nv))
    A2 = rng.standard_normal((2, nv))
    changes = 0

    def run(steps):
        nonlocal changes
        largest, previous, last_active = 0.0, None, None
        for t in np.linspace(0.0, 1.0, steps + 1):
            b1 = 2.0 * np.array([np.sin(4 * t), np.cos(3 * t), np.sin(5 * t + 1)])
            b2 = np.array([np.cos(2 * t), np.sin(6 * t)])
            levels = [
                {"C": C, "lower": [-0.5] * 4, "upper": [0.5 + 0.3 * np.sin(3 * t)] * 4},
                {"J": A1, "ref": b1, "C": C[:2], "lower": [-0.2, -0.2], "upper": [0.2, 0.2]},
                (A2, b2),
            ]
            solver = smoothstack.HierarchicalSolver(nv, damping=1e-2)
            x = solver.solve(levels)
            active = [d.active for d in solver.inequality_diagnostics]
            if previous is not None:
                largest = max(largest, float(np.abs(x - previous).max()))
                changes += active != last_active
            previous, last_active = x, active
        return largest

    coarse, fine = run(400), run(800)
    assert changes > 4, "the active sets must change along the path"
    assert fine <= 0.6 * coarse, (coarse, fine)


# ----------------------------------------------------------------------------- bad input


def test_bad_inequality_rows_are_refused_and_change_nothing():
    nv = 3
    eye = np.eye(nv)
    solver = smoothstack.HierarchicalSolver(nv)
    good = [{"C": eye[:1], "lower": [0.5], "upper": [1.0]}, (eye, [0.0, 0.0, 0.0])]
    x = solver.solve(good).copy()
    diags = [(d.violation, d.active) for d in solver.inequality_diagnostics]
    bad = [
        ({"C": eye[:1], "lower": [np.nan], "upper": [1.0]}, "NaN"),
        ({"C": eye[:1], "lower": [2.0], "upper": [1.0]}, "lower bound"),
        ({"C": eye[:1], "lower": [np.inf]}, r"\+inf"),
        ({"C": eye[:1], "upper": [-np.inf]}, "-inf"),
        ({"C": np.ones((1, 4)), "upper": [1.0]}, "columns"),
        ({"C": eye[:2], "upper": [1.0]}, "rows"),
        ({"C": [[np.inf, 0.0, 0.0]], "upper": [1.0]}, "NaN or Inf"),
        ({"C": eye[:1]}, "lower and/or upper"),
        ({"upper": [1.0]}, "lower and/or upper"),
        ({"J": eye[:1]}, "J and ref"),
        ({}, "needs J and ref, or C"),
        ({"C": eye[:1], "upper": [1.0], "weight": 2.0}, "unknown key 'weight'"),
    ]
    for level, message in bad:
        with pytest.raises(smoothstack.InvalidInputError, match=message):
            solver.solve([level, (eye, [0.0, 0.0, 0.0])])
        with pytest.raises(smoothstack.InvalidInputError, match="level 0"):
            smoothstack.solve([level], nv=nv)
    # Nothing changed: the last good solve's diagnostics stand, and it solves again the same.
    assert [(d.violation, d.active) for d in solver.inequality_diagnostics] == diags
    np.testing.assert_array_equal(solver.solve(good), x)
    for baseline in (
        lambda lv: smoothstack.solve_weighted(lv, 0.1),
        lambda lv: smoothstack.solve_activation(lv, [1.0]),
    ):
        with pytest.raises(smoothstack.InvalidInputError, match="equality levels only"):
            baseline([{"C": eye[:1], "upper": [1.0]}])


def test_levels_of_either_form_mix_and_equalities_alone_take_the_fast_path():
    rng = np.random.default_rng(81)
    nv = 5
    levels = [(rng.standard_normal((2, nv)), rng.standard_normal(2)) for _ in range(3)]
    as_dicts = [{"J": J, "ref": r} for J, r in levels]
    solver = smoothstack.HierarchicalSolver(nv, damping=1e-3)
    np.testing.assert_array_equal(solver.solve(as_dicts), solver.solve(levels))
    assert solver.inequality_diagnostics == []
    # A level of inequalities only, and a one-sided row without the other side given.
    x = smoothstack.solve([{"C": np.ones((1, nv)), "lower": [1.0]}], nv=nv)
    np.testing.assert_allclose(x, np.full(nv, 1.0 / nv), atol=1e-12)


def test_free_rows_change_nothing():
    """A row unbounded on both sides (a CollisionTask's unused capacity) never binds."""
    rng = np.random.default_rng(71)
    for trial in range(20):
        nv = int(rng.integers(3, 10))
        levels = _random_hierarchy(rng, nv, 3, damping=[0.0, 1e-2][trial % 2])
        x, plain = _solve(levels, nv)
        padded = []
        for lv in levels:
            A, b, C, lo, hi = lv.rows(nv)
            extra = rng.standard_normal((2, nv))
            padded.append(
                Level(
                    A=lv.A,
                    b=lv.b,
                    C=np.vstack([extra[:1], C, extra[1:]]),
                    lower=np.concatenate([[-np.inf], lo, [-np.inf]]),
                    upper=np.concatenate([[np.inf], hi, [np.inf]]),
                    damping=lv.damping,
                )
            )
        y, solver = _solve(padded, nv)
        np.testing.assert_allclose(y, x, atol=1e-10, err_msg=f"trial {trial}")
        pairs = zip(solver.inequality_diagnostics, plain.inequality_diagnostics, strict=True)
        for d, e in pairs:
            assert d.violation == pytest.approx(e.violation, abs=1e-10)
            assert d.active == e.active
