"""``check_skill``: what a plug-in author runs on a custom skill (cf. gymnasium's env checker).

It checks the contract as data (names, typed and described parameters, conditions with
descriptions, declared failure reasons, a documented configuration) and then runs the skill
in seeded episodes: outcomes are well-formed, failures use declared reasons, a claimed
success satisfies the effects, an unmet precondition takes no step, the generator yields
once per low-level step, and the same seed gives the same outcome.

Over all the runs it also counts the outcomes (successes, failures by reason) and checks
that the contract's promise is ever kept: a skill that fails on some seeds with a declared
reason is fine (a locked door is a declared EXECUTION failure), but one that never succeeds
on any seed, or declares an effect that never holds after a success, is a broken skill
whose every run happens to fail "correctly", so it fails the check.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from himos_skills.errors import HimosError
from himos_skills.skills.context import SkillContext
from himos_skills.skills.contract import Condition, Contract, Parameter
from himos_skills.skills.outcome import FailureReason, RewardComponent, SkillOutcome, Status
from himos_skills.skills.skill import Skill, SkillConfig

ContextFactory = Callable[[int], SkillContext]
NAME_PATTERN = re.compile(r"^[a-z][a-z0-9_]*$")


class SkillCheckError(HimosError):
    """The skill broke a rule of the contract; the message lists every problem found."""


@dataclass
class EffectTally:
    """How often one declared effect held, over the runs of a check.

    ``after_success``: of the successful runs, in how many it held at the end (all of them,
    for a skill built on :meth:`Skill.steps`, which turns a success whose effects do not hold
    into an EXECUTION failure); ``at_end``: of all runs, in how many it held at the end (the
    hint when the skill never succeeds: an effect that never held is the one it cannot keep).
    """

    description: str
    after_success: int = 0
    at_end: int = 0


@dataclass
class SkillCheckReport:
    """What :func:`check_skill` found: the problems, one outcome per (arguments, seed) run, and
    per declared effect how often it held."""

    skill: str
    problems: list[str] = field(default_factory=list)
    outcomes: list[SkillOutcome] = field(default_factory=list)
    effects: dict[str, EffectTally] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.problems

    @property
    def successes(self) -> int:
        return sum(o.succeeded for o in self.outcomes)

    @property
    def failures(self) -> Counter[FailureReason]:
        """Failed runs by reason (most frequent first when iterated with ``most_common``)."""
        return Counter(o.reason for o in self.outcomes if not o.succeeded and o.reason is not None)

    def counts(self) -> str:
        """One line: ``4 runs: 2 successes; failures: execution 1, precondition 1``."""
        failures = ", ".join(f"{reason.value} {n}" for reason, n in sorted(self.failures.items(), key=lambda item: (-item[1], item[0].value)))
        return f"{len(self.outcomes)} runs: {self.successes} successes" + (f"; failures: {failures}" if failures else "; no failures")

    def summary(self) -> str:
        """The outcome counts, then each declared effect's tally, then the problems (if any)."""
        lines = [f"skill '{self.skill}': {self.counts()}"]
        for name, tally in self.effects.items():
            lines.append(f"  effect {name} ({tally.description}): held after {tally.after_success} of {self.successes} successes, at the end of {tally.at_end} of {len(self.outcomes)} runs")
        lines += [f"  problem: {p}" for p in self.problems]
        return "\n".join(lines)


def default_context_factory(scene: str = "seen_01", mode: str = "eval", num_objects: int = 3, robot: str = "tiago") -> ContextFactory:
    """Contexts of seeded episodes in one shipped apartment (one World, reused)."""
    from himos_skills.sim.apartment import apartment_path, load_apartment
    from himos_skills.sim.episode import sample_episode
    from himos_skills.sim.world import World

    apartment = load_apartment(apartment_path(scene))
    world = World(apartment, robot=robot)

    def make(seed: int) -> SkillContext:
        layout = sample_episode(apartment, world.catalog, seed, world.robot.spec.base_radius, mode=mode, num_objects=num_objects)  # type: ignore[arg-type]
        return SkillContext.start(world, layout, mode=mode, seed=seed)  # type: ignore[arg-type]

    make.world = world  # type: ignore[attr-defined]
    return make


def _static_problems(skill: Skill) -> list[str]:
    problems = []
    cls = type(skill)
    if not NAME_PATTERN.match(cls.name or ""):
        problems.append(f"name {cls.name!r} must be snake_case (letters, digits, underscores)")
    if not (cls.__doc__ or "").strip():
        problems.append("the class needs a docstring (show its YAML there)")
    contract = cls.contract
    if not isinstance(contract, Contract):
        return problems + [f"contract must be a Contract; got {type(contract).__name__}"]
    for p in contract.parameters:
        if not isinstance(p, Parameter) or p.type not in (int, float, str, bool) or not p.description:
            problems.append(f"parameter {getattr(p, 'name', p)!r} must be a Parameter of int/float/str/bool with a description")
    for c in (*contract.preconditions, *contract.effects):
        if not isinstance(c, Condition) or not c.description or not callable(c.check):
            problems.append(f"condition {getattr(c, 'name', c)!r} must be a Condition with a description and a check")
    if any(not isinstance(r, FailureReason) for r in contract.failures):
        problems.append("failures must be FailureReason members")
    if contract.preconditions and FailureReason.PRECONDITION not in contract.failures:
        problems.append("a skill with preconditions must declare the PRECONDITION failure")
    if not issubclass(cls.Config, SkillConfig):
        problems.append("Config must subclass SkillConfig (unknown keys must be errors)")
    else:
        for name, info in cls.Config.model_fields.items():
            if not info.description:
                problems.append(f"configuration key '{name}' needs a description (it becomes the tree schema's doc)")
    return problems


