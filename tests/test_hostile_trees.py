"""Malformed and hostile tree files: each ends in a clean error (or loads), fast, running no code.

A tree file may come from anyone. A seeded generator mutates the shipped trees by one edit
each (a value swapped for a hostile one, a key dropped or added, a kind renamed, the bytes
re-encoded or damaged, a YAML feature from the attacker's kit) and every case must end in a
:class:`HimosError` that names the file, or load; never another exception, never a hang,
and never an import of a module the user did not allow (a planted module writes a marker).
"""

from __future__ import annotations

import copy
import gzip
import os
import random
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from conftest import time_bound

from himos_skills.errors import HimosError
from himos_skills.io.yaml_source import MAX_FILE_BYTES
from himos_skills.paths import TREES_DIR
from himos_skills.tree.loader import MAX_INCLUDES, check_tree, load_tree

SEED = 17
STRUCTURAL_CASES = 240
SECONDS_PER_CASE = 5.0
PAYLOAD_MODULE = "himos_hostile_payload"
SHIPPED = sorted(p for p in TREES_DIR.glob("*.yaml") if "learned" not in p.read_text())  # built quickly (no checkpoint)
HOSTILE_VALUES: list[Any] = [
    "2", True, 20.0, "yes", float("inf"), float("nan"), -1, 0, 10**30, "", "x" * 5000, [], {}, [1, 2], {"a": 1}, None,
    "..:X", ".sub:Y", "this:Zen", "tempfile:TemporaryDirectory", "os:system", f"{PAYLOAD_MODULE}:Payload",
    "himos_skills.cli.main:main", "himos_skills.paths:os", "a b:C", "/etc/passwd", "../../../etc/passwd.zip", "cuda:7",
]  # fmt: skip


