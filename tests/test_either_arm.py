"""A robot with two arms: each has its own kinematics, and the tuck is every arm's.

TIAGo Pro opens with its right arm and turns to its left where no pose lets the right one
(docs/manipulation.md, "Either arm"; the opening itself is tested in
tests/test_physical_opening.py, unseen_02's first bathroom door).
"""

import numpy as np
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient

from himos_skills.manipulation.kinematics import ArmKinematics
from himos_skills.manipulation.tuck import arm_is_tucked, hold_arm, planned_joints, tuck_arm
from himos_skills.sim.robot import BasePose, Robot
from himos_skills.sim.robots import Arm, robot_spec
from himos_skills.sim.world import World


def test_tiago_pro_names_its_left_arm_and_tiago_has_one() -> None:
    pro, tiago = robot_spec("tiago_pro"), robot_spec("tiago")
    assert [arm.end_effector_link for arm in pro.arms] == ["arm_right_tool_link", "arm_left_tool_link"]
    assert pro.arms[0].arm_joints == pro.arm_joints  # the first arm is the one the top-level keys name
    assert [arm.end_effector_link for arm in tiago.arms] == [tiago.end_effector_link]


def test_each_arm_has_its_own_kinematics_mirrored_across_the_body(two_rooms) -> None:
    with World(two_rooms, robot="tiago_pro") as world:
        right, left = (ArmKinematics(world.robot, arm) for arm in world.robot.spec.arms)
        assert left.joint_names == planned_joints(world.robot, world.robot.spec.arms[1])
        assert left.joint_names[0] == right.joint_names[0] == "torso_lift_joint"  # the torso is shared
        base = BasePose(2.0, 2.0, 0.0)
        shoulders = right.shoulder(base), left.shoulder(base)
        assert shoulders[0][1] < base.y < shoulders[1][1]  # right shoulder to the right of the base, left to the left
        assert shoulders[0][0] == pytest.approx(shoulders[1][0], abs=1e-6) and shoulders[0][1] - base.y == pytest.approx(base.y - shoulders[1][1], abs=1e-6)
        # the left arm's IK reaches a point ahead and to the left, and its forward kinematics agrees
        target = np.array([2.55, 2.25, 0.9])
        solution = left.solve(left.rest, target, None, base, require_axis=False)
        world.robot.set_pose(base)
        assert solution.success and np.linalg.norm(left.forward(solution.q, base)[0] - target) < 0.01
        assert np.allclose(right.read_pybullet()[1:], right.rest[1:])  # solving for one arm leaves the other where it is


def test_the_tuck_is_every_arms_and_the_arm_that_is_out_goes_home(two_rooms) -> None:
    """Navigation asks whether the arm is tucked before the base moves: after the left arm
    opened something, the left arm is the one out, and the tuck brings it back."""
    with World(two_rooms, robot="tiago_pro") as world:
        world.robot.set_pose(BasePose(2.0, 2.0, 0.0))
        left = ArmKinematics(world.robot, world.robot.spec.arms[1])
        out = left.rest.copy()
        out[1:4] += np.array([0.4, 0.3, -0.3])  # the left arm lifted off its fold
        hold_arm(world, left, out)
        assert not arm_is_tucked(world.robot)
        steps = tuck_arm(world)
        try:
            while True:
                next(steps)
        except StopIteration as done:
            assert done.value is None, done.value
        assert arm_is_tucked(world.robot)
        assert np.allclose(left.read_pybullet(), left.rest, atol=1e-6)


def test_a_robot_file_whose_other_arm_the_urdf_lacks_is_refused_by_name() -> None:
    spec = robot_spec("tiago_pro")
    broken = spec.model_copy(update={"other_arms": [Arm(end_effector_link="arm_middle_tool_link", arm_joints=spec.other_arms[0].arm_joints)]})
    client = BulletClient(connection_mode=pybullet.DIRECT)
    try:
        with pytest.raises(ValueError, match="arm_middle_tool_link"):
            Robot(client, broken)
    finally:
        client.disconnect()
