"""A way out for an omnidirectional base wedged where its driven path cannot start: OMPL's RRTConnect in SE(2).

The grid planner keeps the base's width clear (``base_radius``, 0.31 m for TIAGo Pro), not
its length: the 0.77 by 0.55 m base fits a corridor lengthwise, and the path follower turns it
to face along its path. Beside an open door's leaf or in a corner it can end up diagonal, where
the move along the path, its translation alone, its turn alone, a turn at a nearby spot
(:mod:`.turning_spots`) and a replan round what it touched are all refused. In TIAGo Pro's
physical episodes most stuck drives were such ("stuck after 0 of N waypoints", 110 of 169
over six runs), and the selector called the same frontier again and again from there
(unseen_02, k = 3, seed 2: six calls in a row from one pose, beside the first bathroom's open
door, free to move 5 cm in only 2 of 16 directions).

Out of such a wedge the base needs a move that turns and translates together, through a
narrow passage of poses: a sampling-based planner's job. :func:`plan_escape` asks OMPL's
RRTConnect for a path in SE(2), within a box around the start and the goals, from the base
pose to any of a few poses on the way ahead, every state checked by the caller's ``free``
(the world's own collision check of the real robot, arm as it is). The path is simplified
and cut into short steps for the caller to drive, each checked again as it is driven.

The differential base cannot follow such a path (it needs Reeds-Shepp curves); TIAGo's
drives rarely stuck (0.0-0.1 per 100 calls), so it is not given one.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from himos_skills.sim.robot import BasePose

ESCAPE_MARGIN = 0.6  # m around the start and the goals that the search's box allows
ESCAPE_RESOLUTION = 0.02  # m (or about 0.04 rad) between the states checked along a segment
ESCAPE_CHECKS = 10000  # collision checks one search may spend (the wedges above: 1900-3800 to a solution)
ESCAPE_TIME = 10.0  # s, a guard beside the checks (a check is about 0.35 ms, twice that on a busy machine)
SIMPLIFY_CHECKS = 1500  # collision checks spent shortening the path (a budget of checks, not seconds: the path replays)
ESCAPE_STEP = 0.05  # m (translation) and twice that in rad (turn) between the poses handed back

FreePose = Callable[[BasePose], bool]


def plan_escape(
    free: FreePose, start: BasePose, goals: Sequence[BasePose], max_checks: int = ESCAPE_CHECKS, time_limit: float = ESCAPE_TIME
) -> list[BasePose] | None:
    """Base poses from ``start`` to one of ``goals``, no two more than ``ESCAPE_STEP`` apart; None if none is found.

    Goals where the base does not stand free are left out; None if no goal or the start is
    not free. Drawn from OMPL's random numbers (``arm_planner.seed_planner`` seeds them).
    """
    from ompl import base as ob
    from ompl import geometric as og

    from himos_skills.manipulation.arm_planner import mark_planner_started

    goals = [goal for goal in goals if free(goal)]
    if not goals or not free(start):
        return None
    mark_planner_started()
    points = np.array([start.xy, *(goal.xy for goal in goals)])
    low, high = points.min(axis=0) - ESCAPE_MARGIN, points.max(axis=0) + ESCAPE_MARGIN
    space = ob.SE2StateSpace()
    bounds = ob.RealVectorBounds(2)
    for axis in (0, 1):
        bounds.setLow(axis, float(low[axis]))
        bounds.setHigh(axis, float(high[axis]))
    space.setBounds(bounds)
    space.setLongestValidSegmentFraction(ESCAPE_RESOLUTION / space.getMaximumExtent())
    setup = og.SimpleSetup(space)
    checks = [0]

    def valid(state: object) -> bool:
        checks[0] += 1
        return free(BasePose(state.getX(), state.getY(), state.getYaw()))  # type: ignore[attr-defined]

    setup.setStateValidityChecker(valid)
    information = setup.getSpaceInformation()
    start_state = space.allocState()
    _set(start_state, start)
    setup.setStartState(start_state)
    targets = ob.GoalStates(information)
    for goal in goals:
        state = space.allocState()
        _set(state, goal)
        targets.addState(state)
    setup.setGoal(targets)
    setup.setPlanner(og.RRTConnect(information))
    began = time.perf_counter()
    status = setup.solve(ob.PlannerTerminationCondition(lambda: checks[0] >= max_checks or time.perf_counter() - began >= time_limit))
    if status.getStatus() != ob.PlannerStatus.EXACT_SOLUTION:
        return None
    simplify_from = checks[0]
    setup.simplifySolution(ob.PlannerTerminationCondition(lambda: checks[0] - simplify_from >= SIMPLIFY_CHECKS or time.perf_counter() - began >= 2 * time_limit))
    solution = setup.getSolutionPath()
    corners = [BasePose(s.getX(), s.getY(), s.getYaw()) for s in (solution.getState(k) for k in range(solution.getStateCount()))]
    return densify(corners)


def densify(corners: Sequence[BasePose]) -> list[BasePose]:
    """The poses along straight SE(2) segments between ``corners`` (the shorter way round), ``ESCAPE_STEP`` apart at most; the first corner left out."""
    poses: list[BasePose] = []
    for a, b in zip(corners[:-1], corners[1:]):
        turn = math.remainder(b.yaw - a.yaw, math.tau)
        steps = max(1, math.ceil(max(math.dist(a.xy, b.xy) / ESCAPE_STEP, abs(turn) / (2 * ESCAPE_STEP))))
        for k in range(1, steps + 1):
            f = k / steps
            poses.append(BasePose(a.x + (b.x - a.x) * f, a.y + (b.y - a.y) * f, math.remainder(a.yaw + turn * f, math.tau)))
    return poses


def _set(state: object, pose: BasePose) -> None:
    state.setX(float(pose.x))  # type: ignore[attr-defined]
    state.setY(float(pose.y))  # type: ignore[attr-defined]
    yaw = math.remainder(float(pose.yaw), math.tau)
    state.setYaw(-math.pi if yaw >= math.pi else yaw)  # type: ignore[attr-defined] # SE(2)'s bounds: [-pi, pi), pi itself refused
