"""Home statistics: how our apartments compare with the paper's iGibson homes (issue #18).

For every apartment file in each folder given, and averaged per folder, this measures what
makes a home easy or hard to search, from the file alone (no PyBullet, except once to read
the robot's camera height):

1. **rooms per home**: connected regions of room floor with the walls, every door and every
   leafless opening closed (rectangles with no wall between them, an L-shaped room or an
   alcove, are one room); the ``rooms`` entries are counted too, for reference;
2. **room size**: net floor of those regions (walls and doorways left out), its mean over all
   rooms of the folder and the share of rooms under 5 m²;
3. **passages**: for each pair of rooms, the bottleneck of the widest route between them
   (the largest width ``w`` such that the two rooms' widest points connect through floor at
   least ``w`` wide; width = 2 x clearance, doors open, furniture's whole footprint an
   obstacle); the median over the pairs of a home; and the narrowest doorway or opening in
   the file;
4. **narrow skeleton**: the share of the free space's skeleton (``skimage`` skeletonize of
   the floor with doors open, furniture's footprint an obstacle) where the width (2 x
   clearance) is under 1.2 m; once over the whole skeleton, once over the part wide enough
   for the robot;
5. **furniture cover**: furniture footprint over net floor;
6. **target visibility**: for the free targets of sampled episodes, the share of standable
   positions in the target's room (on a 0.1 m lattice) with a line of sight from the camera
   to the target's top centre: 2.5-D rays, blocked by walls, closed doors, the episode's
   containers and every furniture part whose height interval holds the ray's height there
   (a legged item blocks only between its legs' clearance and its top, and at its legs).
   Field of view is ignored (the robot can turn); beyond the camera's maximum depth counts
   as not visible;
7. **doors**: interior (unlocked, closed at every episode start) doors, locked doors and
   leafless openings per home.

Run: ``python benchmarks/home_statistics.py sim/apartments [sim/apartments/v1] --episodes 3
[--json out/home_statistics.json]``. It prints a Markdown table with one column per folder
(each cell: mean over the homes, with the range over homes), then one table per folder with
a row per home (``--per-home``). About 3 s per home with three episodes on one busy core,
most of it sampling the episodes.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import math
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy import ndimage
from skimage.draw import polygon as fill_polygon
from skimage.morphology import skeletonize
from tqdm import tqdm

from himos_skills.mapping.config import MapConfig
from himos_skills.mapping.frontiers import DEFAULT_STRATEGY
from himos_skills.sim.apartment import Apartment, Furniture, load_apartment
from himos_skills.sim.apartment_check import SEAL_CELLS, mark_box
from himos_skills.sim.camera import CameraConfig
from himos_skills.sim.episode import EpisodeLayout, EpisodeSamplingError, container_footprints, sample_episode
from himos_skills.sim.objects import ObjectCatalog, box_corners, object_catalog, target_footprint
from himos_skills.sim.occupancy import Grid, clearance_map, door_box, empty_grid, rasterize, rect_slices, room_mask, segment_box, traversable, wall_boxes
from himos_skills.sim.robots import robot_spec
from himos_skills.sim.world import WorldConfig
from himos_skills.task.config import TaskConfig

log = logging.getLogger("home_statistics")

EIGHT = np.ones((3, 3), dtype=bool)  # 8-connectivity (the robot moves diagonally)


@dataclass(frozen=True)
class StatisticsConfig:
    """The numbers of the statistics; the thresholds are the issue's (#18)."""

    resolution: float = 0.05  # m per cell: the occupancy grids' (TaskConfig.geodesic_resolution)
    view_step: float = 0.1  # m: lattice of the standable positions rays are cast from
    narrow_width: float = 1.2  # m: a passage under this is narrow (issue #18: 31-37 % of iGibson's skeleton)
    small_room: float = 5.0  # m²: a room under this is a closet, a WC
    # m²: free floor pieces smaller than this are slivers of the raster (between a wall's
    # end and a junction), not rooms; as episode sampling's POCKET_AREA
    min_region_area: float = 0.5
    max_depth: float = CameraConfig().max_depth  # m: beyond, the camera sees nothing
    robot: str = "tiago"
    camera_height: float | None = None  # m; None: the robot's, from its URDF (camera_height())
    num_objects: int = 6  # k of the sampled episodes (all six categories: three free targets)


