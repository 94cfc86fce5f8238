"""Success rate of the physical opening per object kind, from the poses navigation delivers.

Each attempt places the object (seeded jitter along its wall), starts the robot nearby
(seeded), and runs ``OpenInstance(opening="physical")``, which navigates to the approach
pose itself and then plans, grasps and pushes or pulls. Success is read from the joint.
Prints a markdown table: kind, attempts, how often the joint ended open, how often the skill
succeeded (open and the arm back in its tuck), median seconds per attempt, and the failure
reasons seen.

A robot meets a room door from either side: ``door_push`` starts it in the left room (the
leaf swings away from it), ``door_pull`` in the right room (the leaf swings towards it and
must be pulled). The kind ``door`` alternates them (even seeds push, odd seeds pull) and
hangs the door on the doorway's other jamb for every other pair of seeds (:func:`mirrored`):
seeds 0, 1, 2, 3 push, pull, push mirrored, pull mirrored. The table reports each side and a
``door (both sides)`` row that adds them up; the CSV says which attempts were mirrored.

    python benchmarks/bench_physical_opening.py --attempts 30 --robot tiago                       # door, cabinet, drawer
    python benchmarks/bench_physical_opening.py --attempts 10 --kinds door_pull --robot tiago_pro  # one side only
    python benchmarks/bench_physical_opening.py --attempts 30 --first-seed 30 --robot tiago   # 30 more
    python benchmarks/bench_physical_opening.py --attempts 50 --robot tiago --csv tiago.csv     # keep every attempt
    python benchmarks/bench_physical_opening.py --table-from tiago.csv tiago_more.csv        # one table of several runs
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import csv
import math
import os
import statistics
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
from tqdm import tqdm

from himos_skills.sim.apartment import Apartment, load_apartment
from himos_skills.sim.episode import ContainerPlacement, EpisodeLayout, TargetPlacement
from himos_skills.sim.semantics import SemanticClass
from himos_skills.sim.world import World
from himos_skills.skills.builtin import OpenInstance
from himos_skills.skills.context import SkillContext
from himos_skills.skills.outcome import Status

APARTMENT = Path(__file__).parent.parent / "tests" / "data" / "two_rooms.yaml"
PLACEMENT_JITTER = 0.4  # m along the wall for containers
START_JITTER = 0.3  # m of the start position
KINDS = ("door", "cabinet", "drawer")  # the three kinds; "door" alternates the side per seed
SIDES = ("door_push", "door_pull")  # one side of the room door only
ROWS = ("door_push", "door_pull", "door (both sides)", "cabinet", "drawer")  # the table's order


@dataclass(frozen=True)
class Attempt:
    """One seeded attempt's outcome: ``opened`` is read from the joint, whatever the skill said."""

    robot: str
    kind: str
    seed: int
    opened: bool
    skill_ok: bool  # opened and the arm back in its tuck
    reason: str  # the failure's typed reason ("" on success)
    seconds: float
    joint_position: float
    message: str
    mirrored: bool = False  # a door attempt with the door hung on its other jamb (see mirrored)


def mirrored(apartment: Apartment) -> Apartment:
    """The same apartment with every door hung on the other jamb of its doorway, swinging into the same room.

    A door's hand matters: TIAGo's arm is on its right, so a leaf hinged on the robot's
    left is another reach problem than one hinged on its right. The mirrored copy keeps the
    doorway and the swing side; only the hinge and latch trade places.
    """
    doors = [door.model_copy(update={"hinge": door.latch, "yaw": door.yaw + math.pi, "opens": "left" if door.opens == "right" else "right"}) for door in apartment.doors]
    return apartment.model_copy(update={"doors": doors})