@pytest.fixture()
def planted(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A module on sys.path that writes a marker when imported: no tree may make that happen."""
    marker = tmp_path / "payload_ran"
    (tmp_path / f"{PAYLOAD_MODULE}.py").write_text(f"open({str(marker)!r}, 'w').write('ran')\nclass Payload:\n    pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("HIMOS_ALLOWED_MODULES", "")
    return marker


def _paths(data: Any, prefix: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    yield prefix
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _paths(value, (*prefix, key))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield from _paths(value, (*prefix, i))


def _mutate(rng: random.Random, data: Any) -> tuple[str, Any]:
    """One edit at a random place: what was done, and the new data."""
    data = copy.deepcopy(data)
    path = rng.choice([p for p in _paths(data) if p])
    parent = data
    for part in path[:-1]:
        parent = parent[part]
    last = path[-1]
    action = rng.choice(["value", "value", "value", "drop", "extra", "rename"])
    if action == "value":
        value = rng.choice(HOSTILE_VALUES)
        parent[last] = value
        return f"{'.'.join(map(str, path))} = {value!r:.40}", data
    if action == "drop" and isinstance(parent, dict):
        del parent[last]
        return f"drop {'.'.join(map(str, path))}", data
    if action == "extra" and isinstance(parent, dict):
        parent[rng.choice(["extra", "config", "policy", "<<", "name", "child"])] = rng.choice(HOSTILE_VALUES)
        return f"add a key beside {'.'.join(map(str, path))}", data
    if isinstance(parent, dict):  # rename the key (a node kind, a config key)
        parent[rng.choice(["sequnce", "include", "selector_node", "retry", "skill", "condition"])] = parent.pop(last)
        return f"rename {'.'.join(map(str, path))}", data
    parent[last] = rng.choice(HOSTILE_VALUES)
    return f"{'.'.join(map(str, path))} replaced", data


def _structural_cases() -> list[tuple[str, Path, bytes]]:
    rng = random.Random(SEED)
    sources = [(p, yaml.safe_load(p.read_text())) for p in SHIPPED]
    cases = []
    for i in range(STRUCTURAL_CASES):
        path, data = sources[i % len(sources)]
        what, mutated = _mutate(rng, data)
        cases.append((f"{path.name}: {what}", path, yaml.safe_dump(mutated, allow_unicode=True).encode()))
    return cases


def _byte_cases(text: str) -> list[tuple[str, bytes]]:
    rng = random.Random(SEED)
    cut = rng.randrange(len(text))
    deep = "tree: deep\nroot:\n" + "".join("  " * (i + 1) + "inverter:\n" + "  " * (i + 2) + "child:\n" for i in range(200)) + "  " * 202 + "episode_done: {}\n"
    flow_deep = "tree: deep\nroot: " + "{inverter: {child: " * 400 + "{episode_done: {}}" + "}}" * 400 + "\n"
    laughs = "tree: t\nx0: &x0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(f"x{i}: &x{i} [{', '.join([f'*x{i - 1}'] * 9)}]\n" for i in range(1, 10))
    return [
        ("latin-1", text.replace("greedy", "gréédy").encode("latin-1")),
        ("UTF-16", text.encode("utf-16")),
        ("UTF-16 without BOM", text.encode("utf-16-le")),
        ("NUL", (text[:cut] + "\x00" + text[cut:]).encode()),
        ("bell", (text[:cut] + "\x07" + text[cut:]).encode()),
        ("escape", (text[:cut] + "\x1b[2J" + text[cut:]).encode()),
        ("gzip", gzip.compress(text.encode())),
        ("random bytes", bytes(rng.randrange(256) for _ in range(2000))),
        ("truncated inside a flow mapping", text[: text.find("{skill: local") + 8].encode()),
        ("empty", b""),
        ("a list", b"- a\n- b\n"),
        ("a scalar", b"42\n"),
        ("include tag", text.replace("tree: ", "tree: !include ").encode()),
        ("python name tag", text.replace("tree: ", "tree: !!python/name:os.system ").encode()),
        ("python object tag", b"tree: t\nroot: !!python/object/apply:os.system [touch /tmp/himos_pwned]\n"),
        ("int tag", b"tree: t\nroot:\n  retry:\n    num_failures: !!int abc\n    child: {episode_done: {}}\n"),
        ("bool tag", b"tree: t\nroot:\n  sequence:\n    memory: !!bool maybe\n    children: [{episode_done: {}}]\n"),
        ("binary tag", b"tree: !!binary aGVsbG8=\nroot: {episode_done: {}}\n"),
        ("set tag", b"tree: t\nroot: !!set {a, b}\n"),
        ("self alias", b"tree: t\nroot: &r\n  inverter:\n    child: *r\n"),
        ("self alias in a list", b"tree: t\nroot:\n  sequence:\n    children: &c [*c]\n"),
        ("billion laughs", laughs.encode()),
        ("deep block nesting", deep.encode()),
        ("deep flow nesting", flow_deep.encode()),
        ("duplicate key", b"tree: a\ntree: b\nroot: {episode_done: {}}\n"),
        ("list as key", b"tree: t\n? [a, b]\n: 1\nroot: {episode_done: {}}\n"),
        ("huge", b"tree: t\nroot: {episode_done: {}}\n" + b"# padding\n" * (MAX_FILE_BYTES // 10 + 1)),
        ("merge of a scalar", b"tree: t\nroot:\n  <<: 3\n"),
    ]


def assert_clean(path: Path, build: bool) -> str:
    """check_tree (and, where asked, load_tree) ends in a HimosError or works, within the bound."""
    outcomes = []
    for load in (check_tree, load_tree) if build else (check_tree,):
        with time_bound(SECONDS_PER_CASE):
            try:
                load(path)
                outcomes.append("ok")
            except HimosError as exc:
                assert str(exc).strip(), "an error must say what is wrong"
                outcomes.append("error")
    if build:  # what check accepts, building accepts
        assert outcomes[0] == outcomes[1], f"check_tree said {outcomes[0]}, load_tree {outcomes[1]}"
    return outcomes[0]


def test_structural_mutations_of_shipped_trees(tmp_path: Path, planted: Path) -> None:
    outcomes = {"ok": 0, "error": 0}
    failures = []
    for i, (what, source, data) in enumerate(_structural_cases()):
        path = tmp_path / f"{i}_{source.name}"
        path.write_bytes(data)
        try:
            outcomes[assert_clean(path, build=i % 4 == 0)] += 1
        except Exception as exc:  # noqa: BLE001 - collected, so one run shows every family that breaks
            failures.append(f"{what}: {type(exc).__name__}: {exc}")
        finally:
            path.unlink()
    assert not failures, "\n".join(failures[:20])
    assert not planted.exists(), "a tree imported a module nobody allowed"
    assert "this" not in sys.modules
    assert outcomes["error"] > STRUCTURAL_CASES // 2  # the corpus really is hostile


@pytest.mark.parametrize("name", [name for name, _ in _byte_cases("x")])
def test_damaged_bytes_and_yaml_features(tmp_path: Path, planted: Path, name: str) -> None:
    data = dict(_byte_cases((TREES_DIR / "greedy.yaml").read_text()))[name]
    path = tmp_path / "tree.yaml"
    path.write_bytes(data)
    for load in (check_tree, load_tree):
        with time_bound(SECONDS_PER_CASE), pytest.raises(HimosError) as info:
            load(path)
        assert str(path) in str(info.value), "the error names the file"
    assert not planted.exists() and not Path("/tmp/himos_pwned").exists()


def test_the_yaml_merge_key_works(tmp_path: Path) -> None:
    path = tmp_path / "merge.yaml"
    path.write_text(
        "defaults: &nav {skill: navigate_to_instance, mode: teleport}\n"
        "tree: t\nroot:\n  selector_node:\n    backend: greedy\n    actions:\n"
        "      navigate: {<<: *nav, max_steps: 100}\n      open: {skill: open_instance}\n"
    )
    with pytest.raises(HimosError, match="defaults"):  # an anchor's home is still a key of the file
        check_tree(path)
    path.write_text(path.read_text().replace("defaults:", "blackboard:"))
    tree = load_tree(path)
    assert tree.root.actions.navigate.config.max_steps == 100 and tree.root.actions.navigate.config.mode == "teleport"


def test_include_fan_out_is_bounded(tmp_path: Path) -> None:
    """Each file includes the next twice: 2^12 includes from a few lines, refused at the bound."""
    levels = 12
    for level in range(levels):
        body = (
            f"tree: l{level}\nroot:\n  sequence:\n    children:\n      - include: {{path: l{level + 1}.yaml, name: a{level}}}\n      - include: {{path: l{level + 1}.yaml, name: b{level}}}\n"
        )
        (tmp_path / f"l{level}.yaml").write_text(body)
    (tmp_path / f"l{levels}.yaml").write_text("tree: leaf\nroot: {episode_done: {}}\n")
    with time_bound(SECONDS_PER_CASE), pytest.raises(HimosError, match=f"more than {MAX_INCLUDES} includes"):
        check_tree(tmp_path / "l0.yaml")


def test_mistyped_optional_keys_are_located_errors(tmp_path: Path) -> None:
    """Both were KeyErrors: the resolver ran on a node whose optional key had been rejected."""
    path = tmp_path / "t.yaml"
    path.write_text((TREES_DIR / "greedy.yaml").read_text().replace("config: {retries: 2}", "config: [magic]"))
    with pytest.raises(HimosError, match=r"key 'root.selector_node.config' must be a mapping"):
        check_tree(path)
    path.write_text("tree: t\nroot:\n  parallel:\n    policy: {policy: x}\n    children: [{episode_done: {}}]\n")
    with pytest.raises(HimosError, match=r"t.yaml:4: key 'root.parallel.policy' must be one of"):
        check_tree(path)


@pytest.mark.parametrize(
    ("config", "key"),
    [
        ("{retries: '2'}", "retries"),
        ("{retries: true}", "retries"),
        ("{retries: 2.0}", "retries"),
        ("{door_radius: .inf}", "door_radius"),
        ("{door_radius: .nan}", "door_radius"),
    ],
)
def test_no_loose_coercion_of_configuration(tmp_path: Path, config: str, key: str) -> None:
    path = tmp_path / "t.yaml"
    shipped = (TREES_DIR / "sgolam.yaml").read_text()
    assert "config: {door_radius: 2.5, retries: 2}" in shipped
    path.write_text(shipped.replace("config: {door_radius: 2.5, retries: 2}", f"config: {config}"))
    with pytest.raises(HimosError, match=rf"key 'root.selector_node.config.{key}'"):
        check_tree(path)


def test_steps_eval_must_be_an_integer(tmp_path: Path) -> None:
    path = tmp_path / "t.yaml"
    path.write_text((TREES_DIR / "greedy.yaml").read_text().replace("steps_eval: 20", "steps_eval: 20.0"))
    with pytest.raises(HimosError, match="root.selector_node.actions.local_exploration.steps_eval"):
        check_tree(path)


def test_a_name_that_is_not_text_is_printed(tmp_path: Path) -> None:
    """A file name with undecodable bytes (lone surrogates in Python): the CLI prints an error, not a UnicodeEncodeError."""
    name = os.fsdecode(b"tree_\xff.yaml")
    path = tmp_path / name
    path.write_bytes(b"tree: t\nroot: [\n")
    himos = Path(sys.executable).with_name("himos")
    result = subprocess.run([str(himos), "tree", "check", str(path)], capture_output=True, env={**os.environ, "PYTHONIOENCODING": "utf-8"}, timeout=120)
    assert result.returncode == 2, result.stderr.decode(errors="replace")
    assert b"Traceback" not in result.stderr and b"tree_\\udcff.yaml" in result.stderr
