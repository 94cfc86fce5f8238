"""The frontier's square morphology gives exactly scipy's binary dilation, erosion and closing."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from himos_skills.mapping.morphology import close_square, dilate_square, erode_square


def random_masks(count: int = 120) -> list[np.ndarray]:
    rng = np.random.default_rng(7)
    return [rng.random((int(rng.integers(1, 40)), int(rng.integers(1, 40)))) < rng.random() for _ in range(count)]


@pytest.mark.parametrize("size", [1, 3, 5, 7])
def test_dilation_and_erosion_match_scipy_with_the_border_unset(size: int) -> None:
    square = np.ones((size, size), dtype=bool)
    for mask in random_masks():
        assert np.array_equal(dilate_square(mask, size), ndimage.binary_dilation(mask, structure=square))
        assert np.array_equal(erode_square(mask, size), ndimage.binary_erosion(mask, structure=square, border_value=0))


@pytest.mark.parametrize(("size", "iterations"), [(3, 1), (3, 2), (5, 1), (3, 3)])
def test_closing_matches_scipy(size: int, iterations: int) -> None:
    square = np.ones((size, size), dtype=bool)
    for mask in random_masks():
        assert np.array_equal(close_square(mask, size, iterations), ndimage.binary_closing(mask, structure=square, iterations=iterations))


def test_an_even_or_empty_square_is_refused() -> None:
    with pytest.raises(ValueError, match="odd and positive"):
        dilate_square(np.zeros((4, 4), dtype=bool), 4)
    with pytest.raises(ValueError, match="odd and positive"):
        erode_square(np.zeros((4, 4), dtype=bool), 0)
