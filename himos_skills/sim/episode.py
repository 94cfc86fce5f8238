"""Per-episode layout sampling: containers, targets and the robot's start (design.md section 2).

Everything is drawn from one seeded ``numpy`` generator, so a seed fixes the episode. The
rules are the paper's and the authors' code's: three containers along walls, at least 2 m
apart, never in a doorway, rejected on collision; hidden categories always inside a
container; free targets on any collision-free floor point (beside, behind or under
furniture where they fit), at least 2 m from each other, 1.4 m from doors and more than 3 m
geodesic from the start, each with floor the robot can stand on within reach; training
draws six categories with replacement (duplicates leave a slot empty), evaluation exactly k.
"""

from __future__ import annotations

import math
from collections import Counter, OrderedDict
import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from scipy import ndimage
from scipy.spatial import ConvexHull
from skimage.draw import line, polygon
from skimage.morphology import disk

from himos_skills.errors import HimosError
from himos_skills.paths import APARTMENTS_DIR
from himos_skills.sim.apartment import Apartment, Door
from himos_skills.sim.objects import ContainerKind, ObjectCatalog, TargetModel, box_corners, grow_box, open_part_footprint, target_footprint
from himos_skills.sim.occupancy import Grid, door_box, door_leaf_box, mark_polygon, rasterize, traversable
from himos_skills.task.config import TaskConfig
from himos_skills.task.geodesic import GeodesicMap
from himos_skills.task.spl import shortest_visiting_length

# Raise when a change to the sampler redraws any episode's layout: evaluation folders record
# it, so a resume never mixes layouts of two samplers. 1: until issue #18's start check;
# 2: a start whose room cannot be opened from inside is redrawn (8 of 378 in its protocol);
# 3: so is a free target whose floor within reach an open leaf or container part covers.
LAYOUT_VERSION = 3
MAX_TRIES = 200  # rejection-sampling attempts per object before the episode is redrawn
MAX_EPISODE_REDRAWS = 60  # a draw that passes within fewer keeps its layout: raising it changes no episode
POCKET_AREA = 0.5  # m²: floor an open container may cut off without harm (a corner)
OPENING_SAMPLES = 5  # positions of the moving part checked between closed and open
APPROACH_SNAP = 0.3  # m: a container's approach point must be this close to a reachable cell
FOUND_MARGIN = 0.3  # m inside the found distance where the robot must be able to stand
OPENING_REACH = 2.0  # m from a doorway's centre where open_instance may open it from: its approach pose (TIAGo 1.35 m off) and 0.5 m of backing off
OPENING_POSE_TOLERANCE = 0.1  # m: how near open_instance must come to a fallback pose (half the approach's goal tolerance)
SWEEP_STEPS = 9  # positions of a door leaf or container door whose hull is the floor it sweeps
SIGHT_CHECKS = 32  # nearest standing cells tried for a clear line to a free target
TARGET_FLOOR_CACHE = 48  # target floors kept (a home needs one to three: one per height that passes under other tables)


@dataclass(frozen=True)
class ContainerPlacement:
    kind: ContainerKind
    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class TargetPlacement:
    category: str
    x: float
    y: float
    container: int | None = None  # index into the layout's containers when hidden


@dataclass(frozen=True)
class EpisodeLayout:
    """Everything that varies per episode in a loaded apartment."""

    apartment: str
    seed: int
    containers: list[ContainerPlacement]
    targets: list[TargetPlacement]
    start: tuple[float, float, float]
    goal_points: list[tuple[float, float]] = field(default_factory=list)  # where each target is reached
    shortest_path: float = math.inf  # L*: from start through every target, doors open

    @property
    def categories(self) -> list[str]:
        return [t.category for t in self.targets]


class EpisodeSamplingError(HimosError):
    """The apartment has no room for the requested episode; the message names the check that said no."""


