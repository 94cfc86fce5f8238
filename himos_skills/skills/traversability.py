"""The navigation skills' traversability map: the known floor plan with the current doors.

The paper's navigation plans on a prior known traversability map with a 0.2 m inflation
radius (supplementary Sec. C), "simply to avoid recomputing the navigation graph at every
step". Ours is the apartment's occupancy with this episode's containers and free targets,
and with every door that is currently closed blocking its doorway, so a closed door blocks
navigation until it is opened. The inflation is the robot's own radius where that exceeds
0.2 m (a robot-specific radius, as the authors use on the real robot).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from himos_skills.planning.grid_planner import CostField
from himos_skills.sim.objects import Articulated, ContainerBody, DoorBody, grow_box, target_footprint
from himos_skills.sim.occupancy import Grid, door_box, door_leaf_box, rasterize, traversable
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
        self._field: tuple[np.ndarray, tuple[float, float], CostField] | None = None  # the map, a start, its whole sweep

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

    def cost_field(self, start: tuple[float, float], stop_at: tuple[float, float] | None = None) -> CostField:
        """Shortest paths from ``start`` on the grid as it is now; one whole sweep per start serves every goal.

        A decision sweeps the grid from where the robot stands for the frontier's
        reachability, and its navigation then plans from the same spot: the sweep is kept
        (for this grid and start) and answers the plan too. A request with ``stop_at`` and
        no kept sweep gets a sweep that stops at that goal (not kept). The paths are the
        same either way: a Dijkstra sweep's distances and predecessors up to a cell do not
        change once that cell is reached.
        """
        traversable, grid = self.get()
        start = (float(start[0]), float(start[1]))
        if self._field is not None and self._field[0] is traversable and self._field[1] == start:
            return self._field[2]
        if stop_at is not None:
            return CostField(traversable, grid, start, stop_at=stop_at)
        field = CostField(traversable, grid, start)
        self._field = (traversable, start, field)
        return field


CLEARANCE_REACH = 1.0  # m beyond a moving part's width (around its door or container) where connections are compared
CLEAR_BISECTIONS = 6  # halvings of the joint interval: about 0.01 rad between the open threshold and the magic opening
CLEAR_MARGIN = 0.03  # rad (m) above the planner's own threshold to aim for (the push stops up to half an increment short)
EIGHT_NEIGHBOURS = np.ones((3, 3), dtype=bool)  # the planner's moves (skimage MCP_Geometric)


def _regions(cache: TraversabilityCache, body: Articulated, position: float) -> tuple[np.ndarray, Grid]:
    """The planner's connected regions (labels, 0 where untraversable) with ``body``'s joint at ``position`` (left there)."""
    body.set_joint_position(position)
    cache.invalidate()  # the cache's key rounds joint positions to 0.01
    traversable, grid = cache.get()
    labels, _ = ndimage.label(traversable, structure=EIGHT_NEIGHBOURS)
    return labels, grid


def _window(body: Articulated, grid: Grid, shape: tuple[int, ...]) -> tuple[slice, slice]:
    """The cells around the object within its moving part's reach plus ``CLEARANCE_REACH``."""
    if isinstance(body, DoorBody):
        centre, reach = np.asarray(body.spec.center, dtype=float), body.spec.width
    else:
        assert isinstance(body, ContainerBody)
        centre, reach = np.asarray(body.pose[:2], dtype=float), max(body.model.width, body.model.depth)
    radius = reach + CLEARANCE_REACH
    (r0, c0), (r1, c1) = grid.world_to_cell(*(centre - radius)), grid.world_to_cell(*(centre + radius))
    return slice(max(r0, 0), min(r1, shape[0] - 1) + 1), slice(max(c0, 0), min(c1, shape[1] - 1) + 1)


def _cuts(reference: np.ndarray, labels: np.ndarray) -> bool:
    """Whether ``labels`` splits a region of ``reference`` among the cells traversable in both."""
    both = (reference > 0) & (labels > 0)
    pairs = np.unique(np.stack([reference[both], labels[both]]), axis=1)
    return bool(pairs.shape[1] > np.unique(pairs[0]).size)


def keeps_connections(cache: TraversabilityCache, body: Articulated) -> bool:
    """Whether the moving part where it is now cuts no way the planner has with it at its magic opening.

    Compared over the cells around the object (:func:`_window`) that are traversable both
    ways: two of them connected with the part wide open must still be connected. A room door
    left at 1.35 rad shut 5 of the 21 unseen doorways to TIAGo's planner; a cabinet door
    pulled to 1.24 rad (magic: 1.57) closed the corridor past it in unseen_04. The part is
    put back where it was.
    """
    position = body.joint_position
    try:
        reference, grid = _regions(cache, body, body.magic_open_position)
        window = _window(body, grid, reference.shape)
        labels, _ = _regions(cache, body, position)
        return not _cuts(reference[window], labels[window])
    finally:
        body.set_joint_position(position)
        cache.invalidate()


def clear_position(cache: TraversabilityCache, body: Articulated) -> float:
    """The smallest joint position past the open threshold at which the part cuts no way (:func:`keeps_connections`), plus a margin.

    The planner's own answer, by bisection between the open threshold and the magic opening,
    with everything else as it is; the physical opening aims for it where the arm can follow
    (its usual aim is the threshold plus 0.25 rad). The part is put back where it was.
    """
    position = body.joint_position
    try:
        reference, grid = _regions(cache, body, body.magic_open_position)
        window = _window(body, grid, reference.shape)

        def clear(at: float) -> bool:
            labels, _ = _regions(cache, body, at)
            return not _cuts(reference[window], labels[window])

        low, high = body.open_threshold, body.magic_open_position
        if clear(low):
            return low
        for _ in range(CLEAR_BISECTIONS):
            middle = (low + high) / 2
            low, high = (low, middle) if clear(middle) else (middle, high)
        return min(high + CLEAR_MARGIN, body.magic_open_position)
    finally:
        body.set_joint_position(position)
        cache.invalidate()
