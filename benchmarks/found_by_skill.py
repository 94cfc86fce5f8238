"""Which skill found the targets: per evaluation folder, targets found during each skill's calls.

Read from the per-skill rewards in the episode records (paper Sec. IV-C, design.md section
3): a skill's reward is +10 per target found during its calls, +3 per door it opened, -0.05
per local exploration call or navigation waypoint, and -0.1 per collision. The target term is
the only one in tens, so the count is exact while the other terms stay under 10 in size. The
door and waypoint terms are not in the records, so only skills without them are read exactly:
local exploration (-0.05 per call, collisions at most the episode's) here. For the others the
count printed is the episode's found targets less local exploration's, "by the rest".

Used by docs/results.md to say whether local exploration finds what the other skills would
not (issue #18: removing it cost the paper 12 points; here it costs nothing measurable).

    python benchmarks/found_by_skill.py out/v2_start/greedy out/v2_start/sgolam
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from himos_skills.evaluation.summary import read_episodes
from himos_skills.skills.builtin.local_exploration import EXPLORATION_PENALTY
from himos_skills.task.config import TaskConfig

# the reward terms as the skills pay them (the records were made with the default TaskConfig)
FOUND_REWARD = TaskConfig().reward_found
CALL_PENALTY = -EXPLORATION_PENALTY  # per local exploration call
COLLISION_PENALTY = -TaskConfig().reward_collision
SKILL = "local_exploration"


@dataclass(frozen=True)
class FoundBy:
    episodes: int
    found: int  # all targets found
    by_local: int  # during local exploration calls
    local_steps: int
    steps: int


def found_by_local(record: dict) -> int:
    """Targets found during the episode's local exploration calls (exact, see the module doc)."""
    stats = record["skills"].get(SKILL)
    if not stats:
        return 0
    base = stats["reward"] + CALL_PENALTY * stats["calls"]  # 10 f - 0.1 c, 0 <= c <= the episode's collisions
    # 10 f lies in [base, base + 0.1 C]; f also lies in [0, the episode's found]
    low = max(0, math.ceil(base / FOUND_REWARD - 1e-6))
    high = min(record["found"], math.floor((base + COLLISION_PENALTY * record["collisions"]) / FOUND_REWARD + 1e-6))
    if low != high:
        raise ValueError(f"{record['key']}: {record['collisions']} collisions leave {low}..{high} targets possible")
    return int(low)


def tally(folder: Path) -> FoundBy:
    records = read_episodes(folder / "episodes.jsonl").records
    return FoundBy(
        episodes=len(records),
        found=sum(r["found"] for r in records),
        by_local=sum(found_by_local(r) for r in records),
        local_steps=sum(r["skills"].get(SKILL, {}).get("steps", 0) for r in records),
        steps=sum(r["steps"] for r in records),
    )


def table(folders: Sequence[Path]) -> str:
    lines = ["| folder | episodes | targets found | during local exploration | by the rest | local exploration's share of steps |", "|---|---:|---:|---:|---:|---:|"]
    for folder in folders:
        t = tally(folder)
        share = 100.0 * t.local_steps / t.steps if t.steps else 0.0
        lines.append(f"| {folder} | {t.episodes} | {t.found} | {t.by_local} ({100.0 * t.by_local / max(t.found, 1):.1f} %) | {t.found - t.by_local} | {share:.0f} % |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path, help="himos eval output folders")
    args = parser.parse_args(argv)
    print(table(args.folders))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
