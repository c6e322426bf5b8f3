"""A lexicographic hierarchy with equalities and inequalities at every level, as a cascade of
QPs solved by an independent QP solver (ProxQP, from proxsuite), used only in tests.

The problem (Kanoun, Lamiraux, Wieber, T-RO 2011, with smoothstack's damping): levels
k = 0, 1, ... in priority order, each with equality rows ``A_k x ~ b_k`` and inequality rows
``l_k <= C_k x <= u_k`` (either side may be infinite), and a box ``lower <= x <= upper`` that
every level must respect. Level k minimises its violation

    1/2 ||A_k x - b_k||^2 + 1/2 ||v||^2 + 1/2 delta_k ||x - x_{k-1}||^2
    over (x, v), subject to  l_k <= C_k x - v <= u_k,

and everything the levels above fixed: their equality rows keep the values they reached
(``A_i x = A_i x_i``; undamped, that is keeping their optimal residual, which is unique), their
inequality rows keep their optimal slack (``l_i <= C_i x - v_i* <= u_i``: a row satisfied above
stays satisfied, a row violated above keeps its least violation), and the box. An infeasible
inequality level is not an error: it gets its least violation and the levels below still run.
After the last level, the minimum norm ``1/2 ||x||^2`` under the same constraints (the implicit
last level, eq. 6 of Keith et al.). ``delta_k`` is the level's damping (eq. 7-8): with it the
level's step is the damped least squares in the affine set the levels above leave; x_{k-1} is
the level above's solution, and 0 for the first level (eq. 7's damping, in the box or not; its
start is the point of the box nearest 0).

Nothing here calls smoothstack. The QP solver's answers are polished and certified: with the
rows ProxQP's multipliers hold as equalities, the level is solved again exactly (its KKT system,
in numpy), and the point is accepted only when it is feasible and multipliers of the right signs
exist for it (non-negative least squares, so that degenerate vertices are certified too); a set
that fails is corrected row by row, and a level that cannot be certified fails loudly. The
reference is then accurate to about 1e-10 rather than ProxQP's tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import proxsuite
import scipy.optimize

INF = np.inf
FEAS = 1e-9  # constraint satisfaction after polishing (scaled by the row's size)


@dataclass
class Level:
    """One level: equality rows ``A x ~ b`` and inequality rows ``l <= C x <= u``."""

    A: np.ndarray | None = None
    b: np.ndarray | None = None
    C: np.ndarray | None = None
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None
    damping: float = 0.0

    def rows(self, nv: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        A = np.zeros((0, nv)) if self.A is None else np.asarray(self.A, float)
        b = np.zeros(A.shape[0]) if self.b is None else np.asarray(self.b, float)
        C = np.zeros((0, nv)) if self.C is None else np.asarray(self.C, float)
        lo = np.full(C.shape[0], -INF) if self.lower is None else np.asarray(self.lower, float)
        hi = np.full(C.shape[0], INF) if self.upper is None else np.asarray(self.upper, float)
        return A, b, C, lo, hi


@dataclass
class Solution:
    x: np.ndarray
    iterates: list[np.ndarray] = field(default_factory=list)  # x after each level
    slacks: list[np.ndarray] = field(default_factory=list)  # v* of each level's inequalities


class _Constraints:
    """What the levels above fixed: equalities ``E x = e`` and inequalities ``lo <= G x <= hi``."""

    def __init__(self, nv: int, lower, upper):
        self.nv = nv
        self.E = np.zeros((0, nv))
        self.e = np.zeros(0)
        G, lo, hi = [], [], []
        if lower is not None or upper is not None:
            lower = np.full(nv, -INF) if lower is None else np.asarray(lower, float)
            upper = np.full(nv, INF) if upper is None else np.asarray(upper, float)
            G.append(np.eye(nv))
            lo.append(lower)
            hi.append(upper)
        self.G = np.vstack(G) if G else np.zeros((0, nv))
        self.lo = np.concatenate(lo) if lo else np.zeros(0)
        self.hi = np.concatenate(hi) if hi else np.zeros(0)

    def add_equalities(self, A, values):
        self.E = np.vstack([self.E, A])
        self.e = np.concatenate([self.e, values])

    def add_inequalities(self, C, lo, hi):
        self.G = np.vstack([self.G, C])
        self.lo = np.concatenate([self.lo, lo])
        self.hi = np.concatenate([self.hi, hi])


def _finite(v: np.ndarray) -> np.ndarray:
    # ProxQP takes +-1e20 as "no bound".
    return np.clip(v, -1e20, 1e20)


def _row_basis(E: np.ndarray) -> np.ndarray:
    """An orthonormal basis of E's row space (rank by a relative SVD threshold)."""
    if E.shape[0] == 0:
        return E
    _, sv, Vt = np.linalg.svd(E, full_matrices=False)
    rank = int(np.sum(sv > 1e-11 * max(sv[0], 1e-300)))
    return Vt[:rank]


