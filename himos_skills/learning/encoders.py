"""Feature extractors for ``himos/HighLevel-v0``'s Dict observation (paper supplementary, Fig. "networks").

The paper encodes the coarse map into a 256-d vector with a ResNet-18 and feeds it, with the
goal vector, valid-action vector and robot state, to actor and critic MLPs of two 64-unit
layers. A ResNet-18 at 224x224 trains at about 6 samples/s on our CPUs (design.md, Sec. 6),
so the default here is the paper's three-layer fine-map CNN (32, 64, 64 channels, strides
4, 2, 1) with a linear layer to 256; ``"resnet18"`` selects the paper's encoder.

The ResNet-18 is written out here because torchvision is not a dependency. It starts from
random weights (He initialisation as in torchvision), not from ImageNet: the coarse map is a
rendered semantic map, not a photograph, and the paper does not say it was pretrained either.
"""

from __future__ import annotations

from typing import Literal

import gymnasium as gym
import torch as th
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from himos_skills.envs.high_level_observation import INSTANCES_KEY

MAP_FEATURES = 256  # Supp. "Network architectures": the coarse map becomes a 256-d vector
SMALL_CNN_CHANNELS = (32, 64, 64)  # Supp. "Network architectures": fine-map CNN channels
SMALL_CNN_KERNELS = (8, 4, 3)  # Nature-CNN kernels that go with strides 4, 2, 1
SMALL_CNN_STRIDES = (4, 2, 1)  # Supp. "Network architectures": fine-map CNN strides
RESNET18_BLOCKS = (2, 2, 2, 2)  # He et al. 2016: ResNet-18 basic blocks per stage
RESNET18_WIDTHS = (64, 128, 256, 512)
DEFAULT_FEATURES = 256  # width of the fused features fed to the 64-64 actor and critic MLPs
MAP_KEY = "coarse_map"
VECTOR_KEYS = ("goal", "valid", "robot_state")  # Sec. IV-C: the non-image inputs of the selector
OPTIONAL_VECTOR_KEYS = (INSTANCES_KEY,)  # ours: per-slot kind and distance, where the space has them

EncoderName = Literal["small_cnn", "resnet18"]
ENCODERS: tuple[str, ...] = ("small_cnn", "resnet18")


def small_cnn(in_channels: int, height: int, width: int, out_features: int = MAP_FEATURES) -> nn.Sequential:
    """The paper's three-layer map CNN, then a linear layer to ``out_features``."""
    layers: list[nn.Module] = []
    channels = in_channels
    for out_channels, kernel, stride in zip(SMALL_CNN_CHANNELS, SMALL_CNN_KERNELS, SMALL_CNN_STRIDES):
        layers += [nn.Conv2d(channels, out_channels, kernel, stride), nn.ReLU()]
        channels = out_channels
    convs = nn.Sequential(*layers, nn.Flatten())
    with th.no_grad():
        flat = convs(th.zeros(1, in_channels, height, width)).shape[1]
    return nn.Sequential(convs, nn.Linear(flat, out_features), nn.ReLU())


