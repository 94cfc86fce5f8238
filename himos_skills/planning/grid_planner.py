"""Shortest paths on a boolean traversable grid, and waypoints along them.

The instance-navigation skill plans with A* on the traversability map inflated by 0.2 m
and follows waypoints every 0.5 m (paper Sec. IV-B, design.md section 3). We plan with
scikit-image's ``MCP_Geometric`` (fully connected): it returns exact 8-connected grid
shortest paths, as A* would, in about 12 ms on 300x300 cells against 30-45 ms for a plain
heapq loop (design.md section 6). One cost field from the start answers every goal, which
is what the navigation skills need when they compare distances to many instances
(:class:`CostField`).

Grid conventions are those of :mod:`himos_skills.sim.occupancy`: arrays are indexed
``[row, col]`` with rows growing with world y and columns with world x, and a
:class:`~himos_skills.sim.occupancy.Grid` places them in the world.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from skimage.draw import disk
from skimage.graph import MCP_Geometric

from himos_skills.sim.occupancy import Grid

# design.md section 3 (paper Sec. IV-B): the navigation skill's inflation radius and waypoint spacing.
INFLATION_RADIUS = 0.2  # m
WAYPOINT_SPACING = 0.5  # m

# Ours: how far an untraversable goal may be moved to a traversable cell. A goal "slightly in
# front of" a door or cabinet (design.md section 3) can fall inside the inflated band around
# it, which is the robot radius plus the inflation radius (up to about 0.36 + 0.2 m).
GOAL_SNAP_RADIUS = 0.6  # m

# Cost of entering a traversable cell; MCP treats infinite costs as impassable.
FREE_COST = 1.0
BLOCKED_COST = np.inf

# Arc lengths (metres) below this count as zero: repeated points, or a station at the very end.
ARC_EPSILON = 1e-9

Cell = tuple[int, int]
Point = tuple[float, float]


@dataclass(frozen=True, eq=False)
class PlanResult:
    """A planned path: grid cells, their world centres, and whether it gets to the goal.

    ``cells`` and ``points`` run from the (snapped) start to the (snapped) goal; both are
    empty when the goal cannot be reached. ``goal_error`` is how far the path's end lies
    from the requested goal (0 up to half a cell when it was traversable; inf if unreached).
    """

    cells: list[Cell]
    points: np.ndarray  # (N, 2) world xy of the cell centres
    length: float  # metres along ``points``
    reached_goal: bool
    goal_error: float = np.inf

    @staticmethod
    def unreachable() -> "PlanResult":
        return PlanResult(cells=[], points=np.zeros((0, 2)), length=0.0, reached_goal=False)


def inflate(occupied: np.ndarray, grid: Grid, radius: float) -> np.ndarray:
    """The traversable mask: free cells farther than ``radius`` from every occupied cell.

    The Euclidean distance transform measures centre to centre; half a cell is taken off
    (as :func:`himos_skills.sim.occupancy.clearance_map` does) so a kept cell's centre is at
    least ``radius`` from the obstacle cell's edge, not just from its centre.
    """
    occupied = np.asarray(occupied, dtype=bool)
    if not occupied.any():
        return np.ones(occupied.shape, dtype=bool)
    clearance = (ndimage.distance_transform_edt(~occupied) - 0.5) * grid.resolution
    return clearance > radius


def path_length(points: np.ndarray) -> float:
    """Metres along a polyline of world points (N, 2)."""
    if len(points) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def cells_to_points(cells: list[Cell], grid: Grid) -> np.ndarray:
    """World centres (N, 2) of grid cells."""
    if not cells:
        return np.zeros((0, 2))
    rows, cols = np.asarray(cells).T
    x, y = grid.cell_to_world(rows, cols)
    return np.column_stack([x, y])


def clamp_cell(traversable: np.ndarray, grid: Grid, xy: Point | np.ndarray) -> Cell:
    """The cell holding a world point, clamped onto the grid."""
    rows, cols = traversable.shape
    row, col = grid.world_to_cell(float(xy[0]), float(xy[1]))
    return int(np.clip(row, 0, rows - 1)), int(np.clip(col, 0, cols - 1))


def nearest_traversable(traversable: np.ndarray, cell: Cell) -> Cell | None:
    """The traversable cell nearest to ``cell`` (itself if traversable); None if none is."""
    if traversable[cell]:
        return cell
    if not traversable.any():
        return None
    _, nearest = ndimage.distance_transform_edt(~traversable, return_indices=True)
    return int(nearest[0][cell]), int(nearest[1][cell])


class CostField:
    """Shortest-path distances from one start to every cell, and paths to any goal.

    Built once per start (one ``MCP_Geometric`` sweep), it answers many goals: the
    navigation skills rank instances by geodesic distance and then plan to one of them.
    An untraversable start (the robot grazing the inflated band) is moved to the nearest
    traversable cell first.
    """

    def __init__(
        self, traversable: np.ndarray, grid: Grid, start: Point | np.ndarray, stop_at: Point | np.ndarray | None = None
    ) -> None:
        """``stop_at``: end the sweep once that point's cell is reached (if traversable).

        For a single goal this is several times faster when the goal is near, and still
        exact: an unreachable goal's sweep covers the whole reachable set, which is all the
        goal snapping looks at. Distances past the stopping cell read inf.
        """
        self.traversable = np.asarray(traversable, dtype=bool)
        self.grid = grid
        self.start_cell = nearest_traversable(self.traversable, clamp_cell(self.traversable, grid, start))
        self._mcp = MCP_Geometric(np.where(self.traversable, FREE_COST, BLOCKED_COST), fully_connected=True)
        if self.start_cell is None:
            self.cells_field = np.full(self.traversable.shape, np.inf)
            return
        ends = None
        if stop_at is not None:
            goal = clamp_cell(self.traversable, grid, stop_at)
            ends = [goal] if self.traversable[goal] else None
        self.cells_field, _ = self._mcp.find_costs([self.start_cell], ends)

    @property
    def distances(self) -> np.ndarray:
        """Metres from the start to every cell; inf where unreachable (or untraversable)."""
        return self.cells_field * self.grid.resolution

    def reachable(self) -> np.ndarray:
        """Cells connected to the start through traversable cells."""
        return np.isfinite(self.cells_field)

    def distance_to(self, goal: Point | np.ndarray) -> float:
        """Metres to the goal's cell; inf if that cell is unreachable (no snapping)."""
        return float(self.distances[clamp_cell(self.traversable, self.grid, goal)])

    def goal_cell(self, goal: Point | np.ndarray, goal_tolerance: float = 0.0, snap_radius: float = GOAL_SNAP_RADIUS) -> Cell | None:
        """The cell to plan to: the goal's own cell if reachable, else the reachable cell nearest to the goal.

        A traversable goal may move by at most ``goal_tolerance``; an untraversable one (inside
        the inflated band of a door or cabinet) by ``goal_tolerance + snap_radius``. None if no
        reachable cell lies that close.
        """
        cell = clamp_cell(self.traversable, self.grid, goal)
        if np.isfinite(self.cells_field[cell]):
            return cell
        radius = goal_tolerance + (0.0 if self.traversable[cell] else snap_radius)
        return self._nearest_reachable(goal, radius)

    def _nearest_reachable(self, goal: Point | np.ndarray, radius: float) -> Cell | None:
        """The reachable cell whose centre is nearest to ``goal``, within ``radius``; None if none."""
        res = self.grid.resolution
        rows, cols = self.traversable.shape
        (r_lo, c_lo), (r_hi, c_hi) = (
            clamp_cell(self.traversable, self.grid, (goal[0] - radius, goal[1] - radius)),
            clamp_cell(self.traversable, self.grid, (goal[0] + radius, goal[1] + radius)),
        )
        window = self.reachable()[r_lo : r_hi + 1, c_lo : c_hi + 1]
        rr, cc = np.nonzero(window)
        if rr.size == 0:
            return None
        rr, cc = rr + r_lo, cc + c_lo
        x, y = self.grid.cell_to_world(rr, cc)
        offsets = np.hypot(x - goal[0], y - goal[1])
        best = int(np.argmin(offsets))
        if offsets[best] > radius + res / 2:  # a cell counts if its centre is within radius (half a cell slack)
            return None
        return int(rr[best]), int(cc[best])

    def path_to(self, goal: Point | np.ndarray, goal_tolerance: float = 0.0, snap_radius: float = GOAL_SNAP_RADIUS) -> PlanResult:
        """A shortest path from the start to the goal (snapped as :meth:`goal_cell` says)."""
        end = self.goal_cell(goal, goal_tolerance, snap_radius)
        if end is None or self.start_cell is None:
            return PlanResult.unreachable()
        cells = [(int(r), int(c)) for r, c in self._mcp.traceback(end)]
        points = cells_to_points(cells, self.grid)
        error = float(np.hypot(points[-1, 0] - goal[0], points[-1, 1] - goal[1]))
        return PlanResult(cells=cells, points=points, length=path_length(points), reached_goal=True, goal_error=error)


