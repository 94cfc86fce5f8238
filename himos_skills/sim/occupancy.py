"""Top-down occupancy grids of an apartment: what blocks a robot, cell by cell.

The grid is the common ground of the generator's reachability check, spawn sampling and
the planners' cost maps, so it is rasterised from the apartment data alone (no PyBullet):
walls as boxes of the apartment's thickness, doors as boxes filling their doorways when
closed (locked doors always), furniture footprints, and any extra boxes the caller adds
(containers sampled per episode).

Conventions: ``occupied[row, col]``, the row index grows with world y and the column with
world x, so ``occupied`` drawn with ``origin="lower"`` looks like the plan. ``origin`` is
the world (x, y) of the lower-left corner of cell (0, 0).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
import dataclasses
from dataclasses import dataclass
from typing import Literal, overload

import numpy as np
from scipy import ndimage
from skimage.draw import polygon as fill_polygon

from himos_skills.errors import HimosError
from himos_skills.sim.apartment import MAX_EXTENT, Apartment, Door, Wall

# Free cells kept around the apartment's bounds, so that walls never touch the grid edge
# and the distance transform sees them as obstacles with free space on both sides.
GRID_MARGIN = 0.25  # m

# Most cells one grid may have: 16 M cells are a 50 m x 50 m home (MAX_EXTENT, the largest
# an apartment file may describe) at 1.25 cm per cell. The guard stands behind the
# loader's limits for apartments built in code: a 1e5 m home once asked for 3.6 TiB.
MAX_GRID_CELLS = 16_000_000

# Two wall endpoints closer than this are taken as one junction (file coordinates are
# written to the millimetre).
JUNCTION_TOLERANCE = 1e-3  # m


@dataclass(frozen=True, eq=False)
class Grid:
    """A boolean occupancy grid over the plan, with its placement in the world."""

    occupied: np.ndarray  # bool (rows, cols); row index grows with y, col with x
    origin: tuple[float, float]  # world (x, y) of the lower-left corner of cell (0, 0)
    resolution: float  # metres per cell
    # cells whose centre lies in some room (None: unknown, every cell counts as indoors);
    # filled by rasterize() so traversable() can leave out the outside of the apartment
    rooms: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape  # type: ignore[return-value]

    @overload
    def world_to_cell(self, x: float, y: float) -> tuple[int, int]: ...
    @overload
    def world_to_cell(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...
    def world_to_cell(self, x, y):  # type: ignore[no-untyped-def]
        """(row, col) of the cell containing world point (x, y); arrays give arrays.

        Points outside the grid give indices outside it; check with :meth:`inside`.
        """
        col = np.floor((np.asarray(x, dtype=float) - self.origin[0]) / self.resolution).astype(int)
        row = np.floor((np.asarray(y, dtype=float) - self.origin[1]) / self.resolution).astype(int)
        if row.ndim == 0:
            return int(row), int(col)
        return row, col

    @overload
    def cell_to_world(self, row: int, col: int) -> tuple[float, float]: ...
    @overload
    def cell_to_world(self, row: np.ndarray, col: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...
    def cell_to_world(self, row, col):  # type: ignore[no-untyped-def]
        """World (x, y) of the centre of cell (row, col); arrays give arrays."""
        x = self.origin[0] + (np.asarray(col, dtype=float) + 0.5) * self.resolution
        y = self.origin[1] + (np.asarray(row, dtype=float) + 0.5) * self.resolution
        if x.ndim == 0:
            return float(x), float(y)
        return x, y

    def inside(self, row: int, col: int) -> bool:
        """Whether (row, col) indexes a cell of this grid."""
        rows, cols = self.occupied.shape
        return 0 <= row < rows and 0 <= col < cols


class GridTooLargeError(HimosError):
    """An apartment whose grid would not fit in memory (or is not a number of cells at all)."""


def empty_grid(apartment: Apartment, resolution: float) -> Grid:
    """A free grid over the apartment's bounds plus :data:`GRID_MARGIN`; refuses absurd sizes."""
    (x0, y0), (x1, y1) = apartment.bounds
    width, height = x1 - x0 + 2 * GRID_MARGIN, y1 - y0 + 2 * GRID_MARGIN
    if not (math.isfinite(width) and math.isfinite(height) and math.isfinite(resolution)):
        raise GridTooLargeError(f"apartment '{apartment.name}': its bounds {apartment.bounds} are not finite numbers")
    cols = int(math.ceil(width / resolution))
    rows = int(math.ceil(height / resolution))
    if rows * cols > MAX_GRID_CELLS:
        raise GridTooLargeError(
            f"apartment '{apartment.name}' spans {width:.1f} m x {height:.1f} m: {rows} x {cols} cells at {resolution} m "
            f"exceed the {MAX_GRID_CELLS} cells a grid may have (apartment files may span at most {MAX_EXTENT:g} m)"
        )
    origin = (x0 - GRID_MARGIN, y0 - GRID_MARGIN)
    return Grid(np.zeros((rows, cols), dtype=bool), origin, resolution)


