"""The found rule: seen AND within 1.3 m, in any order; success when all are found."""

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
