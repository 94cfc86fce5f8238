"""The apartment file: the static layout of one home (walls, doorways, doors, furniture).

An apartment is data, written by ``himos scenes generate`` or by hand, and validated on load
(see ``docs/apartment_format.md``). Everything that changes per episode (containers,
targets, the robot's start) is sampled on top of it by :mod:`himos_skills.sim.episode`.

Frame: metres, x to the right, y up (a top-down plan), z up from the floor; yaw in radians,
counter-clockwise from +x.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Sequence
from functools import cached_property
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, ValidationInfo, field_validator, model_validator
from pydantic_core import InitErrorDetails, PydanticCustomError

from himos_skills.errors import InputFileError, UnknownNameError
from himos_skills.io.yaml_source import load_yaml, validate
from himos_skills.paths import APARTMENTS_DIR

FORMAT = "himos-apartment/1"
# Format 2 (the v2 homes, issue #18) adds furniture with legs (an open underside a target may
# stand under) and leafless doorways (``openings``). A format-1 file reads as before.
FORMAT_V2 = "himos-apartment/2"
FORMATS = (FORMAT, FORMAT_V2)

# --- limits of an apartment file (docs/apartment_format.md, "Limits") -------------------
# Apartment files are untrusted input: a user's own home, or one passed around. Each number
# below bounds what one file can make the simulator, the occupancy grids or the drawings do.
#
# Every coordinate lies within this distance of the origin. PyBullet and the depth camera
# work in float32, whose spacing at 1000 m is 0.06 mm (finer than the millimetre files are
# written to); a home moved 1e7 m away rendered NaN depth and hung env.step.
MAX_COORDINATE = 1000.0  # m
# The bounding box of everything in the file spans at most this in x and in y. The shipped
# homes span at most 15 m; 50 m is a large villa. An occupancy grid at 5 cm is then at most
# about 1000 x 1000 cells; a 300 m home took minutes to rasterise, a 1e5 m one asked for TiBs.
MAX_EXTENT = 50.0  # m
# The shortest length where a length is meant: a furniture extent, a container strip. A
# thinner box is no obstacle at any grid resolution in use (5 cm), and a zero-length strip
# gave NaN sampling probabilities.
MIN_LENGTH = 0.01  # m
# Angles (door yaw, furniture yaw, container facing) are written within one turn either way;
# a larger angle is a typo (degrees for radians) and loses precision in cos/sin.
MAX_ANGLE = 2 * math.pi  # rad
WALL_HEIGHT_RANGE = (0.5, 5.0)  # m, exclusive below, inclusive above
WALL_THICKNESS_RANGE = (0.01, 0.5)  # m, exclusive below, inclusive above
MAX_FURNITURE_HEIGHT = WALL_HEIGHT_RANGE[1]  # m: nothing stands taller than the tallest wall
MAX_NAME_LENGTH = 100  # characters of a name or a room kind
# Items per list: a hundred times what a generated home holds, so hand-written homes are never
# short of them, while the quadratic steps (wall junctions, the geometry checks) stay fast.
MAX_ROOMS = 100
MAX_WALLS = 1000
MAX_DOORS = 200
MAX_FURNITURE = 1000
MAX_CONTAINER_AREAS = 500
MAX_OPENINGS = 200
# A leg thinner than this is no obstacle on a 5 cm grid; one wider than the item is a box.
MIN_LEG_THICKNESS = 0.02  # m


def _within_origin(value: float) -> float:
    if abs(value) > MAX_COORDINATE:
        raise ValueError(f"every coordinate must lie within {MAX_COORDINATE:g} m of the origin (see the limits in docs/apartment_format.md)")
    return value


def _printable(text: str) -> str:
    if not text.isprintable():
        raise ValueError("must be printable text (no control characters or line breaks)")
    return text


def _not_bool(value: Any) -> Any:
    # YAML reads yes/no/on/off as booleans, and pydantic would take them as 1.0 and 0.0
    if isinstance(value, bool):
        raise ValueError(f"must be a number, not the boolean {str(value).lower()}")
    return value


# Every number is finite (NaN and infinities are refused wherever they are written) and never
# a boolean. Text that reads as a number is taken, since PyYAML leaves ``1e5`` (no dot) a string.
Finite = Annotated[float, BeforeValidator(_not_bool), Field(allow_inf_nan=False)]
Coordinate = Annotated[Finite, AfterValidator(_within_origin)]
Point = tuple[Coordinate, Coordinate]
Angle = Annotated[Finite, Field(ge=-MAX_ANGLE, le=MAX_ANGLE)]
Name = Annotated[str, Field(min_length=1, max_length=MAX_NAME_LENGTH), AfterValidator(_printable)]

# The splits an apartment can belong to. Seen apartments are trained on and unseen ones are
# the test set, as in the paper. Validation apartments are ours: trained on by nothing and
# reported in no headline table, they are where we choose between trained selectors. If that
# choice were made on the seen split, it would favour whatever fits the training homes best.
# If it were made on the unseen split, the test would no longer be a test.
Split = Literal["seen", "unseen", "validation"]
SPLITS: tuple[str, ...] = ("seen", "unseen", "validation")
CUSTOM_SPLIT = "custom"  # a user's apartment that is in none of the shipped splits (the default)


def split_of_name(name: str) -> Split:
    """The split of an apartment from its name's prefix (``validation_02`` -> ``validation``)."""
    for split in SPLITS:
        if name.startswith(f"{split}_"):
            return split  # type: ignore[return-value]
    return "seen"

