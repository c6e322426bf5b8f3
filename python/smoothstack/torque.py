r"""The torque-level stack of a standing robot: :class:`TorqueController`.

Once per control step, at the measured state:

.. math::

    \text{compute}(q, v) \;\to\; x = (\dot v, f) = \text{stack.step}(dt) \;\to\;
    \tau = T x + t \;\to\; \text{robot}

The stack is the one :class:`smoothstack.Stack` over ``nx = nv + nf`` variables:

* level 0: the floating-base rows of the dynamics (:class:`FloatingBaseTask`), then one level
  per contact, rigid (:class:`ContactTask`) or released (:class:`ZeroForceTask`: no force);
* the user's acceleration tasks (CoM, frames, posture), scheduled with the same operations
  as the velocity stack: ``push``, ``insert``, ``remove``, ``swap`` (levels counted below the
  floating base and the contacts);
* the contact changes ``release`` and ``make``: :meth:`Stack.replace` of the contact's level,
  so the contact force goes continuously to (or from) zero over the transition;
* reference motions ``target`` (a minimum-jerk move of a task's target: smooth by itself);
* last: the force regularisation towards the weight's share of each sole, then the minimum
  norm.

Classic mode applies every operation at once, as the other libraries do: the torques jump.
The controller is library code (numpy and Pinocchio); the application runs it on a robot
simulated in MuJoCo through :class:`smoothstack.plants.TorquePlant` and
:func:`smoothstack.runner.run_schedule`, from a torque scenario file
(:mod:`smoothstack.scenario.torque`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from . import _core
from .exceptions import InvalidInputError, UnknownNameError
from .plants import TORQUE_OPERATIONS

__all__ = ["TORQUE_TASK_TYPES", "TorqueTaskSpec", "TorqueController"]

#: The acceleration tasks a :class:`TorqueTaskSpec` describes.
TORQUE_TASK_TYPES = ("com", "frame", "relative_frame", "posture")


@dataclass(frozen=True)
class TorqueTaskSpec:
    """An acceleration task of the controller: its type, gains and target (SI units, rad).

    Args:
        name: The task's name in the stack.
        type: One of :data:`TORQUE_TASK_TYPES`.
        kp: Stiffness [1/s²]; kd: damping gain [1/s].
        damping: Its level's damping (None: the stack's).
        frame: ``frame`` and ``relative_frame``: the frame (A) of the task.
        reference_frame: ``relative_frame``: the frame B that A's pose is given in.
        mask: Of a frame task, 6 booleans (x, y, z, then the rotations); () is all six.
        offset: The target's position from the pose at the initial configuration [m].
        rotation: The target's rotation from it, roll-pitch-yaw [rad].
    """

    name: str
    type: str
    kp: float
    kd: float
    damping: float | None = None
    frame: str | None = None
    reference_frame: str | None = None
    mask: tuple[bool, ...] = ()
    offset: tuple[float, ...] = (0.0, 0.0, 0.0)
    rotation: tuple[float, ...] = (0.0, 0.0, 0.0)


def _rpy(rpy: Sequence[float]) -> np.ndarray:
    return pin.rpy.rpyToMatrix(*[float(a) for a in rpy])


class _ReferenceMove:
    """A move of a 3-vector from a to b over [t0, t0 + T] along the core's quintic profile.

    The minimum-jerk move: C2, at rest (zero velocity and acceleration) at both ends.
    """

    def __init__(self, a: np.ndarray, b: np.ndarray, t0: float, T: float) -> None:
        self.a, self.b, self.t0, self.T = a, b, t0, max(T, 1e-9)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at t [s] (units of a and b, per s, per s²)."""
        s = (t - self.t0) / self.T
        p, dp, ddp = (_core.profile_derivative("quintic", s, k) for k in (0, 1, 2))
        d = self.b - self.a
        return self.a + p * d, (dp / self.T) * d, (ddp / self.T**2) * d


