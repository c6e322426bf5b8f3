"""Seeded random hierarchies with equalities and inequalities at every level, for the tests of
``test_inequalities.py`` and the 2000-problem benchmark
``benchmarks/bench_inequality_reference.py``: rank-deficient levels, conflicting and infeasible
inequality rows, one-sided rows. Nothing here calls smoothstack; ``as_dict`` turns a level into
the dict that ``smoothstack.solve`` takes; ``seeded_problem`` is one problem of a benchmark's
seeded sweep.
"""

from __future__ import annotations

import numpy as np
from qp_reference import Level


def as_dict(level: Level) -> dict:
    """The level as ``smoothstack.solve`` takes it: ``J``/``ref`` and ``C``/``lower``/``upper``."""
    out = {}
    if level.A is not None:
        out["J"], out["ref"] = level.A, level.b
    if level.C is not None:
        out["C"], out["lower"], out["upper"] = level.C, level.lower, level.upper
    return out


def random_level(rng, nv, *, rank_deficient=False, infeasible=False) -> Level:
    """Equality rows (maybe none) and inequality rows (maybe none, maybe conflicting)."""
    m = int(rng.integers(0, 4))
    p = int(rng.integers(1 if infeasible else 0, 5))
    A = b = C = lo = hi = None
    if m:
        if rank_deficient and m > 1:
            A = rng.standard_normal((m, 1)) @ rng.standard_normal((1, nv))
        else:
            A = rng.standard_normal((m, nv))
        b = 2.0 * rng.standard_normal(m)
    if p:
        C = rng.standard_normal((p, nv))
        if rank_deficient and p > 1:
            C[1] = 2.0 * C[0]
        lo = rng.uniform(-1.5, 0.5, p)
        hi = lo + rng.uniform(0.0, 1.0, p)
        one_sided = rng.random(p) < 0.3
        lo[one_sided & (rng.random(p) < 0.5)] = -np.inf
        hi[one_sided & np.isfinite(lo)] = np.inf
        if infeasible:
            # c x >= 1 and c x <= -1: no x satisfies both, the level gets its least violation.
            C = np.vstack([C, C[0], C[0]])
            lo = np.concatenate([lo, [1.0, -np.inf]])
            hi = np.concatenate([hi, [np.inf, -1.0]])
    if m == 0 and p == 0:
        C, lo, hi = rng.standard_normal((1, nv)), np.array([0.2]), np.array([np.inf])
    return Level(A=A, b=b, C=C, lower=lo, upper=hi)


def random_hierarchy(rng, nv, nlev, damping=0.0):
    """``nlev`` random levels; about every third one is infeasible, some are rank-deficient."""
    levels = []
    for k in range(nlev):
        level = random_level(
            rng,
            nv,
            rank_deficient=rng.random() < 0.3,
            infeasible=(k % 3 == 1) and rng.random() < 0.5,
        )
        level.damping = damping
        levels.append(level)
    return levels


def seeded_problem(seed, index, nv_range, levels_range, damping=0.0, boxed=False):
    """Problem ``index`` of a benchmark's sweep, the same on every run: a random hierarchy on
    ``nv`` variables (``nv_range``, ``levels_range`` half-open as numpy's ``integers``), and with
    ``boxed`` a box ``-b <= x <= b``, b uniform in [0.3, 1.5]. (levels, nv, lower, upper)."""
    rng = np.random.default_rng([seed, index])
    nv = int(rng.integers(*nv_range))
    levels = random_hierarchy(rng, nv, int(rng.integers(*levels_range)), damping)
    lower = upper = None
    if boxed:
        box = rng.uniform(0.3, 1.5, nv)
        lower, upper = -box, box
    return levels, nv, lower, upper
