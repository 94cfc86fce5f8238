"""Local exploration (paper Sec. IV-B): a low-level policy drives the base for a few steps."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np
from pydantic import Field, field_validator

from himos_skills.errors import HimosError
from himos_skills.paths import resolve_data_path
from himos_skills.tree.registry import import_path
from himos_skills.skills.context import SkillContext
from himos_skills.skills.motion import tuck_before_moving
from himos_skills.skills.contract import Contract
from himos_skills.skills.outcome import FailureReason, RewardComponent
from himos_skills.skills.skill import Execution, Skill, SkillConfig, StepGenerator

EXPLORATION_PENALTY = -0.05  # per invocation, paper Sec. IV-C
DEFAULT_POLICY = "himos_skills.skills.policies.reactive_explorer:ReactiveExplorer"
LOCAL_STATE_SIZE = 6  # (v, w) executed, (v, w) commanded, collisions in the last ten steps, collision flag


@runtime_checkable
class LocalPolicy(Protocol):
    """What the local exploration skill needs of a policy."""

    def predict(self, observation: Mapping[str, np.ndarray]) -> Any: ...


def load_object(path: str) -> Any:
    """A policy from ``module:Name`` (imported, no eval; a class is instantiated) or from a
    trained checkpoint ``*.zip`` (relative paths: to the working directory, else to the
    repository root, where ``policies/`` lives)."""
    if path.endswith(".zip"):
        from himos_skills.learning.local_policy import LearnedLocalPolicy  # torch only when a learned policy is used

        return LearnedLocalPolicy.load(resolve_data_path(path))
    obj = import_path(path)
    return obj() if isinstance(obj, type) else obj


class LocalObservation(Mapping[str, np.ndarray]):
    """The local policy's observation, a read-only mapping whose map crops are made when read.

    Keys: ``fine_map`` (84x84x3), ``coarse_map`` (224x224x3), ``robot_state`` (6) and
    ``goal`` (6). A crop is cut from the map as it stands when the policy first reads it, so
    a policy that reads only one (the rule-based explorer reads the coarse map) does not pay
    for the other (issue #20); ``dict(observation)`` gives every entry, as a learned policy
    wants them.
    """

    def __init__(self, ctx: SkillContext, state: np.ndarray) -> None:
        self._ctx = ctx
        self._table = ctx.colour_table(hidden_instances=True)
        self._entries: dict[str, np.ndarray] = {"robot_state": state, "goal": ctx.task.goal_vector(ctx.world.catalog.categories)}

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in self._entries:
            if key == "fine_map":
                self._entries[key] = self._ctx.fine_map(table=self._table)
            elif key == "coarse_map":
                self._entries[key] = self._ctx.coarse_map(table=self._table)
            else:
                raise KeyError(key)
        return self._entries[key]

    def __iter__(self) -> Iterator[str]:
        return iter(LOCAL_OBSERVATION_KEYS)

    def __len__(self) -> int:
        return len(LOCAL_OBSERVATION_KEYS)


LOCAL_OBSERVATION_KEYS = ("fine_map", "coarse_map", "robot_state", "goal")


def local_observation(ctx: SkillContext) -> LocalObservation:
    """The local policy's observation: instance-unaware crops, robot state and goal.

    The state holds the differential part (v, w) of the base command on every robot, so one
    policy drives both shipped robots (the paper runs its Fetch policy on the HSR this way).
    """
    recent = sum(ctx.recent_collisions)
    collided = float(ctx.recent_collisions[-1]) if ctx.recent_collisions else 0.0
    command, action = ctx.last_command, ctx.last_action
    state = np.array([command[0], command[-1], action[0], action[-1], recent / 10.0, collided], dtype=np.float32)
    return LocalObservation(ctx, state)


def to_base_command(action: np.ndarray, action_dim: int) -> np.ndarray:
    """A policy's (v, w) drives an omnidirectional base as pure differential motion (v, 0, w),
    as the paper does on the HSR (supplementary Sec. D)."""
    if len(action) == 2 and action_dim == 3:
        return np.array([action[0], 0.0, action[1]], dtype=np.float32)
    if len(action) != action_dim:
        raise HimosError(f"the local policy returned {len(action)} values; the base takes {action_dim} (or 2 for (v, w))")
    return action


class LocalExploration(Skill):
    """Local exploration (paper Sec. IV-B): a low-level policy drives the base for a few steps.

    The policy sees the map as the paper's pretrained explorer does: doors and containers
    coloured as obstacles (an instance-unaware map), the fine 84x84 and coarse 224x224
    egocentric crops, the robot state and the goal vector. It runs 4 steps per invocation in
    training and 20 in evaluation, and each invocation costs -0.05.

    Any object with ``predict(observation) -> action`` works as the policy (an SB3 model's
    ``predict`` returning ``(action, state)`` does too); a ``reset()`` method, if it has one,
    is called at the start of every invocation. In a tree::

        - skill: local_exploration
          policy: himos_skills.skills.policies.reactive_explorer:ReactiveExplorer
          steps_train: 4
          steps_eval: 20
    """

    name = "local_exploration"
    contract = Contract(failures=(FailureReason.PRECONDITION, FailureReason.TIMEOUT))

    class Config(SkillConfig):
        policy: str | Any = Field(DEFAULT_POLICY, description="module:Name of the policy, a trained policy .zip, or a policy object")
        steps_train: int = Field(4, ge=1, description="steps per invocation in training")
        steps_eval: int = Field(20, ge=1, description="steps per invocation in evaluation")

        @field_validator("policy")
        @classmethod
        def _policy(cls, value: Any) -> Any:
            if isinstance(value, str) and ":" not in value and not value.endswith(".zip"):
                raise ValueError(f"policy must be 'module:Name', a trained policy .zip or an object with predict(); got '{value}'")
            return value

    @classmethod
    def check(cls, config: SkillConfig) -> None:
        """A ``module:Name`` policy must name an allowed class (imported, not instantiated);
        a checkpoint must exist and read as a local explorer's without unpickling (it is built
        only when the skill is)."""
        policy = getattr(config, "policy", None)
        if not isinstance(policy, str):
            return
        if policy.endswith(".zip"):
            if not resolve_data_path(policy).is_file():
                raise HimosError(f"the local exploration policy {policy} does not exist (looked in {resolve_data_path(policy)})")
            from himos_skills.learning.local_policy import LearnedLocalPolicy  # torch only when a learned policy is named

            LearnedLocalPolicy.check(resolve_data_path(policy))
            return
        import_path(policy)

    def __init__(self, **config: Any) -> None:
        super().__init__(**config)
        policy = self.config.policy
        self.policy: LocalPolicy = load_object(policy) if isinstance(policy, str) else policy
        if not isinstance(self.policy, LocalPolicy):
            raise HimosError(f"skill '{self.name}': the policy {policy!r} has no predict(observation) method")

    def execute(self, ctx: SkillContext, args: dict[str, Any]) -> StepGenerator:
        ctx.reward(RewardComponent.EXPLORATION, EXPLORATION_PENALTY)
        reset = getattr(self.policy, "reset", None)
        if callable(reset):  # a stateful policy starts each invocation fresh: episodes stay independent
            reset()
        steps = self.config.steps_train if ctx.mode == "train" else self.config.steps_eval
        tucked = yield from tuck_before_moving(ctx)  # a physical opening may have left the arm out
        if tucked.status.value != "success":
            return tucked
        for i in range(steps):
            if ctx.steps_left == 0:
                return Execution.failure(FailureReason.TIMEOUT, f"the episode ran out of steps after {i} of {steps}")
            action = self.policy.predict(local_observation(ctx))
            if isinstance(action, tuple):  # SB3: (action, state)
                action = action[0]
            ctx.drive(to_base_command(np.asarray(action, dtype=np.float32).reshape(-1), ctx.world.robot.spec.action_dim))
            yield
            if ctx.task.success:
                break
        return Execution.success()
