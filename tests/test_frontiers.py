"""Frontiers: one cluster along a room's open side, dilation drops cells next to walls,
largest (the default, the authors'), nearest and geometric utility disagree where they
should, largest goes to the medoid, projection onto the circle."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.distance import cdist

from himos_skills.mapping.frontiers import (
    COARSE_HALF_EXTENT,
    MEDOID_BLOCK,
    PROJECTION_MARGIN,
    cell_to_world,
    choose_frontier,
    frontier_clusters,
    frontier_mask,
    goal_cell,
    project_to_circle,
    world_to_cell,
)
from himos_skills.sim.occupancy import Grid

ROWS, COLS = 30, 40
OPEN_COL = 20  # columns from here on are unknown
RESOLUTION = 0.1  # m per cell in these hand-made maps


def room_map() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A walled room of free cells (columns 1..19) whose east side opens onto unknown space."""
    occupied = np.zeros((ROWS, COLS), dtype=bool)
    occupied[0, :OPEN_COL] = occupied[-1, :OPEN_COL] = True  # south and north walls
    occupied[:, 0] = True  # west wall
    unknown = np.zeros_like(occupied)
    unknown[:, OPEN_COL:] = True
    free = ~occupied & ~unknown
    return free, occupied, unknown


def test_a_room_open_to_unknown_space_has_one_frontier_along_the_boundary() -> None:
    clusters = frontier_clusters(*room_map())
    assert len(clusters) == 1
    (cluster,) = clusters
    assert set(cluster.cells[:, 1]) == {OPEN_COL - 1}  # the last free column
    assert cluster.size == len(cluster.cells)
    assert cluster.centroid_cell == pytest.approx(((ROWS - 1) / 2, OPEN_COL - 1))
    assert tuple(cluster.point_cell) in {tuple(c) for c in cluster.cells}


def test_dilation_removes_frontier_cells_next_to_walls() -> None:
    free, occupied, unknown = room_map()
    rows = set(frontier_mask(free, occupied, unknown).nonzero()[0])
    undilated = set(frontier_mask(free, occupied, unknown, dilation=1).nonzero()[0])
    # the 5x5 kernel reaches two cells: rows 1-2 and 27-28 (beside the walls) are gone
    assert undilated == set(range(1, ROWS - 1))
    assert rows == set(range(3, ROWS - 3))


