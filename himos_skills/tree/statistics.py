"""Per-skill statistics of a run (cf. BehaviorTree.CPP's TreeObserver): calls, successes,
duration and failure reasons, plus the decision log that ``himos run`` prints.

Every call is recorded, the last one of an episode too (the episode usually ends while a
skill runs; the tree records that call as cut short), so the calls' steps add up to the
episode's steps: no step of an episode belongs to no call.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

from himos_skills.skills.outcome import SkillOutcome


INTERRUPTED = "interrupted"  # the failure reason counted for a call the tree stopped without naming one


@dataclass
class SkillStats:
    """One skill's totals over the calls recorded: what per-skill tables and summary.json show."""

    calls: int = 0
    successes: int = 0
    steps: int = 0
    path_length: float = 0.0
    reward: float = 0.0
    failures: Counter = field(default_factory=Counter)
    ticks: int = 0  # control ticks, counted or not (equal to steps under strict accounting)

    def add(self, outcome: SkillOutcome) -> None:
        self.calls += 1
        self.successes += int(outcome.succeeded)
        self.steps += outcome.duration
        self.ticks += outcome.ticks
        self.path_length += outcome.path_length
        self.reward += outcome.reward
        if not outcome.succeeded:  # every failure is counted under a reason, so the reasons add up to the failures
            self.failures[outcome.reason.value if outcome.reason is not None else INTERRUPTED] += 1

    def merge(self, other: "SkillStats") -> None:
        self.calls += other.calls
        self.successes += other.successes
        self.steps += other.steps
        self.ticks += other.ticks
        self.path_length += other.path_length
        self.reward += other.reward
        self.failures.update(other.failures)

    def to_dict(self) -> dict[str, Any]:
        return {
            "calls": self.calls,
            "successes": self.successes,
            "success_rate": self.successes / self.calls if self.calls else None,
            "steps": self.steps,
            "mean_duration": self.steps / self.calls if self.calls else None,
            "ticks": self.ticks,
            "path_length": round(self.path_length, 3),
            "reward": round(self.reward, 3),
            "failures": dict(self.failures),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "SkillStats":
        # records written before the step accountings lack "ticks": every tick was a step then
        return cls(data["calls"], data["successes"], data["steps"], data["path_length"], data["reward"], Counter(data["failures"]), data.get("ticks", data["steps"]))


@dataclass
class Decision:
    """One entry of the decision log."""

    step: int  # low-level step at which the skill started
    node: str
    action: int | None
    outcome: SkillOutcome


@dataclass
class RunStatistics:
    """What a tree did in one episode."""

    skills: dict[str, SkillStats] = field(default_factory=dict)
    decisions: list[Decision] = field(default_factory=list)

    def record(self, node: str, step: int, action: int | None, outcome: SkillOutcome) -> None:
        self.skills.setdefault(outcome.skill, SkillStats()).add(outcome)
        self.decisions.append(Decision(step, node, action, outcome))

    @property
    def steps(self) -> int:
        """Low-level steps over all recorded calls: the episode's steps once it has ended."""
        return sum(decision.outcome.duration for decision in self.decisions)

    def to_dict(self) -> dict[str, Any]:
        return {name: stats.to_dict() for name, stats in sorted(self.skills.items())}
