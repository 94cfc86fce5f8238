"""Geometry checks of apartments: a sound home passes every check, and each kind of broken
home (outer wall deleted, door off its wall, sofa in a doorway, ...) fails the check meant for
it, with the key of what is wrong."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

from himos_skills.errors import InputFileError, Problem
from himos_skills.paths import APARTMENTS_DIR
from himos_skills.sim import apartment_check as ac
from himos_skills.sim.apartment import Apartment, ContainerArea, Door, Furniture, Room, Wall, load_apartment
from himos_skills.sim.apartment_generator import generate_apartment
from himos_skills.sim.occupancy import Grid, mark_polygon

DATA = Path(__file__).parent / "data"
SHIPPED = sorted(APARTMENTS_DIR.glob("*.yaml")) + [DATA / "two_rooms.yaml"]

HALF_PI = math.pi / 2
NORTH_WALL = Wall(start=(8.0, 3.0), end=(0.0, 3.0))


def home(**changes: object) -> Apartment:
    """Rooms west (0..4) and east (4..8), 3 m deep; an interior door at x = 4 swinging east, a
    locked exit in the south wall, a table and a container strip along the north wall.

    ``changes`` replace whole fields (validated like a file, so they must be valid values)."""
    fields: dict[str, object] = dict(
        name="two_rooms",
        split="seen",
        rooms=[
            Room(name="west", kind="living_room", min=(0.0, 0.0), max=(4.0, 3.0)),
            Room(name="east", kind="bedroom", min=(4.0, 0.0), max=(8.0, 3.0)),
        ],
        walls=[
            Wall(start=(0.0, 0.0), end=(6.0, 0.0)),
            Wall(start=(6.9, 0.0), end=(8.0, 0.0)),
            Wall(start=(8.0, 0.0), end=(8.0, 3.0)),
            NORTH_WALL,
            Wall(start=(0.0, 3.0), end=(0.0, 0.0)),
            Wall(start=(4.0, 0.0), end=(4.0, 1.0)),
            Wall(start=(4.0, 1.9), end=(4.0, 3.0)),
        ],
        doors=[
            Door(name="inner", hinge=(4.0, 1.0), yaw=HALF_PI, opens="right"),
            Door(name="exit", hinge=(6.0, 0.0), yaw=0.0, locked=True),
        ],
        furniture=[Furniture(name="table", center=(2.0, 1.5), size=(1.0, 0.6, 0.75))],
        container_areas=[ContainerArea(start=(1.0, 2.63), end=(3.0, 2.63), facing=-HALF_PI)],
    )
    fields.update(changes)
    return Apartment(**fields)  # type: ignore[arg-type]


def problems_of(apartment: Apartment, check: ac.Check) -> list[Problem]:
    return check(ac.Geometry(apartment))


def keys(problems: list[Problem]) -> list[str]:
    return [p.key for p in problems]


def test_the_sound_home_passes_every_check() -> None:
    assert ac.find_problems(home()) == ()


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_every_shipped_apartment_passes(path: Path) -> None:
    assert ac.find_problems(load_apartment(path, check=False)) == ()


def test_generated_homes_pass() -> None:
    """The generator's guarantees are what the checks ask, so a fresh seed passes too."""
    for seed in (0, 1, 2):
        assert ac.find_problems(generate_apartment(f"g{seed}", "seen", seed)) == ()


# --- rooms_disjoint ---------------------------------------------------------------------


def test_overlapping_rooms_are_found() -> None:
    rooms = [Room(name="west", kind="living_room", min=(0.0, 0.0), max=(4.5, 3.0)), home().rooms[1]]
    found = problems_of(home(rooms=rooms), ac.check_rooms_disjoint)
    assert keys(found) == ["rooms.1"] and "overlaps room 'west'" in found[0].message


def test_rooms_sharing_an_edge_do_not_overlap() -> None:
    assert problems_of(home(), ac.check_rooms_disjoint) == []


