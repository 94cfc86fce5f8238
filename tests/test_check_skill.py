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


@pytest.mark.parametrize(
    "skill,arguments",
    [
        (LocalExploration(), [{}]),
        (FrontierExploration(), [{}]),
        (NavigateToInstance(), [{"slot": 0}, {"slot": 5}]),
        (OpenInstance(), [{"slot": 0}]),
    ],
)
def test_builtin_skills_pass(contexts, skill, arguments) -> None:
    report = check_skill(skill, arguments, make_context=contexts, seeds=(0, 1))
    assert report.ok and report.outcomes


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
