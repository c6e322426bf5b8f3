r"""What the stack's output drives: the plants of :func:`smoothstack.runner.run_schedule`.

The runner's loop is the same for every formulation; the plant is what differs:

.. math::

    \text{measure } (q, v) \;\to\; u = \text{control}(t) \;\to\; \text{record} \;\to\;
    \text{advance}(u)

* :class:`KinematicPlant` (the velocity formulation): ``u = q̇ = stack.step(dt, q)``,
  integrated on the configuration manifold, ``q ← q ⊕ q̇ dt``.
* :class:`TrackingPlant`: the same, with the joints' PD servos tracking the integrated q on
  the fixed-base robot, in the loop (the paper's Section VI-B).
* :class:`TorquePlant` (the torque formulation): ``u = x = (v̇, f)`` of a
  :class:`smoothstack.torque.TorqueController` at the measured state, ``τ = T x + t``
  applied to a simulator (:class:`smoothstack.physics.TorqueSimulation`) for a whole number
  of physics steps. Its own operations (``release``, ``make``, ``target``) go to the
  controller; it records the torques, the commanded and measured contact forces, the CoM and
  the base height, and it stops the run when the robot falls or the simulation diverges.

A plant has ``q``, ``accepts`` (the operations of its formulation), ``operations`` (those it
applies itself; the runner requests the others from the stack), ``signals``
(name → width of the per-step arrays it records; 0 for a scalar), and the methods
``apply(op, t)``, ``control(stack, t, dt)``, ``advance(u, dt) -> bool`` (False: stop),
``record()`` (this step's signals) and ``outcome()`` (what goes into ``Run.meta``).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from .exceptions import NumericalError
from .stack import OPERATIONS

#: The torque formulation's operations: the stack's (levels counted below the floating base
#: and the contacts), contact changes and reference motions (:meth:`TorqueController.apply`).
TORQUE_OPERATIONS = ("push", "insert", "remove", "swap", "release", "make", "target")

__all__ = ["KinematicPlant", "TrackingPlant", "TorquePlant", "FALL_DROP", "TORQUE_OPERATIONS"]

#: A torque run counts as a fall when the base drops this much below its initial height [m].
FALL_DROP = 0.15


class KinematicPlant:
    """The velocity formulation: ``q ← q ⊕ q̇ dt`` on the robot's configuration manifold.

    Args:
        robot: Anything with ``integrate(q, v, dt)`` (a :class:`smoothstack.robot.Robot`).
        q0: The initial configuration (nq,).
    """

    formulation = "velocity"
    accepts = OPERATIONS
    operations: tuple[str, ...] = ()
    signals: dict[str, int] = {}

    def __init__(self, robot: Any, q0: np.ndarray) -> None:
        self.robot = robot
        self.q = np.array(q0, dtype=np.float64, copy=True)

    def apply(self, op: Any, t: float) -> None:  # pragma: no cover - refused by the runner
        """None of its own: the runner requests the stack's operations from the stack."""
        raise AssertionError(f"{op.op!r} is not an operation of the velocity formulation")

    def control(self, stack: Any, t: float, dt: float) -> np.ndarray:
        """``q̇ = stack.step(dt, q)`` (rad/s, m/s)."""
        return np.array(stack.step(dt, self.q), dtype=np.float64, copy=True)

    def advance(self, u: np.ndarray, dt: float) -> bool:
        """Integrates ``q̇`` over ``dt``; always goes on."""
        self.q = self.robot.integrate(self.q, u, dt)
        return True

    def record(self) -> dict[str, Any]:
        """No signal besides the state."""
        return {}

    def outcome(self) -> dict[str, Any]:
        """Nothing to add to the run's meta."""
        return {}


