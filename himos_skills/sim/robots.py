"""Robot descriptions: which URDF, which joints, how it drives (files in ``sim/robots/``).

The URDFs come from the ``example-robot-data`` package (installed, never downloaded). Its
files name meshes as ``package://example-robot-data/robots/...``, which PyBullet cannot
resolve, so :func:`resolved_urdf` writes a copy with absolute mesh paths into a cache folder.
"""

from __future__ import annotations

import hashlib
import tempfile
from functools import cache
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from himos_skills.errors import UnknownNameError
from himos_skills.io.yaml_source import load_yaml, validate
from himos_skills.paths import ROBOTS_DIR

_PACKAGE_PREFIX = "package://example-robot-data/robots/"


class RobotSpec(BaseModel):
    """One robot file in ``sim/robots/``."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str
    description: str
    urdf: str = Field(description="path relative to example-robot-data's robots folder")
    drive: Literal["differential", "omnidirectional"]
    base_radius: float = Field(gt=0.1, lt=1.0)
    max_linear_velocity: float = Field(gt=0)
    max_angular_velocity: float = Field(gt=0)
    camera_link: str
    camera_link_is_optical: bool = True
    end_effector_link: str
    torso_joint: str
    arm_joints: list[str] = Field(min_length=6)
    gripper_joints: list[str] = Field(default_factory=list)
    rest_positions: dict[str, float] = Field(default_factory=dict)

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
    """A copy of the robot's URDF with absolute mesh paths, cached by content."""
    robots = example_robot_data_dir()
    source = robots / spec.urdf
    text = source.read_text().replace(_PACKAGE_PREFIX, f"{robots}/")
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    cache_dir = Path(tempfile.gettempdir()) / "himos-skills" / "robots"
    cache_dir.mkdir(parents=True, exist_ok=True)
    target = cache_dir / f"{spec.name}-{digest}.urdf"
    if not target.exists():
        partial = target.with_suffix(".tmp")
        partial.write_text(text)
        partial.replace(target)  # atomic: parallel workers never read half a file
    return target
