"""The map's RGB encoding and its egocentric crops: scale, heading alignment and colours.

Scale and alignment are checked by drawing a marker at a known offset ahead of / left of the
robot into a synthetic map and finding it where the crop's resolution says it must be.
Colours are checked on a real episode of the two-room apartment.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from skimage.draw import disk

from himos_skills.mapping import palette
from himos_skills.mapping.config import MapConfig
from himos_skills.mapping.encoding import colour_table, egocentric_crop, encode_rgb
from himos_skills.mapping.frontiers import project_to_circle
from himos_skills.mapping.semantic_map import SemanticMap
from himos_skills.sim.apartment import Apartment
from himos_skills.sim.episode import sample_episode
from himos_skills.sim.robot import BasePose
from himos_skills.sim.semantics import SemanticClass
from himos_skills.sim.world import World
from himos_skills.skills.context import COARSE_HALF_EXTENT, FRONTIER_CIRCLE_MARGIN, Frontier, SkillContext

CFG = MapConfig()
MARKER = palette.WALL


def marker_map(robot: tuple[float, float, float], forward: float, left: float) -> tuple[SemanticMap, np.ndarray]:
    """A 20 m map, all unknown but for a small WALL disk ``forward`` ahead and ``left`` of the robot."""
    smap = SemanticMap(((0.0, 0.0), (20.0, 20.0)), (1.0, 1.0, 0.0, 0.0))
    x, y, yaw = robot
    mx = x + forward * math.cos(yaw) - left * math.sin(yaw)
    my = y + forward * math.sin(yaw) + left * math.cos(yaw)
    r, c = smap.world_to_cell(mx, my)
    rr, cc = disk((int(r), int(c)), 0.1 / smap.resolution, shape=smap.shape)
    smap.label[rr, cc] = SemanticClass.WALL
    table = np.zeros((256, 3), dtype=np.uint8)
    table[SemanticClass.WALL] = MARKER
    return smap, encode_rgb(smap, table)


def marker_pixel(crop: np.ndarray) -> tuple[float, float]:
    hits = np.argwhere((crop == MARKER).all(axis=-1))
    assert len(hits), "marker not in the crop"
    row, col = hits.mean(axis=0)
    return float(row), float(col)


def predicted_pixel(size: int, resolution: float, forward: float, left: float) -> tuple[float, float]:
    """Pixel centres sit at (i + 0.5 - size / 2) * resolution: forward is up, left is left."""
    return size / 2 - 0.5 - forward / resolution, size / 2 - 0.5 - left / resolution


YAWS = [0.0, math.pi / 2, 2.3, math.pi, -1.0]


@pytest.mark.parametrize("yaw", YAWS)
def test_coarse_crop_scale_and_heading(yaw: float) -> None:
    """224 x 224 at 6.6 cm: a marker 4 m ahead, 2.5 m left lands 60.6 px up, 37.9 px left of centre."""
    robot = (10.0, 10.0, yaw)
    for forward, left in ((4.0, 2.5), (-3.0, -5.0), (6.5, 0.0)):
        smap, image = marker_map(robot, forward, left)
        crop = egocentric_crop(image, smap, robot, CFG.coarse_size, CFG.coarse_resolution)
        assert crop.shape == (224, 224, 3) and crop.dtype == np.uint8
        row, col = marker_pixel(crop)
        want_row, want_col = predicted_pixel(224, 0.066, forward, left)
        assert abs(row - want_row) <= 1.0 and abs(col - want_col) <= 1.0, (forward, left, row, col, want_row, want_col)


@pytest.mark.parametrize("yaw", YAWS)
def test_fine_crop_scale_and_heading(yaw: float) -> None:
    """84 x 84 at 3.3 cm: the same kind of marker 1 m ahead, 0.5 m left, at twice the pixel scale."""
    robot = (10.0, 10.0, yaw)
    for forward, left in ((1.0, 0.5), (-0.8, -1.0), (0.0, 1.2)):
        smap, image = marker_map(robot, forward, left)
        crop = egocentric_crop(image, smap, robot, CFG.fine_size, CFG.fine_resolution)
        assert crop.shape == (84, 84, 3) and crop.dtype == np.uint8
        row, col = marker_pixel(crop)
        want_row, want_col = predicted_pixel(84, 0.033, forward, left)
        assert abs(row - want_row) <= 1.0 and abs(col - want_col) <= 1.0, (forward, left, row, col, want_row, want_col)


def test_crop_extents_are_the_papers() -> None:
    """14.8 m and 2.77 m squares: a marker just inside the edge is in the crop, one just outside is not."""
    robot = (10.0, 10.0, 0.3)
    for size, resolution in ((CFG.coarse_size, CFG.coarse_resolution), (CFG.fine_size, CFG.fine_resolution)):
        half = size * resolution / 2
        assert half == pytest.approx({224: 7.392, 84: 1.386}[size])
        smap, image = marker_map(robot, half - 0.15, 0.0)
        assert (egocentric_crop(image, smap, robot, size, resolution) == MARKER).all(axis=-1).any()
        smap, image = marker_map(robot, half + 0.15, 0.0)
        assert not (egocentric_crop(image, smap, robot, size, resolution) == MARKER).all(axis=-1).any()


def test_crop_keeps_colours_exact() -> None:
    """Nearest-neighbour sampling: every crop colour is one of the map's colours, never a blend."""
    robot = (10.0, 10.0, 0.77)
    smap, image = marker_map(robot, 2.0, 1.0)
    crop = egocentric_crop(image, smap, robot, CFG.coarse_size, CFG.coarse_resolution)
    assert {tuple(c) for c in crop.reshape(-1, 3)} <= {palette.UNKNOWN, MARKER}


