"""The Monte Carlo simulator, one folder per kind of simulation.

* :mod:`rovsim.sim.thesis` -- thesis mode: the renewal process the closed form
  integrates (``renewal``: the obstacles one footprint meets; ``engine``: one
  traverse and its App. D detour cascade);
* :mod:`rovsim.sim.map` -- map mode: a sampled 2D terrain map (``terrain_map``),
  the minimum-time leg planner (``path_planner``) and its compiled grid kernels
  (``grid_kernels``, ``counting_sort``), exact disc geometry (``disc_index``),
  slope-cell chords (``path_cells``) and the agent that drives and audits a leg
  (``agent``);
* :mod:`rovsim.sim.mission` -- a team plan through one replicate: the
  failure-free ``executor``, the ``failure_model`` (lifetimes, immobilisation)
  and the executor with ``failures`` and re-planning;
* :mod:`rovsim.sim.fidelity` -- map fidelity's pure parts: a sample of
  map-mode segments, the ground a plan's legs cover, and missions with
  failures whose legs are drawn from the sample.

Shared by both modes: ``traversability`` (the crossing limits y*),
``leg_params`` (one design on one terrain), ``traverse_results`` (one leg and a
batch of legs) and ``traverse`` (the public names of both modes).
pymunk is not imported here; it lives in :mod:`rovsim.physics`.
"""
