"""Continuity of the damped bounded hierarchy when a bound activates or releases (issue 21).

The bounded solve (docs/architecture.md, "Joint limits") is, per level,

    x_i = argmin 1/2 ||J_i x - ref_i||^2 + 1/2 delta ||x - x_{i-1}||^2
          s.t. J_k x = J_k x_k (every level k above), lower <= x <= upper,

then the minimum norm over the set the levels leave. The reference below writes that
definition again in numpy (an exact enumeration of each level's active set, nv <= 4) and
never calls smoothstack. What the tests establish:

* the code is that optimum along smooth random paths of J(t), ref(t) and bounds(t), on both
  sides of every jump found (so the jumps are not the active set's: warm start, tabu,
  tolerances, fast path);
* with one task level, the law is Lipschitz when a bound activates or releases: the largest
  per-step change halves with the step. Its constant grows like 1/delta, so at small
  damping the halving only shows once the step is fine enough;
* below a damped level that holds a bound, the law is NOT continuous: the lower levels keep
  J_k x only, and the set they may move in flips from one side of the held bound to the
  other when the level's null space crosses the bound's face (a 2-variable case below);
* on a robot, a joint limit that is a singular configuration of a level above (the UR5's
  elbow at +-pi) holds the arm where that level's rank is decided on round-off: a lower
  level's null-space motion vanishes when the joint leaves the limit (the issue's case, a
  jump of 0.86 rad/s at any rate). A margin on the limits moves the rest point off the
  singularity and the law halves with the period again; so does the opt-in fading null
  space (``null_space_fade``), without a margin.

The two discontinuities are strict xfails: they document what the semantics do today, and
turn into failures (XPASS) once a change of the semantics removes them.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import smoothstack

RANK_TOL = 1e-10  # the solver's default rank_threshold, relative to ||A||_F


# ----------------------------------------------------------------------------- reference


def null_basis(A: np.ndarray, nv: int) -> np.ndarray:
    """An orthonormal basis of null(A) (thresholded SVD); the identity for no rows."""
    if A.shape[0] == 0:
        return np.eye(nv)
    _, s, Vt = np.linalg.svd(A)
    k = int(np.count_nonzero(s > RANK_TOL * np.linalg.norm(A)))
    return Vt[k:].T


def box_qp(H, g, x0, Z, lower, upper):
    """argmin 1/2 u^T H u + g^T u over x = x0 + Z u inside [lower, upper], H positive
    definite: by enumeration of every variable's state (free, at lower, at upper). The
    optimum is one of the candidates (its active set's equality-constrained minimiser is
    itself), every feasible candidate costs at least as much, so the cheapest feasible one
    is the optimum (unique: strictly convex)."""
    nv, r = Z.shape
    if r == 0:
        return x0.copy()
    scale_lo = 1e-9 * (1.0 + np.abs(np.where(np.isfinite(lower), lower, 0.0)))
    scale_up = 1e-9 * (1.0 + np.abs(np.where(np.isfinite(upper), upper, 0.0)))
    best, best_f = None, np.inf
    for state in itertools.product((0, 1, 2), repeat=nv):
        held = [j for j in range(nv) if state[j]]
        if any(not np.isfinite(lower[j] if state[j] == 1 else upper[j]) for j in held):
            continue
        E = Z[held]
        e = np.array([lower[j] if state[j] == 1 else upper[j] for j in held]) - x0[held]
        if held:
            U, s, Vt = np.linalg.svd(E)
            k = int(np.count_nonzero(s > 1e-12 * max(1.0, s.max())))
            u0 = Vt[:k].T @ ((U[:, :k].T @ e) / s[:k])
            if np.linalg.norm(E @ u0 - e) > 1e-9 * (1.0 + np.linalg.norm(e)):
                continue  # these bounds cannot all hold in the affine set
            N = Vt[k:].T
        else:
            u0, N = np.zeros(r), np.eye(r)
        u = u0
        if N.shape[1]:
            u = u0 + N @ np.linalg.solve(N.T @ H @ N, -N.T @ (g + H @ u0))
        x = x0 + Z @ u
        if np.any(x < lower - scale_lo) or np.any(x > upper + scale_up):
            continue
        f = 0.5 * u @ H @ u + g @ u
        if f < best_f:
            best, best_f = x, f
    assert best is not None, "x0 is feasible: the all-free or its own state is a candidate"
    return best


def damped_reference(levels, nv, damping, lower, upper):
    """The damped bounded hierarchy of the module docstring, then the minimum norm."""
    x = np.zeros(nv)
    above = np.zeros((0, nv))
    for J, ref in levels:
        Z = null_basis(above, nv)
        H = Z.T @ J.T @ J @ Z + damping * np.eye(Z.shape[1])
        g = Z.T @ J.T @ (J @ x - ref)
        x = box_qp(H, g, x, Z, lower, upper)
        above = np.vstack([above, J])
    Z = null_basis(above, nv)
    return box_qp(np.eye(Z.shape[1]), Z.T @ x, x, Z, lower, upper)


# ----------------------------------------------------------------------------- paths


def random_path(rng, nv: int, nlev: int):
    """levels(t), lower(t), upper(t): smooth in t, a box that cuts the levels' optimum and
    moves across it, so that bounds activate and release along the path."""
    levels = []
    for _ in range(nlev):
        m = int(rng.integers(1, nv))
        levels.append(
            (
                rng.standard_normal((m, nv)),
                rng.standard_normal((m, nv)),
                2.0 * rng.standard_normal(m),
                2.0 * rng.standard_normal(m),
                rng.uniform(1.0, 3.0, m),
            )
        )
    centre, half = rng.uniform(-0.3, 0.3, nv), rng.uniform(0.2, 1.0, nv)
    amp, freq = rng.uniform(0.2, 0.6, nv), rng.uniform(1.0, 3.0, nv)

    def at(t: float):
        lv = [(J0 + 0.5 * np.sin(t) * J1, r0 + r1 * np.sin(w * t)) for J0, J1, r0, r1, w in levels]
        c = centre + amp * np.sin(freq * t)
        return lv, c - half, c + half

    return at


def solve_path(at, t0: float, t1: float, n: int, damping: float):
    """The warm-started solver along the path (n steps): qdot and the held set per sample."""
    nv = at(t0)[0][0][0].shape[1]
    solver = smoothstack.HierarchicalSolver(nv, damping=damping)
    xs, held = [], []
    for k in range(n + 1):
        lv, lo, up = at(t0 + (t1 - t0) * k / n)
        xs.append(solver.solve(lv, lower=lo, upper=up).copy())
        held.append(tuple((s.joint, str(s.side), s.level) for s in solver.saturation))
        assert solver.converged
    return np.array(xs), held


def largest_change_at_set_changes(xs, held) -> float:
    steps = np.abs(np.diff(xs, axis=0)).max(axis=1)
    changed = [k for k in range(1, len(held)) if held[k] != held[k - 1]]
    return max((float(steps[k - 1]) for k in changed), default=0.0)


# ----------------------------------------------------------------------------- the reference


def test_reference_is_the_box_qp_optimum():
    """box_qp against feasible random perturbations (never cheaper) and, with loose bounds,
    against the unconstrained minimiser."""
    rng = np.random.default_rng(3)
    for _ in range(40):
        nv = int(rng.integers(2, 5))
        A = rng.standard_normal((nv, nv))
        H, g = A @ A.T + 0.1 * np.eye(nv), rng.standard_normal(nv)
        lo, up = -rng.uniform(0.1, 1.0, nv), rng.uniform(0.1, 1.0, nv)
        x = box_qp(H, g, np.zeros(nv), np.eye(nv), lo, up)
        f = 0.5 * x @ H @ x + g @ x
        for _ in range(200):
            y = np.clip(x + 0.3 * rng.standard_normal(nv) * rng.random(), lo, up)
            assert 0.5 * y @ H @ y + g @ y >= f - 1e-12
        free = box_qp(H, g, np.zeros(nv), np.eye(nv), -1e6 * np.ones(nv), 1e6 * np.ones(nv))
        np.testing.assert_allclose(free, np.linalg.solve(H, -g), atol=1e-9)


def test_reference_without_a_binding_box_is_the_damped_cascade():
    """A box that binds nothing: the damped cascade of eq. 8 (smoothstack, unbounded)."""
    rng = np.random.default_rng(4)
    for _ in range(20):
        nv = int(rng.integers(2, 5))
        levels = [(rng.standard_normal((int(rng.integers(1, nv + 1)), nv)), None) for _ in range(2)]
        levels = [(J, rng.standard_normal(J.shape[0])) for J, _ in levels]
        damping = float(10 ** rng.uniform(-3, -1))
        wide = np.full(nv, 1e3)
        x = damped_reference(levels, nv, damping, -wide, wide)
        np.testing.assert_allclose(x, smoothstack.solve(levels, damping=damping), atol=1e-9)


# ----------------------------------------------------------------------------- the code


@pytest.mark.parametrize("seed", range(6))
def test_the_code_is_the_damped_reference_along_a_path(seed):
    """Warm-started solves along a path whose bounds activate and release: the reference's
    optimum at every sample, jumps included."""
    rng = np.random.default_rng(100 + seed)
    nv, nlev = int(rng.integers(3, 5)), int(rng.integers(1, 3))
    damping = float(10 ** rng.uniform(-4, -1))
    at = random_path(rng, nv, nlev)
    xs, held = solve_path(at, 0.0, 3.0, 60, damping)
    assert len(set(held)) > 2  # the held set changes along the path
    for k, x in enumerate(xs):
        lv, lo, up = at(3.0 * k / 60)
        np.testing.assert_allclose(x, damped_reference(lv, nv, damping, lo, up), atol=1e-8)


def test_the_code_is_the_reference_on_both_sides_of_a_jump():
    """The jump of the two-variable case below is the optimum's, not the active set's."""
    lo, up = np.array([-2.0, -2.0]), np.array([0.5, 2.0])
    for eps in (-1e-4, 1e-4):
        levels = two_variable_case(eps)
        x = smoothstack.solve(levels, damping=1e-2, lower=lo, upper=up)
        np.testing.assert_allclose(x, damped_reference(levels, 2, 1e-2, lo, up), atol=1e-9)


# ----------------------------------------------------------------------------- continuity


def steepest_time(at, ta: float, tb: float, damping: float) -> float:
    """Where qdot changes most between ta and tb: bisection into the half where it changes
    more (cold solves, which are the optimum: see the reference tests). On a jump it ends on
    the jump; on a Lipschitz law, on a steep point."""
    nv = at(ta)[0][0][0].shape[1]

    def x(t):
        lv, lo, up = at(t)
        return smoothstack.HierarchicalSolver(nv, damping=damping).solve(lv, lower=lo, upper=up)

    xa, xb = x(ta), x(tb)
    for _ in range(45):
        tm = 0.5 * (ta + tb)
        xm = x(tm)
        if np.abs(xm - xa).max() >= np.abs(xb - xm).max():
            tb, xb = tm, xm
        else:
            ta, xa = tm, xm
    return 0.5 * (ta + tb)


def step_across(at, tc: float, dt: float, damping: float) -> float:
    """The largest per-step change of a warm-started run of 16 steps of dt across tc
    (offset so that no sample falls on tc)."""
    t0 = tc - (8.0 - 0.37) * dt
    xs, _ = solve_path(at, t0, t0 + 16.0 * dt, 16, damping)
    return float(np.abs(np.diff(xs, axis=0)).max())


@pytest.mark.parametrize("seed", range(8))
def test_one_damped_level_is_lipschitz_at_every_activation_and_release(seed):
    """One task level (then the minimum norm): strictly convex under the box. Across the
    change of the held set with the largest step of a coarse run, the largest per-step
    change halves with the step once the step is fine enough (the Lipschitz constant grows
    like 1/delta: at small damping, only at fine steps). A jump would never halve."""
    rng = np.random.default_rng(200 + seed)
    nv = int(rng.integers(3, 8))
    damping = float(10 ** rng.uniform(-4, -1))
    at = random_path(rng, nv, 1)
    n = 300
    xs, held = solve_path(at, 0.0, 3.0, n, damping)
    steps = np.abs(np.diff(xs, axis=0)).max(axis=1)
    changed = [i for i in range(1, len(held)) if held[i] != held[i - 1]]
    assert len(changed) >= 2  # bounds activate and release along the path
    k = max(changed, key=lambda i: steps[i - 1])
    tc = steepest_time(at, 3.0 * (k - 1) / n, 3.0 * k / n, damping)
    jumps = []
    for level in range(16):
        jumps.append(step_across(at, tc, 1e-2 / 2**level, damping))
        if len(jumps) >= 3 and jumps[-1] < 0.7 * jumps[-2] and jumps[-2] < 0.7 * jumps[-3]:
            break
    assert jumps[-1] < 0.7 * jumps[-2] and jumps[-2] < 0.7 * jumps[-3], (damping, jumps)


def two_variable_case(eps: float):
    """Level 0 asks x0 + eps x1 = 1 beyond the bound x0 <= 0.5: damped, it holds x0 at the
    bound. Its null space, (-eps, 1), moves x0 by -eps per unit of x1. Level 1 asks
    x1 = 1: it may move along that direction only if x0 then goes inside, i.e. if eps > 0."""
    return [(np.array([[1.0, eps]]), np.array([1.0])), (np.array([[0.0, 1.0]]), np.array([1.0]))]


@pytest.mark.xfail(
    strict=True,
    reason="issue 21: below a damped level that holds a bound, the set the lower levels may "
    "move in (J_k x kept, the box again) flips side when the level's null space crosses "
    "the bound's face: a jump of the damped semantics, not of the solver",
)
def test_below_a_level_that_holds_a_bound_the_law_is_continuous():
    lo, up = np.array([-2.0, -2.0]), np.array([0.5, 2.0])
    changes = []
    for n in (20, 40, 80):
        eps = np.linspace(-1e-3, 1e-3, n + 1)
        xs = [
            smoothstack.solve(two_variable_case(e), damping=1e-2, lower=lo, upper=up) for e in eps
        ]
        changes.append(float(np.abs(np.diff(xs, axis=0)).max()))
    # Today: x1 goes from ~0 (eps < 0) to ~0.99 (eps > 0) in one step, at every n.
    assert changes[2] < 0.7 * changes[1] < 0.49 * changes[0], changes


# ----------------------------------------------------------------------------- the UR5 case


@pytest.fixture(scope="module")
def ur5():
    return smoothstack.Robot.from_example("ur5")


def reach_run(
    robot, frame: str, offset, q0, dt: float, damping: float, seconds: float, **options
) -> np.ndarray:
    """A frame task to a target beyond reach (`offset` [m] in world from its pose at q0),
    gain 3, the posture below (gain 1), integrated from q0; `options` go to the Stack
    (limit_margin, null_space_fade). Returns every step's qdot."""
    from smoothstack.tasks import FrameTask, PostureTask

    q = np.array(q0)
    robot.update(q)
    stack = smoothstack.Stack(robot.nv, damping=damping, **options)
    reach = FrameTask("reach", robot, frame, gain=3.0)
    reach.set_target_from_current(offset=offset, reference="world")
    stack.push(reach, duration=0.0)
    stack.push(PostureTask("posture", robot, gain=1.0), duration=0.0)
    qdots = []
    for _ in range(int(round(seconds / dt))):
        qdot = stack.step(dt, q)
        qdots.append(qdot.copy())
        q = robot.integrate(q, qdot, dt)
    return np.array(qdots)


