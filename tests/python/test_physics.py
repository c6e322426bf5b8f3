"""The MuJoCo simulator (smoothstack.physics) against Pinocchio, and TALOS standing in it.

The references are Pinocchio's own algorithms (forward kinematics, crba, nonLinearEffects, aba)
and, for the velocity convention, MuJoCo's own mj_differentiatePos; the change of coordinates
is written here again from the joint names, independently of the module's index maps.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from smoothstack import InvalidInputError, Robot
from smoothstack.exceptions import NumericalError, UnknownNameError
from smoothstack.physics import (
    TorqueSimulation,
    mjcf_from_robot,
    place_on_floor,
    sole_box_from_collision,
)

FEET = ("left_sole_link", "right_sole_link")


@pytest.fixture(scope="module")
def talos():
    return Robot.from_example("talos")


@pytest.fixture(scope="module")
def talos_sim(talos):
    return TorqueSimulation(talos, place_on_floor(talos))


def _link(name, mass, com, inertia):
    ixx, iyy, izz, ixy, ixz, iyz = inertia
    return f"""<link name="{name}"><inertial><origin xyz="{com}" rpy="0.1 -0.2 0.3"/>
      <mass value="{mass}"/><inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}"
      ixz="{ixz}" iyz="{iyz}"/></inertial></link>"""


def _joint(name, kind, parent, child, xyz, rpy, axis, extra=""):
    return f"""<joint name="{name}" type="{kind}"><parent link="{parent}"/>
      <child link="{child}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{extra}</joint>"""


LIMIT = '<limit lower="-1.5" upper="1.2" effort="30" velocity="3"/>'
# A fixed-base arm whose joints are not on the axes of their frames, one of them prismatic.
ARM_URDF = f"""<robot name="skew_arm">
  {_link("base", 2.0, "0 0 0.1", (0.02, 0.02, 0.02, 0, 0, 0))}
  {_link("l1", 1.5, "0.05 0.01 0.2", (0.03, 0.025, 0.01, 0.001, -0.002, 0.0005))}
  {_link("l2", 0.8, "0 0.1 0", (0.01, 0.004, 0.011, 0, 0.0003, 0))}
  {_link("l3", 0.4, "0.02 0 0.05", (0.002, 0.003, 0.0025, 0, 0, 0.0001))}
  {_joint("j1", "revolute", "base", "l1", "0 0 0.2", "0 0 0.4", "0.6 0.8 0", LIMIT)}
  {_joint("j2", "prismatic", "l1", "l2", "0.1 0 0.4", "0.3 0 0", "0 0 1", LIMIT)}
  {_joint("j3", "revolute", "l2", "l3", "0 0.2 0", "0 0.5 0", "0 0.28 0.96", LIMIT)}
</robot>"""


def _robot_and_sim(request, name):
    """A robot and a simulation of it, with contact boxes only where it has soles."""
    if name == "talos":
        return request.getfixturevalue("talos"), request.getfixturevalue("talos_sim")
    robot = Robot(ARM_URDF) if name == "skew_arm" else Robot.from_example(name)
    return robot, TorqueSimulation(robot, feet=())


def random_configuration(model: pin.Model, rng: np.random.Generator) -> np.ndarray:
    """Joints uniform in their ranges (±π where unbounded), a random free-flyer pose."""
    q = np.zeros(model.nq)
    for j in range(1, model.njoints):
        iq, nq = model.idx_qs[j], model.nqs[j]
        if model.joints[j].shortname() == "JointModelFreeFlyer":
            q[iq : iq + 3] = rng.uniform(-1.0, 1.0, 3)
            quat = rng.normal(size=4)
            q[iq + 3 : iq + 7] = quat / np.linalg.norm(quat)
        else:
            low = max(model.lowerPositionLimit[iq], -np.pi)
            high = min(model.upperPositionLimit[iq], np.pi)
            q[iq : iq + nq] = rng.uniform(low, high, nq)
    return q


