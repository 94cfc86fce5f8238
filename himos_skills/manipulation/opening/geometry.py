"""Where the handle is and how the moving part travels: the object's joint, read from PyBullet."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

from himos_skills.sim.objects import Articulated
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import World

HANDLE_INSET = 0.015  # m inside the handle's outer face where the grasp point lies
LEVER_MIN_LENGTH = 0.06  # m: a hinged part's handle longer than this horizontally is a lever
LEVER_END_INSET = 0.02  # m from the lever's hinge-side end where it is grasped


def rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    """The rotation matrix of ``angle`` about ``axis`` (Rodrigues)."""
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


@dataclass
class ObjectJoint:
    """The object's opening joint in the world: how a point on the moving part travels."""

    world: World
    body: Articulated

    def __post_init__(self) -> None:
        client = self.world.client
        info = client.getJointInfo(self.body.body, self.body.joint)
        self.revolute = info[2] == p.JOINT_REVOLUTE
        self.local_axis = np.array(info[13], dtype=float)
        self.upper = float(info[9])

    def frame(self) -> tuple[np.ndarray, np.ndarray]:
        state = self.world.client.getLinkState(self.body.body, self.body.joint, computeForwardKinematics=True)
        return np.array(state[4]), np.array(self.world.client.getMatrixFromQuaternion(state[5])).reshape(3, 3)

    def axis(self) -> np.ndarray:
        return self.frame()[1] @ self.local_axis

    def move_point(self, point: np.ndarray, delta: float) -> np.ndarray:
        """Where a point on the moving part goes when the joint advances by ``delta``."""
        origin, rotation = self.frame()
        axis = rotation @ self.local_axis
        if self.revolute:
            return origin + rotation_about(axis, delta) @ (point - origin)
        return point + delta * axis

    def move_direction(self, direction: np.ndarray, delta: float) -> np.ndarray:
        return rotation_about(self.axis(), delta) @ direction if self.revolute else direction


def handle_frame(world: World, body: Articulated) -> tuple[np.ndarray, np.ndarray]:
    state = world.client.getLinkState(body.body, body.handle_link, computeForwardKinematics=True)
    return np.array(state[4]), np.array(world.client.getMatrixFromQuaternion(state[5])).reshape(3, 3)


def part_frame(world: World, body: Articulated) -> tuple[np.ndarray, np.ndarray]:
    """The centre-of-mass frame of the moving part (door leaf, drawer), in which constraint pivots are given.

    The grasp constraint attaches to this link, not to the handle: PyBullet does not pass a
    constraint on a fixed-jointed child link (the handle) on to the joint that moves.
    """
    state = world.client.getLinkState(body.body, body.joint, computeForwardKinematics=True)
    return np.array(state[0]), np.array(world.client.getMatrixFromQuaternion(state[1])).reshape(3, 3)


def opening_tangent(joint: ObjectJoint, point: np.ndarray) -> np.ndarray:
    """The horizontal unit direction in which ``point`` on a hinged part moves as the part opens."""
    origin, _ = joint.frame()
    radial = point - origin
    radial[2] = 0.0
    tangent = np.cross(joint.axis(), radial)
    tangent[2] = 0.0
    return tangent / np.linalg.norm(tangent)


def grasp_geometry(world: World, body: Articulated, joint: ObjectJoint, push: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The grasp point on the handle and the handle's outward normal on the robot's side.

    Drawers: the normal is the slide axis. Hinged parts: the normal of the plane through
    the hinge axis and the handle. Its sign faces the robot; the grasp point sits just
    inside the handle's outer face along it (a door's handle sticks out of both faces).
    With ``push`` (a hinged part), the face the handle moves away from as it opens, wherever
    the robot stands: a door pulled part of the way is pushed on from its other face.
    """
    centre, _ = handle_frame(world, body)
    robot_xy = world.robot.pose.xy
    if joint.revolute:
        origin, _ = joint.frame()
        radial = centre - origin
        radial[2] = 0.0
        normal = np.cross(joint.axis(), radial)
        normal[2] = 0.0
    else:
        normal = joint.axis().copy()
        normal[2] = 0.0
    normal /= np.linalg.norm(normal)
    if push and joint.revolute:
        normal = -opening_tangent(joint, centre)
    elif float(np.dot(robot_xy - centre[:2], normal[:2])) < 0:
        normal = -normal
    lo, hi = (np.array(v) for v in world.client.getAABB(body.body, body.handle_link))
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    outer = float(((corners - centre) @ normal).max())
    grasp = centre + normal * max(0.0, outer - HANDLE_INSET)
    if joint.revolute:
        # a lever handle points from the latch towards the hinge or away: grasp it near its
        # hinge-side end, as far as possible from the jamb next to the latch
        inward = -radial / np.linalg.norm(radial)
        along = (corners - centre) @ inward
        if float(along.max() - along.min()) > LEVER_MIN_LENGTH:
            grasp = grasp + inward * max(0.0, float(along.max()) - LEVER_END_INSET)
    return grasp, normal


PUSH_ON_STANDOFF = 0.7  # m from the handle, against its opening direction, where the base stands to push on


def push_on_pose(world: World, body: Articulated, joint: ObjectJoint) -> BasePose:
    """Where to stand to push a hinged part further open from the face its handle moves away from.

    ``PUSH_ON_STANDOFF`` back from the handle against its opening direction, facing along it.
    A room door pulled towards the robot stops at about 1.2 rad, where the arm cannot follow
    the handle round; from its other face the rest of the arc is a push.
    """
    centre, _ = handle_frame(world, body)
    tangent = opening_tangent(joint, centre)
    xy = centre[:2] - PUSH_ON_STANDOFF * tangent[:2]
    return BasePose(float(xy[0]), float(xy[1]), math.atan2(float(tangent[1]), float(tangent[0])))
