"""Shared pieces of tests/test_plan.py and tests/test_predict.py.

``MARS`` is the canonical mission (loaded from its file, never copied), ``V43``
the Table 4.3 design's ESLV on it, ``tiny`` the same mission with a small task
set, and ``RANDOM_TASKS`` hypothesis strategies for small random task sets.
"""

from __future__ import annotations

from hypothesis import strategies as st

from rovsim.model.evaluation import evaluate
from rovsim.io.mission import MISSIONS_DIR, load_mission
from rovsim.model.robot import named_design

RTOL = 1e-12  # float64 round-off of a handful of additions

MARS = load_mission(MISSIONS_DIR / "mars_viking1.toml")
V43 = evaluate(named_design("thesis-table-4.3"), MARS).eslv  # Table 4.3 design's ESLV [m/s]
T = MARS.tasks
R_OUT = T.first_site_distance + (T.sites_per_path - 1) * T.site_spacing  # start -> last site of a path [m]


def tiny(n_paths=2, sites=2, samples=2, spacing=400.0, first=400.0, t=600.0):
    """The Mars mission with a small task set (everything else canonical); lengths m, time s."""
    return MARS.replace(**{"tasks.n_paths": n_paths, "tasks.sites_per_path": sites, "tasks.samples_per_site": samples,
                           "tasks.site_spacing": spacing, "tasks.first_site_distance": first, "tasks.sample_time": t})


#: Small random task sets, team sizes 1..30 and ESLVs [m/s] for ``tiny(**...)`` plus r and eslv.
RANDOM_TASKS = dict(
    n_paths=st.integers(1, 8),
    sites=st.integers(1, 5),
    samples=st.integers(1, 3),
    spacing=st.floats(10.0, 2000.0),
    first=st.floats(10.0, 2000.0),
    t=st.sampled_from([0.0, 1.0, 600.0, 5000.0]),
    r=st.integers(1, 30),
    eslv=st.floats(0.05, 5.0),
)


def nominal_velocity(design, mission) -> float:
    """The design's nominal velocity v = k (2h + L) [m/s] (the velocity factor k of the mission's constants)."""
    return float(mission.constants.velocity_factor * (2.0 * design.h + design.L))


def plan_of_stops(mission, robots_stops, samples=2):
    """A TeamPlan of robots given as lists of site keys (path, index), each stop taking ``samples``."""
    from rovsim.planning.plan import RobotPlan, Stop, TeamPlan, sites_from_tasks

    sites = sites_from_tasks(mission)
    by = {s.key: s for s in sites}
    start = (mission.tasks.start_x, mission.tasks.start_y)
    robots = tuple(RobotPlan(i, tuple(Stop(by[k], samples) for k in ks), start) for i, ks in enumerate(robots_stops))
    return TeamPlan(robots, sites, start, False, "explicit", "test")
