"""Acceptance test of the global exploration skill: frontier exploration alone maps an apartment.

With every interior door open, running only :class:`FrontierExploration` until it has no
frontier left (its precondition fails) or a step budget runs out must map at least 90% of
the floor the robot can reach. With the doors closed it must stay in the start room(s) and
still terminate. TIAGo in training (teleport) mode keeps each episode to a few seconds.

"Mapped" is measured on the ground truth: the traversable cells (0.05 m, TIAGo-sized
clearance) of the apartment's occupancy with this episode's containers and free targets
(the navigation grid's obstacles), connected to the start, each counting as mapped when a
map cell within two cells (6.6 cm) of its centre holds any label. The episode's objects
matter: a free target in a corridor can cut the floor in two (the sampler does not prevent
it), and the floor beyond is not reachable.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pytest
from scipy import ndimage

from himos_skills.sim.apartment import apartment_path, load_apartment
from himos_skills.sim.episode import sample_episode
from himos_skills.sim.occupancy import Grid, rasterize, traversable
from himos_skills.sim.world import World
from himos_skills.skills.builtin import FrontierExploration
from himos_skills.skills.builtin.frontier_exploration import FRONTIER_TRIES
from himos_skills.skills.context import FRONTIER_VISITED_RADIUS, SkillContext
from himos_skills.task.config import TaskConfig

STEP_BUDGET = 800
RUN_BUDGET = 400  # invocations; a run that fails before its first step would otherwise spin forever
COVERAGE = 0.9
CLEARANCE = 0.35  # m: TIAGo's base radius plus a margin, as in the issue
NEIGHBOURHOOD = 5  # map cells: a 2-cell neighbourhood either side
# (apartment, episode seed): seeded episodes whose start view holds a frontier at all
EPISODES = [("seen_02", 0), ("unseen_07", 0), ("seen_03", 1), ("unseen_03", 0), ("seen_06", 0), ("seen_01", 1)]
@dataclass
class Exploration:
    ctx: SkillContext
    runs: int
    terminated: bool  # the precondition failed: no frontier left (or only unreachable ones)
    poses: list[tuple[float, float]]


def explore(ctx: SkillContext) -> Exploration:
    """Run only frontier exploration until it is no longer valid or the budget is spent."""
    skill = FrontierExploration(mode="teleport")
    poses: list[tuple[float, float]] = [(ctx.pose.x, ctx.pose.y)]
    ctx.on_step.append(lambda c: poses.append((c.pose.x, c.pose.y)))
    runs = 0
    while ctx.steps < STEP_BUDGET and runs < RUN_BUDGET:
        if not skill.is_valid(ctx):
            return Exploration(ctx, runs, True, poses)
        skill.run(ctx)
        runs += 1
    return Exploration(ctx, runs, not skill.is_valid(ctx), poses)


def reachable_floor(grid: Grid, start: tuple[float, float]) -> np.ndarray:
    """Traversable cells connected to the start (locked doors and, if closed, doors cut it off)."""
    free = traversable(grid, CLEARANCE)
    components, _ = ndimage.label(free)
    # starts are drawn with 0.33 m clearance, so the start cell itself may miss the 0.35 m
    # mask by a cell: take the traversable cell nearest to it
    _, (rows, cols) = ndimage.distance_transform_edt(~free, return_indices=True)
    r, c = grid.world_to_cell(*start)
    r, c = rows[r, c], cols[r, c]
    assert free[r, c] and np.hypot(*grid.cell_to_world(r, c)) - np.hypot(*start) < 0.2
    return components == components[r, c]


def coverage(ctx: SkillContext, floor: np.ndarray, grid: Grid) -> float:
    """Share of the reachable floor cells with a mapped map cell within two cells of their centre."""
    rows, cols = np.nonzero(floor)
    x, y = grid.cell_to_world(rows, cols)
    smap = ctx.semantic_map
    mapped = ndimage.maximum_filter(smap.explored, size=NEIGHBOURHOOD)
    r, c = smap.world_to_cell(x, y)
    return float(mapped[r, c].mean())


@pytest.fixture(scope="module", params=EPISODES, ids=[f"{a}-seed{s}" for a, s in EPISODES])
def episode(request: pytest.FixtureRequest) -> Iterator[tuple[World, int]]:
    name, seed = request.param
    world = World(load_apartment(apartment_path(name)), robot="tiago")
    yield world, seed
    world.close()


def start(world: World, seed: int) -> SkillContext:
    layout = sample_episode(world.apartment, world.catalog, seed, world.robot.spec.base_radius)
    # a long episode: the step budget, not the task's 500 training steps, ends the test
    return SkillContext.start(world, layout, "train", seed, task_config=TaskConfig(train_max_steps=10 * STEP_BUDGET))


def test_frontier_exploration_maps_the_apartment_with_doors_open(episode: tuple[World, int]) -> None:
    world, seed = episode
    ctx = start(world, seed)
    for door in world.doors:
        world.set_open(door)  # locked doors refuse, and stay closed in the ground truth too
    assert ctx.traversability is not None
    ctx.traversability.invalidate()
    result = explore(ctx)
    _, grid = ctx.traversability.get()  # the apartment with open doors, containers and free targets
    floor = reachable_floor(grid, (ctx.layout.start[0], ctx.layout.start[1]))
    share = coverage(ctx, floor, grid)
    assert share >= COVERAGE, f"{world.apartment.name}: mapped {share:.1%} of the reachable floor in {ctx.steps} steps, {result.runs} runs"


def test_frontier_exploration_with_doors_closed_stays_in_the_start_rooms(episode: tuple[World, int]) -> None:
    """Closed doors block the plans and the view: the robot never leaves the start rooms, and the
    exploration ends (the frontiers left are behind the doors, unreachable) well inside the budget."""
    world, seed = episode
    ctx = start(world, seed)
    assert all(not d.is_open for d in world.doors)
    result = explore(ctx)
    assert result.terminated and ctx.steps < STEP_BUDGET, f"still exploring after {ctx.steps} steps, {result.runs} runs"
    closed = rasterize(world.apartment, 0.05, "closed")
    rooms = reachable_floor(closed, (ctx.layout.start[0], ctx.layout.start[1]))
    # every pose the robot took lies in the start's component (one cell of slack for snapping)
    inside = ndimage.binary_dilation(rooms, iterations=1)
    xs, ys = np.array(result.poses).T
    r, c = closed.world_to_cell(xs, ys)
    assert inside[r, c].all(), f"left the start rooms at {np.array(result.poses)[~inside[r, c]][:3]}"
    # and what it mapped of the floor beyond the closed doors is nothing: the view is blocked too.
    # "Beyond" is past every closed door, not past what the base can reach: the v2 homes have
    # floor the robot sees but cannot drive to (behind a table, an alcove behind a chair)
    everywhere = reachable_floor(rasterize(world.apartment, 0.05, "open"), (ctx.layout.start[0], ctx.layout.start[1]))
    air, _ = ndimage.label(~closed.occupied & closed.rooms)
    r0, c0 = closed.world_to_cell(ctx.layout.start[0], ctx.layout.start[1])
    behind_doors = air != air[r0, c0]
    beyond = everywhere & behind_doors & ~ndimage.binary_dilation(rooms, iterations=int(round(1.0 / 0.05)))
    if beyond.any():
        assert coverage(ctx, beyond, closed) < 0.02


def test_a_frontier_whose_move_failed_on_the_way_is_kept_until_a_second_move_near_it_fails() -> None:
    """A move that got stuck or met a blocked waypoint has not looked at its frontier.

    Given up at the first such failure, TIAGo Pro's stuck drives took whole rooms with them
    (the episode then ran local exploration until its step limit). The second failed move
    within ``FRONTIER_VISITED_RADIUS`` of the first gives the frontier up, so a frontier
    that cannot be reached does not draw the robot forever.
    """
    with World(load_apartment(apartment_path("seen_02")), robot="tiago") as world:
        ctx = start(world, 0)
        FrontierExploration._count_failed_move(ctx, (1.0, 1.0))
        assert ctx.visited_frontiers == []  # still a frontier
        FrontierExploration._count_failed_move(ctx, (3.0, 1.0))  # another frontier's first failure
        assert ctx.visited_frontiers == []
        near = (1.0 + 0.8 * FRONTIER_VISITED_RADIUS, 1.0)
        FrontierExploration._count_failed_move(ctx, near)
        assert ctx.visited_frontiers == [near]
        assert FRONTIER_TRIES == 2
