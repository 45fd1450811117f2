"""Random streams: one root seed, named child streams, replicates from ``SeedSequence.spawn``.

Every stochastic entry point of rovsim takes ``rng`` (an int seed, a
``numpy.random.SeedSequence``, a ``Generator`` or ``None``).  This module is the
only place where a stream is derived from another, so the layout of the
streams can be read in one page:

* **root** ``SeedSequence(seed)``.  The optimizer's scrambled Sobol starts use
  ``default_rng(seed)``, i.e. the root itself (:func:`optimizer_rng`).
* **simulation of team r**: ``SeedSequence(seed, spawn_key=(r,))``
  (:func:`team_seed`); its replicate i is the child with spawn key ``(r, i)``
  (:func:`replicate_seed`), exactly ``team_seed(seed, r).spawn(n)[i]``.  Inside
  a replicate, the terrain map, the robots' whole-route draws and their legs
  get further children (:func:`child`, keys documented where they are used).
* **planner of team r**: ``SeedSequence(seed, spawn_key=(PLANNER_STREAM, r))``
  (:func:`planner_seed`), independent of the optimizer and of every
  simulation stream (team sizes are below :data:`MAX_TEAM_KEY`).
* **map-mode comparison of team r** (the main job's map-mode replicates beside
  its thesis-mode ones): ``SeedSequence(seed, spawn_key=(MAP_STREAM, r))``
  (:func:`map_team_seed`); its replicate i has spawn key ``(MAP_STREAM, r, i)``.
* **map fidelity of team r** (the main job's leg-level map-fidelity model,
  :mod:`rovsim.study.map_fidelity`): its segment sample
  ``SeedSequence(seed, spawn_key=(SEGMENT_STREAM, r))`` (:func:`segment_seed`;
  segment i is its child ``(SEGMENT_STREAM, r, i)``) and the composition's
  bootstrap ``SeedSequence(seed, spawn_key=(COMPOSE_STREAM, r))`` (:func:`compose_seed`).
* **failures in map fidelity of team r** (missions with failures whose legs
  are drawn from the team's segment sample,
  :mod:`rovsim.study.fidelity_failures`):
  ``SeedSequence(seed, spawn_key=(FIDELITY_FAILURE_STREAM, r))``
  (:func:`fidelity_failure_seed`); its replicate i has spawn key
  ``(FIDELITY_FAILURE_STREAM, r, i)``, whose children are those of the
  executor with failures (``(3, j)`` robot j's failure draws, ``(4, ...)`` the
  ground draws: :mod:`rovsim.sim.fidelity.legs`).
* **a sweep's tasks**: a sweep sends its root to the workers as the plain
  tuple :func:`seed_state` ``(entropy, spawn_key, pool_size)``; a worker
  rebuilds replicate i's stream from it with :func:`replicate_from_state`,
  the child with the extra spawn key ``(i,)``.
* **global sensitivity** (:func:`rovsim.optimize.sensitivity.global_sensitivity`):
  scipy's Sobol-index samples use ``default_rng(seed)``, the root itself
  (:func:`sobol_sample_rng`); the bootstrap of their confidence intervals uses
  the root's child with spawn key ``(0,)`` (:func:`bootstrap_seed`, the same
  as ``SeedSequence(seed).spawn(1)[0]``).

A child is a pure function of its parent's entropy and spawn key, built
without advancing anything, so replicate i is the same whether it runs alone,
in a batch, serially or on any worker of a pool.
"""

from __future__ import annotations

import numpy as np

from rovsim.errors import RovsimError

__all__ = [
    "SeedError",
    "MAX_TEAM_KEY",
    "PLANNER_STREAM",
    "MAP_STREAM",
    "SEGMENT_STREAM",
    "COMPOSE_STREAM",
    "FIDELITY_FAILURE_STREAM",
    "segment_seed",
    "compose_seed",
    "fidelity_failure_seed",
    "root_seed_sequence",
    "replicate_seeds",
    "replicate_seed",
    "child",
    "team_seed",
    "planner_seed",
    "map_team_seed",
    "optimizer_rng",
    "as_seed_sequence",
    "seed_state",
    "replicate_from_state",
    "sobol_sample_rng",
    "bootstrap_seed",
]

