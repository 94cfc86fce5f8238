"""Give a checkpoint written before himos-skills described its checkpoints in plain JSON that description.

HIMOS loads checkpoints without unpickling (``himos_skills/learning/checkpoint.py``): what SB3
pickles in a zip's ``data`` (policy class and keywords, spaces, clip range) it reads instead
from a plain ``himos_checkpoint.json`` entry, which every save writes since. A zip from before
lacks it and is refused. This script adds it: it loads the file with SB3's own loader, which
UNPICKLES the file, so run it only on checkpoints you made or otherwise trust. That is why it
lives here and not in ``himos_skills``, which never unpickles a checkpoint.

Every other entry of the zip is kept byte for byte (the weights are untouched). The converted
file is then loaded with the safe loader and checked against the SB3 load: the same spaces,
the same state dict, and the same actions on observations sampled from its space; a file that
fails a check is left as it was.

    .venv/bin/python policies/convert_checkpoints.py policies/*/policy.zip
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import zipfile
from pathlib import Path

import numpy as np
import torch as th

from himos_skills.learning.adaptive_discount import AdaptiveMaskablePPO
from himos_skills.learning.checkpoint import ENTRY, add_description, describe, load_model
from himos_skills.learning.local_policy import DirectionAwarePolicy, DirectionAwarePPO

SAMPLES = 16  # observations drawn from the checkpoint's own space to compare actions on


def _algorithm(path: Path) -> type:
    """Which of our algorithms wrote ``path``: the card beside it says, else its policy class."""
    card = path.parent / "card.json"
    text = json.loads(card.read_text()).get("model", "") if card.is_file() else ""
    if "local exploration" in text:
        return DirectionAwarePPO
    if "selector" in text:
        return AdaptiveMaskablePPO
    with zipfile.ZipFile(path) as archive:
        data = json.loads(archive.read("data"))
    return DirectionAwarePPO if data.get("policy_class", {}).get("__module__", "").endswith("local_policy") else AdaptiveMaskablePPO


def _same_actions(trusted: object, safe: object, selector: bool) -> None:
    space = trusted.observation_space  # type: ignore[attr-defined]
    space.seed(0)
    rng = np.random.default_rng(0)
    for i in range(SAMPLES):
        obs = space.sample()
        extra = {"action_masks": np.r_[True, rng.random(11) < 0.6]} if selector else {}
        for deterministic in (True, False):
            th.manual_seed(i)
            a = trusted.predict(obs, deterministic=deterministic, **extra)[0]  # type: ignore[attr-defined]
            th.manual_seed(i)
            b = safe.predict(obs, deterministic=deterministic, **extra)[0]  # type: ignore[attr-defined]
            if not np.array_equal(a, b):
                raise SystemExit(f"actions differ on sample {i} (deterministic={deterministic}): {a} vs {b}")


def convert(path: Path) -> None:
    with zipfile.ZipFile(path) as archive:
        if ENTRY in archive.namelist():
            print(f"{path}: already holds {ENTRY}; left as it is")
            return
    algorithm = _algorithm(path)
    trusted = algorithm.load(path, device="cpu")  # unpickles: trusted files only
    original = path.read_bytes()
    converted = add_description(original, describe(trusted))
    tmp = path.with_name(f".{path.name}.converting")
    tmp.write_bytes(converted)
    try:
        with zipfile.ZipFile(path) as before, zipfile.ZipFile(tmp) as after:
            for info in before.infolist():
                assert before.read(info.filename) == after.read(info.filename), f"entry {info.filename} changed"
        safe = load_model(tmp, algorithm, device="cpu")
        assert safe.observation_space == trusted.observation_space and safe.action_space == trusted.action_space, "spaces differ"
        a, b = trusted.policy.state_dict(), safe.policy.state_dict()
        assert a.keys() == b.keys() and all(th.equal(a[k], b[k]) for k in a), "state dicts differ"
        assert isinstance(safe.policy, DirectionAwarePolicy) == (algorithm is DirectionAwarePPO)
        _same_actions(trusted, safe, selector=algorithm is AdaptiveMaskablePPO)
    except BaseException:
        tmp.unlink()
        raise
    os.replace(tmp, path)
    print(f"{path}: added {ENTRY} ({len(converted) - len(original)} bytes); weights, spaces and actions on {SAMPLES} samples unchanged")


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("checkpoints", nargs="+", type=Path, help="SB3 checkpoint zips you trust")
    for path in parser.parse_args(argv).checkpoints:
        convert(path)


if __name__ == "__main__":
    main(sys.argv[1:])
