"""Arm kinematics from the robot's own URDF: a pinocchio model of the torso and the arm.

The full URDF has wheels, a head, fingers (and for TIAGo Pro a second arm); the opening only
moves the torso lift and the manipulating arm, so every other joint is locked at the rest
configuration with ``buildReducedModel`` (design.md section 6: that gives a clean 8-DoF
model). The model's root is the URDF's root link, which is the frame PyBullet puts at the
base pose, so a world pose is the kinematic base pose times the model's forward kinematics.

The same code serves TIAGo and TIAGo Pro: joint names, the end-effector link and the rest
configuration come from the robot's spec, the geometry from its URDF.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np
import pinocchio as pin
import pybullet as p
from scipy.linalg import lapack

from himos_skills.sim.robot import BasePose, Robot
from himos_skills.sim.robots import Arm, RobotSpec, resolved_urdf

IK_MAX_ITERATIONS = 80
RESTART_ITERATIONS = 200  # from a far seed the solver needs more iterations than warm-started
IK_DAMPING = 0.05  # damped least squares: keeps steps bounded near singularities
IK_MAX_STEP = 0.25  # rad (or m for the torso) per iteration: keeps the linearisation valid
IK_POSITION_TOLERANCE = 0.005  # m: a grasp point within 5 mm counts as reached
IK_AXIS_TOLERANCE = math.radians(8.0)  # approach axis within 8 degrees counts as aligned
IK_STALL_ITERATIONS = 15  # iterations without progress after which a solve gives up
IK_PROGRESS = 1e-4  # m of residual that counts as progress
IK_AXIS_METRES = 0.1  # m of residual one radian of axis error counts as (for the progress test)
_EYE3 = np.eye(3)
_DAMPING = {rows: IK_DAMPING**2 * np.eye(rows) for rows in (3, 6)}  # the damping term per task size (position only; with the axis)
GRASP_DEPTH = 0.03  # m the grasp point lies inside the gripper's outermost extent (between the fingers)


@dataclass(frozen=True)
class IKResult:
    """A solution (or the best attempt) of the inverse kinematics."""

    q: np.ndarray
    success: bool
    position_error: float  # m
    axis_error: float  # rad between the approach axis and the requested one
    at_limit: bool  # some joint ended on its limit (the solver was pushing against it)


def _yaw_rotation(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross product of two 3-vectors (numpy's general one costs ~30 us a call, a tenth of an IK iteration)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@cache
def _full_model_from(path: str) -> pin.Model:
    return pin.buildModelFromUrdf(path)


def _full_model(spec: RobotSpec) -> pin.Model:
    """The robot's whole URDF as a pinocchio model (parsed once per process per robot)."""
    return _full_model_from(str(resolved_urdf(spec)))


