"""Where an episode's wall time goes: render, map, frontier, planning, selector, physics, arm, the rest.

Issue #20 asks for the per-episode cost breakdown before and after any speed-up. This runs
seeded episodes of a tree (the evaluation's own ``run_episode``, one process, worlds reused
as a worker reuses them) with timers around the functions that do each kind of work; time
is charged to the innermost timed call, so the parts add up to the episodes' wall time and
nothing counts twice (a path planned inside the frontier update is planning, not frontier).
A timer costs about a microsecond a call.

    python benchmarks/episode_costs.py trees/greedy.yaml --scenes unseen_01,unseen_04 --objects 1,3,6 --seeds 0
    python benchmarks/episode_costs.py trees/greedy_physical.yaml --robot tiago_pro --scenes unseen_01 --objects 2

Parts:
- render: the head camera's frame and its labels (``World.render``)
- map: integrating a frame into the semantic map, the robot's trace, label counts, instances
- frontier: the frontier update once per decision, outside the planning it calls
- planning: traversability grids, cost fields and paths (navigation and reachability)
- mask and selector: the valid-action mask and the selector's choice (a learned one's forward pass)
- physics: ``World.step_physics``
- arm: inverse kinematics, collision checks and OMPL planning of physical openings
- rest: everything else (the tree, the skills' own logic, driving, bookkeeping)
"""

from __future__ import annotations

import argparse
import collections
import functools
import time
from collections.abc import Callable
from typing import Any

from himos_skills.evaluation.episode import EpisodeSpec, resolve_scene, run_episode
from himos_skills.manipulation import arm_planner
from himos_skills.manipulation.arm_planner import CollisionChecker
from himos_skills.manipulation.kinematics import ArmKinematics
from himos_skills.mapping.instances import InstanceRegistry
from himos_skills.mapping.semantic_map import SemanticMap
from himos_skills.planning.grid_planner import CostField
from himos_skills.selectors.actions import ActionSet
from himos_skills.selectors.greedy import Greedy
from himos_skills.selectors.learned import LearnedSelector
from himos_skills.selectors.sgolam import SGoLAM
from himos_skills.sim.world import World
from himos_skills.sim.world_cache import WorldCache
from himos_skills.skills.context import SkillContext
from himos_skills.skills.traversability import TraversabilityCache
from himos_skills.tree.loader import load_tree

PARTS = ("render", "map", "frontier", "planning", "mask and selector", "physics", "arm", "rest")
TIMED: dict[str, list[tuple[Any, str]]] = {
    "render": [(World, "render")],
    "map": [(SemanticMap, "integrate"), (SemanticMap, "add_trace"), (SemanticMap, "label_counts"), (InstanceRegistry, "update")],
    "frontier": [(SkillContext, "update_frontier")],
    "planning": [(TraversabilityCache, "get"), (CostField, "__init__"), (CostField, "path_to")],
    "mask and selector": [(ActionSet, "mask"), (Greedy, "select"), (SGoLAM, "select"), (LearnedSelector, "select")],
    "physics": [(World, "step_physics")],
    "arm": [(ArmKinematics, "solve"), (CollisionChecker, "collisions"), (arm_planner, "_rrt_connect")],
}


class Attribution:
    """Seconds per part, each charged to the innermost timed call running."""

    def __init__(self) -> None:
        self.seconds: collections.Counter[str] = collections.Counter()
        self._stack: list[list[Any]] = []  # [part, since]

    def timed(self, part: str, function: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(function)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            now = time.perf_counter()
            if self._stack:
                self.seconds[self._stack[-1][0]] += now - self._stack[-1][1]
            self._stack.append([part, now])
            try:
                return function(*args, **kwargs)
            finally:
                done, since = self._stack.pop()
                end = time.perf_counter()
                self.seconds[done] += end - since
                if self._stack:
                    self._stack[-1][1] = end

        return wrapper

    def install(self) -> None:
        for part, places in TIMED.items():
            for owner, name in places:
                setattr(owner, name, self.timed(part, getattr(owner, name)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tree")
    parser.add_argument("--scenes", default="unseen_01,unseen_04", help="comma-separated apartments")
    parser.add_argument("--objects", default="1,3,6", help="comma-separated k")
    parser.add_argument("--seeds", default="0")
    parser.add_argument("--robot", default="tiago")
    args = parser.parse_args()
    attribution = Attribution()
    attribution.install()
    tree = load_tree(args.tree)
    worlds = WorldCache()
    total, episodes, steps, decisions = 0.0, 0, 0, 0
    try:
        for scene in args.scenes.split(","):
            for k in map(int, args.objects.split(",")):
                for seed in map(int, args.seeds.split(",")):
                    spec = EpisodeSpec.of(args.tree, resolve_scene(scene), k, 0, seed, args.robot)
                    started = time.perf_counter()
                    result = run_episode(spec, tree, worlds)
                    total += time.perf_counter() - started
                    episodes += 1
                    steps += result.steps
                    decisions += sum(int(stats.get("calls", 0)) for stats in result.skills.values())
                    print(f"{spec.key}: success={result.success} steps={result.steps} wall={result.wall_time:.1f} s", flush=True)
    finally:
        worlds.close()
    timed = sum(attribution.seconds.values())
    attribution.seconds["rest"] += max(0.0, total - timed)
    print(f"\n{args.tree}, {args.robot}: {episodes} episodes, {steps} steps, {decisions} skill calls, {total:.1f} s")
    print("\n| part | s per episode | % | ms per step | ms per skill call |\n|---|---:|---:|---:|---:|")
    for part in PARTS:
        seconds = attribution.seconds[part]
        print(f"| {part} | {seconds / episodes:.2f} | {100 * seconds / total:.0f} | {1000 * seconds / max(steps, 1):.1f} | {1000 * seconds / max(decisions, 1):.1f} |")


if __name__ == "__main__":
    main()
