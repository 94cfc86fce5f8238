"""Physical opening: OMPL arm plan, grasp, push or pull with IK, success read from the joint.

Both shipped robots open a drawer from the pose navigation delivers; a handle out of reach
and a locked door fail with typed reasons.
"""

import math

import numpy as np
import pytest
from conftest import make_context

from himos_skills.manipulation.opening import OpeningFailure, open_physically, run_opening, step_world
from himos_skills.sim.episode import ContainerPlacement
from himos_skills.sim.robot import BasePose
from himos_skills.sim.semantics import SemanticClass
from himos_skills.skills.builtin import OpenInstance
from himos_skills.skills.outcome import FailureReason, Status

DRAWER = ContainerPlacement("drawer", 2.0, 0.31, np.pi / 2)


@pytest.fixture(params=["tiago", "tiago_pro"])
def world(request, two_rooms):
    from himos_skills.sim.world import World

    with World(two_rooms, robot=request.param) as w:
        yield w


def test_the_skill_opens_a_drawer_physically(world) -> None:
    ctx = make_context(world, containers=[DRAWER], start=(2.0, 1.6, -np.pi / 2))
    slot = next(m.slot for m in ctx.registry.mapped(SemanticClass.CONTAINER))
    outcome = OpenInstance(opening="physical", failure_probability=0.0).run(ctx, slot=slot)
    drawer = world.containers[0]
    assert outcome.status == Status.SUCCESS, outcome.message
    assert drawer.joint_position > drawer.open_threshold  # read from the joint
    arm = [world.client.getJointState(world.robot.body, world.robot.joints[n])[0] for n in world.robot.spec.arm_joints]
    rest = [world.robot.spec.rest_positions[n] for n in world.robot.spec.arm_joints]
    assert np.allclose(arm, rest, atol=1e-3)  # the arm is back in its tuck
    assert not world.robot_in_collision()


def test_a_handle_out_of_reach_fails_with_a_typed_reason(world) -> None:
    world.apply_layout(_layout())
    drawer = world.containers[0]
    world.robot.set_pose(BasePose(2.0, 2.6, -math.pi / 2))  # 2 m from the drawer, facing it
    from himos_skills.manipulation.opening import OpeningConfig

    result = run_opening(open_physically(world, drawer, OpeningConfig(base_tries=0)), lambda: step_world(world))
    assert not result.opened and result.failure == OpeningFailure.IK_FAILURE
    assert drawer.joint_position == pytest.approx(0.0, abs=1e-3)


def _layout():
    from himos_skills.sim.episode import EpisodeLayout

    return EpisodeLayout("two_rooms", 0, [DRAWER], [], (2.0, 1.6, -np.pi / 2), shortest_path=math.inf)


def test_physical_failures_map_onto_skill_reasons() -> None:
    from himos_skills.skills.builtin.open_instance import PHYSICAL_FAILURES

    assert PHYSICAL_FAILURES[OpeningFailure.NO_PLAN] == FailureReason.PLANNING
    assert PHYSICAL_FAILURES[OpeningFailure.IK_FAILURE] == FailureReason.PLANNING
    assert {PHYSICAL_FAILURES[f] for f in (OpeningFailure.LOST_GRASP, OpeningFailure.COLLISION, OpeningFailure.JOINT_LIMIT)} == {FailureReason.EXECUTION}
