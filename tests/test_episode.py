"""Per-episode sampling: seeded, and every placement rule of the paper holds."""

import math
from pathlib import Path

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


def _free_target_checks(apartment, layout, task: TaskConfig = TaskConfig()) -> None:
    """The free-target rules (issue #18) on one layout: 2 m apart, 1.4 m from doors and leafless
    openings, more than 3 m geodesic from the start (on the robot's floor to the nearest cell
    it can stand on, then straight), and a goal point the robot can stand on and reach within
    the found distance less the margin, once the free targets are obstacles too."""
    from himos_skills.sim.episode import FOUND_MARGIN, container_footprints
    from himos_skills.sim.objects import target_footprint

    free = [(t, g) for t, g in zip(layout.targets, layout.goal_points) if t.container is None]
    passages = [d.center for d in apartment.doors] + [o.center for o in apartment.openings]
    boxes = container_footprints(layout.containers, CATALOG)
    grid = rasterize(apartment, task.geodesic_resolution, "open", boxes)
    before = GeodesicMap(traversable(grid, RADIUS + task.standing_margin), grid)
    from_start = before.distances_from(layout.start[:2])
    boxes += [target_footprint(CATALOG.target(t.category), t.x, t.y) for t, _ in free]
    after = rasterize(apartment, task.geodesic_resolution, "open", boxes)
    standable = traversable(after, RADIUS + task.standing_margin)
    reachable = np.isfinite(GeodesicMap(standable, after).distances_from(layout.start[:2]))
    for i, (t, goal) in enumerate(free):
        assert all(math.dist((t.x, t.y), (u.x, u.y)) >= task.target_min_separation for u, _ in free[i + 1 :])
        assert min(math.dist((t.x, t.y), d) for d in passages) >= task.target_min_door_distance
        nearest = before.snap((t.x, t.y))
        assert from_start[nearest] + math.dist(grid.cell_to_world(*nearest), (t.x, t.y)) > task.target_min_start_geodesic
        assert math.dist(goal, (t.x, t.y)) <= task.found_distance - FOUND_MARGIN  # findable from where it is reached
        assert reachable[after.world_to_cell(*goal)], f"{t}: the robot cannot stand at its goal point {goal}"


def test_placement_rules(two_rooms) -> None:
    task = TaskConfig()
    assert task.target_min_separation == 2.0  # the authors' object_distance (hrl_task.py)
    for seed in range(15):
        layout = sample_episode(two_rooms, CATALOG, seed, RADIUS, mode="eval", num_objects=4)
        assert len(layout.containers) == task.containers_per_episode
        for i, a in enumerate(layout.containers):
            for b in layout.containers[i + 1 :]:
                assert math.dist((a.x, a.y), (b.x, b.y)) >= task.container_min_separation
        for t in layout.targets:
            hidden = CATALOG.target(t.category).hidden
            assert (t.container is not None) == hidden  # hidden categories always in a container
        _free_target_checks(two_rooms, layout, task)
        assert len({t.container for t in layout.targets if t.container is not None}) == sum(
            t.container is not None for t in layout.targets
        )
        assert math.isfinite(layout.shortest_path) and layout.shortest_path > 0


def _legged_home(tmp_path: Path, two_rooms_path: Path) -> Path:
    """The two-room test apartment in format 2: a large table on legs (underside at 0.7 m,
    higher than every free target) in the left room, a solid 0.9 m box in the right one, and
    a leafless opening where the door was."""
    import yaml

    data = yaml.safe_load(two_rooms_path.read_text())
    data["format"], data["name"] = "himos-apartment/2", "legged"
    data["doors"], data["openings"] = [], [{"name": "arch", "start": [4.0, 1.55], "end": [4.0, 2.45]}]
    data["furniture"] = [
        {"name": "table", "center": [2.0, 2.5], "size": [2.2, 1.4, 0.75], "legs": {"clearance": 0.7, "thickness": 0.05}},
        {"name": "chest", "center": [6.5, 1.1], "size": [1.2, 0.9, 0.9]},
    ]
    path = tmp_path / "legged.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_a_free_target_may_stand_under_a_legged_table_never_inside_a_solid_box(tmp_path: Path, two_rooms_path: Path) -> None:
    from himos_skills.sim.apartment import load_apartment
    from himos_skills.sim.objects import box_corners, target_footprint
    from himos_skills.sim.occupancy import empty_grid, mark_polygon

    apartment = load_apartment(_legged_home(tmp_path, two_rooms_path))
    table, chest = apartment.furniture
    assert all(CATALOG.target(c).height < table.legs.clearance for c in ("plant", "vase", "teddy"))
    under = 0
    for seed in range(20):
        layout = sample_episode(apartment, CATALOG, seed, RADIUS, mode="eval", num_objects=6)
        _free_target_checks(apartment, layout)
        for t, goal in zip(layout.targets, layout.goal_points):
            if t.container is not None:
                continue
            grid = empty_grid(apartment, 0.01)
            mark_polygon(grid, target_footprint(CATALOG.target(t.category), t.x, t.y))
            solid = empty_grid(apartment, 0.01)
            for corners in [chest.corners(), *table.floor_footprints(CATALOG.target(t.category).height)]:
                mark_polygon(solid, corners)
            assert not (grid.occupied & solid.occupied).any(), f"seed {seed}: {t} stands in the chest or a table leg"
            inside = abs(t.x - table.center[0]) < table.size[0] / 2 and abs(t.y - table.center[1]) < table.size[1] / 2
            under += inside
            if inside:  # found from beside the table: the robot is taller than its top
                top = box_corners(*table.center, 0.0, table.size[0], table.size[1])
                assert not (top.min(axis=0) < goal).all() or not (goal < top.max(axis=0)).all()
    assert under >= 1, "no free target stood under the table in 20 episodes"


