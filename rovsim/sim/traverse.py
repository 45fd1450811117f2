"""Traversal of a leg A -> B: the public names of both modes in one place.

* thesis mode -- :mod:`rovsim.sim.thesis_engine` (the renewal process of the
  thesis: :func:`simulate_thesis`, :func:`thesis_replicate`, :func:`iter_thesis`,
  and the closed form :func:`analytic_reference`);
* map mode -- :mod:`rovsim.sim.map_agent` (a complete minimum-time planner,
  :mod:`rovsim.sim.planner`, on a sampled terrain map: :func:`traverse_leg`,
  :func:`map_replicate`, :func:`iter_map`, :func:`simulate_map`);
* results -- :mod:`rovsim.sim.results` (:class:`TraverseResult`, :class:`TraverseBatch`).
"""

from __future__ import annotations

from rovsim.model.eslv import CLASSES

from rovsim.sim.legparams import TraverseError
from rovsim.sim.map_agent import iter_map, map_replicate, simulate_map, traverse_leg
from rovsim.sim.planner import PlannerOptions
from rovsim.sim.results import TraverseBatch, TraverseResult
from rovsim.sim.thesis_engine import AnalyticReference, analytic_reference, iter_thesis, simulate_thesis, thesis_replicate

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
