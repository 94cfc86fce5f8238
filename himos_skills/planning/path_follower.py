"""A base controller that drives along planned waypoints, for either drive type.

The instance-navigation skill's physical mode drives along its waypoints (paper Sec. IV-B,
design.md section 3); training mode teleports instead and needs none of this. The
controller is pure pursuit on a lookahead point of the path:

- differential drive (TIAGo): turn in place while the lookahead point is more than 60
  degrees off the heading, otherwise drive along the pure-pursuit arc, slower the sharper
  the turn;
- omnidirectional drive (TIAGo Pro): translate towards the lookahead point in the body
  frame while turning to face the path's direction (its square base then passes doorways
  lengthwise).

Commands are normalised to [-1, 1] by the robot's velocity limits, as
:meth:`himos_skills.sim.robot.Robot.integrate` expects. :meth:`PathFollower.follow` steps a
world until the end is reached or the robot is stuck, and keeps the index of the last
waypoint it reached: on failure the skill returns there and the selector decides again
(design.md section 3).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

from himos_skills.sim.robot import BasePose
from himos_skills.sim.robots import RobotSpec
from himos_skills.sim.world import BaseStep

Drive = Literal["differential", "omnidirectional"]
StopReason = Literal["reached", "max_steps", "collisions", "stalled", "interrupted"]

# Ours: the controller's shape.
TURN_IN_PLACE_ANGLE = math.radians(60.0)  # differential: heading errors beyond this turn in place
HEADING_GAIN = 1.5  # 1/s: turn rate per radian of heading error (a floor under pure pursuit's rate)
APPROACH_GAIN = 1.5  # 1/s: near the end the speed is capped at this times the remaining distance
MIN_APPROACH_SPEED = 0.1  # m/s: ... but never below this, so the end is reached in a few steps
OMNI_MIN_SPEED_FRACTION = 0.3  # omni keeps translating at least this fraction of full speed while turning
SEARCH_WINDOW = 4  # path segments ahead of the current one searched for the robot's projection
# Ours: when following gives up (the brief's numbers: 10 collisions in a row, 30 steps without progress).
MAX_CONSECUTIVE_COLLISIONS = 10
STALL_STEPS = 30
PROGRESS_EPSILON = 0.01  # m of arc length that counts as progress
MIN_TARGET_DISTANCE = 1e-6  # m: a lookahead point this close gives no direction


class _HasPose(Protocol):
    pose: BasePose


class BaseDriver(Protocol):
    """What :meth:`PathFollower.follow` needs of a world: the robot's pose and a base step."""

    @property
    def robot(self) -> _HasPose: ...

    def move_base(self, command: np.ndarray) -> BaseStep: ...


@dataclass(frozen=True)
class FollowResult:
    """How following a path ended.

    ``last_feasible_index`` indexes the waypoints given to :meth:`PathFollower.follow`: the
    last one the robot got to (-1 if none; the start pose is then the fallback).
    """

    steps: int
    collisions: int
    reached: bool
    last_feasible_index: int
    reason: StopReason
    travelled: float  # metres the base moved


def wrap_angle(angle: float) -> float:
    """An angle in (-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))


def to_body_frame(pose: BasePose, point: np.ndarray) -> np.ndarray:
    """A world point's (x forward, y left) coordinates relative to the robot."""
    dx, dy = float(point[0]) - pose.x, float(point[1]) - pose.y
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return np.array([c * dx + s * dy, -s * dx + c * dy])


def turn_speed_factor(heading_error: float) -> float:
    """Fraction of full speed for a heading error: 1 straight ahead, 0 at the turn-in-place angle.

    Cosine-shaped, so small corrections barely slow the robot and sharp turns slow it a lot.
    """
    floor = math.cos(TURN_IN_PLACE_ANGLE)
    return max(0.0, (math.cos(heading_error) - floor) / (1.0 - floor))


