"""Load a YAML tree file into a runnable :class:`~himos_skills.tree.skill_tree.SkillTree`.

Everything is checked at load, not when a node first ticks (BT.CPP #563, SkiROS2 #91): node
kinds and their keys (:mod:`himos_skills.tree.spec`), skill and selector names, their
configuration against their pydantic ``Config``, call arguments against the skill's
contract, condition names, includes and their cycles, unique node names. Loading runs in two
passes, parse then build, so *every* problem of every included file is collected and
reported together with its file, line and dotted key, before any py_trees object exists.

Usage::

    tree = load_tree("trees/greedy.yaml")
    tree = load_tree("trees/greedy.yaml", backend="sgolam")        # swap the selector
    tree = load_tree("trees/greedy.yaml", {"root.selector_node.config.retries": 0})
"""

from __future__ import annotations

import itertools
import os
import string
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

import py_trees
from pydantic import BaseModel, ValidationError

from himos_skills.errors import HimosError, InputFileError, Problem
from himos_skills.io.yaml_source import YamlDocument, load_yaml
from himos_skills.paths import TREES_DIR
from himos_skills.selectors.actions import ActionSet
from himos_skills.selectors.backend import SelectorBackend
from himos_skills.skills import conditions as condition_library
from himos_skills.skills.builtin.navigate_to_instance import SLOT
from himos_skills.skills.contract import Condition, Parameter, SkillArgumentError
from himos_skills.skills.skill import Skill
from himos_skills.tree import registry
from himos_skills.tree.behaviours import ConditionLeaf, EpisodeDone, SelectorNode, SkillLeaf, TreeRuntime
from himos_skills.tree.decorators import StepTimeout
from himos_skills.tree.skill_tree import SkillTree
from himos_skills.tree.spec import ACTION_ARGUMENTS, ACTION_KINDS, NODE_KINDS, TOP_LEVEL, Key, MapSettings

# the arguments a condition may take, by the placeholder its description uses ("{slot}")
CONDITION_PARAMETERS: dict[str, Parameter] = {SLOT.name: SLOT}
# a tree file may come from anyone: bounds on what one load reads and builds (docs/trees.md)
MAX_INCLUDES = 64  # include nodes read in one load, all files together (a fan-out of includes grows exponentially)
MAX_TREE_DEPTH = 48  # nodes from the root to the deepest leaf, across included files


class TreeFileError(InputFileError):
    """Problems in a tree file *and the files it includes*: each names its own file and line.

    Listed file by file (in the order the files were read), by line within a file.
    """

    def __init__(self, source: Path, located: list[tuple[str, Problem]]) -> None:
        files = list(dict.fromkeys(where for where, _ in located))
        located = sorted(located, key=lambda item: (files.index(item[0]), item[1].line or 0))
        super().__init__(source, [problem for _, problem in located])
        self.located = located
        self.args = ("\n".join(problem.render(where) for where, problem in located),)


# ----------------------------------------------------------------- catalogues
def known_conditions() -> dict[str, Condition]:
    """The conditions a ``condition`` node may name: the contract library's by name, then
    those plug-ins register (entry-point group ``himos_skills.conditions``) by entry-point
    name; a plug-in cannot replace a built-in one."""
    found = {c.name: c for c in vars(condition_library).values() if isinstance(c, Condition)}
    for name, condition in registry.plugin_conditions().items():
        found.setdefault(name, condition)
    return found


def condition_parameters(condition: Condition) -> tuple[Parameter, ...]:
    """A condition's arguments: the placeholders of its description (``{slot}``)."""
    names = [f for _, f, _, _ in string.Formatter().parse(condition.description) if f]
    return tuple(CONDITION_PARAMETERS.get(n, Parameter(n, str, n)) for n in dict.fromkeys(names))


def resolve_tree_path(name_or_path: str | Path) -> Path:
    """A tree file path, or the name of a shipped tree (``greedy`` -> ``trees/greedy.yaml``)."""
    path = Path(name_or_path)
    if path.exists() or path.suffix in (".yaml", ".yml"):
        return path
    shipped = TREES_DIR / f"{name_or_path}.yaml"
    return shipped if shipped.exists() else path


