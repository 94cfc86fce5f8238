"""Approaching a door whose nominal approach point is taken by furniture.

Found in evaluation (unseen_05, k = 2): the only door out of the robot's room had a cabinet
where the approach point on its swing side lies, every opening failed with "no path", and the
episode timed out. The approach point now moves to the nearest cell the robot can reach.

And (unseen_03, k = 2; unseen_05, k = 1): a robot in the bathroom beside the bedroom is on the
bedroom's side of the bedroom door's line, so the approach point was put in the bedroom,
behind the closed door: "no path", the door stayed unopened, the target behind it unfound.
The side is now the robot's only if it can get there, else the other one.
"""

from __future__ import annotations

import math

import numpy as np

from himos_skills.evaluation.episode import EpisodeSpec, start_episode
from himos_skills.paths import APARTMENTS_DIR
from himos_skills.mapping.instances import MappedInstance
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world_cache import WorldCache
from himos_skills.skills.builtin import OpenInstance
from himos_skills.skills.motion import instance_goal
from himos_skills.skills.context import SkillContext


# The cases were found in the v1 homes (issue #18 kept them in sim/apartments/v1).
V1 = APARTMENTS_DIR / "v1"


def _map_door(ctx: SkillContext, door_index: int) -> MappedInstance:
    """The door as if the robot had seen it: mapped, in a slot."""
    label = next(i.label for i in ctx.world.semantics.instances.values() if i.kind.name == "DOOR" and i.index == door_index)
    counts = np.zeros(256, dtype=np.int64)
    counts[label] = 100
    ctx.registry.update(ctx.semantic_map, ctx.steps, counts)
    return ctx.registry.by_label[label]


def test_a_door_with_furniture_on_its_approach_point_is_still_opened() -> None:
    worlds = WorldCache()
    try:
        # seed 1: a layout with a cabinet on the door's approach point (layouts are seeded from the apartment's content; the assert below checks the case)
        ctx = start_episode(EpisodeSpec("trees/greedy.yaml", "unseen", "unseen_05", 2, 0, 1, source=str(V1 / "unseen_05.yaml")), worlds, mode="eval")
        world = ctx.world
        door_index = next(i for i, d in enumerate(world.doors) if math.dist(d.spec.center, (6.15, 5.65)) < 0.05)
        door = world.doors[door_index]
        assert not door.is_open and not door.locked
        assert world.teleport_base(BasePose(7.2, 3.8, math.pi / 2))
        ctx.traversability.invalidate()
        mapped = _map_door(ctx, door_index)
        traversable, grid = ctx.traversability.get()
        nominal = instance_goal(ctx, mapped).point
        assert not traversable[tuple(int(v) for v in grid.world_to_cell(*nominal))]  # the case: the point is in furniture
        outcome = OpenInstance(failure_probability=0.0).run(ctx, slot=mapped.slot)
        assert outcome.succeeded, outcome.message
        assert door.is_open
        assert math.dist((ctx.pose.x, ctx.pose.y), door.spec.center) < 1.6  # it opened the door from beside it
    finally:
        worlds.close()


def test_a_door_is_approached_from_the_side_the_robot_can_reach() -> None:
    worlds = WorldCache()
    try:
        ctx = start_episode(EpisodeSpec("trees/greedy.yaml", "unseen", "unseen_03", 2, 0, 0, source=str(V1 / "unseen_03.yaml")), worlds, mode="eval")
        world = ctx.world
        by_name = {d.spec.name: i for i, d in enumerate(world.doors)}
        bedroom, bathroom = world.doors[by_name["door_bedroom_corridor"]], world.doors[by_name["door_bathroom_corridor"]]
        world.set_open(bathroom)  # the bathroom opens onto the corridor
        assert world.teleport_base(BasePose(7.5, 11.0, -math.pi / 2))  # in the bathroom: on the bedroom's side of the door's line
        ctx.traversability.invalidate()
        centre, normal = np.array(bedroom.spec.center), np.array(bedroom.spec.normal)
        assert np.dot(ctx.pose.xy - centre, normal) > 0  # the case: the robot's half-plane is the bedroom's
        mapped = _map_door(ctx, by_name["door_bedroom_corridor"])
        goal = instance_goal(ctx, mapped).point
        assert np.dot(np.array(goal) - centre, normal) < 0  # the corridor side, the one it can reach
        outcome = OpenInstance(failure_probability=0.0).run(ctx, slot=mapped.slot)
        assert outcome.succeeded, outcome.message
        assert bedroom.is_open
    finally:
        worlds.close()


def test_a_door_is_not_approached_from_behind_a_wall_of_the_room_it_opens_into() -> None:
    """unseen_02: the small bathroom's door (between it and the living room's alcove) swings into
    the bathroom. A robot in the main living room, south of the bathroom, is on the bathroom's side
    of the door's line; the swing-side approach point inside the closed bathroom used to snap to
    the living room behind the bathroom's wall, and every physical opening from there failed (7
    of 70 pulled doors in the protocol run). The approach is the alcove's side, and it opens."""
    worlds = WorldCache()
    try:
        ctx = start_episode(EpisodeSpec("trees/greedy.yaml", "unseen", "unseen_02", 1, 0, 0), worlds, mode="eval")
        world = ctx.world
        index = next(i for i, d in enumerate(world.doors) if d.spec.name == "door_living_room_bathroom_2")
        door = world.doors[index]
        assert world.teleport_base(BasePose(0.58, 9.29, 0.96))  # where the openings of the protocol run began
        for _ in range(3):
            ctx.wait()  # the living room round it mapped, the bathroom not
        centre, normal = np.array(door.spec.center), np.array(door.spec.normal)
        assert np.dot(ctx.pose.xy - centre, normal) > 0  # the case: the robot's half-plane is the bathroom's
        mapped = _map_door(ctx, index)
        goal = instance_goal(ctx, mapped).point
        assert np.dot(np.array(goal) - centre, normal) < 0 and goal[1] > 9.8  # the alcove's side
        outcome = OpenInstance(opening="physical", navigation="drive").run(ctx, slot=mapped.slot)
        assert outcome.succeeded, outcome.message
        assert door.is_open
    finally:
        worlds.close()
