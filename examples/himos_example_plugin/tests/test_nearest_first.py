"""The plug-in selector only picks valid actions and prefers the nearest target."""

import numpy as np

from himos_skills.selectors.actions import ActionSet
from himos_skills.skills.builtin import FrontierExploration, LocalExploration, NavigateToInstance, OpenInstance
from himos_skills.skills.check import default_context_factory
from himos_skills.tree.behaviours import SelectorNode, TreeRuntime
from himos_skills.tree.registry import selector_class
from himos_skills.tree.skill_tree import SkillTree

from himos_example_plugin.nearest_first import NearestFirst


def test_runs_an_episode_with_valid_choices_only() -> None:
    make = default_context_factory(scene="seen_01", num_objects=1)
    runtime = TreeRuntime("plugin")
    actions = ActionSet(LocalExploration(), FrontierExploration(), NavigateToInstance(), OpenInstance())
    tree = SkillTree("plugin", SelectorNode("decide", NearestFirst(), actions, runtime), runtime)
    ctx = make(2)
    tree.run_episode(ctx)  # a backend choosing an invalid action raises: reaching here means none did
    assert runtime.statistics.decisions
    assert ctx.task.success or ctx.steps_left == 0 or runtime.stalled


def test_prefers_a_mapped_target() -> None:
    make = default_context_factory(scene="seen_01", num_objects=3)
    actions = ActionSet(LocalExploration(), FrontierExploration(), NavigateToInstance(), OpenInstance())
    for seed in range(6):
        ctx = make(seed)
        selector = NearestFirst()
        selector.reset(ctx, actions, np.random.default_rng(0))
        mask = actions.mask(ctx)
        choice = selector.select(ctx, actions, mask)
        assert mask[choice]
        targets = [m for m in ctx.registry.mapped() if m.kind_name == "target" and mask[2 + m.slot]]
        if targets:
            assert ctx.instance(choice - 2).kind_name == "target"


def test_resolvable_by_module_path() -> None:
    assert selector_class("himos_example_plugin.nearest_first:NearestFirst") is NearestFirst


def test_the_plugin_tree_loads_and_runs_an_episode() -> None:
    from pathlib import Path

    from himos_skills.evaluation.episode import EpisodeSpec, run_episode

    tree_file = Path(__file__).parents[1] / "trees" / "plugin.yaml"
    result = run_episode(EpisodeSpec(tree=str(tree_file), split="seen", scene="seen_01", num_objects=1, episode=0))
    assert result.steps > 0 and result.skills


def test_an_instance_with_no_path_is_passed_over_until_a_door_changes() -> None:
    """reset, observe and considered: the outcome the node reports after a skill ends is remembered."""
    from himos_skills.skills.outcome import FailureReason, SkillOutcome, Status

    make = default_context_factory(scene="seen_01", num_objects=1)
    actions = ActionSet(LocalExploration(), FrontierExploration(), NavigateToInstance(), OpenInstance())
    ctx = make(4)  # a container is mapped at the start
    selector = NearestFirst()
    selector.reset(ctx, actions, np.random.default_rng(0))
    mask = actions.mask(ctx)
    assert np.array_equal(selector.considered(ctx, mask), mask)  # nothing remembered yet
    choice = selector.select(ctx, actions, mask)
    assert choice >= 2  # the container
    # what the node passes to observe() when the chosen skill found no plan (no step taken)
    selector.observe(choice, SkillOutcome("open_instance", {"slot": choice - 2}, Status.FAILURE, FailureReason.PLANNING, "no path"))
    considered = selector.considered(ctx, mask)
    assert mask[choice] and not considered[choice]
    assert selector.select(ctx, actions, mask) != choice
    ctx.world.set_open(ctx.world.doors[0])  # the open-door count changes: new ways
    assert selector.select(ctx, actions, mask) == choice
    assert np.array_equal(selector.considered(ctx, mask), mask)
    selector.reset(ctx, actions, np.random.default_rng(0))  # a new episode forgets, too
    selector.observe(choice, SkillOutcome("open_instance", {"slot": choice - 2}, Status.FAILURE, FailureReason.EXECUTION, "the door is locked"))
    assert np.array_equal(selector.considered(ctx, mask), mask)  # only a missing path is remembered
    make.world.close()
