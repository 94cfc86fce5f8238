"""Physical opening: OMPL arm plan, grasp, push or pull with IK, success read from the joint.

Both shipped robots open a drawer from the pose navigation delivers; a handle out of reach
and a locked door fail with typed reasons.
"""

import math

import numpy as np
import pybullet
import pytest
from conftest import block_the_tuck, make_context

from himos_skills.manipulation.opening import OpeningFailure, open_physically, run_opening, step_world
from himos_skills.manipulation.tuck import arm_is_tucked
from himos_skills.sim.episode import ContainerPlacement
from himos_skills.sim.robot import BasePose
from himos_skills.sim.semantics import SemanticClass
from himos_skills.skills.builtin import OpenInstance
from himos_skills.skills.outcome import FailureReason, Status
from himos_skills.skills.traversability import keeps_connections

DRAWER = ContainerPlacement("drawer", 2.0, 0.31, np.pi / 2)


@pytest.fixture(params=["tiago", "tiago_pro"])
def world(request, two_rooms):
    from himos_skills.sim.world import World

    with World(two_rooms, robot=request.param) as w:
        yield w


def test_the_skill_opens_a_drawer_physically(world) -> None:
    ctx = make_context(world, containers=[DRAWER], start=(2.0, 1.6, -np.pi / 2))
    slot = next(m.slot for m in ctx.registry.mapped(SemanticClass.CONTAINER))
    arrival: list = []
    ctx.on_step.append(lambda c: arrival.append(c.pose) if c.last_step == "wait" and not arrival else None)  # the opening's first tick
    outcome = OpenInstance(opening="physical", failure_probability=0.0).run(ctx, slot=slot)
    drawer = world.containers[0]
    assert outcome.status == Status.SUCCESS, outcome.message
    assert drawer.joint_position > drawer.open_threshold  # read from the joint
    assert outcome.message == f"opened the drawer physically to {drawer.joint_position:.2f} m"  # what himos run prints
    arm = [world.client.getJointState(world.robot.body, world.robot.joints[n])[0] for n in world.robot.spec.arm_joints]
    rest = [world.robot.spec.rest_positions[n] for n in world.robot.spec.arm_joints]
    assert np.allclose(arm, rest, atol=1e-3)  # the arm is back in its tuck
    assert not world.robot_in_collision()
    # what the episode record keeps of the opening (benchmarks/openings_in_episodes.py)
    details = outcome.details
    assert (details["opening"], details["stage"], details["kind"], details["opened"]) == ("physical", "opening", "drawer", True)
    assert details["object"] == world.body_name(drawer.body) and details["joint_position"] == round(drawer.joint_position, 3)
    assert details["opening_ticks"] > 0 and details["wall_time"] > 0
    assert np.allclose(details["base_pose"][:2], arrival[0].xy, atol=0.06)  # where it stood when the opening began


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

    # every physical failure is a failed try (the selectors retry it), none a sign the object is unreachable
    assert set(PHYSICAL_FAILURES) == set(OpeningFailure)
    assert set(PHYSICAL_FAILURES.values()) == {FailureReason.EXECUTION}


def test_arm_planning_is_budgeted_in_checks_not_seconds(world) -> None:
    """RRTConnect stops after its check budget, long before a generous wall-clock cap: plans do not depend on the machine's load.

    A band of torso heights is made invalid, so start (torso 0.15 m) and goal (0.30 m) lie
    in disconnected halves and no plan exists: only the budget can end the search.
    """
    from himos_skills.manipulation.arm_planner import CollisionChecker, plan_arm_motion
    from himos_skills.manipulation.kinematics import ArmKinematics

    world.apply_layout(_layout())
    world.robot.set_pose(BasePose(2.0, 1.6, -math.pi / 2))
    kinematics = ArmKinematics(world.robot)
    checker = CollisionChecker(world, kinematics)
    collision_free = checker.valid
    checker.valid = lambda q: not 0.2 < q[0] < 0.25 and collision_free(q)  # type: ignore[method-assign]
    goal = kinematics.rest.copy()
    goal[0] = 0.3
    assert checker.valid(goal)
    plan = plan_arm_motion(checker, kinematics.rest, goal, time_limit=600.0, max_checks=300)
    assert not plan.found
    assert plan.checks < 2000 and plan.seconds < 60.0