def plan_path(
    traversable: np.ndarray,
    grid: Grid,
    start: Point | np.ndarray,
    goal: Point | np.ndarray,
    goal_tolerance: float = 0.0,
    snap_radius: float = GOAL_SNAP_RADIUS,
) -> PlanResult:
    """A shortest 8-connected path between two world points on a traversable mask.

    An untraversable start is moved to the nearest traversable cell; an untraversable goal
    to the nearest cell reachable from the start within ``goal_tolerance + snap_radius``; a
    traversable but unreachable goal (behind a closed door) only within ``goal_tolerance``.
    When nothing qualifies the result has ``reached_goal=False`` and an empty path.
    """
    return CostField(traversable, grid, start, stop_at=goal).path_to(goal, goal_tolerance, snap_radius)


def distance_field(traversable: np.ndarray, grid: Grid, start: Point | np.ndarray) -> np.ndarray:
    """Metres from ``start`` (snapped to a traversable cell) to every cell; inf where unreachable."""
    return CostField(traversable, grid, start).distances


def disk_footprint(radius: int) -> np.ndarray:
    """A round ``(2r+1, 2r+1)`` footprint: the cells within ``radius + 0.5`` of its centre."""
    footprint = np.zeros((2 * radius + 1, 2 * radius + 1), dtype=bool)
    footprint[disk((radius, radius), radius + 0.5, shape=footprint.shape)] = True
    return footprint


