"""The learned local exploration policy: encoders, the auxiliary direction head, PPO, loading.

Paper Sec. IV-B and supplementary Fig. "networks" (after Schmalstieg et al. 2022): the fine
84x84 map goes through the three-layer CNN (32, 64, 64 channels, strides 4, 2, 1) to 128
features, the coarse map through a second encoder to 256 (a ResNet-18 in the paper; here the
same small CNN on the coarse map average-pooled by 2, which a 2-core CPU can train), both
concatenated with the robot state and the goal vector. An auxiliary head predicts, from these
features, the direction of the nearest target (12 bins, cross-entropy weight 0.1) and its
prediction is fed to the actor and critic with the features, as the paper's
"communicates this prediction to a reinforcement learning agent". Actor and critic are the
paper's two 64-unit layers; the policy is Gaussian over (v, w).

The auxiliary loss is trained jointly with PPO's loss: :class:`DirectionAwarePolicy` adds
``weight * cross_entropy`` into the loss SB3's ``PPO.train`` minimises by returning, from
``evaluate_actions``, the entropy less ``weight / ent_coef * cross_entropy`` (PPO's loss has
``ent_coef * -mean(entropy)``, so the sum gains exactly ``weight * cross_entropy``). This
keeps SB3's own, tested update loop instead of a copy of it; the price is that SB3's logged
``train/entropy_loss`` includes the term, so :class:`DirectionAwarePPO` logs the plain
cross-entropy and the direction accuracy on their own.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.policies import MultiInputActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn
from torch.nn import functional as F

from himos_skills.envs.local_search import DIRECTION_BINS, DIRECTION_KEY
from himos_skills.errors import HimosError
from himos_skills.learning.checkpoint import CheckpointError, PlainCheckpoint, check_checkpoint, load_model
from himos_skills.learning.encoders import small_cnn

FINE_FEATURES = 128  # Supp. "Network architectures": the fine map becomes 128 features
COARSE_FEATURES = 256  # Supp.: the coarse map becomes 256 features
COARSE_POOL = 2  # ours: 224x224 average-pooled to 112x112 for the CPU
AUX_WEIGHT = 0.1  # authors' code: cross-entropy weight of the direction head
INPUT_VECTORS = ("robot_state", "goal")
# robot_state's (v, w) executed and commanded (local_observation): the first four of the inputs.
# A policy fitted to an expert's smooth commands learns to repeat its last command (they agree
# within 0.27 of the expert's next one, against 0.49 for the mean command): driving itself it
# then repeats its own mistakes ("copycat"); read_velocities=False hides them
VELOCITY_ENTRIES = (0, 1, 2, 3)


class LocalExplorerExtractor(BaseFeaturesExtractor):
    """Fine and coarse map encoders, robot state and goal, plus the direction head's softmax.

    ``nearest_target_direction`` in the observation is the head's training label and is never
    an input. The head's logits of the last forward pass stay in ``direction_logits`` for the
    auxiliary loss.
    """

    def __init__(self, observation_space: gym.spaces.Dict, coarse_pool: int = COARSE_POOL, read_velocities: bool = True) -> None:
        spaces = observation_space.spaces
        fine_shape, coarse_shape = spaces["fine_map"].shape, spaces["coarse_map"].shape
        assert fine_shape is not None and coarse_shape is not None
        vector_size = sum(int(spaces[k].shape[0]) for k in INPUT_VECTORS)  # type: ignore[index]
        trunk = FINE_FEATURES + COARSE_FEATURES + vector_size
        super().__init__(observation_space, trunk + DIRECTION_BINS)
        self.fine_channels_last = fine_shape[-1] == 3
        self.coarse_channels_last = coarse_shape[-1] == 3
        fine_hw = fine_shape[:2] if self.fine_channels_last else fine_shape[1:]
        coarse_hw = coarse_shape[:2] if self.coarse_channels_last else coarse_shape[1:]
        self.coarse_pool = coarse_pool
        self.fine_encoder = small_cnn(3, int(fine_hw[0]), int(fine_hw[1]), FINE_FEATURES)
        self.coarse_encoder = small_cnn(3, int(coarse_hw[0]) // coarse_pool, int(coarse_hw[1]) // coarse_pool, COARSE_FEATURES)
        self.direction_head = nn.Linear(trunk, DIRECTION_BINS)
        self.direction_logits: th.Tensor | None = None
        # read_velocities=False: the robot state's (v, w) entries, executed and commanded, read
        # as zero; what is left of the state are the collision cues. A plain tensor, not a
        # buffer: checkpoints written before this option load unchanged
        self.read_velocities = read_velocities
        mask = th.ones(vector_size)
        if not read_velocities:
            mask[list(VELOCITY_ENTRIES)] = 0.0
        self.vector_mask = mask

    @staticmethod
    def _image(tensor: th.Tensor, channels_last: bool) -> th.Tensor:
        image = tensor.float()
        return image.permute(0, 3, 1, 2) if channels_last else image  # SB3 already scaled uint8 to [0, 1]

    def forward(self, observations: dict[str, th.Tensor]) -> th.Tensor:
        fine = self._image(observations["fine_map"], self.fine_channels_last)
        coarse = self._image(observations["coarse_map"], self.coarse_channels_last)
        if self.coarse_pool > 1:
            coarse = F.avg_pool2d(coarse, self.coarse_pool)
        return self.features(fine, coarse, th.cat([observations[k].float().flatten(1) for k in INPUT_VECTORS], dim=1))

    def features(self, fine: th.Tensor, pooled_coarse: th.Tensor, vectors: th.Tensor) -> th.Tensor:
        """The features from prepared inputs: maps channel-first in [0, 1], the coarse one
        already pooled by ``coarse_pool``, and the robot state and goal concatenated.

        DAgger keeps its demonstrations in this form (a pooled coarse map is a sixteenth of
        the full one), and trains through here on exactly what :meth:`forward` computes.
        """
        if not self.read_velocities:
            vectors = vectors * self.vector_mask.to(vectors.device)
        trunk = th.cat([self.fine_encoder(fine), self.coarse_encoder(pooled_coarse), vectors], dim=1)
        self.direction_logits = self.direction_head(trunk)
        return th.cat([trunk, F.softmax(self.direction_logits, dim=1)], dim=1)


def actor_parameters(policy: "DirectionAwarePolicy") -> list[nn.Parameter]:
    """Everything but the critic: the warm starts (imitation, DAgger) fit these and leave the critic to PPO."""
    return [p for name, p in policy.named_parameters() if not name.startswith(("value_net", "mlp_extractor.value_net"))]


class DirectionAwarePolicy(MultiInputActorCriticPolicy):
    """SB3's actor-critic with the direction head's cross-entropy added into PPO's loss."""

    def __init__(self, *args: Any, aux_weight: float = AUX_WEIGHT, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.aux_weight = aux_weight
        self.ent_coef = 0.0  # set by DirectionAwarePPO: the loss term is weighted through it
        self.aux_losses: list[float] = []
        self.aux_accuracies: list[float] = []

    def direction_loss(self, obs: dict[str, th.Tensor]) -> th.Tensor:
        """Cross-entropy of the last forward pass's direction logits against the labels in ``obs``."""
        extractor = self.features_extractor
        assert isinstance(extractor, LocalExplorerExtractor) and extractor.direction_logits is not None
        labels = obs[DIRECTION_KEY].long().view(-1)
        logits = extractor.direction_logits
        self.aux_accuracies.append(float((logits.argmax(dim=1) == labels).float().mean()))
        return F.cross_entropy(logits, labels)

    def evaluate_actions(self, obs: Any, actions: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor | None]:
        values, log_prob, entropy = super().evaluate_actions(obs, actions)
        if self.aux_weight > 0:
            if self.ent_coef <= 0:
                raise HimosError("the direction head's loss is added through the entropy term: ppo.ent_coef must be > 0")
            loss = self.direction_loss(obs)
            self.aux_losses.append(float(loss.detach()))
            assert entropy is not None  # a Gaussian policy has an analytic entropy
            entropy = entropy - (self.aux_weight / self.ent_coef) * loss
        return values, log_prob, entropy


class DirectionAwarePPO(PlainCheckpoint, PPO):
    """PPO whose policy is :class:`DirectionAwarePolicy`; logs the auxiliary loss and accuracy.

    Its checkpoints carry the plain description that lets them load without unpickling
    (:class:`~himos_skills.learning.checkpoint.PlainCheckpoint`)."""

    def _setup_model(self) -> None:
        super()._setup_model()
        assert isinstance(self.policy, DirectionAwarePolicy)
        self.policy.ent_coef = float(self.ent_coef)

    def train(self) -> None:
        policy = self.policy
        assert isinstance(policy, DirectionAwarePolicy)
        policy.aux_losses.clear()
        policy.aux_accuracies.clear()
        super().train()
        if policy.aux_losses:
            self.logger.record("train/direction_loss", float(np.mean(policy.aux_losses)))
            self.logger.record("train/direction_accuracy", float(np.mean(policy.aux_accuracies)))


class LearnedLocalPolicy:
    """A trained local explorer as the local exploration skill's policy object.

    ``predict(observation)`` takes :func:`~himos_skills.skills.builtin.local_exploration.local_observation`'s
    dict and returns (v, w); the auxiliary label the network was trained with is not needed.
    """

    def __init__(self, model: DirectionAwarePPO, deterministic: bool = True) -> None:
        self.model = model
        self.deterministic = deterministic
        self.last_direction: int | None = None

    @classmethod
    def load(cls, path: str | Path, deterministic: bool = True) -> "LearnedLocalPolicy":
        return cls(_load_model(str(Path(path).resolve())), deterministic)

    @staticmethod
    def check(path: str | Path) -> None:
        """What ``himos tree check`` runs instead of :meth:`load`: the checkpoint reads without
        unpickling and holds a local explorer; nothing is built."""
        file = Path(path)
        try:
            checkpoint = check_checkpoint(file, DirectionAwarePPO)
            checkpoint.class_of("policy_class", DirectionAwarePolicy)
        except CheckpointError as error:
            raise HimosError(f"'{file}' is not a local exploration checkpoint ({error})") from None

    def predict(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        obs = dict(observation)
        obs[DIRECTION_KEY] = np.zeros(1, dtype=np.float32)
        action, _ = self.model.predict(obs, deterministic=self.deterministic)
        extractor = self.model.policy.features_extractor
        if isinstance(extractor, LocalExplorerExtractor) and extractor.direction_logits is not None:
            self.last_direction = int(extractor.direction_logits.argmax(dim=1)[0])
        return np.asarray(action, dtype=np.float32)


@lru_cache(maxsize=8)
def _load_model(path: str) -> DirectionAwarePPO:
    """Load a checkpoint once per process: every skill and episode shares the frozen network.

    Read without unpickling anything the file holds (:func:`~himos_skills.learning.checkpoint.load_model`):
    a tree, ``himos eval-local`` or a training config may name a file from anywhere."""
    file = Path(path)
    if not file.is_file():
        raise HimosError(f"local exploration policy '{file}' does not exist (expected a .zip written by 'himos train local-exploration')")
    try:
        model = load_model(file, DirectionAwarePPO, device="cpu")
    except CheckpointError as error:
        raise HimosError(f"'{file}' is not a local exploration checkpoint ({error})") from None
    assert isinstance(model, DirectionAwarePPO)
    if not isinstance(model.policy, DirectionAwarePolicy):
        raise HimosError(f"'{file}' holds a {type(model.policy).__name__}, not a local exploration policy")
    model.policy.set_training_mode(False)
    return model
