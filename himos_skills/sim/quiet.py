"""Silence PyBullet's C-level chatter (URDF importer warnings) while loading models.

PyBullet prints from C straight to file descriptor 1, so Python's redirect_stdout cannot
catch it; we point the descriptor at /dev/null for the duration of a load.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def quiet_stdout() -> Iterator[None]:
    if os.environ.get("HIMOS_VERBOSE_PYBULLET"):
        yield
        return
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no real stdout (some test runners): nothing to silence
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)