def mark_polygon(grid: Grid, corners: np.ndarray) -> None:
    """Mark the cells whose centres lie inside the polygon ``corners`` (world, shape (n, 2))."""
    # skimage puts pixel (r, c)'s centre at (r, c), hence the half-cell shift
    cols = (corners[:, 0] - grid.origin[0]) / grid.resolution - 0.5
    rows = (corners[:, 1] - grid.origin[1]) / grid.resolution - 0.5
    rr, cc = fill_polygon(rows, cols, shape=grid.occupied.shape)
    grid.occupied[rr, cc] = True


def segment_box(start: np.ndarray, end: np.ndarray, thickness: float, extend_start: float = 0.0, extend_end: float = 0.0) -> np.ndarray:
    """Corners (4, 2) of a box of ``thickness`` around the segment, optionally lengthened at each end."""
    direction = end - start
    direction = direction / np.linalg.norm(direction)
    normal = np.array([-direction[1], direction[0]]) * thickness / 2
    a = start - direction * extend_start
    b = end + direction * extend_end
    return np.array([a - normal, b - normal, b + normal, a + normal])


def _junction_ends(starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """(n, 2) bool: whether each wall's start and end lies on another wall (a corner or T-junction).

    All endpoints against all segments at once: this runs on every load and every raster, and
    a hand-written home may hold hundreds of walls.
    """
    points = np.concatenate([starts, ends])  # (2n, 2)
    seg = ends - starts
    lengths_sq = np.maximum((seg**2).sum(axis=1), 1e-12)
    rel = points[:, None, :] - starts[None, :, :]  # (2n, n, 2)
    t = np.clip((rel * seg[None]).sum(axis=2) / lengths_sq[None], 0.0, 1.0)
    distance = np.linalg.norm(rel - t[..., None] * seg[None], axis=2)
    n = len(starts)
    own = np.arange(2 * n) % n
    distance[np.arange(2 * n), own] = np.inf  # a wall's own ends are on itself
    touches = (distance < JUNCTION_TOLERANCE).any(axis=1)
    return np.stack([touches[:n], touches[n:]], axis=1)


def wall_boxes(walls: Sequence[Wall], thickness: float) -> list[np.ndarray]:
    """Footprints of the walls.

    An end that meets another wall is lengthened by half the thickness, so corners are
    closed; a free end (a doorway's jamb) is not, so a doorway keeps its full width.
    """
    starts = np.array([w.start for w in walls], dtype=float).reshape(-1, 2)
    ends = np.array([w.end for w in walls], dtype=float).reshape(-1, 2)
    junctions = _junction_ends(starts, ends)
    boxes = []
    for i in range(len(walls)):
        ext_a = thickness / 2 if junctions[i, 0] else 0.0
        ext_b = thickness / 2 if junctions[i, 1] else 0.0
        boxes.append(segment_box(starts[i], ends[i], thickness, ext_a, ext_b))
    return boxes


def door_box(door: Door, thickness: float) -> np.ndarray:
    """Footprint of a closed door: it fills its doorway across the wall's thickness."""
    return segment_box(np.asarray(door.hinge, dtype=float), np.asarray(door.latch, dtype=float), thickness)


LEAF_THICKNESS = 0.06  # m: a 4 cm door leaf and its handles


def door_leaf_box(door: Door, angle: float, thickness: float = LEAF_THICKNESS) -> np.ndarray:
    """Footprint of a door's leaf swung ``angle`` rad open (it stands in the room it opens into)."""
    yaw = door.yaw + door.swing_sign * angle
    tip = (door.hinge[0] + door.width * math.cos(yaw), door.hinge[1] + door.width * math.sin(yaw))
    return segment_box(np.asarray(door.hinge, dtype=float), np.asarray(tip, dtype=float), thickness)


def rasterize(
    apartment: Apartment,
    resolution: float = 0.05,
    doors: Literal["open", "closed"] = "open",
    extra_footprints: Sequence[np.ndarray] = (),
    below: float | None = None,
) -> Grid:
    """Rasterise walls, doors, furniture and extra boxes into a boolean occupancy grid.

    ``doors="closed"`` blocks every doorway with its door; ``"open"`` leaves interior
    doorways free (the swung-open leaf is not drawn). Locked doors block either way, as
    they never open; leafless openings never block. ``extra_footprints`` are (4, 2) corner
    arrays (e.g. the containers of an episode). Furniture blocks its whole footprint (what a
    robot, taller than any table, meets) unless ``below`` is given: then only what stands
    on the floor up to that height, i.e. the legs of a table whose top is higher (where a
    target of that height may stand).
    """
    if not resolution > 0:  # NaN too
        raise ValueError(f"resolution must be positive; got {resolution}")
    grid = empty_grid(apartment, resolution)
    thickness = apartment.wall_thickness
    boxes = wall_boxes(apartment.walls, thickness)
    boxes += [door_box(d, thickness) for d in apartment.doors if d.locked or doors == "closed"]
    if below is None:
        boxes += [f.corners() for f in apartment.furniture]
    else:
        boxes += [corners for f in apartment.furniture for corners in f.floor_footprints(below)]
    boxes += [np.asarray(c, dtype=float) for c in extra_footprints]
    for corners in boxes:
        mark_polygon(grid, corners)
    return dataclasses.replace(grid, rooms=room_mask(apartment, grid))


def room_mask(apartment: Apartment, grid: Grid) -> np.ndarray:
    """Cells whose centre lies inside some room rectangle (rooms are axis-aligned)."""
    mask = np.zeros(grid.occupied.shape, dtype=bool)
    for room in apartment.rooms:
        mask[rect_slices(grid, room.min, room.max)] = True
    return mask


def rect_slices(grid: Grid, lo: tuple[float, float], hi: tuple[float, float]) -> tuple[slice, slice]:
    """Row and column slices of the cells whose centres lie in the rectangle [lo, hi]."""
    def span(a: float, b: float, origin: float) -> slice:
        first = max(int(math.ceil((a - origin) / grid.resolution - 0.5)), 0)
        last = int(math.floor((b - origin) / grid.resolution - 0.5))
        return slice(first, max(last + 1, first))

    return span(lo[1], hi[1], grid.origin[1]), span(lo[0], hi[0], grid.origin[0])


def room_cells(apartment: Apartment, grid: Grid, room_name: str) -> tuple[slice, slice]:
    """Row and column slices of the grid covering one room (by name)."""
    room = next(r for r in apartment.rooms if r.name == room_name)
    return rect_slices(grid, room.min, room.max)


def clearance_map(grid: Grid) -> np.ndarray:
    """Distance (metres) from each cell to the nearest occupied cell's edge; 0 on occupied cells.

    The Euclidean distance transform measures centre to centre; half a cell is taken off so
    the value is a lower bound of the true distance to the obstacle's boundary.
    """
    if not grid.occupied.any():
        return np.full(grid.occupied.shape, np.inf)
    distance = ndimage.distance_transform_edt(~grid.occupied)
    return np.maximum(distance - 0.5, 0.0) * grid.resolution


def traversable(grid: Grid, clearance: float) -> np.ndarray:
    """Cells a robot of radius ``clearance`` may centre on: free, farther than it from obstacles.

    Cells outside every room (``grid.rooms``) are excluded too: the robot never leaves the
    apartment, and the space beyond the outer walls is free but meaningless.
    """
    free = clearance_map(grid) > clearance
    if grid.rooms is not None:
        free &= grid.rooms
    return free
