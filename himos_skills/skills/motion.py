"""Going somewhere: the navigation routine every mobility-aware skill shares.

Plans on the traversability map (current doors), cuts the path into waypoints every 0.5 m
(paper Sec. IV-B) and either *teleports* the base along them, observing from each (training
mode: fast), or *drives* with the base controller (physical mode). On failure the robot is
left at the last feasible waypoint, so the selector decides again from there. Every
waypoint costs -0.05 (paper Sec. IV-C). Steps: a teleported waypoint is one step; a driven
path costs its controller's ticks under ``strict`` accounting and its waypoints under
``paper`` accounting (the authors' ``current_step += geo_dist``; docs/task.md).

The base never moves with the arm out (a physical opening that found no way back to the
tuck): the arm is tucked first, planned and collision-checked, and where that fails too the
navigation fails without moving the base.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Callable, Generator
from typing import Literal, TypeVar

import numpy as np

from himos_skills.manipulation.tuck import arm_is_tucked, arm_offset, tuck_arm
from himos_skills.mapping.instances import MappedInstance
from himos_skills.planning.base_escape import plan_escape
from himos_skills.planning.grid_planner import plan_path, waypoints
from himos_skills.planning.path_follower import PathFollower
from himos_skills.planning.turning_spots import TURN_SPOT_STEP, TurningSpots
from himos_skills.sim.apartment_check import segments_distance
from himos_skills.sim.occupancy import Grid
from himos_skills.sim.robot import BasePose
from himos_skills.sim.robots import DoorApproach
from himos_skills.sim.semantics import SemanticClass
from himos_skills.skills.context import SkillContext
from himos_skills.skills.outcome import FailureReason, RewardComponent, Status
from himos_skills.skills.skill import Execution, StepGenerator

T = TypeVar("T")

NavigationMode = Literal["teleport", "drive"]
WAYPOINT_SPACING = 0.5  # m, paper Sec. IV-B
FACE_SHIFTS = (0.1, 0.2, 0.3)  # m a teleported robot that cannot turn to face its goal may step to where it can
FACE_DIRECTIONS = 8  # directions tried at each of them
SIDEWAYS_HEADINGS = 16  # headings round the circle an omnidirectional base tries at a waypoint it does not fit at facing along the path
WAYPOINT_PENALTY = -0.05  # per waypoint, paper Sec. IV-C
GOAL_TOLERANCE = 0.2  # m: at a door's or container's approach point
# How far from a doorway the robot stands (on the swing side, clear of the leaf's sweep, and
# on the other) is the robot's own: sim/robots/*.yaml, approach.doors (TIAGo 1.35 and 0.6 m).
# m an untraversable goal may move: a target stands in an obstacle-free spot near furniture,
# but where the robot opens a door or container it must not drift towards the moving part
TARGET_SNAP = 0.6
APPROACH_SNAP = 0.3  # as the episode sampler guarantees (himos_skills.sim.episode.APPROACH_SNAP)
# m a door's approach point may move to the nearest cell the robot can reach: furniture often
# stands where the nominal point is, and the sampler guarantees only that doorways connect.
# Reachable cells lie on the robot's side (the door is closed); the opening skill then clears
# the swing or stands elsewhere around the door if the leaf would hit the robot.
DOOR_APPROACH_SNAP = 1.0
DOORWAY_FRONT = 0.1  # m off a doorway's centre, on one side: what a door's approach cell must see with no wall between
TARGET_STANDOFF = 0.2  # m inside the 1.3 m found radius where navigation to a target stops
DRIVE_STEPS_PER_METRE = 40  # driving budget: generous for a 0.6 m/s base at 10 Hz
DRIVE_STUCK_COLLISIONS = 8  # consecutive collisions after which driving gives up
WAYPOINT_REACHED = 0.3  # m: a waypoint counts as reached within this distance when driving
STUCK_BEFORE_REPLAN = 3  # consecutive refused moves after which the drive replans around what it touched
STILL_DISTANCE = 1e-4  # m and ...
STILL_TURN = 1e-4  # ... rad: a step that moved the base less than both stood still (a refused move, see _stood_still)
DRIVE_REPLANS = 3  # replans per driven navigation
TOUCH_MARGIN = 0.05  # m beyond the planner's inflation that a touched point keeps the robot's centre away, per replan
BACK_OFF_TICKS = 2  # ticks the base backs away from what it touched before the replan
BACK_OFF_SPEED = 0.5  # of the base's top speed
DRIVE_TURNS = 2  # turns on a spot with room per driven navigation (omnidirectional base, before a replan)
# an omnidirectional base's escapes per driven navigation, once turns and replans left it stuck:
# an SE(2) path out of the wedge (planning.base_escape) to the path ESCAPE_AHEAD metres on
DRIVE_ESCAPES = 1
ESCAPE_AHEAD = (0.5, 1.0)  # m along the rest of the path where an escape may end
TURN_MIN = 0.1  # rad off the path's heading below which a stuck base is not turned
# a physical opening's way round to a base pose it cannot drive to straight (planned_route):
ROUTE_SPACING = 0.25  # m between its poses (each leg is driven straight, collision-checked)
ROUTE_SNAP = 0.5  # m its end may lie from the pose it leads to (beside a door, inside the planner's inflated band)


@dataclass(frozen=True)
class Goal:
    """Where to go, how close is enough, and what to look at on arrival."""

    point: tuple[float, float]
    tolerance: float
    look_at: tuple[float, float] | None = None
    snap_radius: float = TARGET_SNAP  # how far an untraversable goal may move to a reachable cell
    # the farthest from ``point`` a plan may end and still serve (a target's found distance);
    # a plan ending farther is a PLANNING failure, not an arrival that cannot find it
    reach: float | None = None


def instance_goal(ctx: SkillContext, mapped: MappedInstance) -> Goal:
    """A pose slightly in front of a door or container, or close to a target (Sec. IV-B)."""
    world = ctx.world
    if mapped.kind == SemanticClass.DOOR:
        door = world.doors[mapped.index].spec
        c, n = np.array(door.center), np.array(door.normal)
        facing = 1.0 if float(np.dot(ctx.pose.xy - c, n)) > 0 else -1.0
        # the side of the doorway's line the robot is on, unless it cannot get there from where
        # it is: a half-plane is not a room (a robot in the bathroom beside the bedroom is on the
        # bedroom's side of the bedroom door's line, and reaches that door from the corridor)
        offsets = world.robot.spec.approach.doors
        for side in (facing, -facing):
            goal = _door_goal(c, n, side, offsets)
            if _reachable_at_the_door(ctx, goal, c + side * DOORWAY_FRONT * n):
                return goal
        return _door_goal(c, n, facing, offsets)
    if mapped.kind == SemanticClass.CONTAINER:
        container = world.containers[mapped.index]
        x, y = container.approach_point()
        cx, cy, _ = container.pose
        return Goal((x, y), GOAL_TOLERANCE, (cx, cy), APPROACH_SNAP)
    target = world.targets[mapped.index].position[:2]
    tolerance = ctx.task.config.found_distance - TARGET_STANDOFF
    # A target beside or under furniture has its own cell in the obstacle band, and the nearest
    # cell the robot can reach may lie beyond the found distance (tolerance and snap together
    # allow 1.7 m). Arriving there finds nothing: found in the #18 protocol, a plant beside a
    # bed, seen (48 mapped cells), was visited three times 1.5 m off and given up for good.
    return Goal((float(target[0]), float(target[1])), tolerance, (float(target[0]), float(target[1])), reach=ctx.task.config.found_distance)


def _door_goal(centre: np.ndarray, normal: np.ndarray, side: float, offsets: DoorApproach) -> Goal:
    """In front of a doorway, on the swing side (``side`` +1, further off) or the other (-1)."""
    point = centre + side * (offsets.swing_side if side > 0 else offsets.other_side) * normal
    return Goal((float(point[0]), float(point[1])), GOAL_TOLERANCE, (float(centre[0]), float(centre[1])), DOOR_APPROACH_SNAP)


def planned_route(ctx: SkillContext) -> Callable[[BasePose, BasePose], list[BasePose] | None]:
    """The way round for a physical opening's base moves: a shortest path on the traversability map as it is then.

    Returns a function of (start, goal) giving the poses every ``ROUTE_SPACING`` along the
    path, each facing the way it goes (the opening drives each leg straight and checked, then
    the last leg to the goal itself), or None where the planner finds no path.
    """

    def route(start: BasePose, goal: BasePose) -> list[BasePose] | None:
        assert ctx.traversability is not None
        # one sweep from the start serves every goal tried from there (TraversabilityCache keeps it)
        plan = ctx.traversability.cost_field((start.x, start.y)).path_to((goal.x, goal.y), snap_radius=ROUTE_SNAP)
        if not plan.reached_goal:
            return None
        poses, previous = [], start.xy
        for point in waypoints(plan.points, ROUTE_SPACING):
            if float(np.linalg.norm(point - previous)) < 1e-6:
                continue
            poses.append(BasePose(float(point[0]), float(point[1]), math.atan2(float(point[1] - previous[1]), float(point[0] - previous[0]))))
            previous = point
        return poses

    return route


def _reachable_at_the_door(ctx: SkillContext, goal: Goal, front: np.ndarray) -> bool:
    """Whether :func:`go_to` would find a path to a door's approach point now, and end on the door's side of every wall.

    The planner moves an untraversable goal up to ``DOOR_APPROACH_SNAP`` to the nearest
    reachable cell; where the approach point lies in a closed room, that cell can lie in the
    next room behind a wall (unseen_02: the swing-side point inside the small bathroom moved to
    the living room behind the bathroom's south wall, from where no pose reached the handle,
    while the door's other side was an open alcove). A cell from which the segment to
    ``front`` (just off the doorway, on that side) crosses a wall of the apartment does not count.
    """
    assert ctx.traversability is not None
    _, grid = ctx.traversability.get()
    field = ctx.traversability.cost_field((ctx.pose.x, ctx.pose.y), stop_at=goal.point)
    cell = field.goal_cell(goal.point, goal.tolerance, goal.snap_radius)
    if cell is None:
        return False
    walls = ctx.world.apartment.walls
    if not walls:
        return True
    x, y = grid.cell_to_world(*cell)
    starts = np.array([wall.start for wall in walls], dtype=float)
    ends = np.array([wall.end for wall in walls], dtype=float)
    return bool(np.all(segments_distance(np.array([float(x), float(y)]), np.asarray(front, dtype=float), starts, ends) > 0.0))


def _face(ctx: SkillContext, look_at: tuple[float, float] | None, mode: NavigationMode = "drive") -> StepGenerator:
    """Turn towards what the robot came for (one step), so the camera sees it.

    Teleported (``mode``), a robot that cannot turn where it stands steps up to
    ``FACE_SHIFTS`` away to where it can, nearest first, in the same step: TIAGo Pro's 0.77 m
    base beside a kitchen cabinet, its back against a target on the floor, opened the
    cabinet facing the wall, its camera never saw the book inside, and the cabinet counted as
    searched (unseen_01, k = 6). A turn it cannot make is noted (``not_facing``).
    """
    if look_at is None:
        return Execution.success()
    pose = ctx.pose
    yaw = math.atan2(look_at[1] - pose.y, look_at[0] - pose.x)
    if abs(math.remainder(yaw - pose.yaw, 2 * math.pi)) > 0.05 and ctx.steps_left > 0:
        if not ctx.teleport(BasePose(pose.x, pose.y, yaw)) and not (mode == "teleport" and _face_from_nearby(ctx, look_at)):
            ctx.note(not_facing=True)
            ctx.wait()
        yield
    return Execution.success()


def _face_from_nearby(ctx: SkillContext, look_at: tuple[float, float]) -> bool:
    """Teleport to the nearest pose within ``FACE_SHIFTS`` that faces ``look_at`` collision-free (False if none does)."""
    pose = ctx.pose
    for shift in FACE_SHIFTS:
        for k in range(FACE_DIRECTIONS):
            angle = pose.yaw + k * math.tau / FACE_DIRECTIONS
            x, y = pose.x + shift * math.cos(angle), pose.y + shift * math.sin(angle)
            if ctx.teleport(BasePose(x, y, math.atan2(look_at[1] - y, look_at[0] - x))):
                return True
    return False


def play_motion(
    ctx: SkillContext, motion: Generator[float | None, None, T], doing: str, keep_physics: bool = False
) -> Generator[None, None, tuple[T | None, Execution | None]]:
    """Play an arm motion (a generator stepping the simulation) one low-level step per yield.

    Its ticks are interaction ticks: under ``paper`` accounting they are not counted against
    the episode's steps (the authors' evaluation runs the arm inside the simulator without
    advancing its step counter), under ``strict`` each is a step. Returns ``(its result, None)``, or ``(None, a TIMEOUT failure)`` once the episode runs out
    of steps (the motion is closed then). ``keep_physics`` steps physics even when the world
    looks settled: a grasp constraint moved, nothing else has yet.
    """
    while True:
        try:
            moved = next(motion)  # a physical opening yields the metres its base moved in the step
        except StopIteration as stop:
            ctx.catch_up_observation()
            return stop.value, None
        if ctx.steps_left == 0:
            motion.close()
            ctx.catch_up_observation()
            return None, Execution.failure(FailureReason.TIMEOUT, f"the episode ran out of steps while {doing}")
        if keep_physics and ctx.world.is_settled():
            ctx.world.step_physics(force=True)
        ctx.wait(float(moved or 0.0), kind="interaction")  # paper accounting: interaction time, not steps
        yield


def tuck_before_moving(ctx: SkillContext) -> StepGenerator:
    """Bring the arm back to its tuck before the base moves (one low-level step per arm waypoint).

    Every skill that moves the base calls this first (navigation, local exploration; a custom
    skill that drives the base should too). The traversability map clears the tucked
    footprint only: driving with the arm out sweeps it through walls and door leaves (an
    episode that did so collided 720 times). Succeeds at once, with no step, if the arm is
    tucked; fails, with the base where it is, if no collision-free arm path to the tuck exists.
    """
    if arm_is_tucked(ctx.world.robot):
        return Execution.success("the arm is tucked")
    offset = arm_offset(ctx.world.robot)
    why, timeout = yield from play_motion(ctx, tuck_arm(ctx.world), "tucking the arm")
    if timeout is not None:
        return timeout
    if why is not None:
        return Execution.failure(FailureReason.EXECUTION, f"the arm is out ({offset:.2f} off its tuck) and {why}: the base does not move with it out")
    return Execution.success()


def goal_was_blocked(ctx: SkillContext, outcome: Execution) -> bool:
    """Whether a teleported :func:`go_to` of the running call got all the way but could not stand at its goal.

    The plan keeps the base's width clear, not a long base's front and back, so the cell
    it ends on can be free where the robot at none of its headings is (TIAGo Pro's 0.77 m
    base between a bed and the door it came to open, unseen_07). The robot stands at the
    last waypoint it fitted at, near the goal.
    """
    return outcome.status != Status.SUCCESS and bool(ctx.noted("goal_blocked"))


def could_not_get_there(ctx: SkillContext, outcome: Execution) -> bool:
    """Whether a :func:`go_to` the running call made failed because the base could not get there:
    its drive stuck (it backed off, replanned and stuck again) or timed out (back where it began).

    A selector choosing the same goal again repeats the same drive, so the skills count it as a
    failed try of the instance (``give_up_after``).
    """
    return outcome.status != Status.SUCCESS and (bool(ctx.noted("drive_stuck")) or outcome.reason == FailureReason.TIMEOUT)


def go_to(ctx: SkillContext, goal: Goal, mode: NavigationMode, max_steps: int) -> StepGenerator:
    """Navigate to a goal; yields after every low-level step. The arm is tucked first if it is out."""
    tucked = yield from tuck_before_moving(ctx)
    if tucked.status.value != "success":
        return tucked
    ctx.navigation_goal = (goal.point, goal.tolerance)
    assert ctx.traversability is not None
    start = (ctx.pose.x, ctx.pose.y)
    if math.dist(start, goal.point) <= goal.tolerance:
        yield from _face(ctx, goal.look_at, mode)
        return Execution.success("already there")
    plan = ctx.traversability.cost_field(start, stop_at=goal.point).path_to(goal.point, goal.tolerance, goal.snap_radius)
    if not plan.reached_goal:
        return Execution.failure(FailureReason.PLANNING, f"no path to ({goal.point[0]:.2f}, {goal.point[1]:.2f}) on the traversability map")
    points = waypoints(plan.points, WAYPOINT_SPACING)
    end_error = float(math.dist(plan.points[-1], goal.point))
    if goal.reach is not None and end_error > goal.reach:
        return Execution.failure(
            FailureReason.PLANNING, f"no reachable cell within {goal.reach:.2f} m of ({goal.point[0]:.2f}, {goal.point[1]:.2f}) on the traversability map (nearest {end_error:.2f} m)"
        )
    if len(points) == 0:
        if end_error <= goal.tolerance + goal.snap_radius:  # already as close as the robot can stand
            ctx.navigation_goal = (goal.point, end_error + 1e-3)
            yield from _face(ctx, goal.look_at, mode)
            return Execution.success("as close as it gets")
        return Execution.failure(FailureReason.PLANNING, f"cannot get closer than {end_error:.2f} m to ({goal.point[0]:.2f}, {goal.point[1]:.2f})")
    # a goal inside an obstacle was snapped to the nearest reachable cell: that is the goal now
    ctx.navigation_goal = (goal.point, max(goal.tolerance, end_error + 1e-3))
    if mode == "teleport":
        result = yield from _teleport_along(ctx, points, max_steps, goal.look_at)
    else:
        result = yield from _drive_along(ctx, plan.points, points, max_steps, _replanner(ctx, goal))
    if result.status.value != "success":
        return result
    yield from _face(ctx, goal.look_at, mode)
    return Execution.success()


def _teleport_along(ctx: SkillContext, points: np.ndarray, max_steps: int, look_at: tuple[float, float] | None = None) -> StepGenerator:
    previous = ctx.pose
    for i, (x, y) in enumerate(points):
        if ctx.steps_left == 0 or i >= max_steps:
            return Execution.failure(FailureReason.TIMEOUT, f"stopped after {i} of {len(points)} waypoints")
        yaw = math.atan2(y - previous.y, x - previous.x) if (x, y) != (previous.x, previous.y) else previous.yaw
        ctx.reward(RewardComponent.WAYPOINT, WAYPOINT_PENALTY)
        pose = BasePose(float(x), float(y), yaw)
        if not ctx.teleport(pose, waypoint=i) and not _teleport_sideways(ctx, pose, previous.yaw, look_at, i):
            blocker = _blocker(ctx, pose)
            if i == len(points) - 1:
                ctx.note(goal_blocked=True)  # the way was free, the goal itself is not (see goal_was_blocked)
            ctx.wait()  # the attempt took its step; the robot stays at the last feasible waypoint
            yield
            return Execution.failure(FailureReason.EXECUTION, f"waypoint {i + 1} of {len(points)} is blocked by {blocker}; stayed at the last feasible one")
        previous = ctx.pose
        yield
    return Execution.success()


def _teleport_sideways(ctx: SkillContext, pose: BasePose, previous_yaw: float, look_at: tuple[float, float] | None, waypoint: int) -> bool:
    """An omnidirectional base reaches a waypoint its front or back would not fit at by not turning.

    The plan keeps the base's width clear (``base_radius``), not its length: at a path's end by
    a wall, TIAGo Pro facing along the path touched the wall with its 0.37 m front, though it
    fits there lengthwise along the wall; beside a cabinet, the pose the opening skill chose
    facing the cabinet was refused facing along the path. It can translate in any direction,
    so it keeps its heading, faces what it came for, or turns across the path. A differential
    base cannot, and gets ``False``.
    """
    if ctx.world.robot.spec.drive != "omnidirectional":
        return False
    headings = [previous_yaw, pose.yaw + math.pi / 2, pose.yaw - math.pi / 2]
    if look_at is not None:
        headings.insert(1, math.atan2(look_at[1] - pose.y, look_at[0] - pose.x))
    # then any heading, nearest the path's first: at a bend of a corridor or beside a doorway
    # the plan's 0.3 m from a wall fits the 0.55 m width, and only a heading along the wall
    # keeps the front and back off it (Pro's teleported moves were refused "blocked by a wall"
    # at 2-4 waypoints an episode; each failed frontier move took the frontier's room with it)
    ring = sorted((pose.yaw + k * math.tau / SIDEWAYS_HEADINGS for k in range(1, SIDEWAYS_HEADINGS)), key=lambda yaw: abs(math.remainder(yaw - pose.yaw, math.tau)))
    return any(ctx.teleport(BasePose(pose.x, pose.y, yaw), waypoint=waypoint) for yaw in (*headings, *ring))


def _blocker(ctx: SkillContext, pose: BasePose) -> str:
    """What a refused pose would have collided with (for the failure message)."""
    world, before = ctx.world, ctx.world.robot.pose
    world.robot.set_pose(pose)
    names = [world.body_name(b) for b in world.colliding_bodies()]
    world.robot.set_pose(before)
    return ", ".join(names) or "an obstacle"


def _replanner(ctx: SkillContext, goal: Goal) -> Callable[[np.ndarray, int], np.ndarray | None]:
    """Plans from where the robot is now to ``goal`` with the points the base touched blocked.

    The traversability map keeps the robot's centre ``inflation`` from every mapped obstacle;
    a touched point becomes one more obstacle, inflated by that plus ``TOUCH_MARGIN`` per
    attempt, so the new path keeps clear of it. Where that leaves no path (a contact at a
    doorway's jamb, blocked that wide, closes the doorway), narrower margins are tried, down
    to the inflation itself: TIAGo Pro's stuck drives ended so, with a path left at a smaller
    margin. None if no path is left even then.
    """
    assert ctx.traversability is not None

    def replan(touched: np.ndarray, attempt: int = 0) -> np.ndarray | None:
        traversable, grid = ctx.traversability.get()  # type: ignore[union-attr]
        points = np.unique(touched, axis=0)  # contacts repeat: one window each
        # the contacts are points on one face of what was touched: each further replan keeps wider of them
        for widening in range(1 + attempt, -1, -1):
            blocked = traversable.copy()
            radius = ctx.traversability.inflation + TOUCH_MARGIN * widening  # type: ignore[union-attr]
            for px, py in points:
                _block_disk(blocked, grid, float(px), float(py), radius)
            plan = plan_path(blocked, grid, (ctx.pose.x, ctx.pose.y), goal.point, goal_tolerance=goal.tolerance, snap_radius=goal.snap_radius)
            if plan.reached_goal and (goal.reach is None or math.dist(plan.points[-1], goal.point) <= goal.reach):
                return np.vstack([ctx.pose.xy, plan.points])  # from the robot itself: its start cell may have moved off
        return None

    return replan


def _block_disk(traversable: np.ndarray, grid: Grid, x: float, y: float, radius: float) -> None:
    """Mark untraversable every cell whose centre lies within ``radius`` of (x, y), looking only at the disk's bounding window."""
    (r0, c0), (r1, c1) = grid.world_to_cell(x - radius, y - radius), grid.world_to_cell(x + radius, y + radius)
    r0, c0 = max(r0, 0), max(c0, 0)
    r1, c1 = min(r1, traversable.shape[0] - 1), min(c1, traversable.shape[1] - 1)
    if r0 > r1 or c0 > c1:
        return
    rows, cols = np.mgrid[r0 : r1 + 1, c0 : c1 + 1]
    cx, cy = grid.cell_to_world(rows, cols)
    traversable[r0 : r1 + 1, c0 : c1 + 1][np.hypot(cx - x, cy - y) <= radius] = False


def _drive_budget(path: np.ndarray, max_steps: int) -> int:
    return min(max_steps, int(DRIVE_STEPS_PER_METRE * (np.linalg.norm(np.diff(path, axis=0), axis=1).sum() + 1.0)))


def _drive_along(
    ctx: SkillContext, path: np.ndarray, points: np.ndarray, max_steps: int, replan: Callable[[np.ndarray, int], np.ndarray | None] | None = None
) -> StepGenerator:
    """Drive the base controller along a path, recovering from what it runs into.

    A move the world refuses (the base would touch something) counts as a collision. After
    ``STUCK_BEFORE_REPLAN`` in a row the base backs off from the points it touched and, up to
    ``DRIVE_REPLANS`` times per call, drives a new path that keeps clear of them (``replan``):
    pure pursuit cuts inside a bend by up to 10 cm, and the differential base's corners sweep
    0.33 m turning in place, so a path hugging the inflated band (0.34 m) meets furniture it
    cannot see on the grid. An omnidirectional base that is still stuck then plans an SE(2)
    way out to the path ahead (:func:`_escape`, up to ``DRIVE_ESCAPES`` times): wedged
    diagonally by a wall or an open leaf, it needs to turn and translate together. Only when
    that fails too is the drive stuck.
    """
    follower = PathFollower.for_robot(ctx.world.robot.spec)
    budget = _drive_budget(path, max_steps)
    next_waypoint, last_reached = 0, ctx.pose.xy.copy()
    counted = 0  # waypoints reached over every path of the call
    stuck = replans = ticks = turns = escapes = 0
    touched = np.zeros((0, 2))
    while not follower.done(ctx.pose, path):
        if ticks >= budget:
            yield from _return_to(ctx, last_reached)
            _count_attempt(ctx, counted)
            return Execution.failure(FailureReason.TIMEOUT, f"did not arrive within {budget} ticks")
        if ctx.steps_left == 0:
            return Execution.failure(FailureReason.TIMEOUT, "the episode ran out of steps while driving")
        command, before = follower.command(ctx.pose, path), ctx.pose
        result = ctx.drive(command, kind="drive", fallbacks=_parts(ctx, command))
        ticks += 1
        yield
        stuck = stuck + 1 if result.collided or _stood_still(before, ctx.pose) else 0
        while next_waypoint < len(points) and np.linalg.norm(ctx.pose.xy - points[next_waypoint]) <= WAYPOINT_REACHED:
            ctx.reward(RewardComponent.WAYPOINT, WAYPOINT_PENALTY)
            ctx.count_waypoint()
            counted += 1
            last_reached = points[next_waypoint].copy()
            next_waypoint += 1
        if stuck >= STUCK_BEFORE_REPLAN and turns < DRIVE_TURNS and ctx.world.robot.spec.drive == "omnidirectional":
            turns += 1
            turned = yield from turn_where_there_is_room(ctx, follower, path)
            if turned is not None:
                ctx.note(drive_turns=turns)
                ticks += turned
                stuck = 0
                continue
        if stuck >= STUCK_BEFORE_REPLAN and replan is not None and replans < DRIVE_REPLANS:
            touched = np.vstack([touched, ctx.world.contact_points(ctx.world.robot.integrate(command, ctx.world.config.control_dt))])
            ticks += yield from _back_off(ctx, touched)
            new_path = replan(touched, replans)
            if new_path is not None:
                replans += 1
                ctx.note(drive_replans=replans)
                path, points = new_path, waypoints(new_path, WAYPOINT_SPACING)
                next_waypoint, stuck = 0, 0
                follower.reset()
                budget = ticks + _drive_budget(path, max_steps)
                continue
            replan = None  # nothing clear of what it touched: stuck, as before
        if stuck >= DRIVE_STUCK_COLLISIONS and escapes < DRIVE_ESCAPES and ctx.world.robot.spec.drive == "omnidirectional":
            escapes += 1
            escaped, taken = yield from _escape(ctx, path)
            ticks += taken
            if escaped:
                ctx.note(drive_escapes=escapes)
                stuck = 0
                follower.reset()
                budget = max(budget, ticks + _drive_budget(path, max_steps))
                continue
        if stuck >= DRIVE_STUCK_COLLISIONS:
            ctx.note(drive_stuck=True)  # stuck calls per 100 (benchmarks/openings_in_episodes.py)
            yield from _return_to(ctx, last_reached)
            _count_attempt(ctx, counted)
            return Execution.failure(FailureReason.EXECUTION, f"stuck after {next_waypoint} of {len(points)} waypoints ({replans} replans); back at the last feasible one")
    while next_waypoint < len(points):  # the follower's own tolerance ends the path
        ctx.reward(RewardComponent.WAYPOINT, WAYPOINT_PENALTY)
        ctx.count_waypoint()
        next_waypoint += 1
    return Execution.success()


def _stood_still(before: BasePose, after: BasePose) -> bool:
    """Whether a step left the base where it was: a refused move whose fallback changed nothing.

    Where TIAGo Pro's translation towards its path is refused and its turn alone is taken
    (:func:`_parts`) while it already faces along the path, the step is no collision, yet the
    base stands still. Counted as refused, it starts the same recovery as a collision; before,
    the drive stood still until its tick budget ran out, went back to where it began, and a
    selector chose it again (an approach in unseen_05 timed out 100 times in a row).
    """
    return float(np.linalg.norm(after.xy - before.xy)) < STILL_DISTANCE and abs(math.remainder(after.yaw - before.yaw, math.tau)) < STILL_TURN


def _parts(ctx: SkillContext, command: np.ndarray) -> list[np.ndarray]:
    """What the omnidirectional base takes where its whole command is refused: its translation, else its turn.

    The follower translates towards the path and turns to face along it in the same tick;
    TIAGo Pro's 0.77 by 0.55 m base standing along a wall swings a corner into it turning, and
    the whole move is refused, tick after tick (from where local exploration left it, 43 of
    205 driven calls stuck "after 0 of N waypoints"). A differential base gets none: its turn
    and its drive do not separate so.
    """
    if ctx.world.robot.spec.drive != "omnidirectional":
        return []
    parts = (np.array([command[0], command[1], 0.0]), np.array([0.0, 0.0, command[2]]))
    return [part for part in parts if np.any(part)]


def turn_where_there_is_room(ctx: SkillContext, follower: PathFollower, path: np.ndarray) -> Generator[None, None, int | None]:
    """Where the omnidirectional base is stuck turning to face along its path: slide to the nearest spot where the turn is free, turn there; the ticks taken, or None.

    The follower turns TIAGo Pro's 0.77 by 0.55 m base to face along its path while it
    translates. In unseen_04's 1.5 by 1.45 m bathroom a turn left it diagonal between the
    walls: the turn to leave (through a heading that touches the corner), the move along the
    path, its translation and its turn alone were each refused, backing off and replanning
    around what it touched did not help, and 12 frontier explorations in a row stuck "after 0
    of N waypoints" for the last 650 steps of the episode. Every heading of the turn is
    checked at the spot first (:class:`~himos_skills.planning.turning_spots.TurningSpots`),
    and the slide there at ``TURN_SPOT_STEP``; each tick of both is the world's checked move.
    """
    pose = ctx.pose
    heading = follower.heading(pose, path)
    if heading is None or abs(math.remainder(heading - pose.yaw, math.tau)) < TURN_MIN:
        return None
    world = ctx.world

    def free(candidate: BasePose) -> bool:
        return not world.base_collides_at(candidate)

    def reach(start: BasePose, spot: BasePose) -> bool:
        samples = max(1, math.ceil(float(np.linalg.norm(spot.xy - start.xy)) / TURN_SPOT_STEP))
        return all(free(BasePose(start.x + (spot.x - start.x) * k / samples, start.y + (spot.y - start.y) * k / samples, start.yaw)) for k in range(1, samples + 1))

    ahead = pose.xy + 0.3 * np.array([math.cos(heading), math.sin(heading)])  # spots towards the way on first
    via = TurningSpots(free).via(pose, BasePose(float(ahead[0]), float(ahead[1]), heading), reach=reach)
    if via is None:
        return None
    spot, turned = via
    slid, ticks = yield from _step_to(ctx, spot)  # slide there, heading kept
    if not slid:
        return ticks
    _, turning = yield from _step_to(ctx, BasePose(ctx.pose.x, ctx.pose.y, turned.yaw))  # and turn on the spot
    return ticks + turning


def _escape(ctx: SkillContext, path: np.ndarray) -> Generator[None, None, tuple[bool, int]]:
    """Drive the omnidirectional base out of a wedge along an SE(2) path to the way ahead (planning.base_escape); (escaped, ticks).

    The goals lie ``ESCAPE_AHEAD`` metres along ``path`` from its point nearest the robot,
    facing along it, across it either way or back: the omnidirectional base drives on from any
    heading. Every step is the world's checked move; the escape ends at the first refused one.
    """
    world = ctx.world
    goals = [BasePose(float(x), float(y), yaw + turn) for (x, y), yaw in _points_ahead(path, ctx.pose.xy, ESCAPE_AHEAD) for turn in (0.0, math.pi / 2, -math.pi / 2, math.pi)]
    poses = plan_escape(lambda pose: not world.base_collides_at(pose), ctx.pose, goals)
    if poses is None:
        return False, 0
    ticks = 0
    for pose in poses:
        ticks += 1
        result = ctx.drive(_command_to(ctx, pose), kind="drive")
        yield
        if result.collided or ctx.steps_left == 0:
            return False, ticks
    return True, ticks


def _command_to(ctx: SkillContext, target: BasePose) -> np.ndarray:
    """The omnidirectional base's command whose one tick ends exactly at ``target`` (the inverse of ``Robot.integrate``), clipped to the base's limits.

    The escape's poses are the states its search checked; a tick that lands between them (as
    :func:`_step_to`'s do, translating in the frame of where the turn starts) left the narrow
    way out in 3 of 10 tries of the same wedge.
    """
    spec, dt, pose = ctx.world.robot.spec, ctx.world.config.control_dt, ctx.pose
    turn = math.remainder(target.yaw - pose.yaw, math.tau) / dt
    mid = pose.yaw + 0.5 * turn * dt
    vx, vy = (target.x - pose.x) / dt, (target.y - pose.y) / dt
    c, s = math.cos(mid), math.sin(mid)
    return np.array([(c * vx + s * vy) / spec.max_linear_velocity, (-s * vx + c * vy) / spec.max_linear_velocity, turn / spec.max_angular_velocity])


def _points_ahead(path: np.ndarray, xy: np.ndarray, distances: tuple[float, ...]) -> list[tuple[np.ndarray, float]]:
    """The points ``distances`` metres along ``path`` from its vertex nearest ``xy``, each with the path's heading there (the path's end if it is shorter)."""
    start = int(np.argmin(np.linalg.norm(path - xy, axis=1)))
    rest = path[start:]
    if len(rest) < 2:
        return []
    lengths = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(rest, axis=0), axis=1))])
    found = []
    for distance in distances:
        i = min(int(np.searchsorted(lengths, distance)), len(rest) - 1)
        a, b = rest[max(i - 1, 0)], rest[max(i, 1)]
        found.append((rest[i], math.atan2(float(b[1] - a[1]), float(b[0] - a[0]))))
    return found


