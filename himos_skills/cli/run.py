"""``himos run``: one episode of a tree, told skill by skill, with an optional picture and GIF.

The episode is the evaluation's episode 0 of (scene, k, seed), so what ``himos run`` shows
is exactly what ``himos eval`` counts for that key, and the same seed always replays it.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from himos_skills.evaluation.episode import EpisodeResult, EpisodeSpec, WorldCache, run_episode
from himos_skills.evaluation.protocol import scene_split
from himos_skills.skills.context import SkillContext
from himos_skills.tree.skill_tree import SkillTree

GIF_EVERY = 5  # low-level steps between GIF frames (a 1000-step episode gives 200 frames)
GIF_HEIGHT = 192  # pixels of each GIF frame (map and camera are scaled to it)
GIF_FRAME_MS = 100
PICTURE_DPI = 120
PICTURE_SIZE = (8.0, 8.0)  # inches
PATH_COLOUR = "tab:blue"


def _scale_to_height(image: np.ndarray, height: int) -> np.ndarray:
    """Nearest-neighbour resize to a height, keeping the aspect (no smoothing of map colours)."""
    rows = np.minimum((np.arange(height) * image.shape[0] / height).astype(np.int64), image.shape[0] - 1)
    width = max(1, round(image.shape[1] * height / image.shape[0]))
    cols = np.minimum((np.arange(width) * image.shape[1] / width).astype(np.int64), image.shape[1] - 1)
    return image[rows][:, cols]


class EpisodeRecorder:
    """Collects what the pictures need while the episode runs: poses, and GIF frames if asked."""

    def __init__(self, gif: bool, every: int = GIF_EVERY, height: int = GIF_HEIGHT, third_person: bool = False) -> None:
        self.gif, self.every, self.height, self.third_person = gif, every, height, third_person
        self.poses: list[tuple[float, float]] = []
        self.frames: list[np.ndarray] = []
        self.ctx: SkillContext | None = None

    def attach(self, ctx: SkillContext) -> None:
        self.ctx = ctx
        self.poses = [(ctx.pose.x, ctx.pose.y)]
        ctx.on_step.append(self.step)
        if self.gif:
            self.frames.append(self.frame(ctx))

    def step(self, ctx: SkillContext) -> None:
        self.poses.append((ctx.pose.x, ctx.pose.y))
        if self.gif and ctx.steps % self.every == 0:
            self.frames.append(self.frame(ctx))

    def frame(self, ctx: SkillContext) -> np.ndarray:
        """Map (y up, robot drawn) and first-person RGB side by side (and the robot from behind)."""
        top_down = np.flipud(ctx.map_rgb(robot=True))
        camera = ctx.world.render()[0].rgb[..., :3]
        panels = [_scale_to_height(top_down, self.height), _scale_to_height(camera, self.height)]
        if self.third_person:
            panels.append(_scale_to_height(ctx.world.third_person_image(), self.height))
        return np.concatenate(panels, axis=1)

    def write_gif(self, path: Path) -> None:
        import imageio.v3 as iio

        assert self.ctx is not None
        frames = self.frames + [self.frame(self.ctx)]
        path.parent.mkdir(parents=True, exist_ok=True)
        iio.imwrite(path, np.stack(frames), duration=GIF_FRAME_MS, loop=0)

    def write_picture(self, path: Path, title: str) -> None:
        """The final semantic map in world metres with the driven path and the targets (found or not)."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        ctx = self.ctx
        assert ctx is not None
        semantic_map = ctx.semantic_map
        rows, cols = semantic_map.shape
        x0, y0 = semantic_map.origin
        extent = (x0, x0 + cols * semantic_map.resolution, y0, y0 + rows * semantic_map.resolution)
        fig, ax = plt.subplots(figsize=PICTURE_SIZE)
        ax.imshow(ctx.map_rgb(robot=True), origin="lower", extent=extent, interpolation="nearest")
        path_xy = np.asarray(self.poses)
        ax.plot(path_xy[:, 0], path_xy[:, 1], color=PATH_COLOUR, linewidth=1.5, label="driven path")
        ax.plot(*path_xy[0], marker="o", color=PATH_COLOUR, markersize=8, label="start")
        for status, body in zip(ctx.task.targets, ctx.world.targets):
            x, y = body.position[:2]
            marker, colour = ("*", "gold") if status.found else ("x", "red")
            ax.plot(x, y, marker=marker, color=colour, markersize=14, markeredgecolor="black", linestyle="none")
            ax.annotate(f"{status.category}{'' if status.found else ' (not found)'}", (x, y), textcoords="offset points", xytext=(6, 6), fontsize=8)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(title)
        ax.legend(loc="upper right", fontsize="small")
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=PICTURE_DPI, bbox_inches="tight")
        plt.close(fig)


