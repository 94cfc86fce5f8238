"""Seeded generator of apartment files: varied, plausible homes for the interactive search.

The paper trains in 8 and evaluates in 7 iGibson apartments (design.md section 2). We
cannot ship those, so we generate homes with the same ingredients: 3 to 8 rooms on 40 to
150 m2, often a corridor several rooms open onto, hinged interior doors (closed at the
start of an episode), one or two locked doors leading outside, furniture that blocks
paths and sight, and strips along the walls where cabinets and drawer units may stand.

How a home is made (each step small and seeded):

1. a rectangular footprint is split into room rectangles: either a corridor strip with
   rooms on its sides (and maybe one room at its head), or recursive binary splits of the
   whole; sometimes a corner room is dropped to make an L-shaped home;
2. rooms get kinds by size (the largest is the living room, the smallest a bathroom);
3. doors: a random spanning tree of the room adjacency graph (the corridor as hub,
   bathrooms as leaves) plus up to two extra doors making loops, and 1 or 2 locked
   exterior doors in the outer wall; walls are the room edges minus the doorway gaps;
4. furniture per room kind, against walls or free-standing, kept 1 m away from doorways
   and rejected if it cuts the room's free space in two;
5. container areas: strips along the walls' inner faces clear of doorways and furniture.

Whatever comes out is checked (every room reachable from every other for a 0.3 m robot
with doors open, at least 6 m of container areas); a failed attempt is redrawn from the
next sub-seed, so a seed always gives the same apartment.

Run ``python -m himos_skills.sim.apartment_generator --out sim/apartments`` to rewrite the
shipped set (:data:`SHIPPED_SEEDS`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from scipy import ndimage

from himos_skills.errors import HimosError
from himos_skills.sim.apartment import FORMAT, Apartment, ContainerArea, Door, Furniture, Room, Split, Wall
from himos_skills.sim.occupancy import Grid, clearance_map, mark_polygon, rasterize, rect_slices, traversable

# --- the home's size -------------------------------------------------------------------
ROOM_COUNT = (3, 8)  # rooms per apartment, corridor included (inclusive)
FLOOR_AREA = (40.0, 150.0)  # m2, sum of the room rectangles (inclusive)
MIN_ROOM_SIDE = 2.2  # m; a smaller room leaves no space to turn a mobile base around
MAX_ROOM_ASPECT = 2.6  # longest over shortest side of any room but a corridor
MAX_ROOM_AREA = 42.0  # m2; larger rooms look like halls, not homes
FOOTPRINT_ASPECT = (1.0, 1.7)  # long over short side of the footprint rectangle
CORRIDOR_WIDTH = (1.2, 1.6)  # m
HEAD_ROOM_DEPTH = (3.2, 6.0)  # m, the room at the head of a corridor, along the corridor
PARALLEL_CUT_PROBABILITY = 0.3  # a corridor side may get a back room not touching it
L_SHAPE_PROBABILITY = 0.35
SNAP = 0.05  # m; plan coordinates are multiples of this (a builder's 5 cm)
COORD_DECIMALS = 3  # coordinates written to the millimetre
YAW_DECIMALS = 6  # yaws written to the micro-radian

WALL_HEIGHT = 2.4  # m
WALL_THICKNESS = 0.12  # m

# --- doors -----------------------------------------------------------------------------
DOOR_WIDTH = 0.9  # m, interior and exterior doorways alike (a real interior door)
DOOR_JAMB = 0.15  # m of wall kept between a doorway and the wall meeting its line
DOOR_NEAR_CORNER_PROBABILITY = 0.75  # doors usually sit close to a room's corner
DOOR_CORNER_SLACK = 0.3  # m; how far from the jamb minimum such a door may still sit
MIN_DOOR_SPACING = 1.2  # m between centres of doors in one wall line: 0.3 m of wall between
SWING_MARGIN = 0.1  # m by which a door's swept quarter-disc must miss another door's
SWING_SAMPLES = 9  # points per radius and arc when testing two swings against each other
EXTRA_DOORS = (0, 2)  # doors beyond the spanning tree, making loops (inclusive)
EXTERIOR_DOORS = (1, 2)  # locked doors in the outer wall (inclusive)
DOOR_PLACEMENT_TRIES = 12

# Kinds of the rooms between the largest (living room) and the smallest (bathroom), in the
# order a growing home gets them.
MID_SIZE_KINDS = ["bedroom", "kitchen", "bedroom", "office", "bedroom"]
SECOND_BATHROOM_PROBABILITY = 0.5  # of the largest homes, instead of a third bedroom

# A door swings into the more private of its two rooms (higher first).
SWING_PRIORITY = {"bathroom": 5, "bedroom": 4, "office": 4, "kitchen": 3, "living_room": 2, "corridor": 0}

# --- furniture -------------------------------------------------------------------------
FURNITURE_DOOR_CLEARANCE = 1.0  # m from any doorway: the leaf's swing and the way in stay free
FURNITURE_GAP = 0.05  # m between neighbouring items along a wall (never overlapping)
WALL_GAP = 0.02  # m between a wall face and the back of an item standing against it
FREE_STANDING_CLEARANCE = 0.85  # m around a free-standing item: a 0.6 m robot passes it
FREE_STANDING_YAW = 0.35  # rad, largest rotation of a rotatable free-standing item
CORNER_PROBABILITY = 0.5  # items against a wall often sit in a corner
PLACEMENT_TRIES = 30

# --- container areas -------------------------------------------------------------------
CONTAINER_DEPTH = 0.5  # m; the strip sits at half of it from the wall face
CONTAINER_HALF_WIDTH = 0.35  # m kept between a strip's end and a perpendicular wall face
CONTAINER_CLEARANCE = 0.8  # m from doorways and furniture
MIN_CONTAINER_AREA = 0.7  # m, shortest strip worth keeping
MIN_CONTAINER_TOTAL = 6.0  # m over the apartment: three cabinets 2 m apart must fit
CONTAINER_SAMPLE_STEP = 0.05  # m along a strip when testing clearance

# --- the acceptance check --------------------------------------------------------------
ROBOT_RADIUS = 0.3  # m, the largest shipped base's footprint radius (TIAGo, with margin)
CHECK_RESOLUTION = 0.05  # m per cell
LOCAL_WINDOW_MARGIN = 0.5  # m around a room when checking it alone (walls and doorways in)
MAX_ATTEMPTS = 400  # sub-seeds tried before a seed is declared unusable

# Fixed seeds of the shipped set, picked once by scanning seeds 100..399 so that each split
# covers 3..8 rooms and 40..150 m2 and holds L-shaped homes as well as rectangular ones.
SHIPPED_SEEDS: dict[str, int] = {
    "seen_01": 393,
    "seen_02": 113,
    "seen_03": 154,
    "seen_04": 171,
    "seen_05": 104,
    "seen_06": 177,
    "seen_07": 129,
    "seen_08": 380,
    "unseen_01": 284,
    "unseen_02": 281,
    "unseen_03": 161,
    "unseen_04": 230,
    "unseen_05": 381,
    "unseen_06": 311,
    "unseen_07": 354,
    # The validation split (docs/results.md, "Choosing the shipped selector"): the next seven
    # seeds after the scanned range, 400..406, taken as they came, none skipped or picked.
    "validation_01": 400,
    "validation_02": 401,
    "validation_03": 402,
    "validation_04": 403,
    "validation_05": 404,
    "validation_06": 405,
    "validation_07": 406,
}

Axis = Literal["x", "y"]


class GenerationError(HimosError):
    """No acceptable apartment came out of a seed within :data:`MAX_ATTEMPTS` sub-seeds."""


class _Reject(Exception):
    """One attempt failed a rule; the generator moves on to the next sub-seed."""


# ======================================================================================
# geometry helpers
# ======================================================================================


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle (x0 < x1, y0 < y1)."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def w(self) -> float:
        return self.x1 - self.x0

    @property
    def h(self) -> float:
        return self.y1 - self.y0

    @property
    def area(self) -> float:
        return self.w * self.h

    def side(self, axis: Axis) -> float:
        return self.w if axis == "x" else self.h

    def shrink(self, d: float) -> "Rect":
        return Rect(self.x0 + d, self.y0 + d, self.x1 - d, self.y1 - d)

    def corners(self) -> np.ndarray:
        return np.array([[self.x0, self.y0], [self.x1, self.y0], [self.x1, self.y1], [self.x0, self.y1]])


def _snap(value: float) -> float:
    return round(round(value / SNAP) * SNAP, COORD_DECIMALS)


def _r(value: float) -> float:
    return round(float(value), COORD_DECIMALS)


def box_distance(a: Rect, b: Rect) -> float:
    """Distance between two axis-aligned boxes (0 when they touch or overlap)."""
    dx = max(0.0, a.x0 - b.x1, b.x0 - a.x1)
    dy = max(0.0, a.y0 - b.y1, b.y0 - a.y1)
    if dx == 0.0 or dy == 0.0:  # side by side (the common case): the same value hypot gives, without the call
        return dx + dy
    return math.hypot(dx, dy)


def boxes_apart(a: Rect, b: Rect, clearance: float) -> bool:
    """Whether ``box_distance(a, b) >= clearance``, exactly; an axis that alone keeps them apart decides it without the rest.

    The generators ask this millions of times per apartment (every container slot and furniture
    draw against every obstacle); most pairs are far apart along one axis.
    """
    dx = max(0.0, a.x0 - b.x1, b.x0 - a.x1)
    if dx >= clearance:
        return True
    dy = max(0.0, a.y0 - b.y1, b.y0 - a.y1)
    if dy >= clearance:
        return True
    return box_distance(a, b) >= clearance


def _bounding_rect(points: np.ndarray) -> Rect:
    lo, hi = points.min(axis=0), points.max(axis=0)
    return Rect(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


def _close(a: float, b: float) -> bool:
    return abs(a - b) < 1e-6


# ======================================================================================
# 1. layout: the footprint split into room rectangles
# ======================================================================================


@dataclass
class _Space:
    rect: Rect
    corridor: bool = False


def _cut(rect: Rect, axis: Axis, position: float) -> tuple[Rect, Rect]:
    """Split ``rect`` by a line across ``axis`` at ``position`` (x = position for axis x)."""
    if axis == "x":
        return Rect(rect.x0, rect.y0, position, rect.y1), Rect(position, rect.y0, rect.x1, rect.y1)
    return Rect(rect.x0, rect.y0, rect.x1, position), Rect(rect.x0, position, rect.x1, rect.y1)


def _partition(rect: Rect, count: int, rng: np.random.Generator, along: Axis | None = None) -> list[Rect]:
    """Recursive binary splits of ``rect`` into ``count`` rooms no side shorter than the minimum.

    ``along`` restricts the cuts to lines across that axis (rooms on a corridor side all keep
    touching the corridor), except for an occasional cut parallel to it making a back room.
    """
    if count == 1:
        return [rect]
    if along is None:
        axis: Axis = ("x" if rect.w >= rect.h else "y") if rng.random() < 0.8 else ("y" if rect.w >= rect.h else "x")
    else:
        other: Axis = "y" if along == "x" else "x"
        deep = rect.side(other) >= 2 * MIN_ROOM_SIDE + SNAP
        axis = other if deep and count >= 3 and rng.random() < PARALLEL_CUT_PROBABILITY else along
        if axis == other:  # the back room is one room; the front part keeps touching the corridor
            return _back_room_split(rect, count, rng, along)
    length = rect.side(axis)
    if length < 2 * MIN_ROOM_SIDE:
        raise _Reject("room too small to split")
    first = int(rng.integers(1, count)) if count > 2 else 1
    lo = rect.x0 if axis == "x" else rect.y0
    fraction = first / count + rng.uniform(-0.12, 0.12)
    position = _snap(lo + min(max(fraction * length, MIN_ROOM_SIDE), length - MIN_ROOM_SIDE))
    a, b = _cut(rect, axis, position)
    return _partition(a, first, rng, along) + _partition(b, count - first, rng, along)


def _back_room_split(rect: Rect, count: int, rng: np.random.Generator, along: Axis) -> list[Rect]:
    """Cut a deep corridor side into a back room and a front part (which the caller keeps splitting).

    Which half is the front is not known here, so the back room is taken on a random side and
    the caller's adjacency graph links it through its neighbours.
    """
    other: Axis = "y" if along == "x" else "x"
    depth = rect.side(other)
    lo = rect.x0 if other == "x" else rect.y0
    position = _snap(lo + rng.uniform(MIN_ROOM_SIDE, depth - MIN_ROOM_SIDE))
    a, b = _cut(rect, other, position)
    back, front = (a, b) if rng.random() < 0.5 else (b, a)
    return [back] + _partition(front, count - 1, rng, along)


def _footprint(rng: np.random.Generator, area: float) -> Rect:
    aspect = rng.uniform(*FOOTPRINT_ASPECT)
    width = _snap(math.sqrt(area * aspect))
    return Rect(0.0, 0.0, width, _snap(area / width))


def _corridor_layout(
    rng: np.random.Generator, count: int, area: float, corridor_width: tuple[float, float] = CORRIDOR_WIDTH
) -> list[_Space]:
    """A corridor along the footprint's long side, rooms on one or both sides, maybe one at its head."""
    outer = _footprint(rng, area)
    corridor_w = _snap(rng.uniform(*corridor_width))
    head = count >= 4 and rng.random() < 0.6
    spaces: list[_Space] = []
    x_start = 0.0
    if head:
        x_start = _snap(rng.uniform(HEAD_ROOM_DEPTH[0], min(HEAD_ROOM_DEPTH[1], 0.45 * outer.w)))
        spaces.append(_Space(Rect(0.0, 0.0, x_start, outer.h)))
    side_rooms = count - 1 - int(head)
    two_sided = side_rooms >= 2 and outer.h >= 2 * MIN_ROOM_SIDE + corridor_w + 2 * SNAP
    if two_sided:
        y_lo = _snap(rng.uniform(MIN_ROOM_SIDE, outer.h - corridor_w - MIN_ROOM_SIDE))
        y_hi = _r(y_lo + corridor_w)
        below = Rect(x_start, 0.0, outer.w, y_lo)
        above = Rect(x_start, y_hi, outer.w, outer.h)
        n_below = int(np.clip(round(side_rooms * below.area / (below.area + above.area)), 1, side_rooms - 1))
        spaces += [_Space(r) for r in _partition(below, n_below, rng, "x")]
        spaces += [_Space(r) for r in _partition(above, side_rooms - n_below, rng, "x")]
    else:
        y_hi = outer.h
        y_lo = _r(outer.h - corridor_w)
        spaces += [_Space(r) for r in _partition(Rect(x_start, 0.0, outer.w, y_lo), side_rooms, rng, "x")]
    spaces.append(_Space(Rect(x_start, y_lo, outer.w, y_hi), corridor=True))
    return spaces