class PathTracker:
    """Where the robot is along a polyline: a forward-only projection and the lookahead point.

    The projection is searched only a few segments ahead of the previous one, so a path that
    doubles back behind a wall never pulls the robot onto its far leg.
    """

    def __init__(self, path: np.ndarray) -> None:
        self.path = np.asarray(path, dtype=float).reshape(-1, 2)
        seg = np.diff(self.path, axis=0)
        self.segment_lengths = np.linalg.norm(seg, axis=1)
        self.arc = np.concatenate([[0.0], np.cumsum(self.segment_lengths)])
        self.segment = 0
        self.progress = 0.0  # metres of arc length of the latest projection
        self.offset = math.inf  # metres from the robot to its projection

    def matches(self, path: np.ndarray) -> bool:
        return path is self.path or (path.shape == self.path.shape and np.array_equal(path, self.path))

    def _project_on(self, index: int, xy: np.ndarray) -> tuple[float, float]:
        """(t in [0, 1], distance) of the point of segment ``index`` nearest to ``xy``."""
        a, length = self.path[index], self.segment_lengths[index]
        if length == 0.0:
            return 0.0, float(np.linalg.norm(xy - a))
        direction = (self.path[index + 1] - a) / length
        t = float(np.clip(np.dot(xy - a, direction) / length, 0.0, 1.0))
        return t, float(np.linalg.norm(a + t * length * direction - xy))

    def update(self, xy: np.ndarray) -> None:
        """Project the robot onto the path, never moving backwards along it."""
        if len(self.path) < 2:
            self.offset = float(np.linalg.norm(xy - self.path[0])) if len(self.path) else math.inf
            return
        last = min(self.segment + SEARCH_WINDOW, len(self.segment_lengths) - 1)
        best = min(range(self.segment, last + 1), key=lambda i: self._project_on(i, xy)[1])
        t, distance = self._project_on(best, xy)
        progress = self.arc[best] + t * self.segment_lengths[best]
        if progress >= self.progress:
            self.segment, self.progress, self.offset = best, progress, distance

    def vertices_passed(self) -> int:
        """How many path vertices lie at or behind the robot's projection."""
        return int(np.searchsorted(self.arc, self.progress + PROGRESS_EPSILON, side="right"))

    def lookahead(self, xy: np.ndarray, distance: float) -> tuple[np.ndarray, np.ndarray]:
        """The first point ahead of the projection at least ``distance`` from ``xy``, and the path's direction there.

        Past the last vertex it is the path's end (with the last segment's direction).
        """
        path = self.path
        start = self.arc_point(self.progress)
        if np.linalg.norm(start - xy) >= distance:
            return start, self._direction(self.segment)
        for index in range(self.segment, len(path) - 1):
            a = start if index == self.segment else path[index]
            b = path[index + 1]
            if np.linalg.norm(b - xy) >= distance:
                return _circle_exit(a, b, xy, distance), self._direction(index)
        return path[-1], self._direction(len(path) - 2)

    def arc_point(self, s: float) -> np.ndarray:
        """The path point ``s`` metres along it."""
        return np.array([np.interp(s, self.arc, self.path[:, 0]), np.interp(s, self.arc, self.path[:, 1])])

    def _direction(self, index: int) -> np.ndarray:
        """Unit direction of segment ``index`` (of the nearest non-degenerate one); zero if none."""
        if len(self.path) < 2:
            return np.zeros(2)
        index = int(np.clip(index, 0, len(self.segment_lengths) - 1))
        order = [index, *range(index - 1, -1, -1), *range(index + 1, len(self.segment_lengths))]
        for i in order:
            if self.segment_lengths[i] > 0.0:
                return (self.path[i + 1] - self.path[i]) / self.segment_lengths[i]
        return np.zeros(2)


