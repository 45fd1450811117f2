"""The track audit on a cell boundary: a chord along the line between two slope cells belongs to either."""

from __future__ import annotations

import numpy as np
import pytest

from rovsim.sim.leg_params import check_traversability, leg_params
from rovsim.sim.map.agent import _on_boundary_and_allowed
from rovsim.sim.map.path_cells import cell_chords


class _Ground:
    """Slope cells of side 1 m: cell (0, -1) is a cross-slope steeper than any limit, every other cell flat."""

    slope_cell = 1.0

    def __init__(self, steep):
        self.steep = steep

    def slope_vectors(self, ix, iy):
        g = np.zeros((np.size(ix), 2))
        for k, (i, j) in enumerate(zip(np.atleast_1d(ix), np.atleast_1d(iy))):
            if (int(i), int(j)) in self.steep:
                g[k] = (0.0, 1.5)  # 1.5 rad of gradient across the x axis: a roll of 1.5 rad driving along x
        return g


@pytest.fixture(scope="module")
def params(mission, table43):
    return leg_params(table43, mission, check_traversability(None, table43))


def _bad(p, ground, pts):
    ch = cell_chords(pts, ground.slope_cell)
    g = ground.slope_vectors(ch.ix, ch.iy)
    roll = np.abs(g[:, 0] * ch.dy / ch.length - g[:, 1] * ch.dx / ch.length)
    return ch, roll > p.theta_cs


def test_a_chord_on_the_boundary_is_accepted_when_the_cell_across_allows_it(params):
    assert params.theta_cs < 1.5  # the steep cell is beyond the crosshill limit
    ground = _Ground({(0, -1)})
    # along y = 0 (the line between rows -1 and 0), ending a rounding error below it, as a rotated leg frame gives
    pts = np.array([[0.0, 0.0], [0.7386, -1.665e-16]])
    ch, bad = _bad(params, ground, pts)
    assert ch.iy[0] == -1 and bad[0]  # put in the steep cell, the chord fails the limit ...
    ok = _on_boundary_and_allowed(params, ground, pts, ch, bad, 1e-9)
    assert ok[0]  # ... and is accepted: the flat cell across the boundary allows it


def test_a_chord_off_the_boundary_or_between_two_steep_cells_stays_a_violation(params):
    # 1 mm below the line: inside the steep cell, not on its edge
    pts = np.array([[0.0, -1e-3], [0.7386, -1e-3]])
    ground = _Ground({(0, -1)})
    ch, bad = _bad(params, ground, pts)
    assert bad[0] and not _on_boundary_and_allowed(params, ground, pts, ch, bad, 1e-9)[0]
    # on the boundary, but both cells steep: no side allows it
    pts = np.array([[0.0, 0.0], [0.7386, -1.665e-16]])
    ground = _Ground({(0, -1), (0, 0)})
    ch, bad = _bad(params, ground, pts)
    assert bad[0] and not _on_boundary_and_allowed(params, ground, pts, ch, bad, 1e-9)[0]
