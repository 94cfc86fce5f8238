"""``map: {frames: sparse | per_action}``: teleported navigation takes fewer frames on the way.

The authors' navigation renders nothing on the way (it sets the base from waypoint to
waypoint and draws the robot's trace), so a user reproducing their protocol must get the
same (``per_action``): the steps and the path are those of a navigation with a frame at every
waypoint, the trace covers the way, and one frame is integrated, on arrival. ``sparse`` takes
one at every 4th waypoint and on arrival.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from himos_skills.mapping.config import SPARSE_WAYPOINT_FRAMES, MapConfig
from himos_skills.sim.episode import EpisodeLayout, TargetPlacement
from himos_skills.sim.world import World
from himos_skills.skills.context import SkillContext
from himos_skills.skills.motion import Goal, go_to

GOAL = (6.0, 2.0)


def navigate(world: World, frames: str, monkeypatch: pytest.MonkeyPatch) -> tuple[SkillContext, int]:
    layout = EpisodeLayout("two_rooms", 0, [], [TargetPlacement("vase", 7.3, 3.3)], (1.5, 2.0, 0.0), shortest_path=math.inf)
    ctx = SkillContext.start(world, layout, mode="train", seed=0, map_config=MapConfig(frames=frames))  # type: ignore[arg-type]
    world.set_open(world.doors[0])
    ctx.traversability.invalidate()
    frames = []
    render = World.render
    monkeypatch.setattr(World, "render", lambda self, *a, **k: frames.append(1) or render(self, *a, **k))
    ctx.begin("navigate", {})
    steps = go_to(ctx, Goal(GOAL, 0.3), "teleport", 300)
    try:
        while True:
            next(steps)
    except StopIteration as stop:
        assert stop.value.status.value == "success", stop.value.message
    ctx.end()
    monkeypatch.setattr(World, "render", render)
    return ctx, len(frames)


def test_fewer_frames_on_the_way_same_steps_and_trace(two_rooms, monkeypatch: pytest.MonkeyPatch) -> None:
    with World(two_rooms) as world:
        every, every_frames = navigate(world, "every_step", monkeypatch)
        every_steps, every_path, every_trace = every.task.steps, every.task.path_length, every.semantic_map.trace.copy()
    with World(two_rooms) as world:
        sparse, sparse_frames = navigate(world, "sparse", monkeypatch)
        assert sparse.task.steps == every_steps and np.array_equal(sparse.semantic_map.trace, every_trace)
        assert sparse_frames == every_steps // SPARSE_WAYPOINT_FRAMES + (every_steps % SPARSE_WAYPOINT_FRAMES != 0)  # every 4th, and on arrival
    with World(two_rooms) as world:
        arrival, arrival_frames = navigate(world, "per_action", monkeypatch)
        assert arrival.task.steps == every_steps >= 8  # 4.5 m at 0.5 m a waypoint: the steps are the waypoints either way
        assert arrival.task.path_length == pytest.approx(every_path)
        assert np.array_equal(arrival.semantic_map.trace, every_trace)  # the trace is drawn at every waypoint
        assert every_frames == every_steps and arrival_frames == 1
        x, y = GOAL
        r, c = arrival.semantic_map.world_to_cell(x, y)
        assert arrival.semantic_map.explored[int(r) - 30 : int(r) + 30, int(c) : int(c) + 30].any()  # the frame on arrival was integrated
