"""The py_trees behaviours a skill tree is made of.

A tick is one low-level step: a running skill advances by exactly one step per tick (its
``steps()`` generator), so py_trees composites and decorators around it work as usual. The
episode's :class:`~himos_skills.skills.context.SkillContext` lives in the tree's
:class:`TreeRuntime`, not in py_trees' process-global blackboard, and each tree's
blackboard client has a namespace of its own: several trees and envs in one process never
share state.
"""

from __future__ import annotations

import inspect
import itertools
from collections.abc import Callable, Generator
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Status as TreeStatus

from himos_skills.errors import HimosError
from himos_skills.selectors.actions import ActionSet, Invocation, describe
from himos_skills.selectors.backend import SelectorBackend
from himos_skills.skills.context import SkillContext
from himos_skills.skills.contract import Condition
from himos_skills.skills.outcome import INVALID_ACTION_PENALTY, FailureReason, RewardComponent, SkillOutcome, Status
from himos_skills.skills.skill import Skill
from himos_skills.tree.decorators import StepTimeout
from himos_skills.tree.statistics import RunStatistics

STALL_DECISIONS = 50  # consecutive decisions without a low-level step end the episode
_tree_ids = itertools.count()


class TreeRuntime:
    """Per-tree state shared by its behaviours: the episode context, statistics, blackboard."""

    def __init__(self, name: str) -> None:
        self.namespace = f"/himos/{name}_{next(_tree_ids)}"
        self.blackboard = py_trees.blackboard.Client(name=f"{name} runtime", namespace=self.namespace)
        self.ctx: SkillContext | None = None
        self.statistics = RunStatistics()
        self.listeners: list[Callable[[str, Invocation | None, SkillOutcome], None]] = []
        self.stalled = False

    def begin_episode(self, ctx: SkillContext) -> None:
        self.ctx = ctx
        self.statistics = RunStatistics()
        self.stalled = False

    def context(self) -> SkillContext:
        if self.ctx is None:
            raise HimosError("the tree has no episode: call begin_episode(ctx) before ticking")
        return self.ctx

    def record(self, node: str, step: int, action: int | None, invocation: Invocation | None, outcome: SkillOutcome) -> None:
        self.statistics.record(node, step, action, outcome)
        for listener in self.listeners:
            listener(node, invocation, outcome)

    def set_initial(self, values: dict[str, Any]) -> None:
        for key, value in values.items():
            self.blackboard.register_key(key=key, access=py_trees.common.Access.WRITE)
            self.blackboard.set(key, value, overwrite=True)


def _advance(generator: Generator[None, None, SkillOutcome]) -> SkillOutcome | None:
    """One step of a running skill; its outcome when it finished instead."""
    try:
        next(generator)
        return None
    except StopIteration as stop:
        return stop.value


INVALID_CHOICE = "invalid_choice"  # the statistics' name for a decision whose action was not valid


def _invalid_choice(ctx: SkillContext, action: int) -> Generator[None, None, SkillOutcome]:
    """What an invalid choice costs, as in ``himos/HighLevel-v0`` without masking: one idle
    step and the -2.5 penalty (paper Sec. V-B, "w/o IAM"), so the episode always moves on.

    It opens a ledger on the context like a skill does, so its step is accounted to it even
    when the episode ends on that step (see :func:`_cut_short`)."""
    ctx.begin(INVALID_CHOICE, {"action": describe(action)})
    ctx.reward(RewardComponent.INVALID_ACTION, INVALID_ACTION_PENALTY)
    ctx.wait()
    yield
    outcome = ctx.end()
    outcome.status, outcome.reason, outcome.message = Status.FAILURE, FailureReason.PRECONDITION, f"{describe(action)} is not valid now"
    return outcome


CUT_BY_SUCCESS = "cut short: every target was found while it ran"
CUT_BY_STEP_LIMIT = "cut short: the episode ran out of steps"
CUT_BY_TIMEOUT = "cut short by its timeout decorator ({steps} steps)"
CUT_BY_TREE = "interrupted by the tree (a parallel sibling or a higher-priority branch)"


def _stopping_timeout(node: py_trees.behaviour.Behaviour) -> StepTimeout | None:
    """The ``timeout`` decorator above ``node`` whose budget is spent, if that is what stops it."""
    parent = node.parent
    while parent is not None:
        if isinstance(parent, StepTimeout) and parent.ticks >= parent.steps:
            return parent
        parent = parent.parent
    return None


