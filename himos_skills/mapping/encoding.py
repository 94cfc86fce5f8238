"""RGB encoding of the semantic map and its egocentric crops (paper Sec. IV-A).

Crops are heading-aligned (the robot looks up the image) and cut with torch's
``affine_grid``/``grid_sample`` in one call (about 0.4 ms for 224x224, design.md section 6),
nearest-neighbour so colours stay exact instance colours.
"""

from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F
from skimage.draw import disk

from himos_skills.mapping import palette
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
            elif mapped is not None and mapped.searched:
                table[label] = palette.SEARCHED
            elif mapped is not None:
                table[label] = mapped.colour
            else:  # mapped too little for a slot yet: still an obstacle
                table[label] = palette.OBSTACLE
    return table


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
    if frontier is not None:
        _mark(image, semantic_map, frontier, FRONTIER_MARK_RADIUS, palette.FRONTIER_PROJECTED if frontier_projected else palette.FRONTIER)
    if robot is not None:
        _mark(image, semantic_map, robot, ROBOT_MARK_RADIUS, palette.ROBOT)
    return image


def _mark(image: np.ndarray, semantic_map: SemanticMap, xy: tuple[float, float], radius: float, colour: palette.Colour) -> None:
    r, c = semantic_map.world_to_cell(xy[0], xy[1])
    rr, cc = disk((int(r), int(c)), radius / semantic_map.resolution, shape=semantic_map.shape)
    image[rr, cc] = colour


def egocentric_crop(image: np.ndarray, semantic_map: SemanticMap, pose: tuple[float, float, float], size: int, resolution: float) -> np.ndarray:
    """A heading-aligned (size, size, 3) crop centred on the robot, forward = up."""
    height, width = image.shape[:2]
    x, y, yaw = pose
    half = size * resolution / 2  # metres from the centre to the crop's edge
    ax, bx = 2.0 / (semantic_map.resolution * width), -2.0 * semantic_map.origin[0] / (semantic_map.resolution * width) - 1.0
    ay, by = 2.0 / (semantic_map.resolution * height), -2.0 * semantic_map.origin[1] / (semantic_map.resolution * height) - 1.0
    s, c = math.sin(yaw), math.cos(yaw)
    # output (xo right, yo down) -> robot frame (forward = -yo, left = -xo) -> world -> input
    theta = torch.tensor(
        [[[ax * half * s, -ax * half * c, ax * x + bx], [-ay * half * c, -ay * half * s, ay * y + by]]], dtype=torch.float32
    )
    source = torch.from_numpy(np.ascontiguousarray(image)).permute(2, 0, 1)[None].float()
    grid = F.affine_grid(theta, [1, 3, size, size], align_corners=False)
    crop = F.grid_sample(source, grid, mode="nearest", padding_mode="zeros", align_corners=False)
    return crop[0].permute(1, 2, 0).to(torch.uint8).numpy()
