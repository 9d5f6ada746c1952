"""Tiled Dormand-Prince 5(4) for grids: vectorised passes over a padded state, converged tiles skipped.

Two things make :func:`tiled_dp45` faster than a pass over a list of follower indices:

* The state lives in a copy padded by one ring of ``inf``, so every neighbour load is in bounds and the
  min over the eight moves is branch-free (illegal moves are masked by a select on the move bits).
  Rows of a tile are contiguous, so LLVM vectorises the inner loop.
* The grid is cut into tiles of ``TR`` x ``TC`` cells. After an accepted step a tile whose followers all
  move slower than ``quiet`` tolerances per unit of s = t / eps is *settled* (a converging state's remaining
  change is about its rate: the decay time is 1); a tile is integrated in the next step
  only when it or one of its eight neighbour tiles was still moving. Behind the BMC wave whole regions sit
  at their equilibrium (``T(x) = x`` up to rounding), and the wave moves about one hop per unit of time, so
  a one-tile halo is wide enough. Settled tiles are re-checked every ``recheck`` steps (their residual
  ``|T(x) - x|`` against the tolerance), so a disturbance that grows slowly inside a tile wakes it.

The error norm is the max norm or the RMS norm over *all* followers (settled ones contribute zero error),
so the step-size controller behaves like the untiled one. :func:`tiled_fixed` runs RK4 and forward Euler on
the same passes (no skipping: fixed steps are asked for exactly).

The min term is written out here in three specialised forms (:func:`_tmin`, :func:`_tmin_rule`,
:func:`_targmin`) rather than taken from :func:`._common.tmin`: on the padded state every load is in bounds
and an illegal move is a select, which is what lets LLVM vectorise the passes.

The drivers call each parallel kernel from a single place: every call site of a ``parallel=True`` function
inside a compiled function is compiled on its own (with one call site per stage, the first grid simulation
took 100 s to compile instead of 41).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..._compile import njit
from ._common import _A, _E, EULER, RK4, RK4_NODES, step_factor

INF = np.inf
TR = 8  # tile rows
TC = 32  # tile columns (contiguous: the vectorised direction)


# nnan/nsz only: no reassociation, so results do not depend on vectorisation; no NaN ever reaches a min (an
# obstacle's inf - inf is masked by a select afterwards)
_FM = {"nnan", "nsz"}
_FM_SUM = {"nnan", "nsz", "reassoc"}  # the error norm only: a vectorised sum, not the states


@njit(cache=True, nogil=True, inline="always", fastmath=_FM)
def _tmin(x, j, b, w, wp, wm, one, c1, c2):
    # every neighbour index is valid (padding); an illegal move is masked by a select, not branched around
    m = x[j - w] + c1 if (b & 1) != 0 else INF
    v = x[j + one] + c1
    m = min(m, v if (b & 2) != 0 else INF)
    v = x[j + w] + c1
    m = min(m, v if (b & 4) != 0 else INF)
    v = x[j - one] + c1
    m = min(m, v if (b & 8) != 0 else INF)
    v = x[j - wm] + c2
    m = min(m, v if (b & 16) != 0 else INF)
    v = x[j + wp] + c2
    m = min(m, v if (b & 32) != 0 else INF)
    v = x[j + wm] + c2
    m = min(m, v if (b & 64) != 0 else INF)
    v = x[j - wp] + c2
    return min(m, v if (b & 128) != 0 else INF)


BIG = 1e300


def move_rule(free: np.ndarray, moves: np.ndarray, act: np.ndarray, connectivity: int, corner_cutting: bool) -> int:
    """1 / 2 / 3 when the followers' move bits are what the padded state implies by itself (8-connected
    without / with corner cutting, 4-connected), else 0 (mask by the bits).

    Obstacles and cells that cannot reach a destination hold ``inf`` in every state and stage buffer, so an
    orthogonal move needs no mask, and a diagonal one without corner cutting is
    ``max(x_diag, max(x_a, x_b) - BIG)`` (``inf`` when either side cell is an obstacle). The min is exact and
    ``fl(a + c)`` is monotone in ``a``, so :func:`_tmin_rule` gives bit for bit what :func:`_tmin` gives."""
    from ...grid import _legal_moves

    implied = _legal_moves(free, connectivity, corner_cutting).ravel()[act]
    if not np.array_equal(implied, np.asarray(moves).ravel()[act]):
        return 0
    if connectivity == 4:
        return 3
    return 2 if corner_cutting else 1


@njit(cache=True, nogil=True, inline="always", fastmath=_FM)
def _tmin_rule(x, j, w, wp, wm, one, c1, c2, rule):
    """:func:`_tmin` without the move bits (see :func:`move_rule`); ``rule`` 1, 2 or 3."""
    n_ = x[j - w]
    s_ = x[j + w]
    e_ = x[j + one]
    w_ = x[j - one]
    o = min(min(n_, s_), min(e_, w_)) + c1
    if rule == 3:
        return o
    if rule == 2:
        return min(o, min(min(x[j - wm], x[j + wp]), min(x[j + wm], x[j - wp])) + c2)
    ne = max(x[j - wm], max(n_, e_) - BIG)
    se = max(x[j + wp], max(s_, e_) - BIG)
    sw = max(x[j + wm], max(s_, w_) - BIG)
    nw = max(x[j - wp], max(n_, w_) - BIG)
    return min(o, min(min(ne, se), min(sw, nw)) + c2)


@njit(cache=True, nogil=True, inline="always", fastmath=_FM)
def _targmin(x, j, b, w, wp, wm, one, c1, c2):
    """(min, direction of the min) over the legal moves: _tmin with the argmin tracked (first of ties)."""
    m = x[j - w] + c1 if (b & 1) != 0 else INF
    d = np.uint8(0)
    v = x[j + one] + c1 if (b & 2) != 0 else INF
    d = np.uint8(1) if v < m else d
    m = min(m, v)
    v = x[j + w] + c1 if (b & 4) != 0 else INF
    d = np.uint8(2) if v < m else d
    m = min(m, v)
    v = x[j - one] + c1 if (b & 8) != 0 else INF
    d = np.uint8(3) if v < m else d
    m = min(m, v)
    v = x[j - wm] + c2 if (b & 16) != 0 else INF
    d = np.uint8(4) if v < m else d
    m = min(m, v)
    v = x[j + wp] + c2 if (b & 32) != 0 else INF
    d = np.uint8(5) if v < m else d
    m = min(m, v)
    v = x[j + wm] + c2 if (b & 64) != 0 else INF
    d = np.uint8(6) if v < m else d
    m = min(m, v)
    v = x[j - wp] + c2 if (b & 128) != 0 else INF
    d = np.uint8(7) if v < m else d
    return min(m, v), d


@njit(cache=True, nogil=True, inline="always")
def _geometry(cols):
    """Tile columns, padded row width, and the unsigned offsets (row, 1, row + 1, row - 1) of the moves."""
    wp_ = cols + 2
    w = np.uint64(wp_)
    one = np.uint64(1)
    return (cols + TC - 1) // TC, wp_, w, one, w + one, w - one


@njit(cache=True, nogil=True, inline="always")
def _span(t, ntc, rows, cols):
    tr = t // ntc
    tc = t - tr * ntc
    r0 = 1 + tr * TR
    c0 = 1 + tc * TC
    return r0, min(r0 + TR, rows + 1), c0, min(c0 + TC, cols + 1)


@njit(cache=True, parallel=True, fastmath=_FM)
def _stage(src, dst, x, k0, k, s, arow, h, tl, nt, fresh, mv, rows, cols, c1, c2, rule):
    """k_s = T(src) - src on the tiles ``tl[:nt]``; dst = x + h * sum_{r<=s} arow[r] k_r.

    ``k0`` holds k_0, ``k[1:6]`` the others. Stage 0 recomputes k_0 only on tiles marked ``fresh`` (elsewhere
    it is the FSAL slope of the last step).
    Each row segment is done in separate simple loops (slope, then one loop per term) so each vectorises.
    """
    ntc, wp_, w, one, wp, wm = _geometry(cols)
    ks = k0 if s == 0 else k[s]
    for q in nb.prange(nt):
        t = tl[q]
        r0, r1, c0, c1_ = _span(t, ntc, rows, cols)
        recompute = s > 0 or fresh[t] != 0
        for r in range(r0, r1):
            lo = np.uint64(r * wp_ + c0)
            hi = np.uint64(r * wp_ + c1_)
            if recompute:
                _slopes(src, ks, mv, lo, hi, w, wp, wm, one, c1, c2, rule)
            _combine(dst, x, k0, k, s, arow, h, lo, hi)


@njit(cache=True, nogil=True, fastmath=_FM)
def _tile_slopes(src, ks, mv, r0, r1, c0, c1_, wp_, w, wp, wm, one, c1, c2, rule, amin, with_argmin):
    # the slopes of one tile for _last, compiled apart from it: inside _last (which reassociates its error
    # sums) LLVM rewrote (min + c) - x and the FSAL slopes differed from the stage slopes in the last bit
    for r in range(r0, r1):
        lo = np.uint64(r * wp_ + c0)
        hi = np.uint64(r * wp_ + c1_)
        if with_argmin:
            _slopes_argmin(src, ks, amin, mv, lo, hi, w, wp, wm, one, c1, c2)
        else:
            _slopes(src, ks, mv, lo, hi, w, wp, wm, one, c1, c2, rule)


@njit(cache=True, nogil=True, inline="always", fastmath=_FM)
def _slopes(src, ks, mv, lo, hi, w, wp, wm, one, c1, c2, rule):
    # ks = T(src) - src on [lo, hi) (0 off the followers); one loop per rule, so each vectorises
    if rule == 1:
        for j in range(lo, hi):
            g = _tmin_rule(src, j, w, wp, wm, one, c1, c2, 1)
            ks[j] = g - src[j] if mv[j] != 0 else 0.0
    elif rule == 2:
        for j in range(lo, hi):
            g = _tmin_rule(src, j, w, wp, wm, one, c1, c2, 2)
            ks[j] = g - src[j] if mv[j] != 0 else 0.0
    elif rule == 3:
        for j in range(lo, hi):
            g = _tmin_rule(src, j, w, wp, wm, one, c1, c2, 3)
            ks[j] = g - src[j] if mv[j] != 0 else 0.0
    else:
        for j in range(lo, hi):
            b = mv[j]
            g = _tmin(src, j, b, w, wp, wm, one, c1, c2)
            ks[j] = g - src[j] if b != 0 else 0.0


@njit(cache=True, nogil=True, inline="always", fastmath=_FM)
def _slopes_argmin(src, ks, amin, mv, lo, hi, w, wp, wm, one, c1, c2):
    # _slopes with the direction of each min kept (the switch correction); bit-identical slopes
    for j in range(lo, hi):
        b = mv[j]
        g, dm = _targmin(src, j, b, w, wp, wm, one, c1, c2)
        ks[j] = g - src[j] if b != 0 else 0.0
        amin[j] = dm


@njit(cache=True, nogil=True, fastmath=_FM)
def _mark_switches(x, k0, amin, mv, ecell, lo, hi, offu, cst):
    # the new state's argmin was not an argmin of the old one: k0 is the old min - x computed by the same
    # operations, so an unchanged argmin gives exactly k0. Flagged as 2 + e.
    for j in range(lo, hi):
        dm = amin[j]
        v = x[j + offu[dm]] + cst[dm] - x[j]
        ecell[j] = ecell[j] + 2.0 if (v > k0[j] and mv[j] != 0) else ecell[j]


@njit(cache=True, nogil=True, inline="always", fastmath=_FM)
def _combine(dst, x, k0, k, s, a, h, lo, hi):
    # dst = x + h * sum_{p<=s} a[p] k_p, one fused loop per stage count (each vectorises; no wasted loads)
    k1 = k[1]
    k2 = k[2]
    k3 = k[3]
    k4 = k[4]
    k5 = k[5]
    if s == 0:
        for j in range(lo, hi):
            dst[j] = x[j] + h * (a[0] * k0[j])
    elif s == 1:
        for j in range(lo, hi):
            dst[j] = x[j] + h * (a[0] * k0[j] + a[1] * k1[j])
    elif s == 2:
        for j in range(lo, hi):
            dst[j] = x[j] + h * (a[0] * k0[j] + a[1] * k1[j] + a[2] * k2[j])
    elif s == 3:
        for j in range(lo, hi):
            dst[j] = x[j] + h * (a[0] * k0[j] + a[1] * k1[j] + a[2] * k2[j] + a[3] * k3[j])
    elif s == 4:
        for j in range(lo, hi):
            dst[j] = x[j] + h * (a[0] * k0[j] + a[1] * k1[j] + a[2] * k2[j] + a[3] * k3[j] + a[4] * k4[j])
    else:
        for j in range(lo, hi):
            dst[j] = x[j] + h * (a[0] * k0[j] + a[1] * k1[j] + a[2] * k2[j] + a[3] * k3[j] + a[4] * k4[j]
                                 + a[5] * k5[j])


@njit(cache=True, parallel=True, fastmath=_FM_SUM)
def _last(y, x, k0, k, k6, h, rtol, atol, rms, tl, nt, mv, rows, cols, c1, c2, terr, tchg, ecell, tnf, tcnt,
          kinks, amin, rule):
    """Stage 7 (the FSAL slope k6 at the 5th-order solution ``y``), each tile's error (sum of squares or
    max) and each tile's largest scaled change |y - x| / tolerance (used if the step is accepted).

    For the switch correction also: ``ecell`` = each cell's scaled error |e|, per tile the error of the
    cells within their own tolerance (|e| <= 1) in ``tnf`` and the number of the others in ``tcnt``."""
    ntc, wp_, w, one, wp, wm = _geometry(cols)
    k2 = k[2]
    k3 = k[3]
    k4 = k[4]
    k5 = k[5]
    e0 = _E[0]
    e2 = _E[2]
    e3 = _E[3]
    e4 = _E[4]
    e5 = _E[5]
    e6 = _E[6]  # _E[1] is 0
    offu = np.array([np.uint64(0) - w, one, w, np.uint64(0) - one, np.uint64(0) - wm, wp, wm, np.uint64(0) - wp])
    cst = np.array([c1, c1, c1, c1, c2, c2, c2, c2])
    for q in nb.prange(nt):
        t = tl[q]
        r0, r1, c0, c1_ = _span(t, ntc, rows, cols)
        _tile_slopes(y, k6, mv, r0, r1, c0, c1_, wp_, w, wp, wm, one, c1, c2, rule, amin, kinks)
        acc = 0.0
        accn = 0.0
        cnt = 0
        big = 0.0
        for r in range(r0, r1):
            lo = np.uint64(r * wp_ + c0)
            hi = np.uint64(r * wp_ + c1_)
            if not kinks:
                if rms:
                    for j in range(lo, hi):
                        d = e0 * k0[j] + e2 * k2[j] + e3 * k3[j] + e4 * k4[j] + e5 * k5[j] + e6 * k6[j]
                        e = h * d / (atol + rtol * max(abs(x[j]), abs(y[j])))
                        acc += e * e if mv[j] != 0 else 0.0
                else:
                    for j in range(lo, hi):
                        d = e0 * k0[j] + e2 * k2[j] + e3 * k3[j] + e4 * k4[j] + e5 * k5[j] + e6 * k6[j]
                        e = abs(h * d) / (atol + rtol * max(abs(x[j]), abs(y[j])))
                        acc = max(acc, e if mv[j] != 0 else 0.0)
            else:
                for j in range(lo, hi):
                    d = e0 * k0[j] + e2 * k2[j] + e3 * k3[j] + e4 * k4[j] + e5 * k5[j] + e6 * k6[j]
                    e = abs(h * d) / (atol + rtol * max(abs(x[j]), abs(y[j])))
                    ecell[j] = e if mv[j] != 0 else 0.0
                _mark_switches(x, k0, amin, mv, ecell, lo, hi, offu, cst)
                if rms:
                    for j in range(lo, hi):
                        e = ecell[j]
                        acc += e * e
                        accn += e * e if e <= 1.0 else 0.0
                else:
                    for j in range(lo, hi):
                        e = ecell[j]
                        acc = max(acc, e)
                        accn = max(accn, e if e <= 1.0 else 0.0)
                for j in range(lo, hi):
                    cnt += 1 if ecell[j] > 1.0 else 0
            for j in range(lo, hi):
                c = abs(y[j] - x[j]) / (atol + rtol * abs(y[j]))
                big = max(big, c if mv[j] != 0 else 0.0)
        terr[q] = acc
        tnf[q] = accn
        tcnt[q] = cnt
        tchg[q] = big


@njit(cache=True, parallel=True)
def _resid(x, tl, nt, mv, rows, cols, c1, c2, rtol, atol, out):
    """out[q] = the tile's largest scaled residual |T(x) - x| / tolerance (for re-checking settled tiles)."""
    ntc, wp_, w, one, wp, wm = _geometry(cols)
    for q in nb.prange(nt):
        t = tl[q]
        r0, r1, c0, c1_ = _span(t, ntc, rows, cols)
        big = 0.0
        for r in range(r0, r1):
            base = r * wp_
            for c in range(c0, c1_):
                j = np.uint64(base + c)
                b = mv[j]
                if b != 0:
                    e = abs(_tmin(x, j, b, w, wp, wm, one, c1, c2) - x[j]) / (atol + rtol * abs(x[j]))
                    big = max(big, e)
        out[q] = big