def _circle_exit(a: np.ndarray, b: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """Where segment a->b (a inside the circle, b outside or on it) leaves the circle."""
    d = b - a
    f = a - centre
    qa, qb, qc = float(d @ d), 2.0 * float(f @ d), float(f @ f) - radius**2
    if qa == 0.0:
        return b.copy()
    t = (-qb + math.sqrt(max(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa)
    return a + float(np.clip(t, 0.0, 1.0)) * d


class PathFollower:
    """Pure-pursuit waypoint following for differential and omnidirectional bases."""

    def __init__(
        self,
        drive: Drive,
        max_linear: float,
        max_angular: float,
        lookahead: float = 0.4,
        goal_tolerance: float = 0.15,
    ) -> None:
        if drive not in ("differential", "omnidirectional"):
            raise ValueError(f"drive must be 'differential' or 'omnidirectional'; got {drive!r}")
        if max_linear <= 0 or max_angular <= 0 or lookahead <= 0 or goal_tolerance <= 0:
            raise ValueError("velocity limits, lookahead and goal tolerance must be positive")
        self.drive = drive
        self.max_linear = max_linear
        self.max_angular = max_angular
        self.lookahead = lookahead
        self.goal_tolerance = goal_tolerance
        self._tracker: PathTracker | None = None

    @classmethod
    def for_robot(cls, spec: RobotSpec, lookahead: float = 0.4, goal_tolerance: float = 0.15) -> "PathFollower":
        """A follower with a robot's drive type and velocity limits."""
        return cls(spec.drive, spec.max_linear_velocity, spec.max_angular_velocity, lookahead, goal_tolerance)

    @property
    def command_size(self) -> int:
        return 2 if self.drive == "differential" else 3

    # ----------------------------------------------------------------- control
    def reset(self) -> None:
        """Forget the progress along the current path (the next command starts a new one)."""
        self._tracker = None

    def _tracker_for(self, path: np.ndarray) -> PathTracker:
        if self._tracker is None or not self._tracker.matches(path):
            self._tracker = PathTracker(path)
        return self._tracker

    def done(self, pose: BasePose, path: np.ndarray) -> bool:
        """Whether the robot is within the goal tolerance of the path's end (an empty path is done)."""
        path = np.asarray(path, dtype=float).reshape(-1, 2)
        return len(path) == 0 or float(np.linalg.norm(pose.xy - path[-1])) <= self.goal_tolerance

    def command(self, pose: BasePose, path: np.ndarray) -> np.ndarray:
        """The normalised base command towards the lookahead point of ``path`` (world xy, (N, 2)).

        Progress along the path is remembered between calls with the same path, so pass the
        same waypoints every step; a different path starts over. Zero once :meth:`done`.
        """
        path = np.asarray(path, dtype=float).reshape(-1, 2)
        if self.done(pose, path):
            return np.zeros(self.command_size)
        tracker = self._tracker_for(path)
        tracker.update(pose.xy)
        target, direction = tracker.lookahead(pose.xy, self.lookahead)
        speed = self._speed_cap(float(np.linalg.norm(path[-1] - pose.xy)))
        if self.drive == "differential":
            v, w = self._differential(pose, target, speed)
            return self._normalise(np.array([v, 0.0]), w)
        vxy, w = self._omnidirectional(pose, target, direction, speed)
        return self._normalise(vxy, w)

    def heading(self, pose: BasePose, path: np.ndarray) -> float | None:
        """The heading the omnidirectional base turns to now: the path's direction at the lookahead point (None when done or directionless)."""
        path = np.asarray(path, dtype=float).reshape(-1, 2)
        if self.done(pose, path):
            return None
        tracker = self._tracker_for(path)
        tracker.update(pose.xy)
        _, direction = tracker.lookahead(pose.xy, self.lookahead)
        return math.atan2(float(direction[1]), float(direction[0])) if np.any(direction) else None

    def _speed_cap(self, remaining: float) -> float:
        """Full speed, slowing down linearly over the last stretch so the end is not overshot."""
        return min(self.max_linear, max(APPROACH_GAIN * remaining, MIN_APPROACH_SPEED))

    def _differential(self, pose: BasePose, target: np.ndarray, speed: float) -> tuple[float, float]:
        """(v, w) in m/s and rad/s: turn in place beyond 60 degrees, else the pure-pursuit arc."""
        local = to_body_frame(pose, target)
        distance = float(np.linalg.norm(local))
        if distance < MIN_TARGET_DISTANCE:
            return 0.0, 0.0
        alpha = math.atan2(local[1], local[0])
        if abs(alpha) > TURN_IN_PLACE_ANGLE:
            return 0.0, math.copysign(self.max_angular, alpha)
        v = speed * turn_speed_factor(alpha)
        w_arc = 2.0 * v * math.sin(alpha) / distance  # pure pursuit: curvature 2 sin(alpha) / L
        if abs(w_arc) > self.max_angular:  # too sharp an arc for the turn rate: slow down to keep it
            v *= self.max_angular / abs(w_arc)
            w_arc = math.copysign(self.max_angular, w_arc)
        w = math.copysign(max(abs(w_arc), HEADING_GAIN * abs(alpha)), alpha)
        return v, float(np.clip(w, -self.max_angular, self.max_angular))

    def _omnidirectional(
        self, pose: BasePose, target: np.ndarray, direction: np.ndarray, speed: float
    ) -> tuple[np.ndarray, float]:
        """((vx, vy) body frame, w): straight at the lookahead point, turning to face the path."""
        local = to_body_frame(pose, target)
        distance = float(np.linalg.norm(local))
        if np.any(direction):
            yaw_error = wrap_angle(math.atan2(direction[1], direction[0]) - pose.yaw)
        else:
            yaw_error = 0.0
        w = float(np.clip(HEADING_GAIN * yaw_error, -self.max_angular, self.max_angular))
        if distance < MIN_TARGET_DISTANCE:
            return np.zeros(2), w
        fraction = max(OMNI_MIN_SPEED_FRACTION, turn_speed_factor(yaw_error))
        return local / distance * speed * fraction, w

    def _normalise(self, linear: np.ndarray, angular: float) -> np.ndarray:
        """Scale m/s and rad/s to the normalised command of the drive type."""
        scaled_linear = linear / self.max_linear
        norm = float(np.linalg.norm(scaled_linear))
        if norm > 1.0:  # omni: keep the direction when the speed is clipped
            scaled_linear = scaled_linear / norm
        parts = scaled_linear[:1] if self.drive == "differential" else scaled_linear
        return np.clip(np.append(parts, angular / self.max_angular), -1.0, 1.0)

    # ----------------------------------------------------------------- driving
    def follow(
        self,
        world: BaseDriver,
        path: np.ndarray,
        max_steps: int,
        on_step: Callable[[BaseStep], bool | None] | None = None,
    ) -> FollowResult:
        """Drive ``world``'s base along waypoints ``path`` (world xy, (N, 2), start excluded).

        Stops at the end, after ``max_steps``, after 10 collisions in a row, after 30 steps
        without 1 cm of progress along the path, or when ``on_step`` (called with every
        step's :class:`BaseStep`, so a skill can update its map and rewards) returns True.
        """
        path = np.asarray(path, dtype=float).reshape(-1, 2)
        start = world.robot.pose
        if self.done(start, path):
            return FollowResult(0, 0, True, len(path) - 1, "reached", 0.0)
        # the tracked polyline begins at the robot, so vertex k is waypoint k - 1
        polyline = np.vstack([start.xy, path])
        self._tracker = tracker = PathTracker(polyline)
        steps = collisions = consecutive = since_progress = 0
        best_progress, travelled = 0.0, 0.0
        reason: StopReason = "max_steps"
        while steps < max_steps:
            if self.done(world.robot.pose, path):
                reason = "reached"
                break
            step = world.move_base(self.command(world.robot.pose, polyline))
            steps += 1
            travelled += step.moved
            collisions += step.collided
            consecutive = consecutive + 1 if step.collided else 0
            tracker.update(world.robot.pose.xy)
            if tracker.progress > best_progress + PROGRESS_EPSILON:
                best_progress, since_progress = tracker.progress, 0
            else:
                since_progress += 1
            if on_step is not None and on_step(step):
                reason = "interrupted"
                break
            if consecutive >= MAX_CONSECUTIVE_COLLISIONS:
                reason = "collisions"
                break
            if since_progress >= STALL_STEPS:
                reason = "stalled"
                break
        reached = self.done(world.robot.pose, path)
        if reached:
            reason = "reached"
        last = len(path) - 1 if reached else self._last_reached_waypoint(tracker)
        return FollowResult(steps, collisions, reached, last, reason, travelled)

    @staticmethod
    def _last_reached_waypoint(tracker: PathTracker) -> int:
        """Index of the last waypoint behind the robot's projection onto the path (-1: none).

        The tracked polyline starts at the robot's start pose, so vertex k is waypoint k - 1.
        """
        return tracker.vertices_passed() - 2
