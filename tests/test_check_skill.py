"""check_skill: the built-in skills pass it; broken plug-ins are told exactly what is wrong."""

import numpy as np
import pytest
from conftest import make_context

from himos_skills.skills.builtin import FrontierExploration, LocalExploration, NavigateToInstance, OpenInstance
from himos_skills.skills.check import SkillCheckError, check_skill
from himos_skills.skills.contract import Contract
from himos_skills.skills.outcome import FailureReason
from himos_skills.skills.skill import Execution, Skill


@pytest.fixture()
def contexts(two_rooms_world):
    def make(seed: int):
        return make_context(two_rooms_world, start=(2.6, 2.0, 0.0), seed=seed)

    return make


@pytest.fixture()
def in_view(two_rooms_world):
    """Contexts with a plant and the closed door d0 both mapped from the start.

    The instance registry draws slots from the episode's seed: the plant is in slot 5 for
    seeds 0 and 1, the door in slot 8 for seeds 0 and 2 (an empty slot would check nothing
    but the precondition failure, which is what check_skill now refuses).
    """
    from himos_skills.sim.episode import TargetPlacement

    def make(seed: int):
        return make_context(two_rooms_world, targets=[TargetPlacement("plant", 3.5, 1.2)], start=(2.0, 2.0, 0.0), seed=seed)

    return make


@pytest.mark.parametrize(
    "skill,arguments,seeds",
    [
        (LocalExploration(), [{}], (0, 1)),
        (FrontierExploration(), [{}], (0, 1)),
        (NavigateToInstance(), [{"slot": 5}, {"slot": 9}], (0, 1)),  # the plant, an empty slot
        (OpenInstance(), [{"slot": 8}], (0, 2)),  # the door
    ],
)
def test_builtin_skills_pass(in_view, skill, arguments, seeds) -> None:
    report = check_skill(skill, arguments, make_context=in_view, seeds=seeds)
    assert report.ok and report.successes >= 1


class Sloppy(Skill):
    name = "Sloppy Skill"
    contract = Contract(failures=(FailureReason.PRECONDITION,))

    def execute(self, ctx, args):
        ctx.drive(np.array([0.0, 1.0]))
        ctx.drive(np.array([0.0, 1.0]))
        yield  # one yield for two steps
        return Execution.failure(FailureReason.PLANNING, "undeclared")


def test_a_sloppy_skill_gets_every_problem_listed(contexts) -> None:
    with pytest.raises(SkillCheckError) as err:
        check_skill(Sloppy(), make_context=contexts, seeds=(0,))
    message = str(err.value)
    assert "snake_case" in message
    assert "docstring" in message
    assert "undeclared reason" in message
    assert "yielded 1 times for 2 low-level steps" in message


# ----------------------------------------------------------------- outcome counts and promises
from himos_skills.skills.conditions import INSTANCE_OPEN  # noqa: E402
from himos_skills.skills.contract import Parameter  # noqa: E402
from himos_skills.skills.outcome import SkillOutcome, Status  # noqa: E402

SLOT = Parameter("slot", int, "instance slot (0-9)", minimum=0, maximum=9)


class EvenSeedsOnly(Skill):
    """Waits one step; succeeds in episodes of even seed, fails (declared) in odd ones."""

    name = "even_seeds_only"
    contract = Contract(failures=(FailureReason.PRECONDITION, FailureReason.EXECUTION, FailureReason.TIMEOUT))

    def execute(self, ctx, args):
        ctx.wait()
        yield
        if ctx.layout.seed % 2:
            return Execution.failure(FailureReason.EXECUTION, "odd seed")
        return Execution.success()


class ClaimsToOpen(Skill):
    """Declares that it opens the instance in the slot, waits a step and claims success."""

    name = "claims_to_open"
    contract = Contract(parameters=(SLOT,), effects=(INSTANCE_OPEN,), failures=(FailureReason.PRECONDITION, FailureReason.EXECUTION, FailureReason.TIMEOUT))

    def execute(self, ctx, args):
        ctx.wait()
        yield
        return Execution.success()


