"""The Skill base class and its lifecycle.

When to use what (in the spirit of py_trees' ``Behaviour`` docstring):

- ``__init__(**config)``: once, when a tree is built. Takes the skill's *configuration*
  (YAML keys of the skill node, e.g. ``mode: drive``), validated by the skill's ``Config``
  pydantic model, so a tree with a bad key fails at load, not mid-episode. Nothing
  episode-specific belongs here.
- ``run(ctx, **arguments)``: each invocation. Binds the *arguments* (e.g. ``slot: 3``)
  against the contract, checks the preconditions (a failure here takes no step and returns
  reason ``PRECONDITION``), runs :meth:`execute` to completion, then checks the effects:
  a claimed success whose effects do not hold is reported as a failure (``EXECUTION``).
- ``steps(ctx, **arguments)``: the same, as a generator that yields after every low-level
  step, so a behaviour tree can tick it and a decorator can interrupt it.
- ``execute(ctx, args)``: what a subclass writes: a generator that moves the robot through
  the context (one ``yield`` per low-level step) and returns an :class:`Execution`.

Subclasses declare ``name``, ``contract`` and optionally a ``Config`` model. A minimal one::

    class Spin(Skill):
        name = "spin"
        contract = Contract(failures=(FailureReason.TIMEOUT,))
        class Config(SkillConfig):
            steps: int = 10
        def execute(self, ctx, args):
            for _ in range(self.config.steps):
                ctx.drive(np.array([0.0, 1.0]))
                yield
            return Execution.success()
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass
from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict, ValidationError

from himos_skills.skills.context import SkillContext
from himos_skills.skills.contract import Contract, SkillArgumentError
from himos_skills.skills.outcome import FailureReason, SkillOutcome, Status


class SkillConfig(BaseModel):
    """Base of every skill's (and selector's) configuration model.

    Strict, because the values come from YAML someone else may have written: unknown keys
    are errors, and no value is coerced into another type (``retries: '2'``, ``retries:
    true``, ``steps_eval: 20.0`` and ``deterministic: 'yes'`` are refused, where lax pydantic
    would take them), nor is a float infinite or NaN (``door_radius: .inf``). An integer is
    still a valid float.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


def validated_config(model: type[SkillConfig], owner: str, config: dict[str, Any]) -> Any:
    """Build a configuration model; every problem names its key (for skills and selectors)."""
    try:
        return model(**config)
    except ValidationError as exc:
        problems = "; ".join(f"'{'.'.join(str(p) for p in e['loc'])}': {e['msg'].lower()}" for e in exc.errors())
        raise SkillArgumentError(f"{owner}: bad configuration: {problems}") from None


@dataclass(frozen=True)
class Execution:
    """What a skill's behaviour reports before the effects are checked."""

    status: Status
    reason: FailureReason | None = None
    message: str = ""

    @classmethod
    def success(cls, message: str = "") -> "Execution":
        return cls(Status.SUCCESS, None, message)

    @classmethod
    def failure(cls, reason: FailureReason, message: str) -> "Execution":
        return cls(Status.FAILURE, reason, message)


StepGenerator = Generator[None, None, Execution]


class Skill:
    """A reusable subpolicy: a contract (data) and a behaviour (:meth:`execute`)."""

    name: ClassVar[str] = ""
    contract: ClassVar[Contract] = Contract()
    Config: ClassVar[type[SkillConfig]] = SkillConfig

    def __init__(self, **config: Any) -> None:
        self.config = validated_config(self.Config, f"skill '{self.name}'", config)

    @classmethod
    def check(cls, config: SkillConfig) -> None:
        """What ``himos tree check`` runs instead of building the skill: check what a valid
        configuration refers to (a file, a module) without side effects, raising
        :class:`~himos_skills.errors.HimosError` with what is wrong. A check never
        instantiates anything the configuration names. Default: nothing beyond ``Config``."""

    def execute(self, ctx: SkillContext, args: dict[str, Any]) -> StepGenerator:  # pragma: no cover - abstract
        raise NotImplementedError(f"skill '{self.name}' must implement execute()")
        yield

    # ----------------------------------------------------------------- running
    def steps(self, ctx: SkillContext, **arguments: Any) -> Generator[None, None, SkillOutcome]:
        """Run the skill, yielding after each low-level step; returns the outcome."""
        args = self.contract.bind(self.name, arguments)
        ctx.begin(self.name, args)
        unmet = self.contract.unmet_preconditions(ctx, args)
        if unmet:
            return self._finish(ctx, Execution.failure(FailureReason.PRECONDITION, "; ".join(c.describe(args) for c in unmet) + " does not hold"))
        if ctx.steps_left == 0:
            return self._finish(ctx, Execution.failure(FailureReason.TIMEOUT, "the episode has no steps left"))
        execution = yield from self.execute(ctx, args)
        if execution.status == Status.SUCCESS:
            unmet = self.contract.unmet_effects(ctx, args)
            if unmet:
                execution = Execution.failure(FailureReason.EXECUTION, "claimed success but " + "; ".join(c.describe(args) for c in unmet) + " does not hold")
        return self._finish(ctx, execution)

    def run(self, ctx: SkillContext, **arguments: Any) -> SkillOutcome:
        """Run the skill to completion."""
        generator = self.steps(ctx, **arguments)
        while True:
            try:
                next(generator)
            except StopIteration as stop:
                return stop.value

    def _finish(self, ctx: SkillContext, execution: Execution) -> SkillOutcome:
        outcome = ctx.end()
        outcome.status, outcome.reason, outcome.message = execution.status, execution.reason, execution.message
        return outcome

    def is_valid(self, ctx: SkillContext, **arguments: Any) -> bool:
        """Whether the preconditions hold now (the selector's valid-action mask)."""
        args = self.contract.bind(self.name, arguments)
        return not self.contract.unmet_preconditions(ctx, args)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.config!r})"