def ur5_release_run(
    robot, dt: float, damping: float, margin: float, seconds: float = 0.6, fade: float = 0.0
):
    """The issue's run: tool0 to a target beyond reach, the posture below, the elbow
    (joint 2) started 0.05 rad below its upper limit (pi, the folded-elbow singularity).
    ``fade`` is the stack's null_space_fade. Returns every step's qdot."""
    q0 = np.array(robot.q0)
    q0[2] = robot.upper_limits[2] - 0.05
    return reach_run(
        robot,
        "tool0",
        [0.8, 0.6, 0.5],
        q0,
        dt,
        damping,
        seconds,
        limit_margin=margin,
        null_space_fade=fade,
    )


def max_change(qdots) -> float:
    return float(np.abs(np.diff(qdots, axis=0)).max())


@pytest.mark.xfail(
    strict=True,
    reason="issue 21: the elbow held at its limit pi is the folded singularity of the tool "
    "level, whose rank is then decided on round-off; the posture's null-space motion "
    "there vanishes when the elbow leaves the limit (0.86 rad/s at every rate)",
)
def test_ur5_elbow_release_at_its_singular_limit_is_continuous(ur5):
    jumps = [max_change(ur5_release_run(ur5, dt, 1e-3, 0.0)) for dt in (1e-3, 5e-4)]
    assert jumps[1] < 0.7 * jumps[0], jumps