#: Team sizes (and other first-level keys of the simulation streams) stay below this.
MAX_TEAM_KEY = 1_000_000
#: First spawn-key word of the planner's streams (outside the range of team keys).
PLANNER_STREAM = 1_000_001
#: First spawn-key word of the main job's map-mode comparison streams.
MAP_STREAM = 1_000_002
#: First spawn-key word of the map-fidelity segment samples (:func:`segment_seed`).
SEGMENT_STREAM = 1_000_003
#: First spawn-key word of the map-fidelity composition's bootstrap (:func:`compose_seed`).
COMPOSE_STREAM = 1_000_004
#: First spawn-key word of the missions with failures in map fidelity (:func:`fidelity_failure_seed`).
FIDELITY_FAILURE_STREAM = 1_000_005


class SeedError(RovsimError, TypeError, ValueError):
    """A bad seed or replicate argument (also a TypeError/ValueError, for callers that catch those)."""


def _check_int(value, name: str) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 0:
        raise SeedError(f"{name} {value!r} must be an integer >= 0")
    return int(value)


def root_seed_sequence(rng) -> np.random.SeedSequence:
    """The root ``SeedSequence`` behind ``rng`` (normalised with ``default_rng``).

    Parameters
    ----------
    rng : int, SeedSequence, numpy.random.Generator or None
        An int (or ``SeedSequence``) always gives the same root; ``None`` gives
        fresh OS entropy; a ``Generator`` gives its own seed sequence.
    """
    if isinstance(rng, np.random.SeedSequence):
        return rng
    if isinstance(rng, (bool, np.bool_)) or not (rng is None or isinstance(rng, (int, np.integer, np.random.Generator))):
        raise SeedError(f"rng must be an int seed, a numpy SeedSequence, a numpy Generator or None, not {type(rng).__name__}")
    if isinstance(rng, (int, np.integer)) and rng < 0:
        raise SeedError(f"rng seed {rng} must be >= 0")
    return np.random.default_rng(rng).bit_generator.seed_seq


def child(ss: np.random.SeedSequence, *key: int) -> np.random.SeedSequence:
    """The child of ``ss`` with the extra spawn key ``key`` (a pure function; ``ss`` is not advanced)."""
    return np.random.SeedSequence(ss.entropy, spawn_key=tuple(ss.spawn_key) + tuple(int(k) for k in key),
                                  pool_size=ss.pool_size)


def replicate_seeds(rng, n: int, start: int = 0) -> list[np.random.SeedSequence]:
    """``SeedSequence`` children for replicates ``start .. start+n-1``.

    For an int/``SeedSequence``/``None`` root these are exactly the children
    ``SeedSequence(seed).spawn(start + n)[start:]`` (spawn key ``(i,)``), built
    without advancing the root, so replicate ``i`` is the same whether it is
    run alone (``start=i, n=1``) or in a batch.  A ``Generator`` root is
    spawned from (``seed_seq.spawn(n)``), so repeated calls with the same
    generator give fresh streams, as a generator user expects.
    """
    n = _check_int(n, "number of replicates")
    start = _check_int(start, "first replicate index")
    root = root_seed_sequence(rng)
    if isinstance(rng, np.random.Generator):
        return root.spawn(n)
    return [child(root, start + i) for i in range(n)]


def replicate_seed(seed, i: int) -> np.random.SeedSequence:
    """The stream of replicate ``i``: ``np.random.SeedSequence(seed).spawn(n)[i]`` for any n > i.

    ``seed`` is a non-negative int or a ``SeedSequence`` (a ``Generator`` cannot
    be split reproducibly across workers, so it is refused).
    """
    return child(as_seed_sequence(seed, "seed"), _check_int(i, "replicate index"))


def as_seed_sequence(seed, name: str = "seed") -> np.random.SeedSequence:
    """``seed`` as a ``SeedSequence``: itself, or ``SeedSequence(seed)`` for an int >= 0."""
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)) and seed >= 0:
        return np.random.SeedSequence(int(seed))
    raise SeedError(f"{name}={seed!r} is not allowed: it must be a non-negative integer or a numpy.random.SeedSequence "
                    "(a Generator cannot be split reproducibly across workers)")


