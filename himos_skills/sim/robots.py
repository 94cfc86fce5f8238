"""Robot descriptions: which URDF, which joints, how it drives (files in ``sim/robots/``).

The URDFs come from the ``example-robot-data`` package (installed, never downloaded). Its
files name meshes as ``package://example-robot-data/robots/...``, which PyBullet cannot
resolve, so :func:`resolved_urdf` writes a copy with absolute mesh paths into the verified,
per-user URDF cache (:mod:`himos_skills.sim.urdf_cache`).

A robot's description also says how big it is for planning and where it stands to open
things: the paper adapts its navigation to the real robot with a robot-specific footprint
(supplementary Sec. C), and so do we. ``base_radius`` is the disk the planners inflate by and
the episode sampler stands the robot on, ``footprint`` the measured extents of the base with
the arms tucked (tests check them against the URDF), and ``approach`` the robot's offsets in
front of doors and containers (a longer base stands further back from a swinging leaf).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from himos_skills.errors import UnknownNameError
from himos_skills.io.yaml_source import load_yaml, validate
from himos_skills.paths import ROBOTS_DIR
from himos_skills.sim.objects import Approach, ContainerKind
from himos_skills.sim.urdf_cache import cached_file

_PACKAGE_PREFIX = "package://example-robot-data/robots/"


class Footprint(BaseModel):
    """The base's extents with the arms tucked, from its centre, in its own frame (metres).

    Measured from the URDF's collision geometry (``tests/test_robots.py`` measures again);
    the disk of ``base_radius`` covers the width, which is what a robot needs to pass a gap
    lengthwise, while a long base's front and back can reach past it.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    front: float = Field(gt=0.0, lt=1.0)
    back: float = Field(gt=0.0, lt=1.0)
    half_width: float = Field(gt=0.0, lt=1.0)


class DoorApproach(BaseModel):
    """Where the robot stands to open a door: metres out from the doorway's centre along its normal."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    swing_side: float = Field(gt=0.0, description="on the side the leaf swings into: clear of its sweep")
    other_side: float = Field(gt=0.0, description="on the other side: clear of the wall")


class RobotApproach(BaseModel):
    """The robot's own approach offsets (docs/skills.md, Navigation: goals)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    doors: DoorApproach
    containers: dict[ContainerKind, Approach] = Field(description="per container kind, from its front face (sim/objects/objects.yaml)")


class Arm(BaseModel):
    """One arm the opening may use: its joints (after the torso) and the link it grasps with."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    end_effector_link: str
    arm_joints: list[str] = Field(min_length=6)
    gripper_joints: list[str] = Field(default_factory=list)


class RobotSpec(BaseModel):
    """One robot file in ``sim/robots/``."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str
    description: str
    urdf: str = Field(description="path relative to example-robot-data's robots folder")
    drive: Literal["differential", "omnidirectional"]
    base_radius: float = Field(gt=0.1, lt=1.0, description="planning disk: navigation inflation and where episodes stand the robot")
    footprint: Footprint
    approach: RobotApproach
    max_linear_velocity: float = Field(gt=0)
    max_angular_velocity: float = Field(gt=0)
    camera_link: str
    camera_link_is_optical: bool = True
    end_effector_link: str
    torso_joint: str
    arm_joints: list[str] = Field(min_length=6)
    gripper_joints: list[str] = Field(default_factory=list)
    rest_positions: dict[str, float] = Field(default_factory=dict)
    other_arms: list[Arm] = Field(
        default_factory=list,
        description="arms besides the first (end_effector_link, arm_joints) that an opening turns to where the first cannot open the object",
    )

    @property
    def arms(self) -> list[Arm]:
        """Every arm, the first (the one the top-level keys name) first."""
        return [Arm(end_effector_link=self.end_effector_link, arm_joints=self.arm_joints, gripper_joints=self.gripper_joints), *self.other_arms]

    @property
    def action_dim(self) -> int:
        """Base command size: (v, w) for differential drive, (vx, vy, w) for omnidirectional."""
        return 2 if self.drive == "differential" else 3


def known_robots(directory: Path = ROBOTS_DIR) -> list[str]:
    return sorted(p.stem for p in directory.glob("*.yaml"))


@cache
def robot_spec(name: str, directory: Path = ROBOTS_DIR) -> RobotSpec:
    """The description of a robot by name; an unknown name lists the known ones."""
    path = directory / f"{name}.yaml"
    if not path.exists():
        raise UnknownNameError("robot", name, known_robots(directory))
    return validate(load_yaml(path), RobotSpec)


def example_robot_data_dir() -> Path:
    """The ``robots`` folder that the example-robot-data wheel installs (via cmeel)."""
    import cmeel  # installed with example-robot-data

    for prefix in [Path(cmeel.__file__).parent.parent / "cmeel.prefix"]:
        candidate = prefix / "share" / "example-robot-data" / "robots"
        if candidate.is_dir():
            return candidate
    import site

    for root in site.getsitepackages():
        candidate = Path(root) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError("example-robot-data's robots folder not found; is the package installed?")


def resolved_urdf(spec: RobotSpec) -> Path:
    """A copy of the robot's URDF with absolute mesh paths, from the verified URDF cache."""
    robots = example_robot_data_dir()
    text = (robots / spec.urdf).read_text().replace(_PACKAGE_PREFIX, f"{robots}/")
    return cached_file("robots", spec.name, text)