# ----------------------------------------------------------------- parse pass
@dataclass
class _Node:
    """A validated node before it becomes a py_trees behaviour."""

    kind: str
    name: str | None
    values: dict[str, Any]
    doc: YamlDocument
    key: str
    name_at: tuple[YamlDocument, str]  # where the name is written (an include may rename)
    children: list["_Node"] = field(default_factory=list)
    resolved: dict[str, Any] = field(default_factory=dict)  # skill, args, condition, backend, actions

    def walk(self) -> Iterator["_Node"]:
        yield self
        for child in self.children:
            yield from child.walk()


@dataclass
class _File:
    """The top level of one tree file."""

    name: str | None
    mode: str
    blackboard: dict[str, Any]
    root: _Node | None
    map: dict[str, Any] = field(default_factory=dict)  # its map settings, checked against MapSettings
    accounting: str = "strict"  # how its episodes count steps (the top file's; an included file's is ignored, as its mode)


@dataclass
class _Load:
    """State of one load: problems of every file, and what the caller overrides."""

    backend: str | None = None
    instantiate: bool = True  # False for `himos tree check`: classes are checked, never built
    problems: list[tuple[str, Problem]] = field(default_factory=list)
    blackboards: list[dict[str, Any]] = field(default_factory=list)  # of included files
    maps: list[dict[str, Any]] = field(default_factory=list)  # map settings of included files
    includes: int = 0
    depth: int = 0

    def add(self, doc: YamlDocument, key: str, message: str) -> None:
        self.problems.append((str(doc.source), Problem(key, message, doc.line_of(key))))