class TorqueController:
    """The torque-level stack of a robot standing on its contacts: dynamics, tasks and stack.

    Args:
        robot: The robot (a :class:`smoothstack.robot.Robot` with a free flyer and the
            contact frames).
        q0: The initial configuration (nq,): the targets are given from its poses.
        contacts: name -> frame of each rigid 6D contact (all held at the start).
        tasks: The acceleration tasks that operations may push (name -> spec).
        settings: Stack settings (``duration``, ``profile``, ``damping``, ``strategy``,
            ``skip_compatible``, ``mode``); the defaults: a 0.3 s transition, damping 1e-6.
        mode: ``"smooth"`` or ``"classic"``, replacing ``settings["mode"]`` (None keeps it).

    Raises:
        InvalidInputError: No contact, or a task spec of an unknown type.
        UnknownNameError: A contact or task frame the robot does not have.
    """

    def __init__(
        self,
        robot: Any,
        q0: np.ndarray,
        contacts: Mapping[str, str],
        tasks: Mapping[str, TorqueTaskSpec],
        settings: Mapping[str, Any] | None = None,
        mode: str | None = None,
    ) -> None:
        if not contacts:
            raise InvalidInputError("a torque controller needs at least one contact")
        for spec in tasks.values():
            if spec.type not in TORQUE_TASK_TYPES:
                raise InvalidInputError(
                    f"task {spec.name!r}: type {spec.type!r}, expected one of {TORQUE_TASK_TYPES}"
                )
        self.robot, self.contacts, self.specs = robot, dict(contacts), dict(tasks)
        dyn = _core.InverseDynamics(robot)
        for name, frame in self.contacts.items():
            dyn.add_contact(name, frame, _core.ContactType.FRAME_6D)
        self.weight = float(sum(inertia.mass for inertia in robot.model.inertias)) * 9.81
        self.dynamics = dyn
        options = {"duration": 0.3, "damping": 1e-6, **(settings or {})}
        if mode is not None:
            options["mode"] = mode
        self.stack = _core.Stack(dyn.nx, **options)
        model = robot.model
        data = model.createData()
        fid = model.getFrameId
        pin.framesForwardKinematics(model, data, q0)
        self.com0 = pin.centerOfMass(model, data, q0).copy()
        self.soles = [data.oMf[fid(f)].translation.copy() for f in self.contacts.values()]
        self.tasks: dict[str, Any] = {}
        self.targets: dict[str, Any] = {}
        for spec in self.specs.values():
            self.tasks[spec.name] = self._task(spec, data, q0)
        # Level 0 and the contacts are exact (damping 0 in their constructors); each contact
        # has its released twin for `release`.
        self.base = _core.FloatingBaseTask("floating_base", dyn)
        self.rigid = {c: _core.ContactTask(f"contact:{c}", dyn, c) for c in self.contacts}
        self.free = {c: _core.ZeroForceTask(f"released:{c}", dyn, c) for c in self.contacts}
        self.regularisation = _core.ForceRegularisationTask("force_regularisation", dyn)
        for task in (self.base, *self.rigid.values(), self.regularisation):
            self.stack.push(task, 0.0)
        self.first_user_level = 1 + len(self.contacts)
        self.moves: dict[str, _ReferenceMove] = {}

    def _task(self, spec: TorqueTaskSpec, data: Any, q0: np.ndarray) -> Any:
        dyn, model = self.dynamics, self.robot.model
        if spec.type == "com":
            com = self.targets[spec.name] = self.com0 + np.asarray(spec.offset)
            task = _core.ComAccelerationTask(spec.name, dyn, com, spec.kp, spec.kd)
        elif spec.type in ("frame", "relative_frame"):
            frames = [spec.frame] + ([spec.reference_frame] if spec.reference_frame else [])
            for frame in frames:
                if not model.existFrame(frame):
                    raise UnknownNameError(f"task {spec.name!r}: no frame {frame!r}")
            M0 = data.oMf[model.getFrameId(spec.frame)]
            kind = _core.FrameAccelerationTask
            if spec.type == "relative_frame":  # the pose of A in B at q0, offset in B's axes
                M0 = data.oMf[model.getFrameId(spec.reference_frame)].actInv(M0)
                kind = _core.RelativeFrameAccelerationTask
            T = pin.SE3(M0.rotation @ _rpy(spec.rotation), M0.translation + np.asarray(spec.offset))
            target = _core.FrameAccelerationTarget(T.homogeneous, kp=spec.kp, kd=spec.kd)
            task = kind(spec.name, dyn, *frames, target, list(spec.mask or (True,) * 6))
            self.targets[spec.name] = T
        else:
            task = _core.PostureAccelerationTask(spec.name, dyn, q0, spec.kp, spec.kd)
        if spec.damping is not None:
            task.damping = spec.damping
        return task

    def _user_count(self) -> int:
        return len(self.stack.order) - self.first_user_level - 1

    def apply(self, op: Any, t: float) -> None:
        """Requests one operation (the stack applies it at its next step).

        Args:
            op: A :class:`smoothstack.runner.Operation` of :data:`TORQUE_OPERATIONS`: ``push``
                and ``insert`` (``task`` by name, ``level`` counted below the floating base
                and the contacts), ``remove`` and ``swap`` (``task``, ``other``), ``release``
                and ``make`` (``name``: the contact), ``target`` (``task``, ``offset`` [m],
                ``over`` [s]).
            t: The time of the request [s] (a ``target`` move starts then).

        Raises:
            InvalidInputError: Another operation. UnknownNameError: an unknown task or
                contact (the stack refuses what it refuses, with its own error).
        """
        s, d = self.stack, op.duration
        task, kind = op.target_name, op.op
        if kind not in TORQUE_OPERATIONS:
            raise InvalidInputError(f"{kind!r}: expected one of {TORQUE_OPERATIONS}")
        if kind in ("release", "make") and task not in self.contacts:
            raise UnknownNameError(f"{kind}: no contact {task!r}; contacts: {list(self.contacts)}")
        if kind in ("push", "insert", "target") and task not in self.tasks:
            raise UnknownNameError(f"{kind}: no task {task!r}; tasks: {list(self.tasks)}")
        if kind == "push":
            s.insert(self.tasks[task], self.first_user_level + self._user_count(), d)
        elif kind == "insert":
            level = min(int(op.level), self._user_count())
            s.insert(self.tasks[task], self.first_user_level + level, d)
        elif kind == "remove":
            s.remove(task, d)
        elif kind == "swap":
            s.swap(task, str(op.other), d)
        elif kind == "release":
            s.replace(f"contact:{task}", self.free[task], d)
        elif kind == "make":
            s.replace(f"released:{task}", self.rigid[task], d)
        else:  # target: a minimum-jerk move of the task's target position
            now = self.targets[task]
            start = now if self.specs[task].type == "com" else now.translation
            if task in self.moves:  # from where the move under way is
                start = self.moves[task](t)[0]
            self.moves[task] = _ReferenceMove(start, start + np.asarray(op.offset), t, op.over)

    def force_references(self, com: np.ndarray) -> None:
        """Sets each sole's share of the weight as its force reference.

        The lever rule along the segment between two soles (the CoM target projected on it),
        as vertical forces with no moment; an even share for another number of contacts. It is
        a continuous function of the CoM target, so the references never jump; a released
        contact's does not count (its force is held at zero above the regularisation).
        """
        shares = np.full(len(self.soles), 1.0 / len(self.soles))
        if len(self.soles) == 2:
            a, b = self.soles[0][:2], self.soles[1][:2]
            s = float(np.clip(np.dot(com[:2] - b, a - b) / np.dot(a - b, a - b), 0.0, 1.0))
            shares = np.array([s, 1.0 - s])
        for name, share in zip(self.contacts, shares, strict=False):
            self.dynamics.set_force_reference(name, np.r_[0.0, 0.0, share * self.weight, 0, 0, 0])

    def references(self, t: float) -> None:
        """The tasks' targets at time t (the reference motions under way)."""
        for name, move in list(self.moves.items()):
            p, dp, ddp = move(t)
            task, spec = self.tasks[name], self.specs[name]
            if spec.type == "com":
                task.set_target(p, dp, ddp)
                self.targets[name] = p
            else:
                R = self.targets[name].rotation
                T = self.targets[name] = pin.SE3(R, p)
                v, a = np.r_[R.T @ dp, 0, 0, 0], np.r_[R.T @ ddp, 0, 0, 0]  # in the target's axes
                task.target = _core.FrameAccelerationTarget(T.homogeneous, v, a, spec.kp, spec.kd)
            if t >= move.t0 + move.T:
                del self.moves[name]
        coms = [self.targets[n] for n, sp in self.specs.items() if sp.type == "com"]
        self.force_references(np.asarray(coms[0] if coms else self.com0))

    def step(
        self, t: float, dt: float, q: np.ndarray, v: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """One control cycle at the measured state (q (nq,), v (nv,)): returns (x, tau).

        The operations requested by :meth:`apply` take effect in this step.
        """
        self.references(t)
        self.dynamics.compute(q, v)
        x = np.asarray(self.stack.step(dt))
        return x, np.asarray(self.dynamics.torque(x))
