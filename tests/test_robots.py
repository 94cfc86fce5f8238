"""Both shipped robots load from example-robot-data and drive as their base allows."""

import numpy as np
import pytest

from himos_skills.errors import UnknownNameError
from himos_skills.sim.robots import known_robots, robot_spec
from himos_skills.sim.world import World


def test_unknown_robot_names_the_known_ones() -> None:
    with pytest.raises(UnknownNameError) as err:
        robot_spec("fetch")
    assert "fetch" in str(err.value)
    for name in ("tiago", "tiago_pro"):
        assert name in str(err.value)


def test_two_robots_with_different_kinematics_ship() -> None:
    assert {"tiago", "tiago_pro"} <= set(known_robots())
    assert robot_spec("tiago").drive == "differential"
    assert robot_spec("tiago_pro").drive == "omnidirectional"
    assert robot_spec("tiago").action_dim == 2 and robot_spec("tiago_pro").action_dim == 3


@pytest.mark.parametrize("name", ["tiago", "tiago_pro"])
def test_robot_loads_with_its_arm_tucked_inside_the_footprint(two_rooms, name: str) -> None:
    with World(two_rooms, robot=name) as world:
        robot = world.robot
        assert len(robot.spec.arm_joints) == 7
        client = world.client

        def reach(link: int) -> float:
            lo, hi = client.getAABB(robot.body, link)
            return max(abs(lo[0]), abs(hi[0]), abs(lo[1]), abs(hi[1]))

        arm_links = [robot.joints[name] for name in robot.spec.arm_joints]  # a joint's child link has its index
        assert max(reach(link) for link in arm_links) <= robot.spec.base_radius + 0.02


@pytest.mark.parametrize("name", ["tiago", "tiago_pro"])
def test_the_arm_stays_tucked_while_physics_runs(two_rooms, name: str) -> None:
    """A door swinging steps the whole multibody: the arm must not sag out of its tuck meanwhile."""
    from himos_skills.manipulation.tuck import arm_is_tucked, arm_offset

    with World(two_rooms, robot=name) as world:
        for _ in range(300):
            world.step_physics(force=True)
        assert arm_is_tucked(world.robot), f"the arm sagged {arm_offset(world.robot):.2f} off its tuck"


def test_differential_drive_cannot_move_sideways_but_omnidirectional_can(two_rooms) -> None:
    with World(two_rooms, robot="tiago") as diff:
        diff.robot.set_pose(diff.robot.pose.__class__(2.0, 2.0, 0.0))
        after = diff.robot.integrate(np.array([0.0, 0.0]), 0.1)
        assert (after.x, after.y) == pytest.approx((2.0, 2.0))
    with World(two_rooms, robot="tiago_pro") as omni:
        omni.robot.set_pose(omni.robot.pose.__class__(2.0, 2.0, 0.0))
        after = omni.robot.integrate(np.array([0.0, 1.0, 0.0]), 0.1)
        assert after.x == pytest.approx(2.0)
        assert after.y == pytest.approx(2.0 + 0.1 * omni.robot.spec.max_linear_velocity)


def test_robot_is_invisible_to_its_own_camera(two_rooms) -> None:
    with World(two_rooms) as world:
        world.robot.set_pose(world.robot.pose.__class__(2.0, 2.0, 0.0))
        frame, _ = world.render()
        assert not (frame.body == world.robot.body).any()


def test_a_new_episode_starts_with_every_joint_at_rest(two_rooms) -> None:
    """A physical opening moves head and fingers too; the next episode must not inherit them."""
    with World(two_rooms, robot="tiago") as world:
        robot, client = world.robot, world.client
        gripper = robot.joints[robot.spec.gripper_joints[0]]
        head = robot.joints["head_2_joint"]
        client.resetJointState(robot.body, gripper, 0.5, 0.0)
        client.resetJointState(robot.body, head, 0.3, 0.0)
        robot.set_rest_configuration()
        assert client.getJointState(robot.body, gripper)[0] == pytest.approx(0.0)
        assert client.getJointState(robot.body, head)[0] == pytest.approx(robot.spec.rest_positions["head_2_joint"])


def _extent(world: World, direction: float) -> float:
    """How far the robot (base and tucked arms) reaches from its centre along ``direction`` (rad, robot frame):
    the nearest position of a thin wall, across that direction, that touches nothing (bisection, 1 mm)."""
    import math

    import pybullet as p

    client = world.client
    wall = client.createMultiBody(0.0, client.createCollisionShape(p.GEOM_BOX, halfExtents=[0.002, 1.0, 1.5]))
    orientation = client.getQuaternionFromEuler([0.0, 0.0, direction])
    lo, hi = 0.0, 1.0
    while hi - lo > 1e-3:
        mid = (lo + hi) / 2
        client.resetBasePositionAndOrientation(wall, [mid * math.cos(direction), mid * math.sin(direction), 1.5], orientation)
        lo, hi = (mid, hi) if client.getClosestPoints(world.robot.body, wall, 0.0) else (lo, mid)
    client.removeBody(wall)
    return hi


@pytest.mark.parametrize("name", ["tiago", "tiago_pro"])
def test_the_footprint_in_the_description_is_the_urdfs(two_rooms, name: str) -> None:
    """The planning numbers come from the robot's body, not from another robot's (issue #17)."""
    import math

    with World(two_rooms, robot=name) as world:
        world.robot.set_pose(world.robot.pose.__class__(0.0, 0.0, 0.0))
        spec = world.robot.spec
        measured = {
            "front": _extent(world, 0.0),
            "back": _extent(world, math.pi),
            "half_width": max(_extent(world, math.pi / 2), _extent(world, -math.pi / 2)),
        }
        for key, value in measured.items():
            assert value <= getattr(spec.footprint, key) <= value + 0.02, (key, value)
        # the planning disk covers the width: the robot passes a gap lengthwise
        assert spec.base_radius >= spec.footprint.half_width
