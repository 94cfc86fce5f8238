"""Articulated task objects in PyBullet: hinged doors, cabinets, drawer units, and targets.

Their geometry and thresholds live in ``sim/objects/objects.yaml`` and the URDF templates
beside it; this module renders a template with the instance's sizes, loads it into one
client, and reads and sets the opening joint. Whether something is open is always read
from its joint, never assumed (design.md section 3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Literal

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient
from pydantic import BaseModel, ConfigDict, Field

from himos_skills.io.yaml_source import load_yaml, validate
from himos_skills.paths import OBJECTS_DIR
from himos_skills.sim.apartment import Door
from himos_skills.sim.urdf_cache import cached_file

ContainerKind = Literal["cabinet", "drawer"]
PARKED_Z = -20.0  # unused pooled bodies wait far below the floor, out of every view
DOOR_STOP_OVERLAP = 0.03  # m the drawn leaf reaches past each end of the colliding one
DRAWER_HANDLE_REACH = 0.06
CABINET_DOOR_THICKNESS = 0.04  # m, as cabinet.urdf.in  # m the handle stands out of a drawer's front
PARKING_SPACING = 5.0  # m between parked bodies: overlapping ones would cost contact solving


def parking_spot(body: int) -> list[float]:
    """A spot below the floor of its own for each pooled body."""
    return [PARKING_SPACING * body, 0.0, PARKED_Z]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class InteriorOffset(_Strict):
    x: float
    y: float
    z: float


class Approach(_Strict):
    """Where the robot stands to open a container, from its front face."""

    distance: float = Field(gt=0.0, description="metres out from the front face")
    lateral: float = Field(0.0, description="metres sideways, + towards the hinge side (container's +y)")


class ContainerModel(_Strict):
    template: str
    width: float = Field(gt=0.2)
    depth: float = Field(gt=0.2)
    height: float = Field(gt=0.3)
    joint: str
    open_threshold: float = Field(gt=0)
    magic_open_position: float = Field(gt=0)
    interior: InteriorOffset
    approach: Approach

    def approach_point(self, x: float, y: float, yaw: float) -> tuple[float, float]:
        """World xy where the robot stands to open this container placed at (x, y, yaw)."""
        forward = self.depth / 2 + self.approach.distance
        c, s = math.cos(yaw), math.sin(yaw)
        return (x + forward * c - self.approach.lateral * s, y + forward * s + self.approach.lateral * c)


class DoorModel(_Strict):
    template: str
    height: float
    thickness: float
    open_threshold: float
    magic_open_position: float
    max_angle: float
    handle_height: float
    closed_hold_torque: float
    locked_hold_torque: float


class TargetModel(_Strict):
    category: str
    hidden: bool
    shape: Literal["box", "cylinder"]
    size: list[float] = Field(min_length=2, max_length=3)
    rgba: tuple[float, float, float, float]

    @property
    def height(self) -> float:
        return self.size[1] if self.shape == "cylinder" else self.size[2]


class ObjectCatalog(_Strict):
    containers: dict[ContainerKind, ContainerModel]
    doors: DoorModel
    targets: list[TargetModel] = Field(min_length=1)

    @property
    def categories(self) -> list[str]:
        return [t.category for t in self.targets]

    def target(self, category: str) -> TargetModel:
        return next(t for t in self.targets if t.category == category)

    def with_approach(self, approach: dict[ContainerKind, Approach]) -> "ObjectCatalog":
        """This catalog as one robot sees it: its own approach offsets in front of each container kind.

        A World holds its robot's catalog, so the episode sampler (which checks that every
        container's approach point can be reached) and the navigation to it use the same
        point. Kinds the robot names no offset for keep ``objects.yaml``'s.
        """
        containers = {kind: model.model_copy(update={"approach": approach.get(kind, model.approach)}) for kind, model in self.containers.items()}
        if containers == self.containers:
            return self
        return self.model_copy(update={"containers": containers})


@cache
def object_catalog(path: Path = OBJECTS_DIR / "objects.yaml") -> ObjectCatalog:
    return validate(load_yaml(path), ObjectCatalog)


def _render_template(template: str, values: dict[str, float | str]) -> Path:
    """Fill a URDF template and return its verified, content-named file in the URDF cache."""
    text = (OBJECTS_DIR / template).read_text().format(**{k: (f"{v:.5f}" if isinstance(v, float) else v) for k, v in values.items()})
    return cached_file("objects", Path(template).name.split(".")[0], text)


def _link_index(client: BulletClient, body: int, name: str) -> int:
    for j in range(client.getNumJoints(body)):
        if client.getJointInfo(body, j)[12].decode() == name:
            return j
    raise KeyError(f"link '{name}' not in body {body}")


def _joint_index(client: BulletClient, body: int, name: str) -> int:
    for j in range(client.getNumJoints(body)):
        if client.getJointInfo(body, j)[1].decode() == name:
            return j
    raise KeyError(f"joint '{name}' not in body {body}")


@dataclass
class Articulated:
    """Something with one opening joint and a handle: a door, a cabinet or a drawer unit."""

    client: BulletClient
    body: int
    joint: int
    handle_link: int
    open_threshold: float
    magic_open_position: float
    hold_torque: float

    @property
    def joint_position(self) -> float:
        return float(self.client.getJointState(self.body, self.joint)[0])

    @property
    def is_open(self) -> bool:
        return self.joint_position >= self.open_threshold

    def set_joint_position(self, position: float) -> None:
        self.client.resetJointState(self.body, self.joint, position, 0.0)
        self.hold()

    def hold(self) -> None:
        """Resist motion with a friction-like motor, so only a real push moves the joint."""
        self.client.setJointMotorControl2(self.body, self.joint, p.VELOCITY_CONTROL, targetVelocity=0.0, force=self.hold_torque)

    def handle_position(self) -> np.ndarray:
        return np.array(self.client.getLinkState(self.body, self.handle_link)[4])


@dataclass
class DoorBody(Articulated):
    spec: Door = field(default=None)  # type: ignore[assignment]

    @property
    def locked(self) -> bool:
        return self.spec.locked


def spawn_door(client: BulletClient, door: Door, catalog: ObjectCatalog) -> DoorBody:
    """Load one door into the client at its hinge, closed (and held, or locked)."""
    model = catalog.doors
    leaf = door.width - 0.02  # a small gap to the frame so the closed leaf does not touch walls
    urdf = _render_template(
        model.template,
        {
            "axis_sign": f"{door.swing_sign:+.0f}",
            "max_angle": model.max_angle,
            "leaf": leaf,
            "visual_leaf": leaf + 2 * DOOR_STOP_OVERLAP,
            "half_leaf": leaf / 2 + 0.01,
            "thickness": model.thickness,
            "height": model.height,
            "half_height": model.height / 2,
            "handle_x": leaf - 0.07,
            "handle_z": model.handle_height,
            "handle_depth": model.thickness + 0.12,
        },
    )
    orientation = client.getQuaternionFromEuler([0, 0, door.yaw])
    body = client.loadURDF(str(urdf), [door.hinge[0], door.hinge[1], 0.0], orientation, useFixedBase=True)
    torque = model.locked_hold_torque if door.locked else model.closed_hold_torque
    result = DoorBody(
        client=client,
        body=body,
        joint=_joint_index(client, body, "hinge"),
        handle_link=_link_index(client, body, "handle"),
        open_threshold=model.open_threshold,
        magic_open_position=model.magic_open_position,
        hold_torque=torque,
        spec=door,
    )
    result.set_joint_position(0.0)
    return result


@dataclass
class ContainerBody(Articulated):
    """A pooled cabinet or drawer unit; placed per episode, parked below the floor otherwise."""

    kind: ContainerKind = "cabinet"
    model: ContainerModel = field(default=None)  # type: ignore[assignment]
    interior_link: int = -1  # link that a hidden target rides with (-1 = the carcass)
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)  # x, y, yaw when placed
    placed: bool = False

    def place(self, x: float, y: float, yaw: float) -> None:
        self.pose = (x, y, yaw)
        self.placed = True
        orientation = self.client.getQuaternionFromEuler([0, 0, yaw])
        self.client.resetBasePositionAndOrientation(self.body, [x, y, 0.0], orientation)
        self.set_joint_position(0.0)

    def park(self) -> None:
        self.placed = False
        self.client.resetBasePositionAndOrientation(self.body, parking_spot(self.body), [0, 0, 0, 1])

    def footprint(self) -> np.ndarray:
        return box_corners(self.pose[0], self.pose[1], self.pose[2], self.model.depth, self.model.width)

    def approach_point(self) -> tuple[float, float]:
        return self.model.approach_point(*self.pose)

    def open_part_footprint(self) -> np.ndarray:
        """Footprint of the moving part where it stands now (an open cabinet door, a pulled drawer)."""
        return open_part_footprint(self.kind, self.model, *self.pose, self.joint_position)

    def interior_pose(self) -> tuple[np.ndarray, tuple[float, ...]]:
        """World pose where a hidden target stands (follows the drawer when it slides)."""
        if self.interior_link >= 0:
            state = self.client.getLinkState(self.body, self.interior_link)
            pos, orn = state[4], state[5]
        else:
            pos, orn = self.client.getBasePositionAndOrientation(self.body)
        offset = self.model.interior
        world_pos, world_orn = self.client.multiplyTransforms(pos, orn, [offset.x, offset.y, offset.z], [0, 0, 0, 1])
        return np.array(world_pos), world_orn


def open_part_footprint(kind: ContainerKind, model: ContainerModel, x: float, y: float, yaw: float, q: float) -> np.ndarray:
    """Footprint of a container's moving part at joint position ``q``, placed at (x, y, yaw)."""
    c, s = math.cos(yaw), math.sin(yaw)
    front = model.depth / 2
    if kind == "drawer":
        out = q + DRAWER_HANDLE_REACH  # the part of the drawer outside the carcass, handle included
        centre = front + out / 2
        return box_corners(x + centre * c, y + centre * s, yaw, out, model.width)
    half = model.width / 2  # the hinge is on the front's left edge (container +y)
    hinge = np.array([x + front * c - half * s, y + front * s + half * c])
    leaf_yaw = yaw - math.pi / 2 + q  # closed: along the front towards -y; opens outwards
    tip = hinge + model.width * np.array([math.cos(leaf_yaw), math.sin(leaf_yaw)])
    mid = (hinge + tip) / 2
    return box_corners(float(mid[0]), float(mid[1]), leaf_yaw, model.width, CABINET_DOOR_THICKNESS)


