"""The picture in docs/mapping.md: the semantic map after exploring one seeded episode.

Runs frontier exploration, opening every mapped closed door on the way (``OpenInstance``
navigates to the door itself), until no frontier is left or the step budget is spent, then
saves the global map (north up, 2x) next to the coarse and fine egocentric crops the
policies see. Run: ``python benchmarks/map_picture.py [--apartment seen_02] [--seed 3]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from himos_skills.sim.apartment import apartment_path, load_apartment
from himos_skills.sim.episode import sample_episode
from himos_skills.sim.semantics import SemanticClass
from himos_skills.sim.world import World
from himos_skills.skills.builtin import FrontierExploration, OpenInstance
from himos_skills.skills.context import SkillContext
from himos_skills.task.config import TaskConfig

OUT = Path(__file__).resolve().parent.parent / "docs" / "images" / "map_after_exploration.png"
OPEN_TRIES = 3  # magic openings fail with probability 0.15: a door gets a few tries


def explore(ctx: SkillContext, budget: int) -> None:
    """Open mapped closed doors first (they hide the most), else go to the next frontier."""
    frontier, opener = FrontierExploration(), OpenInstance()
    tries: dict[int, int] = {}
    while ctx.steps < budget and not ctx.done:
        door = next(
            (
                m.slot
                for m in ctx.registry.mapped(SemanticClass.DOOR)
                if tries.get(m.slot, 0) < OPEN_TRIES and opener.is_valid(ctx, slot=m.slot)
            ),
            None,
        )
        if door is not None:
            tries[door] = tries.get(door, 0) + 1
            opener.run(ctx, slot=door)
        elif frontier.is_valid(ctx):
            frontier.run(ctx)
        else:
            break


def picture(ctx: SkillContext) -> Image.Image:
    """Global map (north up, 2x) | coarse crop (2x) | fine crop (5x), with captions."""
    ctx.update_frontier()
    global_map = Image.fromarray(ctx.map_rgb(robot=True)[::-1]).resize((2 * ctx.semantic_map.shape[1], 2 * ctx.semantic_map.shape[0]), Image.NEAREST)
    coarse = Image.fromarray(ctx.coarse_map()).resize((448, 448), Image.NEAREST)
    fine = Image.fromarray(ctx.fine_map()).resize((420, 420), Image.NEAREST)
    pad, caption = 12, 18
    width = global_map.width + coarse.width + fine.width + 4 * pad
    height = max(global_map.height, coarse.height, fine.height) + 2 * pad + caption
    canvas = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    x = pad
    for image, text in (
        (global_map, f"global map, {ctx.semantic_map.resolution} m cells (north up), step {ctx.steps}"),
        (coarse, "coarse: 224 px x 0.066 m = 14.8 m, heading up"),
        (fine, "fine: 84 px x 0.033 m = 2.77 m, heading up"),
    ):
        draw.text((x, pad // 2), text, fill=(0, 0, 0))
        canvas.paste(image, (x, pad + caption))
        x += image.width + pad
    return canvas


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--apartment", default="seen_02")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--steps", type=int, default=600)
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    apartment = load_apartment(apartment_path(args.apartment))
    world = World(apartment, robot="tiago")
    layout = sample_episode(apartment, world.catalog, args.seed, world.robot.spec.base_radius)
    ctx = SkillContext.start(world, layout, "train", args.seed, task_config=TaskConfig(train_max_steps=10 * args.steps))
    explore(ctx, args.steps)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    picture(ctx).save(args.out, optimize=True)
    opened = sum(d.is_open for d in world.doors)
    found = sum(t.found for t in ctx.task.targets)
    print(f"{args.apartment} seed {args.seed}: {ctx.steps} steps, {opened}/{len(world.doors)} doors open, "
          f"{found}/{len(ctx.task.targets)} targets found, {int(np.count_nonzero(ctx.semantic_map.explored))} cells mapped -> {args.out}")
    world.close()


if __name__ == "__main__":
    main()
