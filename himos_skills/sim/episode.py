"""Per-episode layout sampling: containers, targets and the robot's start (design.md section 2).

Everything is drawn from one seeded ``numpy`` generator, so a seed fixes the episode. The
rules are the paper's and the authors' code's: three containers along walls, at least 2 m
apart, never in a doorway, rejected on collision; hidden categories always inside a
container; free targets at least 1.4 m from doors and more than 3 m geodesic from the start;
training draws six categories with replacement (duplicates leave a slot empty), evaluation
exactly k.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from scipy import ndimage
from skimage.draw import polygon

from himos_skills.errors import HimosError
from himos_skills.paths import APARTMENTS_DIR
from himos_skills.sim.apartment import Apartment
from himos_skills.sim.objects import ContainerKind, ObjectCatalog, box_corners, grow_box, open_part_footprint, target_footprint
from himos_skills.sim.occupancy import Grid, door_leaf_box, rasterize, traversable
from himos_skills.task.config import TaskConfig
from himos_skills.task.geodesic import GeodesicMap
from himos_skills.task.spl import shortest_visiting_length

MAX_TRIES = 200  # rejection-sampling attempts per object before the episode is redrawn
MAX_EPISODE_REDRAWS = 20
POCKET_AREA = 0.5  # m²: floor an open container may cut off without harm (a corner)
OPENING_SAMPLES = 5  # positions of the moving part checked between closed and open
APPROACH_SNAP = 0.3  # m: a container's approach point must be this close to a reachable cell
FOUND_MARGIN = 0.3  # m inside the found distance where the robot must be able to stand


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
    "free target placement": "no spot for a free target more than 3 m (geodesic) from the start and 1.4 m from doors",
    "start blocked by targets": "the start is inside a free target's footprint",
    "target out of reach": "a free target cannot be reached within the found distance",
    "floor cut off by open door leaves": "an open door leaf (at its magic-open angle) leaves a gap narrower than the robot's "
    "clearance, cutting a part of the floor off: the doorways, or the gaps beside the open leaves, are too narrow for this robot",
    "floor cut off by open containers": "an open container door or drawer cuts a part of the floor off: container_areas "
    "along narrow passages need moving",
    "container front unreachable when open": "with everything open, a container's front is no longer reachable",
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


def _solvable_geodesic(
    ctx: _Context, containers: list[ContainerPlacement], targets: list[TargetPlacement], start: tuple[float, float, float], approach: list[tuple[float, float]]
) -> GeodesicMap | None:
    """The geodesic map with every obstacle of the episode, if the episode is solvable on it.

    Free targets are obstacles too: one in a narrow corridor could cut the apartment in two.
    Every free target must then be reachable within the found distance (less a margin) and
    every container's approach point at all, from the start, with the doors open.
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
    refusal = _open_refusal(ctx, containers, footprints, region, approach)
    if refusal is not None:
        ctx.reject(refusal)
        return None
    reach = ctx.task.found_distance - FOUND_MARGIN
    if any(geodesic.snap_distance((t.x, t.y)) > reach for t in targets if t.container is None):
        ctx.reject("target out of reach")
        return None
    return geodesic


def _open_refusal(
    ctx: _Context, containers: list[ContainerPlacement], footprints: list[np.ndarray], region: np.ndarray, approach: list[tuple[float, float]]
) -> str | None:
    """Which check refuses the layout with everything open (None: it stays connected), and why.

    Told apart only on refusal (one more raster), so a draw that passes costs what it did:
    the door leaves alone, or the containers too, cut the floor; or a front is cut off.
    """
    if _stays_connected_when_open(ctx, containers, footprints, region, approach):
        return None
    pocket, _ = _open_pockets(ctx, [], footprints, region, doors=True)
    if pocket:
        return "floor cut off by open door leaves"
    pocket, _ = _open_pockets(ctx, containers, footprints, region, doors=True)
    return "floor cut off by open containers" if pocket else "container front unreachable when open"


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
) -> bool:
    """Whether opening every container and door leaves the floor in one piece, fronts on it.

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
        return False
    return all(geodesic.snap_distance(pt) <= APPROACH_SNAP for pt in approach)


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
    return str(shipped) if shipped.exists() else f"apartment '{apartment.name}' (file unknown)"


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
    doors = np.array([d.center for d in ctx.apartment.doors]) if ctx.apartment.doors else np.zeros((0, 2))
    targets: list[TargetPlacement] = []
    goal_points: list[tuple[float, float]] = []
    far_cells = cells[from_start[cells[:, 0], cells[:, 1]] > ctx.task.target_min_start_geodesic]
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
        for _ in range(MAX_TRIES):
            if len(far_cells) == 0:
                ctx.reject("free target placement")
                return None
            r, c = far_cells[int(ctx.rng.integers(len(far_cells)))]
            x, y = grid.cell_to_world(int(r), int(c))
            if len(doors) and np.min(np.hypot(*(doors - [x, y]).T)) < ctx.task.target_min_door_distance:
                continue
            if any(t.container is None and math.dist((x, y), (t.x, t.y)) < ctx.task.target_min_separation for t in targets):
                continue
            targets.append(TargetPlacement(category, float(x), float(y)))
            goal_points.append((float(x), float(y)))
            break
        else:
            ctx.reject("free target placement")
            return None
    final = _solvable_geodesic(ctx, containers, targets, start, approach)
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
