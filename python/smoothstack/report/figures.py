"""Figures of a report, in the manner of the paper's Figs. 2-5, 7 and 8 (matplotlib, Agg).

* :func:`fig_control` (Figs. 2 and 4): ``q̇`` of every joint over time, and below it the
  stack content: each task a horizontal bar at its priority level (level 0, the highest
  priority, at the bottom), transition zones shaded (insertion yellow, removal red, swap
  green) and swaps marked with red crosses. One column per run, side by side.
* :func:`fig_task_velocity` (Figs. 3 and 5): the task-space velocity ``J q̇`` of one task.
* :func:`fig_chest` (Figs. 7 and 8): a joint's reference velocity around the first
  insertion, and its tracking error ``q* − q`` under the PD servos.
* :func:`fig_errors`: the error norm of every task.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..extras import require
from ..runner import STATES, Run
from .metrics import velocity_unit

require("matplotlib", "drawing the report's figures").use("Agg")  # before pyplot: no display needed
plt = require("matplotlib.pyplot", "drawing the report's figures")
Patch = require("matplotlib.patches", "drawing the report's figures").Patch

__all__ = [
    "ZONE_COLORS",
    "stack_chart",
    "fig_control",
    "fig_task_velocity",
    "fig_chest",
    "fig_errors",
]

#: Shading of the transition zones, by per-level state.
ZONE_COLORS = {
    "activating": "#ffe066",
    "deactivating": "#ff8a80",
    "swapping": "#9be59b",
    "direct": "#b3c7ff",
}
_ZONE_LABELS = {
    "activating": "insertion",
    "deactivating": "removal",
    "swapping": "swap",
    "direct": "direct blend",
}
_DPI = 110
# How many joints the q̇ legend names (those with the largest peak |q̇|).
_LEGEND_JOINTS = 8


def _peak(values: np.ndarray) -> float:
    """Largest finite ``|value|`` (0 if none)."""
    finite = np.abs(values[np.isfinite(values)])
    return float(finite.max()) if finite.size else 0.0


# Axes go no further (matplotlib's tick and transform arithmetic overflows near 1e308);
# larger values are drawn clipped to it, and the report says so in words.
MAX_AXIS = 1e100


def _limit(peak: float) -> float:
    """A symmetric axis limit around ``peak`` (1 when everything is zero), at most MAX_AXIS."""
    return min(peak * 1.05, MAX_AXIS) if peak > 0.0 else 1.0


def _clip(values: np.ndarray, limit: float) -> np.ndarray:
    """Values clipped to ``±1.5·limit`` for drawing (NaN stays NaN: a gap)."""
    return np.clip(values, -1.5 * limit, 1.5 * limit)


def _runs_of_state(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index intervals ``[a, b)`` where ``mask`` is true."""
    if not np.any(mask):
        return []
    m = np.concatenate(([False], mask, [False])).astype(np.int8)
    d = np.diff(m)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def _task_colors(names: list[str]) -> dict[str, Any]:
    cmap = plt.get_cmap("tab10")
    return {n: cmap(i % 10) for i, n in enumerate(names)}


def swap_marks(run: Run) -> list[tuple[float, float]]:
    """Where the swap crosses go: ``(time, level)`` at the middle of each swap.

    One per swap of the stack's event log (``swap_started`` to the matching
    ``swap_finished``), between the two swapped levels; a task in back-to-back swaps
    gets one cross per swap, and a skipped swap (compatible tasks) or an instant one
    (classic mode) none. A run without
    events (an old file) falls back on the intervals where tasks are swapping.
    """
    started = {}
    marks = []
    for ev in run.events:
        key = (ev["task"], ev["other"])
        if ev["kind"] == "swap_started":
            started[key] = ev
        elif ev["kind"] == "swap_skipped":  # compatible tasks, exchanged at once
            started.pop(key, None)
        elif ev["kind"] == "swap_finished" and key in started:
            begin = started.pop(key)
            if ev["time"] > begin["time"]:  # a blend; not the instant reorder of classic mode
                marks.append(((begin["time"] + ev["time"]) / 2.0, begin["level"] + 0.5))
    for begin in started.values():  # still under way at the end of the run
        if begin["duration"] <= 0.0:
            continue
        end = min(begin["time"] + begin["duration"], float(run.t[-1] + run.dt))
        marks.append(((begin["time"] + end) / 2.0, begin["level"] + 0.5))
    if marks or any(e["kind"].startswith("swap") for e in run.events):
        return sorted(marks)
    swap_code = STATES.index("swapping")
    names = [n for n in run.task_names if np.any(run.level[n] >= 0)]
    mask = np.zeros(run.t.size, dtype=bool)
    for n in names:
        mask |= run.state[n] == swap_code
    for a, b in _runs_of_state(mask):
        mid = (a + b - 1) // 2
        levels = [run.level[m][mid] for m in names if run.state[m][mid] == swap_code]
        if levels:
            marks.append((float(run.t[mid]), float(np.mean(levels))))
    return marks


