"""The console script: scenes list/show/generate and clear errors for bad names."""

import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from himos_skills.cli.main import app
from himos_skills.sim.apartment import list_apartments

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


def test_unknown_scene_is_a_clear_error_without_traceback() -> None:
    proc = subprocess.run([sys.executable, "-m", "himos_skills.cli.main", "scenes", "show", "nowhere", "--out", "/tmp/x.png"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "unknown apartment 'nowhere'" in proc.stderr and "seen_01" in proc.stderr
    assert "Traceback" not in proc.stderr


GREEDY = Path(__file__).resolve().parents[1] / "trees" / "greedy.yaml"
TINY_EVAL = ["--scenes", "seen_01", "--objects", "1", "--episodes", "1", "--seeds", "0", "--quiet"]


def himos(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str]:
    """Run the console script's main() as the shell does; its exit status and stderr."""
    from himos_skills.cli.main import main

    monkeypatch.setattr(sys, "argv", ["himos", *args])
    with pytest.raises(SystemExit) as exit_:
        main()
    return exit_.value.code, capsys.readouterr().err


@pytest.mark.parametrize(
    "args, words",
    [
        (["eval", str(GREEDY), "--episodes", "1000000000", "--out", "{tmp}/huge"], "exceed the plan limit of 100,000"),
        (["eval", str(GREEDY), *TINY_EVAL[:-3], "--seeds", "-1", "--out", "{tmp}/negative"], "seeds are non-negative integers"),
        (["eval", str(GREEDY), *TINY_EVAL, "--out", "{tmp}/a_file"], "is a file, not a folder"),
        (["eval", str(GREEDY), *TINY_EVAL, "--out", "{tmp}/a_file/inside"], "cannot create the evaluation folder"),
        (["run", str(GREEDY), "--seed", "-1"], "--seed"),
        (["demo", "--seed", "-1"], "--seed"),
        (["demo", "--out", "{tmp}/a_file"], "is a file, not a folder"),
        (["scenes", "show", "seen_01", "--out", "{tmp}/x.png", "--objects", "0"], "--objects"),
        (["scenes", "show", "seen_01", "--out", "{tmp}/x.png", "--objects", "7"], "--objects"),
        (["scenes", "show", "seen_01", "--out", "{tmp}/x.png", "--objects", "-2"], "--objects"),
        (["scenes", "show", "seen_01", "--out", "{tmp}/x.png", "--seed", "-1"], "--seed"),
        (["scenes", "list", "--split", "bogus"], "--split: one of seen, unseen, validation (got 'bogus')"),
    ],
)
def test_bad_input_is_a_clear_error_with_a_nonzero_exit(args: list[str], words: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "a_file").write_text("not a folder")
    code, err = himos(monkeypatch, capsys, *(a.replace("{tmp}", str(tmp_path)) for a in args))
    assert code == 2, err
    assert words in err and "Traceback" not in err


def test_a_command_that_succeeds_exits_0(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    from himos_skills.cli.main import main

    monkeypatch.setattr(sys, "argv", ["himos", "scenes", "list", "--split", "unseen"])
    with pytest.raises(SystemExit) as exit_:
        main()
    out = capsys.readouterr().out
    assert exit_.value.code == 0 and "unseen_07" in out and "\nseen_01" not in out


def test_himos_demo_does_not_write_into_make_demos_evaluation_folder() -> None:
    import re

    from himos_skills.cli.demo import DEFAULT_OUT

    make_demo = re.search(r"^demo:.*\n\t.*--out (\S+)", (Path(__file__).resolve().parents[1] / "Makefile").read_text(), flags=re.M)
    assert make_demo is not None
    assert Path(make_demo.group(1)) != DEFAULT_OUT and Path(make_demo.group(1)) not in DEFAULT_OUT.parents
