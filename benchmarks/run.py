"""Runs every smoothstack benchmark, prints one table and writes one JSON file.

1. C++ (``smoothstack_bench_core``): the solver and the stack at the paper's size, the
   stacked-QR floor and the JacobiSVD cascade, interleaved in one process; the scaling
   sweeps (DOF 10..200, levels 1..20).
2. Instruction counts of the same cases under ``valgrind --tool=callgrind`` (noise-free;
   skipped with ``--no-callgrind`` or when valgrind is missing); also of the robot cycle,
   its floors and its parts.
3. C++ (``smoothstack_bench_robot``): the whole control cycle on TALOS (``Stack::step(dt, q)``
   + integration) against its two floors (Pinocchio's kinematics for the four frames, one
   Householder QR of the stacked Jacobian), interleaved; and its parts.
   Then the torque-level cycle (``smoothstack_bench_dynamics``): TALOS on both soles, CoM,
   two hands, posture and force regularisation in a strict hierarchy, against its Pinocchio
   floor; and the same problem in TSID (``bench_peers.py --dynamics``, in TSID's venv; its
   two levels: contacts hard, tasks weighted), beside its floor from Python. ``--skip-dynamics``.
   Then the collision distances (``smoothstack_bench_collision``): TALOS's self-collision set
   (the SRDF's pairs, convex hulls, broadphase) at q0 and bent, compute() + rows(), against
   every pair without the broadphase and Pinocchio's computeDistances on the raw meshes.
4. Python (``bench_python.py``, its own process): the API on the same problem, and the full
   TALOS control cycle against a numpy cascade, pink and mink; the parts of the cycle.
5. Joint limits (``bench_limits.py``, its own process): the TALOS problem with targets that
   drive joints into their limits; smoothstack with limits against the same stack without
   them (cost, active-set changes per step), pink and mink with their limits (time, largest
   limit violation, largest per-step |Δqdot| when a limit activates). ``--skip-limits``.
   Then ``bench_transitions.py``: the per-step time by number of transitions under way, limits
   on and off, on TALOS with an operation every 80 ms (issue 21's table), and the same run in
   C++ (``smoothstack_bench_transitions``, no Python crossing; its own process, it prints its
   table).
   Then ``bench_inequalities.py``: the TALOS cycle with a self-collision level and a
   hand-above-table bound against the same stack without them (issue 23's 2x target).
6. The C++ peers, TSID and PlaCo (``bench_peers.py``), each in its own virtual environment
   ``build/bench/venv-<peer>`` (created from PyPI on first use, then reused), with a common
   baseline (a numpy cascade) run in every environment and in the main one: their ratios to
   smoothstack go through it. Skipped with ``--quick`` or ``--no-peers`` (then only the
   baseline runs, in this interpreter), or reported as skipped with the reason.

Then the growth fits, the targets (reported with their ratio, never asserted) and the plot
``build/bench/scaling.png``.

Usage: ``python benchmarks/run.py [--quick] [--out PATH] [--build-dir DIR] [--no-peers]``;
``--report JSON`` prints the report of a saved run again (no timing).
The C++ benchmarks are taken from ``build/cpp`` (``make bench`` builds them there) or else
built in ``build/bench``.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import datetime  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import re  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EXE = "benchmarks/smoothstack_bench_core"
ROBOT_EXE = "benchmarks/smoothstack_bench_robot"
DYNAMICS_EXE = "benchmarks/smoothstack_bench_dynamics"
COLLISION_EXE = "benchmarks/smoothstack_bench_collision"
TRANSITIONS_EXE = "benchmarks/smoothstack_bench_transitions"
# The C++ peers' environments: exact versions (they pin their own Pinocchio). TSID 1.7.1 needs
# pin 3.4 with these urdfdom and tinyxml2 builds; PlaCo 0.10.2 brings its own pin.
PEER_REQUIREMENTS = {
    "tsid": ["tsid==1.7.1", "pin==3.4.0", "cmeel-urdfdom==4.0.1", "cmeel-tinyxml2==10.0.0"],
    "placo": ["placo==0.10.2"],
}
ROBOT_CALLGRIND_CASES = (
    "cycle",
    "pinocchio_floor",
    "qr_floor",
    "robot_update",
    "tasks_update",
    "solve",
    "stack_step_q",
)
CALLGRIND_CASES = (
    "qr_floor",
    "qr_floor_transposed",
    "solver",
    "solver_damped",
    "svd_cascade",
    "stack_steady",
    "stack_swap",
    "stack_activation",
)


# ----------------------------------------------------------------------------- running


def find_or_build(build_dir: Path | None) -> Path:
    """The benchmark executable: in the given or a known build directory, else built."""
    candidates = [build_dir] if build_dir else [ROOT / "build" / "cpp", ROOT / "build" / "bench"]
    for d in candidates:
        if (d / EXE).is_file():
            return d / EXE
    d = build_dir or ROOT / "build" / "bench"
    prefix = subprocess.run(
        [sys.executable, "-m", "cmeel", "cmake"], check=True, capture_output=True, text=True
    ).stdout.strip()
    if not (d / "build.ninja").is_file() and not (d / "Makefile").is_file():
        gen = ["-G", "Ninja"] if shutil.which("ninja") else []
        subprocess.run(
            [
                "cmake",
                "-S",
                str(ROOT / "cpp"),
                "-B",
                str(d),
                *gen,
                "-DCMAKE_BUILD_TYPE=Release",
                "-DSMOOTHSTACK_BUILD_BENCHMARKS=ON",
                f"-DCMAKE_PREFIX_PATH={prefix}",
            ],
            check=True,
            stdout=subprocess.DEVNULL,
        )
    subprocess.run(
        ["cmake", "--build", str(d), "--target", "smoothstack_bench_core", "-j", "2"],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    # The robot benchmarks exist only where smoothstack::robot (Pinocchio) is built.
    for target in (
        "smoothstack_bench_robot",
        "smoothstack_bench_dynamics",
        "smoothstack_bench_collision",
        "smoothstack_bench_transitions",
    ):
        subprocess.run(
            ["cmake", "--build", str(d), "--target", target, "-j", "2"],
            check=False,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    return d / EXE


def talos_files() -> tuple[Path, Path]:
    """example-robot-data's TALOS URDF and SRDF (installed with the main environment)."""
    prefix = subprocess.run(
        [sys.executable, "-m", "cmeel", "cmake"], check=True, capture_output=True, text=True
    ).stdout.strip()
    data = Path(prefix) / "share" / "example-robot-data" / "robots" / "talos_data"
    return data / "robots" / "talos_reduced.urdf", data / "srdf" / "talos.srdf"


