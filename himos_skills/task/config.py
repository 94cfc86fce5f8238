"""The task's numbers, named as the paper names them (Sec. III and supplementary Sec. A)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

# How control ticks count against ``max_steps`` (docs/task.md, "Step accounting"):
# strict: every control tick is a step. paper: as the authors' evaluation code (env.py,
# ``current_step += geo_dist``): an interaction's control ticks (arm motions, the push or
# pull, the base following the handle, a magic opening) are interaction time, not steps, and
# a driven navigation counts the waypoints it reaches, not its controller's ticks.
Accounting = Literal["strict", "paper"]
ACCOUNTINGS: tuple[str, ...] = ("strict", "paper")


@dataclass(frozen=True)
class TaskConfig:
    # Sec. III: an object is found when seen and the agent came within 1.3 m of it.
    found_distance: float = 1.3
    # Sec. III: episodes end at 1000 steps; supplementary F: training episodes at 500.
    max_steps: int = 1000
    train_max_steps: int = 500
    # Sec. V-A: three cabinets per scene; authors' code: at least 2.0 m apart.
    containers_per_episode: int = 3
    container_min_separation: float = 2.0
    # Authors' code: free targets at least 1.4 m from doors, > 3 m geodesic from the start.
    target_min_door_distance: float = 1.4
    target_min_start_geodesic: float = 3.0
    # Authors' code (hrl_task.py, HRLTask.__init__, object_distance): free targets at least
    # 2.0 m from each other (0.85 m only in two of their homes, Rs_int and Benevolence_0_int).
    target_min_separation: float = 2.0
    # Ours: a container keeps its footprint this far from a doorway's centre, so it never
    # stands in a doorway or in the swing of a door.
    container_min_door_distance: float = 1.2
    # "Seen": at least this many pixels of the target in one frame (until the semantic map
    # of the mapping module decides it).
    seen_min_pixels: int = 12
    # Rewards of the low-level task, Sec. IV-C.
    reward_found: float = 10.0
    reward_collision: float = -0.1
    # Ours: geodesic grid resolution for start/target sampling and SPL.
    geodesic_resolution: float = 0.05
    # Clearance added to the robot's base radius when deciding where it can stand: the
    # navigation grid's own margin (half a 5 cm cell's diagonal plus the 5 mm collision margin),
    # so every episode the sampler accepts is solvable on the navigation map.
    standing_margin: float = 0.045
    # How control ticks count against max_steps (see Accounting above).
    accounting: Accounting = "strict"
