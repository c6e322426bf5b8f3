"""Numbers that summarise runs: control jumps, phase errors, step times, tracking.

All functions take :class:`~smoothstack.runner.Run` (and
:class:`~smoothstack.tracking.Tracking`) objects and return plain, JSON-serialisable
values (floats, lists, dicts), ``None`` where a value does not exist.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..runner import Run

__all__ = [
    "step_changes",
    "typical_change",
    "jump_metrics",
    "operation_jumps",
    "torque_metrics",
    "phases",
    "phase_errors",
    "step_time_stats",
    "first_insertion",
    "chest_joint",
    "tracking_metrics",
    "compute_metrics",
    "velocity_unit",
    "units",
]

# |q̇| below this counts as "not moving" when the typical per-step change is measured.
_MOVING = 1e-9


def velocity_unit(run: Run) -> str:
    """The unit of the run's joint velocities: ``run.meta["velocity_unit"]``, else rad/s.

    The scenario runner records it: ``rad/s``, ``rad/s, m/s`` with prismatic joints, and
    ``units of q per s`` for a robot-free scenario, whose variables have no unit.
    """
    return str(run.meta.get("velocity_unit") or "rad/s")


def units(run: Run) -> dict[str, str]:
    """The units of a run's tables: ``velocity``, ``acceleration`` and ``position``."""
    v = velocity_unit(run)
    if v == "units of q per s":
        return {"velocity": v, "acceleration": "units of q per s²", "position": "units of q"}
    if "m/s" in v:
        return {"velocity": v, "acceleration": "rad/s², m/s²", "position": "rad, m"}
    return {"velocity": "rad/s", "acceleration": "rad/s²", "position": "rad"}


