"""Independent numpy reference of the solvers of Keith et al. (IROS 2011), Sections II-V.

Written from the paper's equations, on purpose the textbook way (explicit pseudo-inverses
and projectors, SVD everywhere); it never imports smoothstack.

* :func:`hierarchy` -- eq. 5 (undamped cascade), eq. 8 (damped cascade with the exact
  projector ``P_{i-1}`` of the stacked higher Jacobians), optionally with a weighted
  minimum norm ``min q'W q'`` (change of variable ``q' = L^{-T} v`` with ``W = L L^T``).
  With ``fade=K``, damped, the *fading null space* (``null_space_fade``,
  docs/architecture.md): a damped level's weak directions (``sigma^2 < K delta``) are handed
  to the levels below with the weight ``(1 - sigma^2 / (K delta))^2``.
* :func:`weighted_eq12` -- the weighted single problem of eq. 12.
* :func:`activation_eq15` -- eq. 15 (``(HJ)^+ H e``) and its damped version eq. 16.
* :func:`blend_swap`, :func:`activation_bottom` -- eq. 18 (extended to n tasks) and eq. 19.
* :func:`random_problem` -- seeded random problems of several kinds.

Conventions (docs/architecture.md): damping ``delta`` is the weight of ``||q'||^2`` in
eq. 7, so the damped inverse is ``M^T (M M^T + delta I)^{-1}``.  Rank decisions count the
singular values of ``J_i P_{i-1}`` that are above ``tol * ||J_i||_2`` (the *unprojected*
Jacobian gives the scale), so a level whose directions were all consumed above is rank 0.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

TOL = 1e-10

Level = tuple[np.ndarray, np.ndarray]


# ----------------------------------------------------------------------------- linear algebra


def spectral_norm(M: np.ndarray) -> float:
    """Largest singular value (0 for an empty matrix)."""
    if M.size == 0:
        return 0.0
    return float(np.linalg.svd(M, compute_uv=False)[0])


def pinv(M: np.ndarray, scale: float | None = None, tol: float = TOL, damping: float = 0.0):
    """Thresholded (optionally damped) pseudo-inverse of ``M``.

    Singular values ``sigma <= tol * scale`` count as zero (``scale`` defaults to
    ``||M||_2``).  The kept ones are inverted as ``1/sigma`` (undamped) or
    ``sigma / (sigma^2 + damping)`` (damped inverse ``M^T (M M^T + damping I)^{-1}``).

    Returns:
        (M^+ of shape (n, m), rank)
    """
    m, n = M.shape
    if m == 0 or n == 0:
        return np.zeros((n, m)), 0
    U, s, Vt = np.linalg.svd(M, full_matrices=False)
    if scale is None:
        scale = s[0] if s.size else 0.0
    keep = s > tol * scale
    if not np.any(keep):
        return np.zeros((n, m)), 0
    s_k = s[keep]
    inv = s_k / (s_k**2 + damping) if damping > 0.0 else 1.0 / s_k
    return (Vt[keep].T * inv) @ U[:, keep].T, int(np.count_nonzero(keep))


def row_space_basis(M: np.ndarray, tol: float = TOL) -> np.ndarray:
    """Orthonormal basis (columns) of the row space of ``M`` (threshold relative to ||M||)."""
    n = M.shape[1]
    if M.shape[0] == 0:
        return np.zeros((n, 0))
    _, s, Vt = np.linalg.svd(M, full_matrices=True)
    if s.size == 0 or s[0] == 0.0:
        return np.zeros((n, 0))
    r = int(np.count_nonzero(s > tol * s[0]))
    return Vt[:r].T


def null_space_basis(M: np.ndarray, tol: float = TOL) -> np.ndarray:
    """Orthonormal basis (columns) of the null space of ``M``."""
    n = M.shape[1]
    if M.shape[0] == 0:
        return np.eye(n)
    _, s, Vt = np.linalg.svd(M, full_matrices=True)
    r = int(np.count_nonzero(s > tol * s[0])) if s.size and s[0] > 0 else 0
    return Vt[r:].T


def projector(Js: Sequence[np.ndarray], n: int, tol: float = TOL) -> np.ndarray:
    """``P = I - Jbar^+ Jbar`` for the stacked ``Jbar = [J_1; ...; J_i]`` (eq. 5)."""
    if len(Js) == 0:
        return np.eye(n)
    Jbar = np.vstack(Js)
    Jp, _ = pinv(Jbar, tol=tol)
    return np.eye(n) - Jp @ Jbar


def chol_factor(W: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor ``L`` of the SPD matrix ``W = L L^T``."""
    return np.linalg.cholesky(0.5 * (W + W.T))