@pytest.mark.parametrize("damping", [1e-4, 1e-3])
def test_ur5_elbow_release_with_a_fading_null_space_halves_with_the_period(ur5, damping):
    """The same run at the singular limit, with ``null_space_fade``: the tool level hands
    its weak direction down with a weight that fades with its singular value, so the
    posture's motion along it no longer vanishes in one step when the elbow leaves the
    limit; the largest per-step change halves with the period (1 ms, 0.5 ms, 0.25 ms)."""
    fade = smoothstack.SUGGESTED_NULL_SPACE_FADE
    jumps = [
        max_change(ur5_release_run(ur5, dt, damping, 0.0, fade=fade)) for dt in (1e-3, 5e-4, 2.5e-4)
    ]
    assert jumps[1] < 0.6 * jumps[0] and jumps[2] < 0.6 * jumps[1], jumps
    default = max_change(ur5_release_run(ur5, 2.5e-4, damping, 0.0))
    assert jumps[2] < 0.2 * default, (jumps, default)  # the exact law's jump, for scale


@pytest.mark.parametrize("damping", [1e-3, 1e-2])
def test_ur5_with_a_margin_off_the_singular_limit_halves_with_the_period(ur5, damping):
    """The same run with the elbow resting 1 mrad inside its limit, off the singularity:
    the largest per-step change halves with the period."""
    jumps = [max_change(ur5_release_run(ur5, dt, damping, 1e-3)) for dt in (1e-3, 5e-4)]
    assert jumps[1] < 0.7 * jumps[0], jumps


