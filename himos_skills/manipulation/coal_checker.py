"""The arm planner's search checks in C++: the robot and the obstacles near it mirrored in coal.

A PyBullet validity check (:class:`~himos_skills.manipulation.arm_planner.CollisionChecker`)
costs 0.4-0.6 ms, almost all of it the Python around fifty ``getAABB`` and ten to twenty
``getClosestPoints`` calls, and TIAGo Pro's plans spend thousands of them
(docs/benchmarks.md, "Where a TIAGo Pro opening's wall time goes"). This mirror holds the same
geometry in pinocchio's geometry model, whose pairs coal tests in one C++ loop: the robot's
collision shapes from its URDF (meshes as their convex hulls, which is what PyBullet collides
with) and, per plan, the collision shapes of the obstacles within the arm's reach, placed where
PyBullet has them. The pairs and margins are the checker's own: every moving robot link
against every obstacle within ``WORLD_MARGIN``, the checker's self-collision pairs on
interpenetration, the gripper's ignored bodies and the padding links left out as the checker
leaves them out.

It serves the planner's searches and their fine-resolution checks. PyBullet's checker still
decides a plan's start and goal, every fifth state of a returned path (the search
resolution: a shape the mirror lacked would show there) and everything outside the planner
(IK rehearsals, grasps, the base). On random arm states the two agree on more than 99 %; they
differ only within a millimetre or two of contact, where the engines' convex hulls do, and
PyBullet's robot has no contact response (``sim/robot.py``), so such a graze moves nothing.
One check costs 40-60 us here against 470-760 us on PyBullet (docs/benchmarks.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING

import coal
import numpy as np
import pinocchio as pin
import pybullet as p

from himos_skills.manipulation.kinematics import ArmKinematics, _full_model_from
from himos_skills.sim.robots import resolved_urdf

if TYPE_CHECKING:
    from himos_skills.manipulation.arm_planner import CollisionChecker

# An obstacle shape further than this beyond the arm's reach (from the base frame, at any
# lift) cannot touch a moving link; leaving it out keeps the pairs few.
REACH_SLACK = 0.05  # m
# PyBullet collides a URDF mesh as its convex hull grown by a collision margin on every side
# (Bullet's convex-hull shapes keep their margin outside the points; boxes and cylinders keep
# it inside); without it the mirror passed configurations PyBullet found 0.5-1.4 mm deep.
HULL_MARGIN = 0.001  # m
# PyBullet reports no contact for shapes that only touch (the hand's padding box flush on the
# torso column in TIAGo's tuck); coal counts distance 0 as a collision. Every margin is this
# much smaller, so touching is free on both (near the tuck the mirror refused 1.1 % of the
# states PyBullet passed, all within 0.11 mm of the margin)
TOUCHING = 2e-4  # m


@cache
def _robot_geometry(path: str) -> pin.GeometryModel:
    """The URDF's collision shapes, meshes replaced by their convex hulls (PyBullet's collision shape for a mesh)."""
    model = _full_model_from(path)
    geometry = pin.buildGeomFromUrdf(model, path, pin.GeometryType.COLLISION)
    for obj in geometry.geometryObjects:
        shape = obj.geometry
        if isinstance(shape, coal.BVHModelBase):
            shape.buildConvexHull(False, "Qt")
            obj.geometry = shape.convex
    return geometry


def _shape(geometry_type: int, dimensions: tuple[float, ...]) -> coal.CollisionGeometry:
    """A coal shape for one PyBullet collision shape of the homes (boxes, cylinders, spheres)."""
    if geometry_type == p.GEOM_BOX:
        return coal.Box(*[float(d) for d in dimensions[:3]])  # PyBullet reports the full extents
    if geometry_type == p.GEOM_CYLINDER:
        return coal.Cylinder(float(dimensions[1]), float(dimensions[0]))  # (height, radius) in PyBullet
    if geometry_type == p.GEOM_SPHERE:
        return coal.Sphere(float(dimensions[0]))
    if geometry_type == p.GEOM_CAPSULE:
        return coal.Capsule(float(dimensions[1]), float(dimensions[0]))
    raise ValueError(f"an obstacle shape of PyBullet type {geometry_type} has no coal mirror (boxes, cylinders, spheres, capsules only)")


def _pose(position, orientation) -> pin.SE3:
    return pin.SE3(np.array(p.getMatrixFromQuaternion(orientation)).reshape(3, 3), np.array(position, dtype=float))


@dataclass(frozen=True)
class _Shape:
    """One collision shape of an obstacle's link, in that link's inertial frame (as PyBullet reports it)."""

    body: int
    link: int
    geometry: coal.CollisionGeometry
    local: pin.SE3
    radius: float  # of a sphere round the shape's centre that holds it


def _bounding_radius(geometry: coal.CollisionGeometry) -> float:
    geometry.computeLocalAABB()
    box = geometry.aabb_local
    return float(np.linalg.norm(np.maximum(np.abs(box.min_), np.abs(box.max_))))


class RobotGeometry:
    """What a checker's mirrors share: the robot's shapes, which PyBullet link each belongs to, the arm's reach."""

    def __init__(self, checker: CollisionChecker) -> None:
        self.kinematics = checker.kinematics
        robot = checker.world.robot
        client, body = robot.client, robot.body
        path = str(resolved_urdf(robot.spec))
        self.model = _full_model_from(path)
        self.shapes = _robot_geometry(path)
        self.planned = np.array([self.model.joints[self.model.getJointId(n)].idx_q for n in self.kinematics.joint_names])
        self.joints: list[tuple[int, int, int]] = []  # (PyBullet joint, pinocchio q index, nq)
        for j in range(client.getNumJoints(body)):
            name = client.getJointInfo(body, j)[1].decode()
            if self.model.existJointName(name):
                joint = self.model.joints[self.model.getJointId(name)]
                if joint.nq in (1, 2):
                    self.joints.append((j, joint.idx_q, joint.nq))
        links = {client.getJointInfo(body, j)[12].decode(): j for j in range(client.getNumJoints(body))}
        links[client.getBodyInfo(body)[0].decode()] = -1
        self.link = [links.get(self.model.frames[obj.parentFrame].name) for obj in self.shapes.geometryObjects]
        missing = sorted(set(checker.all_links) - set(self.link))
        if missing:
            raise ValueError(f"robot '{robot.spec.name}': PyBullet links {missing} have collision shapes that pinocchio's geometry model lacks")
        self.by_link: dict[int, list[int]] = {}
        for index, link in enumerate(self.link):
            self.by_link.setdefault(link, []).append(index)
        self.grown = [HULL_MARGIN if isinstance(obj.geometry, coal.ConvexBase) else 0.0 for obj in self.shapes.geometryObjects]
        self.reach = self._reach(set(checker.moving)) + REACH_SLACK

    def _reach(self, moving: set[int]) -> float:
        """A bound on how far from the base frame's origin a moving link's shape can come, over every arm configuration.

        Along the kinematic chain, a point of a shape lies at most the sum of the joints'
        offsets (and the shape's own extent) from the root; the torso's travel is added once.
        """
        bound = 0.0
        for index, obj in enumerate(self.shapes.geometryObjects):
            if self.link[index] not in moving:
                continue
            joint, length = obj.parentJoint, 0.0
            while joint > 0:
                length += float(np.linalg.norm(self.model.jointPlacements[joint].translation))
                joint = self.model.parents[joint]
            bound = max(bound, length + float(np.linalg.norm(obj.placement.translation)) + _bounding_radius(obj.geometry))
        return bound + float(max(abs(self.kinematics.upper[0]), abs(self.kinematics.lower[0])))

    def configuration(self, client_id: int, body: int) -> np.ndarray:
        """The full model's configuration as PyBullet's joints stand now."""
        q = pin.neutral(self.model)
        for joint, index, nq in self.joints:
            value = p.getJointState(body, joint, physicsClientId=client_id)[0]
            if nq == 1:
                q[index] = value
            else:  # a continuous joint (the wheels): cos, sin
                q[index : index + 2] = [np.cos(value), np.sin(value)]
        return q


