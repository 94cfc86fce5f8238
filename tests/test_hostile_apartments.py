"""Hostile apartment files: hundreds of one-edit mutations of real files, each refused with a
located error or loaded sound, never another exception and never a hang.

Apartment files are untrusted input (a user's own home, one passed around). The corpus is
seeded: every case is the shipped or test file it started from plus one edit, named in the
case's id so a failure can be replayed alone. The classic ones found by hand (a NaN hinge, a
room out to 1e5 m, a home moved 1e7 m, an outer wall deleted, a zero-length container strip)
are pinned in a table of their own, with the key the error must name.
"""

from __future__ import annotations

import functools
import json
import math
import re
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from conftest import CaseTimeout, time_bound

from himos_skills.errors import HimosError, InputFileError
from himos_skills.paths import APARTMENTS_DIR
from himos_skills.sim.apartment import Apartment, load_apartment
from himos_skills.sim.apartment_check import check_apartment

DATA = Path(__file__).parent / "data"
# Cases per base file. Mostly the small hand-made home: a case costs what its file costs to
# parse and check (14 ms for it, 27 ms for a shipped home on a loaded 2-core machine), and
# hundreds must take seconds; two shipped homes bring generated layouts (corridors, L shapes).
BASES = {DATA / "two_rooms.yaml": 160, APARTMENTS_DIR / "unseen_01.yaml": 70, APARTMENTS_DIR / "seen_01.yaml": 70}
SEED = 20240617
CASE_TIME_LIMIT = 3.0  # s per case; a sound load of the largest base takes ~0.05 s
NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?(?![\w.])")
HOSTILE_NUMBERS = [".nan", ".NaN", ".inf", "-.inf", "1.0e308", "1e5", "1.0e7", "-1.0e7", "300.0", "1000.5", "0", "0.0", "-0.5", "-1e-300", "1e-9", "99999999999999999999999"]
WRONG_VALUES = ["abc", "[1, 2]", "[1, 2, 3, 4]", "{a: 1}", "true", "null", "[]", "''", "!!binary aGk=", "*nowhere", "&a [*a]"]


# --- mutations: each takes the file's text and a generator and returns bytes plus a label -----

Mutation = Callable[[str, np.random.Generator], tuple[bytes, str]]


def _numbers(text: str) -> list[re.Match[str]]:
    """The numbers of the file's data (not of its comments)."""
    def in_comment(m: re.Match[str]) -> bool:
        return "#" in text[text.rfind("\n", 0, m.start()) + 1 : m.start()]

    return [m for m in NUMBER.finditer(text) if not in_comment(m)]


def replace_number(text: str, rng: np.random.Generator) -> tuple[bytes, str]:
    """NaN, infinities, huge, tiny, zero or negative numbers at a random numeric position."""
    match = _numbers(text)[int(rng.integers(len(_numbers(text))))]
    value = HOSTILE_NUMBERS[int(rng.integers(len(HOSTILE_NUMBERS)))]
    return (text[: match.start()] + value + text[match.end() :]).encode(), f"number@{match.start()}={value}"


def wrong_type(text: str, rng: np.random.Generator) -> tuple[bytes, str]:
    """A value of the wrong type (text, list, mapping, bool, null, a tag, a dangling alias)."""
    match = _numbers(text)[int(rng.integers(len(_numbers(text))))]
    value = WRONG_VALUES[int(rng.integers(len(WRONG_VALUES)))]
    return (text[: match.start()] + value + text[match.end() :]).encode(), f"type@{match.start()}={value}"


_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


@functools.lru_cache(maxsize=None)
def _parsed(text: str) -> str:
    """The file's data as JSON text: parsed once, copied per case by json (PyYAML is slow)."""
    return json.dumps(yaml.load(text, Loader=_LOADER))


def _edit_data(text: str, rng: np.random.Generator, edit: Callable[[dict[str, Any], np.random.Generator], str]) -> tuple[bytes, str]:
    """An edit of the file's data, written back as indented JSON (which is YAML, one key a line)."""
    data = json.loads(_parsed(text))
    label = edit(data, rng)
    return json.dumps(data, indent=1).encode(), label