def _outcome_problems(skill: Skill, outcome: SkillOutcome, yielded: int, steps_taken: int, ctx: SkillContext, args: dict[str, Any]) -> list[str]:
    problems = []
    contract = type(skill).contract
    if outcome.status not in (Status.SUCCESS, Status.FAILURE):
        problems.append(f"status must be a Status; got {outcome.status!r}")
    if outcome.status == Status.FAILURE and outcome.reason not in contract.failures:
        problems.append(f"failed with undeclared reason {outcome.reason!r} ({outcome.message})")
    if outcome.duration != steps_taken:
        problems.append(f"duration {outcome.duration} differs from the {steps_taken} low-level steps taken")
    if yielded != steps_taken:
        problems.append(f"steps() yielded {yielded} times for {steps_taken} low-level steps (yield once per step)")
    if outcome.path_length < 0:
        problems.append("path_length must not be negative")
    if any(not isinstance(k, RewardComponent) for k in outcome.rewards):
        problems.append("reward components must be RewardComponent members")
    if outcome.succeeded and contract.unmet_effects(ctx, contract.bind(skill.name, args)):
        problems.append("reported success while an effect does not hold")
    if outcome.reason == FailureReason.PRECONDITION and outcome.duration:
        problems.append("a PRECONDITION failure must take no step")
    return problems


def _run(skill: Skill, ctx: SkillContext, args: dict[str, Any]) -> tuple[SkillOutcome, int, int]:
    before = ctx.steps
    generator = skill.steps(ctx, **args)
    yielded = 0
    while True:
        try:
            next(generator)
            yielded += 1
        except StopIteration as stop:
            return stop.value, yielded, ctx.steps - before


def _tally_effects(report: SkillCheckReport, skill: Skill, ctx: SkillContext, args: dict[str, Any], outcome: SkillOutcome) -> None:
    """Evaluate every declared effect at the end of a run, in the run's own context."""
    contract = type(skill).contract
    bound = contract.bind(skill.name, args)
    for effect in contract.effects:
        tally = report.effects.setdefault(effect.name, EffectTally(effect.description))
        if effect.holds(ctx, bound):
            tally.at_end += 1
            tally.after_success += outcome.succeeded


def _promise_problems(report: SkillCheckReport, seeds: Sequence[int], arguments: Sequence[dict[str, Any]]) -> list[str]:
    """Over all runs: the skill succeeds at least once, and every declared effect held after a success.

    A failure with a declared reason is fine run by run; that *every* run fails, or that an
    effect is never true, says the behaviour cannot deliver what the contract promises
    (the selector would keep choosing a skill that never works).
    """
    if not report.outcomes:
        return []  # every run raised: already reported
    runs = f"{len(report.outcomes)} runs (seeds {', '.join(map(str, seeds))}; arguments {', '.join(map(str, arguments))})"
    problems = []
    if report.successes == 0:
        reasons = ", ".join(f"{reason.value} {n}" for reason, n in report.failures.most_common())
        messages = Counter(o.message for o in report.outcomes if not o.succeeded)
        message, times = messages.most_common(1)[0]
        problems.append(
            f"never succeeded in {runs}: failures {reasons}; most often: {message!r} ({times}x). "
            "Check it on seeds and arguments where it can succeed, or fix the behaviour"
        )
    for name, tally in report.effects.items():
        if report.successes and tally.after_success == 0:
            problems.append(f"effect {name} ({tally.description}) held after none of the {report.successes} successes in {runs}: the skill does not do what it declares")
        elif report.successes == 0 and tally.at_end == 0:
            problems.append(f"effect {name} ({tally.description}) never held, at the end of any of {runs}")
    return problems


def check_skill(
    skill: Skill,
    arguments: Sequence[dict[str, Any]] = ({},),
    make_context: ContextFactory | None = None,
    seeds: Sequence[int] = (0, 1),
    raise_on_problem: bool = True,
) -> SkillCheckReport:
    """Check a skill instance; raises :class:`SkillCheckError` listing every problem found.

    Each (arguments, seed) pair is one run (run twice, for determinism); the report counts
    their outcomes (:meth:`SkillCheckReport.counts`) and tallies each declared effect. Pick
    seeds and arguments where the skill can succeed: a skill that succeeds on none of them
    fails the check, whatever reasons it declares.
    """
    report = SkillCheckReport(skill=type(skill).name)
    report.problems += _static_problems(skill)
    make_context = make_context or default_context_factory()
    for args in arguments:
        for seed in seeds:
            results = []
            for _ in range(2):  # twice: the same seed must give the same outcome
                ctx = make_context(seed)
                try:
                    outcome, yielded, taken = _run(skill, ctx, dict(args))
                except HimosError as exc:
                    report.problems.append(f"seed {seed}, arguments {args}: raised {type(exc).__name__}: {exc}")
                    break
                report.problems += [f"seed {seed}, arguments {args}: {p}" for p in _outcome_problems(skill, outcome, yielded, taken, ctx, args)]
                if not results:  # the first run of a seed is the one counted (the second repeats it)
                    _tally_effects(report, skill, ctx, args, outcome)
                results.append(outcome)
            if len(results) == 2:
                a, b = results
                if (a.status, a.reason, a.duration, round(a.path_length, 6), dict(a.rewards)) != (b.status, b.reason, b.duration, round(b.path_length, 6), dict(b.rewards)):
                    report.problems.append(f"seed {seed}, arguments {args}: not deterministic ({a.summary()} vs {b.summary()})")
            if results:
                report.outcomes.append(results[0])
    report.problems += _promise_problems(report, seeds, arguments)
    if raise_on_problem and report.problems:
        raise SkillCheckError(f"skill '{report.skill}' failed check_skill ({report.counts()}):\n- " + "\n- ".join(report.problems))
    return report
