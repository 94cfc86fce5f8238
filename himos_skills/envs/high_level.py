"""``himos/HighLevel-v0``: the selector's SMDP, one step per high-level decision.

What the HIMOS policy learns on (paper Sec. IV-C): 12 discrete actions (local exploration,
frontier exploration, ten instance slots); the observation is the coarse egocentric map,
the goal vector, the valid-action vector and a 22-d robot state; the reward of a step is the
sum of the rewards collected while the chosen skill ran, and ``info["duration"]`` is the
skill's duration in low-level steps, for adaptive discounting. The valid-action mask comes
from the skills' preconditions, through ``action_masks()`` as sb3-contrib's MaskablePPO
expects. Without masking (an ablation) an invalid choice costs -2.5 and one idle step.

The observation is built by :class:`~himos_skills.envs.high_level_observation.HighLevelObservation`,
which the ``learned`` selector backend uses too, so a trained policy sees in a tree exactly
what it saw here.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from himos_skills.envs.high_level_observation import HISTORY, NUM_CATEGORIES, ROBOT_STATE_SIZE, HighLevelObservation  # noqa: F401 - the constants stay importable from here
from himos_skills.mapping.config import Frames, MapConfig
from himos_skills.mapping.frontiers import DEFAULT_STRATEGY, Strategy
from himos_skills.selectors.actions import NUM_ACTIONS, ActionSet
from himos_skills.sim.apartment import Split, resolve_scenes
from himos_skills.sim.episode import sample_episode
from himos_skills.sim.world_cache import WorldCache
from himos_skills.skills.builtin import FrontierExploration, LocalExploration, NavigateToInstance, OpenInstance
from himos_skills.skills.builtin.local_exploration import DEFAULT_POLICY as DEFAULT_LOCAL_POLICY
from himos_skills.skills.context import SkillContext
from himos_skills.skills.outcome import INVALID_ACTION_PENALTY, RewardComponent, SkillOutcome
from himos_skills.task.config import TaskConfig


def default_actions(
    mode: str,
    no_frontier: bool = False,
    no_local: bool = False,
    frontier_strategy: Strategy = DEFAULT_STRATEGY,
    local_policy: str = DEFAULT_LOCAL_POLICY,
    local_steps: int | None = None,
) -> ActionSet:
    """The paper's subpolicies, or an ablation without one of them; ``local_policy`` is the
    frozen policy the local exploration skill runs (``module:Name`` or a policy file), and
    ``local_steps`` its steps per call in either mode (None: the skill's 4 in training, 20 in
    evaluation, as the paper)."""
    steps = {} if local_steps is None else {"steps_train": local_steps, "steps_eval": local_steps}
    return ActionSet(
        local_exploration=None if no_local else LocalExploration(policy=local_policy, **steps),
        frontier_exploration=None if no_frontier else FrontierExploration(strategy=frontier_strategy),
        navigate=NavigateToInstance(),
        open=OpenInstance(),
    )


class HighLevelEnv(gym.Env):
    """One step = one selector decision, run to completion."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(
        self,
        scenes: str | list[str] | None = None,
        split: Split = "seen",
        robot: str = "tiago",
        mode: Literal["train", "eval"] = "train",
        num_objects: int | None = None,
        actions: ActionSet | None = None,
        masking: bool = True,
        map_size: int = MapConfig().coarse_size,
        no_frontier: bool = False,
        no_local: bool = False,
        frontier_strategy: Strategy = DEFAULT_STRATEGY,
        local_policy: str = DEFAULT_LOCAL_POLICY,
        local_steps: int | None = None,
        instance_features: bool = False,
        frames: Frames = MapConfig().frames,
        task_config: TaskConfig = TaskConfig(),
        render_mode: str | None = None,
    ) -> None:
        self.scenes = resolve_scenes(scenes, split)
        self.robot = robot
        self.mode = mode
        self.num_objects = num_objects
        self.actions = actions or default_actions(mode, no_frontier, no_local, frontier_strategy, local_policy, local_steps)
        self.masking = masking
        self.map_size = map_size
        self.task_config = task_config
        self.map_config = dataclasses.replace(MapConfig(), frames=frames)
        self.render_mode = render_mode
        self.worlds = WorldCache()
        self.ctx: SkillContext | None = None
        self._observer = HighLevelObservation(map_size, instance_features)  # shared with the learned selector backend
        self._mask = np.zeros(NUM_ACTIONS, dtype=bool)
        self.last_outcome: SkillOutcome | None = None  # of the last step's skill (None: an invalid choice)
        self.action_space = spaces.Discrete(NUM_ACTIONS)
        self.observation_space = self._observer.space

    # ------------------------------------------------------------------ observation
    def _observation(self) -> dict[str, np.ndarray]:
        ctx = self.ctx
        assert ctx is not None
        ctx.prepare_decision()  # slots recycled, frontier drawn on the map
        self._mask = self.actions.mask(ctx)
        return self._observer.build(ctx, self._mask)

    def valid_actions(self) -> np.ndarray:
        """The actions whose preconditions hold now, whatever the masking ablation shows the policy."""
        return self._mask.copy()

    def action_masks(self) -> np.ndarray:
        """The valid actions now (sb3-contrib MaskablePPO); all True in the no-masking ablation."""
        return self._mask.copy() if self.masking else np.ones(NUM_ACTIONS, dtype=bool)

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        scene = options.get("scene") or self.scenes[int(self.np_random.integers(len(self.scenes)))]
        episode_seed = int(options.get("episode_seed", self.np_random.integers(2**31 - 1)))
        world = self.worlds.get(scene, self.robot)
        layout = sample_episode(
            world.apartment, world.catalog, episode_seed, world.robot.spec.base_radius, mode=self.mode, num_objects=options.get("num_objects", self.num_objects), task=self.task_config
        )
        self.ctx = SkillContext.start(world, layout, mode=self.mode, seed=episode_seed, task_config=self.task_config, map_config=self.map_config)
        self.actions.prepare(self.ctx)
        self._observer.reset()
        obs = self._observation()
        return obs, {"scene": scene, "episode_seed": episode_seed, "categories": layout.categories}

    def step(self, action: int) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        ctx = self.ctx
        if ctx is None:
            raise RuntimeError("call reset() before step()")
        action = int(action)
        self._observer.record(action)
        info: dict[str, Any] = {"action": action}
        self.last_outcome = None
        if not self._mask[action]:
            ctx.wait()  # nothing runs; time passes so an episode always ends
            reward = INVALID_ACTION_PENALTY + 0.0
            info.update(duration=1, skill=None, status="invalid", rewards={RewardComponent.INVALID_ACTION.value: INVALID_ACTION_PENALTY})
        else:
            invocation = self.actions.invocation(ctx, action)
            assert invocation is not None
            outcome = invocation.skill.run(ctx, **invocation.arguments)
            self.last_outcome = outcome
            if outcome.duration == 0 and ctx.steps_left > 0:
                ctx.wait()  # a decision always costs a step, so a policy cannot stall the episode
            reward = outcome.reward
            info.update(
                duration=max(1, outcome.duration),
                skill=invocation.label,
                status=outcome.status.value,
                reason=outcome.reason.value if outcome.reason else None,
                rewards={k.value: v for k, v in outcome.rewards.items()},
                found=outcome.found,
            )
        obs = self._observation()
        # success, or no action left at all (nothing can follow: a true end, valued 0);
        # the step limit is a truncation (the state itself could go on)
        terminated = ctx.task.success or not self._mask.any()
        truncated = not terminated and ctx.steps_left == 0
        if terminated or truncated:
            info.update(ctx.task.summary())
        return obs, float(reward), terminated, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array" and self.ctx is not None:
            return self.ctx.map_rgb(robot=True)[::-1]
        return None

    def close(self) -> None:
        self.worlds.close()
        self.ctx = None
