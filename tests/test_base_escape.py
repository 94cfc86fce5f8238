"""The SE(2) way out for a wedged omnidirectional base (planning.base_escape): found where a turn needs translation with it, refused where there is none."""

from __future__ import annotations

import math

import numpy as np

from himos_skills.manipulation.arm_planner import seed_planner
from himos_skills.planning.base_escape import ESCAPE_STEP, densify, plan_escape
from himos_skills.sim.robot import BasePose

HALF_LENGTH, HALF_WIDTH = 0.3, 0.15  # a long base, as TIAGo Pro's


def _in_corridors(x: float, y: float) -> bool:
    """An L of two 0.5 and 0.6 m wide corridors: along x, and up from its far end."""
    return (-0.5 <= x <= 1.5 and -0.25 <= y <= 0.25) or (0.9 <= x <= 1.5 and -0.25 <= y <= 2.0)


def _free(pose: BasePose) -> bool:
    """Whether the base's outline (corners and edge midpoints) lies in the corridors."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    points = [(dx * HALF_LENGTH, dy * HALF_WIDTH) for dx in (-1, 0, 1) for dy in (-1, 0, 1)]
    return all(_in_corridors(pose.x + c * px - s * py, pose.y + s * px + c * py) for px, py in points)


def test_the_long_base_turns_the_corner_of_an_l_it_cannot_turn_on_the_spot_in() -> None:
    seed_planner(0)
    start, goal = BasePose(0.0, 0.0, 0.0), BasePose(1.2, 1.6, math.pi / 2)
    assert not _free(BasePose(0.0, 0.0, math.pi / 2))  # no turn on the spot where it starts
    poses = plan_escape(_free, start, [goal], max_checks=20000, time_limit=10.0)
    assert poses is not None
    assert all(_free(pose) for pose in poses)
    assert math.dist(poses[-1].xy, goal.xy) < 1e-6 and abs(math.remainder(poses[-1].yaw - goal.yaw, math.tau)) < 1e-6
    steps = [(math.dist(a.xy, b.xy), abs(math.remainder(b.yaw - a.yaw, math.tau))) for a, b in zip([start, *poses[:-1]], poses)]
    assert max(d for d, _ in steps) <= ESCAPE_STEP + 1e-9 and max(t for _, t in steps) <= 2 * ESCAPE_STEP + 1e-9


def test_no_way_out_and_no_free_goal_give_none() -> None:
    seed_planner(0)
    start = BasePose(0.0, 0.0, 0.0)
    cut_off = lambda pose: _free(pose) and pose.x < 0.8  # noqa: E731 - the corner cut off
    assert plan_escape(cut_off, start, [BasePose(1.2, 1.6, math.pi / 2)], max_checks=500) is None  # the goal is not free
    walled = lambda pose: _free(pose) and not 0.0 < pose.x < 0.8  # noqa: E731 - a wall across the corridor at x = 0.4
    assert walled(BasePose(1.2, 0.0, 0.0))
    assert plan_escape(walled, start, [BasePose(1.2, 0.0, 0.0)], max_checks=2000) is None  # free, but behind the wall
    inside_out = BasePose(0.0, 0.0, math.pi / 2)  # a start in collision
    assert plan_escape(_free, inside_out, [BasePose(1.2, 1.6, math.pi / 2)], max_checks=500) is None


def test_densify_takes_the_shorter_way_round_and_keeps_every_step_short() -> None:
    corners = [BasePose(0.0, 0.0, 3.0), BasePose(0.2, 0.0, -3.0)]  # 0.28 rad across +-pi, not 6
    poses = densify(corners)
    assert len(poses) == 4  # 0.2 m at 0.05 m a step
    yaws = np.array([p.yaw for p in poses])
    assert np.all(np.abs(yaws) > 2.9)
    assert poses[-1].x == 0.2