def door_variant(kind: str, seed: int) -> tuple[str, bool]:
    """The side and hand a door attempt runs: ``door`` cycles push, pull, push mirrored, pull mirrored over
    the seeds; ``door_push`` and ``door_pull`` alternate the hand."""
    if kind == "door":
        return SIDES[seed % 2], (seed // 2) % 2 == 1
    return kind, kind in SIDES and seed % 2 == 1


def attempt(world: World, kind: str, seed: int, mirrored_world: World | None = None, mirrored_search: bool = True) -> Attempt:
    """One seeded attempt of the physical opening of ``kind``, from the pose navigation delivers.

    ``door`` pushes for even seeds and pulls for odd ones (recorded as the side it ran), in
    ``mirrored_world`` (the door on its other jamb) for every other pair of seeds.
    ``mirrored_search``: the arm planner's searches on the coal mirror (``OpenInstance``'s default).
    """
    kind, mirror = door_variant(kind, seed)
    if mirror:
        assert mirrored_world is not None, "a mirrored door attempt needs the mirrored world"
        world = mirrored_world
    rng = np.random.default_rng(seed)
    target = [TargetPlacement("vase", 7.3, 3.3)]
    if kind == "door_push":  # in the left room: the door swings into the right room, away from the robot
        containers = []
        start = (2.6 + rng.uniform(-START_JITTER, START_JITTER), 2.0 + rng.uniform(-START_JITTER, START_JITTER), rng.uniform(-0.5, 0.5))
    elif kind == "door_pull":  # in the right room, where the leaf swings to: it comes towards the robot
        containers = []
        start = (5.4 + rng.uniform(-START_JITTER, START_JITTER), 2.0 + rng.uniform(-START_JITTER, START_JITTER), math.pi + rng.uniform(-0.5, 0.5))
    else:
        containers = [ContainerPlacement(kind, 2.0 + rng.uniform(-PLACEMENT_JITTER, PLACEMENT_JITTER), 0.31, math.pi / 2)]
        start = (2.0 + rng.uniform(-START_JITTER, START_JITTER), 1.8 + rng.uniform(-START_JITTER, START_JITTER), -math.pi / 2 + rng.uniform(-0.5, 0.5))
    layout = EpisodeLayout("two_rooms", seed, containers, target, start, shortest_path=math.inf)
    ctx = SkillContext.start(world, layout, mode="eval", seed=seed)
    door = kind.startswith("door")
    wanted = SemanticClass.DOOR if door else SemanticClass.CONTAINER
    mapped = ctx.registry.mapped(wanted)
    if not mapped:
        return Attempt(world.robot.spec.name, kind, seed, False, False, "not mapped from the start pose", 0.0, 0.0, "", mirror)
    began = time.perf_counter()
    outcome = OpenInstance(opening="physical", failure_probability=0.0, mirrored_search=mirrored_search).run(ctx, slot=mapped[0].slot)
    seconds = time.perf_counter() - began
    body = world.doors[0] if door else world.containers[0]
    opened = body.is_open  # read from the joint, whatever the skill said
    skill_ok = outcome.status == Status.SUCCESS
    reason = "" if skill_ok else (outcome.message.split(":")[0] if outcome.message else str(outcome.reason))
    return Attempt(world.robot.spec.name, kind, seed, opened, skill_ok, reason, seconds, body.joint_position, "" if skill_ok else outcome.message, mirror)


def table(attempts: list[Attempt]) -> str:
    """The markdown table per robot and kind, plus each robot's room door from both sides together."""
    groups: dict[tuple[str, str], list[Attempt]] = collections.defaultdict(list)
    for a in attempts:
        groups[(a.robot, a.kind)].append(a)
    for robot in sorted({a.robot for a in attempts}):
        if (robot, "door_push") in groups and (robot, "door_pull") in groups:
            groups[(robot, "door (both sides)")] = groups[(robot, "door_push")] + groups[(robot, "door_pull")]
    order = list(ROWS)
    lines = ["| robot | kind | attempts | seeds | opened (joint) | skill success | median s/attempt | failures |", "|---|---|---|---|---|---|---|---|"]
    for (robot, kind), group in sorted(groups.items(), key=lambda item: (item[0][0], order.index(item[0][1]))):
        n = len(group)
        opened, skill_ok = sum(a.opened for a in group), sum(a.skill_ok for a in group)
        reasons = collections.Counter(a.reason for a in group if a.reason)
        failures = "; ".join(f"{r} x{c}" for r, c in reasons.most_common(3)) or "-"
        seeds = sorted({a.seed for a in group})
        lines.append(
            f"| {robot} | {kind} | {n} | {seeds[0]}-{seeds[-1]} | {opened}/{n} ({opened / n:.0%}) | {skill_ok}/{n} ({skill_ok / n:.0%}) "
            f"| {statistics.median(a.seconds for a in group):.1f} | {failures} |"
        )
    return "\n".join(lines)


def read_csv(paths: list[Path]) -> list[Attempt]:
    out = []
    for path in paths:
        with open(path, newline="") as handle:
            for row in csv.DictReader(handle):
                out.append(
                    Attempt(
                        row["robot"], row["kind"], int(row["seed"]), row["opened"] == "True", row["skill_ok"] == "True", row["reason"],
                        float(row["seconds"]), float(row["joint_position"]), row["message"], row.get("mirrored") == "True",
                    )
                )
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--attempts", type=int, default=100, help="attempts per object kind")
    parser.add_argument("--first-seed", type=int, default=0, help="seed of the first attempt (to add attempts to an earlier run)")
    parser.add_argument("--robot", default="tiago")
    parser.add_argument("--kinds", nargs="+", default=list(KINDS), choices=[*KINDS, *SIDES])
    parser.add_argument("--csv", type=Path, help="append every attempt to this CSV file (to merge runs with --table-from)")
    parser.add_argument(
        "--mirrored-search", action=argparse.BooleanOptionalAction, default=True, help="the arm planner searches on the coal mirror (OpenInstance mirrored_search, on by default)"
    )
    parser.add_argument("--table-from", type=Path, nargs="+", help="print the table of earlier runs' CSV files instead of running")
    args = parser.parse_args()
    if args.table_from:
        print(table(read_csv(args.table_from)))
        return
    apartment = load_apartment(APARTMENT)
    attempts: list[Attempt] = []
    new_file = args.csv is not None and not args.csv.exists()
    doors = any(kind in ("door", *SIDES) for kind in args.kinds)
    with (
        World(apartment, robot=args.robot) as world,
        World(mirrored(apartment), robot=args.robot) if doors else contextlib.nullcontext() as mirrored_world,
        open(args.csv or os.devnull, "a", newline="") as handle,
    ):
        writer = csv.DictWriter(handle, fieldnames=[f.name for f in fields(Attempt)])
        if new_file:
            writer.writeheader()
        for kind in args.kinds:
            for seed in tqdm(range(args.first_seed, args.first_seed + args.attempts), desc=f"{args.robot} {kind}"):
                result = attempt(world, kind, seed, mirrored_world, args.mirrored_search)
                attempts.append(result)
                writer.writerow(asdict(result))
                handle.flush()
    print(table(attempts))


if __name__ == "__main__":
    main()
