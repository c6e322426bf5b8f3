"""
smoothstack C++ core: hierarchical solver and continuous task scheduling
"""

from collections.abc import Iterator, Sequence
import enum
from typing import Annotated

import numpy
from numpy.typing import ArrayLike, NDArray

from smoothstack.exceptions import (
    SmoothstackError as SmoothstackError
)


def as_real(value: object, what: str) -> float:
    """
    value as a float: an int, a float or a numpy real scalar (bool, str, complex, None refused); what names it in the error.

    Raises:
        InvalidInputError: a value of another type, or an int beyond the float range.
    """

def as_integer(value: object, what: str, minimum: float | None = None, maximum: float | None = None) -> int:
    """
    value as an int of 64 bits: an integer, or a finite integral float (3.0), within [minimum, maximum] when given.

    Raises:
        InvalidInputError: bool, str, NaN, Inf, a fractional part, |value| >= 2**63, or out of the range.
    """

def as_flag(value: object, what: str) -> bool:
    """
    value as a bool: True/False or a numpy bool only (1, 'yes'... refused).

    Raises:
        InvalidInputError: anything else.
    """

def as_name(value: object, what: str) -> str:
    """
    value as a non-empty str (None, numbers and bytes refused, not stringified).

    Raises:
        InvalidInputError: anything else.
    """

def as_array(value: object, what: str, ndim: int | None = None) -> object:
    """
    value as a C-contiguous float64 array (value itself when it is one) of an integer or floating dtype, of ndim dimensions when given.

    Raises:
        InvalidInputError: str/bytes, arrays of strings, bools, objects or complex numbers, another number of dimensions.
    """

class BoundSide(enum.StrEnum):
    """Which bound of a variable holds it."""

    def __str__(self, /):
        """Return str(self)."""

    LOWER = 'lower'
    """Held at its lower bound."""

    UPPER = 'upper'
    """Held at its upper bound."""

class Saturation:
    """A variable held at a bound by the last solve or step."""

    @property
    def joint(self) -> int:
        """Its index in qdot (the tangent space)."""

    @property
    def side(self) -> BoundSide:
        """Which bound holds it (a BoundSide)."""

    @property
    def value(self) -> float:
        """The bound, = qdot[joint] [rad/s or m/s]."""

    @property
    def level(self) -> int:
        """
        First level whose objective depends on the bound's value (0: the first task level; the number of levels: the implicit minimum-norm level; -1: none).
        """

    @property
    def multiplier(self) -> float:
        """
        Lexicographic multiplier at that level, >= 0 when the bound rightly holds: the rate at which that level's objective 1/2 ||J qdot - ref||^2 would improve per unit the bound moved outward.
        """

    def __repr__(self) -> str:
        """
        Saturation(joint=..., side='...', value=..., level=..., multiplier=...).
        """

MAX_VARIABLES: int = 2048

MAX_TASK_ROWS: int = 1024

class InequalityDiagnostics:
    """Per-level result of a solve with inequality rows."""

    @property
    def violation(self) -> float:
        """
        ||v||: the level's least violation of its inequality rows (0: all satisfied).
        """

    @property
    def active(self) -> int:
        """The level's inequality rows held at a bound at the solution."""

    @property
    def iterations(self) -> int:
        """Active-set iterations of the level's solve."""

    @property
    def converged(self) -> bool:
        """
        False: the level stopped at its anti-cycling cap (feasible, not optimal).
        """

    def __repr__(self) -> str:
        """
        InequalityDiagnostics(violation=..., active=..., iterations=..., converged=...).
        """

class LevelDiagnostics:
    """Per-level result of a solve."""

    @property
    def rank(self) -> int:
        """Rank of the projected Jacobian J_i P_{i-1}."""

    @property
    def residual(self) -> float:
        """||J_i qdot - ref_i|| for the final qdot (the level's units per s)."""

    @property
    def violation(self) -> float:
        """
        ||v|| of the level's inequality rows for the final qdot (0: none or satisfied).
        """

    @property
    def nullspace_dim(self) -> int:
        """Dimension of the null space left after the level."""

    def __repr__(self) -> str:
        """
        LevelDiagnostics(rank=..., residual=..., nullspace_dim=..., violation=...).
        """

class SolverOptions:
    """
    The settings of a HierarchicalSolver and their defaults (the one definition: Python's HierarchicalSolver and solve read them here).
    """

    def __init__(self) -> None:
        """The default settings."""

    @property
    def damping(self) -> float:
        """delta of eq. 7 for every level without its own [units of J^2]."""

    @property
    def rank_threshold(self) -> float:
        """
        Singular values below rank_threshold * ||J_i||_F count as zero (relative, no unit).
        """

    @property
    def null_space_fade(self) -> float:
        """K of the fading null space of the damped levels (0: off; no unit)."""

SUGGESTED_NULL_SPACE_FADE: float = 1.0

