"""The apartment file: the static layout of one home (walls, doorways, doors, furniture).

An apartment is data, written by ``himos scenes generate`` or by hand, and validated on load
(see ``docs/apartment_format.md``). Everything that changes per episode (containers,
targets, the robot's start) is sampled on top of it by :mod:`himos_skills.sim.episode`.

Frame: metres, x to the right, y up (a top-down plan), z up from the floor; yaw in radians,
counter-clockwise from +x.
"""

from __future__ import annotations

import math
from functools import cached_property
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator, model_validator

from himos_skills.errors import UnknownNameError
from himos_skills.io.yaml_source import load_yaml, validate
from himos_skills.paths import APARTMENTS_DIR

FORMAT = "himos-apartment/1"

Point = tuple[float, float]

# The splits an apartment can belong to. Seen apartments are trained on and unseen ones are
# the test set, as in the paper. Validation apartments are ours: trained on by nothing and
# reported in no headline table, they are where we choose between trained selectors. If that
# choice were made on the seen split, it would favour whatever fits the training homes best.
# If it were made on the unseen split, the test would no longer be a test.
Split = Literal["seen", "unseen", "validation"]
SPLITS: tuple[str, ...] = ("seen", "unseen", "validation")


def split_of_name(name: str) -> Split:
    """The split of an apartment from its name's prefix (``validation_02`` -> ``validation``)."""
    for split in SPLITS:
        if name.startswith(f"{split}_"):
            return split  # type: ignore[return-value]
    return "seen"

# A doorway narrower than this cannot be crossed by the shipped robots (TIAGo's base is
# 0.54 m across); the generator uses 0.9 m, as real interior doors.
MIN_DOOR_WIDTH = 0.7


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Room(_Strict):
    """An axis-aligned room rectangle, used for drawing, labels and spawning."""

    name: str
    kind: str = Field(description="bedroom, kitchen, bathroom, living_room, corridor, ...")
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

    name: str
    hinge: Point
    yaw: float
    width: float = Field(0.9, ge=MIN_DOOR_WIDTH, le=1.6)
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


class Furniture(_Strict):
    """A static box obstacle (sofa, bed, table, shelf): it blocks both paths and sight."""

    name: str
    center: Point
    size: tuple[float, float, float] = Field(description="extent in x, y, z before yaw (metres)")
    yaw: float = 0.0

    @field_validator("size")
    @classmethod
    def _positive(cls, size: tuple[float, float, float]) -> tuple[float, float, float]:
        if min(size) <= 0:
            raise ValueError(f"every extent must be positive; got {size}")
        return size

    def corners(self) -> np.ndarray:
        """The footprint's four corners, shape (4, 2)."""
        hx, hy = self.size[0] / 2, self.size[1] / 2
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        return local @ np.array([[c, s], [-s, c]]) + np.asarray(self.center)


class ContainerArea(_Strict):
    """A strip along a wall where a cabinet or drawer unit may stand, facing ``facing``.

    Containers are sampled uniformly along the segment from ``start`` to ``end`` (their back
    against the wall) and rejected on collision (design.md section 2).
    """

    start: Point
    end: Point
    facing: float = Field(description="yaw the container's front looks towards (into the room)")

    @property
    def length(self) -> float:
        return math.dist(self.start, self.end)


class Apartment(_Strict):
    """One apartment file (format ``himos-apartment/1``)."""

    format: Literal["himos-apartment/1"] = FORMAT
    name: str
    split: Split
    wall_height: float = Field(2.4, gt=0.5, le=5.0)
    wall_thickness: float = Field(0.12, gt=0.01, le=0.5)
    rooms: list[Room] = Field(min_length=1)
    walls: list[Wall] = Field(min_length=3)
    doors: list[Door] = Field(default_factory=list)
    furniture: list[Furniture] = Field(default_factory=list)
    container_areas: list[ContainerArea] = Field(min_length=1)

    @field_validator("rooms", "doors", "furniture")
    @classmethod
    def _unique_names(cls, items: list, info: ValidationInfo) -> list:
        names = [item.name for item in items]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"names must be unique within {info.field_name}; repeated: {', '.join(duplicates)}")
        return items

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


def load_apartment(path: Path | str) -> Apartment:
    """Load and validate an apartment file; errors name the file, line and key."""
    document = load_yaml(path)
    return validate(document, Apartment)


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
