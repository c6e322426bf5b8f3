"""Run a schedule of stack operations on a robot and record what happened.

The runner is generic: it knows nothing about a particular robot, task set or
experiment. At each control step ``k`` (time ``t = k / rate``) it applies the
operations that are due, asks the stack for ``q̇`` at the current ``q``, records
the state and integrates ``q`` on the robot's configuration manifold::

    for k in range(N):
        apply operations with time <= t_k
        qdot = stack.step(1 / rate, q)
        record(t_k, q, qdot, task errors, task velocities J·qdot, stack content)
        q = robot.integrate(q, qdot, 1 / rate)

What the stack's output drives is a plant (:mod:`smoothstack.plants`): the kinematic one
above by default, or a torque-controlled robot in a simulator (the torque formulation,
``u = x = (v̇, f)``, whose torques and contact forces go into :attr:`Run.signals`). The
resulting :class:`Run` holds plain numpy arrays and can be saved with :meth:`Run.save_npz`
and read back with :meth:`Run.load_npz`.
"""

from __future__ import annotations

import json
import time as _time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from .exceptions import InvalidInputError, UnknownTaskError
from .stack import OPERATIONS

__all__ = [
    "OPERATIONS",
    "OPERATION_FIELDS",
    "PLANT_OPERATIONS",
    "STATES",
    "Operation",
    "Run",
    "MAX_RECORD_BYTES",
    "TIME_TOLERANCE",
    "annotate_outcome",
    "apply_operation",
    "record_bytes",
    "run_schedule",
]

#: Codes of the per-step level states stored in :attr:`Run.state` (index = code): "absent",
#: then the names of :class:`smoothstack._core.EntryState` in their order (saved runs keep them).
STATES = ("absent", *(s.value for s in _core.EntryState))

#: Largest record a run may allocate (bytes): beyond it a run is refused before it starts.
MAX_RECORD_BYTES = 4_000_000_000

#: Times within this many seconds of a control instant count as due at that instant,
#: so that e.g. 0.5 s at 500 Hz lands on step 250 despite rounding.
TIME_TOLERANCE = 1e-9

#: What each of :data:`OPERATIONS` needs besides its time, and what it may have: (required,
#: optional) fields (also the keys of a scenario file's timeline entries).
OPERATION_FIELDS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "push": (("task",), ("duration",)),
    "insert": (("task", "level"), ("duration",)),
    "remove": (("task",), ("duration",)),
    "swap": (("task", "other"), ("duration",)),
    "move": (("task", "level"), ("duration",)),
    "clear": ((), ("duration",)),
    "replace": (("task", "other"), ("duration",)),
    # The torque plant's: a contact released or made (``name``: the contact), a task's target
    # moved by ``offset`` [m] over ``over`` [s] (a minimum-jerk reference motion).
    "release": (("name",), ("duration",)),
    "make": (("name",), ("duration",)),
    "target": (("task", "offset"), ("over",)),
}
#: The operations a plant applies (:mod:`smoothstack.plants`), not the stack.
PLANT_OPERATIONS = ("release", "make", "target")
_NEEDS = {
    "task": "a task",
    "level": "a level",
    "other": "the other task's name",
    "name": "a contact's name",
    "offset": "an offset [m]",
}

# How a Run's fields are stored by Run.save_npz (besides rate, saturation and meta).
_FLOATS = ("t", "q", "qdot", "step_time", "stack_time", "lower_limits", "upper_limits")
_INDICES = ("v_indices", "q_indices", "joint_nq", "joint_nv")
_JSON = ("task_names", "joint_names", "events", "operations")
_GROUPS = ("error", "task_velocity", "level", "state", "alpha", "clearance", "signals")


