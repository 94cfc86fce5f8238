"""Shared fixtures: a tiny hand-made apartment, so tests do not depend on the generator."""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

# ``make test`` runs one test process per core (pytest-xdist's -n auto); torch's default of one
# intra-op thread per core in each of them oversubscribes the cores, and the small networks of
# the learning tests gain nothing from a second thread: the selector-imitation tests took 66 s
# of CPU with it and 47 s without, on this 2-core machine. Set before torch is first imported
# (here, ahead of every test module), and inherited by the processes tests spawn; a value the
# caller set is kept
os.environ.setdefault("OMP_NUM_THREADS", "1")

from himos_skills.sim.apartment import Apartment, load_apartment  # noqa: E402

DATA = Path(__file__).parent / "data"


class CaseTimeout(Exception):
    """A hostile-input case ran past its time bound (raised from SIGALRM inside the load)."""


@contextmanager
def time_bound(seconds: float) -> Iterator[None]:
    """Abort the block with :class:`CaseTimeout` after ``seconds`` (POSIX interval timer, main
    thread): a hang in a hostile-input case fails that case instead of stalling the suite."""

    def expire(signum: int, frame: Any) -> None:
        raise CaseTimeout(f"over {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@pytest.fixture(scope="session")
def two_rooms_path() -> Path:
    return DATA / "two_rooms.yaml"


@pytest.fixture(scope="session")
def two_rooms(two_rooms_path: Path) -> Apartment:
    return load_apartment(two_rooms_path)


@pytest.fixture()
def two_rooms_world(two_rooms):
    """A TIAGo world in the two-room apartment (closed after the test)."""
    from himos_skills.sim.world import World

    world = World(two_rooms)
    yield world
    world.close()


def make_context(world, containers=(), targets=None, start=(1.5, 2.0, 0.0), mode="eval", seed=0):
    """A skill context for a hand-made layout in the two-room apartment.

    Without ``targets`` a vase waits in the far corner of the right room, so the episode
    does not succeed at once (no targets = all found).
    """
    import math

    from himos_skills.sim.episode import EpisodeLayout, TargetPlacement
    from himos_skills.skills.context import SkillContext

    if targets is None:
        targets = [TargetPlacement("vase", 7.3, 3.3)]
    layout = EpisodeLayout("two_rooms", seed, list(containers), list(targets), start, shortest_path=math.inf)
    return SkillContext.start(world, layout, mode=mode, seed=seed)


def one_mapped_door(world):
    """A training-mode context in ``world`` with its first door mapped, that door's action and
    a mask where only it and the two explorations are valid: the state the rule-based
    selectors' memory tests start from."""
    import numpy as np

    from himos_skills.selectors.actions import FIRST_INSTANCE_ACTION, FRONTIER_EXPLORATION, LOCAL_EXPLORATION, NUM_ACTIONS
    from himos_skills.sim.episode import sample_episode
    from himos_skills.sim.semantics import SemanticClass
    from himos_skills.skills.context import SkillContext

    layout = sample_episode(world.apartment, world.catalog, 3, world.robot.spec.base_radius)
    ctx = SkillContext.start(world, layout, "train", 1)
    door_label = next(i.label for i in world.semantics.instances.values() if i.kind == SemanticClass.DOOR)
    counts = np.zeros(256, dtype=np.int64)
    counts[door_label] = 100
    ctx.registry.update(ctx.semantic_map, ctx.steps, counts)
    door = ctx.registry.by_label[door_label]
    action = FIRST_INSTANCE_ACTION + door.slot
    mask = np.zeros(NUM_ACTIONS, dtype=bool)
    mask[[LOCAL_EXPLORATION, FRONTIER_EXPLORATION, action]] = True
    return ctx, door, action, mask


def block_the_tuck(world) -> None:
    """A small box where a finger of the tucked hand rests: no arm path reaches the tuck (the arm is put back as it was)."""
    import numpy as np
    import pybullet as p

    from himos_skills.manipulation.arm_planner import CollisionChecker
    from himos_skills.manipulation.kinematics import ArmKinematics

    kinematics = ArmKinematics(world.robot)
    checker = CollisionChecker(world, kinematics)
    saved = kinematics.read_pybullet()
    kinematics.write_pybullet(kinematics.rest)
    lo, hi = (np.array(v) for v in world.client.getAABB(world.robot.body, max(checker.gripper)))
    kinematics.write_pybullet(saved)
    box = world.client.createMultiBody(0, world.client.createCollisionShape(p.GEOM_BOX, halfExtents=[0.02] * 3), basePosition=((lo + hi) / 2).tolist())
    world.furniture.append(box)
