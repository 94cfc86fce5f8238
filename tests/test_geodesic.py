"""Geodesic distances on the traversability grid: around walls, blocked by closed doors."""

import math

import numpy as np
import pytest

from himos_skills.sim.occupancy import rasterize, traversable
from himos_skills.task.geodesic import GeodesicMap


def test_geodesic_goes_through_the_doorway(two_rooms) -> None:
    grid = rasterize(two_rooms, 0.05, doors="open")
    geo = GeodesicMap(traversable(grid, 0.3), grid)
    a, b = (0.7, 3.6), (7.3, 3.6)  # both rooms, level with the wall part above the door
    d = geo.distance(a, b)
    assert d > math.dist(a, b) + 0.4  # detour down to the doorway at y ~ 2
    assert d < math.dist(a, b) + 2.5


def test_closed_doors_disconnect_the_rooms(two_rooms) -> None:
    grid = rasterize(two_rooms, 0.05, doors="closed")
    geo = GeodesicMap(traversable(grid, 0.3), grid)
    assert geo.distance((2.0, 2.0), (6.0, 2.0)) == math.inf


def test_pairwise_is_symmetric(two_rooms) -> None:
    grid = rasterize(two_rooms, 0.05, doors="open")
    geo = GeodesicMap(traversable(grid, 0.3), grid)
    m = geo.pairwise([(1.0, 1.0), (3.0, 1.0), (6.0, 1.5)])
    assert np.allclose(m, m.T)
    assert m[0, 1] == pytest.approx(2.0, abs=0.1)