def clearance(task: Any) -> float | None:
    """How far an inequality task is from its bounds at its last update [m] (< 0: violated).

    ``CollisionTask``: its smallest distance minus the safety distance (inf: no pair in
    reach); ``FramePositionBoundTask``: the distance to the nearest bounded side of its box;
    ``ComPolygonTask``: to the nearest (shrunk) edge. ``None`` for any other task.
    """
    if isinstance(task, _core.CollisionTask):
        return float(task.smallest_distance - task.safety)
    if isinstance(task, _core.FramePositionBoundTask):
        lower, upper = task.position_bounds
        y = task.position
        sides = np.concatenate([y - lower, upper - y])
        return float(np.min(sides)) if sides.size else None
    if isinstance(task, _core.ComPolygonTask):
        return float(np.min(task.edge_distances))
    return None


@dataclass(frozen=True)
class Operation:
    """One request to the stack at a given time.

    Args:
        time: When the request is made (s, schedule time ``k / rate``).
        op: One of :data:`OPERATIONS` (the stack's request methods).
        task: For ``push``/``insert``: the task object or its key in the ``tasks``
            mapping given to :func:`run_schedule`. For the other operations, a task
            (or name) may be given instead of ``name``.
        name: The task named by ``remove``, ``swap`` (first task) and ``move``.
        other: The second task of a ``swap``; for ``replace``, the task (or its key in
            ``tasks``) that takes the level of ``name``.
        level: The target level of ``insert`` and ``move`` (0 = highest priority).
        duration: Transition duration (s); ``None`` uses the stack's default.
        offset: ``target``: the move of the task's target position [m], (3,).
        over: ``target``: the move's duration [s].
    """

    time: float
    op: str
    task: Any = None
    name: str | None = None
    other: str | None = None
    level: int | None = None
    duration: float | None = None
    offset: tuple[float, ...] | None = None
    over: float = 0.0

    def __post_init__(self) -> None:
        if self.op not in OPERATION_FIELDS:
            known = (*OPERATIONS, *PLANT_OPERATIONS)
            raise InvalidInputError(f"unknown operation {self.op!r}; expected one of {known}")
        if not np.isfinite(self.time) or self.time < 0.0:
            raise InvalidInputError(f"operation time must be finite and >= 0, got {self.time}")
        if self.offset is not None:
            offset = np.asarray(self.offset, dtype=np.float64)
            if offset.shape != (3,) or not np.all(np.isfinite(offset)):
                raise InvalidInputError(f"offset must be 3 finite numbers, got {self.offset!r}")
        if not (np.isfinite(self.over) and self.over >= 0.0):
            raise InvalidInputError(f"over must be finite and >= 0 s, got {self.over}")
        # push and insert need the task itself (or its key), the others a name.
        task = self.task if self.op in ("push", "insert") else self.target_name
        given = {
            "task": task,
            "level": self.level,
            "other": self.other,
            "name": self.name,
            "offset": self.offset,
        }
        for key in OPERATION_FIELDS[self.op][0]:
            if given[key] is None:
                raise InvalidInputError(f"{self.op!r} needs {_NEEDS[key]}")

    @property
    def target_name(self) -> str | None:
        """The name of the task the operation is about (``None`` for ``clear``)."""
        if self.name is not None:
            return str(self.name)
        if self.task is None:
            return None
        return self.task if isinstance(self.task, str) else str(self.task.name)

    def as_dict(self) -> dict[str, Any]:
        """Return a JSON-friendly description (the task by name)."""
        return {
            "time": float(self.time),
            "op": self.op,
            "task": self.target_name,
            "other": self.other
            if self.other is None or isinstance(self.other, str)
            else self.other.name,
            "level": self.level,
            "duration": self.duration,
        } | ({"offset": list(self.offset), "over": self.over} if self.offset is not None else {})