def _open_layout(rng: np.random.Generator, count: int, area: float) -> list[_Space]:
    """No corridor: the footprint split recursively, rooms opening onto each other."""
    return [_Space(r) for r in _partition(_footprint(rng, area), count, rng)]


def _drop_corner_room(spaces: list[_Space], rng: np.random.Generator) -> list[_Space]:
    """Remove one room at a corner of the footprint, making the home L-shaped."""
    x0 = min(s.rect.x0 for s in spaces)
    x1 = max(s.rect.x1 for s in spaces)
    y0 = min(s.rect.y0 for s in spaces)
    y1 = max(s.rect.y1 for s in spaces)
    corner = [
        i
        for i, s in enumerate(spaces)
        if not s.corridor
        and (_close(s.rect.x0, x0) or _close(s.rect.x1, x1))
        and (_close(s.rect.y0, y0) or _close(s.rect.y1, y1))
    ]
    if not corner:
        return spaces
    drop = int(rng.choice(corner))
    return [s for i, s in enumerate(spaces) if i != drop]


def _transform(spaces: list[_Space], rng: np.random.Generator) -> list[_Space]:
    """A random mirror and/or transpose, so corridors and head rooms face every way."""
    swap, flip_x, flip_y = (bool(v) for v in rng.integers(0, 2, size=3))
    x1 = max(s.rect.x1 for s in spaces)
    y1 = max(s.rect.y1 for s in spaces)
    out = []
    for s in spaces:
        r = s.rect
        if flip_x:
            r = Rect(_r(x1 - r.x1), r.y0, _r(x1 - r.x0), r.y1)
        if flip_y:
            r = Rect(r.x0, _r(y1 - r.y1), r.x1, _r(y1 - r.y0))
        if swap:
            r = Rect(r.y0, r.x0, r.y1, r.x1)
        out.append(_Space(r, s.corridor))
    return out


