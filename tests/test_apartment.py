"""Apartment files: the shipped ones load, malformed ones are refused with file, line and key,
and what save_apartment writes reads back equal."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from himos_skills.errors import InputFileError
from himos_skills.paths import APARTMENTS_DIR
from himos_skills.sim.apartment import Apartment, list_apartments, load_apartment
from himos_skills.sim.apartment_generator import generate_apartment, save_apartment

SHIPPED = sorted(APARTMENTS_DIR.glob("*.yaml"))

MINIMAL = """\
format: himos-apartment/1
name: tiny
split: seen
rooms:
  - {name: room, kind: bedroom, min: [0.0, 0.0], max: [3.0, 3.0]}
walls:
  - {start: [0.0, 0.0], end: [3.0, 0.0]}
  - {start: [3.0, 0.0], end: [3.0, 3.0]}
  - {start: [3.0, 3.0], end: [0.0, 3.0]}
  - {start: [0.0, 3.0], end: [0.0, 0.0]}
furniture:
  - {name: bed, center: [1.5, 1.0], size: [1.4, 2.0, 0.5]}
container_areas:
  - {start: [0.5, 2.63], end: [2.5, 2.63], facing: -1.570796}
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "broken.yaml"
    path.write_text(text)
    return path


def line_of(text: str, fragment: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), start=1) if fragment in line)


def test_the_shipped_set_is_complete() -> None:
    assert list_apartments(split="seen") == [f"seen_{i:02d}" for i in range(1, 9)]
    assert list_apartments(split="unseen") == [f"unseen_{i:02d}" for i in range(1, 8)]
    assert list_apartments(split="validation") == [f"validation_{i:02d}" for i in range(1, 8)]


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_every_shipped_apartment_loads(path: Path) -> None:
    apartment = load_apartment(path)
    assert apartment.name == path.stem
    assert apartment.split == path.stem.rsplit("_", 1)[0]
    assert 1 <= sum(d.locked for d in apartment.doors) <= 2


def test_the_minimal_example_loads(tmp_path: Path) -> None:
    apartment = load_apartment(write(tmp_path, MINIMAL))
    assert apartment.wall_thickness == 0.12 and apartment.doors == []


def test_a_home_that_declares_no_split_is_custom(tmp_path: Path) -> None:
    assert load_apartment(write(tmp_path, MINIMAL.replace("split: seen\n", ""))).split == "custom"


@pytest.mark.parametrize(
    ("old", "new", "key", "line_fragment"),
    [
        ("split: seen", "split: seen\nwall_height: tall", "wall_height", "wall_height"),
        ("split: seen", "split: tested", "split", "split:"),
        ("split: seen", "split: seen\ncolour: red", "colour", "colour"),
        ("size: [1.4, 2.0, 0.5]", "size: [1.4, -2.0, 0.5]", "furniture.0.size", "name: bed"),
    ],
    ids=["wrong-type", "unknown-split", "unknown-key", "negative-size"],
)
def test_a_malformed_file_names_file_line_and_key(tmp_path: Path, old: str, new: str, key: str, line_fragment: str) -> None:
    text = MINIMAL.replace(old, new)
    path = write(tmp_path, text)
    with pytest.raises(InputFileError) as caught:
        load_apartment(path)
    message = str(caught.value)
    assert f"{path}:{line_of(text, line_fragment)}:" in message
    assert f"key '{key}'" in message


def test_a_duplicated_name_is_refused_with_file_and_line(tmp_path: Path) -> None:
    text = MINIMAL.replace(
        "furniture:\n", "furniture:\n  - {name: bed, center: [2.5, 2.0], size: [0.5, 0.5, 0.5]}\n"
    )
    path = write(tmp_path, text)
    with pytest.raises(InputFileError) as caught:
        load_apartment(path)
    message = str(caught.value)
    assert re.search(rf"{re.escape(str(path))}:\d+:", message)
    assert "furniture" in message and "repeated: bed" in message


def test_a_yaml_syntax_error_names_the_line(tmp_path: Path) -> None:
    path = write(tmp_path, MINIMAL.replace("kind: bedroom,", "kind: [bedroom,"))
    with pytest.raises(InputFileError, match=rf"{re.escape(str(path))}:\d+:"):
        load_apartment(path)


def test_save_then_load_round_trips(tmp_path: Path) -> None:
    apartment = generate_apartment("round_trip", "unseen", 7)
    path = save_apartment(apartment, tmp_path / "round_trip.yaml", seed=7)
    assert load_apartment(path) == apartment


def test_a_hand_made_apartment_round_trips(tmp_path: Path) -> None:
    original = load_apartment(write(tmp_path, MINIMAL))
    again = load_apartment(save_apartment(original, tmp_path / "again.yaml"))
    assert again == original and isinstance(again, Apartment)


