"""RGB encoding of the semantic map and its egocentric crops (paper Sec. IV-A).

Crops are heading-aligned (the robot looks up the image), nearest-neighbour so colours
stay exact instance colours.
"""

from __future__ import annotations

import math

from functools import lru_cache

import numpy as np

from himos_skills.mapping import palette
from himos_skills.mapping.disk_cells import disk_cells
from himos_skills.mapping.instances import InstanceRegistry
from himos_skills.mapping.semantic_map import SemanticMap
from himos_skills.sim.semantics import FIRST_INSTANCE_LABEL, SemanticClass

FRONTIER_MARK_RADIUS = 0.15  # m, the drawn frontier point
ROBOT_MARK_RADIUS = 0.12  # m, the robot drawn in pictures (not in policy inputs)


def colour_table(registry: InstanceRegistry, found: set[int], hidden_instances: bool = False) -> np.ndarray:
    """A (256, 3) label-to-colour table for the current episode state.

    ``hidden_instances`` colours doors and containers as obstacles: the local exploration
    policy sees this simpler, instance-unaware map (paper Sec. IV-B).
    """
    table = np.zeros((256, 3), dtype=np.uint8)
    table[SemanticClass.FLOOR] = palette.FREE
    table[SemanticClass.WALL] = palette.WALL
    table[SemanticClass.OBSTACLE] = palette.OBSTACLE
    for label in range(FIRST_INSTANCE_LABEL, 256):
        kind = registry.world.semantics.kind_of(label)
        if kind == SemanticClass.TARGET:
            table[label] = palette.FOUND if label in found else palette.TARGET
        elif kind in (SemanticClass.DOOR, SemanticClass.CONTAINER):
            mapped = registry.by_label.get(label)
            if hidden_instances:
                table[label] = palette.OBSTACLE
            elif mapped is not None and mapped.given_up and mapped.released:  # a closed door given up on: a wall to the robot
                table[label] = palette.OBSTACLE
            elif mapped is not None and (mapped.released or mapped.searched):
                table[label] = palette.done_colour(kind)
            elif mapped is not None:
                table[label] = mapped.colour
            else:  # mapped too little for a slot yet: still an obstacle
                table[label] = palette.OBSTACLE
    return table


def _marks(frontier: tuple[float, float] | None, frontier_projected: bool, robot: tuple[float, float] | None) -> list[tuple[tuple[float, float], float, palette.Colour]]:
    """The disks drawn over the map, in drawing order: the frontier point, then the robot."""
    marks = []
    if frontier is not None:
        marks.append((frontier, FRONTIER_MARK_RADIUS, palette.FRONTIER_PROJECTED if frontier_projected else palette.FRONTIER))
    if robot is not None:
        marks.append((robot, ROBOT_MARK_RADIUS, palette.ROBOT))
    return marks


def _mark_cells(semantic_map: SemanticMap, xy: tuple[float, float], radius: float) -> tuple[np.ndarray, np.ndarray]:
    r, c = semantic_map.world_to_cell(xy[0], xy[1])
    return disk_cells(int(r), int(c), radius / semantic_map.resolution, semantic_map.shape)


def encode_rgb(
    semantic_map: SemanticMap,
    table: np.ndarray,
    frontier: tuple[float, float] | None = None,
    frontier_projected: bool = False,
    robot: tuple[float, float] | None = None,
) -> np.ndarray:
    """The global map as an (H, W, 3) uint8 image (row 0 = lowest y)."""
    image = table[semantic_map.label]
    image[semantic_map.trace & (semantic_map.label <= SemanticClass.FLOOR)] = palette.TRACE
    for xy, radius, colour in _marks(frontier, frontier_projected, robot):
        image[_mark_cells(semantic_map, xy, radius)] = colour
    return image


@lru_cache(maxsize=8)
def _output_offsets(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Normalised output coordinates (xo right, yo down) of every crop pixel centre."""
    centres = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    yo, xo = np.meshgrid(centres, centres, indexing="ij")
    return xo.ravel(), yo.ravel()


def _crop_cells(semantic_map: SemanticMap, pose: tuple[float, float, float], size: int, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The map cell (row, col) under each pixel of a heading-aligned crop, and which lie inside the map."""
    x, y, yaw = pose
    half = size * resolution / 2  # metres from the centre to the crop's edge
    xo, yo = _output_offsets(size)
    forward, left = -yo * half, -xo * half  # robot frame
    c, s = math.cos(yaw), math.sin(yaw)
    wx = x + c * forward - s * left
    wy = y + s * forward + c * left
    cols = np.floor((wx - semantic_map.origin[0]) / semantic_map.resolution).astype(np.int64)
    rows = np.floor((wy - semantic_map.origin[1]) / semantic_map.resolution).astype(np.int64)
    height, width = semantic_map.shape
    inside = (rows >= 0) & (rows < height) & (cols >= 0) & (cols < width)
    return rows, cols, inside


def egocentric_crop(image: np.ndarray, semantic_map: SemanticMap, pose: tuple[float, float, float], size: int, resolution: float) -> np.ndarray:
    """A heading-aligned (size, size, 3) crop of an encoded map, centred on the robot, forward = up.

    Nearest-neighbour sampling keeps colours exact instance colours. Plain numpy indexing
    (about 1 ms for 224x224) beat torch's ``affine_grid``/``grid_sample`` here (about 12 ms
    per call on this 2-core machine, thread start-up dominating).
    """
    rows, cols, inside = _crop_cells(semantic_map, pose, size, resolution)
    crop = np.zeros((size * size, 3), dtype=np.uint8)
    crop[inside] = image[rows[inside], cols[inside]]
    return crop.reshape(size, size, 3)


def encoded_crop(
    semantic_map: SemanticMap,
    table: np.ndarray,
    pose: tuple[float, float, float],
    size: int,
    resolution: float,
    frontier: tuple[float, float] | None = None,
    frontier_projected: bool = False,
    robot: tuple[float, float] | None = None,
) -> np.ndarray:
    """``egocentric_crop(encode_rgb(...), ...)``, pixel for pixel, encoding only the cells the crop samples.

    The policies' inputs are crops; encoding the whole map first coloured every cell of it
    for the 50k (coarse) or 7k (fine) that a crop reads. This samples the labels and the
    trace first and colours those (issue #20: the coarse crop 0.71 ms this way against 1.36 ms
    encoding the map first, on a mid-episode map; ``tests/test_map_encoding.py`` checks that
    the two agree).
    """
    rows, cols, inside = _crop_cells(semantic_map, pose, size, resolution)
    r, c = rows[inside], cols[inside]
    labels = semantic_map.label[r, c]
    colours = table[labels]
    colours[semantic_map.trace[r, c] & (labels <= SemanticClass.FLOOR)] = palette.TRACE
    for xy, radius, colour in _marks(frontier, frontier_projected, robot):
        mark = np.zeros(semantic_map.shape, dtype=bool)
        mark[_mark_cells(semantic_map, xy, radius)] = True
        colours[mark[r, c]] = colour
    crop = np.zeros((size * size, 3), dtype=np.uint8)
    crop[inside] = colours
    return crop.reshape(size, size, 3)
