"""The controller's model is the robot's: the motors' inertia (armature) included (issue 22).

example-robot-data's loaders give a robot the armature I_r·n² of its SRDF's rotor parameters
(rotor inertia I_r, gear ratio n; TALOS: 0.1 kg·m² on 30 joints); the simulated robot
(:mod:`smoothstack.physics`) is built from that model. The C++ ``Robot`` reads the same
parameters, so ``InverseDynamics``' mass matrix and torques are those of the robot with its
motors. References: example-robot-data's own model and Pinocchio's crba, rnea and SRDF loader.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from example_robot_data import robots_loader

import smoothstack as ss
from smoothstack import _core
from smoothstack.exceptions import InvalidInputError

FEET = ("left_sole_link", "right_sole_link")
ROOT_SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "talos_torque.yaml"


@pytest.fixture(scope="module")
def talos():
    return ss.Robot.from_example("talos")


def random_state(robot, seed):
    rng = np.random.default_rng(seed)
    q = robot.integrate(robot.q0, rng.uniform(-0.3, 0.3, robot.nv), 1.0)
    return q, rng.uniform(-1.0, 1.0, robot.nv)


def crba(model, q):
    M = pin.crba(model, model.createData(), q)
    return np.triu(M) + np.triu(M, 1).T


def check_model_agrees(robot, reference, seeds=(1, 2)):
    """Armature and mass matrix (every inertia, armature on the diagonal) at random states."""
    np.testing.assert_array_equal(robot.armature, reference.armature)
    dyn = ss.InverseDynamics(robot)
    for seed in seeds:
        q, v = random_state(robot, seed)
        dyn.compute(q, v)
        M = crba(reference, q)
        scale = max(1.0, np.abs(M).max())
        np.testing.assert_allclose(dyn.mass_matrix, M, rtol=0, atol=1e-10 * scale)


def test_talos_is_the_loaders_robot(talos):
    # Robot.model is example-robot-data's own model (its armature from Pinocchio's SRDF
    # loader), which the C++ model must equal; every other robot: tests/python/test_robots.py.
    reference = robots_loader.ROBOTS["talos"]().robot.model
    assert talos.model.nq == reference.nq
    check_model_agrees(talos, reference, seeds=(1, 2, 3))


def test_talos_has_its_motors(talos):
    a = np.asarray(talos.armature)
    assert a.shape == (talos.nv,) and not a.flags.writeable
    assert np.all(a[:6] == 0.0)
    grippers = [i for i, n in enumerate(talos.joint_names) if n.startswith("gripper")]
    actuated = a[talos.v_indices]
    np.testing.assert_allclose(np.delete(actuated, grippers), 0.1, rtol=1e-12)
    assert np.all(actuated[grippers] == 0.0)


def test_a_robot_of_files_reads_the_srdf_as_pinocchio_does(talos):
    srdf = talos.srdf_path
    reference = pin.buildModelFromUrdf(talos.urdf_path, pin.JointModelFreeFlyer())
    pin.loadRotorParameters(reference, srdf, False)  # adds I_r n² to the armature (Pinocchio 4)
    robot = ss.Robot.from_urdf(talos.urdf_path, free_flyer=True, srdf=srdf)
    check_model_agrees(robot, reference)
    np.testing.assert_array_equal(robot.model.armature, reference.armature)
    # The SRDF as XML text: the same.
    with open(srdf, encoding="utf-8") as f:
        text = f.read()
    robot = ss.Robot(talos.urdf_path, srdf=text, free_flyer=True)
    check_model_agrees(robot, reference, seeds=(3,))
    # Without the rotor parameters, no armature.
    bare = ss.Robot(talos.urdf_path, srdf=srdf, free_flyer=True, rotor_parameters=False)
    assert np.all(bare.armature == 0.0) and np.all(bare.model.armature == 0.0)


def test_a_given_armature_replaces_the_srdfs_everywhere(talos):
    na = len(talos.v_indices)
    each = np.linspace(0.01, 0.3, na)
    for given, expected in ((0.25, np.full(na, 0.25)), (each, each), (list(each), each)):
        robot = ss.Robot.from_example("talos", armature=given)
        np.testing.assert_array_equal(robot.armature[talos.v_indices], expected)
        assert np.all(robot.armature[:6] == 0.0)
        check_model_agrees(robot, robot.model, seeds=(4,))  # the simulated robot has it too
    # The example-robot-data model of the other robots is not changed.
    np.testing.assert_allclose(talos.model.armature[talos.v_indices][0], 0.1)
    robot = ss.Robot.from_urdf(talos.urdf_path, free_flyer=True, srdf=talos.srdf_path, armature=0)
    assert np.all(robot.armature == 0.0) and np.all(robot.model.armature == 0.0)


@pytest.mark.parametrize(
    "armature",
    [
        np.nan,
        -0.1,
        np.inf,
        "0.1",
        True,
        [0.1, 0.2],
        np.zeros(33),
        np.zeros((32, 1)),
        np.full(32, -1.0),
        [0.1] * 31 + [np.nan],
        [],
    ],
)
def test_a_bad_armature_is_refused(talos, armature):
    with pytest.raises(InvalidInputError, match="armature"):
        ss.Robot(talos.urdf_path, srdf=talos.srdf_path, free_flyer=True, armature=armature)
    with pytest.raises(InvalidInputError, match="armature"):
        ss.Robot.from_example("ur5", armature=armature)


def test_rotor_parameters_must_be_a_flag(talos):
    with pytest.raises(InvalidInputError, match="rotor_parameters"):
        ss.Robot(talos.urdf_path, srdf=talos.srdf_path, free_flyer=True, rotor_parameters="no")


@pytest.mark.parametrize(
    "name, given", [("talos", None), ("solo12", None), ("ur5", None), ("talos", 0.03)]
)
def test_the_simulated_robot_has_the_controllers_armature(name, given):
    from smoothstack.physics import TorqueSimulation

    robot = ss.Robot.from_example(name, armature=given)
    feet = FEET if name == "talos" else ()
    sim = TorqueSimulation(robot, feet=feet)
    mj = sim.mj_model
    for joint in robot.joint_names:
        iv = robot.joint_v_index(joint)
        assert mj.dof_armature[mj.jnt_dofadr[mj.joint(joint).id]] == robot.armature[iv], joint
    if robot.free_flyer:
        assert np.all(mj.dof_armature[:6] == 0.0)


def test_commanded_torques_are_the_simulated_robots_inverse_dynamics(talos):
    # Regression (issue 22): TALOS on two feet with a 3D CoM task and a head task, the torques
    # of InverseDynamics against the rnea of the simulated robot's own model (example-robot-
    # data's, the one MuJoCo is built from): they missed I_a v̇, 13 N·m on the head.
    robot, model = talos, talos.model
    dyn = ss.InverseDynamics(robot)
    for foot in FEET:
        dyn.add_contact(foot, foot)
    q, v = random_state(robot, 5)
    q = robot.integrate(robot.q0, 0.1 * robot.difference(robot.q0, q), 1.0)
    v *= 0.1
    dyn.compute(q, v)
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    head = np.array(data.oMf[model.getFrameId("head_2_link")])
    head[:3, :3] = head[:3, :3] @ pin.rpy.rpyToMatrix(0.0, 0.3, 0.4)  # a turn of the head
    com = pin.centerOfMass(model, data, q) + np.array([0.02, -0.03, -0.02])
    stack = _core.Stack(dyn.nx, mode="classic", damping=1e-6)
    tasks = [
        ss.FloatingBaseTask("base", dyn),
        *(ss.ContactTask(f, dyn, f) for f in FEET),
        ss.ComAccelerationTask("com", dyn, position=com, kp=40.0, kd=13.0),
        ss.FrameAccelerationTask(
            "head", dyn, "head_2_link", ss.FrameAccelerationTarget(head, kp=60.0, kd=16.0)
        ),
        ss.PostureAccelerationTask("posture", dyn, kp=10.0, kd=6.0),
        ss.ForceRegularisationTask("forces", dyn),
    ]
    for task in tasks:
        stack.push(task)
    x = stack.step(1e-3)
    vdot, f = x[: robot.nv], x[robot.nv :]
    assert np.abs(vdot[robot.v_indices]).max() > 1.0  # the head and the legs accelerate
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    Jc = np.vstack(
        [pin.getFrameJacobian(model, data, model.getFrameId(ft), pin.LOCAL) for ft in FEET]
    )
    tau = pin.rnea(model, data, q, v, vdot) - Jc.T @ f
    # The floating base is unactuated: its rows are zero for the model the robot simulates.
    weight = pin.computeTotalMass(model) * 9.81
    assert np.abs(tau[:6]).max() < 1e-8 * weight
    np.testing.assert_allclose(dyn.torque(x), tau[robot.v_indices], rtol=0, atol=1e-8 * weight)


def test_a_torque_scenario_gives_the_robot_its_armature(tmp_path, monkeypatch):
    pytest.importorskip("yaml")
    from smoothstack.scenario import torque

    text = ROOT_SCENARIO.read_text()
    assert "\nrobot: talos\n" in text
    for given, expected in (("0.05", 0.05), ("[" + ", ".join(["0.2"] * 32) + "]", (0.2,) * 32)):
        path = tmp_path / "armature.yaml"
        path.write_text(
            text.replace("\nrobot: talos\n", f"\nrobot: {{name: talos, armature: {given}}}\n")
        )
        sc = torque.load_torque_scenario(path)
        assert (sc.robot_name, sc.armature) == ("talos", expected)
        # The run builds its robot (the simulated one and the controller's) with it.
        seen = {}

        def from_example(name, seen=seen, **kwargs):
            seen.update(kwargs, name=name)
            raise RuntimeError("stop here")

        monkeypatch.setattr(ss.Robot, "from_example", staticmethod(from_example))
        with pytest.raises(RuntimeError, match="stop here"):
            torque.run_torque_scenario(sc, "smooth")
        monkeypatch.undo()
        assert seen == {"name": "talos", "armature": expected}
    assert torque.load_torque_scenario(ROOT_SCENARIO).armature is None
