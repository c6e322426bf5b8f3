"""Smoke test of the benchmark scripts: they run in --quick mode and emit well-formed JSON.

No timing is asserted (a shared CI machine is too noisy); only that every case ran and
produced finite, positive numbers, so that the scripts never rot.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "benchmarks"
EXE = "benchmarks/smoothstack_bench_core"


def _run_script(tmp_path: Path, script: str, *args: str) -> tuple[str, dict]:
    """Runs ``benchmarks/<script> args --out JSON``; its standard output and its JSON."""
    out = tmp_path / f"{Path(script).stem}.json"
    done = subprocess.run(
        [sys.executable, str(BENCH / script), *args, "--out", str(out)],
        check=True,
        timeout=300,
        capture_output=True,
        text=True,
    )
    return done.stdout, json.loads(out.read_text())


def _check_stats(stats: dict) -> None:
    assert stats["n"] > 0
    for key in ("median_us", "p99_us", "mean_us", "min_us"):
        assert math.isfinite(stats[key]) and stats[key] > 0.0, (key, stats)
    assert stats["min_us"] <= stats["median_us"] <= stats["p99_us"]


def _built_core() -> Path | None:
    for d in (ROOT / "build" / "cpp", ROOT / "build" / "bench"):
        if (d / EXE).is_file():
            return d
    return None


def _talos_files() -> tuple[Path, Path]:
    prefix = subprocess.run(
        [sys.executable, "-m", "cmeel", "cmake"], check=True, capture_output=True, text=True
    ).stdout.strip()
    data = Path(prefix) / "share" / "example-robot-data" / "robots" / "talos_data"
    return data / "robots" / "talos_reduced.urdf", data / "srdf" / "talos.srdf"


@pytest.fixture(scope="module")
def dynamics_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    """bench_dynamics with 3 calls per case and round (no timing judged), and its JSON."""
    found = [
        d / "benchmarks" / "smoothstack_bench_dynamics"
        for d in (ROOT / "build" / "cpp", ROOT / "build" / "bench")
        if (d / "benchmarks" / "smoothstack_bench_dynamics").is_file()
    ]
    if not found:
        pytest.skip("smoothstack_bench_dynamics is not built (make bench, or cmake in build/cpp)")
    urdf, srdf = _talos_files()
    out = tmp_path_factory.mktemp("dynamics") / "dynamics.json"
    cmd = [str(found[0]), "--urdf", str(urdf), "--srdf", str(srdf), "--iters", "3"]
    cmd += ["--out", str(out)]
    subprocess.run(cmd, check=True, timeout=120)
    data = json.loads(out.read_text())
    problem = out.with_name("problem.json")
    problem.write_text(json.dumps(data["problem"]))
    return data, problem


def test_bench_dynamics_runs(dynamics_run: tuple[dict, Path]) -> None:
    data, _ = dynamics_run
    assert data["quick"] is True
    for name in ("cycle_tasks", "cycle_stack", "cycle_solver", "pinocchio_floor"):
        _check_stats(data["cases"][name])
    assert set(data["breakdown"]) == {
        "compute",
        "rows",
        "task_rows",
        "solve",
        "stack_step",
        "torque",
    }
    for stats in data["breakdown"].values():
        _check_stats(stats)
    # The problem of issue 13: TALOS, two 6D sole contacts, x = (v_dot, f), six strict levels.
    assert (data["nv"], data["nf"], data["nx"], data["na"]) == (38, 12, 50, 32)
    assert data["rows"] == [18, 3, 6, 6, 32, 12]
    # Level 0 has full rank and the hierarchy determines x entirely (no minimum norm left).
    assert data["ranks"][0] == 18 and sum(data["ranks"]) == data["nx"]
    chk = data["check"]
    # The strict solve satisfies the dynamics and the contacts exactly; the Stack in steady
    # state computes the same x as the solver.
    assert chk["level0_residual"] <= 1e-9 * max(1.0, chk["level0_scale"])
    assert chk["stack_vs_solver"] <= 1e-8 * max(1.0, chk["x_scale"])
    # The library's torque-level tasks give the same solution (level 0 split per contact).
    assert chk["tasks_vs_solver"] <= 1e-8 * max(1.0, chk["x_scale"])
    assert len(chk["tau"]) == 32 and all(math.isfinite(t) for t in chk["tau"])
    # Standing still: the soles carry the robot (vertical forces in the soles' axes, z up).
    fz = chk["forces"][2] + chk["forces"][8]
    assert fz > 0.0 and abs(fz - 2.0 * data["problem"]["force_reference"][2]) < 0.2 * fz
    problem = data["problem"]
    assert len(problem["q"]) == 2 and all(len(q) == 39 for q in problem["q"])


def test_bench_peers_dynamics_floor(dynamics_run: tuple[dict, Path], tmp_path: Path) -> None:
    """bench_peers.py's torque-level mode in this interpreter (the floor, no peer)."""
    _, problem = dynamics_run
    out = tmp_path / "floor.json"
    cmd = [sys.executable, str(BENCH / "bench_peers.py"), "--peer", "none"]
    subprocess.run(cmd + ["--dynamics", str(problem), "--quick", "--out", str(out)], check=True)
    data = json.loads(out.read_text())
    assert set(data["cycle"]) == {"pinocchio_floor"}
    _check_stats(data["cycle"]["pinocchio_floor"])


