"""Success rate of the physical opening per object kind, from the poses navigation delivers.

Each attempt places the object (seeded jitter along its wall), starts the robot nearby
(seeded), and runs ``OpenInstance(opening="physical")``, which navigates to the approach
pose itself and then plans, grasps and pushes or pulls. Success is read from the joint.
Prints a markdown table: kind, attempts, how often the joint ended open, how often the skill
succeeded (open and the arm back in its tuck), median seconds per attempt, and the failure
reasons seen.

A robot meets a room door from either side: ``door_push`` starts it in the left room (the
leaf swings away from it), ``door_pull`` in the right room (the leaf swings towards it and
must be pulled). With both, a ``door (both sides)`` row adds them up.

    python benchmarks/bench_physical_opening.py --attempts 30 --robot tiago
    python benchmarks/bench_physical_opening.py --attempts 30 --first-seed 30 --robot tiago   # 30 more
"""

from __future__ import annotations

import argparse
import collections
import math
import statistics
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from himos_skills.sim.apartment import load_apartment
from himos_skills.sim.episode import ContainerPlacement, EpisodeLayout, TargetPlacement
from himos_skills.sim.semantics import SemanticClass
from himos_skills.sim.world import World
from himos_skills.skills.builtin import OpenInstance
from himos_skills.skills.context import SkillContext
from himos_skills.skills.outcome import Status

APARTMENT = Path(__file__).parent.parent / "tests" / "data" / "two_rooms.yaml"
PLACEMENT_JITTER = 0.4  # m along the wall for containers
START_JITTER = 0.3  # m of the start position
KINDS = ("door_push", "door_pull", "cabinet", "drawer")


def attempt(world: World, kind: str, seed: int) -> tuple[bool, bool, str, float]:
    """One seeded attempt: (opened by the joint, skill succeeded (opened and the arm back in its tuck), failure, seconds)."""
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
        return False, False, "not mapped from the start pose", 0.0
    began = time.perf_counter()
    outcome = OpenInstance(opening="physical", failure_probability=0.0).run(ctx, slot=mapped[0].slot)
    seconds = time.perf_counter() - began
    body = world.doors[0] if door else world.containers[0]
    opened = body.is_open  # read from the joint, whatever the skill said
    skill_ok = outcome.status == Status.SUCCESS
    reason = "" if skill_ok else (outcome.message.split(":")[0] if outcome.message else str(outcome.reason))
    return opened, skill_ok, reason, seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--attempts", type=int, default=100, help="attempts per object kind")
    parser.add_argument("--first-seed", type=int, default=0, help="seed of the first attempt (to add attempts to an earlier run)")
    parser.add_argument("--robot", default="tiago")
    parser.add_argument("--kinds", nargs="+", default=list(KINDS), choices=KINDS)
    args = parser.parse_args()
    apartment = load_apartment(APARTMENT)
    rows = []
    with World(apartment, robot=args.robot) as world:
        for kind in args.kinds:
            successes, skill_successes, times, reasons = 0, 0, [], collections.Counter()
            for seed in tqdm(range(args.first_seed, args.first_seed + args.attempts), desc=f"{args.robot} {kind}"):
                opened, skill_ok, reason, seconds = attempt(world, kind, seed)
                successes += opened
                skill_successes += skill_ok
                times.append(seconds)
                if reason:
                    reasons[reason] += 1
            rows.append((kind, args.attempts, successes, skill_successes, times, reasons))
    doors = [row for row in rows if row[0] in ("door_push", "door_pull")]
    if len(doors) == 2:  # the hinged room door kind: both sides together
        rows.append(
            (
                "door (both sides)",
                sum(r[1] for r in doors),
                sum(r[2] for r in doors),
                sum(r[3] for r in doors),
                [t for r in doors for t in r[4]],
                sum((r[5] for r in doors), collections.Counter()),
            )
        )
    print(f"seeds {args.first_seed}-{args.first_seed + args.attempts - 1}")
    print("| robot | kind | attempts | opened (joint) | skill success | median s/attempt | failures |\n|---|---|---|---|---|---|---|")
    for kind, n, opened, skill_ok, times, reasons in rows:
        failures = "; ".join(f"{r} x{c}" for r, c in reasons.most_common(3)) or "-"
        print(f"| {args.robot} | {kind} | {n} | {opened}/{n} ({opened / n:.0%}) | {skill_ok}/{n} ({skill_ok / n:.0%}) | {statistics.median(times):.1f} | {failures} |")


if __name__ == "__main__":
    main()
