"""``himos tree check|show|schema``: validate, draw and describe tree files.

``check`` is the tree counterpart of gymnasium's env checker: users run it on their own
file and get every problem at once, located by file, line and key (exit status 2).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path
from typing import Annotated, Optional

import typer

from himos_skills.selectors.actions import ActionSet
from himos_skills.skills.skill import Skill
from himos_skills.tree.behaviours import SelectorNode
from himos_skills.tree.loader import check_tree, load_tree, resolve_tree_path

app = typer.Typer(help="Check, draw and describe behaviour-tree files.", no_args_is_help=True)

TreeArg = Annotated[str, typer.Argument(help="a tree file, or the name of a shipped tree (greedy, sgolam, ...)")]


def _action_lines(actions: ActionSet) -> list[str]:
    lines = []
    for kind in ("local_exploration", "frontier_exploration", "navigate", "open"):
        skill: Skill | None = getattr(actions, kind)
        config = "" if skill is None else ", ".join(f"{k}={v}" for k, v in skill.config.model_dump().items())
        lines.append(f"    {kind:<21} " + ("- (left out)" if skill is None else f"{skill.name} ({config})"))
    return lines


@app.command("check")
def check(tree_file: TreeArg) -> None:
    """Validate a tree without building it: every problem with its file, line and key, or a
    summary. Nothing the tree names is instantiated (each skill's and backend's ``check``
    looks at what its configuration names), so checking a file from someone else is safe."""
    summary = check_tree(resolve_tree_path(tree_file))
    backends = ", ".join(summary.backends) or "(none)"
    typer.echo(f"ok: {summary.nodes} nodes, backend {backends}, skills {', '.join(summary.skills) or '(none)'} (tree '{summary.name}', mode {summary.mode})")


@app.command("show")
def show(
    tree_file: TreeArg,
    dot: Annotated[Optional[Path], typer.Option("--dot", help="also write the tree as Graphviz DOT to this file")] = None,
    png: Annotated[Optional[Path], typer.Option("--png", help="also draw it to this PNG (needs Graphviz's `dot` binary)")] = None,
    ascii_only: Annotated[bool, typer.Option("--ascii", help="plain ASCII instead of Unicode box drawing")] = False,
) -> None:
    """Print the tree and its selector nodes' actions; optionally write DOT or PNG."""
    import py_trees

    tree = load_tree(resolve_tree_path(tree_file))
    draw = py_trees.display.ascii_tree if ascii_only else py_trees.display.unicode_tree
    typer.echo(f"{tree.name} (mode {tree.mode}, from {tree.source})")
    typer.echo(draw(tree.root, show_status=False).rstrip())
    for node in tree.root.iterate():
        if isinstance(node, SelectorNode):
            typer.echo(f"{node.name}: backend {node.backend.name or type(node.backend).__name__} {node.backend.config.model_dump()}")
            typer.echo("\n".join(_action_lines(node.actions)))
    text = tree.dot()
    if dot is not None:
        dot.parent.mkdir(parents=True, exist_ok=True)
        dot.write_text(text)
        typer.echo(f"wrote {dot}")
    if png is not None:
        binary = shutil.which("dot")
        if binary is None:
            typer.secho("cannot write the PNG: Graphviz's `dot` binary is not installed (Debian: apt-get install graphviz); use --dot and render it elsewhere", err=True, fg=typer.colors.YELLOW)
            raise typer.Exit(1)
        png.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run([binary, "-Tpng", "-o", str(png)], input=text, text=True, check=True)
        typer.echo(f"wrote {png}")


@app.command("schema")
def schema(out: Annotated[Optional[Path], typer.Option("--out", help="write the JSON Schema here instead of printing it")] = None) -> None:
    """The JSON Schema (draft 2020-12) of tree files, generated from the registered skills and selectors."""
    from himos_skills.tree.schema import schema_text

    text = schema_text()
    if out is None:
        typer.echo(text, nl=False)
        return
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    typer.echo(f"wrote {out}")
