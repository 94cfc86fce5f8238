"""The plug-in skill passes check_skill and maps all around the robot."""

from himos_skills.skills.check import check_skill
from himos_skills.skills.check import default_context_factory
from himos_skills.tree.registry import skill_class

from himos_example_plugin.look_around import LookAround


def test_passes_check_skill() -> None:
    report = check_skill(LookAround(), seeds=(0, 1))
    assert report.ok and all(o.succeeded for o in report.outcomes)


def test_one_turn_maps_more_than_standing_still() -> None:
    make = default_context_factory(scene="seen_01")
    ctx = make(0)
    before = ctx.semantic_map.explored.sum()
    outcome = LookAround().run(ctx)
    assert outcome.succeeded and outcome.path_length == 0.0
    assert ctx.semantic_map.explored.sum() > 1.5 * before


def test_registered_by_entry_point_or_module_path() -> None:
    assert skill_class("himos_example_plugin.look_around:LookAround") is LookAround
    try:
        assert skill_class("look_around") is LookAround
    except KeyError:  # the package is importable but not pip-installed: no entry point
        pass