def team_seed(seed: int, team: int) -> np.random.SeedSequence:
    """Root stream of team ``team``'s simulation: ``SeedSequence(seed, spawn_key=(team,))``."""
    team = _check_int(team, "team size")
    if team >= MAX_TEAM_KEY:
        raise SeedError(f"team size {team} must be below {MAX_TEAM_KEY}")
    return child(as_seed_sequence(seed), team)


def planner_seed(seed: int, team: int) -> np.random.SeedSequence:
    """The planner's stream for team ``team`` (independent of the optimizer and the simulation)."""
    return child(as_seed_sequence(seed), PLANNER_STREAM, _check_int(team, "team size"))


def map_team_seed(seed: int, team: int) -> np.random.SeedSequence:
    """Root stream of team ``team``'s map-mode comparison in the main job (independent of its thesis-mode replicates)."""
    return child(as_seed_sequence(seed), MAP_STREAM, _check_int(team, "team size"))


def segment_seed(seed, team: int) -> np.random.SeedSequence:
    """Root of team ``team``'s map-fidelity segment sample: ``SeedSequence(seed, spawn_key=(SEGMENT_STREAM, team))``."""
    return child(as_seed_sequence(seed), SEGMENT_STREAM, _check_int(team, "team size"))


def compose_seed(seed, team: int) -> np.random.SeedSequence:
    """Root of team ``team``'s map-fidelity composition: ``SeedSequence(seed, spawn_key=(COMPOSE_STREAM, team))``."""
    return child(as_seed_sequence(seed), COMPOSE_STREAM, _check_int(team, "team size"))


def fidelity_failure_seed(seed, team: int) -> np.random.SeedSequence:
    """Root of team ``team``'s missions with failures in map fidelity:
    ``SeedSequence(seed, spawn_key=(FIDELITY_FAILURE_STREAM, team))``."""
    return child(as_seed_sequence(seed), FIDELITY_FAILURE_STREAM, _check_int(team, "team size"))


def optimizer_rng(seed) -> np.random.Generator:
    """The optimizer's generator: ``default_rng(seed)``, the root stream itself."""
    return np.random.default_rng(seed)


def seed_state(ss: np.random.SeedSequence) -> tuple:
    """``(entropy, spawn_key, pool_size)`` of ``ss``: the plain, picklable form a sweep's tasks carry to their workers."""
    if not isinstance(ss, np.random.SeedSequence):
        raise SeedError(f"expected a numpy.random.SeedSequence, not {type(ss).__name__}")
    return (ss.entropy, tuple(ss.spawn_key), ss.pool_size)


def replicate_from_state(state: tuple, i: int) -> np.random.SeedSequence:
    """Replicate ``i``'s stream from a root given as :func:`seed_state` ``(entropy, spawn_key, pool_size)``.

    The child of that root with the extra spawn key ``(i,)``: for a root
    ``SeedSequence(seed)`` exactly ``SeedSequence(seed).spawn(n)[i]``
    (:func:`replicate_seed`), on any worker.
    """
    entropy, key, pool = state
    return child(np.random.SeedSequence(entropy, spawn_key=tuple(key), pool_size=pool), _check_int(i, "replicate index"))


def sobol_sample_rng(seed) -> np.random.Generator:
    """The generator of the global sensitivity's Sobol-index samples: ``default_rng(seed)``, the root itself.

    Called once per pass over the samples; the same ``seed`` gives the same samples on every pass.
    """
    return np.random.default_rng(seed)


def bootstrap_seed(seed) -> np.random.SeedSequence:
    """The stream of the global sensitivity's bootstrap resamples: the root's child with spawn key ``(0,)``.

    Equal to ``np.random.SeedSequence(seed).spawn(1)[0]`` (and so to
    :func:`replicate_seed` ``(seed, 0)``; the bootstrap and a replicate sweep
    with the same seed are different computations and never share a run).
    """
    return child(as_seed_sequence(seed, "seed"), 0)