@dataclass
class Run:
    """The record of one run of a schedule (all arrays over the ``N`` control steps).

    Attributes:
        t: Schedule time of each step (s), shape ``(N,)``.
        q: Configuration at the step, before integration, shape ``(N, nq)``.
        qdot: Stack output, shape ``(N, nu)``: ``q̇`` (rad/s, m/s; ``nu = nv``) in the
            velocity formulation, ``x = (v̇, f)`` in the torque formulation.
        task_names: Names of the recorded tasks (the ``tasks`` mapping and any other
            task seen in the stack).
        error: Task error ``e(q)`` of each task, name -> ``(N, dim)``, evaluated at every
            step whether or not the task is in the stack (``NaN`` for a task that could
            not be evaluated, e.g. one only known by name).
        task_velocity: ``J·u`` of each task (``u`` the stack output), name -> ``(N, dim)``,
            ``NaN`` when the task is not in the stack.
        level: Level of each task in the computed stack, name -> ``(N,)`` int, ``-1``
            when absent.
        state: State code (index in :data:`STATES`) of each task, name -> ``(N,)`` int.
        alpha: Weight of each task's contribution (eq. 19's alpha), name -> ``(N,)``,
            ``0`` when absent.
        events: The stack's events as dicts (time, kind, task, other, level, duration).
        step_time: Wall time of each control step (s), task evaluation and
            ``stack.step`` included, shape ``(N,)``.
        stack_time: The stack's clock after each step (s), shape ``(N,)``.
        operations: The schedule, as dicts.
        rate: Control rate (Hz).
        joint_names: Names of the actuated joints.
        v_indices: Indices in ``qdot`` of the actuated joints' velocities.
        q_indices: Indices in ``q`` of the actuated joints' coordinates.
        lower_limits: Lower position limits over ``q[q_indices]``.
        upper_limits: Upper position limits over ``q[q_indices]``.
        joint_nq: Number of coordinates of each actuated joint in ``q[q_indices]`` (2 for
            a continuous joint stored as cos, sin); empty means one each.
        joint_nv: Number of velocities of each actuated joint in ``qdot[v_indices]``;
            empty means one each.
        saturation: Joints held at a bound of q̇ (the joint limits, or the stack's
            bounds) at each step, ``(N, nv)`` int8: +1 at the upper bound, -1 at the lower
            one, 0 free; empty for a run recorded without it.
        clearance: Of each inequality task (collision, frame bound, CoM polygon), how far it
            is from its bounds at each step (:func:`clearance`, m; < 0: violated), name ->
            ``(N,)``; evaluated whether or not the task is in the stack.
        signals: What the plant records besides the state (:mod:`smoothstack.plants`), name
            -> ``(N, width)`` or ``(N,)``: the torque formulation's ``tau`` (N·m), ``force``
            (the commanded contact forces, N and N·m), ``com`` (m), ``base_height`` (m) and
            ``wrench:<contact>`` (measured by the simulator); empty for a kinematic run.
        meta: Free-form JSON-serialisable description (mode, robot, parameters...).
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    task_names: list[str]
    error: dict[str, np.ndarray]
    task_velocity: dict[str, np.ndarray]
    level: dict[str, np.ndarray]
    state: dict[str, np.ndarray]
    alpha: dict[str, np.ndarray]
    events: list[dict[str, Any]]
    step_time: np.ndarray
    stack_time: np.ndarray
    operations: list[dict[str, Any]]
    rate: float
    joint_names: list[str] = field(default_factory=list)
    v_indices: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    q_indices: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    lower_limits: np.ndarray = field(default_factory=lambda: np.zeros(0))
    upper_limits: np.ndarray = field(default_factory=lambda: np.zeros(0))
    joint_nq: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    joint_nv: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    saturation: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), dtype=np.int8))
    clearance: dict[str, np.ndarray] = field(default_factory=dict)
    signals: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)

    # ------------------------------------------------------------------ derived
    @property
    def dt(self) -> float:
        """Control period (s)."""
        return 1.0 / self.rate

    @property
    def formulation(self) -> str:
        """``"velocity"`` or ``"torque"`` (``meta["formulation"]``; velocity if absent)."""
        return str(self.meta.get("formulation", "velocity"))

    @property
    def command(self) -> np.ndarray:
        """What the robot is sent at each step, ``(N, n)``: ``q̇``, or the torques ``tau``.

        A jump of the control law is a jump of this signal (``report.metrics``).
        """
        return self.signals["tau"] if self.formulation == "torque" else self.qdot

    @property
    def n_steps(self) -> int:
        """Number of control steps ``N``."""
        return int(self.t.shape[0])

    @property
    def in_stack(self) -> dict[str, np.ndarray]:
        """Whether each task is in the computed stack, name -> ``(N,)`` bool."""
        return {n: lv >= 0 for n, lv in self.level.items()}

    @property
    def error_norm(self) -> dict[str, np.ndarray]:
        """``‖e‖`` of each task, name -> ``(N,)``, ``NaN`` when not in the stack."""
        out = {}
        for n, e in self.error.items():
            norm = np.linalg.norm(e, axis=1) if e.shape[1] else np.zeros(e.shape[0])
            out[n] = np.where(self.level[n] >= 0, norm, np.nan)
        return out

    @property
    def joint_qdot(self) -> np.ndarray:
        """Velocities of the actuated joints only, shape ``(N, len(v_indices))``."""
        return self.qdot[:, self.v_indices] if self.v_indices.size else self.qdot

    @property
    def joint_q(self) -> np.ndarray:
        """Coordinates of the actuated joints only, shape ``(N, len(q_indices))``."""
        return self.q[:, self.q_indices] if self.q_indices.size else self.q

    def _sizes(self, sizes: np.ndarray, total: int) -> np.ndarray:
        """Per-joint sizes, one each when not recorded (runs saved before they were)."""
        if sizes.size == len(self.joint_names):
            return np.asarray(sizes, dtype=np.intp)
        if total == len(self.joint_names):
            return np.ones(len(self.joint_names), dtype=np.intp)
        raise InvalidInputError(
            f"the run has {len(self.joint_names)} joints over {total} coordinates but no "
            "per-joint sizes (joint_nq, joint_nv)"
        )

    @property
    def velocity_names(self) -> list[str]:
        """The name of each column of ``qdot``: the joint's, else ``v<i>`` (e.g. the base)."""
        names = [f"v{i}" for i in range(self.qdot.shape[1])]
        if not self.joint_names:
            return names
        nv = self._sizes(self.joint_nv, self.v_indices.size)
        owners = np.repeat(np.arange(len(self.joint_names)), nv)
        for col, j in zip(self.v_indices, owners, strict=True):
            names[int(col)] = self.joint_names[int(j)]
        return names

    def joint_velocity_column(self, joint: str) -> int:
        """The column of ``qdot`` of a 1-dof actuated joint."""
        names = self.velocity_names
        if names.count(joint) != 1:
            raise InvalidInputError(f"{joint!r} is not a 1-dof actuated joint of the run")
        return names.index(joint)

    def _limited_coordinates(self) -> np.ndarray:
        """Which coordinates of ``q[q_indices]`` are positions with finite limits (or empty)."""
        if self.lower_limits.size == 0 or not self.joint_names:
            return np.zeros(0, dtype=bool)
        nq = self._sizes(self.joint_nq, self.q_indices.size)
        nv = self._sizes(self.joint_nv, self.v_indices.size)
        keep = np.isfinite(self.lower_limits) & np.isfinite(self.upper_limits)
        keep &= self.upper_limits - self.lower_limits < 1e6
        start = 0
        for n_q, n_v in zip(nq, nv, strict=True):
            if n_q != n_v:
                keep[start : start + int(n_q)] = False
            start += int(n_q)
        return keep

    def limit_margin_over_time(self) -> np.ndarray:
        """Smallest distance to a position limit at each step (rad or m), shape ``(N,)``.

        Over the joints with finite limits whose coordinates are positions; negative: a
        violation; empty without limits.
        """
        keep = self._limited_coordinates()
        if not np.any(keep):
            return np.zeros(0)
        q = self.joint_q[:, keep]
        return np.minimum(q - self.lower_limits[keep], self.upper_limits[keep] - q).min(axis=1)

    def joint_limit_margin(self, moving_only: bool = True) -> dict[str, float]:
        """Smallest distance to a position limit over the run, per actuated joint (rad, m).

        Negative values are violations. Joints without finite limits are left out, and so
        are joints whose coordinates are not positions (a continuous joint's cos, sin).

        Args:
            moving_only: Leave out the joints that do not move (e.g. a gripper resting on
                its limit in the initial configuration).
        """
        keep = self._limited_coordinates()
        if keep.size == 0:
            return {}
        q = self.joint_q
        margin = np.minimum(q - self.lower_limits, self.upper_limits - q).min(axis=0)
        if moving_only:
            keep &= np.ptp(q, axis=0) > 1e-9
        out: dict[str, float] = {}
        start = 0
        for name, n_q in zip(
            self.joint_names, self._sizes(self.joint_nq, self.q_indices.size), strict=True
        ):
            coords = slice(start, start + int(n_q))
            start += int(n_q)
            if np.all(keep[coords]):
                out[name] = float(margin[coords].min())
        return out

    # ------------------------------------------------------------------ files
    def save_npz(self, path: str | Path) -> Path:
        """Write the run to a compressed ``.npz`` file.

        Arrays keep their names (``t``, ``q``, ``qdot``, ``step_time``...); per-task
        arrays are stored as ``error/<name>``, ``task_velocity/<name>``, ``level/<name>``,
        ``state/<name>``, ``alpha/<name>`` and ``clearance/<name>``; events, operations and
        metadata as JSON strings.

        Args:
            path: The file to write (``.npz`` is appended by numpy if missing).

        Returns:
            The path written.
        """
        path = Path(path)
        arrays: dict[str, Any] = {k: getattr(self, k) for k in _FLOATS}
        arrays.update({k: np.asarray(getattr(self, k), dtype=np.int64) for k in _INDICES})
        arrays["rate"] = np.float64(self.rate)
        arrays["saturation"] = np.asarray(self.saturation, dtype=np.int8)
        arrays.update({k: np.array(json.dumps(getattr(self, k))) for k in _JSON})
        arrays["meta"] = np.array(json.dumps(self.meta, default=_json_default))
        for group in _GROUPS:
            for name, arr in getattr(self, group).items():
                arrays[f"{group}/{name}"] = arr
        np.savez_compressed(path, **arrays)
        return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")

    @classmethod
    def load_npz(cls, path: str | Path) -> Run:
        """Read a run written by :meth:`save_npz`."""
        with np.load(path, allow_pickle=False) as f:
            groups: dict[str, dict[str, np.ndarray]] = {g: {} for g in _GROUPS}
            for key in f.files:
                group, sep, name = key.partition("/")
                if sep and group in groups:
                    groups[group][name] = f[key]
            return cls(
                **{k: f[k] for k in _FLOATS},
                **{k: json.loads(str(f[k])) for k in (*_JSON, "meta")},
                **{k: f[k].astype(np.intp) for k in ("v_indices", "q_indices")},
                # Runs saved before these were recorded have none.
                joint_nq=_int_array(f, "joint_nq"),
                joint_nv=_int_array(f, "joint_nv"),
                saturation=(
                    f["saturation"] if "saturation" in f.files else np.zeros((0, 0), np.int8)
                ),
                rate=float(f["rate"]),
                **groups,
            )


