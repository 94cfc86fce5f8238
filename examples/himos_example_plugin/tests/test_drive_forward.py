"""The plug-in skill that drives the base: what tuck_before_moving and ctx.drive return, used as docs/plugins.md shows."""

import numpy as np
import pytest

from himos_skills.paths import APARTMENTS_DIR
from himos_skills.manipulation.kinematics import ArmKinematics
from himos_skills.manipulation.tuck import arm_is_tucked, hold_arm
from himos_skills.skills.check import check_skill, default_context_factory
from himos_skills.skills.motion import tuck_before_moving
from himos_skills.skills.outcome import FailureReason, RewardComponent, Status
from himos_skills.tree.registry import skill_class

from himos_example_plugin.drive_forward import DriveForward


@pytest.fixture(scope="module")
def make():
    factory = default_context_factory(scene="seen_01", num_objects=1)
    yield factory
    factory.world.close()


@pytest.fixture(scope="module")
def make_v1():
    """The v1 home the distances below were measured in (issue #18 kept it in sim/apartments/v1)."""
    factory = default_context_factory(scene=str(APARTMENTS_DIR / "v1" / "seen_01.yaml"), num_objects=1)
    yield factory
    factory.world.close()


def test_passes_check_skill_with_its_failures_counted(make) -> None:
    report = check_skill(DriveForward(), make_context=make, seeds=(0, 1))
    assert report.ok
    assert report.counts() == "2 runs: 1 successes; failures: execution 1"  # seed 1 starts 0.3 m from furniture


def test_tuck_before_moving_returns_a_success_without_a_step_when_the_arm_is_tucked(make) -> None:
    ctx = make(0)
    steps = ctx.steps
    generator = tuck_before_moving(ctx)
    with pytest.raises(StopIteration) as stop:
        next(generator)  # returns at once: nothing to yield
    execution = stop.value.value
    assert execution.status == Status.SUCCESS and execution.message == "the arm is tucked"
    assert ctx.steps == steps


def test_an_arm_left_out_is_tucked_before_the_base_drives(make_v1) -> None:
    ctx = make_v1(0)
    kinematics = ArmKinematics(ctx.world.robot)
    raised = np.array(kinematics.rest, dtype=float)
    raised[0] += 0.2  # the torso lifted 0.2 m, as an opening could leave it
    hold_arm(ctx.world, kinematics, raised)
    watched: list[tuple[bool, float, float]] = []
    ctx.on_step.append(lambda c: watched.append((arm_is_tucked(c.world.robot), c.pose.x, c.pose.y)))
    start = (ctx.pose.x, ctx.pose.y)
    outcome = DriveForward().run(ctx)
    assert outcome.succeeded and arm_is_tucked(ctx.world.robot)
    tucking = [w for w in watched if not w[0]]
    assert tucking and all((x, y) == start for _, x, y in tucking)  # the tuck's steps did not move the base
    assert outcome.duration == len(watched) > 5  # 5 steps drive 0.5 m at 1.0 m/s; the tuck took its own


def test_drive_returns_what_the_step_did_and_a_collision_stops_the_skill(make_v1) -> None:
    ctx = make_v1(0)
    outcome = DriveForward(distance=3.0).run(ctx)
    assert outcome.status == Status.FAILURE and outcome.reason == FailureReason.EXECUTION
    assert outcome.message.startswith("blocked after 1.6")
    assert outcome.path_length == pytest.approx(float(outcome.message.split()[2]), abs=0.01)  # BaseStep.moved summed
    assert outcome.rewards[RewardComponent.COLLISION] == pytest.approx(-0.1)  # the one collided step


def test_registered_by_entry_point() -> None:
    assert skill_class("drive_forward") is DriveForward


def test_one_drive_step_reports_metres_moved_and_no_collision(make) -> None:
    from himos_skills.sim.world import BaseStep

    ctx = make(0)
    spec = ctx.world.robot.spec
    command = np.zeros(spec.action_dim, dtype=np.float32)
    command[0] = 1.0
    steps, path = ctx.steps, ctx.task.path_length
    step = ctx.drive(command)
    assert isinstance(step, BaseStep) and not step.collided
    assert step.moved == pytest.approx(spec.max_linear_velocity * ctx.world.config.control_dt)
    assert ctx.steps == steps + 1 and ctx.task.path_length - path == pytest.approx(step.moved)