# ---------------------------------------------------------------------------- colours
@pytest.fixture(scope="module")
def world(two_rooms: Apartment) -> Iterator[World]:
    w = World(two_rooms, robot="tiago")
    yield w
    w.close()


def start(world: World, seed: int) -> SkillContext:
    layout = sample_episode(world.apartment, world.catalog, 3, world.robot.spec.base_radius)
    return SkillContext.start(world, layout, "train", seed)


def paint(ctx: SkillContext, label: int, xy: tuple[float, float]) -> tuple[int, int]:
    """Write an instance's label into a few map cells, as if it were mapped there."""
    r, c = ctx.semantic_map.world_to_cell(*xy)
    ctx.semantic_map.label[int(r) - 2 : int(r) + 3, int(c) - 2 : int(c) + 3] = label
    ctx.registry.update(ctx.semantic_map, ctx.steps)
    return int(r), int(c)


def labels_of(world: World, kind: SemanticClass) -> list[int]:
    return [i.label for i in world.semantics.instances_of(kind)]


def test_instance_colour_is_its_slots_fixed_colour_and_the_slot_is_random(world: World) -> None:
    ctx = start(world, seed=1)
    door = labels_of(world, SemanticClass.DOOR)[0]
    cell = paint(ctx, door, (1.0, 1.0))
    mapped = ctx.registry.by_label[door]
    for _ in range(3):
        ctx.wait()
        assert tuple(ctx.map_rgb()[cell]) == palette.SLOT_COLOURS[mapped.slot] == mapped.colour
    # slot colours keep away from the reserved ones and from each other
    colours = np.array(palette.SLOT_COLOURS, dtype=float)
    for reserved in palette.RESERVED:
        assert np.linalg.norm(colours - reserved, axis=1).min() >= palette.MIN_DISTANCE
    slots = set()
    for seed in range(2, 12):
        other = start(world, seed=seed)
        paint(other, door, (1.0, 1.0))
        slots.add(other.registry.by_label[door].slot)
    assert len(slots) > 3  # the first instance of an episode does not always take slot 0


def test_targets_found_searched_and_hidden_colours(world: World) -> None:
    ctx = start(world, seed=1)
    targets = labels_of(world, SemanticClass.TARGET)
    containers = labels_of(world, SemanticClass.CONTAINER)
    door = labels_of(world, SemanticClass.DOOR)[0]
    assert targets and containers
    table = colour_table(ctx.registry, found=set())
    assert all(tuple(table[t]) == palette.TARGET for t in targets)  # one special colour for all
    # an instance mapped too little for a slot is still drawn as an obstacle
    unmapped = [label for label in containers + [door] if label not in ctx.registry.by_label]
    assert unmapped and all(tuple(table[label]) == palette.OBSTACLE for label in unmapped)
    door_cell = paint(ctx, door, (1.0, 1.0))
    box_cell = paint(ctx, containers[0], (2.0, 1.0))
    box = ctx.registry.by_label[containers[0]]
    image = ctx.map_rgb()
    assert tuple(image[box_cell]) == box.colour and tuple(image[door_cell]) == ctx.registry.by_label[door].colour
    ctx.mark_searched(box)
    assert tuple(ctx.map_rgb()[box_cell]) == palette.SEARCHED
    table = colour_table(ctx.registry, found={targets[0]})
    assert tuple(table[targets[0]]) == palette.FOUND
    assert all(tuple(table[t]) == palette.TARGET for t in targets[1:])
    # what local exploration sees: doors and containers as plain obstacles, targets unchanged
    hidden = ctx.map_rgb(hidden_instances=True)
    assert tuple(hidden[door_cell]) == palette.OBSTACLE and tuple(hidden[box_cell]) == palette.OBSTACLE
    table = colour_table(ctx.registry, found=set(), hidden_instances=True)
    assert all(tuple(table[t]) == palette.TARGET for t in targets)
    assert all(tuple(table[c]) == palette.OBSTACLE for c in containers)


def test_stuff_and_trace_colours(world: World) -> None:
    ctx = start(world, seed=1)
    image = ctx.map_rgb()
    smap = ctx.semantic_map
    assert (image[smap.label == SemanticClass.WALL] == palette.WALL).all()
    assert (image[~smap.explored & ~smap.trace] == palette.UNKNOWN).all()
    r, c = smap.world_to_cell(ctx.pose.x, ctx.pose.y)
    assert tuple(image[int(r), int(c)]) == palette.TRACE
    assert tuple(ctx.map_rgb(robot=True)[int(r), int(c)]) == palette.ROBOT