# The checks a draw can fail, as the error names them, and what would make it pass. Every
# rejected draw counts against exactly one (the first that refused it).
REJECTIONS: dict[str, str] = {
    "container placement": "no spot along container_areas kept 2 m from the other containers and 1.2 m from doorways, "
    "clear of walls and furniture, with room to open: it needs longer container_areas or fewer obstacles along them",
    "container front unreachable": "a container's approach point (the robot's approach offsets) is not within "
    f"{APPROACH_SNAP} m of floor the robot can reach: container_areas need more free floor in front of them",
    "no free floor": "the robot fits nowhere: the rooms are smaller than the robot's clearance",
    "no start clear of closed doors": "nowhere to start with every door closed",
    "free target placement": "no floor where a free target's footprint is clear of walls, doorways, door swings, "
    "furniture (at the target's height), the containers and their opening doors and drawers, 1.4 m from every door and "
    "leafless opening and 2 m from the other free targets: the rooms need more open floor away from their doorways",
    "free target out of reach": "the free spots for a target had no floor the robot can stand on (and reach from the "
    "start) within the found distance less the margin and in sight at floor level: targets squeezed between furniture "
    "and walls need the robot's floor nearer",
    "free target near the start": "every free spot for a target lies within 3 m geodesic of the start: the apartment "
    "is too small for its free targets",
    "start blocked by targets": "the start is inside a free target's footprint",
    "target out of reach": "a free target's standing cell (its goal point) is no longer reachable once the episode's "
    "free targets are obstacles",
    "floor cut off by open door leaves": "an open door leaf (at its magic-open angle) leaves a gap narrower than the robot's "
    "clearance, cutting a part of the floor off: the doorways, or the gaps beside the open leaves, are too narrow for this robot",
    "floor cut off by open containers": "an open container door or drawer cuts a part of the floor off: container_areas "
    "along narrow passages need moving",
    "container front unreachable when open": "with everything open, a container's front is no longer reachable",
    "free target covered when open": "an open door leaf or container part covers all the floor within reach of a free "
    "target: the target stands in the swing of a door or container",
    "start room cannot be opened from inside": f"the start's room needs opening, but none of its doors has floor within "
    f"{OPENING_REACH} m of its doorway, clear of the leaf's swing, where the robot can stand: small rooms need their doors "
    "to swing out",
    "no tour through the targets": "no finite path from the start through every target",
}


@dataclass
class _Context:
    apartment: Apartment
    catalog: ObjectCatalog
    task: TaskConfig
    clearance: float
    rng: np.random.Generator
    rejections: Counter[str] = field(default_factory=Counter)

    def reject(self, check: str) -> None:
        """Count a draw refused by ``check`` (a key of :data:`REJECTIONS`), for the error message."""
        assert check in REJECTIONS, check
        self.rejections[check] += 1


def draw_categories(rng: np.random.Generator, categories: list[str], mode: Literal["train", "eval"], num_objects: int | None) -> list[str]:
    """Training: six draws with replacement, duplicates dropped (1-6 targets). Eval: exactly k."""
    if mode == "train" and num_objects is None:
        drawn = rng.choice(len(categories), size=len(categories), replace=True)
        return [categories[i] for i in sorted(set(drawn.tolist()))]
    k = len(categories) if num_objects is None else num_objects
    if not 1 <= k <= len(categories):
        raise ValueError(f"num_objects must be within 1..{len(categories)}; got {k}")
    return [categories[i] for i in sorted(rng.choice(len(categories), size=k, replace=False).tolist())]


def _sample_containers(ctx: _Context, base: Grid) -> list[ContainerPlacement] | None:
    areas = ctx.apartment.container_areas
    lengths = np.array([a.length for a in areas])
    kinds: list[ContainerKind] = list(ctx.catalog.containers)
    doors = np.array([d.center for d in ctx.apartment.doors]) if ctx.apartment.doors else np.zeros((0, 2))
    placed: list[ContainerPlacement] = []
    for _ in range(ctx.task.containers_per_episode):
        for _ in range(MAX_TRIES):
            area = areas[int(ctx.rng.choice(len(areas), p=lengths / lengths.sum()))]
            t = ctx.rng.uniform(0.0, 1.0)
            x = area.start[0] + t * (area.end[0] - area.start[0])
            y = area.start[1] + t * (area.end[1] - area.start[1])
            kind = kinds[int(ctx.rng.integers(len(kinds)))]
            model = ctx.catalog.containers[kind]
            if any(math.dist((x, y), (c.x, c.y)) < ctx.task.container_min_separation for c in placed):
                continue
            if len(doors) and np.min(np.hypot(*(doors - [x, y]).T)) < ctx.task.container_min_door_distance:
                continue
            corners = box_corners(x, y, area.facing, model.depth * 0.95, model.width * 0.95)
            if _footprint_hits(base, corners) or not _opens_freely(base, kind, model, x, y, area.facing):
                continue
            placed.append(ContainerPlacement(kind, x, y, area.facing))
            break
        else:
            return None
    return placed


def _opens_freely(grid: Grid, kind: ContainerKind, model, x: float, y: float, yaw: float) -> bool:  # noqa: ANN001
    """Whether the door or drawer can open all the way without meeting a wall or furniture.

    A cabinet whose door swings into a sofa could never be opened, and the target inside
    it never found (the magic opening stops at the largest collision-free position).
    """
    for q in np.linspace(model.open_threshold / OPENING_SAMPLES, model.magic_open_position, OPENING_SAMPLES):
        part = grow_box(open_part_footprint(kind, model, x, y, yaw, float(q)), grid.resolution / 2)
        if _footprint_hits(grid, part):
            return False
    return True


