"""The map's cached disks are skimage's disks, cell for cell and in order, at the map's edges too."""

from __future__ import annotations

import numpy as np
import pytest
from skimage.draw import disk

from himos_skills.mapping.disk_cells import disk_cells


@pytest.mark.parametrize("radius", [0.5, 1.0, 3.03, 4.545, 9.09, 12.0])
def test_disk_cells_equal_skimage_disk_everywhere(radius: float) -> None:
    shape = (23, 31)
    for row in range(-3, shape[0] + 3):
        for col in range(-3, shape[1] + 3, 2):
            expected = disk((row, col), radius, shape=shape)
            got = disk_cells(row, col, radius, shape)
            assert np.array_equal(got[0], expected[0]) and np.array_equal(got[1], expected[1]), (row, col)