# --- walls_closed -----------------------------------------------------------------------


def test_a_deleted_outer_wall_leaks() -> None:
    walls = [w for w in home().walls if w != NORTH_WALL]
    found = problems_of(home(walls=walls), ac.check_walls_closed)
    assert sorted(keys(found)) == ["rooms.0", "rooms.1"]
    assert all("open to the outside" in p.message for p in found)


def test_a_wall_stopping_short_leaks_where_it_stops() -> None:
    walls = [Wall(start=(8.0, 3.0), end=(0.4, 3.0)) if w == NORTH_WALL else w for w in home().walls]
    found = problems_of(home(walls=walls), ac.check_walls_closed)
    assert keys(found) == ["rooms.0"]
    assert "(0.2" in found[0].message or "(0.1" in found[0].message  # the gap's centre, x in 0..0.4


def test_an_exterior_doorway_without_its_door_leaks() -> None:
    doors = [d for d in home().doors if not d.locked]
    found = problems_of(home(doors=doors), ac.check_walls_closed)
    assert keys(found) == ["rooms.1"]


def test_an_interior_doorway_without_its_door_does_not_leak() -> None:
    doors = [d for d in home().doors if d.locked]
    assert problems_of(home(doors=doors), ac.check_walls_closed) == []


def test_thin_walls_still_seal() -> None:
    """Walls of 2 cm are allowed; drawn as they are they would cover no cell centre at 5 cm."""
    assert problems_of(home(wall_thickness=0.02), ac.check_walls_closed) == []


def test_a_room_reaching_past_the_walls_leaks() -> None:
    rooms = [home().rooms[0], Room(name="east", kind="bedroom", min=(4.0, 0.0), max=(9.0, 3.0))]
    assert "rooms.1" in keys(problems_of(home(rooms=rooms), ac.check_walls_closed))


# --- doors_on_walls ---------------------------------------------------------------------


def test_a_hinge_off_its_wall_is_found() -> None:
    doors = [home().doors[0].model_copy(update={"hinge": (4.6, 1.0)}), home().doors[1]]
    found = problems_of(home(doors=doors), ac.check_doors_on_walls)
    assert keys(found) == ["doors.0.hinge", "doors.0"]


def test_a_door_across_the_room_is_found() -> None:
    """Turned by 90 degrees the latch lies in the air: the door fills no doorway."""
    doors = [home().doors[0].model_copy(update={"yaw": 0.0}), home().doors[1]]
    assert "doors.0" in keys(problems_of(home(doors=doors), ac.check_doors_on_walls))


def test_a_door_on_an_unbroken_wall_is_found() -> None:
    doors = home().doors + [Door(name="fake", hinge=(1.0, 0.0), yaw=0.0)]
    found = problems_of(home(doors=doors), ac.check_doors_on_walls)
    assert keys(found) == ["doors.2"] and "runs through its doorway" in found[0].message


def test_a_door_wider_than_its_doorway_is_found() -> None:
    doors = [home().doors[0].model_copy(update={"width": 1.2}), home().doors[1]]
    assert keys(problems_of(home(doors=doors), ac.check_doors_on_walls)) == ["doors.0"]


# --- door_swings ------------------------------------------------------------------------


def test_a_door_swinging_into_a_wall_is_found() -> None:
    walls = home().walls + [Wall(start=(4.5, 0.0), end=(4.5, 1.2))]  # a stub in the swing
    found = problems_of(home(walls=walls), ac.check_door_swings)
    assert keys(found) == ["doors.0"] and "walls.7" in found[0].message


def test_doors_swinging_into_each_other_are_found() -> None:
    """Two leaves hinged on both jambs of one 1.6 m doorway, both swinging east: they meet."""
    walls = [w for w in home().walls if w.start != (4.0, 1.9)] + [Wall(start=(4.0, 2.6), end=(4.0, 3.0))]
    doors = [home().doors[0], Door(name="second", hinge=(4.0, 2.6), yaw=-HALF_PI, width=0.9, opens="left"), home().doors[1]]
    found = problems_of(home(walls=walls, doors=doors), ac.check_door_swings)
    assert any("swing into each other" in p.message for p in found)


