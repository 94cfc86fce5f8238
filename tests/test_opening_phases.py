"""The phases of a physical opening, each on its own: geometry, placement, rehearsal, push, release.

``tests/test_physical_opening.py`` checks whole openings; these check what each phase promises
the next: the grasp normal faces the robot, placement offers reachable poses, a rehearsal
leaves the world as it found it and ends where the push may stop, a locked door is found
within a few ticks of pushing, the way back offers the moves each base can make (and where it
is blocked partway the arm plans home from there), and a door pulled part of the way is pushed
on from its other face.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from conftest import block_the_tuck, make_context

from himos_skills.manipulation.opening import ObjectJoint, OpeningConfig, OpeningFailure, PhysicalOpening, grasp_geometry, push_on_pose, run_opening, step_world
from himos_skills.manipulation.opening.geometry import handle_frame, opening_tangent
from himos_skills.manipulation.opening.placement import PUSH_REACHES, BasePlacement, FreePoses, REPOSITION_CANDIDATES, REPOSITION_MAX_REACH, REPOSITION_MIN_REACH
from himos_skills.sim.apartment import apartment_path, load_apartment
from himos_skills.sim.episode import ContainerPlacement, EpisodeLayout
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import World
from himos_skills.skills.context import SkillContext
from himos_skills.skills.motion import planned_route

DRAWER = ContainerPlacement("drawer", 2.0, 0.31, np.pi / 2)
CABINET = ContainerPlacement("cabinet", 2.0, 0.31, np.pi / 2)
IN_FRONT = (2.0, 1.6, -np.pi / 2)  # 1.3 m from the container on the wall, facing it


@pytest.fixture(params=["tiago", "tiago_pro"])
def world(request, two_rooms):
    with World(two_rooms, robot=request.param) as w:
        yield w


def _with(world: World, container: ContainerPlacement, pose: tuple[float, float, float] = IN_FRONT):
    world.apply_layout(EpisodeLayout("two_rooms", 0, [container], [], pose, shortest_path=math.inf))
    return world.containers[0]


def test_the_grasp_normal_faces_the_robot_and_the_joint_moves_points_as_the_part_does(world) -> None:
    cabinet = _with(world, CABINET)
    joint = ObjectJoint(world, cabinet)
    grasp, normal = grasp_geometry(world, cabinet, joint)
    assert float(np.dot(world.robot.pose.xy - grasp[:2], normal[:2])) > 0  # out of the handle towards the robot
    origin, _ = joint.frame()
    moved = joint.move_point(grasp, 0.3)
    radius = lambda point: float(np.linalg.norm((point - origin)[:2]))  # noqa: E731
    assert radius(moved) == pytest.approx(radius(grasp)) and not np.allclose(moved, grasp)  # an arc round the hinge
    drawer = _with(world, DRAWER)
    slide = ObjectJoint(world, drawer)
    point = np.array([2.0, 0.5, 0.4])
    assert np.linalg.norm(slide.move_point(point, 0.1) - point) == pytest.approx(0.1)  # a line along the slide


def test_placement_offers_distinct_poses_from_which_the_arm_reaches_the_pre_grasp(world) -> None:
    drawer = _with(world, DRAWER)
    opening = PhysicalOpening(world, drawer, OpeningConfig(), np.random.default_rng(0))
    grasp, normal = grasp_geometry(world, drawer, opening.session.joint)
    pre = grasp + normal * 0.12
    candidates = list(opening.placement.candidates(pre, [pre, pre, pre]))
    assert 0 < len(candidates) <= REPOSITION_CANDIDATES and len(set(candidates)) == len(candidates)
    for pose in candidates:
        reach = float(np.linalg.norm(pre[:2] - opening.session.kinematics.shoulder(pose)[:2]))
        assert REPOSITION_MIN_REACH <= reach <= REPOSITION_MAX_REACH


def test_free_poses_are_checked_only_when_reached_and_come_in_the_ranking_order() -> None:
    """A door's ranking holds up to 125 poses and the opening usually works from one of the first: the rest are never checked."""
    ranked = [BasePose(float(x), 0.0, 0.0) for x in range(10)]
    checked: list[float] = []

    def free(pose: BasePose) -> bool:
        checked.append(pose.x)
        return pose.x % 3 != 1  # 1, 4 and 7 stand in collision

    poses = FreePoses(ranked, free)
    first = next(iter(poses))
    assert first.x == 0.0 and checked == [0.0]
    assert [p.x for p in poses[:3]] == [0.0, 2.0, 3.0] and checked == [0.0, 1.0, 2.0, 3.0]
    assert len(poses) == 7 and checked == [float(x) for x in range(10)]  # each pose checked once
    assert poses == [pose for pose in ranked if pose.x % 3 != 1]
    assert not FreePoses(ranked, lambda pose: False) and FreePoses((), free) == []


