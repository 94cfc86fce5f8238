"""YAML loading that remembers the line of every key, and pydantic validation that reports them.

PyYAML's composer gives every node a start mark; we walk the node graph ourselves so that
each dotted key path (``doors.2.width``) maps to its 1-based line. Validation errors from
pydantic carry a ``loc`` tuple that we translate into that path, so a malformed apartment or
tree names the file, the line and the key instead of a traceback.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from himos_skills.errors import InputFileError, Problem

Model = TypeVar("Model", bound=BaseModel)
_SCALARS = yaml.constructor.SafeConstructor()


@dataclass
class YamlDocument:
    """Plain Python data from a YAML file plus the line of each key path."""

    data: Any
    source: Path | str
    lines: dict[str, int] = field(default_factory=dict)

    def line_of(self, loc: tuple[Any, ...] | str) -> int | None:
        """Line of the deepest prefix of ``loc`` that exists in the file (None if unknown)."""
        parts = loc.split(".") if isinstance(loc, str) else [str(p) for p in loc]
        while parts:
            key = ".".join(parts)
            if key in self.lines:
                return self.lines[key]
            parts = parts[:-1]
        return self.lines.get("")


def _to_python(node: yaml.Node, path: str, lines: dict[str, int], source: str) -> Any:
    lines[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        result: dict[str, Any] = {}
        for key_node, value_node in node.value:
            key = str(_SCALARS.construct_object(key_node, deep=True))
            child = f"{path}.{key}" if path else key
            if key in result:
                raise InputFileError(source, [Problem(child, "appears twice; each key may appear once", key_node.start_mark.line + 1)])
            result[key] = _to_python(value_node, child, lines, source)
            lines[child] = key_node.start_mark.line + 1
        return result
    if isinstance(node, yaml.SequenceNode):
        return [_to_python(item, f"{path}.{i}" if path else str(i), lines, source) for i, item in enumerate(node.value)]
    # scalars: the safe constructor resolves ints, floats, bools and null as yaml.safe_load would
    return _SCALARS.construct_object(node, deep=True)


def load_yaml(path: Path | str) -> YamlDocument:
    """Read a YAML file, keeping the line of every key; syntax errors name the line."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputFileError(path, [Problem("", f"cannot be read: {exc.strerror}")]) from None
    return parse_yaml(text, path)


def parse_yaml(text: str, source: Path | str = "<string>") -> YamlDocument:
    """Parse YAML text; see :func:`load_yaml`."""
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        line = exc.problem_mark.line + 1 if exc.problem_mark else None
        raise InputFileError(source, [Problem("", f"is not valid YAML: {exc.problem}", line)]) from None
    lines: dict[str, int] = {}
    data = None if node is None else _to_python(node, "", lines, str(source))
    return YamlDocument(data=data, source=source, lines=lines)


def _describe(error: dict[str, Any]) -> str:
    kind = error.get("type", "")
    message = error.get("msg", "is invalid")
    if kind == "missing":
        return "is required but missing"
    if kind == "extra_forbidden":
        return "is not a known key here (check its spelling)"
    given = error.get("input")
    if given is not None and not isinstance(given, (dict, list)):
        return f"{message.lower()}; got {given!r}"
    return message.lower()


def validate(document: YamlDocument, model: type[Model], context: dict[str, Any] | None = None) -> Model:
    """Validate a document against a pydantic model, turning every error into a located Problem."""
    try:
        return model.model_validate(document.data, context=context)
    except ValidationError as exc:
        problems = []
        for error in exc.errors():
            loc = tuple(str(p) for p in error["loc"])
            problems.append(Problem(".".join(loc), _describe(error), document.line_of(loc)))
        raise InputFileError(document.source, problems) from None
