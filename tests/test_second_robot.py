"""TIAGo Pro, the omnidirectional second robot, runs in every shipped home (issue #17).

It could run in none of the unseen homes: every episode draw was refused because, planned
with its length (0.36 m) as its radius, no doorway beside its own open leaf was wide enough.
It now plans with its width and its own approach offsets (``sim/robots/tiago_pro.yaml``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy import ndimage

from himos_skills.paths import APARTMENTS_DIR, TREES_DIR
from himos_skills.sim.apartment import SPLITS, apartment_path, list_apartments, load_apartment
from himos_skills.sim.episode import sample_episode
from himos_skills.sim.objects import object_catalog
from himos_skills.sim.robot import BasePose
from himos_skills.sim.robots import robot_spec
from himos_skills.sim.world import World
from himos_skills.sim.world_cache import WorldCache
from himos_skills.skills.context import SkillContext
from himos_skills.skills.traversability import TraversabilityCache
from himos_skills.task.config import TaskConfig
from himos_skills.tree.loader import load_tree

ROBOT = "tiago_pro"
SHORT_EPISODE = 60  # low-level steps: a handful of decisions


@pytest.mark.parametrize("scene", list_apartments())
def test_an_episode_can_be_drawn_for_tiago_pro_in_every_shipped_home(scene: str) -> None:
    spec = robot_spec(ROBOT)
    catalog = object_catalog().with_approach(spec.approach.containers)  # what its World holds
    layout = sample_episode(load_apartment(apartment_path(scene)), catalog, 0, spec.base_radius, mode="eval", num_objects=3)
    assert len(layout.containers) == 3 and len(layout.targets) == 3
    assert math.isfinite(layout.shortest_path)


def test_tiago_pro_passes_an_open_doorway_on_its_navigation_map(two_rooms) -> None:
    """The root cause, on the plan the skills navigate: with the door open, both rooms are one piece."""
    with World(two_rooms, robot=ROBOT) as world:
        door = world.doors[0]
        world.set_open(door)
        traversable, grid = TraversabilityCache(world).get()
        labels, _ = ndimage.label(traversable, structure=np.ones((3, 3)))
        left = labels[grid.world_to_cell(*_beside(door, -1.0))]
        right = labels[grid.world_to_cell(*_beside(door, 1.0))]
        assert left != 0 and left == right


def _beside(door, side: float) -> tuple[float, float]:  # noqa: ANN001
    """A point 1 m from the doorway's centre on one side."""
    c, n = np.array(door.spec.center), np.array(door.spec.normal)
    x, y = c + side * 1.0 * n
    return float(x), float(y)


def _first_of_each_split() -> list[str]:
    return [list_apartments(split=split)[0] for split in SPLITS if list_apartments(split=split)]


@pytest.fixture(scope="module")
def worlds():
    cache = WorldCache()
    yield cache
    cache.close()


@pytest.mark.parametrize("scene", _first_of_each_split())
def test_tiago_pro_runs_a_short_greedy_episode_in_a_home_of_every_split(worlds: WorldCache, scene: str) -> None:
    """Magic opening, teleporting navigation: the tree decides, skills run, the episode reaches its end."""
    tree = load_tree(TREES_DIR / "greedy.yaml")
    world = worlds.get(scene, ROBOT)
    layout = sample_episode(world.apartment, world.catalog, 1, world.robot.spec.base_radius, mode="eval", num_objects=3)
    ctx = SkillContext.start(world, layout, mode=tree.mode, seed=1, task_config=TaskConfig(max_steps=SHORT_EPISODE))
    assert not world.robot_in_collision()  # a long base may start turned, never touching anything
    start = ctx.pose.xy.copy()
    tree.run_episode(ctx)
    assert ctx.done and (ctx.task.steps == SHORT_EPISODE or ctx.task.success)
    decisions = tree.runtime.statistics.decisions
    assert len(decisions) >= 2
    assert any(d.outcome.status.value == "success" for d in decisions)
    assert np.linalg.norm(ctx.pose.xy - start) > 0.5 or ctx.task.summary()["path_length"] > 1.0
    assert not world.robot_in_collision()