def _layout(rng: np.random.Generator) -> list[_Space]:
    """Room rectangles of one home, corridor flagged; raises _Reject when the draw is unusable."""
    count = int(rng.integers(ROOM_COUNT[0], ROOM_COUNT[1] + 1))
    area = rng.uniform(max(FLOOR_AREA[0], 12.0 * count), min(FLOOR_AREA[1], 22.0 * count + 30.0))
    l_shape = ROOM_COUNT[0] < count < ROOM_COUNT[1] and rng.random() < L_SHAPE_PROBABILITY
    drawn = count + int(l_shape)
    drawn_area = area * drawn / count
    corridor = drawn >= 5 or (drawn == 4 and rng.random() < 0.5)
    spaces = _corridor_layout(rng, drawn, drawn_area) if corridor else _open_layout(rng, drawn, drawn_area)
    if l_shape:
        spaces = _drop_corner_room(spaces, rng)
    spaces = _transform(spaces, rng)
    _check_layout(spaces)
    return spaces


def _check_layout(spaces: list[_Space]) -> None:
    total = sum(s.rect.area for s in spaces)
    if not (ROOM_COUNT[0] <= len(spaces) <= ROOM_COUNT[1]):
        raise _Reject(f"{len(spaces)} rooms")
    if not (FLOOR_AREA[0] <= total <= FLOOR_AREA[1]):
        raise _Reject(f"{total:.1f} m2")
    for s in spaces:
        short, long = sorted((s.rect.w, s.rect.h))
        if s.corridor:
            continue
        if short < MIN_ROOM_SIDE - 1e-6 or long / short > MAX_ROOM_ASPECT or s.rect.area > MAX_ROOM_AREA:
            raise _Reject("room shape")


# ======================================================================================
# 2. room kinds and names
# ======================================================================================