def grow_box(corners: np.ndarray, margin: float) -> np.ndarray:
    """A rectangle's corners (4, 2) moved ``margin`` outwards along both of its axes.

    Grids mark the cells whose centres lie inside a polygon; a 4 cm door leaf between two
    centres would mark none, so thin parts are grown before they are rasterised.
    """
    centre = corners.mean(axis=0)
    along = (corners[1] - corners[0]) / max(np.linalg.norm(corners[1] - corners[0]), 1e-9)
    across = (corners[3] - corners[0]) / max(np.linalg.norm(corners[3] - corners[0]), 1e-9)
    grown = [corner + margin * (np.sign((corner - centre) @ along) * along + np.sign((corner - centre) @ across) * across) for corner in corners]
    return np.array(grown)


def box_corners(x: float, y: float, yaw: float, size_x: float, size_y: float) -> np.ndarray:
    """Corners (4, 2) of a yawed rectangle centred at (x, y)."""
    hx, hy = size_x / 2, size_y / 2
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return local @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def spawn_container(client: BulletClient, kind: ContainerKind, catalog: ObjectCatalog, rgba: str = "0.55 0.42 0.3 1") -> ContainerBody:
    model = catalog.containers[kind]
    w, d, h = model.width, model.depth, model.height
    common = {
        "width": w,
        "depth": d,
        "height": h,
        "half_height": h / 2,
        "half_width": w / 2,
        "side_y": w / 2 - 0.01,
        "back_x": d / 2 - 0.01,
        "front_x": d / 2,
        "top_z": h - 0.015,
        "rgba": rgba,
        "front_rgba": "0.72 0.58 0.42 1",
    }
    if kind == "cabinet":
        values = {**common, "handle_y": w - 0.06, "handle_z": h * 0.6}
    else:
        drawer_height = 0.22
        block_height = h - 0.03 - drawer_height - 0.02
        opening = (h - 0.03) - (block_height + 0.005)  # from the drawer floor to the top plate
        values = {
            **common,
            "block_height": block_height,
            "block_half": block_height / 2,
            "drawer_z": block_height + 0.005,
            "max_travel": d - 0.05,
            "drawer_depth": d - 0.04,
            "drawer_width": w - 0.05,
            "drawer_height": drawer_height - 0.02,
            "drawer_half_h": (drawer_height - 0.02) / 2,
            "drawer_front_x": (d - 0.04) / 2,
            "drawer_side_y": (w - 0.05) / 2 - 0.01,
            "front_width": w - 0.03,
            "front_height": opening,
            "front_half": opening / 2 - 0.005,
            "handle_x": (d - 0.04) / 2 + 0.03,
        }
    urdf = _render_template(model.template, values)
    body = client.loadURDF(str(urdf), [0.0, 0.0, PARKED_Z], useFixedBase=True)
    joint = _joint_index(client, body, model.joint)
    container = ContainerBody(
        client=client,
        body=body,
        joint=joint,
        handle_link=_link_index(client, body, "handle"),
        open_threshold=model.open_threshold,
        magic_open_position=model.magic_open_position,
        hold_torque=catalog.doors.closed_hold_torque,
        kind=kind,
        model=model,
        interior_link=_link_index(client, body, "drawer") if kind == "drawer" else -1,
    )
    container.park()
    return container


