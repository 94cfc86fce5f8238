"""Seeded generator of the v2 homes: as small, narrow and cluttered as the paper's iGibson homes.

The v1 homes (:mod:`himos_skills.sim.apartment_generator`) let every method saturate: 5.3
rooms of 18.6 m2, every doorway 0.9 m, furniture as solid boxes in open floor, five closed
doors. The paper's iGibson 2.0 homes (issue #18, from the authors' released maps) have about
7.2 rooms of 12.4 m2 including closets and WCs, passages of 0.75 to 0.95 m, furniture with
legs, and 1 to 4 closed interior doors, the other doorways open. This generator makes homes
with those ingredients, in format ``himos-apartment/2``:

1. the main rooms as in v1 (a corridor with rooms on its sides, or recursive splits), with
   a narrower corridor (1.0 to 1.2 m between wall centre lines, 0.88 to 1.08 m clear);
2. small rooms cut off the main rooms: a strip along one side becomes a closet or a WC
   (2 to 5 m2) at one end and, where enough of it is left, an alcove of the room it was cut
   from (no wall between them: an L-shaped room);
3. a spanning tree of doorways between rooms (corridor as hub, small rooms as leaves) plus
   up to one loop; 1 to 4 of them get a hinged door (bathrooms and bedrooms first, 0.8 to
   0.9 m), the others are leafless openings (0.8 to 0.9 m); 1 or 2 locked exterior doors;
4. furniture per room kind, tables, desks, beds, chairs and side tables on legs (a target
   fits under many), wardrobes and shelves taller than the camera, kept out of door swings
   and 0.6 m from doorways, free-standing items with 0.75 m to pass them;
5. container areas along the walls, 0.6 m clear of doorways and furniture.

Doorways are 0.8 m at the narrowest, not iGibson's 0.75: our robots are planned as disks
(TIAGo 0.30 m, TIAGo Pro 0.31 m, plus the 4.5 cm grid margin of ``TaskConfig.standing_margin``)
and the paper scaled Fetch by 0.85 to pass its doorways; TIAGo's base (0.54 m across) is
already about the scaled Fetch's 0.48 m plus margin, and a 0.75 m gap left less than one 5 cm
grid cell to spare beside TIAGo Pro. Every home is checked whole: the loader's geometry
checks, and every room reachable with doors open for the largest shipped planning disk.
A failed attempt is redrawn from the next sub-seed, so a seed always gives the same home.

Run ``python -m himos_skills.sim.apartment_generator_v2 --out sim/apartments`` to rewrite
the shipped set (:data:`SHIPPED_SEEDS`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy import ndimage

from himos_skills.errors import HimosError
from himos_skills.sim import apartment_generator as v1
from himos_skills.sim.apartment import FORMAT_V2, Apartment, ContainerArea, Door, Furniture, Legs, Opening, Room, Split, Wall
from himos_skills.sim.apartment_generator import (
    DOOR_JAMB,
    WALL_HEIGHT,
    WALL_THICKNESS,
    Rect,
    _close,
    _Edge,
    _merge,
    _Plan,
    _r,
    _room_edges,
    _shared_edge,
    _snap,
    _subtract,
    dump_apartment,
)
from himos_skills.sim.occupancy import Grid, clearance_map, mark_polygon, rasterize, rect_slices, traversable

# --- the home's size -------------------------------------------------------------------
MAIN_ROOMS = (4, 7)  # main rooms, corridor included (inclusive)
SMALL_ROOMS = (1, 3)  # closets and WCs cut off them (inclusive): 5 to 9 rooms, about 7
MAIN_ROOM_AREA = (11.0, 16.0)  # m2 drawn per main room
MIN_MAIN_SIDE = v1.MIN_ROOM_SIDE  # m, as v1's partition draws them
MAX_ROOM_ASPECT = 2.8
MAX_ROOM_AREA = 32.0  # m2
CORRIDOR_WIDTH = (1.0, 1.2)  # m between wall centre lines: 0.88 to 1.08 m clear
SMALL_DEPTH = (1.4, 1.9)  # m, a small room's side across the strip it is cut from
SMALL_AREA = (2.0, 5.0)  # m2, closets and WCs
MIN_ALCOVE_LENGTH = 1.1  # m; a shorter rest of the strip goes to the small room
MIN_MAIN_AFTER_CUT = 2.2  # m, the parent room's side left after the strip is cut off
L_SHAPE_PROBABILITY = 0.3  # of the whole footprint (a corner room dropped), as in v1
FLOOR_AREA = (35.0, 130.0)  # m2

# --- doorways --------------------------------------------------------------------------
DOOR_WIDTHS = (0.8, 0.9)  # m, interior doors with a leaf (drawn on the 5 cm grid)
OPENING_WIDTHS = (0.8, 0.9)  # m, leafless doorways
EXTERIOR_DOOR_WIDTH = 0.9  # m
CLOSED_DOORS = (1, 4)  # interior doors with a leaf per home (inclusive), the authors' homes
LOOP_OPENINGS = (0, 1)  # doorways beyond the spanning tree (inclusive)
OPENING_SWING_MARGIN = 0.1  # m by which an opening must miss a door's swing
# Which connection gets a leaf first: the more private room of the two decides.
LEAF_PRIORITY = {"bathroom": 6, "closet": 4, "bedroom": 5, "office": 3, "kitchen": 1, "living_room": 0, "corridor": 0}
SWING_PRIORITY = {**v1.SWING_PRIORITY, "closet": 5}

# --- furniture -------------------------------------------------------------------------
DOORWAY_CLEARANCE = 0.6  # m from any doorway's gap (swings are checked on their own)
SWING_CLEARANCE = 0.05  # m by which furniture misses a door's swing
FREE_STANDING_CLEARANCE = 0.75  # m around a free-standing item: the 0.71 m planning disk passes
FURNITURE_GAP = 0.05  # m between items along a wall
WALL_GAP = 0.02  # m between a wall face and an item's back
PLACEMENT_TRIES = 40
CHAIR_GAP = 0.05  # m between a table and its chairs

# --- container areas -------------------------------------------------------------------
CONTAINER_CLEARANCE = 0.6  # m from doorways and furniture
MIN_CONTAINER_TOTAL = 4.5  # m, after the front checks (three containers 2 m apart, in different rooms mostly)

# --- the acceptance check --------------------------------------------------------------
# The largest shipped planning disk where an episode stands the robot: TIAGo Pro's 0.31 m
# plus TaskConfig.standing_margin (0.045 m). v1 checked 0.3 m.
CHECK_RADIUS = 0.355  # m
CHECK_RESOLUTION = 0.05  # m
MAX_ATTEMPTS = 3000

# Seeds of the shipped v2 set, taken in order from 1000 (seen), 1100 (unseen), 1200
# (validation), none skipped or picked: the homes are what the generator makes.
SHIPPED_SEEDS: dict[str, int] = {
    **{f"seen_{i:02d}": 1000 + i - 1 for i in range(1, 9)},
    **{f"unseen_{i:02d}": 1100 + i - 1 for i in range(1, 8)},
    **{f"validation_{i:02d}": 1200 + i - 1 for i in range(1, 8)},
}


class GenerationError(HimosError):
    """No acceptable v2 apartment came out of a seed within :data:`MAX_ATTEMPTS` sub-seeds."""


_Reject = v1._Reject


# ======================================================================================
# 1. layout: main rooms, then small rooms and alcoves cut off them
# ======================================================================================


@dataclass
class _Room:
    """A room rectangle; rectangles of one ``group`` are one room (no wall between them)."""

    rect: Rect
    group: int
    corridor: bool = False
    kind: str = ""
    alcove: bool = False


def _main_rooms(rng: np.random.Generator) -> list[_Room]:
    count = int(rng.integers(MAIN_ROOMS[0], MAIN_ROOMS[1] + 1))
    area = count * rng.uniform(*MAIN_ROOM_AREA)
    l_shape = count >= 4 and rng.random() < L_SHAPE_PROBABILITY
    drawn = count + int(l_shape)
    drawn_area = area * drawn / count
    corridor = drawn >= 5 or (drawn == 4 and rng.random() < 0.5)
    try:
        if corridor:
            spaces = v1._corridor_layout(rng, drawn, drawn_area, CORRIDOR_WIDTH)
        else:
            spaces = v1._open_layout(rng, drawn, drawn_area)
    except ValueError as error:  # v1's ranges assume its larger homes (a head room deeper than the footprint allows)
        raise _Reject("footprint too small for the layout") from error
    if l_shape:
        spaces = v1._drop_corner_room(spaces, rng)
    spaces = v1._transform(spaces, rng)
    rooms = [_Room(s.rect, i, s.corridor) for i, s in enumerate(spaces)]
    for room in rooms:
        short, long = sorted((room.rect.w, room.rect.h))
        if room.corridor:
            continue
        if short < MIN_MAIN_SIDE - 1e-6 or long / short > MAX_ROOM_ASPECT or room.rect.area > MAX_ROOM_AREA:
            raise _Reject("room shape")
    return rooms


def _cut_small_room(rooms: list[_Room], rng: np.random.Generator) -> None:
    """Cut a closet or WC off one end of a strip along a room's side; the rest of the strip
    stays with the room as an alcove when it is long enough (an L-shaped room)."""
    candidates = [i for i, r in enumerate(rooms) if not r.corridor and not r.alcove and r.group == i and r.rect.area >= 9.0]
    if not candidates:
        raise _Reject("no room to cut a small room from")
    index = int(rng.choice(candidates))
    parent = rooms[index].rect
    depth = _snap(rng.uniform(*SMALL_DEPTH))
    # 0 south, 1 north, 2 west, 3 east: a side whose strip leaves the room deep enough
    sides = [k for k in range(4) if (parent.h if k < 2 else parent.w) - depth >= MIN_MAIN_AFTER_CUT]
    if not sides:
        raise _Reject("room too shallow for a small room")
    side = int(rng.choice(sides))
    horizontal = side < 2  # the strip runs along x
    length = parent.w if horizontal else parent.h
    small_len = _snap(min(max(rng.uniform(*SMALL_AREA) / depth, 1.3), length))
    if length - small_len < MIN_ALCOVE_LENGTH:
        small_len = length  # the small room takes the whole strip
    at_low = rng.random() < 0.5
    if horizontal:
        y0, y1 = (parent.y0, _r(parent.y0 + depth)) if side == 0 else (_r(parent.y1 - depth), parent.y1)
        rest = Rect(parent.x0, y1, parent.x1, parent.y1) if side == 0 else Rect(parent.x0, parent.y0, parent.x1, y0)
        x_mid = _r(parent.x0 + small_len) if at_low else _r(parent.x1 - small_len)
        small = Rect(parent.x0, y0, x_mid, y1) if at_low else Rect(x_mid, y0, parent.x1, y1)
        alcove = (Rect(x_mid, y0, parent.x1, y1) if at_low else Rect(parent.x0, y0, x_mid, y1)) if small_len < length else None
    else:
        x0, x1 = (parent.x0, _r(parent.x0 + depth)) if side == 2 else (_r(parent.x1 - depth), parent.x1)
        rest = Rect(x1, parent.y0, parent.x1, parent.y1) if side == 2 else Rect(parent.x0, parent.y0, x0, parent.y1)
        y_mid = _r(parent.y0 + small_len) if at_low else _r(parent.y1 - small_len)
        small = Rect(x0, parent.y0, x1, y_mid) if at_low else Rect(x0, y_mid, x1, parent.y1)
        alcove = (Rect(x0, y_mid, x1, parent.y1) if at_low else Rect(x0, parent.y0, x1, y_mid)) if small_len < length else None
    if small.area > SMALL_AREA[1] + 1.5:
        raise _Reject("small room too large")
    group = rooms[index].group
    rooms[index] = _Room(rest, group, kind=rooms[index].kind)
    rooms.append(_Room(small, max(r.group for r in rooms) + 1, kind="small"))
    if alcove is not None:
        rooms.append(_Room(alcove, group, alcove=True))


def _kinds(rooms: list[_Room], rng: np.random.Generator) -> None:
    """Main rooms by size as in v1; small rooms: a WC when cut from a living room, kitchen or
    corridor-side room and none exists yet, else a closet (a bedroom's walk-in, a storeroom)."""
    mains = [i for i, r in enumerate(rooms) if r.group == i and r.kind != "small"]
    spaces = [v1._Space(_group_rect(rooms, rooms[i].group), rooms[i].corridor) for i in mains]
    for i, kind in zip(mains, v1._kinds(spaces, rng), strict=True):
        rooms[i].kind = kind
    for room in rooms:
        if room.alcove:
            room.kind = rooms[room.group].kind
    for room in rooms:
        if room.kind == "small":
            room.kind = "bathroom" if "bathroom" not in {r.kind for r in rooms} or rng.random() < 0.35 else "closet"


def _group_rect(rooms: list[_Room], group: int) -> Rect:
    rects = [r.rect for r in rooms if r.group == group]
    return Rect(min(r.x0 for r in rects), min(r.y0 for r in rects), max(r.x1 for r in rects), max(r.y1 for r in rects))


def _group_area(rooms: list[_Room], group: int) -> float:
    return sum(r.rect.area for r in rooms if r.group == group)


def _names(rooms: list[_Room]) -> list[str]:
    heads = [r for r in rooms if not r.alcove]
    head_names = dict(zip((id(r) for r in heads), v1._names([r.kind for r in heads]), strict=True))
    by_group = {r.group: head_names[id(r)] for r in heads}
    names, alcoves = [], dict.fromkeys(by_group, 0)
    for r in rooms:
        if r.alcove:
            alcoves[r.group] += 1
            names.append(f"{by_group[r.group]}_alcove" + (f"_{alcoves[r.group]}" if alcoves[r.group] > 1 else ""))
        else:
            names.append(head_names[id(r)])
    return names


# ======================================================================================
# 2. doorways: doors with leaves and leafless openings
# ======================================================================================


@dataclass
class _PlanV2(_Plan):
    groups: list[int] = field(default_factory=list)
    openings: list[Opening] = field(default_factory=list)


def _connections(plan: _PlanV2, width: float) -> dict[tuple[int, int], list[_Edge]]:
    """Wall pieces long enough for a doorway between every two rooms (by group) that touch."""
    out: dict[tuple[int, int], list[_Edge]] = {}
    for a in range(len(plan.rects)):
        for b in range(len(plan.rects)):
            ga, gb = plan.groups[a], plan.groups[b]
            if ga >= gb:
                continue
            edge = _shared_edge(plan.rects[a], plan.rects[b])
            if edge is not None and edge.length >= width + 2 * DOOR_JAMB:
                out.setdefault((ga, gb), []).append(edge)
    return out


def _kind_of_group(plan: _PlanV2, group: int) -> str:
    return plan.kinds[plan.groups.index(group)]


def _tree(plan: _PlanV2, pairs: list[tuple[int, int]], rng: np.random.Generator) -> list[tuple[int, int]]:
    """A random spanning tree over the rooms: the corridor (or living room) first, bathrooms
    and closets as leaves, corridor links preferred (as v1)."""
    groups = sorted(set(plan.groups))
    kinds = {g: _kind_of_group(plan, g) for g in groups}
    hub = next((g for g in groups if kinds[g] == "corridor"), next(g for g in groups if kinds[g] == "living_room"))
    weight = {p: rng.random() - (1.0 if "corridor" in (kinds[p[0]], kinds[p[1]]) else 0.0) for p in pairs}
    joined, used = {hub}, []
    leaves = ("bathroom", "closet")
    while len(joined) < len(groups):
        frontier = [p for p in pairs if p not in used and (p[0] in joined) != (p[1] in joined) and kinds[p[0] if p[0] in joined else p[1]] not in leaves]
        if not frontier:
            raise _Reject("rooms cannot all be joined")
        pair = min(frontier, key=lambda p: weight[p])
        used.append(pair)
        joined.update(pair)
    loops = [p for p in pairs if p not in used and not {kinds[p[0]], kinds[p[1]]} & set(leaves)]
    rng.shuffle(loops)
    return used + loops[: int(rng.integers(LOOP_OPENINGS[0], LOOP_OPENINGS[1] + 1))]


def _opening_fits(opening: Opening, doors: list[Door], openings: list[Opening]) -> bool:
    """An opening keeps out of every door's swing and crowds no other doorway on its line."""
    points = np.linspace(opening.start, opening.end, 7)
    if any(v1._in_swing(points, d, OPENING_SWING_MARGIN) for d in doors):
        return False
    centres = [d.center for d in doors] + [o.center for o in openings]
    return all(math.dist(opening.center, c) >= v1.MIN_DOOR_SPACING for c in centres)


def _door_fits(door: Door, openings: list[Opening]) -> bool:
    """A door's swing misses every opening already placed."""
    return not any(v1._in_swing(np.linspace(o.start, o.end, 7), door, OPENING_SWING_MARGIN) for o in openings)


def _place_opening(plan: _PlanV2, edges: list[_Edge], name: str, width: float, rng: np.random.Generator) -> bool:
    for edge in [edges[i] for i in rng.permutation(len(edges))]:
        for start in v1._gap_positions(edge, rng, width):
            if edge.line == "h":
                a, b = (_r(start), _r(edge.const)), (_r(start + width), _r(edge.const))
            else:
                a, b = (_r(edge.const), _r(start)), (_r(edge.const), _r(start + width))
            opening = Opening(name=name, start=a, end=b)
            if _opening_fits(opening, plan.doors, plan.openings):
                plan.openings.append(opening)
                plan.gaps.append((_Edge(edge.line, edge.const, _r(start), _r(start + width)), opening))  # type: ignore[arg-type]
                return True
    return False


def _swing_normal(plan: _PlanV2, pair: tuple[int, int], edge: _Edge, rng: np.random.Generator) -> tuple[float, float]:
    """Unit normal of ``edge`` into the more private room of the pair (the door swings there)."""
    ka, kb = (_kind_of_group(plan, g) for g in pair)
    pa, pb = SWING_PRIORITY.get(ka, 3), SWING_PRIORITY.get(kb, 3)
    target = pair[0] if pa > pb or (pa == pb and rng.random() < 0.5) else pair[1]
    rect = next(plan.rects[i] for i in range(len(plan.rects)) if plan.groups[i] == target and _edge_touches(plan.rects[i], edge))
    if edge.line == "v":
        return (1.0, 0.0) if _close(rect.x0, edge.const) else (-1.0, 0.0)
    return (0.0, 1.0) if _close(rect.y0, edge.const) else (0.0, -1.0)


def _edge_touches(rect: Rect, edge: _Edge) -> bool:
    if edge.line == "h":
        return (_close(rect.y0, edge.const) or _close(rect.y1, edge.const)) and rect.x0 <= edge.lo + 1e-6 and edge.hi <= rect.x1 + 1e-6
    return (_close(rect.x0, edge.const) or _close(rect.x1, edge.const)) and rect.y0 <= edge.lo + 1e-6 and edge.hi <= rect.y1 + 1e-6


def _doorways(plan: _PlanV2, rng: np.random.Generator) -> None:
    """The spanning tree's doorways: 1 to 4 get a leaf (the most private first), the others
    stay open; doors go in first, since their swings constrain the openings."""
    widths = {p: (_snap(rng.uniform(*DOOR_WIDTHS)), _snap(rng.uniform(*OPENING_WIDTHS))) for p in _connections(plan, max(DOOR_WIDTHS[1], OPENING_WIDTHS[1]))}
    pairs = sorted(widths)
    links = _tree(plan, pairs, rng)
    wanted = min(int(rng.integers(CLOSED_DOORS[0], CLOSED_DOORS[1] + 1)), len(links))
    privacy = {p: max(LEAF_PRIORITY.get(_kind_of_group(plan, g), 2) for g in p) + rng.random() for p in links}
    leafed = set(sorted(links, key=lambda p: -privacy[p])[:wanted])
    edges = _connections(plan, max(DOOR_WIDTHS[1], OPENING_WIDTHS[1]))
    name_of = {g: plan.names[plan.groups.index(g)] for g in set(plan.groups)}
    for pair in [p for p in links if p in leafed]:
        placed = False
        for edge in [edges[pair][i] for i in rng.permutation(len(edges[pair]))]:
            into = _swing_normal(plan, pair, edge, rng)
            name = f"door_{name_of[pair[0]]}_{name_of[pair[1]]}"
            if v1._place_door(plan, edge, into, name, False, rng, widths[pair][0], lambda d: _door_fits(d, plan.openings)):
                placed = True
                break
        if not placed:
            raise _Reject("no place for a door")
    for pair in [p for p in links if p not in leafed]:
        if not _place_opening(plan, edges[pair], f"opening_{name_of[pair[0]]}_{name_of[pair[1]]}", widths[pair][1], rng):
            raise _Reject("no place for an opening")


def _exterior_doors(plan: _PlanV2, rng: np.random.Generator) -> None:
    """1 or 2 locked doors in the outer wall, clear of the openings' ways (v1's rule)."""
    v1_width = v1.DOOR_WIDTH
    assert v1_width == EXTERIOR_DOOR_WIDTH  # v1's helper places exterior doors at its width
    before = len(plan.doors)
    v1._exterior_doors(plan, rng)
    for door in plan.doors[before:]:
        if not _door_fits(door, plan.openings) or not all(math.dist(door.center, o.center) >= v1.MIN_DOOR_SPACING for o in plan.openings):
            raise _Reject("exterior door beside an opening")


def _same_room_spans(plan: _PlanV2, index: int, edge: _Edge) -> list[tuple[float, float]]:
    """The spans of rectangle ``index``'s ``edge`` that it shares with another rectangle of
    the same room (an alcove's open side): no wall stands there."""
    spans = []
    for j, other in enumerate(plan.rects):
        if j != index and plan.groups[j] == plan.groups[index]:
            shared = _shared_edge(plan.rects[index], other)
            if shared is not None and shared.line == edge.line and _close(shared.const, edge.const):
                spans.append((shared.lo, shared.hi))
    return spans


def _walls(plan: _PlanV2) -> list[Wall]:
    """Wall centre lines: room edges on each line, less those between rectangles of one room
    and less the doorway gaps."""
    lines: dict[tuple[str, float], list[tuple[float, float]]] = {}
    for i, rect in enumerate(plan.rects):
        for edge, _ in _room_edges(rect):
            for lo, hi in _subtract(edge.lo, edge.hi, _same_room_spans(plan, i, edge)):
                lines.setdefault((edge.line, edge.const), []).append((lo, hi))
    # a piece shared by two rectangles of one room is removed from one side only: drop it from both
    inner: dict[tuple[str, float], list[tuple[float, float]]] = {}
    for i, a in enumerate(plan.rects):
        for j, b in enumerate(plan.rects):
            if i < j and plan.groups[i] == plan.groups[j]:
                shared = _shared_edge(a, b)
                if shared is not None:
                    inner.setdefault((shared.line, shared.const), []).append((shared.lo, shared.hi))
    walls = []
    for (line, const), intervals in sorted(lines.items()):
        holes = [(g.lo, g.hi) for g, _ in plan.gaps if g.line == line and _close(g.const, const)] + inner.get((line, const), [])
        for lo, hi in _merge(intervals):
            for a, b in _subtract(lo, hi, holes):
                if b - a < 1e-3:
                    continue
                if line == "h":
                    walls.append(Wall(start=(_r(a), _r(const)), end=(_r(b), _r(const))))
                else:
                    walls.append(Wall(start=(_r(const), _r(a)), end=(_r(const), _r(b))))
    return walls


# ======================================================================================
# 3. furniture: legged tables, desks, beds and chairs; tall solid storage
# ======================================================================================


@dataclass(frozen=True)
class _Item:
    """A kind of furniture (ranges in m); ``clearance`` is the underside of a legged item."""

    name: str
    length: tuple[float, float]
    depth: tuple[float, float]
    height: tuple[float, float]
    clearance: float | None = None  # None: a solid box
    against_wall: bool = True
    probability: float = 1.0
    chairs: int = 0  # chairs drawn around a free-standing table (both long sides)
    count: int = 1


CHAIR = _Item("chair", (0.42, 0.46), (0.42, 0.46), (0.85, 0.9), clearance=0.42)
# Heights 0.4 to 2.0 m; wardrobes, shelves, bookshelves and fridges (>= 1.8 m) are taller
# than TIAGo's camera and hide what is behind them; tables, desks and beds stand on legs.
CATALOGUE: dict[str, list[_Item]] = {
    "living_room": [
        _Item("sofa", (1.8, 2.3), (0.85, 0.95), (0.75, 0.85)),
        _Item("shelf", (0.8, 1.4), (0.35, 0.4), (1.8, 2.0), probability=0.8),
        _Item("tv_stand", (1.2, 1.6), (0.4, 0.45), (0.45, 0.55), probability=0.7),
        _Item("coffee_table", (0.9, 1.1), (0.5, 0.6), (0.4, 0.45), clearance=0.32, against_wall=False, probability=0.8),
        _Item("armchair", (0.75, 0.85), (0.75, 0.85), (0.8, 0.9), clearance=0.15, against_wall=False, probability=0.7),
        _Item("armchair", (0.75, 0.85), (0.75, 0.85), (0.8, 0.9), clearance=0.15, probability=0.6),
        _Item("shelf", (0.6, 1.0), (0.3, 0.35), (1.8, 2.0), probability=0.6),
        _Item("side_table", (0.45, 0.5), (0.45, 0.5), (0.55, 0.6), clearance=0.5, probability=0.8, count=2),
        _Item("sideboard", (1.2, 1.6), (0.45, 0.5), (0.8, 0.9), probability=0.6),
        _Item("bench", (1.0, 1.4), (0.4, 0.45), (0.45, 0.5), clearance=0.4, probability=0.5),
        _Item("plant_stand", (0.4, 0.45), (0.4, 0.45), (0.7, 0.8), clearance=0.55, probability=0.5),
        _Item("dining_table", (1.0, 1.2), (0.7, 0.8), (0.74, 0.76), clearance=0.7, against_wall=False, probability=0.5, chairs=2),
    ],
    "kitchen": [
        _Item("counter", (1.8, 2.8), (0.6, 0.6), (0.9, 0.9)),
        _Item("counter", (1.0, 1.8), (0.6, 0.6), (0.9, 0.9), probability=0.7),
        _Item("fridge", (0.6, 0.7), (0.65, 0.7), (1.8, 2.0)),
        _Item("dining_table", (1.0, 1.3), (0.7, 0.8), (0.74, 0.76), clearance=0.7, against_wall=False, probability=0.8, chairs=2),
        _Item("stool", (0.35, 0.4), (0.35, 0.4), (0.65, 0.7), clearance=0.6, probability=0.6, count=2),
        _Item("kitchen_cabinet", (0.8, 1.2), (0.45, 0.5), (1.9, 2.1), probability=0.6),
        _Item("side_table", (0.8, 1.1), (0.5, 0.6), (0.74, 0.76), clearance=0.7, probability=0.5),
    ],
    "bedroom": [
        _Item("bed", (1.2, 1.8), (1.95, 2.05), (0.5, 0.6), clearance=0.28),
        _Item("wardrobe", (1.0, 1.8), (0.6, 0.62), (1.9, 2.0)),
        _Item("nightstand", (0.4, 0.45), (0.4, 0.45), (0.5, 0.55), clearance=0.45, count=2),
        _Item("desk", (1.0, 1.3), (0.55, 0.65), (0.74, 0.76), clearance=0.7, probability=0.7),
        _Item("chair", (0.42, 0.46), (0.42, 0.46), (0.85, 0.9), clearance=0.42, probability=0.5),
        _Item("dresser", (0.8, 1.2), (0.45, 0.5), (0.8, 1.0), probability=0.8),
        _Item("armchair", (0.7, 0.8), (0.7, 0.8), (0.8, 0.9), clearance=0.15, probability=0.4),
        _Item("bookshelf", (0.6, 0.9), (0.3, 0.35), (1.8, 2.0), probability=0.4),
    ],
    "office": [
        _Item("desk", (1.2, 1.6), (0.6, 0.75), (0.74, 0.76), clearance=0.7),
        _Item("bookshelf", (0.8, 1.2), (0.33, 0.38), (1.9, 2.0)),
        _Item("filing_cabinet", (0.45, 0.5), (0.6, 0.6), (0.7, 1.3), probability=0.5),
        _Item("office_chair", (0.55, 0.6), (0.55, 0.6), (0.95, 1.05), clearance=0.45, against_wall=False, probability=0.7),
        _Item("side_table", (0.8, 1.2), (0.5, 0.6), (0.74, 0.76), clearance=0.7, probability=0.6),
        _Item("armchair", (0.75, 0.85), (0.75, 0.85), (0.8, 0.9), clearance=0.15, probability=0.5),
    ],
    "bathroom": [
        _Item("bathtub", (1.5, 1.7), (0.7, 0.75), (0.55, 0.6), probability=0.5),
        _Item("washbasin", (0.5, 0.7), (0.42, 0.48), (0.85, 0.9), clearance=0.6),
        _Item("toilet", (0.38, 0.4), (0.6, 0.65), (0.75, 0.8)),
        _Item("bathroom_cabinet", (0.5, 0.8), (0.35, 0.4), (1.8, 1.9), probability=0.6),
        _Item("laundry_basket", (0.4, 0.5), (0.35, 0.4), (0.5, 0.6), probability=0.4),
    ],
    "closet": [
        _Item("closet_shelf", (0.8, 1.6), (0.4, 0.5), (1.9, 2.1)),
        _Item("laundry_basket", (0.4, 0.5), (0.35, 0.4), (0.5, 0.6), probability=0.5),
        _Item("shelf", (0.6, 1.0), (0.35, 0.4), (1.8, 2.0), probability=0.6),
    ],
    "corridor": [],  # 0.88 to 1.08 m clear: room for the robot only
}
KITCHENETTE = _Item("kitchenette", (1.6, 2.2), (0.6, 0.6), (0.9, 0.9))


def _draw(rng: np.random.Generator, span: tuple[float, float]) -> float:
    return _snap(rng.uniform(*span)) if span[1] > span[0] else _r(span[0])


def _furniture(name: str, box: Rect, height: float, clearance: float | None) -> Furniture:
    legs = Legs(clearance=clearance, thickness=0.05) if clearance is not None else None
    return Furniture(name=name, center=(_r((box.x0 + box.x1) / 2), _r((box.y0 + box.y1) / 2)), size=(_r(box.w), _r(box.h), height), legs=legs)


def _wall_box(inner: Rect, length: float, depth: float, rng: np.random.Generator) -> Rect | None:
    side = int(rng.integers(0, 4))
    horizontal = side < 2
    span_lo, span_hi = (inner.x0, inner.x1) if horizontal else (inner.y0, inner.y1)
    if span_hi - span_lo < length or (inner.h if horizontal else inner.w) < depth + WALL_GAP:
        return None
    start = _r(span_lo if rng.random() < 0.25 else span_hi - length if rng.random() < 0.33 else rng.uniform(span_lo, span_hi - length))
    a, b = start, _r(start + length)
    if side == 0:
        return Rect(a, _r(inner.y0 + WALL_GAP), b, _r(inner.y0 + WALL_GAP + depth))
    if side == 1:
        return Rect(a, _r(inner.y1 - WALL_GAP - depth), b, _r(inner.y1 - WALL_GAP))
    if side == 2:
        return Rect(_r(inner.x0 + WALL_GAP), a, _r(inner.x0 + WALL_GAP + depth), b)
    return Rect(_r(inner.x1 - WALL_GAP - depth), a, _r(inner.x1 - WALL_GAP), b)


def _free_set(inner: Rect, item: _Item, rng: np.random.Generator) -> list[tuple[str, Rect, float, float | None]] | None:
    """A free-standing item (and its chairs on its long sides), as (name, box, height, clearance)."""
    length, depth = _draw(rng, item.length), _draw(rng, item.depth)
    along_x = rng.random() < 0.5
    w, h = (length, depth) if along_x else (depth, length)
    chair = _draw(rng, CHAIR.length) if item.chairs else 0.0
    reach = chair + CHAIR_GAP if item.chairs else 0.0
    extent_w, extent_h = (w, h + 2 * reach) if along_x else (w + 2 * reach, h)
    room = inner.shrink(FREE_STANDING_CLEARANCE)
    if room.w < extent_w or room.h < extent_h:
        return None
    cx = _r(rng.uniform(room.x0 + extent_w / 2, room.x1 - extent_w / 2))
    cy = _r(rng.uniform(room.y0 + extent_h / 2, room.y1 - extent_h / 2))
    table = Rect(_r(cx - w / 2), _r(cy - h / 2), _r(cx + w / 2), _r(cy + h / 2))
    out = [(item.name, table, _draw(rng, item.height), item.clearance)]
    for sign in (-1, 1)[: max(item.chairs, 0)]:
        if along_x:
            y = cy + sign * (h / 2 + CHAIR_GAP + chair / 2)
            box = Rect(_r(cx - chair / 2), _r(y - chair / 2), _r(cx + chair / 2), _r(y + chair / 2))
        else:
            x = cx + sign * (w / 2 + CHAIR_GAP + chair / 2)
            box = Rect(_r(x - chair / 2), _r(cy - chair / 2), _r(x + chair / 2), _r(cy + chair / 2))
        out.append((CHAIR.name, box, _draw(rng, CHAIR.height), CHAIR.clearance))
    return out


def _doorway_gaps(plan: _PlanV2) -> list[Rect]:
    """The bounding boxes of the plan's doorways and openings (what furniture keeps ``DOORWAY_CLEARANCE`` from)."""
    return [v1._bounding_rect(np.array([d.hinge, d.latch])) for d in plan.doors] + [v1._bounding_rect(np.array([o.start, o.end])) for o in plan.openings]


def _clear_of_doorways(plan: _PlanV2, box: Rect, gaps: list[Rect]) -> bool:
    """Whether ``box`` keeps clear of the doorways (``gaps``: :func:`_doorway_gaps`, made once per room) and of every unlocked door's swing."""
    if not all(v1.boxes_apart(box, g, DOORWAY_CLEARANCE) for g in gaps):
        return False
    return not any(v1._in_swing(box.corners(), d, SWING_CLEARANCE) for d in plan.doors if not d.locked)


def _connected(base: Grid, window_rects: list[Rect], boxes: list[Rect]) -> bool:
    """Whether the room's floor (its rectangles) is still one piece for the check disk."""
    x0 = min(r.x0 for r in window_rects) - 0.6
    y0 = min(r.y0 for r in window_rects) - 0.6
    x1 = max(r.x1 for r in window_rects) + 0.6
    y1 = max(r.y1 for r in window_rects) + 0.6
    rows, cols = rect_slices(base, (x0, y0), (x1, y1))
    window = Grid(base.occupied[rows, cols].copy(), (base.origin[0] + cols.start * base.resolution, base.origin[1] + rows.start * base.resolution), base.resolution)
    for b in boxes:
        mark_polygon(window, b.corners())
    free = clearance_map(window) > CHECK_RADIUS
    mask = np.zeros_like(free)
    for r in window_rects:
        mask[rect_slices(window, (r.x0, r.y0), (r.x1, r.y1))] = True
    _, count = ndimage.label(free & mask, structure=np.ones((3, 3)))
    return count == 1


def _furnish(plan: _PlanV2, group: int, base: Grid, rng: np.random.Generator) -> None:
    indices = [i for i in range(len(plan.rects)) if plan.groups[i] == group]
    kind = plan.kinds[indices[0]]
    items = list(CATALOGUE.get(kind, []))
    if kind == "living_room" and "kitchen" not in plan.kinds:
        items.insert(1, KITCHENETTE)
    rects = [plan.rects[i] for i in indices]
    gaps = _doorway_gaps(plan)  # the doorways do not change while a room is furnished
    placed: list[tuple[str, Rect, float, float | None, bool]] = []
    for item in items:
        for _ in range(item.count):
            if rng.random() >= item.probability:
                continue
            for _ in range(PLACEMENT_TRIES):
                inner = rects[int(rng.integers(len(rects)))].shrink(WALL_THICKNESS / 2) if item.against_wall else rects[0].shrink(WALL_THICKNESS / 2)
                if item.against_wall:
                    length, depth = _draw(rng, item.length), _draw(rng, item.depth)
                    box = _wall_box(inner, length, depth, rng)
                    parts = None if box is None else [(item.name, box, _draw(rng, item.height), item.clearance)]
                else:
                    parts = _free_set(inner, item, rng)
                if parts is None or not all(_clear_of_doorways(plan, b, gaps) for _, b, _, _ in parts):
                    continue
                if not _spaced(parts, placed, item.against_wall):
                    continue
                if _connected(base, rects, [p[1] for p in placed] + [b for _, b, _, _ in parts]):
                    placed += [(n, b, h, c, item.against_wall) for n, b, h, c in parts]
                    break
    room_name = plan.names[indices[0]]
    counts: dict[str, int] = {}
    for name, box, height, clearance, _ in placed:
        counts[name] = counts.get(name, 0) + 1
        suffix = f"_{counts[name]}" if counts[name] > 1 else ""
        plan.furniture.append(_furniture(f"{name}{suffix}_{room_name}", box, height, clearance))


def _spaced(parts: list[tuple[str, Rect, float, float | None]], placed: list[tuple[str, Rect, float, float | None, bool]], against_wall: bool) -> bool:
    """Items along a wall keep a small gap; a free-standing set keeps a passage to everything."""
    for _, box, _, _ in parts:
        for _, other, _, _, other_wall in placed:
            needed = FURNITURE_GAP if against_wall and other_wall else FREE_STANDING_CLEARANCE
            if not v1.boxes_apart(box, other, needed):
                return False
    return True


# ======================================================================================
# 4. container areas and the whole
# ======================================================================================


@functools.cache
def _container_models() -> list[Any]:
    """Every robot's model of every container kind, with that robot's approach offsets (read
    once: the robot and object files do not change while a set is generated)."""
    from himos_skills.sim.objects import object_catalog
    from himos_skills.sim.robots import known_robots, robot_spec

    catalog = object_catalog()
    return [m for robot in known_robots() for m in catalog.with_approach(robot_spec(robot).approach.containers).containers.values()]


@dataclass(frozen=True)
class _Fronts:
    """Where a robot can stand in front of a container: the floor the largest shipped planning
    disk reaches (doors open), and every robot's approach points of every container kind."""

    reachable: np.ndarray  # bool grid, the main connected piece of the disk's floor
    grid: Grid
    models: list[Any]  # ContainerModel per (robot, kind), with that robot's approach offsets

    @classmethod
    def of(cls, apartment: Apartment) -> "_Fronts":
        grid = rasterize(apartment, CHECK_RESOLUTION, "open")
        labels, count = ndimage.label(traversable(grid, CHECK_RADIUS), structure=np.ones((3, 3)))
        sizes = np.bincount(labels.ravel(), minlength=count + 1)
        sizes[0] = 0
        reachable = labels == int(np.argmax(sizes)) if count else np.zeros_like(labels, dtype=bool)
        return cls(ndimage.binary_dilation(reachable, iterations=int(round(APPROACH_SNAP / CHECK_RESOLUTION))), grid, _container_models())

    def reachable_at(self, x: float, y: float, facing: float) -> bool:
        """Whether every robot can stand at its approach point of every kind of container here."""
        for model in self.models:
            ax, ay = model.approach_point(x, y, facing)
            row, col = self.grid.world_to_cell(ax, ay)
            if not (self.grid.inside(row, col) and self.reachable[row, col]):
                return False
        return True


APPROACH_SNAP = 0.25  # m: an approach point this close to reachable floor (the sampler allows 0.3)
FRONT_CLEARANCE = 1.2  # m in front of a container kept free of furniture: its door or drawer opens there


def _strip_fronts_ok(area: ContainerArea, fronts: _Fronts, furniture: list[Rect]) -> list[ContainerArea]:
    """The parts of a strip where every robot reaches the container's front and the floor in
    front of it is free of furniture (so an opened door or drawer blocks no passage)."""
    a, b = np.asarray(area.start), np.asarray(area.end)
    length = area.length
    ts = np.arange(0.0, length + 1e-9, v1.CONTAINER_SAMPLE_STEP)
    if ts.size < 2:
        return []
    front = np.array([math.cos(area.facing), math.sin(area.facing)])
    ok = []
    for t in ts:
        point = a + (b - a) * (t / length)
        band_far = point + front * (v1.CONTAINER_DEPTH / 2 + FRONT_CLEARANCE)
        band = v1._bounding_rect(np.array([point + front * v1.CONTAINER_DEPTH / 2, band_far]))
        clear = all(v1.boxes_apart(band, f, 0.3) for f in furniture)
        ok.append(clear and fronts.reachable_at(float(point[0]), float(point[1]), area.facing))
    out = []
    for lo, hi in v1._runs(np.array(ok)):
        if ts[hi] - ts[lo] < v1.MIN_CONTAINER_AREA - 1e-9:
            continue
        start, end = a + (b - a) * (ts[lo] / length), a + (b - a) * (ts[hi] / length)
        out.append(ContainerArea(start=(_r(start[0]), _r(start[1])), end=(_r(end[0]), _r(end[1])), facing=area.facing))
    return out


def _open_leaves_cut(apartment: Apartment) -> bool:
    """Whether the interior doors, swung open as magic opening leaves them, cut off floor of
    0.5 m2 or more for the largest planning disk (a leaf across a closet, say)."""
    from himos_skills.sim.objects import grow_box, object_catalog
    from himos_skills.sim.occupancy import door_leaf_box

    angle = object_catalog().doors.magic_open_position
    # grown by half a cell, as the episode sampler draws them
    leaves = [grow_box(door_leaf_box(d, angle), CHECK_RESOLUTION / 2) for d in apartment.interior_doors]
    grid = rasterize(apartment, CHECK_RESOLUTION, "open", extra_footprints=leaves)
    labels, count = ndimage.label(traversable(grid, CHECK_RADIUS), structure=np.ones((3, 3)))
    if count <= 1:
        return count == 0
    sizes = np.bincount(labels.ravel())[1:] * CHECK_RESOLUTION**2
    return bool(np.sort(sizes)[-2] >= 0.5)


def _container_areas(plan: _PlanV2) -> list[ContainerArea]:
    """Strips along the wall faces (not along the open side of an alcove), clear of doorways and furniture."""
    obstacles = [v1._bounding_rect(np.array([d.hinge, d.latch])) for d in plan.doors]
    obstacles += [v1._bounding_rect(np.array([o.start, o.end])) for o in plan.openings]
    obstacles += [v1._bounding_rect(f.corners()) for f in plan.furniture]
    areas: list[ContainerArea] = []
    for i, rect in enumerate(plan.rects):
        if plan.kinds[i] == "corridor":
            continue
        for edge, normal in _room_edges(rect):
            if _same_room_spans(plan, i, edge):
                continue  # an alcove's edge: part of it has no wall; a strip along it might run into the open side
            areas += v1._strips_on_edge(edge, normal, obstacles, CONTAINER_CLEARANCE)
    return areas


def _apartment(plan: _PlanV2, name: str, split: str, walls: list[Wall], areas: Sequence[ContainerArea]) -> Apartment:
    rooms = [Room(name=n, kind=k, min=(_r(r.x0), _r(r.y0)), max=(_r(r.x1), _r(r.y1))) for n, k, r in zip(plan.names, plan.kinds, plan.rects, strict=True)]
    fields: dict[str, Any] = dict(
        format=FORMAT_V2, name=name, split=split, wall_height=WALL_HEIGHT, wall_thickness=WALL_THICKNESS, rooms=rooms, walls=walls,
        doors=list(plan.doors), openings=list(plan.openings), furniture=list(plan.furniture), container_areas=list(areas),
    )
    return Apartment(**fields) if areas else Apartment.model_construct(**fields)


def rooms_connected(apartment: Apartment, robot_radius: float = CHECK_RADIUS) -> bool:
    """v1's test at the v2 disk: with doors open, every room's floor is one piece, all one."""
    return v1.rooms_connected(apartment, robot_radius)


def _attempt(name: str, split: str, rng: np.random.Generator) -> Apartment:
    rooms = _main_rooms(rng)
    for _ in range(int(rng.integers(SMALL_ROOMS[0], SMALL_ROOMS[1] + 1))):
        _cut_small_room(rooms, rng)
    area = sum(r.rect.area for r in rooms)
    if not FLOOR_AREA[0] <= area <= FLOOR_AREA[1]:
        raise _Reject("floor area")
    _kinds(rooms, rng)
    plan = _PlanV2([r.rect for r in rooms], [r.kind for r in rooms], _names(rooms), groups=[r.group for r in rooms])
    _doorways(plan, rng)
    _exterior_doors(plan, rng)
    walls = _walls(plan)
    base = rasterize(_apartment(plan, name, split, walls, ()), CHECK_RESOLUTION, "open")
    for group in sorted(set(plan.groups)):
        _furnish(plan, group, base, rng)
    draft = _apartment(plan, name, split, walls, ())
    if _open_leaves_cut(draft):
        raise _Reject("open door leaves cut the floor")
    fronts = _Fronts.of(draft)
    furniture = [v1._bounding_rect(f.corners()) for f in plan.furniture]
    areas = [part for area in _container_areas(plan) for part in _strip_fronts_ok(area, fronts, furniture)]
    if sum(a.length for a in areas) < MIN_CONTAINER_TOTAL:
        raise _Reject("too little container area")
    apartment = _apartment(plan, name, split, walls, areas)
    if not rooms_connected(apartment):
        raise _Reject("rooms not connected")
    from himos_skills.sim.apartment_check import find_problems  # the loader's checks, on every home written

    if find_problems(apartment):
        raise _Reject("geometry check")
    return apartment


def generate_apartment(name: str, split: Split, seed: int) -> Apartment:
    """The v2 apartment of ``seed``: the first sub-seed (seed, 0), (seed, 1), ... that passes every check."""
    for attempt in range(MAX_ATTEMPTS):
        rng = np.random.default_rng([seed, attempt])
        try:
            return _attempt(name, split, rng)
        except _Reject:
            continue
    raise GenerationError(f"seed {seed}: no acceptable v2 apartment in {MAX_ATTEMPTS} attempts")


HEADER_V2 = (
    "# Generated by himos_skills.sim.apartment_generator_v2 from seed {seed}; do not edit by hand.\n"
    "# Regenerate with: python -m himos_skills.sim.apartment_generator_v2 --out sim/apartments\n"
    "# Format reference: docs/apartment_format.md\n"
)


def dump_apartment_v2(apartment: Apartment, seed: int) -> str:
    """The file text of a generated v2 home: v1's layout of the text, v2's header."""
    return dump_apartment(apartment, seed, HEADER_V2)


def save_apartment(apartment: Apartment, path: Path | str, seed: int) -> Path:
    """Write a generated v2 home (v1's writer with v2's header)."""
    return v1.save_apartment(apartment, path, seed, HEADER_V2)


def main(argv: Sequence[str] | None = None) -> int:
    """Write the shipped v2 set (and optionally a plan PNG of each) into ``--out``."""
    from himos_skills.sim.shipped_apartments import main_for

    return main_for(2, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    raise SystemExit(main())
