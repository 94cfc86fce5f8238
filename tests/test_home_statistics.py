"""benchmarks/home_statistics.py on a tiny hand-written home whose numbers are known.

Two rooms (4 m x 3 m and 3 m x 3 m, walls 0.1 m thick on cell boundaries of the 5 cm raster)
joined by a 0.9 m door; a 2 m tall wardrobe in the left room, a table on legs (its top's
underside at 0.7 m) in the right one.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from himos_skills.sim.apartment import Apartment, load_apartment
from himos_skills.sim.episode import EpisodeLayout, TargetPlacement
from himos_skills.sim.objects import object_catalog

BENCHMARK = Path(__file__).resolve().parents[1] / "benchmarks" / "home_statistics.py"
CAMERA_HEIGHT = 1.17  # m: about TIAGo's at rest (the script reads the robot's own from its URDF)

HOME = """\
format: himos-apartment/2
name: two_small_rooms
wall_thickness: 0.1
rooms:
  - {name: left, kind: living_room, min: [0, 0], max: [4, 3]}
  - {name: right, kind: bedroom, min: [4, 0], max: [7, 3]}
walls:
  - {start: [0, 0], end: [7, 0]}
  - {start: [7, 0], end: [7, 3]}
  - {start: [7, 3], end: [0, 3]}
  - {start: [0, 3], end: [0, 0]}
  - {start: [4, 0], end: [4, 1.0]}
  - {start: [4, 1.9], end: [4, 3]}
doors:
  - {name: d0, hinge: [4, 1.0], yaw: 1.5707963, width: 0.9, opens: left}
furniture:
  - {name: wardrobe, center: [2.0, 1.5], size: [0.6, 0.6, 2.0]}
  - {name: table, center: [5.5, 1.5], size: [1.0, 0.8, 0.75], legs: {clearance: 0.7, thickness: 0.05}}
container_areas:
  - {start: [0.5, 0.3], end: [1.5, 0.3], facing: 1.5707963}