class SkipsTheEffectCheck(ClaimsToOpen):
    """The same, with a ``steps`` of its own that reports success without checking the effects."""

    name = "skips_the_effect_check"

    def steps(self, ctx, **arguments):
        args = self.contract.bind(self.name, arguments)
        ctx.begin(self.name, args)
        yield from self.execute(ctx, args)
        outcome = ctx.end()
        outcome.status = Status.SUCCESS
        return outcome


def test_declared_failures_on_some_seeds_pass_and_are_counted(contexts) -> None:
    report = check_skill(EvenSeedsOnly(), make_context=contexts, seeds=(0, 1, 2))
    assert report.ok
    assert report.successes == 2 and report.failures == {FailureReason.EXECUTION: 1}
    assert report.counts() == "3 runs: 2 successes; failures: execution 1"
    assert "3 runs: 2 successes; failures: execution 1" in report.summary()


def test_counts_of_a_builtin_skill_are_per_reason(in_view) -> None:
    report = check_skill(NavigateToInstance(), [{"slot": 5}, {"slot": 9}], make_context=in_view, seeds=(0, 1))
    assert [o.succeeded for o in report.outcomes] == [True, True, False, False]  # the plant twice, then the empty slot
    assert report.counts() == "4 runs: 2 successes; failures: precondition 2"
    assert report.effects["at_navigation_goal"].after_success == 2


def test_a_skill_that_never_succeeds_fails_the_check(contexts) -> None:
    with pytest.raises(SkillCheckError) as err:
        check_skill(ClaimsToOpen(), [{"slot": 0}], make_context=contexts, seeds=(0, 1))
    message = str(err.value)
    assert "(2 runs: 0 successes; failures: execution 2)" in message
    assert "never succeeded in 2 runs (seeds 0, 1; arguments {'slot': 0}): failures execution 2" in message
    assert "claimed success but instance in slot 0 is open (read from its joint) does not hold" in message
    assert "effect instance_open (instance in slot {slot} is open (read from its joint)) never held" in message


def test_declared_only_precondition_failures_still_fail_the_check(contexts) -> None:
    report = check_skill(NavigateToInstance(), [{"slot": 9}], make_context=contexts, seeds=(0, 1), raise_on_problem=False)
    assert report.failures == {FailureReason.PRECONDITION: 2}
    assert any(p.startswith("never succeeded in 2 runs") and "failures precondition 2" in p for p in report.problems)


def test_an_effect_never_true_after_a_success_fails_the_check(contexts) -> None:
    report = check_skill(SkipsTheEffectCheck(), [{"slot": 0}], make_context=contexts, seeds=(0, 1), raise_on_problem=False)
    assert report.successes == 2
    assert report.effects["instance_open"].after_success == 0
    assert any("effect instance_open" in p and "held after none of the 2 successes" in p for p in report.problems)
    assert "held after 0 of 2 successes" in report.summary()


# ----------------------------------------------------------------- himos skills check
def test_cli_check_prints_the_counts_of_a_skill_that_passes() -> None:
    from typer.testing import CliRunner

    from himos_skills.cli.main import app

    result = CliRunner().invoke(app, ["skills", "check", "local_exploration", "--seeds", "0", "--config", '{"steps_eval": 4}'])
    assert result.exit_code == 0, result.output
    assert "skill 'local_exploration': 1 runs: 1 successes; no failures" in result.output
    assert result.output.strip().endswith("ok")


def test_cli_check_fails_a_skill_that_never_succeeds() -> None:
    from typer.testing import CliRunner

    from himos_skills.cli.main import app

    result = CliRunner().invoke(app, ["skills", "check", "navigate_to_instance", "--args", '{"slot": 9}', "--seeds", "0"])
    assert isinstance(result.exception, SkillCheckError)  # main() prints it and exits with status 2
    assert "1 runs: 0 successes; failures: precondition 1" in result.output
    assert "problem: never succeeded in 1 runs" in result.output


def test_cli_check_names_a_bad_json_option() -> None:
    from typer.testing import CliRunner

    from himos_skills.cli.main import app
    from himos_skills.errors import HimosError

    result = CliRunner().invoke(app, ["skills", "check", "local_exploration", "--args", "{slot: 0}"])
    assert isinstance(result.exception, HimosError) and "--args: not JSON" in str(result.exception)
