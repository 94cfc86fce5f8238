"""Carry an evaluation folder over a change of the episode sampler: keep what did not change.

A sampler change that redraws some layouts (``himos_skills.sim.episode.LAYOUT_VERSION``)
makes ``himos eval`` refuse to resume the folder, since some of its keys now name other
episodes. Most keys name the same layout as before (issue #18's start check redrew 8 of
378), and re-running those costs hours for nothing. This copies the folder's plan, at the
current layout version, and exactly the records whose layout the current sampler still
draws (the same shortest tour L*, to 1e-9) into a new folder; ``himos eval`` with the same
arguments into it then runs the redrawn episodes and nothing else.

Only for a sampler change: a carried record is what the code of its run did on that layout.
After a change to a skill, a selector or the simulator, run the episodes again, unless the
change provably alters only episodes in which some skill failed in one way: then
``--rerun SKILL:REASON`` also leaves out every record in which that skill failed for that
reason (say in the results why the others cannot have changed). Used once, at ``dfe228d``:
a navigation to a target that would end outside the found distance became a PLANNING failure
instead of an arrival that finds nothing, which the old code always recorded as a
``navigate_to_instance`` EXECUTION failure.

    python benchmarks/carry_over_records.py out/v2_fix/sgolam_3seeds out/v2_start/sgolam
    himos eval trees/sgolam.yaml --split unseen --objects 1,2,3,4,5,6 --episodes 3 --seeds 0,1,2 --workers 2 --out out/v2_start/sgolam
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from himos_skills.errors import HimosError
from himos_skills.evaluation.episode import episode_layout, resolve_scene
from himos_skills.evaluation.protocol import PLAN_FILE
from himos_skills.evaluation.summary import EPISODES_FILE, read_episodes
from himos_skills.sim.apartment import Apartment, apartment_path, load_apartment
from himos_skills.sim.episode import LAYOUT_VERSION
from himos_skills.sim.objects import ObjectCatalog, object_catalog
from himos_skills.sim.robots import robot_spec


@dataclass(frozen=True)
class CarryOver:
    carried: int
    redrawn: list[str]  # keys whose layout changed: left for himos eval to run


@cache
def _apartment(location: str) -> Apartment:
    return load_apartment(apartment_path(location))


@cache
def _robot(name: str) -> tuple[ObjectCatalog, float]:
    spec = robot_spec(name)
    return object_catalog().with_approach(spec.approach.containers), spec.base_radius


def _unchanged(record: dict) -> bool:
    """Whether the current sampler draws the layout this record was run on."""
    location = resolve_scene(record["scene"]).location
    catalog, radius = _robot(record["robot"])
    layout = episode_layout(_apartment(location), catalog, radius, record["num_objects"], record["episode"], record["seed"])
    return abs(layout.shortest_path - float(record["shortest_path"])) <= 1e-9 * max(1.0, layout.shortest_path)


def _failed(record: dict, skill: str, reason: str) -> bool:
    return record["skills"].get(skill, {}).get("failures", {}).get(reason, 0) > 0


def carry_over(old: Path, new: Path, rerun: Sequence[tuple[str, str]] = ()) -> CarryOver:
    """Write ``new`` (plan at the current layout version, unchanged records); ``new`` must not exist.

    ``rerun``: (skill, failure reason) pairs; a record in which one of them happened is left out too.
    """
    plan_path = old / PLAN_FILE
    try:
        plan = json.loads(plan_path.read_text())
    except (OSError, ValueError) as exc:
        raise HimosError(f"{plan_path}: not a readable plan ({exc})") from exc
    if new.exists():
        raise HimosError(f"{new} exists: carry over into a new folder")
    records = read_episodes(old / EPISODES_FILE).records
    kept = [r for r in records if not any(_failed(r, skill, reason) for skill, reason in rerun) and _unchanged(r)]
    new.mkdir(parents=True)
    (new / PLAN_FILE).write_text(json.dumps({**plan, "layouts": LAYOUT_VERSION}, indent=2) + "\n")
    (new / EPISODES_FILE).write_text("".join(json.dumps(r) + "\n" for r in kept))
    kept_keys = {r["key"] for r in kept}
    return CarryOver(len(kept), [r["key"] for r in records if r["key"] not in kept_keys])


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path, help="the himos eval folder made before the sampler change")
    parser.add_argument("new", type=Path, help="the folder to write (must not exist)")
    parser.add_argument("--rerun", action="append", default=[], metavar="SKILL:REASON", help="also leave out records where SKILL failed for REASON")
    args = parser.parse_args(argv)
    pairs = []
    for item in args.rerun:
        skill, _, reason = item.partition(":")
        if not skill or not reason:
            parser.error(f"--rerun {item!r}: expected SKILL:REASON, e.g. navigate_to_instance:execution")
        pairs.append((skill, reason))
    result = carry_over(args.old, args.new, pairs)
    print(f"{args.new}: carried {result.carried} episodes; {len(result.redrawn)} redrawn, left to run: {', '.join(result.redrawn) or 'none'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
