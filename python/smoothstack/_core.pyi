"""
smoothstack C++ core: hierarchical solver and continuous task scheduling
"""

from collections.abc import Sequence
from typing import Annotated, overload

import numpy
from numpy.typing import NDArray

from smoothstack.exceptions import (
    SmoothstackError as SmoothstackError
)


MAX_VARIABLES: int = 2048

MAX_TASK_ROWS: int = 1024

class LevelDiagnostics:
    """Per-level result of a solve."""

    @property
    def rank(self) -> int:
        """Rank of the projected Jacobian J_i P_{i-1}."""

    @property
    def residual(self) -> float:
        """||J_i qdot - ref_i|| for the final qdot."""

    @property
    def nullspace_dim(self) -> int:
        """Dimension of the null space left after the level."""

    def __repr__(self) -> str: ...

class HierarchicalSolver:
    def __init__(self, nv: int, damping: float = 0.0, rank_threshold: float = 1e-10) -> None: ...

    def set_weight(self, W: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]) -> None: ...

    def clear_weight(self) -> None: ...

    @property
    def nv(self) -> int: ...

    def solve(self, Js: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]], refs: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]], dampings: Sequence[float] = []) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def diagnostics(self) -> list[LevelDiagnostics]: ...

def solve_weighted(Js: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]], refs: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]], nv: int, epsilon: float) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

def solve_activation(Js: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]], refs: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]], nv: int, activation: Sequence[float], damping: float = 0.0) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