# ---------------------------------------------------------------------------- the Panda case


@pytest.fixture(scope="module")
def panda():
    return smoothstack.Robot.from_example("panda")


def panda_reach_run(robot, dt: float, damping: float, fade: float, seconds: float = 0.5):
    """The Panda hand to a target beyond reach (+[0.6, 0.5, 0.4] m in world), the posture
    below, from q0 (shoulder joint 1 at 0). Returns every step's qdot."""
    return reach_run(
        robot, "panda_hand", [0.6, 0.5, 0.4], robot.q0, dt, damping, seconds, null_space_fade=fade
    )


@pytest.mark.xfail(
    strict=True,
    reason="issue 21, the flip on a robot: at t = 0.38 s joint 3 reaches its velocity bound, "
    "held by the hand level, while the shoulder (joint 1) crosses 0, where joints 0 and 2 "
    "align; the arm's self-motion, the posture's freedom, then has a component along joint 3 "
    "that changes sign, and the posture's motion along it (0.2 rad/s on joints 0 and 2) "
    "appears and vanishes at once: 0.22 rad/s at every rate, with or without the fade",
)
@pytest.mark.parametrize("fade", [0.0, 1.0])
def test_panda_shoulder_crossing_under_a_held_bound_halves_with_the_period(panda, fade):
    jumps = [max_change(panda_reach_run(panda, dt, 1e-2, fade)) for dt in (1e-3, 5e-4)]
    assert jumps[1] < 0.7 * jumps[0], jumps


