"""Physical opening of every room door of the shipped homes, from both sides, as an episode meets it.

The two-room benchmark (bench_physical_opening.py) opens one door in open space; in the homes
doors stand at corridor ends, beside furniture and in cramped bathrooms, and that is where
openings fail inside episodes. Each attempt stands the robot 1.5 m (else 1.2, 1.8, 1.0, 0.8, 0.6 m) in front of one side of
one unlocked door, facing it, inside the home, with every other door as the home has it (closed) and no
containers, and runs ``OpenInstance(opening="physical")``: it navigates (teleported, so the
attempt starts where navigation aims) to the approach pose, then places, grasps and pushes
or pulls. Success is read from the joint; whether the planner then passes the doorway is
checked too (a door left short of its clear position can keep the next room shut to it), and
whether a door pulled short of it was pushed on from its other face.

    python benchmarks/bench_home_doors.py --robot tiago --split unseen
    python benchmarks/bench_home_doors.py --robot tiago_pro --split unseen --csv pro.csv
    python benchmarks/bench_home_doors.py --scenes unseen_02 --door door_bathroom_1_corridor --pose 3.1 3.9 0.0  # from an episode's base_pose
"""

from __future__ import annotations

import argparse
import collections
import csv
import math
import statistics
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from himos_skills.manipulation.arm_planner import seed_planner
from himos_skills.mapping.instances import MappedInstance
from himos_skills.sim.apartment import apartment_path, list_apartments, load_apartment
from himos_skills.sim.episode import EpisodeLayout
from himos_skills.sim.objects import DoorBody
from himos_skills.sim.semantics import SemanticClass
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import World
from himos_skills.skills.builtin import OpenInstance
from himos_skills.skills.builtin.open_instance import opening_kind
from himos_skills.skills.context import SkillContext
from himos_skills.skills.outcome import Status
from himos_skills.skills.traversability import clear_position, keeps_connections
from himos_skills.task.config import ACCOUNTINGS, Accounting, TaskConfig

STAND_OFFS = (1.5, 1.2, 1.8, 1.0, 0.8, 0.6)  # m from the doorway's centre where the robot starts, the first that is free (corridors are narrow)


@dataclass(frozen=True)
class DoorAttempt:
    robot: str
    scene: str
    door: str
    side: str  # "front" or "back" of the door's normal
    kind: str  # door pushed / door pulled, as the skill records it
    opened: bool
    passable: bool  # the door cuts no way the planner has with it wide open (skills.traversability.keeps_connections)
    joint_position: float
    aim: float  # the door's clear position (what the push aims for at least)
    seconds: float
    ticks: int
    push_on: str  # a pulled door pushed on from its other face: pushed, not reached, no further, ... ("" if not tried)
    reason: str
    message: str  # the skill's whole message on failure


def mapped_door(ctx: SkillContext, door: DoorBody) -> list[MappedInstance]:
    """The door's instances on the context's map (empty until the camera has shown it)."""
    return [m for m in ctx.registry.mapped(SemanticClass.DOOR) if ctx.registry.body_of(m) is door]


def look_at_door(ctx: SkillContext, door_index: int) -> None:
    """Map the door from the episode pose's side if the camera does not show it from there.

    An episode's ``base_pose`` is where the opening began, often facing along a corridor with
    the door beside the robot: the episode had mapped the door on its way. The robot is turned
    on the spot to face the doorway (else stood on that side, up to 2.5 m away and 75 degrees off its normal, where it sees it), one frame is integrated,
    and it is put back, so the opening starts exactly where the episode's did.
    """
    world = ctx.world
    door = world.doors[door_index]
    if mapped_door(ctx, door):
        return
    here = world.robot.pose
    centre = np.asarray(door.spec.center, dtype=float)
    normal = np.asarray(door.spec.normal, dtype=float)
    side = 1.0 if float((here.xy - centre) @ normal) > 0 else -1.0
    along = np.array([-normal[1], normal[0]])
    views = [here.xy] + [
        centre + side * d * (math.cos(a) * normal + math.sin(a) * along) for d in (1.0, 1.5, 2.0, 2.5) for a in (0.0, 0.6, -0.6, 1.0, -1.0, 1.3, -1.3)
    ]
    for xy in views:
        if not any(room.contains(float(xy[0]), float(xy[1])) for room in world.apartment.rooms):
            continue
        yaw = math.atan2(*(centre - xy)[::-1])
        world.robot.set_pose(BasePose(float(xy[0]), float(xy[1]), yaw))
        if world.robot_in_collision():
            continue
        ctx._observe()  # noqa: SLF001 - one frame, outside the step counter
        if mapped_door(ctx, door):
            break
    world.robot.set_pose(here)