class TrackingPlant(KinematicPlant):
    """The paper's Section VI-B in the loop: the joints' PD servos track the integrated q.

    The reference q* is the integrated q; the robot is fixed-base (its root locked at q0).
    The kinematic plant, plus one servo period of
    :class:`smoothstack.tracking.ServoSimulation` per control step towards the joint part of
    the new q (the servo rate is the control rate). It records the servo's state before the
    period (``servo_q`` [rad], ``servo_v`` [rad/s]), the torques it commanded over it
    (``servo_tau`` [N·m]) and which were clipped (``servo_saturated``, 0 or 1): the same
    numbers as :func:`smoothstack.tracking.track` of the run afterwards (the last step's
    torques aside: that replay holds the last reference).

    Args:
        robot: A :class:`smoothstack.robot.Robot` (its ``model``, root first).
        q0: The initial configuration (nq,).
        rate: The control rate [Hz].
        config: A :class:`smoothstack.tracking.ServoConfig` (None: its defaults).
    """

    def __init__(self, robot: Any, q0: np.ndarray, rate: float, config: Any = None) -> None:
        from .tracking import ServoConfig, ServoSimulation

        super().__init__(robot, q0)
        self.servo = ServoSimulation(robot.model, self.q, rate, config or ServoConfig())
        n = len(self.servo.joint_names)
        self.signals = {f"servo_{k}": n for k in ("q", "v", "tau", "saturated")}
        self._row: dict[str, Any] = {}
        self.wall_time = 0.0  # in the servo simulation [s]

    def advance(self, u: np.ndarray, dt: float) -> bool:
        """Integrates q̇, then one servo period towards the new reference; always goes on."""
        self._row = {"servo_q": self.servo.q.copy(), "servo_v": self.servo.v.copy()}
        super().advance(u, dt)
        start = time.perf_counter()
        tau, clipped = self.servo.step(self.q[self.servo.indices])
        self.wall_time += time.perf_counter() - start
        self._row |= {"servo_tau": tau, "servo_saturated": clipped}
        return True

    def record(self) -> dict[str, Any]:
        """The servo's state before this step's period, its torques and clipped joints."""
        return self._row

    def outcome(self) -> dict[str, Any]:
        """The servo's settings and joints (``Run.meta["servo"]``)."""
        return {
            "servo": dataclasses.asdict(self.servo.config),
            "servo_joints": self.servo.joint_names,
            "servo_indices": [int(i) for i in self.servo.indices],
            "servo_wall_time": self.wall_time,
        }


class TorquePlant:
    """The torque formulation: a controller's torques on a simulated robot.

    Args:
        controller: A :class:`smoothstack.torque.TorqueController` (its ``stack`` is the one
            the runner steps).
        simulation: A :class:`smoothstack.physics.TorqueSimulation` at the initial state.
        substeps: Physics steps per control period (a whole number ≥ 1).
        fall_drop: The base drop below its initial height that counts as a fall [m].
    """

    formulation = "torque"
    # All of them: the controller counts levels below its floating base and contacts.
    accepts = operations = TORQUE_OPERATIONS

    def __init__(
        self, controller: Any, simulation: Any, substeps: int, fall_drop: float = FALL_DROP
    ) -> None:
        self.controller, self.sim, self.substeps = controller, simulation, int(substeps)
        dyn = controller.dynamics
        self.contacts = list(controller.contacts)
        self.signals = {"tau": dyn.na, "force": dyn.nf, "com": 3, "base_height": 0}
        self.signals |= {f"wrench:{c}": 6 for c in self.contacts}
        self.q, self.v = simulation.state()
        self.z0 = float(self.q[2])
        self.fall_drop = float(fall_drop)
        self.fell, self.fall_time, self.effort_excess = False, None, -np.inf
        self._row: dict[str, Any] = {}
        self._t = 0.0

    def apply(self, op: Any, t: float) -> None:
        """A stack operation, contact change or reference motion (``TorqueController.apply``)."""
        self.controller.apply(op, t)

    def control(self, stack: Any, t: float, dt: float) -> np.ndarray:
        """``x = (v̇, f)`` of the controller at the measured state (the runner's ``u``)."""
        self._t = t
        x, tau = self.controller.step(t, dt, self.q, self.v)
        nv = self.controller.dynamics.nv
        excess = float(self.controller.dynamics.effort_excess(tau))
        self.effort_excess = max(self.effort_excess, excess)
        self._row = {
            "tau": tau,
            "force": x[nv:],
            "com": self.sim.com(),
            "base_height": float(self.q[2]),
        }
        return x

    def advance(self, u: np.ndarray, dt: float) -> bool:
        """Applies the torques for a control period; False once the robot fell or diverged."""
        try:
            self.sim.step(self._row["tau"], self.substeps)
        except NumericalError:
            self.fell, self.fall_time = True, self._t
            return False
        wrenches = self.sim.foot_wrenches()
        frames = self.controller.contacts
        self._row |= {f"wrench:{c}": wrenches[frames[c]] for c in self.contacts}
        if self.q[2] < self.z0 - self.fall_drop:
            self.fell, self.fall_time = True, self._t
            return False
        self.q, self.v = self.sim.state()
        return True

    def record(self) -> dict[str, Any]:
        """This step's torques [N·m], forces [N, N·m], CoM [m], base height [m], wrenches."""
        return self._row

    def outcome(self) -> dict[str, Any]:
        """``fell``, ``fall_time`` [s], ``effort_excess`` [N·m] and the contacts' names."""
        return {
            "fell": self.fell,
            "fall_time": self.fall_time,
            "effort_excess": self.effort_excess,
            "contacts": self.contacts,
        }
