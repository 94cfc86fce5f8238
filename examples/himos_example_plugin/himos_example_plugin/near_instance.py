"""A plug-in condition: the instance in a slot is within reach of the robot.

A :class:`~himos_skills.skills.contract.Condition` is data: a name, a description whose
``{placeholders}`` are its arguments (``{slot}`` is checked as an instance slot, 0-9, when a
tree loads), a check that evaluates it in the world, and the symbolic fact it stands for (for
what-if planning with ``Contract.simulate``). The package registers it under the entry-point
group ``himos_skills.conditions`` (``pyproject.toml``); a tree then names it like a built-in::

    - condition: {condition: instance_near, args: {slot: 0}}

and a skill's contract can list it among its preconditions or effects.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from himos_skills.skills.context import SkillContext
from himos_skills.skills.contract import Condition

NEAR_DISTANCE = 1.5  # m between the base centre and the instance's mapped position: an arm's reach plus a step


def _instance_near(ctx: SkillContext, args: Mapping[str, Any]) -> bool:
    """Whether the slot holds a mapped instance no farther than ``NEAR_DISTANCE`` (straight line).

    Read from the map (the registry's position of what the camera saw), not from the
    simulator: a condition sees what the robot knows, as the built-in ones do.
    """
    mapped = ctx.instance(int(args["slot"]))  # None: nothing mapped in that slot
    if mapped is None:
        return False
    x, y = ctx.registry.position(mapped)
    return math.hypot(x - ctx.pose.x, y - ctx.pose.y) <= NEAR_DISTANCE


INSTANCE_NEAR = Condition(
    name="instance_near",  # the same as its entry-point name, so messages and `himos skills list` agree
    description=f"instance in slot {{slot}} is within {NEAR_DISTANCE} m of the robot",
    check=_instance_near,
    fact_template=("near_robot", "$slot"),  # $slot is replaced by the argument: ("near_robot", "3")
)
