"""Mapping benchmark: the per-frame cost of the semantic map and what is read from it.

Measured in one large shipped apartment, medians over ``--repeats`` repetitions:

- ``integrate`` of one rendered frame, the same frame again and again (the map update alone),
- ``integrate`` of fresh frames rendered from different poses (rendered beforehand, so only
  the map update is timed; the map fills up as it would in an episode),
- ``encode_rgb`` of the whole map, alone and plus the coarse 224x224 crop (what the
  selector reads),
- the fine 84x84 crop of an already encoded map,
- ``SkillContext.update_frontier`` (occupancy, pinhole closing, clustering, reachability),
  forced to recompute each time.

Target: at most 3 ms per frame for the map update. Run:
``python benchmarks/bench_mapping.py [--apartment unseen_03] [--repeats 300]``.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

from himos_skills.mapping.encoding import colour_table, egocentric_crop, encode_rgb, encoded_crop
from himos_skills.sim.apartment import apartment_path, load_apartment
from himos_skills.sim.camera import Frame
from himos_skills.sim.episode import sample_episode
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import World
from himos_skills.skills.builtin import FrontierExploration
from himos_skills.skills.context import SkillContext
from himos_skills.task.config import TaskConfig


def median_ms(fn: Callable[[int], object], repeats: int) -> float:
    """Median wall time of ``fn(i)`` over ``repeats`` calls, in milliseconds (after one warm-up)."""
    fn(0)
    times = []
    for i in range(repeats):
        t = time.perf_counter()
        fn(i)
        times.append(time.perf_counter() - t)
    return 1000 * statistics.median(times)


def fresh_frames(ctx: SkillContext, count: int, rng: np.random.Generator) -> list[tuple[Frame, np.ndarray]]:
    """Frames from random traversable poses of the episode (rendered once, outside the timing)."""
    assert ctx.traversability is not None
    traversable, grid = ctx.traversability.get()
    cells = np.argwhere(traversable)
    world = ctx.world
    before = world.robot.pose
    frames = []
    for r, c in cells[rng.choice(len(cells), size=count)]:
        x, y = grid.cell_to_world(int(r), int(c))
        world.robot.set_pose(BasePose(float(x), float(y), float(rng.uniform(-np.pi, np.pi))))
        frames.append(world.render())
    world.robot.set_pose(before)
    return frames


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--apartment", default="unseen_03")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=300)
    parser.add_argument("--explore-steps", type=int, default=150, help="frontier exploration before timing, so the map is a mid-episode one")
    args = parser.parse_args()

    apartment = load_apartment(apartment_path(args.apartment))
    world = World(apartment, robot="tiago")
    layout = sample_episode(apartment, world.catalog, args.seed, world.robot.spec.base_radius)
    ctx = SkillContext.start(world, layout, "train", args.seed, task_config=TaskConfig(train_max_steps=100_000))
    for door in world.doors:
        world.set_open(door)
    assert ctx.traversability is not None
    ctx.traversability.invalidate()
    skill = FrontierExploration()
    runs = 0
    while ctx.steps < args.explore_steps and runs < 200 and skill.is_valid(ctx):
        skill.run(ctx)
        runs += 1
    smap = ctx.semantic_map
    pose = ctx.pose
    cfg = ctx.map_config
    frame, labels = world.render()
    rng = np.random.default_rng(args.seed)
    frames = fresh_frames(ctx, args.repeats + 1, rng)
    points_per_frame = int(np.median([len(smap.points(f, lab)[1]) for f, lab in frames]))

    saved = (smap.height.copy(), smap.label.copy())
    same = median_ms(lambda i: smap.integrate(frame, labels), args.repeats)
    fresh = median_ms(lambda i: smap.integrate(*frames[i % len(frames)]), args.repeats)
    smap.height[:], smap.label[:] = saved  # back to the explored map (the fresh frames wrote into it)
    points_ms = median_ms(lambda i: smap.points(*frames[i % len(frames)]), args.repeats)

    table = colour_table(ctx.registry, ctx.found_labels())
    coarse = median_ms(
        lambda i: egocentric_crop(encode_rgb(smap, table), smap, (pose.x, pose.y, pose.yaw), cfg.coarse_size, cfg.coarse_resolution),
        args.repeats,
    )
    encode = median_ms(lambda i: encode_rgb(smap, table), args.repeats)
    table_ms = median_ms(lambda i: colour_table(ctx.registry, ctx.found_labels()), args.repeats)
    image = encode_rgb(smap, table)
    fine = median_ms(lambda i: egocentric_crop(image, smap, (pose.x, pose.y, pose.yaw), cfg.fine_size, cfg.fine_resolution), args.repeats)

    coarse_cells = median_ms(lambda i: encoded_crop(smap, table, (pose.x, pose.y, pose.yaw), cfg.coarse_size, cfg.coarse_resolution), args.repeats)
    fine_cells = median_ms(lambda i: encoded_crop(smap, table, (pose.x, pose.y, pose.yaw), cfg.fine_size, cfg.fine_resolution), args.repeats)

    def frontier(i: int) -> None:
        ctx._frontier_stamp = (-1, -1)  # force a recomputation (it is cached per step)
        ctx.traversability._field = None  # and the grid sweep from the robot, kept for the next plan
        ctx.update_frontier()

    frontier_ms = median_ms(frontier, args.repeats)

    print(f"apartment {args.apartment}: map {smap.shape[0]}x{smap.shape[1]} cells at {smap.resolution} m, "
          f"{int(smap.explored.sum())} explored after {ctx.steps} steps; {points_per_frame} points per frame (median); "
          f"medians over {args.repeats} repetitions\n")
    print("| operation | median ms |")
    print("|---|---:|")
    print(f"| `SemanticMap.integrate`, the same frame | {same:.2f} |")
    print(f"| `SemanticMap.integrate`, fresh frames from other poses | {fresh:.2f} |")
    print(f"| of which `SemanticMap.points` (unprojection) | {points_ms:.2f} |")
    print(f"| `colour_table` (per step, the episode's state) | {table_ms:.2f} |")
    print(f"| `encode_rgb` (whole map) | {encode:.2f} |")
    print(f"| `encode_rgb` + coarse 224x224 crop | {coarse:.2f} |")
    print(f"| fine 84x84 crop (of an encoded map) | {fine:.2f} |")
    print(f"| coarse 224x224 crop coloured cell by cell (`encoded_crop`, what the policies read) | {coarse_cells:.2f} |")
    print(f"| fine 84x84 crop coloured cell by cell (`encoded_crop`) | {fine_cells:.2f} |")
    print(f"| `update_frontier` | {frontier_ms:.2f} |")
    world.close()


if __name__ == "__main__":
    main()