def _pick(rng: np.random.Generator, items: list[Any]) -> int:
    return int(rng.integers(len(items)))


def delete_item(data: dict[str, Any], rng: np.random.Generator) -> str:
    """A wall (most often), door, room, furniture or strip deleted."""
    key = ["walls", "walls", "walls", "doors", "rooms", "furniture", "container_areas"][_pick(rng, list(range(7)))]
    if not data.get(key):
        return f"delete-none:{key}"
    index = _pick(rng, data[key])
    del data[key][index]
    return f"delete:{key}.{index}"


def move_door(data: dict[str, Any], rng: np.random.Generator) -> str:
    """A door's hinge moved off its wall, along it or across it."""
    if not data.get("doors"):
        return "move-door-none"
    index = _pick(rng, data["doors"])
    dx, dy = rng.choice([-1, 1]) * rng.uniform(0.2, 2.0), rng.choice([-1, 0, 1]) * rng.uniform(0.2, 2.0)
    hinge = data["doors"][index]["hinge"]
    data["doors"][index]["hinge"] = [round(hinge[0] + float(dx), 3), round(hinge[1] + float(dy), 3)]
    return f"move-door:{index}"


def move_room(data: dict[str, Any], rng: np.random.Generator) -> str:
    """A room (or the whole home) moved far away: 3 m, 60 m, 1000 m, 1e7 m."""
    shift = float(rng.choice([3.0, 60.0, 1000.0, 1e7]))
    if rng.random() < 0.3:
        for key, fields in (("rooms", ("min", "max")), ("walls", ("start", "end")), ("doors", ("hinge",)), ("furniture", ("center",)), ("container_areas", ("start", "end"))):
            for item in data.get(key) or []:
                for f in fields:
                    item[f] = [item[f][0] + shift, item[f][1]]
        return f"move-home:{shift:g}"
    index = _pick(rng, data["rooms"])
    room = data["rooms"][index]
    room["min"], room["max"] = [room["min"][0] + shift, room["min"][1]], [room["max"][0] + shift, room["max"][1]]
    return f"move-room:{index}:{shift:g}"


def collapse_area(data: dict[str, Any], rng: np.random.Generator) -> str:
    """A container strip of zero length, or every strip so."""
    areas = data["container_areas"]
    chosen = range(len(areas)) if rng.random() < 0.5 else [_pick(rng, areas)]
    for i in chosen:
        areas[i]["end"] = list(areas[i]["start"])
    return f"collapse-area:{len(chosen)}"


def drop_key(data: dict[str, Any], rng: np.random.Generator) -> str:
    """A required key missing, at the top or in an item."""
    if rng.random() < 0.3:
        key = list(data)[_pick(rng, list(data))]
        del data[key]
        return f"drop:{key}"
    section = [k for k in ("rooms", "walls", "doors", "furniture", "container_areas") if data.get(k)]
    key = section[_pick(rng, section)]
    item = data[key][_pick(rng, data[key])]
    field = list(item)[_pick(rng, list(item))]
    del item[field]
    return f"drop:{key}.{field}"


def extra_key(data: dict[str, Any], rng: np.random.Generator) -> str:
    """An unknown key, at the top or in an item."""
    if rng.random() < 0.3:
        data["colour"] = "red"
        return "extra:top"
    section = [k for k in ("rooms", "walls", "doors", "furniture", "container_areas") if data.get(k)]
    key = section[_pick(rng, section)]
    data[key][_pick(rng, data[key])]["colour"] = "red"
    return f"extra:{key}"


def nest_deep(text: str, rng: np.random.Generator) -> tuple[bytes, str]:
    """A number replaced by a list nested 3 to 5000 deep (written as text: no dumper nests so deep)."""
    depth = int(rng.choice([3, 40, 70, 500, 5000]))
    match = _numbers(text)[int(rng.integers(len(_numbers(text))))]
    return (text[: match.start()] + "[" * depth + "1.0" + "]" * depth + text[match.end() :]).encode(), f"nest@{match.start()}:{depth}"


def data_edit(edit: Callable[[dict[str, Any], np.random.Generator], str]) -> Mutation:
    def mutation(text: str, rng: np.random.Generator) -> tuple[bytes, str]:
        return _edit_data(text, rng, edit)

    mutation.__name__ = edit.__name__
    return mutation


