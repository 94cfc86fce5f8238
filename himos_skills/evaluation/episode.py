"""One evaluation episode of a tree: which episode it is, and what came out.

An episode is named by (split, scene, k, episode index, seed); its layout seed is derived
from those, so any worker, on any machine, runs exactly the same episode, and a resumed
evaluation can tell which episodes it already has.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from himos_skills.manipulation.arm_planner import seed_planner
from himos_skills.sim.episode import sample_episode
from himos_skills.sim.world_cache import WorldCache
from himos_skills.skills.context import SkillContext
from himos_skills.tree.skill_tree import SkillTree


@dataclass(frozen=True)
class EpisodeSpec:
    """Which episode: the tree file, where, how many targets, which one, which seed, which robot."""

    tree: str
    split: str
    scene: str
    num_objects: int
    episode: int
    seed: int = 0
    robot: str = "tiago"

    @property
    def key(self) -> str:
        """Unique within an evaluation: what a resumed run matches finished episodes by."""
        return f"{self.split}/{self.scene}/k{self.num_objects}/e{self.episode}/s{self.seed}"

    @property
    def layout_seed(self) -> int:
        digest = hashlib.sha256(f"{self.scene}|{self.num_objects}|{self.episode}|{self.seed}".encode()).digest()
        return int.from_bytes(digest[:4], "little") & 0x7FFFFFFF


@dataclass
class EpisodeResult:
    """What one episode gave: the task's measures and the tree's per-skill statistics."""

    key: str
    split: str
    scene: str
    num_objects: int
    episode: int
    seed: int
    robot: str
    success: bool
    spl: float
    steps: int
    path_length: float
    shortest_path: float
    collisions: int
    found: int
    stalled: bool
    wall_time: float
    skills: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def start_episode(spec: EpisodeSpec, worlds: WorldCache, mode: str = "eval") -> SkillContext:
    world = worlds.get(spec.scene, spec.robot)
    layout = sample_episode(world.apartment, world.catalog, spec.layout_seed, world.robot.spec.base_radius, mode="eval", num_objects=spec.num_objects)
    return SkillContext.start(world, layout, mode=mode, seed=spec.layout_seed)  # type: ignore[arg-type]


def run_episode(
    spec: EpisodeSpec,
    tree: SkillTree | None = None,
    worlds: WorldCache | None = None,
    on_context: Callable[[SkillContext], None] | None = None,
) -> EpisodeResult:
    """Run one episode of a tree (loaded from ``spec.tree`` unless given) and measure it."""
    if tree is None:
        from himos_skills.tree.loader import load_tree

        tree = load_tree(Path(spec.tree))
    own_worlds = worlds is None
    worlds = worlds or WorldCache()
    try:
        started = time.perf_counter()
        # the arm planner's random stream: a process's first episode fixes it (himos run replays)
        seed_planner(spec.layout_seed)
        ctx = start_episode(spec, worlds, mode=tree.mode)
        if on_context is not None:
            on_context(ctx)
        tree.run_episode(ctx)
        summary = ctx.task.summary()
        return EpisodeResult(
            key=spec.key,
            split=spec.split,
            scene=spec.scene,
            num_objects=spec.num_objects,
            episode=spec.episode,
            seed=spec.seed,
            robot=spec.robot,
            success=bool(summary["success"]),
            spl=float(summary["spl"]),
            steps=int(summary["steps"]),
            path_length=float(summary["path_length"]),
            shortest_path=float(summary["shortest_path"]),
            collisions=int(summary["collisions"]),
            found=int(summary["found"]),
            stalled=tree.runtime.stalled,
            wall_time=round(time.perf_counter() - started, 3),
            skills=tree.runtime.statistics.to_dict(),
        )
    finally:
        if own_worlds:
            worlds.close()
