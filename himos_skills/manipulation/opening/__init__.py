"""Physical opening (paper supplementary, "Motion planning"): place, reach, grasp, push or pull, release.

1. Placement and reach: the grasp point is on the handle's side facing the robot, the
   approach from the handle's outward normal; the pre-grasp pose is ``pregrasp_distance``
   out along it. A base pose and an arm configuration there are chosen from which the whole
   opening works when rehearsed kinematically (pinocchio IK over the whole arc), and OMPL
   RRTConnect plans the torso and arm there from the tuck (:mod:`.placement`,
   :mod:`.rehearsal`).
2. Grasp: the gripper moves straight in to the grasp point (IK steps) and the handle is
   attached to it by a point-to-point constraint: physics then drags the door or drawer,
   against the hold torque that keeps it shut, wherever the gripper goes (:mod:`.grasp`).
3. Push or pull: the gripper follows the object's own motion, read from its joint in
   PyBullet: an arc around the hinge axis (doors, cabinets) or a line along the slide
   (drawers), in small increments; the base keeps pace (forward or back for the differential
   TIAGo, any direction for the omnidirectional TIAGo Pro), collision-checked (:mod:`.push`).
4. Release, back off along the approach axis, plan back to the rest configuration
   (:mod:`.release`).

:mod:`.routine` runs the phases in order; :mod:`.session` holds what they share. Whether the
object opened is read from its joint at the end, never assumed. Failures carry a typed
:class:`OpeningFailure`. The routine is a generator: it yields after every low-level step (the
distance the base moved in it), and whoever drives it advances the world by one control step
per yield (:func:`step_world`, or the skill's ``ctx.wait()``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from himos_skills.manipulation.opening.geometry import ObjectJoint, grasp_geometry, push_on_pose
from himos_skills.manipulation.opening.parameters import OpeningConfig, OpeningFailure, OpeningResult, OpeningSteps
from himos_skills.manipulation.opening.routine import PhysicalOpening
from himos_skills.manipulation.opening.session import Route
from himos_skills.sim.objects import Articulated
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import World

__all__ = [
    "ObjectJoint",
    "OpeningConfig",
    "OpeningFailure",
    "OpeningResult",
    "OpeningSteps",
    "PhysicalOpening",
    "Route",
    "grasp_geometry",
    "open_physically",
    "push_on_pose",
    "run_opening",
    "step_world",
]


def step_world(world: World) -> None:
    """One control step of physics, forced: the grasp constraint moves even when all is still."""
    world.step_physics(force=True)


def run_opening(steps: OpeningSteps, advance: Callable[[], None]) -> OpeningResult:
    """Drive an opening to its end, calling ``advance`` once per low-level step."""
    while True:
        try:
            next(steps)
        except StopIteration as stop:
            return stop.value
        advance()


def open_physically(
    world: World,
    body: Articulated,
    config: OpeningConfig = OpeningConfig(),
    rng: np.random.Generator | None = None,
    preferred: tuple[BasePose, ...] = (),
    aim: float | None = None,
    push: bool = False,
    route: Route | None = None,
) -> OpeningSteps:
    """The physical opening of a door, cabinet or drawer from where the robot stands (a generator).

    ``preferred``: base poses to try right after the one the robot stands at (the skill passes
    the approach pose its navigation aimed for). ``aim``: the joint position to push to at least,
    where it lies past the usual aim and the arm can follow (the skill passes a hinged part's
    :func:`~himos_skills.skills.traversability.clear_position`). ``push``: grasp a hinged part
    on the face its handle moves away from (the skill's push-on after a pull, see
    :func:`.geometry.push_on_pose`). ``route``: the way round to a base pose that the base cannot
    drive to straight (the skill plans it on its traversability map). Yields after every low-level step (the base
    distance moved in it); the caller advances the world once per yield. Returns an
    :class:`OpeningResult` read from the object's joint.
    """
    return PhysicalOpening(world, body, config, rng if rng is not None else np.random.default_rng(0), aim, push, route).run(preferred)
