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
   hand-above-table bound against the same stack without them (issue 23's 2x target), and
   ``bench_inequality_reference.py``: the inequality hierarchy against the cascade of QPs of
   the tests on 2000 seeded problems (issue 23: equal to 1e-8; 100 with ``--quick``), and
   ``bench_daqp.py``: DAQP's hierarchical mode against both on 200 undamped problems (20 with
   ``--quick``; skipped, with the reason, where daqp is not installed), and
   ``bench_collision_peers.py``: a UR5 sent through a table, smoothstack's ``CollisionTask``
   against mink's ``CollisionAvoidanceLimit`` and pink's ``SelfCollisionBarrier`` at 250 and
   500 Hz (time, smallest distance, |Δqdot| where a pair comes into reach), and
   ``bench_collision_talos_peers.py``: the same three on TALOS's self pairs, its grippers sent
   across each other (not with ``--quick``).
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
import importlib.util  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import re  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_report import med, plot, print_report  # noqa: E402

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


def run_json(cmd: list[str], quiet: bool = False) -> dict:
    """Runs a benchmark that writes its result with ``--out PATH``, and returns that result.

    ``quiet``: its standard output is dropped (a benchmark that prints its own table).
    """
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "result.json"
        stdout = subprocess.DEVNULL if quiet else None
        subprocess.run([*cmd, "--out", str(out)], check=True, stdout=stdout)
        return json.loads(out.read_text())


def bench_script(name: str) -> list[str]:
    """The command that runs ``benchmarks/<name>`` in this interpreter."""
    return [sys.executable, str(ROOT / "benchmarks" / name)]


def run_collision(exe: Path, quick: bool) -> dict:
    """bench_collision on example-robot-data's TALOS (its own process; it prints its table)."""
    robots = talos_files()[0].parents[2]
    return run_json([str(exe), "--robots", str(robots), *(["--quick"] if quick else [])], True)


def run_robot(exe: Path, quick: bool) -> dict:
    urdf, srdf = talos_files()
    return run_json(
        [str(exe), "--urdf", str(urdf), "--srdf", str(srdf)] + (["--quick"] if quick else [])
    )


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
    return run_json([str(exe), *(["--quick"] if quick else [])])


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
    cmd = bench_script("bench_python.py") + (["--quick"] if quick else [])
    return run_json(cmd + (["--skip-cycle"] if skip_cycle else []))


def run_limits(quick: bool) -> dict:
    return run_json(bench_script("bench_limits.py") + (["--quick"] if quick else []))


def run_transitions(quick: bool) -> dict:
    """bench_transitions.py: per-step time by number of transitions under way (limits on/off)."""
    return run_json(bench_script("bench_transitions.py") + (["--seconds", "4"] if quick else []))


def run_transitions_cpp(exe: Path, quick: bool) -> dict:
    """smoothstack_bench_transitions: the same table in C++ (its own process; it prints it)."""
    urdf, srdf = talos_files()
    cmd = [str(exe), "--urdf", str(urdf), "--srdf", str(srdf)]
    return run_json(cmd + (["--seconds", "4"] if quick else []))


def run_inequalities(quick: bool) -> dict:
    """bench_inequalities.py: TALOS with a self-collision level and a hand bound (issue 23)."""
    return run_json(bench_script("bench_inequalities.py") + (["--quick"] if quick else []), True)


def run_inequality_reference(quick: bool) -> dict:
    """bench_inequality_reference.py: 2000 seeded hierarchies against the QP cascade."""
    cmd = bench_script("bench_inequality_reference.py")
    return run_json(cmd + (["--problems", "100"] if quick else []), True)


def run_daqp(quick: bool) -> dict:
    """bench_daqp.py: DAQP's hierarchical mode, smoothstack and the QP cascade (issue 23)."""
    if importlib.util.find_spec("daqp") is None:
        return {"skipped": "daqp is not installed (pip install daqp==0.11.0)"}
    cmd = bench_script("bench_daqp.py")
    return run_json(cmd + (["--problems", "20"] if quick else []), True)


def run_collision_peers(quick: bool) -> dict:
    """bench_collision_peers.py: the UR5 and the table, smoothstack, mink and pink (issue 23)."""
    return run_json(bench_script("bench_collision_peers.py") + (["--quick"] if quick else []), True)


def run_collision_talos_peers(quick: bool) -> dict:
    """bench_collision_talos_peers.py: TALOS's grippers across each other, smoothstack, mink and
    pink on its self pairs (issue 23). Not with --quick: its smoke test runs it."""
    if quick:
        return {"skipped": "--quick (test_bench_collision_talos_peers_short_run runs it)"}
    return run_json(bench_script("bench_collision_talos_peers.py"), True)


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
        # Issue 20: the Python cycle (one step_integrate into its own arrays, every argument
        # checked) within 1.1x the C++ one (Stack::step + Robot::integrateInto).
        cpp = med(robot["cases"]["cycle"])
        rows.append(
            {
                "target": "Python cycle (step_integrate, out=) <= 1.1x the C++ one",
                "ratio": med(cyc["smoothstack"]) / cpp,
                "limit": 1.1,
                "better": "lower",
                "numbers": f"{med(cyc['smoothstack']):.1f} us vs {cpp:.1f} us",
            }
        )
        if "smoothstack_new_arrays" in cyc:
            rows.append(
                {
                    "target": "  the same returning new arrays, vs C++",
                    "ratio": med(cyc["smoothstack_new_arrays"]) / cpp,
                    "limit": 1.3,
                    "better": "lower",
                    "numbers": f"{med(cyc['smoothstack_new_arrays']):.1f} us vs {cpp:.1f} us",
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
            result["inequality_reference"] = run_inequality_reference(args.quick)
            result["daqp"] = run_daqp(args.quick)
            result["collision_peers"] = run_collision_peers(args.quick)
            result["collision_talos_peers"] = run_collision_talos_peers(args.quick)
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