def _int_array(f: Any, key: str) -> np.ndarray:
    return f[key].astype(np.intp) if key in f.files else np.zeros(0, dtype=np.intp)


def _joint_sizes(robot: Any, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Coordinates and velocities of each named joint (one each without a model)."""
    model = getattr(robot, "model", None)
    if model is None:
        ones = np.ones(len(names), dtype=np.intp)
        return ones, ones.copy()
    joints = [model.joints[model.getJointId(n)] for n in names]
    return (
        np.array([j.nq for j in joints], dtype=np.intp),
        np.array([j.nv for j in joints], dtype=np.intp),
    )


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    return str(obj)


def apply_operation(stack: Any, op: Operation, tasks: Mapping[str, Any]) -> None:
    """Requests one of the stack's operations (``tasks``: name -> task, for names in ``op``).

    Raises:
        UnknownTaskError: ``op`` names a task to push that is not in ``tasks``; the stack's
            own errors for a request it refuses.
    """

    def resolve(task: Any) -> Any:
        if isinstance(task, str):
            if task not in tasks:
                raise UnknownTaskError(f"schedule names task {task!r}, not in the task mapping")
            return tasks[task]
        return task

    kw = {} if op.duration is None else {"duration": float(op.duration)}
    if op.op == "push":
        stack.push(resolve(op.task), **kw)
    elif op.op == "insert":
        stack.insert(resolve(op.task), int(op.level), **kw)
    elif op.op == "remove":
        stack.remove(op.target_name, **kw)
    elif op.op == "swap":
        stack.swap(op.target_name, str(op.other), **kw)
    elif op.op == "move":
        stack.move(op.target_name, int(op.level), **kw)
    elif op.op == "replace":
        stack.replace(op.target_name, resolve(op.other), **kw)
    else:  # clear
        stack.clear(**kw)


def record_bytes(n_steps: int, nq: int, nv: int, task_dims: Iterable[int]) -> int:
    """Memory the arrays of a :class:`Run` of ``n_steps`` steps take (bytes).

    Per step: ``q`` and ``q̇``, the step and stack times (float64), the saturated joints
    (int8 per velocity), and per task its error and velocity (float64 each), level
    (int16), state (int8) and alpha (float64).
    """
    dims = list(task_dims)
    per_step = 8 * (nq + nv + 2) + nv + sum(8 * 2 * d + 2 + 1 + 8 for d in dims)
    return int(n_steps) * per_step


def annotate_outcome(run: Run, stack: Any) -> Run:
    """Record in ``run.meta`` what a report shows of a run's outcome.

    ``final_stack``: the stack's levels at the end (names, level 0 first);
    ``joint_limit_margin``: the joint closest to a limit over the run, and by how much.
    """
    run.meta["final_stack"] = [e.name for e in stack.active]
    margins = run.joint_limit_margin()
    if margins:
        worst = min(margins, key=margins.get)
        run.meta["joint_limit_margin"] = {"joint": worst, "margin": margins[worst]}
    return run


def run_schedule(
    robot: Any,
    stack: Any,
    tasks: Mapping[str, Any],
    operations: Iterable[Operation],
    rate: float,
    duration: float,
    q0: Any = None,
    progress: Callable[[int, int], None] | None = None,
    meta: Mapping[str, Any] | None = None,
    before_step: Callable[[float], None] | None = None,
    plant: Any = None,
) -> Run:
    """Run a schedule of stack operations on a robot and record the motion.

    Args:
        robot: A :class:`smoothstack.robot.Robot` (``update``, ``integrate``, ``nq``,
            ``nv``...).
        stack: A :class:`smoothstack.Stack` (``push``... ``step(dt, q)``, ``active``,
            ``events``), normally empty at the start.
        tasks: The tasks to record, name -> task; operations may refer to them by
            name. Tasks that are not robot tasks only need ``name`` and ``dim``; their
            errors are recorded as ``NaN`` unless they have ``compute_error``.
        operations: The schedule; operations due at the same instant are applied in
            the given order (a stable sort by time).
        rate: Control rate (Hz), ``> 0``.
        duration: Length of the run (s); ``N = round(duration * rate)`` steps.
        q0: Initial configuration, shape ``(nq,)``; defaults to ``robot.q0`` (not with
            ``plant``, which starts from its own state).
        progress: Called as ``progress(k, N)`` after each step.
        meta: Extra JSON-serialisable description stored in :attr:`Run.meta`.
        before_step: Called as ``before_step(t)`` before each step, after the operations due
            at t [s] (the world's motion, e.g. a scenario's moving obstacles).
        plant: What the stack's output drives (:mod:`smoothstack.plants`); default a
            :class:`~smoothstack.plants.KinematicPlant` of ``robot`` from ``q0``. A plant
            that stops early (a torque-controlled robot that fell) ends the run there: the
            record then has fewer than ``N`` steps.

    Returns:
        The :class:`Run`.

    Raises:
        InvalidInputError: A bad rate, duration, configuration or operation.
    """
    rate = float(rate)
    if not np.isfinite(rate) or rate <= 0.0:
        raise InvalidInputError(f"rate must be > 0 Hz, got {rate}")
    if not np.isfinite(duration) or duration <= 0.0:
        raise InvalidInputError(f"duration must be > 0 s, got {duration}")
    if duration * rate > MAX_RECORD_BYTES:  # before int(): inf or 1e300 steps
        raise InvalidInputError(
            f"duration {duration:g} s at {rate:g} Hz is {duration * rate:.3g} control steps: "
            "too many to record; lower the rate or the duration"
        )
    dt = 1.0 / rate
    n = max(1, int(round(duration * rate)))
    from .plants import KinematicPlant

    if plant is not None and q0 is not None:
        raise InvalidInputError("q0 and plant: the plant starts from its own state; give one")
    if plant is None:
        q = np.array(robot.q0 if q0 is None else q0, dtype=np.float64, copy=True)
        if q.shape != (robot.nq,):
            raise InvalidInputError(f"q0 must have shape ({robot.nq},), got {q.shape}")
        plant = KinematicPlant(robot, q)
    ops = sorted(operations, key=lambda o: o.time)  # stable: same-time order kept
    for op in ops:
        if not isinstance(op, Operation):
            raise InvalidInputError(f"operations must be Operation objects, got {op!r}")
        if op.op not in plant.accepts:
            raise InvalidInputError(
                f"{op.op!r} is not an operation of the {plant.formulation} formulation; "
                f"expected one of {plant.accepts}"
            )

    tasks = dict(tasks)
    for op in ops:
        # Tasks pushed as objects are recorded too.
        if op.op in ("push", "insert") and not isinstance(op.task, str):
            tasks.setdefault(str(op.task.name), op.task)
    names = list(tasks)
    dims = {name: int(getattr(task, "dim", 0)) for name, task in tasks.items()}

    size = record_bytes(n, robot.nq, robot.nv, dims.values())
    if size > MAX_RECORD_BYTES:
        raise InvalidInputError(
            f"{n} control steps (duration {duration:g} s at {rate:g} Hz) would record "
            f"{size / 1e9:.1f} GB; at most {MAX_RECORD_BYTES / 1e9:g} GB: lower the rate or "
            "the duration"
        )
    nu = int(stack.nv)
    q_log = np.empty((n, robot.nq))
    qdot_log = np.empty((n, nu))
    step_time = np.empty(n)
    stack_time = np.empty(n)
    saturation = np.zeros((n, nu), dtype=np.int8)
    signals = {
        name: np.full((n, width) if width else n, np.nan) for name, width in plant.signals.items()
    }
    error: dict[str, np.ndarray] = {}
    velocity: dict[str, np.ndarray] = {}
    level: dict[str, np.ndarray] = {}
    state: dict[str, np.ndarray] = {}
    alpha: dict[str, np.ndarray] = {}
    clearances = {
        name: np.full(n, np.nan) for name, task in tasks.items() if clearance(task) is not None
    }

    def record(name: str, dim: int) -> None:
        """The arrays of one recorded task (error and velocity NaN, absent)."""
        error[name], velocity[name] = np.full((n, dim), np.nan), np.full((n, dim), np.nan)
        level[name], state[name] = np.full(n, -1, dtype=np.int16), np.zeros(n, dtype=np.int8)
        alpha[name] = np.zeros(n)

    for name in names:
        record(name, dims[name])
    state_code = {s: i for i, s in enumerate(STATES)}  # EntryState members are these str

    i_op, m = 0, n  # m: the steps recorded (fewer if the plant stops)
    for k in range(n):
        t = k * dt
        while i_op < len(ops) and ops[i_op].time <= t + TIME_TOLERANCE:
            if ops[i_op].op in plant.operations:  # e.g. a torque level's, counted below
                plant.apply(ops[i_op], t)  # its contacts
            else:
                apply_operation(stack, ops[i_op], tasks)
            i_op += 1
        if before_step is not None:
            before_step(t)

        q = plant.q
        start = _time.perf_counter()
        qdot = plant.control(stack, t, dt)
        step_time[k] = _time.perf_counter() - start
        stack_time[k] = float(stack.time)

        for sat in stack.saturation:
            saturation[k, sat.joint] = 1 if sat.side == "upper" else -1
        # Recording, outside the timed section. update() is cheap when the stack
        # already evaluated its robot tasks at this q.
        robot.update(q)
        present = set()
        for entry in stack.active:
            name = entry.name
            if name not in level:  # a task pushed outside the mapping (e.g. by a hook)
                names.append(name)
                dims[name] = 0
                record(name, 0)
            level[name][k] = entry.level
            state[name][k] = state_code[entry.state]
            alpha[name][k] = entry.weight
            present.add(name)
        for name in names:
            task = tasks.get(name)
            if isinstance(task, _core.RobotTask):
                # The stack's step computed the error and J of its tasks at this q: read the
                # state they keep. A task outside the stack is evaluated here.
                if name not in present:
                    task.update()
                error[name][k] = task.last_error
                if name in present:
                    velocity[name][k] = task.J @ qdot
            elif task is not None and hasattr(task, "compute_error"):
                error[name][k] = task.compute_error()
                if name in present:
                    velocity[name][k] = task.compute_jacobian() @ qdot
            elif name in present and isinstance(task, _core.DynamicsTask):
                velocity[name][k] = task.J @ qdot  # a torque-level task: J x (no error kept)
            if name in clearances:
                if name not in present:
                    task.update()  # (the stack's step updated those in it, at this q)
                clearances[name][k] = clearance(task)

        q_log[k] = q
        qdot_log[k] = qdot
        going = plant.advance(qdot, dt)
        for name, value in plant.record().items():
            signals[name][k] = value
        if progress is not None:
            progress(k, n)
        if not going:
            m = k + 1
            break

    # Plain str, int and float: the events go into the run's JSON.
    fields = ("time", "kind", "task", "other", "level", "duration")
    events = [{k: getattr(e, k) for k in fields} | {"kind": e.kind.value} for e in stack.events]
    joint_names = list(getattr(robot, "joint_names", []))
    joint_nq, joint_nv = _joint_sizes(robot, joint_names)

    def cut(groups: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {name: values[:m] for name, values in groups.items()}

    return Run(
        t=np.arange(m) * dt,
        q=q_log[:m],
        qdot=qdot_log[:m],
        task_names=names,
        error=cut(error),
        task_velocity=cut(velocity),
        level=cut(level),
        state=cut(state),
        alpha=cut(alpha),
        events=events,
        step_time=step_time[:m],
        stack_time=stack_time[:m],
        operations=[op.as_dict() for op in ops],
        rate=rate,
        joint_names=joint_names,
        v_indices=np.asarray(getattr(robot, "v_indices", np.zeros(0)), dtype=np.intp),
        q_indices=np.asarray(getattr(robot, "q_indices", np.zeros(0)), dtype=np.intp),
        lower_limits=np.asarray(getattr(robot, "lower_limits", np.zeros(0)), dtype=np.float64),
        upper_limits=np.asarray(getattr(robot, "upper_limits", np.zeros(0)), dtype=np.float64),
        joint_nq=joint_nq,
        joint_nv=joint_nv,
        saturation=saturation[:m],
        clearance=cut(clearances),
        signals=cut(signals),
        meta={"formulation": plant.formulation, **plant.outcome(), **(meta or {})},
    )
