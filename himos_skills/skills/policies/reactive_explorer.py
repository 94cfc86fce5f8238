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

from functools import lru_cache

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
ESCAPE_STEPS = 6  # after a collision: back away, then turn
ESCAPE_BACK_STEPS = 3
ESCAPE_SPEED = -0.5  # normalised, backwards
MIN_FORWARD = 0.1  # normalised speed below which the robot turns in place instead
FREE_COLOURS = np.array([palette.FREE, palette.TRACE, palette.FRONTIER, palette.FRONTIER_PROJECTED, palette.ROBOT])


def _pack(rgb: np.ndarray) -> np.ndarray:
    """One int per colour, so a colour test is one comparison per pixel."""
    rgb = rgb.astype(np.int32)
    return (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]


FREE_CODES = _pack(FREE_COLOURS)


class ReactiveExplorer:
    """``predict(observation) -> (v, w)`` in [-1, 1] from the coarse egocentric map.

    Unknown space counts as passable (the robot must drive into it to see it; the world's
    collision check stops it if something is there) and is what the rays are scored for.
    """

    def __init__(self, map_config: MapConfig = MapConfig()) -> None:
        self.resolution = map_config.coarse_resolution
        self.size = map_config.coarse_size
        self._turning = 0.0  # while blocked, keep turning one way (no left-right dithering)
        self._escape = 0  # steps left of backing away after a collision

    def reset(self) -> None:
        """Forget the turning direction: each invocation (and episode) starts fresh."""
        self._turning = 0.0
        self._escape = 0

    def _classify(self, crop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        codes = _pack(crop)
        return np.isin(codes, FREE_CODES), codes == 0

    @staticmethod
    @lru_cache(maxsize=4)
    def _ray_cells(size: int, resolution: float) -> tuple[np.ndarray, np.ndarray]:
        """Cells (angles, steps, offsets, 2) each ray covers, and which lie inside the crop."""
        centre = (size - 1) / 2
        steps = np.arange(1, int(MAX_RANGE / resolution))
        offsets = np.linspace(-ROBOT_RADIUS, ROBOT_RADIUS, 5) / resolution
        forward = np.stack([-np.cos(RAY_ANGLES), -np.sin(RAY_ANGLES)], axis=1)  # (row, col): up is forward
        side = np.stack([-forward[:, 1], forward[:, 0]], axis=1)
        cells = centre + forward[:, None, None, :] * steps[None, :, None, None] + side[:, None, None, :] * offsets[None, None, :, None]
        cells = np.rint(cells).astype(np.int64)
        inside = ((cells >= 0) & (cells < size)).all(axis=(2, 3))
        return np.clip(cells, 0, size - 1), inside

    def _rays(self, free: np.ndarray, unknown: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Passable length of every ray (robot-wide) and the unknown length crossed before it ends."""
        cells, inside = self._ray_cells(self.size, self.resolution)
        is_free = free[cells[..., 0], cells[..., 1]]
        is_unknown = unknown[cells[..., 0], cells[..., 1]]
        blocked = (~is_free & ~is_unknown).any(axis=2) | ~inside  # (angles, steps)
        n_steps = blocked.shape[1]
        first = np.where(blocked.any(axis=1), blocked.argmax(axis=1), n_steps)  # steps before the end
        reach = np.arange(n_steps)[None, :] < first[:, None]
        lengths = np.where(first < n_steps, (first + 1) * self.resolution, MAX_RANGE)
        unknown_length = (is_unknown.mean(axis=2) * reach).sum(axis=1) * self.resolution
        return lengths, unknown_length

    def predict(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        collided = bool(observation["robot_state"][-1] > 0.5)
        if collided and self._escape == 0:
            # bumped into something the map does not show (the blind spot, the arm on a turn):
            # back away for a few steps, then turn the other way than before
            self._escape = ESCAPE_STEPS
            self._turning = -self._turning if self._turning else 1.0
        if self._escape > 0:
            self._escape -= 1
            if self._escape >= ESCAPE_STEPS - ESCAPE_BACK_STEPS:
                return np.array([ESCAPE_SPEED, 0.0], dtype=np.float32)
            return np.array([0.0, self._turning], dtype=np.float32)
        free, unknown = self._classify(observation["coarse_map"])
        lengths, unknown_length = self._rays(free, unknown)
        scores = lengths + UNKNOWN_WEIGHT * unknown_length - STRAIGHT_PREFERENCE * np.abs(RAY_ANGLES)
        angle = float(RAY_ANGLES[int(np.argmax(scores))])
        ahead = float(lengths[len(RAY_ANGLES) // 2])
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
