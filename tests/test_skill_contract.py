"""The skill contract: arguments, preconditions, effects, failure reasons, what-if."""

import numpy as np
import pytest
from conftest import make_context

from himos_skills.skills.contract import Condition, Contract, Parameter, SkillArgumentError
from himos_skills.skills.outcome import FailureReason, Status
from himos_skills.skills.skill import Execution, Skill, SkillConfig

ALWAYS_FALSE = Condition("never", "something that never holds", lambda ctx, args: False, ("never",))


class Spin(Skill):
    """Turns on the spot. ``- skill: spin``."""

    name = "spin"
    contract = Contract(
        parameters=(Parameter("turns", int, "steps to turn", default=3, minimum=1, maximum=50),),
        failures=(FailureReason.PRECONDITION, FailureReason.TIMEOUT),
    )

    class Config(SkillConfig):
        speed: float = 1.0

    def execute(self, ctx, args):
        for _ in range(args["turns"]):
            ctx.drive(np.array([0.0, self.config.speed]))
            yield
        return Execution.success()


class Liar(Spin):
    """Claims success but promises an effect that never holds."""

    name = "liar"
    contract = Contract(parameters=Spin.contract.parameters, effects=(ALWAYS_FALSE,), failures=(FailureReason.EXECUTION,))


class Guarded(Spin):
    """Has a precondition that never holds."""

    name = "guarded"
    contract = Contract(parameters=Spin.contract.parameters, preconditions=(ALWAYS_FALSE,), failures=(FailureReason.PRECONDITION,))


def test_arguments_are_validated_with_the_key_named() -> None:
    contract = Spin.contract
    assert contract.bind("spin", {}) == {"turns": 3}
    with pytest.raises(SkillArgumentError, match="unknown argument.*speed"):
        contract.bind("spin", {"speed": 2})
    with pytest.raises(SkillArgumentError, match="'turns' must be int"):
        contract.bind("spin", {"turns": "many"})
    with pytest.raises(SkillArgumentError, match=r"'turns' must be within \[1, 50\]"):
        contract.bind("spin", {"turns": 99})
    slot = Parameter("slot", int, "an instance slot", minimum=0, maximum=9)
    with pytest.raises(SkillArgumentError, match="'slot' is required"):
        Contract(parameters=(slot,)).bind("x", {})


def test_configuration_is_validated_at_construction() -> None:
    with pytest.raises(SkillArgumentError, match="'sped'"):
        Spin(sped=2.0)
    assert Spin(speed=0.5).config.speed == 0.5


def test_success_reports_duration_path_and_steps(two_rooms_world) -> None:
    ctx = make_context(two_rooms_world)
    before = ctx.steps
    outcome = Spin().run(ctx, turns=5)
    assert outcome.status == Status.SUCCESS and outcome.duration == 5 == ctx.steps - before
    assert outcome.path_length == pytest.approx(0.0)


def test_unmet_precondition_fails_without_taking_a_step(two_rooms_world) -> None:
    ctx = make_context(two_rooms_world)
    before = ctx.steps
    outcome = Guarded().run(ctx)
    assert outcome.status == Status.FAILURE and outcome.reason == FailureReason.PRECONDITION
    assert "never holds" in outcome.message and outcome.duration == 0 and ctx.steps == before
    assert not Guarded().is_valid(ctx)


def test_a_claimed_success_whose_effect_does_not_hold_is_a_failure(two_rooms_world) -> None:
    ctx = make_context(two_rooms_world)
    outcome = Liar().run(ctx, turns=2)
    assert outcome.status == Status.FAILURE and outcome.reason == FailureReason.EXECUTION
    assert "claimed success" in outcome.message and outcome.duration == 2


def test_steps_yields_once_per_low_level_step(two_rooms_world) -> None:
    ctx = make_context(two_rooms_world)
    generator = Spin().steps(ctx, turns=4)
    yielded = 0
    with pytest.raises(StopIteration) as stop:
        while True:
            next(generator)
            yielded += 1
    assert yielded == 4 and stop.value.value.duration == 4


def test_what_if_simulation_applies_effects_to_facts() -> None:
    from himos_skills.skills.builtin import OpenInstance

    contract = OpenInstance.contract
    facts = {("mapped", "2"), ("openable", "2")}
    after = contract.simulate(facts, {"slot": 2})
    assert after is not None and ("open", "2") in after
    assert contract.simulate(after, {"slot": 2}) is None  # already open: the precondition fails
    assert contract.simulate(set(), {"slot": 2}) is None  # not mapped


def test_contract_json_schema_lists_parameters() -> None:
    schema = Spin.contract.json_schema()
    assert schema["properties"]["turns"]["type"] == "integer" and schema["properties"]["turns"]["maximum"] == 50
    assert schema["required"] == [] and schema["additionalProperties"] is False
