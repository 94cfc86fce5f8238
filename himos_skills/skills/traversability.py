"""The navigation skills' traversability map: the known floor plan with the current doors.

The paper's navigation plans on a prior known traversability map with a 0.2 m inflation
radius (supplementary Sec. C), "simply to avoid recomputing the navigation graph at every
step". Ours is the apartment's occupancy with this episode's containers and free targets,
and with every door that is currently closed blocking its doorway, so a closed door blocks
navigation until it is opened. The inflation is the robot's own radius where that exceeds
0.2 m (a robot-specific radius, as the authors use on the real robot).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from himos_skills.sim.apartment import Door
from himos_skills.sim.objects import DoorBody, grow_box, target_footprint
from himos_skills.sim.occupancy import LEAF_THICKNESS, Grid, door_box, door_leaf_box, rasterize, traversable
from himos_skills.sim.world import World

LEAF_MOVED = 0.05  # rad or m: a door leaf or container part moved out this far is an obstacle of its own
PAPER_INFLATION = 0.2  # m, supplementary Sec. C
RESOLUTION = 0.05  # m per cell of the navigation grid
# a cell centre may lie up to half a diagonal (3.5 cm) off the true pose, and the world's
# collision margin is 5 mm: waypoints must be collision-free for the real footprint
GRID_MARGIN = 0.75 * RESOLUTION + 0.005


def leaf_footprint(door: DoorBody) -> np.ndarray:
    """Footprint of a door's leaf at its current angle (an open leaf stands in the room)."""
    return door_leaf_box(door.spec, door.joint_position)


class TraversabilityCache:
    """Recomputes the grid only when the set of closed doors changes."""

    def __init__(self, world: World, inflation: float | None = None) -> None:
        self.world = world
        radius = max(PAPER_INFLATION, world.robot.spec.base_radius)
        self.inflation = radius + GRID_MARGIN if inflation is None else inflation
        self._key: tuple[bool, ...] | None = None
        self._grid: Grid | None = None
        self._traversable: np.ndarray | None = None

    def invalidate(self) -> None:
        self._key = None

    def get(self) -> tuple[np.ndarray, Grid]:
        world = self.world
        # one cache per episode: containers are fixed within it; doors change when opened
        key = tuple(round(d.joint_position, 2) for d in world.doors) + tuple(round(c.joint_position, 2) for c in world.containers)
        if key != self._key or self._grid is None or self._traversable is None:
            extra = [c.footprint() for c in world.containers]
            extra += [door_box(d.spec, world.apartment.wall_thickness) for d in world.doors if not d.is_open]
            # thin moving parts are grown by half a cell: the raster marks cells whose centres lie
            # inside a polygon, and a 4 cm leaf between two centres would mark none
            extra += [grow_box(leaf_footprint(d), RESOLUTION / 2) for d in world.doors if d.joint_position > LEAF_MOVED]
            extra += [grow_box(c.open_part_footprint(), RESOLUTION / 2) for c in world.containers if c.joint_position > LEAF_MOVED]
            extra += [target_footprint(t.model, float(t.position[0]), float(t.position[1])) for t in world.targets if t.container is None]
            self._grid = rasterize(world.apartment, RESOLUTION, doors="open", extra_footprints=extra)
            self._traversable = traversable(self._grid, self.inflation)
            self._key = key
        return self._traversable, self._grid


PAST_THE_WALL = 0.3  # m from the doorway's centre line where a passage end lies, at least
BEYOND_THE_LEAF = 0.15  # m past the leaf's reach (its width) for the end on the side it swings into
END_SEARCH = 2.0  # m from the doorway's centre within which the ends are looked for
PASSABLE_BISECTIONS = 6  # halvings of the angle interval: about 0.01 rad between the threshold and the magic opening
PASSABLE_MARGIN = 0.03  # rad above the planner's own threshold to aim for (the push stops up to half an increment short)
EIGHT_NEIGHBOURS = np.ones((3, 3), dtype=bool)  # the planner's moves (skimage MCP_Geometric)


def leaf_clear_angle(door: Door, inflation: float) -> float:
    """A conservative leaf angle (rad) at which a disk of ``inflation`` passes straight through the doorway.

    A leaf swung ``a`` open stands ``width * cos(a)`` into the doorway at its tip; the disk
    must pass between that tip (the leaf drawn half its thickness wide, then grown half a
    cell) and the far jamb, with another half cell for the raster. A robot that can veer
    round the tip needs less (:func:`passable_angle` asks the planner); on every shipped home
    and both robots, each doorway the planner passes at the magic 1.7 rad it passes at this
    angle plus 0.02 rad. ``pi`` where no angle lets the disk through.
    """
    needed = 2.0 * inflation + LEAF_THICKNESS / 2 + RESOLUTION
    ratio = 1.0 - needed / door.width
    return math.acos(ratio) if ratio > -1.0 else math.pi


