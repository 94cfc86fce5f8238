"""``himos``: the console script. Errors a user can fix are printed without a traceback."""

from __future__ import annotations

import logging
import sys

import typer

from himos_skills.cli import demo, evaluate, scenes, skills, train, tree
from himos_skills.errors import HimosError

app = typer.Typer(help="himos-skills: interactive multi-object search with behaviour-tree skills.", no_args_is_help=True, add_completion=False)
app.add_typer(scenes.app, name="scenes")
app.add_typer(tree.app, name="tree")
app.add_typer(skills.app, name="skills")
app.add_typer(skills.selectors_app, name="selectors")
app.command(name="demo")(demo.demo)
app.add_typer(evaluate.app)  # eval, eval-table, run at the top level
app.add_typer(train.app, name="train")


def main() -> None:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        app(standalone_mode=False)
    except HimosError as exc:
        typer.secho(f"error: {exc}", err=True, fg=typer.colors.RED)
        sys.exit(2)
    except (typer.Exit, SystemExit) as exc:
        sys.exit(getattr(exc, "exit_code", getattr(exc, "code", 0)) or 0)
    except Exception as exc:  # usage errors of the click that typer bundles
        from typer._click import ClickException, exceptions

        if isinstance(exc, ClickException):
            exc.show()
            sys.exit(exc.exit_code)
        if type(exc).__name__ == "Abort" or isinstance(exc, getattr(exceptions, "Abort", ())):  # Ctrl-C at a prompt
            sys.exit(1)
        raise


if __name__ == "__main__":
    main()
