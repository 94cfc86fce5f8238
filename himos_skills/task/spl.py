"""Success weighted by path length for multi-object search (design.md section 4).

SPL = S * L* / max(L*, L): L the path the base travelled, L* the shortest geodesic path
that starts at the robot and visits every target, minimised over all visiting orders
(at most 6! = 720 for six targets, so brute force is exact and cheap once the pairwise
distances are known).
"""

from __future__ import annotations

import itertools
import numpy as np


def shortest_visiting_length(distances: np.ndarray) -> float:
    """Shortest open tour from node 0 through all other nodes of a distance matrix.

    ``distances[i, j]`` is the geodesic distance between node i and j; node 0 is the start.
    Returns inf if some target cannot be reached.
    """
    n = distances.shape[0]
    if n <= 1:
        return 0.0
    best = np.inf
    for order in itertools.permutations(range(1, n)):
        length = distances[0, order[0]] + sum(distances[a, b] for a, b in zip(order, order[1:]))
        best = min(best, length)
    return float(best)


def spl(success: bool, shortest: float, travelled: float) -> float:
    """The SPL of one episode."""
    if not success:
        return 0.0
    if not np.isfinite(shortest):
        raise ValueError("a successful episode cannot have an unreachable target (L* is infinite)")
    if shortest <= 0.0:
        return 1.0
    return float(shortest / max(shortest, travelled))