def test_bench_peers_dynamics_tsid_only_after_make_bench(
    dynamics_run: tuple[dict, Path], tmp_path: Path
) -> None:
    """TSID's side of the torque-level cycle, where its environment exists.

    Skipped in ``make test`` (and so in CI), which never creates build/bench/venv-tsid: only
    a machine where ``make bench`` ran (it creates that environment from PyPI) runs it.
    """
    python = ROOT / "build" / "bench" / "venv-tsid" / "bin" / "python"
    if not (python.is_file() and (python.parent.parent / ".installed").is_file()):
        pytest.skip("build/bench/venv-tsid is not created (make bench creates it)")
    data_ours, problem = dynamics_run
    out = tmp_path / "tsid.json"
    cmd = [str(python), str(BENCH / "bench_peers.py"), "--peer", "tsid", "--dynamics"]
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    subprocess.run(
        cmd + [str(problem), "--quick", "--out", str(out)], check=True, timeout=120, env=env
    )
    data = json.loads(out.read_text())
    for name in ("pinocchio_floor", "tsid_cycle", "tsid_compute", "tsid_solve", "tsid_torque"):
        _check_stats(data["cycle"][name])
    info = data["info"]
    # TSID's variables: v_dot and four 3D corner forces per sole; level 0: 6 + 2 x 6 rows.
    assert (info["variables"], info["equalities"]) == (38 + 24, 18)
    assert len(info["tau"]) == 32 and all(math.isfinite(t) for t in info["tau"])
    # Its soles carry the robot too (the wrenches in the soles' axes).
    fz = info["forces"][2] + info["forces"][8]
    ref = 2.0 * data_ours["problem"]["force_reference"][2]
    assert abs(fz - ref) < 0.2 * ref


def test_bench_python_quick(tmp_path: Path) -> None:
    out = tmp_path / "python.json"
    subprocess.run(
        [sys.executable, str(BENCH / "bench_python.py"), "--quick", "--out", str(out)],
        check=True,
        timeout=120,
    )
    data = json.loads(out.read_text())
    assert data["quick"] is True
    for name in ("solve", "HierarchicalSolver.solve", "Stack.step swap"):
        _check_stats(data["core"][name])
    for name in ("smoothstack", "numpy_cascade", "pinocchio_floor", "peer_baseline"):
        _check_stats(data["cycle"][name])
    for stats in data["cycle_breakdown"].values():
        _check_stats(stats)
    # The problem handed to the peers' environments: TALOS's q0 and the four frame tasks.
    problem = data["cycle_info"]["problem"]
    assert len(problem["q0"]) == 39 and len(problem["tasks"]) == 4
    # Peers are optional: either measured or reported as skipped.
    for peer in ("pink", "mink"):
        assert peer in data["cycle"] or peer in data["cycle_info"]["skipped"]


