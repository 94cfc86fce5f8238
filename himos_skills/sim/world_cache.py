"""Worlds kept per (apartment, robot): building one costs ~0.1 s, a new episode only moves bodies."""

from __future__ import annotations

from himos_skills.sim.apartment import Apartment, apartment_path, load_apartment
from himos_skills.sim.camera import CameraConfig
from himos_skills.sim.world import World


class WorldCache:
    """One World per (scene, robot), reused across episodes; several caches never share one."""

    def __init__(self, camera: CameraConfig = CameraConfig()) -> None:
        self.camera = camera
        self._apartments: dict[str, Apartment] = {}
        self._worlds: dict[tuple[str, str], World] = {}

    def get(self, scene: str, robot: str) -> World:
        key = (scene, robot)
        if key not in self._worlds:
            if scene not in self._apartments:
                self._apartments[scene] = load_apartment(apartment_path(scene))
            self._worlds[key] = World(self._apartments[scene], robot=robot, camera=self.camera)
        return self._worlds[key]

    def close(self) -> None:
        for world in self._worlds.values():
            world.close()
        self._worlds.clear()
