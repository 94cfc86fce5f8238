"""Instance bookkeeping the skills need: what is mapped, where, its state, and its slot.

The high-level policy addresses at most ten instances (doors, containers, targets) through
a one-hot slot that maps to an instance colour (paper Sec. IV-C). An instance gets the next
free slot the first time enough of it is in the map, and keeps it for the episode. Poses come
from the simulator once an instance is mapped (the paper's assumption (iii): an object
detector gives object poses and whether an interaction succeeded).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from himos_skills.mapping.config import MapConfig
from himos_skills.mapping.palette import Colour, draw_instance_colours
from himos_skills.mapping.semantic_map import SemanticMap
from himos_skills.sim.objects import Articulated
from himos_skills.sim.semantics import Instance, SemanticClass
from himos_skills.sim.world import World


@dataclass
class MappedInstance:
    """One door, container or target the robot has mapped."""

    slot: int
    label: int
    kind: SemanticClass
    name: str
    index: int  # into world.doors / world.containers / world.targets
    colour: Colour
    first_mapped_step: int
    searched: bool = False  # containers: opened and looked into

    @property
    def kind_name(self) -> str:
        return self.kind.name.lower()


class InstanceRegistry:
    """Slots and state of the mapped instances of one episode."""

    def __init__(self, world: World, rng: np.random.Generator, config: MapConfig = MapConfig()) -> None:
        self.world = world
        self.config = config
        instances = list(world.semantics.instances.values())
        colours = draw_instance_colours(rng, len(instances))
        order = rng.permutation(len(instances))  # which colour an instance gets is random per episode
        self._colour_of = {inst.label: colours[int(i)] for inst, i in zip(instances, order)}
        self._known: dict[int, Instance] = {inst.label: inst for inst in instances}
        self.by_label: dict[int, MappedInstance] = {}
        self.slots: list[MappedInstance | None] = [None] * config.max_instances
        self.overflow: list[int] = []  # mapped instances that found no free slot

    def colour(self, label: int) -> Colour:
        return self._colour_of[label]

    def update(self, semantic_map: SemanticMap, step: int, counts: np.ndarray | None = None) -> list[MappedInstance]:
        """Register instances that became mapped; returns the new ones."""
        counts = semantic_map.label_counts() if counts is None else counts  # callers that have them pass them
        new = []
        for label, inst in self._known.items():
            if label in self.by_label or label in self.overflow or counts[label] < self.config.instance_min_cells:
                continue
            try:
                slot = self.slots.index(None)
            except ValueError:
                self.overflow.append(label)
                continue
            mapped = MappedInstance(slot, label, inst.kind, inst.name, inst.index, self._colour_of[label], step)
            self.slots[slot] = mapped
            self.by_label[label] = mapped
            new.append(mapped)
        return new

    def in_slot(self, slot: int) -> MappedInstance | None:
        return self.slots[slot] if 0 <= slot < len(self.slots) else None

    def body_of(self, mapped: MappedInstance) -> Articulated | None:
        """The door or container behind an instance (None for targets)."""
        if mapped.kind == SemanticClass.DOOR:
            return self.world.doors[mapped.index]
        if mapped.kind == SemanticClass.CONTAINER:
            return self.world.containers[mapped.index]
        return None

    def is_open(self, mapped: MappedInstance) -> bool:
        body = self.body_of(mapped)
        return body is not None and body.is_open

    def is_locked(self, mapped: MappedInstance) -> bool:
        return mapped.kind == SemanticClass.DOOR and self.world.doors[mapped.index].locked

    def position(self, mapped: MappedInstance) -> np.ndarray:
        """World xy of the instance (a door's doorway centre, a container's centre, a target)."""
        if mapped.kind == SemanticClass.DOOR:
            return np.array(self.world.doors[mapped.index].spec.center)
        if mapped.kind == SemanticClass.CONTAINER:
            return np.array(self.world.containers[mapped.index].pose[:2])
        return self.world.targets[mapped.index].position[:2].copy()

    def mapped(self, kind: SemanticClass | None = None) -> list[MappedInstance]:
        return [m for m in self.slots if m is not None and (kind is None or m.kind == kind)]
