"""A privileged, stateless expert for the local explorer: the teacher DAgger queries (issue #21).

Imitating ``ReactiveExplorer`` taught a CNN little (its card): the teacher has hidden state
(an escape manoeuvre, a remembered turning direction) that the observation does not show, so
the same picture carries different labels. This expert's action is a function of what the
episode holds *now*, and it may read what the policy cannot (the apartment's floor plan), as
DAgger's expert is meant to:

1. the nearest target that is on the map (seen) but not yet found, by geodesic distance on
   the navigation grid; else
2. the nearest frontier point of the robot's own map (:meth:`SkillContext.frontier_point`
   with ``nearest``, at least ``MIN_FRONTIER_DISTANCE`` away, ``TURN_COST`` added per
   radian of turn), approached to ``FRONTIER_STANDOFF`` and looked at, as the global
   exploration skill does; a frontier looked at from there is marked visited
   (``ctx.visited_frontiers``, the map's memory that the frontier skill uses too);
3. with neither, turn in place (look around).

The route is the shortest path on the grid the navigation skills plan on (the known floor
plan, inflated by the robot's radius), followed by pure pursuit as a differential drive:
the local policy's action is (v, w) on both robots (paper supplementary Sec. D).
"""

from __future__ import annotations

import math

import numpy as np

from himos_skills.planning.path_follower import PathFollower, to_body_frame, wrap_angle
from himos_skills.skills.builtin.local_exploration import to_base_command
from himos_skills.skills.context import FRONTIER_STANDOFF, Frontier, SkillContext

MIN_FRONTIER_DISTANCE = 0.6  # m (geodesic): nearer frontiers are skipped while a farther one exists
TURN_COST = 0.5  # m per radian of turn to face a frontier: of two about as far, the one ahead
LOOKAHEAD = 0.5  # m along the path: the pure-pursuit point (smooth, but inside doorways)
TARGET_TOLERANCE = 0.8  # fraction of the found distance the expert drives to (found before it stops)
LOOK_AT_TOLERANCE = math.radians(20.0)  # heading error under which a frontier counts as looked at
FACING_GAIN = 1.5  # 1/s: turn rate per radian of heading error when facing a goal in place
MIN_FACING_TURN = 0.4  # normalised: the slowest turn in place (a proportional turn alone crawls the last degrees)
BACK_SPEED = 0.4  # normalised: how fast a recovery backs away
TURN_IN_PLACE = np.array([0.0, 1.0], dtype=np.float32)  # nothing to go to: look around, counter-clockwise


def recoveries(wanted: np.ndarray) -> list[np.ndarray]:
    """``wanted``, then what to do where it collides, in order of preference.

    The swept footprint of a turn in place can graze a wall the path itself clears (TIAGo's
    turning radius is close to the planner's inflation): backing away while turning, then
    straight back, opens the room for it; the turn the other way comes last, since a
    stateless expert would turn back the next step.
    """
    v, w = float(wanted[0]), float(wanted[1])
    turn = w if abs(w) > 1e-3 else 1.0
    options = [(v, w), (-BACK_SPEED, turn), (-BACK_SPEED, 0.0), (0.5 * v, w), (0.0, turn), (0.0, -turn)]
    return [np.array(o, dtype=np.float32) for o in options]


def expert_frontier(ctx: SkillContext) -> Frontier | None:
    """The frontier point the expert heads for when no seen target is left to reach.

    Frontiers at the robot's feet are its camera's blind spot: turning to each of them in turn
    costs steps and shows little. The cut lies inside the standoff, so a frontier the robot
    has come within its standoff of stays the goal until looked at (a cut at the standoff
    itself flips the goal back and forth across it).
    """
    frontier = ctx.frontier_point("nearest", min_distance=MIN_FRONTIER_DISTANCE, turn_cost=TURN_COST)
    return frontier if frontier is not None else ctx.frontier_point("nearest")


class PrivilegedExpert:
    """``action(ctx) -> (v, w)`` in [-1, 1]: the expert's command at the context's current state."""

    def __init__(self, lookahead: float = LOOKAHEAD) -> None:
        self.lookahead = lookahead

    def _follower(self, ctx: SkillContext) -> PathFollower:
        spec = ctx.world.robot.spec
        return PathFollower("differential", spec.max_linear_velocity, spec.max_angular_velocity, self.lookahead, goal_tolerance=0.05)

    def goal(self, ctx: SkillContext) -> tuple[tuple[float, float], float, str] | None:
        """(point, tolerance, kind) the expert heads for now, or None."""
        assert ctx.traversability is not None
        field = ctx.traversability.cost_field((ctx.pose.x, ctx.pose.y))
        tolerance = TARGET_TOLERANCE * ctx.task.config.found_distance
        seen = [(float(t.x), float(t.y)) for t, status in zip(ctx.layout.targets, ctx.task.targets) if status.seen and not status.found]
        reachable = [(field.distances[cell], xy) for xy in seen if (cell := field.goal_cell(xy, tolerance)) is not None]
        if reachable:
            return min(reachable)[1], tolerance, "target"
        frontier = expert_frontier(ctx)
        if frontier is None:
            return None
        return frontier.point, FRONTIER_STANDOFF, "frontier"

    def action(self, ctx: SkillContext) -> np.ndarray:
        """The wanted command, or the first of its recoveries that one control step can take."""
        wanted = self.wanted(ctx)
        world = ctx.world
        dim = world.robot.spec.action_dim
        for candidate in recoveries(wanted):
            if not world.base_move_collides(to_base_command(candidate, dim)):
                return candidate
        return wanted  # boxed in: the collision is the honest outcome

    def wanted(self, ctx: SkillContext) -> np.ndarray:
        """The command towards the goal, ignoring whether this step can take it."""
        goal = self.goal(ctx)
        if goal is None:
            return TURN_IN_PLACE.copy()
        point, tolerance, kind = goal
        pose = ctx.pose
        distance = math.hypot(point[0] - pose.x, point[1] - pose.y)
        if distance <= tolerance:  # there: face it (a frontier is seen by looking at it)
            local = to_body_frame(pose, np.asarray(point))
            error = math.atan2(local[1], local[0])
            if kind == "frontier" and abs(error) < LOOK_AT_TOLERANCE:
                ctx.visited_frontiers.append(point)  # looked at from its standoff: what is left there cannot be seen
                return np.zeros(2, dtype=np.float32)
            spec = ctx.world.robot.spec
            w = float(np.clip(FACING_GAIN * wrap_angle(error) / spec.max_angular_velocity, -1.0, 1.0))
            return np.array([0.0, math.copysign(max(abs(w), MIN_FACING_TURN), w)], dtype=np.float32)
        assert ctx.traversability is not None
        plan = ctx.traversability.cost_field((pose.x, pose.y)).path_to(point, goal_tolerance=tolerance)
        if not plan.reached_goal or len(plan.points) < 2:
            return TURN_IN_PLACE.copy()
        command = self._follower(ctx).command(pose, plan.points)
        return np.array([command[0], command[-1]], dtype=np.float32)