def _obstacle_shapes(checker: CollisionChecker, cache: dict[tuple[int, int], list[_Shape]]) -> list[_Shape]:
    """Every obstacle link's shapes (read from PyBullet once per body and link: the homes' geometry does not change)."""
    cid = checker.world.client._client
    shapes = []
    for body in sorted(checker.obstacles()):
        for link in range(-1, p.getNumJoints(body, physicsClientId=cid)):
            key = (body, link)
            if key not in cache:
                cache[key] = []
                for shape in p.getCollisionShapeData(body, link, physicsClientId=cid):
                    geometry = _shape(shape[2], shape[3])
                    cache[key].append(_Shape(body, link, geometry, _pose(shape[5], shape[6]), _bounding_radius(geometry)))
            shapes += cache[key]
    return shapes


class CoalMirror:
    """Validity of arm configurations, as the PyBullet checker decides it, for one plan's world.

    Built from a :class:`CollisionChecker` at the start of a plan (the base, the other joints,
    the doors and the ignored contacts as they are then); nothing in the world moves during a
    plan, so the mirror holds for its whole search.
    """

    def __init__(self, checker: CollisionChecker) -> None:
        from himos_skills.manipulation.arm_planner import SELF_MARGIN, WORLD_MARGIN

        self.kinematics: ArmKinematics = checker.kinematics
        robot_geometry = checker.robot_geometry()
        self.model = robot_geometry.model
        self.data = self.model.createData()
        robot = checker.world.robot
        cid = robot.client._client
        self.q = robot_geometry.configuration(cid, robot.body)
        self._planned = robot_geometry.planned
        # the model's root is the base pose's frame (as ArmKinematics.forward): obstacles are placed in it
        pose = robot.pose
        c, s = np.cos(pose.yaw), np.sin(pose.yaw)
        base = pin.SE3(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.array([pose.x, pose.y, 0.0]))
        base_inverse = base.inverse()

        geometry = pin.GeometryModel()
        for obj in robot_geometry.shapes.geometryObjects:
            geometry.addGeometryObject(obj)
        frames: dict[tuple[int, int], pin.SE3] = {}
        obstacles: list[tuple[int, pin.SE3, coal.CollisionGeometry]] = []
        for shape in _obstacle_shapes(checker, checker.obstacle_shapes):
            key = (shape.body, shape.link)
            if key not in frames:
                if shape.link == -1:
                    frames[key] = _pose(*p.getBasePositionAndOrientation(shape.body, physicsClientId=cid))
                else:  # the link's inertial frame, which PyBullet's shape frames are relative to
                    state = p.getLinkState(shape.body, shape.link, computeForwardKinematics=True, physicsClientId=cid)
                    frames[key] = _pose(state[0], state[1])
            world = frames[key] * shape.local
            if np.linalg.norm(world.translation - base.translation) - shape.radius > robot_geometry.reach:
                continue  # beyond the arm's reach
            obstacles.append((shape.body, base_inverse * world, shape.geometry))
        first_obstacle = geometry.ngeoms
        for k, (_, placement, shape_geometry) in enumerate(obstacles):
            geometry.addGeometryObject(pin.GeometryObject(f"obstacle_{k}", 0, 0, placement, shape_geometry))

        moving = set(checker.moving)
        if checker.ignore_padding:
            moving -= checker.padding
        margins = []
        for index, link in enumerate(robot_geometry.link):
            if link not in moving:
                continue
            gripper = link in checker.gripper
            for k, (body, _, _) in enumerate(obstacles):
                if (link, body) in checker.ignored or (gripper and (-1, body) in checker.ignored):
                    continue
                geometry.addCollisionPair(pin.CollisionPair(index, first_obstacle + k))
                margins.append(WORLD_MARGIN + robot_geometry.grown[index])
        for a, b in checker.self_pairs:
            if checker.ignore_padding and (a in checker.padding or b in checker.padding):
                continue
            for ga in robot_geometry.by_link.get(a, []):
                for gb in robot_geometry.by_link.get(b, []):
                    geometry.addCollisionPair(pin.CollisionPair(ga, gb))
                    margins.append(SELF_MARGIN + robot_geometry.grown[ga] + robot_geometry.grown[gb])
        self.geometry = geometry
        self.geometry_data = geometry.createData()
        for request, margin in zip(self.geometry_data.collisionRequests, margins):
            request.security_margin = margin - TOUCHING
        self.pairs = len(margins)
        self.broadphase = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(self.model, self.geometry, self.geometry_data)
        self.checks = 0

    def valid(self, q: np.ndarray) -> bool:
        """Whether arm configuration ``q`` (the planned joints, in ``ArmKinematics`` order) is free.

        Forward kinematics, the shapes' placements and a dynamic AABB tree's broad phase (its
        boxes grown by the pairs' margins) run in C++; only the pairs the tree finds close go
        to coal's exact test, and the first collision ends the check.
        """
        self.checks += 1
        self.q[self._planned] = q
        return not pin.computeCollisions(self.model, self.data, self.broadphase, self.q, True)