@pytest.mark.parametrize("seed", range(6))
def test_the_interleaved_rankings_are_those_of_checking_every_pose_first(seed: int) -> None:
    """The lazy interleave gives the poses (each once, at most REPOSITION_CANDIDATES plus the
    free handle-anchored ones) that the eager one it replaced gave, checking only what it reads."""
    from himos_skills.manipulation.opening.placement import AROUND_HANDLE_CANDIDATES

    rng = np.random.default_rng(seed)
    grid = [BasePose(float(x), float(y), 0.0) for x in range(12) for y in range(12)]

    def ranking(n: int) -> list[BasePose]:
        return [grid[i] for i in rng.choice(len(grid), size=n, replace=False)]

    blocked = set(rng.choice(len(grid), size=40, replace=False).tolist())
    free = lambda pose: grid.index(pose) not in blocked  # noqa: E731
    anchored, side_on = ranking(int(rng.integers(0, 60))), ranking(int(rng.integers(0, 40)))
    pull = ranking(int(rng.integers(0, 30))) if seed % 2 else None
    by_hinge, by_point, by_arc = ranking(int(rng.integers(0, 50))), ranking(int(rng.integers(20, 80))), ranking(int(rng.integers(20, 80)))
    # the eager algorithm: every anchored and side-on pose checked first
    free_anchored = [p for p in anchored if free(p)][:AROUND_HANDLE_CANDIDATES]
    free_side_on = [p for p in side_on if free(p)][:AROUND_HANDLE_CANDIDATES]
    rankings = (pull, free_anchored, free_side_on, by_point, by_arc) if pull else (free_anchored, free_side_on, by_hinge, by_point, by_arc)
    eager: list[BasePose] = []
    for ranks in itertools.zip_longest(*rankings):
        for candidate in ranks:
            if candidate is not None and candidate not in eager and len(eager) < REPOSITION_CANDIDATES + len(free_anchored) + len(free_side_on):
                eager.append(candidate)
    lazy = BasePlacement._interleaved(pull, FreePoses(anchored, free), FreePoses(side_on, free), by_hinge, by_point, by_arc)
    assert list(lazy) == eager


def test_a_door_pushed_from_a_narrow_corridor_is_offered_free_poses_around_its_handle_from_which_the_arm_reaches_it() -> None:
    """unseen_07: from where navigation stops in its 1 m corridor, the handle lies 0.3 m to the left of TIAGo's (right) arm.

    Every IK solution for the pre-grasp there touches the robot itself or the jamb, and so did
    those from every move near the arrival pose; the poses laid out around the handle stand
    free and one of the first reaches it.
    """
    with World(load_apartment(apartment_path("unseen_07")), robot="tiago") as world:
        world.apply_layout(EpisodeLayout("unseen_07", 0, [], [], (10.2, 2.8, math.pi / 2), shortest_path=math.inf))
        door = next(d for d in world.doors if d.spec.name == "door_corridor_bathroom_2")
        opening = PhysicalOpening(world, door, OpeningConfig(), np.random.default_rng(0))
        s = opening.session
        grasp, normal = grasp_geometry(world, door, s.joint)
        pre = grasp + normal * OpeningConfig().pregrasp_distance
        start = s.base()

        def reaches_from(pose) -> bool:  # a collision-free IK solution for the pre-grasp, the robot standing there
            world.robot.set_pose(pose)
            s.restore()
            return s.kinematics.solve_with_restarts(s.q(), pre, -normal, pose, np.random.default_rng(0), 32, accept=s.checker.valid).success

        assert not reaches_from(start)
        candidates = opening.placement.push_candidates(pre, normal)
        assert candidates and s.base() == start  # the base is put back
        for pose in candidates:
            world.robot.set_pose(pose)
            s.restore()
            assert not s.checker.collisions(check_base=True)
            reach = float(np.linalg.norm(pre[:2] - s.kinematics.shoulder(pose)[:2]))
            assert min(PUSH_REACHES) - 1e-6 <= reach <= max(PUSH_REACHES) + 1e-6
        world.robot.set_pose(start)
        s.restore()
        assert any(reaches_from(pose) for pose in candidates[:4])
        assert opening.placement.side_on_candidates(pre, normal) == []  # TIAGo's differential base cannot follow a handle sideways


