"""The arm planner's coal mirror: it decides arm states as PyBullet's checker does, and its plans are free on PyBullet."""

from __future__ import annotations

import numpy as np
import pytest

from himos_skills.manipulation.arm_planner import CHECK_RESOLUTION, SEARCH_RESOLUTION, CollisionChecker, plan_arm_motion, segment_valid
from himos_skills.manipulation.coal_checker import CoalMirror
from himos_skills.manipulation.kinematics import ArmKinematics
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import World

SAMPLES = 400


def _near_the_wall(two_rooms, robot: str) -> tuple[World, ArmKinematics, CollisionChecker]:
    world = World(two_rooms, robot=robot)
    world.robot.set_pose(BasePose(3.3, 2.0, 0.0))  # facing the wall between the rooms, beside the doorway
    kinematics = ArmKinematics(world.robot)
    return world, kinematics, CollisionChecker(world, kinematics)


@pytest.mark.parametrize("robot", ["tiago", "tiago_pro"])
def test_the_mirror_decides_arm_states_as_pybullet_does(two_rooms, robot: str) -> None:
    """Random arm states beside a wall and a door frame, self-collisions included: the mirror
    agrees with PyBullet's checker on nearly all (they differ only within a millimetre or two
    of contact, where the two engines' convex hulls do)."""
    world, kinematics, checker = _near_the_wall(two_rooms, robot)
    with world:
        mirror = CoalMirror(checker)
        rng = np.random.default_rng(0)
        agree = collided = 0
        for _ in range(SAMPLES):
            q = kinematics.lower + (kinematics.upper - kinematics.lower) * rng.random(len(kinematics.lower))
            free = checker.valid(q)
            collided += not free
            agree += mirror.valid(q) == free
        assert 0.2 * SAMPLES < collided < 0.95 * SAMPLES  # the samples test both answers
        assert agree >= 0.99 * SAMPLES
        assert mirror.checks == SAMPLES


def test_the_mirror_leaves_out_the_padding_as_the_checker_does(two_rooms) -> None:
    """TIAGo's hand padding box: a state where only it touches is refused with the padding
    and passed without it, by the checker and the mirror alike."""
    world, kinematics, checker = _near_the_wall(two_rooms, "tiago")
    with world:
        rng = np.random.default_rng(1)
        for _ in range(5000):
            q = kinematics.lower + (kinematics.upper - kinematics.lower) * rng.random(len(kinematics.lower))
            checker.ignore_padding = False
            with_padding = checker.valid(q)
            checker.ignore_padding = True
            if not with_padding and checker.valid(q):
                break
        else:
            pytest.fail("no state found where only the padding touches")
        checker.ignore_padding = False
        assert not CoalMirror(checker).valid(q)
        checker.ignore_padding = True
        assert CoalMirror(checker).valid(q)


@pytest.mark.parametrize("robot", ["tiago", "tiago_pro"])
def test_a_plan_searched_on_the_mirror_is_free_on_the_mirror_finely_and_on_pybullet_coarsely(two_rooms, robot: str) -> None:
    """From the tuck to a hand in front of the wall beside the doorway: the search runs on the mirror, and the
    returned path is free on the mirror at the fine resolution and on PyBullet at the coarse one."""
    world, kinematics, checker = _near_the_wall(two_rooms, robot)
    with world:
        goal = kinematics.solve_with_restarts(kinematics.rest, np.array([3.75, 1.3, 1.0]), None, world.robot.pose, np.random.default_rng(0), 32, accept=checker.valid)
        assert goal.success
        plan = plan_arm_motion(checker, kinematics.rest, goal.q)
        assert plan.found, plan.status
        assert plan.mirrored_checks > plan.checks > 0  # most checks on the mirror, some on PyBullet
        extent = float(np.sqrt(np.sum((kinematics.upper - kinematics.lower) ** 2)))
        mirror = CoalMirror(checker)
        segments = list(zip(plan.path[:-1], plan.path[1:]))
        assert all(segment_valid(mirror, a, b, CHECK_RESOLUTION * extent) for a, b in segments)
        assert all(segment_valid(checker, a, b, SEARCH_RESOLUTION * extent) for a, b in segments)


def test_without_the_mirror_every_check_is_pybullets(two_rooms) -> None:
    """``mirrored`` off (``OpenInstance mirrored_search: false``): the planner as it was, no mirror built."""
    world, kinematics, checker = _near_the_wall(two_rooms, "tiago")
    with world:
        checker.mirrored = False
        goal = kinematics.solve_with_restarts(kinematics.rest, np.array([3.75, 1.3, 1.0]), None, world.robot.pose, np.random.default_rng(0), 32, accept=checker.valid)
        plan = plan_arm_motion(checker, kinematics.rest, goal.q)
        assert plan.found and plan.mirrored_checks == 0 and plan.checks > 0
        assert checker.mirror() is None