def test_the_turning_base_carries_the_handle_with_it(world) -> None:
    """Turning with a door's arc keeps the handle where it was in the robot's frame (differential: along the new heading)."""
    from himos_skills.manipulation.opening import ObjectJoint, OpeningConfig
    from himos_skills.manipulation.opening.rehearsal import Rehearsal
    from himos_skills.manipulation.opening.session import OpeningSession

    world.apply_layout(_layout_with("cabinet"))
    world.robot.set_pose(BasePose(2.0, 1.3, -math.pi / 2 + 0.2))
    cabinet = world.containers[0]
    opening = Rehearsal(OpeningSession(world, cabinet, OpeningConfig(), np.random.default_rng(0)))
    joint = ObjectJoint(world, cabinet)
    handle = np.array(world.client.getLinkState(cabinet.body, cabinet.handle_link)[4])
    target = joint.move_point(handle, 0.04)
    before = world.robot.pose
    after = opening.turning_move(handle, target, 0.04)
    assert after is not None and after != before

    def in_robot_frame(point: np.ndarray, pose: BasePose) -> np.ndarray:
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        d = point[:2] - pose.xy
        return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])

    assert np.allclose(in_robot_frame(handle, before), in_robot_frame(target, after), atol=1e-9)
    if world.robot.spec.drive == "differential":  # it turned on the spot and then drove along its heading
        step = after.xy - before.xy
        assert abs(step[0] * math.sin(after.yaw) - step[1] * math.cos(after.yaw)) < 1e-9


def _layout_with(kind: str):
    from himos_skills.sim.episode import EpisodeLayout

    return EpisodeLayout("two_rooms", 0, [ContainerPlacement(kind, 2.0, 0.31, np.pi / 2)], [], (2.0, 1.6, -np.pi / 2), shortest_path=math.inf)


def _arm_out(world, point: np.ndarray, collision_free: bool) -> np.ndarray:
    """Put the arm out, its gripper at ``point`` (a seeded IK solution), held there as an opening leaves it."""
    from himos_skills.manipulation.arm_planner import CollisionChecker
    from himos_skills.manipulation.kinematics import ArmKinematics
    from himos_skills.manipulation.tuck import hold_arm

    kinematics = ArmKinematics(world.robot)
    checker = CollisionChecker(world, kinematics)
    accept = checker.valid if collision_free else (lambda q: bool(checker.collisions(q)))
    solution = kinematics.solve_with_restarts(kinematics.rest, point, None, world.robot.pose, np.random.default_rng(0), 32, accept=accept)
    assert solution.success, "no arm configuration for the test"
    hold_arm(world, kinematics, solution.q)
    return solution.q


def _run_watching_the_arm(ctx, steps):
    """Run a skill's step generator; returns its outcome and whether the base ever moved while the arm was out."""
    from himos_skills.manipulation.tuck import arm_is_tucked

    start, moved_with_arm_out = ctx.pose, False
    while True:
        try:
            next(steps)
        except StopIteration as stop:
            return stop.value, moved_with_arm_out
        if not arm_is_tucked(ctx.world.robot) and np.linalg.norm(ctx.pose.xy - start.xy) > 1e-6:
            moved_with_arm_out = True


def _drive(ctx, goal):
    """Run go_to in drive mode, watching the arm."""
    from himos_skills.skills.motion import go_to

    return _run_watching_the_arm(ctx, go_to(ctx, goal, "drive", 300))


