"""Reading SB3 checkpoints without unpickling: what a HIMOS checkpoint may hold, and how it is rebuilt.

A checkpoint zip as stable-baselines3 2.9.2 writes it (``common/save_util.py``) holds ``data``,
a JSON object of the algorithm's attributes, and the torch files ``policy.pth``,
``policy.optimizer.pth`` and ``pytorch_variables.pth``. What JSON cannot hold SB3 stores in
``data`` as a base64 cloudpickle (``{":type:": ..., ":serialized:": ...}``): the policy class and
its keywords, both spaces, the schedules, the rollout buffer class, the last observation. SB3's
``load`` unpickles all of them, so a crafted zip runs its payload while it is being loaded
(``himos tree check`` would run it, then report ok). Nothing here unpickles what a file says:

* ``data`` is parsed as JSON. Its plain values are taken when the algorithm has such an
  attribute. Of its pickled values, those in :data:`REBUILT` are rebuilt from our own plain
  entry and those in :data:`DROPPED` (the state of a rollout in progress, which ``learn``
  resets) are left out; any other pickled value is refused with the file and the key.
* :data:`ENTRY` (``himos_checkpoint.json``) describes in plain JSON what SB3 pickles: the
  algorithm, the policy class and the classes in its keywords *by name*, looked up in an
  explicit table of classes we know (:func:`known_classes`; a name read from a file is never
  imported), the spaces as plain data, the clip ranges and the episode statistics. Every
  ``save`` of our algorithms writes it (:class:`PlainCheckpoint`); a checkpoint without it
  is refused. Checkpoints written before it existed are converted once, on a machine that
  trusts them, with ``policies/convert_checkpoints.py``.
* The torch entries are read with ``torch.load(..., weights_only=True)``: tensors and plain
  containers only; a pickled object in them is refused with the file and the entry.

:func:`load_model` rebuilds an algorithm as SB3's ``load`` does (same construction, same
``_setup_model``, so the same seeding side effects and bit-identical actions);
:func:`check_checkpoint` checks a file as far as that goes without building anything (for
``himos tree check``);
:func:`restore_training_state` puts a run's weights, Adam state and counters into a model
built from the run's config, for ``--resume``.
"""

from __future__ import annotations

import io
import json
import pickle
import zipfile
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import IO, Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.save_util import open_path
from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule, get_device

from himos_skills.errors import HimosError

ENTRY = "himos_checkpoint.json"  # our plain description of what SB3 pickles in 'data'
FORMAT = 1  # of ENTRY; a reader refuses any other
DATA = "data"
POLICY = "policy.pth"
OPTIMIZER = "policy.optimizer.pth"
REQUIRED = (DATA, POLICY)  # what every SB3 checkpoint zip holds
# pickled in 'data', rebuilt from ENTRY (or, lr_schedule, by _setup_model from the plain learning_rate)
REBUILT = ("policy_class", "policy_kwargs", "observation_space", "action_space", "rollout_buffer_class", "clip_range", "clip_range_vf", "lr_schedule")
ESSENTIAL = REBUILT[:4]  # what no model can be built without
# pickled in 'data', the state of a rollout in progress: learn() resets it; the statistics come from ENTRY
DROPPED = ("_last_obs", "_last_episode_starts", "_last_original_obs", "ep_info_buffer", "ep_success_buffer")
PLAIN_EXTRA = ("n_envs",)  # plain in 'data' though not an attribute before _setup_model
COUNTERS = ("num_timesteps", "_n_updates", "_episode_num")  # what a resumed run takes from its checkpoint
MAX_JSON_BYTES = 64 * 2**20  # ours: our 'data' entries are under 2 MiB; the bound stops a zip inflating gigabytes of JSON
MAX_TENSOR_BYTES = 2**30  # ours: a ResNet-18 selector's weights are under 100 MiB; the same bound for a torch entry
CONVERT = "python policies/convert_checkpoints.py FILE (only for a file you trust: it unpickles it)"


class CheckpointError(HimosError):
    """A checkpoint that cannot be read without unpickling, or is not what the caller expected."""


