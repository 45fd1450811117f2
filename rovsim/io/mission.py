"""Mission files: the frozen :class:`Mission` and its validating TOML loader.

A mission file (``missions/*.toml``) holds the soil (Table 4.1), the terrain
statistics (Table 4.2), the design constants (Table E.1), the mass budget, the
two delay parameters the thesis never gives (k and t*), the model readings
(``[model]``), the robots' reliability (``[reliability]``), the map-mode leg
planner's options (``[planner]``), the mission's tasks and, optionally,
explicit team plans (``[[plans]]``) and the robot types of a mixed team
(``[[team.types]]``, docs/mixed-teams.md).  Every dimensional value
carries its unit, either as a string (``cohesion = "0.3 psi"``) or under a
unit-suffixed key (``cohesion_psi = 0.3``).  The loader converts to SI once and
reports *every* problem in one :class:`MissionError` naming file, field, value
and what is allowed.

``load_mission(path, overrides={"terrain.slope_sigma": "20 deg"})`` applies
``--set`` style overrides to the raw file before validation.

This module gathers the public names of the modules that implement it, one
topic each:

* :mod:`rovsim.io.mission_error`: :class:`MissionError`;
* :mod:`rovsim.io.sections`: the section dataclasses and :class:`FieldChange`;
* :mod:`rovsim.io.fields`: what every field accepts (:data:`FIELD_SPECS`),
  :func:`parse_team_sizes`;
* :mod:`rovsim.io.plans`: ``[[plans]]``, read into plain tuples;
* :mod:`rovsim.io.team_types`: ``[[team.types]]`` and the ``types`` of explicit plans;
* :mod:`rovsim.io.overrides`: ``--set`` parsing;
* :mod:`rovsim.io.loader`: :class:`Mission`, :func:`mission_from_dict`,
  :func:`load_mission`;
* :mod:`rovsim.io.store_compat`: what ``Mission.to_dict()`` leaves out so that
  the results store's hash of older missions stays the same.
"""

from __future__ import annotations

from rovsim.io.mission_error import MissionError
from rovsim.io.fields import FIELD_SPECS, check_range, parse_team_sizes
from rovsim.io.loader import MISSIONS_DIR, Mission, duplicate_keys, load_mission, mission_from_dict
from rovsim.io.overrides import parse_override
from rovsim.io.sections import Budget, Constants, Delays, FieldChange, ModelOptions, Planner, Reliability, Soil, Tasks, Terrain
from rovsim.io.team_types import CAPABILITIES, RobotType

__all__ = [
    "Soil",
    "Terrain",
    "Constants",
    "Budget",
    "Delays",
    "ModelOptions",
    "Tasks",
    "Reliability",
    "Planner",
    "Mission",
    "FieldChange",
    "MissionError",
    "load_mission",
    "duplicate_keys",
    "mission_from_dict",
    "parse_team_sizes",
    "parse_override",
    "MISSIONS_DIR",
    "FIELD_SPECS",
    "check_range",
    "RobotType",
    "CAPABILITIES",
]
