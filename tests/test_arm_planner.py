"""The arm planner (OMPL RRTConnect): a seeded process replays its plans exactly."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

PLAN_TWICE = """
import json, sys
import numpy as np
from himos_skills.manipulation.arm_planner import CollisionChecker, plan_arm_motion, seed_planner
from himos_skills.manipulation.kinematics import ArmKinematics
from himos_skills.sim.apartment import load_apartment
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import World

seed = int(sys.argv[1])
if seed >= 0:
    assert seed_planner(seed)
with World(load_apartment(sys.argv[2])) as world:
    world.robot.set_pose(BasePose(1.5, 2.0, 0.0))
    kinematics = ArmKinematics(world.robot)
    checker = CollisionChecker(world, kinematics)
    goal = kinematics.solve_with_restarts(kinematics.rest, np.array([2.1, 2.0, 0.9]), None, world.robot.pose, np.random.default_rng(0), 32, accept=checker.valid)
    plans = [plan_arm_motion(checker, kinematics.rest, goal.q) for _ in range(2)]
    print(json.dumps([[p.checks, p.path.round(9).tolist()] for p in plans]))
"""


def _plans(seed: int, apartment: Path) -> list:
    """Two plans in a fresh process (OMPL's seed is per process): their check counts and paths."""
    done = subprocess.run([sys.executable, "-c", PLAN_TWICE, str(seed), str(apartment)], capture_output=True, text=True, timeout=120, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_a_seeded_process_replays_its_plans_exactly(two_rooms_path: Path) -> None:
    """Same seed, same searches (RRTConnect's samples and the check-budgeted shortcutting)."""
    first, again = _plans(3, two_rooms_path), _plans(3, two_rooms_path)
    assert first == again


def test_seeding_after_the_first_plan_is_refused(two_rooms) -> None:
    """OMPL fixes its seed at its first random number: a later seed cannot take effect, and says so."""
    from himos_skills.manipulation import arm_planner

    arm_planner.mark_planner_started()  # as any plan in this test process does
    assert arm_planner.seed_planner(12345) is False


def test_a_segment_that_collides_is_replanned_alone_and_the_free_ones_are_kept(two_rooms) -> None:
    """A coarse path that clips an obstacle at the fine resolution keeps its free segments; each
    colliding one is re-planned between its own (valid) ends at the fine resolution and spliced in."""
    import numpy as np

    from himos_skills.manipulation.arm_planner import CHECK_RESOLUTION, CollisionChecker, _repair_clipped, segment_valid
    from himos_skills.manipulation.kinematics import ArmKinematics
    from himos_skills.sim.robot import BasePose
    from himos_skills.sim.world import World

    with World(two_rooms) as world:
        world.robot.set_pose(BasePose(3.3, 2.0, 0.0))  # in front of the wall between the rooms, beside the doorway
        kinematics = ArmKinematics(world.robot)
        checker = CollisionChecker(world, kinematics)
        step = CHECK_RESOLUTION * float(np.sqrt(np.sum((kinematics.upper - kinematics.lower) ** 2)))
        rng = np.random.default_rng(0)

        def sample() -> np.ndarray:
            while True:
                q = kinematics.lower + (kinematics.upper - kinematics.lower) * rng.random(len(kinematics.lower))
                if checker.valid(q):
                    return q

        rest = kinematics.rest
        near = rest + 0.05 * (sample() - rest)  # a short free move out of the tuck
        assert segment_valid(checker, rest, near, step)
        while True:  # a free configuration whose straight way from there collides
            far = sample()
            if not segment_valid(checker, near, far, step):
                break
        path = np.array([rest, near, far])
        repaired = _repair_clipped(lambda a, b: segment_valid(checker, a, b, step), checker, path, 60.0, 3000)
        assert repaired is not None
        assert np.array_equal(repaired[0], rest) and np.array_equal(repaired[1], near) and np.array_equal(repaired[-1], far)
        assert len(repaired) > 3  # a detour replaced the colliding segment
        assert all(segment_valid(checker, a, b, step) for a, b in zip(repaired[:-1], repaired[1:]))


def test_two_boxes_of_the_robot_that_interpenetrate_collide(two_rooms) -> None:
    """TIAGo's hand padding box pushed into its torso column is a self-collision (PyBullet's
    query at distance 0 returns nothing for two boxes of one body; the checker asks further out)."""
    import numpy as np
    import pybullet as p

    from himos_skills.manipulation.arm_planner import CollisionChecker
    from himos_skills.manipulation.kinematics import ArmKinematics
    from himos_skills.sim.robot import BasePose
    from himos_skills.sim.world import World

    with World(two_rooms) as world:
        world.robot.set_pose(BasePose(2.0, 2.0, 0.0))  # in the open: only the robot itself to touch
        kinematics = ArmKinematics(world.robot)
        checker = CollisionChecker(world, kinematics)
        body, cid = world.robot.body, world.client._client
        hand, column = world.robot.links["hand_safety_box"], world.robot.links["torso_fixed_column_link"]
        assert (hand, column) in checker.self_pairs
        rng = np.random.default_rng(0)
        for _ in range(2000):
            q = kinematics.rest + 0.15 * (kinematics.lower + (kinematics.upper - kinematics.lower) * rng.random(len(kinematics.rest)) - kinematics.rest)
            kinematics.write_pybullet(q)
            depth = min((pt[8] for pt in p.getClosestPoints(body, body, 0.01, linkIndexA=hand, linkIndexB=column, physicsClientId=cid)), default=1.0)
            if depth < -0.005:
                break
        else:
            raise AssertionError("no state with the hand's box 5 mm into the torso column")
        named = " ".join(checker.collisions(q, first_only=False))
        assert f"links {hand} and {column}" in named or f"links {column} and {hand}" in named


def test_a_start_that_touches_the_robot_itself_is_left_first_touching_nothing_new(two_rooms) -> None:
    """TIAGo Pro's arm, out after a push, had its elbow against its other arm (unseen_05): OMPL
    refuses such a start, and the arm stayed out for the rest of the episode. The plan first
    moves out of the touch (touching nothing the start did not), then on to the goal."""
    import numpy as np

    from himos_skills.manipulation.arm_planner import CHECK_RESOLUTION, CollisionChecker, plan_arm_motion
    from himos_skills.manipulation.kinematics import ArmKinematics
    from himos_skills.sim.robot import BasePose
    from himos_skills.sim.world import World

    with World(two_rooms) as world:
        world.robot.set_pose(BasePose(2.0, 2.0, 0.0))  # in the open: only the robot itself to touch
        kinematics = ArmKinematics(world.robot)
        checker = CollisionChecker(world, kinematics)
        rng = np.random.default_rng(1)
        for _ in range(2000):  # a way out of the tuck that ends in the robot itself
            far = kinematics.rest + 0.3 * (kinematics.lower + (kinematics.upper - kinematics.lower) * rng.random(len(kinematics.rest)) - kinematics.rest)
            if checker.collisions(far) and all("the robot itself" in name for name in checker.collisions(far, first_only=False)):
                break
        else:
            raise AssertionError("no configuration near the tuck where the arm touches the robot itself")
        free, inside = 0.0, 1.0  # where along it the touch begins; the start lies just past it, as an arm pressed into it
        for _ in range(20):
            middle = (free + inside) / 2
            free, inside = (free, middle) if checker.collisions(kinematics.rest + (far - kinematics.rest) * middle) else (middle, inside)
        start = kinematics.rest + (far - kinematics.rest) * min(1.0, inside + 0.01)
        touched = checker.collisions(start, first_only=False)
        assert touched
        plan = plan_arm_motion(checker, start, kinematics.rest)
        assert plan.found, plan.status
        assert np.array_equal(plan.path[0], start) and np.allclose(plan.path[-1], kinematics.rest)
        assert "the start touched the robot itself" in plan.status
        fine = CHECK_RESOLUTION * float(np.sqrt(np.sum((kinematics.upper - kinematics.lower) ** 2)))
        for a, b in zip(plan.path[:-1], plan.path[1:]):  # nothing new touched on the way, and the plan ends free
            n = int(np.ceil(np.linalg.norm(b - a) / fine))
            for k in range(1, n + 1):
                assert set(checker.collisions(a + (b - a) * k / n, first_only=False)) <= set(touched)