class Task:
    """A named (J, ref) pair as the stack sees it."""

    @property
    def name(self) -> str: ...

    @property
    def dim(self) -> int:
        """Number of rows of J."""

    @property
    def nv(self) -> int:
        """Number of columns of J."""

    @property
    def damping(self) -> float | None:
        """Damping of this task's level (None: the stack's)."""

    @damping.setter
    def damping(self, arg: float | None, /) -> None: ...

    @property
    def J(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """Current Jacobian (copy)."""

    @property
    def ref(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """Current reference e_dot* (copy)."""

class LinearTask(Task):
    """
    A task with a constant Jacobian J (dim x nv) and reference ref, settable at any time.
    """

    def __init__(self, name: str, J: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], ref: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]) -> None: ...

    @property
    def J(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    @J.setter
    def J(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def ref(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @ref.setter
    def ref(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    def set(self, J: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], ref: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]) -> None:
        """Sets J and ref together (validated first: on error nothing changes)."""

    def __repr__(self) -> str: ...

class Event:
    """Something that happened in the stack."""

    @property
    def time(self) -> float: ...

    @property
    def kind(self) -> str: ...

    @property
    def task(self) -> str: ...

    @property
    def other(self) -> str: ...

    @property
    def level(self) -> int: ...

    @property
    def duration(self) -> float: ...

    def __repr__(self) -> str: ...

class ActiveEntry:
    """One level of the stack as computed now."""

    @property
    def name(self) -> str: ...

    @property
    def level(self) -> int: ...

    @property
    def state(self) -> str: ...

    @property
    def alpha(self) -> float:
        """Weight of the level's contribution at the last step (alpha of eq. 19)."""

    @property
    def weight(self) -> float:
        """Same as alpha."""

    def __repr__(self) -> str: ...

class TransitionInfo:
    """A transition under way."""

    @property
    def kind(self) -> str: ...

    @property
    def tasks(self) -> list[str]: ...

    @property
    def level(self) -> int: ...

    @property
    def alpha(self) -> float: ...

    @property
    def progress(self) -> float: ...

    @property
    def start_time(self) -> float: ...

    @property
    def duration(self) -> float: ...

    @property
    def reversed(self) -> bool: ...

    def __repr__(self) -> str: ...

class Stack:
    def __init__(self, nv: int, duration: float = 0.3, profile: str = 'smoothstep', mode: str = 'smooth', damping: float = 0.0, strategy: str = 'sequential', method: str = 'blend', skip_compatible: bool = True, compatibility_tolerance: float = 1e-06, rank_threshold: float = 1e-10, max_events: int = 100000) -> None: ...

    def push(self, task: Task, duration: float | None = None) -> None: ...

    def insert(self, task: Task, level: int, duration: float | None = None) -> None: ...

    def remove(self, name: str, duration: float | None = None) -> None: ...

    def swap(self, a: str, b: str, duration: float | None = None) -> None: ...

    def move(self, name: str, level: int, duration: float | None = None) -> None: ...

    def clear(self, duration: float | None = None) -> None: ...

    @overload
    def step(self, dt: float) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @overload
    def step(self, dt: float, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)]) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        The whole control cycle: the tasks' robots updated at q once each, every task once, the cascade; returns qdot.
        """

    @property
    def order(self) -> list[str]: ...

    @property
    def busy(self) -> bool: ...

    @property
    def time(self) -> float: ...

    @property
    def active(self) -> list[ActiveEntry]: ...

    @property
    def transitions(self) -> list[TransitionInfo]: ...

    @property
    def events(self) -> list[Event]: ...

    def clear_events(self) -> None: ...

    @property
    def diagnostics(self) -> list[LevelDiagnostics]: ...

    @property
    def qdot(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def nv(self) -> int: ...

    def task(self, name: str) -> Task: ...

    def task_names(self) -> list[str]: ...

    @property
    def duration(self) -> float: ...

    @property
    def damping(self) -> float: ...

    @property
    def profile(self) -> str: ...

    @property
    def mode(self) -> str: ...

    @property
    def strategy(self) -> str: ...

    @property
    def method(self) -> str: ...

def profile_value(profile: str, s: float) -> float:
    """alpha(s) of a transition profile."""

def profile_max_slope(profile: str) -> float:
    """max |d alpha/ds| of a profile."""

class Robot:
    """
    A robot model on Pinocchio's C++ library, updated once per control step for every task that reads it.
    """

    def __init__(self, urdf: str, srdf: str = '', free_flyer: bool = False, reference: str = 'half_sitting', locked_joints: Sequence[str] = [], name: str = '') -> None:
        """
        Builds the model from a URDF (a path, or the XML text), an optional SRDF (path or XML) for the reference configurations, an optional free-flyer root; locked_joints are removed at their value in q0.
        """

    @property
    def nq(self) -> int:
        """Dimension of the configuration q."""

    @property
    def nv(self) -> int:
        """Dimension of the tangent space (velocities)."""

    @property
    def name(self) -> str:
        """The robot's name."""

    @property
    def free_flyer(self) -> bool:
        """Whether the root joint is a free flyer."""

    @property
    def q0(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        The default configuration (reference configuration or neutral), a copy.
        """

    @property
    def configurations(self) -> dict[str, Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]]:
        """The SRDF reference configurations, name -> q (copies)."""

    @property
    def quaternion_tolerance(self) -> float:
        """
        Largest accepted | ||quat|| - 1 | of the quaternions of a configuration.
        """

    @quaternion_tolerance.setter
    def quaternion_tolerance(self, arg: float, /) -> None: ...

    @property
    def joint_names(self) -> list[str]:
        """The actuated joints, in model order (no universe, no free-flyer root)."""

    @property
    def q_indices(self) -> Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C')]:
        """Indices in q of the actuated joints' coordinates (model order)."""

    @property
    def v_indices(self) -> Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C')]:
        """Indices in v of the actuated joints' velocities (model order)."""

    @property
    def lower_limits(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        Lower position limits of the actuated joints, over q[q_indices] (m, rad).
        """

    @property
    def upper_limits(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        Upper position limits of the actuated joints, over q[q_indices] (m, rad).
        """

    @property
    def velocity_limits(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        Velocity limits of the actuated joints, over v[v_indices] (m/s, rad/s).
        """

    @property
    def effort_limits(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """Effort limits of the actuated joints, over v[v_indices] (N, N.m)."""

    @property
    def frame_names(self) -> list[str]:
        """Every frame of the model, by id."""

    def joint_id(self, name: str) -> int:
        """
        The Pinocchio joint id of a joint (UnknownNameError with close matches).
        """

    def joint_q_index(self, name: str) -> int:
        """Index in q of the first coordinate of a joint."""

    def joint_v_index(self, name: str) -> int:
        """Index in v of the first velocity of a joint."""

    def joint_nq(self, name: str) -> int:
        """Number of configuration coordinates of a joint."""

    def validate_configuration(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], what: str = 'q') -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        A normalized copy of q after checking it (shape, finite, unit quaternions).
        """

    def update(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)]) -> bool:
        """
        Computes the kinematics at q once for every task (joint placements and Jacobians, frame placements; the CoM on request). A bit-identical q is skipped. Raises InvalidInputError on a bad q, the robot unchanged.
        """

    def integrate(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], v: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], dt: float = 1.0) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """q (+) v dt: a new configuration (pin.integrate)."""

    def difference(self, q0: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], q1: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)]) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """The tangent vector v with integrate(q0, v, 1) = q1."""

    def neutral(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """The neutral configuration."""

    @property
    def is_updated(self) -> bool:
        """Whether update() has been called (the kinematic queries are valid)."""

    @property
    def revision(self) -> int:
        """
        Counts the kinematic recomputations; changes whenever the data changes.
        """

    @property
    def q(self) -> object:
        """The configuration of the last update (normalized copy), or None."""

    def com(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """The centre of mass in the world (3,) (m), computed once per update."""

    def com_jacobian(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """The CoM Jacobian in the world (3, nv)."""

class RobotTask(Task):
    """
    Base of the tasks on a Robot: e(q), J = de/dq and e_dot* = -gain e + feedforward. Subclass it in Python with compute_error() and compute_jacobian() for a custom task.
    """

    def __init__(self, name: str, robot: Robot, dim: int, gain: float = 1.0) -> None: ...

    @property
    def robot(self) -> Robot:
        """The robot the task reads."""

    @property
    def gain(self) -> float:
        """lambda >= 0 (1/s) in e_dot* = -lambda e + e_dot_ff."""

    @gain.setter
    def gain(self, arg: float, /) -> None: ...

    @property
    def last_error(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """The error e at the last update (the stack's step, or update())."""

    def update(self) -> None:
        """
        Recomputes e, J and e_dot* at the robot's last update (NotUpdatedError before).
        """

    def compute_error(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """e(q), shape (dim,), at the robot's last update."""

    def compute_jacobian(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """J = de/dq in the tangent space, shape (dim, nv)."""

    def compute_reference(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """e_dot* = -gain e + feedforward, shape (dim,)."""

    def compute(self) -> tuple[Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]]:
        """(J, e_dot*) together: what the stack reads at each step."""

class FrameTask(RobotTask):
    """The placement of a frame driven to a target placement."""

    def __init__(self, name: str, robot: Robot, frame: str, target: Annotated[NDArray[numpy.float64], dict(shape=(4, 4), order='F')] | None = None, error: str = 'log6', mask: Sequence[bool] = [True, True, True, True, True, True], gain: float = 1.0) -> None: ...

    @property
    def frame(self) -> str:
        """The frame's name."""

    @property
    def frame_id(self) -> int:
        """The frame's Pinocchio id."""

    @property
    def error(self) -> str:
        """The error convention, 'log6' or 'decoupled'."""

class RelativeFrameTask(RobotTask):
    """The pose of a frame A in a frame B driven to a target."""

    def __init__(self, name: str, robot: Robot, frame: str, reference_frame: str, target: Annotated[NDArray[numpy.float64], dict(shape=(4, 4), order='F')] | None = None, mask: Sequence[bool] = [True, True, True, True, True, True], gain: float = 1.0) -> None: ...

    @property
    def frame(self) -> str:
        """Frame A's name."""

    @property
    def reference_frame(self) -> str:
        """Frame B's name."""

class JointSpaceTask(RobotTask):
    """Joints driven to target values (JointTask, PostureTask)."""

    @property
    def joints(self) -> list[str]:
        """The task's joints, in row order."""

    @property
    def q_indices(self) -> Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C')]:
        """Indices in q of the joints' coordinates (target order)."""

    @property
    def v_indices(self) -> Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C')]:
        """Indices in v of the task's rows."""

    @property
    def target_configuration(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        The target as a full configuration (nq); only the task's joints matter.
        """

    def set_target_from_current(self) -> None:
        """Sets the target to the joints' current values (robot.q, or q0)."""

class JointTask(JointSpaceTask):
    """A subset of joints driven to targets."""

    def __init__(self, name: str, robot: Robot, joints: Sequence[str], values: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')] | None = None, gain: float = 1.0) -> None: ...

class PostureTask(JointSpaceTask):
    """Every actuated joint driven to a configuration."""

    def __init__(self, name: str, robot: Robot, target: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')] | None = None, gain: float = 1.0) -> None: ...

class ComTask(RobotTask):
    """The centre of mass driven to a target."""

    def __init__(self, name: str, robot: Robot, target: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] | None = None, mask: Sequence[bool] = [True, True, True], gain: float = 1.0) -> None: ...
