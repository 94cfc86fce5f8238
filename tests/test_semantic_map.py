"""The global semantic map: top-most point per cell, newest frame wins, occupancy, cell frames.

Most tests use hand-made frames from a camera looking straight down, whose pixel offsets
are tiny (fx = 1000), so a pixel's depth alone decides the height of the point it maps
(z = camera height - depth) and where it lands is exact. One test renders a real World.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from himos_skills.mapping.config import MapConfig
from himos_skills.mapping.semantic_map import UNKNOWN_HEIGHT, SemanticMap
from himos_skills.sim.apartment import Apartment
from himos_skills.sim.camera import Frame
from himos_skills.sim.robot import BasePose
from himos_skills.sim.semantics import FIRST_INSTANCE_LABEL, SemanticClass
from himos_skills.sim.world import World

BOUNDS = ((0.0, 0.0), (4.0, 4.0))
# fx = fy = 1000 px: one pixel is 1 mm at 1 m, so neighbouring pixels stay in one 3.3 cm cell
INTRINSICS = (1000.0, 1000.0, 0.0, 0.0)
CAMERA_HEIGHT = 2.0
# columns: right, down, forward; looking straight down (forward = -z), right-handed
LOOK_DOWN = np.stack([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]], axis=1)

F = SemanticClass.FLOOR
W = SemanticClass.WALL
O = SemanticClass.OBSTACLE
DOOR = FIRST_INSTANCE_LABEL


def down_frame(x: float, y: float, heights: list[float], valid: list[bool] | None = None) -> Frame:
    """A 1xN frame from above (x, y): pixel i's point lies at height ``heights[i]``, about (x, y)."""
    depth = np.array([[CAMERA_HEIGHT - h for h in heights]], dtype=np.float32)
    body = np.array([[0 if v else -1 for v in (valid or [True] * len(heights))]], dtype=np.int32)
    return Frame(
        rgb=np.zeros((1, len(heights), 3), dtype=np.uint8),
        depth=depth,
        body=body,
        position=np.array([x, y, CAMERA_HEIGHT]),
        rotation=LOOK_DOWN,
    )


def labels(*values: int) -> np.ndarray:
    return np.array([values], dtype=np.uint8)


@pytest.fixture()
def smap() -> SemanticMap:
    return SemanticMap(BOUNDS, INTRINSICS)


def cell(smap: SemanticMap, x: float, y: float) -> tuple[int, int]:
    r, c = smap.world_to_cell(x, y)
    return int(r), int(c)


def test_grid_covers_bounds_with_margin(smap: SemanticMap) -> None:
    """The map spans the apartment plus the margin at 3.3 cm, so every wall lands inside."""
    cfg = MapConfig()
    assert smap.resolution == cfg.resolution == 0.033
    assert smap.origin == (-cfg.margin, -cfg.margin)
    assert smap.shape == (math.ceil(6.0 / 0.033), math.ceil(6.0 / 0.033))
    assert not smap.explored.any() and (smap.height == UNKNOWN_HEIGHT).all()


def test_top_most_point_in_a_cell_wins(smap: SemanticMap) -> None:
    """Two points in one cell: the higher one's label is kept, whatever the pixel order."""
    for heights, labs in (([0.0, 0.7], (F, O)), ([0.7, 0.0], (O, F))):
        smap.reset()
        frame = down_frame(1.0, 1.0, heights)
        smap.integrate(frame, labels(*labs))
        rc = cell(smap, 1.0, 1.0)
        pts, _ = smap.points(frame, labels(*labs))
        assert len({cell(smap, float(p[0]), float(p[1])) for p in pts}) == 1  # really one cell
        assert smap.label[rc] == O
        assert smap.height[rc] == pytest.approx(0.7, abs=1e-5)
        assert smap.explored.sum() == 1


def test_newer_frame_overwrites_a_cell_it_observes_again(smap: SemanticMap) -> None:
    """A door that swung open leaves floor: the newest frame's top-most point replaces the old one."""
    rc = cell(smap, 2.0, 2.0)
    smap.integrate(down_frame(2.0, 2.0, [2.0 - 0.05]), labels(DOOR))  # the closed leaf, 2 m tall
    assert smap.label[rc] == DOOR
    smap.integrate(down_frame(2.0, 2.0, [0.0]), labels(F))  # opened: the camera now sees floor
    assert smap.label[rc] == F and smap.height[rc] == pytest.approx(0.0, abs=1e-5)
    free, occupied, _ = smap.occupancy()
    assert free[rc] and not occupied[rc]


def test_cells_a_frame_does_not_observe_are_kept(smap: SemanticMap) -> None:
    """Overwriting is per observed cell: the rest of the map is memory, not cleared."""
    smap.integrate(down_frame(1.0, 1.0, [0.5]), labels(O))
    smap.integrate(down_frame(3.0, 3.0, [0.0]), labels(F))
    assert smap.label[cell(smap, 1.0, 1.0)] == O
    assert smap.label[cell(smap, 3.0, 3.0)] == F