@cache
def known_classes() -> dict[str, type]:
    """Every class a checkpoint may name, by class name: ours and the SB3 ones our models use.

    A name outside this table is refused, whatever module the file claims it came from.
    """
    from sb3_contrib.common.maskable.buffers import MaskableDictRolloutBuffer, MaskableRolloutBuffer
    from sb3_contrib.common.maskable.policies import MaskableActorCriticCnnPolicy, MaskableActorCriticPolicy, MaskableMultiInputActorCriticPolicy
    from stable_baselines3.common.buffers import DictRolloutBuffer, RolloutBuffer
    from stable_baselines3.common.policies import ActorCriticCnnPolicy, ActorCriticPolicy, MultiInputActorCriticPolicy
    from stable_baselines3.common.torch_layers import CombinedExtractor, FlattenExtractor, NatureCNN
    from torch import nn

    from himos_skills.learning.adaptive_discount import AdaptiveMaskableDictRolloutBuffer, AdaptiveMaskablePPO, AdaptiveMaskableRolloutBuffer
    from himos_skills.learning.encoders import SelectorExtractor
    from himos_skills.learning.local_policy import DirectionAwarePolicy, DirectionAwarePPO, LocalExplorerExtractor

    classes: list[type] = [
        AdaptiveMaskablePPO, DirectionAwarePPO,  # algorithms
        MaskableActorCriticPolicy, MaskableMultiInputActorCriticPolicy, MaskableActorCriticCnnPolicy,  # policies
        ActorCriticPolicy, MultiInputActorCriticPolicy, ActorCriticCnnPolicy, DirectionAwarePolicy,
        SelectorExtractor, LocalExplorerExtractor, CombinedExtractor, FlattenExtractor, NatureCNN,  # feature extractors
        RolloutBuffer, DictRolloutBuffer, MaskableRolloutBuffer, MaskableDictRolloutBuffer,  # rollout buffers
        AdaptiveMaskableRolloutBuffer, AdaptiveMaskableDictRolloutBuffer,
        nn.Tanh, nn.ReLU, nn.LeakyReLU, nn.ELU, nn.GELU, nn.SiLU, th.optim.Adam, th.optim.AdamW, th.optim.RMSprop,  # policy keywords
    ]
    table = {cls.__name__: cls for cls in classes}
    assert len(table) == len(classes), "two known classes share a name"
    return table


def class_name(cls: type) -> str:
    """The table name of ``cls``; a class outside the table cannot go into a checkpoint we can read."""
    name = cls.__name__
    if known_classes().get(name) is not cls:
        raise CheckpointError(f"{cls.__module__}.{cls.__qualname__} is not a class HIMOS checkpoints may name; known: {', '.join(sorted(known_classes()))}")
    return name


def qualified_name(cls: type) -> str:
    """``module:Class`` of a known class, as a training run's card records its algorithm."""
    return f"{cls.__module__}:{cls.__qualname__}"


def algorithm_named(qualified: str) -> type[BaseAlgorithm] | None:
    """The known algorithm whose ``module:Class`` is ``qualified`` (looked up, never imported), else None."""
    for cls in known_classes().values():
        if isinstance(cls, type) and issubclass(cls, BaseAlgorithm) and qualified_name(cls) == qualified:
            return cls
    return None


# --- spaces and keywords as plain data -------------------------------------------------------


def _bound(values: np.ndarray) -> float | list[Any]:
    """A Box bound: one number when all are equal (as in all our spaces), else the full nested list."""
    flat = values.reshape(-1)
    if flat.size and np.all(flat == flat[0]):
        return flat[0].item()
    return values.tolist()


def space_to_plain(space: spaces.Space) -> dict[str, Any]:
    """The JSON description of a Box, Discrete, MultiBinary, MultiDiscrete or Dict space."""
    if isinstance(space, spaces.Box):
        return {"type": "Box", "shape": list(space.shape), "dtype": space.dtype.name, "low": _bound(space.low), "high": _bound(space.high)}
    if isinstance(space, spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start), "dtype": space.dtype.name}
    if isinstance(space, spaces.MultiBinary):
        return {"type": "MultiBinary", "n": np.asarray(space.n).tolist()}
    if isinstance(space, spaces.MultiDiscrete):
        return {"type": "MultiDiscrete", "nvec": space.nvec.tolist(), "start": space.start.tolist(), "dtype": space.dtype.name}
    if isinstance(space, spaces.Dict):
        return {"type": "Dict", "spaces": {key: space_to_plain(sub) for key, sub in space.spaces.items()}}
    raise CheckpointError(f"cannot describe the space {space} in plain data (Box, Discrete, MultiBinary, MultiDiscrete and Dict can be)")


_DTYPES = ("uint8", "int8", "int16", "int32", "int64", "float16", "float32", "float64", "bool")


