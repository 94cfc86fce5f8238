"""Selector-level speed (issue: trees and evaluation).

- training-mode high-level decisions per second: ``himos/HighLevel-v0`` (train mode, the
  paper's 224x224 coarse map) stepped with random valid actions;
- evaluation episodes per minute of ``trees/greedy.yaml``, serial and with 2 worker
  processes, on the same small plan (unseen apartments, k = 1..3, one episode each).

Run: ``python benchmarks/bench_selector.py`` (a few minutes; nothing else should run).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from himos_skills.envs.high_level import HighLevelEnv
from himos_skills.evaluation.protocol import EvaluationPlan, evaluate

TREE = Path(__file__).resolve().parents[1] / "trees" / "greedy.yaml"


def decisions_per_second(decisions: int, scenes: list[str]) -> tuple[float, float]:
    env = HighLevelEnv(scenes=scenes, mode="train")
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    steps = 0
    started = time.perf_counter()
    for _ in range(decisions):
        action = int(rng.choice(np.flatnonzero(env.action_masks())))
        _, _, terminated, truncated, info = env.step(action)
        steps += info["duration"]
        if terminated or truncated:
            env.reset()
    elapsed = time.perf_counter() - started
    env.close()
    return decisions / elapsed, steps / elapsed


def episodes_per_minute(workers: int, ks: tuple[int, ...]) -> float:
    plan = EvaluationPlan(tree=str(TREE), splits=("unseen",), ks=ks, episodes=1, seeds=(0,))
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        evaluate(plan, Path(out), workers=workers, progress=False)
        elapsed = time.perf_counter() - started
    return len(plan.specs()) / elapsed * 60


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--decisions", type=int, default=300)
    parser.add_argument("--objects", default="1,2,3")
    args = parser.parse_args()
    ks = tuple(int(k) for k in args.objects.split(","))
    per_second, low_level = decisions_per_second(args.decisions, ["seen_01", "seen_03", "seen_05"])
    serial = episodes_per_minute(1, ks)
    parallel = episodes_per_minute(2, ks)
    print("| measure | value |")
    print("|---|---:|")
    print(f"| training-mode high-level decisions per second | {per_second:.1f} |")
    print(f"| low-level steps per second behind them | {low_level:.0f} |")
    print(f"| evaluation episodes per minute, serial | {serial:.1f} |")
    print(f"| evaluation episodes per minute, 2 workers | {parallel:.1f} |")
    print(f"| speed-up with 2 workers | {parallel / serial:.2f}x |")


if __name__ == "__main__":
    main()
