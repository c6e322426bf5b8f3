"""Joint limits on example-robot-data robots (UR5, Panda, TALOS), in the control loop (issue 11).

Each test runs ``qdot = stack.step(dt, q)`` then ``q = robot.integrate(q, qdot, dt)`` with
robot tasks (``FrameTask``, ``PostureTask``, ``JointTask``) and checks properties against
independent computations:

* ``robot.velocity_bounds`` against the law of the docs written again here from the
  model's limits (and its two promises: a joint inside never crosses, one outside comes
  back at bounded speed);
* the limits are never crossed, nothing is NaN, and each step is the bounded hierarchy of
  the stack's tasks at ``q`` (``smoothstack.solve`` with the stack's bounds, itself checked
  against an exact reference in ``test_limits_reference.py``, which is also used here on
  the UR5); a lower-priority task leaves the higher ones as good as the box alone allows;
* starting outside a limit: no error, the violation shrinks at every step, q comes back;
* continuity: on a run where limits activate and release, the largest per-step
  ``|Δqdot|`` about halves with the control period (a hard clip of the unbounded law, the
  same run with ``joint_limits=False``, keeps its jump); also with insertions, swaps and
  removals during saturation.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import smoothstack
from smoothstack.tasks import FrameTask, JointTask, PostureTask

ROUND_OFF = 1e-10  # position limits crossed by at most this (rad or m)


@pytest.fixture(scope="module")
def robots():
    cache: dict[str, smoothstack.Robot] = {}

    def get(name: str) -> smoothstack.Robot:
        if name not in cache:
            cache[name] = smoothstack.Robot.from_example(name)
        return cache[name]

    return get


# ----------------------------------------------------------------------------- helpers


def expected_bounds(robot, q, dt, margin=0.0, gain=0.5, acceleration=10.0):
    """The law of ``Robot.velocity_bounds``, from the model's limits (for 1-DOF joints)."""
    nv = robot.nv
    lower, upper = np.full(nv, -np.inf), np.full(nv, np.inf)
    vmax = robot.velocity_limits
    for k, (iq, iv) in enumerate(zip(robot.q_indices, robot.v_indices, strict=True)):
        v = vmax[k] if np.isfinite(vmax[k]) and vmax[k] < 1e300 else np.inf
        qmin, qmax = robot.lower_limits[k], robot.upper_limits[k]
        dp = (qmax - margin) - q[iq]
        dm = q[iq] - (qmin + margin)
        if dp >= 0.0:
            up = min(v, gain * dp / dt, np.sqrt(2.0 * acceleration * dp))
        else:
            up = max(-v, gain * dp / dt)
        if dm >= 0.0:
            lo = -min(v, gain * dm / dt, np.sqrt(2.0 * acceleration * dm))
        else:
            lo = -max(-v, gain * dm / dt)
        lower[iv], upper[iv] = min(lo, up), up
    return lower, upper


def assert_bounds_equal(robot, got, expected, context=""):
    """Equal on the actuated coordinates; a free flyer's unbounded (inf or a huge model
    velocity limit) on both."""
    act = robot.v_indices
    for g, e in zip(got, expected, strict=True):
        np.testing.assert_allclose(g[act], e[act], rtol=1e-12, atol=1e-12, err_msg=str(context))
    ff = unbounded_coordinates(robot)
    assert np.all(got[0][ff] <= -1e300) and np.all(got[1][ff] >= 1e300), context


def unbounded_coordinates(robot) -> np.ndarray:
    mask = np.ones(robot.nv, bool)
    mask[robot.v_indices] = False
    return mask


def actuated(robot, q) -> np.ndarray:
    return q[robot.q_indices]


def violation(robot, q) -> float:
    """How far the actuated joints are outside their position limits (0 inside)."""
    qa = actuated(robot, q)
    return float(
        max(
            np.max(qa - robot.upper_limits, initial=0.0),
            np.max(robot.lower_limits - qa, initial=0.0),
        )
    )


def assert_inside(q, lower, upper, context, tol=1e-12):
    assert np.all(np.isfinite(q)), context
    lo = np.where(np.isfinite(lower), lower, 0.0)
    up = np.where(np.isfinite(upper), upper, 0.0)
    assert np.all(q >= lower - tol * (1.0 + np.abs(lo))), (context, q - lower)
    assert np.all(q <= upper + tol * (1.0 + np.abs(up))), (context, upper - q)


