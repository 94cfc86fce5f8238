"""The arm's tuck: whether the arm is in it, and a planned, collision-checked way back to it.

A base that drives with the arm out sweeps the arm through walls and doorways that the
traversability map only cleared for the tucked footprint (a TIAGo Pro episode drove on after
an opening found no way back and collided 720 times). The physical opening tucks the arm
before it returns; where even that found no path, navigation (``skills.motion.go_to``) asks
:func:`arm_is_tucked` first and tucks the arm with :func:`tuck_arm` before it moves the base,
or refuses to move it.
"""

from __future__ import annotations

from collections.abc import Generator

import numpy as np
import pybullet as p

from himos_skills.manipulation.arm_planner import PLAN_CHECK_BUDGET, PLAN_TIME_LIMIT, CollisionChecker, interpolate, plan_arm_motion
from himos_skills.manipulation.kinematics import ArmKinematics
from himos_skills.sim.robot import ARM_HOLD_FORCE, Robot
from himos_skills.sim.robots import Arm
from himos_skills.sim.world import World

# rad (m for the torso) any planned joint may lie off its rest position in the tuck: the
# position motors hold the arm within ~1e-3 of it; an arm that is out lies tenths off
TUCK_TOLERANCE = 0.05
TUCK_TRIES = 3  # plans from where the arm is to the tuck, the check budget growing with each


def planned_joints(robot: Robot, arm: Arm | None = None) -> list[str]:
    """The joints the arm planner moves for ``arm`` (default: the first): the torso lift, then the arm's joints, in its order."""
    arm = arm if arm is not None else robot.spec.arms[0]
    return [robot.spec.torso_joint, *arm.arm_joints]


def _offset(robot: Robot, names: list[str]) -> float:
    now = np.array([robot.client.getJointState(robot.body, robot.joints[n])[0] for n in names])
    rest = np.array([robot.spec.rest_positions.get(n, 0.0) for n in names])
    return float(np.abs(now - rest).max())


def arm_offset(robot: Robot) -> float:
    """How far the torso and every arm are from their rest positions: the largest joint's offset (rad or m)."""
    return max(_offset(robot, planned_joints(robot, arm)) for arm in robot.spec.arms)


def arm_is_tucked(robot: Robot) -> bool:
    """Whether the torso and every arm are in the rest configuration (within ``TUCK_TOLERANCE``)."""
    return arm_offset(robot) <= TUCK_TOLERANCE


def hold_arm(world: World, kinematics: ArmKinematics, q: np.ndarray) -> None:
    """Set the arm kinematically and hold it there with stiff position motors.

    The robot's multibody is simulated too: without motors holding them, the arm joints
    would sag under gravity during every physics step (TIAGo's by 2 rad in 300 steps).
    """
    q = np.asarray(q, dtype=float)
    kinematics.write_pybullet(q)
    joints = kinematics.pybullet_joints
    world.client.setJointMotorControlArray(world.robot.body, joints, p.POSITION_CONTROL, targetPositions=q.tolist(), forces=[ARM_HOLD_FORCE] * len(joints))


def tuck_arm(
    world: World, checker: CollisionChecker | None = None, time_limit: float = PLAN_TIME_LIMIT, max_checks: int = PLAN_CHECK_BUDGET
) -> Generator[None, None, str | None]:
    """Plan from where the arm is to the tuck (OMPL RRTConnect, collision-checked) and execute it, one step per yield.

    Returns None once the arm is tucked, else why it could not be (it then stays where it
    was). Up to ``TUCK_TRIES`` plans, the check budget growing with each: the way back from
    beside an open door is narrow. TIAGo's padding box around the hand is left out of the
    checks if the arm cannot even start with it (the real hand links stay in); a start that
    still touches something is moved out of the touch by the planner first
    (``arm_planner.leave_contact``). A tuck that itself touches something here cannot be
    reached from this base pose: the opening's retract moves the base for that
    (``Release.poses_with_a_free_tuck``); navigation does not move a base with the arm out.
    """
    if checker is None:  # the arm that is out (a robot with two may have opened with either), else the first
        robot = world.robot
        out = [arm for arm in robot.spec.arms if _offset(robot, arm.arm_joints) > TUCK_TOLERANCE]
        kinematics = ArmKinematics(robot, out[0] if out else None)
        why = yield from tuck_arm(world, CollisionChecker(world, kinematics), time_limit, max_checks)
        if why is None and len(out) > 1:  # both out: the other after the first
            why = yield from tuck_arm(world, None, time_limit, max_checks)
        return why
    kinematics = checker.kinematics
    start = kinematics.read_pybullet()
    if checker.collisions(start) and not checker.ignore_padding:
        checker.ignore_padding = True
        if checker.collisions(start):
            checker.ignore_padding = False
    status = "not planned"
    for attempt in range(1, TUCK_TRIES + 1):
        plan = plan_arm_motion(checker, start, kinematics.rest, time_limit, max_checks * attempt)
        if plan.found:
            for q in interpolate(plan.path)[1:]:
                hold_arm(world, kinematics, q)
                yield
            return None
        status = plan.status
        if status.startswith("the start configuration touches") or status.startswith("the goal configuration touches"):
            break  # another search will not change that
    kinematics.write_pybullet(start)
    return f"no collision-free arm path to the tuck ({status})"