def test_panda_at_a_large_damping_halves_with_the_period(panda):
    """The same run at damping 1e-1: the hand level no longer holds the bound there, and the
    largest per-step change halves with the period (1 ms, 0.5 ms, 0.25 ms)."""
    jumps = [max_change(panda_reach_run(panda, dt, 1e-1, 0.0)) for dt in (1e-3, 5e-4, 2.5e-4)]
    assert jumps[1] < 0.6 * jumps[0] and jumps[2] < 0.6 * jumps[1], jumps


# ---------------------------------------------------------------------------- the TALOS case


@pytest.fixture(scope="module")
def talos():
    return smoothstack.Robot.from_example("talos")


TALOS_REACH = {
    "head": ("head_2_link", [0.3, 0.0, 0.4]),
    "right": ("gripper_right_base_link", [0.8, -0.3, 0.4]),
    "left": ("gripper_left_base_link", [0.8, 0.3, 0.4]),
}


def talos_stack(robot, joint_limits: bool = True, box=None, fade: float = 0.0):
    """The benchmark's TALOS stack (benchmarks/bench_transitions.py): head and both hands to
    targets beyond reach, the posture below, damping 1e-3. `box`: (lower, upper) bounds of
    one's own instead of the robot's limits; `fade`: the stack's null_space_fade."""
    from smoothstack.tasks import FrameTask, PostureTask

    robot.update(robot.q0)
    stack = smoothstack.Stack(
        robot.nv, damping=1e-3, joint_limits=joint_limits, null_space_fade=fade
    )
    for name, (frame, offset) in TALOS_REACH.items():
        task = FrameTask(name, robot, frame, gain=2.0)
        task.set_target_from_current(offset=offset, reference="world")
        stack.push(task, duration=0.0)
    stack.push(PostureTask("posture", robot, gain=1.0), duration=0.0)
    if box is not None:
        stack.set_bounds(*box)
    return stack


