"""What running a skill returns: status, typed failure reason, duration, path and rewards."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from enum import Enum
from typing import Any


class Status(str, Enum):
    SUCCESS = "success"
    FAILURE = "failure"


class FailureReason(str, Enum):
    """How a skill can fail (design.md section 1)."""

    PRECONDITION = "precondition"  # it should not have been started: a precondition did not hold
    PLANNING = "planning"  # no plan: the goal is unreachable (a closed door, say)
    EXECUTION = "execution"  # the plan failed while executed (collision, a failed opening, a locked door)
    TIMEOUT = "timeout"  # the skill's own step limit or the episode's ran out


INVALID_ACTION_PENALTY = -2.5  # Sec. V-B, "w/o IAM": an invalid choice costs this and one idle step


class RewardComponent(str, Enum):
    """Reward terms collected while skills run (paper Sec. IV-C; design.md section 3)."""

    TARGET_FOUND = "target_found"  # +10 per target
    DOOR_OPENED = "door_opened"  # +3 per door
    COLLISION = "collision"  # -0.1 per collision while driving
    EXPLORATION = "exploration"  # -0.05 per local-exploration invocation
    WAYPOINT = "waypoint"  # -0.05 per navigation waypoint
    INVALID_ACTION = "invalid_action"  # -2.5, only in the "without masking" ablation


@dataclass
class SkillOutcome:
    """The result of one skill invocation, as the selector and the statistics see it."""

    skill: str
    arguments: dict[str, Any]
    status: Status
    reason: FailureReason | None = None
    message: str = ""
    duration: int = 0  # low-level steps, as the episode's accounting counts them (TaskConfig.accounting)
    ticks: int = 0  # control ticks, all of them (equal to duration under strict accounting)
    path_length: float = 0.0  # metres the base travelled
    rewards: dict[RewardComponent, float] = field(default_factory=lambda: defaultdict(float))
    found: list[str] = field(default_factory=list)  # categories found while it ran
    # what the skill noted about the call (SkillContext.note): open_instance notes the kind of
    # opening, how it ended and its wall time; episode records keep them (EpisodeResult.interactions)
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def succeeded(self) -> bool:
        return self.status == Status.SUCCESS

    @property
    def reward(self) -> float:
        return float(sum(self.rewards.values()))

    def summary(self) -> str:
        if self.succeeded:
            result = f"ok ({self.message})" if self.message else "ok"
        else:
            result = f"failed ({self.reason.value if self.reason else '?'}: {self.message})"
        args = ", ".join(f"{k}={v}" for k, v in self.arguments.items())
        found = f", found {', '.join(self.found)}" if self.found else ""
        return f"{self.skill}({args}) -> {result}; {self.duration} steps, {self.path_length:.1f} m, reward {self.reward:+.2f}{found}"
