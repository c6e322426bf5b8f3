"""DAQP's hierarchical mode against smoothstack and the cascade of QPs, on seeded problems.

Each problem is an undamped random hierarchy of ``tests/python/random_hierarchies.py`` (2-4
levels of equality and inequality rows on 8-24 variables: rank-deficient levels, conflicting
rows, infeasible inequality levels, one-sided rows), every other one under a box. Three
solutions of each: ``smoothstack.HierarchicalSolver.solve``, DAQP's hierarchical QP
(``daqp.Model``, ``break_points``), and the lexicographic cascade of QPs of
``tests/python/qp_reference.py`` (Kanoun, Lamiraux, Wieber 2011; certified to about 1e-10).
Counted: how many of each are within 1e-6 and 1e-8 (``|x - x_ref|_inf``) of the reference.

DAQP 0.11's hierarchical mode (``csrc/src/hierarchical.c``, ``daqp_hiqp``) solves each level
as an LDP with its rows softened (slack penalty ``s^2 / (2 rho)``), removes the penalty's bias
with proximal re-solves, then shifts the active rows' bounds by their slacks and eliminates
the rows that stay active. DAQP normalises every row to unit norm, and ``rho_soft`` is a weight
*of the normalised rows*: by default each level minimises ``sum_j (s_j / ||a_j||)^2``, the
lexicographic problem of the unit rows, not of the rows as given.
Runs (``H = I``, ``f = 0``, the box as DAQP's simple bounds, hard, before
``break_points[0] = nv``; an equality row as ``lower == upper`` with sense 5):

* ``native``: the levels' rows as they are, DAQP's defaults. Counted against the reference of
  the rows as given, and against the reference of the rows scaled to unit norm.
* ``weighted``: the same, with ``Model.soft_weights(rho_l, rho_u)`` = ``rho_soft`` for every
  row: per-row weights are in the rows' own scale, which undoes the normalisation. This is the
  reference's problem. Defaults, and ``primal_tol = 1e-10``.
* ``slack``: one explicit variable ``s_j`` per row, ``lower_j <= a_j x - s_j <= upper_j`` hard
  (before ``break_points[0]``) and the soft unit row ``s_j = 0`` at the row's level: the same
  problem without soft weights (a cross-check), ``primal_tol = 1e-10``.

DAQP has no per-level damping towards the level above's solution (``rho_soft`` is one
Tikhonov weight for every level, towards the minimiser of ``1/2 x'Hx + f'x``, and its
proximal iterations remove it), so only undamped problems are compared.

Times per solve from Python, the median of 5 repeats for each problem, then the median and
the worst over the problems: DAQP cold (``Model()``, ``setup``, [``soft_weights``], ``solve``),
DAQP warm (``update`` of the bounds with the same data, then ``solve``: the docs' path for a
changed problem of the same structure; a second ``solve`` without an update is refused, exit
flag -8; the warm answer is checked against the cold one), and ``HierarchicalSolver.solve``.
The reference's time is not measured (a chain of QPs with its polishing).

Usage: ``python benchmarks/bench_daqp.py [--problems N] [--out PATH]``.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from importlib import metadata  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(ROOT / "tests" / "python"))
from bench_peers import write_result  # noqa: E402
from qp_reference import Level, lexicographic  # noqa: E402
from random_hierarchies import as_dict, seeded_problem  # noqa: E402

import smoothstack  # noqa: E402

try:
    import daqp  # noqa: E402
except ImportError:  # pragma: no cover - an optional peer
    daqp = None

SEED = 2311
TOLS = (1e-6, 1e-8)
BIG = 1e30  # DAQP's infinity
REPEATS = 5
SENSE_EQ = 5  # DAQP: active + immutable, an equality


def problem(index: int):
    """Problem ``index`` of the sweep: (levels, nv, lower, upper), the same on every run."""
    return seeded_problem(SEED, index, (8, 25), (2, 5), boxed=index % 2 == 0)


def normalized(levels: list[Level], nv: int) -> list[Level]:
    """The same levels with every row (and its bounds) scaled to unit norm."""
    out = []
    for level in levels:
        A, b, C, lo, hi = level.rows(nv)
        na = np.linalg.norm(A, axis=1) if A.shape[0] else np.zeros(0)
        nc = np.linalg.norm(C, axis=1) if C.shape[0] else np.zeros(0)
        out.append(
            Level(
                A=A / na[:, None] if A.shape[0] else None,
                b=b / na if A.shape[0] else None,
                C=C / nc[:, None] if C.shape[0] else None,
                lower=lo / nc if C.shape[0] else None,
                upper=hi / nc if C.shape[0] else None,
                damping=level.damping,
            )
        )
    return out


def _level_rows(level: Level, nv: int):
    """A level's rows as DAQP takes them: (rows, upper, lower, sense)."""
    A, b, C, lo, hi = level.rows(nv)
    rows = np.vstack([A, C])
    up = np.clip(np.concatenate([b, hi]), -BIG, BIG)
    low = np.clip(np.concatenate([b, lo]), -BIG, BIG)
    sense = np.concatenate([np.full(A.shape[0], SENSE_EQ), np.zeros(C.shape[0])])
    return rows, up, low, sense.astype(np.intc)


