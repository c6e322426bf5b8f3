"""The inequality hierarchy against the cascade of QPs on 2000 seeded problems (issue 23).

Each problem is a random hierarchy of ``tests/python/random_hierarchies.py`` (1-4 levels of
equality and inequality rows on 3-12 variables: rank-deficient levels, conflicting rows,
infeasible inequality levels, one-sided rows), undamped or damped (1e-3, 1e-1, in turn), every
third one under a box. ``smoothstack.HierarchicalSolver.solve`` is compared with the
lexicographic cascade of QPs of ``tests/python/qp_reference.py`` (Kanoun, Lamiraux, Wieber
2011; ProxQP, polished and certified, about 1e-10): the largest ``|x - x_ref|_inf``, and each
level's least violation (the solver's diagnostics) against the norm of the reference's optimal
slack at that level. Issue 23's claim: equal to 1e-8 on all 2000, here relative to the
solution's size, max(1, |x_ref|_inf): some near-degenerate problems have |x| ~ 1e3, where both
cascades agree to ~1e-10 relative and the reference itself is accurate to about 1e-10 |x|.
The pytest suite runs 180 such problems at 1e-7 (``test_inequalities.py``); this is the wider
sweep, run by ``make bench``.

Also printed: the median time of a solve of each, from Python (information only: the
reference is a chain of QPs with its polishing, not a competitor).

Usage: ``python benchmarks/bench_inequality_reference.py [--problems N] [--out PATH]``.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(ROOT / "tests" / "python"))
from bench_peers import write_result  # noqa: E402
from qp_reference import lexicographic  # noqa: E402
from random_hierarchies import as_dict, seeded_problem  # noqa: E402

import smoothstack  # noqa: E402

SEED = 2023
DAMPINGS = (0.0, 1e-3, 1e-1)
TOL = 1e-8  # issue 23: equal to the cascade of QPs to 1e-8


def problem(index: int):
    """Problem ``index`` of the sweep: (levels, nv, lower, upper), the same on every run."""
    damping, boxed = DAMPINGS[index % 3], (index // 3) % 3 == 0
    return seeded_problem(SEED, index, (3, 13), (1, 5), damping, boxed)


def sweep(n: int) -> dict:
    """Solves the first ``n`` problems both ways; the errors, the worst problems, the times."""
    errors, scales, violation_errors, ours_us, ref_us = [], [], [], [], []
    for index in range(n):
        levels, nv, lower, upper = problem(index)
        solver = smoothstack.HierarchicalSolver(nv)
        dicts = [as_dict(lv) for lv in levels]
        dampings = [lv.damping for lv in levels]
        t0 = time.perf_counter()
        x = solver.solve(dicts, damping=dampings, lower=lower, upper=upper)
        t1 = time.perf_counter()
        expected = lexicographic(levels, nv, lower, upper)
        t2 = time.perf_counter()
        ours_us.append((t1 - t0) * 1e6)
        ref_us.append((t2 - t1) * 1e6)
        errors.append(float(np.max(np.abs(x - expected.x))))
        scales.append(max(1.0, float(np.max(np.abs(expected.x)))))
        # Each level's least violation, as the solver reports it at that level (diagnostics are
        # empty when there is no inequality row: the fast path).
        violation_errors.append(
            max(
                (
                    abs(d.violation - float(np.linalg.norm(expected.slacks[k])))
                    for k, d in enumerate(solver.inequality_diagnostics)
                ),
                default=0.0,
            )
        )
    errors_a, viol_a = np.array(errors), np.array(violation_errors)
    relative = errors_a / np.array(scales)
    worst = np.argsort(-np.maximum(relative, viol_a))[:5]
    return {
        "problems": n,
        "tolerance": TOL,
        # |x - x_ref|_inf <= TOL max(1, |x_ref|_inf): a near-degenerate problem's solution may be
        # large (|x| ~ 1e3), and both solvers are accurate relative to it.
        "within": int(np.sum((relative <= TOL) & (viol_a <= TOL))),
        "within_absolute": int(np.sum((errors_a <= TOL) & (viol_a <= TOL))),
        "largest_x_error": float(errors_a.max()),
        "largest_relative_x_error": float(relative.max()),
        "largest_violation_error": float(viol_a.max()),
        "median_x_error": float(np.median(errors_a)),
        "worst": [
            {
                "index": int(i),
                "x_error": errors[i],
                "x_scale": scales[i],
                "violation_error": violation_errors[i],
            }
            for i in worst
        ],
        "smoothstack_solve_median_us": float(np.median(ours_us)),
        "reference_median_us": float(np.median(ref_us)),
    }


def report(result: dict) -> None:
    n, within = result["problems"], result["within"]
    verdict = "PASS" if within == n else "MISS"
    print(f"Inequality hierarchies against the cascade of QPs ({n} seeded problems)")
    print(
        f"  [{verdict}] within {result['tolerance']:.0e} max(1, |x_ref|) of the reference: "
        f"{within} of {n} ({result['within_absolute']} within {result['tolerance']:.0e} "
        f"absolute); largest |x - x_ref| {result['largest_x_error']:.2e} (relative "
        f"{result['largest_relative_x_error']:.1e}; median {result['median_x_error']:.1e}), "
        f"largest violation error {result['largest_violation_error']:.2e}"
    )
    for w in result["worst"][: 5 if within < n else 1]:
        print(
            f"    worst: problem {w['index']}: |x - x_ref| {w['x_error']:.2e} with |x_ref| "
            f"{w['x_scale']:.3g}, violation {w['violation_error']:.2e}"
        )
    print(
        f"  solve from Python, median: smoothstack {result['smoothstack_solve_median_us']:.0f} us, "
        f"the reference cascade of QPs {result['reference_median_us'] / 1e3:.1f} ms"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=2000)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    if args.problems < 1:
        parser.error("--problems must be at least 1")
    result = sweep(args.problems)
    report(result)
    write_result(result, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