class _BasicBlock(nn.Module):
    """ResNet basic block: two 3x3 convolutions with batch norm and an identity (or 1x1) shortcut."""

    def __init__(self, in_channels: int, out_channels: int, stride: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(in_channels, out_channels, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(out_channels)
        self.conv2 = nn.Conv2d(out_channels, out_channels, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(out_channels)
        self.relu = nn.ReLU(inplace=True)
        self.shortcut: nn.Module = nn.Identity()
        if stride != 1 or in_channels != out_channels:
            self.shortcut = nn.Sequential(nn.Conv2d(in_channels, out_channels, 1, stride, bias=False), nn.BatchNorm2d(out_channels))

    def forward(self, x: th.Tensor) -> th.Tensor:
        out = self.relu(self.bn1(self.conv1(x)))
        out = self.bn2(self.conv2(out))
        return self.relu(out + self.shortcut(x))


class ResNet18(nn.Module):
    """ResNet-18 (He et al. 2016) with its classifier replaced by a linear layer to ``out_features``.

    Randomly initialised (convolutions: Kaiming normal, fan-out; batch norm: weight 1, bias 0,
    as torchvision does); no pretrained weights are loaded.
    """

    def __init__(self, in_channels: int = 3, out_features: int = MAP_FEATURES) -> None:
        super().__init__()
        self.stem = nn.Sequential(
            nn.Conv2d(in_channels, RESNET18_WIDTHS[0], 7, 2, 3, bias=False),
            nn.BatchNorm2d(RESNET18_WIDTHS[0]),
            nn.ReLU(inplace=True),
            nn.MaxPool2d(3, 2, 1),
        )
        stages: list[nn.Module] = []
        channels = RESNET18_WIDTHS[0]
        for i, (blocks, width) in enumerate(zip(RESNET18_BLOCKS, RESNET18_WIDTHS)):
            stride = 1 if i == 0 else 2
            for b in range(blocks):
                stages.append(_BasicBlock(channels, width, stride if b == 0 else 1))
                channels = width
        self.stages = nn.Sequential(*stages)
        self.pool = nn.AdaptiveAvgPool2d(1)
        self.fc = nn.Linear(channels, out_features)
        for module in self.modules():
            if isinstance(module, nn.Conv2d):
                nn.init.kaiming_normal_(module.weight, mode="fan_out", nonlinearity="relu")
            elif isinstance(module, nn.BatchNorm2d):
                nn.init.ones_(module.weight)
                nn.init.zeros_(module.bias)

    def forward(self, x: th.Tensor) -> th.Tensor:
        x = self.pool(self.stages(self.stem(x)))
        return th.relu(self.fc(th.flatten(x, 1)))


class SelectorExtractor(BaseFeaturesExtractor):
    """Coarse map through a CNN, concatenated with goal, valid and robot state (and the
    per-slot instance features if the space has them), then a linear layer.

    Accepts the map channel-last (as the env emits it) or channel-first (as SB3's
    ``VecTransposeImage`` delivers it). SB3 scales uint8 image spaces to [0, 1] itself
    (``normalize_images=True``, its default); a map space SB3 does not treat as an image is
    scaled here, so the encoder always sees [0, 1].
    """

    def __init__(self, observation_space: gym.spaces.Dict, encoder: EncoderName = "small_cnn", features_dim: int = DEFAULT_FEATURES) -> None:
        if encoder not in ENCODERS:
            raise ValueError(f"unknown encoder '{encoder}'; known: {', '.join(ENCODERS)}")
        missing = [k for k in (MAP_KEY, *VECTOR_KEYS) if k not in observation_space.spaces]
        if missing:
            raise ValueError(f"observation space lacks {missing}")
        super().__init__(observation_space, features_dim)
        map_space = observation_space.spaces[MAP_KEY]
        shape = tuple(map_space.shape or ())
        if len(shape) != 3:
            raise ValueError(f"'{MAP_KEY}' must be an image (H, W, C) or (C, H, W), got shape {shape}")
        self.channels_last = shape[-1] in (1, 3, 4) and shape[0] not in (1, 3, 4)
        channels, height, width = (shape[2], shape[0], shape[1]) if self.channels_last else shape
        # SB3 divides image spaces by 255 in preprocess_obs; anything else we scale ourselves
        self.scale = 1.0 if is_image_space(map_space, check_channels=False) else 1.0 / 255.0
        self.encoder_name = encoder
        self.map_encoder: nn.Module = small_cnn(channels, height, width) if encoder == "small_cnn" else ResNet18(channels)
        self.vector_keys = VECTOR_KEYS + tuple(k for k in OPTIONAL_VECTOR_KEYS if k in observation_space.spaces)
        vector_size = sum(int(observation_space.spaces[k].shape[0]) for k in self.vector_keys)  # type: ignore[index]
        self.fuse = nn.Sequential(nn.Linear(MAP_FEATURES + vector_size, features_dim), nn.ReLU())

    def forward(self, observations: dict[str, th.Tensor]) -> th.Tensor:
        image = observations[MAP_KEY].float()
        if self.channels_last:
            image = image.permute(0, 3, 1, 2)
        features = self.map_encoder(image * self.scale)
        vectors = [observations[k].float().flatten(1) for k in self.vector_keys]
        return self.fuse(th.cat([features, *vectors], dim=1))