def test_far_frontier_is_drawn_projected_on_the_circle(world: World) -> None:
    """A frontier beyond the coarse map is drawn in FRONTIER_PROJECTED where the circle meets its direction.

    The frontier is a map cell, so the segment to it, and the projected point on it, lie in
    the (rectangular) global map, where the marker is drawn before cropping.
    """
    ctx = start(world, seed=1)
    assert ctx.teleport(BasePose(0.45, 0.45, 0.2))
    pose = ctx.pose
    far = (8.6, 4.6)  # a cell in the global map's margin, 9.2 m away
    bearing = math.atan2(far[1] - pose.y, far[0] - pose.x) - pose.yaw  # to the left of ahead
    radius = COARSE_HALF_EXTENT - FRONTIER_CIRCLE_MARGIN
    drawn, projected = project_to_circle((pose.x, pose.y), far, radius)
    assert projected and math.dist(drawn, (pose.x, pose.y)) < radius
    ctx.frontier = Frontier(point=far, drawn=drawn, projected=projected, size=10)
    crop = ctx.coarse_map()
    hits = np.argwhere((crop == palette.FRONTIER_PROJECTED).all(axis=-1))
    assert len(hits) and not (crop == palette.FRONTIER).all(axis=-1).any()
    row, col = hits.mean(axis=0)
    distance = math.dist((row, col), (111.5, 111.5)) * CFG.coarse_resolution
    assert distance == pytest.approx(math.dist(drawn, (pose.x, pose.y)), abs=2 * CFG.coarse_resolution)
    assert distance <= COARSE_HALF_EXTENT
    forward, left = (111.5 - row), (111.5 - col)
    assert math.atan2(left, forward) == pytest.approx(bearing, abs=0.05)
    # a near frontier keeps its own colour and place
    near = (pose.x + 1.0 * math.cos(pose.yaw), pose.y + 1.0 * math.sin(pose.yaw))
    drawn, projected = project_to_circle((pose.x, pose.y), near, radius)
    assert not projected and drawn == pytest.approx(near)
    ctx.frontier = Frontier(point=near, drawn=drawn, projected=False, size=10)
    crop = ctx.coarse_map()
    hits = np.argwhere((crop == palette.FRONTIER).all(axis=-1))
    assert len(hits) and not (crop == palette.FRONTIER_PROJECTED).all(axis=-1).any()
    assert hits.mean(axis=0) == pytest.approx((111.5 - 1.0 / 0.066, 111.5), abs=1.0)


def test_update_frontier_projects_a_far_frontier(world: World) -> None:
    """End to end: the only unknown space lies beyond 7.4 m, so the chosen point is projected."""
    ctx = start(world, seed=1)
    for door in world.doors:
        world.set_open(door)
    assert ctx.traversability is not None
    ctx.traversability.invalidate()
    smap = ctx.semantic_map
    rows, cols = np.indices(smap.shape)
    x, y = smap.cell_to_world(rows, cols)
    inside = (x > 0.1) & (x < 7.9) & (y > 0.1) & (y < 3.9)
    unknown = inside & (x > 7.2) & (y > 3.2)  # the far corner of the right room, 7.3 m away
    assert ctx.teleport(BasePose(0.45, 0.45, 0.0))
    smap.label[:] = np.where(unknown, 0, np.where(inside, SemanticClass.FLOOR, SemanticClass.WALL))
    ctx._frontier_stamp = -1  # the map was edited by hand: recompute
    frontier = ctx.update_frontier()
    assert frontier is not None
    assert math.dist(frontier.point, (0.45, 0.45)) > COARSE_HALF_EXTENT - FRONTIER_CIRCLE_MARGIN
    assert frontier.projected
    assert math.dist(frontier.drawn, (0.45, 0.45)) == pytest.approx(COARSE_HALF_EXTENT - FRONTIER_CIRCLE_MARGIN - 2 * CFG.coarse_resolution, abs=0.01)
    assert (ctx.coarse_map() == palette.FRONTIER_PROJECTED).all(axis=-1).any()


@pytest.mark.parametrize("hidden", [False, True])
def test_crops_encoded_cell_by_cell_equal_crops_of_the_encoded_map(world: World, hidden: bool) -> None:
    """The policies' crops colour only the cells they sample; they must be the crops of the whole encoded map."""
    ctx = start(world, seed=3)
    for step in range(12):
        ctx.drive(np.array([0.8, 0.4 if step % 4 else -0.6], dtype=np.float32))
    ctx.update_frontier()
    assert ctx.frontier is not None
    table = ctx.colour_table(hidden)
    image = ctx.map_rgb(hidden)
    for yaw in (0.0, 0.7, -2.4, math.pi):
        ctx.world.robot.set_pose(BasePose(ctx.pose.x, ctx.pose.y, yaw))
        assert np.array_equal(ctx.coarse_map(hidden, table=table), ctx.coarse_map(hidden, image=image))
        assert np.array_equal(ctx.fine_map(hidden), ctx.fine_map(hidden, image=image))