# A doorway narrower than this cannot be crossed by the shipped robots (TIAGo's base is
# 0.54 m across); the generator uses 0.9 m, as real interior doors.
MIN_DOOR_WIDTH = 0.7
MAX_DOOR_WIDTH = 1.6  # m, a wide double door


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Room(_Strict):
    """An axis-aligned room rectangle, used for drawing, labels and spawning."""

    name: Name
    kind: Name = Field(description="bedroom, kitchen, bathroom, living_room, corridor, ...")
    min: Point
    max: Point

    @model_validator(mode="after")
    def _ordered(self) -> "Room":
        if not (self.max[0] > self.min[0] and self.max[1] > self.min[1]):
            raise ValueError(f"room '{self.name}': max {self.max} must exceed min {self.min} in x and y")
        return self

    @property
    def area(self) -> float:
        return (self.max[0] - self.min[0]) * (self.max[1] - self.min[1])

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        return self.min[0] + margin <= x <= self.max[0] - margin and self.min[1] + margin <= y <= self.max[1] - margin


class Wall(_Strict):
    """A straight wall segment along its centre line; doorways are gaps between segments."""

    start: Point
    end: Point

    @model_validator(mode="after")
    def _not_degenerate(self) -> "Wall":
        if math.dist(self.start, self.end) < 1e-3:
            raise ValueError("wall start and end must differ (a wall needs a length)")
        return self

    @property
    def length(self) -> float:
        return math.dist(self.start, self.end)

    @property
    def yaw(self) -> float:
        return math.atan2(self.end[1] - self.start[1], self.end[0] - self.start[0])


class Door(_Strict):
    """A hinged door filling a doorway.

    ``hinge`` is the hinge axis on the wall centre line, ``yaw`` the direction from hinge to
    latch when closed, and ``opens`` the side the leaf swings to, seen from the hinge looking
    at the latch (left = counter-clockwise). Locked doors (those leading out of the apartment,
    design.md section 2) never open.
    """

    name: Name
    hinge: Point
    yaw: Angle
    width: Finite = Field(0.9, ge=MIN_DOOR_WIDTH, le=MAX_DOOR_WIDTH)
    opens: Literal["left", "right"] = "left"
    locked: bool = False

    @property
    def latch(self) -> Point:
        return (self.hinge[0] + self.width * math.cos(self.yaw), self.hinge[1] + self.width * math.sin(self.yaw))

    @property
    def center(self) -> Point:
        return ((self.hinge[0] + self.latch[0]) / 2, (self.hinge[1] + self.latch[1]) / 2)

    @property
    def swing_sign(self) -> float:
        """+1 if the leaf swings counter-clockwise about the hinge, -1 otherwise."""
        return 1.0 if self.opens == "left" else -1.0

    @property
    def normal(self) -> Point:
        """Unit normal of the doorway pointing to the side the door swings into."""
        s = self.swing_sign
        return (-s * math.sin(self.yaw), s * math.cos(self.yaw))

    def swing_side(self, xy: Sequence[float]) -> float:
        """Signed distance of a point from the doorway's line: positive on the side the leaf swings into."""
        (cx, cy), (nx, ny) = self.center, self.normal
        return (float(xy[0]) - cx) * nx + (float(xy[1]) - cy) * ny