# ======================================================================================
# rooms
# ======================================================================================


@dataclass
class Regions:
    """Rooms as connected regions of floor with every doorway closed."""

    grid: Grid  # the closed raster: walls, every door and every opening
    labels: np.ndarray  # int (rows, cols): region 1..n, 0 elsewhere
    areas: list[float]  # m² of net floor per region (index 0 = region 1)
    rooms: list[list[str]]  # the names of the room rectangles each region holds

    @property
    def count(self) -> int:
        return len(self.areas)


def closed_raster(apartment: Apartment, resolution: float) -> Grid:
    """Walls, every door (locked or not) and every opening drawn as wall, so rooms are sealed.

    Walls thinner than two cells are thickened, and each doorway's box is lengthened by a cell
    at both ends (a door's box and its jamb meet exactly, and a line of cell centres on that
    seam would belong to neither), as the geometry check ``walls_closed`` does.
    """
    grid = empty_grid(apartment, resolution)
    thickness = max(apartment.wall_thickness, SEAL_CELLS * resolution)
    for corners in wall_boxes(apartment.walls, thickness):
        mark_box(grid, corners)
    gaps = [(d.hinge, d.latch) for d in apartment.doors] + [(o.start, o.end) for o in apartment.openings]
    for a, b in gaps:
        mark_box(grid, segment_box(np.asarray(a, float), np.asarray(b, float), thickness, resolution, resolution))
    return dataclasses.replace(grid, rooms=room_mask(apartment, grid))


def room_regions(apartment: Apartment, config: StatisticsConfig = StatisticsConfig()) -> Regions:
    """The rooms of a home as the walls and doorways divide it (4-connected floor regions)."""
    grid = closed_raster(apartment, config.resolution)
    assert grid.rooms is not None
    floor = ~grid.occupied & grid.rooms
    labels, count = ndimage.label(floor)  # 4-connectivity: a diagonal step never crosses a wall
    cell_area = config.resolution**2
    sizes = np.bincount(labels.ravel(), minlength=count + 1)[1:] * cell_area
    keep = np.flatnonzero(sizes >= config.min_region_area) + 1
    relabel = np.zeros(count + 1, dtype=np.int32)
    relabel[keep] = np.arange(1, len(keep) + 1)
    labels = relabel[labels]
    names: list[list[str]] = [[] for _ in keep]
    for room in apartment.rooms:
        rows, cols = rect_slices(grid, room.min, room.max)
        inside = labels[rows, cols]
        inside = inside[inside > 0]
        if inside.size:
            names[int(np.bincount(inside).argmax()) - 1].append(room.name)
    return Regions(grid, labels, [float(s) for s in sizes[keep - 1]], names)


# ======================================================================================
# passages
# ======================================================================================


@dataclass
class Passages:
    widths: np.ndarray  # m, 2 x clearance on free floor (doors open), 0 elsewhere
    free: np.ndarray  # bool: floor with doors open, furniture's footprint an obstacle
    standable: np.ndarray  # bool: where the robot's centre may be
    pair_bottlenecks: list[float]  # m, one per pair of rooms with standable floor (nan: no route)
    skeleton_narrow: float  # share of skeleton pixels under the narrow width
    skeleton_narrow_passable: float  # the same over skeleton pixels the robot fits (width >= its diameter)


def robot_clearance(robot: str) -> float:
    """The clearance the episode sampler stands the robot at: base radius plus the standing margin."""
    return robot_spec(robot).base_radius + TaskConfig().standing_margin


