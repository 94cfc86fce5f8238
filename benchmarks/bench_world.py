"""World benchmark (issue: the interactive search world).

Measures, side by side in one run and one process:
- a bare 128x128 TinyRenderer image of the scene (``getCameraImage`` from the robot's camera
  pose, nothing else),
- one ``himos/InteractiveSearch-v0`` step (base motion and collision query, physics,
  render with depth linearisation and semantic labels, task bookkeeping),
- ``reset`` of a new episode (new containers and targets) in an already loaded apartment.

Target: step <= 1.5x the bare render; reset < 0.5 s. Run: ``make bench`` or
``python benchmarks/bench_world.py [--scenes ...]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import pybullet as p

from himos_skills.envs.interactive_search import InteractiveSearchEnv
from himos_skills.sim.apartment import list_apartments


def bare_render_ms(env: InteractiveSearchEnv, repeats: int) -> float:
    world = env.world
    assert world is not None
    position, rotation = world.robot.camera_pose()
    view = world.camera.view_matrix(position, rotation)
    projection = world.camera._projection
    cfg = world.camera.config
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        world.client.getCameraImage(cfg.width, cfg.height, viewMatrix=view, projectionMatrix=projection, renderer=p.ER_TINY_RENDERER)
        times.append(time.perf_counter() - t)
    return 1000 * statistics.median(times)


def step_ms(env: InteractiveSearchEnv, repeats: int, rng: np.random.Generator) -> float:
    times = []
    for _ in range(repeats):
        action = np.array([1.0, rng.uniform(-0.5, 0.5)], dtype=np.float32)
        t = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        times.append(time.perf_counter() - t)
        if terminated or truncated:
            env.reset()
    return 1000 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenes", nargs="*", default=None, help="apartments (default: all shipped)")
    parser.add_argument("--steps", type=int, default=150)
    parser.add_argument("--resets", type=int, default=10)
    args = parser.parse_args()
    scenes = args.scenes or list_apartments()
    rng = np.random.default_rng(0)
    print("| apartment | bare render ms | env step ms | ratio | reset ms (max) |")
    print("|---|---:|---:|---:|---:|")
    ratios, resets = [], []
    for scene in scenes:
        env = InteractiveSearchEnv(scenes=scene, mode="eval", num_objects=6)
        env.reset(seed=0)
        # interleave so both see the same machine load, then take medians
        bare, step = [], []
        for _ in range(5):
            bare.append(bare_render_ms(env, args.steps // 5))
            step.append(step_ms(env, args.steps // 5, rng))
        bare_ms, env_ms = statistics.median(bare), statistics.median(step)
        reset_times = []
        for seed in range(1, args.resets + 1):
            t = time.perf_counter()
            env.reset(seed=seed)
            reset_times.append(time.perf_counter() - t)
        ratios.append(env_ms / bare_ms)
        resets.append(max(reset_times))
        print(f"| {scene} | {bare_ms:.2f} | {env_ms:.2f} | {env_ms / bare_ms:.2f} | {1000 * statistics.median(reset_times):.0f} ({1000 * max(reset_times):.0f}) |")
        env.close()
    print(f"\nstep/bare ratio: median {statistics.median(ratios):.2f}, worst {max(ratios):.2f} (target <= 1.5)")
    print(f"reset: worst {1000 * max(resets):.0f} ms (target < 500 ms)")


if __name__ == "__main__":
    main()