def _cut_short(node: py_trees.behaviour.Behaviour, generator: Generator[None, None, SkillOutcome], ctx: SkillContext) -> SkillOutcome | None:
    """Stop a running call and return its outcome, so the statistics and the log keep it.

    The tree stops a running call when the episode ends under it (the last target found, the
    step limit reached: the last call of nearly every episode), when a ``timeout`` runs out,
    or when a parallel sibling or a higher-priority branch takes over. Its steps happened
    and count in the episode, so the call is recorded with them: a success if the episode
    ended with every target found, else a failure saying what cut it (``timeout`` for the
    step limit and the timeout decorator). None if the call had not begun (no step taken).
    """
    started = inspect.getgeneratorstate(generator) == inspect.GEN_SUSPENDED  # paused at a yield: its ledger is open
    generator.close()
    if not started:
        return None
    outcome = ctx.end()
    timeout = _stopping_timeout(node)
    if ctx.task.success:
        outcome.status, outcome.reason, outcome.message = Status.SUCCESS, None, CUT_BY_SUCCESS
    elif ctx.steps_left == 0:
        outcome.status, outcome.reason, outcome.message = Status.FAILURE, FailureReason.TIMEOUT, CUT_BY_STEP_LIMIT
    elif timeout is not None:
        outcome.status, outcome.reason, outcome.message = Status.FAILURE, FailureReason.TIMEOUT, CUT_BY_TIMEOUT.format(steps=timeout.steps)
    else:
        outcome.status, outcome.reason, outcome.message = Status.FAILURE, None, CUT_BY_TREE
    return outcome


class SkillLeaf(py_trees.behaviour.Behaviour):
    """Runs one skill with fixed arguments: RUNNING while it steps, then SUCCESS or FAILURE."""

    def __init__(self, name: str, skill: Skill, arguments: dict[str, Any], runtime: TreeRuntime) -> None:
        super().__init__(name=name)
        self.skill, self.arguments, self.runtime = skill, arguments, runtime
        self._generator: Generator[None, None, SkillOutcome] | None = None
        self._start = 0

    def initialise(self) -> None:
        ctx = self.runtime.context()
        self._start = ctx.steps
        self._generator = self.skill.steps(ctx, **self.arguments)

    def update(self) -> TreeStatus:
        assert self._generator is not None
        outcome = _advance(self._generator)
        if outcome is None:
            return TreeStatus.RUNNING
        self._generator = None
        self.runtime.record(self.name, self._start, None, Invocation(self.skill, self.arguments), outcome)
        self.feedback_message = outcome.summary()
        return TreeStatus.SUCCESS if outcome.succeeded else TreeStatus.FAILURE

    def terminate(self, new_status: TreeStatus) -> None:
        if new_status == TreeStatus.INVALID and self._generator is not None:
            # interrupted (the episode's end, a timeout, a parallel sibling): stop cleanly, keep the call
            generator, self._generator = self._generator, None
            outcome = _cut_short(self, generator, self.runtime.context())
            if outcome is not None:
                self.runtime.record(self.name, self._start, None, Invocation(self.skill, self.arguments), outcome)


class ConditionLeaf(py_trees.behaviour.Behaviour):
    """A contract condition as a check: SUCCESS if it holds now, else FAILURE (no step)."""

    def __init__(self, name: str, condition: Condition, arguments: dict[str, Any], runtime: TreeRuntime) -> None:
        super().__init__(name=name)
        self.condition, self.arguments, self.runtime = condition, arguments, runtime

    def update(self) -> TreeStatus:
        holds = self.condition.holds(self.runtime.context(), self.arguments)
        return TreeStatus.SUCCESS if holds else TreeStatus.FAILURE


class EpisodeDone(py_trees.behaviour.Behaviour):
    """SUCCESS once every target is found, FAILURE when the episode is out of steps, else RUNNING."""

    def __init__(self, name: str, runtime: TreeRuntime) -> None:
        super().__init__(name=name)
        self.runtime = runtime

    def update(self) -> TreeStatus:
        ctx = self.runtime.context()
        if ctx.task.success:
            return TreeStatus.SUCCESS
        return TreeStatus.FAILURE if ctx.steps_left == 0 else TreeStatus.RUNNING


