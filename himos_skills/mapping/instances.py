"""Instance bookkeeping the skills need: what is mapped, where, its state, and its slot.

The high-level policy addresses at most ten instances (doors, containers, targets) through
a one-hot slot that maps to a fixed colour (paper Sec. IV-C: "instance IDs are selected
through a one-hot vector mapping to fixed colors"). An instance gets a free slot at random
the first time enough of it is in the map ("randomly assigned whenever a new instance is
detected"), so its colour changes between episodes but names the slot within one: the map
shows the policy where each action's instance is.

A slot whose instance is done (a target found, a door or container opened, or one the opening
skill gave up on after repeated failed openings, a locked door above all) is freed at the
next decision and given to an instance that waited for one. Done instances are never valid
actions (the paper masks opened doors and cabinets), so freeing their slot loses nothing;
without it, apartments with more than ten doors, containers and targets ran out of slots and
the last target's container never became an action (every selector timed out on it).
Slots change only between decisions (:meth:`InstanceRegistry.recycle`), never while a skill
runs, so a skill's effects are checked on the instance it was called for.

Poses come from the simulator once an instance is mapped (the paper's assumption (iii): an
object detector gives object poses and whether an interaction succeeded).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from himos_skills.mapping.config import MapConfig
from himos_skills.mapping.palette import SLOT_COLOURS, Colour, done_colour
from himos_skills.mapping.semantic_map import SemanticMap
from himos_skills.sim.objects import Articulated
from himos_skills.sim.semantics import Instance, SemanticClass
from himos_skills.sim.world import World


@dataclass
class MappedInstance:
    """One door, container or target the robot has mapped."""

    slot: int  # the last slot it held, once released
    label: int
    kind: SemanticClass
    name: str
    index: int  # into world.doors / world.containers / world.targets
    colour: Colour
    first_mapped_step: int
    searched: bool = False  # containers: opened and looked into
    released: bool = False  # done, its slot given back (drawn in its kind's "done" colour)
    failed_openings: int = 0  # openings tried from in front of it that left it closed
    failed_visits: int = 0  # navigations to it that changed nothing: a target still unseen within reach, or a drive that stuck or timed out
    # no longer offered to a selector: too many failed openings, or too many visits to a target
    # that left it unseen (hidden under or behind furniture from where the robot can stand)
    given_up: bool = False

    @property
    def kind_name(self) -> str:
        return self.kind.name.lower()

    def count_failed_opening(self, give_up_after: int) -> None:
        """An opening from in front of it left it closed; give it up at ``give_up_after`` (0: never)."""
        self.failed_openings += 1
        self._give_up_at(self.failed_openings, give_up_after)

    def give_up(self) -> None:
        """No longer offered to a selector, whatever the counts (an opening found it held fast: locked)."""
        self.given_up = True

    def count_failed_visit(self, give_up_after: int) -> None:
        """A navigation changed nothing (ended within reach of this target, still unseen, or its drive stuck or timed out); give it up at ``give_up_after`` (0: never)."""
        self.failed_visits += 1
        self._give_up_at(self.failed_visits, give_up_after)

    def _give_up_at(self, failures: int, give_up_after: int) -> None:
        if give_up_after and failures >= give_up_after:
            self.given_up = True


class InstanceRegistry:
    """Slots and state of the mapped instances of one episode."""

    def __init__(self, world: World, rng: np.random.Generator, config: MapConfig = MapConfig()) -> None:
        if config.max_instances > len(SLOT_COLOURS):
            raise ValueError(f"max_instances is {config.max_instances}; the palette has {len(SLOT_COLOURS)} slot colours")
        self.world = world
        self.config = config
        self._rng = rng
        self._known: dict[int, Instance] = dict(world.semantics.instances)
        self.by_label: dict[int, MappedInstance] = {}
        self.slots: list[MappedInstance | None] = [None] * config.max_instances
        self.waiting: list[tuple[int, int]] = []  # (label, step first mapped) without a slot yet, first mapped first

    def colour(self, slot: int) -> Colour:
        """The fixed colour of a slot."""
        return SLOT_COLOURS[slot]

    def update(self, semantic_map: SemanticMap, step: int, counts: np.ndarray | None = None) -> list[MappedInstance]:
        """Register instances that became mapped, in free slots while there are; returns those
        that got a slot. The others wait for :meth:`recycle`."""
        counts = semantic_map.label_counts() if counts is None else counts  # callers that have them pass them
        new = []
        waiting = {label for label, _ in self.waiting}
        for label, inst in self._known.items():
            if label in self.by_label or label in waiting or counts[label] < self.config.instance_min_cells:
                continue
            if self.is_open(inst):  # mapped already open: nothing to do with it, so no slot
                self.by_label[label] = MappedInstance(-1, label, inst.kind, inst.name, inst.index, done_colour(inst.kind), step, released=True)
                continue
            if not self.config.offer_locked_doors and self.is_locked(inst):  # as the authors: never an action, drawn as a wall
                self.by_label[label] = MappedInstance(-1, label, inst.kind, inst.name, inst.index, done_colour(inst.kind), step, released=True, given_up=True)
                continue
            mapped = self._assign(label, step)
            if mapped is None:
                self.waiting.append((label, step))
            else:
                new.append(mapped)
        return new

    def recycle(self, found: set[int]) -> list[MappedInstance]:
        """Between decisions: free the slots of done instances (``found``: labels of found
        targets) and give them to waiting instances; returns those that got a slot."""
        for slot, mapped in enumerate(self.slots):
            if mapped is not None and self._is_done(mapped, found):
                mapped.released = True
                self.slots[slot] = None
        given = []
        while self.waiting and None in self.slots:
            label, step = self.waiting.pop(0)
            mapped = self._assign(label, step)
            assert mapped is not None
            given.append(mapped)
        return given

    def _assign(self, label: int, step: int) -> MappedInstance | None:
        free = [i for i, m in enumerate(self.slots) if m is None]
        if not free:
            return None
        slot = int(self._rng.choice(free))
        inst = self._known[label]
        mapped = MappedInstance(slot, label, inst.kind, inst.name, inst.index, SLOT_COLOURS[slot], step)
        self.slots[slot] = mapped
        self.by_label[label] = mapped
        return mapped

    def _is_done(self, mapped: MappedInstance, found: set[int]) -> bool:
        if mapped.kind == SemanticClass.TARGET:
            return mapped.label in found or mapped.given_up
        return mapped.searched or mapped.given_up or self.is_open(mapped)

    def reoffer(self, label: int) -> None:
        """A target given up on has become seen (more of it was mapped from elsewhere): offer
        it again. Forgotten once released, the next :meth:`update` gives it a slot afresh (a
        new ``first_mapped_step``, so selectors that keep per-instance state treat it as new)."""
        mapped = self.by_label.get(label)
        if mapped is None or mapped.kind != SemanticClass.TARGET or not mapped.given_up:
            return
        if mapped.released:
            del self.by_label[label]
        else:
            mapped.given_up = False

    def in_slot(self, slot: int) -> MappedInstance | None:
        return self.slots[slot] if 0 <= slot < len(self.slots) else None

    def body_of(self, mapped: MappedInstance | Instance) -> Articulated | None:
        """The door or container behind an instance (None for targets)."""
        if mapped.kind == SemanticClass.DOOR:
            return self.world.doors[mapped.index]
        if mapped.kind == SemanticClass.CONTAINER:
            return self.world.containers[mapped.index]
        return None

    def is_open(self, mapped: MappedInstance | Instance) -> bool:
        body = self.body_of(mapped)
        return body is not None and body.is_open

    def is_locked(self, mapped: MappedInstance | Instance) -> bool:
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
