"""Section VI of Keith et al. (IROS 2011) on TALOS: three conflicting tasks scheduled in time.

The waist (``base_link``) is held at its initial pose by the top task. Three 6D frame
tasks are then inserted and removed in the order of the paper:

========== ===================== ===========
task       frame                 in stack
========== ===================== ===========
head       ``rgbd_link``         [0.5, 2] s
right hand ``gripper_right_...`` [1, 3] s
left hand  ``gripper_left_...``  [1.5, 3.5] s
========== ===================== ===========

Why they conflict. The head task has 6 rows but only four joints move the head
(``torso_1/2`` and ``head_1/2``): its target (a pose reached by tilting and turning the
head, then shifted 5 cm sideways and 4 cm up) is infeasible, so the head keeps a
residual error and uses all four joints, the two torso joints included, for as long as
it is in the stack. Each hand target is the pose of a configuration with the torso bent
forward (0.49 rad) and turned (±0.17 rad, opposite for the two hands) and the arm
reaching forward: with the torso held, the arm alone cannot reach it (a residual of
about 0.2 in ``log6`` units, m and rad, for any torso pose near the initial one), so the
hands need the torso that the head also wants, and they want it turned in opposite
directions. While the head is in the stack, the arms stretch towards their targets
without reaching them (near a singularity of the arm alone); removing the head gives
them the torso back (the "double discontinuity" of Fig. 3). The targets and the gains
keep every joint inside its limits (the margin is reported).

Run as ``python -m smoothstack.experiments.paper [-o OUTDIR]``: both modes (classic and
smooth), the PD-servoed tracking of both (Section VI-B), and the report.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._core import Mode
from ..runner import Operation, Progress, Run, annotate_outcome, run_schedule
from ..stack import DEFAULTS, MODES

__all__ = [
    "FrameGoal",
    "PaperConfig",
    "build_tasks",
    "schedule",
    "make_stack",
    "run",
    "run_modes",
    "main",
]

# The order of the runs: the classic reference first.
_RUN_ORDER = (Mode.CLASSIC.value, Mode.SMOOTH.value)


@dataclass(frozen=True)
class FrameGoal:
    """A 6D frame task of the experiment and its interval of presence in the stack.

    Args:
        name: Task name.
        frame: Frame of the robot model.
        position: Target position in the world frame (m); ``None`` keeps the frame's
            initial position.
        rpy: Target orientation as world roll, pitch, yaw (rad, ``R = Rz·Ry·Rx``);
            ``None`` keeps the initial orientation.
        start: Time of the push (s).
        end: Time of the removal (s); ``None`` keeps the task to the end.
        gain: ``λ`` (1/s).
    """

    name: str
    frame: str
    position: tuple[float, float, float] | None = None
    rpy: tuple[float, float, float] | None = None
    start: float = 0.0
    end: float | None = None
    gain: float = 2.0


def _default_tasks() -> tuple[FrameGoal, ...]:
    # Targets found offline (see the module docstring); rounded to 0.1 mm / 1e-4 rad.
    return (
        FrameGoal(
            "head",
            "rgbd_link",
            (0.1220, -0.0178, 1.6155),
            (0.1693, 0.2925, 0.5350),
            start=0.5,
            end=2.0,
        ),
        FrameGoal(
            "right_hand",
            "gripper_right_base_link",
            (0.5113, -0.3177, 0.7203),
            (0.4259, 0.1897, 3.1294),
            start=1.0,
            end=3.0,
        ),
        FrameGoal(
            "left_hand",
            "gripper_left_base_link",
            (0.5113, 0.3177, 0.7203),
            (0.4259, -0.1897, 0.0122),
            start=1.5,
            end=3.5,
        ),
    )


@dataclass(frozen=True)
class PaperConfig:
    """Every parameter of the experiment (the content of an equivalent scenario file).

    Args:
        robot: example-robot-data robot name.
        configuration: Initial reference configuration (SRDF name).
        rate: Control rate (Hz); the paper's HRP-2 runs at 500 Hz.
        duration: Length of each run (s); long enough for the smooth removals, which
            swap a task down before deactivating it, to finish.
        transition: Duration of each elementary smooth transition (s), 0.3 in the paper.
        profile: Transition profile of the smooth stack.
        damping: ``δ`` of eq. 7-8 (m², rad²), applied to every level; the stretched arms
            need it while the head holds the torso.
        error: Pose error of the frame tasks, ``"log6"`` or ``"decoupled"``.
        waist: The top task (holds the waist at its initial pose for the whole run).
        tasks: The scheduled tasks, pushed in this order at their start times.
        chest_joint: The joint whose tracking is analysed (Figs. 7-8): ``torso_1_joint``,
            the chest joint that the first insertion (the head) moves most.
        strategy: Smooth stack strategy, ``"sequential"`` (the paper's) or ``"direct"``.
    """

    robot: str = "talos"
    configuration: str = "half_sitting"
    rate: float = 500.0
    duration: float = 5.0
    transition: float = DEFAULTS.duration
    profile: str = DEFAULTS.profile.value
    damping: float = 1e-2
    error: str = "log6"
    waist: FrameGoal = field(default_factory=lambda: FrameGoal("waist", "base_link", gain=2.0))
    tasks: tuple[FrameGoal, ...] = field(default_factory=_default_tasks)
    chest_joint: str = "torso_1_joint"
    strategy: str = DEFAULTS.strategy.value

    def replace(self, **changes: Any) -> PaperConfig:
        """Return a copy with some fields changed (``None`` values are ignored)."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})

    def to_dict(self) -> dict[str, Any]:
        """Return the configuration as plain data (lists, floats, strings)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> PaperConfig:
        """Build a configuration from :meth:`to_dict`'s output (missing keys: defaults)."""
        data = dict(data)

        def goal(d: Mapping[str, Any]) -> FrameGoal:
            d = dict(d)
            for key in ("position", "rpy"):
                if d.get(key) is not None:
                    d[key] = tuple(float(x) for x in d[key])
            return FrameGoal(**d)

        if "waist" in data:
            data["waist"] = goal(data["waist"])
        if "tasks" in data:
            data["tasks"] = tuple(goal(t) for t in data["tasks"])
        return cls(**data)


def load_robot(config: PaperConfig) -> Any:
    """Load the experiment's robot (with its visual model for the replay)."""
    from ..robot import Robot

    return Robot.from_example(config.robot)


def initial_configuration(robot: Any, config: PaperConfig) -> np.ndarray:
    """The initial configuration: the SRDF one if the robot has it, else ``robot.q0``."""
    return np.array(robot.configurations.get(config.configuration, robot.q0), dtype=np.float64)


def _target(robot: Any, goal: FrameGoal, q0: np.ndarray) -> Any:
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q0)
    current = pin.SE3(data.oMf[robot.frame_id(goal.frame)])
    rotation = current.rotation if goal.rpy is None else pin.rpy.rpyToMatrix(*goal.rpy)
    translation = current.translation if goal.position is None else np.array(goal.position)
    return pin.SE3(rotation, translation)