def run_collision(exe: Path, quick: bool) -> dict:
    """bench_collision on example-robot-data's TALOS (its own process; it prints its table)."""
    robots = talos_files()[0].parents[2]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "collision.json"
        cmd = [str(exe), "--robots", str(robots), "--out", str(out)]
        subprocess.run(cmd + (["--quick"] if quick else []), check=True, stdout=subprocess.DEVNULL)
        return json.loads(out.read_text())


def print_collision(col: dict) -> None:
    print(f"\nCollision distances, TALOS, {col['pairs']} pairs (us): median  p99  worst")
    for name, case in col["cases"].items():
        print(
            f"  {name:<26} {case['median_us']:9.1f} {case['p99_us']:9.1f} {case['worst_us']:9.1f}"
        )


def run_robot(exe: Path, quick: bool) -> dict:
    urdf, srdf = talos_files()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "robot.json"
        cmd = [str(exe), "--urdf", str(urdf), "--srdf", str(srdf), "--out", str(out)]
        subprocess.run(cmd + (["--quick"] if quick else []), check=True)
        return json.loads(out.read_text())


DYNAMICS_PAIRS = 3  # alternating (C++, TSID) runs: the two sides run in different processes


def _median_run(runs: list[dict], case: str) -> dict:
    """The run whose median of ``case`` is the median of the runs' (the upper one if even)."""
    return sorted(runs, key=lambda r: med(r["cycle" if "cycle" in r else "cases"][case]))[
        len(runs) // 2
    ]


def run_dynamics(exe: Path, quick: bool, no_peers: bool) -> dict:
    """The torque-level cycle: bench_dynamics (C++) and the same problem in TSID's venv.

    The two sides run in different processes, so they cannot be interleaved call by call: they
    run in ``DYNAMICS_PAIRS`` alternating pairs (C++, TSID, C++, TSID, ...), and the ratio
    reported is the median of the pairs' ratios (``pairs``); ``cpp`` and ``tsid`` are the runs
    of median cycle time of each side. The Pinocchio floor from Python also runs in this
    interpreter (``main_floor``), so that bench_peers.py's torque-level code runs even when
    TSID is skipped.
    """
    urdf, srdf = talos_files()
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "dynamics.json"
        cmd = [str(exe), "--urdf", str(urdf), "--srdf", str(srdf), "--out", str(path)]
        cmd += ["--quick"] if quick else []

        def ours() -> dict:
            subprocess.run(cmd, check=True)
            return json.loads(path.read_text())

        runs = [ours()]
        problem = Path(tmp) / "problem.json"
        problem.write_text(json.dumps(runs[0]["problem"]))
        out["main_floor"] = run_peer_script(sys.executable, "none", problem, quick, "--dynamics")
        out["cpp"] = runs[0]
        if quick or no_peers:
            why = "--quick" if quick else "--no-peers"
            out["tsid"] = {"skipped": f"{why}: no TSID environment"}
            return out
        python, how = peer_venv("tsid")
        if python is None:
            out["tsid"] = {"skipped": f"cannot install: {how}"}
            return out
        theirs: list[dict] = []
        try:
            for k in range(DYNAMICS_PAIRS):
                if k:
                    runs.append(ours())
                theirs.append(run_peer_script(str(python), "tsid", problem, quick, "--dynamics"))
        except (RuntimeError, json.JSONDecodeError, OSError) as err:
            out["cpp"] = _median_run(runs, "cycle_tasks")
            out["tsid"] = {"skipped": f"failed in its environment: {err}"}
            return out
        out["cpp"] = _median_run(runs, "cycle_tasks")
        out["tsid"] = _median_run(theirs, "tsid_cycle")
        out["tsid"]["venv"] = str(python.parent.parent.relative_to(ROOT))
        out["pairs"] = [
            {
                "smoothstack_us": med(a["cases"]["cycle_tasks"]),
                "tsid_us": med(b["cycle"]["tsid_cycle"]),
                "ratio": med(b["cycle"]["tsid_cycle"]) / med(a["cases"]["cycle_tasks"]),
            }
            for a, b in zip(runs, theirs, strict=True)
        ]
    return out


def run_cpp(exe: Path, quick: bool) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "core.json"
        subprocess.run([str(exe), *(["--quick"] if quick else []), "--out", str(out)], check=True)
        return json.loads(out.read_text())


def run_callgrind(
    exe: Path, iters: int, cases: tuple[str, ...] = CALLGRIND_CASES, args: tuple[str, ...] = ()
) -> dict[str, float]:
    """Instructions per call of each case (collection on around the timed loop only)."""
    counts: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases:
            out = Path(tmp) / f"{case}.out"
            subprocess.run(
                [
                    "valgrind",
                    "--tool=callgrind",
                    "--collect-atstart=no",
                    f"--callgrind-out-file={out}",
                    str(exe),
                    *args,
                    "--callgrind",
                    case,
                    "--iters",
                    str(iters),
                ],
                check=True,
                capture_output=True,
            )
            m = re.search(r"^(?:summary|totals):\s*(\d+)", out.read_text(), re.M)
            if m:
                counts[case] = int(m.group(1)) / iters
    return counts


def run_python(quick: bool, skip_cycle: bool) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "python.json"
        cmd = [sys.executable, str(ROOT / "benchmarks" / "bench_python.py"), "--out", str(out)]
        cmd += ["--quick"] if quick else []
        cmd += ["--skip-cycle"] if skip_cycle else []
        subprocess.run(cmd, check=True)
        return json.loads(out.read_text())


def run_limits(quick: bool) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "limits.json"
        cmd = [sys.executable, str(ROOT / "benchmarks" / "bench_limits.py"), "--out", str(out)]
        subprocess.run(cmd + (["--quick"] if quick else []), check=True)
        return json.loads(out.read_text())


