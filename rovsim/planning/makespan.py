"""The makespan planner: an exact min-max partition of serpentine tours, then local search with kicks.

Lengths in m, times in s, speeds in m/s.
"""

from __future__ import annotations


import numpy as np

from rovsim.planning.capabilities import plan_capable
from rovsim.planning.natural import chunk_routes, natural_routes, serpentine
from rovsim.planning.tasks import PlanError, TeamPlan, plan_score, prepare

__all__ = ["makespan_plan"]


# ----------------------------------------------------------------------------
# Makespan planner: exact min-max partition of serpentine tours (construction)
# ----------------------------------------------------------------------------
def _dp_partition(geo, tour, v, ret):
    """Optimal split of ``tour`` (in sample units) into <= r contiguous chunks minimising the makespan.

    Chunk [i, j) costs (approach + along-tour distance) / v_k + sampling, the
    approach being the nearer end (or both ends when returning).  Dynamic
    programme over robots: f_k(j) = min(f_{k-1}(j), min_i max(f_{k-1}(i), T_k(i, j))).
    """
    units = np.repeat(np.asarray(tour, dtype=int), geo.need[tour])
    n = len(units)
    r = min(len(v), n)  # more robots than samples: the rest stay idle
    cum = np.concatenate([[0.0], np.cumsum(geo.Dz[units[:-1], units[1:]])])
    app = geo.Dz[0, units]
    S = np.concatenate([[0.0], np.cumsum(geo.tsamp[units])])
    appr = (app[:, None] + app[None, :]) if ret else np.minimum(app[:, None], app[None, :])
    dist = cum[None, :] - cum[:, None] + appr  # [first unit i, last unit l]
    dist[np.tril_indices(n, -1)] = np.inf
    samp = S[None, 1:] - S[:-1, None]
    f = np.full(n + 1, np.inf)
    f[0] = 0.0
    back = np.full((r, n + 1), -1, dtype=int)
    cols = np.arange(n)
    Tk, vk = None, None
    for k in range(r):
        if v[k] != vk:
            Tk, vk = dist / v[k] + samp, v[k]
        cand = np.maximum(f[:n, None], Tk)
        arg = cand.argmin(axis=0)
        g = cand[arg, cols]
        better = g < f[1:]
        f[1:] = np.where(better, g, f[1:])
        back[k, 1:][better] = arg[better]
    bounds_by_robot = [None] * r
    j = n
    for k in range(r - 1, -1, -1):
        i = back[k, j]
        if i >= 0:
            bounds_by_robot[k] = (i, j)
            j = i
    routes = []
    for b in bounds_by_robot:
        routes += chunk_routes(geo, tour, list(b), ret) if b else [([], [])]
    return routes + [([], [])] * (len(v) - r)