# ----------------------------------------------------------------------------- hierarchy


@dataclass
class RefDiag:
    """Per-level diagnostics of the reference cascade."""

    rank: int
    residual: float
    nullspace_dim: int


def _dampings(damping, nlev: int) -> list[float]:
    if np.ndim(damping) == 0:
        return [float(damping)] * nlev
    d = [float(x) for x in damping]
    if len(d) != nlev:
        raise ValueError("one damping per level")
    return d


def fade_weight(s: np.ndarray, damping: float, fade: float) -> np.ndarray:
    """Weight of a damped level's direction of singular value ``s`` in the null space it
    hands down: ``(1 - s^2 / (K delta))^2`` below ``K delta``, 0 above (C1 in ``s``)."""
    if damping <= 0.0 or fade <= 0.0:
        return np.zeros_like(s)
    return np.clip(1.0 - s**2 / (fade * damping), 0.0, None) ** 2


def faded_cascade(Js, refs, n, deltas, gains, tol, fade):
    """The damped cascade on a *fading* null-space basis ``Z`` (not orthonormal): level i
    solves ``min ||J_i (v + Z u) - e_i||^2 + delta_i ||u||^2`` (SVD of ``J_i Z``), then
    ``Z <- Z [w_k v_k (weak), v_k (null)]``; at the end the minimum-norm level,
    ``v <- v - Z Z^T v``. With no weak direction, ``Z`` stays orthonormal, v is orthogonal to
    it, and this is eq. 8."""
    v = np.zeros(n)
    Z = np.eye(n)
    ranks, nulls = [], []
    for i, (J, e) in enumerate(zip(Js, refs, strict=True)):
        scale = spectral_norm(J)
        r = Z.shape[1]
        rank = 0
        if r > 0 and J.shape[0] > 0 and scale > 0.0:
            U, s, Vt = np.linalg.svd(J @ Z, full_matrices=True)
            keep = s > tol * scale
            rank = int(np.count_nonzero(keep))
            d = deltas[i]
            inv = s[keep] / (s[keep] ** 2 + d) if d > 0.0 else 1.0 / s[keep]
            v = v + gains[i] * (Z @ (Vt[:rank].T @ (inv * (U[:, :rank].T @ (e - J @ v)))))
            w = np.ones(r)
            w[:rank] = fade_weight(s[:rank], d, fade)
            Z = (Z @ Vt.T)[:, w > 0.0] * w[w > 0.0]
        ranks.append(rank)
        nulls.append(Z.shape[1])
    # On a faded basis the levels' steps need not be orthogonal to the null space left: the
    # minimum-norm level (eq. 6) is explicit, the minimum of 1/2 ||u||^2 + v^T Z u.
    v = v - Z @ (Z.T @ v)
    return v, ranks, nulls


