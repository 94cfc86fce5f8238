"""Placement: the base poses an opening is tried from, best first.

Where navigation leaves the robot is rarely where the arm can follow the handle over the whole
arc; these are the other poses the rehearsal (:mod:`.rehearsal`) tries, ranked so that the
ones that usually work come early: poses anchored on the handle for a room door pulled towards
the robot, hinge-side sidesteps for other pulled hinged parts, and poses from which the handle
(and its arc) lie where the arm reaches best.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable, Iterator

import numpy as np

from himos_skills.manipulation.opening.session import OpeningSession
from himos_skills.sim.apartment import Door
from himos_skills.sim.objects import DoorBody
from himos_skills.sim.robot import BasePose

REPOSITION_BACK = 0.4  # m the base may back off along its heading to reach the pre-grasp pose
REPOSITION_FORWARD = 0.2  # m it may drive forward for it
REPOSITION_TURNS = (0.0, -0.25, 0.25, -0.5, 0.5)  # rad it may turn on the spot for it
REPOSITION_TURN_COST = 0.6  # m of travel one radian of turning counts as when ranking base poses
REPOSITION_MIN_REACH, REPOSITION_MAX_REACH = 0.35, 0.75  # m shoulder-to-pre-grasp distances worth trying
SWEET_REACH = 0.6  # m straight ahead of the shoulder where both arms reach a handle most easily
REPOSITION_SPOT_WEIGHT = 1.0  # m of travel that one metre between the point and that spot counts as
# base poses tried at most: with 20, TIAGo pushed a room door from the pose navigation
# delivers (its hand at the fingers' rest, as every episode now starts) only where the IK seeds
# were lucky; 40 found a pose for those seeds too (a failing attempt takes ~10 s instead of ~3)
REPOSITION_CANDIDATES = 40
REPOSITION_LATERAL = (0.0, -0.1, 0.1, -0.2, 0.2, -0.3, 0.3, -0.4, 0.4, -0.5, 0.5)  # m sideways (the differential base turns, drives and turns back)
ARC_TRAVEL_WEIGHT = 0.3  # of the travel in the ranking by the handle's arc: where the whole arc is comfortable is worth a longer move
HINGE_SIDESTEP = 0.3  # m towards a hinged part's hinge that the hinge ranking prefers (see BasePlacement.candidates)
HINGE_FORWARD = 0.1  # m forward along the heading that it prefers with it
# A room door that swings towards the robot: navigation leaves it 1.35 m from the doorway,
# clear of the leaf's sweep and out of the arm's reach. A grid of base poses in front of the
# doorway, rehearsed (docs/dev/physical_door_opening.md, third round), showed that both robots
# pull the leaf open from 0.65-0.95 m in front of the handle and 0.2-0.6 m towards the hinge,
# the base backing away round the hinge as the leaf comes (the "turn" follow mode); TIAGo
# best when also turned a little away from the hinge. Those poses are anchored on the handle:
PULL_STANDOFFS = (0.8, 0.7, 0.9)  # m from the grasp point out along the handle's normal, in order of preference
PULL_HINGE_OFFSETS = (0.4, 0.3, 0.5, 0.2)  # m from the grasp point towards the hinge
PULL_TURNS = (0.0, 0.35, -0.35)  # rad the base's heading turns away from the hinge (from facing the leaf)
# A room door pushed away from the robot: navigation stops in front of the doorway's centre, and
# in a corridor the handle can lie well to the side of the arm (TIAGo's arm is on its right: a
# handle 0.3 m to its left, beside the latch-side jamb of a door in a 1 m corridor, was out of
# every collision-free IK solution's reach from the arrival pose and every move near it,
# unseen_07). These poses are laid out around the handle instead: the pre-grasp point at one of
# PUSH_REACHES from the shoulder, at one of PUSH_BEARINGS off its straight ahead, the heading
# turned by one of PUSH_TURNS from facing the leaf, ranked by how far that is from the arm's
# sweet spot and from where the robot stands (PUSH_*_COST), and by how far the base stands from
# PUSH_HINGE_SIDE: in front of the doorway, that far from its centre towards the hinge. Over a
# grid of 187-307 free poses in front of each of three corridor doors (unseen_02, _06, _07) the
# pushes that worked stood there (0.2-0.3 m towards the hinge: 86 of 105 poses opened; the
# other 694 poses 63): the handle then swings across the front of the arm and the base follows
# it straight in. Ranked without it, the first 5 of the PUSH_* poses held 0-1 that opened, with it 5
PUSH_HINGE_SIDE = 0.3  # m from the doorway's centre towards the hinge
DOORWAY_SIDE_COST = 1.0  # m of ranking cost per metre off that line (a closed door; not the push-on)
# The same grid around the handle of a closed door pulled towards the robot (three doors, in a
# corridor and two bathrooms, where the handle-anchored PULL_* poses in the leaf's sweep failed):
# the pulls that worked stood beyond the latch-side jamb, 0.5-0.9 m from the doorway's centre
# (131 of 330 poses opened; the other poses 0 of 312 in the corridor and the first bathroom, 53
# of 223 in the second), the base backing away along the wall while the leaf comes round, out
# of its sweep; the first 5 ranked with it held 4-5 that opened, without it 1-5
PULL_LATCH_SIDE = -0.7  # m from the doorway's centre towards the hinge (negative: beyond the latch)
PUSH_REACHES = (0.55, 0.45, 0.65, 0.4, 0.7)  # m, shoulder to pre-grasp point (horizontal)
PUSH_BEARINGS = (0.0, 0.25, -0.25, 0.5, -0.5)  # rad of the pre-grasp point off the shoulder's straight ahead
PUSH_TURNS = (0.0, 0.3, -0.3, 0.6, -0.6)  # rad the base's heading turns from facing the leaf
PUSH_BEARING_COST = 0.3  # m of ranking cost per radian of bearing
PUSH_TURN_COST = 0.15  # m per radian the heading turns from facing the leaf
PUSH_TRAVEL_COST = 0.3  # per metre and radian of the move from where the robot stands
# Side-on pushes. In a corridor 1 m wide, TIAGo Pro's 0.77 m long base facing a door stands
# with its front 0.14 m from the leaf and the arm cannot fold its hand in front of the handle
# (unseen_07: 0 of 23 free poses facing the door opened it; the robot stands there only when
# navigation leaves it facing along the corridor anyway). A wider grid of poses around the
# handle (headings turned up to 1.8 rad from facing the leaf, bearings up to 1.75 rad;
# benchmarks/door_pose_grid.py) found the pushes that work stand side-on, the door on the
# arm's side: 13 of 211 free poses at unseen_07's corridor door, 71 of 392 at unseen_03's,
# 63 of those 71 turned 1.2-1.8 rad, the handle 0-0.75 rad behind the shoulder's straight
# ahead. The omnidirectional base follows the handle in by stepping sideways into the
# doorway; the differential one cannot, and does not get these poses.
SIDE_ON_TURNS = (1.5, 1.2, 1.8)  # rad the heading turns from facing the leaf, towards the arm's side
SIDE_ON_BEARINGS = (-0.25, 0.0, -0.5, -0.75)  # rad of the pre-grasp point off the shoulder's straight ahead, towards the arm's side
SIDE_ON_TURN, SIDE_ON_BEARING = 1.5, -0.25  # the middle of what worked, where the ranking's turn and bearing costs start
# of them tried at most, on top of REPOSITION_CANDIDATES (interleaved with them, first): in
# place of some of those, a door that opened from a pose near the arrival pose no longer did
AROUND_HANDLE_CANDIDATES = 20
# A room door pulled ajar (routine.PULL_AJAR) and pushed on from inside the room it swings
# into: the leaf's other face still faces the doorway, and every pose facing that face stands
# beyond it. The pose that works stands beyond the latch-side jamb and faces along the wall
# towards the hinge, the handle ahead on the arm's side (unseen_02's first bathroom, TIAGo Pro:
# 1 of 155 poses of a 0.2 m grid with 8 headings around it, at 0.4 m from the wall and the jamb)
AJAR_TURNS = (0.0, 0.3, -0.3, 0.6, -0.6)  # rad the heading turns from facing along the wall towards the hinge
SIDESTEP_COST = 0.15  # m of travel that the differential base's turn-drive-turn manoeuvre counts as, besides its length


def pose_around_handle(point: np.ndarray, facing: float, shoulder: np.ndarray, reach: float, bearing: float, turn: float) -> tuple[np.ndarray, float]:
    """The base position and heading from which ``point`` lies ``reach`` from the shoulder, ``bearing`` off its straight ahead.

    ``facing`` is the heading towards the leaf, turned by ``turn``; ``shoulder`` the
    shoulder's (x, y) in the base frame (``ArmKinematics.shoulder`` at the origin).
    """
    yaw = facing + turn
    c, s = math.cos(yaw), math.sin(yaw)
    mount = np.array([c * shoulder[0] - s * shoulder[1], s * shoulder[0] + c * shoulder[1]])
    return point[:2] - reach * np.array([math.cos(yaw + bearing), math.sin(yaw + bearing)]) - mount, yaw


class FreePoses:
    """Ranked base poses, those where the robot stands in collision left out, each checked only when it is reached.

    A door's ranking holds 60-125 poses and the opening usually works from one of the first
    few: checking them all up front cost over a thousand PyBullet checks an episode (about 1 s
    of an episode's 21 s of openings, TIAGo Pro, unseen_03, k = 3). A pose is checked once; the
    order and the poses are those of checking every pose first (the check depends on the pose
    and the arm's configuration alone, which choosing a pose does not change).
    """

    def __init__(self, ranked: Iterable[BasePose], free: Callable[[BasePose], bool]) -> None:
        self._pending = iter(ranked)
        self._free = free
        self._found: list[BasePose] = []

    def _reach(self, count: int | None) -> None:
        """Check poses until ``count`` free ones are known (all of them for None)."""
        while count is None or len(self._found) < count:
            pose = next(self._pending, None)
            if pose is None:
                return
            if self._free(pose):
                self._found.append(pose)

    def __iter__(self) -> Iterator[BasePose]:
        index = 0
        while True:
            self._reach(index + 1)
            if index >= len(self._found):
                return
            yield self._found[index]
            index += 1

    def __getitem__(self, index: int | slice) -> BasePose | list[BasePose]:
        if isinstance(index, slice):
            self._reach(None if index.stop is None or index.stop < 0 else index.stop)
        else:
            self._reach(None if index < 0 else index + 1)
        return self._found[index]

    def __len__(self) -> int:
        self._reach(None)
        return len(self._found)

    def __bool__(self) -> bool:
        self._reach(1)
        return bool(self._found)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, FreePoses):
            return list(self) == list(other)
        return isinstance(other, list) and list(self) == other

    __hash__ = None  # type: ignore[assignment]


def towards_hinge(door: Door, xy: np.ndarray) -> float:
    """How far ``xy`` lies from the doorway's centre along it, towards the hinge (negative: towards the latch)."""
    direction = np.asarray(door.hinge, dtype=float) - np.asarray(door.latch, dtype=float)
    direction /= float(np.linalg.norm(direction))
    return float((xy - np.asarray(door.center, dtype=float)) @ direction)


class BasePlacement:
    """Candidate base poses for one opening (collision checks are the caller's)."""

    def __init__(self, session: OpeningSession) -> None:
        self.session = session

    def pull_candidates(self, grasp: np.ndarray, normal: np.ndarray) -> list[BasePose]:
        """Base poses anchored on the handle from which a room door that swings towards the robot can be pulled open.

        Navigation stops 1.35 m from the doorway on the swing side, where the arm cannot
        reach the handle and the usual base moves (at most 0.2 m forward) do not bring it
        there. From ``PULL_STANDOFFS`` in front of the handle and ``PULL_HINGE_OFFSETS``
        towards the hinge the base starts inside the leaf's sweep, which the rehearsal checks:
        it backs away around the hinge while the leaf comes. Ordered by preference, standoff
        first varying slowest; poses in collision are left to the caller's check.
        """
        origin, _ = self.session.joint.frame()
        towards_hinge = origin[:2] - grasp[:2]
        towards_hinge -= normal[:2] * float(towards_hinge @ normal[:2])  # along the closed leaf's face
        towards_hinge /= max(1e-9, float(np.linalg.norm(towards_hinge)))
        facing = math.atan2(-normal[1], -normal[0])
        # +1 where turning the heading counter-clockwise turns it towards the hinge
        hinge_turn = float(np.sign(-normal[0] * towards_hinge[1] + normal[1] * towards_hinge[0]))
        candidates = []
        for standoff, offset, turn in itertools.product(PULL_STANDOFFS, PULL_HINGE_OFFSETS, PULL_TURNS):
            xy = grasp[:2] + standoff * normal[:2] + offset * towards_hinge
            candidates.append(BasePose(float(xy[0]), float(xy[1]), facing - hinge_turn * turn))
        return candidates

    def push_candidates(self, point: np.ndarray, normal: np.ndarray) -> FreePoses:
        """Base poses around the handle from which a room door that swings away can be pushed, best first (see :meth:`around_handle`)."""
        return FreePoses(self.around_handle(point, normal, PUSH_HINGE_SIDE), self.session.stands_free)

    def side_on_candidates(self, point: np.ndarray, normal: np.ndarray) -> FreePoses:
        """Base poses side-on to a room door, its handle on the arm's side, for an omnidirectional base's push; none for a differential one (or without ``OpeningConfig.corridor_moves``).

        Ranked as :meth:`around_handle` ranks, the turn and bearing costs counted from the
        middle of the side-on poses that worked (``SIDE_ON_TURN``, ``SIDE_ON_BEARING``).
        """
        if not self.session.corridor_moves:
            return FreePoses((), self.session.stands_free)
        shoulder = self.session.kinematics.shoulder(BasePose(0.0, 0.0, 0.0))[:2]
        arm_side = -1.0 if shoulder[1] > 0 else 1.0  # turning counter-clockwise puts the leaf on the robot's right
        turns = tuple(arm_side * turn for turn in SIDE_ON_TURNS)
        bearings = tuple(arm_side * bearing for bearing in SIDE_ON_BEARINGS)
        return FreePoses(self.around_handle(point, normal, PUSH_HINGE_SIDE, turns, bearings, (arm_side * SIDE_ON_TURN, arm_side * SIDE_ON_BEARING)), self.session.stands_free)

    def latch_side_candidates(self, point: np.ndarray, normal: np.ndarray) -> FreePoses:
        """Base poses around the handle, beyond the latch-side jamb, from which a closed room door that swings towards the robot can be pulled."""
        return FreePoses(self.around_handle(point, normal, PULL_LATCH_SIDE), self.session.stands_free)

    def ajar_candidates(self, point: np.ndarray) -> FreePoses:
        """Base poses from which a room door's leaf, pulled ajar, is pushed on from inside the room it swings into.

        Laid out around the handle as :meth:`around_handle` lays them out, but facing along the
        doorway's wall towards the hinge instead of facing the leaf, and only those on the
        robot's side of the wall (see ``AJAR_TURNS``).
        """
        session = self.session
        door = session.body.spec
        towards_latch = np.asarray(door.latch, dtype=float) - np.asarray(door.hinge, dtype=float)
        towards_latch /= float(np.linalg.norm(towards_latch))
        side = door.swing_side(session.base().xy)
        ranked = self.around_handle(point, np.array([towards_latch[0], towards_latch[1], 0.0]), 0.0, AJAR_TURNS)
        return FreePoses((c for c in ranked if door.swing_side(c.xy) * side > 0.0), session.stands_free)

    def around_handle(
        self,
        point: np.ndarray,
        normal: np.ndarray,
        side: float,
        turns: tuple[float, ...] = PUSH_TURNS,
        bearings: tuple[float, ...] = PUSH_BEARINGS,
        centre: tuple[float, float] = (0.0, 0.0),
    ) -> list[BasePose]:
        """Base poses laid out around a room door's handle, best first.

        The pre-grasp ``point`` lies at one of ``PUSH_REACHES`` from the shoulder and one of
        ``PUSH_BEARINGS`` off its straight ahead, the heading turned by one of ``PUSH_TURNS``
        from facing the leaf; ranked by the distance from the comfortable reach
        (``SWEET_REACH``), the bearing, the turn, the move from where the robot stands and,
        for a closed door, how far the base stands from the line ``side`` metres from the
        doorway's centre towards the hinge (``PUSH_HINGE_SIDE`` for a push, ``PULL_LATCH_SIDE``
        for a pull: where the openings of a grid of poses around three doors worked). ``turns`` and ``bearings`` replace the
        ``PUSH_*`` ones, their costs counted from ``centre`` (turn, bearing) instead of zero
        (:meth:`side_on_candidates`). The callers wrap the ranking in :class:`FreePoses`, which
        leaves out the poses where the robot stands in collision (in a corridor most), checking
        each when it is first read; the opening tries a limited number.
        """
        session = self.session
        pose = session.base()
        shoulder = session.kinematics.shoulder(BasePose(0.0, 0.0, 0.0))[:2]
        facing = math.atan2(-normal[1], -normal[0])
        door = session.body.spec if isinstance(session.body, DoorBody) and not session.push else None
        scored = []
        for reach, bearing, turn in itertools.product(PUSH_REACHES, bearings, turns):
            xy, yaw = pose_around_handle(point, facing, shoulder, reach, bearing, turn)
            turned = math.remainder(yaw - pose.yaw, math.tau)
            travel = float(np.linalg.norm(xy - pose.xy)) + REPOSITION_TURN_COST * abs(turned)
            cost = abs(reach - SWEET_REACH) + PUSH_BEARING_COST * abs(bearing - centre[1]) + PUSH_TURN_COST * abs(turn - centre[0]) + PUSH_TRAVEL_COST * travel
            if door is not None:
                cost += DOORWAY_SIDE_COST * abs(towards_hinge(door, xy) - side)
            scored.append((cost, BasePose(float(xy[0]), float(xy[1]), pose.yaw + turned)))
        return [candidate for _, candidate in sorted(scored, key=lambda item: item[0])]

    def candidates(
        self,
        point: np.ndarray,
        arc: list[np.ndarray],
        pull: list[BasePose] | None = None,
        anchored: FreePoses | list[BasePose] | None = None,
        side_on: FreePoses | list[BasePose] | None = None,
    ) -> Iterator[BasePose]:
        """Base poses near the current one from which ``point`` lies in a comfortable reach, nearest first.

        The differential TIAGo drives along its heading, turns on the spot, and steps
        sideways by turning, driving and turning back; the omnidirectional TIAGo Pro steps
        sideways directly. A handle well to the side of the arm, or too close to the shoulder
        for the gripper to point at it, needs such a move. Up to three rankings are
        interleaved: for a hinged part that is pulled by a sidestep of about ``HINGE_SIDESTEP`` towards the
        hinge and ``HINGE_FORWARD`` ahead, by the pre-grasp point alone, and by the whole
        ``arc`` the handle will travel (pre-grasp, mid-way, open). A cabinet door's handle swings towards the
        robot's side, where TIAGo's shoulder meets its torso column; TIAGo follows it only
        from a pose 0.1-0.5 m towards the hinge (a grid of base poses, rehearsed: see
        docs/dev/physical_door_opening.md), which neither reach-based ranking ever reaches.
        ``pull`` and ``anchored`` are handle-anchored poses for a room door (:meth:`pull_candidates`;
        :meth:`push_candidates` or :meth:`latch_side_candidates`), interleaved first (``pull`` before ``anchored``);
        ``side_on`` (:meth:`side_on_candidates`) is interleaved right after ``anchored``.
        The rankings are made now (from where the base stands now); the poses come one at a
        time, so that the free-standing checks of ``anchored`` and ``side_on`` are made only for
        the poses the caller reaches.
        """
        session = self.session
        pose = session.base()
        heading = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
        side = np.array([-heading[1], heading[0]])
        differential = session.world.robot.spec.drive == "differential"
        hinge_side = 0.0
        pulled = float((arc[-1][:2] - arc[0][:2]) @ (pose.xy - arc[0][:2])) > 0.0  # the handle comes towards the robot
        if session.joint.revolute and pulled:
            origin, _ = session.joint.frame()
            hinge_side = float(np.sign((origin[:2] - pose.xy) @ side))
        scored = []
        for along in np.arange(-REPOSITION_BACK, REPOSITION_FORWARD + 1e-9, session.config.base_step):
            for across in REPOSITION_LATERAL:
                for turn in REPOSITION_TURNS:
                    if abs(along) < 1e-9 and across == 0.0 and turn == 0.0:
                        continue
                    xy = pose.xy + along * heading + across * side
                    candidate = BasePose(float(xy[0]), float(xy[1]), pose.yaw + turn)
                    shoulder = session.kinematics.shoulder(candidate)[:2]
                    reach = float(np.linalg.norm(point[:2] - shoulder))
                    if not REPOSITION_MIN_REACH <= reach <= REPOSITION_MAX_REACH:
                        continue
                    # the arm reaches best straight ahead of its shoulder: rank by how far the
                    # point lies from there, plus what the move costs
                    ahead = np.array([math.cos(candidate.yaw), math.sin(candidate.yaw)])
                    spot = shoulder + SWEET_REACH * ahead
                    off_spot = float(np.linalg.norm(point[:2] - spot))
                    off_arc = float(np.mean([np.linalg.norm(a[:2] - spot) for a in arc]))
                    travel = abs(along) + abs(across) + REPOSITION_TURN_COST * abs(turn) + (SIDESTEP_COST if differential and across else 0.0)
                    sidestep = (
                        abs(across * hinge_side - HINGE_SIDESTEP) + abs(along - HINGE_FORWARD) + REPOSITION_TURN_COST * abs(turn) if across * hinge_side > 0 else math.inf
                    )
                    scored.append((travel + REPOSITION_SPOT_WEIGHT * off_spot, ARC_TRAVEL_WEIGHT * travel + REPOSITION_SPOT_WEIGHT * off_arc, sidestep, candidate))
        by_point = [c for *_, c in sorted(scored, key=lambda item: item[0])]
        by_arc = [c for *_, c in sorted(scored, key=lambda item: item[1])]
        by_hinge = [c for *_, s, c in sorted(scored, key=lambda item: item[2]) if s < math.inf]
        # a pulled hinged part's hinge-side poses first: from the pose navigation delivers, the
        # reach-based rankings' best poses fail the same way the start pose did (a pushed room
        # door has no hinge ranking: its base has to follow it through the doorway instead)
        # a room door pulled towards the robot: the handle-anchored poses (``pull``) stand in
        # for the hinge ranking, which steps sideways from where navigation left the robot; a
        # room door gets its poses laid out around the handle (``anchored``) on top, first for a
        # push, after ``pull`` for a pull: where a pose in the leaf's sweep works it costs about
        # 40 ticks fewer than one beyond the latch (median 144 against 183 over the unseen homes'
        # pulled doors in the door benchmark, the same 18 of 21 opened)
        return self._interleaved(pull, anchored or [], side_on or [], by_hinge, by_point, by_arc)

    @staticmethod
    def _interleaved(
        pull: list[BasePose] | None,
        anchored: FreePoses | list[BasePose],
        side_on: FreePoses | list[BasePose],
        by_hinge: list[BasePose],
        by_point: list[BasePose],
        by_arc: list[BasePose],
    ) -> Iterator[BasePose]:
        """The rankings taken in turn, each pose once, at most ``REPOSITION_CANDIDATES`` plus the handle-anchored ones."""
        firsts = [itertools.islice(iter(ranking), AROUND_HANDLE_CANDIDATES) for ranking in (anchored, side_on)]
        rankings = (pull, *firsts, by_point, by_arc) if pull else (*firsts, by_hinge, by_point, by_arc)
        chosen: list[BasePose] = []
        limit = None  # known once it matters: how many of the handle-anchored poses stand free (a full check of both)
        for ranks in itertools.zip_longest(*rankings):
            for candidate in ranks:
                if candidate is None or candidate in chosen:
                    continue
                if len(chosen) >= REPOSITION_CANDIDATES and limit is None:
                    limit = REPOSITION_CANDIDATES + min(len(anchored), AROUND_HANDLE_CANDIDATES) + min(len(side_on), AROUND_HANDLE_CANDIDATES)
                if limit is not None and len(chosen) >= limit:
                    continue
                chosen.append(candidate)
                yield candidate
