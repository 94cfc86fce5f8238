"""Frontier exploration on the occupancy derived from the semantic map (the global-exploration skill).

Paper, supplementary: the semantic map is converted to an occupancy map, which is dilated
with a 5x5 kernel for a single iteration; frontiers are the free cells bordering unknown
space, clustered, and one cluster's point is the goal. The chosen point is drawn on the
map; a point outside the coarse egocentric map is projected onto a circle around the robot
and drawn in another colour (design.md section 3).

Which cluster (:data:`Strategy`, one per source, :func:`choose_frontier` says more):

- ``largest`` (the default): the authors' released code, the cluster with the most cells,
  going to its medoid;
- ``nearest``: what the paper's text suggests, and our default until issue #18;
- ``geometric_utility``: cluster size over geodesic distance (after Chen et al. 2023), the
  ablation of supplementary Sec. G.

Maps are indexed ``[row, col]``, rows growing with world y and columns with world x, as in
:mod:`himos_skills.sim.occupancy`; a frame with ``origin`` (world xy of cell (0, 0)'s
lower-left corner) and ``resolution`` places them in the world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Literal, Protocol, get_args

import numpy as np
from scipy import ndimage
from scipy.spatial.distance import cdist

from himos_skills.mapping.morphology import dilate_square

# Paper Sec. IV-A: the global map's cells (3.3 cm) and the coarse egocentric map, 224 x 224
# cells of 6.6 cm (14.8 m square), whose half-extent bounds where a goal can be drawn.
MAP_RESOLUTION = 0.033  # m
COARSE_MAP_CELLS = 224
COARSE_MAP_RESOLUTION = 0.066  # m
COARSE_HALF_EXTENT = COARSE_MAP_CELLS * COARSE_MAP_RESOLUTION / 2  # 7.392 m
# Ours: projected points sit this far inside the circle, so the drawn marker stays in the crop.
PROJECTION_MARGIN = 2 * COARSE_MAP_RESOLUTION  # m

# Paper, supplementary: a 5x5 kernel, one iteration.
OCCUPANCY_DILATION = 5
# Ours: smaller clusters are noise of the depth projection (8 cells = 0.26 m of boundary at 3.3 cm).
MIN_CLUSTER_CELLS = 8
# Ours: a frontier this close to the robot is where it already stands; exploring it gains nothing.
MIN_FRONTIER_DISTANCE = 0.5  # m

# Ours: cells per block when summing a medoid's distances, so a long frontier's pairwise
# distances never sit in memory at once (512 x 5000 float64 = 20 MB per block).
MEDOID_BLOCK = 512

Strategy = Literal["largest", "nearest", "geometric_utility"]
STRATEGIES: tuple[str, ...] = get_args(Strategy)
DEFAULT_STRATEGY: Strategy = "largest"  # the authors' released code (issue #18)
Cell = tuple[int, int]

# 8-connectivity for adjacency to unknown space and for clustering.
EIGHT_CONNECTED = np.ones((3, 3), dtype=bool)


class MapFrame(Protocol):
    """Where a top-down map lies in the world (a :class:`~himos_skills.sim.occupancy.Grid` is one)."""

    origin: tuple[float, float]
    resolution: float


@dataclass(frozen=True, eq=False)
class FrontierCluster:
    """One connected group of frontier cells.

    ``point_cell`` is the cluster's own cell nearest to its centroid: the centroid of a
    curved frontier can lie in free or unknown space off the frontier. ``medoid_cell`` is
    the cell whose summed distance to all the others is least (computed when asked: it costs
    N^2 distances); the authors' code goes there. Both lie on the frontier; they differ on
    a bent or uneven one, where the medoid sits where most of the cells are.
    """

    cells: np.ndarray  # (N, 2) int rows, cols
    size: int
    centroid_cell: tuple[float, float]  # mean row, col
    point_cell: Cell

    @cached_property
    def medoid_cell(self) -> Cell:
        """The cell with the least summed Euclidean distance to the cluster's cells; ties go
        to the first in row-major order, as in the authors' ``get_cluster_medoid``."""
        cells = self.cells.astype(np.float64)
        totals = np.empty(len(cells))
        for start in range(0, len(cells), MEDOID_BLOCK):
            block = cells[start : start + MEDOID_BLOCK]
            totals[start : start + len(block)] = cdist(block, cells).sum(axis=1)  # 10 ms for 1600 cells
        row, col = self.cells[int(np.argmin(totals))]
        return int(row), int(col)


