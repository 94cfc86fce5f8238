"""Selector-level speed (issue #20): training decisions per second, evaluation episodes per minute.

- training-mode high-level decisions per second: ``himos/HighLevel-v0`` (train mode, the
  paper's 224x224 coarse map) stepped with random valid actions (``bench_decision.py`` puts
  the same decisions in bare camera frames);
- evaluation episodes per minute of a tree (default ``trees/greedy_sparse.yaml``: magic
  opening, teleported navigation, sparse frames) on a plan of the protocol's mix
  (unseen apartments, k = 1..6, one episode each, one seed): serially in this process, then
  with 2 worker processes, and with ``--ray 1,2,4`` on Ray with that many workers.

The protocol's rate is what the issue's two-hour target is about: 6750 episodes (both splits,
25 episodes per home and k, 3 seeds) in 120 minutes is 56 episodes per minute.

    python benchmarks/bench_selector.py                      # a few minutes; nothing else should run
    python benchmarks/bench_selector.py --tree trees/greedy.yaml --seed 42 --ray 1,2,4
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from himos_skills.envs.high_level import HighLevelEnv
from himos_skills.evaluation.protocol import EvaluationPlan, evaluate
from himos_skills.mapping.config import FRAMES

TREES = Path(__file__).resolve().parents[1] / "trees"
PROTOCOL_EPISODES = 6750  # the paper's protocol for one tree: (7 unseen + 8 seen homes) x 6 k x 25 episodes x 3 seeds
PROTOCOL_MINUTES = 120


def decisions_per_second(decisions: int, scenes: list[str], frames: str) -> tuple[float, float]:
    env = HighLevelEnv(scenes=scenes, mode="train", frames=frames)  # type: ignore[arg-type]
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


def episodes_per_minute(tree: Path, workers: int, ks: tuple[int, ...], seed: int, backend: str = "processes") -> float:
    """Episodes per minute of a whole ``himos eval`` run (worker start-up and world builds included)."""
    plan = EvaluationPlan(tree=str(tree), splits=("unseen",), ks=ks, episodes=1, seeds=(seed,))
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        evaluate(plan, Path(out), workers=workers, progress=False, backend=backend)  # type: ignore[arg-type]
        elapsed = time.perf_counter() - started
    if backend == "ray":
        import ray

        ray.shutdown()  # the next run starts its own cluster with its own worker count
    return len(plan.specs()) / elapsed * 60


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--decisions", type=int, default=300)
    parser.add_argument("--tree", type=Path, default=TREES / "greedy_sparse.yaml")
    parser.add_argument("--objects", default="1,2,3,4,5,6")
    parser.add_argument("--seed", type=int, default=22, help="the plan's one seed (the authors' first)")
    parser.add_argument("--ray", default="", help="comma-separated Ray worker counts to measure too (e.g. 1,2,4)")
    args = parser.parse_args()
    ks = tuple(int(k) for k in args.objects.split(","))
    print("| measure | value |")
    print("|---|---:|")
    for frames in FRAMES:
        per_second, low_level = decisions_per_second(args.decisions, ["seen_01", "seen_03", "seen_05"], frames)
        print(f"| training-mode decisions per second, frames {frames} | {per_second:.1f} |")
        print(f"| low-level steps per second behind them, frames {frames} | {low_level:.0f} |", flush=True)
    serial = episodes_per_minute(args.tree, 1, ks, args.seed)
    print(f"| {args.tree.stem}: episodes per minute, serial | {serial:.1f} |", flush=True)
    parallel = episodes_per_minute(args.tree, 2, ks, args.seed)
    print(f"| {args.tree.stem}: episodes per minute, 2 worker processes | {parallel:.1f} |")
    print(f"| speed-up with 2 worker processes | {parallel / serial:.2f}x |")
    print(f"| the paper's protocol ({PROTOCOL_EPISODES} episodes) at that rate | {PROTOCOL_EPISODES / parallel:.0f} min (target {PROTOCOL_MINUTES}) |", flush=True)
    for workers in [int(w) for w in args.ray.split(",") if w]:
        rate = episodes_per_minute(args.tree, workers, ks, args.seed, backend="ray")
        print(f"| {args.tree.stem}: episodes per minute, Ray, {workers} workers | {rate:.1f} ({rate / serial:.2f}x serial) |", flush=True)


if __name__ == "__main__":
    main()
