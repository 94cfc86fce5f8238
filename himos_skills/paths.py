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


def resolve_data_path(path: str | Path) -> Path:
    """A file named in a tree or config: absolute as given; relative, from the working
    directory if it exists there, else from the repository root (``policies/...``), so a
    shipped tree works from any directory."""
    candidate = Path(path)
    if candidate.is_absolute() or candidate.exists():
        return candidate
    return DATA_ROOT / candidate
