"""The skill contract: parameters, preconditions, effects and failure reasons, as data.

When each part is evaluated (see ``docs/skill_contract.md`` for the full table):

===================  ==========================================================  ===============================
part                 evaluated                                                   if it does not hold
===================  ==========================================================  ===============================
parameters           when a tree is loaded (types, ranges) and at each call       load error naming file/line/key
preconditions        by the selector for the valid-action mask, before every      invalid action / FAILURE with
                     decision; by the skill right before it starts                reason PRECONDITION, no step taken
effects              right after the behaviour reports success                    FAILURE with reason EXECUTION
failure reasons      declared: a skill may only fail with the reasons it lists    ``check_skill`` reports it
===================  ==========================================================  ===============================

A :class:`Condition` can both *evaluate* (in the real world, through a skill context) and
*apply* (to a set of symbolic facts, for what-if reasoning by planners or selectors), in the
manner of SkiROS2's conditions.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from himos_skills.errors import HimosError
from himos_skills.skills.outcome import FailureReason

if TYPE_CHECKING:
    from himos_skills.skills.context import SkillContext

Fact = tuple[str, ...]
Check = Callable[["SkillContext", Mapping[str, Any]], bool]


class SkillArgumentError(HimosError):
    """A skill was called or configured with a missing, unknown or mistyped argument."""


_REQUIRED = object()


@dataclass(frozen=True)
class Parameter:
    """One argument of a skill invocation (an instance slot, say)."""

    name: str
    type: type
    description: str
    default: Any = _REQUIRED
    minimum: float | None = None
    maximum: float | None = None

    @property
    def required(self) -> bool:
        return self.default is _REQUIRED

    def coerce(self, value: Any, skill: str) -> Any:
        if self.type is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, self.type) or (self.type is int and isinstance(value, bool)):
            raise SkillArgumentError(f"skill '{skill}': argument '{self.name}' must be {self.type.__name__}; got {value!r:.80}")
        if self.type is float and not math.isfinite(value):
            raise SkillArgumentError(f"skill '{skill}': argument '{self.name}' must be a finite number; got {value!r}")
        if self.minimum is not None and value < self.minimum or self.maximum is not None and value > self.maximum:
            raise SkillArgumentError(f"skill '{skill}': argument '{self.name}' must be within [{self.minimum}, {self.maximum}]; got {value!r}")
        return value

    def json_schema(self) -> dict[str, Any]:
        kind = {int: "integer", float: "number", str: "string", bool: "boolean"}[self.type]
        schema: dict[str, Any] = {"type": kind, "description": self.description}
        if self.minimum is not None:
            schema["minimum"] = self.minimum
        if self.maximum is not None:
            schema["maximum"] = self.maximum
        if not self.required:
            schema["default"] = self.default
        return schema


@dataclass(frozen=True)
class Condition:
    """A named predicate over the map and robot state, with its symbolic fact.

    ``check(ctx, args)`` evaluates it in the world; ``fact(args)`` is the symbolic statement
    it stands for (``("open", "3")``), used by :meth:`Contract.simulate`.
    """

    name: str
    description: str
    check: Check
    fact_template: tuple[str, ...] = ()
    negated: bool = False  # the fact must be absent (precondition) / is removed (effect)

    def holds(self, ctx: "SkillContext", args: Mapping[str, Any]) -> bool:
        return bool(self.check(ctx, args))

    def fact(self, args: Mapping[str, Any]) -> Fact:
        return tuple(str(args.get(part[1:], part)) if part.startswith("$") else part for part in self.fact_template)

    def describe(self, args: Mapping[str, Any] | None = None) -> str:
        return self.description.format(**(args or {})) if args else self.description


@dataclass(frozen=True)
class Contract:
    """What a skill needs, promises and how it may fail."""

    parameters: tuple[Parameter, ...] = ()
    preconditions: tuple[Condition, ...] = ()
    effects: tuple[Condition, ...] = ()
    failures: tuple[FailureReason, ...] = (FailureReason.PRECONDITION, FailureReason.TIMEOUT)
    mobility: str = "brings the robot where it needs to be itself"
    notes: str = ""

    def bind(self, skill: str, args: Mapping[str, Any]) -> dict[str, Any]:
        """Validate call arguments: unknown, missing and mistyped ones are errors naming the key."""
        known = {p.name: p for p in self.parameters}
        unknown = sorted(set(args) - set(known))
        if unknown:
            raise SkillArgumentError(f"skill '{skill}': unknown argument(s) {', '.join(unknown)}; known: {', '.join(known) or '(none)'}")
        bound: dict[str, Any] = {}
        for name, parameter in known.items():
            if name in args:
                bound[name] = parameter.coerce(args[name], skill)
            elif parameter.required:
                raise SkillArgumentError(f"skill '{skill}': argument '{name}' is required ({parameter.description})")
            else:
                bound[name] = parameter.default
        return bound

    def unmet_preconditions(self, ctx: "SkillContext", args: Mapping[str, Any]) -> list[Condition]:
        return [c for c in self.preconditions if not c.holds(ctx, args)]

    def unmet_effects(self, ctx: "SkillContext", args: Mapping[str, Any]) -> list[Condition]:
        return [c for c in self.effects if not c.holds(ctx, args)]

    def simulate(self, facts: set[Fact], args: Mapping[str, Any]) -> set[Fact] | None:
        """What-if: the facts after a successful run, or None if a precondition fails symbolically."""
        for c in self.preconditions:
            if not c.fact_template:
                continue
            present = c.fact(args) in facts
            if present == c.negated:
                return None
        after = set(facts)
        for c in self.effects:
            if c.fact_template:
                (after.discard if c.negated else after.add)(c.fact(args))
        return after

    def json_schema(self) -> dict[str, Any]:
        return {
            "type": "object",
            "properties": {p.name: p.json_schema() for p in self.parameters},
            "required": [p.name for p in self.parameters if p.required],
            "additionalProperties": False,
        }
