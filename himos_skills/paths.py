"""Where the project's data folders live (``sim/``, ``trees/``, ``policies/``).

The data sits in top-level folders beside the package (the design card), found from the
source checkout; ``HIMOS_DATA_ROOT`` points elsewhere for a relocated copy.
"""

from __future__ import annotations

import os
from pathlib import Path

DATA_ROOT = Path(os.environ.get("HIMOS_DATA_ROOT", Path(__file__).resolve().parents[1]))
SIM_DIR = DATA_ROOT / "sim"
APARTMENTS_DIR = SIM_DIR / "apartments"
OBJECTS_DIR = SIM_DIR / "objects"
ROBOTS_DIR = SIM_DIR / "robots"
TREES_DIR = DATA_ROOT / "trees"
POLICIES_DIR = DATA_ROOT / "policies"


def data_path_candidates(path: str | Path) -> list[Path]:
    """Where a file named in a tree or config is looked for, in order: absolute as given;
    relative, from the working directory first (a user's own file or training run wins),
    then from the repository root (``policies/...``), so a shipped tree works from anywhere."""
    candidate = Path(path).expanduser()
    if candidate.is_absolute():
        return [candidate]
    return list(dict.fromkeys([Path.cwd() / candidate, DATA_ROOT / candidate]))


def resolve_data_path(path: str | Path) -> Path:
    """The first of :func:`data_path_candidates` that exists, else the last (for the error)."""
    candidates = data_path_candidates(path)
    return next((c for c in candidates if c.exists()), candidates[-1])
