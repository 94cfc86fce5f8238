"""The PyBullet world: independent clients, collisions, the base speed (the paper's by default),
doors, locked doors, containers."""

import numpy as np
import pytest

from himos_skills.sim.base_speed import BaseSpeed
from himos_skills.sim.episode import ContainerPlacement, EpisodeLayout, TargetPlacement
from himos_skills.sim.robot import BasePose
from himos_skills.sim.robots import robot_spec
from himos_skills.sim.semantics import SemanticClass
from himos_skills.sim.world import World, WorldConfig


@pytest.fixture()
def world(two_rooms):
    w = World(two_rooms)
    yield w
    w.close()


def layout(containers, targets, start=(1.5, 1.5, 0.0)) -> EpisodeLayout:
    return EpisodeLayout(apartment="two_rooms", seed=0, containers=containers, targets=targets, start=start)


def test_several_worlds_in_one_process_are_independent(two_rooms) -> None:
    a, b = World(two_rooms), World(two_rooms)
    try:
        assert a.client._client != b.client._client
        a.robot.set_pose(BasePose(1.0, 1.0, 0.0))
        b.robot.set_pose(BasePose(3.0, 2.0, 1.0))
        a.set_open(a.doors[0])
        assert a.doors[0].is_open and not b.doors[0].is_open
        pa = a.client.getBasePositionAndOrientation(a.robot.body)[0]
        pb = b.client.getBasePositionAndOrientation(b.robot.body)[0]
        assert pa[0] == pytest.approx(1.0) and pb[0] == pytest.approx(3.0)
    finally:
        a.close()
        b.close()


def test_driving_into_a_wall_is_a_collision_and_the_move_is_not_taken(world) -> None:
    world.apply_layout(layout([], [], start=(0.6, 2.0, np.pi)))  # facing the wall at x = 0
    results = [world.move_base(np.array([1.0, 0.0])) for _ in range(20)]
    assert results[0].moved > 0 and not results[0].collided
    assert results[-1].collided and results[-1].moved == 0.0
    wall_face = 0.06  # half the wall thickness
    assert world.robot.pose.x > wall_face + 0.2  # the base never entered the wall


def test_a_base_pressed_into_a_wall_backs_out_but_never_goes_deeper(world) -> None:
    """A robot that came to touch something without moving (a door leaf swung against it) may
    take moves that touch less deep and nothing new: before, every move was refused, and TIAGo
    stood against a door for 20 driven calls in a row."""
    world.apply_layout(layout([], [], start=(0.6, 2.0, np.pi)))  # facing the wall at x = 0
    while not world.move_base(np.array([1.0, 0.0])).collided:
        pass
    stopped = world.robot.pose
    while not world.base_collides_at(stopped):  # millimetre by millimetre to the wall
        stopped = BasePose(stopped.x - 0.001, stopped.y, stopped.yaw)
    world.robot.set_pose(BasePose(stopped.x - 0.02, stopped.y, stopped.yaw))  # 2 cm into the wall
    assert world.robot_in_collision()
    deeper = world.move_base(np.array([1.0, 0.0]))
    assert deeper.collided and deeper.moved == 0.0 and world.robot.pose.x == pytest.approx(stopped.x - 0.02)
    backing = [world.move_base(np.array([-0.1, 0.0])) for _ in range(4)]  # 1 cm a step
    assert backing[0].moved > 0 and backing[0].collided  # out of the wall, still touching it
    assert not world.robot_in_collision() and not backing[-1].collided
    assert world.robot.pose.x > stopped.x


def test_free_driving_moves_the_base_by_velocity_times_dt(world) -> None:
    world.apply_layout(layout([], [], start=(2.0, 1.5, 0.0)))
    result = world.move_base(np.array([1.0, 0.0]))
    expected = world.robot.spec.max_linear_velocity * world.config.control_dt
    assert not result.collided
    assert result.moved == pytest.approx(expected)
    assert world.robot.pose.x == pytest.approx(2.0 + expected)


def _full_speed_step(world: World) -> tuple[float, float]:
    """Metres and radians of one step at full forward, then one at full turn."""
    world.apply_layout(layout([], [], start=(2.0, 1.5, 0.0)))
    n = world.robot.spec.action_dim
    forward, turn = np.zeros(n), np.zeros(n)
    forward[0], turn[-1] = 1.0, 1.0
    moved = world.move_base(forward).moved
    before = world.robot.pose.yaw
    world.move_base(turn)
    return moved, world.robot.pose.yaw - before


@pytest.mark.parametrize("robot", ["tiago", "tiago_pro"])
def test_every_robot_drives_at_the_papers_base_speed_by_default(two_rooms, robot: str) -> None:
    """1.0 m/s and 2.0 rad/s, the authors' setting for Fetch, whatever the robot's own limits."""
    with World(two_rooms, robot=robot) as world:
        moved, turned = _full_speed_step(world)
        assert moved == pytest.approx(1.0 * world.config.control_dt)
        assert turned == pytest.approx(2.0 * world.config.control_dt)
        assert (world.robot.spec.max_linear_velocity, world.robot.spec.max_angular_velocity) == (1.0, 2.0)
        assert world.robot.description == robot_spec(robot)  # the robot's file is left as written