def test_the_target_floor_is_rasterised_once_per_apartment_and_size(two_rooms, monkeypatch: pytest.MonkeyPatch) -> None:
    """Episodes are drawn per reset: the floor a target may stand on (a raster each of the
    three free sizes) is built once, not per draw."""
    from himos_skills.sim import episode

    calls = []
    real = episode.rasterize

    def counting(*args, **kwargs):
        calls.append(kwargs.get("below"))
        return real(*args, **kwargs)

    monkeypatch.setattr(episode, "rasterize", counting)
    sample_episode(two_rooms, CATALOG, 0, RADIUS, mode="eval", num_objects=6)
    assert sum(b is not None for b in calls) <= 3
    calls.clear()
    for seed in range(1, 4):
        sample_episode(two_rooms, CATALOG, seed, RADIUS, mode="eval", num_objects=6)
    assert not any(b is not None for b in calls)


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

    from himos_skills.sim.robots import robot_spec

    apartment = load_apartment(apartment_path(scene))
    task = TaskConfig()
    # the shipped robot's disk: the v2 homes are generated for the shipped robots (a smaller disk
    # reaches the corner behind an open leaf, which the sampler counts as cut off)
    radius = robot_spec("tiago").base_radius
    for seed in range(8):
        layout = sample_episode(apartment, CATALOG, seed, radius, mode="eval", num_objects=6)
        parts = [
            grow_box(open_part_footprint(c.kind, CATALOG.containers[c.kind], c.x, c.y, c.yaw, CATALOG.containers[c.kind].magic_open_position), task.geodesic_resolution / 2)
            for c in layout.containers
        ]
        boxes = container_footprints(layout.containers, CATALOG)  # and free targets: obstacles too
        boxes += [target_footprint(CATALOG.target(t.category), t.x, t.y) for t in layout.targets if t.container is None]
        closed = traversable(rasterize(apartment, task.geodesic_resolution, "open", boxes), radius + task.standing_margin)
        opened = traversable(rasterize(apartment, task.geodesic_resolution, "open", boxes + parts), radius + task.standing_margin)
        labels, _ = ndimage.label(closed, structure=np.ones((3, 3)))
        start = rasterize(apartment, task.geodesic_resolution).world_to_cell(*layout.start[:2])
        pieces, count = ndimage.label(opened & (labels == labels[start]), structure=np.ones((3, 3)))
        areas = np.sort(np.bincount(pieces.ravel())[1:])[::-1] * task.geodesic_resolution**2
        assert count >= 1 and np.all(areas[1:] < POCKET_AREA), f"{scene} seed {seed}: open containers cut off {areas[1:]} m²"


def test_with_every_door_and_container_open_every_target_stays_reachable() -> None:
    """An open leaf may not shut targets away (found in unseen_06, k = 6: a leaf swung open
    against a free target closed the only way into the corner where three targets were), nor
    cover the floor within reach of one (unseen_06, k = 5)."""
    from himos_skills.evaluation.episode import EpisodeSpec
    from himos_skills.paths import DATA_ROOT
    from himos_skills.sim.apartment import load_apartment
    from himos_skills.sim.episode import FOUND_MARGIN, container_approach_point, container_footprints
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
        xs, ys = grid.cell_to_world(*np.nonzero(np.isfinite(distances)))
        for target, goal in zip(layout.targets, layout.goal_points):
            if target.container is None:  # floor within reach of the target itself (found in unseen_06, k = 5: a leaf covered it)
                assert np.any(np.hypot(xs - target.x, ys - target.y) <= task.found_distance - FOUND_MARGIN), (k, target)
                continue
            r, c = grid.world_to_cell(*goal)
            window = int(math.ceil(0.3 / grid.resolution))
            assert np.isfinite(distances[max(0, r - window) : r + window + 1, max(0, c - window) : c + window + 1]).any(), (k, target)
        assert all(geodesic.snap_distance(container_approach_point(c, catalog)) <= 0.3 for c in layout.containers)


