"""The apartment generator: deterministic per seed, within the size ranges, always connected,
and the shipped files are exactly what it makes from their recorded seeds."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from himos_skills.paths import APARTMENTS_DIR
from himos_skills.sim.apartment import Apartment, load_apartment, split_of_name
from himos_skills.sim.apartment_generator import (
    CONTAINER_CLEARANCE,
    FURNITURE_DOOR_CLEARANCE,
    MIN_CONTAINER_TOTAL,
    SHIPPED_SEEDS,
    dump_apartment,
    generate_apartment,
    read_generation_seed,
    rooms_connected,
)

SEEDS = [0, 1, 2, 3, 5, 8, 13, 21]
SHIPPED = sorted((APARTMENTS_DIR / "v1").glob("*.yaml"))  # the v1 homes (issue #18 moved them)


@pytest.fixture(scope="module")
def generated() -> dict[int, Apartment]:
    return {seed: generate_apartment(f"test_{seed}", "seen", seed) for seed in SEEDS}


def _point_box_gap(points: np.ndarray, box: np.ndarray) -> float:
    """Distance between the bounding boxes of two point sets."""
    lo_a, hi_a, lo_b, hi_b = points.min(0), points.max(0), box.min(0), box.max(0)
    gap = np.maximum(0.0, np.maximum(lo_a - hi_b, lo_b - hi_a))
    return float(np.hypot(*gap))


def test_same_seed_same_apartment(generated: dict[int, Apartment]) -> None:
    again = generate_apartment("test_3", "seen", 3)
    assert again == generated[3]
    assert dump_apartment(again, 3) == dump_apartment(generated[3], 3)
    assert generate_apartment("test_3", "seen", 4) != again


def test_sizes_are_within_range(generated: dict[int, Apartment]) -> None:
    for apartment in generated.values():
        assert 3 <= len(apartment.rooms) <= 8
        assert 40.0 <= apartment.floor_area <= 150.0


def test_all_rooms_connected_with_doors_open(generated: dict[int, Apartment]) -> None:
    for apartment in generated.values():
        assert rooms_connected(apartment)


def test_layout_rules_hold(generated: dict[int, Apartment]) -> None:
    for apartment in generated.values():
        assert sum(a.length for a in apartment.container_areas) >= MIN_CONTAINER_TOTAL
        assert all(a.length >= 0.7 - 1e-9 for a in apartment.container_areas)
        assert 1 <= sum(d.locked for d in apartment.doors) <= 2
        doorways = [np.array([d.hinge, d.latch]) for d in apartment.doors]
        for item in apartment.furniture:
            assert 0.4 <= item.size[2] <= 2.0
            assert all(_point_box_gap(item.corners(), g) >= FURNITURE_DOOR_CLEARANCE - 1e-6 for g in doorways)
        for area in apartment.container_areas:
            strip = np.array([area.start, area.end])
            assert all(_point_box_gap(strip, g) >= CONTAINER_CLEARANCE - 1e-6 for g in doorways)
            assert all(_point_box_gap(strip, f.corners()) >= CONTAINER_CLEARANCE - 1e-6 for f in apartment.furniture)


def test_interior_doors_swing_into_rooms_not_corridors(generated: dict[int, Apartment]) -> None:
    for apartment in generated.values():
        corridors = [r for r in apartment.rooms if r.kind == "corridor"]
        for door in apartment.interior_doors:
            x = door.center[0] + 0.5 * door.normal[0]
            y = door.center[1] + 0.5 * door.normal[1]
            assert not any(r.contains(x, y) for r in corridors), door.name


def test_the_set_is_varied() -> None:
    shipped = [load_apartment(p) for p in SHIPPED]
    assert {len(a.rooms) for a in shipped} == set(range(3, 9))
    areas = [a.floor_area for a in shipped]
    assert min(areas) < 50.0 and max(areas) > 140.0
    assert any(r.kind == "corridor" for a in shipped for r in a.rooms)
    layouts = [tuple(r.max for r in a.rooms) for a in shipped]
    assert len(set(layouts)) == len(layouts)  # no home of one split reappears in another


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_file_is_what_the_generator_makes(path: Path) -> None:
    seed = read_generation_seed(path)
    assert seed == SHIPPED_SEEDS[path.stem]
    apartment = generate_apartment(path.stem, split_of_name(path.stem), seed)
    assert load_apartment(path) == apartment
    assert path.read_text() == dump_apartment(apartment, seed)


def test_doors_have_standard_width(generated: dict[int, Apartment]) -> None:
    for apartment in generated.values():
        assert all(math.isclose(d.width, 0.9) for d in apartment.doors)


def test_plan_png_with_an_episode_overlay(tmp_path: Path, generated: dict[int, Apartment]) -> None:
    from types import SimpleNamespace

    from himos_skills.sim.plan_drawing import save_plan_png

    apartment = generated[0]
    x, y = apartment.container_areas[0].start
    footprint = np.array([[x - 0.3, y - 0.22], [x + 0.3, y - 0.22], [x + 0.3, y + 0.22], [x - 0.3, y + 0.22]])
    overlay = SimpleNamespace(
        containers=[SimpleNamespace(footprint=footprint, kind="cabinet", name="cabinet_0")],
        targets=[SimpleNamespace(position=(x, y), category="mug", hidden=True)],
        start=(*apartment.rooms[0].min, 0.3),
    )
    path = save_plan_png(apartment, tmp_path / "plan.png", overlay=overlay, title="test")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