def run_transitions(quick: bool) -> dict:
    """bench_transitions.py: per-step time by number of transitions under way (limits on/off)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "transitions.json"
        cmd = [sys.executable, str(ROOT / "benchmarks" / "bench_transitions.py"), "--out", str(out)]
        subprocess.run(cmd + (["--seconds", "4"] if quick else []), check=True)
        return json.loads(out.read_text())


def run_transitions_cpp(exe: Path, quick: bool) -> dict:
    """smoothstack_bench_transitions: the same table in C++ (its own process; it prints it)."""
    urdf, srdf = talos_files()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "transitions_cpp.json"
        cmd = [str(exe), "--urdf", str(urdf), "--srdf", str(srdf), "--out", str(out)]
        subprocess.run(cmd + (["--seconds", "4"] if quick else []), check=True)
        return json.loads(out.read_text())


def run_inequalities(quick: bool) -> dict:
    """bench_inequalities.py: TALOS with a self-collision level and a hand bound (issue 23)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "inequalities.json"
        cmd = [
            sys.executable,
            str(ROOT / "benchmarks" / "bench_inequalities.py"),
            "--out",
            str(out),
        ]
        subprocess.run(cmd + (["--quick"] if quick else []), check=True, stdout=subprocess.DEVNULL)
        return json.loads(out.read_text())


def peer_venv(peer: str) -> tuple[Path | None, str]:
    """The peer's environment (created and cached under build/bench), or None and why not."""
    venv = ROOT / "build" / "bench" / f"venv-{peer}"
    python = venv / "bin" / "python"
    marker = venv / ".installed"
    wanted = " ".join(PEER_REQUIREMENTS[peer] + ["numpy"])
    if python.is_file() and marker.is_file() and marker.read_text().strip() == wanted:
        return python, "cached"
    print(f"creating {venv} ({wanted}) ...", file=sys.stderr)
    base = getattr(sys, "_base_executable", None) or sys.executable
    steps = [
        [base, "-m", "venv", "--clear", str(venv)],
        [str(python), "-m", "pip", "install", "--quiet", *wanted.split()],
    ]
    for cmd in steps:
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            tail = " ".join((proc.stderr or proc.stdout).strip().splitlines()[-3:])
            return None, f"`{' '.join(cmd[2:5])} ...` failed: {tail}"
    marker.write_text(wanted + "\n")
    return python, "created"