def test_bench_transitions_short_run(tmp_path: Path) -> None:
    """bench_transitions.py on 2.5 s: the first untimed, the quiet steps and the transitions."""
    out = tmp_path / "transitions.json"
    subprocess.run(
        [
            sys.executable,
            str(BENCH / "bench_transitions.py"),
            "--seconds",
            "2.5",
            "--out",
            str(out),
        ],
        check=True,
        timeout=120,
    )
    data = json.loads(out.read_text())
    for case in ("limits_on", "limits_off", "limits_on_faded"):
        table = data["table"][case]
        assert table["all"]["steps"] == 750  # 2.5 s at 500 Hz, less the first second
        assert sum(table[str(b)]["steps"] for b in range(5)) == 750
        assert table["0"]["steps"] >= 500 and table["1"]["steps"] > 0  # quiet, transitions


def test_bench_transitions_cpp_short_run(tmp_path: Path) -> None:
    """smoothstack_bench_transitions on 2.5 s: the same table from C++, and the run's change."""
    found = [
        d / "benchmarks" / "smoothstack_bench_transitions"
        for d in (ROOT / "build" / "cpp", ROOT / "build" / "bench")
        if (d / "benchmarks" / "smoothstack_bench_transitions").is_file()
    ]
    if not found:
        pytest.skip(
            "smoothstack_bench_transitions is not built (make bench, or cmake in build/cpp)"
        )
    urdf, srdf = _talos_files()
    out = tmp_path / "transitions_cpp.json"
    cmd = [str(found[0]), "--urdf", str(urdf), "--srdf", str(srdf), "--seconds", "2.5"]
    done = subprocess.run(
        cmd + ["--out", str(out), "--worst", "2"],
        check=True,
        timeout=120,
        capture_output=True,
        text=True,
    )
    assert "whole run" in done.stdout
    assert done.stdout.count("slowest: timed step") == 6  # 2 per stack
    data = json.loads(out.read_text())
    for case in ("limits_on", "limits_off", "limits_on_faded"):
        table = data["cases"][case]
        assert table["all"]["steps"] == 750
        assert sum(table[str(b)]["steps"] for b in range(5)) == 750
        assert table["0"]["steps"] >= 500 and table["1"]["steps"] > 0
        assert np.isfinite(table["largest_change"])
    bad = subprocess.run([str(found[0]), "--urdf", str(urdf), "--rate", "0"], capture_output=True)
    assert bad.returncode == 2


def test_bench_inequalities_short_run(tmp_path: Path) -> None:
    """bench_inequalities.py --quick: both cases timed, collision pairs in reach, the table."""
    stdout, data = _run_script(tmp_path, "bench_inequalities.py", "--quick")
    assert "ratio of medians" in stdout
    for case in ("equalities", "inequalities"):
        assert data["cycle"][case]["n"] == 40
        assert data["cycle"][case]["max_us"] >= data["cycle"][case]["median_us"] > 0
    q = data["quality"]["inequalities"]
    assert q["pairs_in_reach_max"] >= 1 and q["smallest_distance_m"] >= 0.01 - 5e-4


def test_bench_inequality_reference_short_run(tmp_path: Path) -> None:
    """bench_inequality_reference.py on 40 problems: every one within 1e-8 of the QP cascade."""
    stdout, data = _run_script(tmp_path, "bench_inequality_reference.py", "--problems", "40")
    assert "[PASS] within 1e-08 max(1, |x_ref|) of the reference: 40 of 40" in stdout
    assert data["problems"] == 40 and data["within"] == 40
    assert data["largest_x_error"] <= 1e-8 and data["largest_violation_error"] <= 1e-8
    bad = subprocess.run(
        [sys.executable, str(BENCH / "bench_inequality_reference.py"), "--problems", "0"],
        capture_output=True,
        text=True,
    )
    assert bad.returncode != 0 and "--problems must be at least 1" in bad.stderr


