"""The global top-down semantic map (paper Sec. IV-A), the agent's memory.

Every frame's depth is unprojected into a point cloud and written into a grid of 3.3 cm
cells, keeping the top-most point of each cell together with its semantic label. A cell the
camera sees again is overwritten by the newest frame's top-most point, so a door that swung
open leaves the doorway as floor instead of blocking it forever. The agent's trace is kept
in a layer of its own. Encoding the layers as RGB and cutting egocentric crops live in
:mod:`himos_skills.mapping.encoding`.
"""

from __future__ import annotations

import numpy as np

from himos_skills.mapping.config import MapConfig
from himos_skills.mapping.disk_cells import disk_cells
from himos_skills.sim.camera import Frame
from himos_skills.sim.semantics import FIRST_INSTANCE_LABEL, SemanticClass

UNKNOWN_HEIGHT = -np.inf


class SemanticMap:
    """Layers over a fixed grid covering the apartment: height, label, trace.

    ``label`` is 0 where nothing was observed, else the semantic label of the cell's top-most
    point (floor, wall, obstacle, or a door/container/target instance label).
    """

    def __init__(self, bounds: tuple[tuple[float, float], tuple[float, float]], intrinsics: tuple[float, float, float, float], config: MapConfig = MapConfig()) -> None:
        self.config = config
        (x0, y0), (x1, y1) = bounds
        m = config.margin
        self.origin = (x0 - m, y0 - m)
        self.shape = (int(np.ceil((y1 - y0 + 2 * m) / config.resolution)), int(np.ceil((x1 - x0 + 2 * m) / config.resolution)))
        self.resolution = config.resolution
        self.intrinsics = intrinsics
        self._rays: np.ndarray | None = None
        self.reset()

    def set_priority_labels(self, labels: list[int]) -> None:
        """Labels that win a cell whenever seen, whatever lies above them (the targets).

        A top-most-point map would otherwise never show a target inside a cabinet: the
        camera looks in through the open door, but the cabinet's top covers those cells.
        """
        self.priority = np.zeros(256, dtype=bool)
        self.priority[list(labels)] = True

    def reset(self) -> None:
        self.priority = np.zeros(256, dtype=bool)
        self.height = np.full(self.shape, UNKNOWN_HEIGHT, dtype=np.float32)
        self.label = np.zeros(self.shape, dtype=np.uint8)
        self.trace = np.zeros(self.shape, dtype=bool)
        self.visited = np.zeros(self.shape, dtype=bool)  # the robot's footprint wherever it stood

    # ------------------------------------------------------------------ frames
    def world_to_cell(self, x: np.ndarray | float, y: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        col = np.floor((np.asarray(x) - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((np.asarray(y) - self.origin[1]) / self.resolution).astype(np.int64)
        return row, col

    def cell_to_world(self, row: np.ndarray | int, col: np.ndarray | int) -> tuple[np.ndarray, np.ndarray]:
        return (self.origin[0] + (np.asarray(col) + 0.5) * self.resolution, self.origin[1] + (np.asarray(row) + 0.5) * self.resolution)

    def _camera_rays(self, height: int, width: int) -> np.ndarray:
        """Per-pixel direction in the camera frame scaled so that z = 1 (cached)."""
        if self._rays is None or self._rays.shape[:2] != (height, width):
            fx, fy, cx, cy = self.intrinsics
            v, u = np.mgrid[0:height, 0:width].astype(np.float32)
            self._rays = np.stack([(u - cx) / fx, (v - cy) / fy, np.ones_like(u)], axis=-1)
        return self._rays

    def points(self, frame: Frame, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World points (N, 3) and their labels (N,) for the valid pixels of a frame."""
        valid = frame.valid & (labels != SemanticClass.NONE)
        rays = self._camera_rays(*frame.depth.shape)[valid]
        camera_points = rays * frame.depth[valid][:, None]
        world = camera_points @ frame.rotation.T.astype(np.float32) + frame.position.astype(np.float32)
        return world, labels[valid]

    def integrate(self, frame: Frame, labels: np.ndarray) -> None:
        """Write one frame into the map: per observed cell, its top-most point and label."""
        pts, lab = self.points(frame, labels)
        rows, cols = self.world_to_cell(pts[:, 0], pts[:, 1])
        inside = (rows >= 0) & (rows < self.shape[0]) & (cols >= 0) & (cols < self.shape[1])
        rows, cols, z, lab = rows[inside], cols[inside], pts[inside, 2], lab[inside]
        if len(z) == 0:
            return
        flat = rows * self.shape[1] + cols
        order = np.lexsort((z, flat))  # by cell, then height: each cell's last entry is its top-most point
        flat, z, lab = flat[order], z[order], lab[order]
        last = np.append(flat[1:] != flat[:-1], True)
        cells = flat[last]
        self.height.ravel()[cells] = z[last]
        self.label.ravel()[cells] = lab[last]
        if self.priority.any():
            # targets stay in the map where seen, even under a cabinet's top or a shelf
            seen = self.priority[lab]
            self.label.ravel()[flat[seen]] = lab[seen]

    def add_trace(self, x: float, y: float, footprint_radius: float = 0.0) -> None:
        """Draw the agent trace, and remember the footprint as free floor.

        The head camera never sees the floor right around the base (its lowest ray meets the
        floor about half a metre ahead); where the robot stood is free all the same.
        """
        r, c = self.world_to_cell(x, y)
        rr, cc = disk_cells(int(r), int(c), self.config.trace_radius / self.resolution, self.shape)
        self.trace[rr, cc] = True
        if footprint_radius > 0:
            rr, cc = disk_cells(int(r), int(c), footprint_radius / self.resolution, self.shape)
            self.visited[rr, cc] = True

    # ------------------------------------------------------------------ reading
    @property
    def explored(self) -> np.ndarray:
        return self.label > 0

    def occupancy(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(free, occupied, unknown) cells: floor and where the robot stood are free, everything else seen is occupied."""
        stood = self.trace | self.visited
        free = (self.label == SemanticClass.FLOOR) | (stood & (self.label <= SemanticClass.FLOOR))
        occupied = self.explored & ~free
        unknown = ~self.explored & ~stood
        return free, occupied, unknown

    def cells_of(self, label: int) -> np.ndarray:
        """(N, 2) row/col of the cells currently showing a label."""
        return np.argwhere(self.label == label)

    def label_counts(self) -> np.ndarray:
        """Mapped cells per label (length 256)."""
        return np.bincount(self.label.ravel(), minlength=256)

    def instance_labels(self) -> list[int]:
        counts = self.label_counts()
        return [int(label) for label in np.nonzero(counts[FIRST_INSTANCE_LABEL:])[0] + FIRST_INSTANCE_LABEL]
