"""Runs every smoothstack benchmark, prints one table and writes one JSON file.

1. C++ (``smoothstack_bench_core``): the solver and the stack at the paper's size, the
   stacked-QR floor and the JacobiSVD cascade, interleaved in one process; the scaling
   sweeps (DOF 10..200, levels 1..20).
2. Instruction counts of the same cases under ``valgrind --tool=callgrind`` (noise-free;
   skipped with ``--no-callgrind`` or when valgrind is missing).
3. Python (``bench_python.py``, its own process): the API on the same problem, and the full
   TALOS control cycle against a numpy cascade, pink and mink.

Then the growth fits, the targets (reported with their ratio, never asserted) and the plot
``build/bench/scaling.png``.

Usage: ``python benchmarks/run.py [--quick] [--out PATH] [--build-dir DIR]``. The C++
benchmark is taken from ``build/cpp`` (``make bench`` builds it there) or else built in
``build/bench``.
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
    return d / EXE


def run_cpp(exe: Path, quick: bool) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "core.json"
        subprocess.run([str(exe), *(["--quick"] if quick else []), "--out", str(out)], check=True)
        return json.loads(out.read_text())


def run_callgrind(exe: Path, iters: int) -> dict[str, float]:
    """Instructions per call of each case (collection on around the timed loop only)."""
    counts: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for case in CALLGRIND_CASES:
            out = Path(tmp) / f"{case}.out"
            subprocess.run(
                [
                    "valgrind",
                    "--tool=callgrind",
                    "--collect-atstart=no",
                    f"--callgrind-out-file={out}",
                    str(exe),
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


def targets(core: dict, py: dict | None, fit: dict) -> list[dict]:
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
    cyc = (py or {}).get("cycle", {})
    if "smoothstack" in cyc:
        ours = med(cyc["smoothstack"])
        for peer, limit in (("mink", 4.0), ("pink", 6.0)):
            if peer in cyc:
                rows.append(
                    {
                        "target": f"Python cycle >= {limit:g}x faster than {peer}",
                        "ratio": med(cyc[peer]) / ours,
                        "limit": limit,
                        "better": "higher",
                    }
                )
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
        r["met"] = r["ratio"] <= r["limit"] if r["better"] == "lower" else r["ratio"] >= r["limit"]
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
        ref = med(pc["_core.HierarchicalSolver.solve"])
        print("\nPython API, same problem size, us; ratio to _core.HierarchicalSolver.solve")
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
                "smoothstack": "smoothstack Stack.step (strict)",
                "numpy_cascade": "numpy cascade, pinv + projectors (strict)",
                "pink": "pink, weights 1e4/1e2/1 (not strict)",
                "pink_default_limits": "pink + its default limits (not strict)",
                "mink": "mink, weights 1e4/1e2/1 (not strict)",
                "mink_default_limits": "mink + its default limits (not strict)",
                "pinocchio_floor": "floor: Pinocchio kinematics, 4 frames",
            }
            for key, case in cyc.items():
                print(fmt_case(notes.get(key, key), case, ref))
            for peer, why in py.get("cycle_info", {}).get("skipped", {}).items():
                print(f"  {peer}: skipped ({why})")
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
        op = "<=" if t["better"] == "lower" else ">="
        print(
            f"  [{'met ' if t['met'] else 'MISS'}] {t['target']:58s} "
            f"{t['ratio']:6.2f} ({op} {t['limit']:g})"
        )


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
    args = parser.parse_args(argv)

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
    if not args.skip_python:
        result["python"] = run_python(args.quick, args.skip_cycle)
    result["fits"] = fits(result["cpp"])
    result["targets"] = targets(result["cpp"], result.get("python"), result["fits"])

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
