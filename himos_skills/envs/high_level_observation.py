"""What the HIMOS selector sees at a decision (paper Sec. IV-C), built in one place.

Both ``himos/HighLevel-v0`` (where the selector is trained) and the ``learned`` selector
backend (where the trained policy runs inside a tree) build their observation with
:class:`HighLevelObservation`, so a trained policy gets at run time exactly the input it was
trained on: the coarse egocentric map resized to the policy's map size, the goal vector, the
valid-action vector and the 22-d robot state whose last 16 entries are the normalised history
of the high-level actions chosen so far. Keeping the history inside the builder keeps its
semantics (what is recorded, when, how it is padded) the same on both sides too.

The builder reads the context; it changes nothing. The caller prepares the decision
(``ctx.prepare_decision()``: slots recycled, frontier drawn) and computes the valid-action mask before building, as the env
and the tree's selector node both do before a decision.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from skimage.transform import resize

from himos_skills.selectors.actions import NUM_ACTIONS
from himos_skills.skills.context import SkillContext

HISTORY = 16  # Sec. IV-C: normalised history of the last 16 high-level actions
ROBOT_STATE_SIZE = 22  # velocities (2), last action (2), collisions (1), flag (1), history (16)
NUM_CATEGORIES = 6  # Sec. V-A: six target categories, the goal vector's length
MAP_CHANNELS = 3  # the coarse map is an RGB rendering of the semantic map
NO_DECISION = -1.0  # a history entry before the episode's first decision
COLLISION_NORMALISER = 10.0  # the robot state's collision count is over the last ten steps

OBSERVATION_SHAPES: dict[str, tuple[int, ...]] = {
    "goal": (NUM_CATEGORIES,),
    "valid": (NUM_ACTIONS,),
    "robot_state": (ROBOT_STATE_SIZE,),
}  # and "coarse_map": (map_size, map_size, 3)


def observation_space(map_size: int) -> spaces.Dict:
    """The selector's observation space for a coarse map of ``map_size`` pixels a side."""
    return spaces.Dict(
        {
            "coarse_map": spaces.Box(0, 255, shape=(map_size, map_size, MAP_CHANNELS), dtype=np.uint8),
            "goal": spaces.Box(0.0, 1.0, shape=OBSERVATION_SHAPES["goal"], dtype=np.float32),
            "valid": spaces.Box(0.0, 1.0, shape=OBSERVATION_SHAPES["valid"], dtype=np.float32),
            "robot_state": spaces.Box(-1.0, 1.0, shape=OBSERVATION_SHAPES["robot_state"], dtype=np.float32),
        }
    )


def map_size_of(space: spaces.Space) -> int:
    """The coarse-map size of a selector observation space, as the env made it or as SB3 stored it.

    SB3 transposes image observations to channel-first (``VecTransposeImage``) and saves that
    space with the model, so both ``(S, S, 3)`` and ``(3, S, S)`` are accepted. Anything that
    is not a selector observation space raises ``ValueError`` saying what differs.
    """
    if not isinstance(space, spaces.Dict):
        raise ValueError(f"the observation space is {type(space).__name__}, not a Dict of {', '.join(['coarse_map', *OBSERVATION_SHAPES])}")
    expected = {"coarse_map", *OBSERVATION_SHAPES}
    if set(space.spaces) != expected:
        raise ValueError(f"the observation keys are {', '.join(sorted(space.spaces))}; a selector's are {', '.join(sorted(expected))}")
    for key, shape in OBSERVATION_SHAPES.items():
        if space[key].shape != shape:
            raise ValueError(f"observation '{key}' has shape {space[key].shape}; a selector's has {shape}")
    shape = space["coarse_map"].shape
    if len(shape) == 3 and shape[-1] == MAP_CHANNELS and shape[0] == shape[1]:
        return int(shape[0])
    if len(shape) == 3 and shape[0] == MAP_CHANNELS and shape[1] == shape[2]:
        return int(shape[1])
    raise ValueError(f"observation 'coarse_map' has shape {shape}; a selector's is (S, S, 3) or (3, S, S)")


def resize_coarse_map(coarse: np.ndarray, map_size: int) -> np.ndarray:
    """The coarse map at ``map_size`` pixels a side: nearest-neighbour, so class colours stay exact."""
    if coarse.shape[0] == map_size:
        return coarse
    return resize(coarse, (map_size, map_size), order=0, preserve_range=True, anti_aliasing=False).astype(np.uint8)


def robot_state(ctx: SkillContext, history: list[int]) -> np.ndarray:
    """The 22-d robot state: commanded and executed base velocity, collisions, action history.

    The history holds the last ``HISTORY`` chosen actions scaled to [0, 1], newest last,
    padded in front with ``NO_DECISION``.
    """
    command, action = ctx.last_command, ctx.last_action
    padded = np.full(HISTORY, NO_DECISION, dtype=np.float32)
    recent = history[-HISTORY:]
    if recent:
        padded[-len(recent) :] = np.array(recent, dtype=np.float32) / (NUM_ACTIONS - 1)
    collisions = ctx.recent_collisions
    state = [command[0], command[-1], action[0], action[-1], sum(collisions) / COLLISION_NORMALISER, float(collisions[-1]) if collisions else 0.0]
    return np.clip(np.concatenate([np.array(state, dtype=np.float32), padded]), -1.0, 1.0)


class HighLevelObservation:
    """Builds the selector's observation and keeps the episode's action history.

    Use one per episode stream: ``reset()`` when an episode starts, ``record(action)`` when an
    action is chosen (before it runs, valid or not: the env records an invalid choice of the
    no-masking ablation too), ``build(ctx, mask)`` before each decision.
    """

    def __init__(self, map_size: int) -> None:
        self.map_size = map_size
        self.space = observation_space(map_size)
        self.history: list[int] = []

    def reset(self) -> None:
        self.history = []

    def record(self, action: int) -> None:
        self.history.append(int(action))

    def build(self, ctx: SkillContext, mask: np.ndarray) -> dict[str, np.ndarray]:
        """The observation now; ``mask`` is the valid-action vector the decision is made with."""
        return {
            "coarse_map": resize_coarse_map(ctx.coarse_map(), self.map_size),
            "goal": ctx.task.goal_vector(ctx.world.catalog.categories),
            "valid": np.asarray(mask, dtype=np.float32),
            "robot_state": robot_state(ctx, self.history),
        }