class Legs(_Strict):
    """The open underside of a piece of furniture: a top resting on four corner legs.

    Tables, desks, beds and chairs in the paper's iGibson homes are meshes with legs; a
    target may stand under them, where the camera sees it only from low angles, and the
    base cannot drive under them (the robot is taller than any top). ``clearance`` is the
    height of the top's underside; ``thickness`` the side of each square leg.
    """

    clearance: Finite = Field(gt=0.0, description="height of the top's underside above the floor (m)")
    thickness: Finite = Field(0.05, ge=MIN_LEG_THICKNESS, le=0.5, description="side of each square leg (m)")


class Furniture(_Strict):
    """A static obstacle standing on the floor: a solid box (sofa, shelf, wardrobe) or, with
    ``legs``, a top on four legs (table, desk, bed, chair). It blocks paths over its whole
    footprint and sight where it has volume."""

    name: Name
    center: Point
    size: tuple[Finite, Finite, Finite] = Field(description="extent in x, y, z before yaw (metres)")
    yaw: Angle = 0.0
    legs: Legs | None = None

    @model_validator(mode="after")
    def _legs_fit(self) -> "Furniture":
        if self.legs is None:
            return self
        if self.legs.clearance > self.size[2] - MIN_LENGTH:
            raise ValueError(f"legs.clearance {self.legs.clearance} must stay at least {MIN_LENGTH} m below the top (size z {self.size[2]})")
        if 2 * self.legs.thickness > min(self.size[:2]):
            raise ValueError(f"legs.thickness {self.legs.thickness} is more than half the item's smaller side {min(self.size[:2])}")
        return self

    def boxes(self) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
        """The solid parts as (centre xyz, half extents) boxes in the item's frame rotated by ``yaw``
        about its centre: one box, or the top and four legs. Centres are in world x, y."""
        hx, hy, height = self.size[0] / 2, self.size[1] / 2, self.size[2]
        if self.legs is None:
            return [((self.center[0], self.center[1], height / 2), (hx, hy, height / 2))]
        clearance, half_leg = self.legs.clearance, self.legs.thickness / 2
        top = ((self.center[0], self.center[1], (clearance + height) / 2), (hx, hy, (height - clearance) / 2))
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        legs = []
        for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            lx, ly = sx * (hx - half_leg), sy * (hy - half_leg)
            legs.append(((self.center[0] + c * lx - s * ly, self.center[1] + s * lx + c * ly, clearance / 2), (half_leg, half_leg, clearance / 2)))
        return [top, *legs]

    def floor_footprints(self, below: float) -> list[np.ndarray]:
        """Corners (4, 2) of what occupies the floor up to height ``below``: the whole footprint,
        or only the legs where the top's underside is higher (a short target fits under it)."""
        if self.legs is None or below >= self.legs.clearance:
            return [self.corners()]
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        rotation = np.array([[c, s], [-s, c]])
        out = []
        for (x, y, _), (h, _, _) in self.boxes()[1:]:
            local = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
            out.append(local @ rotation + np.array([x, y]))
        return out

    @field_validator("size")
    @classmethod
    def _positive(cls, size: tuple[float, float, float]) -> tuple[float, float, float]:
        if min(size) <= 0:
            raise ValueError(f"every extent must be positive; got {size}")
        if min(size) < MIN_LENGTH:
            raise ValueError(f"every extent must be at least {MIN_LENGTH} m; got {size}")
        if max(size[:2]) > MAX_EXTENT or size[2] > MAX_FURNITURE_HEIGHT:
            raise ValueError(f"a piece of furniture is at most {MAX_EXTENT:g} m across and {MAX_FURNITURE_HEIGHT:g} m high; got {size}")
        return size

    def corners(self) -> np.ndarray:
        """The footprint's four corners, shape (4, 2)."""
        hx, hy = self.size[0] / 2, self.size[1] / 2
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        return local @ np.array([[c, s], [-s, c]]) + np.asarray(self.center)


class Opening(_Strict):
    """A doorway without a leaf: a gap in a wall from ``start`` to ``end`` (both on the wall's
    centre line) that nothing ever closes. Homes have many (kitchens open to the hall, arches);
    only some doorways hold a door (issue #18: 1 to 4 closed interior doors per iGibson home)."""

    name: Name
    start: Point
    end: Point

    @model_validator(mode="after")
    def _width(self) -> "Opening":
        if not MIN_DOOR_WIDTH <= self.width <= MAX_DOOR_WIDTH:
            raise ValueError(f"an opening is {MIN_DOOR_WIDTH} to {MAX_DOOR_WIDTH} m wide (the shipped robots pass {MIN_DOOR_WIDTH} m); got {self.width:.3f} m")
        return self

    @property
    def width(self) -> float:
        return math.dist(self.start, self.end)

    @property
    def center(self) -> Point:
        return ((self.start[0] + self.end[0]) / 2, (self.start[1] + self.end[1]) / 2)

    @property
    def yaw(self) -> float:
        return math.atan2(self.end[1] - self.start[1], self.end[0] - self.start[0])


