"""Ship a trained policy: a small checkpoint, its card and its curve, from a training run's folder.

A training checkpoint carries Adam's moment estimates, twice the size of the network itself,
which only a resumed run needs. The shipped ``policy.zip`` is the same SB3 checkpoint with a
fresh optimizer (so it loads like any checkpoint, without unpickling, and is a third of the
size); training resumes from the run folder, never from the shipped file. The card is the
run's ``card.json`` plus what was shipped: the checkpoint, its timesteps and the training
time, summed over the run's segments from their logs.
"""

from __future__ import annotations

import csv
import json
import shutil
import time
from pathlib import Path
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm

from himos_skills.errors import HimosError
from himos_skills.learning.checkpoint import CheckpointError, algorithm_named, load_model, qualified_name
from himos_skills.learning.training_run import CARD, IMITATION_FILE, LATEST, _atomic_text, _atomic_write, git_revision

POLICY_FILE = "policy.zip"
PROGRESS_FILE = "progress.csv"


def _algorithm(card: dict[str, Any]) -> type[BaseAlgorithm]:
    """The SB3 class of the run's checkpoints: the card's ``algorithm`` (module:Class), looked up
    among the algorithms HIMOS trains (:func:`~himos_skills.learning.checkpoint.algorithm_named`);
    a name read from a card is never imported.

    Cards written before runs recorded it (both shipped policies' runs) name it only in
    their free-text ``model``, which is read as a fallback.
    """
    from himos_skills.learning.adaptive_discount import AdaptiveMaskablePPO
    from himos_skills.learning.local_policy import DirectionAwarePPO

    named = card.get("algorithm")
    if named is not None:
        cls = algorithm_named(str(named))
        if cls is None:
            known = ", ".join(qualified_name(c) for c in (AdaptiveMaskablePPO, DirectionAwarePPO))
            raise HimosError(f"{CARD}: algorithm '{named}' is not one HIMOS trains; expected one of {known}")
        return cls
    model = str(card.get("model", ""))
    if "selector" in model:
        return AdaptiveMaskablePPO
    if "local exploration" in model:
        return DirectionAwarePPO
    raise HimosError(f"{CARD} describes '{model}', which is neither the selector nor the local exploration policy")


def progress_rows(run: Path) -> list[dict[str, str]]:
    """Every logged row of a run, in timestep order, over all its segments (``logs/from_<T>``)."""
    rows: list[dict[str, str]] = []
    for log in sorted((run / "logs").glob("from_*/progress.csv"), key=lambda p: int(p.parent.name.split("_")[1])):
        start = int(log.parent.name.split("_")[1])
        # a resumed segment restarts from its checkpoint: what a killed segment logged past it was lost
        rows = [r for r in rows if int(float(r["time/total_timesteps"])) <= start]
        with open(log, newline="") as handle:
            rows += list(csv.DictReader(handle))
    return sorted(rows, key=lambda r: int(float(r["time/total_timesteps"])))


def curve_rows(folder: Path) -> list[dict[str, str]]:
    """The logged rows of a shipped policy folder (its ``progress.csv``) or of a run folder."""
    shipped = folder / PROGRESS_FILE
    if shipped.is_file():
        with open(shipped, newline="") as handle:
            return list(csv.DictReader(handle))
    return progress_rows(folder)


def training_seconds(run: Path, until: int) -> float:
    """Wall-clock training time up to ``until`` timesteps: each segment's last logged elapsed time
    (a killed segment's time counts: it was spent, even where its rollouts were lost)."""
    total = 0.0
    for log in (run / "logs").glob("from_*/progress.csv"):
        with open(log, newline="") as handle:
            rows = [r for r in csv.DictReader(handle) if int(float(r["time/total_timesteps"])) <= until]
        if rows:
            total += float(rows[-1]["time/time_elapsed"])
    return total


def ship(run: Path, dest: Path, checkpoint: Path | None = None) -> Path:
    """Write ``dest/policy.zip``, ``dest/card.json`` and ``dest/progress.csv`` from a run folder."""
    card_path = run / CARD
    if not card_path.is_file():
        raise HimosError(f"{run} is not a training run: it has no {CARD}")
    card = json.loads(card_path.read_text())
    if checkpoint is None:
        pointer = run / LATEST
        if not pointer.is_file():
            raise HimosError(f"{run} has no '{LATEST}' checkpoint pointer yet: nothing to ship")
        checkpoint = run / pointer.read_text().strip()
    if not checkpoint.is_file():
        raise HimosError(f"checkpoint {checkpoint} does not exist")
    algorithm = _algorithm(card)
    try:
        model = load_model(checkpoint, algorithm, device="cpu")  # unpickles nothing: a run folder may come from anywhere
    except CheckpointError as exc:
        raise HimosError(f"cannot ship {checkpoint}: {exc}") from None
    # load_model gives the policy a fresh optimizer (no Adam moments): what makes the shipped file small
    dest.mkdir(parents=True, exist_ok=True)
    _atomic_write(dest / POLICY_FILE, lambda handle: model.save(handle))  # type: ignore[arg-type]
    steps = int(model.num_timesteps)
    card["shipped"] = {
        "from_checkpoint": checkpoint.name,
        "timesteps": steps,
        "training_seconds": round(training_seconds(run, steps), 1),
        "shipped": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "git": git_revision(),
        "note": "optimizer state dropped; resume training from the run folder, not from this file",
    }
    imitation = run / IMITATION_FILE
    if imitation.is_file():  # a warm-started run: what it imitated, for how long
        card["imitation"] = json.loads(imitation.read_text())
    _atomic_text(dest / CARD, json.dumps(card, indent=2) + "\n")
    rows = [r for r in progress_rows(run) if int(float(r["time/total_timesteps"])) <= steps]
    if rows:
        fields = sorted({k for r in rows for k in r})
        tmp = dest / f".{PROGRESS_FILE}.tmp"
        with open(tmp, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=fields)
            writer.writeheader()
            writer.writerows(rows)
        shutil.move(tmp, dest / PROGRESS_FILE)
    return dest / POLICY_FILE


CURVES = {
    "rollout/ep_rew_mean": "episode return",
    "rollout/ep_len_mean": "episode length (env steps)",
    "train/direction_accuracy": "direction head accuracy",
}


def plot_curves(rows: list[dict[str, str]], out: Path, title: str) -> Path:
    """Training curves (return, episode length, direction accuracy where logged) over timesteps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = [k for k in CURVES if any(r.get(k) for r in rows)]
    if not keys:
        raise HimosError("no logged rollout statistics to plot (was any episode finished?)")
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 3.2), squeeze=False)
    for ax, key in zip(axes[0], keys):
        points = [(int(float(r["time/total_timesteps"])), float(r[key])) for r in rows if r.get(key)]
        ax.plot([p[0] for p in points], [p[1] for p in points])
        ax.set_xlabel("timesteps")
        ax.set_title(CURVES[key], fontsize=10)
        ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
