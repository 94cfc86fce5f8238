"""``himos``: the console script. Errors a user can fix are printed without a traceback."""

from __future__ import annotations

import logging
import sys
from typing import Annotated

import typer

from himos_skills.cli import demo, evaluate, scenes, skills, train, tree
from himos_skills.errors import HimosError
from himos_skills.tree import registry

app = typer.Typer(help="himos-skills: interactive multi-object search with behaviour-tree skills.", no_args_is_help=True, add_completion=False)
app.add_typer(scenes.app, name="scenes")
app.add_typer(tree.app, name="tree")
app.add_typer(skills.app, name="skills")
app.add_typer(skills.selectors_app, name="selectors")
app.command(name="demo")(demo.demo)
app.add_typer(evaluate.app)  # eval, eval-table, run at the top level
app.add_typer(train.app, name="train")


@app.callback()
def allow(
    allow_module: Annotated[
        list[str],
        typer.Option("--allow-module", help="let trees name module:Class in this module (and its submodules); repeatable; also HIMOS_ALLOWED_MODULES"),
    ] = [],  # noqa: B006 - typer reads the default, never mutates it
) -> None:
    """Options for every command: which modules a tree may name besides himos_skills and installed plug-ins."""
    if allow_module:
        registry.allow_modules(allow_module)


ERROR_EXIT = 2  # a HimosError: the input was wrong, the message says how
INTERRUPTED_EXIT = 130  # Ctrl-C, as shells report it (128 + SIGINT)


def main() -> None:
    """Run ``himos``; its exit status is the command's (``typer.Exit(n)`` exits n, Ctrl-C 130).

    Typer is run with ``standalone_mode=False`` so that a :class:`HimosError` reaches us and
    is printed without a traceback. In that mode typer *returns* the exit code of a
    ``typer.Exit`` (and turns Ctrl-C into ``Exit(130)``) instead of exiting: it must be
    passed on, or every failure and interrupt would exit 0.
    """
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        code = app(standalone_mode=False)
    except HimosError as exc:
        typer.secho(f"error: {exc}", err=True, fg=typer.colors.RED)
        sys.exit(ERROR_EXIT)
    except KeyboardInterrupt:  # raised outside a command's invocation (typer turns the others into Exit(130))
        typer.secho("interrupted", err=True, fg=typer.colors.YELLOW)
        sys.exit(INTERRUPTED_EXIT)
    except (typer.Exit, SystemExit) as exc:
        sys.exit(getattr(exc, "exit_code", getattr(exc, "code", 0)) or 0)
    except Exception as exc:  # usage errors of the click that typer bundles
        from typer._click import ClickException, exceptions

        if isinstance(exc, ClickException):
            exc.show()
            sys.exit(exc.exit_code)
        if type(exc).__name__ == "Abort" or isinstance(exc, getattr(exceptions, "Abort", ())):  # Ctrl-D at a prompt
            sys.exit(1)
        raise
    sys.exit(code if isinstance(code, int) and not isinstance(code, bool) else 0)


if __name__ == "__main__":
    main()