def test_bench_daqp_short_run(tmp_path: Path) -> None:
    """bench_daqp.py on 12 problems: smoothstack within 1e-8 of the reference on every one, and
    DAQP in the formulation that matches the lexicographic problem within 1e-6 (its defaults
    solve the problem of unit-norm rows: not asserted)."""
    pytest.importorskip("daqp")
    _, data = _run_script(tmp_path, "bench_daqp.py", "--problems", "12")
    n = data["problems"]
    assert n + len(data["reference_failed"]) == 12 and n >= 10
    agreement = data["agreement"]
    assert agreement["smoothstack"]["within_1e-08"] == n
    assert agreement["DAQP weighted, primal_tol 1e-10"]["within_1e-06"] == n
    # DAQP's warm path (update, then solve) gives its cold answer.
    assert data["daqp_warm_vs_cold"]["weighted, primal_tol 1e-10"]["largest"] < 1e-6


def test_bench_collision_peers_short_run(tmp_path: Path) -> None:
    """bench_collision_peers.py --quick: smoothstack keeps the arm above the table, and where a
    pair comes into reach fast (reach gain 5) its change of qdot halves with the period; a peer
    that is not installed is reported as skipped (make test does not install pink and mink)."""
    stdout, data = _run_script(tmp_path, "bench_collision_peers.py", "--quick")
    assert "| smoothstack | 500 |" in stdout
    fast = data["runs"]["reach_gain_5"]["smoothstack"]
    for rate in ("250", "500"):
        assert fast[rate]["steps_below_safety"] == 0
        assert fast[rate]["smallest_distance_m"] >= data["info"]["safety_m"] - 1e-3
    assert fast["500"]["max_dqdot_at_entry"] < 0.7 * fast["250"]["max_dqdot_at_entry"]
    for peer in ("mink", "pink"):
        if importlib.util.find_spec(peer) is None:
            assert peer in data["info"]["skipped"]


def test_bench_collision_talos_peers_short_run(tmp_path: Path) -> None:
    """bench_collision_talos_peers.py --quick (0.6 s): TALOS's arms crossing. smoothstack keeps
    every self pair at d_s to 1 mm (a step's linearisation error, and a hull's witness jump,
    stay far below it: the full run's smallest is 0.03 mm under d_s) while pairs did come to
    d_s; its task never held more pairs than its rows (the benchmark's capacity is its
    measure of the pairs in reach); the JSON holds every measure. A peer that is not installed
    (make test does not install pink and mink) is reported as skipped, with the reason; an
    installed one kept the pairs as far apart."""
    stdout, data = _run_script(tmp_path, "bench_collision_talos_peers.py", "--quick")
    assert "| smoothstack | 500 |" in stdout and "witness point jumps" in stdout
    info = data["info"]
    safety = info["safety_m"]
    assert info["pairs"] == 883 and info["full_set_pairs"] == 887
    assert {"pairs_in_reach_at_q0", "full_set_us", "hand_start_m", "target_m"} <= set(info)
    keys = {"smallest_distance_m", "max_dqdot_approach", "max_dqdot_at_entry"}
    keys |= {"max_dqdot_pressed", "max_dqdot_at_entry_without_switches", "switches"}
    keys |= {"final_hand_errors_m", "joint_limit_excess_rad", "cycle"}
    ours = data["runs"]["smoothstack"]
    for rate in ("250", "500"):
        row = ours[rate]
        assert keys <= set(row), keys - set(row)
        assert safety - 1e-3 <= row["smallest_distance_m"] < safety + 2e-3, row
        assert 0 < row["task_pairs_in_reach_max"] < info["capacity"]
        assert row["entries"] > 0 and row["cycle"]["n"] > 0
    assert {"ratio_max_dqdot_approach", "ratio_max_dqdot_at_entry"} <= set(ours)
    for peer, module in (("mink", "mink"), ("mink_default_gain", "mink"), ("pink", "pink")):
        if importlib.util.find_spec(module) is None:
            assert module in info["skipped"][peer], info["skipped"]
            continue
        assert peer not in info["skipped"], info["skipped"]
        for rate in ("250", "500"):
            assert keys <= set(data["runs"][peer][rate])
        if peer != "mink_default_gain":  # its bound holds only within a step of d_s
            assert data["runs"][peer]["500"]["smallest_distance_m"] >= safety - 1e-3


