"""The map's RGB encoding: fixed colours for stuff and markers, random ones for instances.

Doors and containers get an instance colour drawn at random per episode and constant within
it; targets share one special colour, found targets a fixed "found" colour (paper Sec. IV-A).
Reserved colours are kept at a distance from every instance colour so that an encoder (and a
person) can tell them apart.
"""

from __future__ import annotations

import numpy as np

Colour = tuple[int, int, int]

UNKNOWN: Colour = (0, 0, 0)
FREE: Colour = (215, 215, 215)
WALL: Colour = (90, 90, 90)
OBSTACLE: Colour = (140, 125, 110)
TRACE: Colour = (0, 120, 255)
TARGET: Colour = (255, 0, 0)
FOUND: Colour = (0, 255, 0)
SEARCHED: Colour = (255, 215, 0)  # a container that was opened and looked into
FRONTIER: Colour = (255, 0, 255)
FRONTIER_PROJECTED: Colour = (130, 0, 255)  # a far frontier drawn on the circle around the robot
ROBOT: Colour = (255, 255, 255)

RESERVED = [UNKNOWN, FREE, WALL, OBSTACLE, TRACE, TARGET, FOUND, SEARCHED, FRONTIER, FRONTIER_PROJECTED, ROBOT]
MIN_DISTANCE = 60.0  # RGB distance every instance colour keeps from reserved ones and each other


def draw_instance_colours(rng: np.random.Generator, count: int) -> list[Colour]:
    """``count`` distinct random colours, far from the reserved ones and from each other."""
    chosen: list[np.ndarray] = []
    reserved = np.array(RESERVED, dtype=float)
    tries = 0
    while len(chosen) < count:
        tries += 1
        candidate = rng.integers(30, 226, size=3).astype(float)
        others = np.vstack([reserved, *chosen]) if chosen else reserved
        threshold = MIN_DISTANCE if tries < 10_000 else MIN_DISTANCE / 3
        if np.min(np.linalg.norm(others - candidate, axis=1)) >= threshold:
            chosen.append(candidate)
    return [tuple(int(v) for v in c) for c in chosen]  # type: ignore[misc]
