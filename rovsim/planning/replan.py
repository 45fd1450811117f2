"""Re-planning after a robot fails: its lost stops shared among the survivors by the makespan criterion.

:func:`replan_orphans` is the makespan planner's criterion (:func:`rovsim.planning.makespan.makespan_plan`:
minimise max_b planned finish) applied to the tasks a failed robot leaves
behind.  Each survivor b first finishes its own route; it is then free at its
route's end point p_b at the planned time R_b, and the orphaned stops are
appended to the survivors' routes so as to minimise

    max_b  R_b + D_b / v_b + S_b        (Eq. 3.9 travel time plus sampling)

where D_b is the length of the appended tail from p_b and S_b its sampling
time.  Construction: regret insertion -- repeatedly, the stop whose best survivor
(the earliest resulting finish, at its cheapest tail position) beats its
second best by most is inserted there (one survivor: farthest insertion);
local search then moves whole stops from the critical survivor to another
while the makespan falls, and 2-opt shortens each tail.

Appending (rather than re-planning every remaining stop) keeps every
survivor's own route as it was, so re-planning never takes fewer samples
than the no-replanning baseline on the same random streams.

The whole search runs as one numba kernel (:func:`_replan`): a re-planning
event costs tens of microseconds, so failures barely add to a run's time.
``tests/_replan_reference.py`` keeps the plain numpy version it was ported
from; the tests check that both give the same tails on random cases.

Units: positions [m], times [s], speeds [m/s].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from rovsim.planning.tasks import PlanError, Stop

__all__ = ["Survivor", "replan_orphans", "merge_stops"]


@dataclass(frozen=True)
class Survivor:
    """A robot that can take more work.

    Attributes
    ----------
    robot : int
    x, y : float
        Where its own route ends (or where it stands, if idle) [m].
    ready : float
        Planned time at which it is free there [s].
    speed : float
        Planned speed, the ESLV (halved after a partial failure) [m/s].
    """

    robot: int
    x: float
    y: float
    ready: float
    speed: float


def merge_stops(stops) -> list:
    """The stops with the samples of a site summed into its first occurrence (order kept)."""
    out, where = [], {}
    for s in stops:
        k = s.site.key
        if k in where:
            i = where[k]
            out[i] = Stop(out[i].site, out[i].samples + s.samples)
        else:
            where[k] = len(out)
            out.append(s)
    return out


@njit(cache=True)
def _sum(a):
    """Σ a, summed as numpy does (pairwise, 8-way unrolled), so that results match numpy's to the bit."""
    n = a.size
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[i]
        return res
    if n <= 128:
        r = a[:8].copy()
        i = 8
        while i < n - (n % 8):
            for j in range(8):
                r[j] += a[i + j]
            i += 8
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
        while i < n:
            res += a[i]
            i += 1
        return res
    n2 = n // 2
    n2 -= n2 % 8
    return _sum(a[:n2]) + _sum(a[n2:])


@njit(cache=True)
def _finish(b, tail, L, Ds, Dz, samp, R, v):
    """Planned finish of survivor b with the open tail ``tail[:L]`` (stop indices) [s]."""
    if L == 0:
        return R[b]
    legs = np.empty(L - 1)
    st = np.empty(L)
    for k in range(L - 1):
        legs[k] = Dz[tail[k], tail[k + 1]]
    for k in range(L):
        st[k] = samp[tail[k]]
    return R[b] + (Ds[b, tail[0]] + _sum(legs)) / v[b] + _sum(st)


@njit(cache=True)
def _insertion(b, tail, L, i, Ds, Dz):
    """(extra distance [m], position) of the cheapest place for stop i in survivor b's open tail."""
    if L == 0:
        return Ds[b, i], 0
    best = Ds[b, i] + Dz[i, tail[0]] - Ds[b, tail[0]]  # before the first stop
    k = 0
    for q in range(1, L):  # between consecutive stops
        c = Dz[tail[q - 1], i] + Dz[i, tail[q]] - Dz[tail[q - 1], tail[q]]
        if c < best:
            best, k = c, q
    c = Dz[tail[L - 1], i]  # after the last
    if c < best:
        best, k = c, L
    return best, k


@njit(cache=True)
def _insert(tails, lens, b, k, i):
    for q in range(lens[b], k, -1):
        tails[b, q] = tails[b, q - 1]
    tails[b, k] = i
    lens[b] += 1


@njit(cache=True)
def _two_opt(b, tails, lens, Ds, Dz, max_passes):
    """Best segment reversal of tail b until none shortens it (open path: start = the survivor, free end)."""
    t = tails[b]
    m = lens[b]
    for _ in range(max_passes):
        if m < 2:
            break
        n = m + 2  # node 0: the survivor, 1..m: the tail, m+1: a free end at distance 0
        M = np.zeros((n, n))
        for p in range(1, m + 1):
            M[0, p] = Ds[b, t[p - 1]]
            M[p, 0] = Ds[b, t[p - 1]]
            for q in range(1, m + 1):
                M[p, q] = Dz[t[p - 1], t[q - 1]]
        # reversing positions i..j: (x_i, y_i) and (y_j, z_j) become (x_i, y_j), (y_i, z_j); x = i, y = i+1, z = i+2
        best, bi, bj = 0.0, 0, 0
        for i in range(m):
            for j in range(m):
                d = 0.0 if j <= i else M[i, j + 1] + M[i + 1, j + 2] - M[i, i + 1] - M[j + 1, j + 2]
                if d < best:
                    best, bi, bj = d, i, j
        if best >= -1e-9:
            break
        lo, hi = bi, bj
        while lo < hi:
            t[lo], t[hi] = t[hi], t[lo]
            lo += 1
            hi -= 1