# Undamped, TALOS's stretched arms make the hand levels nearly singular: two optima of a
# level 1e-9 apart in its residual can be 0.4 apart in the posture's below, so warm-started
# and fresh solves need not agree. Damped, every level's least squares is strictly convex.
DAMPING_OF = {"panda": 0.0, "talos": 1e-3}


def levels_of(stack) -> list:
    """The stack's (J, ref) at the robot's last update, in its priority order."""
    return [stack.task(name).compute() for name in stack.order]


def posture_target_beyond(robot, rng, beyond=0.5):
    """Every actuated joint's target beyond one of its limits (alternating sides)."""
    target = np.array(robot.q0)
    for k, iq in enumerate(robot.q_indices):
        side = robot.upper_limits[k] + beyond if k % 2 == 0 else robot.lower_limits[k] - beyond
        target[iq] = side + 0.1 * rng.random()
    return target


# ----------------------------------------------------------------------------- the bounds


@pytest.mark.parametrize("name", ["ur5", "panda", "talos"])
def test_velocity_bounds_law(robots, name):
    robot = robots(name)
    rng = np.random.default_rng(1)
    lo_lim, up_lim = robot.lower_limits, robot.upper_limits
    for trial in range(60):
        q = np.array(robot.q0)
        kind = trial % 3
        for k, iq in enumerate(robot.q_indices):
            if kind == 0:  # anywhere inside
                q[iq] = rng.uniform(lo_lim[k], up_lim[k])
            elif kind == 1:  # close to a limit, either side of it
                q[iq] = (up_lim[k] if rng.random() < 0.5 else lo_lim[k]) + rng.uniform(-3e-3, 3e-3)
            else:  # anywhere, up to 0.3 outside
                q[iq] = rng.uniform(lo_lim[k] - 0.3, up_lim[k] + 0.3)
        dt = float(rng.choice([0.002, 0.01, 0.05]))
        options = [{}, {"margin": 0.01, "gain": 0.8, "acceleration": 3.0}][trial % 2]
        lower, upper = robot.velocity_bounds(q, dt, **options)
        exp_lower, exp_upper = expected_bounds(robot, q, dt, **options)
        act = robot.v_indices
        np.testing.assert_allclose(lower[act], exp_lower[act], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(upper[act], exp_upper[act], rtol=1e-12, atol=1e-12)
        assert np.all(lower <= upper)
        # A free flyer's coordinates are unbounded (or bounded by a model velocity limit
        # far beyond any motion): never bounded by a position limit.
        ff = unbounded_coordinates(robot)
        assert np.all(lower[ff] <= -1e300) and np.all(upper[ff] >= 1e300)
        # The promises of the law, integrating q + dt * qdot with qdot at either bound.
        margin = options.get("margin", 0.0)
        qa = actuated(robot, q)
        for qdot in (lower[act], upper[act]):
            nxt = qa + dt * qdot
            inside = (qa >= lo_lim + margin) & (qa <= up_lim - margin)
            assert np.all(nxt[inside] <= up_lim[inside] - margin + 1e-12)
            assert np.all(nxt[inside] >= lo_lim[inside] + margin - 1e-12)
            above, below = qa > up_lim - margin, qa < lo_lim + margin
            # Outside: it does not go further out, at a speed within the velocity limit.
            assert np.all(nxt[above] <= qa[above] + 1e-15)
            assert np.all(nxt[below] >= qa[below] - 1e-15)
            assert np.all(np.abs(qdot) <= robot.velocity_limits + 1e-12)


# ----------------------------------------------------------------------------- control loops


def run_loop(robot, stack, q, steps, dt, before_step=None, check=None):
    """The control loop, from the step that applies the pushes; returns the (q, qdot) of
    every step."""
    out = []
    for k in range(steps):
        if before_step is not None:
            before_step(k, k * dt)
        qdot = stack.step(dt, q)
        if check is not None:
            check(k, q, qdot)
        out.append((q, qdot))
        q = robot.integrate(q, qdot, dt)
    return out, q


@pytest.mark.parametrize("name", ["ur5", "panda", "talos"])
def test_posture_target_beyond_the_range(robots, name):
    """A posture target beyond every joint's range: each step is the task's best inside the
    stack's bounds (those of robot.velocity_bounds at q); q never crosses a limit and ends
    at the limits the target lies beyond."""
    robot = robots(name)
    rng = np.random.default_rng(2)
    target = posture_target_beyond(robot, rng)
    dt = 0.01
    stack = smoothstack.Stack(robot.nv, damping=0.0)
    stack.push(PostureTask("posture", robot, target, gain=5.0), duration=0.0)
    saturated_steps = [0]

    def check(k, q, qdot):
        assert stack.bounds is not None, "a robot stack enforces the limits by default"
        lower, upper = stack.bounds
        assert_bounds_equal(robot, (lower, upper), expected_bounds(robot, q, dt), (name, k))
        assert_inside(qdot, lower, upper, (name, k))
        expected = smoothstack.solve(levels_of(stack), lower=lower, upper=upper)
        np.testing.assert_allclose(qdot, expected, atol=1e-9 * (1 + np.abs(expected).max()))
        assert violation(robot, q) <= ROUND_OFF, (name, k)
        saturated_steps[0] += bool(stack.saturation)

    _, q = run_loop(robot, stack, np.array(robot.q0), 400, dt, check=check)
    assert saturated_steps[0] > 100
    assert violation(robot, q) <= ROUND_OFF
    qa = actuated(robot, q)
    t = actuated(robot, target)
    at_limit = np.where(t > robot.upper_limits, robot.upper_limits, robot.lower_limits)
    np.testing.assert_allclose(qa, at_limit, atol=1e-3)


def test_ur5_steps_match_the_exact_reference(robots):
    """On the UR5 (nv = 6): a frame task and a joint task beyond the elbow's range, the
    steps against the enumeration reference of test_limits_reference.py."""
    from test_limits_reference import reference

    robot = robots("ur5")
    dt = 0.01
    q0 = np.array(robot.q0)
    robot.update(q0)
    hand = FrameTask("tool", robot, "tool0", mask="xyz", gain=2.0)
    hand.set_target_from_current(offset=[0.3, -0.2, 0.1], reference="world")
    elbow = JointTask("elbow", robot, "elbow_joint", robot.upper_limits[2] + 1.0, gain=3.0)
    stack = smoothstack.Stack(robot.nv, damping=0.0)
    stack.push(elbow, duration=0.0)
    stack.push(hand, duration=0.0)
    q = q0
    compared = 0
    for k in range(200):
        qdot = stack.step(dt, q)
        if k % 20 == 0:
            lower, upper = stack.bounds
            levels = levels_of(stack)
            ref = reference(levels, robot.nv, lower, upper)
            scale = 1 + np.abs(ref.x).max()
            np.testing.assert_allclose(qdot, ref.x, atol=1e-8 * scale)
            compared += 1
        q = robot.integrate(q, qdot, dt)
        assert violation(robot, q) <= ROUND_OFF
    assert compared == 10
    assert abs(q[2] - robot.upper_limits[2]) < 1e-3  # the elbow ends at its limit


@pytest.mark.parametrize("name", ["panda", "talos"])
def test_lower_tasks_do_not_disturb_higher_ones_beyond_the_box(robots, name):
    """Frame and joint tasks above a posture, targets beyond the range. At every step,
    level i's residual is the one of the bounded problem of levels 0..i alone: the tasks
    below change nothing above, even through the saturated joints."""
    robot = robots(name)
    dt = 0.01
    q0 = np.array(robot.q0)
    robot.update(q0)
    rng = np.random.default_rng(3)
    d = DAMPING_OF[name]
    stack = smoothstack.Stack(robot.nv, damping=d)
    if name == "panda":
        # Elbow (joint 4, range [-3.07, -0.07]) pushed beyond its upper limit, then the
        # hand reaching far away (the arm wants to stretch through the limit).
        stack.push(JointTask("elbow", robot, "panda_joint4", 0.6, gain=4.0), duration=0.0)
        hand = FrameTask("hand", robot, "panda_hand_tcp", mask="xyz", gain=3.0)
        hand.set_target_from_current(offset=[0.6, 0.2, 0.3], reference="world")
        stack.push(hand, duration=0.0)
    else:
        stack.push(FrameTask("waist", robot, "base_link", gain=2.0), duration=0.0)
        bend = {"arm_left_4_joint": 0.6, "torso_2_joint": 1.2, "arm_right_4_joint": 0.5}
        stack.push(JointTask("bend", robot, list(bend), bend, gain=4.0), duration=0.0)
        for side, dy in (("right", -0.1), ("left", 0.1)):
            task = FrameTask(f"{side}_hand", robot, f"gripper_{side}_base_link", gain=2.0)
            task.set_target_from_current(offset=[0.25, dy, 0.2], reference="world")
            stack.push(task, duration=0.0)
    stack.push(PostureTask("posture", robot, posture_target_beyond(robot, rng), gain=1.0), 0.0)
    worse = [0]

    def check(k, q, qdot):
        lower, upper = stack.bounds
        assert_inside(qdot, lower, upper, (name, k))
        levels = levels_of(stack)
        full = smoothstack.solve(levels, damping=d, lower=lower, upper=upper)
        # The stack's step (warm-started) is as good as a fresh solve, level by level. Not
        # equal q̇: undamped, TALOS's stretched arms make a level nearly singular, and two
        # optima of it 1e-7 apart in J x can be rad/s apart in q̇.
        for J, r in levels:
            res_step, res_fresh = np.linalg.norm(J @ qdot - r), np.linalg.norm(J @ full - r)
            tol = 1e-6 * (1 + np.linalg.norm(r))
            assert res_step <= res_fresh + tol, (name, k, res_step, res_fresh)
            if res_step < res_fresh - tol:
                break  # strictly better there: the levels below are free to differ
        for i in range(len(levels) - 1):
            alone = smoothstack.solve(levels[: i + 1], damping=d, lower=lower, upper=upper)
            J, r = levels[i]
            res_full = np.linalg.norm(J @ qdot - r)
            res_alone = np.linalg.norm(J @ alone - r)
            # 1e-6: the nearly singular arms again (optima 1e-7 apart in a level's residual).
            assert abs(res_full - res_alone) <= 1e-6 * (1 + np.linalg.norm(r)), (k, i)
            free = smoothstack.solve(levels[: i + 1], damping=d)
            worse[0] += res_alone > np.linalg.norm(J @ free - r) + 1e-6
        assert violation(robot, q) <= ROUND_OFF, (name, k)

    run_loop(robot, stack, q0, 150, dt, check=check)
    assert worse[0] > 50, "the box should cost the tasks something on this run"


@pytest.mark.parametrize("name", ["ur5", "panda", "talos"])
def test_starting_outside_the_limits(robots, name):
    """q0 beyond some limits, a posture target beyond them too (pushing outward): no
    error, no NaN, the violation never grows and vanishes; then a target inside: q goes
    inside and stays."""
    robot = robots(name)
    dt = 0.01
    q = np.array(robot.q0)
    out_joints = robot.q_indices[::2]
    for n, iq in enumerate(out_joints):
        k = list(robot.q_indices).index(iq)
        q[iq] = robot.upper_limits[k] + 0.2 if n % 2 == 0 else robot.lower_limits[k] - 0.2
    start = violation(robot, q)
    assert start >= 0.2 - 1e-12
    target = q.copy()
    for iq in out_joints:  # further out
        k = list(robot.q_indices).index(iq)
        target[iq] += 0.3 if q[iq] > robot.upper_limits[k] else -0.3
    posture = PostureTask("posture", robot, target, gain=2.0)
    stack = smoothstack.Stack(robot.nv, damping=0.0)
    stack.push(posture, duration=0.0)
    history = []

    def check(k, q, qdot):
        assert np.all(np.isfinite(qdot))
        assert np.all(np.abs(qdot[robot.v_indices]) <= robot.velocity_limits + 1e-12)
        history.append(violation(robot, q))

    # 200 steps: a Panda finger 0.2 m out at its 0.2 m/s limit needs 100.
    _, q = run_loop(robot, stack, q, 200, dt, check=check)
    assert all(b <= a + 1e-15 for a, b in zip(history, history[1:], strict=False)), history
    assert violation(robot, q) <= 1e-6 * start
    # A target inside: the joints come strictly inside and never leave.
    inside = np.array(robot.q0)
    posture.set_target(inside)

    def check_inside(k, q, qdot):
        assert np.all(np.isfinite(qdot))
        if k > 10:
            assert violation(robot, q) <= ROUND_OFF, k

    _, q = run_loop(robot, stack, q, 600, dt, check=check_inside)
    np.testing.assert_allclose(actuated(robot, q), actuated(robot, inside), atol=0.05)


@pytest.mark.parametrize("duration", [0.0, 0.3])
def test_the_first_step_after_a_push_is_bounded(robots, duration):
    """The step that applies the push is bounded too: a posture target far beyond the
    elbow's limit, with a high gain, must not move it past the limit in one step."""
    robot = robots("panda")
    dt = 0.01
    target = np.array(robot.q0)
    target[PANDA_ELBOW] = 3.0  # upper limit -0.07
    stack = smoothstack.Stack(robot.nv, damping=0.0)
    stack.push(PostureTask("posture", robot, target, gain=50.0), duration=duration)
    q = np.array(robot.q0)
    qdot = stack.step(dt, q)
    assert stack.bounds is not None, "the first step of a robot stack is bounded"
    assert_bounds_equal(robot, stack.bounds, expected_bounds(robot, q, dt))
    assert_inside(qdot, *expected_bounds(robot, q, dt), "first step")
    assert violation(robot, robot.integrate(q, qdot, dt)) <= ROUND_OFF


def test_joint_limits_off_and_user_bounds(robots):
    """joint_limits=False: no bounds, the joint crosses its limit; set_bounds on a robot
    stack is intersected with the robot's bounds."""
    robot = robots("panda")
    dt = 0.01
    target = np.array(robot.q0)
    target[3] = 0.5  # beyond the elbow's upper limit -0.07
    off = smoothstack.Stack(robot.nv, damping=0.0, joint_limits=False)
    off.push(PostureTask("posture", robot, target, gain=5.0), duration=0.0)
    _, q = run_loop(robot, off, np.array(robot.q0), 200, dt)
    assert off.bounds is None and off.saturation == []
    assert q[3] > robot.upper_limits[3] + 0.1  # no limit: it went through

    on = smoothstack.Stack(robot.nv, damping=0.0)
    on.push(PostureTask("posture", robot, target, gain=5.0), duration=0.0)
    user_lower, user_upper = np.full(robot.nv, -0.3), np.full(robot.nv, 0.4)
    on.set_bounds(user_lower, user_upper)

    def check(k, q, qdot):
        lower, upper = on.bounds
        exp_lower, exp_upper = expected_bounds(robot, q, dt)
        np.testing.assert_allclose(lower, np.maximum(exp_lower, user_lower), atol=1e-12)
        np.testing.assert_allclose(upper, np.minimum(exp_upper, user_upper), atol=1e-12)
        assert_inside(qdot, lower, upper, k)

    _, q = run_loop(robot, on, np.array(robot.q0), 100, dt, check=check)
    assert violation(robot, q) <= ROUND_OFF


def test_stack_limit_options_are_those_of_velocity_bounds(robots):
    robot = robots("panda")
    dt = 0.005
    options = {"margin": 0.05, "gain": 0.3, "acceleration": 4.0}
    stack = smoothstack.Stack(
        robot.nv,
        damping=0.0,
        limit_margin=options["margin"],
        limit_gain=options["gain"],
        limit_acceleration=options["acceleration"],
    )
    target = posture_target_beyond(robot, np.random.default_rng(4))
    stack.push(PostureTask("posture", robot, target, gain=5.0), duration=0.0)

    def check(k, q, qdot):
        lower, upper = stack.bounds
        exp_lower, exp_upper = robot.velocity_bounds(q, dt, **options)
        np.testing.assert_allclose(lower, exp_lower, atol=1e-12)
        np.testing.assert_allclose(upper, exp_upper, atol=1e-12)
        assert_inside(qdot, lower, upper, k)

    _, q = run_loop(robot, stack, np.array(robot.q0), 400, dt, check=check)
    # The margin holds: q stays options["margin"] inside every limit, on the joints whose
    # range is wider than two margins (the fingers' 4 cm is not).
    qa, m = actuated(robot, q), options["margin"]
    wide = robot.upper_limits - robot.lower_limits > 2 * m
    assert np.count_nonzero(wide) == 7
    assert np.all(qa[wide] <= robot.upper_limits[wide] - m + ROUND_OFF)
    assert np.all(qa[wide] >= robot.lower_limits[wide] + m - ROUND_OFF)


# ----------------------------------------------------------------------------- continuity


PANDA_ELBOW = 3  # q and v index of panda_joint4, range [-3.07, -0.07]


def oscillating_run(robot, dt, duration=3.0, limits=True, clip=False, damping=0.0):
    """A posture task whose elbow target oscillates across the upper limit. Returns the
    qdot of every step, the number of steps with a saturated joint, and the number of
    activations and releases of a bound."""
    stack = smoothstack.Stack(robot.nv, damping=damping, joint_limits=limits)
    posture = PostureTask("posture", robot, gain=6.0)
    stack.push(posture, duration=0.0)
    qmax = robot.upper_limits[PANDA_ELBOW]
    q = np.array(robot.q0)
    q[PANDA_ELBOW] = qmax - 0.3
    target = q.copy()
    qdots, saturated = [], []
    for k in range(int(round(duration / dt))):
        t = k * dt
        target[PANDA_ELBOW] = qmax - 0.1 + 0.5 * np.sin(2.0 * np.pi * t / 1.5)
        posture.set_target(target)
        qdot = stack.step(dt, q)
        if clip:
            # The hard clip of the unbounded law: never beyond a limit in one step.
            lo = (robot.lower_limits - q) / dt
            up = (robot.upper_limits - q) / dt
            v = robot.velocity_limits
            qdot = np.clip(qdot, np.maximum(lo, -v), np.minimum(up, v))
        if limits:
            saturated.append(any(s.joint == PANDA_ELBOW for s in stack.saturation))
        else:
            saturated.append(q[PANDA_ELBOW] + dt * stack.qdot[PANDA_ELBOW] > qmax)
        qdots.append(qdot)
        q = robot.integrate(q, qdot, dt)
        assert violation(robot, q) <= ROUND_OFF or not (limits or clip)
    qdots = np.array(qdots)
    sat = np.array(saturated)
    changes = np.count_nonzero(sat[1:] != sat[:-1])
    return qdots, int(sat.sum()), changes


def max_jump(qdots) -> float:
    return float(np.abs(np.diff(qdots, axis=0)).max())


@pytest.mark.parametrize("damping", [0.0, 1e-2])
def test_continuity_when_limits_activate_and_release(robots, damping):
    robot = robots("panda")
    runs = {dt: oscillating_run(robot, dt, damping=damping) for dt in (0.01, 0.005)}
    for _, saturated, changes in runs.values():
        assert saturated > 20 and changes >= 3  # the limit activates and releases
    ratio = max_jump(runs[0.005][0]) / max_jump(runs[0.01][0])
    assert ratio < 0.7, ratio
    # The hard clip of the same unbounded law keeps its jump when dt halves.
    clipped = {dt: oscillating_run(robot, dt, limits=False, clip=True)[0] for dt in (0.01, 0.005)}
    clip_ratio = max_jump(clipped[0.005]) / max_jump(clipped[0.01])
    assert clip_ratio > 0.85, clip_ratio
    assert max_jump(clipped[0.005]) > 3.0 * max_jump(runs[0.005][0])


def transitions_run(robot, dt, damping=0.0):
    """TALOS: waist, a joint task driving the left elbow and the torso beyond their limits;
    during the saturation a hand task is inserted, swapped above the joint task, and the
    joint task removed, each with a 0.3 s transition."""
    q0 = np.array(robot.q0)
    robot.update(q0)
    stack = smoothstack.Stack(robot.nv, damping=damping, skip_compatible=False)
    stack.push(FrameTask("waist", robot, "base_link", gain=2.0), duration=0.0)
    bend = {"arm_left_4_joint": 0.6, "torso_2_joint": 1.2}
    stack.push(JointTask("bend", robot, list(bend), bend, gain=4.0), duration=0.0)
    hand = FrameTask("left_hand", robot, "gripper_left_base_link", gain=2.0)
    hand.set_target_from_current(offset=[0.25, 0.1, 0.3], reference="world")
    plan = {
        0.4: lambda: stack.push(hand, duration=0.3),
        0.9: lambda: stack.swap("bend", "left_hand", duration=0.3),
        1.5: lambda: stack.remove("bend", duration=0.3),
    }
    q = q0
    qdots, saturated = [], 0
    for k in range(int(round(2.2 / dt))):
        t = k * dt
        for when, op in plan.items():
            if abs(t - when) < 0.5 * dt:
                op()
        qdot = stack.step(dt, q)
        lower, upper = stack.bounds
        assert_inside(qdot, lower, upper, (dt, k))
        saturated += bool(stack.saturation) and stack.busy
        qdots.append(qdot)
        q = robot.integrate(q, qdot, dt)
        assert violation(robot, q) <= ROUND_OFF, (dt, k)
    assert stack.order == ["waist", "left_hand"]
    return np.array(qdots), saturated


# Damped (as on a real robot), a bound that activates below the first level used to make
# qdot jump by O(damping) (0.37 rad/s on the TALOS benchmark): each level's least squares is
# now solved under the box, strictly convex, so its solution is continuous.
@pytest.mark.parametrize("damping", [0.0, 1e-2])
def test_insertions_and_swaps_during_saturation_are_continuous(robots, damping):
    robot = robots("talos")
    runs = {dt: transitions_run(robot, dt, damping) for dt in (0.004, 0.002)}
    for _, saturated in runs.values():
        assert saturated > 50  # transitions under way while joints are saturated
    ratio = max_jump(runs[0.002][0]) / max_jump(runs[0.004][0])
    assert ratio < 0.7, ratio


def circling_hands_run(robot, dt, seconds=1.5):
    """TALOS, damping 1e-2: the waist held above two hands whose targets circle beyond
    reach (benchmarks/bench_limits.py's problem): arm joints saturate and release over and
    over. Returns the qdot of every step and the number of steps with a saturated joint."""
    q = np.array(robot.configurations["half_sitting"], dtype=np.float64)
    robot.update(q)
    frames = {"waist": "base_link", "right": "gripper_right_base_link"}
    frames["left"] = "gripper_left_base_link"
    start = {n: robot.frame_placement(f) for n, f in frames.items()}
    tasks = {n: FrameTask(n, robot, f, target=start[n], gain=2.0) for n, f in frames.items()}
    stack = smoothstack.Stack(robot.nv, damping=1e-2)
    for task in tasks.values():
        stack.push(task, duration=0.0)
    qdots, saturated = [], 0
    for k in range(int(round(seconds / dt))):
        phase = 2.0 * np.pi * k * dt / 1.5
        for name, side in (("right", -1.0), ("left", 1.0)):
            T = start[name]
            circle = np.array([0.4, 0.15 * side, 0.25]) + 0.15 * np.array(
                [0.0, np.cos(phase), np.sin(phase)]
            )
            tasks[name].set_target(pin.SE3(T.rotation, T.translation + circle))
        qdot = stack.step(dt, q)
        lower, upper = stack.bounds
        assert_inside(qdot, lower, upper, (dt, k))
        saturated += bool(stack.saturation)
        qdots.append(qdot)
        q = robot.integrate(q, qdot, dt)
        assert violation(robot, q) <= ROUND_OFF, (dt, k)
    return np.array(qdots), saturated


def test_damped_activation_below_the_first_level_is_continuous(robots):
    """The bounds hold the arms, two levels below the waist: with the box fixed once above
    the damped levels, qdot jumped by O(damping) there (0.37 rad/s here, the same at half
    the period); each level solved under the box, the jumps halve with the period."""
    robot = robots("talos")
    runs = {dt: circling_hands_run(robot, dt) for dt in (0.002, 0.001)}
    for _, saturated in runs.values():
        assert saturated > 200
    ratio = max_jump(runs[0.001][0]) / max_jump(runs[0.002][0])
    assert ratio < 0.7, ratio
