"""Geodesic distances on a traversability grid (design.md section 4: SPL's L*).

scikit-image's ``MCP_Geometric`` gives exact grid geodesics with diagonal moves (about
12 ms on 300x300 cells, design.md section 6), against 30-45 ms for a plain heapq loop.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from skimage.graph import MCP_Geometric

from himos_skills.sim.occupancy import Grid


class GeodesicMap:
    """Shortest-path distances (metres) between points on a boolean traversable grid."""

    def __init__(self, traversable: np.ndarray, grid: Grid) -> None:
        self.traversable = traversable
        self.grid = grid
        self._costs = np.where(traversable, 1.0, np.inf)
        # for snapping: the nearest traversable cell of every cell
        _, self._nearest = ndimage.distance_transform_edt(~traversable, return_indices=True)

    def snap(self, xy: tuple[float, float] | np.ndarray) -> tuple[int, int]:
        """The traversable cell nearest to a world point."""
        rows, cols = self.traversable.shape
        r, c = self.grid.world_to_cell(float(xy[0]), float(xy[1]))
        r, c = int(np.clip(r, 0, rows - 1)), int(np.clip(c, 0, cols - 1))
        return int(self._nearest[0, r, c]), int(self._nearest[1, r, c])

    def snap_distance(self, xy: tuple[float, float] | np.ndarray) -> float:
        r, c = self.snap(xy)
        x, y = self.grid.cell_to_world(r, c)
        return float(np.hypot(x - xy[0], y - xy[1]))

    def distances_from(self, xy: tuple[float, float] | np.ndarray) -> np.ndarray:
        """Metres from a point to every cell (inf where unreachable)."""
        start = self.snap(xy)
        mcp = MCP_Geometric(self._costs, fully_connected=True)
        cumulative, _ = mcp.find_costs([start])
        return cumulative * self.grid.resolution

    def distance(self, a: tuple[float, float] | np.ndarray, b: tuple[float, float] | np.ndarray) -> float:
        field = self.distances_from(a)
        return float(field[self.snap(b)])

    def path(self, a: tuple[float, float] | np.ndarray, b: tuple[float, float] | np.ndarray) -> list[tuple[int, int]]:
        """Cells of a shortest path from a to b (empty if b is unreachable)."""
        mcp = MCP_Geometric(self._costs, fully_connected=True)
        mcp.find_costs([self.snap(a)], [self.snap(b)])
        try:
            return [tuple(cell) for cell in mcp.traceback(self.snap(b))]
        except ValueError:
            return []

    def pairwise(self, points: list[tuple[float, float]]) -> np.ndarray:
        """Symmetric matrix of geodesic distances between points (one distance field each)."""
        n = len(points)
        cells = [self.snap(pt) for pt in points]
        matrix = np.zeros((n, n))
        for i in range(n - 1):
            field = self.distances_from(points[i])
            for j in range(i + 1, n):
                matrix[i, j] = matrix[j, i] = field[cells[j]]
        return matrix