def disk_minimum(field: np.ndarray, radius: int) -> np.ndarray:
    """Each cell's minimum over the round :func:`disk_footprint` around it (inf beyond the edge).

    Exactly ``ndimage.minimum_filter(field, footprint=disk_footprint(radius), mode="constant",
    cval=inf)``, about five times faster: a disk is a stack of centred row spans, so the filter
    is one running 1-D minimum per span width and a row-shifted minimum per span, each linear
    in the grid. The frontier choice runs it once per high-level decision.
    """
    field = np.asarray(field, dtype=float)
    footprint = disk_footprint(radius)
    rows = field.shape[0]
    result = np.full(field.shape, np.inf)
    by_width: dict[int, np.ndarray] = {}
    for offset in range(-radius, radius + 1):
        half = int(np.count_nonzero(footprint[offset + radius])) // 2
        if half not in by_width:
            by_width[half] = ndimage.minimum_filter1d(field, size=2 * half + 1, axis=1, mode="constant", cval=np.inf)
        spans = by_width[half]
        # result[r] takes spans[r + offset] for the rows where that row exists
        lo, hi = max(0, -offset), min(rows, rows - offset)
        if lo < hi:
            np.minimum(result[lo:hi], spans[lo + offset : hi + offset], out=result[lo:hi])
    return result


def waypoints(points: np.ndarray, spacing: float = WAYPOINT_SPACING) -> np.ndarray:
    """Resample a path into waypoints every ``spacing`` metres of arc length.

    The start point is left out (the robot is there) and the last point is always the
    path's end, even when the final piece is shorter than ``spacing``; a path of fewer than
    two points, or of zero length, gives no waypoints (shape (0, 2)). The paper charges
    -0.05 per navigation waypoint (design.md section 3), so the spacing sets that cost.
    """
    if spacing <= 0:
        raise ValueError(f"spacing must be positive; got {spacing}")
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(points) < 2:
        return np.zeros((0, 2))
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    keep = np.concatenate([[True], steps > ARC_EPSILON])  # np.interp needs strictly growing arc lengths
    points, steps = points[keep], steps[keep[1:]]
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    total = arc[-1]
    if total <= ARC_EPSILON:
        return np.zeros((0, 2))
    stations = np.arange(spacing, total - ARC_EPSILON, spacing)
    sampled = np.column_stack([np.interp(stations, arc, points[:, 0]), np.interp(stations, arc, points[:, 1])])
    return np.vstack([sampled.reshape(-1, 2), points[-1:]])
