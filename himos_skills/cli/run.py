"""``himos run``: one episode of a tree, told skill by skill, with an optional picture and GIF.

The episode is the evaluation's episode 0 of (scene, k, seed), so what ``himos run`` shows
is exactly what ``himos eval`` counts for that key, and the same seed always replays it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np
import typer

from himos_skills.evaluation.episode import EpisodeResult, EpisodeSpec, WorldCache, resolve_scene, run_episode
from himos_skills.skills.context import SkillContext
from himos_skills.tree.skill_tree import SkillTree

GIF_EVERY = 5  # control ticks between GIF frames (a 1000-tick episode gives 200 frames)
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


if TYPE_CHECKING:
    from matplotlib.figure import Figure

CAPTION_PIXELS = 11  # font size of a GIF frame's caption (a 45-character caption is ~300 px wide)
CAPTION_PAD = 3  # pixels around the caption text
CAPTION_BACKGROUND = 24  # grey level of the caption band (the text is white)
CAPTION_FONT = "DejaVu Sans Mono"  # ships with matplotlib, so every install has it; fixed width
DRIVEN, TELEPORTED = "driven", "teleported"
StepKind = Literal["driven", "teleported"]
TELEPORTED_STYLE = (0, (4, 3))  # dashes: a teleported segment is a jump, not a way the robot went


@functools.cache
def _glyphs(pixels: int) -> tuple[dict[str, np.ndarray], int, int]:
    """Printable ASCII rasterised once by matplotlib's FreeType binding, each glyph in a cell of
    the same size on a common baseline: ``(cells, cell height, cell width)``.

    A caption is then a concatenation of cells, microseconds per GIF frame; drawing text with a
    matplotlib figure, or FreeType per string, costs milliseconds, at 200 frames an episode.
    """
    from matplotlib import font_manager, ft2font

    font = ft2font.FT2Font(font_manager.findfont(font_manager.FontProperties(family=CAPTION_FONT)))
    font.set_size(pixels, 72)  # points at 72 dpi are pixels
    scale = pixels / font.units_per_EM
    ascent, descent = math.ceil(font.ascender * scale), math.ceil(-font.descender * scale)
    width = round(font.load_char(ord("M")).horiAdvance / 64)  # 26.6 fixed point
    cells: dict[str, np.ndarray] = {}
    for code in range(32, 127):
        cell = np.zeros((ascent + descent, width), dtype=np.float32)
        glyph = font.load_char(code)
        font.set_text(chr(code), 0.0)
        font.draw_glyphs_to_bitmap(antialiased=True)
        ink = np.asarray(font.get_image(), dtype=np.float32) / 255.0
        top, left = ascent - round(glyph.horiBearingY / 64), max(0, round(glyph.horiBearingX / 64))
        rows = slice(max(top, 0), min(top + ink.shape[0], cell.shape[0]))
        cols = slice(left, min(left + ink.shape[1], width))
        if chr(code) != " " and rows.stop > rows.start and cols.stop > cols.start:
            cell[rows, cols] = ink[rows.start - top : rows.stop - top, : cols.stop - left]
        cells[chr(code)] = cell
    return cells, ascent + descent, width


def caption_band(text: str, width: int) -> np.ndarray:
    """An RGB band ``width`` pixels wide with ``text`` in white on dark grey (cut with ``~`` if too long)."""
    cells, height, cell_width = _glyphs(CAPTION_PIXELS)
    fits = max(0, (width - 2 * CAPTION_PAD) // cell_width)
    if len(text) > fits:
        text = text[: max(0, fits - 1)] + "~"
    ink = np.zeros((height + 2 * CAPTION_PAD, width), dtype=np.float32)
    if text:
        strip = np.concatenate([cells.get(c, cells["?"]) for c in text], axis=1)
        ink[CAPTION_PAD : CAPTION_PAD + height, CAPTION_PAD : CAPTION_PAD + strip.shape[1]] = strip
    grey = CAPTION_BACKGROUND + ink * (255 - CAPTION_BACKGROUND)
    return np.repeat(np.round(grey).astype(np.uint8)[..., None], 3, axis=2)


def caption(ctx: SkillContext) -> str:
    """What a GIF frame says: the step, the skill running and the targets found so far."""
    found = sum(t.found for t in ctx.task.targets)
    skill = ctx.running_skill or ("episode over" if ctx.done else "-")
    return f"step {ctx.steps:>4} | {skill} | found {found}/{len(ctx.task.targets)}"


def step_kind(ctx: SkillContext) -> StepKind:
    """How the last low-level step moved the base: a teleport jumps, a drive or an arm motion
    (a physical opening moves the base with the door) is a way the robot went."""
    return TELEPORTED if ctx.last_step == "teleport" else DRIVEN


def path_runs(poses: list[tuple[float, float]], moves: list[StepKind]) -> list[tuple[StepKind, np.ndarray]]:
    """The path cut into runs of one kind: ``moves[i]`` is how the base went from ``poses[i]``
    to ``poses[i + 1]``. A step that did not move the base continues the run it is in, so a turn
    between two teleports does not cut a dashed line in two."""
    runs: list[tuple[StepKind, list[tuple[float, float]]]] = []
    for i, kind in enumerate(moves):
        start, end = poses[i], poses[i + 1]
        if runs and (runs[-1][0] == kind or start == end):
            runs[-1][1].append(end)
        elif start != end:
            runs.append((kind, [start, end]))
    return [(kind, np.asarray(points)) for kind, points in runs]


class EpisodeRecorder:
    """Collects what the pictures need while the episode runs: poses and how each step moved
    the base (driven or teleported), and captioned GIF frames if asked."""

    def __init__(self, gif: bool, every: int = GIF_EVERY, height: int = GIF_HEIGHT, third_person: bool = False) -> None:
        self.gif, self.every, self.height, self.third_person = gif, every, height, third_person
        self.poses: list[tuple[float, float]] = []
        self.moves: list[StepKind] = []  # moves[i]: how the base went from poses[i] to poses[i + 1]
        self.frames: list[np.ndarray] = []
        self.ctx: SkillContext | None = None

    def attach(self, ctx: SkillContext) -> None:
        self.ctx = ctx
        self.poses = [(ctx.pose.x, ctx.pose.y)]
        self.moves = []
        ctx.on_step.append(self.step)
        if self.gif:
            self.frames.append(self.frame(ctx))

    def step(self, ctx: SkillContext) -> None:
        self.poses.append((ctx.pose.x, ctx.pose.y))
        self.moves.append(step_kind(ctx))
        # every few control ticks, not counted steps: under paper accounting the arm's ticks
        # are not steps, and a physical opening would not be in the GIF at all
        if self.gif and ctx.task.ticks % self.every == 0:
            self.frames.append(self.frame(ctx))

    def frame(self, ctx: SkillContext) -> np.ndarray:
        """A caption band (step, skill running, targets found) over the map (y up, robot drawn)
        and the first-person RGB side by side (and the robot from behind)."""
        top_down = np.flipud(ctx.map_rgb(robot=True))
        camera = ctx.world.render()[0].rgb[..., :3]
        panels = [_scale_to_height(top_down, self.height), _scale_to_height(camera, self.height)]
        if self.third_person:
            panels.append(_scale_to_height(ctx.world.third_person_image(), self.height))
        image = np.concatenate(panels, axis=1)
        return np.concatenate([caption_band(caption(ctx), image.shape[1]), image], axis=0)

    def write_gif(self, path: Path) -> None:
        import imageio.v3 as iio

        assert self.ctx is not None
        frames = self.frames + [self.frame(self.ctx)]
        path.parent.mkdir(parents=True, exist_ok=True)
        iio.imwrite(path, np.stack(frames), duration=GIF_FRAME_MS, loop=0)

    def picture(self, title: str) -> "Figure":
        """The final semantic map in world metres with the path (driven solid, teleported dashed)
        and the targets (found or not).

        A teleport-mode navigation jumps the base from waypoint to waypoint: drawn like a
        driven path, its straight segments through furniture corners would read as a robot
        that drove through them.
        """
        from matplotlib.figure import Figure

        ctx = self.ctx
        assert ctx is not None
        semantic_map = ctx.semantic_map
        rows, cols = semantic_map.shape
        x0, y0 = semantic_map.origin
        extent = (x0, x0 + cols * semantic_map.resolution, y0, y0 + rows * semantic_map.resolution)
        fig = Figure(figsize=PICTURE_SIZE)  # no pyplot: no global figure state, any backend
        ax = fig.subplots()
        ax.imshow(ctx.map_rgb(robot=True), origin="lower", extent=extent, interpolation="nearest")
        labelled: set[StepKind] = set()
        for kind, points in path_runs(self.poses, self.moves):
            label = f"{kind} path" if kind not in labelled else "_nolegend_"
            labelled.add(kind)
            style = TELEPORTED_STYLE if kind == TELEPORTED else "solid"
            ax.plot(points[:, 0], points[:, 1], color=PATH_COLOUR, linewidth=1.5, linestyle=style, label=label)
        ax.plot(*self.poses[0], marker="o", color=PATH_COLOUR, markersize=8, label="start")
        for status, body in zip(ctx.task.targets, ctx.world.targets):
            x, y = body.position[:2]
            marker, colour = ("*", "gold") if status.found else ("x", "red")
            ax.plot(x, y, marker=marker, color=colour, markersize=14, markeredgecolor="black", linestyle="none")
            ax.annotate(f"{status.category}{'' if status.found else ' (not found)'}", (x, y), textcoords="offset points", xytext=(6, 6), fontsize=8)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(title)
        ax.legend(loc="upper right", fontsize="small")
        return fig

    def write_picture(self, path: Path, title: str) -> None:
        """Write :meth:`picture` as a PNG."""
        fig = self.picture(title)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=PICTURE_DPI, bbox_inches="tight")


def describe(result: EpisodeResult) -> list[str]:
    """The episode summary lines: outcome, measures, and per-skill totals."""
    outcome = "success" if result.success else ("stalled" if result.stalled else "failure")
    lines = [
        f"{result.key}: {outcome}, found {result.found}/{result.num_objects} in {result.steps} steps ({result.accounting} accounting; {result.ticks} control ticks, {result.interaction_ticks} of them interaction)",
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
    seed: Annotated[int, typer.Option(help="episode seed (non-negative): the same seed replays the same episode", min=0)] = 0,
    robot: Annotated[str, typer.Option(help="robot name")] = "tiago",
    picture: Annotated[Path | None, typer.Option(help="write the trajectory on the final semantic map here (PNG)")] = None,
    gif: Annotated[Path | None, typer.Option(help="write map + camera frames here (GIF)")] = None,
    third_person: Annotated[bool, typer.Option("--third-person", help="add a view of the robot from behind to the GIF (slower)")] = False,
    accounting: Annotated[
        str | None, typer.Option(help="how control ticks count as steps: strict or paper (docs/task.md); default the tree's accounting: key")
    ] = None,
) -> None:
    """Run one episode of a tree and tell what each skill did."""
    from himos_skills.errors import HimosError
    from himos_skills.task.config import ACCOUNTINGS
    from himos_skills.tree.loader import load_tree

    if accounting is not None and accounting not in ACCOUNTINGS:
        raise HimosError(f"--accounting: one of {', '.join(ACCOUNTINGS)} (got '{accounting}')")
    tree = load_tree(tree_file)
    # the evaluation's episode 0 of (apartment, k, seed), named and seeded as himos eval names and seeds it
    spec = EpisodeSpec.of(str(tree_file), resolve_scene(scene), objects, episode=0, seed=seed, robot=robot, accounting=accounting)  # type: ignore[arg-type]
    run_one(tree, spec, picture=picture, gif=gif, third_person=third_person)
