"""End to end: a shipped tree file runs a short evaluation episode in PyBullet."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from himos_skills.errors import HimosError
from himos_skills.evaluation.episode import EpisodeSpec, WorldCache, run_episode
from himos_skills.paths import TREES_DIR
from himos_skills.selectors.actions import NUM_ACTIONS, ActionSet
from himos_skills.selectors.greedy import Greedy
from himos_skills.skills.context import SkillContext
from himos_skills.skills.outcome import FailureReason
from himos_skills.tree.behaviours import CUT_BY_STEP_LIMIT, CUT_BY_SUCCESS, CUT_BY_TIMEOUT, INVALID_CHOICE
from himos_skills.tree.loader import load_tree
from himos_skills.tree.skill_tree import SkillTree
from himos_skills.tree.statistics import Decision

# the episode these tests run: Greedy finds its one target in 54 steps (seen_01's first episode
# takes 404), so each check costs about a fifth of the time and checks the same
SHORT_SCENE, SHORT_EPISODE = "seen_02", 1


def assert_every_step_is_in_a_call(decisions: list[Decision], steps: int) -> None:
    """The calls tile the episode: each starts where the last ended, the last ends at its end."""
    assert decisions, "no call recorded"
    end = 0
    for decision in decisions:
        assert decision.step == end, f"{decision.node} starts at step {decision.step}, the call before ended at {end}"
        end += decision.outcome.duration
    assert end == steps


def test_greedy_tree_runs_an_episode() -> None:
    spec = EpisodeSpec(tree=str(TREES_DIR / "greedy.yaml"), split="seen", scene=SHORT_SCENE, num_objects=1, episode=SHORT_EPISODE)
    result = run_episode(spec)
    assert result.key == f"seen/{SHORT_SCENE}/k1/e{SHORT_EPISODE}/s0" and result.num_objects == 1
    assert 0 < result.steps <= 1000 and 0.0 <= result.spl <= 1.0 and result.found <= 1
    assert result.success == (result.found == 1)
    assert result.skills, "per-skill statistics are empty"
    for stats in result.skills.values():
        assert stats["calls"] >= 1 and 0 <= stats["successes"] <= stats["calls"]
        assert sum(stats["failures"].values()) == stats["calls"] - stats["successes"]


def test_every_step_of_a_successful_episode_belongs_to_a_recorded_call() -> None:
    """The episode ends under a running skill (its step found the last target); that call counts too."""
    tree = load_tree(TREES_DIR / "greedy.yaml")
    result = run_episode(EpisodeSpec(tree="greedy", split="seen", scene=SHORT_SCENE, num_objects=1, episode=SHORT_EPISODE), tree=tree)
    assert result.success
    assert sum(stats["steps"] for stats in result.skills.values()) == result.steps
    assert sum(stats["calls"] for stats in result.skills.values()) == len(tree.runtime.statistics.decisions)
    assert_every_step_is_in_a_call(tree.runtime.statistics.decisions, result.steps)
    last = tree.runtime.statistics.decisions[-1].outcome
    assert last.succeeded and last.message == CUT_BY_SUCCESS and last.found


def test_every_step_of_an_episode_out_of_steps_belongs_to_a_recorded_call() -> None:
    tree = load_tree(TREES_DIR / "greedy.yaml")

    def short(ctx: SkillContext) -> None:  # a 40-step episode: it ends in the middle of a skill
        ctx.task.config = dataclasses.replace(ctx.task.config, max_steps=40)

    result = run_episode(EpisodeSpec(tree="greedy", split="seen", scene="seen_01", num_objects=3, episode=0), tree=tree, on_context=short)
    assert not result.success and result.steps == 40
    assert sum(stats["steps"] for stats in result.skills.values()) == 40
    assert_every_step_is_in_a_call(tree.runtime.statistics.decisions, 40)
    last = tree.runtime.statistics.decisions[-1].outcome
    assert not last.succeeded and last.reason == FailureReason.TIMEOUT and last.message == CUT_BY_STEP_LIMIT


def test_guarded_example_falls_back_after_its_step_budget() -> None:
    """A greedy budget of 5 steps times out, and the rest of the tree carries the episode on."""
    tree = load_tree(TREES_DIR / "examples" / "guarded.yaml", {"root.selector.children.0.timeout.steps": 5})
    spec = EpisodeSpec(tree="guarded", split="seen", scene=SHORT_SCENE, num_objects=1, episode=SHORT_EPISODE)
    worlds = WorldCache()
    try:
        result = run_episode(spec, tree=tree, worlds=worlds)
    finally:
        worlds.close()
    assert result.steps > 5
    decisions = tree.runtime.statistics.decisions
    nodes = {d.node for d in decisions}
    assert "greedy_phase" in nodes and nodes & {"far_frontier", "sgolam_phase"}
    greedy = [d for d in decisions if d.node == "greedy_phase"]
    assert sum(d.outcome.duration for d in greedy) == 5  # its budget, the interrupted call included
    assert greedy[-1].outcome.reason == FailureReason.TIMEOUT and greedy[-1].outcome.message == CUT_BY_TIMEOUT.format(steps=5)
    assert_every_step_is_in_a_call(decisions, result.steps)


class _PicksAnInvalidActionFirst(Greedy):
    """Greedy, but its first ``invalid`` decisions take an empty instance slot, never valid."""

    def __init__(self, invalid: int, allowed: bool, **config: object) -> None:
        super().__init__(**config)
        self.invalid, self.allowed = invalid, allowed

    @property
    def chooses_invalid(self) -> bool:
        return self.allowed

    def select(self, ctx: SkillContext, actions: ActionSet, mask: np.ndarray) -> int:
        if self.invalid > 0:
            self.invalid -= 1
            return NUM_ACTIONS - 1  # the last instance slot: empty at the start of an episode
        return super().select(ctx, actions, mask)


def _greedy_tree_with(backend: Greedy) -> SkillTree:
    tree = load_tree(TREES_DIR / "greedy.yaml")
    tree.root.backend = backend
    return tree


def test_an_invalid_choice_costs_one_idle_step_where_the_backend_may_make_one() -> None:
    """The "without masking" ablation in a tree: as in training, an invalid choice runs nothing,
    costs one step and -2.5, and the selector decides again."""
    tree = _greedy_tree_with(_PicksAnInvalidActionFirst(invalid=2, allowed=True))
    spec = EpisodeSpec(tree="greedy", split="seen", scene=SHORT_SCENE, num_objects=1, episode=SHORT_EPISODE)
    result = run_episode(spec, tree=tree)
    first = tree.runtime.statistics.decisions[:3]
    assert [d.outcome.skill for d in first[:2]] == [INVALID_CHOICE, INVALID_CHOICE] and first[2].outcome.skill != INVALID_CHOICE
    assert [d.step for d in first] == [0, 1, 2] and all(d.outcome.duration == 1 and d.outcome.reward == -2.5 for d in first[:2])
    assert result.skills[INVALID_CHOICE]["calls"] == 2 and result.skills[INVALID_CHOICE]["steps"] == 2
    assert_every_step_is_in_a_call(tree.runtime.statistics.decisions, result.steps)
    baseline = run_episode(EpisodeSpec(tree=str(TREES_DIR / "greedy.yaml"), split="seen", scene=SHORT_SCENE, num_objects=1, episode=SHORT_EPISODE))
    assert result.steps == baseline.steps + 2 and result.success == baseline.success  # the rest of the episode as without them


def test_an_invalid_choice_is_a_bug_for_a_backend_that_may_not_make_one() -> None:
    tree = _greedy_tree_with(_PicksAnInvalidActionFirst(invalid=1, allowed=False))
    spec = EpisodeSpec(tree="greedy", split="seen", scene=SHORT_SCENE, num_objects=1, episode=SHORT_EPISODE)
    with pytest.raises(HimosError, match="which is not valid now"):
        run_episode(spec, tree=tree)


def test_the_trees_map_settings_reach_its_episodes(tmp_path) -> None:
    """himos eval and himos run build every episode's context with the tree's ``map:`` key;
    without one, the authors' seen rule (more than 20 cells)."""

    class Started(Exception):
        """Raised once the context exists: the episode itself is not needed."""

    def capture(into: list) -> object:
        def hook(ctx: SkillContext) -> None:
            into.append(ctx.map_config)
            raise Started

        return hook

    spec = EpisodeSpec(tree="greedy", split="seen", scene=SHORT_SCENE, num_objects=1, episode=SHORT_EPISODE)
    shipped, previous = [], []
    with pytest.raises(Started):
        run_episode(spec, tree=load_tree(TREES_DIR / "greedy.yaml"), on_context=capture(shipped))
    path = tmp_path / "previous_seen_rule.yaml"
    path.write_text((TREES_DIR / "greedy.yaml").read_text() + "map: {target_seen_min_cells: 4}\n")
    with pytest.raises(Started):
        run_episode(spec, tree=load_tree(path), on_context=capture(previous))
    assert shipped[0].target_seen_min_cells == 21 and previous[0].target_seen_min_cells == 4