def build_tasks(robot: Any, config: PaperConfig, q0: np.ndarray | None = None) -> dict[str, Any]:
    """Build the waist task and the scheduled frame tasks.

    Args:
        robot: The robot.
        config: The experiment.
        q0: Configuration at which ``None`` targets are taken; defaults to the initial one.

    Returns:
        name -> :class:`smoothstack.tasks.FrameTask`, the waist first.
    """
    from ..tasks import FrameTask

    q0 = initial_configuration(robot, config) if q0 is None else q0
    out = {}
    for goal in (config.waist, *config.tasks):
        out[goal.name] = FrameTask(
            goal.name,
            robot,
            goal.frame,
            target=_target(robot, goal, q0),
            error=config.error,
            gain=goal.gain,
        )
    return out


def schedule(config: PaperConfig) -> list[Operation]:
    """The schedule: the waist at t = 0, then each task pushed at its start, removed at its end."""
    # The waist is held from the start (duration 0: there is nothing to blend from).
    ops = [Operation(config.waist.start, "push", config.waist.name, duration=0.0)]
    for goal in config.tasks:
        ops.append(Operation(goal.start, "push", goal.name))
        if goal.end is not None:
            ops.append(Operation(goal.end, "remove", name=goal.name))
    if config.waist.end is not None:
        ops.append(Operation(config.waist.end, "remove", name=config.waist.name))
    return sorted(ops, key=lambda o: o.time)


def make_stack(robot: Any, mode: str, config: PaperConfig) -> Any:
    """Create the (empty) stack of the experiment in ``mode`` (``"classic"`` or ``"smooth"``)."""
    from .. import Stack

    return Stack(
        robot.nv,
        duration=config.transition,
        profile=config.profile,
        mode=mode,
        damping=config.damping,
        strategy=config.strategy,
    )