def exclusive_masks(free: np.ndarray, occupied: np.ndarray, unknown: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The three masks made disjoint: occupied wins over free, and free over unknown.

    An observed obstacle outranks an observation of floor at the same cell (the top-most
    point decides), and any observation outranks none.
    """
    free, occupied, unknown = (np.asarray(m, dtype=bool) for m in (free, occupied, unknown))
    if not (free.shape == occupied.shape == unknown.shape):
        raise ValueError(f"free, occupied and unknown must have one shape; got {free.shape}, {occupied.shape}, {unknown.shape}")
    free = free & ~occupied
    return free, occupied, unknown & ~occupied & ~free


def frontier_mask(free: np.ndarray, occupied: np.ndarray, unknown: np.ndarray, dilation: int = OCCUPANCY_DILATION) -> np.ndarray:
    """Free cells, outside the dilated occupancy, 8-adjacent to an unknown cell.

    Dilating the occupancy once with a ``dilation`` x ``dilation`` square (paper,
    supplementary) closes the gaps a sparse depth projection leaves in walls and drops the
    frontier cells hugging obstacles, which the robot could not stand on anyway.
    """
    free, occupied, unknown = exclusive_masks(free, occupied, unknown)
    blocked = dilate_square(occupied, dilation)
    next_to_unknown = dilate_square(unknown, EIGHT_CONNECTED.shape[0])
    return free & ~blocked & next_to_unknown


def frontier_clusters(
    free: np.ndarray,
    occupied: np.ndarray,
    unknown: np.ndarray,
    dilation: int = OCCUPANCY_DILATION,
    min_cluster_cells: int = MIN_CLUSTER_CELLS,
) -> list[FrontierCluster]:
    """Frontier cells grouped with 8-connectivity, clusters under ``min_cluster_cells`` dropped.

    Clusters come largest first (ties by their first cell), so the order is deterministic.
    A cluster's cells are in row-major order. They are grouped by one stable sort of the
    labelled cells, not a map-wide comparison per label: a mid-episode map has hundreds of
    specks of a cell or two.
    """
    labels, count = ndimage.label(frontier_mask(free, occupied, unknown, dilation), structure=EIGHT_CONNECTED)
    flat = labels.ravel()
    indices = np.flatnonzero(flat)  # row-major
    order = np.argsort(flat[indices], kind="stable")
    indices, sorted_labels = indices[order], flat[indices[order]]
    bounds = np.searchsorted(sorted_labels, np.arange(1, count + 2))
    clusters = []
    for start, stop in zip(bounds[:-1], bounds[1:]):
        if stop - start >= min_cluster_cells:
            clusters.append(_cluster(np.column_stack(np.unravel_index(indices[start:stop], labels.shape))))
    return sorted(clusters, key=lambda c: (-c.size, tuple(c.cells[0])))


def _cluster(cells: np.ndarray) -> FrontierCluster:
    centroid = cells.mean(axis=0)
    nearest = cells[int(np.argmin(((cells - centroid) ** 2).sum(axis=1)))]
    return FrontierCluster(
        cells=cells,
        size=len(cells),
        centroid_cell=(float(centroid[0]), float(centroid[1])),
        point_cell=(int(nearest[0]), int(nearest[1])),
    )


def cluster_distance(cluster: FrontierCluster, robot_cell: Cell, distance_field: np.ndarray | None, resolution: float) -> float:
    """Metres from the robot to a cluster's point: geodesic if a field is given, else straight.

    A geodesic field over known free space (e.g. from the planner's ``distance_field``) may
    leave the point itself unreachable, say inside a band kept clear of obstacles; then the
    cluster's nearest reachable cell stands in, and inf means none of it is reachable.
    """
    if distance_field is None:
        return math.dist(cluster.point_cell, robot_cell) * resolution
    distance = float(distance_field[cluster.point_cell])
    if math.isfinite(distance):
        return distance
    return float(distance_field[cluster.cells[:, 0], cluster.cells[:, 1]].min())


def choose_frontier(
    clusters: list[FrontierCluster],
    robot_cell: Cell,
    strategy: Strategy = DEFAULT_STRATEGY,
    distance_field: np.ndarray | None = None,
    resolution: float = MAP_RESOLUTION,
    min_distance: float = MIN_FRONTIER_DISTANCE,
    turn_cost: tuple[float, float] | None = None,
) -> FrontierCluster | None:
    """The cluster to explore, or None if none is reachable and far enough.

    - ``"largest"`` (the default; the authors' released code, ``explore`` in
      ``src/utils/utils.py`` with ``frontier_selection: fabian`` in both of their configs)
      takes the cluster with the most cells, whatever its distance; its goal is the
      cluster's medoid (:func:`goal_cell`). Ties go to the cluster whose first cell comes
      first in row-major order, as the authors' label order does.
    - ``"nearest"`` (what the paper's text suggests, and our default until issue #18) takes
      the cluster whose point is nearest to the robot.
    - ``"geometric_utility"`` (the supplementary's ablation) takes the largest size over
      distance.

    Distances are geodesic over ``distance_field`` (metres to every cell) when given, else
    Euclidean in cells times ``resolution``; for every strategy a cluster must be reachable
    (a finite distance) and at least ``min_distance`` away (closer, the robot is already
    there). Where ``largest`` departs from the authors: their frontier keeps the cells
    connected to the robot's open space and takes the largest of those, ours the largest
    cluster with a reachable cell on the navigation grid; our clusters also drop fragments
    under ``MIN_CLUSTER_CELLS`` and the robot's own spot (``min_distance``), which theirs
    keep.

    ``turn_cost`` = (robot yaw, metres per radian), for ``nearest`` only: a cluster's distance
    gains that much per radian the robot must turn to face its point, so of two frontiers
    about as far the one ahead wins (the local explorer's expert, whose choice is made anew
    every step, would otherwise turn back and forth between them).
    """
    if strategy not in STRATEGIES:
        raise ValueError(f"strategy must be one of {', '.join(map(repr, STRATEGIES))}; got {strategy!r}")
    scored = []
    for cluster in clusters:
        distance = cluster_distance(cluster, robot_cell, distance_field, resolution)
        if math.isfinite(distance) and distance >= min_distance:
            if strategy == "largest":
                score = float(cluster.size)
            elif strategy == "nearest":
                score = -distance
                if turn_cost is not None:
                    yaw, per_radian = turn_cost
                    d_row, d_col = cluster.point_cell[0] - robot_cell[0], cluster.point_cell[1] - robot_cell[1]
                    turn = abs(math.remainder(math.atan2(d_row, d_col) - yaw, math.tau))
                    score -= per_radian * turn
            else:
                score = cluster.size / distance
            scored.append((score, cluster))
    if not scored:
        return None
    return max(scored, key=lambda item: item[0])[1]  # the first of equal scores: clusters come largest first


def goal_cell(cluster: FrontierCluster, strategy: Strategy = DEFAULT_STRATEGY) -> Cell:
    """Where the robot goes in a chosen cluster: its medoid for ``largest`` (the authors'
    ``get_cluster_medoid``), else its cell nearest to the centroid (``point_cell``, ours, what
    ``nearest`` and ``geometric_utility`` always went to; the authors' geometric utility also
    used the medoid)."""
    return cluster.medoid_cell if strategy == "largest" else cluster.point_cell


def cell_to_world(frame: MapFrame, cell: Cell) -> tuple[float, float]:
    """World (x, y) of a cell's centre in a map frame."""
    row, col = cell
    return frame.origin[0] + (col + 0.5) * frame.resolution, frame.origin[1] + (row + 0.5) * frame.resolution


def world_to_cell(frame: MapFrame, xy: tuple[float, float] | np.ndarray) -> Cell:
    """The (row, col) of the cell holding a world point (possibly outside the map)."""
    col = math.floor((float(xy[0]) - frame.origin[0]) / frame.resolution)
    row = math.floor((float(xy[1]) - frame.origin[1]) / frame.resolution)
    return row, col


def project_to_circle(
    robot_xy: tuple[float, float] | np.ndarray,
    point_xy: tuple[float, float] | np.ndarray,
    max_radius: float = COARSE_HALF_EXTENT,
    margin: float = PROJECTION_MARGIN,
) -> tuple[tuple[float, float], bool]:
    """A goal point as it can be drawn on the coarse egocentric map, and whether it was projected.

    A point farther than ``max_radius`` from the robot is moved, along its direction, onto
    the circle of radius ``max_radius - margin`` (drawn in another colour, design.md section
    3); a nearer point is returned as it is.
    """
    rx, ry = float(robot_xy[0]), float(robot_xy[1])
    dx, dy = float(point_xy[0]) - rx, float(point_xy[1]) - ry
    distance = math.hypot(dx, dy)
    if distance <= max_radius:
        return (float(point_xy[0]), float(point_xy[1])), False
    scale = max(max_radius - margin, 0.0) / distance
    return (rx + dx * scale, ry + dy * scale), True