def test_dilation_closes_a_gap_in_a_wall() -> None:
    """Unknown space seen through a one-cell gap in a wall makes no frontier (5x5 closes it)."""
    occupied = np.zeros((ROWS, COLS), dtype=bool)
    occupied[:, OPEN_COL] = True
    occupied[ROWS // 2, OPEN_COL] = False  # the gap
    unknown = np.zeros_like(occupied)
    unknown[:, OPEN_COL + 1 :] = True
    unknown[ROWS // 2, OPEN_COL] = True
    free = ~occupied & ~unknown
    assert frontier_clusters(free, occupied, unknown) == []
    assert len(frontier_clusters(free, occupied, unknown, dilation=1, min_cluster_cells=1)) == 1


def test_tiny_clusters_are_dropped_and_precedence_is_occupied_free_unknown() -> None:
    occupied = np.zeros((ROWS, COLS), dtype=bool)
    unknown = np.zeros_like(occupied)
    unknown[10, 10] = True  # a single unknown cell in the open: a ring of 8 frontier cells
    free = np.ones_like(occupied)  # overlaps unknown: free wins
    assert frontier_clusters(free, occupied, unknown) == []
    free[10, 10] = False
    (ring,) = frontier_clusters(free, occupied, unknown)
    assert ring.size == 8
    assert len(frontier_clusters(free, occupied, unknown, min_cluster_cells=9)) == 0


def two_frontier_map() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Free space with a small unknown pocket near (row 15, col 8) and a long unknown edge far east."""
    occupied = np.zeros((ROWS, COLS), dtype=bool)
    unknown = np.zeros_like(occupied)
    unknown[14:17, 8:11] = True  # small: a ring of 16 frontier cells
    unknown[:, 36:] = True  # large: column 35, 30 cells
    free = ~occupied & ~unknown
    return free, occupied, unknown


def test_nearest_and_geometric_utility_pick_different_clusters() -> None:
    """A small pocket 2 m away against a long edge 5 m away: nearest takes the pocket
    (2 m < 5 m), utility the edge (100 cells / 5 m = 20 against 8 cells / 2 m = 4)."""
    rows, cols, edge_col = 100, 60, 56
    occupied = np.zeros((rows, cols), dtype=bool)
    unknown = np.zeros_like(occupied)
    unknown[50, 25] = True  # a pocket: a ring of 8 frontier cells around it
    unknown[:, edge_col:] = True  # the edge: the 100 cells of column 55
    free = ~occupied & ~unknown
    clusters = frontier_clusters(free, occupied, unknown)
    assert sorted(c.size for c in clusters) == [8, rows]
    robot = (50, 5)
    nearest = choose_frontier(clusters, robot, "nearest", resolution=RESOLUTION)
    utility = choose_frontier(clusters, robot, "geometric_utility", resolution=RESOLUTION)
    assert nearest is not None and nearest.size == 8
    assert utility is not None and utility.size == rows


def test_a_turn_cost_makes_nearest_prefer_the_frontier_ahead() -> None:
    """Two pockets, one 2.0 m ahead and one 1.8 m behind: plain nearest takes the one behind;
    with 0.5 m per radian of turn (pi rad behind: +1.57 m) the one ahead wins. Heading 0 is
    along +x, the map's columns."""
    occupied = np.zeros((100, 100), dtype=bool)
    unknown = np.zeros_like(occupied)
    robot = (50, 50)
    ahead, behind = round(2.0 / RESOLUTION), round(1.8 / RESOLUTION)
    unknown[50, 50 + ahead] = True
    unknown[50, 50 - behind] = True
    free = ~occupied & ~unknown
    clusters = frontier_clusters(free, occupied, unknown)
    plain = choose_frontier(clusters, robot, "nearest", resolution=RESOLUTION)
    turning = choose_frontier(clusters, robot, "nearest", resolution=RESOLUTION, turn_cost=(0.0, 0.5))
    assert plain is not None and plain.point_cell[1] < 50
    assert turning is not None and turning.point_cell[1] > 50
    facing_back = choose_frontier(clusters, robot, "nearest", resolution=RESOLUTION, turn_cost=(math.pi, 0.5))
    assert facing_back is plain


def test_largest_is_the_default_and_nearest_still_restores_the_old_choice() -> None:
    """The authors' code takes the cluster with the most cells, however far: the long edge
    5 m away, not the 8-cell pocket 2 m away that ``nearest`` (our default until #18) takes."""
    rows, cols, edge_col = 100, 60, 56
    occupied = np.zeros((rows, cols), dtype=bool)
    unknown = np.zeros_like(occupied)
    unknown[50, 25] = True
    unknown[:, edge_col:] = True
    free = ~occupied & ~unknown
    clusters = frontier_clusters(free, occupied, unknown)
    robot = (50, 5)
    default = choose_frontier(clusters, robot, resolution=RESOLUTION)
    assert default is not None and default.size == rows
    assert choose_frontier(clusters, robot, "largest", resolution=RESOLUTION) is default
    nearest = choose_frontier(clusters, robot, "nearest", resolution=RESOLUTION)
    assert nearest is not None and nearest.size == 8
    # an unreachable largest cluster is passed over for the next largest
    field = np.full((rows, cols), 1.0)
    field[default.cells[:, 0], default.cells[:, 1]] = np.inf
    assert choose_frontier(clusters, robot, distance_field=field) is nearest


def brute_force_medoid(cells: np.ndarray) -> tuple[int, int]:
    """All pairwise distances at once (the authors' way), the first least sum winning."""
    totals = cdist(cells, cells).sum(axis=1)
    row, col = cells[int(np.argmin(totals))]
    return int(row), int(col)


def test_largest_goes_to_the_medoid_the_others_to_the_cell_nearest_the_centroid() -> None:
    """An L-shaped frontier (51 cells along a row, 20 down a column): the medoid, where the
    authors' code goes, lies elsewhere than the cell nearest to the centroid."""
    occupied = np.zeros((60, 60), dtype=bool)
    unknown = np.zeros_like(occupied)
    unknown[40:, 10:] = True
    free = ~occupied & ~unknown
    (cluster,) = frontier_clusters(free, occupied, unknown)
    assert cluster.size == 71
    assert cluster.medoid_cell == brute_force_medoid(cluster.cells)
    assert cluster.medoid_cell != cluster.point_cell
    assert goal_cell(cluster) == goal_cell(cluster, "largest") == cluster.medoid_cell
    assert goal_cell(cluster, "nearest") == goal_cell(cluster, "geometric_utility") == cluster.point_cell


def test_the_medoid_of_a_cluster_larger_than_one_block_is_exact() -> None:
    occupied = np.zeros((3 * MEDOID_BLOCK, 8), dtype=bool)
    unknown = np.zeros_like(occupied)
    unknown[:, 4:] = True
    unknown[: MEDOID_BLOCK // 2, 3] = True  # a step in the edge, so the medoid is off the middle row
    free = ~occupied & ~unknown
    (cluster,) = frontier_clusters(free, occupied, unknown)
    assert cluster.size > MEDOID_BLOCK
    assert cluster.medoid_cell == brute_force_medoid(cluster.cells)


def test_geodesic_distances_and_nearby_clusters() -> None:
    clusters = frontier_clusters(*two_frontier_map())
    small = next(c for c in clusters if c.size == 16)
    large = next(c for c in clusters if c.size == 30)
    robot = (15, 3)
    # a distance field that makes the small pocket look far (say, behind furniture)
    field = np.full((ROWS, COLS), 1.0)
    field[small.cells[:, 0], small.cells[:, 1]] = 50.0
    assert choose_frontier(clusters, robot, "nearest", distance_field=field) is large
    # unreachable everywhere except one cell of the small cluster: that cell stands in
    field = np.full((ROWS, COLS), np.inf)
    field[tuple(small.cells[0])] = 2.0
    assert choose_frontier(clusters, robot, "nearest", distance_field=field) is small
    assert choose_frontier(clusters, robot, "nearest", distance_field=np.full((ROWS, COLS), np.inf)) is None
    # the robot standing at the small cluster ignores it
    at_small = tuple(small.point_cell)
    assert choose_frontier(clusters, at_small, "nearest", resolution=RESOLUTION) is large
    assert choose_frontier([], robot, "nearest") is None
    with pytest.raises(ValueError):
        choose_frontier(clusters, robot, "random")  # type: ignore[arg-type]


def test_points_outside_the_coarse_map_are_projected_onto_the_circle() -> None:
    assert COARSE_HALF_EXTENT == pytest.approx(7.392)
    robot = (1.0, 2.0)
    inside, projected = project_to_circle(robot, (4.0, 6.0))
    assert inside == (4.0, 6.0) and not projected
    far = (1.0 + 30.0, 2.0 + 40.0)  # 50 m away along (0.6, 0.8)
    point, projected = project_to_circle(robot, far)
    assert projected
    radius = COARSE_HALF_EXTENT - PROJECTION_MARGIN
    assert math.dist(point, robot) == pytest.approx(radius)
    assert point == pytest.approx((1.0 + 0.6 * radius, 2.0 + 0.8 * radius))
    _, projected = project_to_circle(robot, (1.0 + 3.0, 2.0 + 4.0), max_radius=4.0)
    assert projected


def test_cell_world_round_trip_matches_the_occupancy_grid() -> None:
    grid = Grid(np.zeros((ROWS, COLS), dtype=bool), (-1.0, 2.0), RESOLUTION)
    for cell in [(0, 0), (5, 17), (ROWS - 1, COLS - 1)]:
        xy = cell_to_world(grid, cell)
        assert xy == pytest.approx(grid.cell_to_world(*cell))
        assert world_to_cell(grid, xy) == cell == grid.world_to_cell(*xy)
