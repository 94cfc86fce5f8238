"""A mobile manipulator in one PyBullet client: kinematic base, tucked arm, head camera.

The base is moved kinematically from velocity commands (differential: v, w; omnidirectional:
vx, vy, w), scaled from [-1, 1] by the base speed (:mod:`himos_skills.sim.base_speed`: the
paper's 1.0 m/s and 2.0 rad/s unless told otherwise), and a move that would bring any robot
link into contact with the world is not taken and counted as a collision. This is what the paper's training does in spirit
(high-level decisions over many steps), and it keeps an env step cheap and deterministic;
the arm joints are real PyBullet joints that the physical-opening skill drives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient

from himos_skills.sim.base_speed import PAPER_BASE_SPEED, BaseSpeed
from himos_skills.sim.camera import camera_rotation
from himos_skills.sim.quiet import quiet_stdout
from himos_skills.sim.robots import RobotSpec, resolved_urdf

INVISIBLE = [1.0, 1.0, 1.0, 0.0]
# kg m^2: the least principal inertia a robot link with mass gets. The TIAGo URDF has 62 links
# below it (the Hey5 hand's virtual finger links have none at all); at our 25 ms physics step
# such links made the multibody unstable and the held arm swung 2-3 rad out of its tuck.
MIN_LINK_INERTIA = 1e-4
ARM_HOLD_FORCE = 1000.0  # N m (N for the torso) of the position motors that keep the arm where it was set


@dataclass(frozen=True)
class BasePose:
    x: float
    y: float
    yaw: float

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])


class Robot:
    """The robot's body in a client, loaded from its spec.

    ``description`` is the robot's file as written; ``spec`` is the same with the velocity
    limits of ``base_speed`` (the paper's by default), the one everything that drives or
    plans a drive reads (``integrate``, the path follower), so they always agree.
    """

    def __init__(self, client: BulletClient, spec: RobotSpec, base_speed: BaseSpeed = PAPER_BASE_SPEED) -> None:
        self.client = client
        self.description = spec
        self.spec = base_speed.applied_to(spec)
        with quiet_stdout():
            self.body = client.loadURDF(str(resolved_urdf(spec)), [0, 0, 0], useFixedBase=True)
        self.joints: dict[str, int] = {}
        self.links: dict[str, int] = {}
        for j in range(client.getNumJoints(self.body)):
            info = client.getJointInfo(self.body, j)
            self.joints[info[1].decode()] = j
            self.links[info[12].decode()] = j
        arm_joints = [name for arm in spec.arms for name in arm.arm_joints]
        missing = [n for n in [spec.torso_joint, *arm_joints, *spec.rest_positions] if n not in self.joints]
        missing += [n for n in [spec.camera_link, *(arm.end_effector_link for arm in spec.arms)] if n not in self.links]
        if missing:
            raise ValueError(f"robot '{spec.name}': its URDF has no joint or link named {', '.join(missing)}")
        self._visual_colors = {
            link: tuple(data[7]) for data in client.getVisualShapeData(self.body) for link in [data[1]]
        }
        self.camera_link = self.links[spec.camera_link]
        # The base is kinematic and collisions are queried (getClosestPoints ignores filters),
        # so the solver needs no robot contacts: that saves most of a physics step's cost.
        for link in range(-1, client.getNumJoints(self.body)):
            client.setCollisionFilterGroupMask(self.body, link, 0, 0)
        self._floor_link_inertia()
        self._held_rest = self._limited_joint_rest_positions()  # read once: the URDF's joints do not change
        self.set_rest_configuration()
        self.set_visible(False)
        self.pose = BasePose(0.0, 0.0, 0.0)

    def _floor_link_inertia(self) -> None:
        """Raise every link's principal inertia to at least ``MIN_LINK_INERTIA`` (numerical stability, not realism)."""
        for link in range(self.client.getNumJoints(self.body)):
            mass, _, inertia = self.client.getDynamicsInfo(self.body, link)[:3]
            if mass > 0 and min(inertia) < MIN_LINK_INERTIA:
                self.client.changeDynamics(self.body, link, localInertiaDiagonal=[max(i, MIN_LINK_INERTIA) for i in inertia])

    def _limited_joint_rest_positions(self) -> list[tuple[int, float]]:
        """(joint index, rest position within its limits) of every limited joint; wheels (continuous) are left out."""
        held = []
        for j in range(self.client.getNumJoints(self.body)):
            info = self.client.getJointInfo(self.body, j)
            lower, upper = float(info[8]), float(info[9])
            if info[2] in (p.JOINT_REVOLUTE, p.JOINT_PRISMATIC) and lower <= upper:
                held.append((j, float(np.clip(self.spec.rest_positions.get(info[1].decode(), 0.0), lower, upper))))
        return held

    def set_rest_configuration(self) -> None:
        """Every joint to its rest position (0 where the spec names none), at rest.

        All of them, not only the listed ones: a physical opening moves the head and fingers
        too, and an episode must not start from where the previous one left them.
        """
        for name, index in self.joints.items():
            self.client.resetJointState(self.body, index, self.spec.rest_positions.get(name, 0.0), 0.0)
        self.hold_at_rest()

    def hold_at_rest(self, skip: frozenset[int] = frozenset(), reset: bool = False) -> None:
        """Stiff position motors on every limited joint (torso, arms, head, fingers) at its rest position.

        The multibody is simulated whenever a door or drawer moves: unheld (PyBullet's weak
        default motors), TIAGo's arm swung up to 2.9 rad out of its tuck in 300 physics steps,
        dragged by the light Hey5 fingers, and every navigation then planned a tuck first.
        Wheels (continuous joints) are left alone. ``skip``: joints a physical opening holds
        itself; ``reset``: also put the joints there at once.
        """
        held = [(j, q) for j, q in self._held_rest if j not in skip]
        if not held:
            return
        joints, targets = [j for j, _ in held], [q for _, q in held]
        if reset:
            p.resetJointStatesMultiDof(self.body, joints, [[v] for v in targets], physicsClientId=self.client._client)
        self.client.setJointMotorControlArray(self.body, joints, p.POSITION_CONTROL, targetPositions=targets, forces=[ARM_HOLD_FORCE] * len(joints))

    def set_visible(self, visible: bool) -> None:
        """Hide the robot from the head camera (design.md section 6) or show it in pictures.

        Transparent links cost TinyRenderer almost nothing and never map the robot itself.
        """
        for link, color in self._visual_colors.items():
            self.client.changeVisualShape(self.body, link, rgbaColor=list(color) if visible else INVISIBLE)

    def set_pose(self, pose: BasePose) -> None:
        self.pose = pose
        orientation = self.client.getQuaternionFromEuler([0.0, 0.0, pose.yaw])
        self.client.resetBasePositionAndOrientation(self.body, [pose.x, pose.y, 0.0], orientation)

    def integrate(self, command: np.ndarray, dt: float) -> BasePose:
        """The pose after ``dt`` seconds of a normalised command in [-1, 1] (not applied),
        scaled by the base speed's limits in ``spec``."""
        spec = self.spec
        command = np.clip(np.asarray(command, dtype=np.float64), -1.0, 1.0)
        if spec.drive == "differential":
            v, w = command[0] * spec.max_linear_velocity, command[1] * spec.max_angular_velocity
            vx_body, vy_body = v, 0.0
        else:
            vx_body = command[0] * spec.max_linear_velocity
            vy_body = command[1] * spec.max_linear_velocity
            w = command[2] * spec.max_angular_velocity
        yaw_mid = self.pose.yaw + 0.5 * w * dt  # midpoint rule: exact enough for small dt
        c, s = math.cos(yaw_mid), math.sin(yaw_mid)
        x = self.pose.x + (c * vx_body - s * vy_body) * dt
        y = self.pose.y + (s * vx_body + c * vy_body) * dt
        yaw = math.atan2(math.sin(self.pose.yaw + w * dt), math.cos(self.pose.yaw + w * dt))
        return BasePose(x, y, yaw)

    def camera_pose(self) -> tuple[np.ndarray, np.ndarray]:
        state = self.client.getLinkState(self.body, self.camera_link, computeForwardKinematics=True)
        return np.array(state[4]), camera_rotation(state[5], self.spec.camera_link_is_optical)