# DP45's continuous extension (Hairer's, 4th order): y(s + th h) = x + h sum_q b_q(th) k_q with
# b_q(th) = sum_p _P[q, p] th^(p + 1)
_P = np.array([
    [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])


@njit(cache=True, nogil=True)
def _flagged(ecell, tl, nt, tcnt, rows, cols, out):
    """The cells whose scaled error exceeds their own tolerance (|e| > 1), from the tiles that have any."""
    ntc = (cols + TC - 1) // TC
    wp_ = cols + 2
    n = 0
    for q in range(nt):
        if tcnt[q] == 0:
            continue
        r0, r1, c0, c1_ = _span(tl[q], ntc, rows, cols)
        for r in range(r0, r1):
            for c in range(c0, c1_):
                j = r * wp_ + c
                if ecell[j] > 1.0:
                    out[n] = j
                    n += 1
    return n


@njit(cache=True, nogil=True, inline="always")
def _tile_live(j, wp_, ntc, live):
    r = j // wp_
    c = j - r * wp_
    return live[((r - 1) // TR) * ntc + (c - 1) // TC] != 0


@njit(cache=True, nogil=True, inline="always")
def _pull(f, b, off, mark, C, nc):
    # the not yet placed cells to re-integrate (mark 1) next to f join the cluster being built
    for d in range(8):
        if (b >> d) & 1:
            j = f + off[d]
            if mark[j] == 1:
                mark[j] = 2
                C[nc] = j
                nc += 1
    return nc


@njit(cache=True, nogil=True)
def _kink_sets(F, nf, mv, rows, cols, depth, live, mark, bmark, C, cstart, B, bstart):
    """The cells to re-integrate, grouped into clusters that share no cell and no boundary follower, and each
    cluster's boundary (its other neighbours; leaders, whose value is fixed, may border several).

    ``F[:nf]``: the flagged cells; ``depth`` layers of followers around them join (the cells downstream of a
    switch read its wrong stage values within the step). Cells of a cluster go to ``C[cstart[k]:cstart[k +
    1]]``, its boundary to ``B[bstart[k]:bstart[k + 1]]``. Returns the number of clusters, or -1 when ``B``
    is too small; ``mark`` and ``bmark`` are left as they were (zero)."""
    ntc = (cols + TC - 1) // TC
    wp_ = cols + 2
    off = np.array([-wp_, 1, wp_, -1, -wp_ + 1, wp_ + 1, wp_ - 1, -wp_ - 1])
    for i in range(nf):
        mark[F[i]] = 1
    lo = 0
    for _ in range(depth):
        hi = nf
        for i in range(lo, hi):
            f = F[i]
            b = mv[f]
            for d in range(8):
                if (b >> d) & 1:
                    j = f + off[d]
                    if mark[j] == 0 and mv[j] != 0 and _tile_live(j, wp_, ntc, live):
                        mark[j] = 1
                        F[nf] = j
                        nf += 1
        lo = hi
    # clusters: breadth-first over the marked cells (mark 1 -> 2 once placed)
    ncl = 0
    nc = 0
    nbd = 0
    full = False
    for i in range(nf):
        f0 = F[i]
        if mark[f0] != 1:
            continue
        cstart[ncl] = nc
        bstart[ncl] = nbd
        mark[f0] = 2
        C[nc] = f0
        head = nc
        nc += 1
        while head < nc:
            f = C[head]
            head += 1
            nc = _pull(f, mv[f], off, mark, C, nc)
            b = mv[f]
            for d in range(8):
                if (b >> d) & 1:
                    j = f + off[d]
                    if mark[j] == 0 and bmark[j] != ncl + 1:
                        if nbd == B.shape[0]:
                            full = True
                            continue
                        bmark[j] = ncl + 1
                        B[nbd] = j
                        nbd += 1
                        # a boundary follower belongs to one cluster only (clusters run in parallel, each at its
                        # own substep time): the flagged cells next to it join this cluster
                        nc = _pull(j, mv[j], off, mark, C, nc)
        ncl += 1
    cstart[ncl] = nc
    bstart[ncl] = nbd
    for i in range(nc):
        mark[C[i]] = 0
    for i in range(nbd):
        bmark[B[i]] = 0
    return -1 if full else ncl


@njit(cache=True, nogil=True, inline="always", fastmath=_FM)
def _rk4_cluster(a0, a1, z0, z1, C, B, x, k0, k, k6, mv, ntc, wp_, w, wp, wm, one, c1, c2, h, M, live, Z, U, V, G,
                 S, bq):
    # U[a0:a1] = the cluster's cells after M classical RK4 substeps over the step, the boundary B[z0:z1]
    # following the step's dense output (settled cells and leaders stay at x)
    hs = h / M
    for i in range(z0, z1):
        Z[B[i]] = x[B[i]]
    for i in range(a0, a1):
        U[i] = x[C[i]]
    for m in range(M):
        for st in range(4):
            if st == 1 or st == 3:  # the boundary at the stage time (stage 2 shares stage 1's time)
                th = (m + RK4_NODES[st]) / M
                for p_ in range(7):
                    bq[p_] = th * (_P[p_, 0] + th * (_P[p_, 1] + th * (_P[p_, 2] + th * _P[p_, 3])))
                for i in range(z0, z1):
                    j = B[i]
                    if mv[j] != 0 and _tile_live(j, wp_, ntc, live):
                        Z[j] = x[j] + h * (bq[0] * k0[j] + bq[2] * k[2][j] + bq[3] * k[3][j]
                                           + bq[4] * k[4][j] + bq[5] * k[5][j] + bq[6] * k6[j])
            for i in range(a0, a1):
                if st == 0:
                    V[i] = U[i]
                elif st == 3:
                    V[i] = U[i] + hs * G[i]
                else:
                    V[i] = U[i] + 0.5 * hs * G[i]
                Z[C[i]] = V[i]
            for i in range(a0, a1):
                f = np.uint64(C[i])
                G[i] = _tmin(Z, f, mv[f], w, wp, wm, one, c1, c2) - V[i]
            wgt = 1.0 if st == 0 or st == 3 else 2.0
            for i in range(a0, a1):
                S[i] = G[i] if st == 0 else S[i] + wgt * G[i]
        for i in range(a0, a1):
            U[i] = U[i] + hs / 6.0 * S[i]


@njit(cache=True, parallel=True, fastmath=_FM)
def _correct(ncl, C, cstart, B, bstart, x, y, k0, k, k6, mv, rows, cols, c1, c2, h, M, live, Z, U, V, G, S, E):
    """Re-integrate each cluster of :func:`_kink_sets` over the step just taken with ``M`` classical RK4
    substeps (clusters in parallel: they share no cell, only boundary cells whose values are prescribed).

    The clusters hold the cells whose argmin switched within the step (or whose DP45 error failed their own
    tolerance) and the cells next to them. At a switch the right-hand side is only continuous and a
    Runge-Kutta step drops to O(h^2) there, while everywhere else it is accurate. Boundary cells follow the
    step's dense output (cells of settled tiles and leaders stay at ``x``). ``y`` (the new state) and ``k6``
    (the FSAL slope) are corrected in place. The re-integration is itself checked: ``E`` gets each cell's
    error estimate |u_M - u_{M/2}| / 3 (M and M // 2 substeps; at a switch the error falls 4x per halving, so
    this is about the error of u_M), which the step's norm then includes. ``U, V, G, S`` are scratch."""
    ntc, wp_, w, one, wp, wm = _geometry(cols)
    for q in nb.prange(ncl):
        a0 = cstart[q]
        a1 = cstart[q + 1]
        z0 = bstart[q]
        z1 = bstart[q + 1]
        bq = np.empty(7)
        _rk4_cluster(a0, a1, z0, z1, C, B, x, k0, k, k6, mv, ntc, wp_, w, wp, wm, one, c1, c2, h, max(M // 2, 1),
                     live, Z, U, V, G, S, bq)
        for i in range(a0, a1):
            E[i] = U[i]
        _rk4_cluster(a0, a1, z0, z1, C, B, x, k0, k, k6, mv, ntc, wp_, w, wp, wm, one, c1, c2, h, M, live, Z, U, V,
                     G, S, bq)
        for i in range(a0, a1):
            E[i] = abs(U[i] - E[i]) / 3.0
            y[C[i]] = U[i]
    for q in nb.prange(ncl):
        for i in range(cstart[q], cstart[q + 1]):
            f = np.uint64(C[i])
            k6[f] = _tmin(y, f, mv[f], w, wp, wm, one, c1, c2) - y[f]
        for i in range(bstart[q], bstart[q + 1]):
            j = np.uint64(B[i])
            if mv[j] != 0:
                k6[j] = _tmin(y, j, mv[j], w, wp, wm, one, c1, c2) - y[j]


@njit(cache=True, nogil=True)
def _correction_error(C, nc, E, x, y, rtol, atol, rms):
    """The corrected cells' part of the step's norm: sum of squared scaled errors (rms) or their max."""
    acc = 0.0
    for i in range(nc):
        j = C[i]
        e = E[i] / (atol + rtol * max(abs(x[j]), abs(y[j])))
        acc = acc + e * e if rms else max(acc, e)
    return acc


@njit(cache=True)
def _sync(dst, x, t, ntc, rows, cols):
    r0, r1, c0, c1_ = _span(t, ntc, rows, cols)
    wp_ = cols + 2
    for r in range(r0, r1):
        base = r * wp_
        for c in range(c0, c1_):
            dst[base + c] = x[base + c]


@njit(cache=True)
def _norm(terr, nt, rms, n_follow):
    err = 0.0
    for q in range(nt):
        err = err + terr[q] if rms else max(err, terr[q])
    return np.sqrt(err / max(n_follow, 1)) if rms else err


@njit(cache=True)
def _dilate_tiles(flag, out, ntr, ntc):
    out[:] = 0
    for t in range(ntr * ntc):
        if flag[t] != 0:
            tr = t // ntc
            tc = t - tr * ntc
            for dr in range(-1, 2):
                for dc in range(-1, 2):
                    rr = tr + dr
                    cc = tc + dc
                    if 0 <= rr < ntr and 0 <= cc < ntc:
                        out[rr * ntc + cc] = 1


@njit(cache=True)
def _tiles_with_followers(mv, rows, cols):
    ntc = (cols + TC - 1) // TC
    ntiles = ((rows + TR - 1) // TR) * ntc
    has = np.zeros(ntiles, np.uint8)
    for t in range(ntiles):
        r0, r1, c0, c1_ = _span(t, ntc, rows, cols)
        for r in range(r0, r1):
            for c in range(c0, c1_):
                if mv[r * (cols + 2) + c] != 0:
                    has[t] = 1
    return has


@njit(cache=True, nogil=True)  # nogil: the progress display runs meanwhile
def tiled_dp45(xin, mv, rows, cols, c1, c2, s0, s1, h, rtol, atol, hmax, max_steps, rms, n_follow, live, quiet,
               recheck, stats, kinks=None, kink_frac=0.05, kink_depth=2, rule=0):
    """Integrate the padded state ``xin`` ((rows+2)*(cols+2), inf on padding/obstacles) from s0 to s1 in place.

    ``mv``: move bits per padded cell, 0 on everything that is not an evolving follower. ``live``: one flag per
    tile (1 = integrated), kept by the caller between calls. ``quiet``: scaled rate |dx/ds| / tolerance below
    which a tile settles; ``recheck``: accepted steps between residual checks of settled tiles. ``stats[0]``
    accumulates the integrated tiles over accepted steps. Same step-size controller as
    :func:`._common.step_factor`. ``kinks`` > 0: switch correction with that many RK4 substeps (see
    :func:`_correct`) whenever at most ``kink_frac`` of the followers fail their own tolerance; the step is
    then judged by the other cells' error. ``stats[1]`` accumulates the corrected cells, ``stats[2]`` the
    corrected steps. Returns (s, h_next, accepted, rejected).

    ``kinks=None`` (or 0) is no correction; with None numba leaves the correction's code out of the compiled
    kernel (it is compiled only for a call that asks for it: a third of the compile time).
    """
    kz = 0 if kinks is None else kinks
    ntr = (rows + TR - 1) // TR
    ntc = (cols + TC - 1) // TC
    ntiles = ntr * ntc
    has = _tiles_with_followers(mv, rows, cols)
    n = xin.shape[0]
    x = xin
    k0 = np.zeros(n)
    k6 = np.zeros(n)
    k = np.zeros((6, n))  # rows 1..5
    b1 = xin.copy()
    b2 = xin.copy()
    swapped = False
    fresh = np.ones(ntiles, np.uint8)
    tl = np.empty(ntiles, np.int64)
    other = np.empty(ntiles, np.int64)
    terr = np.zeros(ntiles)
    tchg = np.zeros(ntiles)
    tnf = np.zeros(ntiles)
    tcnt = np.zeros(ntiles, np.int64)
    ecell = np.zeros(n)
    amin = np.zeros(n if kz > 0 else 1, np.uint8)
    fmax = int(kink_frac * n_follow) if kz > 0 else 0
    nk = n if kz > 0 else 1  # scratch of the switch correction
    fbuf = np.empty(nk, np.int64)
    cbuf = np.empty(nk, np.int64)
    bbuf = np.empty(2 * nk, np.int64)
    cst0 = np.empty(nk + 1, np.int64)
    bst0 = np.empty(nk + 1, np.int64)
    zbuf = np.empty(nk)
    ubuf = np.empty(nk)
    vbuf = np.empty(nk)
    gbuf = np.empty(nk)
    sbuf = np.empty(nk)
    ebuf = np.empty(nk)
    mark = np.zeros(nk, np.uint8)
    bmark = np.zeros(nk, np.int64)
    moving = np.zeros(ntiles, np.uint8)
    nxt = np.zeros(ntiles, np.uint8)
    tab = _A[1:]
    s = s0
    acc = 0
    rej = 0
    since = 0
    while s < s1 and acc + rej < max_steps:
        nt = 0
        for t in range(ntiles):
            if live[t] != 0 and has[t] != 0:
                tl[nt] = t
                nt += 1
        if nt == 0:
            s = s1  # everything has settled: the state no longer moves
            break
        last = False
        if s + h >= s1:
            h = s1 - s
            last = True
        # one call site per kernel (each call site of a parallel kernel is compiled on its own)
        for st in range(6):
            src = x if st == 0 else (b1 if st % 2 == 1 else b2)
            dst = b1 if st % 2 == 0 else b2
            _stage(src, dst, x, k0, k, st, tab[st], h, tl, nt, fresh, mv, rows, cols, c1, c2, rule)
            if st == 0:
                for q in range(nt):
                    fresh[tl[q]] = 0
        _last(b2, x, k0, k, k6, h, rtol, atol, rms, tl, nt, mv, rows, cols, c1, c2, terr, tchg, ecell, tnf, tcnt,
              kz > 0, amin, rule)
        err = _norm(terr, nt, rms, n_follow)
        if kinks is not None and kz > 0:  # pruned from the compiled kernel when kinks is None
            nfl = 0
            for q in range(nt):
                nfl += tcnt[q]
            if 0 < nfl <= fmax:
                err_nf = _norm(tnf, nt, rms, n_follow)
                if err_nf <= 1.0:
                    _flagged(ecell, tl, nt, tcnt, rows, cols, fbuf)
                    ncl = _kink_sets(fbuf, nfl, mv, rows, cols, kink_depth, live, mark, bmark, cbuf, cst0, bbuf,
                                     bst0)
                    if ncl >= 0:
                        _correct(ncl, cbuf, cst0, bbuf, bst0, x, b2, k0, k, k6, mv, rows, cols, c1, c2, h, kz,
                                 live, zbuf, ubuf, vbuf, gbuf, sbuf, ebuf)
                        nc = cst0[ncl]
                        # the step is judged by the other cells' DP45 error and the correction's own error
                        ce = _correction_error(cbuf, nc, ebuf, x, b2, rtol, atol, rms)
                        if rms:
                            # _norm gave sqrt(sum / n): the corrected cells' DP45 part is replaced by theirs
                            err = np.sqrt(err_nf * err_nf + ce / max(n_follow, 1))
                        else:
                            err = max(err_nf, ce)
                        stats[1] += nc
                        stats[2] += 1
        if err <= 1.0:
            # accept by swapping buffers: b2 holds the new state on live tiles and x on settled ones, and the
            # FSAL slope k6 becomes the next k0
            x, b2 = b2, x
            k0, k6 = k6, k0
            swapped = not swapped
            s = s1 if last else s + h
            acc += 1
            stats[0] += nt
            since += 1
            # next step's tiles: the moving ones and their eight neighbours
            moving[:] = 0
            for q in range(nt):
                if tchg[q] > quiet * h:  # a rate: |dx/ds| above quiet * tolerance
                    moving[tl[q]] = 1
            if since >= recheck:
                since = 0
                ns = 0
                for t in range(ntiles):
                    if live[t] == 0 and has[t] != 0:
                        other[ns] = t
                        ns += 1
                _resid(x, other, ns, mv, rows, cols, c1, c2, rtol, atol, tchg)
                for q in range(ns):
                    if tchg[q] > quiet:
                        moving[other[q]] = 1
            _dilate_tiles(moving, nxt, ntr, ntc)
            for t in range(ntiles):
                if nxt[t] != 0 and live[t] == 0:
                    fresh[t] = 1  # woken: its stored slope is stale
                elif nxt[t] == 0 and live[t] != 0:
                    # settled: the stage buffers must hold x there, neighbours read them
                    _sync(b1, x, t, ntc, rows, cols)
                    _sync(b2, x, t, ntc, rows, cols)
                live[t] = nxt[t]
        else:
            rej += 1
        h = min(h * step_factor(err, last), hmax)
    if swapped:
        xin[:] = x
    return s, h, acc, rej




@njit(cache=True, nogil=True)
def tiled_fixed(xin, mv, rows, cols, c1, c2, n_steps, h, order, rule=0, nbands=1):
    """``n_steps`` fixed steps of size h on the padded state: forward Euler (order 1) or classical RK4 (4).

    Nothing is skipped: fixed steps are asked for exactly. (Skipping tiles at a fixed point of the step itself,
    bit for bit, would be exact, but on the paper maze no tile ever gets there: at the discrete fixed point the
    slopes are still up to ~60 ulps, so the stage values differ from the state.) Each step is one parallel
    region (:func:`_fixed_step`); ``nbands``: row bands, one per thread (the caller passes the thread count).
    """
    n = xin.shape[0]
    tab = EULER if order == 1 else RK4
    n_st = tab.shape[0]
    k0 = np.zeros(n)
    k = np.zeros((6, n))  # rows 1..3 used (_combine views rows up to 5)
    ys = np.empty((max(n_st - 1, 1), n))
    for q in range(ys.shape[0]):
        ys[q] = xin
    x = xin
    out = xin.copy()
    bands = _bands(rows, nbands, n_st - 1)
    swapped = False
    for _ in range(n_steps):
        _fixed_step(x, out, ys, k0, k, mv, rows, cols, c1, c2, rule, h, tab, bands)
        x, out = out, x
        swapped = not swapped
    if swapped:
        xin[:] = x
    return n_steps


@njit(cache=True)
def _bands(rows, nbands, halo):
    """Edges of ``nbands`` row bands of padded rows 1..rows (fewer when a band would be thinner than its halo)."""
    k = max(1, min(nbands, rows // max(4 * halo, 1)))
    out = np.empty(k + 1, np.int64)
    for b in range(k + 1):
        out[b] = 1 + (b * rows) // k
    return out


@njit(cache=True, parallel=True, fastmath=_FM)
def _fixed_step(x, out, ys, k0, k, mv, rows, cols, c1, c2, rule, h, tab, bands):
    """One fixed Runge-Kutta step (tableau ``tab``, one row per stage) from ``x`` into ``out``.

    Each thread takes a band of rows and computes every stage there plus the rows its later stages read (stage
    s on ``n_st - 1 - s`` extra rows each side), so a step needs one barrier, not one per stage. Rows next to a
    band edge are computed by both threads from the same values, so both write the same bits. Same arithmetic
    as :func:`_stage`, so the same results."""
    ntc, wp_, w, one, wp, wm = _geometry(cols)
    n_st = tab.shape[0]
    for b in nb.prange(bands.shape[0] - 1):
        a_ = bands[b]
        b_ = bands[b + 1]
        for s in range(n_st):
            m = n_st - 1 - s
            r0 = max(1, a_ - m)
            r1 = min(rows + 1, b_ + m)
            src = x if s == 0 else ys[s - 1]
            dst = out if s == n_st - 1 else ys[s]
            ks = k0 if s == 0 else k[s]
            for r in range(r0, r1):
                lo = np.uint64(r * wp_ + 1)
                hi = np.uint64(r * wp_ + cols + 1)
                _slopes(src, ks, mv, lo, hi, w, wp, wm, one, c1, c2, rule)
                _combine(dst, x, k0, k, s, tab[s], h, lo, hi)


def n_tiles(rows: int, cols: int) -> int:
    """Number of tiles :func:`tiled_dp45` cuts a ``rows`` x ``cols`` grid into."""
    return ((rows + TR - 1) // TR) * ((cols + TC - 1) // TC)
