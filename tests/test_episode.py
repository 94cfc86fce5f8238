"""Per-episode sampling: seeded, and every placement rule of the paper holds."""

import math

import numpy as np
import pytest

from himos_skills.sim.episode import draw_categories, sample_episode
from himos_skills.sim.objects import object_catalog
from himos_skills.sim.occupancy import rasterize, traversable
from himos_skills.task.config import TaskConfig
from himos_skills.task.geodesic import GeodesicMap

CATALOG = object_catalog()
RADIUS = 0.27


def test_same_seed_same_episode(two_rooms) -> None:
    a = sample_episode(two_rooms, CATALOG, 7, RADIUS)
    b = sample_episode(two_rooms, CATALOG, 7, RADIUS)
    assert a == b
    assert sample_episode(two_rooms, CATALOG, 8, RADIUS) != a


def test_training_draws_one_to_six_distinct_categories() -> None:
    rng = np.random.default_rng(0)
    counts = {len(draw_categories(rng, CATALOG.categories, "train", None)) for _ in range(300)}
    assert counts <= set(range(1, 7)) and len(counts) >= 4
    for _ in range(50):
        drawn = draw_categories(rng, CATALOG.categories, "train", None)
        assert len(drawn) == len(set(drawn))


@pytest.mark.parametrize("k", [1, 3, 6])
def test_evaluation_draws_exactly_k(k: int) -> None:
    rng = np.random.default_rng(k)
    assert len(draw_categories(rng, CATALOG.categories, "eval", k)) == k


def test_placement_rules(two_rooms) -> None:
    task = TaskConfig()
    doors = [d.center for d in two_rooms.doors]
    for seed in range(15):
        layout = sample_episode(two_rooms, CATALOG, seed, RADIUS, mode="eval", num_objects=4)
        assert len(layout.containers) == task.containers_per_episode
        for i, a in enumerate(layout.containers):
            for b in layout.containers[i + 1 :]:
                assert math.dist((a.x, a.y), (b.x, b.y)) >= task.container_min_separation
        grid = rasterize(two_rooms, 0.05, doors="open")
        geo = GeodesicMap(traversable(grid, RADIUS + task.standing_margin), grid)
        for t in layout.targets:
            hidden = CATALOG.target(t.category).hidden
            assert (t.container is not None) == hidden  # hidden categories always in a container
            if not hidden:
                assert min(math.dist((t.x, t.y), d) for d in doors) >= task.target_min_door_distance
                assert geo.distance(layout.start[:2], (t.x, t.y)) > task.target_min_start_geodesic
        assert len({t.container for t in layout.targets if t.container is not None}) == sum(
            t.container is not None for t in layout.targets
        )
        assert math.isfinite(layout.shortest_path) and layout.shortest_path > 0


def test_the_robot_never_starts_in_a_doorway() -> None:
    from himos_skills.sim.apartment import apartment_path, load_apartment
    from himos_skills.sim.world import World

    apartment = load_apartment(apartment_path("seen_04"))
    with World(apartment) as world:
        for seed in range(12):
            layout = sample_episode(apartment, CATALOG, seed, world.robot.spec.base_radius, mode="eval", num_objects=2)
            world.apply_layout(layout)  # every door closed, as at an episode's start
            assert not world.robot_in_collision(), f"seed {seed}: starts in collision at {layout.start}"


@pytest.mark.parametrize("scene", ["seen_02", "unseen_01"])
def test_opening_every_container_leaves_the_floor_in_one_piece(scene: str) -> None:
    """Paper (supp., cabinet positioning): no cabinet may block a corridor once it is open."""
    from scipy import ndimage

    from himos_skills.sim.apartment import apartment_path, load_apartment
    from himos_skills.sim.episode import POCKET_AREA, container_footprints
    from himos_skills.sim.objects import grow_box, open_part_footprint, target_footprint

    apartment = load_apartment(apartment_path(scene))
    task = TaskConfig()
    for seed in range(8):
        layout = sample_episode(apartment, CATALOG, seed, RADIUS, mode="eval", num_objects=6)
        parts = [
            grow_box(open_part_footprint(c.kind, CATALOG.containers[c.kind], c.x, c.y, c.yaw, CATALOG.containers[c.kind].magic_open_position), task.geodesic_resolution / 2)
            for c in layout.containers
        ]
        boxes = container_footprints(layout.containers, CATALOG)  # and free targets: obstacles too
        boxes += [target_footprint(CATALOG.target(t.category), t.x, t.y) for t in layout.targets if t.container is None]
        closed = traversable(rasterize(apartment, task.geodesic_resolution, "open", boxes), RADIUS + task.standing_margin)
        opened = traversable(rasterize(apartment, task.geodesic_resolution, "open", boxes + parts), RADIUS + task.standing_margin)
        labels, _ = ndimage.label(closed, structure=np.ones((3, 3)))
        start = rasterize(apartment, task.geodesic_resolution).world_to_cell(*layout.start[:2])
        pieces, count = ndimage.label(opened & (labels == labels[start]), structure=np.ones((3, 3)))
        areas = np.sort(np.bincount(pieces.ravel())[1:])[::-1] * task.geodesic_resolution**2
        assert count >= 1 and np.all(areas[1:] < POCKET_AREA), f"{scene} seed {seed}: open containers cut off {areas[1:]} m²"


def test_with_every_door_and_container_open_every_target_stays_reachable() -> None:
    """An open leaf may not shut targets away (found in unseen_06, k = 6: a leaf swung open
    against a free target closed the only way into the corner where three targets were)."""
    from himos_skills.evaluation.episode import EpisodeSpec
    from himos_skills.paths import DATA_ROOT
    from himos_skills.sim.apartment import load_apartment
    from himos_skills.sim.episode import container_approach_point, container_footprints
    from himos_skills.sim.objects import grow_box, open_part_footprint, target_footprint
    from himos_skills.sim.occupancy import door_leaf_box

    catalog = object_catalog()
    task = TaskConfig()
    apartment = load_apartment(DATA_ROOT / "sim" / "apartments" / "unseen_06.yaml")
    for k in (5, 6):
        spec = EpisodeSpec("t", "unseen", "unseen_06", k, 0, 0)
        layout = sample_episode(apartment, catalog, spec.layout_seed, 0.3, mode="eval", num_objects=k)
        boxes = container_footprints(layout.containers, catalog)
        boxes += [target_footprint(catalog.target(t.category), t.x, t.y) for t in layout.targets if t.container is None]
        for c in layout.containers:
            model = catalog.containers[c.kind]
            boxes.append(grow_box(open_part_footprint(c.kind, model, c.x, c.y, c.yaw, model.magic_open_position), task.geodesic_resolution / 2))
        boxes += [grow_box(door_leaf_box(d, catalog.doors.magic_open_position), task.geodesic_resolution / 2) for d in apartment.doors if not d.locked]
        grid = rasterize(apartment, task.geodesic_resolution, doors="open", extra_footprints=boxes)
        geodesic = GeodesicMap(traversable(grid, 0.3 + task.standing_margin), grid)
        distances = geodesic.distances_from(layout.start[:2])
        for target, goal in zip(layout.targets, layout.goal_points):
            reach = task.found_distance if target.container is None else 0.3
            r, c = grid.world_to_cell(*goal)
            window = int(math.ceil(reach / grid.resolution))
            assert np.isfinite(distances[max(0, r - window) : r + window + 1, max(0, c - window) : c + window + 1]).any(), (k, target)
        assert all(geodesic.snap_distance(container_approach_point(c, catalog)) <= 0.3 for c in layout.containers)
