"""Learning the HIMOS selector: adaptive discounting, map encoders, training config and loop.

* :mod:`~himos_skills.learning.adaptive_discount`: ``AdaptiveMaskablePPO`` and its rollout
  buffers, discounting each decision by ``gamma ** (duration / n)`` (paper Sec. IV-C).
* :mod:`~himos_skills.learning.encoders`: the coarse-map feature extractor (small CNN or ResNet-18).
* :mod:`~himos_skills.learning.config`: the YAML training config with located errors.
* :mod:`~himos_skills.learning.train_selector`: vectorised, checkpointed, resumable training.

The training modules import PyBullet environments lazily; importing this package only pulls
in torch and stable-baselines3.
"""

from himos_skills.learning.adaptive_discount import (
    AdaptiveMaskableDictRolloutBuffer,
    AdaptiveMaskablePPO,
    AdaptiveMaskableRolloutBuffer,
    adaptive_gae,
    step_discounts,
)
from himos_skills.learning.encoders import ResNet18, SelectorExtractor

__all__ = [
    "AdaptiveMaskableDictRolloutBuffer",
    "AdaptiveMaskablePPO",
    "AdaptiveMaskableRolloutBuffer",
    "ResNet18",
    "SelectorExtractor",
    "adaptive_gae",
    "step_discounts",
]
