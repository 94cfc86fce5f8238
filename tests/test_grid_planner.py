"""Grid planner: shortest paths bend around obstacles, waypoints every 0.5 m, unreachable
goals are reported, untraversable starts and goals are snapped, inflation keeps clearance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from himos_skills.planning.grid_planner import (
    CostField,
    PlanResult,
    disk_footprint,
    disk_minimum,
    distance_field,
    inflate,
    plan_path,
    waypoints,
)
from himos_skills.sim.occupancy import Grid

RESOLUTION = 0.05  # m, as the tests of the occupancy grid
SIZE = 100  # cells: a 5 m square
CLEARANCE = 0.2  # m
# an 8-connected grid path is at most 1 / cos(22.5 deg) longer than the straight segment it follows
EIGHT_CONNECTED_OVERHEAD = 1 / math.cos(math.pi / 8)


def empty_grid(size: int = SIZE) -> Grid:
    return Grid(np.zeros((size, size), dtype=bool), (0.0, 0.0), RESOLUTION)


def grid_with_wall(x: float = 2.5, y_from: float = 0.0, y_to: float = 3.5) -> Grid:
    """A 5 m square with a wall (one cell thick) at ``x`` from ``y_from`` to ``y_to``."""
    grid = empty_grid()
    r0, c = grid.world_to_cell(x, y_from)
    r1, _ = grid.world_to_cell(x, y_to)
    grid.occupied[r0:r1, c] = True
    return grid


def assert_cells_traversable(result: PlanResult, traversable: np.ndarray) -> None:
    rows, cols = np.asarray(result.cells).T
    assert traversable[rows, cols].all()


def test_path_around_an_obstacle_is_longer_than_the_straight_line_and_avoids_it() -> None:
    grid = grid_with_wall()
    free = inflate(grid.occupied, grid, CLEARANCE)
    start, goal = (1.0, 1.0), (4.0, 1.0)
    result = plan_path(free, grid, start, goal)
    assert result.reached_goal
    # it must climb past the wall's end (y = 3.5 plus the clearance) and come back down
    detour = 2 * math.hypot(2.5 - start[0], 3.5 + CLEARANCE - start[1])
    assert result.length > detour > math.dist(start, goal)
    cell_slack = 2 * RESOLUTION  # the band's edge and the path run through cell centres
    assert result.length < 2 * math.hypot(2.5 - start[0], 3.5 + CLEARANCE + cell_slack - start[1]) * EIGHT_CONNECTED_OVERHEAD
    assert_cells_traversable(result, free)
    assert not grid.occupied[tuple(np.asarray(result.cells).T)].any()
    # ends in the start's and goal's cells
    assert result.cells[0] == grid.world_to_cell(*start)
    assert result.cells[-1] == grid.world_to_cell(*goal)
    assert result.goal_error <= RESOLUTION
    # consecutive cells are 8-neighbours
    steps = np.abs(np.diff(np.asarray(result.cells), axis=0))
    assert steps.max() == 1


def test_straight_path_in_free_space_has_the_straight_length() -> None:
    grid = empty_grid()
    free = inflate(grid.occupied, grid, CLEARANCE)
    result = plan_path(free, grid, (1.0, 2.0), (4.0, 2.0))
    assert result.length == pytest.approx(3.0, abs=1e-9)
    np.testing.assert_allclose(result.points[:, 1], 2.025)  # cell centres of row 40


def test_waypoints_are_half_a_metre_apart_and_end_at_the_goal() -> None:
    grid = grid_with_wall()
    free = inflate(grid.occupied, grid, CLEARANCE)
    result = plan_path(free, grid, (1.0, 1.0), (4.0, 1.0))
    points = waypoints(result.points)
    np.testing.assert_array_equal(points[-1], result.points[-1])
    assert not np.allclose(points[0], result.points[0])  # the start is left out
    assert len(points) == math.ceil(result.length / 0.5)
    gaps = np.linalg.norm(np.diff(np.vstack([result.points[:1], points]), axis=0), axis=1)
    assert (gaps[:-1] <= 0.5 + 1e-9).all() and (gaps[:-1] > 0.45).all()  # chords of 0.5 m arcs
    assert gaps[-1] <= 0.5 + 1e-9


def test_waypoints_on_a_straight_line_are_exactly_spaced() -> None:
    line = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.2, 0.0]])  # a repeated point too
    np.testing.assert_allclose(waypoints(line, 0.5), [[0.5, 0], [1.0, 0], [1.5, 0], [2.0, 0], [2.2, 0]])
    np.testing.assert_allclose(waypoints(np.array([[0.0, 0.0], [1.0, 0.0]]), 0.5), [[0.5, 0], [1.0, 0]])
    assert waypoints(np.array([[1.0, 1.0]])).shape == (0, 2)
    with pytest.raises(ValueError):
        waypoints(line, 0.0)


def test_unreachable_goal_is_reported_with_an_empty_path() -> None:
    grid = grid_with_wall(y_to=5.0)  # the wall splits the square
    free = inflate(grid.occupied, grid, CLEARANCE)
    result = plan_path(free, grid, (1.0, 1.0), (4.0, 1.0))
    assert not result.reached_goal
    assert result.cells == [] and result.points.shape == (0, 2) and result.length == 0.0
    # a tolerance smaller than the wall's band does not help either
    assert not plan_path(free, grid, (1.0, 1.0), (4.0, 1.0), goal_tolerance=0.5).reached_goal
    assert math.isinf(distance_field(free, grid, (1.0, 1.0))[grid.world_to_cell(4.0, 1.0)])


def test_untraversable_start_snaps_to_the_nearest_traversable_cell() -> None:
    grid = grid_with_wall()
    free = inflate(grid.occupied, grid, CLEARANCE)
    start = (2.45, 1.0)  # inside the inflated band, west of the wall
    assert not free[grid.world_to_cell(*start)]
    result = plan_path(free, grid, start, (1.0, 1.0))
    assert result.reached_goal
    first = result.cells[0]
    assert free[first]
    x, _ = grid.cell_to_world(*first)
    assert x < 2.5 and math.dist(grid.cell_to_world(*first), start) <= CLEARANCE + RESOLUTION


def test_untraversable_goal_snaps_to_a_reachable_cell_on_the_start_side() -> None:
    grid = grid_with_wall(y_to=5.0)
    free = inflate(grid.occupied, grid, CLEARANCE)
    goal = (2.55, 2.0)  # inside the band just east of the wall; the start is west of it
    result = plan_path(free, grid, (1.0, 2.0), goal)
    assert result.reached_goal
    end_x, end_y = result.points[-1]
    assert end_x < 2.5  # the nearest traversable cell (east) is not reachable; the west one is
    assert result.goal_error == pytest.approx(math.dist((end_x, end_y), goal))
    assert result.goal_error <= CLEARANCE * 2 + 2 * RESOLUTION
    # without enough snapping radius the goal is unreachable
    assert not plan_path(free, grid, (1.0, 2.0), goal, snap_radius=0.1).reached_goal


def test_goal_tolerance_allows_stopping_short_of_a_blocked_goal() -> None:
    grid = grid_with_wall(y_to=5.0)
    free = inflate(grid.occupied, grid, CLEARANCE)
    goal = (2.9, 2.0)  # traversable, but on the far side
    assert free[grid.world_to_cell(*goal)]
    assert not plan_path(free, grid, (1.0, 2.0), goal).reached_goal
    near = plan_path(free, grid, (1.0, 2.0), goal, goal_tolerance=0.7)
    assert near.reached_goal and near.goal_error <= 0.7


def test_inflation_keeps_the_robot_radius_away_from_walls() -> None:
    grid = grid_with_wall()
    for radius in (0.1, 0.2, 0.35):
        free = inflate(grid.occupied, grid, radius)
        rows, cols = np.nonzero(free)
        distance_cells = ndimage.distance_transform_edt(~grid.occupied)[rows, cols]
        # centre-to-edge distance of every kept cell exceeds the radius ...
        assert ((distance_cells - 0.5) * RESOLUTION > radius).all()
        # ... and cells just beyond it are kept (the band is no wider than needed)
        x, _ = grid.cell_to_world(0, grid.world_to_cell(2.5, 0.0)[1])
        beyond = grid.world_to_cell(x + RESOLUTION / 2 + radius + 1.5 * RESOLUTION, 1.0)
        assert free[beyond]
    assert inflate(np.zeros((4, 4), dtype=bool), empty_grid(4), 1.0).all()


def test_one_cost_field_answers_many_goals() -> None:
    grid = grid_with_wall()
    free = inflate(grid.occupied, grid, CLEARANCE)
    field = CostField(free, grid, (1.0, 1.0))
    goals = [(4.0, 1.0), (1.0, 4.0), (4.0, 4.5)]
    for goal in goals:
        direct = plan_path(free, grid, (1.0, 1.0), goal)
        assert field.distance_to(goal) == pytest.approx(direct.length, rel=1e-9)
        assert field.path_to(goal).cells == direct.cells
    assert field.distances[grid.world_to_cell(1.0, 1.0)] == 0.0


@pytest.mark.parametrize("radius", [0, 1, 3, 10, 12])
def test_disk_minimum_is_scipys_minimum_filter_over_the_disk(radius: int) -> None:
    """The frontier's reachability takes each cell's nearest reachable cell within a disk."""
    rng = np.random.default_rng(radius)
    field = rng.uniform(0.0, 20.0, size=(57, 43))
    field[rng.random(field.shape) < 0.4] = np.inf  # unreachable cells, as behind a closed door
    expected = ndimage.minimum_filter(field, footprint=disk_footprint(radius), mode="constant", cval=np.inf)
    np.testing.assert_array_equal(disk_minimum(field, radius), expected)


def test_a_whole_sweep_gives_the_paths_a_sweep_stopped_at_the_goal_gives() -> None:
    """Navigation plans on the sweep the frontier's reachability made from the same start
    (TraversabilityCache.cost_field): every path must be the one a sweep stopped at its goal finds."""
    rng = np.random.default_rng(5)
    grid = empty_grid(60)
    grid.occupied[rng.random(grid.occupied.shape) < 0.25] = True
    traversable = ~grid.occupied
    start = (1.52, 1.47)
    whole = CostField(traversable, grid, start)
    for _ in range(60):
        goal = (float(rng.uniform(0, 3)), float(rng.uniform(0, 3)))
        stopped = CostField(traversable, grid, start, stop_at=goal).path_to(goal, 0.1)
        assert whole.path_to(goal, 0.1).cells == stopped.cells
