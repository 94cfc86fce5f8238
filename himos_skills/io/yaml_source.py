"""YAML loading that remembers the line of every key, and pydantic validation that reports them.

PyYAML's composer gives every node a start mark; we walk the node graph ourselves so that
each dotted key path (``doors.2.width``) maps to its 1-based line. Validation errors from
pydantic carry a ``loc`` tuple that we translate into that path, so a malformed apartment or
tree names the file, the line and the key instead of a traceback.

Every file read here may come from someone else (a tree, an apartment, a training config),
so reading one is bounded and runs no code:

===========================  ===================================================================
what                         limit or rule
===========================  ===================================================================
file size                    :data:`MAX_FILE_BYTES` (1 MiB; the largest shipped file is ~20 KB)
encoding                     UTF-8 (a BOM is allowed); UTF-16/32, gzip and other binary data
                             are named as such; NUL and other control bytes are refused by line
nesting                      :data:`MAX_DEPTH` levels of mappings and sequences
values after alias expansion :data:`MAX_NODES` nodes and :data:`MAX_DEPTH` levels, counted
                             before anything is expanded (an alias bomb costs milliseconds)
aliases                      may not refer to the value that contains them (a cycle is refused)
tags                         only the plain ones (str, int, float, bool, null, map, seq); any
                             other tag (``!include``, ``!!python/...``, ``!!binary``) is refused,
                             and a tagged value that does not parse (``!!int abc``) is an error
merge keys                   ``<<: *base`` merges as YAML 1.1 specifies
===========================  ===================================================================
"""

from __future__ import annotations

import codecs
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from himos_skills.errors import InputFileError, Problem

Model = TypeVar("Model", bound=BaseModel)
_SCALARS = yaml.constructor.SafeConstructor()
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's parser: about 10x faster, the same nodes and marks

MAX_FILE_BYTES = 1 << 20
MAX_DEPTH = 64
MAX_NODES = 200_000
_TAG = "tag:yaml.org,2002:"
SCALAR_TAGS = frozenset(_TAG + t for t in ("str", "int", "float", "bool", "null"))
TIMESTAMP_TAG = _TAG + "timestamp"  # an unquoted date: kept as the text written
MERGE_TAG = _TAG + "merge"
MAPPING_TAG, SEQUENCE_TAG = _TAG + "map", _TAG + "seq"
_ALLOWED_CONTROL = {"\t", "\n", "\r"}
_BINARY_SIGNATURES: dict[bytes, str] = {
    b"\x1f\x8b": "gzip-compressed data",
    b"PK\x03\x04": "a zip archive",
    b"\x89PNG": "a PNG image",
    b"\x7fELF": "an executable",
    b"\x80": "a Python pickle",
}
_UTF16_32_BOMS = (codecs.BOM_UTF32_LE, codecs.BOM_UTF32_BE, codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)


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