def _dtype(plain: Mapping[str, Any]) -> np.dtype:
    name = plain.get("dtype")
    if name not in _DTYPES:
        raise ValueError(f"dtype {name!r} is not one of {', '.join(_DTYPES)}")
    return np.dtype(name)


def space_from_plain(plain: Any) -> spaces.Space:
    """The space :func:`space_to_plain` described; raises ValueError on anything else."""
    if not isinstance(plain, Mapping):
        raise ValueError(f"a space is a JSON object, got {plain!r}")
    kind = plain.get("type")
    if kind == "Box":
        dtype = _dtype(plain)
        shape = tuple(int(s) for s in plain["shape"])
        low = np.full(shape, plain["low"], dtype=dtype) if np.isscalar(plain["low"]) else np.asarray(plain["low"], dtype=dtype)
        high = np.full(shape, plain["high"], dtype=dtype) if np.isscalar(plain["high"]) else np.asarray(plain["high"], dtype=dtype)
        return spaces.Box(low=low, high=high, shape=shape, dtype=dtype)  # type: ignore[arg-type]
    if kind == "Discrete":
        return spaces.Discrete(int(plain["n"]), start=int(plain.get("start", 0)), dtype=_dtype(plain))  # type: ignore[arg-type]
    if kind == "MultiBinary":
        return spaces.MultiBinary(plain["n"])
    if kind == "MultiDiscrete":
        return spaces.MultiDiscrete(np.asarray(plain["nvec"]), dtype=_dtype(plain), start=plain.get("start"))  # type: ignore[arg-type]
    if kind == "Dict":
        if not isinstance(plain.get("spaces"), Mapping):
            raise ValueError("a Dict space needs 'spaces', an object of spaces")
        return spaces.Dict({str(key): space_from_plain(sub) for key, sub in plain["spaces"].items()})
    raise ValueError(f"unknown space type {kind!r} (Box, Discrete, MultiBinary, MultiDiscrete, Dict)")


CLASS_KEY = ":class:"  # {":class:": "SelectorExtractor"} stands for a known class in policy keywords


