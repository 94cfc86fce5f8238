"""How the openings went inside evaluated episodes, per kind: opened, ticks, wall time, failures.

Reads the ``interactions`` of the episode records of one or more ``himos eval`` folders (each
``open_instance`` call notes its kind from where the robot stood, whether the object opened,
the opening's control ticks and wall time, and why it failed) and prints a Markdown table per
kind: door pushed, door pulled, cabinet, drawer, locked door; "other arm" counts the openings
a robot's other arm made where its first found no pose (docs/manipulation.md, "Either arm");
"planned approach" those made from a pose the base reached only along an SE(2)-planned path;
"lock probe" the attempts that moved a door no pose opened a little to feel its lock
(``OpeningConfig.feel_lock``).
A call whose approach failed is counted under its kind as "approach failed", not as an
opening. Also: driven navigation
calls that got stuck, per 100 calls of the navigating skills, and those that escaped a wedge.

    python benchmarks/openings_in_episodes.py out/physical/greedy_physical [more folders]
"""

from __future__ import annotations

import argparse
import statistics
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from himos_skills.evaluation.summary import read_episodes

KINDS = ("door pushed", "door pulled", "cabinet", "drawer", "locked door")
NAVIGATING_SKILLS = ("navigate_to_instance", "frontier_exploration", "open_instance")
CUT_SHORT = "cut short"  # a call the episode's end stopped (benchmarks count it apart)


@dataclass
class KindStats:
    """The openings of one kind."""

    attempts: int = 0  # calls that reached the object and tried to open it
    opened: int = 0
    cut_short: int = 0  # attempts the episode's end interrupted
    approach_failed: int = 0
    ticks: list[int] = field(default_factory=list)  # of each successful opening
    wall: list[float] = field(default_factory=list)  # s, of each successful opening
    tries_wall: list[float] = field(default_factory=list)  # s, of every attempt (a locked door's tries open nothing)
    held_fast: int = 0  # attempts that felt the grasped object held (a locked door: given up at once)
    other_arm: int = 0  # openings a robot's other arm did (or its push-on), where the first found no pose
    planned: int = 0  # openings made from a pose the base reached along an SE(2)-planned path (or its push-on's)
    probed: int = 0  # attempts that moved a door no pose opened a little to feel its lock
    failures: Counter = field(default_factory=Counter)

    @property
    def rate(self) -> float | None:
        decided = self.attempts - self.cut_short
        return self.opened / decided if decided else None


def _failure(call: dict) -> str:
    """A short name for why an attempt failed: the typed failure and the message's gist."""
    message = str(call.get("message", ""))
    gist = message.split(": ", 1)[-1].split(";")[0].split("(")[0].strip()
    return f"{call.get('failure') or call.get('reason')}: {gist[:60]}"


def gather(records: Iterable[dict]) -> tuple[dict[str, KindStats], int, int, int]:
    """Per-kind stats, stuck driven calls, calls of the navigating skills, and calls that escaped a wedge (skills.motion._escape)."""
    kinds: dict[str, KindStats] = {kind: KindStats() for kind in KINDS}
    stuck = navigating = escaped = 0
    for record in records:
        navigating += sum(record["skills"].get(name, {}).get("calls", 0) for name in NAVIGATING_SKILLS)
        for call in record.get("interactions") or []:
            stuck += bool(call.get("drive_stuck"))
            escaped += bool(call.get("drive_escapes"))
            if call.get("skill") != "open_instance" or "kind" not in call:
                continue
            stats = kinds.setdefault(call["kind"], KindStats())
            if call.get("stage") != "opening":
                stats.approach_failed += 1
                continue
            stats.attempts += 1
            stats.tries_wall.append(float(call.get("wall_time", call.get("opening_wall_time", 0.0))))
            stats.held_fast += bool(call.get("held_fast"))
            stats.probed += bool(call.get("lock_probe"))
            if call.get("opened"):
                stats.opened += 1
                stats.other_arm += bool(call.get("arm") or call.get("push_on_arm"))
                stats.planned += bool(call.get("planned_approach") or call.get("push_on_planned_approach"))
                stats.ticks.append(int(call.get("opening_ticks", 0)))
                stats.wall.append(float(call.get("wall_time", call.get("opening_wall_time", 0.0))))  # the key's name before 2026-12-18 15:00
            elif str(call.get("message", "")).startswith(CUT_SHORT):
                stats.cut_short += 1
            else:
                stats.failures[_failure(call)] += 1
    return kinds, stuck, navigating, escaped


def table(records: list[dict]) -> str:
    kinds, stuck, navigating, escaped = gather(records)
    lines = [
        "| kind | attempts | opened | opened % | cut short | approach failed | median ticks | median wall s | wall s per try (median, sum) | held fast | lock probe | other arm | planned approach | main failures |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for kind, s in kinds.items():
        rate = "–" if s.rate is None else f"{100 * s.rate:.0f}"
        ticks = f"{statistics.median(s.ticks):.0f}" if s.ticks else "–"
        wall = f"{statistics.median(s.wall):.2f}" if s.wall else "–"
        failures = "; ".join(f"{name} ({n})" for name, n in s.failures.most_common(3)) or "–"
        tries = f"{statistics.median(s.tries_wall):.2f}, {sum(s.tries_wall):.0f}" if s.tries_wall else "–"
        lines.append(f"| {kind} | {s.attempts} | {s.opened} | {rate} | {s.cut_short} | {s.approach_failed} | {ticks} | {wall} | {tries} | {s.held_fast} | {s.probed} | {s.other_arm} | {s.planned} | {failures} |")
    per_100 = 100 * stuck / navigating if navigating else 0.0
    lines.append("")
    lines.append(
        f"Driven navigation stuck in {stuck} of {navigating} calls of the navigating skills ({per_100:.1f} per 100); "
        f"{escaped} calls planned their way out of a wedge. Episodes: {len(records)}."
    )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path, help="himos eval --out folders")
    parser.add_argument("--together", action="store_true", help="one table over all folders instead of one per folder")
    args = parser.parse_args(argv)
    groups = [("all folders", [r for f in args.folders for r in read_episodes(f / "episodes.jsonl").records])] if args.together else [
        (str(f), read_episodes(f / "episodes.jsonl").records) for f in args.folders
    ]
    for name, records in groups:
        print(f"**{name}**\n\n{table(records)}\n")


if __name__ == "__main__":
    main()
