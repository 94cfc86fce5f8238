"""The World: one PyBullet client holding an apartment, its task objects and a robot.

One client per World and no process-global state, so several worlds (and envs) live in one
process (design.md section 1). Static walls are merged into one compound body and furniture
into another, because TinyRenderer's cost grows with the bodies and geometry in view
(design.md section 6). Containers and targets are pooled: built once when the apartment is
loaded and placed or parked per episode, which keeps a reset well under 0.5 s.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient

from himos_skills.sim.apartment import Apartment
from himos_skills.sim.base_speed import PAPER_BASE_SPEED, BaseSpeed
from himos_skills.sim.camera import Camera, CameraConfig, Frame
from himos_skills.sim.objects import (
    Articulated,
    ContainerBody,
    DoorBody,
    ObjectCatalog,
    TargetBody,
    object_catalog,
    spawn_container,
    spawn_door,
    spawn_target,
)
from himos_skills.sim.occupancy import wall_boxes
from himos_skills.sim.quiet import quiet_stdout
from himos_skills.sim.robot import BasePose, Robot
from himos_skills.sim.robots import robot_spec
from himos_skills.sim.semantics import SemanticClass, SemanticTable

if TYPE_CHECKING:
    from himos_skills.sim.episode import EpisodeLayout

CONTAINERS_PER_KIND = 3  # the pool holds enough of each kind for three per episode
FLOOR_RGBA = [0.86, 0.84, 0.78, 1.0]
WALL_RGBA = [0.93, 0.93, 0.95, 1.0]
FURNITURE_RGBA = [0.45, 0.5, 0.58, 1.0]
SETTLED_VELOCITY = 1e-3  # rad/s or m/s: slower joints count as still
COLLISION_MARGIN = 0.005
LEAVE_CONTACT_GAIN = 0.001  # m a move out of a touch must gain, summed over what it touches (World._move_out_of_contact)
MAX_COMPOUND_SHAPES = 16
START_HEADINGS = 24  # headings (15 degrees apart) tried for a start pose that touches something
START_AHEAD = 0.1  # m a start must let the base drive ahead, from its heading or one it turns to on the spot (see World._turn_to_move_at_start)
# the third-person picture: a camera behind and above the robot, looking past it
THIRD_PERSON_SIZE = 192
THIRD_PERSON_BACK = 1.6  # m behind the base
THIRD_PERSON_HEIGHT = 2.2  # m above the floor
THIRD_PERSON_AHEAD = 0.8  # m ahead of the base, where it looks
THIRD_PERSON_TARGET_HEIGHT = 0.6
THIRD_PERSON_FOV = 70.0  # PyBullet's MAX_COMPOUND_COLLISION_SHAPES  # m: a robot link closer than this to an obstacle is in collision


@dataclass(frozen=True)
class WorldConfig:
    """Simulation settings. ``control_dt`` is one low-level step of the task; ``base_speed``
    scales a base command in [-1, 1] (the paper's 1.0 m/s and 2.0 rad/s; ``ROBOT_BASE_SPEED``
    for the robot description's own limits, :mod:`himos_skills.sim.base_speed`)."""

    control_dt: float = 0.1  # s per low-level step (10 Hz, as iGibson's navigation tasks)
    physics_substeps: int = 4  # physics steps per control step, for the physical openings
    gravity: float = -9.81
    base_speed: BaseSpeed = PAPER_BASE_SPEED


@dataclass(frozen=True)
class BaseStep:
    """What one base command did."""

    moved: float  # metres the base travelled
    collided: bool
    command: np.ndarray | None = None  # the command taken (one of the fallbacks where the first was refused); None if none was


class World:
    """An apartment loaded into its own PyBullet client, with pools for per-episode objects."""

    def __init__(
        self,
        apartment: Apartment,
        robot: str = "tiago",
        camera: CameraConfig = CameraConfig(),
        config: WorldConfig = WorldConfig(),
        catalog: ObjectCatalog | None = None,
    ) -> None:
        self.apartment = apartment
        self.config = config
        spec = robot_spec(robot)  # raises with the known names first, before any client exists
        # the robot's own approach offsets: the sampler and the navigation then agree on them
        self.catalog = (catalog or object_catalog()).with_approach(spec.approach.containers)
        with quiet_stdout():  # "pybullet build time" and argv banners
            self.client = BulletClient(connection_mode=p.DIRECT)
        self.client.setGravity(0, 0, config.gravity)
        self.client.setPhysicsEngineParameter(
            fixedTimeStep=config.control_dt / config.physics_substeps, numSubSteps=1, enableFileCaching=1
        )
        self.semantics = SemanticTable()
        self.floor = self._build_floor()
        self.walls = self._build_boxes(self._wall_boxes(), WALL_RGBA, SemanticClass.WALL)
        # a legged item is its top and four legs (format 2): a target fits under it, sight passes below
        furniture = [(centre, half, f.yaw) for f in apartment.furniture for centre, half in f.boxes()]
        self.furniture = self._build_boxes(furniture, FURNITURE_RGBA, SemanticClass.OBSTACLE) if furniture else []
        self.doors: list[DoorBody] = [spawn_door(self.client, d, self.catalog) for d in apartment.doors]
        self.container_pool: list[ContainerBody] = [
            spawn_container(self.client, kind, self.catalog) for kind in self.catalog.containers for _ in range(CONTAINERS_PER_KIND)
        ]
        self.target_pool: dict[str, TargetBody] = {m.category: spawn_target(self.client, m) for m in self.catalog.targets}
        self.robot = Robot(self.client, spec, config.base_speed)
        self.camera = Camera(self.client, camera)
        self.containers: list[ContainerBody] = []
        self.targets: list[TargetBody] = []
        self._static_obstacles = {*self.walls, *self.furniture, *(d.body for d in self.doors)}
        self._obstacles: set[int] = set(self._static_obstacles)
        self._index_instances()

    # ----------------------------------------------------------------- building
    def _build_floor(self) -> int:
        (x0, y0), (x1, y1) = self.apartment.bounds
        half = [(x1 - x0) / 2 + 1.0, (y1 - y0) / 2 + 1.0, 0.05]
        centre = [(x0 + x1) / 2, (y0 + y1) / 2, -0.05]
        shape = self.client.createCollisionShape(p.GEOM_BOX, halfExtents=half)
        visual = self.client.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=FLOOR_RGBA)
        body = self.client.createMultiBody(0.0, shape, visual, basePosition=centre)
        self.semantics.set_stuff(body, SemanticClass.FLOOR)
        return body

    def _wall_boxes(self) -> list[tuple[tuple[float, float, float], tuple[float, float, float], float]]:
        """Wall boxes from the same footprints the occupancy grid uses (one geometry for both)."""
        t, h = self.apartment.wall_thickness, self.apartment.wall_height
        boxes = []
        for corners in wall_boxes(self.apartment.walls, t):
            a, b, c = corners[0], corners[1], corners[2]
            length, width = float(np.linalg.norm(b - a)), float(np.linalg.norm(c - b))
            centre = corners.mean(axis=0)
            yaw = math.atan2(b[1] - a[1], b[0] - a[0])
            boxes.append(((float(centre[0]), float(centre[1]), h / 2), (length / 2, width / 2, h / 2), yaw))
        return boxes

    def _build_boxes(self, boxes: list, rgba: list[float], kind: SemanticClass) -> list[int]:
        """Few static bodies made of many boxes: few bodies keep TinyRenderer fast.

        PyBullet keeps at most ``MAX_COMPOUND_SHAPES`` shapes of one compound and silently
        drops the rest (a wall that is drawn but does not collide), so boxes go in chunks.
        """
        return [self._build_compound(boxes[i : i + MAX_COMPOUND_SHAPES], rgba, kind) for i in range(0, len(boxes), MAX_COMPOUND_SHAPES)]

    def _build_compound(self, boxes: list, rgba: list[float], kind: SemanticClass) -> int:
        positions = [list(b[0]) for b in boxes]
        halves = [list(b[1]) for b in boxes]
        orientations = [list(self.client.getQuaternionFromEuler([0, 0, b[2]])) for b in boxes]
        n = len(boxes)
        collision = self.client.createCollisionShapeArray(
            shapeTypes=[p.GEOM_BOX] * n, halfExtents=halves, collisionFramePositions=positions, collisionFrameOrientations=orientations
        )
        visual = self.client.createVisualShapeArray(
            shapeTypes=[p.GEOM_BOX] * n, halfExtents=halves, visualFramePositions=positions, visualFrameOrientations=orientations
        )
        body = self.client.createMultiBody(0.0, collision, visual, basePosition=[0, 0, 0])
        self.client.changeVisualShape(body, -1, rgbaColor=rgba)
        self.semantics.set_stuff(body, kind)
        return body

    def _index_instances(self) -> None:
        table = self.semantics
        table.clear_instances()
        for i, door in enumerate(self.doors):
            table.add_instance(door.body, SemanticClass.DOOR, door.spec.name, i)
        for i, container in enumerate(self.containers):
            table.add_instance(container.body, SemanticClass.CONTAINER, f"{container.kind}_{i}", i)
        for i, target in enumerate(self.targets):
            table.add_instance(target.body, SemanticClass.TARGET, target.category, i)
        table.rebuild(self.client.getNumBodies())

    def open_door_count(self) -> int:
        """How many doors are open now: selectors retry what had no path once this changes."""
        return sum(door.is_open for door in self.doors)

    # ----------------------------------------------------------------- episodes
    def apply_layout(self, layout: "EpisodeLayout") -> None:
        """Place this episode's containers, targets and robot; close every door; drop any grasp left over.

        The world makes no constraints of its own; a skill's grasp (a point constraint from the
        gripper to a handle) that an earlier episode left behind would tether a pooled object
        to where that gripper had been, so every constraint goes.
        """
        for index in reversed(range(self.client.getNumConstraints())):
            self.client.removeConstraint(self.client.getConstraintUniqueId(index))
        for door in self.doors:
            door.set_joint_position(0.0)
        for container in self.container_pool:
            container.park()
        for target in self.target_pool.values():
            target.park()
        free = {kind: [c for c in self.container_pool if c.kind == kind] for kind in self.catalog.containers}
        self.containers = []
        for placement in layout.containers:
            container = free[placement.kind].pop()
            container.place(placement.x, placement.y, placement.yaw)
            self.containers.append(container)
        self.targets = []
        for placement in layout.targets:
            target = self.target_pool[placement.category]
            if placement.container is None:
                target.place_free(placement.x, placement.y)
            else:
                target.place_in(self.containers[placement.container])
            self.targets.append(target)
        self._obstacles = set(self._static_obstacles) | {c.body for c in self.containers} | {
            t.body for t in self.targets if t.container is None
        }
        self.robot.set_rest_configuration()
        self.robot.set_pose(BasePose(*layout.start))
        if self.robot_in_collision():
            self._turn_clear_at_start()
        if self._wedged():
            self._turn_to_move_at_start()
        self._index_instances()

    def _turn_clear_at_start(self) -> None:
        """Turn a robot that starts touching something to the nearest heading where it does not.

        The sampler stands the robot on its planning disk (``base_radius``, the width), with a
        random heading; a base longer than it is wide (TIAGo Pro: 0.77 by 0.55 m) can then reach
        a wall or furniture with its front or back (5 of 88 TIAGo Pro starts), and every step
        of the episode would count a collision. Headings are tried nearest first; a robot that
        fits the disk at every heading (TIAGo) never gets here, so its starts stay as drawn.
        """
        self._turn_to_nearest_heading(self._free_at)

    def _free_at(self, pose: BasePose) -> bool:
        self.robot.set_pose(pose)
        return not self.robot_in_collision()

    def _free_ahead(self, pose: BasePose) -> bool:
        return self._free_at(BasePose(pose.x + START_AHEAD * math.cos(pose.yaw), pose.y + START_AHEAD * math.sin(pose.yaw), pose.yaw))

    def _can_move_from(self, pose: BasePose) -> bool:
        """Whether the base at ``pose`` can drive ``START_AHEAD`` ahead, there or at a heading it turns to on the spot (every 5 degrees, either way, until a heading touches something); the base is put back."""
        try:
            if self._free_ahead(pose):
                return True
            for sign in (1.0, -1.0):
                for k in range(1, 37):
                    turned = BasePose(pose.x, pose.y, pose.yaw + sign * math.radians(5 * k))
                    if not self._free_at(turned):
                        break
                    if self._free_ahead(turned):
                        return True
            return False
        finally:
            self.robot.set_pose(pose)

    def _wedged(self) -> bool:
        """Whether the robot stands where it cannot drive ahead at any heading it can turn to (see :meth:`_turn_to_move_at_start`)."""
        return not self.robot_in_collision() and not self._can_move_from(self.robot.pose)

    def _turn_to_move_at_start(self) -> None:
        """Turn a robot that starts wedged to the nearest heading (of ``START_HEADINGS``) at which it stands free and can drive ``START_AHEAD`` ahead.

        TIAGo Pro's 0.77 m base drawn across a 1 m corridor, facing the wall 4 cm off its front
        (unseen_07, k = 6, seed 0): it could not turn, its local exploration drove into the wall
        for 998 steps (599 collisions, 0 m) and its map never grew past the wall; the episode
        was lost by every tree. 9 of the 126 TIAGo Pro starts of the unseen protocol's seeds
        0-2 are wedged so (none of TIAGo's: its base turns wherever it fits). A heading along
        the corridor is one a robot is left in; headings are tried nearest first, as for a
        start that touches something.
        """
        self._turn_to_nearest_heading(lambda pose: self._free_at(pose) and self._free_ahead(pose))

    def _turn_to_nearest_heading(self, accept: Callable[[BasePose], bool]) -> None:
        """Turn the robot to the nearest of ``START_HEADINGS`` headings that ``accept`` takes; left as it was if none."""
        pose = self.robot.pose
        for k in range(1, START_HEADINGS // 2 + 1):
            for sign in (1.0, -1.0):
                candidate = BasePose(pose.x, pose.y, math.remainder(pose.yaw + sign * k * 2 * math.pi / START_HEADINGS, 2 * math.pi))
                if accept(candidate):
                    self.robot.set_pose(candidate)
                    return
        self.robot.set_pose(pose)

    # ----------------------------------------------------------------- stepping
    def robot_in_collision(self) -> bool:
        """Whether any robot link touches an obstacle (walls, furniture, doors, containers, targets)."""
        return bool(self.colliding_bodies(first_only=True))

    def body_name(self, body: int) -> str:
        """A readable name of an obstacle body, for messages."""
        if body in self.walls:
            return "a wall"
        if body in self.furniture:
            return "furniture"
        for door in self.doors:
            if door.body == body:
                return f"door {door.spec.name}"
        for i, container in enumerate(self.containers):
            if container.body == body:
                return f"{container.kind}_{i}"
        for target in self.targets:
            if target.body == body:
                return f"target {target.category}"
        return f"body {body}"

    def colliding_bodies(self, first_only: bool = False) -> list[int]:
        """Obstacle bodies a robot link touches now."""
        client, robot = self.client, self.robot.body
        aabb = client.getAABB  # bound once: each attribute of a BulletClient is a new partial
        boxes = np.array([aabb(robot, link) for link in range(-1, client.getNumJoints(robot))])
        lo, hi = boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)
        nearby = client.getOverlappingObjects(lo.tolist(), hi.tolist()) or []
        touching = []
        for body in sorted({body for body, _ in nearby if body in self._obstacles}):
            if client.getClosestPoints(robot, body, COLLISION_MARGIN):
                touching.append(body)
                if first_only:
                    break
        return touching

    def contact_points(self, pose: BasePose) -> np.ndarray:
        """Where the robot at ``pose`` would touch obstacles: (n, 2) world xy of the points on the obstacles.

        What a driven base ran into, for a replan around it (skills.motion); the robot is put
        back where it was.
        """
        before = self.robot.pose
        self.robot.set_pose(pose)
        try:
            points = [
                point[6][:2] for body in self.colliding_bodies() for point in self.client.getClosestPoints(self.robot.body, body, COLLISION_MARGIN)
            ]
        finally:
            self.robot.set_pose(before)
        return np.array(points, dtype=float).reshape(-1, 2)

    def move_base(self, command: np.ndarray, fallbacks: Sequence[np.ndarray] = ()) -> BaseStep:
        """Drive the base for one control step; a colliding move is not taken.

        ``fallbacks``: commands tried in turn, in the same step, where ``command`` would collide
        (driven navigation passes the parts of TIAGo Pro's translate-and-turn command). The
        step collides only if every one of them does.
        """
        before = self.robot.pose
        for candidate in (command, *fallbacks):
            after = self.robot.integrate(candidate, self.config.control_dt)  # from the pose it had (restored below)
            self.robot.set_pose(after)
            if not self.robot_in_collision():
                return BaseStep(moved=math.hypot(after.x - before.x, after.y - before.y), collided=False, command=candidate)
            self.robot.set_pose(before)
        return self._move_out_of_contact(before, (command, *fallbacks))

    def _move_out_of_contact(self, before: BasePose, candidates: Sequence[np.ndarray]) -> BaseStep:
        """Where the robot already touches something, the first move that touches nothing new and nothing deeper, and less in all.

        Every move that ends touching is refused, so a robot that came to touch something
        without moving (a door leaf swung against its base, the arm tucked against a leaf)
        could never move again, even straight away from it: TIAGo stood against unseen_07's
        bathroom door 2.4 cm deep, free 0.2 m behind it, and 20 driven calls in a row stuck
        "after 0 of N waypoints" (SGoLAM+, k = 1, seed 2). Such a move counts as a collision
        (it still touches); the base stays where it was if every candidate touches anew or deeper.
        """
        touching = self.contact_depths()
        if touching:
            for candidate in candidates:
                after = self.robot.integrate(candidate, self.config.control_dt)
                self.robot.set_pose(after)
                now = self.contact_depths()
                self.robot.set_pose(before)
                gained = sum(now.get(body, COLLISION_MARGIN) - depth for body, depth in touching.items())
                if now.keys() <= touching.keys() and all(now[body] >= touching[body] for body in now) and gained > LEAVE_CONTACT_GAIN:
                    self.robot.set_pose(after)
                    return BaseStep(moved=math.hypot(after.x - before.x, after.y - before.y), collided=True, command=candidate)
        return BaseStep(moved=0.0, collided=True)

    def contact_depths(self) -> dict[int, float]:
        """The obstacle bodies the robot touches now, each with the signed distance of its deepest point (m; negative inside, up to ``COLLISION_MARGIN``)."""
        depths: dict[int, float] = {}
        for body in self.colliding_bodies():
            points = self.client.getClosestPoints(self.robot.body, body, COLLISION_MARGIN)
            if points:
                depths[body] = min(point[8] for point in points)
        return depths

    def base_move_collides(self, command: np.ndarray) -> bool:
        """Whether one control step of ``command`` would be refused by :meth:`move_base` (nothing moves)."""
        return self.base_collides_at(self.robot.integrate(command, self.config.control_dt))

    def base_collides_at(self, pose: BasePose) -> bool:
        """Whether the robot, as it is, would touch something with its base at ``pose`` (nothing moves)."""
        before = self.robot.pose
        self.robot.set_pose(pose)
        collides = self.robot_in_collision()
        self.robot.set_pose(before)
        return collides

    def teleport_base(self, pose: BasePose) -> bool:
        """Put the base at a pose if it is collision-free there (training-mode navigation)."""
        before = self.robot.pose
        self.robot.set_pose(pose)
        if self.robot_in_collision():
            self.robot.set_pose(before)
            return False
        return True

    def articulations(self) -> list[Articulated]:
        return [*self.doors, *self.containers]

    def is_settled(self) -> bool:
        """True when no door or container joint is moving (nothing for physics to do)."""
        return all(abs(self.client.getJointState(a.body, a.joint)[1]) < SETTLED_VELOCITY for a in self.articulations())

    def step_physics(self, force: bool = False) -> bool:
        """Advance physics by one control step if anything moves (or ``force``); returns whether it did.

        The base is kinematic and every door and container is held, so while the world is
        settled a physics step changes nothing; skipping it keeps a navigation step at the
        cost of its render (the articulated robot alone costs about 1 ms per physics step).
        Manipulation skills pass ``force=True`` while they push and pull.
        """
        if not force and self.is_settled():
            return False
        for _ in range(self.config.physics_substeps):
            self.client.stepSimulation()
        for target in self.targets:
            if target.container is not None and target.container.kind == "drawer":
                target.follow_container()
        return True

    def render(self) -> tuple[Frame, np.ndarray]:
        """One head-camera frame and its semantic label image."""
        position, rotation = self.robot.camera_pose()
        frame = self.camera.render(position, rotation)
        return frame, self.semantics.labels(frame.body)

    def third_person_image(self, size: int = THIRD_PERSON_SIZE) -> np.ndarray:
        """An RGB picture from behind and above the robot, with the robot shown.

        The head camera never sees the robot (it is transparent to it, design.md section 6);
        this view is for people watching an arm open a door. It is slow with TIAGo's meshes
        (about 40 ms), so pictures take it every few steps, never the policy.
        """
        pose = self.robot.pose
        heading = np.array([math.cos(pose.yaw), math.sin(pose.yaw), 0.0])
        eye = np.array([pose.x, pose.y, THIRD_PERSON_HEIGHT]) - THIRD_PERSON_BACK * heading
        target = np.array([pose.x, pose.y, THIRD_PERSON_TARGET_HEIGHT]) + THIRD_PERSON_AHEAD * heading
        view = self.client.computeViewMatrix(eye.tolist(), target.tolist(), [0, 0, 1])
        projection = self.client.computeProjectionMatrixFOV(THIRD_PERSON_FOV, 1.0, 0.05, 15.0)
        self.robot.set_visible(True)
        try:
            _, _, rgba, _, _ = self.client.getCameraImage(size, size, view, projection, renderer=p.ER_TINY_RENDERER)
        finally:
            self.robot.set_visible(False)
        return np.asarray(rgba, dtype=np.uint8).reshape(size, size, 4)[:, :, :3]

    # ----------------------------------------------------------------- objects
    def set_open(self, obj: Articulated, position: float | None = None) -> bool:
        """Set an object's joint (the "magic" opening); locked doors refuse. Returns is_open."""
        if isinstance(obj, DoorBody) and obj.locked:
            return False
        obj.set_joint_position(obj.magic_open_position if position is None else position)
        for target in self.targets:
            if target.container is obj:
                target.follow_container()
        return obj.is_open

    def close(self) -> None:
        if self.client is not None and self.client._client >= 0:
            self.client.disconnect()
            self.client._client = -1

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