def run_peer_script(
    python: str, peer: str, problem: Path, quick: bool, kind: str = "--problem"
) -> dict:
    """bench_peers.py in the given interpreter; ``kind`` --dynamics: the torque-level case."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / f"{peer}.json"
        cmd = [python, str(ROOT / "benchmarks" / "bench_peers.py"), "--peer", peer]
        cmd += [kind, str(problem), "--out", str(out)] + (["--quick"] if quick else [])
        # The peers' environments must not see the main one's packages.
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
        if proc.returncode != 0:
            tail = " ".join(proc.stderr.strip().splitlines()[-3:])
            raise RuntimeError(tail or f"exit code {proc.returncode}")
        return json.loads(out.read_text())


def run_peers(py: dict, quick: bool, no_peers: bool) -> dict:
    """TSID and PlaCo, each in its venv with the baseline; or why each was skipped."""
    problem = py.get("cycle_info", {}).get("problem")
    if problem is None:
        return {}
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "problem.json"
        path.write_text(json.dumps(problem))
        if quick or no_peers:
            # The script itself still runs (baseline only, this interpreter): it cannot rot.
            out["main_baseline"] = run_peer_script(sys.executable, "none", path, quick)
            why = "--quick" if quick else "--no-peers"
            return out | {p: {"skipped": f"{why}: no peer environment"} for p in PEER_REQUIREMENTS}
        for peer in PEER_REQUIREMENTS:
            python, how = peer_venv(peer)
            if python is None:
                out[peer] = {"skipped": f"cannot install: {how}"}
                continue
            try:
                out[peer] = run_peer_script(str(python), peer, path, quick)
                out[peer]["venv"] = str(python.parent.parent.relative_to(ROOT))
            except (RuntimeError, json.JSONDecodeError, OSError) as err:
                out[peer] = {"skipped": f"failed in its environment: {err}"}
    return out


# ----------------------------------------------------------------------------- analysis


def med(case: dict) -> float:
    return float(case["median_us"])


def fits(core: dict) -> dict:
    """Growth of the solve time: log-log slope vs DOF, linear fit vs levels."""
    out: dict = {}
    pts = core["scaling_dof"]["points"]
    nv = np.array([p["nv"] for p in pts], dtype=float)
    for name in ("solver", "qr_floor", "svd_cascade"):
        t = np.array([med(p[name]) for p in pts])
        big = nv >= 38  # below 22 DOF the lowest levels have nothing left to do
        if big.sum() >= 2:
            out[f"dof_slope_{name}"] = float(np.polyfit(np.log(nv[big]), np.log(t[big]), 1)[0])
        if len(nv) >= 2:
            out[f"dof_slope_{name}_all"] = float(np.polyfit(np.log(nv), np.log(t), 1)[0])
    pts = core["scaling_levels"]["points"]
    levels = np.array([p["levels"] for p in pts], dtype=float)
    t = np.array([med(p["solver"]) for p in pts])
    if len(levels) >= 2:
        b, a = np.polyfit(levels, t, 1)
        pred = a + b * levels
        ss = float(((t - t.mean()) ** 2).sum())
        out["levels_us_per_level"] = float(b)
        out["levels_intercept_us"] = float(a)
        out["levels_r2"] = 1.0 - float(((t - pred) ** 2).sum()) / ss if ss > 0 else 1.0
        out["levels_slope_loglog"] = float(np.polyfit(np.log(levels), np.log(t), 1)[0])
    return out


def peer_speedups(py: dict | None, peers: dict, robot: dict | None = None) -> dict[str, dict]:
    """smoothstack's speed-up over each C++ peer, through the common baseline.

    Each peer's time over the baseline of its own environment, divided by smoothstack's
    Python cycle over the same baseline in the main environment (measured interleaved with
    it). ``cpp_speedup``: the same for the C++ cycle of bench_robot (its own process, so
    not interleaved with the baseline: indicative).
    """
    cyc = (py or {}).get("cycle", {})
    if "smoothstack" not in cyc or "peer_baseline" not in cyc:
        return {}
    base = med(cyc["peer_baseline"])
    ours = med(cyc["smoothstack"]) / base
    out = {}
    for peer, res in peers.items():
        if peer not in PEER_REQUIREMENTS or "cycle" not in res:
            continue
        theirs = med(res["cycle"][peer]) / med(res["cycle"]["baseline"])
        out[peer] = {"peer_over_baseline": theirs, "ours_over_baseline": ours}
        out[peer]["speedup"] = theirs / ours
        if robot:
            out[peer]["cpp_speedup"] = theirs / (med(robot["cases"]["cycle"]) / base)
    return out


def targets(
    core: dict,
    py: dict | None,
    fit: dict,
    robot: dict | None = None,
    peers: dict | None = None,
    robot_ir: dict | None = None,
    limits: dict | None = None,
) -> list[dict]:
    c = core["paper"]["cases"]
    floor = med(c["qr_floor"])
    rows = [
        {
            "target": "classic solve <= 2x stacked-QR floor",
            "ratio": med(c["solver"]) / floor,
            "limit": 2.0,
            "better": "lower",
        },
        {
            "target": "Stack.step during a swap <= 3x floor",
            "ratio": med(c["stack_swap"]) / floor,
            "limit": 3.0,
            "better": "lower",
        },
        {
            "target": ">= 4x faster than the JacobiSVD cascade",
            "ratio": med(c["svd_cascade"]) / med(c["solver"]),
            "limit": 4.0,
            "better": "higher",
        },
    ]
    if robot:
        rc = robot["cases"]
        floors = med(rc["pinocchio_floor"]) + med(rc["qr_floor"])
        rows.append(
            {
                "target": "C++ cycle <= 1.5x (Pinocchio kinematics + stacked QR)",
                "ratio": med(rc["cycle"]) / floors,
                "limit": 1.5,
                "better": "lower",
                "numbers": f"{med(rc['cycle']):.1f} us vs {med(rc['pinocchio_floor']):.1f} + "
                f"{med(rc['qr_floor']):.1f} us",
            }
        )
        ir = robot_ir or {}
        if {"cycle", "pinocchio_floor", "qr_floor"} <= set(ir):
            # The same ratio in instructions (callgrind): free of the machine's noise.
            rows.append(
                {
                    "target": "C++ cycle vs the two floors, in instructions",
                    "ratio": ir["cycle"] / (ir["pinocchio_floor"] + ir["qr_floor"]),
                    "limit": 1.5,
                    "better": "lower",
                    "numbers": f"{ir['cycle'] / 1e3:.1f}k vs {ir['pinocchio_floor'] / 1e3:.1f}k + "
                    f"{ir['qr_floor'] / 1e3:.1f}k",
                    "info": True,
                }
            )
    cyc = (py or {}).get("cycle", {})
    pyb = (py or {}).get("cycle_breakdown", {})
    if robot and "stack_step_q" in pyb and "stack_step_q" in robot["breakdown"]:
        cpp = med(robot["breakdown"]["stack_step_q"])
        rows.append(
            {
                "target": "stack.step(dt, q) from Python <= 1.3x the C++ one",
                "ratio": med(pyb["stack_step_q"]) / cpp,
                "limit": 1.3,
                "better": "lower",
                "numbers": f"{med(pyb['stack_step_q']):.1f} us vs {cpp:.1f} us",
            }
        )
    if robot and "smoothstack" in cyc:
        # Not a target of its own: what a Python loop pays, with Robot.integrate's checks.
        cpp = med(robot["cases"]["cycle"])
        rows.append(
            {
                "target": "Python step_integrate vs C++ step + integrateInto",
                "ratio": med(cyc["smoothstack"]) / cpp,
                "limit": 1.3,
                "better": "lower",
                "numbers": f"{med(cyc['smoothstack']):.1f} us vs {cpp:.1f} us",
                "info": True,
            }
        )
    if "smoothstack" in cyc:
        ours = med(cyc["smoothstack"])
        for peer, limit in (("mink", 4.0), ("pink", 6.0)):
            if peer in cyc:
                rows.append(
                    {
                        "target": f"full cycle >= {limit:g}x faster than {peer}",
                        "ratio": med(cyc[peer]) / ours,
                        "limit": limit,
                        "better": "higher",
                        "numbers": f"{med(cyc[peer]):.1f} us vs {ours:.1f} us",
                    }
                )
    speedups = peer_speedups(py, peers or {}, robot)
    for peer in PEER_REQUIREMENTS:
        name = f"full cycle faster than {peer.upper() if peer == 'tsid' else 'PlaCo'}"
        if peer in speedups:
            sp = speedups[peer]
            rows.append(
                {
                    "target": name + " (through the baseline)",
                    "ratio": sp["speedup"],
                    "limit": 1.0,
                    "better": "higher",
                    "numbers": f"{peer} {sp['peer_over_baseline']:.3f}x, smoothstack "
                    f"{sp['ours_over_baseline']:.3f}x the baseline",
                }
            )
        elif peer in (peers or {}):
            rows.append({"target": name, "skipped": peers[peer].get("skipped", "not measured")})
    rows += limits_targets(limits)
    if "levels_r2" in fit:
        rows.append(
            {
                "target": "cost linear in the number of levels (R^2 of a line >= 0.98)",
                "ratio": fit["levels_r2"],
                "limit": 0.98,
                "better": "higher",
            }
        )
    for r in rows:
        if "skipped" in r:
            r["met"] = None
            continue
        r["met"] = r["ratio"] <= r["limit"] if r["better"] == "lower" else r["ratio"] >= r["limit"]
    return rows


def dynamics_targets(dynamics: dict | None) -> list[dict]:
    """The torque-level cycle against TSID's (reported as info: the issue sets no target)."""
    if not dynamics or "cpp" not in dynamics:
        return []
    ours = med(dynamics["cpp"]["cases"]["cycle_tasks"])
    tsid = dynamics.get("tsid", {})
    name = "torque-level cycle: TSID's time / smoothstack's (TALOS)"
    if "cycle" not in tsid:
        return [{"target": name, "skipped": tsid.get("skipped", "not measured"), "met": None}]
    theirs = med(tsid["cycle"]["tsid_cycle"])
    ratios = [p["ratio"] for p in dynamics.get("pairs", [])] or [theirs / ours]
    ratio = float(np.median(ratios))
    return [
        {
            "target": name,
            "ratio": ratio,
            "limit": 1.0,
            "better": "higher",
            "numbers": f"{theirs:.1f} us vs {ours:.1f} us; median of {len(ratios)} "
            "alternating runs",
            "info": True,
            "met": ratio >= 1.0,
        }
    ]