def test_a_door_swinging_the_other_way_is_still_free() -> None:
    doors = [home().doors[0].model_copy(update={"opens": "left"}), home().doors[1]]
    assert problems_of(home(doors=doors), ac.check_door_swings) == []


# --- furniture_placed -------------------------------------------------------------------


def test_furniture_in_a_doorway_is_found() -> None:
    sofa = Furniture(name="sofa", center=(4.0, 1.45), size=(0.8, 0.8, 0.8))
    found = problems_of(home(furniture=[sofa]), ac.check_furniture_placed)
    messages = " ".join(p.message for p in found)
    assert set(keys(found)) == {"furniture.0"} and "doorway of door 'inner'" in messages and "swing of door 'inner'" in messages


def test_furniture_in_a_door_swing_is_found() -> None:
    chair = Furniture(name="chair", center=(4.5, 1.5), size=(0.4, 0.4, 0.8))
    found = problems_of(home(furniture=[chair]), ac.check_furniture_placed)
    assert keys(found) == ["furniture.0"] and "swing of door 'inner'" in found[0].message


def test_furniture_across_a_wall_is_found() -> None:
    bed = Furniture(name="bed", center=(4.0, 2.5), size=(1.0, 0.6, 0.5))
    found = problems_of(home(furniture=[bed]), ac.check_furniture_placed)
    assert keys(found) == ["furniture.0"] and "past its centre line" in found[0].message


def test_furniture_drawn_to_the_room_edge_is_accepted() -> None:
    """Its back on the wall's centre line instead of its face: sloppy, harmless."""
    sofa = Furniture(name="sofa", center=(2.0, 2.6), size=(2.0, 0.8, 0.8))
    assert problems_of(home(furniture=[sofa], container_areas=[home().container_areas[0].model_copy(update={"start": (0.4, 0.31), "end": (3.0, 0.31), "facing": HALF_PI})]), ac.check_furniture_placed) == []


def test_furniture_outside_the_rooms_is_found() -> None:
    shed = Furniture(name="shed", center=(10.0, 1.0), size=(1.0, 1.0, 2.0))
    assert keys(problems_of(home(furniture=[shed]), ac.check_furniture_placed)) == ["furniture.0.center"]


# --- container_areas --------------------------------------------------------------------


def area(start: tuple[float, float], end: tuple[float, float], facing: float) -> list[ContainerArea]:
    return [ContainerArea(start=start, end=end, facing=facing)]


def test_a_strip_in_the_middle_of_the_room_is_found() -> None:
    found = problems_of(home(container_areas=area((1.0, 0.9), (3.0, 0.9), -HALF_PI)), ac.check_container_areas)
    assert keys(found) == ["container_areas.0"] and "no wall behind it" in found[0].message


def test_a_strip_facing_the_wall_is_found() -> None:
    assert keys(problems_of(home(container_areas=area((1.0, 2.63), (3.0, 2.63), HALF_PI)), ac.check_container_areas)) == ["container_areas.0"]


def test_a_strip_facing_along_itself_is_found() -> None:
    assert keys(problems_of(home(container_areas=area((1.0, 2.63), (3.0, 2.63), 0.0)), ac.check_container_areas)) == ["container_areas.0.facing"]


def test_a_strip_past_a_doorway_is_found() -> None:
    found = problems_of(home(container_areas=area((3.63, 0.4), (3.63, 2.6), math.pi)), ac.check_container_areas)
    assert keys(found) == ["container_areas.0"] and "runs past the end of the wall" in found[0].message and "(3.63, 1.0" in found[0].message