def _footprint_hits(grid: Grid, corners: np.ndarray) -> bool:
    rows, cols = grid.world_to_cell(corners[:, 0], corners[:, 1])
    rr, cc = polygon(np.asarray(rows), np.asarray(cols), shape=grid.occupied.shape)
    return bool(grid.occupied[rr, cc].any()) or len(rr) == 0


def container_footprints(layout_containers: list[ContainerPlacement], catalog: ObjectCatalog) -> list[np.ndarray]:
    return [box_corners(c.x, c.y, c.yaw, catalog.containers[c.kind].depth, catalog.containers[c.kind].width) for c in layout_containers]


def container_approach_point(c: ContainerPlacement, catalog: ObjectCatalog) -> tuple[float, float]:
    """Where the robot stands to open a container (``objects.yaml``: ``approach``)."""
    return catalog.containers[c.kind].approach_point(c.x, c.y, c.yaw)


@dataclass(frozen=True)
class _TargetFloor:
    """Where a free target of one size and height may stand in an apartment before the
    episode's containers come in: built once per apartment and size (:func:`_target_floor`),
    read-only."""

    sight: np.ndarray  # bool (rows, cols): what blocks a straight line on the floor up to the target's height, doors open
    candidates: np.ndarray  # (n, 2) int32 (row, col): cells where the footprint is clear, 1.4 m from doors and openings


_TARGET_FLOORS: OrderedDict[tuple[object, ...], _TargetFloor] = OrderedDict()


def _target_floor(ctx: _Context, model: TargetModel) -> _TargetFloor:
    """The floor a free target of this model may stand on, cached by the apartment's digest and
    everything else it depends on (the rasters are the costly part; episodes are drawn per reset)."""
    half = float(np.max(np.abs(target_footprint(model, 0.0, 0.0))))
    # what the floor depends on: sizes that cover the same cells and heights that pass under
    # the same tables share one (in a home without legs all three free categories do)
    under = tuple(f.legs is not None and model.height < f.legs.clearance for f in ctx.apartment.furniture)
    cells = int(math.ceil(half / ctx.task.geodesic_resolution - 1e-9))
    key = (ctx.apartment.digest, ctx.task.geodesic_resolution, under, cells, ctx.catalog.doors.magic_open_position, ctx.task.target_min_door_distance)
    floor = _TARGET_FLOORS.pop(key, None)  # taken out and put back last: least recently used first out
    if floor is None:
        floor = _build_target_floor(ctx, model.height, cells)
    _TARGET_FLOORS[key] = floor
    while len(_TARGET_FLOORS) > TARGET_FLOOR_CACHE:
        _TARGET_FLOORS.popitem(last=False)
    return floor


def _build_target_floor(ctx: _Context, height: float, cells: int) -> _TargetFloor:
    """Cells where a target ``height`` tall, whose square footprint covers cell centres up to
    ``cells`` cells from its own, stands clear (issue #18).

    Furniture counts only where it occupies the floor up to the target's height (a table's
    legs, where its underside is higher), so a target may stand beside, behind or under it.
    Every doorway counts as closed (a target never stands in one) and every door leaf's swing
    up to its magic-open angle is kept clear, so no door ever opens into a target. The
    authors' code draws the point from iGibson's floor map without objects and rejects it on
    a physics collision test (``hrl_task.py``, ``reset_cracker_objects``); this is that test on
    the plan, with the footprint's square dilated over the grid.
    """
    grid = rasterize(ctx.apartment, ctx.task.geodesic_resolution, doors="open", below=height)
    sight = grid.occupied.copy()
    place = Grid(grid.occupied.copy(), grid.origin, grid.resolution)
    for door in ctx.apartment.doors:
        mark_polygon(place, door_box(door, ctx.apartment.wall_thickness))
        if not door.locked:
            mark_polygon(place, _leaf_sweep(door, ctx.catalog.doors.magic_open_position))
    square = np.ones((2 * cells + 1, 2 * cells + 1), dtype=bool)
    clear = ~ndimage.binary_dilation(place.occupied, structure=square)
    if grid.rooms is not None:
        clear &= grid.rooms
    rows, cols = np.nonzero(clear)
    x, y = grid.cell_to_world(rows, cols)
    keep = np.ones(len(rows), dtype=bool)
    # Authors' code: 1.4 m from every door. Ours: from every leafless opening too (a doorway
    # without a leaf, format 2), so a target never stands in or just beside a passage either.
    for cx, cy in [d.center for d in ctx.apartment.doors] + [o.center for o in ctx.apartment.openings]:
        keep &= np.hypot(x - cx, y - cy) >= ctx.task.target_min_door_distance
    candidates = np.stack([rows[keep], cols[keep]], axis=1).astype(np.int32)
    sight.flags.writeable = False
    candidates.flags.writeable = False
    return _TargetFloor(sight=sight, candidates=candidates)


