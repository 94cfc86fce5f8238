"""The plug-in condition: registered by entry point, evaluated on the robot's map, usable in a tree's condition node."""

import math
from pathlib import Path

import pytest

from himos_skills.paths import APARTMENTS_DIR
from himos_skills.errors import InputFileError
from himos_skills.evaluation.episode import EpisodeSpec, run_episode
from himos_skills.skills.check import default_context_factory
from himos_skills.skills.contract import Contract
from himos_skills.tree.behaviours import ConditionLeaf
from himos_skills.tree.loader import known_conditions, load_tree

from himos_example_plugin.look_around import LookAround
from himos_example_plugin.near_instance import INSTANCE_NEAR, NEAR_DISTANCE

TREE = Path(__file__).parents[1] / "trees" / "plugin_condition.yaml"


@pytest.fixture(scope="module")
def make():
    factory = default_context_factory(scene=str(APARTMENTS_DIR / "v1" / "seen_01.yaml"), num_objects=1)  # the v1 home these cases were written in
    yield factory
    factory.world.close()


def test_the_loader_knows_it_by_its_entry_point_name() -> None:
    assert known_conditions()["instance_near"] is INSTANCE_NEAR


def test_it_holds_for_a_mapped_instance_within_reach_only(make) -> None:
    ctx = make(4)  # a container is mapped 1.06 m away at the start (slot 7)
    near = [m for m in ctx.registry.mapped() if math.dist(ctx.registry.position(m), (ctx.pose.x, ctx.pose.y)) <= NEAR_DISTANCE]
    assert near and all(INSTANCE_NEAR.holds(ctx, {"slot": m.slot}) for m in near)
    empty = next(slot for slot in range(10) if ctx.instance(slot) is None)
    assert not INSTANCE_NEAR.holds(ctx, {"slot": empty})

    ctx = make(0)
    LookAround().run(ctx)  # maps all around: some instances farther than reach
    far = [m for m in ctx.registry.mapped() if math.dist(ctx.registry.position(m), (ctx.pose.x, ctx.pose.y)) > NEAR_DISTANCE]
    assert far and not any(INSTANCE_NEAR.holds(ctx, {"slot": m.slot}) for m in far)


def test_its_fact_takes_part_in_what_if_reasoning() -> None:
    contract = Contract(preconditions=(INSTANCE_NEAR,))
    assert contract.simulate({("near_robot", "3")}, {"slot": 3}) == {("near_robot", "3")}
    assert contract.simulate(set(), {"slot": 3}) is None  # not near: the precondition fails symbolically


def test_the_tree_binds_it_in_a_condition_node_and_checks_its_argument() -> None:
    tree = load_tree(TREE)
    leaves = [n for n in tree.root.iterate() if isinstance(n, ConditionLeaf)]
    assert [(leaf.name, leaf.condition, leaf.arguments) for leaf in leaves] == [("slot_0_near", INSTANCE_NEAR, {"slot": 0})]
    with pytest.raises(InputFileError) as err:
        load_tree(TREE, {"root.sequence.children.0.selector.children.0.condition.args.slot": 12})
    assert "args.slot" in str(err.value)


def test_an_episode_of_the_tree_ticks_it_in_a_real_context() -> None:
    tree = load_tree(TREE)
    calls: list[str] = []
    tree.runtime.listeners.append(lambda node, invocation, outcome: calls.append(node))
    at_start: list[bool] = []
    spec = EpisodeSpec(tree=str(TREE), split="seen", scene="seen_01", num_objects=1, episode=0)
    result = run_episode(spec, tree=tree, on_context=lambda ctx: at_start.append(INSTANCE_NEAR.holds(ctx, {"slot": 0})))
    assert at_start == [False]  # slot 0 is empty at this episode's start: the fallback turns first
    assert calls[0] == "look_first" and calls[1:] and all(c == "decide" for c in calls[1:])
    assert result.steps > 0
