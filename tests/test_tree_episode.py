"""End to end: a shipped tree file runs a short evaluation episode in PyBullet."""

from __future__ import annotations

from himos_skills.evaluation.episode import EpisodeSpec, WorldCache, run_episode
from himos_skills.paths import TREES_DIR
from himos_skills.tree.loader import load_tree


def test_greedy_tree_runs_an_episode() -> None:
    spec = EpisodeSpec(tree=str(TREES_DIR / "greedy.yaml"), split="seen", scene="seen_01", num_objects=1, episode=0)
    result = run_episode(spec)
    assert result.key == "seen/seen_01/k1/e0/s0" and result.num_objects == 1
    assert 0 < result.steps <= 1000 and 0.0 <= result.spl <= 1.0 and result.found <= 1
    assert result.success == (result.found == 1)
    assert result.skills, "per-skill statistics are empty"
    for stats in result.skills.values():
        assert stats["calls"] >= 1 and 0 <= stats["successes"] <= stats["calls"]


def test_guarded_example_falls_back_after_its_step_budget() -> None:
    """A greedy budget of 5 steps times out, and the rest of the tree carries the episode on."""
    tree = load_tree(TREES_DIR / "examples" / "guarded.yaml", {"root.selector.children.0.timeout.steps": 5})
    spec = EpisodeSpec(tree="guarded", split="seen", scene="seen_01", num_objects=1, episode=0)
    worlds = WorldCache()
    try:
        result = run_episode(spec, tree=tree, worlds=worlds)
    finally:
        worlds.close()
    assert result.steps > 5
    nodes = {d.node for d in tree.runtime.statistics.decisions}
    assert "greedy_phase" in nodes and nodes & {"far_frontier", "sgolam_phase"}
