"""Tests of smoothstack.robot.Robot on TALOS (free flyer) and UR5 (fixed base)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from smoothstack.exceptions import InvalidInputError, SmoothstackError, UnknownNameError
from smoothstack.robot import NotUpdatedError, Robot

# --------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def talos() -> Robot:
    return Robot.from_example("talos")


@pytest.fixture(scope="module")
def ur5() -> Robot:
    return Robot.from_example("ur5")


def random_configuration(robot: Robot, seed: int) -> np.ndarray:
    lo = robot.model.lowerPositionLimit.copy()
    hi = robot.model.upperPositionLimit.copy()
    if robot.free_flyer:
        lo[:7], hi[:7] = -1.0, 1.0
    pin.seed(seed)
    return np.asarray(pin.randomConfiguration(robot.model, np.maximum(lo, -4), np.minimum(hi, 4)))


# --------------------------------------------------------------------------- loading


def test_talos_description(talos):
    assert talos.name == "talos"
    assert talos.free_flyer
    assert (talos.nq, talos.nv) == (39, 38)
    assert "half_sitting" in talos.configurations
    np.testing.assert_allclose(talos.q0, talos.configurations["half_sitting"])
    names = talos.joint_names
    assert len(names) == 32
    assert "universe" not in names and "root_joint" not in names
    assert names[0] == "leg_left_1_joint"
    assert talos.joint_q_index("leg_left_1_joint") == 7
    assert talos.joint_v_index("leg_left_1_joint") == 6
    assert talos.joint_q_index("root_joint") == 0  # the root is still addressable
    np.testing.assert_array_equal(talos.q_indices, np.arange(7, 39))
    np.testing.assert_array_equal(talos.v_indices, np.arange(6, 38))


@pytest.mark.parametrize("key", ["talos", "ur5"])
def test_limits_shapes_and_values(request, key):
    robot = request.getfixturevalue(key)
    n_q, n_v = len(robot.q_indices), len(robot.v_indices)
    assert robot.lower_limits.shape == robot.upper_limits.shape == (n_q,)
    assert robot.velocity_limits.shape == robot.effort_limits.shape == (n_v,)
    assert np.all(robot.lower_limits <= robot.upper_limits)
    assert np.all(robot.velocity_limits > 0)
    np.testing.assert_array_equal(
        robot.lower_limits, robot.model.lowerPositionLimit[robot.q_indices]
    )
    np.testing.assert_array_equal(robot.effort_limits, robot.model.effortLimit[robot.v_indices])
    with pytest.raises(ValueError):
        robot.lower_limits[0] = 0.0  # read-only: the model is not modified by accident


def test_ur5_description(ur5):
    assert not ur5.free_flyer
    assert (ur5.nq, ur5.nv) == (6, 6)
    assert ur5.configurations == {}
    np.testing.assert_array_equal(ur5.q0, pin.neutral(ur5.model))
    assert ur5.joint_names[0] == "shoulder_pan_joint" and len(ur5.joint_names) == 6


def test_from_example_unknown_name():
    with pytest.raises(UnknownNameError, match="'ur5'"):
        Robot.from_example("ur55")
    with pytest.raises(UnknownNameError):
        Robot.from_example(3)


def test_from_urdf_matches_from_example(talos, ur5):
    robot = Robot.from_urdf(ur5.urdf_path)
    assert (robot.nq, robot.nv, robot.free_flyer) == (6, 6, False)
    flying = Robot.from_urdf(
        talos.urdf_path, package_dirs=talos.package_dirs, free_flyer=True, srdf=talos.srdf_path
    )
    assert flying.free_flyer and flying.nq == 39
    np.testing.assert_allclose(flying.q0, talos.q0)
    assert flying.joint_names == talos.joint_names
    with pytest.raises(UnknownNameError, match="half_sitting"):
        Robot.from_urdf(talos.urdf_path, free_flyer=True, srdf=talos.srdf_path, reference="half")
    with pytest.raises(InvalidInputError):
        Robot.from_urdf("/nonexistent/robot.urdf")
    with pytest.raises(InvalidInputError):
        Robot.from_urdf(ur5.urdf_path, srdf="/nonexistent/robot.srdf")


def test_robot_from_files_and_from_xml_text(talos):
    robot = Robot(talos.urdf_path, srdf=talos.srdf_path, free_flyer=True)
    np.testing.assert_allclose(robot.q0, talos.configurations["half_sitting"])
    neutral = Robot(talos.urdf_path, srdf=talos.srdf_path, free_flyer=True, reference=None)
    assert neutral.q0[2] == 0.0  # the neutral configuration
    with pytest.raises(UnknownNameError, match="half_sitting"):
        Robot(talos.urdf_path, srdf=talos.srdf_path, free_flyer=True, reference="half_siting")
    with pytest.raises(InvalidInputError):
        Robot("talos")  # neither a file nor XML text
    with pytest.raises(InvalidInputError):
        Robot(talos.model)
    with pytest.raises(InvalidInputError):
        Robot(talos.urdf_path, free_flyer=True, q0=np.zeros(39))  # zero quaternion
    with open(talos.urdf_path) as f, open(talos.srdf_path) as g:
        text = Robot(f.read(), srdf=g.read(), free_flyer=True)
    assert text.urdf_path is None and text.joint_names == talos.joint_names
    np.testing.assert_allclose(text.q0, robot.q0)
    assert text.model.nq == robot.nq  # the Python-side model is built from the text too


def test_name_lookups(talos):
    assert talos.frame_id("left_sole_link") == talos.model.getFrameId("left_sole_link")
    assert talos.frame_id(5) == 5
    with pytest.raises(UnknownNameError, match="left_sole_link"):
        talos.frame_id("left_sole_lnk")
    with pytest.raises(InvalidInputError):
        talos.frame_id(10_000)
    with pytest.raises(InvalidInputError):
        talos.frame_id(1.5)
    with pytest.raises(UnknownNameError, match="arm_left_4_joint"):
        talos.joint_q_index("arm_left_4_jont")
    with pytest.raises(UnknownNameError, match="arm_right_1_joint"):
        talos.joint_v_index("arm_rigth_1_joint")
    with pytest.raises(UnknownNameError):
        talos.joint_q_index("universe")


# --------------------------------------------------------------------------- update


def test_queries_before_update_raise():
    robot = Robot.from_example("ur5")
    assert robot.q is None and not robot.is_updated
    for query in (
        lambda: robot.frame_placement("tool0"),
        lambda: robot.frame_jacobian("tool0"),
        robot.com,
        robot.com_jacobian,
    ):
        with pytest.raises(NotUpdatedError, match="update"):
            query()
    assert issubclass(NotUpdatedError, SmoothstackError)
    # names are still checked first
    with pytest.raises(UnknownNameError):
        robot.frame_placement("tool1_")


@pytest.mark.parametrize("key", ["talos", "ur5"])
def test_kinematics_match_pinocchio(request, key):
    robot = request.getfixturevalue(key)
    data = robot.model.createData()
    for seed in range(3):
        q = random_configuration(robot, seed)
        robot.update(q)
        pin.framesForwardKinematics(robot.model, data, q)
        for name in ("base_link", robot.model.frames[robot.model.nframes - 1].name):
            fid = robot.frame_id(name)
            assert robot.frame_placement(name).isApprox(data.oMf[fid], 1e-12)
            for ref in (pin.LOCAL, pin.WORLD, pin.LOCAL_WORLD_ALIGNED):
                expected = pin.computeFrameJacobian(robot.model, data, q, fid, ref)
                np.testing.assert_allclose(robot.frame_jacobian(fid, ref), expected, atol=1e-12)
        np.testing.assert_allclose(robot.com(), pin.centerOfMass(robot.model, data, q), atol=1e-12)
        np.testing.assert_allclose(
            robot.com_jacobian(), pin.jacobianCenterOfMass(robot.model, data, q), atol=1e-12
        )


def test_com_is_recomputed_after_each_update(ur5):
    q1, q2 = random_configuration(ur5, 1), random_configuration(ur5, 2)
    ur5.update(q1)
    c1 = ur5.com()
    ur5.update(q2)  # no com() in between: the lazy value must not be stale
    np.testing.assert_allclose(ur5.com(), pin.centerOfMass(ur5.model, ur5.model.createData(), q2))
    assert not np.allclose(c1, ur5.com())


def test_queries_return_copies(talos):
    talos.update(talos.q0)
    pose = talos.frame_placement("left_sole_link")
    pose.translation = np.ones(3)
    assert not np.allclose(talos.frame_placement("left_sole_link").translation, 1.0)
    com = talos.com()
    com[:] = 0.0
    assert np.linalg.norm(talos.com()) > 0.1
    q = talos.q
    q[:] = 0.0
    assert talos.q[6] == 1.0


def test_update_skips_identical_configurations(ur5):
    q = random_configuration(ur5, 5)
    ur5.update(q)
    rev = ur5.revision
    ur5.update(q.copy())
    ur5.update(list(q))
    assert ur5.revision == rev
    q[0] += 1e-9
    ur5.update(q)
    assert ur5.revision == rev + 1
    np.testing.assert_array_equal(ur5.q, q)


BAD_Q = {
    "short": np.zeros(38),
    "long": np.zeros(40),
    "matrix": np.zeros((39, 1)),
    "nan": "nan",
    "inf": "inf",
    "unnormalized": "unnormalized",
    "zero_quaternion": "zero_quaternion",
    "string": "q",
    "none": None,
}


@pytest.mark.parametrize("kind", list(BAD_Q))
def test_update_rejects_bad_q_without_changing_state(talos, kind):
    good = talos.q0
    talos.update(good)
    pose, rev = talos.frame_placement("left_sole_link"), talos.revision
    bad = BAD_Q[kind]
    if kind in ("nan", "inf"):
        bad = good.copy()
        bad[10] = np.nan if kind == "nan" else np.inf
    elif kind == "unnormalized":
        bad = good.copy()
        bad[3:7] *= 1.01
    elif kind == "zero_quaternion":
        bad = good.copy()
        bad[3:7] = 0.0
    with pytest.raises(InvalidInputError):
        talos.update(bad)
    assert talos.revision == rev
    np.testing.assert_array_equal(talos.q, good)
    assert talos.frame_placement("left_sole_link") == pose


def test_update_accepts_and_normalizes_nearly_unit_quaternions(talos):
    q = talos.q0
    q[3:7] *= 1 + 1e-8
    talos.update(q)
    assert np.linalg.norm(talos.q[3:7]) == pytest.approx(1.0, abs=1e-15)


# --------------------------------------------------------------------------- integration


@pytest.mark.parametrize("key", ["talos", "ur5"])
def test_integrate_difference_round_trip(request, key):
    robot = request.getfixturevalue(key)
    rng = np.random.default_rng(0)
    for seed in range(5):
        q0 = random_configuration(robot, seed)
        v = rng.uniform(-1.0, 1.0, robot.nv)
        q1 = robot.integrate(q0, v, 0.3)
        assert q1.shape == (robot.nq,)
        np.testing.assert_allclose(robot.difference(q0, q1), 0.3 * v, atol=1e-10)
        back = robot.integrate(q0, robot.difference(q0, q1), 1.0)
        np.testing.assert_allclose(robot.difference(back, q1), 0.0, atol=1e-10)
        np.testing.assert_allclose(robot.integrate(q1, v, -0.3), q0, atol=1e-10)


@settings(max_examples=30, deadline=None)
@given(
    v=hnp.arrays(np.float64, 6, elements=st.floats(-2.0, 2.0)),
    dt=st.floats(-1.0, 1.0),
)
def test_integrate_difference_property_ur5(ur5, v, dt):
    q0 = ur5.q0
    np.testing.assert_allclose(ur5.difference(q0, ur5.integrate(q0, v, dt)), v * dt, atol=1e-9)


def test_integrate_and_difference_validate(talos):
    q, v = talos.q0, np.zeros(talos.nv)
    for bad_q in (np.zeros(39), q[:-1], np.full(39, np.nan)):
        with pytest.raises(InvalidInputError):
            talos.integrate(bad_q, v, 0.1)
        with pytest.raises(InvalidInputError):
            talos.difference(q, bad_q)
    for bad_v in (np.zeros(39), np.full(38, np.inf), "v"):
        with pytest.raises(InvalidInputError):
            talos.integrate(q, bad_v, 0.1)
    for bad_dt in (np.nan, "0.1", None, True):
        with pytest.raises(InvalidInputError):
            talos.integrate(q, v, bad_dt)
    np.testing.assert_array_equal(talos.integrate(q, v, 0.1), q)


def test_configuration_from_sets_joints_by_name(ur5):
    q = ur5.configuration_from({"elbow_joint": 1.0, "wrist_1_joint": [-0.5]})
    assert q[ur5.joint_q_index("elbow_joint")] == 1.0
    assert q[ur5.joint_q_index("wrist_1_joint")] == -0.5
    assert q[ur5.joint_q_index("shoulder_pan_joint")] == ur5.q0[0]
    with pytest.raises(UnknownNameError, match="elbow_joint"):
        ur5.configuration_from({"elbow": 1.0})
    with pytest.raises(InvalidInputError):
        ur5.configuration_from({"elbow_joint": [1.0, 2.0]})


def test_visual_model_is_loaded_on_demand(ur5):
    robot = Robot.from_urdf(ur5.urdf_path, package_dirs=ur5.package_dirs)
    assert robot._visual_model is None  # nothing loaded until asked for
    assert robot.visual_model.ngeoms > 0
    with open(ur5.urdf_path) as f:
        assert Robot(f.read()).visual_model is None  # no file to find the meshes from