class ContainerArea(_Strict):
    """A strip along a wall where a cabinet or drawer unit may stand, facing ``facing``.

    Containers are sampled uniformly along the segment from ``start`` to ``end`` (their back
    against the wall) and rejected on collision (design.md section 2).
    """

    start: Point
    end: Point
    facing: Angle = Field(description="yaw the container's front looks towards (into the room)")

    @model_validator(mode="after")
    def _long_enough(self) -> "ContainerArea":
        if self.length < MIN_LENGTH:
            raise ValueError(f"a container area needs a length: start and end must be at least {MIN_LENGTH} m apart")
        return self

    @property
    def length(self) -> float:
        return math.dist(self.start, self.end)


class Apartment(_Strict):
    """One apartment file (format ``himos-apartment/1`` or ``/2``)."""

    format: Literal["himos-apartment/1", "himos-apartment/2"] = FORMAT
    name: Name
    split: Literal["seen", "unseen", "validation", "custom"] = CUSTOM_SPLIT  # Split, or custom
    wall_height: Finite = Field(2.4, gt=WALL_HEIGHT_RANGE[0], le=WALL_HEIGHT_RANGE[1])
    wall_thickness: Finite = Field(0.12, gt=WALL_THICKNESS_RANGE[0], le=WALL_THICKNESS_RANGE[1])
    rooms: list[Room] = Field(min_length=1, max_length=MAX_ROOMS)
    walls: list[Wall] = Field(min_length=3, max_length=MAX_WALLS)
    doors: list[Door] = Field(default_factory=list, max_length=MAX_DOORS)
    openings: list[Opening] = Field(default_factory=list, max_length=MAX_OPENINGS)
    furniture: list[Furniture] = Field(default_factory=list, max_length=MAX_FURNITURE)
    container_areas: list[ContainerArea] = Field(min_length=1, max_length=MAX_CONTAINER_AREAS)

    @field_validator("rooms", "doors", "openings", "furniture")
    @classmethod
    def _unique_names(cls, items: list, info: ValidationInfo) -> list:
        names = [item.name for item in items]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"names must be unique within {info.field_name}; repeated: {', '.join(duplicates)}")
        return items

    @model_validator(mode="after")
    def _format_features(self) -> "Apartment":
        """Format 1 has no legs and no openings: a file using them says it is format 2, so an
        older reader refuses it by its format line rather than by an unknown key deep inside."""
        if self.format == FORMAT_V2:
            return self
        used = ["openings"] * bool(self.openings) + [f"furniture.{i}.legs" for i, f in enumerate(self.furniture) if f.legs is not None]
        if used:
            error = PydanticCustomError("apartment_format", f"'{used[0]}' needs 'format: {FORMAT_V2}' (this file says {self.format})")
            loc = tuple(int(p) if p.isdigit() else p for p in used[0].split("."))
            raise ValidationError.from_exception_data(type(self).__name__, [InitErrorDetails(type=error, loc=loc, input=None)])
        return self

    @model_validator(mode="after")
    def _compact(self) -> "Apartment":
        """Everything within :data:`MAX_EXTENT` in x and y; the error names the farthest-out key.

        The farthest point from the median of all points is the likeliest typo (a room moved
        by a stray digit), so the error is placed on it.
        """
        keys, points = zip(*self.key_points(), strict=True)
        pts = np.asarray(points, dtype=float)
        span = pts.max(axis=0) - pts.min(axis=0)
        if (span <= MAX_EXTENT).all():
            return self
        worst = int(np.argmax(np.abs(pts - np.median(pts, axis=0)).max(axis=1)))
        axis = "x" if span[0] > MAX_EXTENT else "y"
        message = (
            f"the apartment spans {span[0]:.1f} m x {span[1]:.1f} m; at most {MAX_EXTENT:g} m in x and in y are allowed "
            f"(see the limits in docs/apartment_format.md); this point lies farthest out in {axis}"
        )
        error = PydanticCustomError("apartment_extent", message)
        raise ValidationError.from_exception_data(
            type(self).__name__, [InitErrorDetails(type=error, loc=tuple(keys[worst].split(".")), input=points[worst])]
        )

    def key_points(self) -> list[tuple[str, tuple[float, float]]]:
        """Every point the file places, with its dotted key (``doors.2.hinge``); the door's latch
        and furniture corners are placed by their item's key."""
        out: list[tuple[str, Any]] = []
        for i, r in enumerate(self.rooms):
            out += [(f"rooms.{i}.min", r.min), (f"rooms.{i}.max", r.max)]
        for i, w in enumerate(self.walls):
            out += [(f"walls.{i}.start", w.start), (f"walls.{i}.end", w.end)]
        for i, d in enumerate(self.doors):
            out += [(f"doors.{i}.hinge", d.hinge), (f"doors.{i}", d.latch)]
        for i, o in enumerate(self.openings):
            out += [(f"openings.{i}.start", o.start), (f"openings.{i}.end", o.end)]
        for i, f in enumerate(self.furniture):
            out += [(f"furniture.{i}.center", f.center)] + [(f"furniture.{i}", tuple(c)) for c in f.corners().tolist()]
        for i, a in enumerate(self.container_areas):
            out += [(f"container_areas.{i}.start", a.start), (f"container_areas.{i}.end", a.end)]
        return out

    @cached_property
    def digest(self) -> str:
        """sha256 of the apartment's canonical parsed form (sorted-key JSON of the model): its
        identity. Comments, key order, number formatting and defaults left out do not change
        it; any change to what the simulator builds does. Episode layouts are seeded from it,
        and geometry checks are cached by it."""
        dump = self.model_dump(mode="json")
        # keys format 2 added are left out at their defaults, so a format-1 home keeps its identity
        if not dump["openings"]:
            del dump["openings"]
        for item in dump["furniture"]:
            if item["legs"] is None:
                del item["legs"]
        canonical = json.dumps(dump, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(canonical.encode()).hexdigest()

    @cached_property
    def bounds(self) -> tuple[Point, Point]:
        """(min, max) corners of everything in the plan, walls included."""
        pts = np.array([p for w in self.walls for p in (w.start, w.end)] + [p for r in self.rooms for p in (r.min, r.max)])
        pad = self.wall_thickness
        return (tuple(pts.min(axis=0) - pad), tuple(pts.max(axis=0) + pad))  # type: ignore[return-value]

    @property
    def floor_area(self) -> float:
        return sum(r.area for r in self.rooms)

    @property
    def interior_doors(self) -> list[Door]:
        return [d for d in self.doors if not d.locked]


def load_apartment(path: Path | str, check: bool = True) -> Apartment:
    """Load and validate an apartment file; errors name the file, line and key.

    Validation is the schema (types, finite numbers within the limits) and then, unless
    ``check`` is False, the geometry checks of :mod:`himos_skills.sim.apartment_check`
    (walls closed, doors on walls, rooms reachable, ...). Pass ``check=False`` only to look
    at a broken home (draw it to see what is wrong); nothing should run in one.
    """
    document = load_yaml(path)
    apartment = validate(document, Apartment)
    if check:
        from himos_skills.sim.apartment_check import check_apartment  # it needs occupancy, which needs this module

        problems = check_apartment(apartment, document)
        if problems:
            raise InputFileError(document.source, problems)
    return apartment


def apartment_path(name: str, directory: Path = APARTMENTS_DIR) -> Path:
    """The file of a shipped apartment by name (or a path given directly)."""
    candidate = Path(name)
    if candidate.suffix in (".yaml", ".yml") and candidate.exists():
        return candidate
    path = directory / f"{name}.yaml"
    if not path.exists():
        raise UnknownNameError("apartment", name, list_apartments(directory))
    return path


def list_apartments(directory: Path = APARTMENTS_DIR, split: str | None = None) -> list[str]:
    """Names of the shipped apartments, optionally of one split (``seen``, ``unseen`` or ``validation``)."""
    names = sorted(p.stem for p in directory.glob("*.yaml"))
    if split is None:
        return names
    return [n for n in names if n.startswith(f"{split}_")]


def resolve_scenes(scenes: str | list[str] | None, split: str) -> list[str]:
    """The apartments an env draws from: the given names (or one), else every one of a split."""
    names = [scenes] if isinstance(scenes, str) else list(scenes or list_apartments(split=split))
    if not names:
        raise ValueError(f"no apartments for split '{split}'")
    return names
