"""Tests of the hierarchical solver (eq. 5 / eq. 8) against the independent numpy reference."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference as R  # noqa: E402

SEEDS = range(8)
TOL = 1e-9


# ----------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def ss():
    """The package under test (fails, not skips, if the extension is missing)."""
    import smoothstack

    smoothstack.solve  # noqa: B018 -- raises if the solver is not built
    return smoothstack


assert_close = R.assert_close


def problem(kind, seed):
    rng = np.random.default_rng(1000 * R.KINDS.index(kind) + seed)
    return R.random_problem(rng, kind)


def level_pattern(index):
    """Regex matching a message that names level ``index`` (0-based)."""
    return re.compile(rf"level\w*\W{{0,4}}{index}(?!\d)", re.IGNORECASE)


# ----------------------------------------------------------------------------- reference itself


class TestReferenceSelfConsistency:
    """The reference against a second algorithm and closed forms (no smoothstack)."""

    @pytest.mark.parametrize("kind", R.KINDS)
    def test_cascade_equals_nullspace_algorithm(self, kind):
        for seed in SEEDS:
            levels, n = problem(kind, seed)
            assert_close(R.hierarchy(levels, n), R.hierarchy_nullspace(levels, n), 1e-10)

    @pytest.mark.parametrize("kind", R.KINDS)
    def test_weighted_is_w_projection_of_strict(self, kind):
        for seed in SEEDS:
            levels, n = problem(kind, seed)
            W = R.random_spd(np.random.default_rng(seed), n)
            q = R.hierarchy(levels, n)
            N = R.null_space_basis(np.vstack([J for J, _ in levels]))
            expected = q - N @ np.linalg.solve(N.T @ W @ N, N.T @ W @ q) if N.size else q
            assert_close(R.hierarchy(levels, n, weight=W), expected, 1e-10)

    def test_damped_single_level_closed_form(self):
        rng = np.random.default_rng(3)
        J, e = rng.standard_normal((3, 5)), rng.standard_normal(3)
        for d in (1e-3, 0.1, 2.0):
            expected = J.T @ np.linalg.solve(J @ J.T + d * np.eye(3), e)
            assert_close(R.hierarchy([(J, e)], 5, damping=d), expected, 1e-12)

    def test_damped_level_solves_its_quadratic_program(self):
        # eq. 8: the increment of level 2 minimizes 1/2|J2 (q1 + P1 z) - e2|^2 + 1/2 d |P1 z|^2
        rng = np.random.default_rng(4)
        n = 6
        J1, e1 = rng.standard_normal((2, n)), rng.standard_normal(2)
        J2, e2 = rng.standard_normal((3, n)), rng.standard_normal(3)
        d = 0.05
        q1 = R.hierarchy([(J1, e1)], n, damping=d)
        N = R.null_space_basis(J1)
        A = J2 @ N
        z = np.linalg.solve(A.T @ A + d * np.eye(N.shape[1]), A.T @ (e2 - J2 @ q1))
        assert_close(R.hierarchy([(J1, e1), (J2, e2)], n, damping=d), q1 + N @ z, 1e-12)

    def test_section3_reference(self):
        e1, e2 = R.section3_example()
        np.testing.assert_allclose(R.hierarchy([e1, e2], 3), [1, 1, 2], atol=1e-14)
        np.testing.assert_allclose(R.hierarchy([e2, e1], 3), [2, 1, 2], atol=1e-14)

    def test_shadowed_level_rank_zero_in_reference(self):
        levels, n = problem("shadowed", 0)
        _, diags = R.hierarchy_diag(levels, n)
        assert diags[2].rank == 0


# ----------------------------------------------------------------------------- agreement


@pytest.mark.parametrize("kind", R.KINDS)
@pytest.mark.parametrize("seed", SEEDS)
class TestAgreement:
    def test_undamped(self, ss, kind, seed):
        levels, n = problem(kind, seed)
        assert_close(ss.solve(levels), R.hierarchy(levels, n), what=f"{kind}/{seed}")

    @pytest.mark.parametrize("damping", [1e-4, 1e-2, 0.5])
    def test_damped_global(self, ss, kind, seed, damping):
        levels, n = problem(kind, seed)
        q = ss.solve(levels, damping=damping)
        assert_close(q, R.hierarchy(levels, n, damping=damping), what=f"{kind}/{seed}")

    def test_damped_per_level(self, ss, kind, seed):
        levels, n = problem(kind, seed)
        rng = np.random.default_rng(seed)
        damping = [float(x) for x in rng.choice([0.0, 1e-3, 0.1, 1.0], len(levels))]
        q = ss.solve(levels, damping=damping)
        assert_close(q, R.hierarchy(levels, n, damping=damping), what=f"{damping}")

    @pytest.mark.parametrize("damping", [0.0, 1e-2])
    def test_weighted(self, ss, kind, seed, damping):
        levels, n = problem(kind, seed)
        W = R.random_spd(np.random.default_rng(seed + 77), n)
        q = ss.solve(levels, damping=damping, weight=W)
        assert_close(q, R.hierarchy(levels, n, damping=damping, weight=W), what=f"{kind}")

    def test_solver_object_and_diagnostics(self, ss, kind, seed):
        levels, n = problem(kind, seed)
        solver = ss.HierarchicalSolver(n)
        q = solver.solve(levels)
        q_ref, diags = R.hierarchy_diag(levels, n)
        assert_close(q, q_ref)
        got = solver.diagnostics
        assert len(got) == len(levels)
        for i, (g, d) in enumerate(zip(got, diags, strict=True)):
            assert g.rank == d.rank, f"level {i}: rank {g.rank} != {d.rank}"
            assert g.nullspace_dim == d.nullspace_dim, f"level {i}: nullspace_dim"
            assert abs(g.residual - d.residual) <= 1e-9 * max(1.0, d.residual), f"level {i}"


class TestSolverObject:
    def test_constructor_options_match_function(self, ss):
        levels, n = problem("conflicting", 3)
        W = R.random_spd(np.random.default_rng(0), n)
        solver = ss.HierarchicalSolver(n, damping=0.05, weight=W)
        assert_close(solver.solve(levels), ss.solve(levels, damping=0.05, weight=W))
        assert_close(solver.solve(levels), R.hierarchy(levels, n, damping=0.05, weight=W))

    def test_per_call_damping_override(self, ss):
        levels, n = problem("conflicting", 4)
        solver = ss.HierarchicalSolver(n, damping=0.5)
        assert_close(solver.solve(levels, damping=0.0), R.hierarchy(levels, n))
        assert_close(solver.solve(levels, damping=0.01), R.hierarchy(levels, n, damping=0.01))

    def test_reusable_across_problems(self, ss):
        solver = ss.HierarchicalSolver(7)
        for seed in range(5):
            rng = np.random.default_rng(seed)
            levels = [(rng.standard_normal((m, 7)), rng.standard_normal(m)) for m in (2, 3, 4)]
            assert_close(solver.solve(levels), R.hierarchy(levels, 7))
            assert len(solver.diagnostics) == 3

    def test_empty_levels_give_zeros(self, ss):
        q = ss.HierarchicalSolver(4).solve([])
        np.testing.assert_array_equal(np.asarray(q), np.zeros(4))

    def test_returns_float_vector(self, ss):
        levels, n = problem("full_rank", 0)
        q = ss.solve(levels)
        assert isinstance(q, np.ndarray)
        assert q.shape == (n,)
        assert q.dtype == np.float64


# ----------------------------------------------------------------------------- paper example


class TestSection3Example:
    def test_order_12(self, ss):
        e1, e2 = R.section3_example()
        np.testing.assert_allclose(ss.solve([e1, e2]), [1.0, 1.0, 2.0], atol=1e-12)

    def test_order_21(self, ss):
        e1, e2 = R.section3_example()
        np.testing.assert_allclose(ss.solve([e2, e1]), [2.0, 1.0, 2.0], atol=1e-12)

    def test_diagnostics(self, ss):
        e1, e2 = R.section3_example()
        solver = ss.HierarchicalSolver(3)
        solver.solve([e1, e2])
        d = solver.diagnostics
        assert [x.rank for x in d] == [2, 1]
        assert [x.nullspace_dim for x in d] == [1, 0]
        assert d[0].residual == pytest.approx(0.0, abs=1e-12)
        assert d[1].residual == pytest.approx(1.0, abs=1e-12)  # x = 1 instead of 2


# ----------------------------------------------------------------------------- strictness


STRICT_DAMPINGS = [0.0, 1e-2]


@pytest.mark.parametrize("damping", STRICT_DAMPINGS)
@pytest.mark.parametrize("seed", SEEDS)
class TestStrictness:
    def test_changing_lower_level_keeps_higher_residuals(self, ss, seed, damping):
        rng = np.random.default_rng(500 + seed)
        n = 7
        sizes = [2, 3, 3, 2]  # 10 rows on 7 DOF: levels conflict
        levels = [(rng.standard_normal((m, n)), rng.standard_normal(m)) for m in sizes]
        base = ss.solve(levels, damping=damping)
        for k in range(1, len(levels)):
            changed = list(levels)
            m = levels[k][0].shape[0]
            changed[k] = (rng.standard_normal((m, n)), 10 * rng.standard_normal(m))
            q = ss.solve(changed, damping=damping)
            for j in range(k):
                J, e = levels[j]
                r0 = np.linalg.norm(J @ base - e)
                r1 = np.linalg.norm(J @ q - e)
                assert abs(r1 - r0) <= 1e-9 * max(1.0, r0), (
                    f"changing level {k} moved residual of level {j}: {r0:.3e} -> {r1:.3e}"
                )
            # the higher levels' part of the solution is untouched
            higher = np.vstack([J for J, _ in levels[:k]])
            assert_close(higher @ q, higher @ base, what=f"J_<{k} q")

    def test_adding_lower_level_keeps_higher_residuals(self, ss, seed, damping):
        rng = np.random.default_rng(600 + seed)
        n = 6
        levels = [(rng.standard_normal((m, n)), rng.standard_normal(m)) for m in (2, 2)]
        base = ss.solve(levels, damping=damping)
        extra = (rng.standard_normal((4, n)), 5 * rng.standard_normal(4))
        q = ss.solve([*levels, extra], damping=damping)
        for j, (J, _e) in enumerate(levels):
            assert_close(J @ q, J @ base, what=f"level {j}")
        assert not np.allclose(q, base), "the extra level must do something (test premise)"

    def test_minimum_norm(self, ss, seed, damping):
        rng = np.random.default_rng(700 + seed)
        n = 9
        levels = [(rng.standard_normal((m, n)), rng.standard_normal(m)) for m in (2, 1, 3)]
        q = ss.solve(levels, damping=damping)
        N = R.null_space_basis(np.vstack([J for J, _ in levels]))
        assert N.shape[1] == 3
        comp = np.linalg.norm(N.T @ q)
        assert comp <= 1e-10 * max(1.0, np.linalg.norm(q)), f"null-space component {comp:.3e}"

    def test_weighted_minimum_norm(self, ss, seed, damping):
        rng = np.random.default_rng(800 + seed)
        n = 8
        levels = [(rng.standard_normal((m, n)), rng.standard_normal(m)) for m in (2, 3)]
        W = R.random_spd(rng, n, cond=100.0)
        q = ss.solve(levels, damping=damping, weight=W)
        N = R.null_space_basis(np.vstack([J for J, _ in levels]))
        comp = np.linalg.norm(N.T @ W @ q)
        assert comp <= 1e-9 * max(1.0, np.linalg.norm(W @ q)), f"W-null component {comp:.3e}"
        # and the weighted solution differs from the Euclidean one (the weight is used)
        assert not np.allclose(q, ss.solve(levels, damping=damping), atol=1e-6)


# ----------------------------------------------------------------------------- conventions


class TestConventions:
    def test_damped_inverse_convention(self, ss):
        rng = np.random.default_rng(11)
        J, e = rng.standard_normal((3, 5)), rng.standard_normal(3)
        for d in (1e-3, 0.3, 4.0):
            expected = J.T @ np.linalg.solve(J @ J.T + d * np.eye(3), e)
            assert_close(ss.solve([(J, e)], damping=d), expected, 1e-12)

    def test_damping_is_weighted_norm_with_weight(self, ss):
        # delta * |q|^2_W with W = c I is the same as damping delta * c
        levels, n = problem("conflicting", 1)
        c, d = 3.0, 0.02
        q_w = ss.solve(levels, damping=d, weight=c * np.eye(n))
        assert_close(q_w, ss.solve(levels, damping=c * d))

    def test_undamped_weight_scale_invariance(self, ss):
        levels, n = problem("full_rank", 2)
        W = R.random_spd(np.random.default_rng(1), n)
        assert_close(ss.solve(levels, weight=W), ss.solve(levels, weight=1e3 * W))

    def test_identity_weight_is_unweighted(self, ss):
        levels, n = problem("rank_deficient", 2)
        assert_close(ss.solve(levels, weight=np.eye(n)), ss.solve(levels))

    def test_zero_damping_list_is_undamped(self, ss):
        levels, n = problem("conflicting", 5)
        assert_close(ss.solve(levels, damping=[0.0] * len(levels)), R.hierarchy(levels, n))

    def test_damping_only_on_chosen_level(self, ss):
        # damping of level 1 only: level 0 is solved exactly
        rng = np.random.default_rng(12)
        n = 5
        levels = [(rng.standard_normal((2, n)), rng.standard_normal(2)) for _ in range(3)]
        q = ss.solve(levels, damping=[0.0, 0.5, 0.0])
        J0, e0 = levels[0]
        assert np.linalg.norm(J0 @ q - e0) < 1e-10
        assert_close(q, R.hierarchy(levels, n, damping=[0.0, 0.5, 0.0]))


# ----------------------------------------------------------------------------- diagnostics


class TestDiagnostics:
    def test_constructed_ranks(self, ss):
        rng = np.random.default_rng(21)
        n = 6
        J1 = rng.standard_normal((3, 2)) @ rng.standard_normal((2, n))  # 3 rows, rank 2
        J2 = rng.standard_normal((2, 3)) @ J1  # inside the row space of J1: rank 0
        J3 = rng.standard_normal((3, n))  # generic: rank 3 in the 4-dim null space
        J4 = rng.standard_normal((2, n))  # only 1 direction left
        levels = [(J, rng.standard_normal(J.shape[0])) for J in (J1, J2, J3, J4)]
        solver = ss.HierarchicalSolver(n)
        solver.solve(levels)
        d = solver.diagnostics
        assert [x.rank for x in d] == [2, 0, 3, 1]
        assert [x.nullspace_dim for x in d] == [4, 4, 1, 0]

    def test_residuals_are_final_residuals(self, ss):
        levels, n = problem("conflicting", 6)
        solver = ss.HierarchicalSolver(n, damping=0.01)
        q = solver.solve(levels)
        for i, ((J, e), dg) in enumerate(zip(levels, solver.diagnostics, strict=True)):
            assert dg.residual == pytest.approx(np.linalg.norm(J @ q - e), rel=1e-9, abs=1e-12), i

    def test_fully_shadowed_level_contributes_nothing(self, ss):
        rng = np.random.default_rng(22)
        n = 6
        J1, J2 = rng.standard_normal((2, n)), rng.standard_normal((2, n))
        J3 = rng.standard_normal((3, 4)) @ np.vstack([J1, J2])  # combination of J1, J2 rows
        J4 = rng.standard_normal((1, n))
        e1, e2, e4 = rng.standard_normal(2), rng.standard_normal(2), rng.standard_normal(1)
        e3 = 1e3 * rng.standard_normal(3)  # large, conflicting reference
        with_shadow = [(J1, e1), (J2, e2), (J3, e3), (J4, e4)]
        without = [(J1, e1), (J2, e2), (J4, e4)]
        solver = ss.HierarchicalSolver(n)
        q = solver.solve(with_shadow)
        assert solver.diagnostics[2].rank == 0
        assert solver.diagnostics[2].nullspace_dim == solver.diagnostics[1].nullspace_dim
        assert_close(q, ss.solve(without), 1e-10, what="shadowed level changed q")
        assert np.linalg.norm(q) < 1e2, f"q blew up: {np.linalg.norm(q):.3e}"

    @pytest.mark.parametrize("seed", SEEDS)
    def test_shadowed_random(self, ss, seed):
        levels, n = problem("shadowed", seed)
        without = levels[:2] + levels[3:]
        assert_close(ss.solve(levels), ss.solve(without), 1e-10)
        assert_close(ss.solve(levels, damping=1e-6), ss.solve(without, damping=1e-6), 1e-8)

    def test_rank_threshold_parameter(self, ss):
        J = np.diag([1.0, 1e-6])
        e = np.array([0.0, 5e-6])
        np.testing.assert_allclose(ss.solve([(J, e)]), [0.0, 5.0], atol=1e-9)
        q = ss.solve([(J, e)], rank_threshold=1e-3)
        np.testing.assert_allclose(q, [0.0, 0.0], atol=1e-12)
        solver = ss.HierarchicalSolver(2, rank_threshold=1e-3)
        solver.solve([(J, e)])
        assert solver.diagnostics[0].rank == 1
        assert solver.diagnostics[0].nullspace_dim == 1

    def test_rank_scale_is_the_unprojected_jacobian(self, ss):
        # A large Jacobian whose directions are consumed above except a rounding residue.
        rng = np.random.default_rng(23)
        n = 4
        J1 = rng.standard_normal((2, n))
        J2 = 1e6 * (rng.standard_normal((2, 2)) @ J1)
        solver = ss.HierarchicalSolver(n)
        q = solver.solve([(J1, np.ones(2)), (J2, np.array([1.0, -1.0]))])
        assert solver.diagnostics[1].rank == 0
        assert_close(q, R.hierarchy([(J1, np.ones(2))], n), 1e-10)

    def test_zero_jacobian_level(self, ss):
        J = np.zeros((2, 3))
        solver = ss.HierarchicalSolver(3)
        q = solver.solve([(J, np.array([1.0, 2.0]))])
        np.testing.assert_array_equal(np.asarray(q), np.zeros(3))
        assert solver.diagnostics[0].rank == 0
        assert solver.diagnostics[0].nullspace_dim == 3


# ----------------------------------------------------------------------------- singularity


def _track_through_stretch(solve, damping, T=2.0, dt=0.005, gain=5.0, xmax=2.5):
    """Planar 2-link arm (l1 = l2 = 1) tracking a point along x through the reach limit 2."""
    x0 = 1.5
    q2 = np.arccos((x0**2 - 2.0) / 2.0)
    q = np.array([-q2 / 2.0, q2])
    out = []
    for k in range(int(round(T / dt)) + 1):
        t = k * dt
        x = x0 + (xmax - x0) * np.sin(np.pi * t / T)
        vx = (xmax - x0) * np.pi / T * np.cos(np.pi * t / T)
        J = R.two_link_jacobian(q)
        ref = np.array([vx, 0.0]) + gain * (np.array([x, 0.0]) - R.two_link_fk(q))
        qd = np.asarray(solve([(J, ref)], damping=damping), float)
        out.append(qd)
        q = q + dt * qd
    return np.array(out)


class TestSingularity:
    def test_damping_keeps_velocity_bounded_across_stretch(self, ss):
        damped = _track_through_stretch(ss.solve, 0.05)
        undamped = _track_through_stretch(ss.solve, 0.0)
        max_d = np.abs(damped).max()
        max_u = np.abs(undamped).max()
        step_d = np.abs(np.diff(damped, axis=0)).max()
        step_u = np.abs(np.diff(undamped, axis=0)).max()
        assert max_d < 5.0, f"damped |qdot| reached {max_d:.3g}"
        assert step_d < 0.3, f"damped per-step change {step_d:.3g}"
        assert max_u > 50.0 * max_d, f"undamped max {max_u:.3g} vs damped {max_d:.3g}"
        assert step_u > 50.0 * step_d

    def test_damped_trajectory_matches_reference(self, ss):
        damped = _track_through_stretch(ss.solve, 0.05)
        expected = _track_through_stretch(
            lambda lv, damping: R.hierarchy(lv, 2, damping=damping), 0.05
        )
        np.testing.assert_allclose(damped, expected, atol=1e-7)


# ----------------------------------------------------------------------------- bad input


def _bad_levels(rng, n=5):
    return [(rng.standard_normal((2, n)), rng.standard_normal(2)) for _ in range(4)]


class TestBadInput:
    def _raises(self, ss, func, index, *args, **kwargs):
        with pytest.raises(ss.InvalidInputError) as info:
            func(*args, **kwargs)
        assert isinstance(info.value, ValueError)
        if index is not None:
            msg = str(info.value)
            assert level_pattern(index).search(msg), f"message does not name level {index}: {msg!r}"

    def test_mismatched_rows(self, ss):
        levels = _bad_levels(np.random.default_rng(0))
        levels[2] = (levels[2][0], np.ones(4))
        self._raises(ss, ss.solve, 2, levels)
        self._raises(ss, ss.HierarchicalSolver(5).solve, 2, levels)

    def test_wrong_column_count(self, ss):
        levels = _bad_levels(np.random.default_rng(1))
        levels[3] = (np.ones((2, 4)), np.ones(2))
        self._raises(ss, ss.solve, 3, levels)
        self._raises(ss, ss.HierarchicalSolver(5).solve, 3, levels)

    def test_wrong_column_count_first_level_with_nv(self, ss):
        levels = _bad_levels(np.random.default_rng(2))
        levels[0] = (np.ones((2, 6)), np.ones(2))
        self._raises(ss, ss.HierarchicalSolver(5).solve, 0, levels)

    @pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
    @pytest.mark.parametrize("where", ["J", "ref"])
    def test_non_finite(self, ss, bad, where):
        levels = _bad_levels(np.random.default_rng(3))
        J, e = levels[1][0].copy(), levels[1][1].copy()
        if where == "J":
            J[1, 3] = bad
        else:
            e[0] = bad
        levels[1] = (J, e)
        self._raises(ss, ss.solve, 1, levels)
        self._raises(ss, ss.solve, 1, levels, damping=0.1)

    def test_negative_damping(self, ss):
        levels = _bad_levels(np.random.default_rng(4))
        self._raises(ss, ss.solve, None, levels, damping=-1e-3)
        self._raises(ss, ss.solve, 2, levels, damping=[0.0, 0.1, -0.1, 0.0])
        with pytest.raises(ss.InvalidInputError):
            ss.HierarchicalSolver(5, damping=-1.0)

    def test_non_finite_damping(self, ss):
        levels = _bad_levels(np.random.default_rng(5))
        self._raises(ss, ss.solve, None, levels, damping=np.nan)
        self._raises(ss, ss.solve, 1, levels, damping=[0.0, np.inf, 0.0, 0.0])

    def test_damping_list_wrong_length(self, ss):
        levels = _bad_levels(np.random.default_rng(6))
        self._raises(ss, ss.solve, None, levels, damping=[0.1, 0.1])

    @pytest.mark.parametrize(
        "make",
        [
            lambda n: -np.eye(n),  # negative definite
            lambda n: np.diag([1.0] * (n - 1) + [0.0]),  # singular
            lambda n: np.diag([1.0] * (n - 1) + [-1.0]),  # indefinite
            lambda n: np.eye(n) + np.triu(np.ones((n, n)), 1),  # not symmetric
            lambda n: np.eye(n + 1),  # wrong shape
            lambda n: np.where(np.eye(n) > 0, np.nan, 0.0),  # NaN
        ],
        ids=["negdef", "singular", "indefinite", "nonsym", "shape", "nan"],
    )
    def test_bad_weight(self, ss, make):
        levels = _bad_levels(np.random.default_rng(7))
        W = make(5)
        self._raises(ss, ss.solve, None, levels, weight=W)
        with pytest.raises(ss.InvalidInputError):
            ss.HierarchicalSolver(5, weight=W)

    @pytest.mark.parametrize("damping", ["a", [0.1, "x", 0.0, 0.0], object()])
    def test_non_numeric_damping(self, ss, damping):
        # exceptions.py: every error is a SmoothstackError; bad types are InvalidInputError
        levels = _bad_levels(np.random.default_rng(9))
        with pytest.raises(ss.InvalidInputError):
            ss.solve(levels, damping=damping)

    def test_error_leaves_solver_usable(self, ss):
        levels = _bad_levels(np.random.default_rng(8))
        solver = ss.HierarchicalSolver(5)
        bad = list(levels)
        bad[1] = (levels[1][0], np.ones(3))
        with pytest.raises(ss.InvalidInputError):
            solver.solve(bad)
        assert_close(solver.solve(levels), R.hierarchy(levels, 5))


# ----------------------------------------------------------------------------- array layouts


class TestArrayLayouts:
    """The binding must read any numpy layout / dtype correctly (not only C-contiguous f64)."""

    def _levels(self):
        rng = np.random.default_rng(31)
        return [(rng.standard_normal((2, 6)), rng.standard_normal(2)) for _ in range(3)], rng

    def test_fortran_order(self, ss):
        levels, rng = self._levels()
        W = R.random_spd(rng, 6)
        f = [(np.asfortranarray(J), e) for J, e in levels]
        assert_close(ss.solve(f), R.hierarchy(levels, 6))
        assert_close(ss.solve(f, weight=np.asfortranarray(W)), R.hierarchy(levels, 6, weight=W))

    def test_transposed_and_strided_views(self, ss):
        _, rng = self._levels()
        big = rng.standard_normal((6, 20))
        levels = [(big[:, :2].T, big[0, 2:4]), (big[::2, 3:15:2], big[1, 4:7])]
        assert not levels[0][0].flags.c_contiguous and not levels[1][0].flags.c_contiguous
        dense = [(np.ascontiguousarray(J), np.ascontiguousarray(e)) for J, e in levels]
        assert_close(ss.solve(levels), R.hierarchy(dense, 6))

    def test_other_dtypes_and_lists(self, ss):
        levels, _ = self._levels()
        assert_close(ss.solve([(J.tolist(), e.tolist()) for J, e in levels]), ss.solve(levels))
        f32 = [(J.astype(np.float32), e.astype(np.float32)) for J, e in levels]
        as64 = [(J.astype(np.float64), e.astype(np.float64)) for J, e in f32]
        assert_close(ss.solve(f32), R.hierarchy(as64, 6))
        ints = [(np.array([[1, 0, 0], [0, 1, 0]]), np.array([1, 1]))]
        np.testing.assert_allclose(ss.solve(ints), [1.0, 1.0, 0.0], atol=1e-14)


# ----------------------------------------------------------------------------- hypothesis


@st.composite
def small_problems(draw):
    n = draw(st.integers(2, 8))
    nlev = draw(st.integers(1, 4))
    integer = draw(st.booleans())  # integer entries give exact singularities
    levels = []
    for _ in range(nlev):
        m = draw(st.integers(1, min(4, n + 1)))
        r = draw(st.integers(1, min(m, n)))
        if integer:
            elem = st.integers(-2, 2).map(float)
        else:
            elem = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False, width=64)
        A = np.array(draw(st.lists(elem, min_size=m * r, max_size=m * r))).reshape(m, r)
        B = np.array(draw(st.lists(elem, min_size=r * n, max_size=r * n))).reshape(r, n)
        e = np.array(draw(st.lists(elem, min_size=m, max_size=m)))
        levels.append((A @ B, e))
    damping = draw(st.sampled_from([0.0, 0.0, 1e-3, 0.1]))
    return levels, n, damping


@settings(
    max_examples=80,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)
@given(small_problems())
def test_hypothesis_agreement(ss, data):
    levels, n, damping = data
    assume(all(np.linalg.norm(J) > 1e-6 for J, _ in levels))
    assume(R.well_separated(levels, n))
    q_ref, diags = R.hierarchy_diag(levels, n, damping=damping)
    solver = ss.HierarchicalSolver(n, damping=damping)
    q = solver.solve(levels)
    assert_close(q, q_ref)
    assert [d.rank for d in solver.diagnostics] == [d.rank for d in diags]
    assert [d.nullspace_dim for d in solver.diagnostics] == [d.nullspace_dim for d in diags]


# ----------------------------------------------------------------------------- scale


SCALES = [10.0**e for e in range(-300, 301, 25)]


@pytest.mark.parametrize("s", SCALES, ids=lambda s: f"{s:.0e}")
def test_identity_times_s_keeps_full_rank(ss, s):
    # J = s I, ref = 1: q = 1/s and rank 3 at every scale (it was 0, rank 0, at 1e-300:
    # the squared column norms of the QR underflowed).
    solver = ss.HierarchicalSolver(3)
    q = solver.solve([(s * np.eye(3), np.ones(3))])
    assert solver.diagnostics[0].rank == 3
    assert_close(q * s, np.ones(3), 1e-14, f"s = {s:g}")


@pytest.mark.parametrize("s", SCALES, ids=lambda s: f"{s:.0e}")
@pytest.mark.parametrize("kind", R.KINDS)
def test_scaled_jacobians_against_reference(ss, kind, s):
    """J_i -> s J_i (refs kept), s from 1e-300 to 1e300: the reference on the scaled problem.

    The hierarchy is then q / s with the same ranks (the rank threshold is relative to
    ||J_i||). numpy's SVD rescales internally, so the reference holds at every such scale
    (checked too: its answer times s is its unscaled answer).
    """
    for seed in range(3):
        levels, n = problem(kind, seed)
        scaled = [(s * J, ref) for J, ref in levels]
        q1, diag1 = R.hierarchy_diag(levels, n)
        q_ref, diag = R.hierarchy_diag(scaled, n)
        what = f"{kind} seed {seed} s = {s:g}"
        assert_close(q_ref * s, q1, 1e-9, f"reference, {what}")
        solver = ss.HierarchicalSolver(n)
        q = solver.solve(scaled)
        assert [d.rank for d in solver.diagnostics] == [d.rank for d in diag]
        # Relative to |q| (~ 1/s): compare q s, not q, or tiny q would always pass.
        assert_close(q * s, q_ref * s, 1e-9, what)


@pytest.mark.parametrize("s", [1e-150, 1e-100, 1e-50, 1e50, 1e100, 1e150])
def test_damping_scales_with_the_jacobian(ss, s):
    # delta has the units of J^2: (s J, s ref, s^2 delta) is the same problem as (J, ref, delta).
    levels, n = problem("conflicting", 1)
    q1 = ss.solve(levels, damping=1e-2)
    q = ss.solve([(s * J, s * r) for J, r in levels], damping=1e-2 * s * s)
    assert_close(q, q1, 1e-9)
    assert_close(q1, R.hierarchy(levels, n, damping=1e-2), 1e-9)
