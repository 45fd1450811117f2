"""The verdict of a leg in words, from the scalar verdict columns of a replicate row.

A replicate row carries a blocked leg's certificate summary and an
unresolved leg's grid and corridor as scalars
(:data:`rovsim.sim.mission.executor.VERDICT_COLUMNS`); these functions say in
words what those scalars back.  They are the one wording of it:
:class:`rovsim.analysis.record.CertificateSummary` and
:class:`rovsim.analysis.record.UnresolvedLeg` use them, and so does a
map-fidelity segment sample (:mod:`rovsim.sim.fidelity.segments`).

Units: lengths [m] (grid sides are written in cm).
"""

from __future__ import annotations

from rovsim.sim.mission.executor import CERTIFICATE_KINDS

__all__ = ["members_words", "certificate_words", "unresolved_words", "found_words", "row_verdict_words"]

_KIND_NAMES = {v: k for k, v in CERTIFICATE_KINDS.items()}


def members_words(members: int, cells: int) -> str:
    """``"12 discs"``, ``"10 discs and 2 slope cells"``: a chain of ``members`` obstacles, ``cells`` of them slope cells."""
    n = members - cells
    discs = f"{n} disc{'s' if n != 1 else ''}"
    if cells <= 0:
        return discs
    cell_words = f"{cells} slope cell{'s' if cells != 1 else ''}"
    return f"{discs} and {cell_words}" if n > 0 else cell_words


def certificate_words(kind: str, members: int, cells: int, corridor: float, uses_walls: bool) -> str:
    """A blocked leg's verdict in words: certificate ``kind`` (:data:`CERTIFICATE_KINDS`), its members, W [m]."""
    if kind in ("start_covered", "goal_covered"):
        return (f"blocked: the {'start' if kind == 'start_covered' else 'goal'} lies inside an obstacle "
                f"(certificate: {members} member)")
    if uses_walls:
        return f"blocked within W = {corridor:g} m (certificate: chain of {members_words(members, cells)} from wall to wall)"
    return (f"blocked in any corridor (certificate: ring of {members_words(members, cells)} round the "
            f"{'start' if kind == 'encloses_A' else 'goal'})")


def unresolved_words(resolution: float, corridor: float, work_limit: bool = False) -> str:
    """An unresolved leg's verdict in words: finest grid side ``resolution`` [m] tried within W = ``corridor`` [m];
    ``work_limit``: the leg's work limit was spent before every grid and corridor was tried."""
    return (f"unresolved (no path on grids down to {100 * resolution:.2f} cm within W = {corridor:g} m, "
            "no certificate" + ("; the work limit was spent first" if work_limit else "") + ")")


def found_words(resolution: float, corridor: float) -> str:
    """A leg that finished: the grid side [m] and corridor W [m] of the deciding attempt."""
    return f"path found on a {100 * resolution:.2f} cm grid within W = {corridor:g} m"


def row_verdict_words(row: dict, status: str) -> str:
    """The verdict in words a leg's row backs (``status``: ok / blocked / unresolved).

    ``row`` holds :data:`rovsim.sim.mission.executor.VERDICT_COLUMNS`, and for ``ok`` the deciding attempt's
    ``resolution_m`` and ``corridor_m`` (a segment row of :func:`rovsim.study.map_fidelity.segment_replicate`).
    """
    if status == "ok":
        return found_words(row["resolution_m"], row["corridor_m"])
    if status == "unresolved":
        return unresolved_words(row["unresolved_resolution_m"], row["unresolved_corridor_m"],
                                int(float(row.get("unresolved_work_limit", -1))) == 1)
    kind = _KIND_NAMES.get(int(row["cert_kind"]))
    if kind is None:
        return "blocked (no certificate recorded)"
    return certificate_words(kind, int(row["cert_members"]), int(row["cert_cells"]), row["cert_corridor_m"],
                             bool(row["cert_uses_walls"]))