def bad_bytes(text: str, rng: np.random.Generator) -> tuple[bytes, str]:
    """Bytes that are not UTF-8 (or NUL, or a BOM of UTF-16) at a random position, or a cut file."""
    raw = text.encode()
    at = int(rng.integers(len(raw)))
    kind = int(rng.integers(5))
    if kind == 0:
        return raw[:at] + b"\xff\xfe\x80" + raw[at:], f"bytes@{at}"
    if kind == 1:
        return raw[:at] + "é".encode("latin-1") + raw[at:], f"latin1@{at}"
    if kind == 2:
        return raw[:at] + b"\x00" + raw[at:], f"nul@{at}"
    if kind == 3:
        return b"\xff\xfe" + text.encode("utf-16-le"), "utf16"
    return raw[:at], f"cut@{at}"


MUTATIONS: list[Mutation] = [
    replace_number,
    replace_number,
    replace_number,
    wrong_type,
    data_edit(delete_item),
    data_edit(delete_item),
    data_edit(move_door),
    data_edit(move_room),
    data_edit(collapse_area),
    data_edit(drop_key),
    data_edit(extra_key),
    nest_deep,
    bad_bytes,
]


def corpus(per_base: int | None = None) -> list[tuple[str, bytes]]:
    """(case id, file bytes): seeded one-edit mutations of each base file (``per_base`` each, or
    the numbers in BASES)."""
    rng = np.random.default_rng(SEED)
    cases = []
    for base, count in BASES.items():
        text = base.read_text()
        for i in range(count if per_base is None else per_base):
            mutation = MUTATIONS[int(rng.integers(len(MUTATIONS)))]
            raw, label = mutation(text, rng)
            cases.append((f"{base.stem}-{i}-{mutation.__name__}-{label}", raw))
    return cases


def outcome(path: Path) -> tuple[str, Apartment | HimosError]:
    """'loaded' with the apartment, or 'refused' with the error; anything else propagates."""
    try:
        with time_bound(CASE_TIME_LIMIT):
            return "loaded", load_apartment(path)
    except HimosError as exc:
        return "refused", exc


def test_the_hostile_corpus_is_refused_cleanly_or_loads_sound(tmp_path: Path) -> None:
    """Every case: a located HimosError, or an apartment whose checks pass, within the time bound."""
    cases = corpus()
    assert len(cases) >= 300
    refused = 0
    start = time.perf_counter()
    failures = []
    for case_id, raw in cases:
        path = tmp_path / "hostile.yaml"
        path.write_bytes(raw)
        try:
            kind, result = outcome(path)
        except Exception as exc:  # noqa: BLE001 - the point: no other exception may escape
            failures.append(f"{case_id}: {type(exc).__name__}: {str(exc)[:200]}")
            continue
        if kind == "refused":
            refused += 1
            assert isinstance(result, InputFileError) and result.problems, case_id
            assert all(p.message for p in result.problems), case_id
            assert str(path) in str(result), case_id  # the file is named
        else:
            assert isinstance(result, Apartment) and check_apartment(result) == [], case_id
    assert not failures, "\n".join(failures)
    assert refused >= 0.8 * len(cases)  # the corpus is hostile: a generator of harmless edits would pass
    assert time.perf_counter() - start < 60.0  # a few seconds on a quiet machine


def test_the_corpus_is_deterministic() -> None:
    assert corpus(5) == corpus(5)


@pytest.mark.parametrize("key", ["rooms", "walls", "doors", "furniture", "container_areas"])
def test_lists_past_their_limit_are_refused(tmp_path: Path, key: str) -> None:
    """Thousands of walls would make the quadratic steps slow; each list has a limit."""
    from himos_skills.sim import apartment as module

    limit = {"rooms": module.MAX_ROOMS, "walls": module.MAX_WALLS, "doors": module.MAX_DOORS, "furniture": module.MAX_FURNITURE, "container_areas": module.MAX_CONTAINER_AREAS}[key]
    data = yaml.load(TWO_ROOMS, Loader=_LOADER)
    data[key] = [data[key][0]] * (limit + 1)
    path = tmp_path / "long.yaml"
    path.write_text(yaml.dump(data, Dumper=_DUMPER, default_flow_style=None))
    with time_bound(CASE_TIME_LIMIT * 3), pytest.raises(InputFileError) as caught:
        load_apartment(path)
    assert key in [p.key for p in caught.value.problems] and "at most" in str(caught.value)


