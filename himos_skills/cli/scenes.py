"""``himos scenes list|show|generate``: the shipped apartments and new ones."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from himos_skills.paths import APARTMENTS_DIR
from himos_skills.sim.apartment import apartment_path, list_apartments, load_apartment

app = typer.Typer(help="List, draw and generate apartments.", no_args_is_help=True)


@app.command("list")
def list_scenes(split: Annotated[Optional[str], typer.Option(help="seen, unseen or validation")] = None) -> None:
    """Each shipped apartment with its split, rooms, area and doors."""
    from himos_skills.errors import HimosError
    from himos_skills.sim.apartment import SPLITS

    if split is not None and split not in SPLITS:  # else an empty table would look like a split with no homes
        raise HimosError(f"--split: one of {', '.join(SPLITS)} (got '{split}')")
    typer.echo(f"{'name':<12} {'split':<7} {'rooms':>5} {'area m2':>8} {'doors':>5} {'locked':>6}")
    for name in list_apartments():
        apt = load_apartment(apartment_path(name))
        if split and apt.split != split:
            continue
        locked = sum(d.locked for d in apt.doors)
        typer.echo(f"{apt.name:<12} {apt.split:<7} {len(apt.rooms):>5} {apt.floor_area:>8.1f} {len(apt.doors) - locked:>5} {locked:>6}")


@app.command("show")
def show(
    name: Annotated[str, typer.Argument(help="apartment name (see `himos scenes list`) or a .yaml path")],
    out: Annotated[Path, typer.Option("--out", help="PNG file to write")],
    seed: Annotated[Optional[int], typer.Option(help="also draw the episode of this seed: containers, targets, start", min=0)] = 0,
    objects: Annotated[
        Optional[int], typer.Option(help="number of targets k: draw the episode `himos run --seed S --objects K` runs (default: a training draw)", min=1, max=6)
    ] = None,
    robot: Annotated[str, typer.Option(help="robot whose size decides where it can start")] = "tiago",
) -> None:
    """A top-down picture: rooms, doors, locked doors, furniture, containers, targets, start.

    With ``--objects K`` the episode is the evaluation's episode 0 of (apartment, K, seed),
    drawn by the same function as ``himos run`` and ``himos eval``: the picture shows what
    they run.
    """
    from himos_skills.evaluation.episode import EpisodeSpec, episode_layout, resolve_scene
    from himos_skills.sim.episode import layout_overlay, sample_episode
    from himos_skills.sim.objects import object_catalog
    from himos_skills.sim.plan_drawing import save_plan_png
    from himos_skills.sim.robots import robot_spec

    apt = load_apartment(apartment_path(name))
    overlay = None
    title = f"{apt.name} ({apt.split}, {len(apt.rooms)} rooms, {apt.floor_area:.0f} m2)"
    if seed is not None:
        catalog = object_catalog()
        radius = robot_spec(robot).base_radius
        if objects is not None:
            layout = episode_layout(apt, catalog, radius, objects, 0, seed)
            episode = EpisodeSpec.of("", resolve_scene(name), objects, 0, seed, robot).key
        else:
            layout = sample_episode(apt, catalog, seed, robot_radius=radius, mode="train")
            episode = f"training draw of seed {seed}"
        overlay = layout_overlay(layout, catalog)
        title += f" - {episode}: {', '.join(layout.categories)}"
        x, y, yaw = layout.start
        typer.echo(f"{episode}: targets {', '.join(layout.categories)}; start ({x:.2f}, {y:.2f}, {yaw:.2f})")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        save_plan_png(apt, out, overlay=overlay, title=title)
    except OSError as exc:
        from himos_skills.errors import HimosError

        raise HimosError(f"--out {out}: cannot write the picture ({exc.strerror or exc})") from exc
    typer.echo(f"wrote {out}")


@app.command("generate")
def generate(
    out: Annotated[Optional[Path], typer.Option(help="folder to write the apartment files to (default: the shipped set's folder)")] = None,
    name: Annotated[Optional[str], typer.Option(help="generate one apartment of this name (with --seed and --split)")] = None,
    seed: Annotated[int, typer.Option(help="seed of the one apartment")] = 0,
    split: Annotated[str, typer.Option(help="split of the one apartment: seen, unseen or validation")] = "seen",
    file_format: Annotated[int, typer.Option("--format", help="generator: 2 (the shipped homes, sim/apartments) or 1 (the v1 homes, sim/apartments/v1)")] = 2,
) -> None:
    """Regenerate a shipped set (8 seen, 7 unseen, 7 validation) or write one new apartment."""
    from himos_skills.sim.apartment import SPLITS
    from himos_skills.sim.shipped_apartments import GENERATOR_FORMATS, describe, shipped_generator, write_shipped_set

    if split not in SPLITS:
        raise typer.BadParameter(f"--split must be one of {', '.join(SPLITS)}; got '{split}'")
    if file_format not in GENERATOR_FORMATS:
        raise typer.BadParameter(f"--format must be one of {', '.join(map(str, GENERATOR_FORMATS))}; got {file_format}")
    generator = shipped_generator(file_format)
    if name is None:
        write_shipped_set(generator, out if out is not None else generator.folder, echo=typer.echo)
        return
    apartment = generator.generate(name, split, seed)  # type: ignore[arg-type]
    path = generator.save(apartment, (out if out is not None else APARTMENTS_DIR) / f"{name}.yaml", seed)
    typer.echo(f"wrote {path}: {describe(apartment)}")


@app.command("check")
def check(
    files: Annotated[
        Optional[list[str]], typer.Argument(help="apartment files (or shipped names); none: every shipped apartment", show_default=False)
    ] = None,
) -> None:
    """Validate apartment files: the schema and the geometry checks that every load runs.

    Prints ``ok`` per sound file, else every problem with its file, line and key; exits with
    status 2 if any file has a problem (so scripts and CI can gate on it).
    """
    from himos_skills.errors import HimosError

    targets = files or [str(apartment_path(name)) for name in list_apartments()]
    failed = 0
    for target in targets:
        # a shipped name is looked up; anything else is read as a path, so a missing file is
        # reported as one (not as an unknown shipped name)
        path: Path | str = target
        try:
            if not (Path(target).suffix or "/" in target or Path(target).exists()):
                path = apartment_path(target)
            load_apartment(path)
        except HimosError as exc:
            failed += 1
            typer.echo(str(exc))
            continue
        typer.echo(f"{path}: ok")
    if failed:
        typer.echo(f"{failed} of {len(targets)} apartment files have problems (format: docs/apartment_format.md)", err=True)
        raise typer.Exit(2)
