"""The JSON Schema (draft 2020-12) of tree files, generated from the code.

Built from the node-kind table (:mod:`himos_skills.tree.spec`), every registered skill's
``Config`` model and contract parameters, every registered selector's ``Config`` and the
condition library, so an editor's completion and checks cannot drift from what the loader
accepts (Nav2 #2100). ``himos tree schema --out trees/schema.json`` writes it; point a YAML
language server at it with ``# yaml-language-server: $schema=schema.json``.

The loader checks more than the schema can say (include files exist, no cycles, unique
names across included files); the schema catches the typos while you type.
"""

from __future__ import annotations

import json
from typing import Any

from pydantic import BaseModel

from himos_skills.skills.contract import Parameter
from himos_skills.tree import registry
from himos_skills.tree.loader import condition_parameters, known_conditions
from himos_skills.tree.spec import ACTION_KINDS, NODE_KINDS, TOP_LEVEL, Key, MapSettings

SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"
MODULE_CLASS = r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$"  # a plug-in named by module:Class


def _model_schema(model: type[BaseModel], prefix: str, defs: dict[str, Any]) -> dict[str, Any]:
    """A pydantic model's schema with its ``$defs`` hoisted into ours under unique names."""
    schema = model.model_json_schema(ref_template=f"#/$defs/{prefix}.{{model}}")
    for name, definition in schema.pop("$defs", {}).items():
        defs[f"{prefix}.{name}"] = definition
    schema.pop("title", None)
    return schema


def _key_schema(key: Key) -> dict[str, Any]:
    kinds: dict[str, dict[str, Any]] = {
        "string": {"type": "string"},
        "boolean": {"type": "boolean"},
        "integer": {"type": "integer"},
        "mapping": {"type": "object"},
        "node": {"$ref": "#/$defs/node"},
        "nodes": {"type": "array", "items": {"$ref": "#/$defs/node"}, "minItems": 1},
        "choice": {"enum": list(key.choices)},
        "actions": {"$ref": "#/$defs/actions"},
    }
    schema = {**kinds[key.kind], "description": key.description}
    if key.minimum is not None:
        schema["minimum"] = key.minimum
    if not key.required and key.kind not in ("node", "nodes", "actions"):
        schema["default"] = key.default
    if key.name == "name":
        schema["type"] = ["string", "null"]
    return schema


def _object(keys: tuple[Key, ...]) -> dict[str, Any]:
    return {
        "type": "object",
        "properties": {k.name: _key_schema(k) for k in keys},
        "required": [k.name for k in keys if k.required],
        "additionalProperties": False,
    }


def _named(field: str, name: str, then: dict[str, Any]) -> dict[str, Any]:
    """``if field == name then ...``: per-plugin constraints on a shared node shape."""
    return {"if": {"properties": {field: {"const": name}}, "required": [field]}, "then": then}


def _skill_rules(defs: dict[str, Any]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Per registered skill: the rules for a ``skill`` leaf and for an action entry."""
    leaf_rules, action_rules = [], []
    for name, cls in sorted(registry.known_skills().items()):
        config = _model_schema(cls.Config, f"skill.{name}", defs)
        defs[f"skill.{name}.config"] = config
        defs[f"skill.{name}.args"] = cls.contract.json_schema()
        then: dict[str, Any] = {"properties": {"config": {"$ref": f"#/$defs/skill.{name}.config"}, "args": {"$ref": f"#/$defs/skill.{name}.args"}}}
        if any(p.required for p in cls.contract.parameters):
            then["required"] = ["args"]
        leaf_rules.append(_named("skill", name, then))
        flat = {"skill": {"const": name}, **config.get("properties", {})}
        action_rules.append(_named("skill", name, {"properties": flat, "additionalProperties": False}))
    return leaf_rules, action_rules


def _skill_name() -> dict[str, Any]:
    return {"anyOf": [{"enum": sorted(registry.known_skills())}, {"type": "string", "pattern": MODULE_CLASS}], "description": "a registered skill or module:Class"}


def _actions(action_rules: list[dict[str, Any]]) -> dict[str, Any]:
    entry = {
        "anyOf": [
            {"type": "null", "description": "no skill: the ablation"},
            _skill_name(),
            {"type": "object", "properties": {"skill": _skill_name()}, "required": ["skill"], "allOf": action_rules},
        ]
    }
    return {
        "type": "object",
        "description": "which skill serves each kind of high-level action",
        "properties": {kind: entry for kind in ACTION_KINDS},
        "additionalProperties": False,
        "minProperties": 1,
    }


def _condition_rule(name: str, parameters: tuple[Parameter, ...]) -> dict[str, Any]:
    args = {"type": "object", "properties": {p.name: p.json_schema() for p in parameters}, "required": [p.name for p in parameters if p.required], "additionalProperties": False}
    then: dict[str, Any] = {"properties": {"args": args}}
    if any(p.required for p in parameters):
        then["required"] = ["args"]
    return _named("condition", name, then)


def _node_body(kind: str, defs: dict[str, Any], leaf_rules: list[dict[str, Any]]) -> dict[str, Any]:
    spec = NODE_KINDS[kind]
    body = _object(spec.keys)
    if kind == "skill":
        body["properties"]["skill"] = _skill_name()
        body["allOf"] = leaf_rules
    elif kind == "condition":
        conditions = known_conditions()
        body["properties"]["condition"] = {"enum": sorted(conditions), "description": "a condition name"}
        body["allOf"] = [_condition_rule(name, condition_parameters(c)) for name, c in sorted(conditions.items())]
    elif kind == "selector_node":
        rules = []
        for name, cls in sorted(registry.known_selectors().items()):
            defs[f"selector.{name}.config"] = _model_schema(cls.Config, f"selector.{name}", defs)
            rules.append(_named("backend", name, {"properties": {"config": {"$ref": f"#/$defs/selector.{name}.config"}}}))
        body["properties"]["backend"] = {"anyOf": [{"enum": sorted(registry.known_selectors())}, {"type": "string", "pattern": MODULE_CLASS}], "description": "a registered selector or module:Class"}
        body["allOf"] = rules
    elif kind == "include":
        return {"anyOf": [{"type": "string", "description": "the tree file, relative to this one"}, body]}
    elif kind == "episode_done":
        return {"anyOf": [{"type": "null"}, body]}
    return body


def tree_json_schema() -> dict[str, Any]:
    """The schema of a tree file, from the registered skills, selectors and node kinds."""
    defs: dict[str, Any] = {}
    leaf_rules, action_rules = _skill_rules(defs)
    defs["actions"] = _actions(action_rules)
    defs["node"] = {
        "description": "a node: a mapping with exactly one key, its kind",
        "oneOf": [
            {"type": "object", "properties": {kind: _node_body(kind, defs, leaf_rules)}, "required": [kind], "additionalProperties": False, "description": spec.description}
            for kind, spec in NODE_KINDS.items()
        ],
    }
    top = _object(TOP_LEVEL)
    top["properties"]["map"] = {**_model_schema(MapSettings, "map", defs), "description": top["properties"]["map"]["description"]}
    return {"$schema": SCHEMA_DIALECT, "$id": "https://himos-skills/tree.schema.json", "title": "himos-skills tree file", **top, "$defs": defs}


def schema_text() -> str:
    return json.dumps(tree_json_schema(), indent=2, sort_keys=False, default=str) + "\n"
