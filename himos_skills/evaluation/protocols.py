"""Named evaluation protocols: which splits, k, episodes per apartment and k, and seeds.

``paper`` is the paper's Table I exactly: both splits (8 seen and 7 unseen apartments), k =
1..6, 25 episodes per apartment per k, and the three seeds the authors evaluate with (their
``evaluate_parallel.py``: ``seed = 22  # 22,42,64``): 6,750 episodes. ``quick`` is its first
episode of every unseen apartment, k and seed (126 episodes): the same episodes a paper run
holds (keys and layouts), so a quick run pairs with a paper one.

A table names the protocol its episodes make up, whatever flags made them
(:func:`protocol_of`): the named one whose episodes they are exactly, that one's share when
only part of it ran, else a description ("custom: ...").
"""

from __future__ import annotations

import functools
from collections.abc import Iterable
from dataclasses import dataclass

from himos_skills.errors import HimosError
from himos_skills.sim.apartment import list_apartments

PAPER_KS: tuple[int, ...] = (1, 2, 3, 4, 5, 6)  # Table I's columns
PAPER_SPLITS: tuple[str, ...] = ("seen", "unseen")
PAPER_EPISODES = 25  # per apartment per k (paper Sec. V)
PAPER_SEEDS: tuple[int, ...] = (22, 42, 64)  # the authors' evaluation seeds (evaluate_parallel.py)
DEFAULT_PROTOCOL = "paper"


def episode_key(split: str, scene: str, num_objects: int, episode: int, seed: int) -> str:
    """An episode's key in records and plans (split, apartment name, k, episode index, seed):
    what a resumed run matches finished episodes by, and a protocol lists."""
    return f"{split}/{scene}/k{num_objects}/e{episode}/s{seed}"


@dataclass(frozen=True)
class Protocol:
    """Which episodes an evaluation runs, before any flag changes them."""

    name: str
    splits: tuple[str, ...]
    ks: tuple[int, ...]
    episodes: int  # per apartment per k
    seeds: tuple[int, ...]
    purpose: str

    @functools.cached_property
    def keys(self) -> frozenset[str]:
        """Every episode's key over the shipped apartments of its splits."""
        return frozenset(
            episode_key(split, scene, k, episode, seed)
            for split in self.splits
            for scene in list_apartments(split=split)
            for k in self.ks
            for seed in self.seeds
            for episode in range(self.episodes)
        )

    def describe(self) -> str:
        return f"{self.name} ({describe(self.splits, self.ks, self.episodes, self.seeds)})"


def describe(splits: Iterable[str], ks: Iterable[int], episodes: int, seeds: Iterable[int]) -> str:
    return f"{' and '.join(splits)}; k = {', '.join(map(str, ks))}; {episodes} episode{'s' if episodes != 1 else ''} per apartment and k; seeds {', '.join(map(str, seeds))}"


PROTOCOLS: dict[str, Protocol] = {
    "paper": Protocol("paper", PAPER_SPLITS, PAPER_KS, PAPER_EPISODES, PAPER_SEEDS, "the paper's Table I: 6,750 episodes"),
    "quick": Protocol("quick", ("unseen",), PAPER_KS, 1, PAPER_SEEDS, "the first unseen episode of each apartment, k and seed of paper: 126 episodes"),
}


def protocol(name: str) -> Protocol:
    """The named protocol, or an error that lists the names."""
    if name not in PROTOCOLS:
        raise HimosError(f"--protocol: one of {', '.join(PROTOCOLS)} (got '{name}')")
    return PROTOCOLS[name]


def protocol_of(records: Iterable[dict]) -> str:
    """The protocol some episode records make up, in words: "paper", "quick (60 of 126
    episodes)" for a part of the smallest named protocol that holds them all, else "custom:"
    and what they hold."""
    records = list(records)
    keys = {str(r["key"]) for r in records}
    if not keys:
        return "none (no episodes)"
    holding = sorted((p for p in PROTOCOLS.values() if keys <= p.keys), key=lambda p: len(p.keys))
    if holding:
        smallest = holding[0]
        return smallest.name if keys == smallest.keys else f"{smallest.name} ({len(keys)} of {len(smallest.keys)} episodes)"
    splits = sorted({str(r["split"]) for r in records}, key=lambda s: (PAPER_SPLITS.index(s) if s in PAPER_SPLITS else len(PAPER_SPLITS), s))
    ks = sorted({int(r["num_objects"]) for r in records})
    seeds = sorted({int(r["seed"]) for r in records})
    episodes = max(int(r["episode"]) for r in records) + 1
    return f"custom: {describe(splits, ks, episodes, seeds)}"
