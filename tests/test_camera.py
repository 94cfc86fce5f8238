"""The head camera: sizes, field of view, linear depth and the maximum range."""

import numpy as np
import pytest

from himos_skills.sim.camera import CameraConfig
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import World


@pytest.fixture()
def world(two_rooms):
    w = World(two_rooms)
    yield w
    w.close()


def test_frame_shapes_and_types(world) -> None:
    world.robot.set_pose(BasePose(2.0, 1.5, 0.0))
    frame, semantic = world.render()
    cfg = CameraConfig()
    assert (cfg.width, cfg.height, cfg.fov_deg, cfg.max_depth) == (128, 128, 79.0, 5.6)
    assert frame.rgb.shape == (128, 128, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth.shape == (128, 128) and frame.depth.dtype == np.float32
    assert semantic.shape == (128, 128) and semantic.dtype == np.uint8


def test_depth_is_linear_metres(world) -> None:
    # look straight at the wall x = 8 (inner face 7.94) from a known distance
    position = np.array([5.0, 3.2, 1.2])
    rotation = np.stack([[0, -1, 0], [0, 0, -1], [1, 0, 0]], axis=1).astype(float)  # right, down, forward
    world.robot.set_pose(BasePose(1.0, 1.0, 0.0))
    frame = world.camera.render(position, rotation)
    centre = frame.depth[62:66, 62:66]
    assert centre.mean() == pytest.approx(7.94 - 5.0, abs=0.02)


def test_nothing_beyond_maximum_depth(world) -> None:
    position = np.array([0.3, 3.7, 1.2])
    direction = np.array([7.6, -3.4, 0.0])
    forward = direction / np.linalg.norm(direction)  # across the whole apartment (8.3 m)
    right = np.cross(forward, [0, 0, 1.0])
    rotation = np.stack([right, np.cross(forward, right), forward], axis=1)
    world.set_open(world.doors[0])
    frame = world.camera.render(position, rotation)
    assert frame.depth.max() <= 5.6 + 1e-5
    assert (~frame.valid).any()  # the far corner is out of range


def test_a_pixel_the_renderer_left_not_a_number_returned_nothing() -> None:
    from himos_skills.sim.camera import linear_depth

    cfg = CameraConfig()
    buffer = np.array([[0.5, np.nan], [1.0, 0.0]], dtype=np.float32)  # TinyRenderer beside a door leaf left NaNs
    depth, returned = linear_depth(buffer, cfg.near, cfg.max_depth)
    assert returned.tolist() == [[True, False], [False, True]]
    assert np.isfinite(depth).all() and depth[0, 1] == depth[1, 0] == pytest.approx(cfg.max_depth)
    assert depth[1, 1] == pytest.approx(cfg.near)