def _join(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def _type_problem(key: Key, value: Any) -> str | None:
    """What is wrong with a value for ``key`` (None: nothing)."""
    if key.kind == "string" and not isinstance(value, str):
        return f"must be a string; got {value!r}"
    if key.kind == "boolean" and not isinstance(value, bool):
        return f"must be true or false; got {value!r}"
    if key.kind == "integer":
        if not isinstance(value, int) or isinstance(value, bool):
            return f"must be an integer; got {value!r}"
        if key.minimum is not None and value < key.minimum:
            return f"must be at least {key.minimum}; got {value}"
    if key.kind in ("mapping", "actions") and not isinstance(value, dict):
        return f"must be a mapping (key: value); got {value!r}"
    if key.kind == "nodes" and not isinstance(value, list):
        return f"must be a list of nodes; got {value!r}"
    if key.kind == "node" and not isinstance(value, dict):
        return f"must be a node (a mapping with one key, its kind: {', '.join(NODE_KINDS)}); got {value!r}"
    if key.kind == "choice" and value not in key.choices:
        return f"must be one of {', '.join(key.choices)}; got {value!r}"
    return None


def _check_keys(doc: YamlDocument, prefix: str, data: dict[str, Any], keys: tuple[Key, ...], what: str, load: _Load) -> dict[str, Any]:
    """The values of ``keys`` in ``data`` with defaults filled in; problems for the rest."""
    known = {k.name: k for k in keys}
    for name in data:
        if name not in known:
            load.add(doc, _join(prefix, name), f"is not a key of {what}; known: {', '.join(known)}")
    values: dict[str, Any] = {}
    for key in keys:
        if key.name not in data:
            if key.required:
                load.add(doc, _join(prefix, key.name), f"is required in {what} ({key.description})")
            else:
                values[key.name] = key.default
            continue
        problem = _type_problem(key, data[key.name])
        if problem is None or (data[key.name] is None and key.default is None):
            values[key.name] = data[key.name]
        else:
            load.add(doc, _join(prefix, key.name), problem)
    return values


def _type_name(annotation: Any) -> str:
    if get_origin(annotation) is Literal:
        return " or ".join(repr(v) for v in get_args(annotation))
    if isinstance(annotation, type):
        return annotation.__name__
    return str(annotation).replace("typing.", "")


def _validate_model(doc: YamlDocument, prefix: str, model: type[BaseModel], data: dict[str, Any], what: str, load: _Load) -> BaseModel | None:
    """Check configuration keys against a pydantic model, one located problem per error; the
    validated configuration, or None."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        for error in exc.errors():
            loc = [str(p) for p in error["loc"]]
            info = model.model_fields.get(loc[0]) if loc else None
            if error["type"] == "extra_forbidden":
                message = f"is not a configuration key of {what}; known: {', '.join(model.model_fields) or '(none)'}"
            elif error["type"] == "missing":
                expected = f" (expected {_type_name(info.annotation)})" if info is not None else ""
                message = f"is required by {what}{expected}"
            else:  # pydantic's message names the expected type or values
                message = f"{error['msg'][0].lower()}{error['msg'][1:]}; got {error.get('input')!r}"
            load.add(doc, _join(prefix, ".".join(loc)), message)
        return None


def _resolve_class(doc: YamlDocument, key: str, name: str, lookup: Callable[[str], type], base: type, load: _Load) -> type | None:
    try:
        cls = lookup(name)
    except HimosError as exc:
        load.add(doc, key, str(exc))
        return None
    if not (isinstance(cls, type) and issubclass(cls, base)):
        load.add(doc, key, f"'{name}' is not a {base.__name__} subclass")
        return None
    return cls


def _construct(doc: YamlDocument, key: str, cls: type, config: dict[str, Any], validated: BaseModel, load: _Load) -> Any:
    """Build a skill or backend (in a check: run its ``check`` on the validated configuration
    and give the class back, building nothing); a plug-in's own error becomes a problem."""
    try:
        if not load.instantiate:
            cls.check(validated)
            return cls
        return cls(**config)
    except HimosError as exc:
        load.add(doc, key, str(exc))
    except Exception as exc:  # noqa: BLE001 - a plug-in's constructor may raise anything
        what = f"{cls.__name__}.check" if not load.instantiate else f"{cls.__name__}(**config)"
        load.add(doc, key, f"{what} failed: {type(exc).__name__}: {exc}")
    return None


def _make_skill(doc: YamlDocument, name_key: str, config_key: str, name: str, config: dict[str, Any], load: _Load) -> Skill | None:
    cls = _resolve_class(doc, name_key, name, registry.skill_class, Skill, load)
    validated = None if cls is None else _validate_model(doc, config_key, cls.Config, config, f"skill '{cls.name or name}'", load)
    if cls is None or validated is None:
        return None
    return _construct(doc, config_key, cls, config, validated, load)


def _bind(doc: YamlDocument, prefix: str, parameters: tuple[Parameter, ...], args: dict[str, Any], what: str, load: _Load) -> dict[str, Any] | None:
    """Bind arguments against contract parameters, reporting each bad one at its own key."""
    known = {p.name: p for p in parameters}
    ok = True
    for name in args:
        if name not in known:
            load.add(doc, _join(prefix, name), f"is not an argument of {what}; known: {', '.join(known) or '(none)'}")
            ok = False
    bound: dict[str, Any] = {}
    for parameter in parameters:
        if parameter.name in args:
            try:
                bound[parameter.name] = parameter.coerce(args[parameter.name], what)
            except SkillArgumentError as exc:
                load.add(doc, _join(prefix, parameter.name), str(exc).split(": ", 1)[-1])
                ok = False
        elif parameter.required:
            load.add(doc, _join(prefix, parameter.name), f"is a required argument of {what} ({parameter.description})")
            ok = False
        else:
            bound[parameter.name] = parameter.default
    return bound if ok else None


def _resolve_skill_leaf(node: _Node, load: _Load) -> None:
    doc, key, values = node.doc, node.key, node.values
    cls = _resolve_class(doc, f"{key}.skill", values["skill"], registry.skill_class, Skill, load)
    if cls is None:
        return
    what = f"skill '{cls.name or values['skill']}'"
    validated = _validate_model(doc, f"{key}.config", cls.Config, values["config"], what, load)
    args = _bind(doc, f"{key}.args", cls.contract.parameters, values["args"], what, load)  # checked even if the config is bad
    skill = _construct(doc, f"{key}.config", cls, values["config"], validated, load) if validated is not None else None
    node.resolved = {"skill": skill, "args": args}


def _resolve_condition(node: _Node, load: _Load) -> None:
    try:
        conditions = known_conditions()
    except HimosError as exc:  # a broken plug-in
        load.add(node.doc, f"{node.key}.condition", str(exc))
        return
    name = node.values["condition"]
    if name not in conditions:
        load.add(node.doc, f"{node.key}.condition", f"unknown condition '{name}'; known: {', '.join(sorted(conditions))}")
        return
    condition = conditions[name]
    args = _bind(node.doc, f"{node.key}.args", condition_parameters(condition), node.values["args"], f"condition '{name}'", load)
    node.resolved = {"condition": condition, "args": args}


def _serves(doc: YamlDocument, key: str, kind: str, skill: Skill, load: _Load) -> bool:
    """Whether a skill accepts exactly what the selector node calls it with for this action."""
    supplied = ACTION_ARGUMENTS[kind]
    parameters = {p.name: p for p in skill.contract.parameters}
    missing = [p for p in parameters.values() if p.required and p.name not in supplied]
    absent = [n for n in supplied if n not in parameters or parameters[n].type is not int]
    if not missing and not absent:
        return True
    calls = ", ".join(f"{n}=<int>" for n in supplied) or "no arguments"
    takes = ", ".join(f"{p.name}: {p.type.__name__}" for p in parameters.values()) or "none"
    load.add(doc, key, f"skill '{skill.name}' cannot serve '{kind}': the selector node calls it with {calls}; its parameters: {takes}")
    return False


def _parse_actions(doc: YamlDocument, key: str, data: dict[str, Any], load: _Load) -> ActionSet:
    for name in data:
        if name not in ACTION_KINDS:
            load.add(doc, _join(key, name), f"is not a kind of high-level action; known: {', '.join(ACTION_KINDS)}")
    given = [kind for kind in ACTION_KINDS if data.get(kind) is not None]
    if not given:
        load.add(doc, key, f"a selector node needs at least one action; give one or more of {', '.join(ACTION_KINDS)}")
    skills: dict[str, Skill] = {}
    for kind in given:
        entry, entry_key = data[kind], _join(key, kind)
        if isinstance(entry, str):
            name, name_key, config = entry, entry_key, {}
        elif isinstance(entry, dict) and isinstance(entry.get("skill"), str):
            name, name_key, config = entry["skill"], f"{entry_key}.skill", {k: v for k, v in entry.items() if k != "skill"}
        else:
            load.add(doc, entry_key, "must name its skill: 'skill: NAME' plus the skill's configuration keys, or just NAME")
            continue
        skill = _make_skill(doc, name_key, entry_key, name, config, load)
        if skill is not None and _serves(doc, entry_key, kind, skill, load):
            skills[kind] = skill
    return ActionSet(**skills)


def _resolve_selector_node(node: _Node, load: _Load) -> None:
    name, config = node.values["backend"], node.values["config"]
    if load.backend is not None and load.backend != name:
        name, config = load.backend, {}  # the file's keys belong to the backend it named
    cls = _resolve_class(node.doc, f"{node.key}.backend", name, registry.selector_class, SelectorBackend, load)
    backend = None
    validated = None if cls is None else _validate_model(node.doc, f"{node.key}.config", cls.Config, config, f"selector '{cls.name or name}'", load)
    if cls is not None and validated is not None:
        backend = _construct(node.doc, f"{node.key}.config", cls, config, validated, load)
    node.resolved = {"backend": backend, "actions": _parse_actions(node.doc, f"{node.key}.actions", node.values["actions"], load)}


def _check_parallel(node: _Node, load: _Load) -> None:
    """``synchronise`` written beside ``success_on_one`` would be silently ignored by py_trees."""
    if node.values["policy"] == "success_on_one" and f"{node.key}.synchronise" in node.doc.lines:
        load.add(node.doc, f"{node.key}.synchronise", "applies to policy success_on_all only; remove it")


_RESOLVERS: dict[str, Callable[[_Node, _Load], None]] = {
    "skill": _resolve_skill_leaf,
    "condition": _resolve_condition,
    "selector_node": _resolve_selector_node,
    "parallel": _check_parallel,
}


def _parse_node(doc: YamlDocument, key: str, data: Any, chain: list[Path], load: _Load) -> _Node | None:
    if load.depth >= MAX_TREE_DEPTH:
        load.add(doc, key, f"the tree nests more than {MAX_TREE_DEPTH} nodes deep (included files counted); flatten it")
        return None
    load.depth += 1
    try:
        return _parse_node_body(doc, key, data, chain, load)
    finally:
        load.depth -= 1


def _parse_node_body(doc: YamlDocument, key: str, data: Any, chain: list[Path], load: _Load) -> _Node | None:
    if not isinstance(data, dict) or len(data) != 1:
        if isinstance(data, dict) and data:
            message = f"a node has exactly one key, its kind; got {len(data)}: {', '.join(data)}"
        else:
            message = f"must be a node: a mapping with one key, its kind ({', '.join(NODE_KINDS)}); got {data!r}"
        load.add(doc, key, message)
        return None
    ((kind, body),) = data.items()
    node_key = _join(key, kind)
    if kind not in NODE_KINDS:
        load.add(doc, node_key, f"unknown node kind '{kind}'; known: {', '.join(NODE_KINDS)}")
        return None
    if kind == "include":
        return _parse_include(doc, node_key, body, chain, load)
    body = {} if body is None else body
    if not isinstance(body, dict):
        load.add(doc, node_key, f"the keys of a {kind} node must be a mapping; got {body!r}")
        return None
    values = _check_keys(doc, node_key, body, NODE_KINDS[kind].keys, f"a {kind} node", load)
    node = _Node(kind, values.get("name"), values, doc, node_key, (doc, f"{node_key}.name"))
    if "child" in values:
        child = _parse_node(doc, f"{node_key}.child", values["child"], chain, load)
        node.children = [child] if child is not None else []
    if "children" in values:
        if not values["children"]:
            load.add(doc, f"{node_key}.children", f"a {kind} node needs at least one child")
        for i, item in enumerate(values["children"]):
            child = _parse_node(doc, f"{node_key}.children.{i}", item, chain, load)
            if child is not None:
                node.children.append(child)
    resolver = _RESOLVERS.get(kind)
    if resolver is not None and all(k.name in values for k in NODE_KINDS[kind].keys):  # a mistyped key is reported, not resolved
        resolver(node, load)
    return node


def _parse_include(doc: YamlDocument, key: str, body: Any, chain: list[Path], load: _Load) -> _Node | None:
    short = isinstance(body, str)
    values = _check_keys(doc, key, {"path": body} if short else body, NODE_KINDS["include"].keys, "an include", load) if short or isinstance(body, dict) else None
    if values is None:
        load.add(doc, key, f"must be a file path or {{path: FILE, name: NAME}}; got {body!r}")
        return None
    if "path" not in values:
        return None
    path_key = key if short else f"{key}.path"
    load.includes += 1
    if load.includes > MAX_INCLUDES:
        if load.includes == MAX_INCLUDES + 1:  # once, not once per include left
            load.add(doc, path_key, f"more than {MAX_INCLUDES} includes in one tree (all files together); is an include fanning out?")
        return None
    base = Path(doc.source).parent
    target = Path(os.path.normpath(base / values["path"]))
    resolved = target.resolve()
    if resolved in chain:
        shown = " -> ".join(os.path.relpath(p) for p in [*chain, resolved])
        load.add(doc, path_key, f"include cycle: {shown}")
        return None
    if not target.is_file():
        load.add(doc, path_key, f"file not found: {resolved} ('{values['path']}' relative to {base.resolve()})")
        return None
    try:
        included = load_yaml(target)
    except InputFileError as exc:
        load.problems += [(str(exc.source), p) for p in exc.problems]
        return None
    top = _parse_file(included, [*chain, resolved], load)
    if top.root is not None and values.get("name") is not None:
        top.root.name, top.root.name_at = values["name"], (doc, f"{key}.name")
    load.blackboards.append(top.blackboard)
    load.maps.append(top.map)
    return top.root


def _parse_file(doc: YamlDocument, chain: list[Path], load: _Load) -> _File:
    if not isinstance(doc.data, dict):
        load.add(doc, "", f"a tree file is a mapping with the keys {', '.join(k.name for k in TOP_LEVEL)}")
        return _File(None, "eval", {}, None)
    values = _check_keys(doc, "", doc.data, TOP_LEVEL, "a tree file", load)
    settings = values.get("map", {})
    if _validate_model(doc, "map", MapSettings, settings, "a tree's map settings", load) is None:
        settings = {}  # reported; the rest of the file is still checked
    root = _parse_node(doc, "root", values["root"], chain, load) if "root" in values else None
    return _File(values.get("tree"), values.get("mode", "eval"), values.get("blackboard", {}), root, settings, values.get("accounting", "strict"))


def _assign_names(root: _Node, load: _Load) -> None:
    """Unique names: explicit ones are checked, the rest get kind (or skill) + counter."""
    taken: dict[str, _Node] = {}
    nodes = list(root.walk())
    for node in nodes:
        if node.name is None:
            continue
        if node.name in taken:
            other_doc, other_key = taken[node.name].name_at
            where = f"{other_doc.source}:{other_doc.line_of(other_key)}"
            doc, key = node.name_at
            load.add(doc, key, f"node name '{node.name}' is already used at {where}; names must be unique in the whole tree")
        else:
            taken[node.name] = node
    counters: Counter[str] = Counter()
    for node in nodes:
        if node.name is None:
            resolved = node.resolved.get("skill") or node.resolved.get("condition")
            base = resolved.name if resolved is not None else node.kind
            while node.name is None or node.name in taken:
                counters[base] += 1
                node.name = f"{base}_{counters[base]}"
            taken[node.name] = node


def _apply_overrides(doc: YamlDocument, overrides: dict[str, Any], load: _Load) -> None:
    """Replace values at dotted key paths (``root.selector_node.backend``) before validation."""
    for dotted, value in overrides.items():
        parts = dotted.split(".")
        target: Any = doc.data
        for i, part in enumerate(parts):
            last = i == len(parts) - 1
            if isinstance(target, dict):
                if last:
                    target[part] = value
                else:
                    target = target.setdefault(part, {})
            elif isinstance(target, list) and part.isdigit() and int(part) < len(target):
                if last:
                    target[int(part)] = value
                else:
                    target = target[int(part)]
            else:
                load.add(doc, ".".join(parts[:i]), f"override '{dotted}': '{'.'.join(parts[:i]) or '(top level)'}' holds no key '{part}'")
                break


# ----------------------------------------------------------------- build pass
def _composite(cls: type) -> Callable[[_Node, list, TreeRuntime, Iterator[int]], py_trees.behaviour.Behaviour]:
    return lambda n, children, rt, seeds: cls(name=n.name, memory=n.values["memory"], children=children)


def _decorator(cls: type, *arguments: str) -> Callable[[_Node, list, TreeRuntime, Iterator[int]], py_trees.behaviour.Behaviour]:
    return lambda n, children, rt, seeds: cls(n.name, children[0], *(n.values[a] for a in arguments))


def _parallel(n: _Node, children: list, rt: TreeRuntime, seeds: Iterator[int]) -> py_trees.behaviour.Behaviour:
    policy = py_trees.common.ParallelPolicy
    chosen = policy.SuccessOnAll(synchronise=n.values["synchronise"]) if n.values["policy"] == "success_on_all" else policy.SuccessOnOne()
    return py_trees.composites.Parallel(name=n.name, policy=chosen, children=children)


_BUILDERS: dict[str, Callable[[_Node, list, TreeRuntime, Iterator[int]], py_trees.behaviour.Behaviour]] = {
    "sequence": _composite(py_trees.composites.Sequence),
    "selector": _composite(py_trees.composites.Selector),
    "parallel": _parallel,
    "retry": _decorator(py_trees.decorators.Retry, "num_failures"),
    "repeat": _decorator(py_trees.decorators.Repeat, "num_success"),
    "inverter": _decorator(py_trees.decorators.Inverter),
    "timeout": _decorator(StepTimeout, "steps"),
    "failure_is_success": _decorator(py_trees.decorators.FailureIsSuccess),
    "success_is_failure": _decorator(py_trees.decorators.SuccessIsFailure),
    "skill": lambda n, children, rt, seeds: SkillLeaf(n.name, n.resolved["skill"], n.resolved["args"], rt),
    "condition": lambda n, children, rt, seeds: ConditionLeaf(n.name, n.resolved["condition"], n.resolved["args"], rt),
    "episode_done": lambda n, children, rt, seeds: EpisodeDone(n.name, rt),
    # each decision node of a tree draws from its own seeded generator
    "selector_node": lambda n, children, rt, seeds: SelectorNode(n.name, n.resolved["backend"], n.resolved["actions"], rt, seed_offset=next(seeds)),
}


def _build(node: _Node, runtime: TreeRuntime, seeds: Iterator[int]) -> py_trees.behaviour.Behaviour:
    children = [_build(child, runtime, seeds) for child in node.children]
    return _BUILDERS[node.kind](node, children, runtime, seeds)


@dataclass(frozen=True)
class TreeSummary:
    """What ``himos tree check`` reports of a valid tree, found without building it."""

    name: str
    mode: str
    nodes: int
    backends: tuple[str, ...]
    skills: tuple[str, ...]
    accounting: str = "strict"  # its accounting: key (docs/task.md)


def _parse_top(path: Path, overrides: dict[str, Any] | None, load: _Load) -> _File:
    """Both passes' shared start: read, override, parse, name; raise every problem at once."""
    doc = load_yaml(path)
    if overrides:
        _apply_overrides(doc, overrides, load)
    top = _parse_file(doc, [path.resolve()], load)
    if top.root is not None:
        _assign_names(top.root, load)
    if load.problems or top.root is None or top.name is None:
        raise TreeFileError(path, load.problems)
    return top


def check_tree(path: str | Path, overrides: dict[str, Any] | None = None, *, backend: str | None = None) -> TreeSummary:
    """Validate a tree file as :func:`load_tree` does, without building anything: no skill,
    backend or policy is instantiated; each class's ``check`` hook looks at what its
    configuration names. Raises :class:`TreeFileError` with every problem."""
    path = Path(path)
    load = _Load(backend=backend, instantiate=False)
    top = _parse_top(path, overrides, load)
    assert top.root is not None and top.name is not None
    nodes = list(top.root.walk())
    backends = tuple(n.resolved["backend"].name or n.resolved["backend"].__name__ for n in nodes if n.kind == "selector_node")
    skills: set[str] = set()
    for n in nodes:
        if n.kind == "skill":
            skills.add(n.resolved["skill"].name or n.resolved["skill"].__name__)
        elif n.kind == "selector_node":
            skills.update(cls.name or cls.__name__ for cls in n.resolved["actions"].skills())
    return TreeSummary(top.name, top.mode, len(nodes), backends, tuple(sorted(skills)), top.accounting)


def load_tree(path: str | Path, overrides: dict[str, Any] | None = None, *, backend: str | None = None) -> SkillTree:
    """Load, validate and build a tree file; every problem is reported at once.

    ``overrides`` replaces values at dotted key paths of the top file before validation
    (``{"root.selector_node.backend": "sgolam"}``); ``backend`` replaces the backend of every
    selector node, included files too, dropping the ``config`` written for the old one.
    Raises :class:`TreeFileError` (an :class:`~himos_skills.errors.InputFileError`) naming
    file, line and key of each problem.
    """
    path = Path(path)
    load = _Load(backend=backend)
    top = _parse_top(path, overrides, load)
    assert top.root is not None and top.name is not None
    blackboard: dict[str, Any] = {}
    for layer in [*load.blackboards, top.blackboard]:  # the including file wins
        blackboard.update(layer)
    settings: dict[str, Any] = {}
    for layer in [*load.maps, top.map]:  # as the blackboard: key by key, the including file wins
        settings.update(layer)
    runtime = TreeRuntime(top.name)
    root = _build(top.root, runtime, itertools.count())
    map_config = MapSettings.model_validate(settings).map_config()
    return SkillTree(
        name=top.name, root=root, runtime=runtime, source=path, blackboard=blackboard, mode=top.mode, map_config=map_config, accounting=top.accounting  # type: ignore[arg-type]
    )
