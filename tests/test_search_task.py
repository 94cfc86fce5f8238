"""The found rule: seen AND within 1.3 m, in any order; success when all are found; seen
from the semantic map as the authors count it (more than 20 cells), or from 4 cells in a container."""

import numpy as np
import pytest

from himos_skills.sim.episode import EpisodeLayout, TargetPlacement
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import World
from himos_skills.task.search_task import SearchTask


@pytest.fixture()
def task(two_rooms):
    world = World(two_rooms)
    world.apply_layout(EpisodeLayout("two_rooms", 0, [], [TargetPlacement("plant", 2.0, 1.0), TargetPlacement("vase", 6.0, 1.0)], (1.0, 1.0, 0.0)))
    yield SearchTask.start(world, shortest_path=6.0)
    world.close()


def test_close_but_unseen_is_not_found(task) -> None:
    task.world.robot.set_pose(BasePose(2.0, 2.0, np.pi / 2))  # 1 m from the plant, looking away
    assert task.check_found() == []


def test_seen_from_afar_then_approached_is_found(task) -> None:
    world = task.world
    world.robot.set_pose(BasePose(0.6, 1.0, 0.0))
    _, semantic = world.render()
    task.observe(semantic)
    assert task.targets[0].seen and task.check_found() == []  # 1.4 m away: too far
    world.robot.set_pose(BasePose(0.8, 1.0, np.pi))  # 1.2 m, looking away: seen earlier counts
    found = task.check_found()
    assert [t.category for t in found] == ["plant"]
    assert not task.success


def test_goal_vector_and_success(task) -> None:
    categories = task.world.catalog.categories
    goal = task.goal_vector(categories)
    assert goal.sum() == 2 and goal[categories.index("plant")] == 1
    for t in task.targets:
        t.seen = True
    task.world.robot.set_pose(BasePose(2.0, 2.0, 0.0))
    task.check_found()
    task.world.robot.set_pose(BasePose(6.0, 2.0, 0.0))
    task.check_found()
    assert task.success and task.goal_vector(categories).sum() == 0


def test_step_limits() -> None:
    from himos_skills.task.config import TaskConfig

    cfg = TaskConfig()
    assert (cfg.max_steps, cfg.train_max_steps, cfg.found_distance) == (1000, 500, 1.3)


# ----------------------------------------------------------------- seen from the semantic map
def _context_with_cells(world, targets, containers, map_config, cells: int):
    """A context whose map holds ``cells`` cells of the first target, painted where the camera
    does not look (the robot faces the left room's west wall), then one step observed."""
    import math

    from himos_skills.sim.episode import EpisodeLayout
    from himos_skills.skills.context import SkillContext

    layout = EpisodeLayout("two_rooms", 0, list(containers), list(targets), (1.5, 2.0, np.pi), shortest_path=math.inf)
    ctx = SkillContext.start(world, layout, mode="eval", map_config=map_config)
    label = ctx.task.targets[0].label
    row, col = ctx.semantic_map.world_to_cell(7.0, 3.0)  # in the right room, behind the closed door
    rows, cols = np.unravel_index(np.arange(cells), (5, 10))
    ctx.semantic_map.label[int(row) + rows, int(col) + cols] = label
    ctx.wait()
    return ctx


@pytest.mark.parametrize("cells, seen", [(20, False), (21, True)])
def test_a_free_target_is_seen_from_more_than_20_mapped_cells_as_the_authors_count(two_rooms_world, cells: int, seen: bool) -> None:
    from himos_skills.mapping.config import MapConfig

    ctx = _context_with_cells(two_rooms_world, [TargetPlacement("vase", 7.3, 3.3)], [], MapConfig(), cells)
    assert ctx.task.targets[0].seen is seen


def test_the_previous_four_cell_rule_is_an_option(two_rooms_world) -> None:
    from himos_skills.mapping.config import PREVIOUS_TARGET_SEEN_MIN_CELLS, MapConfig

    old = MapConfig(target_seen_min_cells=PREVIOUS_TARGET_SEEN_MIN_CELLS)
    assert _context_with_cells(two_rooms_world, [TargetPlacement("vase", 7.3, 3.3)], [], old, 4).task.targets[0].seen
    assert not _context_with_cells(two_rooms_world, [TargetPlacement("vase", 7.3, 3.3)], [], old, 3).task.targets[0].seen


def test_a_target_in_a_container_is_seen_from_four_cells(two_rooms_world) -> None:
    """The hidden categories are too small for the authors' count (a mug fills at most about
    13 cells): in a container the four-cell rule stays (the authors find them by opening)."""
    from himos_skills.mapping.config import MapConfig
    from himos_skills.sim.episode import ContainerPlacement

    drawer = ContainerPlacement("drawer", 2.0, 0.31, np.pi / 2)
    mug = TargetPlacement("mug", 2.0, 0.31, container=0)
    assert _context_with_cells(two_rooms_world, [mug], [drawer], MapConfig(), 4).task.targets[0].seen
    assert not _context_with_cells(two_rooms_world, [mug], [drawer], MapConfig(), 3).task.targets[0].seen