@pytest.mark.parametrize("robot", ["tiago", "tiago_pro"])
def test_the_robot_descriptions_own_limits_are_an_option(two_rooms, robot: str) -> None:
    own = robot_spec(robot)
    assert (own.max_linear_velocity, own.max_angular_velocity) == (0.6, 1.2)  # sim/robots/*.yaml
    with World(two_rooms, robot=robot, config=WorldConfig(base_speed=BaseSpeed.named("robot"))) as world:
        moved, turned = _full_speed_step(world)
        assert moved == pytest.approx(own.max_linear_velocity * world.config.control_dt)
        assert turned == pytest.approx(own.max_angular_velocity * world.config.control_dt)
    with World(two_rooms, robot=robot, config=WorldConfig(base_speed=BaseSpeed(linear_velocity=0.8, angular_velocity=None))) as world:
        assert (world.robot.spec.max_linear_velocity, world.robot.spec.max_angular_velocity) == (0.8, own.max_angular_velocity)
    with pytest.raises(ValueError, match="must be positive"):
        BaseSpeed(linear_velocity=0.0)
    with pytest.raises(ValueError, match="paper, robot"):
        BaseSpeed.named("fast")  # type: ignore[arg-type]


def test_a_closed_door_blocks_the_doorway_until_opened(world) -> None:
    world.apply_layout(layout([], [], start=(3.3, 2.0, 0.0)))
    for _ in range(30):
        world.move_base(np.array([1.0, 0.0]))
    assert world.robot.pose.x < 4.0  # stopped by the closed leaf
    assert world.set_open(world.doors[0])
    assert world.doors[0].joint_position >= world.doors[0].open_threshold
    for _ in range(30):
        world.move_base(np.array([1.0, 0.0]))
    assert world.robot.pose.x > 4.5  # through the open doorway


def test_locked_doors_never_open(two_rooms) -> None:
    data = two_rooms.model_dump()
    data["doors"][0]["locked"] = True
    apt = type(two_rooms).model_validate(data)
    with World(apt) as w:
        assert not w.set_open(w.doors[0])
        assert w.doors[0].joint_position == pytest.approx(0.0)


def test_hidden_target_is_invisible_until_its_drawer_opens(world) -> None:
    drawer = ContainerPlacement("drawer", 2.0, 0.31, np.pi / 2)
    world.apply_layout(layout([drawer], [TargetPlacement("mug", 2.0, 0.31, container=0)], start=(2.0, 1.55, -np.pi / 2)))
    target_label = world.semantics.instances_of(SemanticClass.TARGET)[0].label
    container_label = world.semantics.instances_of(SemanticClass.CONTAINER)[0].label
    _, semantic = world.render()
    assert (semantic == container_label).sum() > 100
    assert (semantic == target_label).sum() == 0
    assert world.set_open(world.containers[0])
    _, semantic = world.render()
    assert (semantic == target_label).sum() > 0
    # the target rode out with the drawer
    assert world.targets[0].position[1] > 0.31 + 0.2


def test_semantic_labels_distinguish_each_instance(world) -> None:
    cabinet = ContainerPlacement("cabinet", 6.0, 3.69, -np.pi / 2)
    world.apply_layout(layout([cabinet], [TargetPlacement("plant", 2.0, 2.0)], start=(2.0, 1.0, 0.0)))
    kinds = {inst.kind for inst in world.semantics.instances.values()}
    assert kinds == {SemanticClass.DOOR, SemanticClass.CONTAINER, SemanticClass.TARGET}
    labels = [inst.label for inst in world.semantics.instances.values()]
    assert len(set(labels)) == len(labels)
    _, semantic = world.render()
    assert SemanticClass.FLOOR in semantic and SemanticClass.WALL in semantic


def test_every_wall_of_a_large_apartment_collides() -> None:
    """PyBullet drops compound shapes past 16: each wall box must still stop the robot."""
    from himos_skills.sim.apartment import apartment_path, list_apartments, load_apartment
    from himos_skills.sim.occupancy import wall_boxes

    # the shipped home with the most walls (a home's walls change when the set is regenerated)
    apartment = max((load_apartment(apartment_path(n)) for n in list_apartments()), key=lambda a: len(a.walls))
    assert len(apartment.walls) > 16
    with World(apartment) as world:
        shapes = sum(len(world.client.getCollisionShapeData(body, -1)) for body in world.walls)
        assert shapes == len(wall_boxes(apartment.walls, apartment.wall_thickness))
        for corners in wall_boxes(apartment.walls, apartment.wall_thickness):
            centre = corners.mean(axis=0)
            world.robot.set_pose(BasePose(float(centre[0]), float(centre[1]), 0.0))
            assert world.robot_in_collision(), f"no collision inside the wall at {centre}"
