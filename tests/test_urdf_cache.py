"""The URDF cache is per user, private and verified: a damaged or planted file never breaks a world."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pybullet as p
import pytest
from pybullet_utils.bullet_client import BulletClient

from himos_skills.sim.robots import resolved_urdf, robot_spec
from himos_skills.sim.urdf_cache import CACHE_DIR_ENV, UnsafeCacheError, cache_root, cached_file, content_digest
from himos_skills.sim.world import World


@pytest.fixture()
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The cache redirected into the test's own folder (never the user's home)."""
    root = tmp_path / "cache"
    monkeypatch.setenv(CACHE_DIR_ENV, str(root))
    return root


def _loads(path: Path) -> bool:
    client = BulletClient(connection_mode=p.DIRECT)
    try:
        client.loadURDF(str(path), useFixedBase=True)
        return True
    except p.error:
        return False
    finally:
        client.disconnect()


def test_files_are_named_by_their_content_inside_the_redirected_folder(cache: Path) -> None:
    text = "<robot name='a'/>"
    path = cached_file("objects", "thing", text)
    assert path.parent == cache / "objects"
    assert path.name == f"thing-{content_digest(text)}.urdf"
    assert cached_file("objects", "thing", "<robot name='b'/>") != path


def test_a_damaged_robot_urdf_is_rewritten_and_loads(cache: Path) -> None:
    spec = robot_spec("tiago")
    path = resolved_urdf(spec)
    good = path.read_bytes()
    path.write_bytes(good[: len(good) // 3])  # a killed writer or a full disk
    assert not _loads(path)
    again = resolved_urdf(spec)
    assert again == path and again.read_bytes() == good
    assert _loads(again)


def test_a_planted_file_with_the_right_name_is_replaced(cache: Path) -> None:
    spec = robot_spec("tiago_pro")
    path = resolved_urdf(spec)
    good = path.read_bytes()
    planted = resolved_urdf(robot_spec("tiago")).read_bytes()  # a valid URDF, of something else
    path.write_bytes(planted)
    assert resolved_urdf(spec).read_bytes() == good


def test_a_link_under_the_right_name_is_replaced_by_a_plain_file(cache: Path, tmp_path: Path) -> None:
    text = "<robot name='door'/>"
    path = cached_file("objects", "door", text)
    elsewhere = tmp_path / "elsewhere.urdf"
    elsewhere.write_text(text)  # the right content today, anyone's to change tomorrow
    path.unlink()
    path.symlink_to(elsewhere)
    again = cached_file("objects", "door", text)
    assert not again.is_symlink() and again.read_text() == text


def test_a_world_builds_although_every_cached_file_was_damaged(cache: Path, two_rooms) -> None:
    with World(two_rooms, robot="tiago"):
        pass
    files = [f for f in cache.rglob("*.urdf")]
    assert len(files) >= 3  # doors, both container kinds, the robot
    for f in files:
        f.write_text("not a URDF")
    with World(two_rooms, robot="tiago") as world:
        assert world.doors and world.container_pool
    assert all(f.read_text() != "not a URDF" for f in files)


def test_the_cache_folders_are_private(cache: Path) -> None:
    cached_file("robots", "x", "<robot name='x'/>")
    for folder in (cache, cache / "robots"):
        assert stat.S_IMODE(folder.stat().st_mode) & 0o077 == 0, oct(folder.stat().st_mode)


def test_an_own_folder_others_may_write_to_is_made_private_again(cache: Path) -> None:
    (cache / "objects").mkdir(parents=True)
    os.chmod(cache / "objects", 0o777)
    cached_file("objects", "x", "<robot name='x'/>")
    assert stat.S_IMODE((cache / "objects").stat().st_mode) == 0o700


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="handing a folder to another user needs root")
def test_a_folder_owned_by_someone_else_is_refused(cache: Path) -> None:
    (cache / "robots").mkdir(parents=True)
    os.chown(cache / "robots", 65534, 65534)  # nobody
    with pytest.raises(UnsafeCacheError, match="belongs to user id 65534"):
        cached_file("robots", "x", "<robot name='x'/>")


def test_a_linked_cache_folder_is_refused(cache: Path, tmp_path: Path) -> None:
    (tmp_path / "real").mkdir()
    cache.mkdir()
    (cache / "objects").symlink_to(tmp_path / "real")
    with pytest.raises(UnsafeCacheError, match="not a plain folder"):
        cached_file("objects", "x", "<robot name='x'/>")


def test_the_default_folder_is_the_users_cache_not_the_shared_temp(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.delenv(CACHE_DIR_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_root() == tmp_path / "xdg" / "himos-skills"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert cache_root() == Path.home() / ".cache" / "himos-skills"