def stack_chart(ax: Any, run: Run, colors: Mapping[str, Any] | None = None) -> None:
    """Draw the stack content of a run over time on ``ax``.

    Each task is a bar at its level (level 0 at the bottom); the bar is paler while the
    task's weight ``alpha`` is below one. The background is shaded where a transition is
    under way (yellow insertion, red removal, green swap), and swaps are marked by red
    crosses at the middle of each swap, between the two levels.

    Args:
        ax: A matplotlib axes.
        run: The run.
        colors: Task name -> color.
    """
    t = run.t
    dt = run.dt
    names = [n for n in run.task_names if np.any(run.level[n] >= 0)]
    colors = dict(colors or _task_colors(run.task_names))
    nlev = 1 + max((int(run.level[n].max()) for n in names), default=0)

    # Background zones: union over tasks of each transition state.
    for state, color in ZONE_COLORS.items():
        code = STATES.index(state)
        mask = np.zeros(t.size, dtype=bool)
        for n in names:
            mask |= run.state[n] == code
        for a, b in _runs_of_state(mask):
            ax.axvspan(t[a], t[b - 1] + dt, color=color, alpha=0.55, lw=0, zorder=0)

    for n in names:
        lv = run.level[n].astype(int)
        present = lv >= 0
        # Split the presence into segments of constant level.
        change = np.flatnonzero(np.diff(lv) != 0) + 1
        bounds = np.concatenate(([0], change, [t.size]))
        for a, b in zip(bounds[:-1], bounds[1:], strict=True):
            if not present[a]:
                continue
            alpha = float(np.clip(np.mean(run.alpha[n][a:b]), 0.25, 1.0))
            ax.broken_barh(
                [(t[a], (b - a) * dt)],
                (lv[a] - 0.35, 0.7),
                facecolors=colors[n],
                alpha=alpha,
                edgecolor="k",
                lw=0.4,
                zorder=2,
            )
        first = int(np.argmax(present))
        ax.text(t[first] + 0.02, lv[first], n, va="center", ha="left", fontsize=7, zorder=3)

    for time, y in swap_marks(run):
        ax.plot(time, y, marker="x", color="red", ms=7, mew=2, zorder=4)

    ax.set_ylim(-0.6, max(nlev, 1) - 0.4)
    ax.set_yticks(range(max(nlev, 1)))
    ax.set_ylabel("level\n(0 = top priority)", fontsize=8)
    ax.set_xlabel("time (s)")
    ax.set_xlim(t[0], t[-1] + dt)
    handles = [
        Patch(color=c, alpha=0.55, label=_ZONE_LABELS[s])
        for s, c in ZONE_COLORS.items()
        if s != "direct"
    ]
    ax.legend(handles=handles, loc="upper right", fontsize=7, ncol=3, framealpha=0.8)


def _columns(runs: Mapping[str, Run], rows: int, height: float, ratios: list[float] | None = None):
    return plt.subplots(
        rows,
        len(runs),
        figsize=(6.2 * len(runs), height),
        squeeze=False,
        sharex="col",
        gridspec_kw={"height_ratios": ratios} if ratios else None,
    )