def _labels(cache: TraversabilityCache, door: DoorBody, angle: float) -> tuple[np.ndarray, Grid]:
    """The planner's connected regions with the door's leaf at ``angle`` (the leaf is left there)."""
    door.set_joint_position(angle)
    cache.invalidate()  # the cache's key rounds joint positions to 0.01 rad
    traversable, grid = cache.get()
    labels, _ = ndimage.label(traversable, structure=EIGHT_NEIGHBOURS)
    return labels, grid


def _connects(cache: TraversabilityCache, door: DoorBody, angle: float, ends: tuple[tuple[int, int], tuple[int, int]]) -> bool:
    labels, _ = _labels(cache, door, angle)
    return bool(labels[ends[0]] != 0 and labels[ends[0]] == labels[ends[1]])


def doorway_ends(cache: TraversabilityCache, door: DoorBody) -> tuple[tuple[int, int], tuple[int, int]] | None:
    """Two cells, one each side of the doorway, that the planner connects with the door wide open.

    On the side the leaf swings into the cell lies beyond the leaf's reach (a cell beside a
    leaf at 1.3 rad is reached without passing it), on the other at least ``PAST_THE_WALL``
    out; of the cells that share a connected region, the ones nearest the doorway. Cells,
    not fixed offsets: furniture stands 0.7 m inside some bathroom doors, and a doorway can
    open onto a corridor running along it. None where the planner has no way through even
    wide open. The leaf is put back.
    """
    original = door.joint_position
    try:
        labels, grid = _labels(cache, door, door.magic_open_position)
        centre, normal = np.asarray(door.spec.center, dtype=float), np.asarray(door.spec.normal, dtype=float)
        (r0, c0), (r1, c1) = grid.world_to_cell(*(centre - END_SEARCH)), grid.world_to_cell(*(centre + END_SEARCH))
        r0, c0 = max(r0, 0), max(c0, 0)
        r1, c1 = min(r1, labels.shape[0] - 1), min(c1, labels.shape[1] - 1)
        rows, cols = np.mgrid[r0 : r1 + 1, c0 : c1 + 1]
        x, y = grid.cell_to_world(rows, cols)
        depth = (x - centre[0]) * normal[0] + (y - centre[1]) * normal[1]
        distance = np.hypot(x - centre[0], y - centre[1])
        window = labels[r0 : r1 + 1, c0 : c1 + 1]
        swing = (window > 0) & (depth >= PAST_THE_WALL) & (distance >= door.spec.width + BEYOND_THE_LEAF) & (distance <= END_SEARCH)
        other = (window > 0) & (depth <= -PAST_THE_WALL) & (distance <= END_SEARCH)
        shared = np.intersect1d(window[swing], window[other])
        if shared.size == 0:
            return None
        swing &= np.isin(window, shared)
        i = int(np.argmin(np.where(swing, distance, np.inf)))
        other &= window == window.flat[i]
        j = int(np.argmin(np.where(other, distance, np.inf)))
        return (int(rows.flat[i]), int(cols.flat[i])), (int(rows.flat[j]), int(cols.flat[j]))
    finally:
        door.set_joint_position(original)
        cache.invalidate()


def doorway_passable(cache: TraversabilityCache, door: DoorBody) -> bool | None:
    """Whether the planner passes the door's doorway with its leaf where it is (None: not even wide open)."""
    ends = doorway_ends(cache, door)
    if ends is None:
        return None
    original = door.joint_position
    try:
        return _connects(cache, door, original, ends)
    finally:
        door.set_joint_position(original)
        cache.invalidate()


def passable_angle(cache: TraversabilityCache, door: DoorBody) -> float:
    """The smallest leaf angle at which this map lets the robot through the door's doorway, plus a margin.

    A physically opened door stops where the arm stops; left at the usual 1.35 rad aim, 5 of
    the 21 unseen doorways stayed shut to TIAGo's planner, and Greedy lost its k = 2 episodes
    behind them. The answer is the planner's own: a way between :func:`doorway_ends`, found
    by bisection between the open threshold and the magic opening, with every other door as
    it is. Where no such ends exist, :func:`leaf_clear_angle`. The leaf is put back.
    """
    ends = doorway_ends(cache, door)
    if ends is None:
        return leaf_clear_angle(door.spec, cache.inflation)
    original = door.joint_position
    try:
        low, high = door.open_threshold, door.magic_open_position
        if _connects(cache, door, low, ends):
            return low
        for _ in range(PASSABLE_BISECTIONS):
            middle = (low + high) / 2
            low, high = (low, middle) if _connects(cache, door, middle, ends) else (middle, high)
        return min(high + PASSABLE_MARGIN, door.magic_open_position)
    finally:
        door.set_joint_position(original)
        cache.invalidate()