def _step_to(ctx: SkillContext, target: BasePose) -> Generator[None, None, tuple[bool, int]]:
    """Drive the omnidirectional base to ``target`` in checked ticks at its top speeds; (arrived, ticks). It stops at a refused move or the episode's end."""
    spec, dt = ctx.world.robot.spec, ctx.world.config.control_dt
    ticks = 0
    while float(np.linalg.norm(target.xy - ctx.pose.xy)) > 1e-3 or abs(math.remainder(target.yaw - ctx.pose.yaw, math.tau)) > 1e-3:
        if ctx.steps_left == 0:
            return False, ticks
        offset = target.xy - ctx.pose.xy
        c, s = math.cos(ctx.pose.yaw), math.sin(ctx.pose.yaw)
        body = np.array([c * offset[0] + s * offset[1], -s * offset[0] + c * offset[1]]) / (spec.max_linear_velocity * dt)
        body /= max(1.0, float(np.linalg.norm(body)))
        turn = float(np.clip(math.remainder(target.yaw - ctx.pose.yaw, math.tau) / (spec.max_angular_velocity * dt), -1.0, 1.0))
        result = ctx.drive(np.array([body[0], body[1], turn]), kind="drive")
        ticks += 1
        yield
        if result.collided:
            return False, ticks
    return True, ticks


