"""The learned HIMOS selector (paper Sec. IV-C): a trained MaskablePPO policy as a tree backend.

The policy ``himos train selector`` writes (an :class:`~himos_skills.learning.adaptive_discount.AdaptiveMaskablePPO`
checkpoint) chooses among the valid actions of a selector node. It sees exactly what it saw
in ``himos/HighLevel-v0``: the observation is built by the same
:class:`~himos_skills.envs.high_level_observation.HighLevelObservation`, at the map size the
checkpoint was trained with, with the backend's own history of the actions it chose.

The checkpoint is loaded and checked when the backend is built, i.e. when the tree is loaded
(``himos tree check`` checks it without building it, and reports a missing or foreign file
with the tree's file, line and key),
and kept once per file and device in this process, so every tree and episode of one process
shares one copy. Torch and SB3 are imported only then: naming another backend never pays for
them. Nothing in the file is unpickled (:mod:`~himos_skills.learning.checkpoint`): a crafted
zip is refused, naming the file and the entry, before any of it runs. A ``device`` this
machine lacks (``cuda:7`` on a CPU-only host) is refused with the devices it has.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field, field_validator

from himos_skills.envs.high_level_observation import HighLevelObservation, has_instance_features, map_size_of
from himos_skills.errors import HimosError
from himos_skills.paths import data_path_candidates
from himos_skills.selectors.actions import FIRST_INSTANCE_ACTION, NUM_ACTIONS, ActionSet, describe
from himos_skills.selectors.backend import SelectorBackend, SelectorConfig
from himos_skills.selectors.no_path_memory import NoPathMemory
from himos_skills.skills.context import SkillContext
from himos_skills.skills.outcome import FailureReason, SkillOutcome

SHIPPED_POLICY = "policies/himos_selector_dagger/policy.zip"  # the main tree's selector (trees/himos.yaml)
POLICY_FILE = "policy.zip"  # the checkpoint a policy folder holds, when it has no 'latest' pointer
LATEST = "latest"  # himos train selector's pointer to its newest checkpoint (learning/train_selector.py)
EXPECTED = (
    "an SB3 checkpoint .zip of the HIMOS selector (what 'himos train selector' writes), "
    f"or a folder holding one with a '{LATEST}' pointer or a {POLICY_FILE}"
)

_MODELS: dict[tuple[str, int, int, str], Any] = {}  # (file, mtime_ns, size, device) -> loaded model


def resolve_policy_path(policy: str) -> Path:
    """The checkpoint file ``policy`` names.

    A relative path is looked up as every data file is (:func:`~himos_skills.paths.data_path_candidates`:
    the working directory first, then the repository root, where ``policies/`` ships). A
    folder stands for the checkpoint its ``latest`` pointer names (a training run's folder),
    else its ``policy.zip``.
    """
    candidates = data_path_candidates(policy)
    found = next((c for c in candidates if c.exists()), None)
    if found is None:
        tried = ", ".join(str(c) for c in candidates)
        raise HimosError(f"learned selector: policy '{policy}' not found (looked for {tried}); expected {EXPECTED}")
    if found.is_dir():
        pointer = found / LATEST
        if pointer.is_file():
            target = found / pointer.read_text().strip()
            if not target.is_file():
                raise HimosError(f"learned selector: {pointer} names {target.name}, which does not exist; expected it to name a checkpoint in {found}")
            found = target
        elif (found / POLICY_FILE).is_file():
            found = found / POLICY_FILE
        else:
            raise HimosError(f"learned selector: folder {found} holds neither a '{LATEST}' pointer nor a {POLICY_FILE}; expected {EXPECTED}")
    return found.resolve()


def load_selector_policy(path: Path, device: str = "cpu") -> Any:
    """The AdaptiveMaskablePPO in checkpoint ``path``, loaded once per file version and device.

    Read without unpickling anything the file holds (:func:`~himos_skills.learning.checkpoint.load_model`):
    a tree may name a checkpoint from anywhere. Checked to
    be a selector: a maskable policy, the 12 high-level actions and the selector's observation
    keys and shapes; anything else raises a HimosError naming the file.
    """
    stat = path.stat()
    key = (str(path), stat.st_mtime_ns, stat.st_size, device)
    if key in _MODELS:
        return _MODELS[key]
    try:
        from himos_skills.learning.adaptive_discount import AdaptiveMaskablePPO
        from himos_skills.learning.checkpoint import CheckpointError, load_model
    except ImportError as exc:
        raise HimosError(f"the learned selector needs stable-baselines3, sb3-contrib and torch (the project's dependencies): {exc}") from None
    try:
        model = load_model(path, AdaptiveMaskablePPO, device=device)
    except CheckpointError as exc:
        raise HimosError(f"learned selector: {exc}; expected {EXPECTED}") from None
    _check_selector(path, type(model.policy), model.action_space, model.observation_space)
    _MODELS[key] = model
    return model


def check_selector_policy(path: Path) -> None:
    """What ``himos tree check`` runs for the learned backend: :func:`load_selector_policy`'s
    checks on the checkpoint's plain description and weights, building nothing."""
    try:
        from stable_baselines3.common.policies import BasePolicy

        from himos_skills.learning.adaptive_discount import AdaptiveMaskablePPO
        from himos_skills.learning.checkpoint import CheckpointError, check_checkpoint
    except ImportError as exc:
        raise HimosError(f"the learned selector needs stable-baselines3, sb3-contrib and torch (the project's dependencies): {exc}") from None
    try:
        checkpoint = check_checkpoint(path, AdaptiveMaskablePPO)
    except CheckpointError as exc:
        raise HimosError(f"learned selector: {exc}; expected {EXPECTED}") from None
    policy_class = checkpoint.class_of("policy_class", BasePolicy)
    _check_selector(path, policy_class, checkpoint.space("action_space"), checkpoint.space("observation_space"))


def _check_selector(path: Path, policy_class: type, action_space: Any, observation_space: Any) -> None:
    """A selector checkpoint: a maskable policy, the 12 high-level actions, the selector's observation."""
    from gymnasium import spaces
    from sb3_contrib.common.maskable.policies import MaskableActorCriticPolicy

    if not issubclass(policy_class, MaskableActorCriticPolicy):
        raise HimosError(f"learned selector: {path} holds a {policy_class.__name__}, not a maskable policy; expected {EXPECTED}")
    if not (isinstance(action_space, spaces.Discrete) and action_space.n == NUM_ACTIONS):
        raise HimosError(f"learned selector: {path} has action space {action_space}; a selector's is Discrete({NUM_ACTIONS})")
    try:
        map_size_of(observation_space)
    except ValueError as exc:
        raise HimosError(f"learned selector: {path} is not a selector checkpoint: {exc}") from None


def available_devices() -> list[str]:
    """The torch devices this machine has: cpu, and cuda, cuda:0 ... where there are GPUs, mps on Apple silicon."""
    import torch as th

    found = ["cpu"]
    if th.cuda.is_available():
        found += ["cuda", *(f"cuda:{i}" for i in range(th.cuda.device_count()))]
    if getattr(th.backends, "mps", None) is not None and th.backends.mps.is_available():
        found.append("mps")
    return found


class LearnedSelector(SelectorBackend):
    """The trained HIMOS selector: a MaskablePPO policy chooses among the valid actions.

    The observation is the one ``himos/HighLevel-v0`` gives (coarse map at the checkpoint's
    map size, goal, valid actions, robot state with the last 16 chosen actions); the policy is
    given the node's valid-action mask, so it only ever chooses a valid action (``masking:
    false``, the paper's "w/o IAM" ablation: it is not, and the node spends one idle step on
    an invalid choice, as ``himos/HighLevel-v0`` does in training).
    ``deterministic: false`` samples from the masked action distribution with a seed drawn
    from the episode's generator, so a sampled episode is reproducible too.

    The policy should have been trained with the skills the tree gives it: the same
    ``frontier_exploration`` strategy and the same ``local_exploration`` policy (the card
    next to a checkpoint says which).

    In a tree::

        selector_node:
          name: decide
          backend: learned
          config: {policy: policies/himos_selector_dagger/policy.zip, deterministic: true, device: cpu}
          actions: ...
    """

    name = "learned"

    class Config(SelectorConfig):
        policy: str = Field(
            SHIPPED_POLICY,
            description="checkpoint .zip, or a folder with a 'latest' pointer or a policy.zip; relative to the data root, else the working directory",
        )
        deterministic: bool = Field(True, description="take the most probable valid action (false: sample it, seeded per episode)")
        device: str = Field("cpu", description="torch device the policy runs on: cpu, auto (a GPU if there is one), cuda, cuda:N, mps")
        remember_no_path: bool = Field(
            True, description="mask an instance whose path planning failed until another door opens, as Greedy and SGoLAM+ do"
        )
        skip_idle_repeats: bool = Field(
            True,
            description="mask an action whose last run took no step until some action takes one (it changed nothing, so running "
            "it again cannot either; an argmax policy would choose it until the episode stalls)",
        )
        masking: bool = Field(
            True,
            description="give the policy the valid-action mask (false: the 'without masking' ablation; the policy chooses among all "
            "actions and an invalid choice wastes a step, as in its training)",
        )

        @field_validator("device")
        @classmethod
        def _device_exists(cls, value: str) -> str:
            """A device this machine lacks is a load-time error, not a crash at the first decision."""
            if value in ("cpu", "auto"):  # always there: no torch import for the common case
                return value
            available = available_devices()
            if value not in available:
                raise ValueError(f"device '{value}' is not available on this machine; available: {', '.join(['auto', *available])}")
            return value

    @classmethod
    def check(cls, config: SelectorConfig) -> None:
        """The checkpoint exists and is a selector's, read without unpickling or building it."""
        assert isinstance(config, cls.Config)
        check_selector_policy(resolve_policy_path(config.policy))

    def __init__(self, **config: Any) -> None:
        super().__init__(**config)
        self.path = resolve_policy_path(self.config.policy)
        self.model = load_selector_policy(self.path, self.config.device)
        space = self.model.observation_space
        self.observation = HighLevelObservation(map_size_of(space), has_instance_features(space))
        self._invalid_run: set[bytes] = set()  # (action, observation) digests of the invalid choices since the last valid one
        self._repeats = False
        self._idle: set[int] = set()  # valid actions that took no step since the last step

    @property
    def chooses_invalid(self) -> bool:
        return not self.config.masking

    @property
    def repeats_forever(self) -> bool:
        return self._repeats

    def reset(self, ctx: SkillContext, actions: ActionSet, rng: np.random.Generator) -> None:
        super().reset(ctx, actions, rng)
        self.observation.reset()
        self._ctx = ctx
        self._invalid_run = set()
        self._repeats = False
        self._no_path = NoPathMemory(ctx)
        self._idle = set()

    def _considered(self, ctx: SkillContext, mask: np.ndarray) -> np.ndarray:
        """The node's mask less the instances known to have no path (cleared when a door opens)
        and less the actions that just took no step (cleared when one takes a step).

        A failed plan costs no step and changes nothing, so a policy that chose such an object
        once would choose it again: with argmax, for ever (the episode stalls). The rule-based
        selectors keep the same memory. Any skill run that took no step changed nothing
        either, as a navigation to where the robot already stands as close as it can (an argmax
        policy chose one 50 times in a row on a validation episode, which then stalled). In
        training each such choice costs an idle step, so there it only wastes time.
        Nothing is removed if that would leave no valid action."""
        self._no_path.refresh(ctx)
        reduced = np.array(mask, dtype=bool)
        if self.config.remember_no_path and self._no_path:
            for slot, mapped in enumerate(ctx.registry.slots):
                if mapped is not None and mapped.label in self._no_path:
                    reduced[FIRST_INSTANCE_ACTION + slot] = False
        if self.config.skip_idle_repeats:
            reduced[sorted(self._idle)] = False
        return reduced if reduced.any() else np.asarray(mask, dtype=bool)

    def observe(self, action: int, outcome: SkillOutcome) -> None:
        if outcome.duration == 0:
            self._idle.add(action)
        else:
            self._idle.clear()
        if action >= FIRST_INSTANCE_ACTION and outcome.reason == FailureReason.PLANNING:
            mapped = self._ctx.instance(action - FIRST_INSTANCE_ACTION)
            if mapped is not None:
                self._no_path.remember(mapped.label)

    def observe_now(self, ctx: SkillContext, mask: np.ndarray) -> dict[str, np.ndarray]:
        """The observation the policy would decide on now (the env's, for the same state)."""
        return self.observation.build(ctx, mask)

    def select(self, ctx: SkillContext, actions: ActionSet, mask: np.ndarray) -> int:
        mask = self._considered(ctx, mask)
        obs = self.observe_now(ctx, mask)
        # without masking (an ablation) the policy sees the valid actions but may pick any, as in its training env
        offered = np.asarray(mask, dtype=bool) if self.config.masking else np.ones(len(mask), dtype=bool)
        action = self._predict(obs, offered)
        if not 0 <= action < len(mask) or not offered[action]:
            raise HimosError(
                f"learned selector ({self.path}) chose {describe(action)} (action {action}), which the valid-action mask forbids; "
                "a MaskablePPO policy given the mask never does, so the checkpoint or sb3-contrib is not what this backend expects"
            )
        self._note_invalid(action, obs, mask)
        self.observation.record(action)  # as the env records a chosen action, before it runs
        return action

    def _note_invalid(self, action: int, obs: dict[str, np.ndarray], mask: np.ndarray) -> None:
        """Whether this invalid choice closes a cycle: the same action on an observation (map,
        robot state, history of choices) identical to one earlier in the current run of
        invalid choices. Only idle steps pass between them, so argmax goes round that cycle
        until the step limit (a cycle of one: the same choice again and again)."""
        if mask[action]:
            self._invalid_run.clear()
            self._repeats = False
            return
        digest = hashlib.sha256(repr(action).encode())
        for key in sorted(obs):
            digest.update(key.encode())
            digest.update(np.ascontiguousarray(obs[key]).tobytes())
        seen = digest.digest()
        self._repeats = self.config.deterministic and seen in self._invalid_run
        self._invalid_run.add(seen)

    def _predict(self, obs: dict[str, np.ndarray], mask: np.ndarray) -> int:
        if self.config.deterministic:
            action, _ = self.model.predict(obs, action_masks=mask, deterministic=True)
            return int(action)
        import torch as th

        # SB3 samples with torch's global generator: fork it and seed it from the episode's own
        # generator, so a sampled episode is reproducible and nothing else's draws are disturbed
        device = self.model.device
        with th.random.fork_rng(devices=[device.index or 0] if device.type == "cuda" else []):
            th.manual_seed(int(self.rng.integers(2**63 - 1)))
            action, _ = self.model.predict(obs, action_masks=mask, deterministic=False)
        return int(action)
