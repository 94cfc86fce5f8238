"""benchmarks/replay_in_order.py: the episodes a replay must run first are the run's own, in its order."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "replay_in_order.py"
spec = importlib.util.spec_from_file_location("replay_in_order", SCRIPT)
assert spec is not None and spec.loader is not None
replay_in_order = importlib.util.module_from_spec(spec)
spec.loader.exec_module(replay_in_order)

KEYS = ["unseen/unseen_02/k1/e0/s0", "unseen/unseen_01/k2/e0/s0", "unseen/unseen_01/k1/e0/s0"]  # as one worker wrote them


def _folder(tmp_path: Path) -> Path:
    lines = []
    for key in KEYS:
        split, scene, k, episode, seed = key.split("/")
        where = {"key": key, "split": split, "scene": scene, "num_objects": int(k[1:]), "episode": int(episode[1:]), "seed": int(seed[1:]), "robot": "tiago"}
        outcome = {"success": True, "spl": 0.5, "steps": 300, "path_length": 10.0, "shortest_path": 5.0, "collisions": 0, "found": 1, "stalled": False}
        lines.append(json.dumps({**where, **outcome, "wall_time": 3.0, "skills": {}}))
    (tmp_path / "episodes.jsonl").write_text("\n".join(lines) + "\n")
    return tmp_path


def test_the_episodes_before_a_key_run_first_in_the_order_they_were_written(tmp_path: Path) -> None:
    folder = _folder(tmp_path)
    assert [r["key"] for r in replay_in_order.episodes_up_to(folder, KEYS[1])] == KEYS[:2]
    assert [r["key"] for r in replay_in_order.episodes_up_to(folder, KEYS[2])] == KEYS


def test_a_key_not_in_the_run_is_named_with_the_file(tmp_path: Path) -> None:
    folder = _folder(tmp_path)
    with pytest.raises(SystemExit, match=r"episodes.jsonl: no episode with key 'unseen/unseen_09/k1/e0/s0'"):
        replay_in_order.episodes_up_to(folder, "unseen/unseen_09/k1/e0/s0")