def test_tiago_pro_pushes_a_corridor_door_side_on_after_turning_where_the_corridor_lets_it() -> None:
    """unseen_07's 1 m corridor, where an episode's navigation left TIAGo Pro beside the door
    facing along the corridor (25 of 25 pushes had failed there): facing the door its arm
    cannot fold in front of the handle, and its 0.77 m base turns only near the corridor's
    middle. The opening chosen stands side-on, the door on the arm's side, and is reached by
    driving to a spot where the base can turn, turning there and driving on."""
    with World(load_apartment(apartment_path("unseen_07")), robot="tiago_pro") as world:
        world.apply_layout(EpisodeLayout("unseen_07", 0, [], [], (10.074, 2.859, -0.043), shortest_path=math.inf))
        door = next(d for d in world.doors if d.spec.name == "door_corridor_bathroom_2")
        opening = PhysicalOpening(world, door, OpeningConfig(corridor_moves=True), np.random.default_rng(0))
        s = opening.session
        grasp, normal = grasp_geometry(world, door, s.joint)
        pre = grasp + normal * OpeningConfig().pregrasp_distance
        start = s.base()
        assert PhysicalOpening(world, door, OpeningConfig(corridor_moves=False), np.random.default_rng(0)).placement.side_on_candidates(pre, normal) == []  # off where asked
        chosen = opening.choose(pre, grasp, normal)
        assert not isinstance(chosen[0], OpeningFailure), chosen
        pose, legs = chosen[0], chosen[1]
        facing = math.atan2(-normal[1], -normal[0])
        assert abs(math.remainder(pose.yaw - facing, math.tau)) > 1.0  # side-on, not facing the leaf
        assert len(legs) == 2 and legs[0].xy.tolist() == legs[1].xy.tolist() and abs(math.remainder(legs[1].yaw - start.yaw, math.tau)) > 1.0
        assert s.base() == start  # choosing moves nothing
        assert s.legs_to(pose, may_turn=True) == legs and s.legs_to(pose) is None  # a turn only where the caller offers it (room doors, not cabinets)


@pytest.mark.parametrize(
    "start, pulled",
    [((3.074, 3.849, 2.834), False), ((1.6, 3.0, 0.5), True)],
    ids=["pushed from the corridor", "pulled from the bathroom"],
)
def test_a_closed_door_is_pushed_from_towards_its_hinge_and_pulled_from_beyond_its_latch(start, pulled) -> None:
    """unseen_02's bathroom door, which failed from every pose tried in episodes: from the corridor
    (where an episode's drive stopped) every IK solution near the arrival pose self-collided,
    and the bathroom was too cramped for the poses in the leaf's sweep. The first poses laid out
    around the handle stand where such doors open, and one of them opens it (rehearsed)."""
    with World(load_apartment(apartment_path("unseen_02")), robot="tiago") as world:
        ctx = SkillContext.start(world, EpisodeLayout("unseen_02", 0, [], [], start, shortest_path=math.inf), mode="eval", seed=0)
        door = next(d for d in world.doors if d.spec.name == "door_bathroom_1_corridor")
        opening = PhysicalOpening(world, door, OpeningConfig(), np.random.default_rng(0), route=planned_route(ctx))
        s = opening.session
        grasp, normal = grasp_geometry(world, door, s.joint)
        pre = grasp + normal * OpeningConfig().pregrasp_distance
        candidates = opening.placement.latch_side_candidates(pre, normal) if pulled else opening.placement.push_candidates(pre, normal)
        centre, hinge = np.asarray(door.spec.center), np.asarray(door.spec.hinge)
        towards_hinge = (hinge - centre) / np.linalg.norm(hinge - centre)
        side = [float((pose.xy - centre) @ towards_hinge) for pose in candidates[:5]]
        assert all(-0.9 <= x <= -0.5 for x in side) if pulled else all(0.1 <= x <= 0.5 for x in side)
        chosen = opening.choose(pre, grasp, normal)
        assert not isinstance(chosen[0], OpeningFailure), chosen