def _back_to_furniture_spots(world: World) -> list[tuple[float, float, float]]:
    """Poses beside furniture where the base, facing away from it, touches it with its back but
    fits turned across: what the sampler may draw for a base longer than it is wide."""
    spots = []
    for piece in world.apartment.furniture:
        corners, centre = piece.corners(), np.asarray(piece.center)
        for a, b in zip(corners, np.roll(corners, -1, axis=0)):
            mid = (a + b) / 2
            outward = (mid - centre) / np.linalg.norm(mid - centre)
            x, y = mid + outward * (world.robot.spec.base_radius + 0.05)
            yaw = math.atan2(outward[1], outward[0])
            world.robot.set_pose(BasePose(float(x), float(y), yaw))
            if not world.robot_in_collision():
                continue
            world.robot.set_pose(BasePose(float(x), float(y), yaw + math.pi / 2))
            if not world.robot_in_collision():
                spots.append((float(x), float(y), yaw))
    return spots


def test_a_long_base_that_starts_touching_furniture_is_turned_clear(worlds: WorldCache) -> None:
    world = worlds.get(list_apartments(split="seen")[0], ROBOT)
    layout = sample_episode(world.apartment, world.catalog, 2, world.robot.spec.base_radius, mode="eval", num_objects=1)
    spots = _back_to_furniture_spots(world)
    assert spots, "no furniture to stand the robot's back against"
    for start in spots[:3]:
        world.apply_layout(replace(layout, start=start))
        assert not world.robot_in_collision()
        assert (world.robot.pose.x, world.robot.pose.y) == pytest.approx(start[:2])
        assert world.robot.pose.yaw != pytest.approx(start[2])


def test_tiago_pro_has_its_own_numbers_not_tiagos() -> None:
    pro, tiago = robot_spec(ROBOT), robot_spec("tiago")
    assert pro.approach != tiago.approach
    assert pro.footprint.front + pro.footprint.back > tiago.footprint.front + tiago.footprint.back
    # it stands further from what it opens, by at least how much longer its front is
    extra = pro.footprint.front - tiago.footprint.front
    for kind, approach in pro.approach.containers.items():
        assert approach.distance >= tiago.approach.containers[kind].distance + extra
    assert pro.approach.doors.swing_side >= tiago.approach.doors.swing_side + extra


@pytest.mark.parametrize("tree_file", sorted(p.name for p in TREES_DIR.glob("*.yaml")))
def test_every_shipped_tree_starts_and_runs_with_tiago_pro(worlds: WorldCache, tree_file: str) -> None:
    """The physical trees too (their first opening takes most of these steps: OMPL and IK)."""
    tree = load_tree(TREES_DIR / tree_file)
    world = worlds.get(list_apartments(split="unseen")[0], ROBOT)
    layout = sample_episode(world.apartment, world.catalog, 3, world.robot.spec.base_radius, mode="eval", num_objects=2)
    ctx = SkillContext.start(world, layout, mode=tree.mode, seed=3, task_config=TaskConfig(max_steps=15, train_max_steps=15))
    tree.run_episode(ctx)
    assert ctx.done
    assert tree.runtime.statistics.decisions


def test_the_no_episode_error_names_the_file_and_the_check_that_refused() -> None:
    """The old TIAGo Pro radius (0.36 m, its length) in an unseen home: the door leaves refused it, not container_areas."""
    from himos_skills.sim.episode import EpisodeSamplingError

    path = APARTMENTS_DIR / "v1" / "unseen_03.yaml"  # the v1 home the case was found in (issue #17)
    with pytest.raises(EpisodeSamplingError) as err:
        sample_episode(load_apartment(path), object_catalog(), 0, 0.36, mode="eval", num_objects=3, source=path)
    message = str(err.value)
    assert str(path) in message
    assert "Mostly 'floor cut off by open door leaves'" in message
    assert "clearance 0.405 m" in message
