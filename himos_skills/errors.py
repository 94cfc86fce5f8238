"""Errors users see: each says what was wrong, where (file, line, key) and what was expected."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


class HimosError(Exception):
    """Base of every error himos-skills raises on purpose (the CLI prints these without a traceback)."""


@dataclass(frozen=True)
class Problem:
    """One thing wrong in an input file: the dotted key path, its line and what was expected."""

    key: str
    message: str
    line: int | None = None

    def render(self, source: str | Path | None) -> str:
        # a file name may hold undecodable bytes (lone surrogates): print them as escapes
        where = str(source).encode("utf-8", "backslashreplace").decode("utf-8") if source is not None else "<input>"
        if self.line is not None:
            where += f":{self.line}"
        key = f" key '{self.key}'" if self.key else ""
        return f"{where}:{key} {self.message}"


class InputFileError(HimosError):
    """A user-written file (apartment, tree, config) failed validation.

    Carries every problem found, not just the first, so one run shows the user all fixes.
    """

    def __init__(self, source: str | Path | None, problems: list[Problem]) -> None:
        self.source = source
        self.problems = problems
        lines = [p.render(source) for p in problems]
        super().__init__("\n".join(lines))


class UnknownNameError(HimosError, KeyError):
    """A name (robot, scene, skill, ...) that is not registered; the message lists the known ones."""

    def __init__(self, what: str, name: str, known: list[str]) -> None:
        self.what, self.name, self.known = what, name, sorted(known)
        super().__init__(f"unknown {what} '{name}'; known: {', '.join(self.known) or '(none)'}")

    def __str__(self) -> str:  # KeyError would quote the message otherwise
        return str(self.args[0])