def _kinds(spaces: list[_Space], rng: np.random.Generator) -> list[str]:
    """Room kinds by size: the largest room is the living room, the smallest a bathroom.

    The mid-size rooms become bedrooms, a kitchen and an office in random order; a home
    of seven rooms besides its corridor gets a second bathroom (its second-smallest room)
    or a third bedroom.
    """
    kinds = ["corridor" if s.corridor else "" for s in spaces]
    order = sorted((i for i, s in enumerate(spaces) if not s.corridor), key=lambda i: -spaces[i].rect.area)
    kinds[order[0]] = "living_room"
    if len(order) >= 2:
        kinds[order[-1]] = "bathroom"
    middle = order[1:-1]
    wanted = MID_SIZE_KINDS[: len(middle)]
    if len(wanted) == len(MID_SIZE_KINDS) and rng.random() < SECOND_BATHROOM_PROBABILITY:
        kinds[middle[-1]] = "bathroom"
        middle, wanted = middle[:-1], wanted[:-1]
    shuffled = [middle[i] for i in rng.permutation(len(middle))]
    for i, kind in zip(shuffled, wanted, strict=True):
        kinds[i] = kind
    return kinds


def _names(kinds: list[str]) -> list[str]:
    """Room names from kinds, numbered where a kind repeats (bedroom_1, bedroom_2)."""
    counts = {k: kinds.count(k) for k in kinds}
    seen: dict[str, int] = {}
    names = []
    for k in kinds:
        seen[k] = seen.get(k, 0) + 1
        names.append(f"{k}_{seen[k]}" if counts[k] > 1 else k)
    return names


# ======================================================================================
# 3. doors and walls
# ======================================================================================


@dataclass(frozen=True)
class _Edge:
    """A piece of wall line: x = ``const`` (line "v") or y = ``const`` (line "h"), from lo to hi."""

    line: Literal["v", "h"]
    const: float
    lo: float
    hi: float

    @property
    def length(self) -> float:
        return self.hi - self.lo


@dataclass
class _Plan:
    """The home being built: rooms, doors (with their gaps) and furniture so far."""

    rects: list[Rect]
    kinds: list[str]
    names: list[str]
    doors: list[Door] = field(default_factory=list)
    gaps: list[tuple[_Edge, Door]] = field(default_factory=list)
    furniture: list[Furniture] = field(default_factory=list)


def _shared_edge(a: Rect, b: Rect) -> _Edge | None:
    """The wall piece two rooms share, if any."""
    for line, (a_hi, b_lo, a_lo2, a_hi2, b_lo2, b_hi2) in (
        ("v", (a.x1, b.x0, a.y0, a.y1, b.y0, b.y1)),
        ("v", (b.x1, a.x0, a.y0, a.y1, b.y0, b.y1)),
        ("h", (a.y1, b.y0, a.x0, a.x1, b.x0, b.x1)),
        ("h", (b.y1, a.y0, a.x0, a.x1, b.x0, b.x1)),
    ):
        if _close(a_hi, b_lo):
            lo, hi = max(a_lo2, b_lo2), min(a_hi2, b_hi2)
            if hi - lo > 1e-6:
                return _Edge(line, a_hi, lo, hi)  # type: ignore[arg-type]
    return None


def _room_edges(r: Rect) -> list[tuple[_Edge, tuple[float, float]]]:
    """The four edges of a room, each with the unit normal pointing into the room."""
    return [
        (_Edge("h", r.y0, r.x0, r.x1), (0.0, 1.0)),
        (_Edge("h", r.y1, r.x0, r.x1), (0.0, -1.0)),
        (_Edge("v", r.x0, r.y0, r.y1), (1.0, 0.0)),
        (_Edge("v", r.x1, r.y0, r.y1), (-1.0, 0.0)),
    ]


def _subtract(lo: float, hi: float, holes: Iterable[tuple[float, float]]) -> list[tuple[float, float]]:
    """The interval [lo, hi] minus the given sub-intervals."""
    pieces = [(lo, hi)]
    for h_lo, h_hi in holes:
        nxt = []
        for a, b in pieces:
            if h_hi <= a + 1e-9 or h_lo >= b - 1e-9:
                nxt.append((a, b))
                continue
            if h_lo > a + 1e-9:
                nxt.append((a, h_lo))
            if h_hi < b - 1e-9:
                nxt.append((h_hi, b))
        pieces = nxt
    return [(a, b) for a, b in pieces if b - a > 1e-6]


def _exterior_edges(rects: list[Rect], index: int) -> list[tuple[_Edge, tuple[float, float]]]:
    """Pieces of a room's edges on the outer wall (shared with no other room), with inward normals."""
    out = []
    for edge, normal in _room_edges(rects[index]):
        shared = [_shared_edge(rects[index], other) for j, other in enumerate(rects) if j != index]
        holes = [(s.lo, s.hi) for s in shared if s is not None and s.line == edge.line and _close(s.const, edge.const)]
        for lo, hi in _subtract(edge.lo, edge.hi, holes):
            out.append((_Edge(edge.line, edge.const, lo, hi), normal))
    return out


def _door_on_edge(edge: _Edge, gap_lo: float, into: tuple[float, float], name: str, locked: bool, width: float = DOOR_WIDTH) -> Door:
    """A door filling the gap [gap_lo, gap_lo + width] of ``edge``, hinged at the end nearer a wall."""
    gap_hi = gap_lo + width
    hinge_low = (gap_lo - edge.lo) <= (edge.hi - gap_hi)  # hinge beside the nearer perpendicular wall
    along = gap_lo if hinge_low else gap_hi
    if edge.line == "h":
        hinge = (_r(along), _r(edge.const))
        yaw = 0.0 if hinge_low else math.pi
    else:
        hinge = (_r(edge.const), _r(along))
        yaw = math.pi / 2 if hinge_low else -math.pi / 2
    left_normal = (-math.sin(yaw), math.cos(yaw))
    opens = "left" if left_normal[0] * into[0] + left_normal[1] * into[1] > 0 else "right"
    return Door(name=name, hinge=hinge, yaw=round(yaw, YAW_DECIMALS), width=width, opens=opens, locked=locked)


def _gap_positions(edge: _Edge, rng: np.random.Generator, width: float = DOOR_WIDTH) -> list[float]:
    """Candidate starts of a doorway gap on ``edge``, most near one of its ends."""
    lo, hi = edge.lo + DOOR_JAMB, edge.hi - DOOR_JAMB - width
    if hi < lo - 1e-9:
        return []
    hi = max(hi, lo)  # an edge just long enough leaves exactly one position
    out = []
    for _ in range(DOOR_PLACEMENT_TRIES):
        if rng.random() < DOOR_NEAR_CORNER_PROBABILITY:
            slack = rng.uniform(0.0, DOOR_CORNER_SLACK)
            start = lo + slack if rng.random() < 0.5 else hi - slack
        else:
            start = rng.uniform(lo, hi)
        out.append(min(max(_snap(start), lo), hi) if hi - lo > SNAP else lo)
    return out


