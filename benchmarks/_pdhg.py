"""Measuring only (benchmarks/bench_lp_solvers.py --pdhg): a first-order LP solver for the coverage LPs (issue
18), restarted, diagonally preconditioned PDHG
(Chambolle & Pock's primal-dual hybrid gradient, with the averaged-iterate restarts of Applegate et al., "Faster
first-order primal-dual methods for linear programming using restarts and sharpness", 2023), written for
``biasedmin.coverage.lp_axes``, whose decisions need a point near the optimal face, not a vertex nor 1e-9
optimality.

The problem is ``min c x`` over ``G x >= h`` (the first ``ng`` rows of ``K``), ``A x == b`` (the rest), ``x >= 0``.
Steps: ``tau_j = 1 / (omega * sum_i |K_ij|)``, ``sigma_i = omega / sum_j |K_ij|`` (Pock & Chambolle's diagonal
preconditioning with alpha = 1, which converges for any ``omega`` > 0); every ``check`` iterations the KKT error
of the current and the averaged iterate is measured, and the run restarts from the better of them where it is
below ``RESTART_BETA`` of the error at the last restart. It stops where the relative primal residual, dual
residual and duality gap are all below ``tol``, or after ``max_iter`` iterations.

Measured in benchmarks/README.md, "Session 17: a cheaper LP for lp_axes (helper highs17)": a negative result,
3-10x slower than HiGHS's dual simplex at the accuracy the axes need (hundreds to thousands of iterations of
0.2-0.4 us per map cell each), so it stays here, out of the library.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from numba import njit

__all__ = ["pdhg"]

RESTART_BETA = 0.2  # restart where the KKT error fell below this share of its value at the last restart


@njit(cache=True)
def _matvec(indptr, indices, data, v, out):  # pragma: no cover - compiled
    for i in range(indptr.size - 1):
        s = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            s += data[k] * v[indices[k]]
        out[i] = s


@njit(cache=True)
def _errors(c, q, ng, x, y, kx, kty):  # pragma: no cover - compiled
    """(primal residual, dual residual, gap) squared norms and the two objectives of ``(x, y)``."""
    pr = 0.0
    for i in range(q.size):
        r = q[i] - kx[i]
        if i < ng:
            r = max(r, 0.0)
        pr += r * r
    dr, px = 0.0, 0.0
    for j in range(c.size):
        r = min(c[j] - kty[j], 0.0)
        dr += r * r
        px += c[j] * x[j]
    dy = 0.0
    for i in range(q.size):
        dy += q[i] * y[i]
    return pr, dr, px, dy


@njit(cache=True)
def _pdhg(c, q, ng, kp, ki, kd, tp, ti, td, tau, sig, max_iter, check, tol):  # pragma: no cover - compiled
    n, m = c.size, q.size
    x, y = np.zeros(n), np.zeros(m)
    kx, kty = np.zeros(m), np.zeros(n)
    xn, kxn = np.zeros(n), np.zeros(m)
    xs, ys = np.zeros(n), np.zeros(m)
    xa, ya, kxa, ktya = np.zeros(n), np.zeros(m), np.zeros(m), np.zeros(n)
    qn = math.sqrt(np.sum(q * q))
    cn = math.sqrt(np.sum(c * c))
    last = np.inf
    cnt = 0
    it = 0
    while it < max_iter:
        it += 1
        for j in range(n):
            xn[j] = max(0.0, x[j] - tau[j] * (c[j] - kty[j]))
        _matvec(kp, ki, kd, xn, kxn)
        for i in range(m):
            v = y[i] + sig[i] * (q[i] - 2.0 * kxn[i] + kx[i])
            y[i] = max(v, 0.0) if i < ng else v
        for j in range(n):
            x[j] = xn[j]
        for i in range(m):
            kx[i] = kxn[i]
        _matvec(tp, ti, td, y, kty)
        xs += x
        ys += y
        cnt += 1
        if it % check:
            continue
        pr, dr, px, dy = _errors(c, q, ng, x, y, kx, kty)
        k_cur = pr + dr + (px - dy) ** 2
        if math.sqrt(pr) <= tol * (1.0 + qn) and math.sqrt(dr) <= tol * (1.0 + cn) \
                and abs(px - dy) <= tol * (1.0 + abs(px) + abs(dy)):
            break
        for j in range(n):
            xa[j] = xs[j] / cnt
        for i in range(m):
            ya[i] = ys[i] / cnt
        _matvec(kp, ki, kd, xa, kxa)
        _matvec(tp, ti, td, ya, ktya)
        pa, da, pxa, dya = _errors(c, q, ng, xa, ya, kxa, ktya)
        k_avg = pa + da + (pxa - dya) ** 2
        best = min(k_cur, k_avg)
        if best <= RESTART_BETA * last:  # restart, from the average where it is the better point
            if k_avg < k_cur:
                x[:] = xa
                y[:] = ya
                kx[:] = kxa
                kty[:] = ktya
            last = best
            xs[:] = 0.0
            ys[:] = 0.0
            cnt = 0
    return x, y, it


def pdhg(c: np.ndarray, a_ub: sp.spmatrix, b_ub: np.ndarray, a_eq: sp.spmatrix, b_eq: np.ndarray,
         omega: float = 10.0, tol: float = 1e-3, max_iter: int = 4000, check: int = 64) -> tuple[np.ndarray, int]:
    """An approximate optimum of ``min c x`` over ``a_ub x <= b_ub``, ``a_eq x == b_eq``, ``x >= 0``
    (module docstring); the point and the iterations run."""
    k = sp.vstack([-a_ub, a_eq], format="csr")
    q = np.concatenate([-np.asarray(b_ub, np.float64), np.asarray(b_eq, np.float64)])
    kt = k.T.tocsr()
    ab = abs(k)
    tau = 1.0 / (omega * np.maximum(np.asarray(ab.sum(axis=0)).ravel(), 1e-12))
    sig = omega / np.maximum(np.asarray(ab.sum(axis=1)).ravel(), 1e-12)
    x, _, it = _pdhg(np.asarray(c, np.float64), q, int(a_ub.shape[0]), k.indptr, k.indices, k.data.astype(np.float64),
                     kt.indptr, kt.indices, kt.data.astype(np.float64), tau, sig, int(max_iter), int(check),
                     float(tol))
    return x, int(it)
