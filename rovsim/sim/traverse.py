"""Traversal of a leg A -> B: the public names of both modes in one place.

* thesis mode -- :mod:`rovsim.sim.thesis.engine` (the renewal process of the
  thesis: :func:`simulate_thesis`, :func:`thesis_replicate`, :func:`iter_thesis`,
  and the closed form :func:`analytic_reference`);
* map mode -- :mod:`rovsim.sim.map.agent` (a complete minimum-time planner,
  :mod:`rovsim.sim.map.path_planner`, on a sampled terrain map: :func:`traverse_leg`,
  :func:`map_replicate`, :func:`iter_map`, :func:`simulate_map`);
* results -- :mod:`rovsim.sim.traverse_results` (:class:`TraverseResult`, :class:`TraverseBatch`).
"""

from __future__ import annotations

from rovsim.model.eslv import CLASSES

from rovsim.sim.leg_params import TraverseError
from rovsim.sim.map.agent import iter_map, map_replicate, simulate_map, traverse_leg
from rovsim.sim.map.path_planner import PlannerOptions
from rovsim.sim.traverse_results import TraverseBatch, TraverseResult
from rovsim.sim.thesis.engine import AnalyticReference, analytic_reference, iter_thesis, simulate_thesis, thesis_replicate

__all__ = [
    "CLASSES",
    "TraverseResult",
    "TraverseBatch",
    "TraverseError",
    "PlannerOptions",
    "AnalyticReference",
    "analytic_reference",
    "simulate_thesis",
    "iter_thesis",
    "thesis_replicate",
    "traverse_leg",
    "simulate_map",
    "iter_map",
    "map_replicate",
]