def run(
    mode: str,
    rate: float = 500.0,
    duration: float = 5.0,
    transition: float = DEFAULTS.duration,
    config: PaperConfig | None = None,
    robot: Any = None,
    progress: bool = True,
) -> Run:
    """Run the experiment once.

    Args:
        mode: ``"classic"`` (every operation at once) or ``"smooth"``.
        rate: Control rate (Hz).
        duration: Length of the run (s).
        transition: Duration of the smooth transitions (s).
        config: The experiment; its ``rate``, ``duration`` and ``transition`` are replaced
            by the arguments above.
        robot: A robot to reuse (loading TALOS takes about a second).
        progress: Print a progress line.

    Returns:
        The recorded :class:`~smoothstack.runner.Run`; ``meta`` holds the mode, the
        configuration and the joint-limit margin.
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    config = (config or PaperConfig()).replace(
        rate=float(rate), duration=float(duration), transition=float(transition)
    )
    robot = load_robot(config) if robot is None else robot
    q0 = initial_configuration(robot, config)
    tasks = build_tasks(robot, config, q0)
    stack = make_stack(robot, mode, config)
    callback = Progress(f"{mode} run") if progress else None
    result = run_schedule(
        robot,
        stack,
        tasks,
        schedule(config),
        rate=config.rate,
        duration=config.duration,
        q0=q0,
        progress=callback,
        meta={
            "mode": mode,
            "robot": config.robot,
            "config": config.to_dict(),
            "label": mode,
            "chest_joint": config.chest_joint,
        },
    )
    return annotate_outcome(result, stack)


def run_modes(
    config: PaperConfig | None = None, modes: Sequence[str] = _RUN_ORDER, progress: bool = True
) -> dict[str, Run]:
    """Run the experiment in each mode on one robot; returns mode -> run."""
    config = config or PaperConfig()
    robot = load_robot(config)
    return {
        mode: run(mode, config.rate, config.duration, config.transition, config, robot, progress)
        for mode in modes
    }


def main(
    outdir: str | Path | None = None,
    config: PaperConfig | None = None,
    replay: bool = True,
    tracking: bool = True,
    progress: bool = True,
) -> Path:
    """Run both modes, track them with the PD-servoed model, and write the report.

    Args:
        outdir: Report directory; defaults to ``reports/paper``.
        config: The experiment (defaults: the paper's).
        replay: Write the meshcat 3D replay.
        tracking: Run the tracking simulation (Section VI-B).
        progress: Print progress lines.

    Returns:
        The path of ``index.html``.
    """
    from ..report import write_report

    config = config or PaperConfig()
    outdir = Path("reports/paper") if outdir is None else Path(outdir)
    start = time.perf_counter()
    if progress:
        print(
            f"Section VI-A: {config.robot}, {config.rate:g} Hz, {config.duration:g} s, "
            f"transitions {config.transition:g} s",
            flush=True,
        )
    runs = run_modes(config, progress=progress)
    tracks = None
    if tracking:
        from ..simulation import track

        if progress:
            print("Section VI-B: PD-servoed forward dynamics, waist fixed", flush=True)
        tracks = {}
        for label, r in runs.items():
            t0 = time.perf_counter()
            tracks[label] = track(r)
            if progress:
                print(f"  {label:>7s} tracking: {time.perf_counter() - t0:.1f} s", flush=True)
    if progress:
        print("Writing the report", flush=True)
    index = write_report(
        outdir,
        runs,
        tracks,
        title=f"Keith et al. 2011, Section VI on {config.robot.upper()}",
        replay=replay,
    )
    if progress:
        print(f"Done in {time.perf_counter() - start:.1f} s")
    return index


def _cli(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m smoothstack.experiments.paper",
        description="Reproduce Section VI of Keith et al. (IROS 2011) on TALOS and write a report.",
    )
    parser.add_argument("-o", "--outdir", default=None, help="report directory (reports/paper)")
    parser.add_argument("--rate", type=float, default=None, help="control rate (Hz)")
    parser.add_argument("--duration", type=float, default=None, help="run length (s)")
    parser.add_argument("--transition", type=float, default=None, help="transition length (s)")
    parser.add_argument("--no-replay", action="store_true", help="skip the 3D replay")
    parser.add_argument("--no-tracking", action="store_true", help="skip the tracking simulation")
    args = parser.parse_args(argv)
    config = PaperConfig().replace(
        rate=args.rate, duration=args.duration, transition=args.transition
    )
    index = main(args.outdir, config, replay=not args.no_replay, tracking=not args.no_tracking)
    print(index.resolve())
    return 0


if __name__ == "__main__":
    sys.exit(_cli())