@njit(cache=True)
def _replan(Ds, Dz, samp, R, v, max_moves):
    """Regret insertion, transfer moves off the critical survivor, then 2-opt (see :func:`replan_orphans`).

    Ds[b, i]: survivor b -> stop i, Dz[i, j]: stop -> stop [m]; samp [s]; R: ready times [s]; v: speeds [m/s].
    Returns (tails, lens): survivor b's tail is tails[b, :lens[b]] (stop indices in driving order).
    """
    m, n = Ds.shape
    tails = np.full((m, n), -1, np.int64)
    lens = np.zeros(m, np.int64)
    F = R.copy()
    extra = np.empty((n, m))
    pos = np.zeros((n, m), np.int64)
    for i in range(n):
        for b in range(m):
            extra[i, b] = Ds[b, i]
    left = np.arange(n)
    nl = n
    while nl > 0:
        # regret insertion: the stop that loses most by not going to its best survivor goes first
        # (ties: the larger extra distance, then the lower index; with one survivor: farthest insertion)
        pick, pick_b, best_r, best_e = -1, -1, 0.0, 0.0
        for k in range(nl):
            i = left[k]
            m1, m2, bb = np.inf, np.inf, 0
            for b in range(m):
                f = F[b] + extra[i, b] / v[b] + samp[i]
                if f < m1:
                    m2, m1, bb = m1, f, b
                elif f < m2:
                    m2 = f
            r = m2 - m1 if m > 1 else 0.0
            e = extra[i, bb]
            if pick < 0 or r > best_r or (r == best_r and e > best_e):
                pick, pick_b, best_r, best_e = k, bb, r, e
        i, b = left[pick], pick_b
        _insert(tails, lens, b, pos[i, b], i)
        F[b] = _finish(b, tails[b], lens[b], Ds, Dz, samp, R, v)
        for k in range(pick, nl - 1):
            left[k] = left[k + 1]
        nl -= 1
        for k in range(nl):
            j = left[k]
            extra[j, b], pos[j, b] = _insertion(b, tails[b], lens[b], j, Ds, Dz)
    if m >= 2:
        work = np.empty(n, np.int64)
        for _ in range(max_moves):
            a = 0
            for b in range(1, m):
                if F[b] > F[a]:
                    a = b
            La = lens[a]
            if La == 0:
                break
            # every move (stop idx of a's tail -> survivor b at its cheapest place) scored at once; the first of
            # the lowest scores in (idx, b) order
            best, bidx, bb, bk = np.inf, 0, 0, 0
            for idx in range(La):
                q = 0
                for k in range(La):
                    if k != idx:
                        work[q] = tails[a, k]
                        q += 1
                fa = _finish(a, work, La - 1, Ds, Dz, samp, R, v)
                i = tails[a, idx]
                for b in range(m):
                    if b == a:
                        continue
                    ex, k = _insertion(b, tails[b], lens[b], i, Ds, Dz)
                    sc = max(fa, F[b] + ex / v[b] + samp[i])
                    if sc < best:
                        best, bidx, bb, bk = sc, idx, b, k
            if not best < F[a] - 1e-9 * max(F[a], 1.0):
                break
            i = tails[a, bidx]
            for k in range(bidx, La - 1):
                tails[a, k] = tails[a, k + 1]
            tails[a, La - 1] = -1
            lens[a] -= 1
            _insert(tails, lens, bb, bk, i)
            F[a] = _finish(a, tails[a], lens[a], Ds, Dz, samp, R, v)
            F[bb] = _finish(bb, tails[bb], lens[bb], Ds, Dz, samp, R, v)
    for b in range(m):
        _two_opt(b, tails, lens, Ds, Dz, 1000)
    return tails, lens


def replan_orphans(orphans, survivors, max_moves: int | None = None) -> dict:
    """Share the orphaned stops among the survivors (appended to their routes) minimising the planned makespan.

    Parameters
    ----------
    orphans : sequence of rovsim.planning.tasks.Stop
        What the failed robot(s) did not do (the samples of one site may
        come in several stops; they are merged).
    survivors : sequence of Survivor
    max_moves : int, optional
        Cap on improving transfer moves (default 20 x (stops + survivors)).

    Returns
    -------
    dict
        robot -> tuple of Stop appended to its route, in driving order
        (survivors that get nothing are left out).
    """
    stops = merge_stops(orphans)
    survivors = list(survivors)
    if not stops:
        return {}
    if not survivors:
        raise PlanError([("survivors", "re-planning needs at least one surviving robot")])
    if any(not (b.speed > 0 and np.isfinite(b.speed)) for b in survivors):
        raise PlanError([("survivors", "every survivor's planned speed must be finite and > 0 m/s")])
    xy = np.array([(s.x, s.y) for s in stops], float).reshape(-1, 2)
    st = np.array([(b.x, b.y) for b in survivors], float).reshape(-1, 2)
    Ds = np.hypot(st[:, None, 0] - xy[None, :, 0], st[:, None, 1] - xy[None, :, 1])  # survivor -> stop [m]
    Dz = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])  # stop -> stop [m]
    samp = np.array([s.sampling_time for s in stops], float)
    R = np.array([b.ready for b in survivors], float)
    v = np.array([b.speed for b in survivors], float)
    moves = int(max_moves) if max_moves is not None else 20 * (len(stops) + len(survivors))
    tails, lens = _replan(Ds, Dz, samp, R, v, moves)
    return {survivors[b].robot: tuple(stops[int(i)] for i in tails[b, :lens[b]])
            for b in range(len(survivors)) if lens[b]}