def test_a_strip_under_furniture_is_found() -> None:
    wardrobe = Furniture(name="wardrobe", center=(2.0, 2.6), size=(1.0, 0.6, 1.9))
    found = problems_of(home(furniture=[wardrobe]), ac.check_container_areas)
    assert keys(found) == ["container_areas.0"] and "under furniture 'wardrobe'" in found[0].message


def test_a_strip_outside_the_rooms_is_found() -> None:
    found = problems_of(home(container_areas=area((1.0, 3.37), (3.0, 3.37), HALF_PI)), ac.check_container_areas)
    assert keys(found) == ["container_areas.0.start", "container_areas.0.end"]


# --- rooms_reachable --------------------------------------------------------------------


def test_a_room_behind_a_locked_door_is_unreachable() -> None:
    doors = [home().doors[0].model_copy(update={"locked": True}), home().doors[1]]
    found = problems_of(home(doors=doors), ac.check_rooms_reachable)
    assert keys(found) == ["rooms.0"] and "cannot be reached" in found[0].message  # west holds the table: the smaller part


def test_a_room_cut_in_two_by_furniture_has_an_unreachable_part() -> None:
    shelf = Furniture(name="shelf", center=(6.5, 1.5), size=(0.4, 3.0, 2.0))
    found = problems_of(home(furniture=[shelf]), ac.check_rooms_reachable)
    assert keys(found) == ["rooms.1"] and "of its floor near" in found[0].message


def test_a_small_pocket_is_tolerated() -> None:
    """A corner behind a bed is no use, but harms no episode (MAX_POCKET_AREA)."""
    bed = Furniture(name="bed", center=(7.35, 0.4), size=(0.3, 1.0, 0.5))
    assert problems_of(home(furniture=[bed]), ac.check_rooms_reachable) == []


def test_a_room_too_narrow_for_the_robot_is_found() -> None:
    rooms = home().rooms + [Room(name="cupboard", kind="storage", min=(8.0, 0.0), max=(8.5, 3.0))]
    walls = home().walls + [Wall(start=(8.0, 0.0), end=(8.5, 0.0)), Wall(start=(8.5, 0.0), end=(8.5, 3.0)), Wall(start=(8.5, 3.0), end=(8.0, 3.0))]
    found = problems_of(home(rooms=rooms, walls=walls), ac.check_rooms_reachable)
    assert keys(found) == ["rooms.2"] and "no floor" in found[0].message


# --- limits, the whole, caching and lines ------------------------------------------------


def test_an_apartment_built_past_the_schema_is_caught_before_any_raster() -> None:
    """model_construct skips validation; the checks must not rasterise a 1e7 m home."""
    base = home()
    far = Room.model_construct(name="far", kind="bedroom", min=(1e7, 0.0), max=(1e7 + 3, 3.0))
    broken = Apartment.model_construct(**{**dict(base), "rooms": [base.rooms[0], far]})
    start = time.perf_counter()
    found = ac.check_apartment(broken)
    assert "rooms.1.min" in keys(found) and time.perf_counter() - start < 1.0
    nan_door = Door.model_construct(name="nan", hinge=(math.nan, 0.0), yaw=0.0, width=0.9, opens="left", locked=False)
    found = ac.check_apartment(Apartment.model_construct(**{**dict(base), "doors": [nan_door]}))
    assert "doors.0.hinge" in keys(found)


def test_problems_carry_the_line_of_their_key(tmp_path: Path) -> None:
    text = (DATA / "two_rooms.yaml").read_text().replace("  - {start: [8, 4], end: [0, 4]}\n", "")
    path = tmp_path / "open.yaml"
    path.write_text(text)
    with pytest.raises(InputFileError) as caught:
        load_apartment(path)
    rooms_line = next(i for i, line in enumerate(text.splitlines(), start=1) if "name: left" in line)
    assert f"{path}:{rooms_line}: key 'rooms.0' room 'left' is open to the outside" in str(caught.value)
    assert load_apartment(path, check=False).name == "two_rooms"  # to draw it and see


