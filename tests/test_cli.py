"""The console script: scenes list/show/generate and clear errors for bad names."""

import subprocess
import sys
from pathlib import Path

from typer.testing import CliRunner

from himos_skills.cli.main import app
from himos_skills.sim.apartment import list_apartments, load_apartment

runner = CliRunner()


def test_scenes_list_shows_every_shipped_apartment() -> None:
    result = runner.invoke(app, ["scenes", "list"])
    assert result.exit_code == 0
    for name in list_apartments():
        assert name in result.output
    assert [len(list_apartments(split=s)) for s in ("seen", "unseen", "validation")] == [8, 7, 7]


def test_scenes_show_draws_every_shipped_apartment(tmp_path: Path) -> None:
    for name in list_apartments():
        out = tmp_path / f"{name}.png"
        result = runner.invoke(app, ["scenes", "show", name, "--out", str(out), "--seed", "1"])
        assert result.exit_code == 0, result.output
        assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_scenes_generate_one_apartment(tmp_path: Path) -> None:
    result = runner.invoke(app, ["scenes", "generate", "--out", str(tmp_path), "--name", "mine", "--seed", "5", "--split", "unseen"])
    assert result.exit_code == 0, result.output
    assert load_apartment(tmp_path / "mine.yaml").split == "unseen"


def test_unknown_scene_is_a_clear_error_without_traceback() -> None:
    proc = subprocess.run([sys.executable, "-m", "himos_skills.cli.main", "scenes", "show", "nowhere", "--out", "/tmp/x.png"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "unknown apartment 'nowhere'" in proc.stderr and "seen_01" in proc.stderr
    assert "Traceback" not in proc.stderr
