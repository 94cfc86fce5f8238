"""A rule-based local explorer: steer towards the free direction that leads to unknown space.

It stands in for the learned local exploration policy (paper Sec. IV-B) until that one is
trained and shipped, and stays as a baseline next to it. It reads only what the learned
policy reads (the instance-unaware coarse egocentric map), so it is a drop-in policy:
rays are cast from the robot over +-90 degrees; each ray runs until an obstacle or the
map's unknown space; the score prefers long free runs that end in unknown space, slightly
prefers going straight, and the command turns towards the best ray, driving forward only
when roughly aligned and clear ahead.
"""

from __future__ import annotations

import numpy as np

from himos_skills.mapping import palette
from himos_skills.mapping.config import MapConfig

RAY_ANGLES = np.radians(np.arange(-90, 91, 10))  # relative headings, 0 = straight ahead
MAX_RANGE = 3.0  # m along a ray
CLEAR_AHEAD = 0.5  # m without a known obstacle straight ahead before the robot drives forward
UNKNOWN_WEIGHT = 1.5  # score per metre of unknown space a ray crosses (where there is more to see)
STRAIGHT_PREFERENCE = 0.4  # score lost per radian of turn
ROBOT_RADIUS = 0.3  # m: rays are checked this far to each side (the robot's body)
TURN_GAIN = 1.5
MIN_FORWARD = 0.1  # normalised speed below which the robot turns in place instead
FREE_COLOURS = np.array([palette.FREE, palette.TRACE, palette.FRONTIER, palette.FRONTIER_PROJECTED, palette.ROBOT])


class ReactiveExplorer:
    """``predict(observation) -> (v, w)`` in [-1, 1] from the coarse egocentric map.

    Unknown space counts as passable (the robot must drive into it to see it; the world's
    collision check stops it if something is there) and is what the rays are scored for.
    """

    def __init__(self, map_config: MapConfig = MapConfig()) -> None:
        self.resolution = map_config.coarse_resolution
        self.size = map_config.coarse_size
        self._turning = 0.0  # while blocked, keep turning one way (no left-right dithering)

    def _classify(self, crop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        unknown = (crop == 0).all(axis=2)
        free = (crop[:, :, None, :] == FREE_COLOURS[None, None]).all(axis=3).any(axis=2)
        return free, unknown

    def _ray(self, free: np.ndarray, unknown: np.ndarray, angle: float) -> tuple[float, float]:
        """Passable length along a ray of the robot's width, and the unknown length in it."""
        centre = (self.size - 1) / 2
        step = self.resolution
        forward = np.array([-np.cos(angle), -np.sin(angle)])  # (row, col): up the image is forward
        side = np.array([-forward[1], forward[0]])
        offsets = np.linspace(-ROBOT_RADIUS, ROBOT_RADIUS, 5)
        unknown_length = 0.0
        for k in range(1, int(MAX_RANGE / step)):
            cells = np.rint(centre + forward[None] * k + side[None] * offsets[:, None] / step).astype(int)
            if (cells < 0).any() or (cells >= self.size).any():
                return k * step, unknown_length
            is_unknown = unknown[cells[:, 0], cells[:, 1]]
            if (~free[cells[:, 0], cells[:, 1]] & ~is_unknown).any():
                return k * step, unknown_length
            unknown_length += step * float(is_unknown.mean())
        return MAX_RANGE, unknown_length

    def predict(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        free, unknown = self._classify(observation["coarse_map"])
        runs = [self._ray(free, unknown, a) for a in RAY_ANGLES]
        scores = np.array([length + UNKNOWN_WEIGHT * new - STRAIGHT_PREFERENCE * abs(a) for (length, new), a in zip(runs, RAY_ANGLES)])
        angle = float(RAY_ANGLES[int(np.argmax(scores))])
        ahead = runs[len(RAY_ANGLES) // 2][0]
        # positive angle = to the left (counter-clockwise) -> positive w
        w = float(np.clip(TURN_GAIN * angle, -1.0, 1.0))
        v = float(np.clip((ahead - CLEAR_AHEAD) / CLEAR_AHEAD, 0.0, 1.0)) * max(0.0, np.cos(angle))
        if v < MIN_FORWARD:  # blocked or facing away: turn in place, one way until it can drive
            v = 0.0
            if self._turning == 0.0:
                left, right = scores[RAY_ANGLES > 0].max(), scores[RAY_ANGLES < 0].max()
                self._turning = 1.0 if left >= right else -1.0
            w = self._turning
        else:
            self._turning = 0.0
        return np.array([v, w], dtype=np.float32)
