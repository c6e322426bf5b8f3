"""Python front end of the C++ solvers: input conversion and checks, then one call.

The math lives in ``cpp/src/solver.cpp`` (strict hierarchy, eq. 5-8) and
``cpp/src/baselines.cpp`` (eq. 12 and eq. 15-16).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _core
from ._convert import integer, real, real_array
from .exceptions import InvalidInputError

LevelDiagnostics = _core.LevelDiagnostics
#: The solver's default settings: the C++ ``SolverOptions``, the one place they are written.
SOLVER_DEFAULTS = _core.SolverOptions()
Saturation = _core.Saturation

__all__ = [
    "HierarchicalSolver",
    "LevelDiagnostics",
    "Saturation",
    "solve",
    "solve_activation",
    "solve_weighted",
]


def _as_levels(levels: Sequence[Any], nv: int | None = None) -> tuple[list, list, int]:
    """Converts ``[(J, ref), ...]`` to float64 arrays, checking shapes level by level."""
    if isinstance(levels, (np.ndarray, str, bytes)) or not isinstance(levels, Sequence):
        raise InvalidInputError("levels must be a sequence of (J, ref) pairs")
    Js, refs = [], []
    for i, level in enumerate(levels):
        try:
            J, ref = level
        except (TypeError, ValueError):
            raise InvalidInputError(f"level {i}: expected a (J, ref) pair") from None
        J = real_array(J, f"level {i}: J", 2)
        ref = real_array(ref, f"level {i}: ref", 1)
        if nv is None:
            nv = J.shape[1]
        Js.append(J)
        refs.append(ref)
    if nv is None:
        raise InvalidInputError("an empty list of levels needs nv (use HierarchicalSolver(nv))")
    return Js, refs, int(nv)


def _dampings(damping: float | Sequence[float] | None, n: int) -> list[float]:
    if damping is None:
        damping = 0.0
    scalar = isinstance(damping, (str, bytes)) or not isinstance(damping, (Sequence, np.ndarray))
    if scalar or np.ndim(damping) == 0:
        values = [real(damping, "damping")] * n
    else:  # one number per level
        values = [real(d, f"damping {i}") for i, d in enumerate(damping)]
    if len(values) != n:
        raise InvalidInputError(f"damping has {len(values)} entries for {n} levels")
    for i, d in enumerate(values):
        if not np.isfinite(d) or d < 0.0:
            raise InvalidInputError(f"level {i}: damping must be finite and >= 0, got {d}")
    return values


class HierarchicalSolver:
    r"""Strict-priority least squares (eq. 5), damped (eq. 7-8), minimum (W-)norm (eq. 6).

    Level :math:`i` solves :math:`\min_{\dot q \in S_i} \tfrac12\|J_i \dot q - \dot e^*_i\|^2
    + \tfrac12 \delta_i \|\dot q\|_W^2` in the null space :math:`S_i` of the levels above,
    so a lower level never changes the residual of a higher one.

    Args:
        nv: Number of velocity variables (columns of every J), 1 to
            ``smoothstack._core.MAX_VARIABLES`` (2048); a level has at most
            ``smoothstack._core.MAX_TASK_ROWS`` (1024) rows.
        damping: Default :math:`\delta \ge 0` of eq. 7 (units of J², e.g. m²/rad²).
        weight: Optional SPD matrix W (nv, nv): minimum :math:`\dot q^T W \dot q` instead of
            the Euclidean norm (the damping term then uses the same norm).
        rank_threshold: Singular values of the projected Jacobian below
            ``rank_threshold * ||J_i||_F`` (the *unprojected* Jacobian) count as zero, at
            any scale of J_i from about 1e-300 to 1e300 (J and s·J have the same ranks).

    The workspaces are kept between calls: once the problem's shape is fixed, a solve does
    not allocate in C++.
    """

    def __init__(
        self,
        nv: int,
        damping: float = SOLVER_DEFAULTS.damping,
        weight: np.ndarray | None = None,
        rank_threshold: float = SOLVER_DEFAULTS.rank_threshold,
    ) -> None:
        self._damping = _dampings(damping, 1)[0]
        self._core = _core.HierarchicalSolver(
            integer(nv, "nv"), self._damping, real(rank_threshold, "rank_threshold")
        )
        if weight is not None:
            self._core.set_weight(real_array(weight, "weight", 2))

    @property
    def nv(self) -> int:
        """Number of velocity variables."""
        return self._core.nv

    def solve(
        self,
        levels: Sequence[Any],
        damping: float | Sequence[float] | None = None,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
    ) -> np.ndarray:
        r"""Solves the hierarchy; ``levels[0]`` has the highest priority.

        With bounds, the box :math:`l \le \dot q \le u` is level 0, strict, above every
        level: the lexicographic least squares whose first level is the box, solved with an
        active set over the saturated variables (warm-started from the last bounded solve).
        A saturated variable leaves every level, its value on the right-hand side; see
        :attr:`saturation` for which, and their multipliers.

        Args:
            levels: Sequence of ``(J, ref)`` with J of shape (m_i, nv), ref (m_i,).
            damping: Overrides the solver's damping, globally or one value per level.
            lower: Lower bounds (nv,) on q̇ [rad/s or m/s], ``-inf`` for none; None: none.
            upper: Upper bounds (nv,), ``inf`` for none; None: none.

        Returns:
            q̇ of shape (nv,).

        Raises:
            InvalidInputError: a shape mismatch, NaN/Inf, or a negative damping, naming the
                level; bounds of the wrong size, NaN, or ``lower > upper``; nothing is
                computed.
        """
        Js, refs, _ = _as_levels(levels, self.nv)
        dampings = [self._damping] * len(Js) if damping is None else _dampings(damping, len(Js))
        if lower is None and upper is None:
            return self._core.solve(Js, refs, dampings)
        inf = np.full(self.nv, np.inf)
        lo = -inf if lower is None else real_array(lower, "lower", 1)
        hi = inf if upper is None else real_array(upper, "upper", 1)
        return self._core.solve(Js, refs, dampings, lo, hi)

    @property
    def diagnostics(self) -> list[LevelDiagnostics]:
        """Per level of the last solve: ``rank``, ``residual``, ``nullspace_dim``."""
        return list(self._core.diagnostics)

    @property
    def saturation(self) -> list[Saturation]:
        """Variables held at a bound by the last solve (empty after an unbounded one).

        Each :class:`smoothstack.Saturation` has ``joint``, ``side`` (``"lower"`` or
        ``"upper"``), ``value`` (the bound), ``level`` (the first level whose objective
        depends on the bound: ``len(levels)`` is the implicit minimum-norm level, -1 none)
        and ``multiplier`` (>= 0: the rate at which that level would improve per unit the
        bound moved outward).
        """
        return list(self._core.saturation)

    @property
    def active_set_changes(self) -> int:
        """Bounds added or released by the last bounded solve."""
        return self._core.active_set_changes


def solve(
    levels: Sequence[Any],
    damping: float | Sequence[float] = SOLVER_DEFAULTS.damping,
    weight: np.ndarray | None = None,
    rank_threshold: float = SOLVER_DEFAULTS.rank_threshold,
    nv: int | None = None,
    lower: np.ndarray | None = None,
    upper: np.ndarray | None = None,
) -> np.ndarray:
    """Solves a strict hierarchy once (see :class:`HierarchicalSolver`).

    ``lower``/``upper`` bound q̇ at level 0, above every level (see
    :meth:`HierarchicalSolver.solve`).

    ``nv`` is taken from the Jacobians; give it for an empty list of levels (the result is
    then zeros(nv)) or to check the Jacobians' width.

    Example:
        >>> import numpy as np, smoothstack
        >>> I = np.eye(3)
        >>> smoothstack.solve([(I[[0, 1]], [1, 1]), (I[[0, 2]], [2, 2])])
        array([1., 1., 2.])
    """
    Js, refs, nv = _as_levels(levels, None if nv is None else integer(nv, "nv"))
    solver = HierarchicalSolver(nv, 0.0, weight, rank_threshold)
    return solver.solve(list(zip(Js, refs, strict=True)), _dampings(damping, len(Js)), lower, upper)


def solve_weighted(levels: Sequence[Any], epsilon: float) -> np.ndarray:
    r"""The weighted approximation of a hierarchy (eq. 12), a baseline.

    :math:`\min_{\dot q} \sum_i \epsilon^{i} \|J_i \dot q - \dot e^*_i\|^2 + \epsilon^n
    \|\dot q\|^2`. Tends to the strict hierarchy as :math:`\epsilon \to 0`, but the lowest
    levels are lost to round-off when :math:`\epsilon^n` is tiny (Section II-C).

    Args:
        levels: Sequence of ``(J, ref)``.
        epsilon: Weight ratio between consecutive levels, > 0.
    """
    Js, refs, nv = _as_levels(levels)
    return _core.solve_weighted(Js, refs, nv, real(epsilon, "epsilon"))


def solve_activation(
    levels: Sequence[Any], activation: Sequence[float], damping: float = 0.0
) -> np.ndarray:
    r"""One minimisation with an activation matrix (eq. 15; damped: eq. 16), a baseline.

    :math:`\dot q = (H J)^+ H \dot e^*`, H = blockdiag(activation[i] I). Discontinuous when
    the rank of HJ changes (Section IV-A.2).

    Args:
        levels: Sequence of ``(J, ref)``, stacked.
        activation: One weight >= 0 per level.
        damping: :math:`\delta \ge 0`; > 0 gives :math:`(HJ)^T (HJ (HJ)^T + \delta I)^{-1}`.
    """
    Js, refs, nv = _as_levels(levels)
    weights = real_array(activation, "activation", 1)
    return _core.solve_activation(Js, refs, nv, list(weights), real(damping, "damping"))
