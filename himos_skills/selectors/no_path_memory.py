"""Which mapped objects had no path, until a door opens: the memory every selector keeps.

A failed plan costs no step and changes nothing in the world, so a selector that chose an
unreachable object once would choose it again (an argmax policy for ever: the episode
stalls). What has no path now may have one once another door is open, so the memory is
forgotten whenever the number of open doors changes. Greedy, SGoLAM+ and the learned
backend share this one rule (Greedy keeps its unreachable objects in queue order and re-queues
them when :class:`OpenDoorWatch` says the doors changed).
"""

from __future__ import annotations

from himos_skills.skills.context import SkillContext


class OpenDoorWatch:
    """Tells whether the number of open doors changed since it last looked (new ways, or fewer)."""

    def __init__(self, ctx: SkillContext) -> None:
        self._doors_open = ctx.world.open_door_count()

    def changed(self, ctx: SkillContext) -> bool:
        doors_open = ctx.world.open_door_count()
        if doors_open == self._doors_open:
            return False
        self._doors_open = doors_open
        return True


class NoPathMemory:
    """Instance labels whose path planning failed since the open-door count last changed."""

    def __init__(self, ctx: SkillContext) -> None:
        self._labels: set[int] = set()
        self._doors = OpenDoorWatch(ctx)

    def refresh(self, ctx: SkillContext) -> bool:
        """Forget everything if a door opened or closed since the last call; True if so."""
        if not self._doors.changed(ctx):
            return False
        self._labels.clear()
        return True

    def remember(self, label: int) -> None:
        self._labels.add(label)

    def __contains__(self, label: object) -> bool:
        return label in self._labels

    def __bool__(self) -> bool:
        return bool(self._labels)
