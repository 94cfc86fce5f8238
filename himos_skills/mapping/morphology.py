"""Binary dilation and erosion by a square, as row and column sweeps of array slices.

The frontier update dilates and closes the whole map with small squares once per high-level
decision (the paper's 5x5 occupancy dilation, the 8-connected adjacency to unknown space,
the pinhole closing). A square is separable, so each is an OR (or AND) of shifted slices
along the rows and then the columns: on a 420 x 314 map the pinhole closing takes 0.26 ms
this way against 3.0 ms with ``scipy.ndimage.binary_closing`` (issue #20). The results are
exactly scipy's with a square ``structure`` of ones and ``border_value=0`` (everything beyond
the map's edge counts as unset), which ``tests/test_morphology.py`` checks on random masks.
"""

from __future__ import annotations

import numpy as np


def _sweep(mask: np.ndarray, size: int, axis: int, combine: np.ufunc) -> np.ndarray:
    """``combine`` of each cell with its neighbours within ``size // 2`` along ``axis``, outside unset."""
    half = size // 2
    if half == 0:
        return mask.copy()
    padding = [(0, 0)] * mask.ndim
    padding[axis] = (half, half)
    padded = np.pad(mask, padding, constant_values=False)
    length = mask.shape[axis]
    window = [slice(None)] * mask.ndim
    window[axis] = slice(0, length)
    result = padded[tuple(window)].copy()
    for shift in range(1, 2 * half + 1):
        window[axis] = slice(shift, shift + length)
        combine(result, padded[tuple(window)], out=result)
    return result


def _check(mask: np.ndarray, size: int) -> np.ndarray:
    if size < 1 or size % 2 == 0:
        raise ValueError(f"the square's side must be odd and positive; got {size}")
    mask = np.asarray(mask, dtype=bool)
    if mask.ndim != 2:
        raise ValueError(f"the mask must be 2-D; got {mask.ndim}-D")
    return mask


def dilate_square(mask: np.ndarray, size: int) -> np.ndarray:
    """``ndimage.binary_dilation(mask, structure=np.ones((size, size)))``: set within the square around."""
    mask = _check(mask, size)
    return _sweep(_sweep(mask, size, 0, np.logical_or), size, 1, np.logical_or)


def erode_square(mask: np.ndarray, size: int) -> np.ndarray:
    """``ndimage.binary_erosion(mask, structure=np.ones((size, size)), border_value=0)``: set where the whole square is."""
    mask = _check(mask, size)
    return _sweep(_sweep(mask, size, 0, np.logical_and), size, 1, np.logical_and)


def close_square(mask: np.ndarray, size: int, iterations: int = 1) -> np.ndarray:
    """``ndimage.binary_closing(mask, structure=np.ones((size, size)), iterations=iterations)``.

    ``iterations`` dilations by a ``size`` square are one dilation by a square of side
    ``iterations * (size - 1) + 1``, and so are the erosions (the border stays unset).
    """
    side = iterations * (size - 1) + 1
    return erode_square(dilate_square(mask, side), side)
