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

from himos_skills.sim.objects import DoorBody, grow_box, target_footprint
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
