"""Push or pull: the rehearsed motion replayed with physics, the grasped object dragged along.

The base and arm go where the rehearsal (:mod:`.rehearsal`) put them, one increment per
step, and the grasp constraint drags the object along the gripper's path. Following the
simulated handle instead (it lags the gripper by millimetres) solved a slightly different
IK problem than the rehearsal at every increment and failed where the rehearsal had passed;
the replay is the motion that was checked. When the object falls more than an increment
behind, the replay waits for it; a locked door or a blocked object leaves the handle behind
the gripper within a few ticks, and the push stops there.
"""

from __future__ import annotations

from collections.abc import Generator

import numpy as np

from himos_skills.manipulation.opening.parameters import GOAL_TOLERANCE, OpeningFailure, Reason
from himos_skills.manipulation.opening.session import OpeningSession

SETTLE_TICKS = 2  # ticks after the last increment for the object to come to rest
STALL_TICKS = 8  # low-level steps without progress after which the push stops
BEHIND_INCREMENTS = 1.5  # increments the object may lag the replayed gripper before the replay waits for it


class PushPull:
    """The executed push or pull of one opening (its motion: ``session.motion``)."""

    def __init__(self, session: OpeningSession) -> None:
        self.session = session

    def run(self) -> Generator[float, None, Reason | None]:
        """Replay ``session.motion``; None when it ended with the object following (open or not: the joint tells)."""
        s = self.session
        body, config = s.body, s.config
        _, increment = s.goal_and_increment()
        stalled = 0
        step = 0
        while step < len(s.motion):
            if s.out_of_time:
                return (OpeningFailure.JOINT_LIMIT, "the opening ran out of steps")
            handle = s.handle_point()
            gripper, _ = s.kinematics.forward(s.q(), s.base())
            if float(np.linalg.norm(handle - gripper)) > config.lost_grasp_distance:
                return (OpeningFailure.LOST_GRASP, f"the handle is {np.linalg.norm(handle - gripper):.2f} m from the gripper (the object at {body.joint_position:.2f} did not follow)")
            pose, q, _ = s.motion[step]
            behind = step > 0 and body.joint_position < s.motion[step - 1][2] - BEHIND_INCREMENTS * increment
            if behind:
                stalled += 1
                if stalled >= STALL_TICKS:
                    if body.is_open:
                        break  # open already: stop pushing against whatever holds it
                    return (OpeningFailure.LOST_GRASP, f"the object stopped following the gripper at {body.joint_position:.2f}")
                yield from s.tick()
                continue
            stalled = 0
            before = s.base()
            s.world.robot.set_pose(pose)  # collision-checked in the rehearsal
            s.execute(q)
            point, _ = s.kinematics.forward(q, pose)
            s.world.client.changeConstraint(s.constraint, point.tolist(), maxForce=config.grasp_force)
            yield from s.tick(float(np.linalg.norm(pose.xy - before.xy)))
            step += 1
        for _ in range(STALL_TICKS):  # the object catches up with the gripper's last point
            if not s.motion or body.joint_position >= s.motion[-1][2] - GOAL_TOLERANCE * increment:
                break
            yield from s.tick()
        for _ in range(SETTLE_TICKS):
            yield from s.tick()
        return None
