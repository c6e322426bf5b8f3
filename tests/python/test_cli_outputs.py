"""What ``smoothstack run``/``compare`` write and say: the report folder, warnings, failures.

Each test reproduces a problem found by trying the command line: an unwritable folder
found only after the simulation, files of a previous run left beside the new ones, a
replay failure reported only inside the page, a run whose transitions cannot finish,
a report that keeps the paper's captions and units for other robots, numpy warnings.
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest

from smoothstack.cli import MANIFEST, main
from smoothstack.runner import Run

LINEAR = """\
nv: 3
rate: 100
duration: 1.0
stack: {duration: 0.2}
tasks:
  e1: {type: linear, J: [[1, 0, 0], [0, 1, 0]], ref: [1, 1]}
  e2: {type: linear, J: [[1, 0, 0], [0, 0, 1]], ref: [2, 2]}
timeline:
  - {t: 0.0, op: push, task: e1, duration: 0}
  - {t: 0.0, op: push, task: e2, duration: 0}
  - {t: 0.3, op: swap, task: e1, other: e2}
"""

# An insertion at the top of two tasks: one activation and two swaps, back to back, of
# pairwise incompatible tasks (each swap is blended, none is skipped).
BACK_TO_BACK = """\
nv: 3
rate: 100
duration: 1.2
stack: {duration: 0.2}
tasks:
  a: {type: linear, J: [[1, 0, 0]], ref: [1]}
  b: {type: linear, J: [[0, 1, 0]], ref: [1]}
  c: {type: linear, J: [[1, 0, 0], [0, 1, 0]], ref: [2, 2]}
timeline:
  - {t: 0.0, op: push, task: a, duration: 0}
  - {t: 0.0, op: push, task: b, duration: 0}
  - {t: 0.2, op: insert, task: c, level: 0}
"""


def write(tmp_path: Path, text: str, name: str = "scenario.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def cli(capsys, *argv) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if a run starts (what must be refused before simulating)."""
    import smoothstack.scenario as scenario_module

    def refuse(*args, **kwargs):
        raise AssertionError("the simulation started")

    monkeypatch.setattr(scenario_module, "run_scenario", refuse)


# ---------------------------------------------------------------------- the folder


@pytest.mark.parametrize("command", ["run", "compare"])
def test_unwritable_outdir_refused_before_simulating(capsys, tmp_path, no_simulation, command):
    path = write(tmp_path, LINEAR)
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    for outdir, words in ((blocker / "sub", "Not a directory"), (blocker, "is a file")):
        code, _, err = cli(capsys, command, path, "-o", outdir, "-q", "--no-replay")
        assert code == 2, err
        assert f"cannot write the report to {outdir}" in err and words in err
    assert blocker.read_text() == "not a folder"


def test_rerun_removes_the_previous_files_and_only_them(capsys, tmp_path):
    path = write(tmp_path, LINEAR)
    outdir = tmp_path / "out"
    outdir.mkdir()
    (outdir / "notes.txt").write_text("mine")
    (outdir / "run_mine.npz").write_bytes(b"mine")  # named like a report file, not written by it
    code, _, err = cli(capsys, "compare", path, "-o", outdir, "-q", "--no-replay")
    assert code == 0, err
    assert {"run_classic.npz", "run_smooth.npz"} <= {p.name for p in outdir.iterdir()}
    listed = json.loads((outdir / MANIFEST).read_text())["files"]
    assert "run_classic.npz" in listed and "notes.txt" not in listed
    assert "run_mine.npz" not in listed
    code, _, err = cli(capsys, "run", path, "-o", outdir, "-q", "--no-replay", "--mode", "classic")
    assert code == 0, err
    names = {p.name for p in outdir.iterdir()}
    assert "run_classic.npz" in names and "run_smooth.npz" not in names  # the old run's
    assert (outdir / "notes.txt").read_text() == "mine"
    assert (outdir / "run_mine.npz").read_bytes() == b"mine"


