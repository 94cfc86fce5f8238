"""``himos skills list|check`` and ``himos selectors list``: what a tree can name, from the code.

Everything printed is read from the classes themselves (contract, ``Config`` fields with
their defaults and descriptions), so this listing, like the tree schema, cannot drift.
``himos skills check`` runs :func:`~himos_skills.skills.check.check_skill` on a registered
or ``module:Class`` skill, so a plug-in author checks a skill without writing code.
"""

from __future__ import annotations

import json
import sys
from typing import Annotated, Any

import typer
from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from himos_skills.errors import HimosError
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


def _json_object(text: str, option: str) -> dict[str, Any]:
    """A JSON object from the command line; anything else is an error naming the option."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise HimosError(f"{option}: not JSON ({exc.msg} at character {exc.pos}): {text!r}; write an object such as '{{\"slot\": 0}}'") from None
    if not isinstance(value, dict):
        raise HimosError(f"{option}: expected a JSON object such as '{{\"slot\": 0}}'; got {text!r}")
    return value


def _seeds(text: str) -> tuple[int, ...]:
    try:
        seeds = tuple(int(part) for part in text.split(",") if part.strip())
    except ValueError:
        raise HimosError(f"--seeds: expected comma-separated integers such as 0,1,2; got {text!r}") from None
    if not seeds:
        raise HimosError("--seeds: give at least one seed")
    return seeds


@app.command("check")
def check(
    skill: Annotated[str, typer.Argument(help="a registered skill name (himos skills list) or module:Class")],
    args: Annotated[list[str] | None, typer.Option("--args", help='call arguments as a JSON object, e.g. \'{"slot": 0}\'; repeat for more sets')] = None,
    config: Annotated[str, typer.Option(help="the skill's configuration keys as a JSON object (what its YAML node takes)")] = "{}",
    seeds: Annotated[str, typer.Option(help="episode seeds, comma-separated: each (arguments, seed) is one run")] = "0,1",
    scene: Annotated[str, typer.Option(help="the shipped apartment the episodes are drawn in")] = "seen_01",
    objects: Annotated[int, typer.Option(help="number of targets k per episode", min=1, max=6)] = 3,
    mode: Annotated[str, typer.Option(help="eval or train (the context's mode)")] = "eval",
    robot: Annotated[str, typer.Option(help="robot name")] = "tiago",
) -> None:
    """Run check_skill: the contract as data, then seeded runs; prints the outcome counts per
    reason and each effect's tally, then every problem (a skill that never succeeds on the
    seeds given is one), and exits with status 2 if there is any."""
    from himos_skills.skills.check import SkillCheckError, check_skill, default_context_factory

    if mode not in ("eval", "train"):
        raise HimosError(f"--mode: expected eval or train; got {mode!r}")
    instance = registry.skill_class(skill)(**_json_object(config, "--config"))
    arguments = [_json_object(a, "--args") for a in args] if args else [{}]
    episode_seeds = _seeds(seeds)
    make = default_context_factory(scene=scene, mode=mode, num_objects=objects, robot=robot)
    try:
        report = check_skill(instance, arguments, make_context=make, seeds=episode_seeds, raise_on_problem=False)
    finally:
        make.world.close()  # type: ignore[attr-defined]
    typer.echo(report.summary())
    if not report.ok:  # an error a user can fix: status 2, as `himos tree check`
        raise SkillCheckError(f"skill '{report.skill}' failed check_skill: {len(report.problems)} problem(s), listed above")
    typer.echo("ok")
