"""The cells of a disk around a map cell, from offsets computed once per radius.

The map draws the robot's trace and footprint (twice a step), the frontier and robot marks,
and the visited-frontier disks; ``skimage.draw.disk`` recomputes the disk's inequality over
its bounding box each call. Around an integer centre the disk's cells are the same offsets
wherever it is, so they are computed once per radius and shifted; cells beyond the map are
dropped, as ``disk(..., shape=...)`` drops them. The result is ``disk((row, col), radius,
shape=shape)`` exactly, order included (``tests/test_disk_cells.py``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from skimage.draw import disk


@lru_cache(maxsize=32)
def _offsets(radius: float) -> tuple[np.ndarray, np.ndarray]:
    extent = int(np.ceil(radius)) + 1
    rr, cc = disk((extent, extent), radius)
    rr, cc = rr - extent, cc - extent
    rr.setflags(write=False)
    cc.setflags(write=False)
    return rr, cc


def disk_cells(row: int, col: int, radius: float, shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of the cells within ``radius`` (cells) of cell ``(row, col)``, inside ``shape``."""
    d_rows, d_cols = _offsets(float(radius))
    rows, cols = d_rows + int(row), d_cols + int(col)
    inside = (rows >= 0) & (rows < shape[0]) & (cols >= 0) & (cols < shape[1])
    if inside.all():
        return rows, cols
    return rows[inside], cols[inside]
