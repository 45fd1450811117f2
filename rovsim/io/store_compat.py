"""Keeping the results store's content hash of a mission stable as the mission grows new fields.

The results store (:mod:`rovsim.runtime.store`) names its inputs by the
SHA-256 of ``Mission.to_dict()`` (less provenance), so a result directory can
be resumed only while that dictionary stays the same.  ``[reliability]`` and
its physics-immobilisation fields were added after result stores had been
written; :func:`omit_unset_reliability_for_store_hash` leaves them out of the
dictionary while they hold their defaults, so missions without failures (and
failure missions without the physics model) keep the hash they had before.
``[planner]`` came later still: :func:`omit_default_planner_for_store_hash`
leaves it out while it holds its defaults.  The robot types of a mixed team
(``[[team.types]]`` and the ``types`` of explicit plans) came last:
:func:`omit_empty_team_for_store_hash` writes them only when a mission has them.

This is a property of the store's hash, not of the mission, and belongs in
:func:`rovsim.runtime.store.mission_content`; it lives here until the store
applies it itself, at which point ``Mission.to_dict()`` can return every field.
"""

from __future__ import annotations

__all__ = ["RELIABILITY_PHYSICS_FIELDS", "omit_unset_reliability_for_store_hash", "omit_default_planner_for_store_hash",
           "omit_unset_model_for_store_hash", "MODEL_OPTIONAL_FIELDS", "MODEL_DEFAULTED_FIELDS", "omit_empty_team_for_store_hash"]

#: ``[model]`` fields added after result stores had been written, written only when set (not None).
MODEL_OPTIONAL_FIELDS = ("max_covering",)

#: ``[model]`` fields added after result stores had been written, written only when they differ from this default.
MODEL_DEFAULTED_FIELDS = {"eslv": "thesis"}

#: The ``[reliability]`` fields of the physics-derived immobilisation, added after the rest of the section.
RELIABILITY_PHYSICS_FIELDS = ("immobilisation", "physics_cohesion_range", "physics_friction_angle_range",
                              "physics_obstacle_friction_range", "physics_samples", "physics_seed")


def omit_unset_reliability_for_store_hash(d: dict, reliability) -> dict:
    """Drop the default-valued reliability values from a mission's ``to_dict()`` output, in place.

    Parameters
    ----------
    d : dict
        ``dataclasses.asdict`` of a :class:`~rovsim.io.mission.Mission`.
    reliability : rovsim.io.sections.Reliability
        The mission's ``[reliability]`` section.

    Returns
    -------
    dict
        ``d``, without its ``"reliability"`` entry when the whole section is
        at its defaults (robots never fail), otherwise without those of
        :data:`RELIABILITY_PHYSICS_FIELDS` that hold their defaults.
    """
    base = type(reliability)()
    if reliability == base:
        d.pop("reliability")
    else:
        for name in RELIABILITY_PHYSICS_FIELDS:
            if getattr(reliability, name) == getattr(base, name):
                d["reliability"].pop(name)
    return d


def omit_default_planner_for_store_hash(d: dict, planner) -> dict:
    """Drop the ``"planner"`` entry from a mission's ``to_dict()`` output when ``[planner]`` is at its defaults, in place.

    Parameters
    ----------
    d : dict
        ``dataclasses.asdict`` of a :class:`~rovsim.io.mission.Mission`.
    planner : rovsim.io.sections.Planner
        The mission's ``[planner]`` section.

    Returns
    -------
    dict
        ``d``; a section that differs from the defaults is written whole.
    """
    if planner == type(planner)():
        d.pop("planner", None)
    return d


def omit_unset_model_for_store_hash(d: dict, model) -> dict:
    """Drop the ``[model]`` values of :data:`MODEL_OPTIONAL_FIELDS` that are None (off) from ``to_dict()`` output, in place.

    Parameters
    ----------
    d : dict
        ``dataclasses.asdict`` of a :class:`~rovsim.io.mission.Mission`.
    model : rovsim.io.sections.ModelOptions
        The mission's ``[model]`` section.

    Returns
    -------
    dict
        ``d``: a mission without ``max_covering`` keeps the dictionary (and the store hash) it had before the field;
        likewise ``eslv`` (:data:`MODEL_DEFAULTED_FIELDS`) while it is ``"thesis"``.
    """
    for name in MODEL_OPTIONAL_FIELDS:
        if getattr(model, name, None) is None:
            d["model"].pop(name, None)
    for name, default in MODEL_DEFAULTED_FIELDS.items():
        if getattr(model, name, default) == default:
            d["model"].pop(name, None)
    return d


def omit_empty_team_for_store_hash(d: dict, team_types: tuple, plan_types: tuple) -> dict:
    """Replace the mission's robot-type fields in its ``to_dict()`` output by a ``"team"`` entry, in place.

    Parameters
    ----------
    d : dict
        ``dataclasses.asdict`` of a :class:`~rovsim.io.mission.Mission`.
    team_types : tuple of rovsim.io.team_types.RobotType
        The mission's ``[[team.types]]`` (empty: a homogeneous team).
    plan_types : tuple
        The ``(team, names)`` robot types of its explicit plans (written into the plans by ``to_dict``).

    Returns
    -------
    dict
        ``d`` without ``"team_types"`` and ``"plan_types"``; with ``"team": {"types": [...]}`` (each type's
        ``to_dict()``) when the mission has types, otherwise nothing added, so its hash is the one it had before
        types existed.
    """
    d.pop("team_types", None)
    d.pop("plan_types", None)
    if team_types:
        d["team"] = {"types": [t.to_dict() for t in team_types]}
    return d
