"""The tree JSON Schema: valid draft 2020-12, generated from the registered code, accepts
every shipped tree and rejects the typos the loader rejects."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from himos_skills.paths import TREES_DIR
from himos_skills.tree import registry
from himos_skills.tree.schema import SCHEMA_DIALECT, tree_json_schema
from himos_skills.tree.spec import NODE_KINDS

SHIPPED = sorted(TREES_DIR.rglob("*.yaml"))


@pytest.fixture(scope="module")
def validator():
    jsonschema = pytest.importorskip("jsonschema")  # optional: the other tests run without it
    schema = tree_json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def errors(validator, data) -> list[str]:
    return [e.message for e in validator.iter_errors(data)]


def test_schema_is_generated_from_the_registered_code() -> None:
    schema = tree_json_schema()
    assert schema["$schema"] == SCHEMA_DIALECT
    defs = schema["$defs"]
    for name, cls in registry.known_skills().items():
        config = defs[f"skill.{name}.config"]
        assert set(config.get("properties", {})) == set(cls.Config.model_fields)
        assert set(defs[f"skill.{name}.args"]["properties"]) == {p.name for p in cls.contract.parameters}
    for name, cls in registry.known_selectors().items():
        assert set(defs[f"selector.{name}.config"].get("properties", {})) == set(cls.Config.model_fields)
    assert [next(iter(alt["properties"])) for alt in defs["node"]["oneOf"]] == list(NODE_KINDS)


@pytest.mark.parametrize("path", SHIPPED, ids=[str(p.relative_to(TREES_DIR)) for p in SHIPPED])
def test_every_shipped_tree_validates(validator, path: Path) -> None:
    assert errors(validator, yaml.safe_load(path.read_text())) == []


def test_schema_rejects_what_the_loader_rejects(validator) -> None:
    good = yaml.safe_load((TREES_DIR / "greedy.yaml").read_text())
    cases = []
    for mutate in (
        lambda d: d["root"]["selector_node"]["actions"]["navigate"].update(mdoe="drive"),  # unknown config key
        lambda d: d["root"]["selector_node"]["actions"]["frontier_exploration"].update(strategy="farthest"),
        lambda d: d["root"]["selector_node"]["config"].update(retries=-1),
        lambda d: d["root"]["selector_node"]["actions"].update(close="open_instance"),
        lambda d: d["root"]["selector_node"].update(backend="gredy"),
        lambda d: d.update(mode="test"),
        lambda d: d.update(root={"seqence": {"children": []}}),
        lambda d: d.update(root={"skill": {"skill": "navigate_to_instance", "args": {"slot": 12}}}),
        lambda d: d.update(root={"condition": {"condition": "instance_open"}}),
        lambda d: d.update(root={"retry": {"num_failures": 1}}),
        lambda d: d.update(map={"target_seen_min_cells": 0}),
        lambda d: d.update(map={"seen_cells": 4}),
    ):
        data = copy.deepcopy(good)
        mutate(data)
        cases.append(errors(validator, data))
    assert all(cases), cases
    plugin = copy.deepcopy(good)
    plugin["root"]["selector_node"]["backend"] = "my_package.selectors:Mine"  # module:Class is allowed
    plugin["root"]["selector_node"]["config"] = {"anything": 1}
    assert errors(validator, plugin) == []
    previous_rule = copy.deepcopy(good)
    previous_rule["map"] = {"target_seen_min_cells": 4}
    assert errors(validator, previous_rule) == []