class HierarchicalSolver:
    """
    Strict-priority least squares (eq. 5), damped (eq. 7-8), minimum (W-)norm (eq. 6).

    Level i solves min_{qdot in S_i} 1/2 ||J_i qdot - e_dot*_i||^2 + 1/2 delta_i ||qdot||_W^2 in the null space S_i of the levels above, so a lower level never changes the residual of a higher one. The workspaces are kept between calls: once the problem's shape is fixed, a solve does not allocate in C++.
    """

    def __init__(self, nv: int, damping: float = 0.0, weight: ArrayLike | None = None, rank_threshold: float = 1e-10, null_space_fade: float = 0.0) -> None:
        """
        A solver for nv variables.

        Args:
            nv: Number of velocity variables (columns of every J), 1 to MAX_VARIABLES (2048); a level has at most MAX_TASK_ROWS (1024) rows.
            damping: Default delta >= 0 of eq. 7 (units of J^2, e.g. m^2/rad^2).
            weight: Optional SPD matrix W (nv, nv): minimum qdot^T W qdot instead of the Euclidean norm (the damping term then uses the same norm).
            rank_threshold: Singular values of the projected Jacobian below rank_threshold * ||J_i||_F (the unprojected Jacobian) count as zero, at any scale of J_i from about 1e-300 to 1e300 (J and s J have the same ranks).
            null_space_fade: K >= 0 of the fading null space (0: off, the default). A damped level then hands its directions of singular value sigma^2 < K delta down to the levels below with the weight (1 - sigma^2 / (K delta))^2 instead of consuming them, so qdot stays continuous when the level's rank changes (a joint held at a singular configuration, then released); priority stays strict along the level's other directions. 1 is a good value (SUGGESTED_NULL_SPACE_FADE). Not with inequality rows.

        Raises:
            InvalidInputError: a bad nv, damping, weight, threshold or fade.
        """

    def set_weight(self, W: ArrayLike) -> None:
        """
        Sets a positive definite weight W (nv, nv) of the variables' metric.

        Raises:
            InvalidInputError: a bad shape, or W not symmetric positive definite.
        """

    def clear_weight(self) -> None:
        """Back to the Euclidean metric."""

    @property
    def nv(self) -> int:
        """Number of variables."""

    def solve(self, levels: object, damping: object = None, lower: ArrayLike | None = None, upper: ArrayLike | None = None) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        Solves the hierarchy; levels[0] has the highest priority.

        With bounds, the box lower <= qdot <= upper is level 0, strict, above every level. Each level is then its least squares (damped: 1/2 ||J qdot - ref||^2 + damping/2 ||qdot - qdot_above||^2) under the box, in the affine set the levels above leave (each keeps the J qdot it reached), solved with a primal active set per level (warm-started from the last bounded solve); then the minimum norm under the box. Undamped, the lexicographic optimum. See saturation for the variables held and their multipliers.

        A level may also hold inequality rows lower_i <= C_i qdot <= upper_i (a dict with 'C', 'lower' and/or 'upper', with or without 'J' and 'ref'). Each level then minimises 1/2 ||J qdot - ref||^2 + 1/2 ||v||^2 (+ damping) subject to lower_i <= C_i qdot - v <= upper_i and what the levels above fixed: their J qdot, and their inequality rows within the violation v they reached (a row satisfied above stays satisfied). An infeasible inequality level gets its least violation; the levels below still run (Kanoun, Lamiraux, Wieber 2011). See inequality_diagnostics.

        Args:
            levels: Sequence of (J, ref) with J of shape (m_i, nv), ref (m_i,), or dicts with keys J, ref, C (p_i, nv), lower (p_i,) and upper (p_i,) (-inf/inf or a missing side: unbounded).
            damping: Overrides the solver's damping, globally or one value per level.
            lower: Lower bounds (nv,) on qdot [rad/s or m/s], -inf for none; None: none.
            upper: Upper bounds (nv,), inf for none; None: none.

        Returns:
            qdot of shape (nv,).

        Raises:
            InvalidInputError: a shape mismatch, NaN/Inf, or a negative damping, naming the level; bounds of the wrong size, NaN, or lower > upper; nothing is computed.
        """

    @property
    def diagnostics(self) -> list[LevelDiagnostics]:
        """Per level of the last solve: rank, residual, nullspace_dim."""

    @property
    def inequality_diagnostics(self) -> list[InequalityDiagnostics]:
        """
        Per level of the last solve with inequality rows (empty after any other): violation (||v||, the level's least violation of its rows), active (its rows held at a bound), iterations, converged.
        """

    @property
    def saturation(self) -> list[Saturation]:
        """
        Variables held at a bound by the last solve (empty after an unbounded one). Each Saturation has joint, side ('lower' or 'upper'), value (the bound), level (the first level whose objective depends on the bound: len(levels) is the implicit minimum-norm level, -1 none) and multiplier (>= 0: the rate at which that level would improve per unit the bound moved outward).
        """

    @property
    def active_set_changes(self) -> int:
        """Bounds added or released by the last bounded solve."""

    @property
    def converged(self) -> bool:
        """
        False if the last bounded solve stopped at its anti-cycling cap (qdot is then inside the box, the lexicographic optimum not guaranteed).
        """

def solve(levels: object, damping: object = 0.0, weight: ArrayLike | None = None, rank_threshold: float = 1e-10, nv: object = None, lower: ArrayLike | None = None, upper: ArrayLike | None = None, null_space_fade: float = 0.0) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
    """
    Solves a strict hierarchy once (see HierarchicalSolver and HierarchicalSolver.solve).

    lower/upper bound qdot at level 0, above every level. nv is taken from the Jacobians; give it for an empty list of levels (the result is then zeros(nv)) or to check the Jacobians' width.

    Example:
        >>> import numpy as np, smoothstack
        >>> I = np.eye(3)
        >>> smoothstack.solve([(I[[0, 1]], [1, 1]), (I[[0, 2]], [2, 2])])
        array([1., 1., 2.])
    """

def solve_weighted(levels: object, epsilon: float) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
    """
    The weighted approximation of a hierarchy (eq. 12), a baseline.

    min_qdot sum_i epsilon^i ||J_i qdot - e_dot*_i||^2 + epsilon^n ||qdot||^2. Tends to the strict hierarchy as epsilon -> 0, but the lowest levels are lost to round-off when epsilon^n is tiny (Section II-C).

    Args:
        levels: Sequence of (J, ref).
        epsilon: Weight ratio between consecutive levels, > 0.

    Raises:
        InvalidInputError: bad levels or epsilon.
    """

def solve_activation(levels: object, activation: ArrayLike, damping: float = 0.0) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
    """
    One minimisation with an activation matrix (eq. 15; damped: eq. 16), a baseline.

    qdot = (H J)^+ H e_dot*, H = blockdiag(activation[i] I). Discontinuous when the rank of HJ changes (Section IV-A.2).

    Args:
        levels: Sequence of (J, ref), stacked.
        activation: One weight >= 0 per level.
        damping: delta >= 0; > 0 gives (HJ)^T (HJ (HJ)^T + delta I)^-1.

    Raises:
        InvalidInputError: bad levels, activations or damping.
    """

class Task:
    """A named (J, ref) pair as the stack sees it."""

    @property
    def name(self) -> str:
        """The task's name (unique in a stack)."""

    @property
    def dim(self) -> int:
        """Number of rows of J."""

    @property
    def nv(self) -> int:
        """Number of columns of J."""

    @property
    def damping(self) -> float | None:
        """
        Damping delta >= 0 of this task's level [units of J^2] (None: the stack's).
        """

    @damping.setter
    def damping(self, arg: float | None, /) -> None: ...

    @property
    def J(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """
        Current Jacobian (dim, nv), a copy (the task's units per unit of qdot).
        """

    @property
    def ref(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """Current reference e_dot* (dim,), a copy (the task's units per s)."""

    @property
    def inequality_dim(self) -> int:
        """
        Number of inequality rows lower <= C qdot <= upper (0: an equality task).
        """

    @property
    def C(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """Current inequality matrix (inequality_dim, nv), a copy."""

    @property
    def lower(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        Current lower bounds of C qdot (inequality_dim,), -inf where none, a copy.
        """

    @property
    def upper(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        Current upper bounds of C qdot (inequality_dim,), +inf where none, a copy.
        """

class LinearTask(Task):
    """
    A task with a Jacobian J (dim, nv) and a reference e_dot* (dim,) that you set.

    For Jacobians computed outside smoothstack, and for tests. The shapes are fixed at construction; set() changes both at once (validated first: on error nothing changes).
    """

    def __init__(self, name: str, J: ArrayLike | None = None, ref: ArrayLike | None = None, *, C: ArrayLike | None = None, lower: ArrayLike | None = None, upper: ArrayLike | None = None) -> None:
        """
        A task with Jacobian J (dim, nv) and reference ref (dim,), and optionally inequality rows lower <= C qdot <= upper on the same level.

        The level minimises ||J qdot - ref||^2 plus its violation of the inequality rows squared; the levels below keep what it reaches (a row it satisfies stays satisfied).

        Args:
            name: Unique name in a stack, a non-empty str.
            J: Jacobian, shape (dim, nv), dim <= MAX_TASK_ROWS (1024) and nv <= MAX_VARIABLES (2048); None (with ref None) for a task of inequality rows only.
            ref: Reference velocity e_dot* of the task, shape (dim,).
            C: Inequality rows, shape (m, nv), or None.
            lower: Lower bounds of C qdot (m,), -inf for none; None: -inf everywhere.
            upper: Upper bounds of C qdot (m,), +inf for none; None: +inf everywhere.

        Raises:
            InvalidInputError: a name that is not a non-empty str, arrays that are not numeric (strings refused), of the wrong shapes or sizes, J or C with NaN/Inf, a NaN bound, lower > upper, lower = +inf or upper = -inf, bounds without C, or no row at all.
        """

    @property
    def J(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """
        The Jacobian (dim, nv), a copy; set: same shape, finite (else InvalidInputError).
        """

    @J.setter
    def J(self, arg: ArrayLike, /) -> None: ...

    @property
    def ref(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        The reference (dim,), a copy; set: same size, finite (else InvalidInputError).
        """

    @ref.setter
    def ref(self, arg: ArrayLike, /) -> None: ...

    def set(self, J: ArrayLike, ref: ArrayLike) -> None:
        """Sets J and ref together (validated first: on error nothing changes)."""

    def set_inequalities(self, C: ArrayLike, lower: ArrayLike, upper: ArrayLike) -> None:
        """
        Sets the inequality rows (the shapes of construction), validated first: on error nothing changes.
        """

    def set_bounds(self, lower: ArrayLike, upper: ArrayLike) -> None:
        """
        Sets the bounds of the inequality rows (C stays), validated first: on error nothing changes.
        """

    def __repr__(self) -> str:
        """LinearTask('name', dim=..., nv=...[, inequality_dim=...])."""

class Profile(enum.StrEnum):
    """Time profile alpha(s) of a transition, s in [0, 1]."""

    def __str__(self, /):
        """Return str(self)."""

    LINEAR = 'linear'
    """alpha = s (C0)."""

    SMOOTHSTEP = 'smoothstep'
    """alpha = 3s^2 - 2s^3 (C1: alpha' = 0 at both ends)."""

    QUINTIC = 'quintic'
    """alpha = 10s^3 - 15s^4 + 6s^5 (C2)."""

class Mode(enum.StrEnum):
    """How the stack applies its operations."""

    def __str__(self, /):
        """Return str(self)."""

    SMOOTH = 'smooth'
    """Continuous transitions (the paper's method)."""

    CLASSIC = 'classic'
    """Every operation at once: the discontinuous reference."""

class Strategy(enum.StrEnum):
    """How a change of order is decomposed."""

    def __str__(self, /):
        """Return str(self)."""

    SEQUENTIAL = 'sequential'
    """Adjacent swaps and bottom (de)activations (Section IV)."""

    DIRECT = 'direct'
    """
    One blend between the old and new stacks' laws (disturbs the levels in between during the blend).
    """

class Method(enum.StrEnum):
    """How two orders are blended."""

    def __str__(self, /):
        """Return str(self)."""

    BLEND = 'blend'
    """Interpolate the control laws of both orders (eq. 18)."""

    ACTIVATION = 'activation'
    """One weighted minimisation (eq. 15/16, a baseline)."""

class EntryState(enum.StrEnum):
    """How a level of the stack is computed (ActiveEntry.state)."""

    def __str__(self, /):
        """Return str(self)."""

    ACTIVE = 'active'
    """Fully in the stack (weight 1)."""

    ACTIVATING = 'activating'
    """Entering at the bottom (eq. 19)."""

    DEACTIVATING = 'deactivating'
    """Leaving at the bottom."""

    SWAPPING = 'swapping'
    """Exchanging priority with a neighbour (eq. 18)."""

    DIRECT = 'direct'
    """Part of a direct blend of two stacks."""

class TransitionKind(enum.StrEnum):
    """An elementary transition (TransitionInfo.kind)."""

    def __str__(self, /):
        """Return str(self)."""

    ACTIVATION = 'activation'
    """A task entering at the bottom."""

    DEACTIVATION = 'deactivation'
    """A task leaving at the bottom."""

    SWAP = 'swap'
    """Two adjacent levels exchanging priority."""

    DIRECT = 'direct'
    """A blend between two whole stacks."""

class Operation(enum.StrEnum):
    """A request to the stack (the 'other' of a 'requested' event)."""

    def __str__(self, /):
        """Return str(self)."""

    PUSH = 'push'
    """Stack.push."""

    INSERT = 'insert'
    """Stack.insert."""

    REMOVE = 'remove'
    """Stack.remove."""

    SWAP = 'swap'
    """Stack.swap."""

    MOVE = 'move'
    """Stack.move."""

    CLEAR = 'clear'
    """Stack.clear."""

    REPLACE = 'replace'
    """Stack.replace."""

class EventKind(enum.StrEnum):
    """What an Event records."""

    def __str__(self, /):
        """Return str(self)."""

    REQUESTED = 'requested'
    """A request applied at a step ('other': the operation)."""

    ACTIVATION_STARTED = 'activation_started'
    """An activation began."""

    ACTIVATION_FINISHED = 'activation_finished'
    """An activation ended."""

    DEACTIVATION_STARTED = 'deactivation_started'
    """A deactivation began."""

    DEACTIVATION_FINISHED = 'deactivation_finished'
    """A deactivation ended (the task left)."""

    SWAP_STARTED = 'swap_started'
    """A swap began."""

    SWAP_FINISHED = 'swap_finished'
    """A swap ended."""

    SWAP_SKIPPED = 'swap_skipped'
    """Compatible tasks swapped at once (Section IV-C)."""

    DIRECT_STARTED = 'direct_started'
    """A direct blend began."""

    DIRECT_FINISHED = 'direct_finished'
    """A direct blend ended."""

    CANCELLED = 'cancelled'
    """A reversed transition came back to its start."""

    REVERSED = 'reversed'
    """A transition started running backwards (undoing itself)."""

    DROPPED = 'dropped'
    """A failing task left at once (no continuous law to leave by)."""

class StackOptions:
    """
    The settings of a Stack and their defaults: the one definition of the library's defaults (Python's Stack and the scenario files read them from here).
    """

    def __init__(self) -> None:
        """The default settings."""

    @property
    def duration(self) -> float:
        """Default transition duration [s]."""

    @property
    def profile(self) -> Profile:
        """Time profile of the transitions."""

    @property
    def mode(self) -> Mode:
        """Smooth or classic."""

    @property
    def strategy(self) -> Strategy:
        """Sequential or direct."""

    @property
    def method(self) -> Method:
        """Blend (eq. 18) or activation (eq. 15/16)."""

    @property
    def damping(self) -> float:
        """delta of eq. 7-8 for tasks without their own [units of J^2]."""

    @property
    def rank_threshold(self) -> float:
        """
        Relative singular-value threshold of the solver (see HierarchicalSolver).
        """

    @property
    def null_space_fade(self) -> float:
        """
        K of the fading null space of the damped levels (0: off; see HierarchicalSolver).
        """

    @property
    def skip_compatible(self) -> bool:
        """Whether compatible tasks are swapped at once (Section IV-C)."""

    @property
    def compatibility_tolerance(self) -> float:
        """
        ||qdot[i|j] - qdot[j|i]||_inf under which a swap is skipped [rad/s or m/s].
        """

    @property
    def max_events(self) -> int:
        """Bound of the event log (0: unbounded); past it the oldest half goes."""

    @property
    def joint_limits(self) -> bool:
        """
        Whether step(dt, q) enforces the joint limits of the tasks' robot (bounds on qdot at level 0, above every task).
        """

    @property
    def limit_margin(self) -> float:
        """Distance kept from the position limits [rad or m]."""

    @property
    def limit_gain(self) -> float:
        """
        Fraction of the distance to a position limit one step may cover, in (0, 1].
        """

    @property
    def limit_acceleration(self) -> float:
        """
        Braking deceleration towards a position limit [rad/s^2 or m/s^2]; inf: none.
        """

class Event:
    """Something that happened in the stack."""

    @property
    def time(self) -> float:
        """Stack time of the event [s]."""

    @property
    def kind(self) -> EventKind:
        """What happened (an EventKind)."""

    @property
    def task(self) -> str:
        """The task concerned ('' for a clear or a direct blend)."""

    @property
    def other(self) -> str:
        """
        The other task of a swap, or the operation of a request ('' otherwise).
        """

    @property
    def level(self) -> int:
        """The level concerned (-1: none)."""

    @property
    def duration(self) -> float:
        """The transition's duration, or the time it took when it ends [s]."""

    def __repr__(self) -> str:
        """Event(time=..., kind='...', task='...', other='...', level=...)."""

class ActiveEntry:
    """One level of the stack as computed at the last step."""

    @property
    def name(self) -> str:
        """The task's name."""

    @property
    def level(self) -> int:
        """Its level (0: highest priority)."""

    @property
    def state(self) -> EntryState:
        """How it is computed (an EntryState)."""

    @property
    def weight(self) -> float:
        """
        Weight of the level's contribution at the last step, in [0, 1] (alpha of eq. 19 while activating, 1 - alpha while deactivating, 1 otherwise).
        """

    def __repr__(self) -> str:
        """ActiveEntry('name', level=..., state='...', weight=...)."""

class TransitionInfo:
    """A transition under way."""

    @property
    def kind(self) -> TransitionKind:
        """Its kind (a TransitionKind)."""

    @property
    def tasks(self) -> list[str]:
        """The tasks it moves (a swap: the upper one at the start first)."""

    @property
    def level(self) -> int:
        """The (upper) level it concerns."""

    @property
    def alpha(self) -> float:
        """profile(progress) as used by the last step, in [0, 1]."""

    @property
    def progress(self) -> float:
        """Normalised time s in [0, 1] as used by the last step."""

    @property
    def start_time(self) -> float:
        """Stack time it started at [s]."""

    @property
    def duration(self) -> float:
        """Its duration [s]."""

    @property
    def reversed(self) -> bool:
        """Whether it runs backwards (undoing itself)."""

    def __repr__(self) -> str:
        """TransitionInfo(kind='...', tasks=[...], alpha=...)."""

class BlendLevel:
    """
    One level of a law of the blend: its tasks' rows, each scaled, solved as one level.
    """

    @property
    def tasks(self) -> list[str]:
        """Its task names: one, or two (an activation-method pair level)."""

    @property
    def scales(self) -> list[float]:
        """The factor of each task's rows (J and ref), as the tasks."""

    @property
    def damping(self) -> float:
        """The level's damping (delta of eq. 7-8)."""

    def __repr__(self) -> str:
        """BlendLevel('task' [x scale], ...)."""

class BlendLaw:
    """A strict law of a step's blend and its weight."""

    @property
    def weight(self) -> float:
        """Its weight in the blend, in (0, 1]."""

    @property
    def levels(self) -> list[BlendLevel]:
        """Its levels (list of BlendLevel), level 0 first."""

    def __repr__(self) -> str:
        """BlendLaw(weight=..., [levels])."""

class Stack:
    """
    A strict priority order of tasks that can change while the robot moves.

    Level 0 has the highest priority. Operations are smooth in mode='smooth': an insertion is an activation at the bottom (eq. 19, the contribution weighted by alpha(t)) followed by swaps upward; a removal swaps the task downward then deactivates it; a swap of adjacent levels blends the control laws of both orders (eq. 18). Swaps of compatible tasks (||qdot[i|j] - qdot[j|i]||_inf <= compatibility_tolerance) are done at once; with damping the undamped laws are compared (docs/architecture.md, "Compatible swaps and damping").

    Requests may come from any thread; they are checked at once (an error leaves the stack untouched) and applied at the start of the next step(). With bounds (the robot's limits, or set_bounds), each law a transition blends (eq. 18/19) is solved under them with its own active set, and the blend of these feasible laws stays inside the box.

    The defaults are those of StackOptions (smoothstack.stack.DEFAULTS). The enum settings may be given as their enum (Mode...) or by name; the properties mode, profile, strategy and method return the enum, a string enum equal to its name (stack.mode == 'smooth').
    """

    def __init__(self, nv: int, duration: float = 0.3, profile: str = Profile.SMOOTHSTEP, mode: str = Mode.SMOOTH, damping: float = 0.0, strategy: str = Strategy.SEQUENTIAL, method: str = Method.BLEND, skip_compatible: bool = True, compatibility_tolerance: float = 1e-06, rank_threshold: float = 1e-10, max_events: int = 100000, joint_limits: bool = True, limit_margin: float = 0.0, limit_gain: float = 0.5, limit_acceleration: float = 10.0, null_space_fade: float = 0.0) -> None:
        """
        A stack for nv velocity variables.

        Args:
            nv: Number of velocity variables (tangent space of the configuration).
            duration: Default transition duration [s] (>= 0; 0 is instantaneous).
            profile: alpha profile: 'linear', 'smoothstep' (C1) or 'quintic' (C2).
            mode: 'smooth' (the paper's method) or 'classic' (instant, discontinuous).
            damping: delta >= 0 of eq. 7-8 for tasks without their own [units of J^2].
            strategy: 'sequential' (adjacent swaps, levels in between undisturbed) or 'direct' (one blend between the old and new stacks: faster, but the levels in between are disturbed during it).
            method: 'blend' (eq. 18) or 'activation' (the eq. 15/16 baseline).
            skip_compatible: Swap compatible tasks at once (logged as swap_skipped).
            compatibility_tolerance: Threshold of that test [rad/s or m/s, as qdot].
            rank_threshold: See HierarchicalSolver.
            max_events: Bound of the event log (0: unbounded); past it the oldest half goes.
            joint_limits: Enforce the joint limits of the tasks' robot (at q, or at the robot's last update for step(dt)): bounds on qdot at level 0, strict, above every task (see Robot.velocity_bounds). A joint already past a limit is brought back at bounded speed; the free flyer is never bounded.
            limit_margin: Distance kept from the position limits [rad or m], >= 0.
            limit_gain: Fraction of the distance to a position limit one step may cover, in (0, 1]: the bound gain * (q_max - q) / dt.
            limit_acceleration: Braking deceleration [rad/s^2 or m/s^2], > 0: the bound sqrt(2 a (q_max - q)) lets a joint stop before its limit (inf: none).
            null_space_fade: K >= 0 of the fading null space of the damped levels (0: off, the default; see HierarchicalSolver). Refused (at push) for tasks with inequality rows.

        Raises:
            InvalidInputError: a value of the wrong type, negative or not finite, an unknown name.
        """

    def push(self, task: Task, duration: float | None = None) -> None:
        """
        Adds task at the lowest priority (activation at the bottom, eq. 19), over duration [s] (None: the stack's default).

        Raises:
            InvalidInputError: a bad duration, not a task, or a task of another nv.
            DuplicateTaskError: a task of that name is in the stack.
        """

    def insert(self, task: Task, level: int, duration: float | None = None) -> None:
        """
        Adds task at level (0: highest): activation at the bottom, then swaps upward.

        Raises:
            InvalidInputError: a bad level, duration or task.
            DuplicateTaskError: a task of that name is in the stack.
        """

    def remove(self, name: str, duration: float | None = None) -> None:
        """
        Removes a task: swaps downward, then deactivation at the bottom.

        Raises:
            UnknownTaskError: no such task in the requested order.
            InvalidInputError: a bad name or duration.
        """

    def swap(self, a: str, b: str, duration: float | None = None) -> None:
        """
        Exchanges the priorities of two tasks (successive adjacent swaps).

        Raises:
            UnknownTaskError: a or b not in the requested order.
            InvalidInputError: a == b, or a bad name or duration.
        """

    def move(self, name: str, level: int, duration: float | None = None) -> None:
        """
        Moves a task to level (successive adjacent swaps).

        Raises:
            UnknownTaskError: no such task.
            InvalidInputError: a bad name, level or duration.
        """

    def clear(self, duration: float | None = None) -> None:
        """
        Removes every task.

        Raises:
            InvalidInputError: a bad duration.
        """

    def replace(self, name: str, task: Task, duration: float | None = None) -> None:
        """
        Puts task at the level of the task name, which leaves.

        One blend of the stack with name and the stack with task at that level, (1 - alpha) x[..., name, ...] + alpha x[..., task, ...]: the levels above are the same in both, so they are undisturbed. At the torque level, this is how a rigid contact becomes a free frame (its force going continuously to zero) and back. The blend starts when no other transition runs, and requests made meanwhile wait for it; replacing back while it runs reverses it.

        Args:
            name: The task that leaves.
            task: The task that takes its level (a name not in the stack).
            duration: Of the blend [s]; None uses the stack's default.

        Raises:
            UnknownTaskError: no task name in the requested order.
            DuplicateTaskError: a task named like task is in the stack.
            InvalidInputError: a bad duration or task.
        """

    def step(self, dt: float, q: ArrayLike | None = None) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu')]:
        """
        Returns qdot (nv,) at the stack's current time, then advances its clock by dt.

        Requests made since the last step are applied (and logged) at the current time; a transition started now contributes with alpha = 0 at this step, alpha advancing by dt / duration (through the profile) at each following step.

        Args:
            dt: Control period [s], finite and >= 0.
            q: Configuration (nq,) at which the robot tasks are evaluated: every robot of the stack's tasks is updated once, then each task once, then the cascade -- the whole control cycle in one C++ call, with the GIL released (a task written in Python takes it back for its own evaluation). Without q, robot tasks are evaluated at their robot's last update.

        Raises:
            InvalidInputError: bad dt or q, or a task's J/ref of the wrong shape or not finite; the stack, its clock and its transitions are unchanged.
        """

    def step_integrate(self, dt: float, q: ArrayLike, robot: Robot, out: tuple[NDArray[numpy.float64], NDArray[numpy.float64]] | None = None) -> tuple[NDArray[numpy.float64], NDArray[numpy.float64]]:
        """
        One control cycle in one C++ call: step(dt, q), then the next configuration.

        The same as qdot = stack.step(dt, q); q_next = robot.integrate(q, qdot, dt) (q_next = q (+) qdot dt), with one crossing into C++ instead of two: what a Python control loop runs, qdot, q = stack.step_integrate(dt, q, robot).

        Args:
            dt: Control period [s], finite and >= 0.
            q: Configuration (nq,) of robot at which the tasks are evaluated.
            robot: The robot whose configuration is integrated (its nv is the stack's).
            out: None (new arrays are returned), or a tuple (qdot, q_next) of float64 arrays
                (nv,) and (nq,) that are written and returned: a loop that allocates nothing,
                e.g. stack.step_integrate(dt, q, robot, out=(qdot, q)) updates q in place.

        Returns:
            (qdot, q_next): qdot (nv,) [rad/s, m/s] and the configuration (nq,) after dt (out itself when given).

        Raises:
            InvalidInputError: bad dt, q or out, a robot of another nv, or a task's J/ref of the wrong shape or not finite; the stack, its clock, the robots and out are unchanged.
        """

    def set_bounds(self, lower: ArrayLike, upper: ArrayLike) -> None:
        """
        Bounds lower <= qdot <= upper from the next step on, above every task.

        For a stack without a robot, or bounds of one's own (e.g. a velocity budget); with a robot and joint_limits, they are intersected with its limits (a joint where the two do not overlap keeps the robot's).

        Args:
            lower: (nv,) [rad/s or m/s]; -inf for none.
            upper: (nv,); inf for none.

        Raises:
            InvalidInputError: a wrong size, NaN, or lower > upper; nothing changes.
        """

    def clear_bounds(self) -> None:
        """
        Removes the bounds of set_bounds at the next step (the robot's limits stay).
        """

    @property
    def bounds(self) -> object:
        """(lower, upper) used by the last step, or None if it was not bounded."""

    @property
    def saturation(self) -> list[Saturation]:
        """
        The joints held at a bound by the last step (list of Saturation: joint, side, value, level -- the first level whose objective the bound holds back, len(levels) for the minimum-norm level -- and multiplier >= 0; during a blend, those held by the first alternative of each transition and the levels below).
        """

    @property
    def active_set_changes(self) -> int:
        """
        Bounds added or released by the last step's active sets, summed over the levels it solved under the bounds.
        """

    @property
    def order(self) -> list[str]:
        """The requested priority order (names, level 0 first)."""

    @property
    def busy(self) -> bool:
        """Whether requests are pending or transitions are under way."""

    @property
    def time(self) -> float:
        """The stack's clock [s] (the sum of the dt of every step)."""

    @property
    def active(self) -> list[ActiveEntry]:
        """
        The stack as computed at the last step (list of ActiveEntry: name, level, state, weight).
        """

    @property
    def transitions(self) -> list[TransitionInfo]:
        """
        The transitions under way (list of TransitionInfo: kind, tasks, alpha...).
        """

    @property
    def events(self) -> list[Event]:
        """What happened and when (list of Event: time, kind, task, other...)."""

    def clear_events(self) -> None:
        """Forgets the event log (it grows with every operation)."""

    @property
    def diagnostics(self) -> list[LevelDiagnostics]:
        """
        Per level of the last step (list of LevelDiagnostics: rank, residual, nullspace_dim).
        """

    @property
    def qdot(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """The last step's output (nv,) [rad/s, m/s]."""

    def blend(self) -> list[BlendLaw]:
        """
        The strict laws the last step blended (list of BlendLaw), weights summing to 1.

        Unbounded, qdot = sum(law.weight * law's strict hierarchy); bounded, each law is solved under the bounds. A swap gives its two orders (eq. 18), a level being (de)activated the stacks with and without it (eq. 19 and its extension), a direct blend its two stacks; a law is one combination of them. Laws of weight 0 are left out; empty before the first step.
        """

    @property
    def nv(self) -> int:
        """Number of velocity variables."""

    def task(self, name: str) -> Task:
        """
        The task object named name (as given to push/insert), requested or still in the stack.

        Raises:
            UnknownTaskError: no such task.
        """

    def task_names(self) -> list[str]:
        """
        Names of the tasks the next step may read: requested, or still in the stack.
        """

    @property
    def tasks(self) -> dict:
        """
        Tasks requested or still in the stack, by name (a dict; a task that leaves while another thread steps may be left out).
        """

    def __len__(self) -> int:
        """Number of tasks in the requested order."""

    def __iter__(self) -> Iterator:
        """The names of the requested order, level 0 first."""

    def __repr__(self) -> str:
        """Stack(nv=..., order=[...], mode='...', busy=...)."""

    @property
    def options(self) -> StackOptions:
        """The stack's settings (a copy)."""

    @property
    def duration(self) -> float:
        """Default transition duration [s]."""

    @property
    def damping(self) -> float:
        """Damping delta of the tasks without their own [units of J^2]."""

    @property
    def profile(self) -> Profile:
        """Transition profile (a Profile)."""

    @property
    def mode(self) -> Mode:
        """Smooth or classic (a Mode)."""

    @property
    def strategy(self) -> Strategy:
        """Sequential or direct (a Strategy)."""

    @property
    def method(self) -> Method:
        """Blend or activation (a Method)."""

def profile_value(profile: str, s: float) -> float:
    """
    alpha(s) of a transition profile, s the normalised time (clamped to [0, 1]).

    Raises:
        InvalidInputError: an unknown profile name, s not finite.
    """

def profile_derivative(profile: str, s: float, order: int = 1) -> float:
    """
    d^order alpha / ds^order of a transition profile at s (order 0, 1 or 2; 0 outside
    [0, 1], where alpha is constant).

    Raises:
        InvalidInputError: an unknown profile name, s not finite, an order other
            than 0, 1, 2.
    """

def profile_max_slope(profile: str) -> float:
    """
    max |d alpha/ds| of a profile over [0, 1] (1, 3/2, 15/8).

    Raises:
        InvalidInputError: an unknown profile name.
    """

class Robot:
    """
    A robot model on Pinocchio's C++ library, updated once per control step for every task that reads it.
    """

    def __init__(self, urdf: str, srdf: str = '', free_flyer: bool = False, reference: str = 'half_sitting', locked_joints: Sequence[str] = [], name: str = '', rotor_parameters: bool = True, armature: ArrayLike | None = None) -> None:
        """
        Builds the model from a URDF and an optional SRDF.

        Args:
            urdf: The URDF, a path or the XML text.
            srdf: The SRDF (path or XML) of the reference configurations; '': none.
            free_flyer: Whether to add a free-flyer root joint.
            reference: The SRDF configuration that becomes q0 (the neutral one if it is '' or 'half_sitting' and the SRDF has none of that name).
            locked_joints: Joints removed from the model at their value in q0.
            name: The robot's name ('': the model's).
            rotor_parameters: Whether the SRDF's rotor parameters (<rotor_params>: rotor inertia I_r and gear ratio n per joint) set the armature I_r n^2 of their joints.
            armature: The armature of each actuated velocity coordinate (v_indices order, after locking; one entry: all of them) [kg.m^2 or kg], finite and >= 0, instead of the SRDF's; None: the SRDF's.

        Raises:
            InvalidInputError: a file not found, a model that cannot be read, bad rotor parameters or armature.
            UnknownNameError: an unknown locked joint or reference configuration.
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
    def armature(self) -> object:
        """
        The armature of every velocity coordinate (nv,) [kg.m^2 or kg; 0 on a free-flyer root], read-only: the motors' inertia at the joints, on the diagonal of the mass matrix of InverseDynamics (Pinocchio's crba adds it).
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
    def q_indices(self) -> object:
        """
        Indices in q of the actuated joints' coordinates (read-only, model order).
        """

    @property
    def v_indices(self) -> object:
        """
        Indices in v of the actuated joints' velocities (read-only, model order).
        """

    @property
    def lower_limits(self) -> object:
        """
        Lower position limits of the actuated joints, over q[q_indices] (m or rad).
        """

    @property
    def upper_limits(self) -> object:
        """
        Upper position limits of the actuated joints, over q[q_indices] (m or rad).
        """

    @property
    def velocity_limits(self) -> object:
        """
        Velocity limits of the actuated joints, over v[v_indices] (m/s or rad/s).
        """

    @property
    def effort_limits(self) -> object:
        """Effort limits of the actuated joints, over v[v_indices] (N or N.m)."""

    def velocity_bounds(self, q: ArrayLike, dt: float, margin: float = 0.0, gain: float = 0.5, acceleration: float = 10.0) -> tuple:
        """
        The bounds on qdot that a Stack enforces at q.

        For a joint with position limits [q-, q+] (revolute or prismatic), at the distance d = q+ - margin - q to its upper limit: u = min(v_max, gain d / dt, sqrt(2 a d)) (d >= 0), u = max(-v_max, gain d / dt) (d < 0), and the mirror for the lower bound: with q + dt qdot, a joint inside its range never leaves it and one outside comes back at bounded speed; continuous in q, never infeasible (lower <= upper). Free-flyer and continuous joints: +-velocity limit (+-inf where the model has none).

        Args:
            q: Configuration (nq,).
            dt: Control period [s], > 0.
            margin: Distance kept from the position limits [rad or m], >= 0.
            gain: In (0, 1].
            acceleration: Braking deceleration a [rad/s^2], > 0 (inf: none).

        Returns:
            (lower, upper), each (nv,) [rad/s or m/s].

        Raises:
            InvalidInputError: a bad q or setting.
        """

    @property
    def frame_names(self) -> list[str]:
        """Every frame of the model, by id."""

    def joint_id(self, name: str) -> int:
        """
        The Pinocchio joint id of a joint.

        Raises:
            UnknownNameError: no such joint (with close matches).
        """

    def joint_q_index(self, name: str) -> int:
        """
        Index in q of the first coordinate of a joint.

        Raises:
            UnknownNameError: no such joint.
        """

    def joint_v_index(self, name: str) -> int:
        """
        Index in v of the first velocity of a joint.

        Raises:
            UnknownNameError: no such joint.
        """

    def joint_nq(self, name: str) -> int:
        """
        Number of configuration coordinates of a joint (2 for a continuous joint: cos, sin).

        Raises:
            UnknownNameError: no such joint.
        """

    def validate_configuration(self, q: ArrayLike, what: str = 'q') -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        A normalized copy of q (nq,) after checking it.

        Args:
            q: The configuration (nq,).
            what: Its name in the error message.

        Raises:
            InvalidInputError: not of shape (nq,), not finite, or a quaternion (unit complex) off the unit sphere by more than quaternion_tolerance.
        """

    def update(self, q: ArrayLike) -> None:
        """
        Computes the kinematics at q (nq,) once for every task (joint placements and Jacobians, frame placements; the CoM on request). A bit-identical q is skipped.

        Raises:
            InvalidInputError: a bad q; the robot is then left unchanged.
        """

    def integrate(self, q: ArrayLike, v: ArrayLike, dt: float = 1.0) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu')]:
        """
        The configuration q (+) v dt (nq,), a new one, as pin.integrate.

        Args:
            q: A configuration (nq,).
            v: A velocity (nv,) [rad/s, m/s].
            dt: The time it is applied for [s].

        Raises:
            InvalidInputError: a bad q, v or dt.
        """

    def difference(self, q0: ArrayLike, q1: ArrayLike) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        The tangent vector v (nv,) with integrate(q0, v, 1) = q1 (rad, m), as pin.difference.

        Raises:
            InvalidInputError: a bad q0 or q1.
        """

    def neutral(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """The neutral configuration (nq,) of the model."""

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
        """
        The CoM Jacobian dc/dv in the world (3, nv) (m per unit of v), computed once per update.
        """

class RobotTask(Task):
    """
    Base of the tasks on a Robot: e(q), J = de/dq and e_dot* = -gain e + feedforward. Subclass it in Python with compute_error() and compute_jacobian() for a custom task.
    """

    def __init__(self, name: str, robot: Robot, dim: int, gain: float = 1.0, inequality_dim: int = 0) -> None:
        """
        A task of dim rows on robot, gain lambda >= 0 [1/s], and inequality_dim inequality rows (compute_inequalities() returns (C, lower, upper) for lower <= C qdot <= upper; dim may then be 0, and compute_error/compute_jacobian are not called).

        Raises:
            InvalidInputError: an empty name, a bad dim, no robot, a gain < 0 or not finite.
        """

    @property
    def robot(self) -> Robot:
        """The robot the task reads."""

    @property
    def gain(self) -> float:
        """lambda >= 0 (1/s) in e_dot* = -lambda e + e_dot_ff."""

    @gain.setter
    def gain(self, arg: float, /) -> None: ...

    @property
    def feedforward(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')] | None:
        """
        The feedforward e_dot_ff (dim,) added to the reference (a copy), or None (zero); set: InvalidInputError on a bad size or a non-finite value.
        """

    @feedforward.setter
    def feedforward(self, arg: ArrayLike | None, /) -> None: ...

    @property
    def last_error(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        The error e (dim,) at the last update (the stack's step, or update()); m and rad.
        """

    def update(self) -> None:
        """
        Recomputes e, J and e_dot* at the robot's last update (NotUpdatedError before).
        """

    def compute_error(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        e(q), shape (dim,), at the robot's last update (the task's units: m, rad).
        """

    def compute_jacobian(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """J = de/dq in the tangent space, shape (dim, nv)."""

    def compute_reference(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """e_dot* = -gain e + feedforward, shape (dim,) (the task's units per s)."""

    def compute(self) -> tuple[Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]]:
        """(J, e_dot*) together: what the stack reads at each step."""

class FrameTask(RobotTask):
    """The placement of a frame driven to a target placement."""

    def __init__(self, name: str, robot: Robot, frame: str, target: Annotated[NDArray[numpy.float64], dict(shape=(4, 4), order='F')] | None = None, error: str = 'log6', mask: Sequence[bool] = [True, True, True, True, True, True], gain: float = 1.0) -> None:
        """
        The frame's placement driven to target (4 x 4 homogeneous, world; None: the placement at the robot's q0), error 'log6' or 'decoupled', mask of the 6 rows (x, y, z, rx, ry, rz) kept.

        Raises:
            UnknownNameError: no such frame.
            InvalidInputError: a bad target, error, mask or gain.
        """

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

    def __init__(self, name: str, robot: Robot, frame: str, reference_frame: str, target: Annotated[NDArray[numpy.float64], dict(shape=(4, 4), order='F')] | None = None, mask: Sequence[bool] = [True, True, True, True, True, True], gain: float = 1.0) -> None:
        """
        The pose of frame in reference_frame driven to target (4 x 4 homogeneous; None: the relative pose at q0), mask of the 6 rows kept.

        Raises:
            UnknownNameError: no such frame.
            InvalidInputError: a bad target, mask or gain.
        """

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

    def __init__(self, name: str, robot: Robot, joints: Sequence[str], values: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')] | None = None, gain: float = 1.0) -> None:
        """
        The named joints driven to values (their coordinates, in order; None: q0).

        Raises:
            UnknownNameError: no such joint.
            InvalidInputError: no joints, a repeated joint, bad values or gain.
        """

class PostureTask(JointSpaceTask):
    """Every actuated joint driven to a configuration."""

    def __init__(self, name: str, robot: Robot, target: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')] | None = None, gain: float = 1.0) -> None:
        """
        Every actuated joint driven to target (a configuration (nq,); None: q0).

        Raises:
            InvalidInputError: a bad target or gain.
        """

class ComTask(RobotTask):
    """The centre of mass driven to a target."""

    def __init__(self, name: str, robot: Robot, target: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] | None = None, mask: Sequence[bool] = [True, True, True], gain: float = 1.0) -> None:
        """
        The centre of mass driven to target (3,) in the world [m] (None: the CoM at q0), mask of the x, y, z rows kept.

        Raises:
            InvalidInputError: a bad target, mask or gain.
        """

class ContactType(enum.StrEnum):
    """How a contact holds its frame."""

    def __str__(self, /):
        """Return str(self)."""

    FRAME_6D = 'frame_6d'
    """
    The frame's placement is fixed: 6 rows (LOCAL), its force the wrench [N; N.m] in the frame's axes.
    """

    POINT_3D = 'point_3d'
    """The frame's origin is fixed: 3 rows, its force (N) in the world axes."""

class Contact:
    """One rigid contact of an InverseDynamics (read-only)."""

    @property
    def name(self) -> str:
        """The contact's name."""

    @property
    def frame_id(self) -> int:
        """The Pinocchio id of its frame."""

    @property
    def type(self) -> ContactType:
        """Its ContactType."""

    @property
    def offset(self) -> int:
        """Its first entry in f (x[nv + offset])."""

    @property
    def size(self) -> int:
        """Its number of force entries (6 or 3)."""

    @property
    def force_reference(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        f_ref of the force regularisation (size,), N and N.m in the force's axes.
        """

class FrameAccelerationTarget:
    """
    a* = a_ref - kp log6(T*^-1 T) - kd (nu - nu_ref), in the frame's LOCAL axes.
    """

    def __init__(self, placement: ArrayLike | None = None, velocity: ArrayLike = ..., acceleration: ArrayLike = ..., kp: float = 0.0, kd: float = 0.0) -> None:
        """
        A target: placement T* (4 x 4 homogeneous, world, m; None: identity), velocity nu_ref (6,) [m/s; rad/s] and acceleration a_ref (6,) [m/s^2; rad/s^2] in the frame's LOCAL axes, kp >= 0 [1/s^2], kd >= 0 [1/s].

        Raises:
            InvalidInputError: a value not finite, a placement not rigid, a gain < 0.
        """

    @property
    def placement(self) -> Annotated[NDArray[numpy.float64], dict(shape=(4, 4), order='F')]:
        """
        T* (4 x 4 homogeneous, world frame, m); set: InvalidInputError unless rigid.
        """

    @placement.setter
    def placement(self, arg: ArrayLike, /) -> None: ...

    @property
    def velocity(self) -> Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')]:
        """nu_ref (6,) [m/s; rad/s], LOCAL axes; set: finite."""

    @velocity.setter
    def velocity(self, arg: ArrayLike, /) -> None: ...

    @property
    def acceleration(self) -> Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')]:
        """a_ref (6,) [m/s^2; rad/s^2], LOCAL axes; set: finite."""

    @acceleration.setter
    def acceleration(self, arg: ArrayLike, /) -> None: ...

    @property
    def kp(self) -> float:
        """Stiffness kp >= 0 [1/s^2]."""

    @kp.setter
    def kp(self, arg: float, /) -> None: ...

    @property
    def kd(self) -> float:
        """Damping kd >= 0 [1/s]."""

    @kd.setter
    def kd(self, arg: float, /) -> None: ...

class InverseDynamics:
    """
    The rigid-contact inverse dynamics of a Robot as levels over x = (v_dot, f); compute() once per step, then the stack's step, then torque(x).
    """

    def __init__(self, robot: Robot) -> None:
        """
        The dynamics of robot (its own Pinocchio data: the robot's kinematics are not touched).

        Raises:
            InvalidInputError: robot is not a Robot.
        """

    def add_contact(self, name: str, frame: str, type: str = ContactType.FRAME_6D) -> None:
        """
        Adds a contact on a frame (its force entries follow the existing ones). Declare every candidate contact before making the tasks: they fix nx.

        Raises:
            UnknownNameError: no such frame.
            DuplicateTaskError: a contact of that name exists.
            InvalidInputError: an empty name.
        """

    def remove_contact(self, name: str) -> None:
        """
        Removes a contact (the tasks made before can no longer be evaluated).

        Raises:
            UnknownTaskError: no such contact.
        """

    @property
    def contacts(self) -> list[str]:
        """The contacts' names, in the order of their force entries."""

    def contact(self, name: str) -> Contact:
        """
        A copy of the named Contact.

        Raises:
            UnknownTaskError: no such contact.
        """

    def set_force_reference(self, name: str, f: ArrayLike) -> None:
        """
        f_ref of a contact (size,) [N, N.m], for the force regularisation.

        Raises:
            UnknownTaskError: no such contact.
            InvalidInputError: a wrong size or a value not finite.
        """

    @property
    def nv(self) -> int:
        """Dimension of v_dot (the robot's nv)."""

    @property
    def nf(self) -> int:
        """Number of contact force entries."""

    @property
    def nx(self) -> int:
        """nv + nf: the variables x = (v_dot, f)."""

    @property
    def nu(self) -> int:
        """Unactuated rows (6 for a free flyer)."""

    @property
    def na(self) -> int:
        """Actuated rows: the number of torques."""

    @property
    def level_zero_rows(self) -> int:
        """nu + nf."""

    @property
    def unactuated_indices(self) -> Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C')]:
        """Indices in v of the unactuated (floating-base) coordinates."""

    @property
    def actuated_indices(self) -> Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C')]:
        """Indices in v of the actuated coordinates (the order of tau)."""

    def compute(self, q: ArrayLike, v: ArrayLike) -> None:
        """
        Computes M, h, the contact Jacobians and drifts, level 0 and the torque map at (q (nq,), v (nv,) [m/s, rad/s]).

        Raises:
            InvalidInputError: a bad q or v (nothing changed).
            NumericalError: the model produced a non-finite value.
        """

    @property
    def is_computed(self) -> bool:
        """Whether compute() ran since the last contact change."""

    @property
    def mass_matrix(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """M (nv, nv) [kg, kg.m, kg.m^2]; NotUpdatedError before compute()."""

    @property
    def nonlinear_effects(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """h = C(q, v) v + g(q) (nv,) [N, N.m]."""

    @property
    def contact_jacobian(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """J_c (nf, nv), the contacts' rows stacked."""

    @property
    def contact_drift(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """Jdot_c v (nf,) [m/s^2, rad/s^2]."""

    @property
    def level_zero_matrix(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """A0 (level_zero_rows, nx): [M_u -J_c,u^T; J_c 0]."""

    @property
    def level_zero_vector(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """b0 (level_zero_rows,): [-h_u; -Jdot_c v]."""

    @property
    def torque_matrix(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """T (na, nx) of tau = T x + t."""

    @property
    def torque_offset(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """t = h_a (na,) [N, N.m]."""

    def torque(self, x: ArrayLike) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        tau = T x + t (na,) [N, N.m] for x (nx,).

        Raises:
            NotUpdatedError: before compute().
            InvalidInputError: a wrong size or a value not finite.
        """

    @property
    def effort_limits(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """The model's effort limits on the actuated coordinates (na,) [N, N.m]."""

    def effort_excess(self, tau: ArrayLike) -> float:
        """
        max_i (|tau_i| - limit_i) [N, N.m]: <= 0 within the limits.

        Raises:
            InvalidInputError: a wrong size or a value not finite.
        """

    def com_position(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """The centre of mass (3,) in the world [m] at the last compute()."""

    def com_velocity(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """The CoM velocity J_com v (3,) [m/s] at the last compute()."""

class DynamicsTask(Task):
    """
    A task over x = (v_dot, f) on an InverseDynamics (nv = nx columns): it reads the dynamics' last compute().
    """

    @property
    def dynamics(self) -> InverseDynamics:
        """The InverseDynamics it reads."""

    def update(self) -> None:
        """
        Recomputes J and ref at the dynamics' last compute() (what the stack does).

        Raises:
            NotUpdatedError: before compute().
            InvalidInputError: the dynamics' contacts changed since the task was made.
        """

class FloatingBaseTask(DynamicsTask):
    """[M_u -J_c,u^T] x = -h_u: the unactuated rows (exact, damping 0)."""

    def __init__(self, name: str, dynamics: InverseDynamics) -> None:
        """
        The floating base's rows (N, N.m).

        Raises:
            InvalidInputError: no dynamics, a fixed-base robot.
        """

class ContactTask(DynamicsTask):
    """[J_c 0] x = -Jdot_c v for one contact (exact, damping 0)."""

    def __init__(self, name: str, dynamics: InverseDynamics, contact: str) -> None:
        """
        The contact's frame does not accelerate (m/s^2, rad/s^2).

        Raises:
            UnknownTaskError: no such contact.
            InvalidInputError: a bad name or dynamics.
        """

    @property
    def contact(self) -> str:
        """The contact's name."""

class ZeroForceTask(DynamicsTask):
    """[0 S_c] x = 0: one contact carries no force (exact, damping 0)."""

    def __init__(self, name: str, dynamics: InverseDynamics, contact: str) -> None:
        """
        The contact's force entries are zero (N, N.m): its frame is free.

        Raises:
            UnknownTaskError: no such contact.
            InvalidInputError: a bad name or dynamics.
        """

    @property
    def contact(self) -> str:
        """The contact's name."""

class FrameAccelerationTask(DynamicsTask):
    """
    [J_LOCAL 0] x = a* - Jdot v: a frame's LOCAL acceleration driven by a PD.
    """

    def __init__(self, name: str, dynamics: InverseDynamics, frame: str, target: FrameAccelerationTarget, mask: Sequence[bool] = [True, True, True, True, True, True]) -> None:
        """
        The frame's acceleration driven by target (a FrameAccelerationTarget), mask of the 6 rows (x, y, z, rx, ry, rz) kept [m/s^2, rad/s^2].

        Raises:
            UnknownNameError: no such frame.
            InvalidInputError: a bad target or mask.
        """

    @property
    def frame_id(self) -> int:
        """The frame's Pinocchio id."""

    @property
    def mask(self) -> list[bool]:
        """The rows kept."""

    @property
    def target(self) -> FrameAccelerationTarget:
        """The FrameAccelerationTarget (a copy); set: validated first."""

    @target.setter
    def target(self, arg: FrameAccelerationTarget, /) -> None: ...

class RelativeFrameAccelerationTask(DynamicsTask):
    """
    [J_rel 0] x = a_ref - kp log6(T*^-1 T_BA) - kd (nu_rel - nu_ref) - drift: the pose of frame A in reference_frame B, in A's LOCAL axes (invariant to the floating base).
    """

    def __init__(self, name: str, dynamics: InverseDynamics, frame: str, reference_frame: str, target: FrameAccelerationTarget, mask: Sequence[bool] = [True, True, True, True, True, True]) -> None:
        """
        A's pose in B driven by target (its placement: T*_BA; velocity and acceleration: A's relative to B) [m/s^2, rad/s^2], mask of the 6 rows kept.

        Raises:
            UnknownNameError: no such frame.
            InvalidInputError: the same frame twice, a bad target or mask.
        """

    @property
    def frame_id(self) -> int:
        """Frame A's Pinocchio id."""

    @property
    def reference_frame_id(self) -> int:
        """Frame B's Pinocchio id."""

    @property
    def mask(self) -> list[bool]:
        """The rows kept."""

    @property
    def target(self) -> FrameAccelerationTarget:
        """The FrameAccelerationTarget of T_BA (a copy); set: validated first."""

    @target.setter
    def target(self, arg: FrameAccelerationTarget, /) -> None: ...

class ComAccelerationTask(DynamicsTask):
    """
    [J_com 0] x = a_ref - kp (c - c*) - kd (c_dot - c_dot*) - Jdot_com v (world axes).
    """

    def __init__(self, name: str, dynamics: InverseDynamics, position: ArrayLike | None = None, kp: float = 0.0, kd: float = 0.0, mask: Sequence[bool] = [True, True, True]) -> None:
        """
        The CoM's acceleration [m/s^2] driven to position c* (3,) [m] (None: the CoM at the last compute, or at q0), kp >= 0 [1/s^2], kd >= 0 [1/s], mask of x, y, z.

        Raises:
            InvalidInputError: a bad position, gain or mask.
        """

    @property
    def position(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """c* (3,) [m]."""

    @property
    def velocity(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """c_dot* (3,) [m/s]."""

    @property
    def acceleration(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """a_ref (3,) [m/s^2]."""

    @property
    def kp(self) -> float:
        """kp [1/s^2]."""

    @property
    def kd(self) -> float:
        """kd [1/s]."""

    def set_target(self, position: ArrayLike, velocity: ArrayLike = ..., acceleration: ArrayLike = ...) -> None:
        """
        Sets c* [m], c_dot* [m/s], a_ref [m/s^2].

        Raises:
            InvalidInputError: a value not finite (nothing changed).
        """

    def set_gains(self, kp: float, kd: float) -> None:
        """
        Sets kp [1/s^2] and kd [1/s].

        Raises:
            InvalidInputError: a gain < 0 or not finite (nothing changed).
        """

class PostureAccelerationTask(DynamicsTask):
    """[I_j 0] x = -kp difference(q*, q)_j - kd v_j over the task's joints."""

    def __init__(self, name: str, dynamics: InverseDynamics, target: ArrayLike | None = None, kp: float = 0.0, kd: float = 0.0, joints: Sequence[str] = []) -> None:
        """
        The joints' accelerations [rad/s^2, m/s^2] driven to target (nq,) (None: q0), kp >= 0 [1/s^2], kd >= 0 [1/s]; joints: [] for every actuated joint.

        Raises:
            UnknownNameError: no such joint.
            InvalidInputError: a bad target or gain, a repeated joint.
        """

    @property
    def v_indices(self) -> Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C')]:
        """Indices in v of the task's rows."""

    @property
    def target(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        q* (nq,), normalised; set: validated like a configuration (InvalidInputError).
        """

    @target.setter
    def target(self, arg: ArrayLike, /) -> None: ...

    @property
    def kp(self) -> float:
        """kp [1/s^2]."""

    @property
    def kd(self) -> float:
        """kd [1/s]."""

    def set_gains(self, kp: float, kd: float) -> None:
        """
        Sets kp [1/s^2] and kd [1/s].

        Raises:
            InvalidInputError: a gain < 0 or not finite (nothing changed).
        """

class ForceRegularisationTask(DynamicsTask):
    """[0 I] x = f_ref: the contact forces towards the dynamics' references."""

    def __init__(self, name: str, dynamics: InverseDynamics) -> None:
        """
        Every contact force towards its reference [N, N.m] (set_force_reference).

        Raises:
            InvalidInputError: no dynamics, no contacts.
        """

class PairDistance:
    """The distance of one pair of geometries in reach (m, world)."""

    @property
    def first(self) -> str:
        """The first geometry's name."""

    @property
    def second(self) -> str:
        """The second geometry's name (the obstacle in a robot-obstacle pair)."""

    @property
    def distance(self) -> float:
        """m; negative when penetrating."""

    @property
    def p1(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """Witness point on the first geometry (3,)."""

    @property
    def p2(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """Witness point on the second geometry (3,)."""

    @property
    def normal(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """Unit normal from the first to the second."""

    def __repr__(self) -> str:
        """PairDistance('first', 'second', distance)."""

class CollisionModel:
    """
    Collision distances of a robot's geometries (self pairs, minus the SRDF's disabled pairs; without an SRDF, minus adjacent links) and with obstacles in the world, and the velocity-damper rows c qdot >= -gain (d - safety) / (influence - safety) [m/s] with c = n^T (J2(p2) - J1(p1)). Meshes are used as their convex hulls. See docs/architecture.md, 'Collision distances'.
    """

    def __init__(self, robot: Robot, urdf: str, srdf: str = None, package_dirs: Sequence[str] = None) -> None:
        """
        Reads the URDF's (path or XML) collision geometry for `robot`; `srdf` (path or XML, optional) disables pairs; `package_dirs` hold the `package://` meshes.
        """

    def add_sphere(self, name: str, radius: float, placement: object, links: Sequence[str] = None) -> None:
        """
        A sphere (radius m) at a placement (4 x 4); paired with every robot geometry, or with those of `links`.
        """

    def add_box(self, name: str, size: ArrayLike, placement: object, links: Sequence[str] = None) -> None:
        """A box of full side lengths `size` (3,) m, centred at the placement."""

    def add_capsule(self, name: str, radius: float, length: float, placement: object, links: Sequence[str] = None) -> None:
        """
        A capsule: a segment of `length` m along the placement's z axis, radius m.
        """

    def add_cylinder(self, name: str, radius: float, length: float, placement: object, links: Sequence[str] = None) -> None:
        """
        A cylinder of `radius` and `length` m along the placement's z axis, centred.
        """

    def add_half_space(self, name: str, normal: ArrayLike, offset: float, placement: object = None, links: Sequence[str] = None) -> None:
        """
        The solid half-space {x : normal . x <= offset} (in the placement's frame).
        """

    def add_mesh(self, name: str, path: str, placement: object, scale: ArrayLike | None = None, links: Sequence[str] = None) -> None:
        """A mesh file, scaled per axis, used as its convex hull."""

    def set_obstacle_placement(self, name: str, placement: object) -> None:
        """Moves an obstacle (4 x 4 placement in the world)."""

    def set_obstacle_velocity(self, name: str, velocity: ArrayLike) -> None:
        """
        An obstacle's linear velocity in the world (3,) m/s (default 0): the collision rows then make the robot give way to it. Moving its placement is the caller's.
        """

    def obstacle_velocity(self, name: str) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """An obstacle's linear velocity (3,) m/s."""

    def obstacle_placement(self, name: str) -> Annotated[NDArray[numpy.float64], dict(shape=(4, 4), order='F')]:
        """An obstacle's placement (4 x 4)."""

    def remove_obstacle(self, name: str) -> None:
        """Removes an obstacle and its pairs."""

    @property
    def obstacle_names(self) -> list[str]:
        """The obstacles' names, in the order they were added."""

    @property
    def geometry_names(self) -> list[str]:
        """The robot's geometries, then the obstacles."""

    @property
    def pairs(self) -> list[tuple[str, str]]:
        """The watched pairs, as (first, second) geometry names."""

    def compute(self, influence: float) -> list[PairDistance]:
        """
        The pairs closer than `influence` (m, > 0) at the robot's last update, with their distance, witness points and normal.
        """

    def compute_all(self) -> list[PairDistance]:
        """
        Every pair's exact distance, without the broadphase (slower; a reference).
        """

    def rows(self, safety: float, influence: float, gain: float) -> tuple[Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], list[tuple[str, str]]]:
        """
        The damper rows of the last compute()'s pairs closer than `influence`: (C (k, nv), lower (k,) m/s, the pairs' names), for C qdot >= lower.
        """

class CollisionTask(Task):
    """
    Collision avoidance as a task of inequality rows: at each step, one velocity-damper row per pair of the collision model within `influence` (m),

        n^T (J2(p2) - J1(p1)) qdot >= -gain r / (1 - r) - n^T v   [m/s],
        r = (d - safety) / (influence - safety),

    v the obstacle's velocity (0 for a self pair or a still obstacle): 0 at d = safety, the linear damper's slope -gain / (influence - safety) there (pushing apart below it), -inf as the pair comes into reach, so a row always enters inactive, whatever the approach speed, and the law stays continuous. The task has `capacity` rows; the pairs in reach fill them in pair order, the rest are free rows (never active); with more pairs in reach than rows, the most restrictive bounds are kept (the closest pairs, and obstacles coming fastest). Put it above the tasks it must override (level 0 or just below the robot's limits).
    """

    def __init__(self, name: str, robot: Robot, collision: object, capacity: int = 16, safety: float = 0.01, influence: float = 0.05, gain: float = 0.5, pairs: str = 'all') -> None:
        """
        Args:
            name: Unique name in a stack.
            robot: The smoothstack.Robot the model was made for (the stack updates it).
            collision: A smoothstack.CollisionModel of that robot (its obstacles may move).
            capacity: Rows of the task (pairs in reach at once), >= 1.
            safety: Distance d_s kept [m].
            influence: Distance d_i where a pair's row appears [m], > safety.
            gain: Approach speed allowed at d_i [m/s], >= 0.
            pairs: The model's pairs taken: 'all', 'self' (self-collision) or 'obstacles'.

        Raises:
            InvalidInputError: a model of another robot, or bad settings.
        """

    @property
    def pairs(self) -> str:
        """The pairs taken: 'all', 'self' or 'obstacles'."""

    def update(self) -> None:
        """
        Recomputes the distances and the rows at the robot's last update (the stack does it each step).

        Raises:
            NotUpdatedError: before the robot's first update.
        """

    @property
    def safety(self) -> float:
        """d_s [m]."""

    @property
    def influence(self) -> float:
        """d_i [m]."""

    @property
    def gain(self) -> float:
        """Approach speed allowed at d_i [m/s]."""

    def set_settings(self, safety: float, influence: float, gain: float) -> None:
        """Sets the three, validated first."""

    @property
    def pairs_in_reach(self) -> int:
        """Pairs within influence at the last step (rows used: at most capacity)."""

    @property
    def smallest_distance(self) -> float:
        """
        The smallest distance over the pairs in reach at the last step [m] (inf: none in reach).
        """

    @property
    def row_pairs(self) -> list[tuple[str, str]]:
        """
        The pair (first, second geometry names) of each row used at the last step.
        """

class FramePositionBoundTask(Task):
    """
    A frame's position kept in a box of a placement `region` (world): with y = R^T (p - o) its coordinates there [m], lower <= y <= upper (+-inf or None: no bound on that side; one bounded side is a half-space, e.g. the hand above a table: a region on the table top with lower z = 0). Three inequality rows, a velocity damper continuous in q:

        -gain (y - lower) <= R^T J_p qdot <= gain (upper - y)   [m/s],

    J_p the frame's linear Jacobian in world axes. With gain dt < 1 the frame stays inside (to the linearisation error of a step); outside, it comes back at gain times its distance.
    """

    def __init__(self, name: str, robot: Robot, frame: str, region: object = None, lower: ArrayLike | None = None, upper: ArrayLike | None = None, gain: float = 1.0) -> None:
        """
        Args:
            name: Unique name in a stack.
            robot: A smoothstack.Robot.
            frame: The frame whose origin is bounded.
            region: The box's placement (pinocchio.SE3 or 4 x 4, world); None: the world.
            lower: (3,) lower bounds of y [m], -inf for none; None: none.
            upper: (3,) upper bounds of y [m], +inf for none; None: none.
            gain: 1/s, >= 0.

        Raises:
            UnknownNameError: no such frame.
            InvalidInputError: a bad region, lower > upper, NaN bounds, a bad gain.
        """

    @property
    def frame(self) -> str:
        """The frame's name."""

    def update(self) -> None:
        """
        Recomputes y and the rows at the robot's last update (the stack does it each step).

        Raises:
            NotUpdatedError: before the robot's first update.
        """

    @property
    def region(self) -> Annotated[NDArray[numpy.float64], dict(shape=(4, 4), order='F')]:
        """
        The box's placement (4 x 4, world); set: a pinocchio.SE3 or 4 x 4, validated.
        """

    @region.setter
    def region(self, arg: object, /) -> None: ...

    @property
    def position_bounds(self) -> tuple[Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]]:
        """
        (lower, upper), the position bounds (3,) each [m]; the rows' own bounds on C qdot [m/s] are the task's lower and upper.
        """

    def set_position_bounds(self, lower: ArrayLike | None, upper: ArrayLike | None) -> None:
        """Sets both position bounds (None: unbounded), validated first."""

    @property
    def gain(self) -> float:
        """1/s, finite and >= 0."""

    @gain.setter
    def gain(self, arg: float, /) -> None: ...

    @property
    def position(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """y at the last step [m, region coordinates]."""

class ComPolygonTask(Task):
    """
    The centre of mass kept above a convex polygon of the ground (a support polygon), shrunk by `margin` [m]: one row per edge i (outward unit normal n_i, vertex v_i), a velocity damper continuous in q,

        n_i^T J_xy qdot <= gain (n_i^T v_i - margin - n_i^T c)   [m/s],

    c the CoM's (x, y) in the world, J_xy its Jacobian's first two rows. Outside, the CoM comes back at gain times its distance; a margin the polygon cannot hold makes the rows conflict, and the level gets its least violation.
    """

    def __init__(self, name: str, robot: Robot, vertices: ArrayLike, margin: float = 0.0, gain: float = 1.0) -> None:
        """
        Args:
            name: Unique name in a stack.
            robot: A smoothstack.Robot.
            vertices: (k, 2), k >= 3, the polygon's vertices in the world's xy plane [m], strictly convex and counterclockwise.
            margin: m, >= 0.
            gain: 1/s, >= 0.

        Raises:
            InvalidInputError: a polygon that is not strictly convex and counterclockwise, NaN, a bad margin or gain.
        """

    def update(self) -> None:
        """
        Recomputes the rows at the robot's last update (the stack does it each step).

        Raises:
            NotUpdatedError: before the robot's first update.
        """

    @property
    def vertices(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """
        The polygon (k, 2) [m]; set: as many vertices, validated first (a moving support).
        """

    @vertices.setter
    def vertices(self, arg: ArrayLike, /) -> None: ...

    @property
    def margin(self) -> float:
        """m, finite and >= 0."""

    @margin.setter
    def margin(self, arg: float, /) -> None: ...

    @property
    def gain(self) -> float:
        """1/s, finite and >= 0."""

    @gain.setter
    def gain(self, arg: float, /) -> None: ...

    @property
    def edge_distances(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        n_i^T v_i - margin - n_i^T c per edge at the last step [m] (>= 0 inside).
        """