def test_navigation_tucks_the_arm_before_the_base_moves(world) -> None:
    """An arm left out (an opening that found no way back) is tucked, planned and collision-checked, before the base drives."""
    from himos_skills.manipulation.tuck import arm_is_tucked
    from himos_skills.skills.motion import Goal

    ctx = make_context(world, start=(1.5, 2.0, 0.0))
    _arm_out(world, np.array([2.1, 2.0, 0.9]), collision_free=True)
    assert not arm_is_tucked(world.robot)
    outcome, moved_with_arm_out = _drive(ctx, Goal((1.0, 1.5), 0.2))
    assert outcome.status == Status.SUCCESS, outcome.message
    assert not moved_with_arm_out
    assert arm_is_tucked(world.robot)
    assert np.linalg.norm(ctx.pose.xy - np.array([1.0, 1.5])) < 0.35  # and then it drove there


def test_navigation_takes_a_hand_pressed_into_the_table_out_of_it_before_the_base_moves(world) -> None:
    """A start in contact is left first (``arm_planner.leave_contact``), never deeper into what it
    touches: TIAGo Pro's arm, left out against its other arm or the cabinet it opened, had stalled
    two episodes (unseen_05, unseen_06, seed 1)."""
    from himos_skills.manipulation.tuck import arm_is_tucked
    from himos_skills.skills.motion import Goal

    ctx = make_context(world, start=(2.0, 1.95, math.pi / 2))  # facing the table (y 2.6-3.4, 0.75 m high)
    _arm_out(world, np.array([2.0, 2.75, 0.7]), collision_free=False)
    outcome, moved_with_arm_out = _drive(ctx, Goal((1.0, 1.5), 0.2))
    assert outcome.status == Status.SUCCESS, outcome.message
    assert not moved_with_arm_out and arm_is_tucked(world.robot)
    assert not world.robot_in_collision()


def test_navigation_refuses_to_drive_with_the_arm_out_and_no_way_back(world) -> None:
    """With the tuck itself blocked (a box where the tucked hand rests) the base stays where it is."""
    from himos_skills.manipulation.kinematics import ArmKinematics
    from himos_skills.manipulation.tuck import arm_is_tucked
    from himos_skills.skills.motion import Goal

    ctx = make_context(world, start=(1.5, 2.0, 0.0))
    block_the_tuck(world)
    q = _arm_out(world, np.array([2.1, 2.0, 0.9]), collision_free=True)
    start = ctx.pose
    outcome, moved_with_arm_out = _drive(ctx, Goal((1.0, 1.5), 0.2))
    assert outcome.status == Status.FAILURE and outcome.reason == FailureReason.EXECUTION
    assert "no collision-free arm path to the tuck" in outcome.message
    assert not moved_with_arm_out and ctx.pose == start
    assert not arm_is_tucked(world.robot)
    assert np.allclose(ArmKinematics(world.robot).read_pybullet(), q, atol=1e-6)  # the arm stayed where it was


def test_the_base_travel_of_an_arm_motion_counts_in_the_path_length(world) -> None:
    """A physical opening moves the base kinematically and yields the metres of each step: SPL must see them."""
    from himos_skills.skills.motion import play_motion

    ctx = make_context(world, start=(1.5, 2.0, 0.0))

    def following_the_door():
        for moved in (0.1, 0.0, 0.25):
            yield moved
        return "done"

    before_length, before_steps = ctx.task.path_length, ctx.steps
    player = play_motion(ctx, following_the_door(), "opening")
    with pytest.raises(StopIteration) as stop:
        while True:
            next(player)
    assert stop.value.value == ("done", None)
    assert ctx.steps - before_steps == 3
    assert ctx.task.path_length - before_length == pytest.approx(0.35)


def _explore_locally(ctx):
    """Run the local exploration skill, watching the arm."""
    from himos_skills.skills.builtin import LocalExploration

    return _run_watching_the_arm(ctx, LocalExploration().execute(ctx, {}))


