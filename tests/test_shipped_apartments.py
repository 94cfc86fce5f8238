"""The shipped apartment sets: each generator writes its own set into its own folder, and
``himos scenes generate`` uses the shipped (v2) generator unless told otherwise."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from himos_skills.cli.main import app
from himos_skills.errors import HimosError
from himos_skills.paths import APARTMENTS_DIR
from himos_skills.sim.apartment import FORMAT, FORMAT_V2, load_apartment
from himos_skills.sim.apartment_generator import read_generation_seed
from himos_skills.sim.shipped_apartments import shipped_generator, write_shipped_set

runner = CliRunner()


@pytest.mark.parametrize(("file_format", "folder", "expected"), [(1, APARTMENTS_DIR / "v1", FORMAT), (2, APARTMENTS_DIR, FORMAT_V2)])
def test_each_set_lives_in_its_generators_folder(file_format: int, folder: Path, expected: str) -> None:
    generator = shipped_generator(file_format)
    assert generator.folder == folder
    assert sorted(p.stem for p in folder.glob("*.yaml")) == sorted(generator.seeds)
    for path in folder.glob("*.yaml"):
        assert read_generation_seed(path) == generator.seeds[path.stem]
        assert load_apartment(path).format == expected


def test_an_unknown_home_is_refused_before_anything_is_written(tmp_path: Path) -> None:
    with pytest.raises(HimosError, match="seen_99"):
        write_shipped_set(shipped_generator(1), tmp_path, only=["seen_01", "seen_99"])
    assert not any(tmp_path.iterdir())


def test_an_unknown_format_is_refused() -> None:
    with pytest.raises(HimosError, match="expected one of 1, 2"):
        shipped_generator(3)


def test_the_v1_set_regenerates_byte_for_byte(tmp_path: Path) -> None:
    (written,) = write_shipped_set(shipped_generator(1), tmp_path, only=["unseen_01"], echo=lambda line: None)
    assert written.read_bytes() == (APARTMENTS_DIR / "v1" / "unseen_01.yaml").read_bytes()


# seed 6 is used because its v2 home is found within a few draws (some seeds need a thousand)
@pytest.mark.parametrize(("args", "expected"), [([], FORMAT_V2), (["--format", "1"], FORMAT)])
def test_scenes_generate_writes_the_shipped_format_by_default(tmp_path: Path, args: list[str], expected: str) -> None:
    result = runner.invoke(app, ["scenes", "generate", "--out", str(tmp_path), "--name", "mine", "--seed", "6", "--split", "unseen", *args])
    assert result.exit_code == 0, result.output
    written = load_apartment(tmp_path / "mine.yaml")
    assert (written.format, written.split) == (expected, "unseen")
    assert "interior doors" in result.output


def test_scenes_generate_refuses_an_unknown_format(tmp_path: Path) -> None:
    result = runner.invoke(app, ["scenes", "generate", "--out", str(tmp_path), "--format", "3"])
    assert result.exit_code == 2
    assert "--format must be one of 1, 2" in result.output
