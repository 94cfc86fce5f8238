"""Reach: the whole approach and push or pull, played through kinematically before the arm moves.

Which IK solution the pre-grasp gets (elbow up or down, wrist turned) decides whether the arm
can follow the handle over the whole arc or runs into a joint limit or a jamb halfway; trying
it first costs a few hundred IK solves (pinocchio) and no physics. The rehearsal sets the
object's joint, not physics, and leaves the increments it went through for the push
(:mod:`.push`) to replay. The base keeps pace with the handle: along its heading (or
sideways too for TIAGo Pro), turning with a hinged part's arc, with small corrections where
the arm cannot reach.
"""

from __future__ import annotations

import math

import numpy as np

from himos_skills.manipulation.kinematics import IKResult
from himos_skills.manipulation.opening.geometry import part_frame
from himos_skills.manipulation.opening.parameters import APPROACH_STEP, FOLLOW_MODES, GOAL_TOLERANCE, WRIST_MODES, OpeningFailure, Reason
from himos_skills.manipulation.opening.session import Increment, OpeningSession
from himos_skills.sim.robot import BasePose

COMFORT_REACH = 0.55  # m, horizontal shoulder-to-grasp distance the base moves towards
MAX_REACH = 0.80  # m, horizontal shoulder-to-grasp distance beyond which the base must follow
FOLLOW_GAIN = 1.0  # of the handle's motion per increment that the base follows
MAX_FOLLOW_TURN = 0.2  # rad the base may turn per increment when it turns with the handle