def test_run_quick(tmp_path: Path) -> None:
    build = _built_core()
    if build is None:
        pytest.skip("smoothstack_bench_core is not built (make bench, or cmake in build/bench)")
    out = tmp_path / "results.json"
    plot = tmp_path / "scaling.png"
    subprocess.run(
        [
            sys.executable,
            str(BENCH / "run.py"),
            "--quick",
            "--build-dir",
            str(build),
            "--out",
            str(out),
            "--plot",
            str(plot),
        ],
        check=True,
        timeout=120,
        capture_output=True,
    )
    data = json.loads(out.read_text())
    cases = data["cpp"]["paper"]["cases"]
    for name in (
        "qr_floor",
        "solver",
        "svd_cascade",
        "stack_steady",
        "stack_swap",
        "stack_activation",
    ):
        _check_stats(cases[name])
    assert data["cpp"]["paper"]["ranks"] == [6, 4, 6, 6]
    for point in data["cpp"]["scaling_dof"]["points"] + data["cpp"]["scaling_levels"]["points"]:
        _check_stats(point["solver"])
    assert "python" in data and "cycle" in data["python"]
    reference = data["inequality_reference"]
    assert reference["problems"] == 100 and reference["within"] == 100
    assert (
        "skipped" in data["daqp"]
        or data["daqp"]["problems"] + len(data["daqp"]["reference_failed"]) == 20
    )
    # The robot cycle in C++, when smoothstack::robot was built with the benchmarks.
    if (build / "benchmarks" / "smoothstack_bench_robot").is_file():
        robot = data["robot"]
        assert robot["nv"] == 38 and robot["rows"] == 24 and len(robot["frames"]) == 4
        for stats in (*robot["cases"].values(), *robot["breakdown"].values()):
            _check_stats(stats)
        assert {"cycle", "pinocchio_floor", "qr_floor", "cycle_faded"} <= set(robot["cases"])
    # TALOS's collision distances, when bench_collision was built.
    if (build / "benchmarks" / "smoothstack_bench_collision").is_file():
        col = data["collision"]
        assert col["pairs"] > 800  # the SRDF's pairs of TALOS's 52 geometries
        assert {"compute_rows_q0", "compute_rows_bent", "all_pairs_exact_q0"} <= set(col["cases"])
        for case in col["cases"].values():
            assert 0.0 < case["median_us"] <= case["p99_us"] <= case["worst_us"]
    # The torque-level cycle, when bench_dynamics was built; TSID is skipped with --quick.
    if (build / "benchmarks" / "smoothstack_bench_dynamics").is_file():
        dyn = data["dynamics"]
        for stats in (*dyn["cpp"]["cases"].values(), *dyn["cpp"]["breakdown"].values()):
            _check_stats(stats)
        _check_stats(dyn["main_floor"]["cycle"]["pinocchio_floor"])
        assert "--quick" in dyn["tsid"]["skipped"]
    # --quick creates no peer environment: the peers are skipped, the baseline script runs.
    peers = data["peers"]
    _check_stats(peers["main_baseline"]["cycle"]["baseline"])
    for peer in ("tsid", "placo"):
        assert "--quick" in peers[peer]["skipped"]
    assert data["targets"]
    for t in data["targets"]:
        assert isinstance(t["met"], bool) or (t["met"] is None and t["skipped"])
    assert plot.stat().st_size > 0
