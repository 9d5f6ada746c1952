"""Compiled cores of the coverage planner (numba, cached).

Everything works on the *configuration grid*: flat row-major cells ``u = r * W + c`` where the robot's
k x k footprint (anchored at its top-left cell) fits on free cells. ``moves[u]`` is the GridMap bitmask of
legal moves (bit k = ``DIRECTIONS[k]``), ``offs[k]`` the flat offset and ``costs[k]`` the length of move k.

A *leader* (set S1 of the paper) is a reachable configuration whose footprint still holds an uncovered
cell (``uncov[u] > 0``); every other configuration is a follower. The BMC equilibrium ``x`` is the
distance to the nearest leader. Instead of recomputing ``x`` over the whole map after every target (O(N)
each, O(N^2) per plan) the planner computes only the part the robot needs: a Dijkstra search from the
robot ``p`` up to the nearest-leader distance ``d = x_p``. A node ``j`` lies on a shortest path from ``p``
to a nearest leader iff ``D_p(j) + x_j = d``; on such nodes ``x_j = d - D_p(j)`` and the BMC parents of a
node are exactly its successors ``j`` in that shortest-path DAG (``D_p(j) = D_p(i) + w_ij``). So following
first-argmin parents inside the ball gives the same moves as following them on the global equilibrium.

Heap: these kernels keep their own binary heap (``_heap_push`` / ``_heap_pop``). Its order is NOT the same
as the engine's (``engines/numba/_common.py``): the engine orders by key only, so equal keys leave the heap
in an order set by the sift history; here equal keys are ordered by the value (the push counter or the cell),
which makes every tie among equally near leaders resolve the same way as the paper's first-argmin rule and
the plans reproducible bit for bit. Linking the engine's heap would change which of two equally near cells
is taken, so it must stay separate unless the engine adopts the (key, value) order.
"""

from __future__ import annotations

import numpy as np

from .._compile import njit

INF = np.inf
EXACT = 1 << 20  # room_choice code of a room covered by an exact walk (room_walks)
# heading of move k in units of 45 degrees, counter-clockwise from east (N, E, S, W, NE, SE, SW, NW)
ANGLE8 = np.array([2, 0, 6, 4, 1, 7, 5, 3], dtype=np.int64)


@njit(cache=True)
def _grow_targets(targets, tdist, n_t, n_rec):
    """The recorded targets and their distances, copied into arrays of ``n_rec`` slots."""
    t2 = np.empty(n_rec, dtype=np.int64)
    t2[:n_t] = targets[:n_t]
    d2 = np.empty(n_rec)
    d2[:n_t] = tdist[:n_t]
    return t2, d2


@njit(cache=True)
def reach(moves, start, n_dirs, offs):
    """Flood fill over legal moves from ``start``: bool mask of the reachable configurations."""
    n = moves.shape[0]
    seen = np.zeros(n, dtype=np.bool_)
    stack = np.empty(n, dtype=np.int64)
    stack[0] = start
    seen[start] = True
    top = 1
    while top > 0:
        top -= 1
        u = stack[top]
        b = moves[u]
        for k in range(n_dirs):
            if (b >> k) & 1:
                v = u + offs[k]
                if not seen[v]:
                    seen[v] = True
                    stack[top] = v
                    top += 1
    return seen


@njit(cache=True)
def _heap_push(hk, hv, size, key, val):
    i = size
    hk[i] = key
    hv[i] = val
    while i > 0:
        par = (i - 1) >> 1
        # ties on the key: the smaller push counter first, so the search order is deterministic
        if hk[par] > hk[i] or (hk[par] == hk[i] and hv[par] > hv[i]):
            hk[par], hk[i] = hk[i], hk[par]
            hv[par], hv[i] = hv[i], hv[par]
            i = par
        else:
            break
    return size + 1


