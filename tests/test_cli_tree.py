"""``himos tree check|show|schema``, ``himos skills list`` and ``himos selectors list``."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from typer.testing import CliRunner

from himos_skills.cli.main import app
from himos_skills.errors import InputFileError
from himos_skills.paths import TREES_DIR
from himos_skills.tree import registry

runner = CliRunner()


def test_check_a_good_tree() -> None:
    result = runner.invoke(app, ["tree", "check", str(TREES_DIR / "greedy.yaml")])
    assert result.exit_code == 0, result.output
    assert result.output.startswith("ok: 1 nodes, backend greedy, skills frontier_exploration, local_exploration, navigate_to_instance, open_instance")
    guarded = runner.invoke(app, ["tree", "check", "trees/examples/guarded.yaml"])
    assert guarded.exit_code == 0 and "backend greedy, sgolam" in guarded.output
    by_name = runner.invoke(app, ["tree", "check", "sgolam"])
    assert by_name.exit_code == 0 and "backend sgolam" in by_name.output


def test_check_a_bad_tree_raises_the_located_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("tree: t\nroot:\n  skill: {skill: nope}\n")
    result = runner.invoke(app, ["tree", "check", str(bad)])
    # main() prints HimosErrors without a traceback and exits 2 (tested in test_cli.py's way below)
    assert isinstance(result.exception, InputFileError)
    assert f"{bad}:3: key 'root.skill.skill' unknown skill 'nope'" in str(result.exception)


def test_check_prints_errors_without_traceback_and_exits_2(tmp_path: Path) -> None:
    import subprocess
    import sys

    bad = tmp_path / "bad.yaml"
    bad.write_text("tree: t\nroot:\n  sequence: {children: [{bogus: {}}]}\n")
    proc = subprocess.run([sys.executable, "-m", "himos_skills.cli.main", "tree", "check", str(bad)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert f"{bad}:3: key 'root.sequence.children.0.bogus' unknown node kind 'bogus'" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_show_prints_the_tree_and_writes_dot(tmp_path: Path) -> None:
    dot = tmp_path / "guarded.dot"
    result = runner.invoke(app, ["tree", "show", "trees/examples/guarded.yaml", "--dot", str(dot)])
    assert result.exit_code == 0, result.output
    for name in ("search", "greedy_budget", "greedy_phase", "frontier_left", "far_frontier", "sgolam_phase"):
        assert name in result.output
    assert "backend sgolam" in result.output and "navigate_to_instance" in result.output
    assert dot.read_text().startswith("digraph") and "greedy_phase" in dot.read_text()
    plain = runner.invoke(app, ["tree", "show", "greedy", "--ascii"])
    assert plain.exit_code == 0 and plain.output.isascii()


def test_show_png_needs_graphviz(tmp_path: Path) -> None:
    png = tmp_path / "t.png"
    result = runner.invoke(app, ["tree", "show", "greedy", "--png", str(png)])
    if shutil.which("dot") is None:
        assert result.exit_code == 1 and "graphviz" in result.output.lower() and not png.exists()
    else:
        assert result.exit_code == 0 and png.read_bytes()[:4] == b"\x89PNG"


def test_schema_prints_or_writes_json(tmp_path: Path) -> None:
    result = runner.invoke(app, ["tree", "schema"])
    assert result.exit_code == 0 and json.loads(result.output)["title"] == "himos-skills tree file"
    out = tmp_path / "schema.json"
    assert runner.invoke(app, ["tree", "schema", "--out", str(out)]).exit_code == 0
    assert "$defs" in json.loads(out.read_text())


def test_skills_list_shows_every_skill_from_the_code() -> None:
    result = runner.invoke(app, ["skills", "list"])
    assert result.exit_code == 0, result.output
    for name, cls in registry.known_skills().items():
        assert f"{name}  (" in result.output
        for key in cls.Config.model_fields:
            assert key in result.output
    for text in ("slot: int in [0, 9]", "instance_closed", "instance_open", "failures: precondition, planning, execution, timeout", "failure_probability", "= 0.15", "conditions (for `condition` nodes)"):
        assert text in result.output


def test_selectors_list() -> None:
    result = runner.invoke(app, ["selectors", "list"])
    assert result.exit_code == 0, result.output
    assert "greedy  (himos_skills.selectors.greedy:Greedy)" in result.output and "door_radius" in result.output and "= 2.5" in result.output
    assert "SGoLAM+" in result.output


def test_module_class_only_in_allowed_modules(tmp_path: Path, monkeypatch) -> None:
    """`this:Zen` printed the Zen at check time; a user's own module works once allowed."""
    monkeypatch.setenv(registry.ALLOWED_MODULES_VARIABLE, "")  # recorded, so what --allow-module sets is undone after the test
    marker = tmp_path / "imported"
    (tmp_path / "my_lab_skills.py").write_text(
        f"open({str(marker)!r}, 'w').close()\n"
        "from himos_skills.skills.builtin.frontier_exploration import FrontierExploration\n"
        "class MyFrontier(FrontierExploration):\n    name = 'my_frontier'\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    tree = tmp_path / "mine.yaml"
    shipped = (TREES_DIR / "greedy.yaml").read_text()
    tree.write_text(shipped.replace("{skill: frontier_exploration, strategy: largest}", '{skill: "my_lab_skills:MyFrontier"}'))
    refused = runner.invoke(app, ["tree", "check", str(tree)])
    assert isinstance(refused.exception, InputFileError) and "module 'my_lab_skills' is not allowed" in str(refused.exception)
    assert not marker.exists(), "a module nobody allowed was imported"
    for name in ("this:Zen", "..:X", "himos_skills.cli.main:main"):
        tree.write_text(shipped.replace("{skill: frontier_exploration, strategy: largest}", f'{{skill: "{name}"}}'))
        result = runner.invoke(app, ["tree", "check", str(tree)])
        assert isinstance(result.exception, InputFileError), (name, result.output)
    tree.write_text(shipped.replace("{skill: frontier_exploration, strategy: largest}", '{skill: "my_lab_skills:MyFrontier"}'))
    allowed = runner.invoke(app, ["--allow-module", "my_lab_skills", "tree", "check", str(tree)])
    assert allowed.exit_code == 0 and "my_frontier" in allowed.output, allowed.output
    assert marker.exists()