def test_the_example_in_the_format_reference_loads(tmp_path: Path) -> None:
    doc = (Path(__file__).resolve().parents[1] / "docs" / "apartment_format.md").read_text()
    example = next(block for block in re.findall(r"```yaml\n(.*?)```", doc, re.S) if "format: himos-apartment/1" in block)
    apartment = load_apartment(write(tmp_path, example))
    entrance = apartment.doors[0]
    assert entrance.locked and entrance.normal[1] > 0.99  # swings into the room (+y)
    assert abs(entrance.latch[0] - 2.5) < 1e-6
    x, y = entrance.center
    assert entrance.swing_side((x, y + 0.4)) == pytest.approx(0.4) and entrance.swing_side((x + 0.3, y - 0.2)) == pytest.approx(-0.2)  # metres, + where it swings


def test_names_are_drawn_as_plain_text(tmp_path: Path) -> None:
    """A name matplotlib would parse as maths (``$\\frac{$``) used to stop `himos scenes show`."""
    from himos_skills.sim.plan_drawing import save_plan_png

    text = MINIMAL.replace("name: room,", r"name: '$\frac{$',").replace("name: bed,", "name: '$x^$',").replace("name: tiny", "name: '$_$'")
    apartment = load_apartment(write(tmp_path, text))
    assert apartment.rooms[0].name == r"$\frac{$"
    assert save_plan_png(apartment, tmp_path / "plan.png").stat().st_size > 0


@pytest.mark.parametrize(
    ("old", "new", "key", "words"),
    [
        ("max: [3.0, 3.0]", "max: [.nan, 3.0]", "rooms.0.max.0", "finite"),
        ("max: [3.0, 3.0]", "max: [1200.0, 3.0]", "rooms.0.max.0", "within 1000 m"),
        ("facing: -1.570796", "facing: 12.0", "container_areas.0.facing", "less than or equal"),
        ("size: [1.4, 2.0, 0.5]", "size: [1.4, 2.0, 0.001]", "furniture.0.size", "at least 0.01"),
        ("size: [1.4, 2.0, 0.5]", "size: [1.4, 2.0, .inf]", "furniture.0.size.2", "finite"),
        ("kind: bedroom,", "kind: yes,", "rooms.0.kind", "string"),
        ("end: [2.5, 2.63]", "end: [0.5, 2.63]", "container_areas.0", "needs a length"),
    ],
    ids=["nan", "far", "angle", "thin", "inf-size", "bool-kind", "zero-strip"],
)
def test_numbers_are_finite_and_within_the_limits(tmp_path: Path, old: str, new: str, key: str, words: str) -> None:
    path = write(tmp_path, MINIMAL.replace(old, new))
    with pytest.raises(InputFileError) as caught:
        load_apartment(path)
    assert any(p.key == key and words in p.message for p in caught.value.problems), str(caught.value)


def test_the_extent_limit_names_the_point_farthest_out(tmp_path: Path) -> None:
    text = MINIMAL.replace("- {start: [0.5, 2.63], end: [2.5, 2.63]", "- {start: [0.5, 2.63], end: [60.0, 2.63]")
    with pytest.raises(InputFileError) as caught:
        load_apartment(write(tmp_path, text))
    problem = caught.value.problems[0]
    assert problem.key == "container_areas.0.end" and "at most 50 m" in problem.message
    assert problem.line == line_of(text, "end: [60.0")


def test_a_geometry_problem_is_refused_on_load_with_its_line(tmp_path: Path) -> None:
    text = MINIMAL.replace("  - {start: [3.0, 3.0], end: [0.0, 3.0]}\n", "")
    path = write(tmp_path, text)
    with pytest.raises(InputFileError) as caught:
        load_apartment(path)
    assert f"{path}:{line_of(text, 'name: room')}: key 'rooms.0' room 'room' is open to the outside" in str(caught.value)


def test_scenes_check_prints_ok_or_every_problem(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from himos_skills.cli.main import app

    runner = CliRunner()
    good = write(tmp_path, MINIMAL)
    bad = tmp_path / "bad.yaml"
    bad.write_text(MINIMAL.replace("  - {start: [3.0, 3.0], end: [0.0, 3.0]}\n", "").replace("center: [1.5, 1.0]", "center: [1.5, 2.9]"))
    result = runner.invoke(app, ["scenes", "check", str(good), "seen_01"])
    assert result.exit_code == 0 and f"{good}: ok" in result.output and "seen_01.yaml: ok" in result.output
    result = runner.invoke(app, ["scenes", "check", str(good), str(bad), str(tmp_path / "missing.yaml")])
    assert result.exit_code == 2
    assert f"{good}: ok" in result.output
    assert f"{bad}:{line_of(MINIMAL, 'name: room')}: key 'rooms.0'" in result.output and "key 'furniture.0.center'" in result.output  # every problem
    assert "missing.yaml: cannot be read" in result.output
    assert runner.invoke(app, ["scenes", "check"]).exit_code == 0  # every shipped apartment