def hierarchy_diag(
    levels: Sequence[Level],
    n: int,
    damping=0.0,
    weight: np.ndarray | None = None,
    tol: float = TOL,
    gains: Sequence[float] | None = None,
    fade: float | None = None,
) -> tuple[np.ndarray, list[RefDiag]]:
    """Cascade of eq. 5 / eq. 8, returning ``q'`` and per-level diagnostics.

    ``gains[i]`` multiplies the increment of level ``i`` (eq. 19 uses ``alpha`` on the
    last level; 1 everywhere else).  ``weight`` imposes the weighted minimum norm: the
    cascade runs in ``v = L^T q'`` on ``J_i L^{-T}`` and maps back. ``fade``: the K of
    the fading null space (damped levels only); ``None`` (or 0) for the exact projector of eq. 8.
    """
    nlev = len(levels)
    deltas = _dampings(damping, nlev)
    gains = [1.0] * nlev if gains is None else [float(g) for g in gains]
    if weight is not None:
        L = chol_factor(np.asarray(weight, float))
        LinvT = np.linalg.inv(L).T  # q' = L^{-T} v
    else:
        LinvT = np.eye(n)
    Js = [np.asarray(J, float).reshape(-1, n) @ LinvT for J, _ in levels]
    refs = [np.asarray(r, float).reshape(-1) for _, r in levels]

    if fade and any(d > 0.0 for d in deltas):
        v, ranks, nulls = faded_cascade(Js, refs, n, deltas, gains, tol, fade)
    else:
        v, ranks, nulls = _projector_cascade(Js, refs, n, deltas, gains, tol)
    q = LinvT @ v
    diags = [
        RefDiag(
            rank=ranks[i],
            residual=float(np.linalg.norm(np.asarray(levels[i][0], float) @ q - refs[i])),
            nullspace_dim=nulls[i],
        )
        for i in range(nlev)
    ]
    return q, diags


def _projector_cascade(Js, refs, n, deltas, gains, tol):
    """Eq. 5 / eq. 8 with the exact projector of the stacked higher Jacobians."""
    nlev = len(Js)
    v = np.zeros(n)
    P = np.eye(n)
    ranks, nulls = [], []
    for i in range(nlev):
        J, e = Js[i], refs[i]
        scale = spectral_norm(J)
        JP = J @ P
        Minv, rank = pinv(JP, scale=scale, tol=tol, damping=deltas[i])
        v = v + gains[i] * (Minv @ (e - J @ v))
        P = projector(Js[: i + 1], n, tol=tol)
        ranks.append(rank)
        nulls.append(int(round(np.trace(P))))
    return v, ranks, nulls


def hierarchy(levels, n, damping=0.0, weight=None, tol=TOL, gains=None, fade=None):
    """Solution of the strict (eq. 5) or damped (eq. 8) hierarchy; with ``fade=K``, damped
    levels hand down their weak directions (the fading null space)."""
    return hierarchy_diag(
        levels, n, damping=damping, weight=weight, tol=tol, gains=gains, fade=fade
    )[0]


def hierarchy_nullspace(levels: Sequence[Level], n: int, tol: float = TOL) -> np.ndarray:
    """Second, independent undamped algorithm: successive least squares on null-space bases.

    Level i solves ``min ||J_i (q_{i-1} + Z z) - e_i||`` with ``Z`` an orthonormal basis of
    ``S_i``, takes the minimum-norm ``z`` and shrinks ``Z``.  Used to check the cascade.
    """
    q = np.zeros(n)
    Z = np.eye(n)
    for J, e in levels:
        J = np.asarray(J, float)
        if Z.shape[1] == 0:
            break
        A = J @ Z
        scale = spectral_norm(J)
        Ap, _ = pinv(A, scale=scale, tol=tol)
        z = Ap @ (np.asarray(e, float) - J @ q)
        q = q + Z @ z
        U, s, Vt = np.linalg.svd(A, full_matrices=True)
        r = int(np.count_nonzero(s > tol * scale)) if scale > 0 else 0
        Z = Z @ Vt[r:].T
    return q


# ----------------------------------------------------------------------------- baselines


def weighted_eq12(levels: Sequence[Level], eps: float, n: int) -> np.ndarray:
    """Eq. 12: ``min sum_i eps^i ||J_i q' - e_i||^2 + eps^N ||q'||^2`` (i from 0).

    Solved as one stacked least-squares problem with rows scaled by ``sqrt(eps^i)``.
    """
    N = len(levels)
    rows, rhs = [], []
    for i, (J, e) in enumerate(levels):
        w = np.sqrt(eps**i)
        rows.append(w * np.asarray(J, float))
        rhs.append(w * np.asarray(e, float))
    w = np.sqrt(eps**N)
    rows.append(w * np.eye(n))
    rhs.append(np.zeros(n))
    A = np.vstack(rows)
    b = np.concatenate(rhs)
    return np.linalg.lstsq(A, b, rcond=None)[0]