def limits_targets(limits: dict | None) -> list[dict]:
    """The joint-limit target (cost with limits <= 1.5x without) and the peers, as info."""
    cyc = (limits or {}).get("cycle", {})
    if "smoothstack_limits" not in cyc or "smoothstack_no_limits" not in cyc:
        return []
    ours, free = med(cyc["smoothstack_limits"]), med(cyc["smoothstack_no_limits"])
    changes = limits["quality"]["smoothstack_limits"].get("active_set_changes", {})
    rows = [
        {
            "target": "cycle with joint limits <= 1.5x without (TALOS)",
            "ratio": ours / free,
            "limit": 1.5,
            "better": "lower",
            "numbers": f"{ours:.1f} us vs {free:.1f} us, "
            f"{changes.get('mean', 0.0):.2f} active-set changes/step (max {changes.get('max', 0)})",
        }
    ]
    for peer in ("pink_default_limits", "mink_limits"):
        if peer in cyc:
            rows.append(
                {
                    "target": f"cycle with limits: {peer.split('_')[0]}'s time / smoothstack's",
                    "ratio": med(cyc[peer]) / ours,
                    "limit": 1.0,
                    "better": "higher",
                    "numbers": f"{med(cyc[peer]):.1f} us vs {ours:.1f} us",
                    "info": True,
                }
            )
    return rows


# ----------------------------------------------------------------------------- output


def fmt_case(label: str, case: dict, ref: float | None, instr: float | None = None) -> str:
    ratio = f"{med(case) / ref:7.2f}x" if ref else " " * 8
    ir = f"{instr / 1e3:9.1f}k" if instr else " " * 10
    return f"  {label:44s} {med(case):9.2f} {case['p99_us']:9.2f}  {ratio} {ir}"


def print_report(result: dict) -> None:
    core, py, ir = result["cpp"], result.get("python"), result.get("callgrind", {})
    c = core["paper"]["cases"]
    floor = med(c["qr_floor"])
    head = f"  {'case':44s} {'median':>9s} {'p99':>9s}  {'/ref':>8s} {'instr':>10s}"
    print(f"\nsmoothstack benchmarks ({result['meta']['date']}, {result['meta']['machine']})")
    print(
        f"\nC++ core, paper size (nv=38, 4 x 6 rows, ranks {core['paper']['ranks']}), "
        "us; ratio to the stacked-QR floor"
    )
    print(head)
    labels = {
        "qr_floor": "floor: HouseholderQR of stacked J (24x38)",
        "qr_floor_transposed": "HouseholderQR of J^T (38x24)",
        "solver": "HierarchicalSolver::solve",
        "solver_damped": "HierarchicalSolver::solve, damping 1e-2",
        "svd_cascade": "baseline: JacobiSVD cascade (sot-core)",
        "stack_steady": "Stack::step outside transitions",
        "stack_swap": "Stack::step during an adjacent swap",
        "stack_activation": "Stack::step during a bottom activation",
    }
    for key, label in labels.items():
        if key in c:
            print(fmt_case(label, c[key], floor, ir.get(key)))
    if py:
        pc = py["core"]
        ref = med(pc["HierarchicalSolver.solve"])
        print("\nPython API, same problem size, us; ratio to HierarchicalSolver.solve")
        print(head)
        for key, case in pc.items():
            print(fmt_case(key, case, ref))
        if "cycle" in py:
            cyc = py["cycle"]
            ref = med(cyc["smoothstack"])
            print(
                "\nFull control cycle on TALOS (4 frame tasks, kinematics + solve + "
                "integrate), us; ratio to smoothstack"
            )
            print(head)
            notes = {
                "smoothstack": "smoothstack Stack.step_integrate (strict)",
                "smoothstack_two_calls": "  the same as Stack.step + Robot.integrate",
                "numpy_cascade": "numpy cascade, pinv + projectors (strict)",
                "pink": "pink, weights 1e4/1e2/1 (not strict)",
                "pink_default_limits": "pink + its default limits (not strict)",
                "mink": "mink, weights 1e4/1e2/1 (not strict)",
                "mink_default_limits": "mink + its default limits (not strict)",
                "pinocchio_floor": "floor: Pinocchio kinematics, 4 frames",
                "peer_baseline": "C++ peers' baseline: numpy cascade, pin Python",
            }
            for key, case in cyc.items():
                print(fmt_case(notes.get(key, key), case, ref))
            for peer, why in py.get("cycle_info", {}).get("skipped", {}).items():
                print(f"  {peer}: skipped ({why})")
    if result.get("robot"):
        print_robot(result["robot"], py, result.get("robot_callgrind", {}))
    if result.get("dynamics"):
        print_dynamics(result["dynamics"])
    if result.get("collision"):
        print_collision(result["collision"])
    if result.get("limits"):
        print_limits(result["limits"])
    if result.get("transitions"):
        import bench_transitions

        print()
        bench_transitions.report(result["transitions"])
    if result.get("inequalities"):
        import bench_inequalities

        print()
        bench_inequalities.report(result["inequalities"])
    if result.get("peers"):
        print_peers(result["peers"], py, result.get("peer_speedups", {}))
    f = result["fits"]
    print("\nScaling (C++ medians)")
    print(
        "  log-log slope vs DOF (38..200): "
        + ", ".join(
            f"{label} {f[key]:.2f}" if key in f else f"{label} n/a"
            for key, label in (
                ("dof_slope_solver", "solver"),
                ("dof_slope_qr_floor", "QR floor"),
                ("dof_slope_svd_cascade", "SVD cascade"),
            )
        )
    )
    if "levels_r2" in f:
        print(
            f"  vs levels (nv={core['scaling_levels']['nv']}): "
            f"{f['levels_intercept_us']:.1f} us + {f['levels_us_per_level']:.1f} us/level, "
            f"R^2 = {f['levels_r2']:.3f} (log-log slope {f['levels_slope_loglog']:.2f})"
        )
    print("\nTargets (reported, not asserted)")
    for t in result["targets"]:
        if t["met"] is None:
            print(f"  [SKIP] {t['target']:58s} ({t['skipped']})")
            continue
        op = "<=" if t["better"] == "lower" else ">="
        numbers = f"  [{t['numbers']}]" if "numbers" in t else ""
        mark = "info" if t.get("info") else ("PASS" if t["met"] else "MISS")
        print(f"  [{mark}] {t['target']:58s} {t['ratio']:6.2f} ({op} {t['limit']:g}){numbers}")