def test_a_pose_behind_furniture_is_driven_to_along_a_planned_route() -> None:
    """unseen_01's bathroom: navigation left the robot beside the washbasin, and no straight drive reached the poses in front of the handle."""
    with World(load_apartment(apartment_path("unseen_01")), robot="tiago") as world:
        layout = EpisodeLayout("unseen_01", 0, [], [], (1.505, 7.005, -0.275), shortest_path=math.inf)
        ctx = SkillContext.start(world, layout, mode="eval", seed=0)
        door = next(d for d in world.doors if d.spec.name == "door_bathroom_corridor")
        straight = PhysicalOpening(world, door, OpeningConfig(), np.random.default_rng(0)).session
        routed = PhysicalOpening(world, door, OpeningConfig(), np.random.default_rng(0), route=planned_route(ctx)).session
        grasp, normal = grasp_geometry(world, door, straight.joint)
        goals = BasePlacement(straight).pull_candidates(grasp, normal)
        start = straight.base()
        assert not any(straight.can_drive_to(goal) for goal in goals)
        reached = [goal for goal in goals if routed.legs_to(goal)]  # a non-empty way round
        assert reached and routed.base() == start  # the base is put back
        assert all(routed.can_drive_via(goal, routed.legs_to(goal) or ()) for goal in reached)


def test_tiago_pro_plans_its_way_past_a_drawer_it_opened_to_where_it_pulls_a_door_open() -> None:
    """unseen_06 (HIMOS, k = 5, seed 1): the robot opened a drawer beside the bedroom's door to the
    office and stopped 1.9 m from the door's handle, past the drawer. No straight, turned or
    routed drive got the long base past the open drawer to any pose that pulls the door, and the
    door was given up three times; along an SE(2)-planned path it pulls it open and comes back."""
    with World(load_apartment(apartment_path("unseen_06")), robot="tiago_pro") as world:
        layout = EpisodeLayout("unseen_06", 0, [ContainerPlacement("drawer", 0.31, 5.239, 0.0)], [], (0.726, 5.905, -1.623), shortest_path=math.inf)
        ctx = SkillContext.start(world, layout, mode="eval", seed=0)
        next(c for c in world.containers if c.placed).set_joint_position(0.164)  # as the robot had left it
        assert world.teleport_base(BasePose(0.726, 5.905, -1.623))  # where that episode's opening began
        ctx.traversability.invalidate()
        door = next(d for d in world.doors if d.spec.name == "door_office_bedroom_1")
        start = world.robot.pose

        def opening_with(config: OpeningConfig) -> PhysicalOpening:
            return PhysicalOpening(world, door, config, np.random.default_rng(0), route=planned_route(ctx))

        without = opening_with(OpeningConfig(planned_approaches=False, other_arms=False))
        grasp, normal = grasp_geometry(world, door, without.session.joint)
        refused = without.choose(grasp + normal * OpeningConfig().pregrasp_distance, grasp, normal)
        assert refused[0] == OpeningFailure.IK_FAILURE, refused  # no pose it drives to
        assert world.robot.pose == start  # choosing moved nothing
        opening = opening_with(OpeningConfig(other_arms=False))
        result = run_opening(opening.run(), lambda: step_world(world))
        assert result.opened, result.message
        assert opening.planned and result.planned_approach  # from a pose reached along a planned path, and the result says so
        assert np.linalg.norm(world.robot.pose.xy - start.xy) < 0.05  # back where it began, past the drawer again
        assert not world.robot_in_collision()


def test_a_rehearsal_leaves_the_world_as_it_was_and_ends_where_the_push_may_stop(world) -> None:
    drawer = _with(world, DRAWER)
    opening = PhysicalOpening(world, drawer, OpeningConfig(), np.random.default_rng(0))
    s = opening.session
    grasp, normal = grasp_geometry(world, drawer, s.joint)
    pre = grasp + normal * s.config.pregrasp_distance
    before = (world.robot.pose, drawer.joint_position, s.q())
    chosen = opening.choose(pre, grasp, normal)
    assert not isinstance(chosen[0], OpeningFailure), chosen
    _, _, path, increments = chosen
    assert (world.robot.pose, drawer.joint_position) == before[:2] and np.allclose(s.q(), before[2])
    assert len(path) >= 2 and increments and increments[-1][2] >= s.accept_position()
    positions = [position for *_, position in increments]
    assert positions == sorted(positions)  # the object only ever moves open


