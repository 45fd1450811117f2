"""The thesis's natural plans (§4.2): whole paths, one path each, two per path, serpentine shares.

Lengths in m, times in s, speeds in m/s.
"""

from __future__ import annotations


import numpy as np

from rovsim.planning.capabilities import plan_capable
from rovsim.planning.tasks import NATURAL_VARIANTS, PlanError, TeamPlan, plan_score, prepare

__all__ = ["natural_plan", "natural_routes", "serpentine", "chunk_routes"]


# ----------------------------------------------------------------------------
# Natural plans (§4.2)
# ----------------------------------------------------------------------------
def _whole_path_routes(geo, r, style, ret):
    """Whole paths per robot: contiguous groups in angular order, larger groups first."""
    q, rem = divmod(len(geo.paths), r)
    routes, k = [], 0
    for i in range(r):
        group = geo.paths[k : k + q + (1 if i < rem else 0)]
        k += len(group)
        nodes: list = []
        for j, p in enumerate(group):
            out = geo.path_nodes[p]
            if style == "crossover":  # out along even, cross at the outer end, in along odd, cross at the inner end
                nodes += out if j % 2 == 0 else out[::-1]
            else:  # out-and-back: drive out, sample on the way back; the last path outward unless returning
                nodes += out if (j == len(group) - 1 and not ret) else out[::-1]
        routes.append((nodes, [int(geo.need[n]) for n in nodes]))
    return routes


def serpentine(geo, first: int = 0, parity: int = 0) -> list:
    """Tour over every site: paths in angular order from ``first``, outward and inward alternately."""
    order = geo.paths[first:] + geo.paths[:first]
    tour: list = []
    for j, p in enumerate(order):
        tour += geo.path_nodes[p] if (j + parity) % 2 == 0 else geo.path_nodes[p][::-1]
    return tour


def chunk_routes(geo, tour, bounds, ret):
    """Routes for sample-unit chunks [bounds[k], bounds[k+1]) of ``tour``, each oriented to start nearer."""
    units = np.repeat(np.asarray(tour, dtype=int), geo.need[tour])
    routes = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        nodes, qty = [], []
        for u in units[a:b]:
            if nodes and nodes[-1] == u:
                qty[-1] += 1
            else:
                nodes.append(int(u))
                qty.append(1)
        if nodes and not ret and geo.Dz[0, nodes[-1]] < geo.Dz[0, nodes[0]]:
            nodes, qty = nodes[::-1], qty[::-1]
        routes.append((nodes, qty))
    return routes


def _equal_bounds(total: int, r: int) -> list:
    q, rem = divmod(total, r)
    sizes = [q + 1] * rem + [q] * (r - rem)
    return [0, *np.cumsum(sizes).tolist()]


def _split_samples_routes(geo):
    """r = 2 n_paths: both robots of a path visit every site outward, splitting its samples."""
    routes = []
    for p in geo.paths:
        nodes = geo.path_nodes[p]
        for half in (0, 1):
            q = [(int(geo.need[n]) + 1 - half) // 2 for n in nodes]
            keep = [(n, k) for n, k in zip(nodes, q) if k > 0]
            routes.append(([n for n, _ in keep], [k for _, k in keep]))
    return routes


def _natural_candidates(geo, r, variant, ret):
    """{variant name: routes} for ``variant`` (or every rule that applies to r when "auto")."""
    n_paths = len(geo.paths)
    W = int(geo.need.sum())
    if variant == "auto":
        if r < n_paths:
            wanted = ("out_and_back", "crossover")
        elif r == 2 * n_paths and int(geo.need[1:-1].min()) >= 2:
            wanted = ("serpentine", "split_samples")
        else:
            wanted = ("serpentine",)
    else:
        if variant not in NATURAL_VARIANTS:
            raise PlanError([("variant", f"{variant!r}; allowed: 'auto', " + ", ".join(repr(v) for v in NATURAL_VARIANTS))])
        if variant == "split_samples" and r != 2 * n_paths:
            raise PlanError([("variant", f"'split_samples' needs a team of 2 x n_paths = {2 * n_paths}, got {r}")])
        wanted = (variant,)
    out = {}
    for name in wanted:
        if name in ("out_and_back", "crossover"):
            routes = _whole_path_routes(geo, min(r, n_paths), name, ret)
        elif name == "split_samples":
            routes = _split_samples_routes(geo)
        else:
            routes = chunk_routes(geo, serpentine(geo), _equal_bounds(W, r), ret)
        routes += [([], [])] * (r - len(routes))
        label = name
        if name == "serpentine" and r == n_paths:
            label = "one_path_each"
        elif name == "serpentine" and r == 2 * n_paths:
            label = "split_sites"
        out[label] = routes
    return out


def natural_routes(geo, team, v, variant, ret):
    cands = _natural_candidates(geo, team, variant, ret)
    best = min(cands, key=lambda k: plan_score(geo, cands[k], v, ret))
    return best, cands[best]


def natural_plan(tasks, team: int, eslv, *, variant: str = "auto", return_to_start: bool = False,
                 robot_types=None) -> TeamPlan:
    """The thesis's natural plan (§4.2) for a team of ``team`` robots.

    Parameters
    ----------
    tasks : Mission or rovsim.io.mission.Tasks
        The mission whose sites are planned.
    team : int
        Team size r >= 1.
    eslv : float or sequence of float
        ESLV of every robot [m/s] (Eq. 3.15), used to choose between variants
        by planned makespan (ties: shorter total distance).
    variant : str
        ``"auto"`` (the rule for r below) or one of :data:`NATURAL_VARIANTS`.
    return_to_start : bool
        Add a last leg back to the start (default False: robots stay out).
    robot_types : sequence of rovsim.io.team_types.RobotType, optional
        A mixed team: the type of every robot; only robots that can core get
        stops, and the natural plan is that of the team of those robots
        (:func:`rovsim.planning.capabilities.plan_capable`).  None: every robot can core.

    Notes
    -----
    ``"auto"``: r < n_paths: whole paths per robot (contiguous groups,
    ceil/floor of n_paths / r each), either ``"out_and_back"`` (drive out,
    sample on the way back, the last path sampled outward) or ``"crossover"``
    (out along one path, cross at the outer end to the neighbour, back in,
    cross at the inner end...), whichever has the smaller makespan.  Otherwise
    the serpentine tour (path 0 out, path 1 in, path 2 out, ...) is cut into r
    contiguous chunks of equal sample count (differing by at most one sample),
    each driven from its end nearer the start.  For r = n_paths this is one
    path each; for r = 2 n_paths it is two robots per path splitting the sites
    (``"split_sites"``), compared with ``"split_samples"`` (both robots visit
    every site and take half its samples).
    """
    if robot_types is not None:
        return plan_capable(natural_plan, tasks, team, eslv, robot_types, variant=variant, return_to_start=return_to_start)
    team, geo, v = prepare(tasks, team, eslv)
    name, routes = natural_routes(geo, team, v, variant, return_to_start)
    return geo.to_plan(routes, return_to_start, "natural", name, v)