def test_local_exploration_tucks_the_arm_before_the_base_moves(world) -> None:
    """Local exploration drives the base itself: an arm left out is tucked first, as navigation does."""
    from himos_skills.manipulation.tuck import arm_is_tucked

    ctx = make_context(world, start=(1.5, 2.0, 0.0))
    _arm_out(world, np.array([2.1, 2.0, 0.9]), collision_free=True)
    outcome, moved_with_arm_out = _explore_locally(ctx)
    assert outcome.status == Status.SUCCESS, outcome.message
    assert not moved_with_arm_out and arm_is_tucked(world.robot)
    assert np.linalg.norm(ctx.pose.xy - np.array([1.5, 2.0])) > 0.05  # and then it explored


def test_local_exploration_does_not_drive_with_the_arm_out_and_no_way_back(world) -> None:
    """With the tuck blocked the local explorer fails with a typed reason and the base stays put."""
    ctx = make_context(world, start=(1.5, 2.0, 0.0))
    block_the_tuck(world)
    _arm_out(world, np.array([2.1, 2.0, 0.9]), collision_free=True)
    start = ctx.pose
    outcome, moved_with_arm_out = _explore_locally(ctx)
    assert outcome.status == Status.FAILURE and outcome.reason == FailureReason.EXECUTION
    assert "no collision-free arm path to the tuck" in outcome.message
    assert not moved_with_arm_out and ctx.pose == start


def test_a_room_door_that_swings_towards_the_robot_is_pulled_open(world) -> None:
    """From the far side of the two-room door (it opens into the right room) the robot pulls the leaf past 1.1 rad."""
    ctx = make_context(world, start=(5.4, 2.0, math.pi))
    slot = next(m.slot for m in ctx.registry.mapped(SemanticClass.DOOR))
    outcome = OpenInstance(opening="physical", failure_probability=0.0).run(ctx, slot=slot)
    door = world.doors[0]
    assert outcome.status == Status.SUCCESS, outcome.message
    assert door.joint_position > door.open_threshold  # read from the joint
    assert not world.robot_in_collision()
    # open far enough for the navigation planner to pass the doorway beside the leaf
    assert keeps_connections(ctx.traversability, door)


def test_a_door_pulled_short_of_its_clear_position_is_pushed_on_from_its_other_face(two_rooms, monkeypatch: pytest.MonkeyPatch) -> None:
    """The skill pushes a pulled door on when its clear position lies beyond what the pull gave.

    In the open two-room doorway the pull itself follows the handle to 1.72 rad; here it is
    held to its usual aim (1.35 rad, as where the arm cannot follow further), and 1.6 rad is asked for."""
    from himos_skills.sim.world import World
    from himos_skills.skills.builtin import open_instance

    monkeypatch.setattr(open_instance, "clear_position", lambda cache, door: 1.6)
    opening = open_instance.open_physically
    monkeypatch.setattr(open_instance, "open_physically", lambda *a, aim=None, push=False, **k: opening(*a, aim=aim if push else None, push=push, **k))
    with World(two_rooms, robot="tiago") as world:
        ctx = make_context(world, start=(5.4, 2.0, math.pi))
        slot = next(m.slot for m in ctx.registry.mapped(SemanticClass.DOOR))
        outcome = OpenInstance(opening="physical", failure_probability=0.0).run(ctx, slot=slot)
        door = world.doors[0]
        assert outcome.status == Status.SUCCESS, outcome.message
        assert outcome.details["kind"] == "door pulled" and outcome.details["push_on"] == "pushed"
        assert door.joint_position >= 1.6 - 0.03 and outcome.details["joint_position"] == round(door.joint_position, 3)
        assert not world.robot_in_collision()