class Rehearsal:
    """Kinematic rehearsals of one opening; ``increments`` holds the last one's push."""

    def __init__(self, session: OpeningSession) -> None:
        self.session = session
        self.follow_mode = FOLLOW_MODES[0]
        self.wrist_mode = WRIST_MODES[0]
        self.increments: list[Increment] = []

    # ----------------------------------------------------------------- base moves while following
    def base_correction(self, point: np.ndarray) -> BasePose | None:
        """A base pose ``base_step`` closer to a comfortable reach of ``point`` (None if no move helps)."""
        s = self.session
        pose = s.base()
        shoulder = s.kinematics.shoulder(pose)
        offset = point[:2] - shoulder[:2]
        distance = float(np.linalg.norm(offset))
        if distance < 1e-6:
            return None
        move = offset / distance * (distance - COMFORT_REACH)
        if s.world.robot.spec.drive == "differential":
            heading = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
            move = heading * float(move @ heading)
        length = float(np.linalg.norm(move))
        if length < 1e-3:
            return None
        move *= min(1.0, s.config.base_step / length)
        return BasePose(pose.x + float(move[0]), pose.y + float(move[1]), pose.yaw)

    def follow_move(self, displacement: np.ndarray) -> BasePose | None:
        """The base pose that moves with the handle by ``displacement`` (along the heading only for a differential base).

        Keeping pace with the handle keeps the arm near the configuration it grasped with,
        so the warm-started IK of the next increment stays close and clear of the jambs.
        """
        s = self.session
        pose = s.base()
        move = np.asarray(displacement[:2], dtype=float) * FOLLOW_GAIN
        if s.world.robot.spec.drive == "differential":
            heading = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
            move = heading * float(move @ heading)
        if float(np.linalg.norm(move)) < 1e-4:
            return None
        return BasePose(pose.x + float(move[0]), pose.y + float(move[1]), pose.yaw)

    def turning_move(self, handle: np.ndarray, target: np.ndarray, delta: float) -> BasePose | None:
        """The base pose that carries the handle with it: the handle keeps its place in the robot's frame.

        The handle of a hinged part swings around the hinge; followed along the heading only,
        it ends up beside the robot, where TIAGo's shoulder meets its torso column (cabinets)
        or its elbow the wall beside a doorway. Turning with the arc keeps it in front.
        The omnidirectional base turns by the part's own rotation and translates so the
        handle stays put; the differential one turns on the spot and then drives along its
        new heading (two unknowns, two equations: distance and bearing of the target).
        None if no such move exists or it turns more than ``MAX_FOLLOW_TURN``.
        """
        s = self.session
        pose = s.base()
        heading = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
        side = np.array([-heading[1], heading[0]])
        offset = handle[:2] - pose.xy
        local = np.array([float(offset @ heading), float(offset @ side)])  # the handle in the robot's frame
        if s.world.robot.spec.drive == "differential":
            to_target = target[:2] - pose.xy
            distance_sq = float(to_target @ to_target)
            if distance_sq < local[1] ** 2:
                return None
            root = math.sqrt(distance_sq - local[1] ** 2)
            drive = min((-local[0] + root, -local[0] - root), key=abs)
            yaw = math.atan2(to_target[1], to_target[0]) - math.atan2(local[1], drive + local[0])
            new_heading = np.array([math.cos(yaw), math.sin(yaw)])
            xy = pose.xy + drive * new_heading
        else:
            turn = delta * float(np.sign(s.joint.axis()[2])) if s.joint.revolute else 0.0
            yaw = pose.yaw + turn
            c, sn = math.cos(yaw), math.sin(yaw)
            xy = target[:2] - np.array([c * local[0] - sn * local[1], sn * local[0] + c * local[1]])
        turn = math.remainder(yaw - pose.yaw, math.tau)
        if abs(turn) > MAX_FOLLOW_TURN:
            return None
        return BasePose(float(xy[0]), float(xy[1]), pose.yaw + turn)

    # ----------------------------------------------------------------- one increment
    def reach_check(self, target: np.ndarray, wanted: np.ndarray, position: float) -> tuple[IKResult | None, Reason]:
        """The arm's solution for the next handle point from where the base is now, if reachable and collision-free."""
        s = self.session
        reach = float(np.linalg.norm(target[:2] - s.kinematics.shoulder(s.base())[:2]))
        candidate = s.ik(target, wanted, require_axis=False)
        if candidate.success and reach <= MAX_REACH:
            hit = s.checker.collisions(candidate.q)
            s.restore()
            if not hit:
                return candidate, (OpeningFailure.IK_FAILURE, "")
            return None, (OpeningFailure.COLLISION, f"pushing on at {position:.2f} would hit {hit[0]}")
        if candidate.success:
            return None, (OpeningFailure.IK_FAILURE, f"the handle at {position:.2f} is {reach:.2f} m from the shoulder, beyond the arm's {MAX_REACH:.2f} m")
        return None, (
            OpeningFailure.JOINT_LIMIT if candidate.at_limit else OpeningFailure.IK_FAILURE,
            f"the arm cannot follow the handle at {position:.2f} ({candidate.position_error:.3f} m off{', an arm joint at its limit' if candidate.at_limit else ''})",
        )

    def follow(self, handle: np.ndarray, target: np.ndarray, wanted: np.ndarray, position: float, delta: float) -> tuple[IKResult | None, float, Reason]:
        """One increment, kinematically: the base keeps pace with the handle, the arm reaches its next point.

        In the "turn" follow mode the base first tries to carry the handle along with it
        (:meth:`turning_move`), so the arm keeps its grasping configuration; otherwise, and if
        that fails, it keeps pace along its heading (or sideways too for TIAGo Pro) and makes
        small corrections. Returns the arm solution (None if there is none), the base distance
        moved and the failure if there is none. The base stays where it moved to; the arm is
        not executed.
        """
        s = self.session
        moved = 0.0
        before = s.base()
        if self.follow_mode == "turn":
            turned = self.turning_move(handle, target, delta)
            if turned is not None and s.try_base(turned):
                candidate, _ = self.reach_check(target, wanted, position)
                if candidate is not None:
                    return candidate, float(np.linalg.norm(s.base().xy - before.xy)), (OpeningFailure.IK_FAILURE, "")
                s.world.robot.set_pose(before)
                s.restore()
        failure: Reason = (OpeningFailure.IK_FAILURE, "")
        follow = self.follow_move(target - handle)
        if follow is not None and s.try_base(follow):
            moved += float(np.linalg.norm(s.base().xy - before.xy))
        for _ in range(s.config.base_tries + 1):
            candidate, failure = self.reach_check(target, wanted, position)
            if candidate is not None:
                return candidate, moved, failure
            correction = self.base_correction(target)
            before = s.base()
            if correction is None or not s.try_base(correction):
                break
            moved += float(np.linalg.norm(s.base().xy - before.xy))
        return None, moved, failure

    # ----------------------------------------------------------------- the whole opening
    def rehearse_modes(self, q_pre: np.ndarray, pre: np.ndarray, grasp: np.ndarray, normal: np.ndarray) -> Reason | None:
        """Rehearse each follow mode and wrist mode in turn; keep the one whose push gets furthest (None if any works).

        A mode "works" when its push passes the accept position (:meth:`OpeningSession.accept_position`),
        which may be short of the aim: pushing a room door on to where the planner passes its
        doorway, TIAGo's arm left the reach of the "straight" mode at 1.28 rad where the
        "turn" mode carried the handle to 1.42. The next mode is tried only while the aim is
        not reached; the wrist kept where it grasped (``WRIST_MODES``) only after both base modes
        with the wrist turning. ``follow_mode``, ``wrist_mode`` and ``increments`` are left as
        the kept combination's.
        """
        goal, increment = self.session.goal_and_increment()
        best: tuple[float, str, str, list[Increment]] | None = None
        outcome: Reason | None = None
        first: Reason | None = None  # the usual mode's failure says most about why none worked
        wrists = WRIST_MODES if self.session.joint.revolute else WRIST_MODES[:1]
        for wrist in wrists:
            for mode in FOLLOW_MODES:
                self.follow_mode, self.wrist_mode = mode, wrist
                outcome = self.rehearse(q_pre, pre, grasp, normal)
                if outcome is not None:
                    first = first or outcome
                    continue
                reached = self.increments[-1][2] if self.increments else self.session.body.joint_position
                if best is None or reached > best[0]:
                    best = (reached, mode, wrist, list(self.increments))
                if reached >= goal - GOAL_TOLERANCE * increment:
                    break
            if best is not None and best[0] >= goal - GOAL_TOLERANCE * increment:
                break
        if best is None:
            return first
        _, self.follow_mode, self.wrist_mode, self.increments = best
        return None

    def rehearse(self, q_pre: np.ndarray | None, pre: np.ndarray, grasp: np.ndarray, normal: np.ndarray) -> Reason | None:
        """Play the approach and the whole push or pull through kinematically, the object's joint set, not simulated.

        Everything is put back as it was. Returns None if it worked, else the failure; the
        increments it went through are left in ``increments`` for the push to replay. With
        ``q_pre`` None the approach is skipped: the push is rehearsed from the grasp as it
        really is.
        """
        s = self.session
        self.increments = []
        saved_q, saved_base, saved_joint = s.q_exec.copy(), s.base(), s.body.joint_position
        saved_ignored, saved_padding = set(s.checker.ignored), s.checker.ignore_padding
        s.checker.ignore_gripper_contacts([s.body.body])
        s.checker.ignore_padding = True
        try:
            n = max(1, int(math.ceil(s.config.pregrasp_distance / APPROACH_STEP))) if q_pre is not None else 0
            if q_pre is not None:
                s.q_exec = np.asarray(q_pre, dtype=float).copy()
            for k in range(1, n + 1):
                solution = s.ik(pre + (grasp - pre) * k / n, -normal, require_axis=True)
                if not solution.success:
                    return (OpeningFailure.IK_FAILURE, "the straight approach left the arm's reach")
                hit = s.checker.collisions(solution.q)
                if hit:
                    return (OpeningFailure.COLLISION, f"the approach would hit {hit[0]}")
                s.q_exec = solution.q
            point, _ = s.kinematics.forward(s.q_exec, s.base())
            centre, rotation = part_frame(s.world, s.body)
            local = rotation.T @ (point - centre)
            goal, increment = s.goal_and_increment()
            position = saved_joint
            while position < goal - GOAL_TOLERANCE * increment:
                delta = min(increment, goal - position)
                centre, rotation = part_frame(s.world, s.body)
                handle = centre + rotation @ local
                target = s.joint.move_point(handle, delta)
                turned = position - s.normal_joint + delta if self.wrist_mode == "with_part" else 0.0
                wanted = s.joint.move_direction(-normal, turned)
                solution, _, failure = self.follow(handle, target, wanted, position, delta)
                if solution is None:
                    # the execution stops there too and counts an open object as opened
                    return None if position >= s.accept_position() else failure
                s.body.set_joint_position(position + delta)
                # the arm at solution.q and the base were checked against the rest already (follow):
                # only the part has moved since
                hit = s.checker.collisions(solution.q, check_base=True, only=[s.body.body])
                if hit:  # the part, moved on, would meet the robot (the hand holding it aside): it stops before.
                    # The base was checked before the part moved only: a leaf pushed on from ajar swung
                    # into TIAGo Pro's base and shoulder at its last step, and the arm, its start in the
                    # leaf, found no way home (unseen_03 k = 4, seed 2: both trees stalled)
                    s.body.set_joint_position(position)
                    return None if position >= s.accept_position() else (OpeningFailure.COLLISION, f"the part moved on would hit {hit[0]}")
                s.q_exec = solution.q
                position += delta
                self.increments.append((s.base(), solution.q.copy(), position))
            return None
        finally:
            s.body.set_joint_position(saved_joint)
            s.world.robot.set_pose(saved_base)
            s.q_exec = saved_q
            s.restore()
            s.checker.ignored, s.checker.ignore_padding = saved_ignored, saved_padding
