"""Occupancy grids: doorways open and close with their doors, locked doors never open, and
the cell/world conversions agree with each other."""

from __future__ import annotations

import math
import statistics
import time

import numpy as np
import pytest
from scipy import ndimage

from himos_skills.sim.apartment import Apartment, ContainerArea, Door, Furniture, Room, Wall, load_apartment
from himos_skills.sim.occupancy import Grid, rasterize, traversable
from himos_skills.paths import APARTMENTS_DIR

ROBOT_RADIUS = 0.3
DOORWAY = (4.0, 1.45)  # centre of the interior doorway of the two-room apartment
EXIT = (6.45, 0.0)  # centre of its locked exterior door


def two_rooms() -> Apartment:
    """Rooms west (0..4) and east (4..8), 3 m deep, an interior door at x = 4 and a locked exit at y = 0."""
    return Apartment(
        name="two_rooms",
        split="seen",
        rooms=[
            Room(name="west", kind="living_room", min=(0.0, 0.0), max=(4.0, 3.0)),
            Room(name="east", kind="bedroom", min=(4.0, 0.0), max=(8.0, 3.0)),
        ],
        walls=[
            Wall(start=(0.0, 0.0), end=(6.0, 0.0)),
            Wall(start=(6.9, 0.0), end=(8.0, 0.0)),
            Wall(start=(8.0, 0.0), end=(8.0, 3.0)),
            Wall(start=(8.0, 3.0), end=(0.0, 3.0)),
            Wall(start=(0.0, 3.0), end=(0.0, 0.0)),
            Wall(start=(4.0, 0.0), end=(4.0, 1.0)),
            Wall(start=(4.0, 1.9), end=(4.0, 3.0)),
        ],
        doors=[
            Door(name="inner", hinge=(4.0, 1.0), yaw=math.pi / 2, opens="right"),
            Door(name="exit", hinge=(6.0, 0.0), yaw=0.0, locked=True),
        ],
        furniture=[Furniture(name="table", center=(2.0, 2.0), size=(1.0, 0.6, 0.75))],
        container_areas=[ContainerArea(start=(1.0, 2.63), end=(3.0, 2.63), facing=-math.pi / 2)],
    )


def occupied_at(grid: Grid, x: float, y: float) -> bool:
    return bool(grid.occupied[grid.world_to_cell(x, y)])


def connected(apartment: Apartment, doors: str) -> bool:
    grid = rasterize(apartment, 0.05, doors)  # type: ignore[arg-type]
    labels, _ = ndimage.label(traversable(grid, ROBOT_RADIUS))
    west = labels[grid.world_to_cell(1.0, 1.0)]
    east = labels[grid.world_to_cell(6.0, 1.5)]
    return bool(west) and west == east


def test_doorway_blocked_when_closed_and_free_when_open() -> None:
    apartment = two_rooms()
    assert occupied_at(rasterize(apartment, 0.05, "closed"), *DOORWAY)
    assert not occupied_at(rasterize(apartment, 0.05, "open"), *DOORWAY)
    assert connected(apartment, "open")
    assert not connected(apartment, "closed")


def test_locked_door_always_blocks() -> None:
    apartment = two_rooms()
    for doors in ("open", "closed"):
        assert occupied_at(rasterize(apartment, 0.05, doors), *EXIT)  # type: ignore[arg-type]


def test_walls_furniture_and_extra_boxes_are_occupied() -> None:
    apartment = two_rooms()
    extra = np.array([[6.5, 2.0], [7.0, 2.0], [7.0, 2.5], [6.5, 2.5]])
    grid = rasterize(apartment, 0.05, "open", extra_footprints=[extra])
    assert occupied_at(grid, 2.0, 0.0)  # a wall
    assert occupied_at(grid, 8.0, 3.0)  # a closed corner
    assert occupied_at(grid, 2.0, 2.0)  # the table
    assert occupied_at(grid, 6.75, 2.25)  # the extra box
    assert not occupied_at(grid, 1.0, 1.0)
    assert not occupied_at(rasterize(apartment, 0.05, "open"), 6.75, 2.25)


