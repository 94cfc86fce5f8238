"""The folder a command writes its results into (``--out``), checked before any work starts.

An evaluation or a drive that fails after minutes because its folder cannot be written
loses that work; checking first costs nothing.
"""

from __future__ import annotations

import os
from pathlib import Path

from himos_skills.errors import HimosError


def prepare_output_folder(out_dir: Path, what: str = "folder") -> None:
    """Create ``out_dir`` if needed; a path that cannot be a writable folder is an error naming it
    (``what`` says which folder: "evaluation folder")."""
    if out_dir.exists() and not out_dir.is_dir():
        raise HimosError(f"--out {out_dir} is a file, not a folder; name a folder (it is created if missing)")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise HimosError(f"--out {out_dir}: cannot create the {what} ({exc.strerror or exc}); name a folder you can write to") from exc
    if not os.access(out_dir, os.W_OK | os.X_OK):
        raise HimosError(f"--out {out_dir}: cannot write in this folder (permission denied); name a folder you can write to")
