"""Reports of runs: figures, metrics, an HTML page and a 3D replay.

:func:`write_report` writes, in one folder::

    index.html          everything below, with tables of the metrics
    metrics.json        the numbers (see :mod:`smoothstack.report.metrics`)
    run_<label>.npz     each run's raw trajectories (see :meth:`Run.save_npz`)
    tracking_<label>.npz  each servoed tracking (if given)
    control.png         q̇ and the stack content (Figs. 2 and 4)
    task_velocity.png   J q̇ of one task (Figs. 3 and 5)
    joint_<name>.png    a joint's reference velocity and tracking error; chest.png for
                        TALOS's torso, the paper's Figs. 7 and 8
    errors.png          task errors
    replay.html         the meshcat 3D replay (optional)

The runs of a torque scenario get the torque section instead (:mod:`.torque`: torques,
contact forces, CoM, per-step torque change; the same ``run_<label>.npz``).

A part that fails (a figure, the replay) does not stop the others: the page says what is
missing and why, and :func:`write_report` lists it in ``failures`` when given a list.
"""

from __future__ import annotations

import json
import re
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from ..extras import check_installed
from ..runner import Run
from .metrics import chest_joint, compute_metrics, first_insertion, velocity_unit

__all__ = ["write_report", "compute_metrics", "is_paper_joint"]


