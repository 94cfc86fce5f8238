"""Shared fixtures: a tiny hand-made apartment, so tests do not depend on the generator."""

from __future__ import annotations

from pathlib import Path

import pytest

from himos_skills.sim.apartment import Apartment, load_apartment

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def two_rooms_path() -> Path:
    return DATA / "two_rooms.yaml"


@pytest.fixture(scope="session")
def two_rooms(two_rooms_path: Path) -> Apartment:
    return load_apartment(two_rooms_path)
