"""The map's RGB encoding: fixed colours for stuff and markers, and one per instance slot.

Doors and containers are drawn in the colour of the instance slot they hold: ten fixed
colours, one per high-level instance action (paper Sec. IV-C), so the map shows the policy
which action reaches which object. Which slot (so which colour) an instance gets is random per
episode and constant while it holds it. Targets share one special colour, found targets a
fixed "found" colour (paper Sec. IV-A); opened doors and searched containers have their own.
Reserved colours are kept at a distance from every slot colour so that an encoder (and a
person) can tell them apart.
"""

from __future__ import annotations

import numpy as np

from himos_skills.sim.semantics import SemanticClass

Colour = tuple[int, int, int]

UNKNOWN: Colour = (0, 0, 0)
FREE: Colour = (215, 215, 215)
WALL: Colour = (90, 90, 90)
OBSTACLE: Colour = (140, 125, 110)
TRACE: Colour = (0, 120, 255)
TARGET: Colour = (255, 0, 0)
FOUND: Colour = (0, 255, 0)
SEARCHED: Colour = (255, 215, 0)  # a container that was opened and looked into
OPENED: Colour = (0, 255, 255)  # a door that is open: done, its slot given back
FRONTIER: Colour = (255, 0, 255)
FRONTIER_PROJECTED: Colour = (130, 0, 255)  # a far frontier drawn on the circle around the robot
ROBOT: Colour = (255, 255, 255)

RESERVED = [UNKNOWN, FREE, WALL, OBSTACLE, TRACE, TARGET, FOUND, SEARCHED, OPENED, FRONTIER, FRONTIER_PROJECTED, ROBOT]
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


SLOT_COLOUR_SEED = 10  # fixed: the slot colours are part of what a trained selector learned
NUM_SLOT_COLOURS = 10  # one per instance action (paper Sec. IV-C: ten instances)
SLOT_COLOURS: list[Colour] = draw_instance_colours(np.random.default_rng(SLOT_COLOUR_SEED), NUM_SLOT_COLOURS)


def done_colour(kind: SemanticClass) -> Colour:
    """How a door or container is drawn once it is done (open) and holds no slot."""
    return OPENED if kind == SemanticClass.DOOR else SEARCHED