class ArmKinematics:
    """Forward and inverse kinematics of one robot's torso and arm, in the world frame.

    ``q`` is always ordered as ``joint_names`` = (torso, arm joints...), which is also the
    order of the OMPL state and of ``pybullet_joints``.
    """

    def __init__(self, robot: Robot, arm: Arm | None = None) -> None:
        spec = robot.spec
        self.spec = spec
        self.robot = robot
        self.arm = arm if arm is not None else spec.arms[0]  # the robot's first arm unless told
        self.end_effector_link = self.arm.end_effector_link
        full = _full_model(spec)
        self.joint_names: list[str] = [spec.torso_joint, *self.arm.arm_joints]
        reference = pin.neutral(full)
        for name, value in spec.rest_positions.items():
            if full.existJointName(name):
                joint = full.joints[full.getJointId(name)]
                if joint.nq == 1:
                    reference[joint.idx_q] = value
        locked = [full.getJointId(n) for n in full.names[1:] if n not in self.joint_names]
        self.model = pin.buildReducedModel(full, locked, reference)
        self.data = self.model.createData()
        order = [self.model.joints[self.model.getJointId(n)].idx_q for n in self.joint_names]
        if sorted(order) != list(range(len(self.joint_names))):
            raise ValueError(f"robot '{spec.name}': torso and arm joints do not form the reduced model")
        self._q_index = np.array(order)  # q (our order) -> pinocchio's q
        self._natural_order = order == list(range(len(order)))  # then q is pinocchio's q as it is
        self.lower = self.model.lowerPositionLimit[self._q_index].copy()
        self.upper = self.model.upperPositionLimit[self._q_index].copy()
        self._middle, self._half_range = (self.lower + self.upper) / 2, np.maximum((self.upper - self.lower) / 2, 1e-3)
        self.frame = self.model.getFrameId(self.end_effector_link)
        self.pybullet_joints: list[int] = [robot.joints[n] for n in self.joint_names]
        self.rest = np.array([spec.rest_positions.get(n, 0.0) for n in self.joint_names])
        self.approach_axis, self.grasp_offset = self._gripper_geometry()

    # ----------------------------------------------------------------- geometry
    def _gripper_geometry(self) -> tuple[np.ndarray, float]:
        """The gripper's approach axis (in the end-effector frame) and how far ahead the grasp point lies.

        Neither is in the spec: the axis is the direction from the last arm joint to the
        tool frame (the wrist's extension), and the grasp point sits ``GRASP_DEPTH`` inside
        the furthest point of the links below the end effector (hand or gripper fingers).
        """
        pin.framesForwardKinematics(self.model, self.data, self.to_pinocchio(self.rest))
        tool = self.data.oMf[self.frame]
        wrist = self.data.oMi[self.model.frames[self.frame].parentJoint]
        direction = tool.rotation.T @ (tool.translation - wrist.translation)
        if np.linalg.norm(direction) < 1e-6:  # tool frame on the joint: use the joint's axis
            direction = tool.rotation.T @ wrist.rotation[:, 2]
        axis = direction / np.linalg.norm(direction)
        client, body = self.robot.client, self.robot.body
        saved = self.read_pybullet()
        self.write_pybullet(self.rest)
        ee_link = self.robot.links[self.end_effector_link]
        state = client.getLinkState(body, ee_link, computeForwardKinematics=True)
        origin, rotation = np.array(state[4]), np.array(client.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        world_axis = rotation @ axis
        reach = 0.0
        for link in self._descendants(ee_link):
            lo, hi = client.getAABB(body, link)
            corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
            if client.getCollisionShapeData(body, link):
                reach = max(reach, float(((corners - origin) @ world_axis).max()))
        self.write_pybullet(saved)
        # AABBs are loose, so the furthest extent is an upper bound: the grasp point sits inside it
        return axis, max(0.0, reach - GRASP_DEPTH)

    def _descendants(self, link: int) -> list[int]:
        client, body = self.robot.client, self.robot.body
        parents = {j: client.getJointInfo(body, j)[16] for j in range(client.getNumJoints(body))}
        result, frontier = [], {link}
        while frontier:
            children = {j for j, parent in parents.items() if parent in frontier}
            result += sorted(children)
            frontier = children
        return result

    def descendant_links(self, link_name: str) -> list[int]:
        """PyBullet links below a named link (the gripper below the end effector, the arm below its first link)."""
        link = self.robot.links[link_name]
        return [link, *self._descendants(link)]

    # ----------------------------------------------------------------- mapping
    def to_pinocchio(self, q: np.ndarray) -> np.ndarray:
        out = np.zeros(self.model.nq)
        out[self._q_index] = q
        return out

    def read_pybullet(self) -> np.ndarray:
        client, body = self.robot.client, self.robot.body
        return np.array([client.getJointState(body, j)[0] for j in self.pybullet_joints])

    def write_pybullet(self, q: np.ndarray) -> None:
        """Set the joints in one call, on the raw module: BulletClient's per-call wrapper costs more than the reset."""
        p.resetJointStatesMultiDof(
            self.robot.body, self.pybullet_joints, [[float(v)] for v in q], physicsClientId=self.robot.client._client
        )

    def clip(self, q: np.ndarray) -> np.ndarray:
        return np.clip(q, self.lower, self.upper)

    # ----------------------------------------------------------------- FK / IK
    def forward(self, q: np.ndarray, base: BasePose) -> tuple[np.ndarray, np.ndarray]:
        """World position of the grasp point and world approach axis at configuration q."""
        pin.framesForwardKinematics(self.model, self.data, self.to_pinocchio(q))
        placement = self.data.oMf[self.frame]
        rotation = _yaw_rotation(base.yaw)
        point = placement.translation + placement.rotation @ (self.grasp_offset * self.approach_axis)
        return rotation @ point + np.array([base.x, base.y, 0.0]), rotation @ (placement.rotation @ self.approach_axis)

    def shoulder(self, base: BasePose) -> np.ndarray:
        """World position of the first arm joint (the reach is measured from there)."""
        pin.forwardKinematics(self.model, self.data, self.to_pinocchio(self.rest))
        joint = self.model.getJointId(self.joint_names[1])
        return _yaw_rotation(base.yaw) @ self.data.oMi[joint].translation + np.array([base.x, base.y, 0.0])

    def solve(
        self,
        q0: np.ndarray,
        point: np.ndarray,
        axis: np.ndarray | None,
        base: BasePose,
        axis_weight: float = 0.5,
        require_axis: bool = True,
        iterations: int = IK_MAX_ITERATIONS,
        centring: float = 0.0,
    ) -> IKResult:
        """Damped-least-squares IK: bring the grasp point to ``point`` with the approach axis along ``axis``.

        Rotation about the approach axis is left free (a handle can be grasped at any roll),
        so the task has 5 dimensions; the angular rows are projected off the axis. Joint
        limits are enforced by clipping every iteration. ``require_axis=False`` accepts a
        solution on the position alone (the axis is then only a preference). ``centring``
        (rad per iteration) moves the joints towards the middle of their ranges in the task's
        null space: warm-started solves that follow a handle step by step then do not creep
        onto a joint limit and stall there.
        """
        rotation = _yaw_rotation(base.yaw)
        target = rotation.T @ (np.asarray(point, dtype=float) - np.array([base.x, base.y, 0.0]))
        wanted = None if axis is None else rotation.T @ (np.asarray(axis, dtype=float) / np.linalg.norm(axis))
        lower, upper = self.lower, self.upper
        q = self.clip(np.asarray(q0, dtype=float).copy())
        model, data, frame, index = self.model, self.data, self.frame, self._q_index
        grasp_offset = self.grasp_offset * self.approach_axis
        position_error, axis_error = math.inf, 0.0
        best, since_best = math.inf, 0
        # the loop runs hundreds of times per opening: numpy's convenience wrappers (norm,
        # clip, eye, vstack, linalg.solve) cost more than the arithmetic, so it uses the plain
        # operations they reduce to (the results are the same to the bit)
        for _ in range(iterations):
            pq = q if self._natural_order else self.to_pinocchio(q)
            pin.computeJointJacobians(model, data, pq)
            placement = pin.updateFramePlacement(model, data, frame)
            frame_rotation = placement.rotation
            offset = frame_rotation @ grasp_offset
            current = placement.translation + offset
            error_p = target - current
            jacobian = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
            if not self._natural_order:
                jacobian = jacobian[:, index]
            j_point = jacobian[:3] - pin.skew(offset) @ jacobian[3:]
            position_error = math.sqrt(float(error_p.dot(error_p)))
            if wanted is not None:
                current_axis = frame_rotation @ self.approach_axis
                axis_error = math.acos(min(max(float(current_axis @ wanted), -1.0), 1.0))
                error_o = _cross(current_axis, wanted)
                sine = math.sqrt(float(error_o.dot(error_o)))
                if sine > 1e-9:
                    error_o *= axis_error / sine  # the rotation vector, not its sine
                projector = _EYE3 - np.multiply.outer(current_axis, current_axis)
                j_stack = np.concatenate([j_point, axis_weight * projector @ jacobian[3:]])
                e_stack = np.concatenate([error_p, axis_weight * error_o])
            else:
                j_stack, e_stack = j_point, error_p
            if position_error < IK_POSITION_TOLERANCE and (wanted is None or axis_error < IK_AXIS_TOLERANCE):
                break
            residual = position_error + (0.0 if wanted is None else IK_AXIS_METRES * axis_error)
            if residual < best - IK_PROGRESS:
                best, since_best = residual, 0
            else:
                since_best += 1
                if since_best >= IK_STALL_ITERATIONS:
                    break  # a local minimum (often against a joint limit): a restart does better
            step = self._step(j_stack, e_stack)
            # joints on a limit that the step pushes further out are frozen and the step is
            # solved again without them: clipping alone would undo part of every step and stall
            blocked = ((q <= lower + 1e-6) & (step < 0)) | ((q >= upper - 1e-6) & (step > 0))
            if blocked.any() and not blocked.all():
                j_stack = j_stack * ~blocked
                step = self._step(j_stack, e_stack)
            if centring > 0.0:
                pull = centring * (self._middle - q) / self._half_range
                pull -= self._step(j_stack, j_stack @ pull)  # its null-space part only
                step = step + pull
            norm = math.sqrt(float(step.dot(step)))
            if norm > IK_MAX_STEP:
                step *= IK_MAX_STEP / norm
            q = np.minimum(np.maximum(q + step, lower), upper)
        ok = position_error < IK_POSITION_TOLERANCE and (wanted is None or not require_axis or axis_error < IK_AXIS_TOLERANCE)
        at_limit = bool(np.any(np.isclose(q, self.lower, atol=1e-4) | np.isclose(q, self.upper, atol=1e-4)))
        return IKResult(q=q, success=ok, position_error=position_error, axis_error=axis_error, at_limit=at_limit)

    @staticmethod
    def _step(jacobian: np.ndarray, error: np.ndarray) -> np.ndarray:
        """One damped-least-squares step."""
        rows = len(error)
        solution = lapack.dgesv(jacobian @ jacobian.T + _DAMPING[rows], error)[2]  # what np.linalg.solve calls, without its checks
        return jacobian.T @ solution

    def solve_with_restarts(
        self,
        q0: np.ndarray,
        point: np.ndarray,
        axis: np.ndarray | None,
        base: BasePose,
        rng: np.random.Generator,
        restarts: int = 16,
        accept: Callable[[np.ndarray], bool] | None = None,
    ) -> IKResult:
        """IK from ``q0`` and then from random seeds within the limits, until one converges.

        Gradient IK from a tucked arm often stalls on a joint limit; a handful of random
        seeds (seeded, so runs repeat) finds a solution where one exists. ``accept`` can
        reject converged solutions (e.g. ones in collision) so the next seed is tried.
        """
        best: IKResult | None = None
        seeds = [np.asarray(q0, dtype=float)] + [rng.uniform(self.lower, self.upper) for _ in range(restarts)]
        for seed in seeds:
            result = self.solve(seed, point, axis, base, iterations=RESTART_ITERATIONS)
            if result.success and (accept is None or accept(result.q)):
                return result
            if best is None or result.position_error < best.position_error:
                best = result
        assert best is not None
        return IKResult(q=best.q, success=False, position_error=best.position_error, axis_error=best.axis_error, at_limit=best.at_limit)
