"""Offline check for the local explorer (issue #21): how well does a network predict the
privileged expert on expert episodes it was not fitted on, with a Gaussian head (the policy's)
and with a discrete head over k-means classes of the expert's commands?

DAgger's closed-loop runs could not say whether the observation, the head or the amount of
data was short (docs/local_exploration.md). This fits on expert-driven labels (DAgger's round
0) and scores on labels of other episodes (another seed), against the best constant command:

    python benchmarks/local_policy_heads.py collect --seed 100 --steps 9000 --out train.npz
    python benchmarks/local_policy_heads.py collect --seed 200 --steps 3000 --out test.npz
    python benchmarks/local_policy_heads.py fit train.npz test.npz --epochs 6 --classes 12

The network is the shipped local explorer's (policies/configs/local_exploration_dagger.yaml);
the Gaussian head is fitted as DAgger fits it (``dagger.fit``, by likelihood), the discrete
head by cross-entropy on the same features, predicting its class's centre. Both heads carry
the auxiliary direction head (weight 0.1). Errors are mean |predicted - expert| over (v, w).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch as th
from scipy.cluster.vq import kmeans2
from torch import nn
from torch.nn import functional as F

from himos_skills.envs.local_search import LocalSearchEnv
from himos_skills.learning.config import LocalTrainConfig, load_config
from himos_skills.learning.dagger import Labels, RoundTask, build_policy, collect_round, fit, input_tensors
from himos_skills.learning.local_policy import actor_parameters
from himos_skills.learning.train_local import policy_kwargs

CONFIG = Path(__file__).resolve().parents[1] / "policies" / "configs" / "local_exploration_dagger.yaml"
BATCH = 256
LEARNING_RATE = 5e-4  # the DAgger config's
AUX_WEIGHT = 0.1


def collect(seed: int, steps: int, out: Path) -> dict:
    """Expert-driven labels (DAgger's round 0) of the config's pretraining task."""
    config = load_config(CONFIG, LocalTrainConfig)
    start = time.time()
    labels, stats = collect_round(RoundTask(config.env_kwargs(), policy_kwargs(config), None, steps, 1.0, seed, config.policy.coarse_pool))
    labels.save(out)
    return {**stats.summary(), "seconds": round(time.time() - start)}


def _inputs(labels: Labels, index: np.ndarray, pool: int) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
    return input_tensors(labels.fine[index], labels.coarse[index], labels.vectors[index], pool)


def _predict(predict, labels: Labels, pool: int) -> tuple[np.ndarray, float]:
    """Predicted commands for every label, and the direction head's accuracy."""
    commands, hits = [], []
    with th.no_grad():
        for start in range(0, len(labels), 512):
            index = np.arange(start, min(start + 512, len(labels)))
            command, logits = predict(*_inputs(labels, index, pool))
            commands.append(command)
            hits.append(logits.argmax(1).numpy() == labels.directions[index])
    return np.concatenate(commands), float(np.concatenate(hits).mean())


def _error(predicted: np.ndarray, expert: np.ndarray) -> float:
    return float(np.abs(predicted - expert).mean())


def fit_heads(train: Labels, test: Labels, epochs: int, classes: int, seed: int = 0) -> dict:
    config = load_config(CONFIG, LocalTrainConfig)
    env = LocalSearchEnv(**config.env_kwargs())
    spaces = env.observation_space, env.action_space
    env.close()
    kwargs = policy_kwargs(config)
    pool = kwargs["features_extractor_kwargs"]["coarse_pool"]
    th.manual_seed(seed)
    expert_train, expert_test = np.clip(train.actions, -1, 1), np.clip(test.actions, -1, 1)
    report: dict = {"train": len(train), "test": len(test), "epochs": epochs}
    report["constant"] = min(_error(expert_train.mean(0), expert_test), _error(np.median(expert_train, 0), expert_test))

    # the Gaussian head, fitted as DAgger fits it
    start = time.time()
    gaussian = build_policy(*spaces, kwargs)
    fit(gaussian, th.optim.Adam(actor_parameters(gaussian), lr=LEARNING_RATE), train, epochs, BATCH, seed)
    extractor = gaussian.features_extractor

    def gaussian_mean(fine: th.Tensor, coarse: th.Tensor, vectors: th.Tensor) -> tuple[np.ndarray, th.Tensor]:
        features = extractor.features(fine, coarse, vectors)
        return gaussian.action_net(gaussian.mlp_extractor.forward_actor(features)).clamp(-1, 1).numpy(), extractor.direction_logits

    on_test, direction_test = _predict(gaussian_mean, test, pool)
    on_train, direction_train = _predict(gaussian_mean, train, pool)
    report["gaussian"] = {
        "test_error": _error(on_test, expert_test), "train_error": _error(on_train, expert_train),
        "direction_accuracy_test": direction_test, "direction_accuracy_train": direction_train, "seconds": round(time.time() - start),
    }

    # a discrete head over k-means classes of the expert's commands, on the same network
    start = time.time()
    centres, _ = kmeans2(expert_train.astype(np.float64), classes, seed=seed, minit="++")

    def class_of(commands: np.ndarray) -> np.ndarray:
        return np.argmin(((commands[:, None, :] - centres[None]) ** 2).sum(-1), axis=1)

    labels_train = class_of(expert_train)
    report["quantisation_error_test"] = _error(centres[class_of(expert_test)], expert_test)
    discrete = build_policy(*spaces, kwargs)
    trunk = discrete.features_extractor
    head = nn.Linear(discrete.mlp_extractor.latent_dim_pi, classes)
    parameters = [p for name, p in discrete.named_parameters() if name.startswith(("features_extractor", "mlp_extractor.policy_net"))]
    parameters += list(head.parameters())
    optimiser = th.optim.Adam(parameters, lr=LEARNING_RATE)
    rng = np.random.default_rng(seed)
    for _ in range(epochs):
        order = rng.permutation(len(train))
        for first in range(0, len(train) - 1, BATCH):
            index = np.sort(order[first : first + BATCH])
            logits = head(discrete.mlp_extractor.forward_actor(trunk.features(*_inputs(train, index, pool))))
            loss = F.cross_entropy(logits, th.as_tensor(labels_train[index]))
            loss = loss + AUX_WEIGHT * F.cross_entropy(trunk.direction_logits, th.as_tensor(train.directions[index]))
            optimiser.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(parameters, 0.5)
            optimiser.step()
    table = th.as_tensor(centres, dtype=th.float32)

    def class_centre(fine: th.Tensor, coarse: th.Tensor, vectors: th.Tensor) -> tuple[np.ndarray, th.Tensor]:
        logits = head(discrete.mlp_extractor.forward_actor(trunk.features(fine, coarse, vectors)))
        return table[logits.argmax(1)].numpy(), trunk.direction_logits

    on_test, direction_test = _predict(class_centre, test, pool)
    on_train, _ = _predict(class_centre, train, pool)
    report["discrete"] = {
        "classes": classes, "test_error": _error(on_test, expert_test), "train_error": _error(on_train, expert_train),
        "class_accuracy_test": float((class_of(on_test) == class_of(expert_test)).mean()),
        "majority_class_test": float(np.bincount(class_of(expert_test), minlength=classes).max() / len(test)),
        "direction_accuracy_test": direction_test, "seconds": round(time.time() - start),
    }
    return report


def _subset(labels: Labels, n: int | None) -> Labels:
    if n is None:
        return labels
    return Labels(labels.fine[:n], labels.coarse[:n], labels.vectors[:n], labels.directions[:n], labels.actions[:n])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)
    c = commands.add_parser("collect", help="expert-driven labels of the pretraining task")
    c.add_argument("--seed", type=int, required=True)
    c.add_argument("--steps", type=int, required=True)
    c.add_argument("--out", type=Path, required=True)
    f = commands.add_parser("fit", help="fit both heads on labels, score them on others")
    f.add_argument("train", type=Path, nargs="+", help="label files to fit on (joined), then the held-out file last")
    f.add_argument("--epochs", type=int, default=6)
    f.add_argument("--classes", type=int, default=12)
    f.add_argument("--first", type=int, default=None, help="fit on the first N labels only")
    args = parser.parse_args()
    th.set_num_threads(1)
    if args.command == "collect":
        print(json.dumps(collect(args.seed, args.steps, args.out)))
        return
    *fitted, held_out = args.train
    train = _subset(Labels.concatenate([Labels.load(p) for p in fitted]), args.first)
    print(json.dumps(fit_heads(train, Labels.load(held_out), args.epochs, args.classes)))


if __name__ == "__main__":
    main()