"""

# net floor: the rectangles less half a wall (0.05 m) on every side
LEFT_AREA = 3.9 * 2.9
RIGHT_AREA = 2.9 * 2.9
DOORWAY_FLOOR = 0.9 * 0.1  # the doorway's floor counts as floor (not as a room's) for the cover
FOOTPRINTS = 0.6 * 0.6 + 1.0 * 0.8


@pytest.fixture(scope="module")
def hs():
    spec = importlib.util.spec_from_file_location("home_statistics", BENCHMARK)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["home_statistics"] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    yield module
    del sys.modules["home_statistics"]


@pytest.fixture(scope="module")
def home(tmp_path_factory) -> Apartment:
    path = tmp_path_factory.mktemp("home") / "two_small_rooms.yaml"
    path.write_text(HOME)
    return load_apartment(path)  # the geometry checks pass: it is a sound home


@pytest.fixture(scope="module")
def config(hs):
    return hs.StatisticsConfig(camera_height=CAMERA_HEIGHT)


def test_rooms_and_their_net_floor(hs, home, config) -> None:
    regions = hs.room_regions(home, config)
    assert regions.count == 2
    assert sorted(regions.areas) == pytest.approx(sorted([LEFT_AREA, RIGHT_AREA]), abs=1e-6)
    assert sorted(regions.rooms) == [["left"], ["right"]]


def test_rectangles_without_a_wall_between_are_one_room(hs, home, config) -> None:
    data = home.model_dump()
    data["walls"] = [w for w in data["walls"] if w["start"][0] != 4.0]  # the wall at x = 4 and its doorway go
    data["doors"] = []
    regions = hs.room_regions(Apartment.model_validate(data), config)
    assert regions.count == 1 and sorted(regions.rooms[0]) == ["left", "right"]
    assert regions.areas[0] == pytest.approx(6.9 * 2.9, abs=1e-6)


def test_an_opening_closes_for_the_room_count_and_counts_as_an_opening(hs, home, config, monkeypatch) -> None:
    data = home.model_dump()
    data["doors"] = []
    data["openings"] = [{"name": "arch", "start": [4.0, 1.0], "end": [4.0, 1.9]}]
    apartment = Apartment.model_validate(data)
    assert hs.room_regions(apartment, config).count == 2
    monkeypatch.setattr(hs, "sample_episode", lambda *a, **k: pytest.fail("no episodes asked for"))
    stats = hs.home_statistics(apartment, object_catalog(), episodes=0, config=config)
    assert (stats["interior_doors"], stats["locked_doors"], stats["openings"]) == (0, 0, 1)
    assert stats["narrowest_doorway"] == pytest.approx(0.9)


def test_furniture_cover(hs, home) -> None:
    assert hs.furniture_cover(home) == pytest.approx(FOOTPRINTS / (LEFT_AREA + RIGHT_AREA + DOORWAY_FLOOR), rel=1e-6)


def test_the_route_between_the_rooms_is_as_narrow_as_the_doorway(hs, home, config) -> None:
    regions = hs.room_regions(home, config)
    passages = hs.passages(home, regions, config)
    assert len(passages.pair_bottlenecks) == 1
    # the raster's width is a lower bound by at most one 5 cm cell
    assert 0.9 - config.resolution - 1e-9 <= passages.pair_bottlenecks[0] <= 0.9 + 1e-9
    assert 0.0 <= passages.skeleton_narrow <= 1.0


def test_a_target_behind_a_tall_box_is_hidden_and_one_under_a_table_is_seen_from_the_side(hs, home) -> None:
    catalog = object_catalog()
    occluders = hs.scene_occluders(home, catalog)
    behind_wardrobe = (1.0, 1.5, 0.3)
    eyes = np.array([[3.0, 1.5], [1.0, 2.5]])  # across the wardrobe; beside the target
    assert hs.line_of_sight(occluders, eyes, CAMERA_HEIGHT, behind_wardrobe, 5.6).tolist() == [False, True]
    under_table = (5.5, 1.5, 0.3)
    # from 1.05 m off the long side the ray passes under the top (0.63 m at its edge);
    # from 0.7 m it comes down through the top; through the wall from the other room
    eyes = np.array([[5.5, 0.45], [5.5, 2.2], [3.0, 1.5]])
    assert hs.line_of_sight(occluders, eyes, CAMERA_HEIGHT, under_table, 5.6).tolist() == [True, False, False]
    # out of the camera's range counts as not seen
    assert hs.line_of_sight(occluders, np.array([[5.5, 0.45]]), CAMERA_HEIGHT, under_table, 1.0).tolist() == [False]


def test_share_of_the_room_a_target_is_visible_from(hs, home, config) -> None:
    catalog = object_catalog()
    regions = hs.room_regions(home, config)
    layout = EpisodeLayout(
        apartment=home.name,
        seed=0,
        containers=[],
        targets=[TargetPlacement("teddy", 5.5, 1.5), TargetPlacement("vase", 1.0, 1.5), TargetPlacement("mug", 0.0, 0.0, container=0)],
        start=(3.0, 2.5, 0.0),
    )
    under_table, behind_wardrobe = hs.episode_visibility(home, catalog, layout, regions, config)  # free targets only
    assert 0.0 < under_table < 0.9  # only from low angles, not from close by
    assert under_table < behind_wardrobe < 1.0  # hidden only in the wardrobe's shadow


def test_command_line_prints_one_column_per_folder_and_writes_json(hs, tmp_path, capsys) -> None:
    import json

    for name in ("a", "b"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "home.yaml").write_text(HOME)
    out = tmp_path / "stats.json"
    argv = [str(tmp_path / "a"), str(tmp_path / "b"), "--episodes", "0", "--camera-height", str(CAMERA_HEIGHT), "--json", str(out)]
    assert hs.main(argv) == 0
    header = capsys.readouterr().out.splitlines()[0]
    assert header == f"| statistic | {tmp_path / 'a'} | {tmp_path / 'b'} |"
    payload = json.loads(out.read_text())
    home = payload["folders"][0]["homes"][0]
    assert (home["rooms"], home["interior_doors"], home["target_visibility_mean"]) == (2, 1, None)
