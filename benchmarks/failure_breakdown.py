"""Where the failed episodes of evaluation folders went: never seen, seen but not reached, stuck.

Reads the ``episodes.jsonl`` of one or more ``himos eval`` folders and prints, per folder, a
Markdown table over k: episodes, successes, and each failure put in the first class that
fits it:

- **stalled**: the tree stopped deciding before the end (no valid action was left, or every
  one took no step), the "stuck" of issue #18;
- **never seen**: the step limit came with at least one unfound target never seen in the
  map (exploration did not get there);
- **seen, not reached**: every unfound target was seen but not approached within the found
  distance before the step limit (navigation or opening did not get there);
- **unknown**: a record without the ``seen`` count (written before issue #18).

    python benchmarks/failure_breakdown.py out/eval_v2b/greedy out/eval_v2b/sgolam
"""

from __future__ import annotations

import argparse
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

from himos_skills.evaluation.summary import read_episodes

CLASSES = ("stalled", "never seen", "seen, not reached", "unknown")


def failure_class(record: dict) -> str | None:
    """The failure class of one episode record (None for a success)."""
    if record["success"]:
        return None
    if record["stalled"]:
        return "stalled"
    seen = record.get("seen")
    if seen is None:
        return "unknown"
    return "never seen" if seen < record["num_objects"] else "seen, not reached"


def breakdown(records: list[dict]) -> dict[int, Counter]:
    """Per k: episodes, successes and the count of each failure class."""
    out: dict[int, Counter] = {}
    for record in records:
        cell = out.setdefault(record["num_objects"], Counter())
        cell["episodes"] += 1
        kind = failure_class(record)
        cell["successes" if kind is None else kind] += 1
    return dict(sorted(out.items()))


def table(folder: Path) -> str:
    records = read_episodes(folder / "episodes.jsonl").records
    cells = breakdown(records)
    header = "| k | episodes | successes | " + " | ".join(CLASSES) + " |"
    lines = [f"**{folder}**", "", header, "|" + "---:|" * (3 + len(CLASSES))]
    total: Counter = Counter()
    for k, cell in cells.items():
        total.update(cell)
        lines.append(f"| {k} | {cell['episodes']} | {cell['successes']} | " + " | ".join(str(cell[c]) for c in CLASSES) + " |")
    lines.append(f"| all | {total['episodes']} | {total['successes']} | " + " | ".join(str(total[c]) for c in CLASSES) + " |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path, help="himos eval output folders")
    args = parser.parse_args(argv)
    print("\n\n".join(table(folder) for folder in args.folders))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
