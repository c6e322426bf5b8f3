"""Running a scenario: :func:`run_scenario`, on the robot or, robot-free, on a stand-in.

A robot-free scenario runs on :class:`PointRobot`, whose configuration is ``q ∈ R^nv``
integrated as ``q + q̇·dt``; its linear tasks are recorded through :class:`LinearRecord`
(as error, the residual ``J q̇ − ė*``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _core
from ..exceptions import InvalidInputError
from ..plants import TrackingPlant
from ..runner import TIME_TOLERANCE, annotate_outcome, run_schedule
from .building import is_prismatic

if TYPE_CHECKING:
    from .loading import Scenario


class PointRobot:
    """A stand-in robot for scenarios without one: ``q`` in R^nv, ``q ⊕ v·dt = q + v·dt``.

    It lets :func:`smoothstack.runner.run_schedule` integrate and record a robot-free
    scenario exactly as a robot one (the linear tasks do not read ``q``).
    """

    free_flyer = False

    def __init__(self, nv: int, names: list[str], q0: np.ndarray) -> None:
        self.nq = self.nv = int(nv)
        self.name = "linear"
        self.joint_names = list(names)
        self.q_indices = self.v_indices = np.arange(nv, dtype=np.intp)
        self.lower_limits = np.full(nv, -np.inf)
        self.upper_limits = np.full(nv, np.inf)
        self.q0 = np.array(q0, dtype=np.float64)

    def update(self, q: Any) -> None:
        """Nothing to compute."""

    def integrate(self, q: Any, v: Any, dt: float = 1.0) -> np.ndarray:
        """Return ``q + v·dt``."""
        return np.asarray(q, dtype=np.float64) + np.asarray(v, dtype=np.float64) * float(dt)


class LinearRecord:
    """Records a linear task: its Jacobian, and as its error the residual ``J q̇ − ė*``.

    A linear task is a velocity target with no position error; its residual says how
    well the stack's last output realizes it (zero for a task on top of a feasible stack).
    """

    def __init__(self, task: Any, stack: Any) -> None:
        self._task = task
        self._stack = stack
        self.name = task.name
        self.dim = int(task.dim)

    def compute_jacobian(self) -> np.ndarray:
        """Return the constant ``J``, shape ``(dim, nv)``."""
        return np.array(self._task.J, dtype=np.float64)

    def compute_error(self) -> np.ndarray:
        """Return ``J q̇ − ė*`` for the stack's last ``q̇``, shape ``(dim,)``."""
        J = np.asarray(self._task.J)
        return J @ np.asarray(self._stack.qdot) - np.asarray(self._task.ref)


def run_scenario(
    scenario: Scenario,
    mode: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    rate: float | None = None,
    duration: float | None = None,
    label: str | None = None,
    settings: Mapping[str, Any] | None = None,
    servo: Any = None,
    **overrides: Any,
) -> Any:
    """Run a scenario with :func:`~smoothstack.runner.run_schedule` (robot-free: a PointRobot).

    A torque scenario runs through the same runner on its torque plant
    (:func:`smoothstack.scenario.torque.run_torque_scenario`).

    Args:
        scenario: A scenario from :func:`load_scenario` (or a torque scenario).
        mode: ``"smooth"`` or ``"classic"``; ``None`` keeps the file's.
        progress: Called as ``progress(k, N)`` after each step.
        rate: Control rate [Hz] replacing the file's.
        duration: Run length [s] replacing the file's; operations at or after it are
            left out (and listed in ``run.meta["skipped_operations"]``).
        label: Stored as ``run.meta["label"]``; defaults to the mode.
        settings: Stack settings replacing the file's (see :meth:`Scenario.build`), by
            name: the transitions' ``duration`` is given here, the keyword ``duration``
            being the run's length.
        servo: A :class:`smoothstack.tracking.ServoConfig`: the joints' PD servos track the
            run's q in the loop (:class:`smoothstack.plants.TrackingPlant`, a robot with
            joints of nq == nv beside its root; ``Tracking.from_run`` reads them back).
        **overrides: More stack settings, as keywords.

    Returns:
        The :class:`smoothstack.runner.Run`; ``meta`` holds the mode, the settings, the
        scenario and, for example-robot-data robots, ``robot`` (used by the replay and the
        tracking simulation).

    Raises:
        ScenarioError: Invalid overrides.
    """
    overrides = {**(settings or {}), **overrides}
    if scenario.formulation == "torque":  # the same runner, with the torque plant
        from .torque import run_torque_scenario

        if servo is not None:
            raise InvalidInputError("servo: a torque scenario's robot is already simulated")
        return run_torque_scenario(
            scenario, mode, progress, rate=rate, duration=duration, label=label, settings=overrides
        )
    rate_hz, length = scenario.run_length(rate, duration)
    robot, stack, tasks, _, q0, before_step = scenario.build_run(mode, **overrides)
    settings = scenario.settings(mode, **overrides)
    # Linear tasks are pushed as the core objects themselves, recorded through LinearRecord.
    linear = {n: t for n, t in tasks.items() if isinstance(t, _core.LinearTask)}
    record = {n: LinearRecord(t, stack) if n in linear else t for n, t in tasks.items()}
    schedule, skipped = [], []
    for e in scenario.timeline:
        op = e.operation(linear.get(e.task) if e.op in ("push", "insert") else None)
        if e.op == "replace" and e.other in linear:
            op = dataclasses.replace(op, other=linear[e.other])
        if e.t >= length - TIME_TOLERANCE:
            skipped.append(e.operation().as_dict())
        else:
            schedule.append(op)
    spec = scenario.robot_spec
    meta: dict[str, Any] = {
        "mode": settings["mode"],
        "label": label or settings["mode"],
        "scenario": str(scenario.path),
        "title": scenario.title,
        "settings": settings,
        "skipped_operations": skipped,
        "velocity_unit": "units of q per s",
    }
    if robot is not None:
        joints = [robot.model.joints[robot.joint_id(n)] for n in robot.joint_names]
        meta["velocity_unit"] = "rad/s, m/s" if any(map(is_prismatic, joints)) else "rad/s"
    if spec is not None:
        meta["robot" if spec.example else "urdf"] = spec.example or spec.urdf
    for key, meta_key in (("joint", "chest_joint"), ("velocity_task", "velocity_task")):
        if scenario.report.get(key):
            meta[meta_key] = scenario.report[key]
    runner_robot = robot if robot is not None else PointRobot(scenario.nv, scenario.variables, q0)
    plant = None
    if servo is not None:
        if robot is None:
            raise InvalidInputError("servo: the tracking needs a robot; this scenario has none")
        plant = TrackingPlant(robot, q0, rate_hz, servo)
    run = run_schedule(
        runner_robot,
        stack,
        record,
        schedule,
        rate=rate_hz,
        duration=length,
        q0=q0 if plant is None else None,  # (a plant starts from its own state)
        progress=progress,
        meta=meta,
        before_step=before_step,
        plant=plant,
    )
    run = annotate_outcome(run, stack)
    if stack.busy:
        run.meta["unfinished"] = [
            {"task": e.name, "state": e.state.value}
            for e in stack.active
            if e.state != _core.EntryState.ACTIVE
        ]
    return run