def open_floor(apartment: Apartment, resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """(free, widths): floor with interior doors open and furniture's whole footprint an
    obstacle, and 2 x its clearance (occupancy.clearance_map, a lower bound by at most a cell)."""
    grid = rasterize(apartment, resolution, doors="open")
    assert grid.rooms is not None
    free = ~grid.occupied & grid.rooms
    widths = 2 * clearance_map(dataclasses.replace(grid, occupied=~free))
    return free, widths


def passages(apartment: Apartment, regions: Regions, config: StatisticsConfig = StatisticsConfig()) -> Passages:
    """Bottlenecks between every pair of rooms and the narrow share of the free-space skeleton."""
    free, widths = open_floor(apartment, config.resolution)
    clearance = robot_clearance(config.robot)
    standable = free & (widths > 2 * clearance)
    points = [_snap(regions.labels == i, widths, 2 * clearance) for i in range(1, regions.count + 1)]
    points = [p for p in points if p is not None]
    pairs = [(a, b) for i, a in enumerate(points) for b in points[i + 1 :]]
    bottlenecks = widest_route_bottlenecks(widths, pairs)
    skeleton = skeletonize(free)
    skel_widths = widths[skeleton]
    passable = skel_widths[skel_widths >= 2 * robot_spec(config.robot).base_radius]
    return Passages(
        widths=widths,
        free=free,
        standable=standable,
        pair_bottlenecks=bottlenecks,
        skeleton_narrow=float(np.mean(skel_widths < config.narrow_width)) if skel_widths.size else math.nan,
        skeleton_narrow_passable=float(np.mean(passable < config.narrow_width)) if passable.size else math.nan,
    )


def _snap(region: np.ndarray, widths: np.ndarray, least: float) -> tuple[int, int] | None:
    """A room's end of the routes: its widest cell (the centre of the largest free disc in it;
    ties go to the one nearest the region's centroid); None where no cell is ``least`` wide.

    Not the centroid snapped to free floor: a route's bottleneck includes its ends, and a
    centroid beside a bed would report the bed's gap, not a passage between rooms.
    """
    inside = np.where(region, widths, 0.0)
    best = inside.max() if region.any() else 0.0
    if best <= least:
        return None
    cells = np.argwhere(inside == best)
    centroid = np.argwhere(region).mean(axis=0)
    r, c = cells[int(np.argmin(((cells - centroid) ** 2).sum(axis=1)))]
    return int(r), int(c)


def widest_route_bottlenecks(widths: np.ndarray, pairs: list[tuple[tuple[int, int], tuple[int, int]]]) -> list[float]:
    """Per pair of cells, the largest width w such that they connect through cells at least w
    wide (8-connected): the narrowest point of the widest route between them; nan if none.

    A sweep down the distinct widths, labelling the floor at least that wide at each: a pair is
    settled at the first level where both ends share a component. The route's width never
    exceeds its ends', so the sweep starts at the widest pair's narrower end.
    """
    out = [math.nan] * len(pairs)
    if not pairs:
        return out
    ends = [min(widths[a], widths[b]) for a, b in pairs]
    levels = np.unique(widths[(widths > 0) & (widths <= max(ends))])[::-1]
    open_pairs = set(range(len(pairs)))
    for level in levels:
        todo = [i for i in open_pairs if ends[i] >= level]
        if not todo:
            continue
        components, _ = ndimage.label(widths >= level, structure=EIGHT)
        for i in todo:
            a, b = pairs[i]
            if components[a] and components[a] == components[b]:
                out[i] = float(level)
                open_pairs.discard(i)
        if not open_pairs:
            break
    return out


def narrowest_doorway(apartment: Apartment) -> float:
    """The narrowest interior doorway (an unlocked door's or a leafless opening's) in the file, m."""
    widths = [d.width for d in apartment.interior_doors] + [o.width for o in apartment.openings]
    return min(widths) if widths else math.nan


# ======================================================================================
# furniture
# ======================================================================================


def furniture_cover(apartment: Apartment, resolution: float = StatisticsConfig.resolution) -> float:
    """Furniture footprint over net floor (room rectangles less the walls), both clipped to the rooms."""
    walls = empty_grid(apartment, resolution)
    for corners in wall_boxes(apartment.walls, apartment.wall_thickness):
        mark_box(walls, corners)
    floor = room_mask(apartment, walls) & ~walls.occupied
    items = empty_grid(apartment, resolution)
    for item in apartment.furniture:
        mark_box(items, item.corners())
    return float((items.occupied & floor).sum() / max(floor.sum(), 1))


# ======================================================================================
# visibility
# ======================================================================================


@dataclass
class Occluders:
    """Solid parts as height intervals per cell: ``lo[k, r, c] <= z <= hi[k, r, c]`` is solid.

    Layers hold the parts stacked on one cell (a table's leg and its top); empty slots have
    ``lo = inf``, so they never block.
    """

    grid: Grid
    lo: np.ndarray  # (layers, rows, cols)
    hi: np.ndarray
    count: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.count = np.isfinite(self.lo).sum(axis=0)

    @classmethod
    def empty(cls, grid: Grid, layers: int = 2) -> "Occluders":
        shape = (layers, *grid.occupied.shape)
        return cls(grid, np.full(shape, np.inf), np.full(shape, -np.inf))

    def add(self, corners: np.ndarray, bottom: float, top: float) -> None:
        """A prism: the polygon ``corners`` (world, (n, 2)) from height ``bottom`` to ``top``."""
        cols = (corners[:, 0] - self.grid.origin[0]) / self.grid.resolution - 0.5
        rows = (corners[:, 1] - self.grid.origin[1]) / self.grid.resolution - 0.5
        rr, cc = fill_polygon(rows, cols, shape=self.grid.occupied.shape)
        if len(rr) == 0:
            return
        k = self.count[rr, cc]
        if k.max() >= self.lo.shape[0]:
            grow = k.max() + 1 - self.lo.shape[0]
            pad = np.full((grow, *self.lo.shape[1:]), np.inf)
            self.lo, self.hi = np.concatenate([self.lo, pad]), np.concatenate([self.hi, -pad])
        self.lo[k, rr, cc] = bottom
        self.hi[k, rr, cc] = top
        self.count[rr, cc] += 1

    def add_furniture(self, item: Furniture) -> None:
        """Every solid part of an item (``Furniture.boxes()``: one box, or a top and four legs)."""
        c, s = math.cos(item.yaw), math.sin(item.yaw)
        rotation = np.array([[c, s], [-s, c]])
        for (x, y, z), (hx, hy, hz) in item.boxes():
            local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
            self.add(local @ rotation + np.array([x, y]), z - hz, z + hz)

    def blocked(self, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Whether each point (arrays of one shape) lies in a solid part."""
        rows, cols = self.grid.world_to_cell(x, y)
        n_rows, n_cols = self.grid.occupied.shape
        inside = (rows >= 0) & (rows < n_rows) & (cols >= 0) & (cols < n_cols)
        rows, cols = np.clip(rows, 0, n_rows - 1), np.clip(cols, 0, n_cols - 1)
        out = np.zeros(x.shape, dtype=bool)
        for k in range(self.lo.shape[0]):
            out |= (self.lo[k, rows, cols] <= z) & (z <= self.hi[k, rows, cols])
        return out & inside


def scene_occluders(
    apartment: Apartment, catalog: ObjectCatalog, layout: EpisodeLayout | None = None, resolution: float = StatisticsConfig.resolution
) -> Occluders:
    """Walls (full height), every door closed (as at an episode's start), furniture parts and
    the episode's containers (solid boxes)."""
    occluders = Occluders.empty(empty_grid(apartment, resolution))
    for corners in wall_boxes(apartment.walls, apartment.wall_thickness):
        occluders.add(corners, 0.0, apartment.wall_height)
    for door in apartment.doors:
        occluders.add(door_box(door, apartment.wall_thickness), 0.0, catalog.doors.height)
    for item in apartment.furniture:
        occluders.add_furniture(item)
    if layout is not None:
        for placement, corners in zip(layout.containers, container_footprints(layout.containers, catalog)):
            occluders.add(corners, 0.0, catalog.containers[placement.kind].height)
    return occluders


def line_of_sight(
    occluders: Occluders, eyes: np.ndarray, eye_height: float, target: tuple[float, float, float], max_range: float, chunk: int = 2048
) -> np.ndarray:
    """Whether the segment from each eye ``(x, y, eye_height)`` to ``target`` is free and no
    longer than ``max_range``; eyes (n, 2), result (n,) bool.

    Each ray is sampled at least every half cell (its own ends left out: the eye stands on free
    floor and the target is no occluder).
    """
    eyes = np.asarray(eyes, dtype=float).reshape(-1, 2)
    tx, ty, tz = target
    horizontal = np.hypot(tx - eyes[:, 0], ty - eyes[:, 1])
    in_range = np.hypot(horizontal, tz - eye_height) <= max_range
    visible = np.zeros(len(eyes), dtype=bool)
    step = occluders.grid.resolution / 2
    for first in range(0, len(eyes), chunk):
        idx = np.flatnonzero(in_range[first : first + chunk]) + first
        if len(idx) == 0:
            continue
        samples = max(int(math.ceil(horizontal[idx].max() / step)), 1) + 1
        s = np.arange(1, samples)[None, :] / samples  # (1, m) in (0, 1)
        x = eyes[idx, :1] + s * (tx - eyes[idx, :1])
        y = eyes[idx, 1:] + s * (ty - eyes[idx, 1:])
        z = eye_height + s * (tz - eye_height) + np.zeros_like(x)
        visible[idx] = ~occluders.blocked(x, y, z).any(axis=1)
    return visible


def lattice(mask: np.ndarray, resolution: float, step: float) -> np.ndarray:
    """The cells of ``mask`` on a lattice of ``step`` metres (every n-th row and column)."""
    every = max(int(round(step / resolution)), 1)
    out = np.zeros_like(mask)
    out[::every, ::every] = mask[::every, ::every]
    return out


def episode_visibility(
    apartment: Apartment, catalog: ObjectCatalog, layout: EpisodeLayout, regions: Regions, config: StatisticsConfig = StatisticsConfig()
) -> list[float]:
    """Per free target of an episode: the share of standable lattice positions in its room
    with a line of sight to its top centre (nan where the robot stands nowhere in that room)."""
    if config.camera_height is None:
        raise ValueError("StatisticsConfig.camera_height is not set: pass the robot's (camera_height(robot))")
    free_targets = [t for t in layout.targets if t.container is None]
    footprints = container_footprints(layout.containers, catalog)
    footprints += [target_footprint(catalog.target(t.category), t.x, t.y) for t in free_targets]
    grid = rasterize(apartment, config.resolution, doors="open", extra_footprints=footprints)
    stand = traversable(grid, robot_clearance(config.robot))
    components, _ = ndimage.label(stand, structure=EIGHT)
    start = grid.world_to_cell(layout.start[0], layout.start[1])
    reachable = (components == components[start]) if components[start] else stand
    occluders = scene_occluders(apartment, catalog, layout, config.resolution)
    shares = []
    for target in free_targets:
        region = _region_at(regions, target.x, target.y)
        eyes_mask = lattice(reachable & (regions.labels == region), config.resolution, config.view_step) if region else None
        if eyes_mask is None or not eyes_mask.any():
            shares.append(math.nan)
            continue
        rows, cols = np.nonzero(eyes_mask)
        xs, ys = grid.cell_to_world(rows, cols)
        top = (target.x, target.y, catalog.target(target.category).height)
        visible = line_of_sight(occluders, np.stack([xs, ys], axis=1), config.camera_height, top, config.max_depth)
        shares.append(float(visible.mean()))
    return shares


def _region_at(regions: Regions, x: float, y: float) -> int:
    """The region holding a point, or the nearest region's (within half a metre); 0: none."""
    r, c = regions.grid.world_to_cell(x, y)
    if regions.labels[r, c]:
        return int(regions.labels[r, c])
    reach = int(math.ceil(0.5 / regions.grid.resolution))
    window = regions.labels[max(r - reach, 0) : r + reach + 1, max(c - reach, 0) : c + reach + 1]
    found = window[window > 0]
    return int(np.bincount(found).argmax()) if found.size else 0


def camera_height(robot: str) -> float:
    """Height of the robot's camera in its rest configuration (torso and head as the episodes
    start), read from its URDF in a DIRECT PyBullet client."""
    import pybullet as p
    from pybullet_utils.bullet_client import BulletClient

    from himos_skills.sim.robot import Robot

    client = BulletClient(p.DIRECT)
    try:
        position, _ = Robot(client, robot_spec(robot)).camera_pose()
    finally:
        client.disconnect()
    return float(position[2])


# ======================================================================================
# one home, one folder
# ======================================================================================


def home_statistics(apartment: Apartment, catalog: ObjectCatalog, episodes: int, config: StatisticsConfig = StatisticsConfig()) -> dict[str, Any]:
    """Every statistic of one home (see the module's docstring), as a JSON-ready dict."""
    regions = room_regions(apartment, config)
    passage = passages(apartment, regions, config)
    visibility: list[float] = []
    failed = 0
    for seed in range(episodes):
        try:
            layout = sample_episode(apartment, catalog, seed, robot_spec(config.robot).base_radius, mode="eval", num_objects=config.num_objects)
        except EpisodeSamplingError as error:
            log.warning("%s, seed %d: no episode (%s)", apartment.name, seed, error)
            failed += 1
            continue
        visibility += episode_visibility(apartment, catalog, layout, regions, config)
    seen = [v for v in visibility if not math.isnan(v)]
    bottlenecks = [b for b in passage.pair_bottlenecks if not math.isnan(b)]
    return {
        "name": apartment.name,
        "format": apartment.format,
        "rooms": regions.count,
        "room_entries": len(apartment.rooms),
        "room_areas": [round(a, 3) for a in regions.areas],
        "region_rooms": regions.rooms,
        "floor_area": round(sum(regions.areas), 3),
        "mean_room_area": statistics.fmean(regions.areas) if regions.areas else math.nan,
        "small_room_share": float(np.mean([a < config.small_room for a in regions.areas])) if regions.areas else math.nan,
        "pair_bottlenecks": [round(b, 3) for b in passage.pair_bottlenecks],
        "route_bottleneck_median": statistics.median(bottlenecks) if bottlenecks else math.nan,
        "route_bottleneck_min": min(bottlenecks) if bottlenecks else math.nan,
        "unreachable_pairs": len(passage.pair_bottlenecks) - len(bottlenecks),
        "narrowest_doorway": narrowest_doorway(apartment),
        "skeleton_narrow_share": passage.skeleton_narrow,
        "skeleton_narrow_share_passable": passage.skeleton_narrow_passable,
        "furniture_cover": furniture_cover(apartment, config.resolution),
        "legged_furniture_share": float(np.mean([f.legs is not None for f in apartment.furniture])) if apartment.furniture else 0.0,
        "target_visibility": [round(v, 4) for v in visibility],
        "target_visibility_mean": statistics.fmean(seen) if seen else math.nan,
        "targets_seen_nowhere": sum(v == 0 for v in seen),
        "episodes_failed": failed,
        "interior_doors": len(apartment.interior_doors),
        "locked_doors": len(apartment.doors) - len(apartment.interior_doors),
        "openings": len(apartment.openings),
    }


def folder_statistics(folder: Path, catalog: ObjectCatalog, episodes: int, config: StatisticsConfig) -> dict[str, Any]:
    """Every home of a folder (its ``*.yaml`` files, not its subfolders) and their summary."""
    files = sorted(folder.glob("*.yaml"))
    if not files:
        raise SystemExit(f"{folder}: no apartment files (*.yaml) in this folder")
    homes = [home_statistics(load_apartment(path), catalog, episodes, config) for path in tqdm(files, desc=str(folder), unit="home")]
    return {"folder": str(folder), "homes": homes, "summary": summarize(homes, config)}


def _mean_range(values: list[float]) -> dict[str, float]:
    values = [v for v in values if not math.isnan(v)]
    if not values:
        return {"mean": math.nan, "min": math.nan, "max": math.nan}
    return {"mean": statistics.fmean(values), "min": min(values), "max": max(values)}


# per-home keys summarised as mean and range over the homes of a folder
PER_HOME = (
    "rooms",
    "room_entries",
    "route_bottleneck_median",
    "narrowest_doorway",
    "skeleton_narrow_share",
    "skeleton_narrow_share_passable",
    "furniture_cover",
    "legged_furniture_share",
    "target_visibility_mean",
    "interior_doors",
    "locked_doors",
    "openings",
)


def summarize(homes: list[dict[str, Any]], config: StatisticsConfig = StatisticsConfig()) -> dict[str, Any]:
    """Means (and ranges) over the homes; room sizes pooled over every room of the folder, as
    the paper's "108 rooms in 15 homes"; target visibility pooled over every free target too."""
    summary: dict[str, Any] = {key: _mean_range([float(h[key]) for h in homes]) for key in PER_HOME}
    areas = [a for h in homes for a in h["room_areas"]]
    targets = [v for h in homes for v in h["target_visibility"] if not math.isnan(v)]
    small = config.small_room
    summary["homes"] = len(homes)
    summary["rooms_total"] = len(areas)
    summary["mean_room_area"] = statistics.fmean(areas) if areas else math.nan
    summary["small_room_share"] = float(np.mean([a < small for a in areas])) if areas else math.nan
    summary["targets"] = len(targets)
    summary["target_visibility_pooled"] = statistics.fmean(targets) if targets else math.nan
    summary["targets_seen_nowhere"] = sum(v == 0 for v in targets)
    summary["episodes_failed"] = sum(h["episodes_failed"] for h in homes)
    return summary


# ======================================================================================
# tables
# ======================================================================================


def _fmt(stat: dict[str, float], digits: int = 1, scale: float = 1.0, unit: str = "") -> str:
    if math.isnan(stat["mean"]):
        return "-"
    m, lo, hi = (stat[k] * scale for k in ("mean", "min", "max"))
    return f"{m:.{digits}f}{unit} ({lo:.{digits}f}-{hi:.{digits}f})"


def summary_table(results: list[dict[str, Any]], config: StatisticsConfig) -> str:
    """One row per statistic, one column per folder: the mean over homes (range over homes)."""
    spec = robot_spec(config.robot)
    s = [r["summary"] for r in results]
    rows: list[tuple[str, list[str]]] = [
        ("homes", [str(x["homes"]) for x in s]),
        ("rooms per home (floor regions, every doorway closed)", [_fmt(x["rooms"]) for x in s]),
        ("rooms per home (`rooms` entries)", [_fmt(x["room_entries"]) for x in s]),
        ("mean room size, m² (net floor, pooled over rooms)", [f"{x['mean_room_area']:.1f} ({x['rooms_total']} rooms)" for x in s]),
        (f"rooms under {config.small_room:g} m²", [f"{100 * x['small_room_share']:.0f} %" for x in s]),
        ("narrowest passage on routes between rooms, m (per-home median over pairs of rooms)", [_fmt(x["route_bottleneck_median"], 2) for x in s]),
        ("narrowest interior doorway or opening in the file, m", [_fmt(x["narrowest_doorway"], 2) for x in s]),
        (f"free-space skeleton in passages under {config.narrow_width:g} m", [_fmt(x["skeleton_narrow_share"], 0, 100, " %") for x in s]),
        (f"... of the skeleton the robot fits (>= {2 * spec.base_radius:.2f} m)", [_fmt(x["skeleton_narrow_share_passable"], 0, 100, " %") for x in s]),
        ("furniture floor cover", [_fmt(x["furniture_cover"], 0, 100, " %") for x in s]),
        ("furniture items with legs", [_fmt(x["legged_furniture_share"], 0, 100, " %") for x in s]),
        (
            "free target visible from its room (share of standable positions; per-home mean)",
            [_fmt(x["target_visibility_mean"], 0, 100, " %") + f", {x['targets']} targets, {x['targets_seen_nowhere']} seen from nowhere" for x in s],
        ),
        ("closed interior doors per home", [_fmt(x["interior_doors"]) for x in s]),
        ("locked doors per home", [_fmt(x["locked_doors"]) for x in s]),
        ("leafless openings per home", [_fmt(x["openings"]) for x in s]),
    ]
    # the rows of the comparison that are settings, not properties of the homes; the
    # speed is what a default World drives the robot with (the description's limits where the
    # World has no base speed setting of its own)
    base_speed = getattr(WorldConfig(), "base_speed", None)
    driven = base_speed.applied_to(spec) if base_speed is not None else spec
    settings = [
        ("\"seen\" rule (semantic map cells of the target)", f"> {MapConfig().target_seen_min_cells - 1} cells of {100 * MapConfig().resolution:.1f} cm"),
        ("frontier point", f"`{DEFAULT_STRATEGY}` cluster"),
        ("base speed (the World's default)", f"{spec.name} {driven.max_linear_velocity:g} m/s, {driven.max_angular_velocity:g} rad/s"),
    ]
    rows += [(name, [value] * len(s)) for name, value in settings]
    header = "| statistic | " + " | ".join(r["folder"] for r in results) + " |"
    lines = [header, "|---|" + "---|" * len(results)]
    lines += [f"| {name} | " + " | ".join(cells) + " |" for name, cells in rows]
    return "\n".join(lines)


def home_table(result: dict[str, Any]) -> str:
    """One row per home of a folder."""
    head = "| home | rooms (entries) | mean room m² | route median m | skeleton < 1.2 m | cover | target visible | doors / locked / openings |"
    lines = [f"{result['folder']}:", "", head, "|---|---|---|---|---|---|---|---|"]
    for h in result["homes"]:
        lines.append(
            f"| {h['name']} | {h['rooms']} ({h['room_entries']}) | {h['mean_room_area']:.1f} | {h['route_bottleneck_median']:.2f} | "
            f"{100 * h['skeleton_narrow_share']:.0f} % | {100 * h['furniture_cover']:.0f} % | {100 * h['target_visibility_mean']:.0f} % | "
            f"{h['interior_doors']} / {h['locked_doors']} / {h['openings']} |"
        )
    return "\n".join(lines)


def _without_nan(value: Any) -> Any:
    """The value with every NaN (a statistic with nothing to measure) as None: JSON has no NaN."""
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: _without_nan(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_without_nan(v) for v in value]
    return value


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+", type=Path, help="folders of apartment files (each one's *.yaml, not its subfolders)")
    parser.add_argument("--episodes", type=int, default=3, help="episodes sampled per home for target visibility (seeds 0..N-1)")
    parser.add_argument("--robot", default=StatisticsConfig.robot, help="robot whose radius and camera are used")
    parser.add_argument("--camera-height", type=float, default=None, help="camera height in m (default: the robot's, from its URDF)")
    parser.add_argument("--resolution", type=float, default=StatisticsConfig.resolution, help="raster cell size in m")
    parser.add_argument("--json", type=Path, default=None, help="write every number, per home, to this JSON file")
    parser.add_argument("--per-home", action="store_true", help="also print one table per folder with a row per home")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    for folder in args.folders:
        if not folder.is_dir():
            parser.error(f"{folder}: not a folder (give folders of apartment files)")
    if args.episodes < 0:
        parser.error(f"--episodes must be 0 or more; got {args.episodes}")
    height = args.camera_height if args.camera_height is not None else camera_height(args.robot)
    config = StatisticsConfig(resolution=args.resolution, robot=args.robot, camera_height=height)
    log.info("robot %s: clearance %.3f m, camera at %.3f m", args.robot, robot_clearance(args.robot), height)
    catalog = object_catalog()
    started = time.perf_counter()
    results = [folder_statistics(folder, catalog, args.episodes, config) for folder in args.folders]
    elapsed = time.perf_counter() - started
    print(summary_table(results, config))
    if args.per_home:
        for result in results:
            print()
            print(home_table(result))
    print(f"\n{sum(r['summary']['homes'] for r in results)} homes, {args.episodes} episodes each, in {elapsed:.1f} s")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        payload = {"config": dataclasses.asdict(config), "seconds": elapsed, "folders": results}
        args.json.write_text(json.dumps(_without_nan(payload), indent=1, allow_nan=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
