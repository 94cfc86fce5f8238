"""The arm planner's validity check on PyBullet and on its coal mirror: agreement and cost, in the shipped homes.

For each home, the evaluation layout of k = 6 (episode 0, seed 0: containers and targets
placed) is built with the robot at its start pose; ``--states`` random arm states within
the joint limits are decided by ``CollisionChecker`` (PyBullet) and by ``CoalMirror``, and
a second batch, nearer the tuck (mostly free, as a planner's states are), is timed too.
Prints one row per home and robot: obstacle shapes within the arm's reach, how many states
the two engines agree on, and the microseconds per check of each (interleaved in one
process, so the ratio holds on a loaded machine).

    python benchmarks/bench_collision_checks.py                      # every home, both robots
    python benchmarks/bench_collision_checks.py --scenes unseen_03 --robots tiago_pro --states 2000
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from himos_skills.evaluation.episode import episode_layout
from himos_skills.manipulation.arm_planner import CollisionChecker
from himos_skills.manipulation.coal_checker import CoalMirror
from himos_skills.manipulation.kinematics import ArmKinematics
from himos_skills.sim.apartment import apartment_path, list_apartments, load_apartment
from himos_skills.sim.world import World

NEAR_TUCK = 0.15  # of the way from the tuck to a random state: the second, mostly free batch


def _timed(check, states: list[np.ndarray]) -> tuple[list[bool], float]:  # noqa: ANN001 - either engine's valid
    began = time.perf_counter()
    verdicts = [check(q) for q in states]
    return verdicts, 1e6 * (time.perf_counter() - began) / len(states)


def home_row(scene: str, robot: str, states: int) -> dict[str, float | int | str]:
    with World(load_apartment(apartment_path(scene)), robot=robot) as world:
        layout = episode_layout(world.apartment, world.catalog, world.robot.spec.base_radius, 6, 0, 0)
        world.apply_layout(layout)
        kinematics = ArmKinematics(world.robot)
        checker = CollisionChecker(world, kinematics)
        mirror = CoalMirror(checker)
        rng = np.random.default_rng(0)
        random = [kinematics.lower + (kinematics.upper - kinematics.lower) * rng.random(len(kinematics.lower)) for _ in range(states)]
        near = [kinematics.rest + NEAR_TUCK * (q - kinematics.rest) for q in random]
        row: dict[str, float | int | str] = {"home": scene, "robot": robot, "shapes": mirror.geometry.ngeoms - len(checker.robot_geometry().link)}
        for name, batch in (("random", random), ("near", near)):
            bullet, bullet_us = _timed(checker.valid, batch)
            coal, coal_us = _timed(mirror.valid, batch)
            row[f"{name}_agree"] = sum(a == b for a, b in zip(bullet, coal))
            row[f"{name}_free"] = sum(bullet)
            row[f"{name}_bullet_us"], row[f"{name}_coal_us"] = bullet_us, coal_us
        return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", help="these homes (default: every shipped one)")
    parser.add_argument("--robots", nargs="+", default=["tiago", "tiago_pro"])
    parser.add_argument("--states", type=int, default=300, help="random arm states per batch and home")
    args = parser.parse_args()
    rows = [home_row(scene, robot, args.states) for robot in args.robots for scene in args.scenes or list_apartments()]
    print("| robot | home | obstacle shapes in reach | agree (random) | agree (near the tuck) | PyBullet us (random / near) | mirror us (random / near) |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for r in rows:
        n = args.states
        print(
            f"| {r['robot']} | {r['home']} | {r['shapes']} | {r['random_agree']}/{n} | {r['near_agree']}/{n} | "
            f"{r['random_bullet_us']:.0f} / {r['near_bullet_us']:.0f} | {r['random_coal_us']:.0f} / {r['near_coal_us']:.0f} |"
        )
    for robot in args.robots:
        mine = [r for r in rows if r["robot"] == robot]
        agree = sum(int(r["random_agree"]) + int(r["near_agree"]) for r in mine)
        ratio = statistics.median(float(r[f"{b}_bullet_us"]) / float(r[f"{b}_coal_us"]) for r in mine for b in ("random", "near"))
        print(f"\n{robot}: agree on {agree} of {2 * args.states * len(mine)} states; PyBullet / mirror cost per check, median over homes and batches: {ratio:.1f}x")


if __name__ == "__main__":
    main()