def test_a_damaged_manifest_cannot_remove_files_elsewhere(capsys, tmp_path):
    path = write(tmp_path, LINEAR)
    outdir = tmp_path / "out"
    outdir.mkdir()
    outside = tmp_path / "precious.txt"
    outside.write_text("keep")
    (outdir / "sub").mkdir()
    (outdir / "sub" / "x.txt").write_text("keep")
    (outdir / MANIFEST).write_text(
        json.dumps({"files": ["../precious.txt", str(outside), "sub", "sub/x.txt", 3]})
    )
    code, _, err = cli(capsys, "run", path, "-o", outdir, "-q", "--no-replay")
    assert code == 0, err
    assert outside.read_text() == "keep" and (outdir / "sub" / "x.txt").read_text() == "keep"


def test_failed_run_leaves_no_new_folder(capsys, tmp_path, monkeypatch):
    import smoothstack.scenario as scenario_module

    def broken(*args, **kwargs):
        raise RuntimeError("solver exploded")

    monkeypatch.setattr(scenario_module, "run_scenario", broken)
    outdir = tmp_path / "out"
    code, _, err = cli(capsys, "run", write(tmp_path, LINEAR), "-o", outdir, "-q")
    assert code == 1 and "solver exploded" in err and not outdir.exists()


# ---------------------------------------------------------------------- failures of the report

ARM = """\
<robot name="arm">
  <link name="base"/>
  <link name="l1">
    <visual><geometry><mesh filename="{mesh}"/></geometry></visual>
    <inertial><mass value="1"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
</robot>
"""

ARM_SCENARIO = """\
robot: {urdf: arm.urdf}
rate: 50
duration: 0.2
tasks:
  p: {type: posture}
timeline:
  - {t: 0.0, op: push, task: p}
"""

STL = """solid t
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 0.1 0 0
vertex 0 0.1 0
endloop
endfacet
endsolid t
"""


def test_replay_without_its_meshes_fails_on_stderr(capsys, tmp_path):
    (tmp_path / "arm.urdf").write_text(ARM.format(mesh="meshes/missing.stl"))
    path = write(tmp_path, ARM_SCENARIO)
    outdir = tmp_path / "out"
    code, out, err = cli(capsys, "run", path, "-o", outdir, "-q")
    assert code == 1
    assert "part of the report failed: 3D replay" in err and "missing.stl" in err
    assert "--no-replay" in err
    # The rest of the report is there, and says what is missing.
    assert (outdir / "index.html").is_file() and str(outdir / "index.html") in out
    assert "missing.stl" in (outdir / "index.html").read_text()
    code, _, err = cli(capsys, "run", path, "-o", outdir, "-q", "--no-replay")
    assert code == 0 and "failed" not in err


def test_replay_with_a_mesh_gone_fails_on_stderr(capsys, tmp_path, monkeypatch):
    from smoothstack.report import write_report
    from smoothstack.scenario import load_scenario, run_scenario

    mesh = tmp_path / "link.stl"
    mesh.write_text(STL)
    (tmp_path / "arm.urdf").write_text(ARM.format(mesh=mesh))
    sc = load_scenario(write(tmp_path, ARM_SCENARIO))
    run = run_scenario(sc)
    _ = sc.robot.visual_model  # the model is built while the mesh exists...
    mesh.unlink()  # ...then the file goes: meshcat cannot read it
    failures: list[str] = []
    write_report(tmp_path / "out", {"smooth": run}, robot=sc.robot, failures=failures)
    assert any("3D replay" in f and "link.stl" in f for f in failures), failures


# ---------------------------------------------------------------------- unfinished transitions