def activation_eq15(
    levels: Sequence[Level], activation: Sequence[float], n: int, damping: float = 0.0
) -> np.ndarray:
    """Eq. 15 ``(HJ)^+ (H e)`` and, with damping, eq. 16 ``(HJ)^T (HJ (HJ)^T + d I)^-1 H e``."""
    H_rows = []
    for (J, _), a in zip(levels, activation, strict=True):
        H_rows.append(np.full(np.asarray(J).shape[0], float(a)))
    h = np.concatenate(H_rows)
    J = np.vstack([np.asarray(J, float) for J, _ in levels])
    e = np.concatenate([np.asarray(e, float) for _, e in levels])
    HJ = h[:, None] * J
    He = h * e
    if damping > 0.0:
        return HJ.T @ np.linalg.solve(HJ @ HJ.T + damping * np.eye(HJ.shape[0]), He)
    Mp, _ = pinv(HJ, tol=TOL)
    return Mp @ He


def blend_swap(levels: Sequence[Level], i: int, alpha: float, n: int, damping=0.0):
    """Eq. 18 extended to n tasks: ``(1-a) q[order A] + a q[order B]``, B = A with i, i+1 swapped.

    The cascade is affine in the incoming ``q'`` below the swapped pair, so blending
    at level i+1 then continuing with eq. 5 equals blending the two full solutions.
    """
    A = list(levels)
    B = list(levels)
    B[i], B[i + 1] = B[i + 1], B[i]
    dA = _dampings(damping, len(A))
    dB = list(dA)
    dB[i], dB[i + 1] = dB[i + 1], dB[i]
    qa = hierarchy(A, n, damping=dA)
    qb = hierarchy(B, n, damping=dB)
    return (1.0 - alpha) * qa + alpha * qb


def activation_bottom(levels: Sequence[Level], alpha: float, n: int, damping=0.0):
    """Eq. 19: the last level's contribution weighted by ``alpha``."""
    gains = [1.0] * (len(levels) - 1) + [alpha]
    return hierarchy(levels, n, damping=damping, gains=gains)


# ----------------------------------------------------------------------------- problems

KINDS = ("full_rank", "rank_deficient", "conflicting", "tall", "shadowed", "mixed")


def projected_singular_values(levels: Sequence[Level], n: int) -> list[np.ndarray]:
    """Singular values of each ``J_i P_{i-1}``, divided by ``||J_i||_2``."""
    out = []
    Js = []
    for J, _ in levels:
        J = np.asarray(J, float)
        P = projector(Js, n)
        s = np.linalg.svd(J @ P, compute_uv=False)
        sc = spectral_norm(J)
        out.append(s / sc if sc > 0 else s)
        Js.append(J)
    return out


def well_separated(levels: Sequence[Level], n: int, gap: float = 1e-3) -> bool:
    """True when no projected singular value lies in the grey zone [1e-12, gap].

    Also checks the stacked Jacobians so that the projectors have a clear rank.
    """
    for s in projected_singular_values(levels, n):
        if np.any((s > 1e-12) & (s < gap)):
            return False
    Js = []
    for J, _ in levels:
        Js.append(np.asarray(J, float))
        s = np.linalg.svd(np.vstack(Js), compute_uv=False)
        s = s / s[0] if s[0] > 0 else s
        if np.any((s > 1e-12) & (s < gap)):
            return False
    return True


def _low_rank(rng, m, n, r):
    return rng.standard_normal((m, r)) @ rng.standard_normal((r, n))


