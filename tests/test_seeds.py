"""Named random streams (rovsim/runtime/seeds.py) against numpy's own SeedSequence.spawn."""

from __future__ import annotations

import numpy as np
import pytest

from rovsim.runtime import seeds


def _state(ss):
    return tuple(ss.generate_state(4))


@pytest.mark.parametrize("seed", [0, 7, 2**40 + 3])
def test_replicates_are_numpys_spawned_children(seed):
    # Truth: numpy's SeedSequence(seed).spawn(n)[i], which advances the root; ours never does.
    ref = np.random.SeedSequence(seed).spawn(6)
    assert [_state(seeds.replicate_seed(seed, i)) for i in range(6)] == [_state(s) for s in ref]
    assert [_state(s) for s in seeds.replicate_seeds(seed, 3, start=3)] == [_state(s) for s in ref[3:]]


def test_team_streams_are_children_of_the_root():
    seed, team = 11, 12
    ref = np.random.SeedSequence(seed).spawn(team + 1)[team].spawn(5)  # truth: spawn, then spawn again
    got = [seeds.replicate_seed(seeds.team_seed(seed, team), i) for i in range(5)]
    assert [_state(s) for s in got] == [_state(s) for s in ref]


def test_planner_stream_is_independent_of_optimizer_and_simulation():
    seed = 3
    planner = {_state(seeds.planner_seed(seed, r)) for r in range(1, 31)}
    assert len(planner) == 30  # one stream per team size
    others = {_state(seeds.team_seed(seed, r)) for r in range(1, 31)}
    others.add(_state(seeds.optimizer_rng(seed).bit_generator.seed_seq))
    assert planner.isdisjoint(others)


def test_map_comparison_streams_are_their_own():
    seed = 3
    mp = {_state(seeds.map_team_seed(seed, r)) for r in range(1, 31)}
    assert len(mp) == 30
    others = {_state(seeds.team_seed(seed, r)) for r in range(1, 31)} | {_state(seeds.planner_seed(seed, r)) for r in range(1, 31)}
    assert mp.isdisjoint(others)
    # replicate i of the comparison is the spawn child (MAP_STREAM, r, i), as SeedSequence.spawn gives it
    ref = np.random.SeedSequence(seed, spawn_key=(seeds.MAP_STREAM, 12)).spawn(3)
    assert [_state(seeds.replicate_seed(seeds.map_team_seed(seed, 12), i)) for i in range(3)] == [_state(s) for s in ref]


@pytest.mark.parametrize("bad,field", [(-1, "seed"), (1.5, "seed"), ("x", "seed"), (True, "seed")])
def test_bad_seeds_are_named(bad, field):
    with pytest.raises(seeds.SeedError, match=field):
        seeds.replicate_seed(bad, 0)


def test_team_keys_stay_below_the_planner_namespace():
    with pytest.raises(seeds.SeedError, match="team size"):
        seeds.team_seed(0, seeds.MAX_TEAM_KEY)


def test_a_task_rebuilds_replicate_streams_from_the_plain_root_state():
    # A sweep carries (entropy, spawn_key, pool_size) to its workers; replicate i rebuilt from it is
    # SeedSequence.spawn's child i (reference: numpy's own spawn), for a plain and a team root.
    for root in (np.random.SeedSequence(12345), np.random.SeedSequence(7, spawn_key=(3,))):
        state = seeds.seed_state(root)
        assert state == (root.entropy, tuple(root.spawn_key), root.pool_size)
        ref = np.random.SeedSequence(root.entropy, spawn_key=root.spawn_key).spawn(6)
        assert [_state(seeds.replicate_from_state(state, i)) for i in range(6)] == [_state(s) for s in ref]
    with pytest.raises(seeds.SeedError, match="SeedSequence"):
        seeds.seed_state(3)


def test_global_sensitivity_streams_are_the_documented_ones():
    # Sobol samples: default_rng(seed); bootstrap: SeedSequence(seed).spawn(1)[0] (the layout before
    # these streams were named in rovsim.runtime.seeds; the numbers must stay the same).
    for seed in (0, 3, 12345):
        assert np.array_equal(seeds.sobol_sample_rng(seed).random(5), np.random.default_rng(seed).random(5))
        ref = np.random.SeedSequence(seed).spawn(1)[0]
        assert _state(seeds.bootstrap_seed(seed)) == _state(ref)
        assert np.array_equal(np.random.default_rng(seeds.bootstrap_seed(seed)).integers(0, 100, 8),
                              np.random.default_rng(ref).integers(0, 100, 8))