def _place_door(
    plan: _Plan,
    edge: _Edge,
    into: tuple[float, float],
    name: str,
    locked: bool,
    rng: np.random.Generator,
    width: float = DOOR_WIDTH,
    compatible: Callable[[Door], bool] | None = None,
) -> bool:
    """Put a door on ``edge`` away from the other doors; False when no position fits.

    ``compatible``: a further test of a candidate (the v2 generator's leafless openings)."""
    for start in _gap_positions(edge, rng, width):
        door = _door_on_edge(edge, start, into, name, locked, width)
        if all(_doors_compatible(door, d) for d in plan.doors) and (compatible is None or compatible(door)):
            plan.doors.append(door)
            plan.gaps.append((_Edge(edge.line, edge.const, _r(start), _r(start + width)), door))
            return True
    return False


def _swing_points(door: Door) -> np.ndarray:
    """Points on the outline of the quarter-disc a door's leaf sweeps (closed to 90 degrees open)."""
    radii = np.linspace(0.0, door.width, SWING_SAMPLES)
    angles = door.yaw + door.swing_sign * np.linspace(0.0, math.pi / 2, SWING_SAMPLES)
    closed = np.stack([radii * math.cos(door.yaw), radii * math.sin(door.yaw)], axis=1)
    opened = np.stack([radii * door.normal[0], radii * door.normal[1]], axis=1)
    arc = door.width * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return np.concatenate([closed, opened, arc]) + np.asarray(door.hinge)


def _in_swing(points: np.ndarray, door: Door, margin: float) -> bool:
    """Whether any point lies within ``margin`` of the quarter-disc the door sweeps."""
    rel = points - np.asarray(door.hinge)
    along = rel @ np.array([math.cos(door.yaw), math.sin(door.yaw)])
    across = rel @ np.asarray(door.normal)
    inside = (np.hypot(along, across) <= door.width + margin) & (along >= -margin) & (across >= -margin)
    return bool(inside.any())


def _doors_compatible(a: Door, b: Door) -> bool:
    """Two doors may coexist: not crowding one wall line, and neither swings into the other."""
    dx, dy = b.hinge[0] - a.hinge[0], b.hinge[1] - a.hinge[1]
    off_line = abs(dx * math.sin(a.yaw) - dy * math.cos(a.yaw))  # b's hinge's distance from a's line
    collinear = abs(math.sin(a.yaw - b.yaw)) < 1e-3 and off_line < 1e-3
    if collinear and math.dist(a.center, b.center) < MIN_DOOR_SPACING:
        return False
    return not _swings_meet(a, b)


def _swings_meet(a: Door, b: Door) -> bool:
    """Whether two doors' swept areas overlap (or one swings into the other's doorway)."""
    return _in_swing(_swing_points(a), b, SWING_MARGIN) or _in_swing(_swing_points(b), a, SWING_MARGIN)


def _swing_into(plan: _Plan, a: int, b: int, edge: _Edge, rng: np.random.Generator) -> tuple[float, float]:
    """Unit normal of ``edge`` pointing into the room the door should swing into (the more private)."""
    pa, pb = SWING_PRIORITY.get(plan.kinds[a], 3), SWING_PRIORITY.get(plan.kinds[b], 3)
    target = a if pa > pb or (pa == pb and rng.random() < 0.5) else b
    r = plan.rects[target]
    if edge.line == "v":
        return (1.0, 0.0) if _close(r.x0, edge.const) else (-1.0, 0.0)
    return (0.0, 1.0) if _close(r.y0, edge.const) else (0.0, -1.0)


def _interior_doors(plan: _Plan, rng: np.random.Generator) -> None:
    """A random spanning tree of doors (corridor first, bathrooms as leaves), then loop doors."""
    n = len(plan.rects)
    edges = {}
    for a in range(n):
        for b in range(a + 1, n):
            e = _shared_edge(plan.rects[a], plan.rects[b])
            if e is not None and e.length >= DOOR_WIDTH + 2 * DOOR_JAMB:
                edges[(a, b)] = e
    hubs = [i for i, k in enumerate(plan.kinds) if k == "corridor"] or [plan.kinds.index("living_room")]
    joined = {hubs[0]}
    weight = {pair: rng.random() - (1.0 if "corridor" in (plan.kinds[pair[0]], plan.kinds[pair[1]]) else 0.0) for pair in edges}
    used: set[tuple[int, int]] = set()
    while len(joined) < n:
        frontier = [
            p for p in edges
            if p not in used and (p[0] in joined) != (p[1] in joined)
            and plan.kinds[p[0] if p[0] in joined else p[1]] != "bathroom"
        ]
        if not frontier:
            raise _Reject("rooms cannot all be joined by doors")
        pair = min(frontier, key=lambda p: weight[p])
        used.add(pair)
        if _place_door(plan, edges[pair], _swing_into(plan, *pair, edges[pair], rng), _door_name(plan, pair), False, rng):
            joined.update(pair)
    loops = [p for p in edges if p not in used and "bathroom" not in (plan.kinds[p[0]], plan.kinds[p[1]])]
    rng.shuffle(loops)
    for pair in loops[: int(rng.integers(EXTRA_DOORS[0], EXTRA_DOORS[1] + 1))]:
        _place_door(plan, edges[pair], _swing_into(plan, *pair, edges[pair], rng), _door_name(plan, pair), False, rng)


def _door_name(plan: _Plan, pair: tuple[int, int]) -> str:
    return f"door_{plan.names[pair[0]]}_{plan.names[pair[1]]}"


def _exterior_doors(plan: _Plan, rng: np.random.Generator) -> None:
    """1 or 2 locked doors in the outer wall: the entrance (corridor or living room) and maybe a balcony's."""
    preference = {"corridor": 0, "living_room": 1, "kitchen": 2, "bedroom": 3, "office": 3}
    rooms = [i for i, k in enumerate(plan.kinds) if k in preference]
    rooms.sort(key=lambda i: (preference[plan.kinds[i]], rng.random()))
    wanted = int(rng.integers(EXTERIOR_DOORS[0], EXTERIOR_DOORS[1] + 1))
    placed: list[int] = []
    for i in rooms:
        if len(placed) == wanted:
            break
        candidates = [(e, n) for e, n in _exterior_edges(plan.rects, i) if e.length >= DOOR_WIDTH + 2 * DOOR_JAMB]
        rng.shuffle(candidates)  # type: ignore[arg-type]
        for edge, inward in candidates:
            name = "entrance" if not placed else f"exit_{plan.names[i]}"
            if _place_door(plan, edge, inward, name, True, rng):
                placed.append(i)
                break
    if not placed:
        raise _Reject("no place for an entrance")


