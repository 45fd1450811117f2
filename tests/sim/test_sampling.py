"""Terrain sampling: replicate streams, the thesis-mode renewal sampler, the lazy map.

Truths: SeedSequence.spawn (numpy's own definition of child streams), Poisson
and compound-Poisson moments with the size law integrated by scipy.integrate.quad,
the Gaussian CDF (scipy.stats.norm), and invariants of the tiled map.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate
from scipy.stats import norm

from rovsim.io.mission import MissionError
from rovsim.errors import RovsimError
from rovsim.sim.map.terrain_map import BUMP, DITCH, TerrainMap
from rovsim.sim.thesis.renewal import CLASS_INDEX, RenewalTerrain
from rovsim.runtime.seeds import SeedError as SamplingError, replicate_seeds


def _state(ss):
    return ss.generate_state(4).tolist()


# ----------------------------------------------------------------------------
# Seeds
# ----------------------------------------------------------------------------
def test_replicate_seeds_are_seedsequence_spawn_children():
    # truth: numpy's SeedSequence(seed).spawn(n)
    ref = np.random.SeedSequence(42).spawn(6)
    got = replicate_seeds(42, 6)
    assert [_state(s) for s in got] == [_state(s) for s in ref]
    # replicate i alone (start=i) is the same stream as in the batch
    for i in range(6):
        assert _state(replicate_seeds(42, 1, start=i)[0]) == _state(ref[i])


def test_replicate_seeds_from_generator_are_fresh_each_call():
    g = np.random.default_rng(5)
    a = replicate_seeds(g, 3)
    b = replicate_seeds(g, 3)
    assert [_state(s) for s in a] != [_state(s) for s in b]


@pytest.mark.parametrize("bad, field", [(-1, "rng seed"), ("x", "rng must be"), (1.5, "rng must be")])
def test_bad_seed_is_a_clear_error(bad, field):
    with pytest.raises(SamplingError, match=field):
        replicate_seeds(bad, 2)


def test_bad_replicate_count_is_a_clear_error():
    with pytest.raises(RovsimError, match="number of replicates"):
        replicate_seeds(0, -3)
    with pytest.raises(RovsimError, match="first replicate index"):
        replicate_seeds(0, 3, start=-1)


# ----------------------------------------------------------------------------
# Thesis mode: the renewal sampler
# ----------------------------------------------------------------------------
def _size_moments(width, s, lo, hi):
    """E-count factor and first two moments of the encountered size law (c + y) s² e^{-sy}/(sc+1) on [lo, hi], by quad."""
    pdf = lambda y: (width + y) * s * s * math.exp(-s * y) / (s * width + 1.0)  # noqa: E731
    p = integrate.quad(pdf, lo, hi)[0]
    m1 = integrate.quad(lambda y: y * pdf(y), lo, hi)[0]
    m2 = integrate.quad(lambda y: y * y * pdf(y), lo, hi)[0]
    return p, m1, m2


def test_renewal_counts_and_size_sums_match_compound_poisson(mission, table43):
    terrain = RenewalTerrain.from_mission(table43, mission)
    x = 20000.0  # [m] of ground: ~3e5 bumps, so 4 SE is ~0.7 % of the count
    gen = np.random.default_rng(11)
    counts, sums = terrain.sample(gen, x, table43.theta_up, table43.theta_dn, table43.h, table43.L)
    lam = terrain.encounter_rates()
    c, s, ystar = terrain.width, terrain.bump_s, table43.h
    # Eq. (2.5): rate per metre L (c + 1/s); split at y* by the size law integrated with quad
    for cls, lo, hi in (("bc", 0.0, ystar), ("bm", ystar, np.inf)):
        p, m1, m2 = _size_moments(c, s, lo, hi)
        mu = lam["bump"] * x * p  # Poisson mean of the class count
        assert abs(counts[CLASS_INDEX[cls]] - mu) < 4.0 * math.sqrt(mu), cls  # Poisson SD = sqrt(mean)
        # compound Poisson: E[Σy] = λx·E[y; class], Var[Σy] = λx·E[y²; class]
        m_sum = lam["bump"] * x * m1
        sd_sum = math.sqrt(lam["bump"] * x * m2)
        assert abs(sums[CLASS_INDEX[cls]] - m_sum) < 4.0 * sd_sum, cls


def test_renewal_slope_patches_match_gaussian_classes(mission, table43):
    terrain = RenewalTerrain.from_mission(table43, mission)
    x = 50000.0  # [m]: 7e4 patches
    counts, sums = terrain.sample(np.random.default_rng(3), x, table43.theta_up, table43.theta_dn, table43.h, table43.L)
    n = x / terrain.patch  # floor(x/Δ + U) has mean x/Δ exactly (Eq. 2.1)
    sig = mission.terrain.slope_sigma
    n_tot = counts[[CLASS_INDEX[k] for k in ("usc", "usm", "dsc", "dsm")]].sum()
    assert abs(n_tot - n) <= 1  # floor(n + U) is within 1 of n
    probs = {
        "usc": norm.cdf(table43.theta_up / sig) - 0.5,
        "usm": norm.sf(table43.theta_up / sig),
        "dsc": 0.5 - norm.cdf(-table43.theta_dn / sig),
        "dsm": norm.cdf(-table43.theta_dn / sig),
    }
    for k, p in probs.items():  # binomial SD sqrt(n p (1-p))
        assert abs(counts[CLASS_INDEX[k]] - n_tot * p) < 4.0 * math.sqrt(n_tot * p * (1 - p)), k
    # Σθ over uphill-crossed patches: truncated-normal mean σ(φ(0) - φ(z_up))/P, by quad
    m1 = integrate.quad(lambda t: t * norm.pdf(t, 0, sig), 0, table43.theta_up)[0]
    m2 = integrate.quad(lambda t: t * t * norm.pdf(t, 0, sig), 0, table43.theta_up)[0]
    assert abs(sums[CLASS_INDEX["usc"]] - n_tot * m1) < 4.0 * math.sqrt(n_tot * m2)


def test_renewal_zero_length_meets_nothing(mission, table43):
    terrain = RenewalTerrain.from_mission(table43, mission)
    counts, sums = terrain.sample(np.random.default_rng(0), 0.0, 1.0, 1.0, 0.1, 0.1)
    assert counts.sum() == 0 and sums.sum() == 0.0


def test_renewal_same_stream_same_numbers(mission, table43):
    terrain = RenewalTerrain.from_mission(table43, mission)
    a = terrain.sample(np.random.default_rng(9), 3000.0, 0.9, 0.7, 0.14, 0.43)
    b = terrain.sample(np.random.default_rng(9), 3000.0, 0.9, 0.7, 0.14, 0.43)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


# ----------------------------------------------------------------------------
# Map mode: the lazy tiled map
# ----------------------------------------------------------------------------
def _all(obs):
    o = np.argsort(obs["id"])
    return {k: v[o] for k, v in obs.items()}


def test_map_tiles_do_not_depend_on_query_order(mission, table43):
    tiles = np.array([[i, j] for i in range(-3, 4) for j in range(-2, 3)])
    m1 = TerrainMap.for_design(mission, 7, table43, cache_tiles=4)  # tiny cache: tiles are regenerated
    m2 = TerrainMap.for_design(mission, 7, table43)
    a = _all(m1.obstacles_in_tiles(tiles))
    b = _all(m2.obstacles_in_tiles(tiles[::-1]))
    again = _all(m1.obstacles_in_tiles(tiles))  # regenerated after eviction
    for k in a:
        assert np.array_equal(a[k], b[k]) and np.array_equal(a[k], again[k])
    assert np.unique(a["id"]).size == a["id"].size  # ids are unique in the map
    # slope cells likewise, queried in two orders
    ix = np.arange(-20, 20)
    iy = (ix * 7) % 13 - 6
    g1 = m1.slope_vectors(ix, iy)
    g2 = m2.slope_vectors(ix[::-1], iy[::-1])[::-1]
    assert np.array_equal(g1, g2)
    # another seed is other ground
    m3 = TerrainMap.for_design(mission, 8, table43)
    assert not np.array_equal(m3.slope_vectors(ix, iy), g1)


@pytest.mark.parametrize("block, BI, BJ", [(4, 0, 0), (4, -3, 2), (3, 5, -1), (1, -2, -7)])
def test_map_block_tiles_partition_its_draws_in_draw_order(mission, table43, block, BI, BJ):
    # the documented stream of a block: child (layer, zig BI, zig BJ) of the map seed draws the count,
    # the (n, 2) centres in tile units and the exponential diameters (Eq. 2.2).  Redrawn here, the tiles of
    # the block must hold exactly those obstacles: each in the tile floor(centre), in draw order, with ids
    # numbered from 0 in each tile
    from rovsim.runtime.seeds import child, root_seed_sequence

    tm = TerrainMap.for_design(mission, 11, table43, block=block)
    T, t = tm.tile_size, mission.terrain
    zig = lambda i: 2 * i if i >= 0 else -2 * i - 1
    for layer, L, s in ((BUMP, t.bump_L, t.bump_s), (DITCH, t.ditch_L, t.ditch_s)):
        gen = np.random.default_rng(child(root_seed_sequence(11), layer, zig(BI), zig(BJ)))
        n = int(gen.poisson(L * (block * T) ** 2))
        xy = gen.random((n, 2)) * block
        diam = gen.standard_exponential(n) / s
        seen = 0
        for a in range(block):
            for b in range(block):
                I, J = BI * block + a, BJ * block + b
                o = tm.tile_obstacles(I, J)
                mine = np.nonzero((np.floor(xy[:, 0]) == a) & (np.floor(xy[:, 1]) == b))[0]  # draw order
                sel = o["kind"] == layer
                assert np.array_equal(o["x"][sel], (BI * block + xy[mine, 0]) * T)
                assert np.array_equal(o["y"][sel], (BJ * block + xy[mine, 1]) * T)
                assert np.array_equal(o["diameter"][sel], diam[mine])
                assert np.array_equal(o["id"][sel] & ((1 << 20) - 1), np.arange(mine.size))
                assert np.all((o["x"][sel] >= I * T) & (o["x"][sel] < (I + 1) * T))
                seen += mine.size
        assert seen == n > 100


def test_map_poisson_field_density_and_sizes(mission, table43):
    tmap = TerrainMap.for_design(mission, 123, table43)
    tiles = np.array([[i, j] for i in range(10) for j in range(10)])
    obs = tmap.obstacles_in_tiles(tiles)
    area = 100 * tmap.tile_size**2  # [m^2]
    t = mission.terrain
    for kind, L, s in ((BUMP, t.bump_L, t.bump_s), (DITCH, t.ditch_L, t.ditch_s)):
        sel = obs["kind"] == kind
        n = int(sel.sum())
        assert abs(n - L * area) < 4.0 * math.sqrt(L * area)  # Poisson count, SD = sqrt(mean)
        d = obs["diameter"][sel]
        assert abs(d.mean() - 1.0 / s) < 4.0 * (1.0 / s) / math.sqrt(n)  # Exp(s): mean = SD = 1/s
        # uniform positions: the count in the left half of the region is Binomial(n, 1/2)
        left = int(np.sum(obs["x"][sel] < 5 * tmap.tile_size))
        assert abs(left - n / 2) < 4.0 * math.sqrt(n / 4)


def test_map_slope_is_gaussian_in_every_heading_and_reverses(mission, table43):
    tmap = TerrainMap.for_design(mission, 5, table43)
    sig = mission.terrain.slope_sigma
    n = 20000
    rng = np.random.default_rng(1)
    ix = rng.integers(-100, 100, n)
    iy = rng.integers(-100, 100, n)
    keep = np.unique(np.stack([ix, iy], 1), axis=0)
    g = tmap.slope_vectors(keep[:, 0], keep[:, 1])
    for heading in (0.0, 0.7, 2.0, 4.5):
        u = np.array([math.cos(heading), math.sin(heading)])
        along = g @ u
        # mean 0 (SE σ/√n) and variance σ² (SE of a sample variance σ²√(2/n))
        assert abs(along.mean()) < 4.0 * sig / math.sqrt(along.size)
        assert abs(along.var() - sig**2) < 4.0 * sig**2 * math.sqrt(2.0 / along.size)
        # the reverse heading sees exactly the opposite slope
        assert np.array_equal(g @ (-u), -along)


def test_map_is_lazy_along_a_long_leg(mission, table43):
    tmap = TerrainMap.for_design(mission, 0, table43)
    obs = tmap.obstacles_near_segment((0.0, 0.0), (12000.0, 5000.0), 2.0)
    # tiles are generated in blocks of 4 x 4 (32 m): a line with a 2 m margin crosses at most
    # (12000 + 5000) / 32 + 1 = 533 block columns/rows, x2 for the margin spilling into a neighbour,
    # x 16 tiles x 2 obstacle layers = 34,100 tiles, where its 12 km x 5 km bounding box holds
    # 1500 x 625 x 2 = 1.9e6
    assert tmap.block == 4
    assert tmap.tiles_generated < 2 * 533 * 16 * 2
    d = np.abs(obs["x"] * 5000.0 - obs["y"] * 12000.0) / 13000.0  # distance from the line
    assert np.all(d <= 2.0 + 1e-9)
    # nothing within the margin is missed: brute force over every tile of the bounding box
    a, b, margin = np.array([3.0, -5.0]), np.array([61.0, 20.0]), 1.5
    near = tmap.obstacles_near_segment(a, b, margin)
    box = np.array([[i, j] for i in range(-1, 9) for j in range(-2, 4)])
    allobs = tmap.obstacles_in_tiles(box)
    from rovsim.sim.map.disc_index import point_segment_distance

    dist = point_segment_distance(allobs["x"], allobs["y"], a[0], a[1], b[0], b[1])
    assert set(near["id"].tolist()) == set(allobs["id"][dist <= margin].tolist())


def test_map_bad_input_names_the_field(mission, table43):
    tilted = mission.replace(**{"terrain.slope_mean": 0.05})
    with pytest.raises(MissionError, match="terrain.slope_mean"):
        TerrainMap(tilted, 0)
    with pytest.raises(MissionError, match="tile_size"):
        TerrainMap(mission, 0, tile_size=-1.0)
    with pytest.raises(MissionError, match="size_tail"):
        TerrainMap(mission, 0, size_tail=2.0)