def _leaf_sweep(door: Door, angle: float) -> np.ndarray:
    """The floor a door's leaf sweeps from closed to ``angle`` open: the hull of its positions."""
    corners = np.concatenate([door_leaf_box(door, float(q)) for q in np.linspace(0.0, angle, SWEEP_STEPS)])
    return corners[ConvexHull(corners).vertices]


@dataclass(frozen=True)
class _KeepOut:
    """A container and the floor its door or drawer sweeps as it opens: no free target there."""

    polygon: np.ndarray  # convex, (n, 2)
    centre: np.ndarray
    radius: float


def _container_keep_outs(ctx: _Context, containers: list[ContainerPlacement]) -> list[_KeepOut]:
    out = []
    for c in containers:
        model = ctx.catalog.containers[c.kind]
        parts = [box_corners(c.x, c.y, c.yaw, model.depth, model.width)]
        parts += [open_part_footprint(c.kind, model, c.x, c.y, c.yaw, float(q)) for q in np.linspace(0.0, model.magic_open_position, SWEEP_STEPS)]
        corners = np.concatenate(parts)
        hull = corners[ConvexHull(corners).vertices]
        centre = hull.mean(axis=0)
        out.append(_KeepOut(hull, centre, float(np.max(np.hypot(*(hull - centre).T)))))
    return out