def _walls(plan: _Plan) -> list[Wall]:
    """Wall centre lines: the union of the room edges on each line, minus the doorway gaps."""
    lines: dict[tuple[str, float], list[tuple[float, float]]] = {}
    for r in plan.rects:
        for edge, _ in _room_edges(r):
            lines.setdefault((edge.line, edge.const), []).append((edge.lo, edge.hi))
    walls = []
    for (line, const), intervals in sorted(lines.items()):
        holes = [(g.lo, g.hi) for g, _ in plan.gaps if g.line == line and _close(g.const, const)]
        for lo, hi in _merge(intervals):
            for a, b in _subtract(lo, hi, holes):
                if line == "h":
                    walls.append(Wall(start=(_r(a), _r(const)), end=(_r(b), _r(const))))
                else:
                    walls.append(Wall(start=(_r(const), _r(a)), end=(_r(const), _r(b))))
    return walls


def _merge(intervals: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Union of intervals on a line (touching ones join)."""
    merged: list[list[float]] = []
    for lo, hi in sorted(intervals):
        if merged and lo <= merged[-1][1] + 1e-6:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    return [(a, b) for a, b in merged]


# ======================================================================================
# 4. furniture
# ======================================================================================


@dataclass(frozen=True)
class _Item:
    """A kind of furniture: ranges of its length along the wall, depth and height (m)."""

    name: str
    length: tuple[float, float]
    depth: tuple[float, float]
    height: tuple[float, float]
    against_wall: bool = True
    probability: float = 1.0  # chance the room gets one
    rotatable: bool = False  # a free-standing item that may stand at an angle


# Heights 0.4..2.0 m; wardrobes, shelves and fridges (>= 1.8 m) block the camera's view.
CATALOGUE: dict[str, list[_Item]] = {
    "living_room": [
        _Item("sofa", (1.8, 2.4), (0.85, 0.95), (0.75, 0.85)),
        _Item("shelf", (0.8, 1.6), (0.35, 0.4), (1.8, 2.0), probability=0.8),
        _Item("tv_stand", (1.2, 1.8), (0.4, 0.5), (0.45, 0.55), probability=0.7),
        _Item("coffee_table", (0.9, 1.2), (0.5, 0.7), (0.4, 0.45), against_wall=False, probability=0.8, rotatable=True),
        _Item("armchair", (0.8, 0.9), (0.8, 0.9), (0.8, 0.9), against_wall=False, probability=0.4, rotatable=True),
    ],
    "kitchen": [
        _Item("counter", (1.8, 3.2), (0.6, 0.6), (0.9, 0.9)),
        _Item("fridge", (0.6, 0.75), (0.65, 0.7), (1.8, 2.0)),
        _Item("dining_table", (1.0, 1.4), (0.7, 0.9), (0.74, 0.76), against_wall=False, probability=0.7),
    ],
    "bedroom": [
        _Item("bed", (0.9, 1.8), (1.95, 2.1), (0.45, 0.6)),
        _Item("wardrobe", (1.0, 2.0), (0.6, 0.62), (1.9, 2.0)),
        _Item("desk", (1.0, 1.4), (0.6, 0.7), (0.74, 0.76), probability=0.4),
    ],
    "office": [
        _Item("desk", (1.2, 1.6), (0.6, 0.8), (0.74, 0.76)),
        _Item("bookshelf", (0.8, 1.2), (0.33, 0.38), (1.9, 2.0)),
        _Item("filing_cabinet", (0.45, 0.5), (0.6, 0.6), (0.7, 1.3), probability=0.5),
    ],
    "bathroom": [
        _Item("bathtub", (1.6, 1.8), (0.7, 0.8), (0.55, 0.6), probability=0.8),
        _Item("washbasin", (0.6, 0.9), (0.45, 0.5), (0.85, 0.9)),
    ],
    "corridor": [],  # corridors stay clear: 1.2 m leave no room for furniture and a robot
}
# A home with no kitchen gets a kitchenette in its living room.
KITCHENETTE = _Item("kitchenette", (1.8, 2.6), (0.6, 0.6), (0.9, 0.9))


def _draw(rng: np.random.Generator, span: tuple[float, float]) -> float:
    return _snap(rng.uniform(*span)) if span[1] > span[0] else _r(span[0])


def _wall_candidate(inner: Rect, item: _Item, rng: np.random.Generator) -> Rect | None:
    """An item's footprint against a random wall of the room (``inner`` is the floor inside the wall faces)."""
    length, depth = _draw(rng, item.length), _draw(rng, item.depth)
    side = int(rng.integers(0, 4))  # 0 south, 1 north, 2 west, 3 east
    horizontal = side < 2
    span_lo, span_hi = (inner.x0, inner.x1) if horizontal else (inner.y0, inner.y1)
    if span_hi - span_lo < length or (inner.h if horizontal else inner.w) < depth + WALL_GAP:
        return None
    if rng.random() < CORNER_PROBABILITY:
        start = span_lo if rng.random() < 0.5 else span_hi - length
    else:
        start = rng.uniform(span_lo, span_hi - length)
    start = _r(start)
    a, b = start, _r(start + length)
    if side == 0:
        return Rect(a, _r(inner.y0 + WALL_GAP), b, _r(inner.y0 + WALL_GAP + depth))
    if side == 1:
        return Rect(a, _r(inner.y1 - WALL_GAP - depth), b, _r(inner.y1 - WALL_GAP))
    if side == 2:
        return Rect(_r(inner.x0 + WALL_GAP), a, _r(inner.x0 + WALL_GAP + depth), b)
    return Rect(_r(inner.x1 - WALL_GAP - depth), a, _r(inner.x1 - WALL_GAP), b)


def _free_candidate(inner: Rect, item: _Item, rng: np.random.Generator) -> Furniture | None:
    """A free-standing item somewhere in the room with space to pass it on every side."""
    length, depth = _draw(rng, item.length), _draw(rng, item.depth)
    yaw = round(float(rng.uniform(-FREE_STANDING_YAW, FREE_STANDING_YAW)), 3) if item.rotatable and rng.random() < 0.5 else 0.0
    if rng.random() < 0.5:
        length, depth = depth, length
    room = inner.shrink(FREE_STANDING_CLEARANCE + max(length, depth) / 2)
    if room.w < 0 or room.h < 0:
        return None
    cx, cy = _r(rng.uniform(room.x0, room.x1)), _r(rng.uniform(room.y0, room.y1))
    return Furniture(name=item.name, center=(cx, cy), size=(length, depth, _draw(rng, item.height)), yaw=yaw)


def _footprint_rect(f: Furniture) -> Rect:
    return _bounding_rect(f.corners())


def _gap_rects(plan: _Plan) -> list[Rect]:
    return [_bounding_rect(np.array([d.hinge, d.latch])) for d in plan.doors]


def _fits(plan: _Plan, candidate: Furniture, room_items: list[Furniture], free_standing: bool) -> bool:
    """Clear of doorways by 1 m and of the room's other items (by a passage, if free-standing)."""
    box = _footprint_rect(candidate)
    if any(box_distance(box, g) < FURNITURE_DOOR_CLEARANCE for g in _gap_rects(plan)):
        return False
    spacing = FREE_STANDING_CLEARANCE if free_standing else FURNITURE_GAP
    for other in room_items:
        needed = FREE_STANDING_CLEARANCE if other.name in _FREE_NAMES else spacing
        if box_distance(box, _footprint_rect(other)) < needed:
            return False
    return True


_FREE_NAMES = {item.name for items in CATALOGUE.values() for item in items if not item.against_wall}


def _room_stays_connected(base: Grid, room: Rect, items: Sequence[Furniture]) -> bool:
    """Whether the room's free space (for the robot) is still one piece with these items in it."""
    margin = LOCAL_WINDOW_MARGIN
    rows, cols = rect_slices(base, (room.x0 - margin, room.y0 - margin), (room.x1 + margin, room.y1 + margin))
    window = Grid(
        base.occupied[rows, cols].copy(),
        (base.origin[0] + cols.start * base.resolution, base.origin[1] + rows.start * base.resolution),
        base.resolution,
    )
    for f in items:
        mark_polygon(window, f.corners())
    free = clearance_map(window) > ROBOT_RADIUS
    inside = free[rect_slices(window, (room.x0, room.y0), (room.x1, room.y1))]
    _, count = ndimage.label(inside)
    return count == 1


def _furnish_room(plan: _Plan, index: int, base: Grid, rng: np.random.Generator) -> None:
    """Place the room kind's furniture one item at a time, each checked against the rules."""
    kind = plan.kinds[index]
    items = list(CATALOGUE.get(kind, []))
    if kind == "living_room" and "kitchen" not in plan.kinds:
        items.insert(1, KITCHENETTE)
    inner = plan.rects[index].shrink(WALL_THICKNESS / 2)
    placed: list[Furniture] = []
    for item in items:
        if rng.random() >= item.probability:
            continue
        for _ in range(PLACEMENT_TRIES):
            candidate = _candidate(inner, item, rng)
            if candidate is None or not _fits(plan, candidate, placed, not item.against_wall):
                continue
            if _room_stays_connected(base, plan.rects[index], placed + [candidate]):
                placed.append(candidate)
                break
    for f in placed:
        plan.furniture.append(f.model_copy(update={"name": f"{f.name}_{plan.names[index]}"}))


def _candidate(inner: Rect, item: _Item, rng: np.random.Generator) -> Furniture | None:
    if not item.against_wall:
        return _free_candidate(inner, item, rng)
    box = _wall_candidate(inner, item, rng)
    if box is None:
        return None
    height = _draw(rng, item.height)
    return Furniture(
        name=item.name,
        center=(_r((box.x0 + box.x1) / 2), _r((box.y0 + box.y1) / 2)),
        size=(_r(box.w), _r(box.h), height),
        yaw=0.0,
    )


# ======================================================================================
# 5. container areas
# ======================================================================================


def _container_areas(plan: _Plan) -> list[ContainerArea]:
    """Strips along each room's wall faces that keep clear of doorways and furniture.

    A strip is the line a container's centre may lie on: CONTAINER_DEPTH / 2 off the wall
    face, ending CONTAINER_HALF_WIDTH before the perpendicular walls' faces.
    """
    obstacles = _gap_rects(plan) + [_footprint_rect(f) for f in plan.furniture]
    areas = []
    for i, rect in enumerate(plan.rects):
        if plan.kinds[i] == "corridor":
            continue
        for edge, normal in _room_edges(rect):
            areas += _strips_on_edge(edge, normal, obstacles)
    return areas


def _strips_on_edge(edge: _Edge, normal: tuple[float, float], obstacles: list[Rect], clearance: float = CONTAINER_CLEARANCE) -> list[ContainerArea]:
    offset = WALL_THICKNESS / 2 + CONTAINER_DEPTH / 2
    margin = WALL_THICKNESS / 2 + CONTAINER_HALF_WIDTH
    along = np.arange(edge.lo + margin, edge.hi - margin + 1e-9, CONTAINER_SAMPLE_STEP)
    if along.size < 2:
        return []
    line = edge.const + offset * (normal[0] if edge.line == "v" else normal[1])
    ok = np.array([_band_clear(edge.line, line, s, obstacles, clearance) for s in along.tolist()])  # floats: numpy scalars made every comparison slow
    facing = round(math.atan2(normal[1], normal[0]), YAW_DECIMALS)
    strips = []
    for lo, hi in _runs(ok):
        a, b = along[lo], along[hi]
        if b - a < MIN_CONTAINER_AREA - 1e-9:
            continue
        if edge.line == "h":
            strips.append(ContainerArea(start=(_r(a), _r(line)), end=(_r(b), _r(line)), facing=facing))
        else:
            strips.append(ContainerArea(start=(_r(line), _r(a)), end=(_r(line), _r(b)), facing=facing))
    return strips


def _band_clear(line_kind: str, line: float, s: float, obstacles: list[Rect], clearance: float = CONTAINER_CLEARANCE) -> bool:
    """Whether a container centred at ``s`` on the strip (back to front) is far enough from all obstacles."""
    half = CONTAINER_DEPTH / 2
    if line_kind == "h":
        band = Rect(s, line - half, s, line + half)
    else:
        band = Rect(line - half, s, line + half, s)
    return all(boxes_apart(band, o, clearance) for o in obstacles)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) indices of the runs of True in a 1-D mask."""
    padded = np.concatenate([[False], mask, [False]]).astype(int)
    changes = np.flatnonzero(np.diff(padded))
    return [(int(a), int(b) - 1) for a, b in zip(changes[::2], changes[1::2], strict=True)]


# ======================================================================================
# the generator
# ======================================================================================


def _draft(plan: _Plan, name: str, split: str, walls: list[Wall], areas: Sequence[ContainerArea] = ()) -> Apartment:
    rooms = [
        Room(name=n, kind=k, min=(_r(r.x0), _r(r.y0)), max=(_r(r.x1), _r(r.y1)))
        for n, k, r in zip(plan.names, plan.kinds, plan.rects, strict=True)
    ]
    fields: dict[str, Any] = dict(
        format=FORMAT, name=name, split=split, wall_height=WALL_HEIGHT, wall_thickness=WALL_THICKNESS,
        rooms=rooms, walls=walls, doors=list(plan.doors), furniture=list(plan.furniture), container_areas=list(areas),
    )
    if areas:
        return Apartment(**fields)
    return Apartment.model_construct(**fields)  # an unfinished draft: no container areas yet


def _attempt(name: str, split: str, rng: np.random.Generator) -> Apartment:
    spaces = _layout(rng)
    kinds = _kinds(spaces, rng)
    plan = _Plan([s.rect for s in spaces], kinds, _names(kinds))
    _interior_doors(plan, rng)
    _exterior_doors(plan, rng)
    walls = _walls(plan)
    base = rasterize(_draft(plan, name, split, walls), CHECK_RESOLUTION, "open")
    for i in range(len(plan.rects)):
        _furnish_room(plan, i, base, rng)
    areas = _container_areas(plan)
    if sum(a.length for a in areas) < MIN_CONTAINER_TOTAL:
        raise _Reject("too little container area")
    apartment = _draft(plan, name, split, walls, areas)
    if not rooms_connected(apartment):
        raise _Reject("rooms not connected")
    return apartment


def rooms_connected(apartment: Apartment, robot_radius: float = ROBOT_RADIUS) -> bool:
    """With interior doors open, whether a robot of this radius can reach every room from every other.

    Each room's traversable cells must all lie in one connected component, the same for
    every room (so no room holds a pocket cut off by furniture either).
    """
    grid = rasterize(apartment, CHECK_RESOLUTION, "open")
    labels, _ = ndimage.label(traversable(grid, robot_radius))
    found: set[int] = set()
    for room in apartment.rooms:
        inside = labels[rect_slices(grid, room.min, room.max)]
        present = set(np.unique(inside[inside > 0]).tolist())
        if len(present) != 1:
            return False
        found |= present
    return len(found) == 1


def generate_apartment(name: str, split: Split, seed: int) -> Apartment:
    """The apartment of ``seed``: the first sub-seed (seed, 0), (seed, 1), ... that passes every check."""
    for attempt in range(MAX_ATTEMPTS):
        rng = np.random.default_rng([seed, attempt])
        try:
            return _attempt(name, split, rng)
        except _Reject:
            continue
    raise GenerationError(f"seed {seed}: no acceptable apartment in {MAX_ATTEMPTS} attempts")


# ======================================================================================
# writing files
# ======================================================================================

HEADER = (
    "# Generated by himos_skills.sim.apartment_generator from seed {seed}; do not edit by hand.\n"
    "# Regenerate with: python -m himos_skills.sim.apartment_generator --out sim/apartments/v1\n"
    "# Format reference: docs/apartment_format.md\n"
)
SEED_PATTERN = re.compile(r"^# Generated by .* from seed (-?\d+)", re.MULTILINE)


def _scalar(value: Any) -> str:
    """One YAML scalar as PyYAML's safe dumper writes it (quoted only where needed)."""
    text = yaml.safe_dump(value, default_flow_style=True, width=10**6)
    return text.removesuffix("\n").removesuffix("\n...").strip()