def _home_with_a_wc(tmp_path: Path, opens: str) -> Path:
    """A 4.5 x 3.5 m room and a 1.5 x 2 m WC off it, behind a 0.9 m door at x = 4.5 (hinge at
    y = 1.45): ``opens="left"`` swings the leaf into the WC, where it leaves no floor clear
    of its sweep (the v2 home unseen_04's bathroom_2), ``"right"`` into the big room."""
    import yaml

    walls = [
        ([0, 0], [6, 0]), ([6, 0], [6, 2]), ([6, 2], [4.5, 2]), ([4.5, 2], [4.5, 3.5]), ([4.5, 3.5], [0, 3.5]),
        ([0, 3.5], [0, 0]), ([4.5, 0], [4.5, 0.55]), ([4.5, 1.45], [4.5, 2]),
    ]  # fmt: skip
    home = {
        "name": "wc_home",
        "split": "seen",
        "rooms": [
            {"name": "living_room", "kind": "living_room", "min": [0, 0], "max": [4.5, 3.5]},
            {"name": "wc", "kind": "bathroom", "min": [4.5, 0], "max": [6, 2]},
        ],
        "walls": [{"start": a, "end": b} for a, b in walls],
        "doors": [{"name": "door_wc", "hinge": [4.5, 1.45], "yaw": -math.pi / 2, "width": 0.9, "opens": opens}],
        "furniture": [],
        "container_areas": [
            {"start": [0.4, 0.31], "end": [4.0, 0.31], "facing": math.pi / 2},
            {"start": [0.4, 3.19], "end": [4.0, 3.19], "facing": -math.pi / 2},
        ],
    }
    path = tmp_path / f"wc_{opens}.yaml"
    path.write_text(yaml.safe_dump(home, sort_keys=False))
    return path


def test_no_episode_starts_in_a_room_whose_door_cannot_be_opened_from_inside(tmp_path: Path) -> None:
    """Found in the #18 protocol (8 of Greedy's 24 failures): a robot started in a WC whose
    leaf swings in over all its floor cannot open the door, and searches the WC for 1000
    steps. Such a start is redrawn; with the leaf swinging out, the same WC is a start."""
    from himos_skills.sim.apartment import load_apartment

    def starts_in_wc(opens: str) -> int:
        apartment = load_apartment(_home_with_a_wc(tmp_path, opens))
        starts = [sample_episode(apartment, CATALOG, seed, 0.3, mode="eval", num_objects=1).start for seed in range(24)]
        return sum(x > 4.5 for x, _, _ in starts)

    assert starts_in_wc("left") == 0
    assert starts_in_wc("right") > 0


def test_a_long_base_drawn_wedged_across_a_corridor_starts_turned_to_where_it_can_drive() -> None:
    """unseen_07, k = 6, seed 0: TIAGo Pro drawn across the 1 m corridor, its front 4 cm off the
    wall. It could neither drive nor turn far enough to, its local exploration drove into the
    wall for 998 steps and every tree lost the episode. It now starts at the nearest heading
    from which it can drive; a start it can move from keeps its drawn heading."""
    import math

    from himos_skills.evaluation.episode import episode_layout
    from himos_skills.sim.apartment import apartment_path, load_apartment
    from himos_skills.sim.robot import BasePose
    from himos_skills.sim.world import START_AHEAD, World

    apartment = load_apartment(apartment_path("unseen_07"))
    with World(apartment, robot="tiago_pro") as world:
        wedged = episode_layout(apartment, world.catalog, world.robot.spec.base_radius, 6, 0, 0)
        world.apply_layout(wedged)
        pose = world.robot.pose
        assert (pose.x, pose.y) == pytest.approx(wedged.start[:2]) and abs(math.remainder(pose.yaw - wedged.start[2], math.tau)) > 0.2
        world.robot.set_pose(BasePose(pose.x + START_AHEAD * math.cos(pose.yaw), pose.y + START_AHEAD * math.sin(pose.yaw), pose.yaw))
        assert not world.robot_in_collision()  # it can drive ahead
        world.robot.set_pose(BasePose(*wedged.start))
        world.robot.set_pose(BasePose(wedged.start[0] + START_AHEAD * math.cos(wedged.start[2]), wedged.start[1] + START_AHEAD * math.sin(wedged.start[2]), wedged.start[2]))
        assert world.robot_in_collision()  # as drawn it could not
        free = episode_layout(apartment, world.catalog, world.robot.spec.base_radius, 5, 0, 0)
        world.apply_layout(free)
        assert world.robot.pose.yaw == pytest.approx(free.start[2])