def fig_control(runs: Mapping[str, Run], path: str | Path) -> Path:
    """Figs. 2 and 4: ``q̇`` of all joints and the stack content, one column per run.

    Args:
        runs: label -> run.
        path: The PNG to write.

    Returns:
        The path written.
    """
    fig, axes = _columns(runs, 2, 7.0, [2.2, 1.0])
    names = list(dict.fromkeys(n for r in runs.values() for n in r.task_names))
    colors = _task_colors(names)  # the same color for a task in every column
    ymax = _limit(max(_peak(r.joint_qdot) for r in runs.values()))
    for col, (label, run) in enumerate(runs.items()):
        ax = axes[0, col]
        qd = _clip(run.joint_qdot, ymax)
        names_v = [run.velocity_names[int(c)] for c in run.v_indices] or run.velocity_names
        # The joints that move most are named in the legend; the others are thin grey.
        peaks = np.nan_to_num(np.max(np.abs(qd), axis=0)) if qd.size else np.zeros(0)
        order = np.argsort(-peaks)
        named = [int(j) for j in order[:_LEGEND_JOINTS] if peaks[j] > 0.05 * peaks.max()]
        for j in range(qd.shape[1]):
            if j not in named:
                ax.plot(run.t, qd[:, j], lw=0.5, color="0.65")
        cmap = plt.get_cmap("tab10")
        for i, j in enumerate(named):
            ax.plot(run.t, qd[:, j], lw=1.0, color=cmap(i % 10), label=names_v[j])
        if named:
            rest = qd.shape[1] - len(named)
            title = f"largest {len(named)}" + (f" (grey: the other {rest})" if rest else "")
            ax.legend(fontsize=7, loc="upper right", title=title, title_fontsize=7)
        ax.set_ylim(-ymax, ymax)
        ax.set_title(f"{label}: velocities q̇", fontsize=10)
        ax.set_ylabel(f"q̇ ({velocity_unit(run)})")
        ax.grid(alpha=0.3)
        stack_chart(axes[1, col], run, colors)
    fig.tight_layout()
    return save_figure(fig, path)


def fig_task_velocity(runs: Mapping[str, Run], task: str, path: str | Path) -> Path:
    """Figs. 3 and 5: the task-space velocity ``J q̇`` of ``task``, one column per run.

    Args:
        runs: label -> run.
        task: The task's name.
        path: The PNG to write.
    """
    fig, axes = _columns(runs, 1, 3.4)
    rows = ["x", "y", "z", "rx", "ry", "rz"]
    vals = [r.task_velocity[task] for r in runs.values() if task in r.task_velocity]
    ymax = _limit(max((_peak(v) for v in vals), default=0.0))
    for col, (label, run) in enumerate(runs.items()):
        ax = axes[0, col]
        v = run.task_velocity.get(task)
        if v is not None:
            v = _clip(v, ymax)
            for i in range(v.shape[1]):
                ax.plot(run.t, v[:, i], lw=0.9, label=rows[i] if v.shape[1] == 6 else str(i))
        ax.set_ylim(-ymax, ymax)
        ax.set_title(f"{label}: task-space velocity of {task} (J q̇)", fontsize=10)
        ax.set_xlabel("time (s)")
        robot_free = velocity_unit(run) == "units of q per s"
        ax.set_ylabel("units of ė*" if robot_free else "m/s, rad/s")
        ax.grid(alpha=0.3)
        if v is not None and v.shape[1]:
            ax.legend(fontsize=7, ncol=6, loc="upper right")
    fig.tight_layout()
    return save_figure(fig, path)


