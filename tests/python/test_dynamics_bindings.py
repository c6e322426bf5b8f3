"""The torque level from Python: InverseDynamics and its tasks on the one _core.Stack (nv = nx)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import smoothstack as ss
from smoothstack import _core
from smoothstack.exceptions import InvalidInputError, NotUpdatedError, UnknownTaskError


@pytest.fixture(scope="module")
def talos():
    return ss.Robot.from_example("talos")


def two_feet(robot):
    dyn = ss.InverseDynamics(robot)
    dyn.add_contact("left", "left_sole_link", ss.ContactType.FRAME_6D)
    dyn.add_contact("right", "right_sole_link")
    return dyn


def test_contact_type_is_a_string_enum():
    assert ss.ContactType.FRAME_6D == "frame_6d"
    assert ss.ContactType.POINT_3D == "point_3d"
    for member in ss.ContactType:  # as the other enums (test_binding_types.py)
        assert member.name == member.value.upper() and str(member) == member.value
        assert ss.ContactType(member.value) is member


def test_a_stack_over_x_holds_level_zero(talos):
    dyn = two_feet(talos)
    assert dyn.nx == talos.nv + 12 and dyn.contacts == ["left", "right"]
    rng = np.random.default_rng(3)
    q = talos.integrate(talos.q0, rng.uniform(-0.1, 0.1, talos.nv), 1.0)
    v = rng.uniform(-0.5, 0.5, talos.nv)
    dyn.compute(q, v)
    placement = np.eye(4)
    placement[:3, 3] = [0.4, 0.3, 1.0]
    target = ss.FrameAccelerationTarget(placement=placement, kp=60.0, kd=15.0)
    tasks = [
        ss.FloatingBaseTask("base", dyn),
        ss.ContactTask("left", dyn, "left"),
        ss.ContactTask("right", dyn, "right"),
        ss.ComAccelerationTask("com", dyn, kp=40.0, kd=12.0),
        ss.FrameAccelerationTask("hand", dyn, "gripper_left_base_link", target),
        ss.PostureAccelerationTask("posture", dyn, kp=10.0, kd=6.0),
        ss.ForceRegularisationTask("forces", dyn),
    ]
    assert [t.damping for t in tasks[:3]] == [0.0, 0.0, 0.0]
    stack = _core.Stack(dyn.nx, mode="classic")
    for t in tasks:
        stack.push(t)
    x = stack.step(1e-3)
    assert x.shape == (dyn.nx,)
    # Level 0 with numpy: the floating base's rows from M, h and J_c, then the contacts'.
    M, h, Jc = dyn.mass_matrix, dyn.nonlinear_effects, dyn.contact_jacobian
    vdot, f = x[: talos.nv], x[talos.nv :]
    base = M[:6] @ vdot + h[:6] - Jc[:, :6].T @ f
    assert np.linalg.norm(base) < 1e-9 * (1.0 + np.linalg.norm(h))
    assert np.linalg.norm(Jc @ vdot + dyn.contact_drift) < 1e-9
    tau = dyn.torque(x)
    assert tau.shape == (dyn.na,)
    np.testing.assert_allclose(tau, (M @ vdot + h - Jc.T @ f)[6:], atol=1e-8)
    assert np.isfinite(dyn.effort_excess(tau))
    # The target is a copy: editing it changes nothing until it is set back (validated).
    copy = tasks[4].target
    copy.kp = 1.0
    assert tasks[4].target.kp == 60.0
    tasks[4].target = copy
    assert tasks[4].target.kp == 1.0
    # The tasks' rows are what the step read.
    assert tasks[4].J.shape == (6, dyn.nx)
    np.testing.assert_allclose(tasks[1].J[:, : talos.nv], Jc[:6], atol=0)


def test_bad_inputs_raise_before_any_change(talos):
    dyn = two_feet(talos)
    with pytest.raises(NotUpdatedError):
        ss.FloatingBaseTask("base", dyn).update()
    with pytest.raises(UnknownTaskError):
        ss.ContactTask("c", dyn, "nope")
    with pytest.raises(InvalidInputError):
        ss.FrameAccelerationTarget(kp=-1.0)
    target = ss.FrameAccelerationTarget(kp=5.0)
    with pytest.raises(InvalidInputError):
        target.kd = float("nan")
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(InvalidInputError):
        target.placement = bad
    assert (target.kp, target.kd) == (5.0, 0.0)
    np.testing.assert_array_equal(target.placement, np.eye(4))
    com = ss.ComAccelerationTask("com", dyn, position=np.array([0.0, 0.0, 0.8]), kp=1.0, kd=2.0)
    with pytest.raises(InvalidInputError):
        com.set_gains(-1.0, 0.0)
    with pytest.raises(InvalidInputError):
        com.set_target(np.array([0.0, np.inf, 0.0]))
    assert (com.kp, com.kd) == (1.0, 2.0)
    np.testing.assert_array_equal(com.position, [0.0, 0.0, 0.8])
    posture = ss.PostureAccelerationTask("posture", dyn, kp=1.0, kd=1.0)
    q = talos.q0.copy()
    q[3:7] *= 2.0  # the free flyer's quaternion, not unit
    with pytest.raises(InvalidInputError):
        posture.target = q
    np.testing.assert_array_equal(posture.target, talos.q0)
    with pytest.raises(InvalidInputError):
        dyn.compute(talos.q0, np.full(talos.nv, np.nan))
    assert not dyn.is_computed
    dyn.compute(talos.q0, np.zeros(talos.nv))
    with pytest.raises(InvalidInputError):
        dyn.torque(np.zeros(3))
    # A task made before a contact change refuses to evaluate.
    base = ss.FloatingBaseTask("base", dyn)
    base.update()
    dyn.add_contact("hand", "gripper_left_base_link", ss.ContactType.POINT_3D)
    dyn.compute(talos.q0, np.zeros(talos.nv))
    with pytest.raises(InvalidInputError, match="contacts"):
        base.update()


def test_standing_at_rest_carries_the_weight(talos):
    dyn = two_feet(talos)
    dyn.compute(talos.q0, np.zeros(talos.nv))
    stack = _core.Stack(dyn.nx)
    for t in (
        ss.FloatingBaseTask("base", dyn),
        ss.ContactTask("left", dyn, "left"),
        ss.ContactTask("right", dyn, "right"),
        ss.ComAccelerationTask("com", dyn, kp=40.0, kd=12.0),
        ss.PostureAccelerationTask("posture", dyn, kp=10.0, kd=6.0),
        ss.ForceRegularisationTask("forces", dyn),
    ):
        stack.push(t, 0.0)
    x = stack.step(1e-3)
    assert np.linalg.norm(x[: talos.nv]) < 1e-9
    # The feet's forces (each in its sole's axes) rotated to the world: their vertical parts
    # sum to m g (the robot's Pinocchio model, independent of the extension's).
    model = talos.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, talos.q0)
    vertical = 0.0
    for name in dyn.contacts:
        c = dyn.contact(name)
        force = x[talos.nv + c.offset : talos.nv + c.offset + 3]
        vertical += (data.oMf[model.getFrameId(f"{name}_sole_link")].rotation @ force)[2]
    weight = pin.computeTotalMass(model) * 9.81
    assert vertical == pytest.approx(weight, rel=1e-6)


def test_relative_frame_acceleration_task_is_blind_to_the_floating_base(talos):
    dyn = two_feet(talos)
    dyn.compute(talos.q0, np.zeros(talos.nv))
    target = ss.FrameAccelerationTarget(np.eye(4), kp=10.0, kd=6.0)
    grip = ss.RelativeFrameAccelerationTask(
        "grip", dyn, "gripper_left_base_link", "gripper_right_base_link", target
    )
    grip.update()
    J = np.asarray(grip.J)
    assert J.shape == (6, dyn.nx)
    np.testing.assert_allclose(J[:, :6], 0.0, atol=1e-9 * np.abs(J).max())  # the base
    np.testing.assert_array_equal(J[:, talos.nv :], 0.0)  # no force
    with pytest.raises(InvalidInputError):
        ss.RelativeFrameAccelerationTask(
            "g", dyn, "gripper_left_base_link", "gripper_left_base_link", target
        )


@pytest.mark.parametrize("undo", ["remove", "remove_at_once", "clear"])
def test_a_task_made_before_a_contact_change_never_jams_the_stack(talos, undo):
    # Pushed, it fails the step that would add it (right); undoing the request must give back
    # a working stack (it jammed for good: every later step raised).
    dyn = two_feet(talos)
    stale = ss.PostureAccelerationTask("stale", dyn, kp=10.0, kd=6.0)
    dyn.add_contact("hand", "gripper_left_base_link", ss.ContactType.POINT_3D)
    dyn.remove_contact("hand")  # the same nx, another structure
    dyn.compute(talos.q0, np.zeros(talos.nv))
    stack = _core.Stack(dyn.nx, duration=0.05)
    for t in (
        ss.FloatingBaseTask("base", dyn),
        ss.ContactTask("left", dyn, "left"),
        ss.ContactTask("right", dyn, "right"),
        ss.PostureAccelerationTask("posture", dyn, kp=10.0, kd=6.0),
    ):
        stack.push(t, 0.0)
    before = stack.step(0.002).copy()
    stack.push(stale)
    for _ in range(3):
        with pytest.raises(InvalidInputError, match="contact"):
            stack.step(0.002)
    np.testing.assert_array_equal(stack.qdot, before)  # nothing changed
    if undo == "remove":
        stack.remove("stale")
    elif undo == "remove_at_once":
        stack.remove("stale", 0.0)
    else:
        stack.clear(0.0)
    for _ in range(40):
        x = stack.step(0.002)
        assert np.all(np.isfinite(x))
    assert not stack.busy
    assert stack.order == ([] if undo == "clear" else ["base", "left", "right", "posture"])
    if undo != "clear":
        np.testing.assert_allclose(x, before, atol=1e-12)  # the stale task never entered