ROBOT_LABELS = {
    "cycle": "Stack::step(dt, q) + Robot::integrateInto",
    "pinocchio_floor": "floor: Pinocchio kinematics, 4 frame Jacobians",
    "qr_floor": "floor: HouseholderQR of stacked J (24x38)",
}
PART_LABELS = {
    "robot_update": "kinematics: Robot::update(q)",
    "tasks_update": "4 FrameTask::update (log6, Jlog6 J)",
    "solve": "solve: HierarchicalSolver, damping 1e-2",
    "stack_step_without_q": "Stack::step(dt) (tasks + solve + stack)",
    "stack_step_q": "Stack::step(dt, q) (the whole step)",
    "integrate": "Robot::integrateInto / Robot.integrate",
    "integrate_bound": "  Robot.integrate without the Python checks",
}


def print_robot(robot: dict, py: dict | None, ir: dict) -> None:
    head = f"  {'case':44s} {'median':>9s} {'p99':>9s}  {'/ref':>8s} {'instr':>10s}"
    rc = robot["cases"]
    floors = med(rc["pinocchio_floor"]) + med(rc["qr_floor"])
    print(
        f"\nC++ control cycle on TALOS (nv={robot['nv']}, frames {', '.join(robot['frames'])}; "
        f"ranks {robot['ranks']}; Pinocchio {robot['pinocchio']}), us; ratio to the sum of "
        f"the two floors ({floors:.2f} us)"
    )
    print(head)
    for key, label in ROBOT_LABELS.items():
        print(fmt_case(label, rc[key], floors, ir.get(key)))
    # The parts, C++ beside Python (each called alone); the crossing is what Python adds.
    bd = robot["breakdown"]
    pyb = (py or {}).get("cycle_breakdown", {})
    print("\nBreakdown of the cycle, medians in us (each part called alone)")
    print(f"  {'part':44s} {'C++':>9s} {'Python':>9s} {'Py-C++':>9s} {'C++ instr':>10s}")
    for key, label in PART_LABELS.items():
        c = f"{med(bd[key]):9.2f}" if key in bd else " " * 9
        p = f"{med(pyb[key]):9.2f}" if key in pyb else " " * 9
        d = f"{med(pyb[key]) - med(bd[key]):9.2f}" if key in bd and key in pyb else " " * 9
        i = f"{ir[key] / 1e3:9.1f}k" if key in ir else ""
        print(f"  {label:44s} {c} {p} {d} {i}".rstrip())
    if "stack_step_without_q" in bd and "solve" in bd:
        stack_only = med(bd["stack_step_without_q"]) - med(bd["tasks_update"]) - med(bd["solve"])
        print(f"  {'  step(dt) - tasks - solve: the stack (C++)':44s} {stack_only:9.2f}")
    cyc = (py or {}).get("cycle", {})
    if "smoothstack" in cyc:
        cpp, pyc = med(rc["cycle"]), med(cyc["smoothstack"])
        print(
            f"  {'whole cycle (Python: step_integrate)':44s} {cpp:9.2f} {pyc:9.2f} {pyc - cpp:9.2f}"
            f"   (Python / C++ = {pyc / cpp:.2f}x)"
        )
    if "smoothstack_two_calls" in cyc:
        cpp, pyc = med(rc["cycle"]), med(cyc["smoothstack_two_calls"])
        print(
            f"  {'  as two calls (step, then integrate)':44s} {cpp:9.2f} {pyc:9.2f}"
            f" {pyc - cpp:9.2f}"
        )
    if "stack_step_q" in bd and "stack_step_q" in pyb:
        cross = med(pyb["stack_step_q"]) - med(bd["stack_step_q"])
        print(
            f"  crossing into C++ of stack.step(dt, q) (Python - C++): {cross:.2f} us; of "
            f"Robot.integrate: {med(pyb['integrate']) - med(bd['integrate']):.2f} us"
        )


DYNAMICS_LABELS = {
    "cycle_tasks": "compute + Stack(nx)::step over the torque tasks + torque: one cycle",
    "cycle_stack": "the same levels as LinearTasks set each cycle + Stack::step + torque",
    "cycle_solver": "rows + HierarchicalSolver::solve + torque",
    "pinocchio_floor": "floor: its Pinocchio calls alone (C++)",
}
DYNAMICS_PARTS = {
    "compute": "InverseDynamics::compute (M, h, contacts)",
    "rows": "compute + the tasks' rows (CoM, hands, ...)",
    "task_rows": "  the tasks' rows alone",
    "solve": "HierarchicalSolver::solve, 6 strict levels",
    "stack_step": "LinearTask set + Stack::step",
    "torque": "InverseDynamics::torque",
}
TSID_LABELS = {
    "tsid_cycle": "TSID: one cycle (3 calls from Python)",
    "tsid_compute": "  computeProblemData",
    "tsid_solve": "  SolverHQuadProgFast.solve",
    "tsid_torque": "  getActuatorForces",
}


