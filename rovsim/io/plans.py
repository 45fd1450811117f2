"""Explicit team plans of a mission file (``[[plans]]``), validated and stored as plain data.

A mission may carry plans written by hand, one table per team size::

    [[plans]]
    team = 2
    name = "halves"
    robots = [["0:0-29", "1:0-29", "2:0-29", "3:0-29"],
              ["4:0-29", "5:0-29", "6:0-29", "7:0-29"]]

A stop is ``"path:site[:samples]"``, a run of sites ``"path:first-last[:samples]"``
(a descending run goes inward), all 0-based; samples default to every sample
the site requires.  The loader checks every plan completely against the
mission's ``[tasks]`` (known keys, team size, one list of stops per robot,
indices in range, every site sampled exactly ``samples_per_site`` times in
total) and reports every problem together with the rest of the file's.

``Mission.plans`` holds the result as plain tuples, one per plan, in file order::

    (team, name, robots)
    team   : int    team size r the plan is for (each team at most once)
    name   : str    the plan's name ("" when the file gives none)
    robots : tuple  r tuples, robot i's ordered stops as (path, site, samples) int triples

The planning layer turns them into plan objects
(:func:`rovsim.planning.explicit.explicit_plans`); this module only reads and
writes the file's syntax.
"""

from __future__ import annotations

import re

__all__ = ["PLAN_KEYS", "read_plans", "plans_to_raw", "check_plan_data"]

#: Keys of one ``[[plans]]`` table (``types``, the robot type of every robot, is read by
#: :func:`rovsim.io.team_types.read_plan_types`).
PLAN_KEYS = ("team", "name", "robots", "types")

_STOP = re.compile(r"^\s*(\d+)\s*:\s*(\d+)(?:\s*-\s*(\d+))?(?:\s*:\s*(\d+))?\s*$")


def plans_to_raw(plans) -> list[dict]:
    """Plain plan tuples ``(team, name, robots)`` written back as the file's ``[[plans]]`` tables."""
    return [{"team": team, "name": name, "robots": [[f"{p}:{s}:{q}" for p, s, q in stops] for stops in robots]}
            for team, name, robots in plans]


def check_plan_data(plans) -> list[tuple[str, str]]:
    """Problems of the shape of plain plan data (what ``Mission.replace(plans=...)`` takes), before it is validated.

    ``plans`` must be a tuple or list of ``(team, name, robots)`` triples with
    ``robots`` a sequence of per-robot sequences of ``(path, site, samples)``
    integer triples.  The values themselves are checked by :func:`read_plans`
    once the data is written back as ``[[plans]]`` tables.  Returns
    ``(field, message)`` pairs, empty when the shape is right.
    """
    allowed = "must be a tuple of (team, name, robots) plain tuples, robots a tuple of (path, site, samples) per robot"
    if not isinstance(plans, (tuple, list)):
        return [("plans", f"{plans!r} {allowed}")]
    problems = []
    for k, plan in enumerate(plans):
        ok = isinstance(plan, (tuple, list)) and len(plan) == 3 and isinstance(plan[2], (tuple, list)) and all(
            isinstance(stops, (tuple, list)) and all(isinstance(st, (tuple, list)) and len(st) == 3 for st in stops)
            for stops in plan[2])
        if not ok:
            problems.append((f"plans[{k}]", f"{plan!r} {allowed}"))
    return problems


def read_plans(raw, tasks: dict | None, problems: list) -> tuple:
    """Validate the file's ``[[plans]]`` against the (already read) tasks; every sample exactly once.

    Parameters
    ----------
    raw : list of dict or None
        The TOML-decoded ``plans`` array (None: the file has none).
    tasks : dict or None
        The validated ``[tasks]`` values (None when that section is itself
        invalid: then only the plans' own shape is checked).
    problems : list
        ``(field, message)`` pairs; every problem found is appended.

    Returns
    -------
    tuple
        The valid plans as plain ``(team, name, robots)`` tuples (see the
        module docstring), in file order.
    """
    if raw is None:
        return ()
    if not isinstance(raw, list) or not all(isinstance(p, dict) for p in raw):
        problems.append(("plans", "must be an array of tables, written [[plans]] with team = R and robots = [[...], ...]"))
        return ()
    out, seen = [], {}
    for k, plan in enumerate(raw):
        where = f"plans[{k}]"
        bad = len(problems)
        for key in plan:
            if key not in PLAN_KEYS:
                problems.append((f"{where}.{key}", f"unknown key {key!r} (allowed: {', '.join(PLAN_KEYS)})"))
        team, name, robots = plan.get("team"), plan.get("name", ""), plan.get("robots")
        if isinstance(team, bool) or not isinstance(team, int) or team < 1:
            problems.append((f"{where}.team", f"{team!r}: must be an integer >= 1"))
        elif team in seen:
            problems.append((f"{where}.team", f"{team} already has a plan (plans[{seen[team]}])"))
        else:
            seen[team] = k
        if not isinstance(name, str):
            problems.append((f"{where}.name", f"{name!r} must be a string"))
        if not isinstance(robots, list) or not all(isinstance(r, list) for r in robots):
            problems.append((f"{where}.robots", 'must be a list with one list of stops per robot, e.g. [["0:0-29"], ["1:0-29"]]'))
            continue
        if isinstance(team, int) and len(robots) != team:
            problems.append((f"{where}.robots", f"has {len(robots)} robot(s) but team = {team!r}"))
        if tasks is None:
            continue  # the [tasks] section is itself invalid (reported)
        n_p, n_s, n_q = tasks["n_paths"], tasks["sites_per_path"], tasks["samples_per_site"]
        taken: dict[tuple[int, int], int] = {}
        parsed = []
        for i, stops in enumerate(robots):
            mine = []
            for j, text in enumerate(stops):
                fld = f"{where}.robots[{i}][{j}]"
                m = _STOP.match(text) if isinstance(text, str) else None
                if not m:
                    problems.append((fld, f"{text!r}: expected \"path:site[:samples]\" or \"path:first-last[:samples]\" (0-based integers)"))
                    continue
                path, a = int(m[1]), int(m[2])
                b = int(m[3]) if m[3] is not None else a
                q = int(m[4]) if m[4] is not None else n_q
                if not (path < n_p and a < n_s and b < n_s and 1 <= q <= n_q):
                    problems.append((fld, f"{text!r}: path must be 0..{n_p - 1}, site 0..{n_s - 1}, samples 1..{n_q}"))
                    continue
                for site in range(a, b + 1) if b >= a else range(a, b - 1, -1):
                    mine.append((path, site, q))
                    taken[(path, site)] = taken.get((path, site), 0) + q
            parsed.append(tuple(mine))
        if len(problems) > bad:
            continue
        wrong = [(p, s, taken.get((p, s), 0)) for p in range(n_p) for s in range(n_s) if taken.get((p, s), 0) != n_q]
        if wrong:
            listed = ", ".join(f"{p}:{s} has {t}" for p, s, t in wrong[:6]) + (" ..." if len(wrong) > 6 else "")
            problems.append((f"{where}.robots", f"every site needs exactly {n_q} sample(s) in total; {len(wrong)} site(s) do not: {listed}"))
            continue
        out.append((team, name, tuple(parsed)))
    return tuple(out)
