"""The condition library the built-in skills' contracts are written in.

Each condition evaluates over the skill context (map, instance registry, robot state) and
names the symbolic fact it stands for, so a contract can also be applied in a what-if
simulation (:meth:`~himos_skills.skills.contract.Contract.simulate`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from himos_skills.sim.semantics import SemanticClass
from himos_skills.skills.contract import Condition

if TYPE_CHECKING:
    from himos_skills.skills.context import SkillContext

OPENABLE = (SemanticClass.DOOR, SemanticClass.CONTAINER)


def _mapped(ctx: "SkillContext", args: Mapping[str, Any]):  # noqa: ANN202 - MappedInstance | None
    return ctx.instance(int(args["slot"]))


def _instance_mapped(ctx: "SkillContext", args: Mapping[str, Any]) -> bool:
    return _mapped(ctx, args) is not None


def _instance_openable(ctx: "SkillContext", args: Mapping[str, Any]) -> bool:
    m = _mapped(ctx, args)
    return m is not None and m.kind in OPENABLE


def _instance_closed(ctx: "SkillContext", args: Mapping[str, Any]) -> bool:
    m = _mapped(ctx, args)
    return m is not None and m.kind in OPENABLE and not ctx.registry.is_open(m)


def _instance_open(ctx: "SkillContext", args: Mapping[str, Any]) -> bool:
    m = _mapped(ctx, args)
    return m is not None and ctx.registry.is_open(m)


def _instance_pending(ctx: "SkillContext", args: Mapping[str, Any]) -> bool:
    """Worth visiting: a target not found yet, or a door or container not opened yet."""
    m = _mapped(ctx, args)
    if m is None:
        return False
    if m.kind == SemanticClass.TARGET:
        return not ctx.target_found(m)
    return not ctx.registry.is_open(m) and not m.searched


def _at_navigation_goal(ctx: "SkillContext", args: Mapping[str, Any]) -> bool:
    goal = ctx.navigation_goal
    if goal is None:
        return False
    (x, y), tolerance = goal
    return math.hypot(ctx.pose.x - x, ctx.pose.y - y) <= tolerance + 1e-6


def _frontier_exists(ctx: "SkillContext", args: Mapping[str, Any]) -> bool:
    return ctx.update_frontier() is not None


def _container_searched(ctx: "SkillContext", args: Mapping[str, Any]) -> bool:
    m = _mapped(ctx, args)
    return m is not None and (m.kind != SemanticClass.CONTAINER or m.searched)


INSTANCE_MAPPED = Condition("instance_mapped", "instance in slot {slot} is mapped", _instance_mapped, ("mapped", "$slot"))
INSTANCE_OPENABLE = Condition("instance_openable", "instance in slot {slot} is a door or a container", _instance_openable, ("openable", "$slot"))
INSTANCE_CLOSED = Condition("instance_closed", "instance in slot {slot} is closed", _instance_closed, ("open", "$slot"), negated=True)
INSTANCE_OPEN = Condition("instance_open", "instance in slot {slot} is open (read from its joint)", _instance_open, ("open", "$slot"))
INSTANCE_PENDING = Condition(
    "instance_pending", "instance in slot {slot} is an unfound target or a door/container not yet opened", _instance_pending, ("done", "$slot"), negated=True
)
AT_NAVIGATION_GOAL = Condition("at_navigation_goal", "the robot is at its navigation goal", _at_navigation_goal, ("near", "$slot"))
FRONTIER_EXISTS = Condition("frontier_exists", "a frontier exists in the map", _frontier_exists, ("frontier",))
CONTAINER_SEARCHED = Condition("container_searched", "a container in slot {slot} was looked into", _container_searched, ("searched", "$slot"))
