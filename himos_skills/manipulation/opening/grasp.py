"""Grasp: the gripper goes straight in to the handle from the pre-grasp pose, and the handle is attached.

From the pre-grasp pose (``pregrasp_distance`` out along the handle's normal) the gripper
moves in a straight line, a few IK steps per tick; the hand works beside a jamb there, so
only its real links are checked (not its padding), and it may touch the object. The grasp is
a point-to-point constraint from the gripper's grasp point to the moving part: physics then
drags the door or drawer, against the hold torque that keeps it shut, wherever the gripper goes.
"""

from __future__ import annotations

import math
from collections.abc import Generator

import numpy as np
import pybullet as p

from himos_skills.manipulation.opening.geometry import part_frame
from himos_skills.manipulation.opening.parameters import APPROACH_STEP, APPROACH_STEPS_PER_TICK, OpeningFailure, Reason
from himos_skills.manipulation.opening.session import OpeningSession


class Grasp:
    """The straight approach and the grasp of one opening."""

    def __init__(self, session: OpeningSession) -> None:
        self.session = session

    def approach(self, pre: np.ndarray, grasp: np.ndarray, normal: np.ndarray) -> Generator[float, None, Reason | None]:
        """Straight in from ``pre`` to ``grasp``, the gripper along ``-normal``; None when it is there."""
        s = self.session
        s.checker.ignore_gripper_contacts([s.body.body])
        s.checker.ignore_padding = True
        # the kinematic hand would push a cabinet door up to 0.12 rad in past its stop on the
        # way in; grasped there, the replayed push no longer matched the rehearsed handle
        s.contacts_off_with_object()
        n = max(1, int(math.ceil(s.config.pregrasp_distance / APPROACH_STEP)))
        for k in range(1, n + 1):
            point = pre + (grasp - pre) * k / n
            solution = s.ik(point, -normal, require_axis=True)
            if not solution.success:
                return (OpeningFailure.IK_FAILURE, f"the straight approach to the handle left the arm's reach {k * APPROACH_STEP:.2f} m in")
            hit = s.checker.collisions(solution.q)
            if hit:
                s.restore()
                return (OpeningFailure.COLLISION, f"the approach to the handle would hit {hit[0]}")
            s.execute(solution.q)
            if k % APPROACH_STEPS_PER_TICK == 0 or k == n:
                yield from s.tick()
        return None

    def attach(self) -> None:
        """Attach the handle to the gripper's grasp point where the gripper is now."""
        s = self.session
        point, _ = s.kinematics.forward(s.q(), s.base())
        centre, rotation = part_frame(s.world, s.body)
        s.handle_point_local = rotation.T @ (point - centre)
        s.constraint = s.world.client.createConstraint(
            s.body.body, s.body.joint, -1, -1, p.JOINT_POINT2POINT, [0, 0, 0], s.handle_point_local.tolist(), point.tolist()
        )
        s.world.client.changeConstraint(s.constraint, point.tolist(), maxForce=s.config.grasp_force)

    def free_the_moving_part(self) -> None:
        """Contacts that would hold the grasped part back while it is pushed, off.

        A room door's leaf sweeps through the end of the wall it hangs on
        (:meth:`OpeningSession.set_leaf_wall_contacts`); the cabinet template's door reaches
        down to z = 0 and rests on the floor box, whose contact friction would hold it shut
        against any pull, so the moving part skips the floor.
        """
        s = self.session
        s.set_leaf_wall_contacts(False)
        s.world.client.setCollisionFilterPair(s.world.floor, s.body.body, -1, s.body.joint, 0)