def _encode(value: Any) -> Any:
    """Policy keywords as JSON: known classes by name, containers recursively, plain values as they are."""
    if isinstance(value, type):
        return {CLASS_KEY: class_name(value)}
    if isinstance(value, Mapping):
        return {str(k): _encode(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_encode(v) for v in value]
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise CheckpointError(f"cannot describe the policy keyword value {value!r} in plain data")


def _decode(value: Any) -> Any:
    if isinstance(value, Mapping):
        if set(value) == {CLASS_KEY}:
            return _known(value[CLASS_KEY], object)
        return {k: _decode(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_decode(v) for v in value]
    return value


def _known(name: Any, base: type) -> type:
    cls = known_classes().get(name) if isinstance(name, str) else None
    if cls is None:
        raise ValueError(f"{name!r} is not a class HIMOS checkpoints may name (known: {', '.join(sorted(known_classes()))})")
    if not issubclass(cls, base):
        raise ValueError(f"{name} is not a {base.__name__}")
    return cls


def _constant(schedule: Any) -> float | None:
    """A constant schedule's value (what our configs give: a float); None stays None."""
    if schedule is None or isinstance(schedule, (int, float)):
        return None if schedule is None else float(schedule)
    while isinstance(schedule, FloatSchedule):
        schedule = schedule.value_schedule
    if isinstance(schedule, ConstantSchedule):
        return float(schedule.val)
    raise CheckpointError(f"cannot describe the schedule {schedule!r} in plain data (only constant ones)")


def _episode_stats(buffer: Any) -> list[Any]:
    """Monitor's episode records ({r, l, t}) or success flags, as JSON numbers."""
    plain: list[Any] = []
    for item in buffer or ():
        if isinstance(item, Mapping):
            plain.append({str(k): v.item() if isinstance(v, np.generic) else v for k, v in item.items() if isinstance(v, (int, float, bool, np.generic))})
        elif isinstance(item, (int, float, bool, np.generic)):
            plain.append(item.item() if isinstance(item, np.generic) else item)
    return plain


def describe(model: BaseAlgorithm) -> dict[str, Any]:
    """The plain description (:data:`ENTRY`) of what SB3 pickles when it saves ``model``."""
    return {
        "format": FORMAT,
        "algorithm": class_name(type(model)),
        "policy_class": class_name(model.policy_class),  # type: ignore[arg-type]
        "policy_kwargs": _encode(model.policy_kwargs),
        "observation_space": space_to_plain(model.observation_space),
        "action_space": space_to_plain(model.action_space),
        "rollout_buffer_class": class_name(model.rollout_buffer_class) if getattr(model, "rollout_buffer_class", None) else None,
        "clip_range": _constant(getattr(model, "clip_range", None)),
        "clip_range_vf": _constant(getattr(model, "clip_range_vf", None)),
        "ep_info_buffer": _episode_stats(model.ep_info_buffer),
        "ep_success_buffer": _episode_stats(model.ep_success_buffer),
    }


def add_description(archive_bytes: bytes, description: dict[str, Any]) -> bytes:
    """``archive_bytes`` (an SB3 zip) with :data:`ENTRY` appended; every other entry stays byte for byte."""
    buffer = io.BytesIO(archive_bytes)
    with zipfile.ZipFile(buffer, "a", compression=zipfile.ZIP_DEFLATED) as archive:
        if ENTRY in archive.namelist():
            raise CheckpointError(f"the checkpoint already holds {ENTRY}")
        archive.writestr(ENTRY, json.dumps(description, indent=1) + "\n")
    return buffer.getvalue()


class PlainCheckpoint:
    """Mixin for our SB3 algorithms: every ``save`` also writes :data:`ENTRY`, so the file loads
    with :func:`load_model` (training checkpoints, shipped policies, DAgger learners, tests)."""

    def save(self, path: str | Path | IO[bytes], exclude: Any = None, include: Any = None) -> None:
        """SB3's save, plus the plain description; ``path`` is handled as SB3 handles it."""
        buffer = io.BytesIO()
        super().save(buffer, exclude, include)  # type: ignore[misc]
        written = add_description(buffer.getvalue(), describe(self))  # type: ignore[arg-type]
        handle = open_path(path, "w", verbose=0, suffix="zip")  # type: ignore[arg-type]
        handle.write(written)
        if isinstance(path, (str, Path)):
            handle.close()


# --- reading -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Checkpoint:
    """What a checkpoint zip holds, read without unpickling: the plain values of ``data`` and
    the plain description; torch entries are read on demand (:meth:`tensors`)."""

    path: Path
    data: dict[str, Any]
    description: dict[str, Any]

    def error(self, message: str) -> CheckpointError:
        return CheckpointError(f"{self.path}: {message}")

    def class_of(self, key: str, base: type) -> type:
        try:
            return _known(self.description.get(key), base)
        except ValueError as exc:
            raise self.error(f"entry '{ENTRY}' key '{key}': {exc}") from None

    def space(self, key: str) -> spaces.Space:
        try:
            return space_from_plain(self.description.get(key))
        except (ValueError, TypeError, KeyError) as exc:
            raise self.error(f"entry '{ENTRY}' key '{key}' is not a plain space description ({type(exc).__name__}: {exc})") from None

    def tensors(self, entry: str, device: th.device | str) -> dict[str, Any]:
        """A torch entry loaded with ``weights_only=True``: a state dict, nothing pickled."""
        with zipfile.ZipFile(self.path) as archive:
            if entry not in archive.namelist():
                raise self.error(f"no '{entry}' entry (expected the {entry[: -len('.pth')]} state dict SB3 saves)")
            if archive.getinfo(entry).file_size > MAX_TENSOR_BYTES:
                raise self.error(f"entry '{entry}' is over {MAX_TENSOR_BYTES // 2**20} MiB; expected a policy's state dict")
            raw = archive.read(entry)
        try:
            state = th.load(io.BytesIO(raw), map_location=device, weights_only=True)
        except (pickle.UnpicklingError, RuntimeError, EOFError, ValueError, TypeError, AttributeError) as exc:
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise self.error(f"entry '{entry}' is not plain tensors: torch.load(weights_only=True) refused it ({reason}); expected a state dict") from None
        if not isinstance(state, Mapping):
            raise self.error(f"entry '{entry}' holds a {type(state).__name__}; expected a state dict")
        return dict(state)


def _is_pickle(value: Any) -> bool:
    return isinstance(value, Mapping) and ":serialized:" in value


def _read_json(archive: zipfile.ZipFile, path: Path, entry: str) -> dict[str, Any]:
    if archive.getinfo(entry).file_size > MAX_JSON_BYTES:
        raise CheckpointError(f"{path}: entry '{entry}' is over {MAX_JSON_BYTES // 2**20} MiB; expected the small JSON object SB3 writes")
    try:
        value = json.loads(archive.read(entry).decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path}: entry '{entry}' is not JSON ({exc})") from None
    if not isinstance(value, dict):
        raise CheckpointError(f"{path}: entry '{entry}' is a JSON {type(value).__name__}; expected an object")
    return value


def read_checkpoint(path: Path) -> Checkpoint:
    """The plain content of checkpoint ``path``; refuses what could only be read by unpickling."""
    if not path.is_file():
        raise CheckpointError(f"{path} does not exist")
    if not zipfile.is_zipfile(path):
        raise CheckpointError(f"{path} is not a zip file")
    try:
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
            missing = [entry for entry in REQUIRED if entry not in names]
            if missing:
                raise CheckpointError(f"{path} is a zip without {' and '.join(missing)}, so not an SB3 checkpoint")
            data = _read_json(archive, path, DATA)
            description = _read_json(archive, path, ENTRY) if ENTRY in names else None
    except zipfile.BadZipFile as exc:
        raise CheckpointError(f"{path} is a damaged zip ({exc})") from None
    pickled = [key for key, value in data.items() if _is_pickle(value)]
    foreign = [key for key in pickled if key not in REBUILT + DROPPED]
    if foreign:
        key = foreign[0]
        raise CheckpointError(
            f"{path}: entry '{DATA}' holds '{key}' only as a pickle ({data[key].get(':type:', 'unknown type')}); HIMOS never unpickles a "
            f"checkpoint, and rebuilds only {', '.join(REBUILT)} (from its '{ENTRY}' entry) and drops {', '.join(DROPPED)}"
        )
    if description is None:
        needed = [key for key in pickled if key in ESSENTIAL] or list(ESSENTIAL)
        raise CheckpointError(
            f"{path}: no '{ENTRY}' entry, so its {', '.join(needed)} exist only as pickles in entry '{DATA}', which HIMOS never "
            f"unpickles; expected a checkpoint written by himos-skills (training, 'himos train ship'), or convert one you trust with {CONVERT}"
        )
    if description.get("format") != FORMAT:
        raise CheckpointError(f"{path}: entry '{ENTRY}' has format {description.get('format')!r}; this version reads format {FORMAT}")
    plain = {key: value for key, value in data.items() if not _is_pickle(value)}
    return Checkpoint(path, plain, description)


def check_checkpoint(path: Path, algorithm: type[BaseAlgorithm]) -> Checkpoint:
    """What ``himos tree check`` runs instead of loading: ``path`` reads without unpickling, holds
    an ``algorithm`` checkpoint whose classes are known and spaces plain, and its weights load
    with ``weights_only``; nothing is built."""
    checkpoint = read_checkpoint(path)
    cls = checkpoint.class_of("algorithm", BaseAlgorithm)
    if not issubclass(cls, algorithm):
        raise checkpoint.error(f"holds a {cls.__name__} checkpoint; expected a {algorithm.__name__} one")
    from stable_baselines3.common.policies import BasePolicy

    checkpoint.class_of("policy_class", BasePolicy)
    checkpoint.space("observation_space")
    checkpoint.space("action_space")
    try:
        _decode(checkpoint.description.get("policy_kwargs", {}))
    except ValueError as exc:
        raise checkpoint.error(f"entry '{ENTRY}' key 'policy_kwargs': {exc}") from None
    checkpoint.tensors(POLICY, "cpu")
    return checkpoint


def _statistics(model: BaseAlgorithm, checkpoint: Checkpoint) -> None:
    """The episode statistics SB3 would have restored (the first log of a resumed run averages them)."""
    for key in ("ep_info_buffer", "ep_success_buffer"):
        stored = checkpoint.description.get(key)
        if isinstance(stored, list):
            try:
                setattr(model, key, deque(stored, maxlen=model._stats_window_size))
            except (TypeError, ValueError):
                raise checkpoint.error(f"entry '{DATA}' key '_stats_window_size' is {model._stats_window_size!r}; expected a window length") from None


def load_model(path: Path, algorithm: type[BaseAlgorithm], device: str = "cpu") -> BaseAlgorithm:
    """The ``algorithm`` model in checkpoint ``path``, rebuilt as SB3's ``load`` rebuilds it, unpickling nothing.

    The policy's weights come from ``policy.pth``; the optimizer starts fresh (only a resumed
    run needs Adam's state: :func:`restore_training_state`).
    """
    checkpoint = read_checkpoint(path)
    cls = checkpoint.class_of("algorithm", BaseAlgorithm)
    if not issubclass(cls, algorithm):
        raise checkpoint.error(f"holds a {cls.__name__} checkpoint; expected a {algorithm.__name__} one")
    from stable_baselines3.common.policies import BasePolicy

    policy_class = checkpoint.class_of("policy_class", BasePolicy)
    weights = checkpoint.tensors(POLICY, get_device(device))  # a pickle in them is refused before anything is built
    model = cls(policy=policy_class, env=None, device=device, _init_setup_model=False)  # type: ignore[call-arg]
    allowed = (set(model.__dict__) - set(model._excluded_save_params())) | set(PLAIN_EXTRA)
    unexpected = sorted(set(checkpoint.data) - allowed)
    if unexpected:
        raise checkpoint.error(f"entry '{DATA}' holds {', '.join(repr(k) for k in unexpected)}, which a {cls.__name__} has no attribute for")
    try:
        rebuilt = {
            "policy_kwargs": _decode(checkpoint.description.get("policy_kwargs", {})),
            "observation_space": checkpoint.space("observation_space"),
            "action_space": checkpoint.space("action_space"),
        }
        buffer = checkpoint.description.get("rollout_buffer_class")
        if buffer is not None:
            from stable_baselines3.common.buffers import RolloutBuffer

            rebuilt["rollout_buffer_class"] = checkpoint.class_of("rollout_buffer_class", RolloutBuffer)
        for key in ("clip_range", "clip_range_vf"):
            if key in model.__dict__:
                rebuilt[key] = checkpoint.description.get(key)
    except ValueError as exc:
        raise checkpoint.error(f"entry '{ENTRY}': {exc}") from None
    if not isinstance(rebuilt["policy_kwargs"], dict):
        raise checkpoint.error(f"entry '{ENTRY}' key 'policy_kwargs' is not an object")
    # what the file gives as plain data, less anything it must not set: the rebuilt values
    # come from our entry, the dropped ones keep their fresh defaults (learn() resets them)
    model.__dict__.update({k: v for k, v in checkpoint.data.items() if k not in REBUILT + DROPPED})
    model.__dict__.update(rebuilt, policy_class=policy_class)
    try:
        model._setup_model()
    except Exception as exc:  # noqa: BLE001 - any plain value of a wrong type surfaces here
        raise checkpoint.error(f"cannot rebuild the {cls.__name__} it describes ({type(exc).__name__}: {exc})") from None
    _load_state(checkpoint, model.policy, POLICY, weights)
    if getattr(model, "use_sde", False):
        model.policy.reset_noise()  # type: ignore[operator]
    _statistics(model, checkpoint)
    return model


def _load_state(checkpoint: Checkpoint, target: th.nn.Module | th.optim.Optimizer, entry: str, state: dict[str, Any]) -> None:
    """``state`` (read from ``entry``) into ``target``, exactly: a missing, extra or misshapen tensor is an error."""
    try:
        if isinstance(target, th.optim.Optimizer):
            target.load_state_dict(state)
        else:
            target.load_state_dict(state, strict=True)
    except (RuntimeError, ValueError, KeyError, TypeError) as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise checkpoint.error(f"entry '{entry}' does not fit the network it describes ({reason})") from None


def restore_training_state(model: BaseAlgorithm, path: Path) -> None:
    """Put checkpoint ``path``'s weights, Adam state, counters and episode statistics into
    ``model``, which the run's own config built: what ``--resume`` continues from.

    The checkpoint must describe the same algorithm, policy, keywords and spaces.
    """
    checkpoint = read_checkpoint(path)
    expected = describe(model)
    for key in ("algorithm", "policy_class", "policy_kwargs", "observation_space", "action_space"):
        if checkpoint.description.get(key) != expected[key]:
            raise checkpoint.error(f"entry '{ENTRY}' key '{key}' is {checkpoint.description.get(key)!r}; the run's config builds {expected[key]!r}")
    _load_state(checkpoint, model.policy, POLICY, checkpoint.tensors(POLICY, model.device))
    _load_state(checkpoint, model.policy.optimizer, OPTIMIZER, checkpoint.tensors(OPTIMIZER, model.device))
    for key in COUNTERS:
        value = checkpoint.data.get(key)
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            raise checkpoint.error(f"entry '{DATA}' key '{key}' is {value!r}; expected a count (an integer >= 0)")
        setattr(model, key, value)
    _statistics(model, checkpoint)
