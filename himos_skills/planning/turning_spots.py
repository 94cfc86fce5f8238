"""Where an omnidirectional base turns on the spot: on its way to a placement pose, and where a driven path wedged it.

An omnidirectional base moves straight to a placement pose, turning as it goes. In a corridor
that straight move fails: TIAGo Pro's base is 0.77 m long and 0.55 m wide, and in unseen_07's
1 m corridor it turns from facing along the corridor to facing a door only within a band
about 2 cm wide near the corridor's middle (a sweep of poses at 2 cm and 0.1 rad, checked
with the opening's collision check). From where navigation leaves it, beside the door and
facing along the corridor, every pose facing the door was out of reach, and 25 of 25 pushes of
that door failed in episodes; stood facing it, Pro pushes it open. :class:`TurningSpots`
finds the nearest spot from which the base can turn from its heading to the goal's: it
drives there, turns on the spot and drives on to the goal, every step checked as the
straight move's are.

Driven navigation uses it too (:func:`himos_skills.skills.motion.turn_where_there_is_room`):
Pro's path follower turns the base to face along its path, and a turn in a small room can
wedge the long base diagonally between a wall and furniture, where neither the turn nor the
move along the path is free and every later drive from there stuck "after 0 of N waypoints".
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from himos_skills.sim.robot import BasePose

TURN_SPOT_STEP = 0.02  # m between the spots tried (the corridor's band is about 2 cm wide)
TURN_SPOT_MARGIN = 0.3  # m around the box of start and goal where spots are tried
TURN_STEP = 0.1  # rad between the headings checked at a spot (the base's kinematic turn step)
# collision checks (about 0.35 ms each) one opening may spend finding spots, over all its
# candidate poses: a spot's headings are checked once and remembered
TURN_CHECK_BUDGET = 3000

FreePose = Callable[[BasePose], bool]  # whether the robot stands collision-free at a base pose
Reach = Callable[[BasePose, BasePose], bool]  # whether the base gets from one pose to another


class TurningSpots:
    """Spots where the base turns on the spot between two headings, nearest the straight way first.

    ``free`` checks one base pose (the opening session's ``try_base`` with the base put back,
    or the world's collision check for a driven path).
    Results are remembered per spot and heading, so the candidate poses of one opening share
    the checks.
    """

    def __init__(self, free: FreePose) -> None:
        self.free = free
        self.checks_left = TURN_CHECK_BUDGET
        self._known: dict[tuple[int, int, int], bool] = {}

    def via(self, start: BasePose, goal: BasePose, reach: Reach | None = None) -> tuple[BasePose, BasePose] | None:
        """The two poses at the nearest spot where the base turns from ``start``'s heading to ``goal``'s, or None.

        The spots lie on a grid of ``TURN_SPOT_STEP`` over the box of ``start`` and ``goal``
        grown by ``TURN_SPOT_MARGIN``, tried by how much longer the way through them is than
        the straight one. Only the turn is checked here, and ``reach`` (whether the base gets
        from ``start`` to the spot, if given); the caller plays the whole way.
        """
        turn = math.remainder(goal.yaw - start.yaw, math.tau)
        steps = math.ceil(abs(turn) / TURN_STEP)
        headings = [start.yaw + turn * k / max(1, steps) for k in range(steps + 1)]
        # the middle of the turn first: where the base's length lies across a corridor it fails first
        headings.sort(key=lambda yaw: -abs(math.sin(yaw - start.yaw)) * abs(math.sin(goal.yaw - yaw)))
        for spot in self._spots(start, goal):
            if self.checks_left <= 0:
                return None
            if all(self._free_at(spot, yaw) for yaw in headings):
                x, y = float(spot[0]), float(spot[1])
                if reach is None or reach(start, BasePose(x, y, start.yaw)):
                    return BasePose(x, y, start.yaw), BasePose(x, y, start.yaw + turn)
        return None

    def _spots(self, start: BasePose, goal: BasePose) -> list[np.ndarray]:
        low = np.minimum(start.xy, goal.xy) - TURN_SPOT_MARGIN
        high = np.maximum(start.xy, goal.xy) + TURN_SPOT_MARGIN
        xs = np.arange(math.floor(low[0] / TURN_SPOT_STEP), math.ceil(high[0] / TURN_SPOT_STEP) + 1) * TURN_SPOT_STEP
        ys = np.arange(math.floor(low[1] / TURN_SPOT_STEP), math.ceil(high[1] / TURN_SPOT_STEP) + 1) * TURN_SPOT_STEP
        grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
        detour = np.linalg.norm(grid - start.xy, axis=1) + np.linalg.norm(grid - goal.xy, axis=1)
        return [grid[i] for i in np.argsort(detour, kind="stable")]

    def _free_at(self, spot: np.ndarray, yaw: float) -> bool:
        key = (round(float(spot[0]) / TURN_SPOT_STEP), round(float(spot[1]) / TURN_SPOT_STEP), round(math.remainder(yaw, math.tau) / 0.01))
        if key not in self._known:
            self.checks_left -= 1
            self._known[key] = self.free(BasePose(float(spot[0]), float(spot[1]), yaw))
        return self._known[key]
