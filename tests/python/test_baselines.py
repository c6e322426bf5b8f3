"""Tests of the baselines: the weighted problem (eq. 12) and the activation law (eq. 15 / 16)."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference as R  # noqa: E402

SEEDS = range(6)


@pytest.fixture(scope="module")
def ss():
    """The package under test (fails, not skips, if the extension is missing)."""
    import smoothstack

    smoothstack.solve_weighted  # noqa: B018
    smoothstack.solve_activation  # noqa: B018
    return smoothstack


assert_close = R.assert_close


def random_levels(seed, n, sizes):
    rng = np.random.default_rng(seed)
    return [(rng.standard_normal((m, n)), rng.standard_normal(m)) for m in sizes]


def residuals(levels, q):
    return [float(np.linalg.norm(J @ q - e)) for J, e in levels]


# ----------------------------------------------------------------------------- eq. 12


class TestWeighted:
    def test_section3_closed_form(self, ss):
        # min (x-1)^2 + (y-1)^2 + eps [(x-2)^2 + (z-2)^2] + eps^2 (x^2 + y^2 + z^2)
        e1, e2 = R.section3_example()
        for eps in (0.5, 0.1, 1e-3):
            expected = [
                (1 + 2 * eps) / (1 + eps + eps**2),
                1 / (1 + eps**2),
                2 / (1 + eps),
            ]
            np.testing.assert_allclose(ss.solve_weighted([e1, e2], eps), expected, atol=1e-10)
            np.testing.assert_allclose(R.weighted_eq12([e1, e2], eps, 3), expected, atol=1e-12)

    def test_first_level_has_weight_one(self, ss):
        # one level: min |J q - e|^2 + eps |q|^2 = damped inverse with delta = eps
        rng = np.random.default_rng(0)
        J, e = rng.standard_normal((3, 5)), rng.standard_normal(3)
        eps = 0.2
        expected = J.T @ np.linalg.solve(J @ J.T + eps * np.eye(3), e)
        assert_close(ss.solve_weighted([(J, e)], eps), expected, 1e-10)

    @pytest.mark.parametrize("kind", R.KINDS)
    @pytest.mark.parametrize("seed", SEEDS)
    @pytest.mark.parametrize("eps", [0.5, 0.1])
    def test_agrees_with_reference(self, ss, kind, seed, eps):
        levels, n = R.random_problem(np.random.default_rng(100 * seed + 7), kind)
        levels = levels[:3]
        assert_close(ss.solve_weighted(levels, eps), R.weighted_eq12(levels, eps, n), 1e-8)

    @pytest.mark.parametrize("seed", SEEDS)
    def test_two_levels_tend_to_strict_hierarchy(self, ss, seed):
        levels = random_levels(200 + seed, 4, (2, 3))  # 5 rows on 4 DOF: conflicting
        strict = R.hierarchy(levels, 4)
        eps_list = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6]
        errs = [np.linalg.norm(ss.solve_weighted(levels, eps) - strict) for eps in eps_list]
        for a, b, eps in zip(errs, errs[1:], eps_list[1:], strict=False):
            assert b < 0.5 * a, f"error did not decrease at eps={eps:g}: {errs}"
        assert errs[-1] < 1e-4 * max(1.0, np.linalg.norm(strict)), errs

    @pytest.mark.parametrize("seed", SEEDS)
    def test_three_levels_tend_to_strict_hierarchy(self, ss, seed):
        levels = random_levels(300 + seed, 6, (2, 2, 3))  # 7 rows on 6 DOF
        strict = R.hierarchy(levels, 6)
        eps_list = [1e-1, 1e-2, 1e-3, 1e-4]
        errs = [np.linalg.norm(ss.solve_weighted(levels, eps) - strict) for eps in eps_list]
        for a, b, eps in zip(errs, errs[1:], eps_list[1:], strict=False):
            assert b < 0.5 * a, f"error did not decrease at eps={eps:g}: {errs}"

    @pytest.mark.parametrize("seed", SEEDS)
    def test_many_levels_tiny_eps_loses_lowest_levels(self, ss, seed):
        # 6 compatible levels of 2 rows on 12 DOF: the strict hierarchy solves all exactly,
        # eq. 12 with eps = 1e-8 weighs the last level 1e-40 (and |q|^2 1e-48) against 1 for
        # the first: in double precision the lowest level is no longer taken into account.
        n = 12
        levels = random_levels(400 + seed, n, (2,) * 6)
        strict_res = residuals(levels, ss.solve(levels))
        assert max(strict_res) < 1e-9, strict_res
        weighted_res = residuals(levels, ss.solve_weighted(levels, 1e-8))
        assert weighted_res[0] < 1e-6, weighted_res  # the first level is still fine
        assert weighted_res[-1] > 1e-3, f"lowest level unexpectedly solved: {weighted_res}"
        assert weighted_res[-1] > 1e6 * max(strict_res[-1], 1e-12)

    def test_bad_input(self, ss):
        levels = random_levels(0, 4, (2, 2))
        with pytest.raises(ss.InvalidInputError):
            ss.solve_weighted(levels, -0.1)
        with pytest.raises(ss.InvalidInputError):
            ss.solve_weighted(levels, np.nan)
        bad = list(levels)
        bad[1] = (levels[1][0], np.ones(3))
        with pytest.raises(ss.InvalidInputError, match=re.compile(r"level\w*\W{0,4}1(?!\d)", re.I)):
            ss.solve_weighted(bad, 0.1)
        bad[1] = (np.full((2, 4), np.inf), np.ones(2))
        with pytest.raises(ss.InvalidInputError, match=re.compile(r"level\w*\W{0,4}1(?!\d)", re.I)):
            ss.solve_weighted(bad, 0.1)


# ----------------------------------------------------------------------------- eq. 15 / 16


class TestActivation:
    @pytest.mark.parametrize("seed", SEEDS)
    def test_full_activation_is_stacked_least_squares(self, ss, seed):
        levels = random_levels(500 + seed, 5, (2, 3, 2))  # 7 rows on 5 DOF
        J = np.vstack([J for J, _ in levels])
        e = np.concatenate([e for _, e in levels])
        expected = np.linalg.lstsq(J, e, rcond=None)[0]
        assert_close(ss.solve_activation(levels, [1.0, 1.0, 1.0]), expected, 1e-10)

    def test_full_activation_underdetermined_is_minimum_norm(self, ss):
        levels = random_levels(510, 8, (2, 3))
        J = np.vstack([J for J, _ in levels])
        e = np.concatenate([e for _, e in levels])
        assert_close(ss.solve_activation(levels, [1.0, 1.0]), np.linalg.pinv(J) @ e, 1e-10)

    @pytest.mark.parametrize("kind", R.KINDS)
    @pytest.mark.parametrize("seed", SEEDS)
    def test_agrees_with_reference(self, ss, kind, seed):
        rng = np.random.default_rng(600 + seed)
        levels, n = R.random_problem(rng, kind)
        act = rng.uniform(0.1, 1.0, len(levels))
        assert_close(ss.solve_activation(levels, act), R.activation_eq15(levels, act, n), 1e-9)
        for d in (1e-3, 0.1):
            q = ss.solve_activation(levels, act, damping=d)
            assert_close(q, R.activation_eq15(levels, act, n, damping=d), 1e-9, what=f"d={d}")

    def test_continuity_in_alpha_on_compatible_problem(self, ss):
        # [J1; J2] has full row rank: every alpha in ]0, 1] solves both tasks exactly
        levels = random_levels(700, 7, (2, 3))
        J = np.vstack([J for J, _ in levels])
        expected = np.linalg.pinv(J) @ np.concatenate([e for _, e in levels])
        alphas = np.linspace(1e-3, 1.0, 60)
        qs = np.array([ss.solve_activation(levels, [1.0 - a / 2, a]) for a in alphas])
        for q in qs:
            assert_close(q, expected, 1e-8)
        assert np.abs(np.diff(qs, axis=0)).max() < 1e-8

    def test_swap_weights_continuous_inside_interval(self, ss):
        # Section III with H = diag((1-a) I, a I): continuous for a in ]0, 1[, limits are the
        # two strict hierarchies (Section IV-A.1)
        e1, e2 = R.section3_example()
        alphas = np.linspace(0.01, 0.99, 99)
        qs = np.array([ss.solve_activation([e1, e2], [1 - a, a]) for a in alphas])
        assert np.abs(np.diff(qs, axis=0)).max() < 0.05
        near0 = ss.solve_activation([e1, e2], [1 - 1e-6, 1e-6])
        near1 = ss.solve_activation([e1, e2], [1e-6, 1 - 1e-6])
        np.testing.assert_allclose(near0, [1, 1, 2], atol=1e-6)
        np.testing.assert_allclose(near1, [2, 1, 2], atol=1e-6)
        for a, q in zip(alphas, qs, strict=True):
            x = ((1 - a) ** 2 + 2 * a**2) / ((1 - a) ** 2 + a**2)
            np.testing.assert_allclose(q, [x, 1, 2], atol=1e-9)

    def test_undamped_jumps_at_alpha_zero(self, ss):
        # algorithmic singularity: rank([J1; J2]) = 3 < rank J1 + rank J2 = 4
        e1, e2 = R.section3_example()
        J12 = np.vstack([e1[0], e2[0]])
        assert np.linalg.matrix_rank(J12) < np.linalg.matrix_rank(e1[0]) + np.linalg.matrix_rank(
            e2[0]
        )
        at0 = np.asarray(ss.solve_activation([e1, e2], [1.0, 0.0]))
        np.testing.assert_allclose(at0, [1, 1, 0], atol=1e-12)
        for a in (1e-2, 1e-4, 1e-6):
            q = np.asarray(ss.solve_activation([e1, e2], [1.0, a]))
            assert np.linalg.norm(q - at0) > 1.9, f"no jump at alpha={a:g}: {q}"
            np.testing.assert_allclose(q, [1, 1, 2], atol=2 * a**2 + 1e-9)

    def test_damped_small_alpha_shadows_task(self, ss):
        # eq. 16 with alpha << delta: behaves as if task 2 were absent (Section IV-A.2)
        e1, e2 = R.section3_example()
        delta = 1e-2
        only1 = R.hierarchy([e1], 3, damping=delta)
        q = np.asarray(ss.solve_activation([e1, e2], [1.0, 1e-5], damping=delta))
        np.testing.assert_allclose(q, only1, atol=1e-5)
        assert abs(q[2]) < 1e-2, "task 2 (z = 2) should be shadowed"
        # ... whereas alpha >> delta does realize task 2 (nearly)
        q_big = np.asarray(ss.solve_activation([e1, e2], [1.0, 1.0], damping=delta))
        assert q_big[2] > 1.9
        # the damped law is continuous at alpha -> 0
        at0 = np.asarray(ss.solve_activation([e1, e2], [1.0, 0.0], damping=delta))
        assert np.linalg.norm(q - at0) < 1e-6

    def test_damped_matches_formula(self, ss):
        rng = np.random.default_rng(800)
        levels = random_levels(801, 6, (3, 4))
        act = rng.uniform(0.0, 1.0, 2)
        d = 0.05
        HJ = np.vstack([a * J for a, (J, _) in zip(act, levels, strict=True)])
        He = np.concatenate([a * e for a, (_, e) in zip(act, levels, strict=True)])
        expected = HJ.T @ np.linalg.solve(HJ @ HJ.T + d * np.eye(7), He)
        assert_close(ss.solve_activation(levels, act, damping=d), expected, 1e-10)

    def test_bad_input(self, ss):
        levels = random_levels(0, 4, (2, 2))
        with pytest.raises(ss.InvalidInputError):
            ss.solve_activation(levels, [1.0])  # one activation per level
        with pytest.raises(ss.InvalidInputError):
            ss.solve_activation(levels, [1.0, 1.0], damping=-1.0)
        with pytest.raises(ss.InvalidInputError):
            ss.solve_activation(levels, [1.0, np.nan])
        bad = list(levels)
        bad[1] = (levels[1][0], np.array([np.nan, 0.0]))
        with pytest.raises(ss.InvalidInputError, match=re.compile(r"level\w*\W{0,4}1(?!\d)", re.I)):
            ss.solve_activation(bad, [1.0, 1.0])