def daqp_native(levels, nv, lower, upper) -> dict:
    """H = I, f = 0, the levels' rows in priority order, the box as simple bounds (hard)."""
    ms = 0 if lower is None else nv
    parts = [_level_rows(lv, nv) for lv in levels]
    A = np.vstack([p[0] for p in parts])
    box_u = [] if lower is None else [np.asarray(upper, float)]
    box_l = [] if lower is None else [np.asarray(lower, float)]
    bu = np.concatenate(box_u + [p[1] for p in parts])
    bl = np.concatenate(box_l + [p[2] for p in parts])
    sense = np.concatenate([np.zeros(ms, np.intc)] + [p[3] for p in parts]).astype(np.intc)
    bp = np.cumsum([ms] + [p[0].shape[0] for p in parts]).astype(np.intc)
    return {
        "H": np.eye(nv),
        "f": np.zeros(nv),
        "A": A,
        "bu": bu,
        "bl": bl,
        "sense": sense,
        "bp": bp,
    }


def daqp_slack(levels, nv, lower, upper) -> dict:
    """Variables (x, s), one s_j per row: a_j x - s_j within the row's bounds (hard, before
    break_points[0]), and at the row's level the soft unit row s_j = 0."""
    parts = [_level_rows(lv, nv) for lv in levels]
    rows = np.vstack([p[0] for p in parts])
    r = rows.shape[0]
    n = nv + r
    ms = 0 if lower is None else nv
    hard = np.hstack([rows, -np.eye(r)])
    soft = np.hstack([np.zeros((r, nv)), np.eye(r)])
    A = np.vstack([hard, soft])
    box_u = [] if lower is None else [np.asarray(upper, float)]
    box_l = [] if lower is None else [np.asarray(lower, float)]
    bu = np.concatenate(box_u + [p[1] for p in parts] + [np.zeros(r)])
    bl = np.concatenate(box_l + [p[2] for p in parts] + [np.zeros(r)])
    sense = np.concatenate(
        [np.zeros(ms, np.intc)] + [p[3] for p in parts] + [np.zeros(r, np.intc)]
    ).astype(np.intc)
    bp = np.cumsum([ms + r] + [p[0].shape[0] for p in parts]).astype(np.intc)
    return {"H": np.eye(n), "f": np.zeros(n), "A": A, "bu": bu, "bl": bl, "sense": sense, "bp": bp}


# DAQP's runs: (name, formulation, settings, uniform per-row soft weights, compared with the
# reference of the unit rows too). "weighted" is the native formulation with every row's
# reciprocal quadratic weight set to rho_soft in the rows' own scale (Model.soft_weights),
# which undoes the normalisation: the reference's problem.
CONFIGS = (
    ("native", daqp_native, {}, False, True),
    ("weighted", daqp_native, {}, True, False),
    ("weighted, primal_tol 1e-10", daqp_native, {"primal_tol": 1e-10}, True, False),
    ("slack, primal_tol 1e-10", daqp_slack, {"primal_tol": 1e-10}, False, False),
)


def daqp_cold(qp: dict, settings: dict, weighted: bool):
    """A new model, set up and solved: (x, exitflag, model)."""
    model = daqp.Model()
    if settings:
        model.settings = settings
    model.setup(qp["H"], qp["f"], qp["A"], qp["bu"], qp["bl"], qp["sense"].copy(), qp["bp"])
    if weighted:
        rho = np.full(qp["bu"].size, model.settings["rho_soft"])
        model.soft_weights(rho_l=rho, rho_u=rho)
    x, _, flag, _ = model.solve()
    return x, flag, model


def daqp_warm(model, qp: dict):
    """The docs' re-solve of a changed problem of the same structure: update, then solve
    (a second solve() without an update is refused: the levels shifted the bounds)."""
    model.update(bupper=qp["bu"], blower=qp["bl"])
    x, _, flag, _ = model.solve()
    return x, flag


def _median_us(fn, *args, **kwargs) -> float:
    """The median time of ``fn(*args, **kwargs)`` over REPEATS calls, in microseconds."""
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        fn(*args, **kwargs)
        times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e6)


def _err(x, ref) -> float:
    return float(np.max(np.abs(np.asarray(x)[: ref.size] - ref)))


def _summary(errors: list[float]) -> dict:
    a = np.array(errors)
    return {
        **{f"within_{t:.0e}": int(np.sum(a <= t)) for t in TOLS},
        "median": float(np.median(a)),
        "largest": float(a.max()),
        "worst_problem": int(np.argmax(a)),
    }


