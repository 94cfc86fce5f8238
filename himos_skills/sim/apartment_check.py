"""Geometry checks of an apartment: what the schema cannot see, each failure a located Problem.

The schema (:mod:`himos_skills.sim.apartment`) checks every value on its own: types, finite
numbers within the limits, positive lengths. A file can pass it and still be no home: its
outer wall deleted, a door floating in a room, a bedroom no robot can reach, a sofa in a
doorway. The generator never writes such homes (it checks its own, see
``docs/apartment_format.md``); people writing or editing files by hand do. These checks
run in :func:`~himos_skills.sim.apartment.load_apartment` on every load, and
``himos scenes check FILE...`` runs them on demand.

=====================  ===================================================================
check                  fails when
=====================  ===================================================================
``limits``             a number is not finite or lies outside the file limits (apartments
                       built in code skip the schema; the raster checks need this first)
``rooms_disjoint``     two room rectangles overlap
``walls_closed``       with every door shut, floor inside a room connects to the outside
                       (a flood fill from beyond the walls on a 5 cm raster)
``doors_on_walls``     a door's hinge or latch is not on a wall, the door is not in a
                       wall's line, or a wall runs through its doorway
``door_swings``        an interior door's swing meets a wall, another door's swing or a
                       doorway (it could not open all the way)
``furniture_placed``   furniture stands outside the rooms, across a wall's centre line, in a
                       doorway or in a door's swing
``container_areas``    a strip lies outside the rooms, is not against a wall along its
                       whole length, does not face away from that wall, or runs under
                       furniture or through a doorway
``rooms_reachable``    with interior doors open, a robot of the largest shipped radius cannot
                       reach a room (or a large part of one) from the rest of the home
=====================  ===================================================================

The raster checks use the generator's resolution and robot radius, so every home it writes
passes them by construction. Results are cached by the apartment's content: loading the same
home again costs one JSON dump.
"""

from __future__ import annotations

import dataclasses
import math
from collections import OrderedDict
from collections.abc import Callable, Iterable
from functools import cached_property

import numpy as np
from scipy import ndimage

from himos_skills.errors import Problem
from himos_skills.io.yaml_source import YamlDocument
from himos_skills.sim.apartment import (
    MAX_COORDINATE,
    MAX_EXTENT,
    WALL_THICKNESS_RANGE,
    Apartment,
    Door,
)
from himos_skills.sim.apartment_generator import CHECK_RESOLUTION, CONTAINER_DEPTH, ROBOT_RADIUS
from himos_skills.sim.occupancy import Grid, empty_grid, mark_polygon, rect_slices, room_mask, segment_box, traversable, wall_boxes

# How far a point may be from where it should be (a hinge from a wall's centre line, a corner
# of a piece of furniture outside its room) and how deep two shapes may overlap before it
# counts: 1 cm, ten times the millimetre files are written to, so hand-written yaws like
# 1.5708 (a latch 0.7 mm off) pass.
POSITION_TOLERANCE = 0.01  # m
# Two directions closer than this count as parallel (a door in a wall's line, a strip along
# a wall, a container facing square to its strip).
ANGLE_TOLERANCE = math.radians(2.0)  # rad
# Walls thinner than this many cells are thickened in the closure raster, so that a thin
# wall written as allowed (> 1 cm) still seals at 5 cm per cell. A band wider than one cell
# cannot be stepped across between 4-neighbours; two leave a margin, and the shipped walls
# (12 cm) are drawn as they are, sharing the raster with the reachability check.
SEAL_CELLS = 2
# A container centred on its strip has its back at most this far from the wall face (the
# generator puts it at the face; hand-written files often leave a few centimetres).
CONTAINER_BACK_GAP = 0.2  # m
# Floor of a room a robot cannot reach from the rest of the home, below which it is not
# reported: the corner behind a bed is no use to anyone but harms no episode.
MAX_POCKET_AREA = 0.5  # m², as episode sampling's POCKET_AREA
# The leaks of one room reported before the rest are summed up.
MAX_LEAKS_REPORTED = 3
SWING_SAMPLES = 16  # points on a door's swing arc
CACHE_SIZE = 256  # apartments whose results are kept


