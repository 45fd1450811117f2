"""The re-planner as first written, in numpy (the reference for tests/test_failures.py).

rovsim.planning.replan runs the same algorithm (regret insertion, transfer moves off the
critical survivor, 2-opt) as one numba kernel; this plain numpy version, kept verbatim
from before the port, is the independent implementation it is checked against.
"""

from __future__ import annotations

import numpy as np

from rovsim.planning.replan import merge_stops


class Tails:
    def __init__(self, survivors, stops):
        self.n, self.m = len(stops), len(survivors)
        xy = np.array([(s.x, s.y) for s in stops], float).reshape(-1, 2)
        st = np.array([(b.x, b.y) for b in survivors], float).reshape(-1, 2)
        self.Ds = np.hypot(st[:, None, 0] - xy[None, :, 0], st[:, None, 1] - xy[None, :, 1])  # survivor -> stop
        self.Dz = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])  # stop -> stop
        self.samp = np.array([s.sampling_time for s in stops], float)
        self.R = np.array([b.ready for b in survivors], float)
        self.v = np.array([b.speed for b in survivors], float)
        self.tails = [[] for _ in range(self.m)]

    def dist(self, b, tail=None) -> float:
        t = self.tails[b] if tail is None else tail
        if not t:
            return 0.0
        return float(self.Ds[b, t[0]] + self.Dz[t[:-1], t[1:]].sum())

    def finish(self, b, tail=None) -> float:
        t = self.tails[b] if tail is None else tail
        return float(self.R[b] + self.dist(b, t) / self.v[b] + self.samp[t].sum()) if t else float(self.R[b])

    def insertions(self, b, items) -> tuple:
        """(extra distance, position) of the cheapest place in tail b for each stop of ``items`` (open path)."""
        items = np.asarray(items, dtype=int)
        t = self.tails[b]
        if not t:
            return self.Ds[b, items].astype(float), np.zeros(items.size, dtype=int)
        tt = np.array(t)
        C = np.empty((len(t) + 1, items.size))
        C[0] = self.Ds[b, items] + self.Dz[items, tt[0]] - self.Ds[b, tt[0]]  # before the first stop
        if len(t) > 1:  # between consecutive stops
            C[1:-1] = (self.Dz[tt[:-1, None], items[None, :]] + self.Dz[items[None, :], tt[1:, None]]
                       - self.Dz[tt[:-1], tt[1:]][:, None])
        C[-1] = self.Dz[tt[-1], items]  # after the last
        k = C.argmin(axis=0)
        return C[k, np.arange(items.size)], k

    def two_opt(self, b, max_passes: int = 1000) -> None:
        """Best segment reversal of tail b until none shortens it (open path: start = the survivor, free end)."""
        t = self.tails[b]
        for _ in range(max_passes):
            m = len(t)
            if m < 2:
                break
            n = m + 2  # node 0: the survivor, 1..m: the tail, m+1: a free end at distance 0
            M = np.zeros((n, n))
            idx = np.array(t)
            M[0, 1:m + 1] = self.Ds[b, idx]
            M[1:m + 1, 0] = self.Ds[b, idx]
            M[1:m + 1, 1:m + 1] = self.Dz[idx[:, None], idx[None, :]]
            P = np.arange(n)
            x, y, z = P[:m], P[1:m + 1], P[2:m + 2]  # reversing positions i..j: (x_i, y_i) and (y_j, z_j) become (x_i, y_j), (y_i, z_j)
            delta = M[x[:, None], y[None, :]] + M[y[:, None], z[None, :]] - M[x, y][:, None] - M[y, z][None, :]
            delta[np.tril_indices(m)] = 0.0
            i, j = np.unravel_index(int(delta.argmin()), delta.shape)
            if delta[i, j] >= -1e-9:
                break
            t = t[:i] + t[i:j + 1][::-1] + t[j + 1:]
        self.tails[b] = t


def replan_orphans_reference(orphans, survivors, max_moves=None) -> dict:
    """Same contract as rovsim.planning.replan.replan_orphans (inputs assumed valid)."""
    stops = merge_stops(orphans)
    survivors = list(survivors)
    if not stops:
        return {}
    T = Tails(survivors, stops)
    F = T.R.copy()
    # regret insertion: the stop that loses most by not going to its best survivor goes first
    # (with one survivor: the stop farthest to insert, i.e. farthest insertion)
    left = np.arange(T.n)
    extra = np.empty((T.n, T.m))
    pos = np.zeros((T.n, T.m), dtype=int)
    for b in range(T.m):
        extra[:, b], pos[:, b] = T.insertions(b, left)
    while left.size:
        fin = F[None, :] + extra[left] / T.v[None, :] + T.samp[left, None]
        order = np.sort(fin, axis=1)
        regret = order[:, 1] - order[:, 0] if T.m > 1 else np.zeros(left.size)
        best_extra = extra[left, fin.argmin(axis=1)]
        pick = int(np.lexsort((-best_extra, -regret))[0])
        i, b = int(left[pick]), int(fin[pick].argmin())
        T.tails[b].insert(int(pos[i, b]), i)
        F[b] = T.finish(b)
        left = np.delete(left, pick)
        if left.size:
            extra[left, b], pos[left, b] = T.insertions(b, left)
    moves = int(max_moves) if max_moves is not None else 20 * (T.n + T.m)
    for _ in range(moves):
        a = int(F.argmax())
        if T.m < 2 or not T.tails[a]:
            break
        # every move (stop idx of a's tail -> survivor b at its cheapest place) scored at once; the first of the
        # lowest scores in (idx, b) order, as a scan that keeps the first strictly better move would pick
        tail_a = T.tails[a]
        items = np.array(tail_a, dtype=int)
        fa = np.array([T.finish(a, tail_a[:idx] + tail_a[idx + 1:]) for idx in range(len(tail_a))])
        score = np.full((items.size, T.m), np.inf)
        place = np.zeros((items.size, T.m), dtype=int)
        for b in range(T.m):
            if b == a:
                continue
            extra, place[:, b] = T.insertions(b, items)
            score[:, b] = np.maximum(fa, F[b] + extra / T.v[b] + T.samp[items])
        flat = int(score.argmin())
        idx, b = divmod(flat, T.m)
        if not score[idx, b] < F[a] - 1e-9 * max(F[a], 1.0):
            break
        k = int(place[idx, b])
        i = T.tails[a].pop(idx)
        T.tails[b].insert(k, i)
        F[a], F[b] = T.finish(a), T.finish(b)
    for b in range(T.m):
        T.two_opt(b)
    return {survivors[b].robot: tuple(stops[i] for i in T.tails[b]) for b in range(T.m) if T.tails[b]}