def sweep(n: int) -> dict:
    """Solves the first ``n`` problems every way; agreement counts, worst problems, times."""
    errors = {"smoothstack": []}
    times = {"smoothstack": []}
    flags, warm_differs, resolve_flags, skipped = {}, {}, [], []
    for name, *_ in CONFIGS:
        errors[f"DAQP {name}"] = []
        flags[name], warm_differs[name] = [], []
        times[f"DAQP {name}, cold"], times[f"DAQP {name}, warm"] = [], []
    errors["DAQP native vs unit-row reference"] = []
    for index in range(n):
        levels, nv, lower, upper = problem(index)
        try:
            ref = lexicographic(levels, nv, lower, upper).x
            ref_unit = lexicographic(normalized(levels, nv), nv, lower, upper).x
        except AssertionError:  # the reference could not certify a level: left out
            skipped.append(index)
            continue

        solver = smoothstack.HierarchicalSolver(nv)
        dicts = [as_dict(lv) for lv in levels]
        x = solver.solve(dicts, damping=0.0, lower=lower, upper=upper)
        errors["smoothstack"].append(_err(x, ref))
        times["smoothstack"].append(
            _median_us(solver.solve, dicts, damping=0.0, lower=lower, upper=upper)
        )

        for name, build, settings, weighted, vs_unit in CONFIGS:
            qp = build(levels, nv, lower, upper)
            xd, flag, model = daqp_cold(qp, settings, weighted)
            flags[name].append(int(flag))
            errors[f"DAQP {name}"].append(_err(xd, ref))
            if vs_unit:
                errors["DAQP native vs unit-row reference"].append(_err(xd, ref_unit))
                resolve_flags.append(int(model.solve()[2]))  # again, without an update
            xw, _ = daqp_warm(model, qp)
            warm_differs[name].append(float(np.max(np.abs(xw - xd))))
            times[f"DAQP {name}, cold"].append(_median_us(daqp_cold, qp, settings, weighted))
            times[f"DAQP {name}, warm"].append(_median_us(daqp_warm, model, qp))

    def counts(v):
        return {str(f): v.count(f) for f in sorted(set(v))}

    return {
        "problems": n - len(skipped),
        "reference_failed": skipped,
        "seed": SEED,
        "versions": {
            "daqp": metadata.version("daqp"),
            "smoothstack": getattr(smoothstack, "__version__", "?"),
            "numpy": np.__version__,
        },
        "daqp_defaults": {k: v for k, v in daqp.Model().settings.items() if k in SHOWN},
        "agreement": {k: _summary(v) for k, v in errors.items()},
        "daqp_exitflags": {k: counts(v) for k, v in flags.items()},
        "daqp_resolve_without_update_exitflags": counts(resolve_flags),
        "daqp_warm_vs_cold": {
            k: {"above_1e-08": int(np.sum(np.array(v) > 1e-8)), "largest": float(max(v))}
            for k, v in warm_differs.items()
        },
        "times_us": {
            k: {"median": float(np.median(v)), "worst": float(np.max(v))} for k, v in times.items()
        },
    }


SHOWN = ("primal_tol", "rho_soft", "eps_prox", "iter_limit")


def report(result: dict) -> None:
    n = result["problems"]
    if result["reference_failed"]:
        print(f"  (left out, the reference could not certify them: {result['reference_failed']})")
    print(
        f"DAQP {result['versions']['daqp']} hierarchical, smoothstack, the cascade of QPs "
        f"({n} seeded undamped problems; DAQP defaults {result['daqp_defaults']})"
    )
    head = f"{'<=1e-6':>7s} {'<=1e-8':>7s} {'median':>9s} {'largest':>9s}"
    print(f"  |x - x_ref|_inf {'':28s} {head}")
    for k, a in result["agreement"].items():
        print(
            f"  {k:44s} {a['within_1e-06']:>7d} {a['within_1e-08']:>7d} "
            f"{a['median']:9.1e} {a['largest']:9.1e}  (worst: problem {a['worst_problem']})"
        )
    print(f"  DAQP exit flags: {result['daqp_exitflags']}")
    print(
        "  DAQP native solve() again without update: exit flags "
        f"{result['daqp_resolve_without_update_exitflags']}"
    )
    print("  DAQP warm re-solve against its cold solve, |x_warm - x_cold|_inf:")
    for k, w in result["daqp_warm_vs_cold"].items():
        print(f"    {k:42s} above 1e-8 on {w['above_1e-08']}, largest {w['largest']:.1e}")
    print(f"  per solve from Python, us {'':18s} {'median':>8s} {'worst':>8s}")
    for k, t in result["times_us"].items():
        print(f"    {k:42s} {t['median']:8.1f} {t['worst']:8.1f}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=200)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    if args.problems < 1:
        parser.error("--problems must be at least 1")
    if daqp is None:
        print("daqp is not installed: pip install daqp", file=sys.stderr)
        return 1
    result = sweep(args.problems)
    report(result)
    write_result(result, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