def test_unfinished_transition_warned_in_validate_and_run(capsys, tmp_path):
    late = write(tmp_path, LINEAR.replace("t: 0.3, op: swap", "t: 0.9, op: swap"), "late.yaml")
    code, _, err = cli(capsys, "validate", late)
    assert code == 0
    line = next(i + 1 for i, s in enumerate(late.read_text().splitlines()) if "op: swap" in s)
    assert f"late.yaml:{line}: timeline[2]: the transitions requested from t = 0.9 s" in err
    code, _, err = cli(capsys, "run", late, "-o", tmp_path / "out", "-q", "--no-replay")
    assert code == 0
    assert "warning: run 'smooth': transitions were still under way" in err
    assert "e1 swapping" in err
    events = json.loads((tmp_path / "out" / "events.json").read_text())
    assert events["runs"]["smooth"]["unfinished"]
    # Room to finish: no warning, nothing unfinished; a longer --duration lifts it too.
    ok = write(tmp_path, LINEAR, "ok.yaml")
    code, _, err = cli(capsys, "validate", ok)
    assert code == 0 and "warning" not in err
    code, _, err = cli(
        capsys, "run", late, "-o", tmp_path / "o2", "-q", "--no-replay", "--duration", "1.2"
    )
    assert code == 0 and "still under way" not in err


def test_classic_mode_has_nothing_unfinished(capsys, tmp_path):
    late = write(tmp_path, LINEAR.replace("t: 0.3, op: swap", "t: 0.9, op: swap"))
    code, _, err = cli(
        capsys, "run", late, "-o", tmp_path / "out", "-q", "--no-replay", "--mode", "classic"
    )
    assert code == 0 and "still under way" not in err


# ---------------------------------------------------------------------- the steps bound


def test_absurd_rate_refused_before_running(capsys, tmp_path, no_simulation):
    path = write(tmp_path, LINEAR)
    for argv in (["--rate", "1e12"], ["--duration", "1e300"]):
        code, _, err = cli(capsys, "run", path, "-o", tmp_path / "out", "-q", *argv)
        assert code == 2 and "control steps; at most" in err, err
    assert not (tmp_path / "out").exists()


def test_runner_refuses_a_record_too_large():
    from smoothstack import Stack
    from smoothstack.exceptions import InvalidInputError
    from smoothstack.runner import run_schedule
    from smoothstack.scenario import PointRobot

    robot = PointRobot(3, ["x", "y", "z"], np.zeros(3))
    for rate, duration in ((1e12, 1.0), (1e300, 1e10), (2e8, 10.0)):
        with pytest.raises(InvalidInputError, match="lower the rate or the duration"):
            run_schedule(robot, Stack(3), {}, [], rate=rate, duration=duration)


# ---------------------------------------------------------------------- extreme values


def test_extreme_values_explained_not_leaked(capsys, tmp_path):
    text = LINEAR.replace("ref: [1, 1]", "ref: [1.0e300, 1.0e300]")
    path = write(tmp_path, text)
    code, _, err = cli(capsys, "compare", path, "-o", tmp_path / "out", "-q", "--no-replay")
    assert code == 0, err
    assert "warning: the run reached extreme values" in err
    assert "|q̇| up to 1e+300" in err
    for leak in ("RuntimeWarning", "overflow encountered", "UserWarning", ".py:"):
        assert leak not in err
    assert (tmp_path / "out" / "control.png").is_file()
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["failures"] == []


# ---------------------------------------------------------------------- the report and its run


def _captured_figures(monkeypatch):
    from smoothstack.report import figures

    saved = {}
    original = figures.save_figure

    def keep(fig, path):
        saved[Path(path).name] = fig
        fig.canvas.draw()
        legends = [ax.get_legend() for ax in fig.axes]
        saved[Path(path).name + ":legends"] = [
            [t.get_text() for t in lg.get_texts()] for lg in legends if lg is not None
        ]
        saved[Path(path).name + ":text"] = " ".join(
            [ax.get_title() + " " + ax.get_ylabel() for ax in fig.axes]
        )
        return original(fig, path)

    monkeypatch.setattr(figures, "save_figure", keep)
    return saved