class _Walk:
    """One conversion of a composed node graph (already checked by :func:`_check_expansion`)."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, node: yaml.Node, key: str, message: str) -> InputFileError:
        return InputFileError(self.source, [Problem(key, message, node.start_mark.line + 1)])

    def scalar(self, node: yaml.Node, path: str) -> Any:
        if node.tag == TIMESTAMP_TAG:
            return node.value
        if node.tag not in SCALAR_TAGS:
            raise self.fail(node, path, f"has the tag {_shown_tag(node.tag)}, which is not allowed here (plain strings, numbers, booleans and null only)")
        try:
            return _SCALARS.construct_object(node, deep=True)
        except (ValueError, KeyError, TypeError, yaml.YAMLError):
            raise self.fail(node, path, f"'{node.value}' is not a valid {node.tag.removeprefix(_TAG)}") from None

    def convert(self, node: yaml.Node, path: str, lines: dict[str, int]) -> Any:
        lines.setdefault(path, node.start_mark.line + 1)
        if isinstance(node, yaml.ScalarNode):
            return self.scalar(node, path)
        if isinstance(node, yaml.MappingNode):
            return self.mapping(node, path, lines)
        if isinstance(node, yaml.SequenceNode):
            if node.tag != SEQUENCE_TAG:
                raise self.fail(node, path, f"has the tag {_shown_tag(node.tag)}, which is not allowed here (plain lists only)")
            return [self.convert(item, f"{path}.{i}" if path else str(i), lines) for i, item in enumerate(node.value)]
        raise self.fail(node, path, f"is a {type(node).__name__}, not a value")

    def mapping(self, node: yaml.MappingNode, path: str, lines: dict[str, int]) -> dict[str, Any]:
        if node.tag != MAPPING_TAG:
            raise self.fail(node, path, f"has the tag {_shown_tag(node.tag)}, which is not allowed here (plain mappings only)")
        try:
            _SCALARS.flatten_mapping(node)  # YAML 1.1 merge keys (<<: *base) become plain keys
        except yaml.YAMLError as exc:
            raise self.fail(node, path, f"has a bad merge key (<<): {getattr(exc, 'problem', exc)}") from None
        result: dict[str, Any] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise self.fail(key_node, path, "has a key that is a list or mapping; keys must be plain names")
            key = str(self.scalar(key_node, path))
            child = f"{path}.{key}" if path else key
            if key in result:
                raise self.fail(key_node, child, "appears twice; each key may appear once")
            lines[child] = key_node.start_mark.line + 1
            result[key] = self.convert(value_node, child, lines)
        return result


def _shown_tag(tag: str) -> str:
    return "!!" + tag.removeprefix(_TAG) if tag.startswith(_TAG) else tag


def printable_path(path: Path | str) -> str:
    """A path as text that any terminal can print (undecodable bytes as escapes)."""
    return str(path).encode("utf-8", "backslashreplace").decode("utf-8")


def decode_text(raw: bytes, source: Path | str) -> str:
    """The text of a UTF-8 file; anything else is an error naming what the bytes look like."""
    if len(raw) > MAX_FILE_BYTES:
        raise InputFileError(source, [Problem("", f"is {len(raw)} bytes; files of at most {MAX_FILE_BYTES} bytes are read (is it the right file?)")])
    for signature, kind in _BINARY_SIGNATURES.items():
        if raw.startswith(signature):
            raise InputFileError(source, [Problem("", f"is {kind}, not a YAML text file")])
    if raw.startswith(_UTF16_32_BOMS) or (len(raw) >= 2 and (raw[0] == 0 or raw[1] == 0)):
        raise InputFileError(source, [Problem("", "is UTF-16 or UTF-32 text; save it as UTF-8")])
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise InputFileError(source, [Problem("", f"is not UTF-8 text (byte 0x{raw[exc.start]:02x} at byte {exc.start}; latin-1 or binary?); save it as UTF-8", line)]) from None
    for number, line_text in enumerate(text.splitlines(), start=1):
        bad = next((c for c in line_text if (ord(c) < 32 and c not in _ALLOWED_CONTROL) or ord(c) == 0x7F), None)
        if bad is not None:
            raise InputFileError(source, [Problem("", f"holds the control character U+{ord(bad):04X} (column {line_text.index(bad) + 1}); YAML text may not", number)])
    return text


def load_yaml(path: Path | str) -> YamlDocument:
    """Read a YAML file, keeping the line of every key; syntax errors name the line."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:  # before reading it: a huge file is refused without filling memory
            raise InputFileError(path, [Problem("", f"is {size} bytes; files of at most {MAX_FILE_BYTES} bytes are read (is it the right file?)")])
        with open(path, "rb") as handle:
            raw = handle.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise InputFileError(path, [Problem("", f"cannot be read: {exc.strerror or exc}")]) from None
    return parse_yaml(decode_text(raw, path), path)


def _check_depth(text: str, source: Path | str) -> None:
    """Refuse deep nesting from the event stream, which PyYAML produces without recursion
    (its composer recurses per level and would hit Python's recursion limit)."""
    depth = 0
    for event in yaml.parse(text, Loader=_LOADER):
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            depth += 1
            if depth > MAX_DEPTH:
                raise InputFileError(source, [Problem("", f"nests more than {MAX_DEPTH} levels of mappings and lists", event.start_mark.line + 1)])
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            depth -= 1


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.MappingNode):
        return [part for pair in node.value for part in pair]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


def _check_expansion(root: yaml.Node, source: Path | str) -> None:
    """Size and depth of the data once aliases are expanded, computed once per distinct node
    (iteratively: aliases can nest deeper than the text), before anything is expanded; a
    cycle is refused here too."""
    size: dict[int, int] = {}
    depth: dict[int, int] = {}
    on_path: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            children = _children(node)
            size[key] = 1 + sum(size[id(c)] for c in children)
            depth[key] = 1 + max((depth[id(c)] for c in children), default=0)
            on_path.discard(key)
            if size[key] > MAX_NODES:
                raise InputFileError(source, [Problem("", f"expands to more than {MAX_NODES} values once its aliases are expanded; refused as an alias bomb or far too large", node.start_mark.line + 1)])
            if depth[key] > MAX_DEPTH + 1:
                raise InputFileError(source, [Problem("", f"nests more than {MAX_DEPTH} levels of mappings and lists once its aliases are expanded", node.start_mark.line + 1)])
            continue
        if key in size:
            continue
        if key in on_path:
            raise InputFileError(source, [Problem("", "an alias refers to the value that contains it (a cycle); YAML data here must be a tree", node.start_mark.line + 1)])
        on_path.add(key)
        stack.append((node, True))
        stack.extend((child, False) for child in _children(node) if id(child) not in size)


def parse_yaml(text: str, source: Path | str = "<string>") -> YamlDocument:
    """Parse YAML text; see :func:`load_yaml`."""
    try:
        _check_depth(text, source)
        node = yaml.compose(text, Loader=_LOADER)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else None
        raise InputFileError(source, [Problem("", f"is not valid YAML: {exc.problem or exc.context}", line)]) from None
    except yaml.YAMLError as exc:
        raise InputFileError(source, [Problem("", f"is not valid YAML: {exc}")]) from None
    lines: dict[str, int] = {}
    if node is not None:
        _check_expansion(node, source)
    data = None if node is None else _Walk(str(source)).convert(node, "", lines)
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
        return f"{message.lower()}; got {given!r:.80}"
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