# ----------------------------------------------------------------------------
# Local search
# ----------------------------------------------------------------------------
class _LocalSearch:
    """Improve the critical (last-finishing) robot: 2-opt and or-opt in its route,
    and moves of whole stops or some samples to other robots."""

    def __init__(self, geo, routes, v, ret):
        self.g, self.v, self.ret = geo, np.asarray(v, float), ret
        self.nodes = [list(n) for n, _ in routes]
        self.qty = [list(q) for _, q in routes]
        self.r = len(routes)
        self.member = np.zeros((self.r, geo.E + 1), dtype=bool)
        for b, nodes in enumerate(self.nodes):
            self.member[b, nodes] = True
        self.dist = np.array([geo.route_dist(n, ret) for n in self.nodes])
        self.samp = np.array([float(np.dot(q, geo.tsamp[n])) if n else 0.0 for n, q in zip(self.nodes, self.qty)])

    def routes(self):
        return [(list(n), list(q)) for n, q in zip(self.nodes, self.qty)]

    def times(self):
        return self.dist / self.v + self.samp

    def _refresh(self, b):
        self.dist[b] = self.g.route_dist(self.nodes[b], self.ret)
        self.samp[b] = float(np.dot(self.qty[b], self.g.tsamp[self.nodes[b]])) if self.nodes[b] else 0.0
        self.member[b] = False
        self.member[b, self.nodes[b]] = True

    def _seq(self, b):
        return np.array([0, *self.nodes[b], self.g.end(self.ret)])

    def two_opt(self, a, tol) -> bool:
        """Best segment reversal of route a (Euclidean distances are symmetric)."""
        P, Dz = self._seq(a), self.g.Dz
        m = len(P) - 2
        if m < 2:
            return False
        x, y, z = P[:m], P[1 : m + 1], P[2 : m + 2]  # p[i-1], p[i], p[i+1] for i = 1..m
        delta = Dz[x[:, None], y[None, :]] + Dz[y[:, None], z[None, :]] - Dz[x, y][:, None] - Dz[y, z][None, :]
        delta[np.tril_indices(m)] = 0.0
        i, j = np.unravel_index(int(delta.argmin()), delta.shape)
        if delta[i, j] >= -tol:
            return False
        self.nodes[a][i : j + 1] = self.nodes[a][i : j + 1][::-1]
        self.qty[a][i : j + 1] = self.qty[a][i : j + 1][::-1]
        self._refresh(a)
        return True

    def or_opt(self, a, tol) -> bool:
        """Best move of a run of 1-3 stops elsewhere in route a, either orientation."""
        Dz, nodes = self.g.Dz, self.nodes[a]
        m = len(nodes)
        best = (-tol, None)
        for L in (1, 2, 3):
            for i in range(0, m - L + 1):
                seg = nodes[i : i + L]
                rest = nodes[:i] + nodes[i + L :]
                P = np.array([0, *nodes, self.g.end(self.ret)])
                gain = Dz[P[i], P[i + 1]] + Dz[P[i + L], P[i + L + 1]] - Dz[P[i], P[i + L + 1]]
                R = np.array([0, *rest, self.g.end(self.ret)])
                u, w = R[:-1], R[1:]
                for rev in (False, True):
                    s0, s1 = (seg[-1], seg[0]) if rev else (seg[0], seg[-1])
                    cost = Dz[u, s0] + Dz[s1, w] - Dz[u, w] - gain
                    cost[i] = np.inf  # putting it back where it was
                    k = int(cost.argmin())
                    if cost[k] < best[0]:
                        best = (cost[k], (i, L, k, rev))
        if best[1] is None:
            return False
        i, L, k, rev = best[1]
        seg_n, seg_q = nodes[i : i + L], self.qty[a][i : i + L]
        if rev:
            seg_n, seg_q = seg_n[::-1], seg_q[::-1]
        rest_n = nodes[:i] + nodes[i + L :]
        rest_q = self.qty[a][:i] + self.qty[a][i + L :]
        self.nodes[a] = rest_n[:k] + seg_n + rest_n[k:]
        self.qty[a] = rest_q[:k] + seg_q + rest_q[k:]
        self._refresh(a)
        return True

    def _insertion(self):
        """Edge arrays of every route, grouped by robot (for vectorised cheapest insertion)."""
        U, W, starts = [], [], []
        for b in range(self.r):
            P = self._seq(b)
            starts.append(sum(len(x) for x in U))
            U.append(P[:-1])
            W.append(P[1:])
        return np.concatenate(U), np.concatenate(W), np.array(starts)

    def transfer(self, a, T, tol) -> bool:
        """Best move of a whole stop, or of some of its samples, from robot a to another robot."""
        if self.r < 2 or not self.nodes[a]:
            return False
        Dz, tsamp = self.g.Dz, self.g.tsamp
        U, W, starts = self._insertion()
        P = self._seq(a)
        gains = Dz[P[:-2], P[1:-1]] + Dz[P[1:-1], P[2:]] - Dz[P[:-2], P[2:]]
        best = (T[a] - tol, None)
        for idx, (s, q) in enumerate(zip(self.nodes[a], self.qty[a])):
            t = tsamp[s]
            ins = np.minimum.reduceat(Dz[U, s] + Dz[s, W] - Dz[U, W], starts)
            ins[self.member[:, s]] = 0.0
            ins[a] = np.inf
            extra = T + ins / self.v  # b's time with the visit, before sampling
            ta = (self.dist[a] - gains[idx]) / self.v[a] + self.samp[a] - q * t
            score = np.maximum(ta, extra + q * t)
            b = int(score.argmin())
            if score[b] < best[0]:
                best = (score[b], (idx, b, q))
            if q > 1 and t > 0:
                m_star = (T[a] - extra) / (2.0 * t)
                for m in (np.floor(m_star), np.ceil(m_star)):
                    m = np.clip(m, 1, q - 1)
                    score = np.maximum(T[a] - m * t, extra + m * t)
                    b = int(score.argmin())
                    if score[b] < best[0]:
                        best = (score[b], (idx, b, int(m[b])))
        if best[1] is None:
            return False
        idx, b, m = best[1]
        s = self.nodes[a][idx]
        if m == self.qty[a][idx]:
            del self.nodes[a][idx], self.qty[a][idx]
        else:
            self.qty[a][idx] -= m
        if self.member[b, s]:
            self.qty[b][self.nodes[b].index(s)] += m
        else:
            Pb = self._seq(b)
            k = int((Dz[Pb[:-1], s] + Dz[s, Pb[1:]] - Dz[Pb[:-1], Pb[1:]]).argmin())
            self.nodes[b].insert(k, s)
            self.qty[b].insert(k, m)
        self._refresh(a)
        self._refresh(b)
        return True

    def run(self, max_moves: int):
        for _ in range(max_moves):
            T = self.times()
            a = int(T.argmax())
            tol = 1e-12 * max(T[a], 1.0)
            if not (self.two_opt(a, tol) or self.transfer(a, T, tol) or self.or_opt(a, tol)):
                break
        return self.routes()

    def polish(self):
        """Shorten every robot's own route (2-opt, or-opt): no finish time grows."""
        for b in range(self.r):
            for _ in range(20 * (len(self.nodes[b]) + 1)):
                tol = 1e-12 * max(self.dist[b], 1.0)
                if not (self.two_opt(b, tol) or self.or_opt(b, tol)):
                    break
        return self.routes()

    def kick(self, rng, n_moves: int):
        """Random perturbation: move whole stops to random robots at their cheapest position."""
        for _ in range(n_moves):
            owners = [b for b in range(self.r) if self.nodes[b]]
            a = int(rng.choice(owners))
            b = int(rng.integers(self.r - 1))
            b += b >= a
            idx = int(rng.integers(len(self.nodes[a])))
            s, q = self.nodes[a].pop(idx), self.qty[a].pop(idx)
            if self.member[b, s]:
                self.qty[b][self.nodes[b].index(s)] += q
            else:
                Pb, Dz = self._seq(b), self.g.Dz
                k = int((Dz[Pb[:-1], s] + Dz[s, Pb[1:]] - Dz[Pb[:-1], Pb[1:]]).argmin())
                self.nodes[b].insert(k, s)
                self.qty[b].insert(k, q)
            self._refresh(a)
            self._refresh(b)


