"""The mapping module's numbers, named as the paper names them (Sec. IV-A)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class MapConfig:
    # Sec. IV-A: global map cells of 3.3 cm
    resolution: float = 0.033
    # Sec. IV-A: coarse egocentric map 224x224 at 6.6 cm (14.8 m square)
    coarse_size: int = 224
    coarse_resolution: float = 0.066
    # Sec. IV-A: fine egocentric map 84x84 at 3.3 cm (2.77 m square)
    fine_size: int = 84
    fine_resolution: float = 0.033
    # Ours: margin around the apartment's bounds covered by the global map
    margin: float = 1.0
    # Ours: a top-most point this low is floor, i.e. free space
    floor_height: float = 0.05
    # Ours: radius of the agent trace drawn into the map
    trace_radius: float = 0.1
    # Ours: mapped cells an instance needs before it counts as mapped (gets a slot) / a target as seen
    instance_min_cells: int = 4
    target_seen_min_cells: int = 4
    # Sec. IV-C: at most ten instances are addressable by the high-level policy
    max_instances: int = 10
