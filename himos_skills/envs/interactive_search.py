"""``himos/InteractiveSearch-v0``: the low-level interactive multi-object search task.

Continuous base-velocity actions in [-1, 1] (scaled by the robot's limits); observations
are the head camera (RGB, depth, semantic labels), the robot state, its pose (localisation
is assumed, as in the paper) and the goal vector over the six categories. Each env owns its
Worlds (one PyBullet client each), so several envs live in one process.
"""

from __future__ import annotations

from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from himos_skills.sim.apartment import Split, resolve_scenes
from himos_skills.sim.camera import CameraConfig
from himos_skills.sim.episode import EpisodeLayout, sample_episode
from himos_skills.sim.robots import robot_spec
from himos_skills.sim.world import World
from himos_skills.sim.world_cache import WorldCache
from himos_skills.task.config import TaskConfig
from himos_skills.task.search_task import SearchTask

COLLISION_HISTORY = 10  # robot state: collisions summed over the last ten steps (Sec. IV-C)
POSE_LIMIT = 1000.0  # m: a bound for the pose box, far beyond any apartment


class InteractiveSearchEnv(gym.Env):
    """Find k target objects in an unexplored apartment with closed doors and containers."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenes: str | list[str] | None = None,
        split: Split = "seen",
        robot: str = "tiago",
        mode: Literal["train", "eval"] = "train",
        num_objects: int | None = None,
        task_config: TaskConfig = TaskConfig(),
        camera: CameraConfig = CameraConfig(),
        render_mode: str | None = None,
    ) -> None:
        self.scenes = resolve_scenes(scenes, split)
        self.robot_name = robot
        self.robot_spec = robot_spec(robot)
        self.mode = mode
        self.num_objects = num_objects
        self.task_config = task_config
        self.camera_config = camera
        self.render_mode = render_mode
        self._worlds = WorldCache(camera)
        self.world: World | None = None
        self.task: SearchTask | None = None
        self.layout: EpisodeLayout | None = None
        self.categories: list[str] = []
        self._last_rgb: np.ndarray | None = None

        h, w = camera.height, camera.width
        n = self.robot_spec.action_dim
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)
        self.observation_space = spaces.Dict(
            {
                "rgb": spaces.Box(0, 255, shape=(h, w, 3), dtype=np.uint8),
                "depth": spaces.Box(0.0, camera.max_depth, shape=(h, w, 1), dtype=np.float32),
                "semantic": spaces.Box(0, 255, shape=(h, w), dtype=np.uint8),
                # executed command (n), last action (n), collisions in the last ten steps, collision flag
                "robot_state": spaces.Box(-1.0, 1.0, shape=(2 * n + 2,), dtype=np.float32),
                # x, y (metres, apartment frame) and yaw (radians)
                "pose": spaces.Box(-POSE_LIMIT, POSE_LIMIT, shape=(3,), dtype=np.float32),
                "goal": spaces.Box(0.0, 1.0, shape=(6,), dtype=np.float32),
            }
        )
        self._collisions: list[bool] = []
        self._last_action = np.zeros(n, dtype=np.float32)
        self._executed = np.zeros(n, dtype=np.float32)

    # ------------------------------------------------------------------ helpers
    def _observation(self, collided: bool) -> dict[str, np.ndarray]:
        assert self.world is not None and self.task is not None
        frame, semantic = self.world.render()
        self.task.observe(semantic)
        self._last_rgb = frame.rgb
        pose = self.world.robot.pose
        recent = sum(self._collisions[-COLLISION_HISTORY:])
        state = np.concatenate([self._executed, self._last_action, [recent / COLLISION_HISTORY, float(collided)]]).astype(np.float32)
        return {
            "rgb": frame.rgb,
            "depth": frame.depth[:, :, None],
            "semantic": semantic,
            "robot_state": state,
            "pose": np.array([pose.x, pose.y, pose.yaw], dtype=np.float32),
            "goal": self.task.goal_vector(self.categories),
        }

    def _info(self) -> dict[str, Any]:
        assert self.task is not None and self.layout is not None
        info: dict[str, Any] = {"scene": self.layout.apartment, "episode_seed": self.layout.seed, **self.task.summary()}
        info["categories"] = self.layout.categories
        return info

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        scene = options.get("scene") or self.scenes[int(self.np_random.integers(len(self.scenes)))]
        episode_seed = int(options.get("episode_seed", self.np_random.integers(2**31 - 1)))
        self.world = self._worlds.get(scene, self.robot_name)
        self.categories = self.world.catalog.categories
        self.layout = sample_episode(
            self.world.apartment,
            self.world.catalog,
            episode_seed,
            robot_radius=self.robot_spec.base_radius,
            mode=self.mode,
            num_objects=options.get("num_objects", self.num_objects),
            task=self.task_config,
        )
        self.world.apply_layout(self.layout)
        self.task = SearchTask.start(self.world, self.layout.shortest_path, self.task_config, training=self.mode == "train")
        self._collisions = []
        self._last_action[:] = 0.0
        self._executed[:] = 0.0
        obs = self._observation(collided=False)
        self.task.check_found()
        return obs, self._info()

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        if self.world is None or self.task is None:
            raise RuntimeError("call reset() before step()")
        action = np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)
        result = self.world.move_base(action)
        self.world.step_physics()
        self._last_action = action
        self._executed = np.zeros_like(action) if result.collided else action
        self._collisions.append(result.collided)
        newly = self.task.update(result.moved, result.collided)
        obs = self._observation(result.collided)
        newly += self.task.check_found()  # seeing it in this frame can complete a find
        cfg = self.task_config
        reward = cfg.reward_found * len(newly) + (cfg.reward_collision if result.collided else 0.0)
        terminated = self.task.success
        truncated = not terminated and self.task.out_of_time
        info = self._info()
        info["newly_found"] = [t.category for t in newly]
        return obs, float(reward), terminated, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            return self._last_rgb
        return None

    def close(self) -> None:
        self._worlds.close()
        self.world = None
