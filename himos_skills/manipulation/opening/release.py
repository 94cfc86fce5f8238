"""Release and retract: let go of the handle, back off along the approach axis, plan back to the tuck.

The robot must never drive off with its arm out: after every opening, successful or not, the
gripper backs off straight along its approach axis, OMPL plans the arm back to its rest
configuration (from inside a doorway or beside an open cabinet door the way back is narrow:
the base steps away between tries, and where the tuck itself touches something it drives to
the nearest pose where it does not; where none is found, the arm retraces the way it came, and
plans again from where that is blocked), and the base drives, arm tucked, back to where navigation
left it. A start that already touches something is left first by the planner
(``arm_planner.leave_contact``).
"""

from __future__ import annotations

import math
from collections.abc import Generator

import numpy as np

from himos_skills.manipulation.arm_planner import EXECUTION_STEP, interpolate, plan_arm_motion
from himos_skills.manipulation.opening.parameters import APPROACH_STEP, APPROACH_STEPS_PER_TICK, OpeningFailure, OpeningSteps, Reason
from himos_skills.manipulation.opening.session import OpeningSession
from himos_skills.manipulation.tuck import TUCK_TOLERANCE
from himos_skills.sim.robot import BasePose

RETRACT_TRIES = 6  # plans back to the tuck (from the second on a double check budget), the base stepping away between them
RETRACE_PLANS = 2  # plans back to the tuck from where a retrace stopped (see Release.retract)
ESCAPE_TURN = 0.15  # rad the base turns between retract plans where it cannot back off (see Release.escape_moves)
# where the tuck itself touches something at the base's pose (TIAGo Pro's torso, lowered into
# its tuck, met a counter top at 0.75 m beside the cabinet it had followed open: unseen_06), the
# base goes to the nearest pose around it where the tucked robot stands free: these distances
# (m) in 8 directions, at these turns (rad)
TUCK_FREE_DISTANCES = (0.05, 0.1, 0.2, 0.3)
TUCK_FREE_TURNS = (0.0, ESCAPE_TURN, -ESCAPE_TURN, 2 * ESCAPE_TURN, -2 * ESCAPE_TURN)


