"""Speed-ups that do not change the algorithm do not change what a seeded run does.

Issue #20 asks that results stay bit-identical wherever a speed-up leaves the algorithm as it
was. These fingerprints were recorded before the frontier's and the observation's speed-ups
(`python tests/test_seeded_fingerprints.py` rewrites them; do that only for a change meant to
alter behaviour, and say so in its commit): a Greedy evaluation episode (its steps, path,
found steps and every frontier point the skills were offered) and a stretch of training-mode
``himos/HighLevel-v0`` decisions with random valid actions (actions, durations, rewards, and
a digest of each coarse map the policy saw).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from himos_skills.envs.high_level import HighLevelEnv
from himos_skills.evaluation.episode import EpisodeSpec, resolve_scene, run_episode
from himos_skills.paths import TREES_DIR
from himos_skills.skills.context import SkillContext

FINGERPRINTS = Path(__file__).parent / "data" / "seeded_fingerprints.json"
DECISIONS = 40


def _rounded(value: float) -> float:
    return round(float(value), 6)


def greedy_episode() -> dict[str, Any]:
    frontiers: list[list[float] | None] = []
    original = SkillContext.update_frontier

    def recording(ctx: SkillContext):  # type: ignore[no-untyped-def]
        stamp = ctx._frontier_stamp
        frontier = original(ctx)
        if ctx._frontier_stamp != stamp:  # computed now, not cached
            frontiers.append(None if frontier is None else [_rounded(v) for v in frontier.point])
        return frontier

    SkillContext.update_frontier = recording  # type: ignore[method-assign]
    try:
        spec = EpisodeSpec.of(str(TREES_DIR / "greedy.yaml"), resolve_scene("unseen_01"), 3, 0, 0)
        result = run_episode(spec)
    finally:
        SkillContext.update_frontier = original  # type: ignore[method-assign]
    return {"steps": result.steps, "success": result.success, "path_length": _rounded(result.path_length), "found": result.found, "frontiers": frontiers}


def training_decisions() -> list[list[Any]]:
    env = HighLevelEnv(scenes=["seen_03"], mode="train")
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    rows = []
    try:
        for _ in range(DECISIONS):
            action = int(rng.choice(np.flatnonzero(env.action_masks())))
            obs, reward, terminated, truncated, info = env.step(action)
            digest = hashlib.sha256(obs["coarse_map"].tobytes()).hexdigest()[:16]
            rows.append([action, int(info["duration"]), _rounded(reward), digest])
            if terminated or truncated:
                obs, _ = env.reset()
    finally:
        env.close()
    return rows


def test_a_seeded_greedy_episode_is_unchanged() -> None:
    assert greedy_episode() == json.loads(FINGERPRINTS.read_text())["greedy_episode"]


def test_seeded_training_decisions_are_unchanged() -> None:
    assert training_decisions() == json.loads(FINGERPRINTS.read_text())["training_decisions"]


if __name__ == "__main__":
    FINGERPRINTS.write_text(json.dumps({"greedy_episode": greedy_episode(), "training_decisions": training_decisions()}, indent=1) + "\n")
    print(f"wrote {FINGERPRINTS}")
