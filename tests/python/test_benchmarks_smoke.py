"""Smoke test of the benchmark scripts: they run in --quick mode and emit well-formed JSON.

No timing is asserted (a shared CI machine is too noisy); only that every case ran and
produced finite, positive numbers, so that the scripts never rot.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "benchmarks"
EXE = "benchmarks/smoothstack_bench_core"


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
    # The robot cycle in C++, when smoothstack::robot was built with the benchmarks.
    if (build / "benchmarks" / "smoothstack_bench_robot").is_file():
        robot = data["robot"]
        assert robot["nv"] == 38 and robot["rows"] == 24 and len(robot["frames"]) == 4
        for stats in (*robot["cases"].values(), *robot["breakdown"].values()):
            _check_stats(stats)
        assert {"cycle", "pinocchio_floor", "qr_floor"} <= set(robot["cases"])
    # --quick creates no peer environment: the peers are skipped, the baseline script runs.
    peers = data["peers"]
    _check_stats(peers["main_baseline"]["cycle"]["baseline"])
    for peer in ("tsid", "placo"):
        assert "--quick" in peers[peer]["skipped"]
    assert data["targets"]
    for t in data["targets"]:
        assert isinstance(t["met"], bool) or (t["met"] is None and t["skipped"])
    assert plot.stat().st_size > 0