class Release:
    """Letting go and getting the arm home after one opening."""

    def __init__(self, session: OpeningSession) -> None:
        self.session = session

    def release(self) -> None:
        """Let go of the handle (if held) and hold the object where it is."""
        s = self.session
        if s.constraint is not None:
            s.world.client.removeConstraint(s.constraint)
            s.constraint = None
            s.set_leaf_wall_contacts(True)
        s.body.hold()

    def retract(self) -> Generator[float, None, Reason | None]:
        """Back off along the gripper's approach axis, then plan to the rest configuration.

        Where no plan is found, the arm retraces the way it came (:meth:`retrace`); where that
        is blocked partway, it plans home again from where the retrace stopped.
        """
        s = self.session
        start, axis = s.kinematics.forward(s.q(), s.base())
        n = max(1, int(math.ceil(s.config.pregrasp_distance / APPROACH_STEP)))
        for k in range(1, n + 1):
            solution = s.ik(start - axis * s.config.pregrasp_distance * k / n, axis, require_axis=False)
            if not solution.success or s.checker.collisions(solution.q):
                s.restore()
                break
            s.execute(solution.q)
            if k % APPROACH_STEPS_PER_TICK == 0 or k == n:
                yield from s.tick()
        s.checker.ignored.clear()
        self._let_the_gripper_touch_where_it_does()
        # contacts with the object stay off (OpeningSession.contacts_off_with_object): the
        # kinematic arm sweeping past an open cabinet door on its way back, with contacts on,
        # pushed it from 1.22 to 1.08 rad (closed again by the threshold)
        status = yield from self.plan_home(RETRACT_TRIES, escape=True)
        if status is None:
            return None
        stopped_at = s.q()
        retraced = yield from self.retrace()
        if retraced:
            return None
        if not np.array_equal(s.q(), stopped_at):
            # the retrace went part of the way and met the part it opened, which now stands where
            # the arm reached in before (TIAGo Pro beside a cabinet it had pulled open: the tuck was
            # free where it began, not where the pull left the base): plan home from there
            self._let_the_gripper_touch_where_it_does()
            retrace_status = yield from self.plan_home(RETRACE_PLANS, escape=False)
            s.checker.ignored.clear()
            if retrace_status is None:
                return None
        return (OpeningFailure.NO_PLAN, f"no arm path back to the rest configuration (object at {s.body.joint_position:.2f}; {status})")

    def _let_the_gripper_touch_where_it_does(self) -> None:
        """Where the arm, as it is, touches the object (the hand still at the handle): OMPL would
        reject the start as invalid, so the gripper may touch the object on the way home."""
        s = self.session
        if s.checker.collisions(s.q()):
            s.checker.ignore_gripper_contacts([s.body.body])
        s.restore()

    def plan_home(self, tries: int, escape: bool) -> Generator[float, None, str | None]:
        """Plan the arm to its rest configuration and execute the plan: None once there, else the last plan's status.

        From inside a doorway or beside an open cabinet door the way back is narrow: each try
        after the first gets a double budget and (``escape``) the base steps away before the next.
        """
        s = self.session
        status = "not planned"
        for attempt in range(1, tries + 1):
            plan = plan_arm_motion(s.checker, s.q(), s.kinematics.rest, s.config.plan_time, s.config.plan_checks * min(attempt, 2))
            if plan.found:
                for q in interpolate(plan.path)[1:]:
                    s.execute(q)
                    yield from s.tick()
                return None
            status = plan.status
            if not escape:
                continue
            before = s.base()
            if status.startswith("the goal configuration touches"):  # no plan reaches the tuck from here: go where it is free
                for pose in self.poses_with_a_free_tuck():
                    if s.can_drive_via(pose, ()):
                        yield from s.drive_base(pose)
                        break
            elif any(s.try_base(pose) for pose in self.escape_moves()):  # step away from the object and try again (the tuck may touch an open door)
                yield from s.tick(float(np.linalg.norm(s.base().xy - before.xy)))
        return status

    def poses_with_a_free_tuck(self) -> list[BasePose]:
        """Base poses around the robot, nearest first, at which the tucked robot touches nothing (the base is put back)."""
        s = self.session
        pose = s.base()
        free = []
        try:
            for distance in TUCK_FREE_DISTANCES:
                for direction in range(8):
                    bearing = pose.yaw + direction * math.pi / 4
                    for turn in TUCK_FREE_TURNS:
                        there = BasePose(pose.x + distance * math.cos(bearing), pose.y + distance * math.sin(bearing), pose.yaw + turn)
                        s.world.robot.set_pose(there)
                        if not s.checker.collisions(s.kinematics.rest, check_base=True):
                            free.append(there)
        finally:
            s.world.robot.set_pose(pose)
            s.restore()
        return free

    def retrace(self) -> Generator[float, None, bool]:
        """Go back the way the arm came: every configuration since the tuck, last first, each at
        the base pose it was executed at, collision-checked; True once back at the tuck.

        Where OMPL finds no path to the tuck (TIAGo Pro after pushing a door in a narrow
        bathroom: in 5 of 37 episodes the arm stayed out and the episode stalled), the way
        the arm came is known to be free of everything but the object it moved, which the
        gripper may touch (contacts with it are off). A pulled door now stands where the base
        was while it backed away, so a retrace stops at the first configuration that collides
        and the arm stays out as before. Only the object is checked: everything else (walls,
        furniture, the robot itself) is where it was when the arm went that way, and an executed
        configuration between two planned ones can touch by PyBullet's checks what the
        planner's coal mirror found free (in 2 of 42 seeded replays of TIAGo Pro's two-room door
        the retrace stopped at such a configuration, its wrist against its other arm, or a
        fingertip within the 5 mm margin of the wall, 11 and 32 configurations short of the tuck).
        """
        s = self.session
        trail = list(s.trail)
        # its first configuration is one execution step from the tuck, unless the arm was out before this opening
        if not trail or float(np.abs(trail[0][1] - s.kinematics.rest).max()) > EXECUTION_STEP + 2 * TUCK_TOLERANCE:
            return False
        s.checker.ignore_gripper_contacts([s.body.body])
        padding, s.checker.ignore_padding = s.checker.ignore_padding, True  # as at the handle: the real hand links decide
        try:
            for pose, q in [*reversed(trail[:-1]), (trail[0][0], s.kinematics.rest)]:
                before = s.base()
                s.world.robot.set_pose(pose)
                if s.checker.collisions(q, check_base=True, only=[s.body.body]):
                    s.world.robot.set_pose(before)
                    s.restore()
                    return False
                s.execute(q)
                yield from s.tick(float(np.linalg.norm(pose.xy - before.xy)))
            return True
        finally:
            s.checker.ignored.clear()
            s.checker.ignore_padding = padding

    def escape_moves(self) -> list[BasePose]:
        """Base moves that may free the way back to the tuck, in order: a step back, then turns and (omnidirectional) sidesteps.

        Backing off alone stays blocked where a wall or furniture stands behind the robot;
        a turn swings the arm's side away from an open leaf.
        """
        s = self.session
        pose, step = s.base(), s.config.base_step
        heading = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
        side = np.array([-heading[1], heading[0]])
        back = pose.xy - step * heading
        moves = [BasePose(float(back[0]), float(back[1]), pose.yaw)]
        moves += [BasePose(pose.x, pose.y, pose.yaw + turn) for turn in (ESCAPE_TURN, -ESCAPE_TURN)]
        if s.world.robot.spec.drive != "differential":
            moves += [BasePose(float(x), float(y), pose.yaw) for x, y in (pose.xy + sign * step * side for sign in (1.0, -1.0))]
        return moves

    def return_to_start(self) -> Generator[float, None, None]:
        """Drive the base, arm tucked, back to where navigation left it (in checked steps; it stops where blocked).

        A push leaves the robot in the doorway beside the open leaf, turned towards the
        jamb; driving on from there, TIAGo's base met the jamb at every try and the episode
        stalled (seen_01, seed 1). Navigation chose the pose it started from as free. Where
        the way there was planned in SE(2) (``OpeningSession.planned_back``) and no drive gets
        back, the way back is planned too.
        """
        s = self.session
        pose = s.base()
        turn = math.remainder(s.start.yaw - pose.yaw, math.tau)  # the short way round
        if float(np.linalg.norm(pose.xy - s.start.xy)) > 1e-3 or abs(turn) > 1e-3:
            goal = BasePose(s.start.x, s.start.y, pose.yaw + turn)
            legs = s.legs_to(goal, may_turn=s.turns_back)  # round again where the way there was routed or turned
            if legs is None and s.planned_back:  # or planned in SE(2) (OpeningSession.planned_legs)
                planned = s.planned_legs([goal])
                legs = planned[1] if planned is not None else None
            yield from s.drive_base(goal, legs or ())

    def fail_and_retract(self, failure: OpeningFailure, message: str) -> OpeningSteps:
        """Report a failure after bringing the arm back (a robot must not drive off with it out)."""
        self.release()
        retracted = yield from self.retract()
        if retracted is None:
            yield from self.return_to_start()
        suffix = "" if retracted is None else "; " + retracted[1]
        return self.session.result(failure, message + suffix)
