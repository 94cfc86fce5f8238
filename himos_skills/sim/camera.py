"""The head camera: RGB, linear depth and per-pixel semantic labels from PyBullet.

Numbers are the paper's (design.md section 2: 128x128, 79 degree field of view, 5.6 m
maximum depth). PyBullet's TinyRenderer is used: it needs no display and its cost grows with
the geometry in view, which is why the world merges static walls into one body.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient


@dataclass(frozen=True)
class CameraConfig:
    """Camera intrinsics (design.md section 2)."""

    width: int = 128
    height: int = 128
    fov_deg: float = 79.0
    near: float = 0.05
    max_depth: float = 5.6  # beyond this the sensor returns nothing


@dataclass
class Frame:
    """One camera frame: rgb (H,W,3) uint8, depth (H,W) float32 metres, body ids (H,W) int32."""

    rgb: np.ndarray
    depth: np.ndarray
    body: np.ndarray
    position: np.ndarray  # camera centre, world frame
    rotation: np.ndarray  # 3x3, columns: right, down, forward (optical convention)

    @property
    def valid(self) -> np.ndarray:
        """Pixels with a return inside the maximum depth."""
        return self.body >= 0


def linear_depth(buffer: np.ndarray, near: float, far: float) -> tuple[np.ndarray, np.ndarray]:
    """Metric depth from an OpenGL depth buffer, and which pixels returned something.

    Beyond ``far`` (0.1 % short of it, for rounding) nothing returned; the depth there is
    ``far``. TinyRenderer also leaves a few pixels not a number where the camera stands
    against a surface (270 of one frame's 16384, TIAGo Pro's head beside a door leaf in
    unseen_04): those returned nothing either, rather than a NaN point whose cast to a map
    cell is undefined (on x86 it lands outside the map, on ARM at its corner).
    """
    depth = far * near / (far - (far - near) * buffer)  # design.md section 6
    returned = np.isfinite(depth) & (depth < far * 0.999)
    return np.where(returned, depth, far).astype(np.float32), returned


def camera_rotation(link_orientation: tuple[float, ...], optical: bool) -> np.ndarray:
    """Rotation whose columns are the camera's right, down and forward axes in the world.

    Optical frames (ROS ``*_optical_frame``) already look along +z; body frames look along +x
    with z up, so their axes are permuted.
    """
    r = np.array(p.getMatrixFromQuaternion(link_orientation)).reshape(3, 3)
    if optical:
        return r
    forward, left, up = r[:, 0], r[:, 1], r[:, 2]
    return np.stack([-left, -up, forward], axis=1)


class Camera:
    """Renders frames from a given pose with one client's TinyRenderer."""

    def __init__(self, client: BulletClient, config: CameraConfig = CameraConfig()) -> None:
        self.client = client
        self.config = config
        self._projection = client.computeProjectionMatrixFOV(
            fov=config.fov_deg, aspect=config.width / config.height, nearVal=config.near, farVal=config.max_depth
        )

    def view_matrix(self, position: np.ndarray, rotation: np.ndarray) -> tuple[float, ...]:
        forward, down = rotation[:, 2], rotation[:, 1]
        return self.client.computeViewMatrix(
            cameraEyePosition=position.tolist(),
            cameraTargetPosition=(position + forward).tolist(),
            cameraUpVector=(-down).tolist(),
        )

    def render(self, position: np.ndarray, rotation: np.ndarray) -> Frame:
        cfg = self.config
        _, _, rgba, depth_buffer, seg = self.client.getCameraImage(
            cfg.width,
            cfg.height,
            viewMatrix=self.view_matrix(position, rotation),
            projectionMatrix=self._projection,
            renderer=p.ER_TINY_RENDERER,
        )
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(cfg.height, cfg.width, 4)[:, :, :3]
        buffer = np.asarray(depth_buffer, dtype=np.float32).reshape(cfg.height, cfg.width)
        depth, returned = linear_depth(buffer, cfg.near, cfg.max_depth)
        body = np.where(returned, np.asarray(seg, dtype=np.int32).reshape(cfg.height, cfg.width), -1)
        return Frame(rgb=np.ascontiguousarray(rgb), depth=depth, body=body, position=position, rotation=rotation)

    def intrinsics(self) -> tuple[float, float, float, float]:
        """(fx, fy, cx, cy) in pixels, for unprojecting depth into points."""
        cfg = self.config
        fy = (cfg.height / 2) / np.tan(np.radians(cfg.fov_deg) / 2)
        fx = fy  # PyBullet's fov is vertical; square pixels
        return fx, fy, (cfg.width - 1) / 2, (cfg.height - 1) / 2