@njit(cache=True)
def _heap_pop(hk, hv, size):
    key = hk[0]
    val = hv[0]
    size -= 1
    hk[0] = hk[size]
    hv[0] = hv[size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        m = left
        right = left + 1
        if right < size and (hk[right] < hk[left] or (hk[right] == hk[left] and hv[right] < hv[left])):
            m = right
        if hk[m] < hk[i] or (hk[m] == hk[i] and hv[m] < hv[i]):
            hk[m], hk[i] = hk[i], hk[m]
            hv[m], hv[i] = hv[i], hv[m]
            i = m
        else:
            break
    return key, val, size


@njit(cache=True)
def _turn_steps(h, k):
    a = abs(ANGLE8[h] - ANGLE8[k])
    return min(a, 8 - a)


# the 8 neighbours in ring order N, NE, E, SE, S, SW, W, NW (row, col offsets)
RING_DR = np.array([-1, -1, 0, 1, 1, 1, 0, -1], dtype=np.int64)
RING_DC = np.array([0, 1, 1, 1, 0, -1, -1, -1], dtype=np.int64)


@njit(cache=True)
def split_count(u, W, H, uncov, reach_mask, n_dirs):
    """Number of pieces the uncovered cells around ``u`` fall into once ``u`` is covered (0 or 1: no split).

    The local (3 x 3) connectivity test of digital topology: walk the ring of the 8 neighbours; with
    4-connected moves two edge neighbours (N, E, S, W) belong to one piece only through the uncovered corner
    between them, with 8-connected moves any two consecutive uncovered ring cells do. Covering a cell that
    splits its uncovered surroundings leaves a pocket behind, which costs a trip back later.
    """
    r0 = u // W
    c0 = u % W
    ring = np.zeros(8, dtype=np.bool_)
    for i in range(8):
        r = r0 + RING_DR[i]
        c = c0 + RING_DC[i]
        if 0 <= r < H and 0 <= c < W:
            v = r * W + c
            ring[i] = reach_mask[v] and uncov[v] > 0
    pieces = 0
    if n_dirs == 4:
        n_edge = 0
        for i in range(0, 8, 2):
            if ring[i]:
                n_edge += 1
                # a new piece unless joined to the previous edge neighbour through the corner between them
                if not (ring[(i + 6) % 8] and ring[(i + 7) % 8]):
                    pieces += 1
        if n_edge > 0 and pieces == 0:
            pieces = 1  # all four edges joined round the ring
    else:
        n_on = 0
        for i in range(8):
            if ring[i]:
                n_on += 1
                if not ring[(i + 7) % 8]:
                    pieces += 1
        if n_on > 0 and pieces == 0:
            pieces = 1
    return pieces


@njit(cache=True)
def _cover_at(u, W, k, covered, coverable, uncov, reach_mask, state, region, reg_left):
    """Cover the footprint of configuration ``u``; update the leader counts; returns the cells newly covered.

    ``state[0]`` is the number of leaders left.
    """
    r0 = u // W
    c0 = u % W
    new = 0
    for r in range(r0, r0 + k):
        for c in range(c0, c0 + k):
            f = r * W + c
            if covered[f] or not coverable[f]:
                continue
            covered[f] = True
            new += 1
            # every reachable configuration whose footprint holds f loses one uncovered cell
            for qr in range(max(0, r - k + 1), r + 1):
                for qc in range(max(0, c - k + 1), c + 1):
                    q = qr * W + qc
                    if reach_mask[q] and uncov[q] > 0:
                        if uncov[q] == k * k:
                            state[1] -= 1
                        uncov[q] -= 1
                        if uncov[q] == 0:
                            state[0] -= 1
                            if region[q] >= 0:
                                reg_left[region[q]] -= 1
    return new


@njit(cache=True)
def propagate_labels(moves, labels, n_dirs, offs):
    """Give every unlabelled (-1) configuration the label of the nearest labelled one (BFS over moves)."""
    n = moves.shape[0]
    out = labels.copy()
    queue = np.empty(n, dtype=np.int64)
    head = 0
    tail = 0
    for u in range(n):
        if out[u] >= 0:
            queue[tail] = u
            tail += 1
    while head < tail:
        u = queue[head]
        head += 1
        b = moves[u]
        for kk in range(n_dirs):
            if (b >> kk) & 1:
                v = u + offs[kk]
                if out[v] < 0:
                    out[v] = out[u]
                    queue[tail] = v
                    tail += 1
    return out


@njit(cache=True)
def _choose(moves, offs, costs, n_dirs, W, H, p, heading, uncov, reach_mask, thr, cur, region, policy, hug_weight,
            turn_weight, rot_weight, cross_weight, cross_mask, home, home_weight, split_weight, window, search,
            dist, stamp, onpath, hk, hv, order, touched, rot, pred, rstamp, seg):
    """One search of :func:`plan`: from ``p`` (arriving with ``heading``) choose the next target and the
    moves to it (written to ``seg``). Returns (n_seg, target, heading at the target, nearest-leader distance).
    ``dist`` is reset before returning; the stamps are valid for ``search`` only."""
    n = moves.shape[0]
    # ---- Dijkstra from p up to the nearest-leader distance (plus ties). With equal move costs (4-connected)
    # it is a breadth-first search: a FIFO queue pops the nodes in the heap's order (distance, then push
    # counter), since every push of distance d + 1 comes after every push of distance d, and a node's first
    # push already has its least distance; so both give the same settling order.
    unit = n_dirs == 4 and costs[0] == costs[1] and costs[0] == costs[2] and costs[0] == costs[3]
    n_touch = 0
    n_order = 0
    size = 0
    qh = 0
    counter = 0
    dist[p] = 0.0
    touched[n_touch] = p
    n_touch += 1
    if unit:
        hk[0] = 0.0
        hv[0] = p
        size = 1
    else:
        size = _heap_push(hk, hv, size, 0.0, counter * n + p)
    counter += 1
    dbest = INF
    while qh < size if unit else size > 0:
        if unit:
            du = hk[qh]
            u = hv[qh]
            qh += 1
        else:
            du, code, size = _heap_pop(hk, hv, size)
            u = code % n
        if stamp[u] == search or du > dist[u]:
            continue
        if du > dbest + window + 1e-9 * (1.0 + dbest):
            break
        stamp[u] = search
        order[n_order] = u
        n_order += 1
        if u != p and uncov[u] >= thr and (cur < 0 or region[u] == cur):
            if dbest == INF:
                dbest = du
            if window == 0.0:
                continue  # leaders are end points: their successors lie beyond the nearest distance
        b = moves[u]
        for kk in range(n_dirs):
            if (b >> kk) & 1:
                v = u + offs[kk]
                nd = du + costs[kk]
                if nd < dist[v] and stamp[v] != search:
                    if dist[v] == INF:
                        touched[n_touch] = v
                        n_touch += 1
                    dist[v] = nd
                    if unit:
                        hk[size] = nd
                        hv[size] = v
                        size += 1
                    else:
                        size = _heap_push(hk, hv, size, nd, counter * n + v)
                    counter += 1
    tol = 1e-9 * (1.0 + dbest)
    # ---- nodes on a shortest path to a nearest leader, in reverse settling order
    for t in range(n_order - 1, -1, -1):
        u = order[t]
        if window > 0.0:
            onpath[u] = search  # every settled node: the DAG of shortest paths from p to all candidates
            continue
        if u != p and uncov[u] >= thr and (cur < 0 or region[u] == cur):
            if abs(dist[u] - dbest) <= tol:
                onpath[u] = search
            continue
        b = moves[u]
        for kk in range(n_dirs):
            if (b >> kk) & 1:
                v = u + offs[kk]
                if onpath[v] == search and abs(dist[v] - (dist[u] + costs[kk])) <= tol:
                    onpath[u] = search
                    break
    # ---- choose the moves
    n_seg = 0
    if policy == 0:
        u = p
        while not (u != p and uncov[u] >= thr and (cur < 0 or region[u] == cur)):
            b = moves[u]
            nxt = -1
            for kk in range(n_dirs):
                if (b >> kk) & 1:
                    v = u + offs[kk]
                    if onpath[v] == search and abs(dist[v] - (dist[u] + costs[kk])) <= tol:
                        nxt = v
                        heading = kk
                        break
            u = nxt
            seg[n_seg] = u
            n_seg += 1
        target = u
    else:
        # DP over (node, heading) on the shortest-path DAG, in settling order (a topological order)
        best_score = INF
        best_state = -1
        for t in range(n_order):
            u = order[t]
            if onpath[u] != search:
                continue
            if u != p and uncov[u] >= thr and (cur < 0 or region[u] == cur):
                hug = 0
                r0 = u // W
                c0 = u - r0 * W
                for kk in range(4):  # N, E, S, W: the map edge, or a cell that is not an uncovered reachable one
                    if kk == 0:
                        edge = r0 == 0
                    elif kk == 1:
                        edge = c0 == W - 1
                    elif kk == 2:
                        edge = r0 == H - 1
                    else:
                        edge = c0 == 0
                    if edge or not (reach_mask[u + offs[kk]] and uncov[u + offs[kk]] > 0):
                        hug += 1
                pen = 0.0
                if split_weight > 0.0:
                    pen = split_weight * max(split_count(u, W, H, uncov, reach_mask, n_dirs) - 1, 0)
                if window > 0.0:
                    pen += dist[u]  # a farther target costs its extra moves
                for h in range(n_dirs):
                    s = u * n_dirs + h
                    if rstamp[s] == search:
                        sc = rot[s] - hug_weight * hug - home_weight * home[u] + pen
                        # ties go to the smallest state id, so the choice does not depend on the order
                        # in which the search settled the nodes (field="global" reproduces it exactly)
                        if sc < best_score - 1e-12 or (sc <= best_score + 1e-12 and s < best_state):
                            best_score = sc
                            best_state = s
                if window == 0.0:
                    continue
            # the node's successors on the shortest-path DAG, found once for all its headings
            b = moves[u]
            succ = 0
            for kk in range(n_dirs):
                if (b >> kk) & 1:
                    v = u + offs[kk]
                    if onpath[v] == search and abs(dist[v] - (dist[u] + costs[kk])) <= tol:
                        succ |= 1 << kk
            if succ == 0:
                continue
            for h in range(-1, n_dirs):
                if u == p:
                    if h != -1:
                        continue
                    base = 0.0
                else:
                    if h == -1:
                        continue
                    s = u * n_dirs + h
                    if rstamp[s] != search:
                        continue
                    base = rot[s]
                for kk in range(n_dirs):
                    if (succ >> kk) & 1:
                        v = u + offs[kk]
                        hprev = heading if u == p else h
                        cst = base
                        if (cross_mask >> kk) & 1:
                            cst += cross_weight
                        if hprev >= 0:
                            st = _turn_steps(hprev, kk)
                            if st > 0:
                                cst += turn_weight + rot_weight * st / 2.0
                        sv = v * n_dirs + kk
                        ps = -1 if u == p else s
                        if (rstamp[sv] != search or cst < rot[sv] - 1e-12
                                or (cst <= rot[sv] + 1e-12 and ps < pred[sv])):
                            rstamp[sv] = search
                            rot[sv] = cst
                            pred[sv] = ps
        s = best_state
        target = s // n_dirs
        heading = s % n_dirs
        while s >= 0:
            seg[n_seg] = s // n_dirs
            n_seg += 1
            s = pred[s]
        # reverse into travel order
        for a in range(n_seg // 2):
            seg[a], seg[n_seg - 1 - a] = seg[n_seg - 1 - a], seg[a]
    for t in range(n_touch):
        dist[touched[t]] = INF
    return n_seg, target, heading, dbest

@njit(cache=True)
def _cover_logged(u, covered, coverable, uncov, reach_mask, state, region, reg_left, log, n_log):
    """Tool 1: cover ``u`` as :func:`_cover_at` does, and log it so that :func:`_undo` can take it back."""
    if covered[u] or not coverable[u]:
        return n_log
    covered[u] = True
    if reach_mask[u] and uncov[u] > 0:
        uncov[u] = 0
        state[0] -= 1
        state[1] -= 1
        if region[u] >= 0:
            reg_left[region[u]] -= 1
    log[n_log] = u
    return n_log + 1


@njit(cache=True)
def _undo(covered, uncov, reach_mask, state, region, reg_left, log, n_log):
    for i in range(n_log):
        u = log[i]
        covered[u] = False
        if reach_mask[u]:
            uncov[u] = 1
            state[0] += 1
            state[1] += 1
            if region[u] >= 0:
                reg_left[region[u]] += 1


@njit(cache=True)
def _move_dir(moves, offs, n_dirs, a, b):
    bits = moves[a]
    for kk in range(n_dirs):
        if (bits >> kk) & 1 and a + offs[kk] == b:
            return kk
    return -1


@njit(cache=True)
def _turns_along(moves, offs, n_dirs, prev, h, cells, n):
    """Walk ``cells[:n]`` from ``prev`` with heading ``h`` (-1: none yet): returns the last cell, the last
    heading and the number of heading changes."""
    turns = 0
    for a in range(n):
        kd = _move_dir(moves, offs, n_dirs, prev, cells[a])
        if h >= 0 and kd != h:
            turns += 1
        h = kd
        prev = cells[a]
    return prev, h, turns


@njit(cache=True)
def _set_variant(v, room, room_ptr, room_cells, sink_ptr, sinks, home, homew, hd, moves, offs, n_dirs, region,
                 w_axis, cm_axis, cross_mask, hk, hv):
    """Sweep plan ``v`` of ``room``: write its wavefront field into ``homew`` on the room's cells; returns its
    cross-lane mask. v = 0: the global field and lanes; v = 1 + 2 j + a: the field of sink j of the room (the
    room-side middle cell of one of its doors; the room is swept towards it, so the robot leaves it there)
    over the room's cells only, with lanes along axis a (0 vertical, 1 horizontal)."""
    c0 = room_ptr[room]
    c1 = room_ptr[room + 1]
    if v == 0:
        for i in range(c0, c1):
            homew[room_cells[i]] = home[room_cells[i]]
        return cross_mask
    j = (v - 1) // 2
    a = (v - 1) % 2
    src = sinks[sink_ptr[room] + j]
    n = moves.shape[0]
    hd[src] = 0.0
    size = _heap_push(hk, hv, 0, 0.0, src)
    counter = 1
    while size > 0:
        du, code, size = _heap_pop(hk, hv, size)
        u = code % n
        if du > hd[u]:
            continue
        b = moves[u]
        for kk in range(n_dirs):
            if (b >> kk) & 1:
                w = u + offs[kk]
                if region[w] != room:
                    continue
                nd = du + w_axis[a, kk]
                if nd < hd[w]:
                    hd[w] = nd
                    size = _heap_push(hk, hv, size, nd, counter * n + w)
                    counter += 1
    for i in range(c0, c1):
        u = room_cells[i]
        homew[u] = hd[u] if hd[u] < INF else 0.0
        hd[u] = INF
    return cm_axis[a]


@njit(cache=True, nogil=True)  # nogil: the progress display reads ``progress`` while it runs
def plan(moves, offs, costs, n_dirs, W, H, start, k, coverable, uncov0, reach_mask, policy, hug_weight,
         turn_weight, rot_weight, cross_weight, cross_mask, region, n_regions, home, home_weight, full_first,
         record_targets, split_weight, window, room_ptr, room_cells, sink_ptr, sinks, plan_max, move_cost,
         w_axis, cm_axis, exit_weight, plannable, exact_max, exact_budget, exact_room_budget, exact_slack,
         walk_memo, progress):
    """Plan a complete coverage path from ``start``.

    policy 0 (``"paper"``): follow first-argmin BMC parents to the nearest leader.
    policy 1 (``"smooth"``): among the shortest paths to the nearest leaders, take the one minimising
    ``turn_weight * turns + rot_weight * rotation[90 deg] + cross_weight * cross moves - hug_weight * hug
    - home_weight * home + split_weight * (pieces - 1)`` (bit k of ``cross_mask``: move k crosses the sweep
    lanes). With ``window > 0`` the search goes on ``window`` beyond the nearest-leader distance, through
    leaders too, every settled node is on the shortest-path DAG from ``p``, and every settled leader is a
    candidate, its distance added to the score (so the target is at most ``window`` farther than the
    nearest one). policy 0 is always called with ``window = 0``.

    ``region`` (labels >= 0, or -1 everywhere) restricts the leaders to the uncovered configurations of the
    region of the last target while it has any (finish the room before leaving it), policy 1 only.

    ``home`` (weight ``home_weight``) is the wavefront field of policy 1; ``full_first``: see state[1] below.

    Room plans (``plan_max > 0``, tool 1, policy 1; ``region`` = the rooms, ``room_cells[room_ptr[r]:
    room_ptr[r + 1]]`` the cells of room r, ``sinks[sink_ptr[r]:sink_ptr[r + 1]]`` one cell per door,
    ``plannable[r]`` whether it is planned): when the robot's next target lies in a plannable room not planned
    yet, every sweep plan of the room (:func:`_set_variant`: the global field, or a wavefront towards one of
    its sinks with vertical or horizontal lanes) is simulated from the robot until the room is covered, plus the
    transit to the next target after it, and undone; the plan with the fewest ``turns + move_cost * moves
    - exit_weight * home[next target]`` is kept and the room is covered with it (its leaders only, so the
    room is finished before it is left).

    Returns (path, targets, target_dists, covered, room_choice): the configurations in order, the leader
    reached at each search (if ``record_targets``), its distance from the robot, the covered fine cells and
    the sweep plan chosen for each room (-1: none).

    Exact room walks (``exact_max > 0``, 4-connected): for a plannable room of at most ``exact_max`` cells the
    candidates also include the exact fewest-cost walks of :func:`room_walks` from where the robot enters the
    room (the target of its unrestricted search) to every end state within 1 of the best, each simulated with
    the transit to the next target after it like the sweep plans and compared with the same cost; a chosen
    walk is followed as is (``room_choice`` = ``EXACT``) and also returned (``walk_ptr``, ``walk_cells``:
    the walk of room r is ``walk_cells[walk_ptr[r, 0]:walk_ptr[r, 1]]``, after the entry cell), so
    ``field="global"`` replays it. ``exact_budget``: search nodes for all rooms together (each room gets at
    most ``exact_room_budget`` of them); rooms searched once it is spent keep their sweep plans. ``walk_memo``:
    the exact walks already searched in other plans of the map (:func:`room_walks_memo`; the same answers).

    ``progress[0]``: the leaders covered so far, written at each search (read by another thread).
    """
    n = moves.shape[0]
    covered = np.zeros(n, dtype=np.bool_)
    uncov = uncov0.copy()
    # state[0]: leaders left; state[1]: footprints still entirely uncovered. With full_first only the latter
    # are leaders while there are any, so a k x k tool sweeps lanes k apart before it cleans up the rest.
    kk2 = k * k
    state = np.zeros(2, dtype=np.int64)
    reg_left = np.zeros(max(n_regions, 1), dtype=np.int64)
    for u in range(n):
        if reach_mask[u] and uncov[u] > 0:
            state[0] += 1
            if uncov[u] == kk2:
                state[1] += 1
            if region[u] >= 0:
                reg_left[region[u]] += 1
    cur = -1
    dist = np.full(n, INF)
    stamp = np.zeros(n, dtype=np.int64)  # search id in which a node was popped (settled)
    onpath = np.zeros(n, dtype=np.int64)  # search id in which a node is on a shortest path to a nearest leader
    cap_heap = n * n_dirs + 16
    hk = np.empty(cap_heap)
    hv = np.empty(cap_heap, dtype=np.int64)
    order = np.empty(n, dtype=np.int64)
    touched = np.empty(cap_heap, dtype=np.int64)
    n_states = n * n_dirs if policy == 1 else 1
    rot = np.full(n_states, INF)
    pred = np.full(n_states, -1, dtype=np.int64)
    rstamp = np.zeros(n_states, dtype=np.int64)
    cap = 2 * n + 16
    path = np.empty(cap, dtype=np.int64)
    n_path = 1
    path[0] = start
    n_rec = 64
    targets = np.empty(n_rec, dtype=np.int64)
    tdist = np.empty(n_rec)
    n_t = 0
    seg = np.empty(n + 1, dtype=np.int64)
    planned = np.zeros(max(n_regions, 1), dtype=np.bool_)
    room_cross = np.full(max(n_regions, 1), cross_mask, dtype=np.int64)
    room_choice = np.full(max(n_regions, 1), -1, dtype=np.int64)
    homew = home.copy()
    hd = np.full(n, INF)
    log = np.empty(n, dtype=np.int64)
    walk_ptr = np.zeros((max(n_regions, 1), 2), dtype=np.int64)  # walk of room r: walk_cells[start:end]
    walk_cells = np.empty(n + 1, dtype=np.int64)
    n_wc = 0
    seg0 = np.empty(n + 1, dtype=np.int64)
    exact_left = exact_budget
    onst_w = np.zeros(n, dtype=np.int64)
    mark_w = np.zeros(n, dtype=np.int64)
    # two buffers (the best simulation so far and the current one) of the in-room part of a room plan's
    # simulation: its cells, per search the target, its distance and the cells so far; the last heading
    sim_cells = np.empty((2, 256), dtype=np.int64)
    sim_tg = np.empty((2, 64), dtype=np.int64)
    sim_td = np.empty((2, 64))
    sim_ns = np.empty((2, 64), dtype=np.int64)
    sim_n = np.zeros(2, dtype=np.int64)
    sim_h = np.zeros(2, dtype=np.int64)
    _cover_at(start, W, k, covered, coverable, uncov, reach_mask, state, region, reg_left)
    p = start
    heading = -1
    search = 0
    n_lead0 = state[0]
    while state[0] > 0:
        progress[0] = n_lead0 - state[0]
        search += 1
        if cur >= 0 and reg_left[cur] == 0:
            cur = -1
        thr = kk2 if (full_first and state[1] > 0) else 1
        cm = room_cross[cur] if cur >= 0 else cross_mask
        n_seg, target, heading2, dbest = _choose(
            moves, offs, costs, n_dirs, W, H, p, heading, uncov, reach_mask, thr, cur, region, policy, hug_weight,
            turn_weight, rot_weight, cross_weight, cm, homew, home_weight, split_weight, window, search,
            dist, stamp, onpath, hk, hv, order, touched, rot, pred, rstamp, seg)
        if plan_max > 0 and cur < 0 and region[target] >= 0 and not planned[region[target]]:
            room = region[target]
            planned[room] = True
            if plannable[room]:
                for a in range(n_seg):  # the segment to the room (the simulations below overwrite seg)
                    seg0[a] = seg[a]
                n_seg0 = n_seg
                best_c = INF
                best_v = 0
                best_b = 0
                for v in range(1 + 2 * (sink_ptr[room + 1] - sink_ptr[room])):
                    # the in-room part of this simulation is recorded in buffer bb (the best one is replayed below)
                    bb = 1 - best_b
                    n_sc = 0
                    n_st = 0
                    cmv = _set_variant(v, room, room_ptr, room_cells, sink_ptr, sinks, home, homew, hd, moves, offs,
                                       n_dirs, region, w_axis, cm_axis, cross_mask, hk, hv)
                    # simulate: cover the room with plan v, then the transit to the next target; undo
                    n_log = 0
                    n_mv = 0
                    n_turn = 0
                    q = p
                    h = heading
                    exit_home = 0.0
                    while reg_left[room] > 0 or state[0] > 0:
                        inside = reg_left[room] > 0
                        search += 1
                        c_in = room if inside else -1
                        cm_in = cmv if inside else cross_mask
                        ns, tg, h2, db = _choose(
                            moves, offs, costs, n_dirs, W, H, q, h, uncov, reach_mask, 1, c_in,
                            region, policy, hug_weight, turn_weight, rot_weight, cross_weight, cm_in, homew,
                            home_weight, split_weight, window, search,
                            dist, stamp, onpath, hk, hv, order, touched, rot, pred, rstamp, seg)
                        if inside:
                            if n_sc + ns > sim_cells.shape[1]:
                                c2 = np.empty((2, 2 * (n_sc + ns)), dtype=np.int64)
                                c2[:, : sim_cells.shape[1]] = sim_cells
                                sim_cells = c2
                            if n_st == sim_tg.shape[1]:
                                g2 = np.empty((2, 2 * n_st), dtype=np.int64)
                                g2[:, :n_st] = sim_tg
                                sim_tg = g2
                                e2 = np.empty((2, 2 * n_st))
                                e2[:, :n_st] = sim_td
                                sim_td = e2
                                n2 = np.empty((2, 2 * n_st), dtype=np.int64)
                                n2[:, :n_st] = sim_ns
                                sim_ns = n2
                            for a in range(ns):
                                sim_cells[bb, n_sc + a] = seg[a]
                            n_sc += ns
                            sim_tg[bb, n_st] = tg
                            sim_td[bb, n_st] = db
                            sim_ns[bb, n_st] = n_sc
                            n_st += 1
                            sim_h[bb] = h2
                        prev, h, dt = _turns_along(moves, offs, n_dirs, q, h, seg, ns)
                        n_turn += dt
                        n_mv += ns
                        if inside:
                            for a in range(ns):
                                n_log = _cover_logged(seg[a], covered, coverable, uncov, reach_mask, state, region,
                                                      reg_left, log, n_log)
                        q = tg
                        if not inside:
                            exit_home = home[tg]
                            break
                    _undo(covered, uncov, reach_mask, state, region, reg_left, log, n_log)
                    c = n_turn + move_cost * n_mv - exit_weight * exit_home
                    if c < best_c - 1e-9:
                        best_c = c
                        best_v = v
                        best_b = bb
                        sim_n[bb] = n_st
                if (exact_max > 0 and n_dirs == 4 and room_ptr[room + 1] - room_ptr[room] <= exact_max
                        and exact_left > 0):
                    # exact walks from the room's entry (the unrestricted search's target), then the transit
                    n_log = 0
                    for a in range(n_seg0):
                        n_log = _cover_logged(seg0[a], covered, coverable, uncov, reach_mask, state, region,
                                              reg_left, log, n_log)
                    n_c, c_walk, c_len, used = room_walks_memo(
                        walk_memo, moves, offs, n_dirs, region, room, room_cells[room_ptr[room]:room_ptr[room + 1]],
                        uncov, reach_mask, target, heading2, reg_left[room], 2, move_cost,
                        min(exact_room_budget, exact_left), exact_slack, onst_w, mark_w, W)
                    exact_left -= used
                    _undo(covered, uncov, reach_mask, state, region, reg_left, log, n_log)
                    best_e = -1
                    for e in range(n_c):
                        n_log = 0
                        n_mv = 0
                        n_turn = 0
                        prev, h, dt = _turns_along(moves, offs, n_dirs, p, heading, seg0, n_seg0)
                        prev, h, dt2 = _turns_along(moves, offs, n_dirs, prev, h, c_walk[e], c_len[e])
                        n_turn += dt + dt2
                        n_mv += n_seg0 + c_len[e]
                        for a in range(n_seg0 + c_len[e]):
                            cell = seg0[a] if a < n_seg0 else c_walk[e, a - n_seg0]
                            n_log = _cover_logged(cell, covered, coverable, uncov, reach_mask, state, region,
                                                  reg_left, log, n_log)
                        exit_home = 0.0
                        if state[0] > 0:
                            search += 1
                            ns, tg, h2, _ = _choose(
                                moves, offs, costs, n_dirs, W, H, prev, h, uncov, reach_mask, 1, -1,
                                region, policy, hug_weight, turn_weight, rot_weight, cross_weight, cross_mask, homew,
                                home_weight, split_weight, window, search,
                                dist, stamp, onpath, hk, hv, order, touched, rot, pred, rstamp, seg)
                            prev, h, dt = _turns_along(moves, offs, n_dirs, prev, h, seg, ns)
                            n_turn += dt
                            n_mv += ns
                            exit_home = home[tg]
                        _undo(covered, uncov, reach_mask, state, region, reg_left, log, n_log)
                        c = n_turn + move_cost * n_mv - exit_weight * exit_home
                        if c < best_c - 1e-9:
                            best_c = c
                            best_e = e
                    if best_e >= 0:
                        # follow the entry segment and the walk; every new cell is a target
                        room_choice[room] = EXACT
                        room_cross[room] = cross_mask
                        walk_ptr[room, 0] = n_wc
                        for a in range(c_len[best_e]):
                            walk_cells[n_wc] = c_walk[best_e, a]
                            n_wc += 1
                        walk_ptr[room, 1] = n_wc
                        since = 0
                        for a in range(n_seg0 + c_len[best_e]):
                            cell = seg0[a] if a < n_seg0 else c_walk[best_e, a - n_seg0]
                            since += 1
                            if a == n_seg0 - 1 or (a >= n_seg0 and uncov[cell] > 0):
                                if record_targets:
                                    if n_t == n_rec:
                                        n_rec *= 2
                                        targets, tdist = _grow_targets(targets, tdist, n_t, n_rec)
                                    targets[n_t] = cell
                                    tdist[n_t] = dbest if a == n_seg0 - 1 else float(since)
                                    n_t += 1
                                since = 0
                            if n_path == cap:
                                cap = 2 * cap
                                p2 = np.empty(cap, dtype=np.int64)
                                p2[:n_path] = path[:n_path]
                                path = p2
                            heading = _move_dir(moves, offs, n_dirs, path[n_path - 1], cell)
                            path[n_path] = cell
                            n_path += 1
                            _cover_at(cell, W, k, covered, coverable, uncov, reach_mask, state, region, reg_left)
                        p = path[n_path - 1]
                        continue
                room_choice[room] = best_v
                room_cross[room] = _set_variant(best_v, room, room_ptr, room_cells, sink_ptr, sinks, home, homew, hd,
                                                moves, offs, n_dirs, region, w_axis, cm_axis, cross_mask, hk, hv)
                # cover the room with its plan: the searches are those of the plan's simulation (the same state
                # and arguments give the same choices), so its in-room part is replayed instead of searched again
                a0 = 0
                for i in range(sim_n[best_b]):
                    a1 = sim_ns[best_b, i]
                    if record_targets:
                        if n_t == n_rec:
                            n_rec *= 2
                            targets, tdist = _grow_targets(targets, tdist, n_t, n_rec)
                        targets[n_t] = sim_tg[best_b, i]
                        tdist[n_t] = sim_td[best_b, i]
                        n_t += 1
                    if n_path + a1 - a0 > cap:
                        cap = 2 * (n_path + a1 - a0)
                        p2 = np.empty(cap, dtype=np.int64)
                        p2[:n_path] = path[:n_path]
                        path = p2
                    for a in range(a0, a1):
                        path[n_path] = sim_cells[best_b, a]
                        n_path += 1
                        _cover_at(sim_cells[best_b, a], W, k, covered, coverable, uncov, reach_mask, state, region,
                                  reg_left)
                    a0 = a1
                    p = sim_tg[best_b, i]
                heading = sim_h[best_b]
                cur = room
                continue  # the room is covered: search on from its last target
        heading = heading2
        if record_targets:
            if n_t == n_rec:
                n_rec *= 2
                targets, tdist = _grow_targets(targets, tdist, n_t, n_rec)
            targets[n_t] = target
            tdist[n_t] = dbest
            n_t += 1
        if n_path + n_seg > cap:
            cap = 2 * (n_path + n_seg)
            p2 = np.empty(cap, dtype=np.int64)
            p2[:n_path] = path[:n_path]
            path = p2
        for a in range(n_seg):
            path[n_path] = seg[a]
            n_path += 1
            _cover_at(seg[a], W, k, covered, coverable, uncov, reach_mask, state, region, reg_left)
        p = target
        if policy == 1 and region[target] >= 0 and (plan_max == 0 or planned[region[target]]):
            if plan_max == 0 or plannable[region[target]]:
                cur = region[target]
    return path[:n_path], targets[:n_t], tdist[:n_t], covered, room_choice, walk_ptr, walk_cells[:n_wc]


@njit(cache=True)
def _room_pieces(cells, v, moves, offs, n_dirs, region, room, uncov, onst, mark, queue, tag, cell_r, cell_c, rmark,
                 cmark):
    """Pieces (4-connected components inside the room) of its uncovered cells, the dead ends (uncovered
    cells with at most one uncovered neighbour in the room, the walk's cell ``v`` counting as one) and the
    size of a greedy matching of their rows to their columns (each cell an edge): any matching is at most the
    fewest lines (rows or columns) holding all these cells (Koenig), so the rest of the walk, straight runs
    along such lines, needs at least that many runs, i.e. that many - 1 turns."""
    pieces = 0
    dead = 0
    match = 0
    for i in range(cells.shape[0]):
        u = cells[i]
        if uncov[u] == 0 or onst[u] > 0:
            continue
        r = cell_r[i]
        c = cell_c[i]
        if rmark[r] != tag and cmark[c] != tag:
            rmark[r] = tag
            cmark[c] = tag
            match += 1
        deg = 0
        b = moves[u]
        for kk in range(n_dirs):
            if (b >> kk) & 1:
                w = u + offs[kk]
                if w == v or (region[w] == room and uncov[w] > 0 and onst[w] == 0):
                    deg += 1
        if deg <= 1:
            dead += 1
        if mark[u] == tag:
            continue
        pieces += 1
        mark[u] = tag
        queue[0] = u
        head = 0
        tail = 1
        while head < tail:
            x = queue[head]
            head += 1
            b = moves[x]
            for kk in range(n_dirs):
                if (b >> kk) & 1:
                    w = x + offs[kk]
                    if region[w] == room and uncov[w] > 0 and onst[w] == 0 and mark[w] != tag:
                        mark[w] = tag
                        queue[tail] = w
                        tail += 1
    return pieces, dead, match


# 2**i mod 67 differs for every i < 64: the index of a one-bit mask
_BIT67 = np.zeros(67, dtype=np.int64)
for _i in range(64):
    _BIT67[pow(2, _i, 67)] = _i


@njit(cache=True)
def _room_pieces_bits(U, iv, nbm, lrow, lcol, m):
    """:func:`_room_pieces` on bit masks, for rooms of at most 62 cells (bit i = the room's cell i): ``U`` the
    uncovered cells not on the walk, ``iv`` the walk's cell, ``nbm[i]`` the room cells one legal move from cell
    i, ``lrow``/``lcol`` the cells' rows and columns relative to the room's corner. Same values, same order."""
    pieces = 0
    dead = 0
    match = 0
    rm = 0
    cm = 0
    for i in range(m):
        if not (U >> i) & 1:
            continue
        rb = 1 << lrow[i]
        cb = 1 << lcol[i]
        if (rm & rb) == 0 and (cm & cb) == 0:
            rm |= rb
            cm |= cb
            match += 1
        x = nbm[i] & U
        deg = (nbm[i] >> iv) & 1
        while x:
            x &= x - 1
            deg += 1
        if deg <= 1:
            dead += 1
    rest = U
    while rest:
        comp = rest & -rest
        front = comp
        while front:
            grow = 0
            f = front
            while f:
                low = f & -f
                grow |= nbm[_BIT67[low % 67]]
                f ^= low
            grow &= rest & ~comp
            comp |= grow
            front = grow
        rest &= ~comp
        pieces += 1
    return pieces, dead, match


@njit(cache=True)
def _room_dfs(moves, offs, n_dirs, region, room, cells, uncov, reach_mask, start, heading, n_left, max_rev,
              move_cost, budget, bound, slack, onst, mark, W):
    """Exact (branch and bound) fewest-cost walks covering the rest of ``room`` from ``start`` (arriving with
    ``heading``), cost = turns + ``move_cost`` x moves, one best walk per end state (cell, heading).

    A depth-first search over the walks inside the room (``cells``, the cells with ``region == room``) that
    cover its ``n_left`` uncovered cells (``uncov > 0``; ``start`` is already covered), moves tried straight
    on first. Steps onto covered cells (revisits) are allowed, at most ``max_rev`` of them, each one alone (the
    next step covers a new cell) and only from a cell with no uncovered neighbour at all (inside the room or
    not): so each new cell of the walk is a nearest uncovered cell from the one before, reached along a
    shortest path (1 move, or 2 around a covered cell), the paper's target rule. So the rest of a walk is at
    most r + 1 chains of new cells (r = revisits left), and a branch is cut when the room's uncovered cells
    fall into more than r + 1 pieces or have more than 2 (r + 1) dead ends (cells with at most one uncovered
    neighbour: each ends a chain), or when its cost plus ``move_cost`` per cell still uncovered exceeds the
    best complete walk found + ``slack`` (end states within ``slack`` of the best are all kept, for the
    transit after the room to decide). Unless ``budget`` (search nodes) runs out the result is exact for this
    walk model: the minimum over all such walks, per end state, for costs within ``slack`` of the optimum.
    ``onst`` and ``mark`` are zero int arrays over all cells (scratch, left as found).

    Returns (n_cand, cand_state, cand_cost, walks, walk_len, exhausted): the end states (cell * n_dirs +
    heading of the last move) with a walk, their costs, the walks (cells after ``start``, one row per end
    state) and whether the budget ran out.
    """
    L = n_left + max_rev + 2
    pc = np.empty(L, dtype=np.int64)
    ph = np.empty(L, dtype=np.int64)
    pk = np.empty(L, dtype=np.int64)
    pnew = np.zeros(L, dtype=np.bool_)
    prev_ = np.zeros(L, dtype=np.bool_)
    punc = np.zeros(L, dtype=np.bool_)
    pcost = np.empty(L)
    queue = np.empty(cells.shape[0] + 1, dtype=np.int64)
    n_all = moves.shape[0]
    rmark = np.zeros(n_all // W + 1, dtype=np.int64)
    cell_r = cells // W  # rows and columns of the room's cells, once (not per search node)
    cell_c = cells - cell_r * W
    cmark = np.zeros(W, dtype=np.int64)
    tag = 0
    # rooms of <= 62 cells: the cuts on bit masks (mark[cell] = 1 + the cell's bit while the search runs)
    m = cells.shape[0]
    bits = m <= 62
    nbm = np.zeros(m, dtype=np.int64)
    lrow = cell_r - cell_r.min() if m > 0 else cell_r
    lcol = cell_c - cell_c.min() if m > 0 else cell_c
    u0 = 0  # the room's uncovered cells
    on = 0  # the room's cells on the walk (onst > 0)
    if bits:
        for i in range(m):
            mark[cells[i]] = i + 1
        for i in range(m):
            b = moves[cells[i]]
            for kk in range(n_dirs):
                if (b >> kk) & 1:
                    w = cells[i] + offs[kk]
                    if region[w] == room:
                        nbm[i] |= 1 << (mark[w] - 1)
            if uncov[cells[i]] > 0:
                u0 |= 1 << i
    slot = {}  # end state -> row of walks
    cap = 16
    walks = np.empty((cap, L), dtype=np.int64)
    wlen = np.zeros(cap, dtype=np.int64)
    scost = np.empty(cap)
    sstate = np.empty(cap, dtype=np.int64)
    n_slot = 0
    best = np.inf
    if n_left == 0:
        for i in range(m):
            mark[cells[i]] = 0
        return 0, sstate[:0], scost[:0], walks[:0], wlen[:0], False, 0
    depth = 0
    pc[0] = start
    ph[0] = heading
    pk[0] = 0
    pcost[0] = 0.0
    onst[start] += 1
    if bits:
        on |= 1 << (mark[start] - 1)
    rem = n_left
    revs = 0
    nodes = 0
    exhausted = False
    # does start have an uncovered neighbour?
    b = moves[start]
    has = False
    for kk in range(n_dirs):
        if (b >> kk) & 1:
            w = start + offs[kk]
            if reach_mask[w] and uncov[w] > 0 and onst[w] == 0:
                has = True
    punc[0] = has
    while depth >= 0:
        u = pc[depth]
        h = ph[depth]
        i = pk[depth]
        if i >= n_dirs:
            if depth == 0:
                break
            if pnew[depth]:
                rem += 1
            if prev_[depth]:
                revs -= 1
            onst[u] -= 1
            if bits and onst[u] == 0:
                on &= ~(1 << (mark[u] - 1))
            depth -= 1
            continue
        pk[depth] = i + 1
        if h < 0:
            kk = i
        elif i == 0:
            kk = h
        else:
            kk = i - 1 if i - 1 < h else i
        if not (moves[u] >> kk) & 1:
            continue
        v = u + offs[kk]
        if region[v] != room:
            continue
        new = uncov[v] > 0 and onst[v] == 0
        if not new:
            if revs >= max_rev or prev_[depth] or punc[depth]:
                continue
        cst = pcost[depth] + move_cost
        if h >= 0 and kk != h:
            cst += 1.0
        rem2 = rem - (1 if new else 0)
        if cst + move_cost * rem2 > bound + 1e-9:
            continue
        nodes += 1
        if nodes > budget:
            exhausted = True
            break
        if rem2 == 0:
            key = v * n_dirs + kk
            if key in slot:
                s = slot[key]
                if cst >= scost[s] - 1e-12:
                    continue
            else:
                if n_slot == cap:
                    cap *= 2
                    w2 = np.empty((cap, L), dtype=np.int64)
                    w2[:n_slot] = walks[:n_slot]
                    walks = w2
                    l2 = np.zeros(cap, dtype=np.int64)
                    l2[:n_slot] = wlen[:n_slot]
                    wlen = l2
                    c2 = np.empty(cap)
                    c2[:n_slot] = scost[:n_slot]
                    scost = c2
                    s2 = np.empty(cap, dtype=np.int64)
                    s2[:n_slot] = sstate[:n_slot]
                    sstate = s2
                s = n_slot
                slot[key] = s
                sstate[s] = key
                n_slot += 1
            scost[s] = cst
            for a in range(depth):
                walks[s, a] = pc[a + 1]
            walks[s, depth] = v
            wlen[s] = depth + 1
            if cst < best:
                best = cst
            continue
        r_left = max_rev - revs - (0 if new else 1)
        onst[v] += 1
        if bits:
            iv = mark[v] - 1
            on_before = on
            on |= 1 << iv
            pieces, dead, match = _room_pieces_bits(u0 & ~on, iv, nbm, lrow, lcol, m)
        else:
            tag += 1
            pieces, dead, match = _room_pieces(cells, v, moves, offs, n_dirs, region, room, uncov, onst, mark, queue,
                                               tag, cell_r, cell_c, rmark, cmark)
        if (pieces > r_left + 1 or dead > 2 * (r_left + 1)
                or cst + move_cost * rem2 + max(match - 1, 0) > bound + 1e-9):
            onst[v] -= 1
            if bits:
                on = on_before
            continue
        depth += 1
        pc[depth] = v
        ph[depth] = kk
        pk[depth] = 0
        pnew[depth] = new
        prev_[depth] = not new
        pcost[depth] = cst
        rem = rem2
        if not new:
            revs += 1
        b = moves[v]
        has = False
        for k2 in range(n_dirs):
            if (b >> k2) & 1:
                w = v + offs[k2]
                if reach_mask[w] and uncov[w] > 0 and onst[w] == 0:
                    has = True
                    break
        punc[depth] = has
    for d in range(depth + 1):
        onst[pc[d]] -= 1
    for i in range(cells.shape[0]):
        mark[cells[i]] = 0
    # keep the end states within slack of the best
    n_c = 0
    keep = np.zeros(n_slot, dtype=np.bool_)
    for s in range(n_slot):
        if scost[s] <= best + slack + 1e-9:
            keep[s] = True
            n_c += 1
    idx = np.flatnonzero(keep)
    return n_c, sstate[idx], scost[idx], walks[idx], wlen[idx], exhausted, nodes


@njit(cache=True)
def room_walks(moves, offs, n_dirs, region, room, cells, uncov, reach_mask, start, heading, n_left, max_rev,
               move_cost, budget, slack, onst, mark, W):
    """Iterative deepening over :func:`_room_dfs`: the cost bound starts at ``move_cost * n_left`` (no turn)
    and grows by one turn until a walk is found (so its cost c is the minimum), then one more search with the
    bound c + ``slack`` collects every end state within ``slack`` of it. Each search of a tight bound is
    small, so this is much faster than one search that tightens its bound as it goes. ``budget``: search
    nodes over all rounds; when it runs out the walks found so far are returned (``exhausted`` True).
    Returns :func:`_room_dfs`'s first six values and the nodes used."""
    used = 0
    extra = 0.0
    while True:
        bound = move_cost * n_left + extra
        n_c, st, sc, wk, wl, exh, nodes = _room_dfs(moves, offs, n_dirs, region, room, cells, uncov, reach_mask,
                                                    start, heading, n_left, max_rev, move_cost, budget - used,
                                                    bound, 0.0, onst, mark, W)
        used += nodes
        if n_c > 0 or exh or used >= budget or extra > 4.0 * n_left + 8.0:
            break
        extra += 1.0
    if n_c > 0 and slack > 0.0 and not exh and used < budget:
        best = sc.min()
        n2, st2, sc2, wk2, wl2, exh2, nodes = _room_dfs(moves, offs, n_dirs, region, room, cells, uncov, reach_mask,
                                                        start, heading, n_left, max_rev, move_cost, budget - used,
                                                        best + slack, slack, onst, mark, W)
        used += nodes
        if n2 > 0:
            return n2, st2, sc2, wk2, wl2, exh2, used
    return n_c, st, sc, wk, wl, exh, used


# the memo of exact room walks (room_walks_memo, made by incremental.walk_memo): one int64 array, [0] the next
# free word, [1] the number S of hash slots, [2 : 2 + S] the slots (entry offset + 1, 0 empty), [2 + S] the
# slots in use, [3 + S] the searches answered from the memo, [4 + S] the nodes of the searches not answered
# from it (the work done), then the entries:
# room, start, heading, n_left, n_sig, budget, used, exhausted, n_cand, L, signature, walk lengths, walks (n_cand x L)
_MEMO_HEAD = 10


@njit(cache=True)
def _walk_signature(moves, offs, n_dirs, region, room, cells, uncov, reach_mask, sig):
    """What :func:`room_walks` reads of the coverage state, as 0/1 flags in ``sig``: each room cell uncovered,
    then each move out of the room (in cell and move order) leading to an uncovered reachable cell. Returns
    the number of flags."""
    n = 0
    for i in range(cells.shape[0]):
        sig[n] = 1 if uncov[cells[i]] > 0 else 0
        n += 1
    for i in range(cells.shape[0]):
        u = cells[i]
        b = moves[u]
        for kk in range(n_dirs):
            if (b >> kk) & 1:
                w = u + offs[kk]
                if region[w] != room:
                    sig[n] = 1 if (reach_mask[w] and uncov[w] > 0) else 0
                    n += 1
    return n


@njit(cache=True)
def room_walks_memo(memo, moves, offs, n_dirs, region, room, cells, uncov, reach_mask, start, heading, n_left,
                    max_rev, move_cost, budget, slack, onst, mark, W):
    """:func:`room_walks` (its candidates ``n_cand``, ``walks``, ``walk_len`` and the nodes used), remembered in
    ``memo`` across the plans of one map (the portfolio's weightings and sinks, the splices' completions enter
    the same rooms from the same doors again). A walk depends only on the room, its entry cell and heading,
    ``n_left`` and the flags of :func:`_walk_signature`, all compared in full on a hit, and on the node
    ``budget``: a remembered search is reused for the same budget, or for any budget above the nodes it used if
    it was not cut short by its own (then the search runs the same way). So the answers, and the nodes charged
    to the caller's budget, are those of :func:`room_walks` itself. ``memo`` with no slots (``memo[1] == 0``):
    no memo. The memo never grows: when its words or half its slots are used, new searches are not kept."""
    m = cells.shape[0]
    sig = np.empty(m * (1 + n_dirs) + 1, dtype=np.int64)
    n_sig = _walk_signature(moves, offs, n_dirs, region, room, cells, uncov, reach_mask, sig)
    n_slots = memo[1]
    slot = -1
    if n_slots > 0:
        h = np.int64(1469598103934665603)
        for v in (room, start, heading, n_left):
            h = (h ^ v) * np.int64(1099511628211)
        for i in range(n_sig):
            h = (h ^ sig[i]) * np.int64(1099511628211)
        slot = (h & np.int64(0x7FFFFFFFFFFFFFFF)) % n_slots
        while memo[2 + slot] != 0:
            o = memo[2 + slot] - 1
            same = (memo[o] == room and memo[o + 1] == start and memo[o + 2] == heading and memo[o + 3] == n_left
                    and memo[o + 4] == n_sig)
            if same:
                for i in range(n_sig):
                    if memo[o + _MEMO_HEAD + i] != sig[i]:
                        same = False
                        break
            if same:
                b0, used, exh = memo[o + 5], memo[o + 6], memo[o + 7]
                if b0 == budget or (exh == 0 and used < b0 and used < budget):
                    n_c, L = memo[o + 8], memo[o + 9]
                    a = o + _MEMO_HEAD + n_sig
                    wl = memo[a : a + n_c].copy()
                    wk = memo[a + n_c : a + n_c + n_c * L].copy().reshape(n_c, L)
                    memo[3 + n_slots] += 1
                    return n_c, wk, wl, used
                break  # the same walk under another budget: searched again, the slot then holds the new one
            slot = (slot + 1) % n_slots
    n_c, _, _, wk, wl, exh, used = room_walks(moves, offs, n_dirs, region, room, cells, uncov, reach_mask, start,
                                              heading, n_left, max_rev, move_cost, budget, slack, onst, mark, W)
    if n_slots > 0:
        memo[4 + n_slots] += used
    if slot >= 0:
        L = wk.shape[1]
        o = memo[0]
        size = _MEMO_HEAD + n_sig + n_c + n_c * L
        fresh = memo[2 + slot] == 0
        if o + size <= memo.shape[0] and (not fresh or 2 * memo[2 + n_slots] < n_slots):
            head = (room, start, heading, n_left, n_sig, budget, used, 1 if exh else 0, n_c, L)
            for i in range(_MEMO_HEAD):
                memo[o + i] = head[i]
            memo[o + _MEMO_HEAD : o + _MEMO_HEAD + n_sig] = sig[:n_sig]
            a = o + _MEMO_HEAD + n_sig
            memo[a : a + n_c] = wl
            memo[a + n_c : a + n_c + n_c * L] = wk.reshape(-1)
            memo[0] = o + size
            memo[2 + slot] = o + 1
            if fresh:
                memo[2 + n_slots] += 1
    return n_c, wk, wl, used

