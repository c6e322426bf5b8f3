"""Tests of the robot tasks: Jacobians by finite differences, convergence, validation."""

from __future__ import annotations

import zlib

import numpy as np
import pinocchio as pin
import pytest

import smoothstack as ss
from smoothstack.exceptions import InvalidInputError, SmoothstackError, UnknownNameError
from smoothstack.robot import NotUpdatedError, Robot
from smoothstack.tasks import (
    ComTask,
    FrameTask,
    JointTask,
    PostureTask,
    RelativeFrameTask,
    Task,
    parse_mask,
)

# --------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def robots() -> dict[str, Robot]:
    # Loaded once per module: TALOS takes about a second.
    return {"talos": Robot.from_example("talos"), "ur5": Robot.from_example("ur5")}


@pytest.fixture(scope="module")
def talos(robots) -> Robot:
    return robots["talos"]


# Per-robot names and a well-conditioned home configuration (UR5's neutral is singular).
SETUP = {
    "talos": {
        "frame": "gripper_left_base_link",
        "frame2": "left_sole_link",
        "relative": ("gripper_left_base_link", "gripper_right_base_link"),
        "relative_partial": ("gripper_left_base_link", "torso_2_link"),
        "joints": ["arm_left_1_joint", "arm_left_4_joint", "leg_right_3_joint"],
        "home": None,
    },
    "ur5": {
        "frame": "tool0",
        "frame2": "forearm_link",
        "relative": ("tool0", "base_link"),
        "relative_partial": ("tool0", "upper_arm_link"),
        "joints": ["shoulder_lift_joint", "elbow_joint"],
        "home": np.array([0.3, -1.2, 1.6, -1.0, 1.3, 0.4]),
    },
}


def home(key: str, robot: Robot) -> np.ndarray:
    q = SETUP[key]["home"]
    return robot.q0 if q is None else q.copy()


