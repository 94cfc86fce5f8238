"""Bookkeeping of one search episode: which targets are seen, found, and when it ends.

A target is found when it has been seen and the robot's base came within 1.3 m of it
(design.md section 2); the order does not matter, both must have happened. Who decides
"seen": in the skill context (trees, ``himos/HighLevel-v0``, the local-search env) the
semantic map does, from mapped cells (``MapConfig.target_seen_min_cells``, the authors'
count); the low-level ``himos/InteractiveSearch-v0``, which builds no map, calls
:meth:`SearchTask.observe` with each frame and counts ``TaskConfig.seen_min_pixels`` pixels.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from himos_skills.sim.semantics import SemanticClass
from himos_skills.sim.world import World
from himos_skills.task.config import TaskConfig
from himos_skills.task.spl import spl


# What a control tick was, for the step accounting (TaskConfig.accounting): a step of its
# own (local exploration, a teleported waypoint, a turn to look), a tick of an interaction
# (arm motion, push or pull, magic opening) or a tick of the base controller driving a path.
TickKind = Literal["step", "interaction", "drive"]


@dataclass
class TargetStatus:
    category: str
    label: int
    seen: bool = False
    found: bool = False
    found_at_step: int | None = None


@dataclass
class SearchTask:
    """The task's state, updated after every low-level step."""

    world: World
    shortest_path: float
    config: TaskConfig = TaskConfig()
    training: bool = False
    targets: list[TargetStatus] = field(default_factory=list)
    steps: int = 0  # what counts against max_steps, under the configured accounting
    path_length: float = 0.0
    collisions: int = 0
    ticks: int = 0  # every control tick (physics step), whatever the accounting
    interaction_ticks: int = 0  # ticks of interactions that ``paper`` accounting does not count
    drive_ticks: int = 0  # ticks of driven navigation that ``paper`` accounting replaces by waypoints

    @classmethod
    def start(cls, world: World, shortest_path: float, config: TaskConfig = TaskConfig(), training: bool = False) -> "SearchTask":
        labels = {inst.index: inst.label for inst in world.semantics.instances_of(SemanticClass.TARGET)}
        targets = [TargetStatus(t.category, labels[i]) for i, t in enumerate(world.targets)]
        return cls(world=world, shortest_path=shortest_path, config=config, training=training, targets=targets)

    @property
    def max_steps(self) -> int:
        return self.config.train_max_steps if self.training else self.config.max_steps

    def goal_vector(self, categories: list[str]) -> np.ndarray:
        """1 for each category still to be found, over all categories (c = 6)."""
        remaining = {t.category for t in self.targets if not t.found}
        return np.array([1.0 if c in remaining else 0.0 for c in categories], dtype=np.float32)

    def mark_seen(self, label: int) -> None:
        for t in self.targets:
            if t.label == label:
                t.seen = True

    def observe(self, semantic: np.ndarray) -> None:
        """Mark targets seen from one semantic frame: the rule of ``himos/InteractiveSearch-v0``,
        which has no semantic map (the skill context marks them from its map instead)."""
        counts = np.bincount(semantic.ravel(), minlength=256)
        for t in self.targets:
            if counts[t.label] >= self.config.seen_min_pixels:
                t.seen = True

    @property
    def counts_every_tick(self) -> bool:
        return self.config.accounting == "strict"

    def update(self, moved: float, collided: bool, kind: TickKind = "step") -> list[TargetStatus]:
        """Count one control tick (a step, unless ``paper`` accounting leaves its kind out) and return the targets found in it."""
        self.ticks += 1
        if kind == "interaction":
            self.interaction_ticks += 1
        elif kind == "drive":
            self.drive_ticks += 1
        if kind == "step" or self.counts_every_tick:
            self.steps += 1
        self.path_length += moved
        self.collisions += int(collided)
        return self.check_found()

    def count_waypoint(self) -> None:
        """A driven navigation reached a waypoint: one step under ``paper`` accounting (the authors'
        ``geo_dist``), nothing under ``strict``, which counted the controller's ticks instead."""
        if not self.counts_every_tick and not self.out_of_time:
            self.steps += 1

    def check_found(self) -> list[TargetStatus]:
        """Targets newly found at the robot's current pose (seen and within reach)."""
        base = self.world.robot.pose.xy
        newly = []
        for status, body in zip(self.targets, self.world.targets):
            if status.found or not status.seen:
                continue
            if np.hypot(*(body.position[:2] - base)) <= self.config.found_distance:
                status.found = True
                status.found_at_step = self.steps
                newly.append(status)
        return newly

    @property
    def success(self) -> bool:
        return all(t.found for t in self.targets)

    @property
    def out_of_time(self) -> bool:
        return self.steps >= self.max_steps

    @property
    def spl(self) -> float:
        return spl(self.success, self.shortest_path, self.path_length)

    def summary(self) -> dict[str, float | int | bool]:
        return {
            "success": self.success,
            "spl": self.spl,
            "steps": self.steps,
            "path_length": self.path_length,
            "shortest_path": self.shortest_path,
            "collisions": self.collisions,
            "ticks": self.ticks,
            "interaction_ticks": self.interaction_ticks,
            "drive_ticks": self.drive_ticks,
            "targets": len(self.targets),
            "found": sum(t.found for t in self.targets),
        }