class Geometry:
    """An apartment's shapes, computed once and shared by the checks (wall boxes alone are
    needed by four of them)."""

    def __init__(self, apartment: Apartment) -> None:
        self.apartment = apartment
        self.thickness = apartment.wall_thickness

    @cached_property
    def wall_ends(self) -> tuple[np.ndarray, np.ndarray]:
        """Starts and ends of the walls' centre lines, (n, 2) each."""
        return (
            np.array([w.start for w in self.apartment.walls], dtype=float).reshape(-1, 2),
            np.array([w.end for w in self.apartment.walls], dtype=float).reshape(-1, 2),
        )

    @cached_property
    def wall_directions(self) -> np.ndarray:
        starts, ends = self.wall_ends
        return (ends - starts) / np.linalg.norm(ends - starts, axis=1, keepdims=True)

    @cached_property
    def wall_boxes(self) -> list[np.ndarray]:
        return wall_boxes(self.apartment.walls, self.thickness)

    @cached_property
    def passages(self) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
        """Every doorway as (key, label, one end, other end): the doors (hinge to latch), then
        the leafless openings (format 2). A doorway is a gap in a wall either way."""
        out = [(f"doors.{i}", f"door '{d.name}' (doors.{i})", np.asarray(d.hinge, float), np.asarray(d.latch, float)) for i, d in enumerate(self.apartment.doors)]
        out += [
            (f"openings.{i}", f"opening '{o.name}' (openings.{i})", np.asarray(o.start, float), np.asarray(o.end, float))
            for i, o in enumerate(self.apartment.openings)
        ]
        return out

    @cached_property
    def doorways(self) -> list[np.ndarray]:
        """The box filling each doorway of :attr:`passages` (a closed door's, locked or not)."""
        return [segment_box(a, b, self.thickness) for _, _, a, b in self.passages]

    @cached_property
    def interior(self) -> list[int]:
        """Indices of the doors that open."""
        return [i for i, d in enumerate(self.apartment.doors) if not d.locked]

    @cached_property
    def swings(self) -> list[np.ndarray]:
        """Swing polygons of the interior doors, in the order of :attr:`interior`."""
        return [swing_polygon(self.apartment.doors[i]) for i in self.interior]

    @cached_property
    def furniture(self) -> list[np.ndarray]:
        return [f.corners() for f in self.apartment.furniture]

    @cached_property
    def walls_grid(self) -> Grid:
        """Walls and locked doors on the check raster (what blocks with every door open)."""
        grid = empty_grid(self.apartment, CHECK_RESOLUTION)
        locked = [box for box, d in zip(self.doorways, self.apartment.doors) if d.locked]  # doors come first in doorways
        for corners in self.wall_boxes + locked:
            mark_box(grid, corners)
        return grid


Check = Callable[[Geometry], list[Problem]]


# ======================================================================================
# geometry helpers
# ======================================================================================