def _certified(
    grad: np.ndarray, K: np.ndarray, side: np.ndarray, fixed: np.ndarray, tol: float = 1e-9
) -> bool:
    """Whether multipliers of the right signs exist: grad + K^T mu = 0 with mu >= 0 on rows
    held at their upper bound (side 1), mu <= 0 at their lower bound (side -1), either sign on
    equality rows. Non-negative least squares, so that dependent held rows (a degenerate
    vertex, where the minimum-norm multipliers may have the wrong signs) are certified too."""
    B = np.hstack([K.T * side, -K[fixed].T * side[fixed]])
    lam, residual = scipy.optimize.nnls(B, -grad)
    return residual <= tol * (1.0 + np.abs(grad).max(initial=0.0) + np.abs(B).max(initial=0.0))


def _solve_level(H, g, E, G, lo, hi, x0, through):
    """min 1/2 z^T H z + g^T z s.t. E z = E through, lo <= G z <= hi: ProxQP, then polished.

    The equalities are consistent (``through`` satisfies them and the inequalities: the iterate
    of the level above) and often redundant (levels above that share directions), so they are
    eliminated: z = through + N y, N an orthonormal basis of their null space, and ProxQP
    solves for y under the inequalities alone (with the equalities passed to it, ProxQP reports
    degenerate feasible sets, a point or a thin face, as infeasible).
    """
    n = H.shape[0]
    U = _row_basis(E)
    N = np.linalg.svd(np.vstack([U, np.zeros((1, n))]), full_matrices=True)[2][U.shape[0] :].T
    if N.shape[1] == 0:
        return through.copy()
    Hy = N.T @ H @ N
    gy = N.T @ (H @ through + g)
    Gy = G @ N
    gt = G @ through
    loy, hiy = lo - gt, hi - gt

    def prox(**options):
        return proxsuite.proxqp.dense.solve(
            Hy,
            gy,
            None,
            None,
            Gy if G.shape[0] else None,
            _finite(loy) if G.shape[0] else None,
            _finite(hiy) if G.shape[0] else None,
            x=N.T @ (x0 - through),
            eps_rel=0.0,
            max_iter=20000,
            **options,
        )

    solved_status = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
    res = prox(eps_abs=1e-11)
    if res.info.status != solved_status:
        # Degenerate problems (many rows through one point) can defeat the tight tolerance's
        # infeasibility test; the polish below restores the accuracy.
        res = prox(eps_abs=1e-8, primal_infeasibility_solving=True)
    y = np.array(res.x)
    zmul = np.array(res.z) if G.shape[0] else np.zeros(0)
    solved = res.info.status == solved_status

    def feasible(w: np.ndarray) -> bool:
        gw = Gy @ w
        tol = FEAS * (1.0 + np.abs(gw + gt))
        return bool(np.all(gw >= loy - tol) and np.all(gw <= hiy + tol))

    # Polish: the rows ProxQP's multipliers hold become equalities and the KKT system is solved
    # exactly (least squares: Hy may be singular on their null space). The point is accepted
    # only if it is certified: feasible, and every held row's multiplier of the right sign (the
    # KKT conditions of a convex QP, so it is then the optimum). Otherwise the set is corrected
    # (a row the exact point violates joins it; a row whose multiplier has the wrong sign
    # leaves it) and solved again; a set that cannot be certified fails loudly.
    lam_tol = 1e-7 * (1.0 + np.abs(zmul).max(initial=0.0))
    side = np.where(zmul < -lam_tol, -1, np.where(zmul > lam_tol, 1, 0))
    fixed = (lo == hi) & np.isfinite(lo)  # an equality row: held, multiplier of either sign
    side[fixed] = -1
    for _ in range(4 * G.shape[0] + 10):
        act = np.flatnonzero(side)
        K = Gy[act]
        k = np.where(side[act] < 0, loy[act], hiy[act])
        m = K.shape[0]
        kkt = np.block([[Hy, K.T], [K, np.zeros((m, m))]])
        sol = np.linalg.lstsq(kkt, np.concatenate([-gy, k]), rcond=1e-13)[0]
        yp, mu = sol[: Hy.shape[0]], sol[Hy.shape[0] :]
        if not feasible(yp):
            gw = Gy @ yp
            viol = np.maximum(loy - gw, 0.0) + np.maximum(gw - hiy, 0.0)
            viol[act] = 0.0
            i = int(np.argmax(viol))
            side[i] = -1 if gw[i] < loy[i] else 1
            continue
        if m == 0 or _certified(Hy @ yp + gy, K, side[act], fixed[act]):
            return through + N @ yp
        # Not certified: release the held row of most negative (minimum-norm) multiplier.
        signed = mu * side[act]
        signed[fixed[act]] = np.inf
        side[act[int(np.argmin(signed))]] = 0
    # The polish did not settle (dependent rows, a singular Hy): ProxQP's own point, if it is
    # certified with the rows it holds to its tolerance.
    if solved and feasible(y):
        gw = Gy @ y
        near = 1e-7 * (1.0 + np.abs(gw))
        side = np.where(np.abs(gw - loy) <= near, -1, np.where(np.abs(gw - hiy) <= near, 1, 0))
        act = np.flatnonzero(side)
        if _certified(Hy @ y + gy, Gy[act], side[act], fixed[act], tol=1e-6):
            return through + N @ y
    raise AssertionError(f"the QP reference did not solve a level (ProxQP {res.info.status})")


