"""A training-mode high-level decision, in bare camera frames of the same scene (issue #20).

Issue #20's first target: one decision of ``himos/HighLevel-v0`` in training mode (random
valid actions, the paper's 224x224 coarse map) costs at most 5 bare 128x128 TinyRenderer
frames of the same scene, on v1 and v2 homes. A *bare frame* is one ``getCameraImage`` from
the robot's head camera where it stands, nothing else (as in ``bench_world.py``). Both are
measured in one process, in interleaved blocks (a block of bare frames, then a block of
decisions, again), so the machine's load falls on both alike; the ratio is what to read.

Per home it also reports frames rendered per decision, low-level steps per decision, and,
with ``--parts``, where a decision's time goes (the parts of ``episode_costs.py``: render,
map, frontier, planning, mask and selector, physics, rest; the rest holds the observation's
encoding, the local explorer's forward pass and the skills' own logic).

    python benchmarks/bench_decision.py                    # v2 and v1 seen_01, seen_03, seen_05
    python benchmarks/bench_decision.py --scenes seen_02 --decisions 300 --parts
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
import pybullet as p

from episode_costs import PARTS, Attribution
from himos_skills.envs.high_level import HighLevelEnv
from himos_skills.mapping.config import FRAMES
from himos_skills.sim.world import World

V1 = Path(__file__).resolve().parents[1] / "sim" / "apartments" / "v1"
DEFAULT_SCENES = ["seen_01", "seen_03", "seen_05", str(V1 / "seen_01.yaml"), str(V1 / "seen_03.yaml"), str(V1 / "seen_05.yaml")]


def bare_frame_seconds(world: World, repeats: int) -> list[float]:
    """``repeats`` bare frames from where the robot's camera is now."""
    position, rotation = world.robot.camera_pose()
    view = world.camera.view_matrix(position, rotation)
    cfg = world.camera.config
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        world.client.getCameraImage(cfg.width, cfg.height, viewMatrix=view, projectionMatrix=world.camera._projection, renderer=p.ER_TINY_RENDERER)
        times.append(time.perf_counter() - started)
    return times


class RenderCounter:
    """Counts ``World.render`` calls (frames the skills render and integrate)."""

    def __init__(self) -> None:
        self.frames = 0
        original = World.render

        def counted(world: World, *args, **kwargs):  # type: ignore[no-untyped-def]
            self.frames += 1
            return original(world, *args, **kwargs)

        World.render = counted  # type: ignore[method-assign]


def measure(scene: str, decisions: int, blocks: int, bare_frames: int, counter: RenderCounter, frames: str) -> dict[str, float]:
    env = HighLevelEnv(scenes=[scene], mode="train", frames=frames)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(10):  # warm: the world's caches, the first grids
        _step(env, rng)
    bare: list[float] = []
    decision_seconds = 0.0
    steps = 0
    rendered = 0
    per_block = max(1, decisions // blocks)
    for _ in range(blocks):
        assert env.ctx is not None
        bare += bare_frame_seconds(env.ctx.world, bare_frames)
        before = counter.frames
        started = time.perf_counter()
        for _ in range(per_block):
            steps += _step(env, rng)
        decision_seconds += time.perf_counter() - started
        rendered += counter.frames - before
    env.close()
    n = per_block * blocks
    bare_ms = 1000 * statistics.median(bare)
    decision_ms = 1000 * decision_seconds / n
    return {"bare_ms": bare_ms, "decision_ms": decision_ms, "ratio": decision_ms / bare_ms, "frames": rendered / n, "steps": steps / n, "decisions": n}


def _step(env: HighLevelEnv, rng: np.random.Generator) -> int:
    action = int(rng.choice(np.flatnonzero(env.action_masks())))
    _, _, terminated, truncated, info = env.step(action)
    if terminated or truncated:
        env.reset()
    return int(info["duration"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenes", nargs="*", default=DEFAULT_SCENES, help="apartment names or files (default: v2 and v1 seen_01, 03, 05)")
    parser.add_argument("--decisions", type=int, default=200, help="decisions timed per home")
    parser.add_argument("--blocks", type=int, default=5, help="interleaved blocks of bare frames and decisions")
    parser.add_argument("--bare", type=int, default=20, help="bare frames per block")
    parser.add_argument("--parts", action="store_true", help="also break the decisions' time down by part")
    parser.add_argument(
        "--map-frames", choices=(*FRAMES, "all"), default="all", help="the map frames: every_step, sparse, per_action (docs/mapping.md), or each in turn"
    )
    args = parser.parse_args()
    counter = RenderCounter()
    attribution = Attribution()
    if args.parts:
        attribution.install()
    settings = list(FRAMES) if args.map_frames == "all" else [args.map_frames]
    print("| home | map frames | bare frame ms | decision ms | decision / bare frame | frames rendered per decision | steps per decision |")
    print("|---|---|---:|---:|---:|---:|---:|")
    ratios: dict[str, list[float]] = {setting: [] for setting in settings}
    seconds = dict.fromkeys(settings, 0.0)
    decisions = dict.fromkeys(settings, 0)
    for scene in args.scenes:
        for setting in settings:
            attribution.seconds.clear()
            row = measure(scene, args.decisions, args.blocks, args.bare, counter, setting)
            ratios[setting].append(row["ratio"])
            seconds[setting] += row["decision_ms"] * row["decisions"] / 1000
            decisions[setting] += int(row["decisions"])
            name = scene if not scene.endswith(".yaml") else f"v1/{Path(scene).stem}"
            print(f"| {name} | {setting} | {row['bare_ms']:.2f} | {row['decision_ms']:.1f} | {row['ratio']:.1f} | {row['frames']:.2f} | {row['steps']:.2f} |", flush=True)
            if args.parts:
                timed = sum(attribution.seconds.values())
                print("    " + ", ".join(f"{part} {1000 * attribution.seconds[part] / row['decisions']:.1f}" for part in PARTS if part != "rest") + f" ms per decision (timed {1000 * timed / row['decisions']:.1f})")
    print()
    for setting in settings:
        print(
            f"frames {setting}: decision / bare frame median {statistics.median(ratios[setting]):.1f}, worst {max(ratios[setting]):.1f} (target: at most 5); "
            f"{decisions[setting] / seconds[setting]:.1f} decisions per second"
        )


if __name__ == "__main__":
    main()