def test_a_locked_door_is_found_within_a_few_ticks_of_pushing(two_rooms) -> None:
    data = two_rooms.model_dump()
    data["doors"][0]["locked"] = True
    with World(type(two_rooms).model_validate(data)) as world:
        make_context(world, start=(3.25, 1.85, 0.0))  # in front of the door, on the side it is pushed from
        opening = PhysicalOpening(world, world.doors[0], OpeningConfig(), np.random.default_rng(0))
        pushed = []  # the ticks the push took
        replay = opening.push.run

        def counted():
            steps = replay()
            while True:
                try:
                    moved = next(steps)
                except StopIteration as stop:
                    return stop.value
                pushed.append(moved)
                yield moved

        opening.push.run = counted  # type: ignore[method-assign]
        result = run_opening(opening.run(), lambda: step_world(world))
        assert not result.opened and result.failure == OpeningFailure.LOST_GRASP, result.message
        assert 0 < len(pushed) <= 3  # the handle stays behind the gripper at once
        assert world.doors[0].joint_position == pytest.approx(0.0, abs=1e-3)
        assert result.arm_tucked


def test_where_no_path_to_the_tuck_is_planned_the_arm_goes_back_the_way_it_came(world, monkeypatch: pytest.MonkeyPatch) -> None:
    from himos_skills.manipulation.arm_planner import ArmPlan
    from himos_skills.manipulation.opening import release
    from himos_skills.manipulation.tuck import arm_is_tucked

    make_context(world, start=(3.25, 1.85, 0.0))  # in front of the door, on the side it is pushed from
    # OMPL finding no way back after the push, as it found none for TIAGo Pro beside a door it
    # had pushed open in a narrow bathroom (the episode stalled with the arm out)
    monkeypatch.setattr(release, "plan_arm_motion", lambda *args, **kwargs: ArmPlan(None, "Approximate solution", 0.0, 0))
    opening = PhysicalOpening(world, world.doors[0], OpeningConfig(), np.random.default_rng(0))
    result = run_opening(opening.run(), lambda: step_world(world))
    assert result.opened and result.failure is None, result.message
    assert result.arm_tucked and arm_is_tucked(world.robot)
    assert not world.robot_in_collision()


def test_where_the_way_back_is_blocked_partway_the_arm_plans_home_from_where_it_stopped(world, monkeypatch: pytest.MonkeyPatch) -> None:
    from himos_skills.manipulation import arm_planner
    from himos_skills.manipulation.opening import release
    from himos_skills.manipulation.tuck import arm_is_tucked

    cabinet = _with(world, CABINET)
    opening = PhysicalOpening(world, cabinet, OpeningConfig(), np.random.default_rng(0))
    calls = []

    # TIAGo Pro beside a cabinet it had pulled open (unseen_03): OMPL found no plan home where
    # the pull left the base, and the way the arm came ran through where the open door now
    # stands. Here: no plan for any try of the retract; the retrace meets the open door
    def plan_arm_motion(*args, **kwargs):
        calls.append(opening.session.q())
        if len(calls) <= release.RETRACT_TRIES:
            return arm_planner.ArmPlan(None, "Approximate solution", 0.0, 0)
        return arm_planner.plan_arm_motion(*args, **kwargs)

    monkeypatch.setattr(release, "plan_arm_motion", plan_arm_motion)
    result = run_opening(opening.run(), lambda: step_world(world))
    assert result.opened and result.failure is None, result.message
    assert len(calls) > release.RETRACT_TRIES  # it planned again, from where the retrace stopped
    assert not np.allclose(calls[-1], calls[0])
    assert result.arm_tucked and arm_is_tucked(world.robot)
    assert not world.robot_in_collision()


def test_the_way_back_offers_the_moves_each_base_can_make(world) -> None:
    drawer = _with(world, DRAWER)
    opening = PhysicalOpening(world, drawer, OpeningConfig(), np.random.default_rng(0))
    moves = opening.release.escape_moves()
    pose = world.robot.pose
    assert moves[0].yaw == pose.yaw and float(np.linalg.norm(moves[0].xy - pose.xy)) == pytest.approx(OpeningConfig().base_step)  # a step back first
    if world.robot.spec.drive == "differential":
        assert len(moves) == 3  # back, and a turn either way: it cannot step sideways
    else:
        assert len(moves) == 5