class SelectorNode(py_trees.behaviour.Behaviour):
    """Asks a selector backend for the next skill among the valid ones, runs it, repeats.

    RUNNING until the task ends: SUCCESS when all targets are found, FAILURE when the
    episode runs out of steps, when no action is valid, or when decisions stop making
    progress (``STALL_DECISIONS`` in a row took no step, or a deterministic backend repeats
    invalid choices in a cycle). A backend that picks an invalid action
    is a bug and raises, unless it may (the "without masking" ablation).
    """

    def __init__(self, name: str, backend: SelectorBackend, actions: ActionSet, runtime: TreeRuntime, seed_offset: int = 0) -> None:
        super().__init__(name=name)
        self.backend, self.actions, self.runtime, self.seed_offset = backend, actions, runtime, seed_offset
        self._generator: Generator[None, None, SkillOutcome] | None = None
        self._action: int | None = None
        self._invocation: Invocation | None = None
        self._start = 0
        self._idle_decisions = 0
        self._episode: SkillContext | None = None

    def initialise(self) -> None:
        ctx = self.runtime.context()
        if self._episode is not ctx:  # a new episode: a fresh, seeded backend state
            self._episode = ctx
            self.actions.prepare(ctx)
            rng = np.random.default_rng([ctx.layout.seed, self.seed_offset])
            self.backend.reset(ctx, self.actions, rng)
        self._generator = None
        self._idle_decisions = 0

    def decide(self, ctx: SkillContext) -> bool:
        """Start the next skill; False when nothing is valid."""
        ctx.prepare_decision()  # slots recycled, frontier drawn on the map
        mask = self.actions.mask(ctx)
        if not mask.any():
            self.feedback_message = "no valid action"
            return False
        action = int(self.backend.select(ctx, self.actions, mask))
        if not 0 <= action < len(mask) or not (mask[action] or self.backend.chooses_invalid):
            raise HimosError(f"selector '{self.backend.name}' chose {describe(action)} (action {action}), which is not valid now")
        if not mask[action]:  # the "without masking" ablation: nothing runs, a step passes
            if self.backend.repeats_forever:  # a cycle of invalid choices, which would last to the step limit
                self.runtime.stalled = True
                self.feedback_message = f"the selector chose the invalid {describe(action)} again on an observation it had chosen it on"
                return False
            self._action, self._invocation, self._start = action, None, ctx.steps
            self._generator = _invalid_choice(ctx, action)
            return True
        invocation = self.actions.invocation(ctx, action)
        assert invocation is not None
        self._action, self._invocation, self._start = action, invocation, ctx.steps
        self._generator = invocation.skill.steps(ctx, **invocation.arguments)
        return True

    def update(self) -> TreeStatus:
        ctx = self.runtime.context()
        while True:
            if self._generator is None:
                if ctx.task.success:
                    return TreeStatus.SUCCESS
                if ctx.steps_left == 0:
                    return TreeStatus.FAILURE
                if self._idle_decisions >= STALL_DECISIONS:
                    self.runtime.stalled = True
                    self.feedback_message = f"{STALL_DECISIONS} decisions in a row took no step"
                    return TreeStatus.FAILURE
                if not self.decide(ctx):
                    return TreeStatus.FAILURE
            outcome = _advance(self._generator)  # type: ignore[arg-type]
            if outcome is None:
                return TreeStatus.RUNNING  # one low-level step per tick
            self._generator = None
            # idle: no control tick at all (under paper accounting an interaction's ticks are
            # not steps, but the robot did something)
            self._idle_decisions = self._idle_decisions + 1 if outcome.ticks == 0 else 0
            self.runtime.record(self.name, self._start, self._action, self._invocation, outcome)
            self.backend.observe(self._action, outcome)  # type: ignore[arg-type]
            # the skill's last step happened in an earlier tick: decide again in this one

    def terminate(self, new_status: TreeStatus) -> None:
        """Stopped while a skill runs: the call is recorded as cut short (see :func:`_cut_short`).

        The backend does not observe it: the skill did not finish, so its outcome says what
        stopped it, not what the chosen action achieves.
        """
        if new_status == TreeStatus.INVALID and self._generator is not None:
            generator, self._generator = self._generator, None
            outcome = _cut_short(self, generator, self.runtime.context())
            if outcome is not None:
                self.runtime.record(self.name, self._start, self._action, self._invocation, outcome)