def talos_run(robot, dt: float, seconds: float, fade: float = 0.0):
    stack = talos_stack(robot, fade=fade)
    q, qs, qdots = np.array(robot.q0), [], []
    for _ in range(int(round(seconds / dt))):
        qdot = stack.step(dt, q).copy()
        qs.append(q.copy())
        qdots.append(qdot)
        q = robot.integrate(q, qdot, dt)
    return np.array(qs), np.array(qdots)


@pytest.mark.xfail(
    strict=True,
    reason="issue 21: from t = 2 s the right arm's elbow and wrist take turns at their "
    "velocity bounds and qdot changes by about 5 rad/s per step at every rate from 500 Hz "
    "to 8 kHz: the bounded law is continuous in q but its Lipschitz constant reaches "
    "about 5e4 1/s there (about 1e2 without bounds), so an Euler closed loop chatters at "
    "any period above ~40 us",
)
def test_talos_with_limits_halves_its_largest_change_with_the_period(talos):
    jumps = [max_change(talos_run(talos, dt, 2.3)[1][int(2.0 / dt) :]) for dt in (2e-3, 1e-3)]
    assert jumps[1] < 0.7 * jumps[0], jumps


def test_talos_with_a_fading_null_space_does_not_chatter(talos):
    """The run of the xfail above with ``null_space_fade``: the arm levels hand their weak
    directions down with fading weights, and from t = 2 s q̇ changes by less than 0.05 rad/s
    per step at 500 Hz and 1 kHz (about 5 rad/s with the exact null space)."""
    fade = smoothstack.SUGGESTED_NULL_SPACE_FADE
    for dt in (2e-3, 1e-3):
        qdots = talos_run(talos, dt, 2.3, fade=fade)[1]
        assert max_change(qdots[int(2.0 / dt) :]) < 0.05


def test_talos_chattering_is_the_law_not_its_warm_start(talos):
    """The diagnosis of the xfail above, as facts that hold: at the chattering states a cold
    solve (a new stack) gives the running stack's qdot, and between two successive states the
    law is continuous (bisection shrinks its change with the segment) and keeps its steep
    slope with the box of the first state frozen (the bounds' own dependence on q is not
    the cause)."""
    dt = 2e-3
    qs, qdots = talos_run(talos, dt, 2.02)
    k0 = int(2.0 / dt)
    for k in range(k0, len(qs)):
        cold = talos_stack(talos).step(dt, qs[k])
        assert np.abs(cold - qdots[k]).max() < 1e-9
    steps = np.abs(np.diff(qdots[k0:], axis=0)).max(axis=1)
    assert steps.max() > 2.0  # the chattering is there for this test to mean anything
    k = k0 + int(steps.argmax())
    qa, qb = qs[k], qs[k + 1]
    bounds = talos_stack(talos)
    bounds.step(dt, qa)
    box = tuple(np.array(b) for b in bounds.bounds)

    def law(s, frozen=False):
        stack = talos_stack(talos, joint_limits=not frozen, box=box if frozen else None)
        return stack.step(dt, qa + s * (qb - qa)).copy()

    lo, hi = 0.0, 1.0
    widths, changes = [], []
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        left, right = np.abs(law(mid) - law(lo)).max(), np.abs(law(hi) - law(mid)).max()
        lo, hi = (lo, mid) if left >= right else (mid, hi)
        widths.append(hi - lo)
        changes.append(max(left, right))
    assert changes[-1] < 1e-3 * changes[0]  # continuous: no jump at any s

    # With the box frozen, the law's steepest slope on the segment is still a hundred times
    # that of the law without a box.
    def steepest(make):
        xs = np.array([make(s) for s in np.linspace(0.0, 1.0, 201)])
        return np.abs(np.diff(xs, axis=0)).max()

    free = steepest(
        lambda s: talos_stack(talos, joint_limits=False).step(dt, qa + s * (qb - qa)).copy()
    )
    assert steepest(lambda s: law(s, frozen=True)) > 100.0 * free