def lexicographic(levels: list[Level], nv: int, lower=None, upper=None) -> Solution:
    """The lexicographic optimum of ``levels`` under the box, then the minimum norm."""
    cons = _Constraints(nv, lower, upper)
    x = np.zeros(nv)
    if cons.G.shape[0]:
        x = np.clip(x, cons.lo, cons.hi)
    out = Solution(x=x)
    anchor = np.zeros(nv)  # the first level's damping is towards 0 (eq. 7), in the box or not
    for level in levels:
        A, b, C, lo, hi = level.rows(nv)
        p = C.shape[0]
        n = nv + p
        delta = level.damping
        # Variables z = (x, v): 1/2 ||A x - b||^2 + 1/2 ||v||^2 + 1/2 delta ||x - x_prev||^2.
        H = np.zeros((n, n))
        H[:nv, :nv] = A.T @ A + delta * np.eye(nv)
        H[nv:, nv:] = np.eye(p)
        g = np.zeros(n)
        g[:nv] = -A.T @ b - delta * anchor
        E = np.hstack([cons.E, np.zeros((cons.E.shape[0], p))])
        G = np.vstack(
            [np.hstack([cons.G, np.zeros((cons.G.shape[0], p))]), np.hstack([C, -np.eye(p)])]
        )
        glo = np.concatenate([cons.lo, lo])
        ghi = np.concatenate([cons.hi, hi])
        z0 = np.concatenate([x, C @ x - np.clip(C @ x, lo, hi)])
        z = _solve_level(H, g, E, G, glo, ghi, z0, z0)
        x, v = z[:nv], z[nv:]
        cons.add_equalities(A, A @ x)
        cons.add_inequalities(C, lo + v, hi + v)
        out.iterates.append(x.copy())
        out.slacks.append(v.copy())
        anchor = x
    # The minimum norm under everything above.
    H = np.eye(nv)
    x = _solve_level(H, np.zeros(nv), cons.E, cons.G, cons.lo, cons.hi, x, x)
    out.x = x
    return out
