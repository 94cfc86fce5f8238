"""``himos run``: a line per skill invocation, the episode summary, and the PNG/GIF it writes."""

from __future__ import annotations

import re
from pathlib import Path

import imageio.v3 as iio
from typer.testing import CliRunner

from himos_skills.cli.main import app
from himos_skills.cli.run import run_one
from himos_skills.evaluation.episode import EpisodeSpec
from himos_skills.tree.loader import load_tree

GREEDY = Path(__file__).resolve().parents[1] / "trees" / "greedy.yaml"
INVOCATION = re.compile(r"^\[\s*\d+-\s*(\d+)\] decide: \w+\(.*\) -> ")
runner = CliRunner()


def test_run_prints_each_invocation_and_writes_picture_and_gif(tmp_path: Path) -> None:
    picture, gif = tmp_path / "map.png", tmp_path / "run.gif"
    args = ["run", str(GREEDY), "--scene", "seen_01", "--objects", "1", "--seed", "1", "--picture", str(picture), "--gif", str(gif)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    invocations = [line for line in result.output.splitlines() if INVOCATION.match(line)]
    assert invocations
    calls = sum(int(m) for m in re.findall(r"^  \w+: \d+/(\d+) ok", result.output, flags=re.M))
    assert len(invocations) == calls  # one line per invocation, as counted by the tree's statistics
    assert "seen/seen_01/k1/e0/s1" in result.output and "SPL" in result.output
    assert picture.read_bytes()[:4] == b"\x89PNG"
    frames = iio.imread(gif, index=None)
    assert frames.ndim == 4 and frames.shape[0] >= 2


def test_run_is_deterministic_for_a_seed() -> None:
    spec = EpisodeSpec(str(GREEDY), "seen", "seen_01", 1, episode=0, seed=1)
    first: list[str] = []
    second: list[str] = []
    a = run_one(load_tree(GREEDY), spec, echo=first.append)
    b = run_one(load_tree(GREEDY), spec, echo=second.append)
    assert (a.steps, a.spl, a.success, a.path_length) == (b.steps, b.spl, b.success, b.path_length)
    assert [line for line in first if INVOCATION.match(line)] == [line for line in second if INVOCATION.match(line)]


def test_scenes_show_draws_the_episode_himos_run_runs(tmp_path: Path) -> None:
    """One derivation of the layout seed: the picture of --seed S --objects K is the episode run runs."""
    from himos_skills.evaluation.episode import WorldCache, resolve_scene, start_episode

    spec = EpisodeSpec.of(str(GREEDY), resolve_scene("seen_02"), 3, episode=0, seed=4)  # what `himos run --scene seen_02 --objects 3 --seed 4` runs
    worlds = WorldCache()
    try:
        layout = start_episode(spec, worlds).layout
    finally:
        worlds.close()
    result = runner.invoke(app, ["scenes", "show", "seen_02", "--seed", "4", "--objects", "3", "--out", str(tmp_path / "plan.png")])
    assert result.exit_code == 0, result.output
    x, y, yaw = layout.start
    assert f"seen/seen_02/k3/e0/s4: targets {', '.join(layout.categories)}; start ({x:.2f}, {y:.2f}, {yaw:.2f})" in result.output
    other = runner.invoke(app, ["scenes", "show", "seen_02", "--seed", "5", "--objects", "3", "--out", str(tmp_path / "other.png")])
    assert f"start ({x:.2f}, {y:.2f}, {yaw:.2f})" not in other.output  # another seed, another episode
