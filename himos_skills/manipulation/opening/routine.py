"""The physical opening from start to end: its phases in order, each a module of this package.

1. Placement and reach (:mod:`.placement`, :mod:`.rehearsal`): a base pose and an arm
   configuration at the pre-grasp pose from which the whole opening works when rehearsed
   kinematically, and an OMPL RRTConnect arm path there from the tuck. Where navigation left
   the robot is tried first, then the placement's candidates, best first, those the base
   drives to; last, an omnidirectional base's SE(2)-planned way to those it does not.
2. The base moves there (collision-checked steps) and the arm follows its path.
3. Grasp (:mod:`.grasp`): straight in to the handle, the handle attached to the gripper.
4. Push or pull (:mod:`.push`): the push is rehearsed again from the grasp as it really is,
   then replayed with physics.
5. Release and retract (:mod:`.release`): let go, back off, plan back to the tuck, drive back
   to where navigation left the robot.

A room door swinging towards the robot that no pose pulls open is pulled only ajar
(``PULL_AJAR``); the result says so (``ajar``) and the skill pushes the leaf on from its
other face, from inside the room (``push=True``, the poses of ``BasePlacement.ajar_candidates``).
A door that no pose opens, not even ajar, is moved ``LOCK_PROBE`` to feel its lock: held
fast, the result says so (``held_fast``) and the skill gives it up.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Generator, Iterable, Iterator

import numpy as np

from himos_skills.manipulation.arm_planner import interpolate, plan_arm_motion
from himos_skills.manipulation.opening.geometry import grasp_geometry, push_on_pose
from himos_skills.manipulation.opening.grasp import Grasp
from himos_skills.manipulation.opening.parameters import GOAL_TOLERANCE, OpeningConfig, OpeningFailure, OpeningSteps, Reason
from himos_skills.manipulation.opening.placement import BasePlacement
from himos_skills.manipulation.opening.push import PushPull
from himos_skills.manipulation.opening.rehearsal import Rehearsal
from himos_skills.manipulation.opening.release import Release
from himos_skills.manipulation.opening.session import Increment, OpeningSession, Route
from himos_skills.sim.objects import Articulated, DoorBody
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import World

REPOSITION_RESTARTS = 32  # random IK seeds per base pose (12 left a room door to the luck of the seed: most poses got no collision-free solution)
REHEARSALS = 34  # kinematic rehearsals of the whole opening (one per collision-free pre-grasp solution) at most
# per base pose: the first pose's 24 IK restarts used to spend the whole budget, and base
# poses that put the handle where the arm can follow it (TIAGo beside a cabinet's hinge
# side) were never rehearsed
REHEARSALS_PER_POSE = 2
# ... except where navigation left the robot: a pushed room door needs depth there (which of
# many IK solutions keeps the elbow off the wall beside the doorway), a cabinet breadth
REHEARSALS_AT_START = 10
# poses the caller prefers (the approach pose navigation aimed for; driving ends up to 0.3 m
# off it, and the arc a cabinet needs from there may lie beyond the arm) get as many rehearsals
REHEARSALS_AT_PREFERRED = 4
# executions per call: a chosen pose whose execution fails (the approach or the push meets
# what the rehearsal did not) is left and the next pose is chosen and tried, as the authors
# retry a failed grasp within one action (their env.py: up to 5 tries)
EXECUTION_ATTEMPTS = 2
LOCKED_MOTION = 0.02  # rad or m: a grasped object that moved less under the push is locked or blocked (no retry helps)
# base poses still tried after one whose rehearsed push passes the accept position but stops
# short of the caller's aim (a room door's clear position): TIAGo Pro pushed two unseen bathroom
# doors to 1.20-1.32 rad from the first such pose, short of the 1.26-1.45 their doorways need,
# where other poses push them there; the short one is taken if none of these does better
SHORT_EXTRA_POSES = 4
# where a room door that swings towards the robot and that no pose pulls open is pulled to
# instead (OpeningConfig.pull_ajar), let go and pushed on from its other face by the skill:
# in unseen_02's first bathroom TIAGo Pro's base cannot back away round the hinge (0 of 99
# poses pull it open, the arm losing the handle at 0.56-0.80 rad), and from inside the room
# its leaf is pushed on from behind when ajar at 0.5 rad, not at 0.7 (docs/manipulation.md)
PULL_AJAR = 0.5  # rad
# how far a door that no pose opens (not even ajar) is moved to feel whether it is locked
# (OpeningConfig.feel_lock): a swing this short misses what the whole one hits (the base in the
# arc of unseen_07's entrance), and a locked leaf stays under LOCKED_MOTION of it
LOCK_PROBE = 0.15  # rad
# the omnidirectional base's SE(2)-planned approaches (OpeningSession.planned_legs), once every
# pose a straight, turned or routed drive reaches has failed: the free poses no drive reached go
# to the planner this many at a time, in the placement's order (one search, any of them a goal;
# unseen_06's door beside an opened drawer: about 2 700 checks to a path), in at most this many searches
PLANNED_GOALS = 8
PLANNED_APPROACHES = 2

# a chosen base pose, the poses the drive there passes (none: straight there), the arm's path
# to the pre-grasp pose from the tuck, and the rehearsed push
Choice = tuple[BasePose, tuple[BasePose, ...], np.ndarray, list[Increment]]


class PhysicalOpening:
    """One physical opening of a door, cabinet or drawer from where the robot stands."""

    def __init__(
        self,
        world: World,
        body: Articulated,
        config: OpeningConfig,
        rng: np.random.Generator,
        aim: float | None = None,
        push: bool = False,
        route: Route | None = None,
    ) -> None:
        self.session = session = OpeningSession(world, body, config, rng, aim, push, route)
        self.placement = BasePlacement(session)
        self.rehearsal = Rehearsal(session)
        self.grasp = Grasp(session)
        self.push = PushPull(session)
        self.release = Release(session)
        self.planned: list[BasePose] = []  # the poses reached only along an SE(2) path (see _reachable)
        self.reached = self.unreached = 0  # in the last choice: poses besides the start the base got to, and free ones it did not
        self.rehearsed = False  # a choice of this opening found an arm configuration in front of the handle and rehearsed from it

    def choose(
        self, pre: np.ndarray, grasp: np.ndarray, normal: np.ndarray, preferred: tuple[BasePose, ...] = (), exclude: tuple[BasePose, ...] = ()
    ) -> Choice | Reason:
        """Phase 1: the first base pose (start, ``preferred``, then the candidates) with a rehearsed opening and an arm path to it.

        Each pose gets IK restarts for the pre-grasp pose; each collision-free solution is
        rehearsed (both follow modes) until one works and OMPL finds an arm path to it, within
        ``REHEARSALS`` rehearsals in all. One that stops short of the caller's aim (past the
        accept position) is taken only if none of the next ``SHORT_EXTRA_POSES`` poses gets
        further. Poses in ``exclude`` (tried already) are skipped. The base is put back where it was.
        """
        s = self.session
        start = s.base()
        why = "no collision-free arm configuration in front of the handle"
        failure = OpeningFailure.IK_FAILURE
        budget = [REHEARSALS]
        any_rehearsed = False
        goal, increment = s.goal_and_increment()
        # a rehearsal that stops past the accept position but short of the aim is kept while
        # a few more poses are tried for one that gets there
        wanted = s.aim - GOAL_TOLERANCE * increment if s.aim is not None else -math.inf
        short: list[Choice] = []
        short_at = [0]
        travel = goal - s.body.joint_position
        arc = [pre, s.joint.move_point(grasp, travel / 2), s.joint.move_point(grasp, travel)]
        pulled_door = isinstance(s.body, DoorBody) and float((arc[-1][:2] - arc[0][:2]) @ (start.xy - arc[0][:2])) > 0.0
        pull = self.placement.pull_candidates(grasp, normal) if pulled_door else None
        # a room door's poses laid out around its handle: in front of the doorway towards the
        # hinge for a push, beyond the latch-side jamb for a pull
        anchored = side_on = None
        room_door = isinstance(s.body, DoorBody)  # the only kind the base turns on a spot for (see OpeningSession.legs_to)
        if room_door and s.push and s.body.spec.swing_side(start.xy) > 0 and s.body.spec.swing_side(push_on_pose(s.world, s.body, s.joint).xy) <= 0:
            # pulled ajar: the face to push still faces the doorway, and the push-on pose lies beyond it
            pull, anchored = None, self.placement.ajar_candidates(pre)
        elif room_door:
            anchored = self.placement.latch_side_candidates(pre, normal) if pulled_door else self.placement.push_candidates(pre, normal)
            if not pulled_door:  # and side-on, where the base can follow the handle sideways (a corridor too narrow to face the door from)
                side_on = self.placement.side_on_candidates(pre, normal)
        try:
            preferred = tuple(pose for pose in preferred if _apart(pose, start))
            ranked = self.placement.candidates(pre, arc, pull, anchored, side_on)

            def stop(i: int) -> bool:
                return budget[0] <= 0 or bool(short and i > short_at[0] + SHORT_EXTRA_POSES)

            for i, pose, legs in self._reachable(start, preferred, ranked, exclude, room_door, stop):
                rehearsed: list[Reason] = []
                plans: list[tuple[np.ndarray, list[Increment]]] = []
                allowed = REHEARSALS_AT_START if i == 0 else REHEARSALS_AT_PREFERRED if i <= len(preferred) else REHEARSALS_PER_POSE

                def accept(q: np.ndarray) -> bool:
                    if budget[0] <= 0 or len(rehearsed) >= allowed or not s.checker.valid(q):
                        return False
                    budget[0] -= 1
                    outcome = self.rehearsal.rehearse_modes(q, pre, grasp, normal)
                    if outcome is None:  # it works from there: is there an arm path to it?
                        s.restore()
                        plan = plan_arm_motion(s.checker, s.q(), q, s.config.plan_time, s.config.plan_checks)
                        if plan.found:
                            increments = list(self.rehearsal.increments)
                            if increments and increments[-1][2] < wanted:  # past the accept position, short of the aim
                                if not short or increments[-1][2] > short[0][3][-1][2]:
                                    short[:] = [(pose, legs, plan.path, increments)]
                                    short_at[0] = i
                                rehearsed.append((OpeningFailure.JOINT_LIMIT, f"the push stops at {increments[-1][2]:.2f}, short of {s.aim:.2f}"))
                                return False
                            plans.append((plan.path, increments))
                            return True
                        outcome = (OpeningFailure.NO_PLAN, f"no arm path to the pre-grasp pose ({plan.status})")
                    rehearsed.append(outcome)
                    return False

                restarts = s.config.ik_restarts if i == 0 else REPOSITION_RESTARTS
                solution = s.kinematics.solve_with_restarts(s.q(), pre, -normal, pose, s.rng, restarts, accept=accept)
                s.restore()  # accept() left its last test configuration set
                if solution.success and plans:
                    return pose, legs, plans[-1][0], plans[-1][1]
                if rehearsed:
                    any_rehearsed = True
                    failure, why = rehearsed[-1][0], rehearsed[-1][1]
                    if failure != OpeningFailure.NO_PLAN:
                        why = f"no rehearsal of the opening succeeded ({why})"
            self.rehearsed = self.rehearsed or any_rehearsed
            if short:
                return short[0]
            if not any_rehearsed and self.unreached:  # say why so few poses were tried: the rest stood out of the base's reach
                why = f"{why} from the {self.reached} poses the base drives to; {self.unreached} more stand free out of its reach"
            return failure, why
        finally:
            s.world.robot.set_pose(start)
            s.restore()

    def _reachable(
        self,
        start: BasePose,
        preferred: tuple[BasePose, ...],
        ranked: Iterable[BasePose],
        exclude: tuple[BasePose, ...],
        may_turn: bool,
        stop: Callable[[int], bool],
    ) -> Iterator[tuple[int, BasePose, tuple[BasePose, ...]]]:
        """The poses :meth:`choose` tries, in order, each with its rank and the poses the drive there passes; ``stop(rank)`` ends them.

        Where the robot stands first, then ``preferred`` and ``ranked``, those the base drives
        to (:meth:`OpeningSession.legs_to`; ``execute`` drives there) and stands free at, those
        in ``exclude`` (tried already) left out. Then, for an omnidirectional base, the free
        poses no such drive reached, ``PLANNED_GOALS`` at a time in their order, each reached
        along an SE(2) path (:meth:`OpeningSession.planned_legs`), at most
        ``PLANNED_APPROACHES`` searches. The base is left at the pose yielded.
        """
        s = self.session
        unreached: list[BasePose] = []
        self.reached = self.unreached = 0
        rank = 0
        for rank, pose in enumerate(itertools.chain((start, *preferred), ranked)):
            if stop(rank):
                return
            if any(not _apart(pose, tried) for tried in exclude):
                continue
            if rank == 0:
                yield rank, pose, ()
                continue
            s.world.robot.set_pose(start)
            s.restore()
            legs = s.legs_to(pose, may_turn=may_turn)
            if legs is None:
                if s.stands_free(pose):
                    self.unreached += 1
                    if s.planned_approaches:
                        unreached.append(pose)
                continue
            if s.try_base(pose):
                self.reached += 1
                yield rank, pose, legs
        for _ in range(PLANNED_APPROACHES):
            rank += 1
            if not unreached or stop(rank):
                return
            s.world.robot.set_pose(start)
            s.restore()
            planned = s.planned_legs(unreached[:PLANNED_GOALS])
            if planned is None:
                return  # a search that found no way to the best of them finds none to the rest either, as a rule; it cost its whole budget
            pose, legs = planned
            unreached.remove(pose)
            if s.try_base(pose):
                self.planned.append(pose)
                self.reached += 1
                self.unreached -= 1
                yield rank, pose, legs

    def run(self, preferred: tuple[BasePose, ...] = ()) -> OpeningSteps:
        """All phases; a failed execution is retried once from the next pose (see ``EXECUTION_ATTEMPTS``).

        Closed part-way (the episode ended while the arm held the handle), it lets go: the grasp
        constraint outlived an episode cut short mid-pull, the pooled cabinet stayed tethered to
        where the gripper had been, and in the next episode that placed it its door stopped at
        0.68 rad three times (HIMOS, unseen_07, k = 2 after k = 1; run alone, it opened).
        """
        try:
            return (yield from self._phases(preferred))
        finally:
            if self.session.constraint is not None:
                self.release.release()

    def _phases(self, preferred: tuple[BasePose, ...]) -> OpeningSteps:
        s = self.session
        s.start = s.base()
        tried: list[BasePose] = []
        failed: Reason | None = None
        for attempt in range(EXECUTION_ATTEMPTS):
            # the handle as it is now: a failed push may have moved the object part of the way
            s.normal_joint = s.body.joint_position
            grasp, normal = grasp_geometry(s.world, s.body, s.joint, push=s.push)
            pre = grasp + normal * s.config.pregrasp_distance
            chosen = self.choose(pre, grasp, normal, preferred, tuple(tried))
            if isinstance(chosen[0], OpeningFailure) and s.config.other_arms:
                chosen = self._with_another_arm(chosen, pre, grasp, normal, preferred, tuple(tried))
            if isinstance(chosen[0], OpeningFailure) and failed is None and self._may_pull_ajar(grasp):
                if s.body.joint_position >= PULL_AJAR - s.config.door_increment:  # ajar already (an earlier call's push-on failed)
                    return s.result(None, f"ajar at {s.body.joint_position:.2f}: no pose pulls it open, its other face is pushed next", ajar=True)
                s.ajar, s.aim = PULL_AJAR, None  # the push-on from the other face takes it on to the caller's aim
                ajar = self.choose(pre, grasp, normal, preferred, tuple(tried))
                chosen = (chosen[0], f"{chosen[1]}; not even ajar ({ajar[1]})") if isinstance(ajar[0], OpeningFailure) else ajar  # type: ignore[assignment]
            if isinstance(chosen[0], OpeningFailure) and failed is None and self._may_feel_the_lock():
                s.ajar, s.aim = s.body.joint_position + LOCK_PROBE, None
                probe = self.choose(pre, grasp, normal, preferred, tuple(tried))
                if isinstance(probe[0], OpeningFailure):
                    return s.result(chosen[0], f"{chosen[1]}; no pose moves it even {LOCK_PROBE:.2f} rad to feel whether it is locked")  # type: ignore[arg-type]
                s.probing, chosen = chosen, probe  # type: ignore[assignment]
            if isinstance(chosen[0], OpeningFailure):
                if failed is not None:  # the first execution's failure says more than "nothing else worked"
                    return s.result(failed[0], f"{failed[1]}; from no other pose either ({chosen[1]})")
                return s.result(*chosen)  # type: ignore[arg-type]
            tried.append(chosen[0])  # type: ignore[arg-type]
            last = attempt == EXECUTION_ATTEMPTS - 1
            failed = yield from self.execute(chosen, pre, grasp, normal)  # type: ignore[arg-type]
            if failed is None:
                break
            moved = abs(s.body.joint_position - s.normal_joint)
            retract = yield from self.release.fail_and_retract(*failed)
            if failed[0] == OpeningFailure.LOST_GRASP and moved < LOCKED_MOTION:
                return dataclasses.replace(retract, held_fast=True)  # locked or blocked (it did not move): no retry
            if last or s.out_of_time or not retract.arm_tucked:
                return retract  # out of time, or the arm stuck out: no retry
            s.checker.ignored.clear()
            s.checker.ignore_padding = False  # the next choice plans with the hand's padding, as the first did
        # 5. back off and go back to the rest configuration
        retracted = yield from self.release.retract()
        if retracted is not None:
            return s.result(*retracted)
        yield from self.release.return_to_start()
        if s.probing is not None:  # it moved: not locked, and still no pose opens it
            return s.result(s.probing[0], f"not locked (it moved to {s.body.joint_position:.2f}), but {s.probing[1]}")
        if s.ajar is not None and s.body.joint_position >= s.accept_position():
            return s.result(None, f"pulled ajar to {s.body.joint_position:.2f}: no pose pulls it open, its other face is pushed next", ajar=True)
        if not s.body.is_open:
            return s.result(OpeningFailure.JOINT_LIMIT, f"the object stopped at {s.body.joint_position:.2f}, short of {s.body.open_threshold:.2f}")
        return s.result(None, f"opened to {s.body.joint_position:.2f}")

    def _with_another_arm(
        self, chosen: Reason, pre: np.ndarray, grasp: np.ndarray, normal: np.ndarray, preferred: tuple[BasePose, ...], exclude: tuple[BasePose, ...]
    ) -> Choice | Reason:
        """Phase 1 again with each of the robot's other arms, where the arm in use found no pose: the first choice any finds, else ``chosen`` (the arm in use kept).

        The arm is chosen before the push is rehearsed, so a robot with one arm opens as
        before. Each arm's search starts with the arm in its tuck, as the first did.
        """
        s = self.session
        first = s.kinematics.arm
        for arm in s.world.robot.spec.arms:
            if arm == first:
                continue
            s.use_arm(arm)
            other = self.choose(pre, grasp, normal, preferred, exclude)
            if not isinstance(other[0], OpeningFailure):
                return other
        s.use_arm(first)
        return chosen

    def _may_pull_ajar(self, grasp: np.ndarray) -> bool:
        """Whether a failed choice is tried again as a pull to ``PULL_AJAR`` (or, ajar already, left to the push-on): a room door whose handle comes towards the robot."""
        s = self.session
        if not (s.config.pull_ajar and isinstance(s.body, DoorBody) and not s.push and s.ajar is None):
            return False
        towards = s.joint.move_point(grasp, s.config.door_increment)[:2] - grasp[:2]
        return float(towards @ (s.start.xy - grasp[:2])) > 0.0

    def _may_feel_the_lock(self) -> bool:
        """Whether a door that no pose opens is moved ``LOCK_PROBE`` to feel its lock (``OpeningConfig.feel_lock``).

        Only a door never seen to move (an opened one is not locked), and only where some
        choice found an arm configuration in front of the handle and its rehearsed swing
        failed: where none stands in front of the handle at all, a shorter swing needs one too.
        """
        s = self.session
        return s.config.feel_lock and isinstance(s.body, DoorBody) and not s.push and abs(s.body.joint_position) < LOCKED_MOTION and self.rehearsed

    def execute(self, chosen: Choice, pre: np.ndarray, grasp: np.ndarray, normal: np.ndarray) -> Generator[float, None, Reason | None]:
        """Phases 2-4 from a chosen pose: go there, reach, grasp, push or pull. None if the push ended with the object open."""
        s = self.session
        goal, legs, path, s.motion = chosen
        s.trail = []  # the arm is tucked here: the way back starts now
        s.turns_back = bool(legs) and isinstance(s.body, DoorBody)
        s.planned_back = goal in self.planned  # the way there was planned in SE(2): the way back may be too
        # 2. the base to the chosen pose, the arm along its path to the pre-grasp pose
        if goal != s.base():
            moved = yield from s.drive_base(goal, legs)
            if not moved:
                return (OpeningFailure.COLLISION, "the base could not move to where the arm reaches the handle")
        for q in interpolate(path)[1:]:
            s.execute(q)
            yield from s.tick()
        # 3. straight in to the handle and grasp it
        failed = yield from self.grasp.approach(pre, grasp, normal)
        if failed is not None:
            return failed
        self.grasp.attach()
        # 4. the push is rehearsed again from the grasp as it really is: the base's drive and the
        # approach can nudge the object (a cabinet door a few degrees), and the replay of a
        # push rehearsed from a different handle position drags it the wrong way
        # (if that rehearsal fails, the one from the plan is replayed all the same)
        if self.rehearsal.rehearse(None, pre, grasp, normal) is None:
            s.motion = list(self.rehearsal.increments)
        self.grasp.free_the_moving_part()
        yield from s.tick()
        failed = yield from self.push.run()
        self.release.release()
        if failed is not None and not s.body.is_open:
            return failed
        return None


def _apart(a: BasePose, b: BasePose) -> bool:
    """Whether two base poses differ (by more than 5 cm or 0.1 rad): the same pose is not tried twice."""
    return float(np.linalg.norm(a.xy - b.xy)) > 0.05 or abs(math.remainder(a.yaw - b.yaw, math.tau)) > 0.1
