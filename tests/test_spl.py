"""SPL and the shortest visiting path over all orders (design.md section 4)."""

import math

import numpy as np
import pytest

from himos_skills.task.spl import shortest_visiting_length, spl


def line_distances(positions: list[float]) -> np.ndarray:
    p = np.array(positions, dtype=float)
    return np.abs(p[:, None] - p[None, :])


def test_order_is_minimised_over_all_permutations() -> None:
    # start at 0, targets at 5, 1 and 3 on a line: best order 1, 3, 5 -> 5 m
    assert shortest_visiting_length(line_distances([0, 5, 1, 3])) == pytest.approx(5.0)


def test_start_between_targets_goes_to_the_nearer_side_first() -> None:
    # start at 0, targets at -1 and +4: -1 first (1 + 5 = 6) beats +4 first (4 + 5 = 9)
    assert shortest_visiting_length(line_distances([0, -1, 4])) == pytest.approx(6.0)


def test_no_targets_and_one_target() -> None:
    assert shortest_visiting_length(np.zeros((1, 1))) == 0.0
    assert shortest_visiting_length(line_distances([0, 2.5])) == pytest.approx(2.5)


def test_unreachable_target_makes_the_shortest_path_infinite() -> None:
    d = line_distances([0, 1, 2])
    d[0, 2] = d[2, 0] = d[1, 2] = d[2, 1] = math.inf
    assert shortest_visiting_length(d) == math.inf


def test_six_targets_asymmetric_layout() -> None:
    # 2-D points: the brute force must match a hand-found optimum
    pts = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [1, 1], [0, 1], [0, 2]], dtype=float)
    d = np.linalg.norm(pts[:, None] - pts[None, :], axis=2)
    assert shortest_visiting_length(d) == pytest.approx(6.0)


def test_spl_values() -> None:
    assert spl(True, 10.0, 10.0) == 1.0
    assert spl(True, 10.0, 20.0) == pytest.approx(0.5)
    assert spl(True, 10.0, 5.0) == 1.0  # shorter than L* (grid discretisation) is capped
    assert spl(False, 10.0, 10.0) == 0.0
    with pytest.raises(ValueError):
        spl(True, math.inf, 3.0)