def test_results_are_cached_by_content() -> None:
    apartment = load_apartment(SHIPPED[0], check=False)
    ac.check_apartment(apartment)
    start = time.perf_counter()
    for _ in range(20):
        assert ac.check_apartment(load_apartment(SHIPPED[0], check=False)) == []
    cached = (time.perf_counter() - start) / 20
    fresh_start = time.perf_counter()
    ac.find_problems(apartment)
    assert cached < time.perf_counter() - fresh_start + 0.05  # no worse than one uncached run


def test_checks_are_fast_on_the_largest_shipped_apartment() -> None:
    largest = max((load_apartment(p, check=False) for p in SHIPPED), key=lambda a: a.floor_area)
    times = []
    for _ in range(3):
        start = time.perf_counter()
        ac.find_problems(largest)
        times.append(time.perf_counter() - start)
    assert min(times) < 0.25  # about 30 ms on a loaded 2-core machine


def test_checks_of_the_largest_allowed_home_finish() -> None:
    """50 m x 50 m, the extent limit: a 1000 x 1000 cell raster, still well under a second or two."""
    side = 50.0
    walls = [Wall(start=(0.0, 0.0), end=(side, 0.0)), Wall(start=(side, 0.0), end=(side, side)), Wall(start=(side, side), end=(0.0, side)), Wall(start=(0.0, side), end=(0.0, 0.0))]
    big = Apartment(
        name="hall",
        split="seen",
        rooms=[Room(name="hall", kind="living_room", min=(0.0, 0.0), max=(side, side))],
        walls=walls,
        container_areas=[ContainerArea(start=(1.0, 0.31), end=(10.0, 0.31), facing=HALF_PI)],
    )
    start = time.perf_counter()
    assert ac.find_problems(big) == ()
    assert time.perf_counter() - start < 5.0


# --- geometry helpers -------------------------------------------------------------------


def square(x: float, y: float, side: float = 1.0) -> np.ndarray:
    return np.array([[x, y], [x + side, y], [x + side, y + side], [x, y + side]])


def test_overlap_depth_measures_penetration() -> None:
    assert ac.overlap_depth(square(0, 0), square(0.5, 0.2)) == pytest.approx(0.5)
    assert ac.overlap_depth(square(0, 0), square(1.0, 0.0)) == pytest.approx(0.0)  # touching
    assert ac.overlap_depth(square(0, 0), square(2.0, 0.0)) < 0
    diamond = np.array([[1.6, 0.5], [2.1, 1.0], [1.6, 1.5], [1.1, 1.0]])
    assert ac.overlap_depth(square(0, 0), diamond) < 0  # the bounding boxes overlap, the shapes do not


def test_mark_box_marks_the_cells_mark_polygon_marks() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        x0, y0 = rng.uniform(-1, 4, size=2)
        corners = square(x0, y0, float(rng.uniform(0.05, 3)))
        a = Grid(np.zeros((60, 60), bool), (0.0, 0.0), 0.05)
        b = Grid(np.zeros((60, 60), bool), (0.0, 0.0), 0.05)
        ac.mark_box(a, corners)
        mark_polygon(b, corners)
        assert np.array_equal(a.occupied, b.occupied)
    rotated = np.array([[1.0, 0.5], [1.5, 1.0], [1.0, 1.5], [0.5, 1.0]])
    a = Grid(np.zeros((60, 60), bool), (0.0, 0.0), 0.05)
    ac.mark_box(a, rotated)
    assert a.occupied[20, 20] and not a.occupied[11, 11]  # a rotated box is filled as a polygon


def test_segments_distance() -> None:
    starts = np.array([[0.0, 1.0], [-1.0, -1.0], [3.0, 0.0]])
    ends = np.array([[2.0, 1.0], [1.0, 1.0], [4.0, 0.0]])
    d = ac.segments_distance(np.array([0.0, 0.0]), np.array([2.0, 0.0]), starts, ends)
    assert d == pytest.approx([1.0, 0.0, 1.0])