TWO_ROOMS = (DATA / "two_rooms.yaml").read_text()


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("hinge: [4, 1.55]", "hinge: [.nan, 1.55]", "doors.0.hinge.0"),
        ("start: [0, 0], end: [8, 0]", "start: [.nan, 0], end: [8, 0]", "walls.0.start.0"),
        ("center: [2, 3]", "center: [.nan, 3]", "furniture.0.center.0"),
        ("yaw: 1.5707963, width", "yaw: .inf, width", "doors.0.yaw"),
        ("max: [8, 4]", "max: [1e5, 1e5]", "rooms.1.max.0"),
        ("max: [8, 4]", "max: [300, 300]", "rooms.1.max"),
        ("size: [1.2, 0.8, 0.75]", "size: [1.2, -0.8, 0.75]", "furniture.0.size"),
        ("size: [1.2, 0.8, 0.75]", "size: [1.2, .nan, 0.75]", "furniture.0.size.1"),
        ("end: [3.5, 0.31]", "end: [0.4, 0.31]", "container_areas.0"),
        ("  - {start: [8, 4], end: [0, 4]}\n", "", "rooms.0"),
        ("hinge: [4, 1.55]", "hinge: [4.8, 1.55]", "doors.0.hinge"),
        ("width: 0.9", "width: yes", "doors.0.width"),
        ("name: table", 'name: "ta\\x07ble"', "furniture.0.name"),
    ],
    ids=["nan-hinge", "nan-wall", "nan-furniture", "inf-yaw", "room-1e5", "room-300", "negative-size", "nan-size", "zero-strip", "no-outer-wall", "door-off-wall", "bool-width", "control-name"],
)
def test_the_classic_hostile_edits_name_their_key(tmp_path: Path, old: str, new: str, key: str) -> None:
    assert old in TWO_ROOMS
    path = tmp_path / "two_rooms.yaml"
    path.write_text(TWO_ROOMS.replace(old, new, 1))
    with time_bound(CASE_TIME_LIMIT), pytest.raises(InputFileError) as caught:
        load_apartment(path)
    assert key in [p.key for p in caught.value.problems], str(caught.value)
    assert all(p.line is not None for p in caught.value.problems)


def test_a_home_moved_far_away_is_refused(tmp_path: Path) -> None:
    """A home moved 1e7 m once rendered NaN depth and hung env.step; 1000 m is the limit."""
    data = yaml.safe_load(TWO_ROOMS)
    for key, fields in (("rooms", ("min", "max")), ("walls", ("start", "end")), ("doors", ("hinge",)), ("furniture", ("center",)), ("container_areas", ("start", "end"))):
        for item in data[key]:
            for f in fields:
                item[f] = [item[f][0] + 1e7, item[f][1]]
    path = tmp_path / "far.yaml"
    path.write_text(yaml.safe_dump(data))
    with time_bound(CASE_TIME_LIMIT), pytest.raises(InputFileError, match="within 1000 m of the origin"):
        load_apartment(path)
    near = yaml.safe_load(TWO_ROOMS)
    for key, fields in (("rooms", ("min", "max")), ("walls", ("start", "end")), ("doors", ("hinge",)), ("furniture", ("center",)), ("container_areas", ("start", "end"))):
        for item in near[key]:
            for f in fields:
                item[f] = [item[f][0] + 900.0, item[f][1]]
    path.write_text(yaml.safe_dump(near))
    assert math.isclose(load_apartment(path).rooms[0].min[0], 900.0)  # moved, but within the limit: fine


def test_the_time_bound_bounds(tmp_path: Path) -> None:
    """The per-case bound is real: a block that would run for a second is cut at 0.1 s."""
    start = time.perf_counter()
    with pytest.raises(CaseTimeout), time_bound(0.1):
        while time.perf_counter() - start < 1.0:
            pass
    assert time.perf_counter() - start < 0.5
