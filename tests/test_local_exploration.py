"""Local exploration: runs any policy object, 4 steps in training and 20 in evaluation."""

import numpy as np
import pytest
from conftest import make_context

from himos_skills.errors import HimosError
from himos_skills.skills.builtin import LocalExploration
from himos_skills.skills.builtin.local_exploration import local_observation
from himos_skills.skills.outcome import RewardComponent
from himos_skills.skills.context import SkillContext


class Straight:
    """A policy that always drives forward; records what it was shown."""

    def __init__(self) -> None:
        self.seen: list[dict] = []

    def predict(self, observation):
        self.seen.append(observation)
        return np.array([1.0, 0.0], dtype=np.float32), None  # SB3 style: (action, state)


@pytest.mark.parametrize("mode,steps", [("train", 4), ("eval", 20)])
def test_steps_per_invocation_follow_the_mode(two_rooms_world, mode: str, steps: int) -> None:
    ctx = make_context(two_rooms_world, start=(1.0, 2.0, 0.0), mode=mode)
    policy = Straight()
    outcome = LocalExploration(policy=policy).run(ctx)
    assert outcome.succeeded and outcome.duration == steps and len(policy.seen) == steps
    assert outcome.rewards[RewardComponent.EXPLORATION] == pytest.approx(-0.05)
    assert outcome.path_length > 0


def test_the_policy_sees_doors_and_containers_as_obstacles(two_rooms_world) -> None:
    ctx = make_context(two_rooms_world, start=(2.6, 2.0, 0.0))  # the door ahead is mapped
    observation = local_observation(ctx)
    assert observation["fine_map"].shape == (84, 84, 3) and observation["coarse_map"].shape == (224, 224, 3)
    door = ctx.registry.mapped()[0]
    colours = {tuple(c) for c in observation["coarse_map"].reshape(-1, 3)}
    assert door.colour not in colours  # instance colours are hidden from the local policy
    assert door.colour in {tuple(c) for c in ctx.coarse_map().reshape(-1, 3)}  # but not from the selector
    assert observation["goal"].shape == (6,) and observation["robot_state"].shape == (6,)


def test_policy_by_module_path_and_clear_errors() -> None:
    skill = LocalExploration(policy="himos_skills.skills.policies.reactive_explorer:ReactiveExplorer")
    assert hasattr(skill.policy, "predict")
    with pytest.raises(HimosError, match="cannot import module 'himos_skills.no_such_module'"):
        LocalExploration(policy="himos_skills.no_such_module:Policy")
    with pytest.raises(HimosError, match="module 'tempfile' is not allowed"):  # would make a directory
        LocalExploration(policy="tempfile:TemporaryDirectory")
    with pytest.raises(HimosError, match="has no 'Nope'"):
        LocalExploration(policy="himos_skills.skills.policies.reactive_explorer:Nope")
    with pytest.raises(HimosError, match="no predict"):
        LocalExploration(policy=object())


def test_omnidirectional_robots_run_a_v_w_policy_as_differential_motion(two_rooms) -> None:
    from himos_skills.sim.world import World

    with World(two_rooms, robot="tiago_pro") as world:
        ctx = make_context(world, start=(1.0, 2.0, 0.0))
        outcome = LocalExploration(policy=Straight()).run(ctx)
        assert outcome.succeeded and ctx.pose.x > 1.5 and ctx.pose.y == pytest.approx(2.0)


def test_reactive_explorer_explores_without_crashing_into_walls(two_rooms_world) -> None:
    ctx = make_context(two_rooms_world, start=(1.0, 1.0, 0.3))
    skill = LocalExploration()  # the shipped rule-based policy
    explored = ctx.semantic_map.explored.sum()
    for _ in range(8):
        skill.run(ctx)
    assert ctx.semantic_map.explored.sum() > 1.5 * explored
    assert ctx.task.collisions <= 0.1 * ctx.steps


def test_the_observation_cuts_a_crop_only_when_the_policy_reads_it(two_rooms_world, monkeypatch: pytest.MonkeyPatch) -> None:
    """The rule-based explorer reads only the coarse crop; the fine one must cost it nothing,
    and a learned policy's dict(observation) must still get both, equal to the context's crops."""
    ctx = make_context(two_rooms_world, start=(2.6, 2.0, 0.0))
    cut = []
    fine = SkillContext.fine_map
    monkeypatch.setattr(SkillContext, "fine_map", lambda self, *a, **k: cut.append(1) or fine(self, *a, **k))
    observation = local_observation(ctx)
    observation["coarse_map"]
    assert cut == [] and set(observation) == {"fine_map", "coarse_map", "robot_state", "goal"}
    entries = dict(observation)
    assert cut == [1]
    np.testing.assert_array_equal(entries["fine_map"], fine(ctx, True))
    np.testing.assert_array_equal(entries["coarse_map"], ctx.coarse_map(True))
