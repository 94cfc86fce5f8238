"""``himos skills list`` and ``himos selectors list``: what a tree can name, from the code.

Everything printed is read from the classes themselves (contract, ``Config`` fields with
their defaults and descriptions), so this listing, like the tree schema, cannot drift.
"""

from __future__ import annotations

import sys
from typing import Any

import typer
from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from himos_skills.skills.contract import Condition, Parameter
from himos_skills.tree import registry
from himos_skills.tree.loader import condition_parameters, known_conditions

app = typer.Typer(help="The registered skills (built-ins and plug-ins).", no_args_is_help=True)
selectors_app = typer.Typer(help="The registered selector backends.", no_args_is_help=True)


def _first_paragraph(text: str | None) -> str:
    return " ".join(line.strip() for line in (text or "").strip().split("\n\n")[0].splitlines())


def _summary(cls: type) -> str:
    """The class docstring's first paragraph, or the module's when that one only opens a list."""
    summary = _first_paragraph(cls.__doc__)
    if not summary or summary.endswith(":"):
        summary = _first_paragraph(sys.modules[cls.__module__].__doc__) or summary
    return summary or "(no docstring)"


def _where(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def _type_name(annotation: Any) -> str:
    return annotation.__name__ if isinstance(annotation, type) else str(annotation).replace("typing.", "")


def config_lines(model: type[BaseModel]) -> list[str]:
    """One line per configuration key: name, type, default, description."""
    if not model.model_fields:
        return ["    (none)"]
    lines = []
    for name, info in model.model_fields.items():
        default = "required" if info.default is PydanticUndefined else f"= {info.default!r}"
        lines.append(f"    {name:<22} {_type_name(info.annotation)} {default}  {info.description or ''}".rstrip())
    return lines


def _parameter(p: Parameter) -> str:
    bounds = f" in [{p.minimum}, {p.maximum}]" if p.minimum is not None or p.maximum is not None else ""
    default = "" if p.required else f" = {p.default!r}"
    return f"{p.name}: {p.type.__name__}{bounds}{default} ({p.description})"


def _condition(c: Condition) -> str:
    return f"{c.name} ({c.description})"


def _listing(title: str, items: list[str]) -> list[str]:
    return [f"  {title}:"] + [f"    {item}" for item in items] if items else [f"  {title}: (none)"]


@app.command("list")
def list_skills() -> None:
    """Each skill: parameters, preconditions, effects, failure reasons, configuration keys."""
    for name, cls in sorted(registry.known_skills().items()):
        contract = cls.contract
        typer.echo(f"{name}  ({_where(cls)})")
        typer.echo(f"  {_summary(cls)}")
        lines = [
            *_listing("parameters", [_parameter(p) for p in contract.parameters]),
            *_listing("preconditions", [_condition(c) for c in contract.preconditions]),
            *_listing("effects", [_condition(c) for c in contract.effects]),
            f"  failures: {', '.join(r.value for r in contract.failures)}",
            f"  mobility: {contract.mobility}",
            *([f"  notes: {contract.notes}"] if contract.notes else []),
            "  configuration:",
            *config_lines(cls.Config),
        ]
        typer.echo("\n".join(lines) + "\n")
    typer.echo("conditions (for `condition` nodes):")
    for name, condition in sorted(known_conditions().items()):
        args = ", ".join(p.name for p in condition_parameters(condition))
        typer.echo(f"  {name}({args}): {condition.description}")


@selectors_app.command("list")
def list_selectors() -> None:
    """Each selector backend: what it does and its configuration keys."""
    for name, cls in sorted(registry.known_selectors().items()):
        typer.echo(f"{name}  ({_where(cls)})")
        typer.echo(f"  {_summary(cls)}")
        typer.echo("\n".join(["  configuration:", *config_lines(cls.Config)]) + "\n")