def test_a_door_pulled_part_of_the_way_is_pushed_on_from_its_other_face(world) -> None:
    """A pull stops where the arm cannot follow the handle round (about 1.2 rad); from the face
    the handle moves away from, the rest of the arc is a push (the skill's push-on)."""
    make_context(world, start=(5.4, 2.0, math.pi))  # in the room the door swings into
    door = world.doors[0]
    world.set_open(door, 1.2)
    opening = PhysicalOpening(world, door, OpeningConfig(), np.random.default_rng(0), aim=1.6, push=True)
    opening.session.set_leaf_wall_contacts(False)  # as the pull left them: the leaf overlaps the wall end
    joint = opening.session.joint
    pose = push_on_pose(world, door, joint)
    handle, _ = handle_frame(world, door)
    _, normal = grasp_geometry(world, door, joint, push=True)
    assert np.allclose(normal, -opening_tangent(joint, handle))  # the face the handle moves away from, wherever the robot is
    assert float(np.dot(pose.xy - handle[:2], normal[:2])) > 0  # the pose stands on that face
    world.robot.set_pose(pose)
    assert not world.robot_in_collision()
    result = run_opening(opening.run((pose,)), lambda: step_world(world))
    assert result.opened and result.arm_tucked, result.message
    assert door.joint_position >= 1.6 - 0.03  # pushed on to the aim


def test_the_wrist_is_kept_where_it_grasped_only_when_turning_it_with_the_part_fails(world, monkeypatch: pytest.MonkeyPatch) -> None:
    """With the gripper's axis turning with a door, TIAGo's wrist met a corridor door's latch-side
    jamb at 0.36 rad; the rehearsal then tries the axis kept where it grasped, and keeps what got furthest."""
    door = world.doors[0]
    make_context(world, start=(3.25, 1.85, 0.0))
    opening = PhysicalOpening(world, door, OpeningConfig(), np.random.default_rng(0))
    rehearsal = opening.rehearsal
    tried = []

    def rehearse(q_pre, pre, grasp, normal):
        tried.append((rehearsal.follow_mode, rehearsal.wrist_mode))
        if rehearsal.wrist_mode == "with_part":
            return (OpeningFailure.COLLISION, "pushing on at 0.36 would hit a wall")
        rehearsal.increments = [(world.robot.pose, np.zeros(1), 1.0 if rehearsal.follow_mode == "straight" else 1.2)]
        return None

    monkeypatch.setattr(rehearsal, "rehearse", rehearse)
    assert rehearsal.rehearse_modes(np.zeros(1), np.zeros(3), np.zeros(3), np.array([1.0, 0.0, 0.0])) is None
    assert tried == [("straight", "with_part"), ("turn", "with_part"), ("straight", "kept"), ("turn", "kept")]
    assert (rehearsal.follow_mode, rehearsal.wrist_mode, rehearsal.increments[-1][2]) == ("turn", "kept", 1.2)  # the furthest
    tried.clear()
    monkeypatch.setattr(rehearsal, "rehearse", lambda *a: tried.append(1) or (OpeningFailure.COLLISION, f"failure {len(tried)}"))
    assert rehearsal.rehearse_modes(np.zeros(1), np.zeros(3), np.zeros(3), np.array([1.0, 0.0, 0.0])) == (OpeningFailure.COLLISION, "failure 1")  # the usual mode's reason


def test_where_the_tuck_itself_touches_something_the_base_goes_where_it_stands_free_and_tucks_there(world) -> None:
    """TIAGo Pro followed a cabinet open to where its torso, lowered into the tuck, met a counter
    top (unseen_06): no plan reaches a goal that touches something, and the arm stayed out
    for the rest of the episode. Here a box stands where the tucked gripper rests."""
    from himos_skills.manipulation.opening import release
    from himos_skills.manipulation.tuck import arm_is_tucked

    drawer = _with(world, DRAWER)
    opening = PhysicalOpening(world, drawer, OpeningConfig(), np.random.default_rng(0))
    s = opening.session
    ahead = world.robot.pose.xy + 0.55 * np.array([math.cos(world.robot.pose.yaw), math.sin(world.robot.pose.yaw)])
    out = s.kinematics.solve_with_restarts(s.kinematics.rest, np.array([*ahead, 0.9]), None, world.robot.pose, np.random.default_rng(0), 32, accept=s.checker.valid)
    assert out.success
    block_the_tuck(world)
    s.execute(out.q)
    assert s.checker.collisions(s.kinematics.rest) and not s.checker.collisions(out.q, check_base=True)
    s.restore()
    before = world.robot.pose
    steps = opening.release.plan_home(release.RETRACT_TRIES, escape=True)
    try:
        while True:
            next(steps)
    except StopIteration as stop:
        assert stop.value is None, stop.value
    assert arm_is_tucked(world.robot) and not world.robot_in_collision()
    assert 0 < float(np.linalg.norm(world.robot.pose.xy - before.xy)) <= max(release.TUCK_FREE_DISTANCES) + 1e-6