def test_invalid_pixels_and_label_none_are_ignored(smap: SemanticMap) -> None:
    """Beyond max depth (the camera reports body -1) and NONE (the robot itself) map nothing."""
    smap.integrate(down_frame(1.0, 1.0, [0.3], valid=[False]), labels(O))  # no return
    smap.integrate(down_frame(2.0, 2.0, [0.3]), labels(SemanticClass.NONE))
    assert not smap.explored.any()
    # a frame mixing both keeps only its valid, labelled pixel even though that one is lower
    smap.integrate(down_frame(3.0, 3.0, [0.0, 0.9, 0.8], valid=[True, False, True]), labels(F, W, SemanticClass.NONE))
    rc = cell(smap, 3.0, 3.0)
    assert smap.label[rc] == F and smap.explored.sum() == 1


def test_points_outside_the_grid_are_dropped(smap: SemanticMap) -> None:
    smap.integrate(down_frame(-5.0, 2.0, [0.0]), labels(F))
    assert not smap.explored.any()


def test_occupancy_free_occupied_unknown(smap: SemanticMap) -> None:
    """Floor and the trace are free, walls and obstacles occupied, unobserved cells unknown."""
    smap.integrate(down_frame(1.0, 1.0, [0.0]), labels(F))
    smap.integrate(down_frame(2.0, 1.0, [2.4]), labels(W))
    smap.integrate(down_frame(3.0, 1.0, [0.7]), labels(O))
    smap.integrate(down_frame(3.0, 2.0, [1.0]), labels(DOOR))
    smap.add_trace(1.0, 3.0)
    free, occupied, unknown = smap.occupancy()
    assert free[cell(smap, 1.0, 1.0)] and free[cell(smap, 1.0, 3.0)]
    assert occupied[cell(smap, 2.0, 1.0)] and occupied[cell(smap, 3.0, 1.0)] and occupied[cell(smap, 3.0, 2.0)]
    assert unknown[cell(smap, 2.5, 3.5)]
    assert not (free & occupied).any() and not (free & unknown).any() and not (occupied & unknown).any()
    assert (free | occupied | unknown).all()
    # the trace is a disk of trace_radius around the pose
    trace_cells = int(smap.trace.sum())
    expected = math.pi * (MapConfig().trace_radius / smap.resolution) ** 2
    assert 0.7 * expected < trace_cells < 1.3 * expected


def test_world_to_cell_round_trip(smap: SemanticMap) -> None:
    """Cell centres map back to their cell, and a point lies within half a cell of its cell's centre."""
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-0.9, 4.9, size=(2, 1000))
    rows, cols = smap.world_to_cell(x, y)
    cx, cy = smap.cell_to_world(rows, cols)
    assert np.all(np.abs(cx - x) <= 0.033 / 2 + 1e-9) and np.all(np.abs(cy - y) <= 0.033 / 2 + 1e-9)
    r2, c2 = smap.world_to_cell(cx, cy)
    assert np.array_equal(r2, rows) and np.array_equal(c2, cols)
    # rows grow with y, columns with x; cell (0, 0)'s lower-left corner is the origin
    assert cell(smap, smap.origin[0] + 1e-6, smap.origin[1] + 1e-6) == (0, 0)
    assert cell(smap, smap.origin[0] + 0.034, smap.origin[1]) == (0, 1)


def test_real_render_maps_floor_ahead_and_the_wall_it_faces(two_rooms: Apartment) -> None:
    """TIAGo at (1.0, 1.0) facing +x: floor along its line of sight, then the wall x = 4 at its face."""
    world = World(two_rooms, robot="tiago")
    try:
        world.robot.set_rest_configuration()
        world.robot.set_pose(BasePose(1.0, 1.0, 0.0))
        frame, semantic = world.render()
        smap = SemanticMap(two_rooms.bounds, world.camera.intrinsics())
        smap.integrate(frame, semantic)
    finally:
        world.close()
    row, _ = smap.world_to_cell(1.0, 1.0)
    line = smap.label[int(row)]
    xs = smap.cell_to_world(np.full(line.shape, row), np.arange(line.size))[0]
    wall_face = 4.0 - two_rooms.wall_thickness / 2
    first_wall = xs[np.argmax(line == W)]
    assert (line == W).any() and abs(first_wall - wall_face) <= 2 * smap.resolution
    # the head camera (1.17 m up, pitched 26 degrees down) first meets the floor about 0.8 m
    # ahead of the base; from there to the wall every observed cell is floor, densely near
    # the robot and with pinholes farther away, where pixels are sparser than cells
    first_floor = xs[np.argmax(line == F)]
    assert 1.6 < first_floor < 2.0
    ahead = (xs >= first_floor) & (xs < wall_face - 2 * smap.resolution)
    assert set(np.unique(line[ahead]).tolist()) <= {0, int(F)}
    assert (line[(xs >= first_floor) & (xs < 2.8)] == F).mean() > 0.95
    assert (line[ahead] == F).mean() > 0.6
    # nothing behind the robot: the camera looks forward
    assert not smap.explored[:, smap.world_to_cell(0.5, 0.0)[1]].any()
    # the wall's top-most point is the wall's height (or as high as the camera sees it)
    assert smap.height[int(row), np.argmax(line == W)] > 1.0