def _convex_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two convex polygons overlap (separating axis test on both polygons' edge normals)."""
    edges = np.concatenate([np.roll(a, -1, axis=0) - a, np.roll(b, -1, axis=0) - b])
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
    pa, pb = a @ normals.T, b @ normals.T
    return not bool(np.any((pa.max(axis=0) < pb.min(axis=0)) | (pb.max(axis=0) < pa.min(axis=0))))


def _standing_cells(
    ctx: _Context,
    grid: Grid,
    reachable: np.ndarray,
    from_start: np.ndarray,
    blocks_sight: tuple[np.ndarray, ...],
    x: float,
    y: float,
    half: float,
) -> tuple[tuple[int, int], tuple[int, int]] | None:
    """Where the robot can stand to find a free target: (nearest cell, goal cell), or None.

    Both are cells of ``reachable`` within the found distance less ``FOUND_MARGIN`` with a
    clear straight line to the target on the floor (none of ``blocks_sight``), so neither is
    ever the other side of a wall. The nearest is measured with the target not yet there (as
    the authors' map has it: a target in the open is its own nearest cell); the goal cell is
    the nearest where the robot still stands once the target is an obstacle, ties broken
    towards the start: it is the target's goal point for L* (the robot never stands on it).
    """
    reach = ctx.task.found_distance - FOUND_MARGIN
    window = int(math.ceil(reach / grid.resolution))
    r0, c0 = grid.world_to_cell(x, y)
    rows, cols = grid.shape
    top, left = max(r0 - window, 0), max(c0 - window, 0)
    sub_r, sub_c = np.nonzero(reachable[top : min(r0 + window + 1, rows), left : min(c0 + window + 1, cols)])
    sub_r, sub_c = sub_r + top, sub_c + left
    cx, cy = grid.cell_to_world(sub_r, sub_c)
    dx, dy = np.abs(cx - x), np.abs(cy - y)
    distance = np.hypot(dx, dy)
    within = distance <= reach
    gap = np.hypot(np.maximum(dx - half, 0.0), np.maximum(dy - half, 0.0))  # to the target's footprint
    clear = within & (gap > ctx.clearance + grid.resolution / 2)
    rounded = np.round(distance / grid.resolution, 6)  # equal distances tie exactly

    def first_in_sight(order: np.ndarray) -> tuple[int, int] | None:
        for i in order[:SIGHT_CHECKS]:
            rr, cc = line(int(sub_r[i]), int(sub_c[i]), r0, c0)
            if not any(blocked[rr, cc].any() for blocked in blocks_sight):
                return int(sub_r[i]), int(sub_c[i])
        return None

    clear_idx = np.flatnonzero(clear)
    goal = first_in_sight(clear_idx[np.lexsort((from_start[sub_r[clear_idx], sub_c[clear_idx]], rounded[clear_idx]))])
    if goal is None:
        return None
    within_idx = np.flatnonzero(within)
    nearest = first_in_sight(within_idx[np.argsort(distance[within_idx], kind="stable")])
    return (nearest if nearest is not None else goal), goal


def _place_free_target(
    ctx: _Context,
    model: TargetModel,
    grid: Grid,
    reachable: np.ndarray,
    from_start: np.ndarray,
    containers: tuple[np.ndarray, list[_KeepOut]],
    targets: list[TargetPlacement],
) -> tuple[TargetPlacement, tuple[float, float]] | None:
    """Draw a free target's spot and its goal point (``MAX_TRIES`` draws), or count why not.

    The authors' code (``hrl_task.py``, ``reset_cracker_objects``): up to 200 random floor
    points, each kept 2.0 m from the other free targets (``object_distance``), 1.4 m from
    every door, collision-free, and farther than ``target_dist_min`` (3.0 m in their
    configs) along iGibson's shortest path from the start, which runs to the graph node
    nearest the point and then straight on. Here that path runs on the robot's floor to the
    nearest cell it can stand on in sight of the target (:func:`_standing_cells`), then
    straight to the target.
    """
    floor = _target_floor(ctx, model)
    if len(floor.candidates) == 0:
        ctx.reject("free target placement")
        return None
    container_cells, keep_outs = containers
    half = float(np.max(np.abs(target_footprint(model, 0.0, 0.0))))
    refused: Counter[str] = Counter()
    for _ in range(MAX_TRIES):
        r, c = floor.candidates[int(ctx.rng.integers(len(floor.candidates)))]
        x, y = grid.cell_to_world(int(r), int(c))
        if any(t.container is None and math.dist((x, y), (t.x, t.y)) < ctx.task.target_min_separation for t in targets):
            refused["free target placement"] += 1
            continue
        footprint = target_footprint(model, x, y)
        near = [k for k in keep_outs if math.dist((x, y), k.centre) <= k.radius + half * math.sqrt(2)]
        if any(_convex_overlap(footprint, k.polygon) for k in near):
            refused["free target placement"] += 1
            continue
        standing = _standing_cells(ctx, grid, reachable, from_start, (floor.sight, container_cells), x, y, half)
        if standing is None:
            refused["free target out of reach"] += 1
            continue
        nearest, goal = standing
        if from_start[nearest] + math.dist(grid.cell_to_world(*nearest), (x, y)) <= ctx.task.target_min_start_geodesic:
            refused["free target near the start"] += 1
            continue
        gx, gy = grid.cell_to_world(*goal)
        return TargetPlacement(model.category, float(x), float(y)), (float(gx), float(gy))
    ctx.reject(refused.most_common(1)[0][0])
    return None


def _solvable_geodesic(
    ctx: _Context,
    containers: list[ContainerPlacement],
    targets: list[TargetPlacement],
    start: tuple[float, float, float],
    approach: list[tuple[float, float]],
    goal_points: list[tuple[float, float]],
) -> GeodesicMap | None:
    """The geodesic map with every obstacle of the episode, if the episode is solvable on it.

    Free targets are obstacles too: one in a narrow corridor could cut the apartment in two.
    Every free target's goal point (the cell within the found distance, less a margin, where
    the robot stands to find it) must then stay reachable, and every container's approach
    point within ``APPROACH_SNAP``, from the start, with the doors open.
    """
    footprints = container_footprints(containers, ctx.catalog)
    footprints += [target_footprint(ctx.catalog.target(t.category), t.x, t.y) for t in targets if t.container is None]
    grid = rasterize(ctx.apartment, ctx.task.geodesic_resolution, doors="open", extra_footprints=footprints)
    free = traversable(grid, ctx.clearance)
    components, _ = ndimage.label(free, structure=np.ones((3, 3)))
    r, c = grid.world_to_cell(start[0], start[1])
    if not free[r, c]:
        ctx.reject("start blocked by targets")
        return None
    region = components == components[r, c]
    geodesic = GeodesicMap(region, grid)
    if any(geodesic.snap_distance(pt) > APPROACH_SNAP for pt in approach):
        ctx.reject("container front unreachable")
        return None
    refusal, opened = _open_refusal(ctx, containers, footprints, region, approach)
    if refusal is None:
        assert opened is not None
        refusal = _covered_when_open(ctx, targets, opened) or _trapped_start(ctx, footprints, start, goal_points, approach, opened)
    if refusal is not None:
        ctx.reject(refusal)
        return None
    # a goal point is a cell centre: it snaps onto itself while the robot can still stand there
    if any(geodesic.snap_distance(goal) > ctx.task.geodesic_resolution / 2 for t, goal in zip(targets, goal_points) if t.container is None):
        ctx.reject("target out of reach")
        return None
    return geodesic


def _open_refusal(
    ctx: _Context, containers: list[ContainerPlacement], footprints: list[np.ndarray], region: np.ndarray, approach: list[tuple[float, float]]
) -> tuple[str | None, GeodesicMap | None]:
    """Which check refuses the layout with everything open (None: it stays connected), and why;
    with the geodesic map of the floor that stays connected when it passes.

    Told apart only on refusal (one more raster), so a draw that passes costs what it did:
    the door leaves alone, or the containers too, cut the floor; or a front is cut off.
    """
    opened = _stays_connected_when_open(ctx, containers, footprints, region, approach)
    if opened is not None:
        return None, opened
    pocket, _ = _open_pockets(ctx, [], footprints, region, doors=True)
    if pocket:
        return "floor cut off by open door leaves", None
    pocket, _ = _open_pockets(ctx, containers, footprints, region, doors=True)
    return ("floor cut off by open containers" if pocket else "container front unreachable when open"), None


def _covered_when_open(ctx: _Context, targets: list[TargetPlacement], opened: GeodesicMap) -> str | None:
    """Why a free target would be out of reach with everything open (None: every one keeps floor).

    Found in the #18 protocol: a plant beside a bed in unseen_06 had its standing floor under
    a door leaf swung open; the robot, which opens doors as it goes, could then get no nearer
    than 1.46 m, outside the 1.3 m found distance, for the rest of the episode. With
    everything open, each free target keeps a cell of the connected floor within the found
    distance less ``FOUND_MARGIN``, as it must with everything closed.
    """
    reach = ctx.task.found_distance - FOUND_MARGIN
    rows, cols = np.nonzero(opened.traversable)
    xs, ys = opened.grid.cell_to_world(rows, cols)
    for t in targets:
        if t.container is None and not np.any(np.hypot(xs - t.x, ys - t.y) <= reach):
            return "free target covered when open"
    return None


def _trapped_start(
    ctx: _Context,
    footprints: list[np.ndarray],
    start: tuple[float, float, float],
    goal_points: list[tuple[float, float]],
    approach: list[tuple[float, float]],
    opened: GeodesicMap,
) -> str | None:
    """Why the robot could not get out of the room it starts in (None: it can).

    Found in the #18 protocol (8 of Greedy's 24 failures): starts in a closet or a small
    bathroom behind its closed door, whose leaf swings in over nearly all the floor. Either
    no pose inside was clear of the swing (unseen_04's bathroom_2: the opening failed every
    time), or the one clear pose was a single cell the skill did not find, and the opening
    left the robot in the corner behind the leaf (unseen_01's closet_1). A home may have such
    rooms; an episode must not start in one.

    So, unless everything the episode needs lies in the start's closed-door room, one of that
    room's doors must leave room for an opening pose: a disc of ``OPENING_POSE_TOLERANCE``
    within ``OPENING_REACH`` of its doorway, clear of the leaf's whole sweep by the robot's
    clearance (magic opening checks the sweep against the robot), on the floor that stays
    connected with every door and container open (skills/builtin/open_instance.py).
    """
    closed = rasterize(ctx.apartment, ctx.task.geodesic_resolution, doors="closed", extra_footprints=footprints)
    free = traversable(closed, ctx.clearance)
    components, _ = ndimage.label(free, structure=np.ones((3, 3)))
    r, c = closed.world_to_cell(start[0], start[1])
    room = components == components[r, c]

    rows, cols = np.nonzero(room)
    xs, ys = closed.cell_to_world(rows, cols)
    if all(np.any(np.hypot(xs - x, ys - y) <= APPROACH_SNAP) for x, y in [*goal_points, *approach]):
        return None  # everything the episode needs is in the start's room (within a snap)
    standing = opened.traversable[rows, cols]
    pose_disc = disk(round(OPENING_POSE_TOLERANCE / closed.resolution), dtype=bool)
    angle = ctx.catalog.doors.magic_open_position
    for door in ctx.apartment.doors:
        if door.locked:
            continue
        near = standing & (np.hypot(xs - door.center[0], ys - door.center[1]) <= OPENING_REACH)
        if not np.any(near) or not _borders(room, closed, door):
            continue
        # the closed-door raster with the leaf's sweep drawn on it: what rasterising it all again gives
        swept = dataclasses.replace(closed, occupied=closed.occupied.copy())
        mark_polygon(swept, _leaf_sweep(door, angle))
        clear = np.zeros_like(room)
        clear[rows[near], cols[near]] = traversable(swept, ctx.clearance)[rows[near], cols[near]]
        # a pose the skill can be sent to: its whole goal tolerance on that floor
        if np.any(ndimage.binary_erosion(clear, structure=pose_disc)):
            return None
    return "start room cannot be opened from inside"


def _borders(room: np.ndarray, grid: Grid, door: Door) -> bool:
    """Whether a closed door is one of the room's: floor of the room lies just in front of its
    doorway on one side (the check within reach alone would count a door behind a wall)."""
    for side in (1.0, -1.0):
        for depth in np.arange(0.1, OPENING_REACH, grid.resolution):
            x = door.center[0] + side * depth * door.normal[0]
            y = door.center[1] + side * depth * door.normal[1]
            r, c = grid.world_to_cell(x, y)
            if 0 <= r < room.shape[0] and 0 <= c < room.shape[1] and room[r, c]:
                return True
    return False


def _open_pockets(
    ctx: _Context, containers: list[ContainerPlacement], footprints: list[np.ndarray], region: np.ndarray, doors: bool
) -> tuple[bool, GeodesicMap | None]:
    """Whether opening these containers (and the doors) cuts off a pocket of ``POCKET_AREA`` or
    more, and the geodesic map of the main piece (None when nothing is left)."""
    opened = list(footprints)
    for placement in containers:
        model = ctx.catalog.containers[placement.kind]
        part = open_part_footprint(placement.kind, model, placement.x, placement.y, placement.yaw, model.magic_open_position)
        opened.append(grow_box(part, ctx.task.geodesic_resolution / 2))
    if doors:
        angle = ctx.catalog.doors.magic_open_position
        opened += [grow_box(door_leaf_box(door, angle), ctx.task.geodesic_resolution / 2) for door in ctx.apartment.doors if not door.locked]
    grid = rasterize(ctx.apartment, ctx.task.geodesic_resolution, doors="open", extra_footprints=opened)
    still = traversable(grid, ctx.clearance) & region
    components, count = ndimage.label(still, structure=np.ones((3, 3)))
    if count == 0:
        return True, None
    sizes = np.bincount(components.ravel())[1:] * grid.resolution**2
    main = int(np.argmax(sizes)) + 1
    if np.any(np.delete(sizes, main - 1) >= POCKET_AREA):
        return True, None
    return False, GeodesicMap(components == main, grid)


def _stays_connected_when_open(
    ctx: _Context, containers: list[ContainerPlacement], footprints: list[np.ndarray], region: np.ndarray, approach: list[tuple[float, float]]
) -> GeodesicMap | None:
    """The floor left when every container and door is open, if it stays in one piece with
    the containers' fronts on it (None otherwise).

    Paper (supplementary, "Cabinet positioning"): cabinets are placed where they do not
    block doorways or narrow corridors. An open cabinet door or a pulled drawer across a
    corridor would shut the robot in (or out of) a part of the apartment for the rest of the
    episode, as nothing closes it again; so would a door leaf swung open against a cabinet or
    a free target (found in evaluation: unseen_06, k = 6, the leaf closed the gap between a
    target and the wall, and three targets behind it could never be reached). Doors are
    checked at the angle magic opening leaves them. Pockets smaller than ``POCKET_AREA`` (the
    corner behind an open door) do not count.

    The robot's clearance decides it as much as the plan does: a 0.9 m doorway keeps about
    0.84 m beside its own open leaf, so a robot planned with a clearance past about 0.37 m can
    pass no open door (issue #17: TIAGo Pro with its 0.36 m length as radius, 0.405 m).
    """
    cut, geodesic = _open_pockets(ctx, containers, footprints, region, doors=True)
    if cut or geodesic is None:
        return None
    return geodesic if all(geodesic.snap_distance(pt) <= APPROACH_SNAP for pt in approach) else None


def sample_episode(
    apartment: Apartment,
    catalog: ObjectCatalog,
    seed: int,
    robot_radius: float,
    mode: Literal["train", "eval"] = "train",
    num_objects: int | None = None,
    task: TaskConfig = TaskConfig(),
    source: Path | str | None = None,
) -> EpisodeLayout:
    """Draw a full, solvable episode layout for an apartment from a seed.

    ``source``: the apartment's file, for the error (a shipped apartment's is found by name).
    """
    rng = np.random.default_rng(seed)
    ctx = _Context(apartment, catalog, task, robot_radius + task.standing_margin, rng)
    base = rasterize(apartment, task.geodesic_resolution, doors="open")
    for _ in range(MAX_EPISODE_REDRAWS):
        layout = _try_episode(ctx, base, seed, mode, num_objects)
        if layout is not None:
            return layout
    raise EpisodeSamplingError(_no_episode_message(ctx, seed, robot_radius, source))


def apartment_file(apartment: Apartment, source: Path | str | None = None) -> str:
    """The apartment's file as an error names it: the given one, a shipped one by name, or just the name."""
    if source is not None:
        return str(source)
    shipped = APARTMENTS_DIR / f"{apartment.name}.yaml"
    # a v1 home (sim/apartments/v1) has a shipped v2 home's name: name the file only if it is this one
    if shipped.exists():
        from himos_skills.sim.apartment import load_apartment

        if load_apartment(shipped, check=False).digest == apartment.digest:
            return str(shipped)
    return f"apartment '{apartment.name}' (file unknown)"


def _no_episode_message(ctx: _Context, seed: int, robot_radius: float, source: Path | str | None) -> str:
    """What refused the draws, most often first, and what would make the dominant check pass."""
    counts = ctx.rejections.most_common()
    dominant = counts[0][0] if counts else "container placement"
    tally = ", ".join(f"{check} {n}" for check, n in counts)
    return (
        f"{apartment_file(ctx.apartment, source)}: no valid episode after {MAX_EPISODE_REDRAWS} draws (seed {seed}, "
        f"robot radius {robot_radius:.2f} m, clearance {ctx.clearance:.3f} m); rejected by: {tally}. "
        f"Mostly '{dominant}': {REJECTIONS[dominant]}"
    )


def _try_episode(ctx: _Context, base: Grid, seed: int, mode: Literal["train", "eval"], num_objects: int | None) -> EpisodeLayout | None:
    containers = _sample_containers(ctx, base)
    if containers is None:
        ctx.reject("container placement")
        return None
    grid = rasterize(ctx.apartment, ctx.task.geodesic_resolution, doors="open", extra_footprints=container_footprints(containers, ctx.catalog))
    free = traversable(grid, ctx.clearance)
    components, count = ndimage.label(free, structure=np.ones((3, 3)))
    if count == 0:
        ctx.reject("no free floor")
        return None
    largest = np.argmax(np.bincount(components.ravel())[1:]) + 1
    reachable = components == largest
    geodesic = GeodesicMap(reachable, grid)
    approach = [container_approach_point(c, ctx.catalog) for c in containers]
    if any(geodesic.snap_distance(pt) > APPROACH_SNAP for pt in approach):
        ctx.reject("container front unreachable")
        return None
    cells = np.argwhere(reachable)
    # the robot starts with every door closed: never inside a doorway
    closed = rasterize(ctx.apartment, ctx.task.geodesic_resolution, doors="closed", extra_footprints=container_footprints(containers, ctx.catalog))
    standable = cells[traversable(closed, ctx.clearance)[cells[:, 0], cells[:, 1]]]
    if len(standable) == 0:
        ctx.reject("no start clear of closed doors")
        return None
    r, c = standable[int(ctx.rng.integers(len(standable)))]
    sx, sy = grid.cell_to_world(int(r), int(c))
    start = (float(sx), float(sy), float(ctx.rng.uniform(-math.pi, math.pi)))
    from_start = geodesic.distances_from(start[:2])

    categories = draw_categories(ctx.rng, ctx.catalog.categories, mode, num_objects)
    hidden_slots = list(ctx.rng.permutation(len(containers)))
    targets: list[TargetPlacement] = []
    goal_points: list[tuple[float, float]] = []
    # the containers' own cells (they block a line of sight on the floor) and the floor they open over
    keep_clear = (grid.occupied & ~base.occupied, _container_keep_outs(ctx, containers))
    for category in categories:
        model = ctx.catalog.target(category)
        if model.hidden:
            if not hidden_slots:
                ctx.reject("container placement")  # fewer containers than hidden targets
                return None
            index = int(hidden_slots.pop())
            box = containers[index]
            targets.append(TargetPlacement(category, box.x, box.y, container=index))
            goal_points.append(approach[index])
            continue
        placed = _place_free_target(ctx, model, grid, reachable, from_start, keep_clear, targets)
        if placed is None:
            return None
        targets.append(placed[0])
        goal_points.append(placed[1])
    final = _solvable_geodesic(ctx, containers, targets, start, approach, goal_points)
    if final is None:
        return None
    shortest = shortest_visiting_length(final.pairwise([start[:2], *goal_points]))
    if not math.isfinite(shortest):
        ctx.reject("no tour through the targets")
        return None
    return EpisodeLayout(
        apartment=ctx.apartment.name,
        seed=seed,
        containers=containers,
        targets=targets,
        start=start,
        goal_points=goal_points,
        shortest_path=shortest,
    )


@dataclass(frozen=True)
class _OverlayContainer:
    name: str
    kind: str
    footprint: np.ndarray


@dataclass(frozen=True)
class _OverlayTarget:
    category: str
    position: tuple[float, float]
    hidden: bool


@dataclass(frozen=True)
class LayoutOverlay:
    """What a plan picture draws of one episode (containers, targets, the robot's start)."""

    containers: list[_OverlayContainer]
    targets: list[_OverlayTarget]
    start: tuple[float, float, float]


def layout_overlay(layout: EpisodeLayout, catalog: ObjectCatalog) -> LayoutOverlay:
    footprints = container_footprints(layout.containers, catalog)
    containers = [_OverlayContainer(f"{c.kind}_{i}", c.kind, fp) for i, (c, fp) in enumerate(zip(layout.containers, footprints))]
    targets = [_OverlayTarget(t.category, (t.x, t.y), t.container is not None) for t in layout.targets]
    return LayoutOverlay(containers=containers, targets=targets, start=layout.start)