@dataclass
class TargetBody:
    """A pooled target object of one category."""

    client: BulletClient
    body: int
    model: TargetModel
    container: ContainerBody | None = None  # where it hides, if hidden
    position: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, PARKED_Z]))

    @property
    def category(self) -> str:
        return self.model.category

    @property
    def placed(self) -> bool:
        return self.position[2] > PARKED_Z / 2

    def place_free(self, x: float, y: float) -> None:
        self.container = None
        self._put(np.array([x, y, self.model.height / 2 + 0.002]), (0, 0, 0, 1))

    def place_in(self, container: ContainerBody) -> None:
        self.container = container
        self.follow_container()

    def follow_container(self) -> None:
        """Keep a hidden target inside its container (it rides with a sliding drawer)."""
        if self.container is None:
            return
        pos, orn = self.container.interior_pose()
        self._put(pos + np.array([0.0, 0.0, self.model.height / 2 + 0.002]), orn)

    def park(self) -> None:
        self.container = None
        self._put(np.array(parking_spot(self.body)), (0, 0, 0, 1))

    def _put(self, position: np.ndarray, orientation: tuple[float, ...]) -> None:
        self.position = position
        self.client.resetBasePositionAndOrientation(self.body, position.tolist(), orientation)


TARGET_FOOTPRINT_MARGIN = 0.02  # m around a free target's base


def target_footprint(model: TargetModel, x: float, y: float) -> np.ndarray:
    """The square a free-standing target blocks on the floor (for planning and sampling)."""
    size = (2 * model.size[0] if model.shape == "cylinder" else max(model.size[:2])) + TARGET_FOOTPRINT_MARGIN
    return box_corners(x, y, 0.0, size, size)


def spawn_target(client: BulletClient, model: TargetModel) -> TargetBody:
    if model.shape == "cylinder":
        radius, length = model.size[0], model.size[1]
        collision = client.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=length)
        visual = client.createVisualShape(p.GEOM_CYLINDER, radius=radius, length=length, rgbaColor=model.rgba)
    else:
        half = [s / 2 for s in model.size]
        collision = client.createCollisionShape(p.GEOM_BOX, halfExtents=half)
        visual = client.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=model.rgba)
    body = client.createMultiBody(0.0, collision, visual, basePosition=[0.0, 0.0, PARKED_Z])
    return TargetBody(client=client, body=body, model=model)