def describe(result: EpisodeResult) -> list[str]:
    """The episode summary lines: outcome, measures, and per-skill totals."""
    outcome = "success" if result.success else ("stalled" if result.stalled else "failure")
    lines = [
        f"{result.key}: {outcome}, found {result.found}/{result.num_objects} in {result.steps} steps",
        f"  path {result.path_length:.2f} m, shortest {result.shortest_path:.2f} m, SPL {result.spl:.3f}, {result.collisions} collisions, {result.wall_time:.1f} s",
    ]
    for name, stats in result.skills.items():
        failures = ", ".join(f"{reason} {n}" for reason, n in stats["failures"].items())
        lines.append(f"  {name}: {stats['successes']}/{stats['calls']} ok, {stats['steps']} steps{'; failed: ' + failures if failures else ''}")
    return lines


def run_one(
    tree: SkillTree,
    spec: EpisodeSpec,
    echo: Callable[[str], Any] = typer.echo,
    picture: Path | None = None,
    gif: Path | None = None,
    third_person: bool = False,
) -> EpisodeResult:
    """Run one episode, echoing a line per skill invocation; write the picture/GIF if asked."""
    recorder = EpisodeRecorder(gif=gif is not None, third_person=third_person)

    def listener(node: str, invocation: Any, outcome: Any) -> None:
        end = recorder.ctx.steps if recorder.ctx is not None else 0
        echo(f"[{end - outcome.duration:4d}-{end:4d}] {node}: {outcome.summary()}")

    worlds = WorldCache()  # ours, not run_episode's: the last GIF frame renders after the episode
    tree.runtime.listeners.append(listener)
    try:
        result = run_episode(spec, tree=tree, worlds=worlds, on_context=recorder.attach)
        for line in describe(result):
            echo(line)
        title = f"{tree.name} in {spec.scene}, k = {spec.num_objects}, seed {spec.seed}: {'success' if result.success else 'failure'}, {result.steps} steps, SPL {result.spl:.2f}"
        if picture is not None:
            recorder.write_picture(picture, title)
            echo(f"picture: {picture}")
        if gif is not None:
            recorder.write_gif(gif)
            echo(f"gif: {gif} ({len(recorder.frames) + 1} frames)")
    finally:
        tree.runtime.listeners.remove(listener)
        worlds.close()
    return result


def run(
    tree_file: Annotated[Path, typer.Argument(help="the tree YAML file", metavar="TREE.yaml")],
    scene: Annotated[str, typer.Option(help="apartment name (himos scenes list) or file")] = "seen_01",
    objects: Annotated[int, typer.Option(help="number of targets k (1-6)", min=1, max=6)] = 1,
    seed: Annotated[int, typer.Option(help="episode seed: the same seed replays the same episode")] = 0,
    robot: Annotated[str, typer.Option(help="robot name")] = "tiago",
    picture: Annotated[Path | None, typer.Option(help="write the trajectory on the final semantic map here (PNG)")] = None,
    gif: Annotated[Path | None, typer.Option(help="write map + camera frames here (GIF)")] = None,
    third_person: Annotated[bool, typer.Option("--third-person", help="add a view of the robot from behind to the GIF (slower)")] = False,
) -> None:
    """Run one episode of a tree and tell what each skill did."""
    from himos_skills.tree.loader import load_tree

    tree = load_tree(tree_file)
    spec = EpisodeSpec(str(tree_file), scene_split(scene), scene, objects, episode=0, seed=seed, robot=robot)
    run_one(tree, spec, picture=picture, gif=gif, third_person=third_person)