def print_dynamics(dyn: dict) -> None:
    """The torque-level cycle, ours and TSID's side by side (each over its own floor)."""
    cpp = dyn["cpp"]
    cases, parts = cpp["cases"], cpp["breakdown"]
    floor = med(cases["pinocchio_floor"])
    print(
        f"\nTorque-level cycle on TALOS (nv={cpp['nv']}, 2 soles as 6D contacts, nx={cpp['nx']}; "
        f"strict levels of {cpp['rows']} rows, ranks {cpp['ranks']}; Pinocchio "
        f"{cpp['pinocchio']}), us; ratio to the C++ Pinocchio floor ({floor:.2f} us)"
    )
    print(f"  {'case':44s} {'median':>9s} {'p99':>9s}  {'/ref':>8s}")
    for key, label in DYNAMICS_LABELS.items():
        print(fmt_case(label, cases[key], floor))
    for key, label in DYNAMICS_PARTS.items():
        print(fmt_case(label, parts[key], floor))
    chk = cpp["check"]
    print(
        f"  check at the first state: |A0 x - b0|_inf {chk['level0_residual']:.1e} "
        f"(|b0|_inf {chk['level0_scale']:.3g}), |x_stack - x_solver|_inf "
        f"{chk['stack_vs_solver']:.1e}, |x_tasks - x_solver|_inf "
        f"{chk.get('tasks_vs_solver', float('nan')):.1e}, effort excess "
        f"{chk['effort_excess']:.3g} N.m"
    )
    main = dyn.get("main_floor", {})
    if "cycle" in main:
        pf = main["cycle"]["pinocchio_floor"]
        pin_v = main["info"].get("pinocchio", "?")
        print(fmt_case(f"main env: the floor from Python (pin {pin_v})", pf, floor))
    tsid = dyn.get("tsid", {})
    if "skipped" in tsid:
        print(f"  TSID: skipped ({tsid['skipped']})")
        return
    tc, info = tsid["cycle"], tsid["info"]
    tfloor = med(tc["pinocchio_floor"])
    print(
        f"  TSID {info.get('tsid', '?')} in {tsid.get('venv', 'its venv')} (pin "
        f"{info.get('pinocchio', '?')}), ratio to its own floor from Python ({tfloor:.2f} us):"
    )
    print(fmt_case("TSID env: the floor from Python", tc["pinocchio_floor"], tfloor))
    for key, label in TSID_LABELS.items():
        print(fmt_case(label, tc[key], tfloor))
    print(
        f"    {info.get('solver', '')}; {info['variables']} variables, {info['equalities']} "
        f"equalities, {info['inequalities']} inequalities (ours: {cpp['nx']} variables, "
        f"{sum(cpp['rows'])} rows in {len(cpp['rows'])} strict levels, no inequality); 2 levels "
        "only: dynamics + contacts hard, the tasks weighted in one"
    )
    if "min_corner_normal_force" in info:
        print(
            f"    TSID's sole corners at the first state: normal force >= "
            f"{info['min_corner_normal_force']:.1f} N, |tangential| / normal <= "
            f"{info['max_corner_friction_ratio']:.3f} (mu 0.3)"
        )
    ours, theirs = med(cases["cycle_tasks"]), med(tc["tsid_cycle"])
    tau_ours, tau_tsid = np.array(chk["tau"]), np.array(info["tau"])
    pairs = dyn.get("pairs", [])
    ratios = [p["ratio"] for p in pairs] or [theirs / ours]
    print(
        f"  side by side, one cycle: smoothstack {ours:.2f} us (C++), TSID {theirs:.2f} us "
        f"(Python over C++); TSID / smoothstack = {np.median(ratios):.2f}, the median of "
        f"{len(ratios)} alternating pairs of runs ("
        + ", ".join(f"{p['tsid_us']:.0f}/{p['smoothstack_us']:.0f}" for p in pairs)
        + f" us); each over its floor: smoothstack {ours / floor:.2f}x (C++ floor), TSID "
        f"{theirs / tfloor:.2f}x (Python floor)"
    )
    print(
        f"  torques at the first state, |tau_smoothstack - tau_tsid|_inf = "
        f"{np.abs(tau_ours - tau_tsid).max():.3g} N.m (|tau|_inf {np.abs(tau_ours).max():.3g}; "
        "strict vs weighted, other force variables: not expected equal)"
    )


LIMIT_LABELS = {
    "smoothstack_limits": "smoothstack, joint limits (default)",
    "smoothstack_no_limits": "smoothstack, joint_limits=False",
    "pink_default_limits": "pink, its default limits",
    "mink_limits": "mink, Configuration+VelocityLimit",
}


def print_limits(limits: dict) -> None:
    cyc, qual, info = limits["cycle"], limits["quality"], limits["info"]
    half = limits.get("quality_half_dt", {})
    ref = med(cyc["smoothstack_limits"]) if "smoothstack_limits" in cyc else None
    print(
        f"\nJoint limits on TALOS ({len(info['frames'])} frame tasks, targets beyond the range, "
        f"{1 / info['dt']:.0f} Hz, {info['seconds']:g} s runs): cycle in us, ratio to "
        "smoothstack with limits; largest violation [rad], largest per-step |dqdot|_inf "
        "[rad/s] overall and around a joint entering/leaving its limit, each also at half the "
        "period (1 kHz)"
    )
    print(
        f"  {'case':38s} {'median':>8s} {'p99':>8s} {'/ref':>7s} {'violation':>10s} "
        f"{'|dqdot|':>8s} {'@dt/2':>8s} {'@switch':>8s} {'@dt/2':>8s} {'switches':>8s}"
    )
    for key, case in cyc.items():
        q, h = qual.get(key, {}), half.get(key, {})
        ratio = f"{med(case) / ref:6.2f}x" if ref else " " * 7
        print(
            f"  {LIMIT_LABELS.get(key, key):38s} {med(case):8.1f} {case['p99_us']:8.1f} {ratio} "
            f"{q.get('max_violation_rad', float('nan')):10.2e} {q.get('max_dqdot', 0.0):8.3f} "
            f"{h.get('max_dqdot', 0.0):8.3f} "
            f"{q.get('max_dqdot_at_switch', 0.0):8.3f} {h.get('max_dqdot_at_switch', 0.0):8.3f} "
            f"{q.get('limit_switches', 0):8d}"
        )
    changes = qual.get("smoothstack_limits", {}).get("active_set_changes")
    if changes:
        hist = ", ".join(f"{n}: {c}" for n, c in changes["histogram"].items())
        print(
            f"  smoothstack active-set changes per step: mean {changes['mean']:.3f}, "
            f"max {changes['max']} (steps by number of changes: {hist}); largest |dqdot| "
            "into a step whose active set changed: "
            f"{qual['smoothstack_limits']['max_dqdot_at_active_set_change']:.3f} "
            f"({half.get('smoothstack_limits', {}).get('max_dqdot_at_active_set_change', 0):.3f}"
            " at dt/2)"
        )
    for peer, why in info.get("skipped", {}).items():
        print(f"  {peer}: skipped ({why})")