def attempt(
    world: World,
    scene: str,
    door_index: int,
    side: float,
    seed: int,
    pose: tuple[float, float, float] | None = None,
    accounting: Accounting = "paper",
    corridor_moves: bool = True,
    mirrored_search: bool = True,
) -> DoorAttempt | None:
    """One door from one side; ``pose`` (x, y, yaw): start exactly there instead (an episode record's ``base_pose``).

    ``accounting`` as the episodes count (docs/task.md): ``paper``, as the physical trees, integrates
    the camera once when the opening ends; ``strict`` at every tick (about 16 ms each).
    ``corridor_moves``: TIAGo Pro's side-on push poses and turning spots (on by default, as in ``OpenInstance``);
    ``mirrored_search``: the arm planner's searches on the coal mirror (on by default, as in ``OpenInstance``)."""
    door = world.doors[door_index]
    centre, normal = np.asarray(door.spec.center, dtype=float), np.asarray(door.spec.normal, dtype=float)
    starts = [(np.array(pose[:2]), pose[2])] if pose is not None else []
    if pose is not None:
        side = 1.0 if float((np.array(pose[:2]) - centre) @ normal) > 0 else -1.0
    for stand_off in STAND_OFFS:  # the first from which the robot stands free and sees the door
        start = centre + side * stand_off * normal
        starts.append((start, math.atan2(*(centre - start)[::-1])))
    for start, yaw in starts[:1] if pose is not None else starts:
        if not any(room.contains(float(start[0]), float(start[1])) for room in world.apartment.rooms):
            continue  # beyond an exterior wall (a small bathroom's far wall is nearer than 1.8 m)
        layout = EpisodeLayout(scene, seed, [], [], (float(start[0]), float(start[1]), yaw), shortest_path=math.inf)
        try:
            world.apply_layout(layout)
        except Exception:  # noqa: BLE001 - a start in furniture or outside: try nearer
            continue
        if world.robot_in_collision():
            continue
        ctx = SkillContext.start(world, layout, mode="eval", seed=seed, task_config=TaskConfig(accounting=accounting))
        if pose is not None:
            look_at_door(ctx, door_index)
        mapped = mapped_door(ctx, door)
        if mapped:
            break
    else:
        return None
    aim = clear_position(ctx.traversability, door)
    began, ticks = time.perf_counter(), ctx.task.ticks
    skill = OpenInstance(opening="physical", failure_probability=0.0, corridor_moves=corridor_moves, mirrored_search=mirrored_search)
    outcome = skill.run(ctx, slot=mapped[0].slot)
    seconds = time.perf_counter() - began
    kind = str(outcome.details.get("kind", opening_kind(door, ctx.pose)))
    passable = keeps_connections(ctx.traversability, door)
    reason = "" if outcome.status == Status.SUCCESS else outcome.message.split(":")[0]
    return DoorAttempt(
        world.robot.spec.name, scene, door.spec.name, "front" if side > 0 else "back", kind, door.is_open, passable,
        round(door.joint_position, 3), round(aim, 3), round(seconds, 2), ctx.task.ticks - ticks, str(outcome.details.get("push_on", "")), reason,
        "" if outcome.status == Status.SUCCESS else outcome.message,
    )


def table(attempts: list[DoorAttempt]) -> str:
    groups: dict[tuple[str, str], list[DoorAttempt]] = collections.defaultdict(list)
    for a in attempts:
        groups[(a.robot, a.kind)].append(a)
    lines = ["| robot | kind | attempts | opened | no way cut after | pushed on | median s | median ticks | failures |", "|---|---|---|---|---|---|---|---|---|"]
    for (robot, kind), group in sorted(groups.items()):
        n = len(group)
        opened, passable = sum(a.opened for a in group), sum(a.passable for a in group if a.opened)
        reasons = collections.Counter(a.reason for a in group if a.reason)
        failures = "; ".join(f"{r} x{c}" for r, c in reasons.most_common(3)) or "-"
        lines.append(
            f"| {robot} | {kind} | {n} | {opened}/{n} ({opened / n:.0%}) | {passable}/{opened} | {sum(a.push_on == 'pushed' for a in group)}/{sum(bool(a.push_on) for a in group)} "
            f"| {statistics.median(a.seconds for a in group):.1f} "
            f"| {statistics.median(a.ticks for a in group):.0f} | {failures} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="tiago")
    parser.add_argument("--split", default="unseen", choices=["seen", "unseen"])
    parser.add_argument("--scenes", nargs="+", help="these homes instead of the split")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--accounting", default="paper", choices=ACCOUNTINGS, help="step accounting of the attempt's context (the physical trees': paper)")
    parser.add_argument("--csv", type=Path, help="write every attempt to this CSV file")
    parser.add_argument("--door", help="only this door (its name in the home's file)")
    parser.add_argument(
        "--corridor-moves", action=argparse.BooleanOptionalAction, default=True, help="TIAGo Pro: side-on push poses and turning spots (OpenInstance corridor_moves, on by default)"
    )
    parser.add_argument(
        "--mirrored-search", action=argparse.BooleanOptionalAction, default=True, help="the arm planner searches on the coal mirror (OpenInstance mirrored_search, on by default)"
    )
    parser.add_argument("--pose", type=float, nargs=3, metavar=("X", "Y", "YAW"), help="with --door and one scene: start there (an episode record's base_pose)")
    args = parser.parse_args()
    scenes = args.scenes or list_apartments(split=args.split)
    if args.pose is not None and (args.door is None or len(scenes) != 1):
        parser.error("--pose needs --door and exactly one scene in --scenes")
    attempts: list[DoorAttempt] = []
    seed_planner(args.seed)  # OMPL's stream, as an evaluation worker seeds it: unseeded it starts from the clock, and a run's ticks varied by 15 %
    for scene in scenes:
        with World(load_apartment(apartment_path(scene)), robot=args.robot) as world:
            for i, door in enumerate(world.doors):
                if door.locked or (args.door is not None and door.spec.name != args.door):
                    continue
                for side in (1.0,) if args.pose is not None else (1.0, -1.0):
                    result = attempt(world, scene, i, side, args.seed, tuple(args.pose) if args.pose is not None else None, args.accounting, args.corridor_moves, args.mirrored_search)
                    if result is not None:
                        attempts.append(result)
                        print(" ".join(f"{k}={v}" for k, v in asdict(result).items()), flush=True)
    if args.csv:
        with open(args.csv, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=[f.name for f in fields(DoorAttempt)])
            writer.writeheader()
            writer.writerows(asdict(a) for a in attempts)
    print(table(attempts))


if __name__ == "__main__":
    main()
