"""``himos/LocalSearch-v0``: the task the local exploration policy is pretrained on.

Paper Sec. IV-B: the local explorer of Schmalstieg et al. (2022) is pretrained on plain
multi-object search "with open doors in the scenes" and a collision penalty of -0.15, then
frozen. So here every unlocked door starts open, no container is placed, and only the
categories that stand in the open are drawn. The observation is exactly what the local
exploration skill shows the policy (:func:`local_observation`: instance-unaware fine and
coarse map crops, a 6-d differential robot state, the goal vector), plus one training label
the policy must not read as an input: ``nearest_target_direction``, the bin (12 bins of 30
degrees, 0 = straight ahead, counter-clockwise) of the direction to the nearest target not
yet found, for the auxiliary head (paper Sec. IV-B, authors: cross-entropy weight 0.1).

Actions are (v, w) in [-1, 1]; an omnidirectional base drives them as differential motion,
as the paper does on the HSR (supplementary Sec. D).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Literal, get_args

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from himos_skills.mapping.config import MapConfig
from himos_skills.sim.apartment import Split, resolve_scenes
from himos_skills.sim.episode import EpisodeLayout, sample_episode
from himos_skills.sim.world_cache import WorldCache
from himos_skills.skills.builtin.local_exploration import LOCAL_STATE_SIZE, local_observation, to_base_command
from himos_skills.skills.context import SkillContext
from himos_skills.task.config import TaskConfig

DIRECTION_BINS = 12  # authors' code: the auxiliary head classifies the direction into 12 bins
DIRECTION_KEY = "nearest_target_direction"
COLLISION_PENALTY = -0.15  # Sec. IV-B: "adapt the collision penalty from -0.1 to -0.15"
# ours: a dense reward per square metre newly mapped, so that a 2-core CPU budget of some
# 10^5 steps still teaches exploring (the sparse +10 per find alone is rarely met early on)
EXPLORED_REWARD_PER_M2 = 0.05
MAX_LAYOUT_TRIES = 20  # seeds tried until a layout has a target standing in the open
# which frontier point the crops show: none (the first recipes), or the one the DAgger expert
# heads for (the nearest, as privileged_expert.expert_frontier chooses it); a tree's crops
# show its frontier skill's point (docs/local_exploration.md)
DrawnFrontier = Literal["none", "nearest"]
DRAWN_FRONTIERS: tuple[str, ...] = get_args(DrawnFrontier)


def direction_bin(dx: float, dy: float, yaw: float) -> int:
    """The 30-degree bin of the direction (dx, dy) seen from a robot heading ``yaw``.

    Bin 0 is centred straight ahead; bins go counter-clockwise (to the robot's left).
    """
    relative = (math.atan2(dy, dx) - yaw) % (2 * math.pi)
    width = 2 * math.pi / DIRECTION_BINS
    return int(((relative + width / 2) // width) % DIRECTION_BINS)


def open_targets_only(layout: EpisodeLayout) -> EpisodeLayout:
    """The layout without containers and without the targets they hid."""
    targets = [t for t in layout.targets if t.container is None]
    goals = [g for t, g in zip(layout.targets, layout.goal_points) if t.container is None]
    return dataclasses.replace(layout, containers=[], targets=targets, goal_points=goals, shortest_path=math.inf)


class LocalSearchEnv(gym.Env):
    """Multi-object search with open doors and no containers, one low-level step per step."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenes: str | list[str] | None = None,
        split: Split = "seen",
        robot: str = "tiago",
        num_objects: int | None = None,
        max_steps: int | None = None,
        collision_penalty: float = COLLISION_PENALTY,
        explored_reward: float = EXPLORED_REWARD_PER_M2,
        task_config: TaskConfig = TaskConfig(),
        map_config: MapConfig = MapConfig(),
        render_mode: str | None = None,
        frontier: DrawnFrontier = "none",
    ) -> None:
        self.scenes = resolve_scenes(scenes, split)
        self.robot = robot
        self.num_objects = num_objects
        self.task_config = task_config if max_steps is None else dataclasses.replace(task_config, train_max_steps=max_steps)
        self.map_config = map_config
        self.collision_penalty = collision_penalty
        self.explored_reward = explored_reward
        self.render_mode = render_mode
        if frontier not in DRAWN_FRONTIERS:
            raise ValueError(f"frontier must be one of {', '.join(DRAWN_FRONTIERS)}; got {frontier!r}")
        self.frontier = frontier
        self.worlds = WorldCache()
        self.ctx: SkillContext | None = None
        self._explored_cells = 0
        fine, coarse = map_config.fine_size, map_config.coarse_size
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = spaces.Dict(
            {
                "fine_map": spaces.Box(0, 255, shape=(fine, fine, 3), dtype=np.uint8),
                "coarse_map": spaces.Box(0, 255, shape=(coarse, coarse, 3), dtype=np.uint8),
                "robot_state": spaces.Box(-1.0, 1.0, shape=(LOCAL_STATE_SIZE,), dtype=np.float32),
                "goal": spaces.Box(0.0, 1.0, shape=(6,), dtype=np.float32),
                DIRECTION_KEY: spaces.Box(0.0, DIRECTION_BINS - 1, shape=(1,), dtype=np.float32),
            }
        )

    # ------------------------------------------------------------------ helpers
    def _nearest_direction(self) -> int:
        ctx = self.ctx
        assert ctx is not None
        pose = ctx.pose
        left = [(t.x, t.y) for t, status in zip(ctx.layout.targets, ctx.task.targets) if not status.found]
        if not left:
            return 0  # the episode is over; the label is never trained on
        x, y = min(left, key=lambda p: math.hypot(p[0] - pose.x, p[1] - pose.y))
        return direction_bin(x - pose.x, y - pose.y, pose.yaw)

    def _observation(self) -> dict[str, np.ndarray]:
        assert self.ctx is not None
        if self.frontier == "nearest":  # drawn on the crops, as a tree draws its frontier skill's point
            from himos_skills.learning.privileged_expert import expert_frontier

            self.ctx.frontier = expert_frontier(self.ctx)
        obs = dict(local_observation(self.ctx))  # every entry, and room for the label
        obs[DIRECTION_KEY] = np.array([self._nearest_direction()], dtype=np.float32)
        return obs

    def _explored(self) -> int:
        assert self.ctx is not None
        return int(np.count_nonzero(self.ctx.semantic_map.explored))

    def _layout(self, world: Any, seed: int, num_objects: int | None) -> EpisodeLayout:
        for attempt in range(MAX_LAYOUT_TRIES):
            layout = open_targets_only(
                sample_episode(world.apartment, world.catalog, seed + attempt, world.robot.spec.base_radius, mode="train", num_objects=num_objects, task=self.task_config)
            )
            if layout.targets:
                return layout
        raise RuntimeError(f"apartment '{world.apartment.name}': no layout with a target in the open after {MAX_LAYOUT_TRIES} seeds from {seed}")

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        scene = options.get("scene") or self.scenes[int(self.np_random.integers(len(self.scenes)))]
        episode_seed = int(options.get("episode_seed", self.np_random.integers(2**31 - 1 - MAX_LAYOUT_TRIES)))
        world = self.worlds.get(scene, self.robot)
        layout = self._layout(world, episode_seed, options.get("num_objects", self.num_objects))
        self.ctx = SkillContext.start(world, layout, mode="train", seed=episode_seed, task_config=self.task_config, map_config=self.map_config, doors_open=True)
        self._explored_cells = self._explored()
        return self._observation(), {"scene": scene, "episode_seed": layout.seed, "categories": layout.categories}

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        ctx = self.ctx
        if ctx is None:
            raise RuntimeError("call reset() before step()")
        action = np.clip(np.asarray(action, dtype=np.float32).reshape(-1), -1.0, 1.0)
        found_before = sum(t.found for t in ctx.task.targets)
        result = ctx.drive(to_base_command(action, ctx.world.robot.spec.action_dim))
        found = sum(t.found for t in ctx.task.targets) - found_before
        explored = self._explored()
        cell_area = self.map_config.resolution**2
        explored_m2 = (explored - self._explored_cells) * cell_area
        self._explored_cells = explored
        reward = self.task_config.reward_found * found + (self.collision_penalty if result.collided else 0.0) + self.explored_reward * explored_m2
        terminated = ctx.task.success
        truncated = not terminated and ctx.steps_left == 0
        info: dict[str, Any] = {"newly_found": found, "collided": bool(result.collided), "explored_m2": explored_m2}
        if terminated or truncated:  # no SPL: this task's layouts carry no shortest path
            task = ctx.task
            info.update(success=task.success, steps=task.steps, path_length=task.path_length, collisions=task.collisions, targets=len(task.targets), found=sum(t.found for t in task.targets))
        return self._observation(), float(reward), terminated, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array" and self.ctx is not None:
            return self.ctx.map_rgb(robot=True)[::-1]
        return None

    def close(self) -> None:
        self.worlds.close()
        self.ctx = None
