"""How fast the base drives at a full command: the paper's setting, or the robot's own limits.

A base command is normalised to [-1, 1] and scaled by speed limits when the World moves the
base (:meth:`himos_skills.sim.robot.Robot.integrate`); the path follower normalises by the
same limits. Which limits is a *task* setting, not a property of the robot: the paper's
results are for Fetch driven at 1.0 m/s and 2.0 rad/s, so that is the default for every
robot, and every env and episode reaches as far per step as the authors' did. A robot's
description (``sim/robots/*.yaml``) keeps its own limits (TIAGo and TIAGo Pro: 0.6 m/s and
1.2 rad/s, what PAL's bases allow); :data:`ROBOT_BASE_SPEED` drives with those instead, say
for a study of the real robot, and explicit numbers give any other setting::

    World(apartment, config=WorldConfig(base_speed=BaseSpeed.named("robot")))
    World(apartment, config=WorldConfig(base_speed=BaseSpeed(linear_velocity=0.8)))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

from himos_skills.sim.robots import RobotSpec

BaseSpeedName = Literal["paper", "robot"]
BASE_SPEED_NAMES: tuple[str, ...] = get_args(BaseSpeedName)

# The paper's setting (Fetch): the authors' config_train.yaml and config_eval.yaml set
# linear_velocity: 1.0 and angular_velocity: 2.0 (also Fetch_DD's defaults, their
# src/igibson/robot/fetch.py), and Fetch_DD scales a command in [-1, 1] by them.
PAPER_LINEAR_VELOCITY = 1.0  # m/s
PAPER_ANGULAR_VELOCITY = 2.0  # rad/s


@dataclass(frozen=True)
class BaseSpeed:
    """The base's speed at a full command; ``None`` takes that limit from the robot's description.

    The default is the paper's setting; see the module docstring for when to choose another.
    """

    linear_velocity: float | None = PAPER_LINEAR_VELOCITY  # m/s
    angular_velocity: float | None = PAPER_ANGULAR_VELOCITY  # rad/s

    def __post_init__(self) -> None:
        for name in ("linear_velocity", "angular_velocity"):
            value = getattr(self, name)
            if value is not None and not value > 0:
                raise ValueError(f"BaseSpeed.{name} must be positive (or None for the robot description's); got {value!r}")

    @classmethod
    def named(cls, name: BaseSpeedName) -> "BaseSpeed":
        """``paper`` (1.0 m/s, 2.0 rad/s, the default) or ``robot`` (the description's limits)."""
        if name not in BASE_SPEED_NAMES:
            raise ValueError(f"base speed must be one of {', '.join(BASE_SPEED_NAMES)}; got {name!r}")
        return cls() if name == "paper" else cls(None, None)

    def applied_to(self, spec: RobotSpec) -> RobotSpec:
        """The robot's description with these limits: what the World drives it with."""
        update = {
            key: value
            for key, value in (("max_linear_velocity", self.linear_velocity), ("max_angular_velocity", self.angular_velocity))
            if value is not None
        }
        return spec.model_copy(update=update) if update else spec


PAPER_BASE_SPEED = BaseSpeed()
ROBOT_BASE_SPEED = BaseSpeed.named("robot")