def test_an_opening_ended_mid_pull_lets_go_and_the_next_episode_starts_untethered(world) -> None:
    """An episode that ends while the arm holds a handle (every target found, or out of steps) closes the opening.

    Its grasp constraint used to outlive the episode: the pooled drawer or cabinet stayed
    tethered to where the gripper had been, and the next episode that placed it could not open
    it past that point (a cabinet door stopped at 0.68 rad three times, where it opens alone).
    """
    world.apply_layout(_layout())
    drawer = world.containers[0]
    world.robot.set_pose(BasePose(2.0, 1.6, -math.pi / 2))
    steps = open_physically(world, drawer)
    while world.client.getNumConstraints() == 0:  # up to the grasp
        next(steps)
        step_world(world)
    for _ in range(3):  # into the pull
        next(steps)
        step_world(world)
    steps.close()  # what an episode's end does to a running skill
    assert world.client.getNumConstraints() == 0
    held = drawer.joint_position
    for _ in range(20):
        step_world(world)
    assert drawer.joint_position == pytest.approx(held, abs=1e-3)  # let go and held where it was
    # a constraint some other skill left behind does not outlive the episode either
    world.client.createConstraint(drawer.body, drawer.joint, -1, -1, pybullet.JOINT_POINT2POINT, [0, 0, 0], [0, 0, 0], [2.0, 0.8, 0.4])
    world.apply_layout(_layout())
    assert world.client.getNumConstraints() == 0


@pytest.mark.parametrize("other_arms", [False, True], ids=["right arm only", "either arm"])
def test_a_door_the_right_arm_cannot_pull_open_is_pulled_by_the_left_or_ajar_and_pushed_from_inside(other_arms: bool) -> None:
    """unseen_02's first bathroom: its door swings into the bathroom beside the bathtub, and TIAGo
    Pro's 0.77 m base cannot back away round the hinge (no pose of a 99-pose grid pulls it open
    with the right arm; every pull of it in the protocol runs failed). From where those episodes
    began the skill pulls the leaf ajar, lets go, and pushes it open from its other face without
    leaving the room; allowed its other arm, the robot pulls the door open with its left."""
    from himos_skills.evaluation.episode import EpisodeSpec, start_episode
    from himos_skills.sim.world_cache import WorldCache

    worlds = WorldCache()
    try:
        ctx = start_episode(
            EpisodeSpec("trees/greedy.yaml", "unseen", "unseen_02", 1, 0, 0, robot="tiago_pro", accounting="paper"), worlds, mode="eval"
        )  # the accounting of the physical protocol runs: no frame at each arm tick
        world = ctx.world
        index = next(i for i, d in enumerate(world.doors) if d.spec.name == "door_bathroom_1_corridor")
        door = world.doors[index]
        assert world.teleport_base(BasePose(1.17, 3.29, 0.46))  # where the failed pulls began
        ctx.traversability.invalidate()
        label = next(i.label for i in world.semantics.instances.values() if i.kind == SemanticClass.DOOR and i.index == index)
        counts = np.zeros(256, dtype=np.int64)
        counts[label] = 100
        ctx.registry.update(ctx.semantic_map, ctx.steps, counts)  # the door as if seen
        outcome = OpenInstance(opening="physical", navigation="drive", other_arms=other_arms).run(ctx, slot=ctx.registry.by_label[label].slot)
        assert outcome.status == Status.SUCCESS, outcome.message
        assert outcome.details["kind"] == "door pulled"
        if other_arms:  # the left arm's pull: the door open in one go, no push-on
            assert outcome.details["arm"] == "arm_left_tool_link" and "pulled ajar" not in outcome.message and "push_on" not in outcome.details
        else:
            assert "pulled ajar" in outcome.message and outcome.details["push_on"] == "pushed" and "arm" not in outcome.details
        assert door.joint_position > door.open_threshold and keeps_connections(ctx.traversability, door)
        centre, normal = np.asarray(door.spec.center), np.asarray(door.spec.normal)
        assert float((ctx.pose.xy - centre) @ normal) > 0  # still in the bathroom: pulled, or pushed from inside
        assert arm_is_tucked(world.robot)  # both arms back in their tuck
        assert not world.robot_in_collision()
    finally:
        worlds.close()


