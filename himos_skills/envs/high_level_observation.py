"""What the HIMOS selector sees at a decision (paper Sec. IV-C), built in one place.

Both ``himos/HighLevel-v0`` (where the selector is trained) and the ``learned`` selector
backend (where the trained policy runs inside a tree) build their observation with
:class:`HighLevelObservation`, so a trained policy gets at run time exactly the input it was
trained on: the coarse egocentric map resized to the policy's map size, the goal vector, the
valid-action vector and the 22-d robot state whose last 16 entries are the normalised history
of the high-level actions chosen so far. Keeping the history inside the builder keeps its
semantics (what is recorded, when, how it is padded) the same on both sides too.

Optionally (ours, ``env.instance_features: true`` in a training config) a fifth entry,
``instances``: for each of the ten instance slots its kind (target, container, door, one-hot)
and its straight-line distance from the robot. The paper's policy reads both from the map,
where each slot has a fixed colour; a small CNN trained for tens of thousands of decisions on
a CPU does not learn to, so it cannot tell a near target from a far one (docs/learning.md).
A checkpoint's observation space says whether it was trained with them, and the learned
backend builds what the checkpoint expects.

The builder reads the context; it changes nothing. The caller prepares the decision
(``ctx.prepare_decision()``: slots recycled, frontier drawn) and computes the valid-action mask before building, as the env
and the tree's selector node both do before a decision.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from skimage.transform import resize

from himos_skills.selectors.actions import NUM_ACTIONS, NUM_SLOTS
from himos_skills.sim.semantics import SemanticClass
from himos_skills.skills.context import SkillContext

HISTORY = 16  # Sec. IV-C: normalised history of the last 16 high-level actions
ROBOT_STATE_SIZE = 22  # velocities (2), last action (2), collisions (1), flag (1), history (16)
NUM_CATEGORIES = 6  # Sec. V-A: six target categories, the goal vector's length
MAP_CHANNELS = 3  # the coarse map is an RGB rendering of the semantic map
NO_DECISION = -1.0  # a history entry before the episode's first decision
COLLISION_NORMALISER = 10.0  # the robot state's collision count is over the last ten steps
INSTANCES_KEY = "instances"  # ours, optional: per-slot kind and distance
INSTANCE_KINDS = (SemanticClass.TARGET, SemanticClass.CONTAINER, SemanticClass.DOOR)
INSTANCE_FEATURES = len(INSTANCE_KINDS) + 1  # kind one-hot, distance
DISTANCE_SCALE = 15.0  # metres that map to distance 1 (about the coarse map's 14.8 m side); farther is 1

OBSERVATION_SHAPES: dict[str, tuple[int, ...]] = {
    "goal": (NUM_CATEGORIES,),
    "valid": (NUM_ACTIONS,),
    "robot_state": (ROBOT_STATE_SIZE,),
}  # and "coarse_map": (map_size, map_size, 3)


INSTANCES_SHAPE = (NUM_SLOTS * INSTANCE_FEATURES,)


def observation_space(map_size: int, instance_features: bool = False) -> spaces.Dict:
    """The selector's observation space for a coarse map of ``map_size`` pixels a side (and
    the per-slot ``instances`` vector when ``instance_features``)."""
    entries: dict[str, spaces.Space] = {
        "coarse_map": spaces.Box(0, 255, shape=(map_size, map_size, MAP_CHANNELS), dtype=np.uint8),
        "goal": spaces.Box(0.0, 1.0, shape=OBSERVATION_SHAPES["goal"], dtype=np.float32),
        "valid": spaces.Box(0.0, 1.0, shape=OBSERVATION_SHAPES["valid"], dtype=np.float32),
        "robot_state": spaces.Box(-1.0, 1.0, shape=OBSERVATION_SHAPES["robot_state"], dtype=np.float32),
    }
    if instance_features:
        entries[INSTANCES_KEY] = spaces.Box(0.0, 1.0, shape=INSTANCES_SHAPE, dtype=np.float32)
    return spaces.Dict(entries)


def has_instance_features(space: spaces.Space) -> bool:
    """Whether a selector observation space (checked by :func:`map_size_of`) has the ``instances`` entry."""
    return isinstance(space, spaces.Dict) and INSTANCES_KEY in space.spaces


def map_size_of(space: spaces.Space) -> int:
    """The coarse-map size of a selector observation space, as the env made it or as SB3 stored it.

    SB3 transposes image observations to channel-first (``VecTransposeImage``) and saves that
    space with the model, so both ``(S, S, 3)`` and ``(3, S, S)`` are accepted. Anything that
    is not a selector observation space raises ``ValueError`` saying what differs.
    """
    if not isinstance(space, spaces.Dict):
        raise ValueError(f"the observation space is {type(space).__name__}, not a Dict of {', '.join(['coarse_map', *OBSERVATION_SHAPES])}")
    expected = {"coarse_map", *OBSERVATION_SHAPES}
    if set(space.spaces) - {INSTANCES_KEY} != expected:
        raise ValueError(
            f"the observation keys are {', '.join(sorted(space.spaces))}; a selector's are {', '.join(sorted(expected))} (and optionally {INSTANCES_KEY})"
        )
    if INSTANCES_KEY in space.spaces and space[INSTANCES_KEY].shape != INSTANCES_SHAPE:
        raise ValueError(f"observation '{INSTANCES_KEY}' has shape {space[INSTANCES_KEY].shape}; a selector's has {INSTANCES_SHAPE}")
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


def instance_features(ctx: SkillContext) -> np.ndarray:
    """Per instance slot: kind one-hot (target, container, door) and straight-line distance
    from the robot over ``DISTANCE_SCALE`` (clipped to 1); all zero for an empty slot."""
    features = np.zeros((NUM_SLOTS, INSTANCE_FEATURES), dtype=np.float32)
    pose = ctx.pose
    for slot, mapped in enumerate(ctx.registry.slots[:NUM_SLOTS]):
        if mapped is None or mapped.kind not in INSTANCE_KINDS:
            continue
        features[slot, INSTANCE_KINDS.index(mapped.kind)] = 1.0
        x, y = ctx.registry.position(mapped)[:2]
        features[slot, -1] = min(float(np.hypot(x - pose.x, y - pose.y)) / DISTANCE_SCALE, 1.0)
    return features.reshape(-1)


class HighLevelObservation:
    """Builds the selector's observation and keeps the episode's action history.

    Use one per episode stream: ``reset()`` when an episode starts, ``record(action)`` when an
    action is chosen (before it runs, valid or not: the env records an invalid choice of the
    no-masking ablation too), ``build(ctx, mask)`` before each decision.
    """

    def __init__(self, map_size: int, instance_features: bool = False) -> None:
        self.map_size = map_size
        self.instance_features = instance_features
        self.space = observation_space(map_size, instance_features)
        self.history: list[int] = []

    def reset(self) -> None:
        self.history = []

    def record(self, action: int) -> None:
        self.history.append(int(action))

    def build(self, ctx: SkillContext, mask: np.ndarray) -> dict[str, np.ndarray]:
        """The observation now; ``mask`` is the valid-action vector the decision is made with."""
        obs = {
            "coarse_map": resize_coarse_map(ctx.coarse_map(), self.map_size),
            "goal": ctx.task.goal_vector(ctx.world.catalog.categories),
            "valid": np.asarray(mask, dtype=np.float32),
            "robot_state": robot_state(ctx, self.history),
        }
        if self.instance_features:
            obs[INSTANCES_KEY] = instance_features(ctx)
        return obs