def random_configuration(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    """pin.randomConfiguration with finite bounds (the free flyer's translation in ±1 m)."""
    lo = robot.model.lowerPositionLimit.copy()
    hi = robot.model.upperPositionLimit.copy()
    if robot.free_flyer:
        lo[:7], hi[:7] = -1.0, 1.0
    lo, hi = np.maximum(lo, -np.pi), np.minimum(hi, np.pi)
    pin.seed(int(rng.integers(2**31 - 1)))
    return np.asarray(pin.randomConfiguration(robot.model, lo, hi))


def random_se3_near(pose: pin.SE3, rng: np.random.Generator, max_angle: float = 2.0) -> pin.SE3:
    """``pose·exp6(ξ)`` with a random twist whose rotation stays away from π."""
    axis = rng.standard_normal(3)
    axis /= np.linalg.norm(axis)
    xi = np.concatenate((rng.uniform(-0.3, 0.3, 3), axis * rng.uniform(0.2, max_angle)))
    return pose * pin.exp6(xi)


# --------------------------------------------------------------------------- task cases
# Each case builds a task on (key, robot) with a target near the current pose; the robot
# has been updated at the configuration of interest. None: not applicable to the robot.


def _frame(error, mask):
    def build(key, robot, rng):
        fr = SETUP[key]["frame"]
        target = random_se3_near(robot.frame_placement(fr), rng)
        return FrameTask("frame", robot, fr, target, error=error, mask=mask, gain=2.0)

    return build


def _relative(which, mask):
    def build(key, robot, rng):
        a, b = SETUP[key][which]
        rel = robot.frame_placement(b).actInv(robot.frame_placement(a))
        target = random_se3_near(rel, rng)
        return RelativeFrameTask("rel", robot, a, b, target, mask=mask, gain=2.0)

    return build


def _posture(key, robot, rng):
    actuated = robot.q[robot.q_indices] + rng.uniform(-0.3, 0.3, len(robot.q_indices))
    return PostureTask("posture", robot, actuated, gain=2.0)


def _joint(key, robot, rng):
    joints = SETUP[key]["joints"]
    target = robot.q[[robot.joint_q_index(j) for j in joints]] + rng.uniform(-0.3, 0.3, len(joints))
    return JointTask("joint", robot, joints, target, gain=2.0)


def _joint_free_flyer(key, robot, rng):
    if not robot.free_flyer:
        return None
    task = JointTask("joint_ff", robot, ["root_joint", "torso_1_joint"], gain=2.0)
    q = robot.integrate(robot.q, rng.uniform(-0.5, 0.5, robot.nv), 1.0)
    task.set_target({"root_joint": q[:7], "torso_1_joint": q[robot.joint_q_index("torso_1_joint")]})
    return task


def _com(mask):
    def build(key, robot, rng):
        target = robot.com() + rng.uniform(-0.05, 0.05, 3)
        return ComTask("com", robot, target, mask=mask, gain=2.0)

    return build


CASES = {
    "frame_log6": _frame("log6", None),
    "frame_log6_xyz": _frame("log6", "xyz"),
    "frame_log6_rpy": _frame("log6", "orientation"),
    "frame_log6_xzyaw": _frame("log6", [True, False, True, False, False, True]),
    "frame_decoupled": _frame("decoupled", None),
    "frame_decoupled_xyz": _frame("decoupled", "position"),
    "frame_decoupled_rpy": _frame("decoupled", "rpy"),
    "frame_decoupled_ypr": _frame("decoupled", "yrp"),
    "relative": _relative("relative", None),
    "relative_partial": _relative("relative_partial", "xzp"),
    "posture": _posture,
    "joint": _joint,
    "joint_free_flyer": _joint_free_flyer,
    "com": _com(None),
    "com_xy": _com("xy"),
}
ROBOTS = ["talos", "ur5"]


def build_case(case, key, robot, rng):
    task = CASES[case](key, robot, rng)
    if task is None:
        pytest.skip(f"{case} does not apply to {key}")
    return task


# --------------------------------------------------------------------------- Jacobians


@pytest.mark.parametrize("key", ROBOTS)
@pytest.mark.parametrize("case", list(CASES))
def test_jacobian_matches_finite_differences(robots, key, case):
    """J v h ≈ (e(q ⊕ v h) − e(q ⊖ v h)) / 2, along the configuration manifold."""
    robot = robots[key]
    rng = np.random.default_rng(zlib.crc32(f"{key}/{case}".encode()))
    h = 1e-6
    for _ in range(3):
        q = random_configuration(robot, rng)
        robot.update(q)
        task = build_case(case, key, robot, rng)
        jac = task.compute_jacobian()
        assert jac.shape == (task.dim, robot.nv)
        assert task.compute_error().shape == (task.dim,)
        for _ in range(3):
            v = rng.standard_normal(robot.nv)
            robot.update(robot.integrate(q, v, h))
            e_plus = task.compute_error()
            robot.update(robot.integrate(q, v, -h))
            e_minus = task.compute_error()
            numeric = (e_plus - e_minus) / (2 * h)
            analytic = jac @ v
            scale = max(np.linalg.norm(analytic), 1e-3)
            assert np.linalg.norm(numeric - analytic) <= 1e-5 * scale, (case, key)


@pytest.mark.parametrize("key", ROBOTS)
@pytest.mark.parametrize("case", list(CASES))
def test_compute_is_jacobian_and_reference(robots, key, case):
    """compute() (what the stack reads) is exactly (compute_jacobian, compute_reference)."""
    robot = robots[key]
    rng = np.random.default_rng(zlib.crc32(f"compute/{key}/{case}".encode()))
    robot.update(random_configuration(robot, rng))
    task = build_case(case, key, robot, rng)
    robot.update(random_configuration(robot, rng))  # away from the target
    J, ref = task.compute()
    np.testing.assert_allclose(J, task.compute_jacobian(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ref, task.compute_reference(), rtol=0, atol=1e-12)
    assert np.linalg.norm(ref) > 0


def test_random_configurations_are_seeded(robots):
    robot = robots["ur5"]
    a = random_configuration(robot, np.random.default_rng(3))
    b = random_configuration(robot, np.random.default_rng(3))
    np.testing.assert_array_equal(a, b)


# --------------------------------------------------------------------------- convergence


@pytest.mark.parametrize("key", ROBOTS)
@pytest.mark.parametrize("case", list(CASES))
def test_task_alone_converges_exponentially(robots, key, case):
    """With q̇ = J⁺ ė*, ‖e(t)‖ = ‖e(0)‖ exp(−λ t) (up to the Euler discretization)."""
    robot = robots[key]
    rng = np.random.default_rng(7)
    q_home = home(key, robot)
    robot.update(q_home)
    # Target near home; start a bit away from home so the task stays well conditioned.
    task = build_case(case, key, robot, np.random.default_rng(11))
    task.gain = 3.0
    task.set_target_from_current()
    q = robot.integrate(q_home, rng.uniform(-1.0, 1.0, robot.nv), 0.1)
    dt, checks = 1e-3, {250: None, 500: None, 1000: None}
    robot.update(q)
    e0 = np.linalg.norm(task.compute_error())
    assert e0 > 1e-3
    for k in range(1, max(checks) + 1):
        qdot = np.linalg.pinv(task.compute_jacobian()) @ task.compute_reference()
        q = robot.integrate(q, qdot, dt)
        robot.update(q)
        if k in checks:
            checks[k] = np.linalg.norm(task.compute_error()) / e0
    for k, ratio in checks.items():
        expected = np.exp(-task.gain * k * dt)
        # Euler with dt = 1 ms lags exp(−λt) by about n·(λ dt)²/2 = 0.45 % at t = 1 s.
        assert ratio == pytest.approx(expected, rel=0.01), (case, key, k)


# --------------------------------------------------------------------------- contract


def test_reference_is_minus_gain_error_plus_feedforward(talos):
    talos.update(talos.q0)
    task = FrameTask("hand", talos, "gripper_left_base_link", error="decoupled", gain=4.0)
    task.set_target_from_current(offset=[0.1, 0.0, -0.05], reference="world")
    err = task.compute_error()
    np.testing.assert_allclose(task.compute_reference(), -4.0 * err)
    task.feedforward = np.arange(6.0)
    np.testing.assert_allclose(task.compute_reference(), -4.0 * err + np.arange(6.0))
    assert isinstance(task, ss._core.RobotTask) and not isinstance(task, Task)  # C++ task
    assert task.robot is talos and task.name == "hand" and task.dim == 6 and task.damping is None


def test_frame_offsets_give_the_expected_errors(talos):
    talos.update(talos.q0)
    pose = talos.frame_placement("gripper_left_base_link")
    d = np.array([0.1, -0.2, 0.05])
    # decoupled, world offset: the position error is exactly −d in world axes.
    task = FrameTask("a", talos, "gripper_left_base_link", error="decoupled")
    target = task.set_target_from_current(offset=d, reference="world")
    np.testing.assert_allclose(target.translation, pose.translation + d)
    np.testing.assert_allclose(task.compute_error(), np.concatenate((-d, np.zeros(3))), atol=1e-12)
    # log6, local offset: e = log6(offset⁻¹) = −d (linear), 0 (angular).
    task = FrameTask("b", talos, "gripper_left_base_link")
    task.set_target_from_current(offset=pin.SE3(np.eye(3), d), reference="local")
    np.testing.assert_allclose(task.compute_error(), np.concatenate((-d, np.zeros(3))), atol=1e-12)
    # a pure rotation offset in world axes keeps the origin and rotates the axes.
    rot = pin.exp3(np.array([0.0, 0.0, 0.3]))
    target = task.set_target_from_current(offset=pin.SE3(rot, np.zeros(3)), reference="world")
    np.testing.assert_allclose(target.translation, pose.translation)
    np.testing.assert_allclose(target.rotation, rot @ pose.rotation)
    # a (4, 4) homogeneous matrix is accepted as a target
    task.target = pose.homogeneous
    np.testing.assert_allclose(task.compute_error(), np.zeros(6), atol=1e-12)


def test_masks_select_rows(talos):
    talos.update(talos.q0)
    full = FrameTask("f", talos, "left_sole_link", error="decoupled")
    full.target = random_se3_near(full.target, np.random.default_rng(0))
    part = FrameTask("p", talos, "left_sole_link", full.target, error="decoupled", mask="zy")
    assert part.dim == 2
    np.testing.assert_array_equal(part.mask, [False, False, True, False, False, True])
    np.testing.assert_allclose(part.compute_error(), full.compute_error()[[2, 5]])
    np.testing.assert_allclose(part.compute_jacobian(), full.compute_jacobian()[[2, 5]])


@pytest.mark.parametrize(
    ("mask", "expected"),
    [
        (None, "111111"),
        ("xyz", "111000"),
        ("position", "111000"),
        ("translation", "111000"),
        ("rpy", "000111"),
        ("orientation", "000111"),
        ("xyzrpy", "111111"),
        ("y", "010000"),
        ("ry", "000101"),
        ("zy", "001001"),
        ("xy", "110000"),
        ([1, 0, 0, 0, 0, 1], "100001"),
        (np.array([True] * 6), "111111"),
        ("linear", "111000"),
        ("angular", "000111"),
        # Axis names: one token each, in any order (no letter with two meanings).
        ("x y rz", "110001"),
        ("rz, x", "100001"),
        (["ry"], "000010"),
        (["yaw", "roll"], "000101"),
        ("z pitch", "001010"),
    ],
)
def test_parse_mask(mask, expected):
    np.testing.assert_array_equal(parse_mask(mask), [c == "1" for c in expected])


@pytest.mark.parametrize(
    "mask",
    ["xyzq", "yx", "", [True] * 5, [False] * 6, [2, 0, 0, 0, 0, 0], 3, "x qz", ["x", "x"]],
)
def test_parse_mask_rejects(mask):
    with pytest.raises(InvalidInputError):
        parse_mask(mask)


def test_posture_task_selection_and_default_target(talos):
    talos.update(talos.q0)
    task = PostureTask("posture", talos)
    assert task.dim == talos.nv - 6
    np.testing.assert_allclose(task.compute_error(), 0.0)
    jac = task.compute_jacobian()
    np.testing.assert_array_equal(jac[:, :6], 0.0)
    np.testing.assert_array_equal(jac[:, 6:], np.eye(talos.nv - 6))
    # a full configuration is accepted, its free-flyer part is ignored
    q = talos.q0
    q[:3] += 1.0
    q[talos.joint_q_index("leg_left_4_joint")] += 0.2
    task.target = q
    err = task.compute_error()
    expected = np.zeros(task.dim)
    expected[talos.joint_v_index("leg_left_4_joint") - 6] = -0.2
    np.testing.assert_allclose(err, expected, atol=1e-12)


def test_joint_task_targets(talos):
    talos.update(talos.q0)
    task = JointTask("j", talos, ["arm_left_4_joint", "arm_left_1_joint"])
    assert task.joints == ["arm_left_4_joint", "arm_left_1_joint"]
    np.testing.assert_allclose(task.compute_error(), 0.0)
    task.set_target({"arm_left_1_joint": 0.5})
    q1 = talos.q0[talos.joint_q_index("arm_left_1_joint")]
    np.testing.assert_allclose(task.compute_error(), [0.0, q1 - 0.5])
    task.target = [0.0, 0.0]
    jac = task.compute_jacobian()
    assert jac[0, talos.joint_v_index("arm_left_4_joint")] == 1.0
    assert jac[1, talos.joint_v_index("arm_left_1_joint")] == 1.0
    assert jac.sum() == 2.0
    single = JointTask("s", talos, "torso_1_joint", target=0.1)
    assert single.dim == 1 and single.target[0] == 0.1


def test_com_task_default_target_is_current(talos):
    talos.update(talos.q0)
    task = ComTask("com", talos, mask="xy")
    assert task.dim == 2
    np.testing.assert_allclose(task.compute_error(), 0.0, atol=1e-14)
    np.testing.assert_allclose(task.compute_jacobian(), talos.com_jacobian()[:2])
    target = task.set_target_from_current(offset=[0.01, 0.0, 0.0])
    np.testing.assert_allclose(task.compute_error(), [-0.01, 0.0], atol=1e-14)
    np.testing.assert_allclose(target, talos.com() + [0.01, 0.0, 0.0])


def test_relative_task_ignores_common_motion(talos):
    """Moving only the free flyer changes neither e nor, hence, J's effect on the base."""
    talos.update(talos.q0)
    task = RelativeFrameTask("rel", talos, "gripper_left_base_link", "gripper_right_base_link")
    np.testing.assert_allclose(task.compute_error(), 0.0, atol=1e-12)
    np.testing.assert_allclose(task.compute_jacobian()[:, :6], 0.0, atol=1e-12)


# --------------------------------------------------------------------------- validation


def test_unknown_names_suggest_close_matches(talos):
    with pytest.raises(UnknownNameError, match="gripper_left_base_link"):
        FrameTask("f", talos, "gripper_left_base_lnk")
    with pytest.raises(UnknownNameError, match="gripper_right_base_link"):
        RelativeFrameTask("r", talos, "gripper_left_base_link", "gripper_rigth_base_link")
    with pytest.raises(UnknownNameError, match="arm_left_4_joint"):
        JointTask("j", talos, ["arm_left_1_joint", "arm_left_4_jiont"])
    task = JointTask("j", talos, ["arm_left_1_joint"])
    with pytest.raises(UnknownNameError, match="arm_left_2_joint"):
        task.set_target({"arm_left_2_jont": 0.0})
    with pytest.raises(UnknownNameError):
        Robot.from_example("tallos")
    # UnknownNameError is also an InvalidInputError and a ValueError
    assert issubclass(UnknownNameError, InvalidInputError)
    assert issubclass(InvalidInputError, ValueError)


BAD_TARGETS = [
    "pose",
    np.zeros((3, 3)),
    np.zeros(7),
    np.full((4, 4), np.nan),
    np.diag([1.0, 1.0, 2.0, 1.0]),  # not a rotation
    np.diag([1.0, 1.0, -1.0, 1.0]),  # a reflection
    np.vstack((np.eye(4)[:3], [0.0, 0.0, 1.0, 1.0])),  # bad last row
    pin.SE3(np.eye(3), np.array([np.nan, 0.0, 0.0])),
    [[1, 0], [0, 1]],
    object(),
]


@pytest.mark.parametrize("target", BAD_TARGETS, ids=range(len(BAD_TARGETS)))
def test_frame_task_rejects_bad_targets(talos, target):
    talos.update(talos.q0)
    with pytest.raises(InvalidInputError):
        FrameTask("f", talos, "left_sole_link", target)
    task = FrameTask("f", talos, "left_sole_link")
    before = task.target
    with pytest.raises(InvalidInputError):
        task.target = target
    with pytest.raises(InvalidInputError):
        RelativeFrameTask("r", talos, "left_sole_link", "right_sole_link", target)
    assert task.target == before  # unchanged after the failed assignment


def test_bad_arguments_raise_before_any_change(talos):
    talos.update(talos.q0)
    task = FrameTask("f", talos, "left_sole_link", gain=2.0, damping=0.1)
    for bad in (-1.0, np.nan, np.inf, "2", None, True):
        with pytest.raises(InvalidInputError):
            task.gain = bad
    assert task.gain == 2.0
    for bad in (-1e-3, np.nan, "x"):
        with pytest.raises(InvalidInputError):
            task.damping = bad
    assert task.damping == 0.1
    for bad in (np.zeros(5), np.full(6, np.nan), "abc", np.zeros((6, 1))):
        with pytest.raises(InvalidInputError):
            task.feedforward = bad
    assert task.feedforward is None
    with pytest.raises(InvalidInputError):
        FrameTask("f", talos, "left_sole_link", gain=-1.0)
    with pytest.raises(InvalidInputError):
        FrameTask("f", talos, "left_sole_link", error="quaternion")
    with pytest.raises(InvalidInputError):
        FrameTask("", talos, "left_sole_link")
    with pytest.raises(InvalidInputError):
        FrameTask("f", "talos", "left_sole_link")
    with pytest.raises(InvalidInputError):
        FrameTask("f", talos, "left_sole_link", feedforward=np.zeros(6), mask="xyz")
    with pytest.raises(InvalidInputError):
        RelativeFrameTask("r", talos, "left_sole_link", "left_sole_link")
    with pytest.raises(InvalidInputError):
        ComTask("c", talos, [0.0, np.nan, 0.0])
    with pytest.raises(InvalidInputError):
        ComTask("c", talos, np.zeros(2))
    with pytest.raises(InvalidInputError):
        task.set_target_from_current(offset=[0.0, 0.0], reference="local")
    with pytest.raises(InvalidInputError):
        task.set_target_from_current(offset=np.zeros(3), reference="body")


def test_joint_and_posture_tasks_reject_bad_targets(talos):
    talos.update(talos.q0)
    task = JointTask("j", talos, ["arm_left_1_joint", "arm_left_2_joint"])
    before = task.target
    for bad in (np.zeros(3), [np.nan, 0.0], "ab", 0.3):
        with pytest.raises(InvalidInputError):
            task.target = bad
    with pytest.raises(InvalidInputError):
        task.set_target({"arm_left_3_joint": 0.0})  # a joint, but not of this task
    np.testing.assert_array_equal(task.target, before)
    with pytest.raises(InvalidInputError):
        JointTask("j", talos, ["arm_left_1_joint", "arm_left_1_joint"])
    with pytest.raises(InvalidInputError):
        JointTask("j", talos, [])
    posture = PostureTask("p", talos)
    for bad in (np.zeros(5), np.full(talos.nq, np.nan), None, "q"):
        with pytest.raises(InvalidInputError):
            posture.target = bad
    np.testing.assert_array_equal(posture.target, talos.q0)


def test_evaluation_before_update_raises():
    fresh = Robot.from_example("ur5")
    tasks = [
        FrameTask("f", fresh, "tool0"),  # target from q0 without touching the robot
        RelativeFrameTask("r", fresh, "tool0", "base_link"),
        PostureTask("p", fresh),
        JointTask("j", fresh, "elbow_joint"),
        ComTask("c", fresh),
    ]
    assert not fresh.is_updated
    for task in tasks:
        for method in (task.compute_error, task.compute_jacobian, task.compute_reference):
            with pytest.raises(NotUpdatedError):
                method()
    assert issubclass(NotUpdatedError, SmoothstackError)
    fresh.update(fresh.q0)
    for task in tasks:  # targets were taken at q0, so every error is zero there
        np.testing.assert_allclose(task.compute_error(), 0.0, atol=1e-12)