def test_robot_free_report_has_no_paper_leftovers(capsys, tmp_path, monkeypatch):
    saved = _captured_figures(monkeypatch)
    outdir = tmp_path / "out"
    code, _, err = cli(capsys, "run", write(tmp_path, LINEAR), "-o", outdir, "-q")
    assert code == 0, err
    page = (outdir / "index.html").read_text()
    assert not (outdir / "chest.png").exists() and "chest" not in page
    assert "Fig. 7" not in page and "Fig. 8" not in page
    assert "units of q per s" in page and "rad/s" not in page
    assert "rad/s" not in saved["control.png:text"]
    assert "units of q per s" in saved["control.png:text"]
    (joint_fig,) = outdir.glob("joint_*.png")
    assert "Fig. 7" not in saved[joint_fig.name + ":text"]


def test_panda_report_describes_the_panda(capsys, tmp_path, monkeypatch):
    saved = _captured_figures(monkeypatch)
    text = """\
    robot: panda
    rate: 50
    duration: 0.4
    tasks:
      hand:
        type: frame
        frame: panda_hand
        mask: xyz
        target: {relative: {translation: [0.05, 0, 0]}}
      posture: {type: posture, gain: 0.5}
    timeline:
      - {t: 0.0, op: push, task: posture, duration: 0}
      - {t: 0.1, op: insert, task: hand, level: 0, duration: 0.1}
    """
    outdir = tmp_path / "out"
    code, _, err = cli(
        capsys, "run", write(tmp_path, text), "-o", outdir, "-q", "--no-replay", "--tracking"
    )
    assert code == 0, err
    page = (outdir / "index.html").read_text()
    assert not (outdir / "chest.png").exists()
    assert "Fig. 7" not in page and "waist" not in page and "fixed base" in page
    # The q̇ plot names the joints that move most (not 9 unlabelled lines).
    (legend, *_) = saved["control.png:legends"]
    run = Run.load_npz(outdir / "run_smooth.npz")
    peaks = np.max(np.abs(run.joint_qdot), axis=0)
    top = run.velocity_names[int(run.v_indices[int(np.argmax(peaks))])]
    assert top in legend and len(legend) <= 8


def test_one_swap_cross_per_swap(tmp_path):
    from smoothstack.report.figures import swap_marks
    from smoothstack.runner import STATES
    from smoothstack.scenario import load_scenario, run_scenario

    run = run_scenario(load_scenario(write(tmp_path, BACK_TO_BACK)))
    swaps = [e for e in run.events if e["kind"] == "swap_finished"]
    assert len(swaps) == 2  # c swapped with b, then with a, back to back
    marks = swap_marks(run)
    assert len(marks) == 2
    # c is swapping through both swaps in one interval: counting intervals of tasks, as
    # the chart did, gives a third cross.
    code = STATES.index("swapping")
    c = run.state["c"] == code
    assert np.count_nonzero(np.diff(c.astype(int)) == 1) == 1
    for (t, level), ev in zip(marks, swaps, strict=True):
        assert ev["time"] - 0.2 - 1e-9 <= t <= ev["time"]
        assert level == pytest.approx(ev["level"] + 0.5)


def test_no_swap_cross_in_classic_mode(tmp_path):
    # Classic mode reorders at once: no blend, no cross (its event log still lists swaps).
    from smoothstack.report.figures import swap_marks
    from smoothstack.scenario import load_scenario, run_scenario

    run = run_scenario(load_scenario(write(tmp_path, BACK_TO_BACK)), "classic")
    assert swap_marks(run) == []


def test_the_page_escapes_what_the_scenario_names(capsys, tmp_path):
    # A title and task names are the user's text: the page shows them, it does not run them.
    text = LINEAR.replace("e1", "'<b>e1</b>'")
    text = text.replace("nv: 3", "title: <script>x()</script>\nnv: 3")
    outdir = tmp_path / "out"
    code, _, err = cli(capsys, "run", write(tmp_path, text), "-o", outdir, "-q")
    assert code == 0, err
    page = (outdir / "index.html").read_text()
    assert "<script>" not in page and "<b>e1" not in page
    assert "&lt;script&gt;x()&lt;/script&gt;" in page and "&lt;b&gt;e1&lt;/b&gt;" in page
