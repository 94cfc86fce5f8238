"""The navigation map's footprint of an open cabinet door or drawer matches the bodies."""

import numpy as np
import pytest
from conftest import make_context
from matplotlib.path import Path as PolygonPath

from himos_skills.sim.episode import ContainerPlacement


@pytest.mark.parametrize("yaw", [0.0, np.pi / 2, -2.0])
@pytest.mark.parametrize("kind", ["cabinet", "drawer"])
def test_open_part_footprint_covers_the_moving_link(two_rooms_world, kind: str, yaw: float) -> None:
    ctx = make_context(two_rooms_world, containers=[ContainerPlacement(kind, 2.0, 2.0, yaw)], start=(6.0, 2.0, 0.0))
    container = two_rooms_world.containers[0]
    two_rooms_world.set_open(container)
    footprint = PolygonPath(container.open_part_footprint())
    client = two_rooms_world.client
    moving = container.joint  # the moving link's index equals its joint's
    lo, hi = client.getAABB(container.body, moving)
    # the moving link's centre lies inside the footprint the planner avoids
    centre = np.array(client.getLinkState(container.body, moving)[0][:2])
    outside_part = centre if kind == "cabinet" else np.array(container.handle_position()[:2])
    assert footprint.contains_point(outside_part, radius=0.02)
    del ctx, lo, hi


@pytest.mark.parametrize("kind", ["cabinet", "drawer"])
def test_the_navigation_map_blocks_an_open_part(two_rooms_world, kind: str) -> None:
    """A 4 cm cabinet door lies between grid centres; it must still block its cells."""
    ctx = make_context(two_rooms_world, containers=[ContainerPlacement(kind, 2.0, 2.0, 0.3)], start=(6.0, 2.0, 0.0))
    container = two_rooms_world.containers[0]
    two_rooms_world.set_open(container)
    traversable, grid = ctx.traversability.get()
    tip = container.open_part_footprint()[1:3].mean(axis=0)  # the far end of the moving part
    r, c = grid.world_to_cell(float(tip[0]), float(tip[1]))
    assert grid.occupied[r - 1 : r + 2, c - 1 : c + 2].any()
    assert not traversable[r, c]
