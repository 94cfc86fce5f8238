"""Where around a room door's handle the robot can open it: a grid of base poses, each rehearsed.

For one door and one side, base poses are laid out around the handle as the placement lays them
out (the pre-grasp point at a reach from the shoulder, a bearing off its straight ahead, the
heading turned from facing the leaf; a finer and wider grid than the placement's) and, at each
free one, the opening's first phase runs as from the robot's own pose (pre-grasp IK, the whole
push or pull rehearsed, an arm path from the tuck: ``PhysicalOpening.choose`` with no other
candidates). It prints each pose's outcome and how many opened per band of the base's distance
from the doorway's centre towards the hinge (negative: beyond the latch), which is where
``PUSH_HINGE_SIDE`` and ``PULL_LATCH_SIDE`` in ``himos_skills.manipulation.opening.placement``
come from (docs/manipulation.md, phase 1).

    python benchmarks/door_pose_grid.py --scene unseen_02 --door door_bathroom_1_corridor --side pushed
    python benchmarks/door_pose_grid.py --scene unseen_07 --door door_bedroom_corridor --side pulled --robot tiago_pro
    python benchmarks/door_pose_grid.py --scene unseen_07 --door door_corridor_bathroom_2 --side pushed --robot tiago_pro --max-turn 1.8 --max-bearing 1.75
"""

from __future__ import annotations

import argparse
import collections
import itertools
import math
import time

import numpy as np

from himos_skills.manipulation.opening import OpeningConfig, OpeningFailure, PhysicalOpening, grasp_geometry
from himos_skills.manipulation.opening import placement
from himos_skills.sim.apartment import apartment_path, load_apartment
from himos_skills.sim.episode import EpisodeLayout
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import World
from himos_skills.skills.context import SkillContext
from himos_skills.skills.traversability import clear_position

REACHES = np.arange(0.35, 0.76, 0.05)  # m, shoulder to pre-grasp point
BEARING_STEP, TURN_STEP = 0.25, 0.3  # rad between the grid's bearings (off the shoulder's straight ahead) and turns (from facing the leaf)
START_OFF = 1.2  # m from the doorway's centre where the world is set up (the grasp face is the one facing it)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", required=True)
    parser.add_argument("--door", required=True)
    parser.add_argument("--side", choices=["pushed", "pulled"], required=True, help="the face the robot opens it from")
    parser.add_argument("--robot", default="tiago")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-bearing", type=float, default=0.75, help="rad: bearings from -this to this (1.75 reaches the side-on poses)")
    parser.add_argument("--max-turn", type=float, default=0.9, help="rad: heading turns from -this to this (1.8 reaches the side-on poses)")
    args = parser.parse_args()
    bearings = np.arange(-args.max_bearing, args.max_bearing + 1e-6, BEARING_STEP)
    turns = np.arange(-args.max_turn, args.max_turn + 1e-6, TURN_STEP)
    placement.BasePlacement.candidates = lambda self, *a, **k: []  # type: ignore[method-assign]  # the robot's own pose only
    with World(load_apartment(apartment_path(args.scene)), robot=args.robot) as world:
        door = next(d for d in world.doors if d.spec.name == args.door)
        centre, normal = np.asarray(door.spec.center, dtype=float), np.asarray(door.spec.normal, dtype=float)
        start = centre + (1.0 if args.side == "pulled" else -1.0) * START_OFF * normal  # the normal points where the leaf swings
        layout = EpisodeLayout(args.scene, args.seed, [], [], (float(start[0]), float(start[1]), math.atan2(*(centre - start)[::-1])), shortest_path=math.inf)
        world.apply_layout(layout)
        ctx = SkillContext.start(world, layout, mode="eval", seed=args.seed)
        opening = PhysicalOpening(world, door, OpeningConfig(), np.random.default_rng(args.seed), clear_position(ctx.traversability, door))
        s = opening.session
        s.start, s.normal_joint = s.base(), door.joint_position
        grasp, handle_normal = grasp_geometry(world, door, s.joint)
        pre = grasp + handle_normal * s.config.pregrasp_distance
        shoulder = s.kinematics.shoulder(BasePose(0.0, 0.0, 0.0))[:2]
        facing = math.atan2(-handle_normal[1], -handle_normal[0])
        bands: dict[float, list[int]] = collections.defaultdict(lambda: [0, 0])
        began = time.perf_counter()
        for reach, bearing, turn in itertools.product(REACHES, bearings, turns):
            xy, yaw = placement.pose_around_handle(pre, facing, shoulder, reach, bearing, turn)
            pose = BasePose(float(xy[0]), float(xy[1]), yaw)
            world.robot.set_pose(pose)
            s.restore()
            if s.checker.collisions(check_base=True):
                world.robot.set_pose(s.start)
                s.restore()
                continue
            s.rng = np.random.default_rng(args.seed)
            chosen = opening.choose(pre, grasp, handle_normal)
            opened = not isinstance(chosen[0], OpeningFailure)
            side = placement.towards_hinge(door.spec, xy)
            bands[round(side, 1)][opened] += 1
            outcome = f"opens (rehearsed to {chosen[3][-1][2]:.2f})" if opened else str(chosen[1])
            print(f"reach {reach:.2f} bearing {bearing:+.2f} turn {turn:+.2f} pose ({pose.x:.2f}, {pose.y:.2f}, {pose.yaw:.2f}) towards hinge {side:+.2f}: {outcome}", flush=True)
            world.robot.set_pose(s.start)
            s.restore()
        print(f"\n{args.robot} {args.scene} {args.door} {args.side}: {sum(v[1] for v in bands.values())} of {sum(sum(v) for v in bands.values())} free poses open it ({time.perf_counter() - began:.0f} s)")
        print("m from the doorway's centre towards the hinge: opened / free poses")
        print("  ".join(f"{band:+.1f}: {v[1]}/{v[0] + v[1]}" for band, v in sorted(bands.items())))


if __name__ == "__main__":
    main()
