"""The ``smoothstack`` command line, called through ``smoothstack.cli.main(argv)``."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import smoothstack
from smoothstack.cli import main
from smoothstack.runner import Run

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"

LINEAR = """\
nv: 3
variables: [x, y, z]
rate: 100
duration: 1.0
stack: {duration: 0.2}
tasks:
  e1:
    type: linear
    J: [[1, 0, 0], [0, 1, 0]]
    ref: [1, 1]
  e2:
    type: linear
    J: [[1, 0, 0], [0, 0, 1]]
    ref: [2, 2]
timeline:
  - {t: 0.0, op: push, task: e1, duration: 0}
  - {t: 0.0, op: push, task: e2, duration: 0}
  - {t: 0.3, op: swap, task: e1, other: e2}
  - {t: 0.7, op: remove, task: e1, duration: 0.1}
"""

UR5 = """\
robot: ur5
initial:
  unit: deg
  joints: {shoulder_lift_joint: -90, elbow_joint: 90, wrist_1_joint: -90}
rate: 50
duration: 0.4
tasks:
  tool:
    type: frame
    frame: tool0
    mask: xyz
    gain: 1.0
    target: {relative: {translation: [0.05, 0.0, 0.0]}}
  posture: {type: posture, gain: 0.5}
timeline:
  - {t: 0.0, op: push, task: tool}
  - {t: 0.1, op: push, task: posture}