def _slug(label: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", label) or "run"


def _velocity_task(runs: Mapping[str, Run]) -> str | None:
    first = next(iter(runs.values()))
    name = first.meta.get("velocity_task")
    if name:
        return str(name)
    pushed = [op["task"] for op in first.operations if op["op"] in ("push", "insert")]
    return pushed[-1] if pushed else (first.task_names[-1] if first.task_names else None)


def is_paper_joint(run: Run, joint: str) -> bool:
    """Whether ``joint`` is the paper's chest joint (Figs. 7 and 8: a TALOS torso joint)."""
    return str(run.meta.get("robot", "")).startswith("talos") and joint.startswith("torso")


def _attempt(failures: list[str], what: str, make: Callable[[], Any]) -> Any:
    """Run one part of the report; a failure is recorded in words, the rest goes on."""
    try:
        return make()
    except Exception as exc:  # noqa: BLE001 - reported on the page and to the caller
        failures.append(f"{what} not written: {type(exc).__name__}: {exc}")
        return None


def _tracking_note(run: Run, cfg: Mapping[str, Any]) -> str:
    free_flyer = run.q.shape[1] > run.q_indices.size and run.q_indices.size > 0
    robot = str(run.meta.get("robot", ""))
    if robot.startswith("talos"):
        base = "floating base (the waist) fixed"
    elif free_flyer:
        base = "floating base fixed"
    else:
        base = "fixed base"
    joints = (
        f"elastic joints ({cfg['spring_frequency']:g} Hz)" if cfg["elastic"] else "rigid joints"
    )
    return (
        f"Tracking (Section VI-B): {base}, PD servos at "
        f"{cfg.get('rate') or run.rate:g} Hz (bandwidth {cfg['pd_frequency']:g} Hz, "
        f"ζ = {cfg['pd_damping']:g}), no velocity feedforward, no integral term, "
        f"gravity {'on' if cfg['gravity'] else 'off'}, torques clipped to the effort "
        f"limits, {joints}."
    )


def _report_problems(outdir: Path, problems: list[str], failures: list[str] | None) -> None:
    """The parts that could not be written: into ``failures``, or as warnings."""
    if failures is not None:
        failures.extend(problems)
    else:
        for p in problems:
            warnings.warn(f"report {outdir}: {p}", UserWarning, stacklevel=3)


def write_report(
    outdir: str | Path,
    runs: Mapping[str, Run],
    tracking: Mapping[str, Any] | None = None,
    title: str = "smoothstack report",
    replay: bool = True,
    joint: str | None = None,
    velocity_task: str | None = None,
    replay_fps: float = 25.0,
    replay_geometry: str = "auto",
    robot: Any = None,
    failures: list[str] | None = None,
) -> Path:
    """Write the report of some runs (e.g. ``{"classic": ..., "smooth": ...}``).

    Args:
        outdir: The folder (created if needed).
        runs: label -> :class:`~smoothstack.runner.Run`, drawn side by side in this order.
        tracking: label -> :class:`~smoothstack.tracking.Tracking`, optional.
        title: Page title.
        replay: Write the meshcat replay (needs the runs' robot; starts a local meshcat
            server for a few seconds).
        joint: Joint of Figs. 7-8 and of the tracking metrics; defaults to
            ``run.meta["chest_joint"]`` or the joint that moves most at the first insertion.
        velocity_task: Task of Figs. 3/5; defaults to ``run.meta["velocity_task"]`` or the
            last task pushed by the schedule.
        replay_fps: Frame rate of the replay.
        replay_geometry: ``"visual"``, ``"collision"`` or ``"auto"``.
        robot: The :class:`~smoothstack.Robot` of the runs, for the replay; by default it is
            loaded by its example-robot-data name (``run.meta["robot"]``).
        failures: If given, the parts of the report that could not be written (a figure,
            the replay, meshes the replay could not load) are appended to it, one
            sentence each; if ``None`` each is emitted as a :class:`UserWarning`. Either
            way the page says what is missing.

    Returns:
        The path of ``index.html``.

    Raises:
        MissingExtraError: matplotlib (or meshcat, for the replay) is not installed (the
            ``app`` extra); nothing is written.
    """
    if replay:  # checked before anything is written, as matplotlib by the import below
        check_installed("writing the report's 3D replay", ["meshcat"])
    from . import figures
    from .html import write_index

    if not runs:
        raise ValueError("write_report needs at least one run")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    first = next(iter(runs.values()))
    problems: list[str] = []
    if first.formulation == "torque":  # the torque section: torques, forces, CoM, jumps
        from .torque import write_torque_report

        index = write_torque_report(outdir, runs, title, _slug, problems)
        _report_problems(outdir, problems, failures)
        return index
    joint = joint or chest_joint(first)
    start = first_insertion(first)
    velocity_task = velocity_task or _velocity_task(runs)

    metrics = compute_metrics(runs, tracking, joint)
    data_files = []
    for prefix, records in (("run", runs), ("tracking", tracking or {})):
        for label, record in records.items():
            data_files.append(f"{prefix}_{_slug(label)}.npz")
            record.save_npz(outdir / data_files[-1])

    labels = " | ".join(runs)
    figs = []

    def figure(name: str, draw: Callable[[Path], Any], caption: str) -> None:
        """Draw one figure into ``outdir / name``; listed with its caption if it was made."""
        if _attempt(problems, name, lambda: draw(outdir / name)):
            figs.append((name, caption))

    figure(
        "control.png",
        lambda path: figures.fig_control(runs, path),
        f"Velocities q̇ and stack content ({labels}), as Figs. 2 and 4 of the paper. "
        "Bars: tasks by priority level (0 = highest, at the bottom); shading: "
        "insertion (yellow), removal (red), swap (green); red crosses: swaps.",
    )
    if velocity_task and velocity_task in first.task_velocity:
        figure(
            "task_velocity.png",
            lambda path: figures.fig_task_velocity(runs, velocity_task, path),
            f"Task-space velocity J q̇ of {velocity_task}, as Figs. 3 and 5.",
        )
    if joint in first.velocity_names:
        paper = is_paper_joint(first, joint)
        tracked = f"; tracking error under PD servos{' (Fig. 8)' if paper else ''}."
        figure(
            "chest.png" if paper else f"joint_{_slug(joint)}.png",
            lambda path: figures.fig_chest(runs, tracking, joint, start, path, paper=paper),
            f"{'the chest joint ' if paper else ''}{joint}: reference velocity around the "
            f"first insertion (t = {start:g} s{', Fig. 7' if paper else ''})"
            + (tracked if tracking else "."),
        )
    figure(
        "errors.png",
        lambda path: figures.fig_errors(runs, path),
        "Task error norms while each task is in the stack.",
    )
    if any(r.saturation.size or r.limit_margin_over_time().size for r in runs.values()):
        figure(
            "limits.png",
            lambda path: figures.fig_limits(runs, path),
            "Joint limits: the joints held at a bound of q̇ (level 0, above every task) "
            "and the smallest distance to a position limit.",
        )

    replay_info = None
    notes = []
    if replay:
        from .replay import write_replay

        replay_info = _attempt(
            problems,
            "3D replay",
            lambda: write_replay(
                outdir / "replay.html", runs, robot=robot, fps=replay_fps, geometry=replay_geometry
            ),
        )
    if replay_info:
        metrics["replay"] = {k: replay_info[k] for k in ("bytes", "frames", "fps", "geometry")}
        problems += [f"3D replay: {p}" for p in replay_info.get("problems", [])]
    if tracking:
        cfg = next(iter(tracking.values())).config
        metrics["servo"] = cfg
        notes.append(_tracking_note(first, cfg))
    unit = velocity_unit(first)
    if unit != "rad/s":
        notes.append(f"Velocities are in {unit}.")
    notes = [f"Not in this report: {p}" for p in problems] + notes
    metrics["failures"] = list(problems)
    _report_problems(outdir, problems, failures)
    (outdir / "metrics.json").write_text(
        json.dumps(metrics, indent=2, default=str), encoding="utf-8"
    )
    data_files.insert(0, "metrics.json")
    return write_index(outdir, title, metrics, figs, data_files, replay_info, notes)