def makespan_plan(tasks, team: int, eslv, *, rng=None, return_to_start: bool = False,
                  restarts: int = 6, max_moves: int | None = None, robot_types=None) -> TeamPlan:
    """A plan minimising the planned makespan max_i(D_i / v_esl,i + S_i).

    Parameters
    ----------
    tasks : Mission or rovsim.io.mission.Tasks
    team : int
        Team size r >= 1.
    eslv : float or sequence of float
        ESLV of every robot [m/s] (Eq. 3.15); travel time of a leg is
        length / ESLV (Eq. 3.9).
    rng : int, numpy.random.Generator or None
        Seeds the perturbations of the iterated local search.
    return_to_start : bool
        Include a last leg back to the start in every robot's route.
    restarts : int
        Random perturbation + local search rounds after the first descent.
    max_moves : int, optional
        Cap on improving moves per descent (default 20 x (sites + r)).
    robot_types : sequence of rovsim.io.team_types.RobotType, optional
        A mixed team: the type of every robot.  Tasks go only to robots whose
        type can core (every task needs ``"core"``); the others get no stops
        (:func:`rovsim.planning.capabilities.plan_capable`).  None: the
        homogeneous team (every robot can core), exactly as before.

    Notes
    -----
    Construction: for four serpentine tours (starting outward or inward, at
    path 0 or 1) an exact dynamic programme cuts the tour, at sample
    granularity, into <= r contiguous chunks minimising the makespan.  Local
    search then repeatedly improves the last robot to finish: 2-opt and
    or-opt in its route, and moves of a whole stop or of some samples to
    another robot (cheapest insertion).  It starts from the best construction
    and from :func:`natural_plan`; the best result is kept, so the plan is
    never worse than the natural plan.  Same ``rng`` -> same plan.  A mixed
    team is planned as the team of its capable robots, each at its own ESLV;
    when every robot is capable the plan is the homogeneous one.
    """
    options = dict(rng=rng, return_to_start=return_to_start, restarts=restarts, max_moves=max_moves)
    if robot_types is not None:
        return plan_capable(_makespan_plan, tasks, team, eslv, robot_types, **options)
    return _makespan_plan(tasks, team, eslv, **options)


def _makespan_plan(tasks, team: int, eslv, *, rng=None, return_to_start: bool = False,
                   restarts: int = 6, max_moves: int | None = None) -> TeamPlan:
    """:func:`makespan_plan` of a team whose every robot can take samples."""
    team, geo, v = prepare(tasks, team, eslv)
    gen = np.random.default_rng(rng)
    restarts = int(restarts)
    if restarts < 0:
        raise PlanError([("restarts", f"{restarts!r}: must be an integer >= 0")])
    moves = int(max_moves) if max_moves is not None else 20 * (len(geo.sites) + team)
    ret = return_to_start
    nat_name, nat = natural_routes(geo, team, v, "auto", ret)
    tours = [serpentine(geo, first % len(geo.paths), parity) for first in (0, 1) for parity in (0, 1)]
    built = min((_dp_partition(geo, t, v, ret) for t in tours), key=lambda rt: plan_score(geo, rt, v, ret))
    results = [("natural+search", _LocalSearch(geo, nat, v, ret).run(moves)),
               ("partition+search", _LocalSearch(geo, built, v, ret).run(moves))]
    best_name, best = min(results, key=lambda nr: plan_score(geo, nr[1], v, ret))
    for _ in range(restarts):
        ls = _LocalSearch(geo, best, v, ret)
        if sum(len(n) for n in ls.nodes) == 0 or team < 2:
            break
        ls.kick(gen, max(1, len(geo.sites) // (10 * team) + 1))
        cand = ls.run(moves)
        if plan_score(geo, cand, v, ret) < plan_score(geo, best, v, ret):
            best_name, best = best_name.split("+")[0] + "+search+kick", cand
    best = _LocalSearch(geo, best, v, ret).polish()
    plan = geo.to_plan(best, ret, "makespan", best_name, v)
    natural = geo.to_plan(nat, ret, "makespan", f"natural:{nat_name}", v)
    # Guarantee on the plans' own arithmetic (the search used a distance matrix).
    return plan if plan.makespan(v) <= natural.makespan(v) else natural