"""


def write(tmp_path: Path, text: str, name: str = "scenario.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def line_of(path: Path, needle: str) -> int:
    return next(i + 1 for i, line in enumerate(path.read_text().splitlines()) if needle in line)


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


# ---------------------------------------------------------------------- help and entry points


@pytest.mark.parametrize(
    "argv", [["--help"], ["run", "--help"], ["compare", "--help"], ["validate", "--help"]]
)
def test_help(capsys, argv):
    code, out, err = run_cli(capsys, *argv)
    assert code == 0 and "usage: smoothstack" in out and not err
    if argv[0] != "--help":
        assert "SCENARIO" in out


def test_no_command_and_bad_usage(capsys):
    code, _, err = run_cli(capsys)
    assert code == 2 and "usage" in err
    code, _, err = run_cli(capsys, "run")
    assert code == 2 and "SCENARIO" in err
    code, _, err = run_cli(capsys, "run", "x.yaml", "--mode", "fast")
    assert code == 2 and "invalid choice" in err
    code, _, err = run_cli(capsys, "compare", "x.yaml", "--a", "damping")
    assert code == 2 and "key=value" in err


def test_entry_points():
    from importlib.metadata import entry_points

    (ep,) = [e for e in entry_points(group="console_scripts") if e.name == "smoothstack"]
    assert ep.load() is main
    done = subprocess.run(
        [sys.executable, "-m", "smoothstack", "--help"], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0 and "usage: smoothstack" in done.stdout


# ---------------------------------------------------------------------- validate


def test_validate_ok(capsys, tmp_path):
    path = write(tmp_path, LINEAR)
    code, out, err = run_cli(capsys, "validate", path)
    assert code == 0 and not err
    assert out.startswith("OK scenario: no robot (nv 3), 2 tasks, 4 operations over 1 s at 100 Hz")
    assert len(out.strip().splitlines()) == 1


def test_validate_warns_unused_task(capsys, tmp_path):
    path = write(
        tmp_path,
        LINEAR.replace("  e2:\n", "  spare: {type: linear, J: [[1, 1, 1]], ref: [0]}\n  e2:\n"),
    )
    code, out, err = run_cli(capsys, "validate", path)
    assert code == 0 and out.startswith("OK")
    assert f"warning: {path}:{line_of(path, 'spare')}: tasks.spare: " in err


# ---------------------------------------------------------------------- bad input: exit 2

BAD_LINEAR = [
    # (replace old, with new, the line to find, field, words in the message)
    (
        "    ref: [1, 1]",
        "    ref: [1, 1]\n    gian: 2",
        "gian: 2",
        "tasks.e1.gian",
        ["unknown key"],
    ),
    (
        "stack: {duration: 0.2}",
        "stack: {duraton: 0.2}",
        "duraton",
        "stack.duraton",
        ["did you mean 'duration'"],
    ),
    ("duration: 1.0\n", "", "nv: 3", "duration", ["missing field", "'duration' is required"]),
    ("    J: [[1, 0, 0], [0, 1, 0]]\n", "", "  e1:", "tasks.e1.J", ["missing field"]),
    ("rate: 100", "rate: fast", "rate: fast", "rate", ["expected a rate > 0 [Hz]", "'fast'"]),
    ("    ref: [1, 1]", "    ref: one", "ref: one", "tasks.e1.ref", ["expected a list of 2"]),
    (
        "task: e1, other: e2}",
        "task: e1, other: e3}",
        "other: e3",
        "timeline[2].other",
        ["unknown task 'e3'", "the tasks are: e1, e2"],
    ),
    (
        "- {t: 0.7, op: remove, task: e1, duration: 0.1}",
        "- {t: 0.7, op: remove, task: e1, duration: 0.1}\n"
        "  - {t: 0.8, op: move, task: e1, level: 0}",
        "op: move",
        "timeline[4].task",
        ["no task 'e1' in the stack at t = 0.8 s"],
    ),
    (
        "{t: 0.3, op: swap",
        "{t: soon, op: swap",
        "t: soon",
        "timeline[2].t",
        ["expected a time >= 0 [s]"],
    ),
    ("{t: 0.7, op: remove", "{t: 0.2, op: remove", "t: 0.2", "timeline[3].t", ["out of order"]),
    (
        "{t: 0.7, op: remove",
        "{t: 1.5, op: remove",
        "t: 1.5",
        "timeline[3].t",
        ["beyond the duration"],
    ),
    (
        "{t: 0.3, op: swap, task: e1, other: e2}",
        "{t: 0.3, op: swap, task: e1, other: e2, duration: -0.5}",
        "duration: -0.5",
        "timeline[2].duration",
        [">= 0", "[s]"],
    ),
    (
        "stack: {duration: 0.2}",
        "stack: {duration: -1}",
        "duration: -1",
        "stack.duration",
        [">= 0"],
    ),
    (
        "stack: {duration: 0.2}",
        "stack: {mode: smoth}",
        "mode: smoth",
        "stack.mode",
        ["did you mean 'smooth'"],
    ),
]


@pytest.mark.parametrize(
    ("old", "new", "needle", "field", "words"), BAD_LINEAR, ids=[c[3] for c in BAD_LINEAR]
)
@pytest.mark.parametrize("command", ["run", "compare"])
def test_bad_scenario_exit_2(capsys, tmp_path, command, old, new, needle, field, words):
    assert old in LINEAR
    path = write(tmp_path, LINEAR.replace(old, new, 1))
    outdir = tmp_path / "out"
    code, out, err = run_cli(capsys, command, path, "-o", outdir, "--no-replay", "-q")
    assert code == 2, err
    assert not outdir.exists()
    assert f"{path}:{line_of(path, needle)}: {field}: " in err, err
    for word in words:
        assert word in err, err
    assert "Traceback" not in err and not out
    # validate reports the same, and writes nothing either.
    code, out, err2 = run_cli(capsys, "validate", path)
    assert code == 2 and err2 == err and not out


BAD_UR5 = [
    ("robot: ur5", "robot: ur55", "robot: ur55", "robot", ["unknown robot 'ur55'", "'ur5'"]),
    (
        "frame: tool0",
        "frame: tool_0",
        "tool_0",
        "tasks.tool.frame",
        ["unknown frame 'tool_0'", "'tool0'"],
    ),
    (
        "elbow_joint: 90",
        "elbow: 90",
        "elbow: 90",
        "initial.joints.elbow",
        ["unknown joint 'elbow'", "'elbow_joint'"],
    ),
    (
        "posture: {type: posture, gain: 0.5}",
        "posture: {type: posture, gain: -0.5}",
        "gain: -0.5",
        "tasks.posture.gain",
        [">= 0", "1/s"],
    ),
    ("    gain: 1.0\n", "    gain: high\n", "gain: high", "tasks.tool.gain", ["expected a gain"]),
    (
        "translation: [0.05, 0.0, 0.0]",
        "translation: [0.05, 0.0, 0.0], rpy_dg: [0, 0, 1]",
        "rpy_dg",
        "tasks.tool.target.relative.rpy_dg",
        ["did you mean 'rpy_deg'"],
    ),
]


@pytest.mark.parametrize(
    ("old", "new", "needle", "field", "words"), BAD_UR5, ids=[c[3] for c in BAD_UR5]
)
def test_bad_robot_scenario_exit_2(capsys, tmp_path, old, new, needle, field, words):
    assert old in UR5
    path = write(tmp_path, UR5.replace(old, new, 1))
    outdir = tmp_path / "out"
    code, out, err = run_cli(capsys, "run", path, "-o", outdir, "--no-replay", "-q")
    assert code == 2, err
    assert not outdir.exists()
    assert f"{path}:{line_of(path, needle)}: {field}: " in err, err
    for word in words:
        assert word in err, err
    assert "Traceback" not in err and not out


def test_several_problems_in_one_message(capsys, tmp_path):
    text = LINEAR.replace("rate: 100", "rate: -1").replace("ref: [2, 2]", "ref: [2, 2]\n    x: 1")
    path = write(tmp_path, text)
    code, _, err = run_cli(capsys, "validate", path)
    assert code == 2
    assert f"{path}: 2 problems:" in err
    assert f"{path}:{line_of(path, 'rate: -1')}: rate: " in err
    assert f"{path}:{line_of(path, '    x: 1')}: tasks.e2.x: unknown key" in err


def test_missing_file_and_yaml_error(capsys, tmp_path):
    outdir = tmp_path / "out"
    code, _, err = run_cli(capsys, "run", tmp_path / "nope.yaml", "-o", outdir)
    assert code == 2 and "nope.yaml: file not found" in err and not outdir.exists()
    path = write(tmp_path, "nv: 3\ntasks: [\n")
    code, _, err = run_cli(capsys, "run", path, "-o", outdir)
    assert code == 2 and f"{path}:" in err and "YAML syntax error" in err
    assert "Traceback" not in err and not outdir.exists()


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--duration", "-1"], ["command line: duration: ", "> 0"]),
        (["--rate", "0"], ["command line: rate: ", "> 0 [Hz]"]),
        (["--set", "damping=-1"], ["command line: stack.damping: ", ">= 0"]),
        (["--set", "dampin=1"], ["command line: stack.dampin: unknown setting", "'damping'"]),
        (["--tracking"], ["--tracking needs a robot"]),
    ],
)
def test_bad_options_exit_2(capsys, tmp_path, extra, words):
    path = write(tmp_path, LINEAR)
    outdir = tmp_path / "out"
    code, out, err = run_cli(capsys, "run", path, "-o", outdir, "-q", *extra)
    assert code == 2, err
    for word in words:
        assert word in err, err
    assert not outdir.exists() and not out


def test_compare_bad_setting_exit_2(capsys, tmp_path):
    path = write(tmp_path, LINEAR)
    outdir = tmp_path / "out"
    code, _, err = run_cli(capsys, "compare", path, "-o", outdir, "--a", "profile=cubic")
    assert code == 2 and "stack.profile: unknown value 'cubic'" in err
    assert not outdir.exists()


def test_failure_while_running_exit_1(capsys, tmp_path, monkeypatch):
    import smoothstack.scenario as scenario_module

    def broken(*args, **kwargs):
        raise RuntimeError("solver exploded")

    monkeypatch.setattr(scenario_module, "run_scenario", broken)
    path = write(tmp_path, LINEAR)
    outdir = tmp_path / "out"
    code, out, err = run_cli(capsys, "run", path, "-o", outdir, "-q")
    assert code == 1
    assert "error while running" in err and "RuntimeError: solver exploded" in err
    assert "Traceback" not in err and not outdir.exists()


# ---------------------------------------------------------------------- run and compare


def _direct_qdot(mode: str) -> np.ndarray:
    """The LINEAR scenario stepped by hand on a smoothstack.Stack."""
    stack = smoothstack.Stack(3, duration=0.2, mode=mode)
    e1 = smoothstack.LinearTask("e1", np.array([[1.0, 0, 0], [0, 1, 0]]), np.array([1.0, 1.0]))
    e2 = smoothstack.LinearTask("e2", np.array([[1.0, 0, 0], [0, 0, 1]]), np.array([2.0, 2.0]))
    out = []
    for k in range(100):
        if k == 0:
            stack.push(e1, duration=0.0)
            stack.push(e2, duration=0.0)
        elif k == 30:
            stack.swap("e1", "e2")
        elif k == 70:
            stack.remove("e1", duration=0.1)
        out.append(stack.step(0.01))
    return np.array(out)


@pytest.mark.parametrize("mode", ["classic", "smooth"])
def test_run_robot_free_matches_the_stack(capsys, tmp_path, mode):
    path = write(tmp_path, LINEAR)
    outdir = tmp_path / "out"
    code, out, err = run_cli(capsys, "run", path, "-o", outdir, "--mode", mode)
    assert code == 0, err
    index = outdir / "index.html"
    assert out.strip().splitlines()[-1] == str(index.resolve())
    with np.load(outdir / f"run_{mode}.npz") as f:
        assert {"t", "q", "qdot", "error/e1", "error/e2"} <= set(f.files)
        np.testing.assert_array_equal(f["qdot"], _direct_qdot(mode))
        np.testing.assert_allclose(f["t"], np.arange(100) * 0.01)
    run = Run.load_npz(outdir / f"run_{mode}.npz")
    assert run.joint_names == ["x", "y", "z"]
    events = json.loads((outdir / "events.json").read_text())
    logged = events["runs"][mode]
    assert [op["op"] for op in logged["operations"]] == ["push", "push", "swap", "remove"]
    assert any(e["kind"] == "requested" for e in logged["events"])
    assert logged["settings"]["mode"] == mode
    for name in ("control.png", "errors.png", "metrics.json", "scenario.yaml"):
        assert (outdir / name).is_file(), name
    assert not (outdir / "replay.html").exists()  # no robot, no replay


def test_console_smoke(capsys, tmp_path):
    """The one test of console text (the data is tested in metrics.json, not in what is printed).

    run: progress on stderr (silenced by -q), the report's path alone on stdout's last line;
    compare: a table naming the two runs before that path.
    """
    path = write(tmp_path, LINEAR)
    code, out, err = run_cli(capsys, "run", path, "-o", tmp_path / "a", "--mode", "smooth")
    assert code == 0 and err.strip(), err
    assert out.strip().splitlines()[-1] == str((tmp_path / "a" / "index.html").resolve())
    code, out, err = run_cli(capsys, "compare", path, "-o", tmp_path / "b", "-q")
    assert code == 0 and not err, err
    assert {"classic", "smooth"} <= set(out.splitlines()[0].split())


def test_compare_classic_vs_smooth(capsys, tmp_path, monkeypatch):
    path = write(tmp_path, LINEAR, "section3.yaml")
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(capsys, "compare", path, "-q")
    assert code == 0, err and not err
    outdir = tmp_path / "reports" / "section3-compare"  # the default folder
    assert out.strip().splitlines()[-1] == str((outdir / "index.html").resolve())
    assert not err
    with np.load(outdir / "run_classic.npz") as f:
        np.testing.assert_array_equal(f["qdot"], _direct_qdot("classic"))
    with np.load(outdir / "run_smooth.npz") as f:
        np.testing.assert_array_equal(f["qdot"], _direct_qdot("smooth"))
    metrics = json.loads((outdir / "metrics.json").read_text())
    assert metrics["labels"] == ["classic", "smooth"]
    # A robot-free scenario: its variables have no unit, and the metrics say so.
    assert metrics["units"]["velocity"] == "units of q per s"
    classic, smooth = (metrics["runs"][m]["jumps"]["max_dqdot"] for m in ("classic", "smooth"))
    assert classic == pytest.approx(1.0) and smooth < 0.2 * classic
    assert metrics["ratios"]["max_dqdot"] == pytest.approx(classic / smooth)


def test_compare_two_settings(capsys, tmp_path):
    path = write(tmp_path, LINEAR)
    outdir = tmp_path / "out"
    code, out, err = run_cli(
        capsys,
        "compare",
        path,
        "-o",
        outdir,
        "-q",
        "--a",
        "duration=0.1",
        "--b",
        "duration=0.3",
        "--duration",
        "0.6",
    )
    assert code == 0, err
    assert json.loads((outdir / "metrics.json").read_text())["labels"] == [
        "duration=0.1",
        "duration=0.3",
    ]
    events = json.loads((outdir / "events.json").read_text())
    assert [r["settings"]["duration"] for r in events["runs"].values()] == [0.1, 0.3]
    # The removal at 0.7 s is beyond the shortened run: left out, and logged as such.
    first = next(iter(events["runs"].values()))
    assert [op["op"] for op in first["skipped_operations"]] == ["remove"]
    assert first["duration"] == pytest.approx(0.6)


def test_run_default_outdir(capsys, tmp_path, monkeypatch):
    path = write(tmp_path, LINEAR, "lin.yaml")
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(capsys, "run", path, "-q", "--mode", "classic", "--set", "damping=1e-3")
    assert code == 0, err
    assert (tmp_path / "reports" / "lin-classic" / "run_classic.npz").is_file()
    events = json.loads((tmp_path / "reports" / "lin-classic" / "events.json").read_text())
    assert events["runs"]["classic"]["settings"]["damping"] == 1e-3


# The velocity-level scenarios (a torque scenario has its own tests: test_torque.py).
VELOCITY_SCENARIOS = sorted(
    p for p in SCENARIOS.glob("*.yaml") if "formulation: torque" not in p.read_text()
)


@pytest.mark.parametrize("path", VELOCITY_SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenarios_validate_and_run_shortened(capsys, tmp_path, path):
    code, out, err = run_cli(capsys, "validate", path)
    assert code == 0 and out.startswith("OK "), err
    outdir = tmp_path / "out"
    code, out, err = run_cli(
        capsys, "run", path, "-o", outdir, "--duration", "0.6", "--rate", "50", "--no-replay", "-q"
    )
    assert code == 0, err
    (npz,) = outdir.glob("run_*.npz")
    run = Run.load_npz(npz)
    assert run.n_steps == 30 and run.rate == 50
    assert np.all(np.isfinite(run.qdot))
    assert (outdir / "index.html").is_file()


def test_run_with_tracking(capsys, tmp_path):
    outdir = tmp_path / "out"
    code, _, err = run_cli(
        capsys,
        "run",
        SCENARIOS / "ur5_reach.yaml",
        "-o",
        outdir,
        "--duration",
        "0.3",
        "--rate",
        "50",
        "--no-replay",
        "-q",
        "--tracking",
    )
    assert code == 0, err
    assert (outdir / "tracking_smooth.npz").is_file()
    metrics = json.loads((outdir / "metrics.json").read_text())
    assert "smooth" in metrics["tracking"]
