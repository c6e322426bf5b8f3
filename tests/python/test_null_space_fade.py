"""The fading null space (``null_space_fade``, docs/architecture.md): continuity of a damped
level's hand-over to the levels below when its rank changes.

Damped (eq. 8), a level's own step fades as one of its directions vanishes, but the null
space it hands down is the exact one, decided at the rank threshold: a lower level that moves
along a direction the level is about to recover loses that motion in one step. With
``null_space_fade = K`` a damped level hands its weak directions (``sigma^2 < K delta``) down
with the weight ``(1 - sigma^2 / (K delta))^2`` (1 for a null direction, 0 where the level
consumes it), so the null space handed down, and q̇, are continuous in the data.

The references are numpy, written here and in ``reference.py`` from that definition; they
never call smoothstack.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import smoothstack as ss

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference as R  # noqa: E402
from test_bounded_continuity import box_qp  # noqa: E402

RANK_TOL = 1e-10  # the solver's default rank_threshold, relative to ||J_i||_F
FADE = ss.SUGGESTED_NULL_SPACE_FADE


def random_levels(rng, nv: int, count: int, deficient: bool):
    levels = []
    for _ in range(count):
        m = int(rng.integers(1, 5))
        J = rng.standard_normal((m, nv))
        if deficient and m > 1:
            J = np.outer(rng.standard_normal(m), rng.standard_normal(nv))  # rank 1
        levels.append((J, rng.standard_normal(m)))
    return levels


# ----------------------------------------------------------------------------- the law


def test_off_by_default_and_nothing_changes_undamped():
    rng = np.random.default_rng(0)
    from smoothstack.stack import DEFAULTS

    assert DEFAULTS.null_space_fade == 0.0
    for _ in range(20):
        nv = int(rng.integers(3, 8))
        levels = random_levels(rng, nv, 3, deficient=bool(rng.integers(2)))
        damped = ss.solve(levels, damping=0.1)
        np.testing.assert_array_equal(damped, ss.solve(levels, damping=0.1, null_space_fade=0.0))
        undamped = ss.solve(levels, damping=0.0)
        np.testing.assert_array_equal(undamped, ss.solve(levels, null_space_fade=FADE))


@pytest.mark.parametrize("fade", [0.5, 1.0, 4.0])
def test_the_solver_is_the_faded_reference(fade):
    """Seeded random hierarchies (rank-deficient and conflicting levels, per-level dampings,
    a weighted norm) against reference.hierarchy(fade=K); and the fading matters on them."""
    rng = np.random.default_rng(int(10 * fade))
    differs = 0
    for trial in range(60):
        nv = int(rng.integers(3, 10))
        levels = random_levels(rng, nv, int(rng.integers(2, 5)), deficient=trial % 3 == 0)
        dampings = list(rng.choice([0.0, 1e-2, 1e-1, 0.5], size=len(levels)))
        weight = None
        if trial % 4 == 0:
            A = rng.standard_normal((nv, nv))
            weight = A @ A.T + nv * np.eye(nv)
        x = ss.solve(levels, damping=dampings, weight=weight, null_space_fade=fade)
        expected = R.hierarchy(levels, nv, damping=dampings, weight=weight, fade=fade)
        np.testing.assert_allclose(x, expected, atol=1e-9 * max(1.0, np.abs(expected).max()))
        plain = R.hierarchy(levels, nv, damping=dampings, weight=weight)
        differs += np.abs(expected - plain).max() > 1e-6
    assert differs >= 3, differs  # and the fading matters on some of them


def singular_path(rng, nv: int, damping: float):
    """Two levels along t in [-0.5, 0.5]: level 0 (2 rows) whose smaller singular value is
    3 sqrt(delta) t (rank 1 at t = 0, through the weak band sigma^2 < K delta on both sides),
    level 1 (1 row) that wants the direction level 0 loses; J, ref and the singular
    directions rotate smoothly with t."""
    U0, _ = np.linalg.qr(rng.standard_normal((2, 2)))
    V0, _ = np.linalg.qr(rng.standard_normal((nv, nv)))
    S = rng.standard_normal((nv, nv))
    S = 0.3 * (S - S.T)  # V(t): a smooth rotation of V0 (Cayley transform of t S)
    c1, c1d = rng.standard_normal(nv), rng.standard_normal(nv)
    r0, r1 = rng.standard_normal(2), rng.uniform(1.0, 2.0)
    s0 = rng.uniform(1.0, 2.0)

    def at(t: float):
        eye = np.eye(nv)
        V = np.linalg.solve(eye - 0.5 * t * S, (eye + 0.5 * t * S) @ V0)
        J0 = U0 @ np.diag([s0, 3.0 * np.sqrt(damping) * t]) @ V[:, :2].T
        J1 = (2.0 * V[:, 1] + 0.3 * (c1 + t * c1d))[None, :]
        return [(J0, r0 + 0.2 * t), (J1, np.array([r1]))]

    return at


def rank_change_steps(
    damping: float, fade: float, bounded: bool, through_zero: bool = False
) -> list[list[float]]:
    """Per seeded random path: the largest per-step change of q̇ at 400, 800, 1600 steps
    (with ``through_zero``, one sample is the rank-deficient instant t = 0 itself)."""
    rng = np.random.default_rng(int(1e5 * damping) + 7)
    out = []
    for _ in range(2):
        nv = int(rng.integers(3, 6))
        at = singular_path(rng, nv, damping)
        free = [ss.solve(at(t), damping=damping) for t in np.linspace(-0.5, 0.5, 21)]
        box = 0.7 * np.abs(np.array(free)).max(axis=0) + 1e-3  # binds along the path
        changes = []
        for n in (400, 800, 1600):
            ts = np.linspace(-0.5, 0.5, n + 1) + (0.0 if through_zero else 0.37 / n)
            solver = ss.HierarchicalSolver(nv, damping=damping, null_space_fade=fade)
            if bounded:
                xs = [solver.solve(at(t), lower=-box, upper=box).copy() for t in ts]
            else:
                xs = [solver.solve(at(t)).copy() for t in ts]
            changes.append(float(np.abs(np.diff(xs, axis=0)).max()))
        out.append(changes)
    return out


@pytest.mark.parametrize("damping", [1e-4, 1e-3, 1e-2, 1e-1])
def test_a_rank_change_of_a_damped_level_is_continuous(damping):
    """The largest per-step change halves with the step through the rank change, whether or
    not a sample falls on the rank-deficient instant; with the exact null space, q̇ jumps at
    that instant (the lower level's motion along the recovered direction appears at once)."""
    for through_zero in (False, True):
        for changes in rank_change_steps(damping, FADE, bounded=False, through_zero=through_zero):
            assert changes[1] < 0.6 * changes[0] and changes[2] < 0.6 * changes[1], changes
    rng = np.random.default_rng(3)
    for _ in range(3):
        at = singular_path(rng, 4, damping)
        exact = ss.HierarchicalSolver(4, damping=damping)
        faded = ss.HierarchicalSolver(4, damping=damping, null_space_fade=FADE)
        jump_exact = np.abs(exact.solve(at(0.0)) - exact.solve(at(1e-8))).max()
        jump_faded = np.abs(faded.solve(at(0.0)) - faded.solve(at(1e-8))).max()
        assert jump_exact > 1e-2 and jump_faded < 1e-5, (jump_exact, jump_faded)


@pytest.mark.parametrize("damping", [1e-3, 1e-1])
def test_a_rank_change_under_a_box_is_continuous(damping):
    """The same paths under a box that binds along them: the minimum-norm level runs in every
    faded pass (not only once a bound is held), so a bound's activation does not switch on
    its step along the weak directions; the largest per-step change halves with the step."""
    for changes in rank_change_steps(damping, FADE, bounded=True):
        assert changes[1] < 0.6 * changes[0] and changes[2] < 0.6 * changes[1], changes


def test_strict_priority_holds_along_the_levels_strong_directions():
    """A damped level whose singular values all have sigma^2 >= K delta hands nothing down:
    the levels below leave its J x unchanged to round-off. With a weak direction they may
    move it, by at most sqrt(K delta) per unit of their motion along that direction."""
    rng = np.random.default_rng(11)
    damping = 1e-2
    for _ in range(20):
        nv = 4
        U, _ = np.linalg.qr(rng.standard_normal((2, 2)))
        V, _ = np.linalg.qr(rng.standard_normal((nv, nv)))
        for s_min, weak in (
            (1.01 * np.sqrt(FADE * damping), False),
            (0.3 * np.sqrt(damping), True),
        ):
            J0 = U @ np.diag([1.5, s_min]) @ V[:, :2].T
            e0 = rng.standard_normal(2)
            alone = ss.solve([(J0, e0)], damping=damping, null_space_fade=FADE)
            for _ in range(2):
                J1, e1 = rng.standard_normal((2, nv)), 3.0 * rng.standard_normal(2)
                x = ss.solve([(J0, e0), (J1, e1)], damping=damping, null_space_fade=FADE)
                moved = np.linalg.norm(J0 @ (x - alone))
                # along the strong direction, never
                assert abs(U[:, 0] @ (J0 @ (x - alone))) <= 1e-12 * (1.0 + np.linalg.norm(x))
                if not weak:
                    assert moved <= 1e-12 * (1.0 + np.linalg.norm(x)), moved
                else:
                    along = abs(V[:, 1] @ (x - alone))
                    assert moved <= np.sqrt(FADE * damping) * along + 1e-12, (moved, along)


# ----------------------------------------------------------------------------- under a box


def faded_basis(J: np.ndarray, Z: np.ndarray, damping: float, fade: float) -> np.ndarray:
    """The basis a level hands down: from the SVD of J Z, the null directions with weight 1,
    the kept ones with sigma^2 < K delta with (1 - sigma^2 / (K delta))^2, the rest consumed."""
    r = Z.shape[1]
    if r == 0:
        return Z
    _, s, Vt = np.linalg.svd(J @ Z)
    k = int(np.count_nonzero(s > RANK_TOL * np.linalg.norm(J)))
    w = np.ones(r)
    w[:k] = np.clip(1.0 - s[:k] ** 2 / (fade * damping), 0.0, None) ** 2 if damping > 0 else 0.0
    return (Z @ Vt.T)[:, w > 0.0] * w[w > 0.0]


def faded_bounded_reference(levels, nv, damping, fade, lower, upper):
    """Each level: min 1/2 ||J x - ref||^2 + delta/2 ||u||^2 over x = x_above + Z u in the box,
    Z the faded basis the levels above hand down (enumeration of the active set, box_qp); then
    the minimum-norm level min 1/2 ||u||^2 + x^T Z u in the box."""
    x = np.zeros(nv)
    Z = np.eye(nv)
    for J, ref in levels:
        H = Z.T @ J.T @ J @ Z + damping * np.eye(Z.shape[1])
        g = Z.T @ J.T @ (J @ x - ref)
        x = box_qp(H, g, x, Z, lower, upper)
        Z = faded_basis(J, Z, damping, fade)
    # The minimum-norm level: wherever a bound was held, and in every faded pass (on a faded
    # basis the steps need not be orthogonal to Z); elsewhere a no-op (x orthogonal to Z).
    return box_qp(np.eye(Z.shape[1]), Z.T @ x, x, Z, lower, upper) if Z.shape[1] else x


@pytest.mark.parametrize("seed", range(4))
def test_the_bounded_solve_is_the_faded_reference(seed):
    """Random problems in 2-4 variables, 1-3 levels of 1-3 rows (some with a near-parallel
    pair of rows: a weak direction), dampings 1e-2 to 1, under boxes that bind: the
    warm-started solver against the enumeration."""
    rng = np.random.default_rng(100 + seed)
    saturated = differs = 0
    for _ in range(40):
        nv = int(rng.integers(2, 5))
        levels = []
        for _ in range(int(rng.integers(1, 4))):
            m = int(rng.integers(1, 4))
            J = rng.standard_normal((m, nv))
            if m > 1 and rng.integers(2):
                J[1] = J[0] + rng.uniform(0.0, 0.3) * rng.standard_normal(nv)
            levels.append((J, 2.0 * rng.standard_normal(m)))
        damping = float(rng.choice([1e-2, 1e-1, 1.0]))
        free = ss.solve(levels, damping=damping, null_space_fade=FADE)
        half = rng.uniform(0.2, 1.2) * np.abs(free) + 1e-2
        solver = ss.HierarchicalSolver(nv, damping=damping, null_space_fade=FADE)
        x = solver.solve(levels, lower=-half, upper=half)
        expected = faded_bounded_reference(levels, nv, damping, FADE, -half, half)
        np.testing.assert_allclose(x, expected, atol=1e-8)
        saturated += bool(solver.saturation)
        exact = ss.solve(levels, damping=damping, lower=-half, upper=half)
        differs += np.abs(x - exact).max() > 1e-6
    assert saturated >= 15  # the boxes bind
    assert differs >= 5  # and the fading matters


# ----------------------------------------------------------------------------- the stack


def test_the_stack_blends_faded_laws():
    """Through the stack's evaluator (shared prefixes, forks, eq. 18/19 weights): q̇ is
    sum_l w_l * faded_reference(law_l) at every step of a schedule with swaps, an insertion
    and a removal under way."""
    rng = np.random.default_rng(4)
    nv = 6
    damping = 1e-1
    tasks = {}
    for i in range(4):
        U, _ = np.linalg.qr(rng.standard_normal((2, 2)))
        V, _ = np.linalg.qr(rng.standard_normal((nv, nv)))
        J = U @ np.diag([1.0, rng.uniform(0.0, 0.3)]) @ V[:, :2].T  # a weak direction
        tasks[f"t{i}"] = (J, rng.standard_normal(2))
    stack = ss.Stack(
        nv, damping=damping, null_space_fade=FADE, duration=0.05, skip_compatible=False
    )
    for name in ("t0", "t1", "t2"):
        stack.push(ss.LinearTask(name, *tasks[name]), 0.0)
    stack.step(0.01)
    stack.swap("t0", "t1")
    stack.push(ss.LinearTask("t3", *tasks["t3"]))
    differs = 0
    for k in range(20):
        if k == 8:
            stack.remove("t2")
        q = stack.step(0.01)
        expected = 0.0
        plain = 0.0
        for law in stack.blend():
            levels = []
            for level in law.levels:
                J = np.vstack(
                    [s * tasks[n][0] for n, s in zip(level.tasks, level.scales, strict=True)]
                )
                r = np.concatenate(
                    [s * tasks[n][1] for n, s in zip(level.tasks, level.scales, strict=True)]
                )
                levels.append((J, r))
            dampings = [level.damping for level in law.levels]
            expected = expected + law.weight * R.hierarchy(levels, nv, damping=dampings, fade=FADE)
            plain = plain + law.weight * R.hierarchy(levels, nv, damping=dampings)
        np.testing.assert_allclose(q, expected, atol=1e-9)
        differs += np.abs(expected - plain).max() > 1e-6
    assert differs > 10
    assert stack.order == ["t1", "t0", "t3"]


# ----------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf")])
def test_bad_fades_are_refused(bad):
    J = np.eye(3)[:2]
    with pytest.raises(ss.InvalidInputError, match="null_space_fade"):
        ss.solve([(J, [1.0, 1.0])], damping=0.1, null_space_fade=bad)
    with pytest.raises(ss.InvalidInputError, match="null_space_fade"):
        ss.HierarchicalSolver(3, null_space_fade=bad)
    with pytest.raises(ss.InvalidInputError, match="null_space_fade"):
        ss.Stack(3, null_space_fade=bad)


def test_inequality_rows_are_refused_with_a_fade_not_ignored():
    C = np.eye(3)[:1]
    level = {"J": np.eye(3)[:1], "ref": [1.0], "C": C, "lower": [0.0], "upper": [0.5]}
    with pytest.raises(ss.InvalidInputError, match="null_space_fade"):
        ss.solve([level], damping=0.1, null_space_fade=FADE)
    stack = ss.Stack(3, null_space_fade=FADE)
    stack.push(ss.LinearTask("eq", np.eye(3)[:1], [1.0]), 0.0)
    with pytest.raises(ss.InvalidInputError, match="null_space_fade"):
        stack.push(ss.LinearTask("bound", None, None, C=C, lower=[0.0], upper=[0.5]), 0.0)
    assert stack.order == ["eq"]  # nothing changed
    np.testing.assert_allclose(
        stack.step(0.01), ss.solve([(np.eye(3)[:1], [1.0])], damping=stack.damping)
    )


def test_the_scenario_files_take_the_setting(tmp_path):
    from scenario_files import LINEAR, write

    from smoothstack.exceptions import ScenarioError
    from smoothstack.scenario import STACK_DEFAULTS, load_scenario

    assert STACK_DEFAULTS["null_space_fade"] == 0.0
    text = LINEAR + "stack: {damping: 0.1, null_space_fade: 1.0}\n"
    scenario = load_scenario(write(tmp_path, text))
    stack = scenario.build()[1]
    assert scenario.stack["null_space_fade"] == 1.0
    assert scenario.build(null_space_fade=2.0)[1] is not stack
    with pytest.raises(ScenarioError, match=r"stack\.null_space_fade: .*>= 0"):
        scenario.build(null_space_fade=-1.0)


def test_the_shipped_ur5_scenario_shows_the_jump_and_its_fading():
    """scenarios/ur5_elbow_release.yaml through the runner: with the exact null space the
    elbow's release jumps by the same amount at 1 and 2 kHz; with the fade the largest
    per-step change halves with the period."""
    from scenario_files import SCENARIOS

    from smoothstack.scenario import load_scenario, run_scenario

    scenario = load_scenario(SCENARIOS / "ur5_elbow_release.yaml")

    def largest(fade: float, rate: float) -> float:
        run = run_scenario(scenario, rate=rate, duration=0.6, null_space_fade=fade)
        return float(np.abs(np.diff(np.asarray(run.qdot), axis=0)).max())

    exact = [largest(0.0, rate) for rate in (1000.0, 2000.0)]
    faded = [largest(FADE, rate) for rate in (1000.0, 2000.0)]
    assert exact[1] > 0.8 * exact[0] and exact[1] > 0.5, exact
    assert faded[1] < 0.6 * faded[0] and faded[1] < 0.2 * exact[1], faded
