"""Greedy (paper Sec. V-B): go for every newly mapped object, else explore at random."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from himos_skills.selectors.actions import FIRST_INSTANCE_ACTION, FRONTIER_EXPLORATION, LOCAL_EXPLORATION, ActionSet
from himos_skills.selectors.backend import SelectorBackend, SelectorConfig
from himos_skills.selectors.no_path_memory import OpenDoorWatch
from himos_skills.skills.context import SkillContext
from himos_skills.skills.outcome import FailureReason, SkillOutcome


# failures after which an object stays first in the queue, up to ``retries`` times. A driven
# approach that did not arrive in its tick budget (TIMEOUT) is a failed try too: dropped at
# once, a door TIAGo Pro's drive had timed out on at the episode's first step was never tried
# again, and with every frontier behind it the robot ran local exploration for 986 steps.
RETRIED = (FailureReason.EXECUTION, FailureReason.TIMEOUT)


class Greedy(SelectorBackend):
    """Drives to any newly mapped task object (door, container, target) as soon as one is valid,
    in the order they were mapped, and otherwise picks local or frontier exploration with
    equal probability. An opening that failed in execution (the 15% magic failure), or whose
    approach ran out of time on the way, is tried again up to ``retries`` times before the
    object is given up.

    In a tree::

        selector:
          backend: greedy
          retries: 2
    """

    name = "greedy"

    class Config(SelectorConfig):
        retries: int = Field(2, ge=0, le=10, description="extra tries for an object whose opening failed")

    def reset(self, ctx: SkillContext, actions: ActionSet, rng: np.random.Generator) -> None:
        super().reset(ctx, actions, rng)
        # instances by label: a slot is given to another instance once its own is done
        # (label, step first mapped): a target given up on and offered again once seen is new
        self._queued: set[tuple[int, int]] = set()
        self._queue: list[int] = []
        self._failures: dict[int, int] = {}
        self._blocked: list[int] = []  # unreachable when tried (a closed door): retried once a door opens
        self._doors = OpenDoorWatch(ctx)
        self._ctx = ctx

    def _enqueue_new(self, ctx: SkillContext) -> None:
        for mapped in sorted(ctx.registry.mapped(), key=lambda m: (m.first_mapped_step, m.slot)):
            if (mapped.label, mapped.first_mapped_step) not in self._queued:
                self._queued.add((mapped.label, mapped.first_mapped_step))
                self._failures.pop(mapped.label, None)
                self._queue.append(mapped.label)

    def _action_of(self, ctx: SkillContext, label: int) -> int | None:
        mapped = ctx.registry.by_label.get(label)
        return None if mapped is None or mapped.released else FIRST_INSTANCE_ACTION + mapped.slot

    def select(self, ctx: SkillContext, actions: ActionSet, mask: np.ndarray) -> int:
        self._enqueue_new(ctx)
        if self._doors.changed(ctx):  # what had no path goes back in the queue, in order
            self._queue += self._blocked
            self._blocked = []
        while self._queue:
            action = self._action_of(ctx, self._queue[0])
            if action is not None and mask[action]:
                return action
            self._queue.pop(0)  # found, opened or otherwise no longer valid
        explore = [a for a in (LOCAL_EXPLORATION, FRONTIER_EXPLORATION) if mask[a]]
        if explore:
            return int(self.rng.choice(explore))
        return int(np.flatnonzero(mask)[0])

    def considered(self, ctx: SkillContext, mask: np.ndarray) -> np.ndarray:
        """Valid exploration actions and the valid objects still in the queue (not done, given
        up or waiting for a door)."""
        shown = np.asarray(mask, dtype=bool).copy()
        queued = {self._action_of(ctx, label) for label in self._queue}
        for action in range(FIRST_INSTANCE_ACTION, len(shown)):
            shown[action] &= action in queued
        return shown

    def observe(self, action: int, outcome: SkillOutcome) -> None:
        if action < FIRST_INSTANCE_ACTION or not self._queue or self._action_of(self._ctx, self._queue[0]) != action:
            return
        label = self._queue[0]
        if outcome.succeeded:
            self._queue.pop(0)
        elif outcome.reason in RETRIED and self._failures.get(label, 0) < self.config.retries:
            self._failures[label] = self._failures.get(label, 0) + 1  # stays first: try again
        elif outcome.reason == FailureReason.PLANNING:
            self._blocked.append(self._queue.pop(0))
        else:
            self._queue.pop(0)