def test_outside_the_rooms_is_not_traversable() -> None:
    grid = rasterize(two_rooms(), 0.05, "open")
    free = traversable(grid, ROBOT_RADIUS)
    assert not free[grid.world_to_cell(-0.2, -0.2)]
    assert free[grid.world_to_cell(1.0, 1.0)]
    assert not free[grid.world_to_cell(0.2, 1.0)]  # closer to the wall than the robot's radius


def test_world_cell_round_trip() -> None:
    grid = rasterize(two_rooms(), 0.05)
    rows, cols = np.indices(grid.occupied.shape)
    xs, ys = grid.cell_to_world(rows.ravel(), cols.ravel())
    back_rows, back_cols = grid.world_to_cell(xs, ys)
    assert np.array_equal(back_rows, rows.ravel()) and np.array_equal(back_cols, cols.ravel())
    row, col = grid.world_to_cell(3.21, 1.07)
    x, y = grid.cell_to_world(row, col)
    assert abs(x - 3.21) <= grid.resolution / 2 and abs(y - 1.07) <= grid.resolution / 2
    assert grid.inside(row, col) and not grid.inside(-1, col) and not grid.inside(row, grid.occupied.shape[1])


def test_rasterize_is_fast_on_the_largest_shipped_apartment() -> None:
    paths = sorted(APARTMENTS_DIR.glob("*.yaml"))
    if not paths:
        pytest.skip("no shipped apartments")
    largest = max((load_apartment(p) for p in paths), key=lambda a: a.floor_area)
    times = []
    for _ in range(5):
        start = time.perf_counter()
        rasterize(largest, 0.05, "closed")
        times.append(time.perf_counter() - start)
    assert statistics.median(times) < 0.05


def test_an_absurd_grid_is_refused_not_allocated() -> None:
    """Apartments built in code skip the loader's limits; the grid refuses before allocating."""
    from himos_skills.sim.occupancy import GridTooLargeError

    base = two_rooms()
    far = Room.model_construct(name="far", kind="bedroom", min=(1e5, 1e5), max=(1e5 + 3, 1e5 + 3))
    huge = Apartment.model_construct(**{**dict(base), "rooms": [*base.rooms, far]})
    start = time.perf_counter()
    with pytest.raises(GridTooLargeError, match="exceed"):
        rasterize(huge, 0.05)
    assert time.perf_counter() - start < 0.5
    nan_room = Room.model_construct(name="nan", kind="bedroom", min=(math.nan, 0.0), max=(1.0, 1.0))
    with pytest.raises(GridTooLargeError, match="not finite"):
        rasterize(Apartment.model_construct(**{**dict(base), "rooms": [nan_room]}), 0.05)
    with pytest.raises(ValueError, match="resolution"):
        rasterize(base, math.nan)


def test_wall_junctions_lengthen_only_the_ends_that_meet_a_wall() -> None:
    from himos_skills.sim.occupancy import wall_boxes

    walls = [Wall(start=(0.0, 0.0), end=(2.0, 0.0)), Wall(start=(2.0, 0.0), end=(2.0, 2.0)), Wall(start=(1.0, 0.0), end=(1.0, -1.0)), Wall(start=(5.0, 5.0), end=(6.0, 5.0))]
    boxes = wall_boxes(walls, 0.2)
    xs = boxes[0][:, 0]
    assert xs.min() == pytest.approx(0.0) and xs.max() == pytest.approx(2.1)  # free start, corner end
    assert boxes[2][:, 1].max() == pytest.approx(0.1)  # a T-junction on wall 0's middle
    assert boxes[3][:, 0].min() == pytest.approx(5.0) and boxes[3][:, 0].max() == pytest.approx(6.0)  # alone
