"""Replay one episode of a ``himos eval`` folder exactly: the run's earlier episodes first, in one process.

OMPL has one random stream per process, seeded once, before its first plan
(``arm_planner.seed_planner``). ``himos run`` seeds it with the episode's own seed, so it
replays an episode as a run's *first* episode; a later episode of a run drew its arm plans
further down the stream, after every plan of the episodes before it. This script re-runs
the folder's episodes in the order they were recorded, in this one process, up to and
including ``--key``, and prints each one's outcome beside its record: where they agree, the
last one is the recorded episode, and a fix can be checked on it by running this at the new
code. Only a run with one worker (``--workers 1``, the default) records its episodes in the
order one process ran them; the earlier episodes cost their full time.

    python benchmarks/replay_in_order.py out/s19/pro_corr_s0A --key unseen/unseen_03/k3/e0/s0
    python benchmarks/replay_in_order.py out/s19/pro_corr_s0A --key unseen/unseen_03/k3/e0/s0 --tree trees/greedy_physical.yaml
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from himos_skills.evaluation.episode import EpisodeSpec, run_episode
from himos_skills.evaluation.summary import read_episodes


def episodes_up_to(folder: Path, key: str) -> list[dict]:
    """The folder's records in the order they were written, up to and including ``key``."""
    records = read_episodes(folder / "episodes.jsonl").records
    keys = [record["key"] for record in records]
    if key not in keys:
        raise SystemExit(f"{folder / 'episodes.jsonl'}: no episode with key {key!r} (keys look like {keys[0]!r})")
    return records[: keys.index(key) + 1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path, help="a himos eval output folder (plan.json and episodes.jsonl)")
    parser.add_argument("--key", required=True, help="the episode to replay, as its record's key")
    parser.add_argument("--tree", help="this tree instead of the plan's (the same tree at other code, or a changed copy)")
    args = parser.parse_args()
    plan = json.loads((args.folder / "plan.json").read_text())
    tree = args.tree or plan["tree"]
    for record in episodes_up_to(args.folder, args.key):
        spec = EpisodeSpec(
            tree, record["split"], record["scene"], record["num_objects"], record["episode"], record["seed"], record["robot"], accounting=record.get("accounting") or plan.get("accounting")
        )
        result = run_episode(spec)
        print(
            f"{record['key']}: success {result.success} (recorded {record['success']}), stalled {result.stalled} (recorded {record['stalled']}), "
            f"found {result.found} (recorded {record['found']}), steps {result.steps} (recorded {record['steps']})",
            flush=True,
        )


if __name__ == "__main__":
    main()
