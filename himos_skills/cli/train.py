"""``himos train selector|local-exploration|ship|curve``: train from a YAML config (resumable), ship, plot.

Imports of torch, stable-baselines3 and PyBullet wait until the command runs, so ``himos
--help`` stays fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

app = typer.Typer(help="Train learned components (the local exploration policy, the HIMOS selector).", no_args_is_help=True)


ConfigOption = Annotated[Path, typer.Option("--config", help="training config YAML (policies/configs/)", metavar="FILE")]
ResumeOption = Annotated[bool, typer.Option("--resume", help="continue from the latest checkpoint in the config's out folder")]
TimestepsOption = Annotated[int | None, typer.Option("--timesteps", help="train until this many timesteps (overrides total_timesteps)", min=1)]
QuietOption = Annotated[bool, typer.Option("--quiet", help="no progress bar")]


def _train(config: Path, kind: str, resume: bool, timesteps: int | None, quiet: bool) -> None:
    """Load the config of ``kind`` (selector or local), apply --timesteps, train, say where it ended."""
    from himos_skills.learning.config import LocalTrainConfig, TrainConfig, load_config

    if kind == "selector":
        from himos_skills.learning.train_selector import train_selector as train
    else:
        from himos_skills.learning.train_local import train_local_exploration as train
    loaded = load_config(config, TrainConfig if kind == "selector" else LocalTrainConfig)
    if timesteps is not None:
        loaded = loaded.model_copy(update={"total_timesteps": timesteps})
    result = train(loaded, resume=resume, progress=not quiet)
    typer.echo(f"{result.num_timesteps} timesteps; checkpoint {result.checkpoint}; card {result.out / 'card.json'}")


@app.command(name="selector")
def selector(config: ConfigOption, resume: ResumeOption = False, timesteps: TimestepsOption = None, quiet: QuietOption = False) -> None:
    """Train the selector with adaptive-discount MaskablePPO (e.g. policies/configs/himos_selector.yaml); checkpoints, card.json and logs go to the config's out."""
    _train(config, "selector", resume, timesteps, quiet)


@app.command(name="local-exploration")
def local_exploration(config: ConfigOption, resume: ResumeOption = False, timesteps: TimestepsOption = None, quiet: QuietOption = False) -> None:
    """Pretrain the local exploration policy (PPO + direction head) on multi-object search with open doors (policies/configs/local_exploration.yaml)."""
    _train(config, "local", resume, timesteps, quiet)


@app.command(name="ship")
def ship(
    run: Annotated[Path, typer.Argument(help="a training run's folder (its config's out)", metavar="RUN")],
    to: Annotated[Path, typer.Option("--to", help="where the policy ships, e.g. policies/himos_selector", metavar="DIR")],
    checkpoint: Annotated[Path | None, typer.Option("--checkpoint", help="a checkpoint of the run (default: its latest)", metavar="FILE")] = None,
) -> None:
    """Copy a run's checkpoint as a small policy.zip (no optimizer state) with its card and logged curve."""
    from himos_skills.learning.shipping import ship as ship_policy

    path = ship_policy(run, to, checkpoint)
    typer.echo(f"shipped {path} ({path.stat().st_size / 1e6:.1f} MB) with {to / 'card.json'}")


@app.command(name="curve")
def curve(
    run: Annotated[Path, typer.Argument(help="a training run's folder or a shipped policy folder (with progress.csv)", metavar="RUN")],
    out: Annotated[Path, typer.Option("--out", help="PNG to write", metavar="PNG")],
    title: Annotated[str, typer.Option("--title", help="figure title")] = "",
) -> None:
    """Plot a run's training curves (episode return, length, direction accuracy)."""
    from himos_skills.learning.shipping import curve_rows, plot_curves

    typer.echo(f"wrote {plot_curves(curve_rows(run), out, title or run.name)}")