def _back_off(ctx: SkillContext, touched: np.ndarray) -> Generator[None, None, int]:
    """Move the base a few ticks straight away from the points it touched (the differential base
    backs up or drives forward, whichever leads away); returns the ticks taken."""
    if len(touched) == 0:
        return 0
    pose = ctx.pose
    away = pose.xy - touched.mean(axis=0)
    if float(np.linalg.norm(away)) < 1e-6:
        return 0
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    body = np.array([c * away[0] + s * away[1], -s * away[0] + c * away[1]])  # in the robot's frame
    body /= np.linalg.norm(body)
    if ctx.world.robot.spec.drive == "differential":
        command = np.array([BACK_OFF_SPEED * math.copysign(1.0, body[0]), 0.0])
    else:
        command = np.array([BACK_OFF_SPEED * body[0], BACK_OFF_SPEED * body[1], 0.0])
    ticks = 0
    for _ in range(BACK_OFF_TICKS):
        if ctx.steps_left == 0:
            break
        result = ctx.drive(command, kind="drive")
        ticks += 1
        yield
        if result.collided:
            break
    return ticks


def _count_attempt(ctx: SkillContext, reached: int) -> None:
    """A driven navigation that failed before its first waypoint still costs one step under
    ``paper`` accounting: otherwise a selector retrying a blocked path would spend only
    uncounted ticks, and the episode's step limit would never end it."""
    if reached == 0:
        ctx.count_waypoint()


def _return_to(ctx: SkillContext, point: np.ndarray) -> StepGenerator:
    """Drive straight back to the last feasible waypoint (a few steps at most)."""
    follower = PathFollower.for_robot(ctx.world.robot.spec)
    path = np.vstack([ctx.pose.xy, point])
    for _ in range(DRIVE_STUCK_COLLISIONS * 3):
        if follower.done(ctx.pose, path) or ctx.steps_left == 0:
            break
        ctx.drive(follower.command(ctx.pose, path), kind="drive")
        yield
    return Execution.success()
