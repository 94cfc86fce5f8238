"""What every phase of a physical opening shares: its typed failures, configuration and result.

The numbers that belong to one phase live in that phase's module (placement, rehearsal,
push, release); those several phases read are here.
"""

from __future__ import annotations

import enum
from collections.abc import Generator
from dataclasses import dataclass

from himos_skills.manipulation.arm_planner import PLAN_CHECK_BUDGET, PLAN_TIME_LIMIT

APPROACH_STEP = 0.01  # m per IK solve on the straight approach to the handle (and the retreat from it)
APPROACH_STEPS_PER_TICK = 3  # IK solves per low-level step on the approach (3 cm per 0.1 s)
GOAL_TOLERANCE = 0.5  # of an increment: the object lags the gripper a little, this close is there
FOLLOW_MODES = ("straight", "turn")  # how the base follows the handle, rehearsed in this order (rehearsal.Rehearsal.follow)
# how the gripper's axis follows a hinged part's handle: turning with the part (first), or
# kept where it grasped; with the axis turning, TIAGo's wrist met the latch-side jamb of a
# corridor door at 0.36 rad in every rehearsal (unseen_06); kept, it pushed the door open
WRIST_MODES = ("with_part", "kept")


class OpeningFailure(enum.Enum):
    """Why a physical opening failed."""

    NO_PLAN = "no_plan"  # no collision-free arm path to the pre-grasp pose or back to the rest
    IK_FAILURE = "ik_failure"  # no arm configuration for the pre-grasp, the approach or an increment
    LOST_GRASP = "lost_grasp"  # the handle stayed behind the gripper (locked door, object blocked)
    COLLISION = "collision"  # the next arm or base motion would hit something
    JOINT_LIMIT = "joint_limit"  # the object or an arm joint hit its limit before the object was open


@dataclass(frozen=True)
class OpeningConfig:
    """Parameters of the physical opening (docs/manipulation.md)."""

    pregrasp_distance: float = 0.12  # m out from the grasp point along the handle's normal
    door_increment: float = 0.04  # rad of the object's joint per IK solve (doors and cabinets)
    drawer_increment: float = 0.015  # m of the drawer's slide per IK solve
    door_margin: float = 0.25  # rad past the open threshold to aim for (doors and cabinets)
    drawer_margin: float = 0.08  # m past the open threshold to aim for (drawers)
    base_step: float = 0.05  # m the base moves per correction
    base_tries: int = 4  # base corrections per increment before giving up
    grasp_force: float = 400.0  # N the grasp constraint may exert (hold torques are 5 N m; locked ones 1e5)
    lost_grasp_distance: float = 0.04  # m between gripper and handle that counts as a lost grasp
    plan_checks: int = PLAN_CHECK_BUDGET  # validity checks per RRTConnect query (the budget; load-independent)
    plan_time: float = PLAN_TIME_LIMIT  # s of wall clock per query at most (a safety cap)
    door_accept_margin: float = 0.1  # rad past the open threshold at which a push the arm cannot continue counts as done
    drawer_accept_margin: float = 0.02  # m past the open threshold, the same for a drawer
    ik_restarts: int = 40  # random IK seeds for the pre-grasp pose at the start
    max_ticks: int = 300  # low-level steps the whole opening may take
    # the omnidirectional base's side-on push poses for room doors and the turning spots that reach
    # them (placement.side_on_candidates, planning.turning_spots.TurningSpots): Pro's corridor doors
    # open from every pose where episodes had failed; with them, Pro's episodes opened 99 % of
    # pushes (without: 70 %) at the same success (docs/results.md, "Corridor moves on by default").
    # A differential base ignores them
    corridor_moves: bool = True
    # a room door that swings towards the robot and that no pose pulls open is pulled ajar
    # (routine.PULL_AJAR), let go, and pushed on from its other face by the skill
    # (OpenInstance's push-on): Pro's 0.77 m base cannot back away round the hinge of
    # unseen_02's first bathroom door, which no pose of a 99-pose grid pulls open
    pull_ajar: bool = True
    # a robot with more than one arm (RobotSpec.other_arms) searches phase 1 again with each
    # other arm where the first finds no pose, before a door is pulled only ajar: TIAGo Pro's
    # left arm pulls open the doors whose handle sweeps across its chest (docs/manipulation.md,
    # "Either arm"); off, the first arm only, as before
    other_arms: bool = True
    # an omnidirectional base plans its way in SE(2) (planning.base_escape, OMPL RRTConnect) to the
    # placement's poses that no straight, turned or routed drive reaches, once the poses it does
    # reach have all failed (OpeningSession.planned_legs): TIAGo Pro got past a drawer it had opened
    # beside a door to the poses that pull it open. A differential base ignores it
    planned_approaches: bool = True
    # the arm planner's searches check states on a coal mirror of the PyBullet checker
    # (manipulation/coal_checker.py), their paths re-checked on PyBullet's; off, every check is
    # PyBullet's, as before (docs/manipulation.md, "The arm planner")
    mirrored_search: bool = True
    # a door that no pose opens, not even ajar, is pulled or pushed a little (routine.LOCK_PROBE)
    # where the base reaches the handle: a locked one is then felt held fast and given up, where
    # before it failed on the rehearsal of the whole swing, try after try (TIAGo Pro's HIMOS
    # episodes: 40 of 166 tries of locked doors failed so, 22-35 s of wall time each; docs/manipulation.md)
    feel_lock: bool = True


@dataclass(frozen=True)
class OpeningResult:
    """What happened: ``opened`` is read from the object's joint."""

    opened: bool
    failure: OpeningFailure | None
    message: str
    joint_position: float
    ticks: int
    base_travel: float  # m the base moved while opening
    arm_tucked: bool = True  # the arm ended in its tuck (if not, navigation tucks it before the base moves, or refuses to)
    ajar: bool = False  # a room door pulled only ajar (OpeningConfig.pull_ajar): not open, to be pushed on from its other face
    # the grasped object did not move under the push or pull (a locked door, or one held by
    # something): what the robot felt, so no other try from anywhere moves it
    held_fast: bool = False
    lock_probe: bool = False  # no pose opened the door, not even ajar: it was moved a little to feel whether it is locked (OpeningConfig.feel_lock)
    planned_approach: bool = False  # the base reached the pose of the last execution along an SE(2)-planned path (OpeningConfig.planned_approaches)
    arm: str = ""  # where the opening last used one of the robot's other arms (its first found no pose): that arm's end-effector link; "" for the first arm


OpeningSteps = Generator[float, None, OpeningResult]
Reason = tuple[OpeningFailure, str]  # a typed failure and its message