@pytest.mark.parametrize("robot_name", ["tiago", "tiago_pro"])
def test_a_locked_door_is_felt_held_fast_and_given_up_at_once(two_rooms, robot_name: str) -> None:
    """A grasped handle that does not move is a lock the robot feels: no further try can move it.

    Magic opening cannot tell a locked door from an unlucky one and tries ``give_up_after``
    times; the physical one gives it up after the first (``give_up_held_fast``), or tries
    again with the option off.
    """
    from himos_skills.sim.world import World

    data = two_rooms.model_dump()
    data["doors"][0]["locked"] = True
    with World(type(two_rooms).model_validate(data), robot=robot_name) as world:
        ctx = make_context(world, start=(2.6, 2.0, 0.0))
        slot = next(m.slot for m in ctx.registry.mapped(SemanticClass.DOOR))
        door = ctx.instance(slot)
        tried = OpenInstance(opening="physical", failure_probability=0.0, give_up_held_fast=False).run(ctx, slot=slot)
        assert tried.reason == FailureReason.EXECUTION and tried.details["held_fast"] and tried.details["failure"] == "lost_grasp"
        assert door.failed_openings == 1 and not door.given_up
        felt = OpenInstance(opening="physical", failure_probability=0.0).run(ctx, slot=slot)
        assert felt.details["held_fast"] and door.given_up and door.failed_openings == 2
        assert world.doors[0].joint_position == pytest.approx(0.0, abs=0.02) and world.robot_in_collision() is False


@pytest.mark.parametrize("locked", [True, False], ids=["locked", "not locked"])
def test_a_door_no_pose_opens_is_moved_a_little_to_feel_its_lock(two_rooms, locked: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """A box in the leaf's swing beyond half a radian: no rehearsal of the whole push passes
    from any pose tried (without the box the first one does), so without a probe a locked door
    fails on its rehearsal try after try and is never felt (unseen_07's entrance, whose leaf
    swings into TIAGo Pro's base). Moved ``LOCK_PROBE`` where the arm reaches the handle, a
    locked door is felt held fast and given up at once; one that moves is not locked and fails
    with the whole swing's reason."""
    from himos_skills.manipulation.opening import routine
    from himos_skills.manipulation.opening.routine import LOCK_PROBE
    from himos_skills.sim.world import World

    # a search that fails everywhere tries every pose: smaller budgets keep the test short
    # (the shipped ones spent about 35 s here before the probe)
    monkeypatch.setattr(routine, "REHEARSALS", 4)
    monkeypatch.setattr(routine, "REPOSITION_RESTARTS", 4)

    data = two_rooms.model_dump()
    data["doors"][0]["locked"] = locked
    with World(type(two_rooms).model_validate(data), robot="tiago") as world:
        # the leaf (hinge at (4, 1.55), swinging into the right room) reaches x = 4.45 at
        # y = 2.2 near 0.6 rad, and the probe's 0.15 rad keeps it under x = 4.11 there
        box = world.client.createMultiBody(0, world.client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[0.05, 0.05, 0.5]), basePosition=[4.5, 2.2, 0.5])
        world.furniture.append(box)
        ctx = make_context(world, start=(2.6, 2.0, 0.0))
        slot = next(m.slot for m in ctx.registry.mapped(SemanticClass.DOOR))
        mapped = ctx.instance(slot)
        door = world.doors[0]
        outcome = OpenInstance(opening="physical", failure_probability=0.0).run(ctx, slot=slot)
        assert outcome.status == Status.FAILURE and outcome.details.get("lock_probe"), outcome.message
        if locked:
            assert outcome.details["held_fast"] and mapped.given_up and door.joint_position == pytest.approx(0.0, abs=0.02)
        else:
            assert "not locked" in outcome.message and not mapped.given_up
            assert door.joint_position == pytest.approx(LOCK_PROBE, abs=0.05)
        assert arm_is_tucked(world.robot) and not world.robot_in_collision()
        without = OpenInstance(opening="physical", failure_probability=0.0, feel_lock=False, give_up_after=0).run(ctx, slot=slot) if not locked else None
        if without is not None:  # with the option off nothing moves it, and nothing is felt
            assert "lock_probe" not in without.details and "not locked" not in without.message
