"""benchmarks/found_by_skill.py: targets found during local exploration, from the per-skill rewards."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "found_by_skill.py"
spec = importlib.util.spec_from_file_location("found_by_skill", SCRIPT)
assert spec is not None and spec.loader is not None
found_by_skill = importlib.util.module_from_spec(spec)
sys.modules[spec.name] = found_by_skill
spec.loader.exec_module(found_by_skill)


def _record(reward: float, calls: int, collisions: int, found: int = 6) -> dict:
    return {"key": "k", "collisions": collisions, "found": found, "skills": {"local_exploration": {"reward": reward, "calls": calls, "steps": 20 * calls}}}


@pytest.mark.parametrize(
    ("found", "calls", "collisions_in_local", "collisions"),
    [(0, 5, 1, 1), (0, 48, 2, 2), (2, 7, 0, 3), (1, 3, 4, 9), (3, 30, 30, 40), (1, 12, 83, 83)],
)
def test_the_count_is_exact_for_any_split_of_the_collisions(found: int, calls: int, collisions_in_local: int, collisions: int) -> None:
    reward = 10.0 * found - 0.05 * calls - 0.1 * collisions_in_local  # the skill's reward terms
    assert found_by_skill.found_by_local(_record(reward, calls, collisions)) == found


def test_without_local_exploration_nothing_and_an_ambiguous_count_is_refused() -> None:
    assert found_by_skill.found_by_local({"key": "k", "collisions": 0, "found": 1, "skills": {}}) == 0
    assert found_by_skill.found_by_local(_record(-66.0, 12, 660, found=0)) == 0  # nothing found at all
    with pytest.raises(ValueError, match="0..1 targets possible"):
        found_by_skill.found_by_local(_record(-0.05, 1, 100, found=2))