def _value(value: Any) -> str:
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_scalar(v) for v in value) + "]"
    if hasattr(type(value), "model_fields"):  # a nested model (furniture legs)
        return _mapping(value)
    return _scalar(value)


def _mapping(model: Any) -> str:
    """{key: value, ...} in the schema's key order; optional keys left unset (None) are left out."""
    pairs = [f"{key}: {_value(getattr(model, key))}" for key in type(model).model_fields if getattr(model, key) is not None]
    return "{" + ", ".join(pairs) + "}"


def _item(model: Any) -> str:
    """A list item in flow style on one line."""
    return "  - " + _mapping(model) + "\n"


def dump_apartment(apartment: Apartment, seed: int | None = None, header: str = HEADER) -> str:
    """The YAML text of an apartment: scalars first, then one line per room, wall, door, ...

    ``header`` (formatted with ``seed``) heads a generated file; without a seed the file gets
    a one-line pointer to the format instead.
    """
    out = [header.format(seed=seed) if seed is not None else "# Apartment file; format: docs/apartment_format.md\n"]
    for key in ("format", "name", "split", "wall_height", "wall_thickness"):
        out.append(f"{key}: {_scalar(getattr(apartment, key))}\n")
    lists = ("rooms", "walls", "doors", "openings", "furniture", "container_areas")
    for key in lists if apartment.format != FORMAT else [k for k in lists if k != "openings"]:  # format 1 has no openings
        items = getattr(apartment, key)
        out.append(f"{key}:{' []' if not items else ''}\n")
        out += [_item(item) for item in items]
    return "".join(out)


def save_apartment(apartment: Apartment, path: Path | str, seed: int | None = None, header: str = HEADER) -> Path:
    """Write an apartment file that :func:`~himos_skills.sim.apartment.load_apartment` reads back equal."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(dump_apartment(apartment, seed, header))
    return path


def read_generation_seed(path: Path | str) -> int | None:
    """The seed recorded in a generated file's header (None for a hand-written file)."""
    match = SEED_PATTERN.search(Path(path).read_text())
    return int(match.group(1)) if match else None


def main(argv: Sequence[str] | None = None) -> int:
    """Write the shipped v1 set (and optionally a plan PNG of each) into ``--out``."""
    from himos_skills.sim.shipped_apartments import main_for

    return main_for(1, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    raise SystemExit(main())
