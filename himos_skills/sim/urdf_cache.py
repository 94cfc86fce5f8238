"""The cache of generated URDF files: per user, private, and verified on every use.

PyBullet loads URDFs from files, so rendered door and container templates
(:mod:`himos_skills.sim.objects`) and robot descriptions with absolute mesh paths
(:mod:`himos_skills.sim.robots`) are written to disk under a name that carries a hash of
their content. A name alone proves nothing: a file damaged by a full disk or a killed
writer, or one planted under the right name by another user of a shared temp folder, made
every episode fail with "Cannot load URDF file", and nothing recovered. So:

- the cache lives in a per-user folder (``$HIMOS_CACHE_DIR``, else
  ``$XDG_CACHE_HOME/himos-skills``, else ``~/.cache/himos-skills``), created with mode
  0o700; a folder owned by someone else is refused, and our own that others may write to is
  made private again (its files are verified anyway);
- every use reads the file back and compares it with the content it must have; a file that
  differs (or is not a plain file) is rewritten atomically (a temporary file in the same
  folder, then ``os.replace``), so parallel workers never read half a file.
"""

from __future__ import annotations

import hashlib
import os
import stat
import tempfile
from pathlib import Path

from himos_skills.errors import HimosError

CACHE_DIR_ENV = "HIMOS_CACHE_DIR"  # overrides the folder (tests point it at a temporary one)
CACHE_DIR_MODE = 0o700
DIGEST_CHARS = 12  # hex digits of the content hash in a file's name


class UnsafeCacheError(HimosError):
    """The cache folder exists but cannot be trusted (someone else owns it)."""


def cache_root() -> Path:
    """The per-user cache folder (not created here); read at every call, so tests can redirect it."""
    override = os.environ.get(CACHE_DIR_ENV)
    if override:
        return Path(override)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache"
    return base / "himos-skills"


def private_dir(path: Path) -> Path:
    """Create ``path`` (and its missing parents) with mode 0o700, or check the one that is there.

    Refused: a symbolic link or something that is not a folder, and a folder owned by another
    user (another user could swap files in it between our check and PyBullet's read). Our own
    folder that the group or others may write to is made private again.
    """
    path.mkdir(parents=True, exist_ok=True, mode=CACHE_DIR_MODE)
    info = os.lstat(path)
    if stat.S_ISLNK(info.st_mode) or not stat.S_ISDIR(info.st_mode):
        raise UnsafeCacheError(f"URDF cache folder {path} is not a plain folder (a link?); remove it or set {CACHE_DIR_ENV} to a folder of your own")
    if hasattr(os, "getuid") and info.st_uid != os.getuid():
        raise UnsafeCacheError(
            f"URDF cache folder {path} belongs to user id {info.st_uid}, not to you ({os.getuid()}); "
            f"remove it or set {CACHE_DIR_ENV} to a folder of your own"
        )
    if stat.S_IMODE(info.st_mode) & (stat.S_IWGRP | stat.S_IWOTH):
        os.chmod(path, CACHE_DIR_MODE)
    return path


def content_digest(text: str) -> str:
    """The hash that names a cached file (the first ``DIGEST_CHARS`` hex digits of its SHA-1)."""
    return hashlib.sha1(text.encode()).hexdigest()[:DIGEST_CHARS]


def _holds(path: Path, data: bytes) -> bool:
    """Whether ``path`` is a plain file (not a link) holding exactly ``data``."""
    try:
        info = os.lstat(path)
        if not stat.S_ISREG(info.st_mode) or info.st_size != len(data):
            return False
        return path.read_bytes() == data
    except OSError:
        return False


def cached_file(kind: str, stem: str, text: str, suffix: str = ".urdf") -> Path:
    """A verified file ``<root>/<kind>/<stem>-<hash><suffix>`` holding exactly ``text``.

    Read back and compared on every call (a few hundred microseconds for a robot URDF); a file
    that is missing, damaged or planted is replaced atomically.
    """
    folder = private_dir(cache_root())
    folder = private_dir(folder / kind)
    target = folder / f"{stem}-{content_digest(text)}{suffix}"
    data = text.encode()
    if _holds(target, data):
        return target
    handle, partial = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as out:
            out.write(data)
        os.replace(partial, target)  # atomic: a reader sees the old file or the whole new one
    except BaseException:
        Path(partial).unlink(missing_ok=True)
        raise
    return target