def print_peers(peers: dict, py: dict | None, speedups: dict) -> None:
    cyc = (py or {}).get("cycle", {})
    print(
        "\nC++ peers on the same problem, each in its own environment, through the common "
        "baseline (numpy cascade on Pinocchio's Python bindings, bench_peers.py)"
    )
    print(f"  {'environment / case':44s} {'median':>9s} {'p99':>9s}  {'/base':>8s}")
    if "smoothstack" in cyc and "peer_baseline" in cyc:
        base = med(cyc["peer_baseline"])
        print(fmt_case("main: baseline", cyc["peer_baseline"], base))
        print(fmt_case("main: smoothstack Stack.step_integrate", cyc["smoothstack"], base))
    for peer, res in peers.items():
        if peer == "main_baseline":
            base = med(res["cycle"]["baseline"])
            print(fmt_case("main: bench_peers.py baseline (alone)", res["cycle"]["baseline"], base))
            continue
        if "skipped" in res:
            print(f"  {peer}: skipped ({res['skipped']})")
            continue
        base = med(res["cycle"]["baseline"])
        pin_v = res["info"].get("pinocchio", "?")
        print(fmt_case(f"{peer} env (pin {pin_v}): baseline", res["cycle"]["baseline"], base))
        for key, case in res["cycle"].items():
            if key != "baseline":
                print(fmt_case(f"{key} {res['info'].get(peer, '')}", case, base))
        print(f"    measured: {res['info'].get('measured', '')}")
        if peer in speedups:
            sp = speedups[peer]
            cpp = (
                f"; C++ cycle (bench_robot's, over the main baseline) {sp['cpp_speedup']:.2f}"
                if "cpp_speedup" in sp
                else ""
            )
            print(f"    {peer}'s time / smoothstack's: Python cycle {sp['speedup']:.2f}{cpp}")


def plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    core = result["cpp"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    pts = core["scaling_dof"]["points"]
    nv = [p["nv"] for p in pts]
    for name, label in (
        ("solver", "HierarchicalSolver::solve"),
        ("qr_floor", "stacked QR"),
        ("svd_cascade", "JacobiSVD cascade"),
    ):
        slope = result["fits"].get(f"dof_slope_{name}")
        extra = f" (slope {slope:.2f})" if slope is not None else ""
        ax1.loglog(nv, [med(p[name]) for p in pts], "o-", label=label + extra)
    ax1.set_xlabel("DOF (nv)")
    ax1.set_ylabel("median time [us]")
    ax1.set_title("4 levels x 6 rows")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend()
    pts = core["scaling_levels"]["points"]
    lv = np.array([p["levels"] for p in pts])
    for name, label in (("solver", "HierarchicalSolver::solve"), ("qr_floor", "stacked QR")):
        ax2.plot(lv, [med(p[name]) for p in pts], "o-", label=label)
    f = result["fits"]
    if "levels_r2" in f:
        ax2.plot(
            lv,
            f["levels_intercept_us"] + f["levels_us_per_level"] * lv,
            "k--",
            lw=1,
            label=f"linear fit, R² = {f['levels_r2']:.3f}",
        )
    ax2.set_xlabel("levels (1-6 rows each)")
    ax2.set_ylabel("median time [us]")
    ax2.set_title(f"nv = {core['scaling_levels']['nv']}")
    ax2.grid(True, alpha=0.3)
    ax2.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def analyse(result: dict) -> None:
    """The derived figures of a run: peer speed-ups, growth fits, targets."""
    if "python" in result:
        result["peer_speedups"] = peer_speedups(
            result["python"], result.get("peers", {}), result.get("robot")
        )
    result["fits"] = fits(result["cpp"])
    result["targets"] = targets(
        result["cpp"],
        result.get("python"),
        result["fits"],
        result.get("robot"),
        result.get("peers"),
        result.get("robot_callgrind"),
        result.get("limits"),
    )
    result["targets"] += dynamics_targets(result.get("dynamics"))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny budgets (smoke test)")
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "bench" / "results.json")
    parser.add_argument("--build-dir", type=Path, help="where smoothstack_bench_core is built")
    parser.add_argument(
        "--plot", type=Path, help="default: build/bench/scaling.png (next to --out with --quick)"
    )
    parser.add_argument("--no-callgrind", action="store_true")
    parser.add_argument("--skip-python", action="store_true")
    parser.add_argument("--skip-cycle", action="store_true", help="no TALOS cycle")
    parser.add_argument("--skip-limits", action="store_true", help="no joint-limit benchmark")
    parser.add_argument("--skip-dynamics", action="store_true", help="no torque-level cycle")
    parser.add_argument(
        "--no-peers", action="store_true", help="no TSID / PlaCo environments (baseline only)"
    )
    parser.add_argument(
        "--report", type=Path, metavar="JSON", help="print the report of a saved run (no timing)"
    )
    args = parser.parse_args(argv)
    if args.report:
        saved = json.loads(args.report.read_text())
        analyse(saved)
        print_report(saved)
        return 0

    exe = find_or_build(args.build_dir)
    result: dict = {
        "schema": 1,
        "meta": {
            "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
            "machine": machine(),
            "executable": str(exe),
            "quick": args.quick,
        },
    }
    result["cpp"] = run_cpp(exe, args.quick)
    if not args.no_callgrind and not args.quick and shutil.which("valgrind"):
        result["callgrind"] = run_callgrind(exe, 1000)
    robot_exe = exe.parent / Path(ROBOT_EXE).name
    if robot_exe.is_file():
        result["robot"] = run_robot(robot_exe, args.quick)
        if not args.no_callgrind and not args.quick and shutil.which("valgrind"):
            urdf, srdf = talos_files()
            result["robot_callgrind"] = run_callgrind(
                robot_exe,
                1000,
                ROBOT_CALLGRIND_CASES,
                ("--urdf", str(urdf), "--srdf", str(srdf)),
            )
    dynamics_exe = exe.parent / Path(DYNAMICS_EXE).name
    if dynamics_exe.is_file() and not args.skip_dynamics:
        result["dynamics"] = run_dynamics(dynamics_exe, args.quick, args.no_peers)
    collision_exe = exe.parent / Path(COLLISION_EXE).name
    if collision_exe.is_file():
        result["collision"] = run_collision(collision_exe, args.quick)
    transitions_exe = exe.parent / Path(TRANSITIONS_EXE).name
    if transitions_exe.is_file() and not args.skip_limits:
        result["transitions_cpp"] = run_transitions_cpp(transitions_exe, args.quick)
    if not args.skip_python:
        result["python"] = run_python(args.quick, args.skip_cycle)
        result["peers"] = run_peers(result["python"], args.quick, args.no_peers)
        if not args.skip_limits:
            result["limits"] = run_limits(args.quick)
            result["transitions"] = run_transitions(args.quick)
            result["inequalities"] = run_inequalities(args.quick)
    analyse(result)

    print_report(result)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    default_plot = ROOT / "build" / "bench" / "scaling.png"
    plot_path = args.plot or (args.out.with_name("scaling.png") if args.quick else default_plot)
    plot(result, plot_path)
    print(f"\nwrote {args.out} and {plot_path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
