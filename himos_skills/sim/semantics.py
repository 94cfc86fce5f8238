"""Semantic labels the camera reports: classes for stuff, one label per task-object instance.

Labels fit a uint8 image. Stuff classes are fixed; every door, container and target of the
current episode gets its own label from ``FIRST_INSTANCE_LABEL`` on, so the semantic image
distinguishes each instance (the mapping module turns these into instance colours).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np


class SemanticClass(IntEnum):
    NONE = 0  # no return (beyond max depth) or an invisible body (the robot itself)
    FLOOR = 1
    WALL = 2
    OBSTACLE = 3  # furniture and anything else static
    DOOR = 4
    CONTAINER = 5
    TARGET = 6


FIRST_INSTANCE_LABEL = 8
MAX_LABEL = 255


@dataclass(frozen=True)
class Instance:
    """One task-object instance of the episode, as the camera labels it."""

    label: int
    kind: SemanticClass
    name: str
    index: int  # position within its kind's list in the world (doors, containers, targets)


class SemanticTable:
    """Maps PyBullet body ids to semantic labels and labels to instances."""

    def __init__(self) -> None:
        self._body_label: dict[int, int] = {}
        self.instances: dict[int, Instance] = {}
        self._lut = np.zeros(1, dtype=np.uint8)

    def set_stuff(self, body: int, kind: SemanticClass) -> None:
        self._body_label[body] = int(kind)

    def clear_instances(self) -> None:
        for inst in self.instances.values():
            for body, label in list(self._body_label.items()):
                if label == inst.label:
                    del self._body_label[body]
        self.instances.clear()

    def add_instance(self, body: int, kind: SemanticClass, name: str, index: int) -> Instance:
        label = FIRST_INSTANCE_LABEL + len(self.instances)
        if label > MAX_LABEL:
            raise ValueError(f"more than {MAX_LABEL - FIRST_INSTANCE_LABEL + 1} task objects do not fit a uint8 label")
        inst = Instance(label=label, kind=kind, name=name, index=index)
        self.instances[label] = inst
        self._body_label[body] = label
        return inst

    def rebuild(self, num_bodies: int) -> None:
        """Refresh the lookup table after bodies or instances changed.

        ``num_bodies`` is the client's body count, so that every body id that can appear in an
        image has an entry (unregistered bodies, like the robot, read as NONE).
        """
        size = max(max(self._body_label, default=0) + 1, num_bodies) + 1
        lut = np.zeros(size, dtype=np.uint8)
        for body, label in self._body_label.items():
            lut[body + 1] = label
        self._lut = lut

    def labels(self, body_image: np.ndarray) -> np.ndarray:
        """Semantic label image (uint8) from a PyBullet body-id image (-1 = nothing)."""
        return self._lut[body_image + 1]

    def kind_of(self, label: int) -> SemanticClass:
        if label >= FIRST_INSTANCE_LABEL:
            return self.instances[label].kind if label in self.instances else SemanticClass.NONE
        return SemanticClass(label)

    def instances_of(self, kind: SemanticClass) -> list[Instance]:
        return [i for i in self.instances.values() if i.kind == kind]