def velocity_change(model: pin.Model, mj: mujoco.MjModel, q: np.ndarray):
    """T (qvel = T v) and the map v -> Tdot v, built from the joint names."""
    t = np.zeros((mj.nv, model.nv))
    rotation = None
    for j in range(1, model.njoints):
        jid = mj.joint(model.names[j]).id
        iv, av, nv = model.idx_vs[j], mj.jnt_dofadr[jid], model.nvs[j]
        t[av : av + nv, iv : iv + nv] = np.eye(nv)
        if mj.jnt_type[jid] == mujoco.mjtJoint.mjJNT_FREE:
            iq = model.idx_qs[j]
            x, y, z, w = q[iq + 3 : iq + 7]
            rotation = np.array(  # the unit quaternion's rotation matrix, written out
                [
                    [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                    [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                    [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
                ]
            )
            t[av : av + 3, iv : iv + 3] = rotation
            free = (iv, av)

    def tdot_v(v):
        out = np.zeros(mj.nv)
        if rotation is not None:
            iv, av = free
            out[av : av + 3] = rotation @ np.cross(v[iv + 3 : iv + 6], v[iv : iv + 3])
        return out

    return t, tdot_v


def mujoco_state(mj, model, q, v):
    """qpos and qvel written from the convention's definition, by joint name."""
    t, _ = velocity_change(model, mj, q)
    qpos = np.zeros(mj.nq)
    for j in range(1, model.njoints):
        jid = mj.joint(model.names[j]).id
        iq, aq, nq = model.idx_qs[j], mj.jnt_qposadr[jid], model.nqs[j]
        if mj.jnt_type[jid] == mujoco.mjtJoint.mjJNT_FREE:
            x, y, z, w = q[iq + 3 : iq + 7]
            qpos[aq : aq + 7] = [*q[iq : iq + 3], w, x, y, z]
        else:
            qpos[aq : aq + nq] = q[iq : iq + nq]
    return qpos, t @ v


# --------------------------------------------------------------------------- the model


@pytest.mark.parametrize("name", ["talos", "ur5", "solo12", "skew_arm"])
def test_kinematics_agree(request, name):
    robot, sim = _robot_and_sim(request, name)
    model, mj = robot.model, sim.mj_model
    data, mjd = model.createData(), mujoco.MjData(mj)
    rng = np.random.default_rng(1)
    for _ in range(10):
        q = random_configuration(model, rng)
        qpos, _ = mujoco_state(mj, model, q, np.zeros(model.nv))
        np.testing.assert_allclose(sim.to_mujoco(q, np.zeros(model.nv))[0], qpos, atol=1e-15)
        mjd.qpos[:] = qpos
        mujoco.mj_kinematics(mj, mjd)
        pin.framesForwardKinematics(model, data, q)
        for j in range(1, model.njoints):
            body = mj.jnt_bodyid[mj.joint(model.names[j]).id]
            np.testing.assert_allclose(mjd.xpos[body], data.oMi[j].translation, atol=1e-9)
            np.testing.assert_allclose(
                mjd.xmat[body].reshape(3, 3), data.oMi[j].rotation, atol=1e-9
            )
        for i in range(mj.nsite):
            frame = data.oMf[model.getFrameId(mj.site(i).name)]
            np.testing.assert_allclose(mjd.site_xpos[i], frame.translation, atol=1e-9)
            np.testing.assert_allclose(mjd.site_xmat[i].reshape(3, 3), frame.rotation, atol=1e-9)


@pytest.mark.parametrize("name", ["talos", "ur5", "solo12", "skew_arm"])
def test_dynamics_agree(request, name):
    robot, sim = _robot_and_sim(request, name)
    model, mj = robot.model, sim.mj_model
    data, mjd = model.createData(), mujoco.MjData(mj)
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = random_configuration(model, rng)
        v = rng.normal(size=model.nv)
        qpos, qvel = mujoco_state(mj, model, q, v)
        mjd.qpos[:], mjd.qvel[:] = qpos, qvel
        mujoco.mj_forward(mj, mjd)
        m_mj = np.zeros((mj.nv, mj.nv))
        mujoco.mj_fullM(mj, mjd, m_mj)
        t, tdot_v = velocity_change(model, mj, q)
        np.testing.assert_allclose(sim.velocity_map(q), t, atol=1e-15)
        m_pin = pin.crba(model, data, q)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        scale = np.abs(m_pin).max()
        np.testing.assert_allclose(t.T @ m_mj @ t, m_pin, rtol=0, atol=1e-8 * scale)
        h_pin = pin.nonLinearEffects(model, data, q, v)
        h_mj = t.T @ (mjd.qfrc_bias + m_mj @ tdot_v(v))
        np.testing.assert_allclose(h_mj, h_pin, rtol=0, atol=1e-8 * np.abs(h_pin).max())


@pytest.mark.parametrize("name", ["talos", "ur5", "skew_arm"])
def test_motors_drive_the_forward_dynamics_of_aba(request, name):
    """Torques through the motors, no contact: qacc = T aba(q, v, Sᵀτ) + Ṫ v."""
    robot = _robot_and_sim(request, name)[0]
    sim = TorqueSimulation(robot, feet=(), effort_limits=False, joint_limits=False)
    model, mj = robot.model, sim.mj_model
    data = model.createData()
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = random_configuration(model, rng)
        v = rng.normal(size=model.nv)
        tau = rng.normal(scale=20.0, size=sim.na)
        sim.set_state(q, v)
        sim.mj_data.ctrl[:] = 0.0
        for name_j, value in zip(robot.joint_names, tau, strict=True):
            sim.mj_data.actuator(name_j).ctrl = value
        mujoco.mj_forward(mj, sim.mj_data)
        generalized = np.zeros(model.nv)
        generalized[robot.v_indices] = tau
        a = pin.aba(model, data, q, v, generalized)
        t, tdot_v = velocity_change(model, mj, q)
        expected = t @ a + tdot_v(v)
        np.testing.assert_allclose(
            sim.mj_data.qacc, expected, rtol=0, atol=1e-7 * np.abs(expected).max()
        )


def test_velocity_conversion_round_trips_and_matches_finite_differences(talos_sim, talos):
    sim, model = talos_sim, talos.model
    rng = np.random.default_rng(4)
    h = 1e-6
    for _ in range(10):
        q = random_configuration(model, rng)
        v = rng.normal(size=model.nv)
        qpos, qvel = sim.to_mujoco(q, v)
        back_q, back_v = sim.from_mujoco(qpos, qvel)
        np.testing.assert_allclose(back_q, q, atol=1e-15)
        np.testing.assert_allclose(back_v, v, atol=1e-13)
        # q(t) = q ⊕ t v: MuJoCo's own finite difference of its qpos is its qvel.
        before = sim.to_mujoco(pin.integrate(model, q, -h * v), v)[0]
        after = sim.to_mujoco(pin.integrate(model, q, h * v), v)[0]
        fd = np.zeros(sim.mj_model.nv)
        mujoco.mj_differentiatePos(sim.mj_model, fd, 2 * h, before, after)
        np.testing.assert_allclose(fd, qvel, atol=1e-6 * np.abs(qvel).max())
        # The base's linear velocity is ṗ in the world axes.
        np.testing.assert_allclose((after[:3] - before[:3]) / (2 * h), qvel[:3], atol=1e-6)


def test_set_state_and_state(talos):
    sim = TorqueSimulation(talos)
    rng = np.random.default_rng(5)
    q = random_configuration(talos.model, rng)
    v = rng.normal(size=talos.nv)
    sim.set_state(q, v)
    got_q, got_v = sim.state()
    np.testing.assert_allclose(got_q, q, atol=1e-15)
    np.testing.assert_allclose(got_v, v, atol=1e-13)
    data = talos.model.createData()
    np.testing.assert_allclose(sim.com(), pin.centerOfMass(talos.model, data, q), atol=1e-9)
    assert sim.mass == pytest.approx(pin.computeTotalMass(talos.model), rel=1e-12)
    pin.framesForwardKinematics(talos.model, data, q)
    sole = data.oMf[talos.model.getFrameId("left_sole_link")]
    assert sim.site_placement("left_sole_link").isApprox(sole, 1e-9)


def test_motors_sole_boxes_and_limits(talos_sim, talos):
    sim, mj, model = talos_sim, talos_sim.mj_model, talos.model
    assert sim.na == len(talos.joint_names) == mj.nu
    for i, name in enumerate(talos.joint_names):
        assert mj.joint(mj.actuator_trnid[i, 0]).name == name
        np.testing.assert_allclose(
            mj.actuator_ctrlrange[i], np.array([-1.0, 1.0]) * talos.effort_limits[i]
        )
        jid = mj.joint(name).id
        iv, iq = model.idx_vs[model.getJointId(name)], model.idx_qs[model.getJointId(name)]
        assert mj.dof_armature[mj.jnt_dofadr[jid]] == model.armature[iv]
        np.testing.assert_allclose(
            mj.jnt_range[jid], [model.lowerPositionLimit[iq], model.upperPositionLimit[iq]]
        )
    # The sole box is the bounding rectangle of the collision mesh's lowest vertices.
    geometry = pin.buildGeomFromUrdf(
        model, talos.urdf_path, pin.GeometryType.COLLISION, package_dirs=talos.package_dirs
    )
    for foot in FEET:
        box = sole_box_from_collision(talos, foot)
        frame = model.frames[model.getFrameId(foot)]
        cloud = []
        for obj in geometry.geometryObjects:
            if obj.parentJoint == frame.parentJoint:
                m = frame.placement.inverse() * obj.placement
                cloud.append(np.asarray(obj.geometry.vertices()) @ m.rotation.T + m.translation)
        cloud = np.vstack(cloud)
        bottom = cloud[:, 2].min()
        low = cloud[cloud[:, 2] < bottom + 0.005]
        center, half = np.asarray(box.center), np.asarray(box.half_size)
        np.testing.assert_allclose(center[:2] - half[:2], low[:, :2].min(axis=0), atol=1e-12)
        np.testing.assert_allclose(center[:2] + half[:2], low[:, :2].max(axis=0), atol=1e-12)
        assert center[2] - half[2] == pytest.approx(bottom, abs=1e-12)
        np.testing.assert_allclose(mj.geom(f"{foot}_box").size, half, atol=1e-15)
    # An explicit sole size.
    other = TorqueSimulation(
        talos, place_on_floor(talos, sole_size=(0.2, 0.1)), sole_size=(0.2, 0.1)
    )
    np.testing.assert_allclose(other.mj_model.geom("left_sole_link_box").size, [0.1, 0.05, 0.005])


def test_torques_are_clamped_to_the_effort_limits(talos):
    sim = TorqueSimulation(talos, place_on_floor(talos))
    tau = 2.0 * talos.effort_limits
    sim.step(tau)
    np.testing.assert_allclose(sim.mj_data.actuator_force, talos.effort_limits)
    free = TorqueSimulation(talos, place_on_floor(talos), effort_limits=False)
    free.step(tau)
    np.testing.assert_allclose(free.mj_data.actuator_force, tau)


def test_place_on_floor(talos):
    q = place_on_floor(talos, floor_height=0.3)
    sim = TorqueSimulation(talos, q, floor_height=0.3)
    lowest = np.inf
    for foot in FEET:
        geom = sim.mj_model.geom(f"{foot}_box").id
        corners = np.array([[sx, sy, -1.0] for sx in (-1, 1) for sy in (-1, 1)])
        pts = sim.mj_data.geom_xpos[geom] + (corners * sim.mj_model.geom_size[geom]) @ (
            sim.mj_data.geom_xmat[geom].reshape(3, 3).T
        )
        lowest = min(lowest, pts[:, 2].min())
    assert lowest == pytest.approx(0.3, abs=1e-12)


# --------------------------------------------------------------------------- standing


class StandingController:
    """Joint PD around q0 plus the static torques that put the weight on the two feet.

    g(q) = Sᵀτ + J_cᵀ f: the floating-base rows give the feet's wrenches f (least squares,
    the minimum-norm split), the actuated rows the torques; plain pinocchio/numpy.
    """

    def __init__(self, robot, q_ref, frequency=10.0, damping=1.0):
        self.model = robot.model
        self.data = self.model.createData()
        self.q_ref = q_ref
        self.act = np.asarray(robot.v_indices)
        self.act_q = np.asarray(robot.q_indices)
        self.base = np.setdiff1d(np.arange(self.model.nv), self.act)
        self.feet = [self.model.getFrameId(f) for f in FEET]
        # The same bandwidth for every joint: gains scaled by its inertia at q_ref.
        inertia = np.diag(pin.crba(self.model, self.data, q_ref))[self.act]
        omega = 2 * np.pi * frequency
        self.kp, self.kd = omega**2 * inertia, 2 * damping * omega * inertia

    def __call__(self, q, v):
        model, data = self.model, self.data
        g = pin.computeGeneralizedGravity(model, data, q)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jc = np.vstack([pin.getFrameJacobian(model, data, f, pin.LOCAL) for f in self.feet])
        f = np.linalg.lstsq(jc[:, self.base].T, g[self.base], rcond=None)[0]
        tau = g[self.act] - jc[:, self.act].T @ f
        return tau + self.kp * (self.q_ref[self.act_q] - q[self.act_q]) - self.kd * v[self.act]


def test_talos_stands_for_two_seconds(talos):
    # Turned and moved on the floor, so that the soles' axes are not the world's.
    q0 = talos.q0
    yaw = pin.Quaternion(pin.rpy.rpyToMatrix(0.0, 0.0, 0.6))
    q0[:2] = [0.3, -0.2]
    q0[3:7] = (yaw * pin.Quaternion(q0[3:7])).coeffs()
    q0 = place_on_floor(talos, q0)
    sim = TorqueSimulation(talos, q0)
    control = StandingController(talos, q0)
    weight = sim.mass * 9.81
    z0 = q0[2]
    start = time.perf_counter()
    steps = int(round(2.0 / sim.timestep))
    for k in range(steps):
        q, v = sim.state()
        sim.step(control(q, v))
        if k % 10 == 9:
            contact = sim.feet_in_contact()
            assert all(contact.values()), (sim.time, contact)
            wrenches = sim.foot_wrenches()
            # The floor's net wrench in the world axes, its moment about the CoM.
            force, moment, com = np.zeros(3), np.zeros(3), sim.com()
            for foot in FEET:
                sole = sim.site_placement(foot)
                f, m = sole.rotation @ wrenches[foot][:3], sole.rotation @ wrenches[foot][3:]
                force += f
                moment += np.cross(sole.translation - com, f) + m
            if sim.time > 0.2:  # after the first settling into the soft contacts
                # Static: the floor carries the weight, under the CoM (a 1 mm lever at most).
                assert force[2] == pytest.approx(weight, rel=0.05), sim.time
                assert np.linalg.norm(force[:2]) < 0.01 * weight, sim.time
                assert np.linalg.norm(moment) < 1e-3 * weight, sim.time
            assert min(w[2] for w in wrenches.values()) > 0.1 * weight  # both feet carry
    elapsed = time.perf_counter() - start
    q, v = sim.state()
    assert sim.time == pytest.approx(2.0, abs=1e-9)
    assert z0 - q[2] < 0.01
    assert np.abs(v).max() < 0.05
    print(f"TALOS standing: {1e3 * elapsed / 2.0:.0f} ms of wall clock per simulated second")


# --------------------------------------------------------------------------- bad inputs


@pytest.mark.parametrize(
    "tau",
    [
        "size",
        "nan",
        "inf",
        "huge",
        "string",
    ],
)
def test_bad_torques_raise_before_stepping(talos, tau):
    sim = TorqueSimulation(talos, place_on_floor(talos))
    good = np.zeros(sim.na)
    values = {
        "size": np.zeros(sim.na + 1),
        "nan": np.where(np.arange(sim.na) == 3, np.nan, good),
        "inf": np.where(np.arange(sim.na) == 0, np.inf, good),
        "huge": np.where(np.arange(sim.na) == 5, 1e11, good),  # MuJoCo would zero it
        "string": "0",
    }[tau]
    before = (sim.time, sim.mj_data.qpos.copy(), sim.mj_data.qvel.copy(), sim.mj_data.ctrl.copy())
    with pytest.raises(InvalidInputError):
        sim.step(values)
    assert sim.time == before[0]
    np.testing.assert_array_equal(sim.mj_data.qpos, before[1])
    np.testing.assert_array_equal(sim.mj_data.qvel, before[2])
    np.testing.assert_array_equal(sim.mj_data.ctrl, before[3])


def test_a_diverging_step_raises_and_restores_the_state(talos):
    sim = TorqueSimulation(talos, place_on_floor(talos))
    q, v = sim.state()
    sim.step(np.zeros(sim.na))
    v = np.zeros(talos.nv)
    v[10] = 1e11  # beyond MuJoCo's bound: its step resets the state
    sim.set_state(q, v)
    t = sim.time
    with pytest.raises(NumericalError):
        sim.step(np.zeros(sim.na))
    got_q, got_v = sim.state()
    assert sim.time == t
    np.testing.assert_allclose(got_q, q, atol=1e-15)
    np.testing.assert_array_equal(got_v, v)


def test_joints_mujoco_cannot_mirror_are_refused():
    continuous = ARM_URDF.replace('name="j3" type="revolute"', 'name="j3" type="continuous"')
    robot = Robot(continuous)
    assert robot.model.joints[robot.model.getJointId("j3")].nq == 2  # cos, sin
    with pytest.raises(InvalidInputError, match="j3"):
        TorqueSimulation(robot, feet=())
    with pytest.raises(InvalidInputError, match="URDF file"):
        TorqueSimulation(Robot(ARM_URDF), feet=("l3",))  # no file to read the sole from


def test_bad_states_and_settings_raise(talos):
    sim = TorqueSimulation(talos, place_on_floor(talos))
    q, v = sim.state()
    for bad_q in (
        q[:-1],
        np.where(np.arange(q.size) == 10, np.nan, q),
        np.r_[q[:3], 2 * q[3:7], q[7:]],
    ):
        with pytest.raises(InvalidInputError):
            sim.set_state(bad_q, v)
    with pytest.raises(InvalidInputError):
        sim.set_state(q, np.full(talos.nv, np.inf))
    np.testing.assert_array_equal(sim.state()[0], q)
    for steps in (0, -1, 1.5, True):
        with pytest.raises(InvalidInputError):
            sim.step(np.zeros(sim.na), steps)
    with pytest.raises(InvalidInputError):
        TorqueSimulation(talos, timestep=0.0)
    with pytest.raises(InvalidInputError):
        TorqueSimulation(talos, integrator="verlet")
    with pytest.raises(InvalidInputError):
        TorqueSimulation(talos, stiffness=3.0)
    with pytest.raises(UnknownNameError):
        TorqueSimulation(talos, feet=("left_foot",))
    with pytest.raises(InvalidInputError):
        mjcf_from_robot(talos, sole_size=(0.2, -0.1))
    with pytest.raises(UnknownNameError):
        sim.site_placement("head")