def _f(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def step_changes(run: Run) -> np.ndarray:
    """The per-step change of what the robot is sent, shape ``(N − 1,)``.

    The one definition of a jump, for both formulations: ``‖u_k − u_{k−1}‖_∞`` for
    ``k = 1..N−1`` of :attr:`Run.command`, ``q̇`` (rad/s) or the torques ``τ`` (N·m).
    """
    u = run.command
    return np.max(np.abs(np.diff(u, axis=0)), axis=1) if len(u) > 1 else np.zeros(0)


def typical_change(run: Run) -> float:
    """Median per-step change over the steps where the robot moves (rad/s).

    Steps at rest on both sides (e.g. before the first task) are left out so the median
    describes the motion, not the idle time.
    """
    d = step_changes(run)
    speed = np.max(np.abs(run.qdot), axis=1)
    moving = (speed[1:] > _MOVING) | (speed[:-1] > _MOVING)
    return float(np.median(d[moving])) if np.any(moving) else 0.0


def jump_metrics(run: Run) -> dict[str, Any]:
    """Largest per-step change of ``q̇`` and the peak joint acceleration.

    Returns:
        ``max_dqdot`` (rad/s, ∞-norm over joints), ``max_dqdot_time`` (s),
        ``max_dqdot_joint``, ``peak_acceleration`` (``max_dqdot · rate``, rad/s²),
        ``typical_dqdot`` (see :func:`typical_change`), ``max_over_typical``, and
        ``max_qdot`` (rad/s).
    """
    d = step_changes(run)
    if d.size == 0:
        return {"max_dqdot": 0.0, "peak_acceleration": 0.0}
    d = np.nan_to_num(d, nan=np.inf)  # a NaN step is the largest change there is
    k = int(np.argmax(d))
    joint_col = int(np.argmax(np.abs(run.qdot[k + 1] - run.qdot[k])))
    names = run.velocity_names
    typ = typical_change(run)
    return {
        "max_dqdot": _f(d[k]),
        "max_dqdot_time": float(run.t[k + 1]),
        "max_dqdot_joint": names[joint_col] if joint_col < len(names) else str(joint_col),
        "peak_acceleration": _f(d[k] * run.rate),
        "typical_dqdot": typ,
        "max_over_typical": _f(d[k] / typ) if typ > 0 else None,
        "max_qdot": _f(np.max(np.abs(run.qdot))),
    }


def operation_jumps(run: Run, steps: int = 1) -> list[dict[str, Any]]:
    """The per-step change of ``q̇`` at each scheduled operation.

    Args:
        run: The run.
        steps: How many steps after the operation are searched (the change at the step
            where the operation applies is ``q̇_k − q̇_{k−1}``).

    Returns:
        One dict per operation: ``time``, ``op``, ``task``, ``jump`` (rad/s, largest
        per-step change over the searched steps) and ``over_typical`` (ratio to
        :func:`typical_change`).
    """
    d = step_changes(run)
    typ = typical_change(run)
    out = []
    for op in run.operations:
        k = int(round(op["time"] * run.rate))
        lo, hi = max(k - 1, 0), min(k - 1 + steps, d.size)
        jump = float(np.max(d[lo:hi])) if hi > lo else 0.0
        out.append(
            {
                "time": float(op["time"]),
                "op": op["op"],
                "task": op["task"],
                "jump": jump,
                "over_typical": _f(jump / typ) if typ > 0 else None,
            }
        )
    return out


def torque_metrics(run: Run) -> dict[str, Any]:
    r"""What a torque run's report compares: its torque jumps at each operation, falls, effort.

    ``largest_jump`` and ``typical_change`` [N·m]: the largest and median of
    :func:`step_changes` over the run. ``jump`` of an operation: the largest per-step change
    from its request to the next operation's (reference moves, ``target``, are not
    operations: they are smooth by themselves), so that a smooth transition's whole course
    counts, not only its first step.
    """
    dtau = step_changes(run)
    dtau = dtau if dtau.size else np.zeros(1)
    changes = [op for op in run.operations if op["op"] != "target"]
    ops = []
    for i, op in enumerate(changes):
        t = float(op["time"])
        if t > run.t[-1]:
            continue
        later = [float(c["time"]) for c in changes[i + 1 :] if float(c["time"]) > t + 1e-9]
        end = later[0] if later else float(run.t[-1]) + 1.0
        window = (run.t[1:] >= t - 1e-9) & (run.t[1:] < end - 1e-9)
        jump = float(dtau[window].max()) if window.any() else float("nan")
        ops.append({"t": t, "op": op["op"], "name": op["task"], "jump": jump})
    com = run.signals["com"]
    return {
        "mode": run.meta.get("mode"),
        "fell": bool(run.meta.get("fell")),
        "fall_time": run.meta.get("fall_time"),
        "largest_jump": float(dtau.max()),
        "typical_change": float(np.median(dtau)),
        "operations": ops,
        "effort_excess": _f(run.meta.get("effort_excess", math.nan)),
        "com_range": [float(v) for v in np.ptp(com, axis=0)],
        "step_time": step_time_stats(run),
        "final_stack": run.meta.get("final_stack"),
    }


def phases(run: Run) -> list[tuple[float, float]]:
    """The intervals between consecutive schedule instants (and the end of the run), s."""
    times = sorted({float(op["time"]) for op in run.operations} | {0.0})
    end = float(run.t[-1] + run.dt)
    bounds = [t for t in times if t < end] + [end]
    return [(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]


def phase_errors(run: Run) -> list[dict[str, Any]]:
    """Each task's error norm at the end of each phase (last step before the next operation).

    Returns:
        One dict per phase: ``start``, ``end`` (s) and ``errors`` (name -> ``‖e‖``, m and
        rad mixed as the task's rows; ``None`` when the task is not in the stack).
    """
    norms = run.error_norm
    out = []
    for a, b in phases(run):
        k = min(max(int(round(b * run.rate)) - 1, 0), run.n_steps - 1)
        out.append(
            {
                "start": a,
                "end": b,
                "errors": {name: _f(norms[name][k]) for name in run.task_names},
            }
        )
    return out


def step_time_stats(run: Run) -> dict[str, float]:
    """Wall time per control step (task evaluation + ``stack.step``), in ms."""
    st = np.asarray(run.step_time) * 1e3
    return {
        "median_ms": float(np.median(st)),
        "p99_ms": float(np.percentile(st, 99)),
        "max_ms": float(np.max(st)),
        "mean_ms": float(np.mean(st)),
    }


def first_insertion(run: Run) -> float:
    """Time of the first push or insert after t = 0 (the first task added to a running stack).

    Falls back on the first push or insert, then on 0.
    """
    times = [float(op["time"]) for op in run.operations if op["op"] in ("push", "insert")]
    later = [t for t in times if t > 0.0]
    return min(later) if later else (min(times) if times else 0.0)


def chest_joint(run: Run) -> str:
    """The joint whose tracking is analysed.

    ``run.meta["chest_joint"]`` if set, else the joint whose velocity changes most at the
    first insertion.
    """
    name = run.meta.get("chest_joint")
    if name:
        return str(name)
    k = min(int(round(first_insertion(run) * run.rate)), run.n_steps - 1)
    jump = np.abs(run.qdot[k] - run.qdot[max(k - 1, 0)])
    cols = np.asarray(run.v_indices) if run.v_indices.size else np.arange(run.qdot.shape[1])
    best = int(cols[int(np.argmax(jump[cols]))])
    return run.velocity_names[best]


def tracking_metrics(
    tracking: Any, joint: str, start: float, window: float = 0.5, cutoff_window: float = 0.1
) -> dict[str, Any]:
    """Tracking error of one joint, and its residual vibration after ``start``.

    Args:
        tracking: A :class:`~smoothstack.tracking.Tracking`.
        joint: The joint.
        start: Start of the vibration window (s), e.g. the first insertion.
        window: Length of the vibration window (s).
        cutoff_window: Moving-average length of the high-pass filter (s).

    Returns:
        ``joint``; ``max_abs_error`` and ``rms_error`` over the run (rad);
        ``residual_vibration`` (RMS of the high-passed error over the window, rad);
        ``peak_to_peak_after`` (peak-to-peak of the high-passed error over
        ``[start + 0.1, start + window)``, rad); ``max_abs_error_window`` (rad);
        ``saturated_fraction`` (fraction of servo ticks with a clipped torque, any joint);
        ``wall_time`` (s).
    """
    from ..tracking import high_pass

    j = tracking.index(joint)
    e = tracking.error[:, j]
    t = tracking.t
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    hp = high_pass(e, max(1, int(round(cutoff_window / dt))))
    win = (t >= start - 1e-12) & (t < start + window - 1e-12)
    late = (t >= start + 0.1 - 1e-12) & (t < start + window - 1e-12)
    return {
        "joint": joint,
        "max_abs_error": float(np.max(np.abs(e))),
        "rms_error": float(np.sqrt(np.mean(e**2))),
        "residual_vibration": _f(np.sqrt(np.mean(hp[win] ** 2))) if np.any(win) else None,
        "peak_to_peak_after": _f(np.ptp(hp[late])) if np.any(late) else None,
        "max_abs_error_window": _f(np.max(np.abs(e[win]))) if np.any(win) else None,
        "window": [float(start), float(start + window)],
        "saturated_fraction": float(np.mean(np.any(tracking.saturated, axis=1))),
        "wall_time": float(getattr(tracking, "wall_time", 0.0)),
    }


def _ratio(a: Any, b: Any) -> float | None:
    if a is None or b is None or b == 0:
        return None
    return _f(a / b)


def saturation_metrics(run: Run) -> dict[str, Any] | None:
    """Which joints the bounds on q̇ held, and for how long (None: not recorded).

    Returns:
        ``joints`` (velocity names held at some step, with the fraction of steps),
        ``steps_fraction`` (steps with any joint held), ``max_at_once``.
    """
    sat = run.saturation
    if sat.size == 0 or sat.shape[0] != run.n_steps:
        return None
    held = sat != 0
    names = run.velocity_names
    joints = {
        names[j] if j < len(names) else str(j): float(held[:, j].mean())
        for j in np.flatnonzero(held.any(axis=0))
    }
    return {
        "joints": joints,
        "steps_fraction": float(held.any(axis=1).mean()),
        "max_at_once": int(held.sum(axis=1).max()),
    }


def compute_metrics(
    runs: Mapping[str, Run],
    tracking: Mapping[str, Any] | None = None,
    joint: str | None = None,
    reference: Sequence[str] = ("classic", "smooth"),
) -> dict[str, Any]:
    """All metrics of a report.

    Args:
        runs: label -> run.
        tracking: label -> tracking, optional.
        joint: Joint of the tracking metrics; default :func:`chest_joint` of the first run.
        reference: The two labels whose ratios (first / second) are reported, if present.

    Returns:
        ``runs`` (label -> jumps, operation jumps, phase errors, step times, joint-limit
        margin, the smallest clearance of each inequality task, final stack, events count),
        ``tracking`` (label -> tracking metrics), ``ratios`` (classic / smooth) and ``joint``.
    """
    labels = list(runs)
    first = runs[labels[0]]
    joint = joint or chest_joint(first)
    start = first_insertion(first)
    out: dict[str, Any] = {
        "labels": labels,
        "joint": joint,
        "first_insertion": start,
        "units": units(first),
        "runs": {},
    }
    for label, run in runs.items():
        margins = run.joint_limit_margin()
        worst = min(margins, key=margins.get) if margins else None
        out["runs"][label] = {
            "mode": run.meta.get("mode", label),
            "rate": run.rate,
            "steps": run.n_steps,
            "duration": float(run.n_steps * run.dt),
            "jumps": jump_metrics(run),
            "operation_jumps": operation_jumps(run),
            "phase_errors": phase_errors(run),
            "step_time": step_time_stats(run),
            "joint_limit_margin": (
                {"joint": worst, "margin": margins[worst]} if worst is not None else None
            ),
            "saturation": saturation_metrics(run),
            "clearance": {
                name: _f(np.nanmin(c)) if np.isfinite(c).any() else None
                for name, c in run.clearance.items()
            },
            "final_stack": run.meta.get("final_stack"),
            "events": len(run.events),
        }
    out["tracking"] = {}
    if tracking:
        for label, tr in tracking.items():
            out["tracking"][label] = tracking_metrics(tr, joint, start)
    a, b = reference
    ratios: dict[str, Any] = {}
    if a in runs and b in runs:
        ja, jb = out["runs"][a]["jumps"], out["runs"][b]["jumps"]
        for key in ("max_dqdot", "peak_acceleration", "max_over_typical"):
            ratios[key] = _ratio(ja.get(key), jb.get(key))
        sa, sb = out["runs"][a]["step_time"], out["runs"][b]["step_time"]
        ratios["step_time_median"] = _ratio(sa["median_ms"], sb["median_ms"])
    if a in out["tracking"] and b in out["tracking"]:
        ta, tb = out["tracking"][a], out["tracking"][b]
        for key in ("residual_vibration", "max_abs_error", "max_abs_error_window"):
            ratios[key] = _ratio(ta[key], tb[key])
    out["ratios"] = {"numerator": a, "denominator": b, **ratios}
    return out