def _draw(rng: np.random.Generator, kind: str):
    n = int(rng.integers(5, 10))
    if kind == "mixed":
        kind = str(rng.choice(KINDS[:-1]))
    levels: list[Level] = []
    if kind == "full_rank":
        # compatible: total rows <= n, each level full row rank
        nlev = int(rng.integers(2, 5))
        budget = n
        for _ in range(nlev):
            m = int(rng.integers(1, max(2, min(3, budget) + 1)))
            m = min(m, budget)
            if m == 0:
                break
            budget -= m
            levels.append((rng.standard_normal((m, n)), rng.standard_normal(m)))
    elif kind == "rank_deficient":
        nlev = int(rng.integers(2, 5))
        for _ in range(nlev):
            m = int(rng.integers(2, 5))
            r = int(rng.integers(1, m))
            levels.append((_low_rank(rng, m, n, r), rng.standard_normal(m)))
    elif kind == "conflicting":
        nlev = int(rng.integers(2, 5))
        total = n + int(rng.integers(2, 5))
        sizes = np.diff(np.sort(np.r_[0, rng.choice(np.arange(1, total), nlev - 1, False), total]))
        for m in sizes:
            levels.append((rng.standard_normal((int(m), n)), rng.standard_normal(int(m))))
    elif kind == "tall":
        nlev = int(rng.integers(1, 4))
        for k in range(nlev):
            m = n + int(rng.integers(1, 4)) if k == nlev - 1 else int(rng.integers(1, 4))
            levels.append((rng.standard_normal((m, n)), rng.standard_normal(m)))
    elif kind == "shadowed":
        m1, m2 = int(rng.integers(1, 3)), int(rng.integers(1, 3))
        J1, J2 = rng.standard_normal((m1, n)), rng.standard_normal((m2, n))
        m3 = int(rng.integers(1, 4))
        J3 = rng.standard_normal((m3, m1 + m2)) @ np.vstack([J1, J2])
        levels = [
            (J1, rng.standard_normal(m1)),
            (J2, rng.standard_normal(m2)),
            (J3, rng.standard_normal(m3)),  # conflicting reference, no freedom left
        ]
        m4 = int(rng.integers(1, 3))
        levels.append((rng.standard_normal((m4, n)), rng.standard_normal(m4)))
    else:
        raise ValueError(kind)
    return levels, n


def random_problem(rng: np.random.Generator, kind: str) -> tuple[list[Level], int]:
    """A seeded random problem of the given kind, with well-separated singular values."""
    for _ in range(200):
        levels, n = _draw(rng, kind)
        if levels and well_separated(levels, n):
            return levels, n
    raise RuntimeError("could not draw a well-separated problem")


def random_spd(rng: np.random.Generator, n: int, cond: float = 50.0) -> np.ndarray:
    """A random SPD matrix with condition number ``cond``."""
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    d = np.geomspace(1.0, cond, n)
    return (Q * d) @ Q.T


# ----------------------------------------------------------------------------- paper example


def section3_example() -> tuple[Level, Level]:
    """Section III: e1 = {x = 1, y = 1}, e2 = {x = 2, z = 2} on 3 DOF."""
    eye = np.eye(3)
    e1 = (eye[[0, 1]], np.array([1.0, 1.0]))
    e2 = (eye[[0, 2]], np.array([2.0, 2.0]))
    return e1, e2


def two_link_fk(q: np.ndarray, l1: float = 1.0, l2: float = 1.0) -> np.ndarray:
    """End point of a planar 2-link arm."""
    return np.array(
        [l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1]), l1 * np.sin(q[0]) + l2 * np.sin(q[0] + q[1])]
    )


def two_link_jacobian(q: np.ndarray, l1: float = 1.0, l2: float = 1.0) -> np.ndarray:
    """Jacobian of :func:`two_link_fk`."""
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])


def assert_close(q, q_ref, tol=1e-9, what=""):
    """Asserts ``|q - q_ref| <= tol * max(1, |q_ref|)``, with equal shapes (a test helper)."""
    q = np.asarray(q, float)
    q_ref = np.asarray(q_ref, float)
    assert q.shape == q_ref.shape, f"{what}: shape {q.shape} != {q_ref.shape}"
    err = np.linalg.norm(q - q_ref)
    scale = max(1.0, np.linalg.norm(q_ref))
    assert err <= tol * scale, f"{what}: |q - q_ref| = {err:.3e} > {tol:.0e} * {scale:.3g}"