def fig_chest(
    runs: Mapping[str, Run],
    tracking: Mapping[str, Any] | None,
    joint: str,
    start: float,
    path: str | Path,
    window: tuple[float, float] = (-0.2, 1.0),
    paper: bool = False,
) -> Path:
    """Figs. 7 and 8: one joint's reference velocity and its tracking error.

    Args:
        runs: label -> run.
        tracking: label -> :class:`~smoothstack.tracking.Tracking`, or ``None`` (only
            the velocity panel is drawn).
        joint: The joint.
        start: The first insertion (s); the zoom is ``start + window``.
        path: The PNG to write.
        window: The zoom around ``start`` (s).
        paper: Whether this is the paper's chest joint (the titles cite Figs. 7 and 8).
    """
    panels = 3 if tracking else 1
    fig, axes = plt.subplots(panels, 1, figsize=(9, 2.8 * panels), squeeze=False)
    ax = axes[0, 0]
    a, b = start + window[0], start + window[1]
    for label, run in runs.items():
        col = run.joint_velocity_column(joint)
        sel = (run.t >= a) & (run.t <= b)
        ax.plot(
            run.t[sel],
            _clip(run.qdot[sel, col], MAX_AXIS),
            lw=1.2,
            label=label,
            drawstyle="steps-post",
        )
    ax.axvline(start, color="k", lw=0.6, ls=":")
    fig7, fig8 = (" (Fig. 7)", " (Fig. 8)") if paper else ("", "")
    first = next(iter(runs.values()))
    ax.set_title(f"reference velocity of {joint} around the first insertion{fig7}", fontsize=10)
    ax.set_ylabel(f"q̇* ({velocity_unit(first)})")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    if tracking:
        for label, tr in tracking.items():
            j = tr.index(joint)
            e = _clip(tr.error[:, j] * 1e3, MAX_AXIS)
            sel = (tr.t >= a) & (tr.t <= b)
            axes[1, 0].plot(tr.t[sel], e[sel], lw=1.0, label=label)
            axes[2, 0].plot(tr.t, e, lw=0.8, label=label)
        axes[1, 0].axvline(start, color="k", lw=0.6, ls=":")
        axes[1, 0].set_title(f"tracking error q* − q of {joint}{fig8}", fontsize=10)
        axes[2, 0].set_title("tracking error over the whole run", fontsize=10)
        for ax in axes[1:, 0]:
            ax.set_ylabel("q* − q (mrad)")
            ax.legend(fontsize=8)
            ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    return save_figure(fig, path)


def fig_errors(runs: Mapping[str, Run], path: str | Path) -> Path:
    """The error norm ``‖e‖`` of every task over time (log scale), one column per run."""
    fig, axes = _columns(runs, 1, 3.4)
    for col, (label, run) in enumerate(runs.items()):
        ax = axes[0, col]
        for n, e in run.error_norm.items():
            if np.any(np.isfinite(e)):
                ax.semilogy(run.t, np.clip(e, 1e-16, MAX_AXIS), lw=1.0, label=n)
        ax.set_title(f"{label}: task errors ‖e‖ (while in the stack)", fontsize=10)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("‖e‖ (m, rad)")
        ax.set_ylim(1e-17, 10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def fig_limits(runs: Mapping[str, Run], path: str | Path) -> Path:
    """The joint limits over time, one column per run.

    Top: the joints held at a bound of q̇; bottom: the smallest distance to a position limit.
    """
    fig, axes = _columns(runs, 2, 5.2, [1.3, 1.0])
    for col, (label, run) in enumerate(runs.items()):
        ax = axes[0, col]
        sat = run.saturation
        names = run.velocity_names
        held = np.flatnonzero((sat != 0).any(axis=0)) if sat.size else np.zeros(0, int)
        for row, j in enumerate(held):
            for sign, color in ((1, "tab:red"), (-1, "tab:blue")):
                for a, b in _runs_of_state(sat[:, j] == sign):
                    ax.broken_barh(
                        [(run.t[a], run.t[b - 1] - run.t[a] + run.dt)], (row, 0.8), color=color
                    )
        ax.set_yticks(np.arange(len(held)) + 0.4)
        ax.set_yticklabels([names[j] if j < len(names) else str(j) for j in held], fontsize=6)
        ax.set_ylim(0, max(len(held), 1))
        ax.set_title(
            f"{label}: joints held at a bound (red: upper, blue: lower)"
            + ("" if len(held) else ": none"),
            fontsize=10,
        )
        ax = axes[1, col]
        margin = run.limit_margin_over_time()
        if margin.size:
            ax.plot(run.t, margin, lw=1.0)
            ax.axhline(0.0, color="k", lw=0.6)
        ax.set_title("smallest distance to a position limit", fontsize=10)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("margin (rad, m)")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)


def save_figure(fig: Any, path: str | Path) -> Path:
    """Writes a figure at the reports' resolution and closes it; returns the path."""
    path = Path(path)
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    return path