def point_segment_distance(points: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Distances (n, m) from each of n points to each of m segments."""
    seg = ends - starts  # (m, 2)
    lengths_sq = np.maximum((seg**2).sum(axis=1), 1e-12)
    rel = points[:, None, :] - starts[None, :, :]  # (n, m, 2)
    t = np.clip((rel * seg[None]).sum(axis=2) / lengths_sq[None], 0.0, 1.0)
    closest = starts[None] + t[..., None] * seg[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=2)


def segments_distance(a0: np.ndarray, a1: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Distance (m,) from the segment a0-a1 to each of m segments (0 where they cross)."""
    ends_d = np.minimum.reduce(
        [
            point_segment_distance(np.array([a0, a1]), starts, ends).min(axis=0),
            point_segment_distance(starts, a0[None], a1[None])[:, 0],
            point_segment_distance(ends, a0[None], a1[None])[:, 0],
        ]
    )

    def cross(o: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        return (p[..., 0] - o[..., 0]) * (q[..., 1] - o[..., 1]) - (p[..., 1] - o[..., 1]) * (q[..., 0] - o[..., 0])

    d1, d2 = cross(starts, ends, a0[None]), cross(starts, ends, a1[None])
    d3, d4 = cross(a0[None], a1[None], starts), cross(a0[None], a1[None], ends)
    crossing = (d1 * d2 < 0) & (d3 * d4 < 0)
    return np.where(crossing, 0.0, ends_d)


def overlap_depth(p: np.ndarray, q: np.ndarray) -> float:
    """How deep two convex polygons (k, 2) overlap: the smallest overlap of their projections on
    the edge normals of both (separating axis theorem); <= 0 when they are apart or touch."""
    edges = np.concatenate([np.roll(p, -1, axis=0) - p, np.roll(q, -1, axis=0) - q])
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
    lengths = np.hypot(normals[:, 0], normals[:, 1])
    normals = normals[lengths > 1e-12] / lengths[lengths > 1e-12, None]
    pp, qq = p @ normals.T, q @ normals.T
    return float((np.minimum(pp.max(axis=0), qq.max(axis=0)) - np.maximum(pp.min(axis=0), qq.min(axis=0))).min())


def _aabbs(polygons: list[np.ndarray]) -> np.ndarray:
    """(n, 4) boxes x0, y0, x1, y1 of the polygons."""
    if not polygons:
        return np.zeros((0, 4))
    if len({len(p) for p in polygons}) == 1:
        stacked = np.asarray(polygons)
        return np.concatenate([stacked.min(axis=1), stacked.max(axis=1)], axis=1)
    return np.array([[*p.min(axis=0), *p.max(axis=0)] for p in polygons])


def overlapping_pairs(a: list[np.ndarray], b: list[np.ndarray], tolerance: float = POSITION_TOLERANCE) -> list[tuple[int, int, float]]:
    """(i, j, depth) of the polygons of ``a`` and ``b`` overlapping deeper than ``tolerance``.

    Bounding boxes are compared first, all at once, so only close pairs pay for the exact test.
    """
    if not a or not b:
        return []
    ba, bb = _aabbs(a), _aabbs(b)
    close = (
        (np.minimum(ba[:, None, 2], bb[None, :, 2]) - np.maximum(ba[:, None, 0], bb[None, :, 0]) > tolerance)
        & (np.minimum(ba[:, None, 3], bb[None, :, 3]) - np.maximum(ba[:, None, 1], bb[None, :, 1]) > tolerance)
    )
    out = []
    for i, j in zip(*np.nonzero(close), strict=True):
        depth = overlap_depth(a[i], b[j])
        if depth > tolerance:
            out.append((int(i), int(j), depth))
    return out


def swing_polygon(door: Door, samples: int = SWING_SAMPLES) -> np.ndarray:
    """The quarter-disc a door's leaf sweeps from closed to 90 degrees open (inscribed polygon)."""
    angles = door.yaw + door.swing_sign * np.linspace(0.0, math.pi / 2, samples)
    arc = np.asarray(door.hinge) + door.width * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return np.vstack([np.asarray(door.hinge)[None], arc])


def mark_box(grid: Grid, corners: np.ndarray) -> None:
    """:func:`~himos_skills.sim.occupancy.mark_polygon`, with a fast path for axis-aligned boxes.

    Most boxes (walls, doors, unrotated furniture) run along the axes, and a slice marks one
    in microseconds where skimage's polygon fill takes a quarter of a millisecond; the checks
    run on every load. The slice takes the cells whose centres lie in the closed box; skimage
    differs from that at most on the box's boundary, by a cell.
    """
    x0, y0 = corners.min(axis=0)
    x1, y1 = corners.max(axis=0)
    if len(corners) != 4 or not all(((c[0] in (x0, x1)) and (c[1] in (y0, y1))) for c in corners.tolist()):
        mark_polygon(grid, corners)
        return
    rows, cols = grid.occupied.shape
    r0 = min(max(math.ceil((y0 - grid.origin[1]) / grid.resolution - 0.5), 0), rows)
    r1 = min(max(math.floor((y1 - grid.origin[1]) / grid.resolution - 0.5) + 1, r0), rows)
    c0 = min(max(math.ceil((x0 - grid.origin[0]) / grid.resolution - 0.5), 0), cols)
    c1 = min(max(math.floor((x1 - grid.origin[0]) / grid.resolution - 0.5) + 1, c0), cols)
    grid.occupied[r0:r1, c0:c1] = True


def _cross(directions: np.ndarray, v: np.ndarray) -> np.ndarray:
    """z of the cross products of (n, 2) directions with one vector (np.cross is slow for 2-D)."""
    return directions[:, 0] * v[1] - directions[:, 1] * v[0]


def _unit(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])


def _fmt(point: Iterable[float]) -> str:
    return "(" + ", ".join(f"{v:.2f}" for v in point) + ")"


def _room_of(apartment: Apartment, point: np.ndarray, tolerance: float = POSITION_TOLERANCE) -> int | None:
    for i, room in enumerate(apartment.rooms):
        if room.contains(float(point[0]), float(point[1]), -tolerance):
            return i
    return None


# ======================================================================================
# the checks
# ======================================================================================


def check_limits(apartment: Apartment) -> list[Problem]:
    """Every number finite and within the file limits, the whole within MAX_EXTENT.

    The schema enforces this on load; an apartment built with ``model_construct`` (the
    generator's drafts, a test) skips the schema, and the raster checks below must not be
    handed a grid of a million metres.
    """
    problems = []
    t = apartment.wall_thickness
    if not (isinstance(t, (int, float)) and math.isfinite(t) and WALL_THICKNESS_RANGE[0] < t <= WALL_THICKNESS_RANGE[1]):
        problems.append(Problem("wall_thickness", f"must be a number in ({WALL_THICKNESS_RANGE[0]}, {WALL_THICKNESS_RANGE[1]}] m; got {t!r}"))
    points = apartment.key_points()
    for key, point in points:
        if not all(math.isfinite(v) for v in point):
            problems.append(Problem(key, f"must be finite numbers; got {tuple(point)}"))
        elif max(abs(v) for v in point) > MAX_COORDINATE + MAX_EXTENT:  # latches and corners may stick out a little
            problems.append(Problem(key, f"must lie within {MAX_COORDINATE:g} m of the origin; got {_fmt(point)}"))
    for i, door in enumerate(apartment.doors):
        if not (math.isfinite(door.yaw) and math.isfinite(door.width)):
            problems.append(Problem(f"doors.{i}", "yaw and width must be finite numbers"))
    if problems:
        return problems
    pts = np.array([p for _, p in points], dtype=float)
    span = pts.max(axis=0) - pts.min(axis=0)
    if (span > MAX_EXTENT).any():
        problems.append(Problem("", f"the apartment spans {span[0]:.1f} m x {span[1]:.1f} m; at most {MAX_EXTENT:g} m in x and in y are allowed"))
    return problems


def check_rooms_disjoint(geo: Geometry) -> list[Problem]:
    """Room rectangles may share edges but not floor: the floor area is the sum of the rooms."""
    problems = []
    rooms = geo.apartment.rooms
    lo = np.array([r.min for r in rooms])
    hi = np.array([r.max for r in rooms])
    dx = np.minimum(hi[:, None, 0], hi[None, :, 0]) - np.maximum(lo[:, None, 0], lo[None, :, 0])
    dy = np.minimum(hi[:, None, 1], hi[None, :, 1]) - np.maximum(lo[:, None, 1], lo[None, :, 1])
    for i, j in zip(*np.nonzero((dx > POSITION_TOLERANCE) & (dy > POSITION_TOLERANCE)), strict=True):
        if i < j:
            problems.append(
                Problem(
                    f"rooms.{j}",
                    f"room '{rooms[j].name}' overlaps room '{rooms[i].name}' (rooms.{i}) by {dx[i, j]:.2f} m x {dy[i, j]:.2f} m; "
                    "neighbouring rooms should share an edge, not floor",
                )
            )
    return problems


def check_doors_on_walls(geo: Geometry) -> list[Problem]:
    """A door fills a gap in a wall: both its ends on walls, in a wall's line, nothing through it."""
    problems = []
    starts, ends = geo.wall_ends
    half = geo.thickness / 2
    passages = geo.passages
    if not passages:
        return []
    ends_of_doors = np.array([p for _, _, a, b in passages for p in (a, b)], dtype=float).reshape(-1, 2)
    distances = point_segment_distance(ends_of_doors, starts, ends).reshape(len(passages), 2, -1)
    for i, (key, label, hinge, latch) in enumerate(passages):
        is_door = key.startswith("doors.")
        first, second = ("hinge", "latch (hinge + width along yaw)") if is_door else ("start", "end")
        distance = distances[i]
        on_wall = distance <= POSITION_TOLERANCE
        if not on_wall[0].any():
            k = int(np.argmin(distance[0]))
            problems.append(
                Problem(
                    f"{key}.{'hinge' if is_door else 'start'}",
                    f"{label}: the {first} {_fmt(hinge)} is not on a wall (nearest, walls.{k}, is {distance[0, k]:.2f} m away); "
                    "it must lie on a wall's centre line at one end of the doorway",
                )
            )
        if not on_wall[1].any():
            k = int(np.argmin(distance[1]))
            problems.append(
                Problem(
                    key if is_door else f"{key}.end",
                    f"{label}: the {second} {_fmt(latch)} is not on a wall (nearest, walls.{k}, is "
                    f"{distance[1, k]:.2f} m away); the doorway must span its gap from wall end to wall end"
                    + ("; check yaw and width" if is_door else ""),
                )
            )
        if not (on_wall[0].any() and on_wall[1].any()):
            continue
        along = (latch - hinge) / np.linalg.norm(latch - hinge)
        parallel = np.abs(_cross(geo.wall_directions, along)) < math.sin(ANGLE_TOLERANCE)
        if not ((on_wall[0] | on_wall[1]) & parallel).any():
            yaw = math.atan2(along[1], along[0])
            problems.append(
                Problem(
                    f"{key}.yaw" if is_door else key,
                    f"{label}: no wall it touches runs along it (yaw {yaw:.3f} rad); a doorway stands in a wall's line"
                    + (", yaw pointing along the wall from hinge to latch" if is_door else ""),
                )
            )
            continue
        # the doorway, less the wall thickness at each end (a perpendicular wall may end there)
        inset = half + POSITION_TOLERANCE
        if float(np.linalg.norm(latch - hinge)) > 2 * inset:
            through = segments_distance(hinge + inset * along, latch - inset * along, starts, ends) < half - POSITION_TOLERANCE
            for k in np.flatnonzero(through)[:1]:
                problems.append(
                    Problem(
                        key,
                        f"{label}: walls.{k} runs through its doorway from {_fmt(hinge)} to {_fmt(latch)}; a doorway is a gap "
                        "between wall segments: end the wall at one end of it and start it again at the other",
                    )
                )
    return problems


def check_door_swings(geo: Geometry) -> list[Problem]:
    """An interior door swings open through free air: no wall, other swing or doorway in the way."""
    problems = []
    doors, interior = geo.apartment.doors, geo.interior
    for a, k, depth in overlapping_pairs(geo.swings, geo.wall_boxes):
        problems.append(
            Problem(
                f"doors.{interior[a]}",
                f"door '{doors[interior[a]].name}' swings into walls.{k} ({depth:.2f} m deep) and could not open all the way; "
                "hinge it at the other end of its doorway, or make it open to the other side",
            )
        )
    for a, b, depth in overlapping_pairs(geo.swings, geo.swings):
        if a < b:
            problems.append(
                Problem(
                    f"doors.{interior[b]}",
                    f"doors '{doors[interior[a]].name}' and '{doors[interior[b]].name}' swing into each other ({depth:.2f} m deep); "
                    "move one along its wall or make it open the other way",
                )
            )
    for a, k, _ in overlapping_pairs(geo.swings, geo.doorways):
        if interior[a] != k:
            problems.append(
                Problem(
                    f"doors.{interior[a]}",
                    f"door '{doors[interior[a]].name}' swings into the doorway of {geo.passages[k][1]}; "
                    "move one along its wall or make it open the other way",
                )
            )
    return problems


def check_furniture_placed(geo: Geometry) -> list[Problem]:
    """Furniture stands in the rooms, clear of walls, doorways and the swing of interior doors."""
    problems = []
    apartment = geo.apartment
    furniture, doors = apartment.furniture, apartment.doors
    for i, (item, corners) in enumerate(zip(furniture, geo.furniture, strict=True)):
        outside = [c for c in corners if _room_of(apartment, c) is None]
        if outside:
            problems.append(
                Problem(
                    f"furniture.{i}.center",
                    f"furniture '{item.name}' reaches outside every room (corner {_fmt(outside[0])}); furniture stands on the floor of a room",
                )
            )
    # up to the wall's centre line is sloppy but harmless (a sofa drawn against the room's
    # edge instead of the wall's face); beyond it the piece stands across the wall
    for i, k, depth in overlapping_pairs(geo.furniture, geo.wall_boxes, geo.thickness / 2 + POSITION_TOLERANCE):
        problems.append(
            Problem(
                f"furniture.{i}",
                f"furniture '{furniture[i].name}' stands {depth:.2f} m deep in walls.{k}, past its centre line; "
                "move it off the wall (its back at the wall face)",
            )
        )
    for i, k, _ in overlapping_pairs(geo.furniture, geo.doorways):
        problems.append(Problem(f"furniture.{i}", f"furniture '{furniture[i].name}' stands in the doorway of {geo.passages[k][1]}"))
    for i, k, _ in overlapping_pairs(geo.furniture, geo.swings):
        door = geo.interior[k]
        problems.append(
            Problem(
                f"furniture.{i}",
                f"furniture '{furniture[i].name}' stands in the swing of door '{doors[door].name}' (doors.{door}), which could not open; "
                "keep the quarter circle of the door's width beside its hinge free",
            )
        )
    return problems


def check_container_areas(geo: Geometry) -> list[Problem]:
    """Each strip lies in the rooms, along a wall behind it, facing away from it, clear of
    furniture and doorways (a container centred anywhere on it must stand back to the wall)."""
    problems = []
    apartment = geo.apartment
    starts, ends = geo.wall_ends
    offset = geo.thickness / 2 + CONTAINER_DEPTH / 2  # strip to wall centre line, container back at the face
    bands: list[np.ndarray] = []
    for i, area in enumerate(apartment.container_areas):
        key = f"container_areas.{i}"
        a, b = np.asarray(area.start, float), np.asarray(area.end, float)
        where = f"container area from {_fmt(a)} to {_fmt(b)}"
        for name, point in (("start", a), ("end", b)):
            if _room_of(apartment, point) is None:
                problems.append(Problem(f"{key}.{name}", f"{where}: its {name} lies outside every room"))
        u = (b - a) / area.length
        front = _unit(area.facing)
        back = -front
        bands.append(np.array([a + back * CONTAINER_DEPTH / 2, b + back * CONTAINER_DEPTH / 2, b + front * CONTAINER_DEPTH / 2, a + front * CONTAINER_DEPTH / 2]))
        if abs(float(u @ front)) > math.sin(ANGLE_TOLERANCE):
            problems.append(
                Problem(
                    f"{key}.facing",
                    f"{where}: facing {area.facing:.3f} rad is not square to the strip; "
                    "it must point perpendicular to the strip, into the room (away from the wall behind it)",
                )
            )
            continue
        # walls along the strip, behind it (opposite to facing), at the distance that puts a
        # container's back at their face (give or take CONTAINER_BACK_GAP)
        parallel = np.abs(_cross(geo.wall_directions, u)) < math.sin(ANGLE_TOLERANCE)
        behind = (starts - a) @ back
        candidates = np.flatnonzero(parallel & (behind >= offset - POSITION_TOLERANCE) & (behind <= offset + CONTAINER_BACK_GAP))
        if candidates.size == 0:
            problems.append(
                Problem(
                    key,
                    f"{where} has no wall behind it: a strip runs parallel to a wall, {offset:.2f} to {offset + CONTAINER_BACK_GAP:.2f} m "
                    f"from its centre line (wall_thickness / 2 + {CONTAINER_DEPTH / 2} m puts a container's back at the wall face), "
                    "with facing pointing away from the wall",
                )
            )
            continue
        reach = 0.0  # how far along the strip the walls behind it reach without a gap
        for lo, hi in sorted(
            (min(p, q), max(p, q)) for p, q in zip((starts[candidates] - a) @ u, (ends[candidates] - a) @ u, strict=True)
        ):
            if lo > reach + POSITION_TOLERANCE:
                break
            reach = max(reach, hi)
        if reach < area.length - POSITION_TOLERANCE:
            problems.append(
                Problem(
                    key,
                    f"{where} runs past the end of the wall behind it at {_fmt(a + u * max(reach, 0.0))} (a doorway or the end of the "
                    "wall); a container there would stand with nothing at its back",
                )
            )
    for i, k, _ in overlapping_pairs(bands, geo.furniture):
        problems.append(Problem(f"container_areas.{i}", f"container area {i} runs under furniture '{apartment.furniture[k].name}' (furniture.{k})"))
    for i, k, _ in overlapping_pairs(bands, geo.doorways):
        problems.append(Problem(f"container_areas.{i}", f"container area {i} runs through the doorway of {geo.passages[k][1]}"))
    return problems


def check_walls_closed(geo: Geometry) -> list[Problem]:
    """With every door shut, no floor inside a room connects to the outside of the apartment.

    Walls and doors are drawn on a 5 cm raster (furniture is left out: a wardrobe is no wall)
    and the free space is flood-filled from beyond the outer walls. Where the fill enters a
    room there is a gap: a missing wall, a wall stopping short of its neighbour, a doorway
    without a door, or a room rectangle reaching past the walls. Gaps narrower than about a
    cell are not seen; no robot passes them.
    """
    apartment = geo.apartment
    resolution = CHECK_RESOLUTION
    thickness = max(geo.thickness, SEAL_CELLS * resolution)
    if thickness == geo.thickness:
        grid = dataclasses.replace(geo.walls_grid, occupied=geo.walls_grid.occupied.copy())
    else:
        grid = empty_grid(apartment, resolution)
        for corners in wall_boxes(apartment.walls, thickness):
            mark_box(grid, corners)
    # every door shut, lengthened by a cell at both ends: a door's box and its jamb's meet
    # exactly, and a line of cell centres on that seam belongs to neither
    for d in apartment.doors:
        mark_box(grid, segment_box(np.asarray(d.hinge, float), np.asarray(d.latch, float), thickness, resolution, resolution))
    labels, _ = ndimage.label(~grid.occupied)
    border = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    outside = np.isin(labels, border[border > 0])
    rooms = room_mask(apartment, grid)
    if not (outside & rooms).any():
        return []
    # the cells where the fill crosses from outside every room into one: the gaps
    crossing = outside & rooms & ndimage.binary_dilation(outside & ~rooms)
    gaps, _ = ndimage.label(crossing, structure=np.ones((3, 3)))
    starts, ends = geo.wall_ends
    wall_points = np.concatenate([starts, ends])
    problems: list[Problem] = []
    per_room: dict[int, int] = {}
    for index, cells in enumerate(ndimage.find_objects(gaps), start=1):
        rows, cols = np.nonzero(gaps[cells] == index)
        xs, ys = grid.cell_to_world(rows + cells[0].start, cols + cells[1].start)
        centre = np.array([xs.mean(), ys.mean()])
        length = max(xs.max() - xs.min(), ys.max() - ys.min()) + resolution
        room = _room_of(apartment, np.array([xs[0], ys[0]]), resolution)
        room = 0 if room is None else room  # a crossing cell's centre lies in a room by construction
        per_room[room] = per_room.get(room, 0) + 1
        if per_room[room] > MAX_LEAKS_REPORTED:
            continue
        nearest = int(np.argmin(np.linalg.norm(wall_points - centre, axis=1)))
        wall, end = nearest % len(starts), "start" if nearest < len(starts) else "end"
        problems.append(
            Problem(
                f"rooms.{room}",
                f"room '{apartment.rooms[room].name}' is open to the outside at {_fmt(centre)} over about {length:.2f} m with every "
                f"door shut (nearest wall end: walls.{wall}.{end}); walls must close the rooms except at doors: a wall is missing "
                "or stops short there, or the room's rectangle reaches past the walls",
            )
        )
    for room, n in per_room.items():
        if n > MAX_LEAKS_REPORTED:
            problems.append(Problem(f"rooms.{room}", f"room '{apartment.rooms[room].name}' has {n - MAX_LEAKS_REPORTED} more gaps to the outside"))
    return problems


def check_rooms_reachable(geo: Geometry) -> list[Problem]:
    """With interior doors open, a robot of radius ROBOT_RADIUS reaches every room from the rest.

    The generator's own test (``rooms_connected``), on the same raster: the floor the robot
    may centre on splits into connected pieces, and the largest is where episodes start. A
    room with none of its floor in it cannot be reached; a room with a piece of at least
    MAX_POCKET_AREA elsewhere has a part no robot gets to (cut off by furniture, say).
    """
    apartment = geo.apartment
    grid = dataclasses.replace(geo.walls_grid, occupied=geo.walls_grid.occupied.copy())
    for corners in geo.furniture:
        mark_box(grid, corners)
    grid = dataclasses.replace(grid, rooms=room_mask(apartment, grid))
    labels, count = ndimage.label(traversable(grid, ROBOT_RADIUS))
    sizes = np.bincount(labels.ravel(), minlength=count + 1)
    sizes[0] = 0
    main = int(np.argmax(sizes))  # 0 when nothing is traversable
    cell_area = grid.resolution**2
    problems = []
    for i, room in enumerate(apartment.rooms):
        rows_slice, cols_slice = rect_slices(grid, room.min, room.max)
        inside = labels[rows_slice, cols_slice]
        pieces = np.bincount(inside.ravel(), minlength=count + 1)
        pieces[0] = 0
        if not pieces.any():
            problems.append(
                Problem(f"rooms.{i}", f"room '{room.name}' has no floor a robot of radius {ROBOT_RADIUS} m can stand on (too small, or filled with furniture)")
            )
            continue
        if pieces[main] == 0:
            problems.append(
                Problem(
                    f"rooms.{i}",
                    f"room '{room.name}' cannot be reached from the rest of the home with the interior doors open (robot radius "
                    f"{ROBOT_RADIUS} m): add a door, widen its doorway or move the furniture blocking the way",
                )
            )
            continue
        for piece in np.flatnonzero(pieces):
            if piece == main or pieces[piece] * cell_area < MAX_POCKET_AREA:
                continue
            rows, cols = np.nonzero(inside == piece)
            x, y = grid.cell_to_world(int(rows.mean()) + rows_slice.start, int(cols.mean()) + cols_slice.start)
            problems.append(
                Problem(
                    f"rooms.{i}",
                    f"room '{room.name}': {pieces[piece] * cell_area:.1f} m² of its floor near {_fmt((x, y))} cannot be reached from the "
                    f"rest of the home (robot radius {ROBOT_RADIUS} m); furniture or walls cut it off",
                )
            )
    return problems


# Cheap checks first, the raster checks (closure, reachability) last; all of them only on a
# home whose numbers are sane (check_limits), so no raster is ever absurdly large.
CHECKS: tuple[tuple[str, Check], ...] = (
    ("rooms_disjoint", check_rooms_disjoint),
    ("doors_on_walls", check_doors_on_walls),
    ("door_swings", check_door_swings),
    ("furniture_placed", check_furniture_placed),
    ("container_areas", check_container_areas),
    ("walls_closed", check_walls_closed),
    ("rooms_reachable", check_rooms_reachable),
)

_CACHE: OrderedDict[str, tuple[Problem, ...]] = OrderedDict()


def find_problems(apartment: Apartment) -> tuple[Problem, ...]:
    """Every check's problems, uncached and without lines (see :func:`check_apartment`)."""
    limits = check_limits(apartment)
    if limits:
        return tuple(limits)
    geo = Geometry(apartment)
    return tuple(p for _, check in CHECKS for p in check(geo))


def check_apartment(apartment: Apartment, document: YamlDocument | None = None) -> list[Problem]:
    """Every geometry problem of an apartment (empty when it is sound), each with its key and,
    given the document it was read from, its line.

    Results are cached by the apartment's content, so loading one home many times (every
    env, every test) checks it once.
    """
    key = apartment.digest
    if key in _CACHE:
        _CACHE.move_to_end(key)
        found = _CACHE[key]
    else:
        found = find_problems(apartment)
        _CACHE[key] = found
        if len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
    if document is None:
        return list(found)
    return [dataclasses.replace(p, line=document.line_of(p.key)) for p in found]
