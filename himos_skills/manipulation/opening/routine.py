"""The physical opening from start to end: its phases in order, each a module of this package.

1. Placement and reach (:mod:`.placement`, :mod:`.rehearsal`): a base pose and an arm
   configuration at the pre-grasp pose from which the whole opening works when rehearsed
   kinematically, and an OMPL RRTConnect arm path there from the tuck. Where navigation left
   the robot is tried first, then the placement's candidates, best first.
2. The base moves there (collision-checked steps) and the arm follows its path.
3. Grasp (:mod:`.grasp`): straight in to the handle, the handle attached to the gripper.
4. Push or pull (:mod:`.push`): the push is rehearsed again from the grasp as it really is,
   then replayed with physics.
5. Release and retract (:mod:`.release`): let go, back off, plan back to the tuck, drive back
   to where navigation left the robot.
"""

from __future__ import annotations

import numpy as np

from himos_skills.manipulation.arm_planner import interpolate, plan_arm_motion
from himos_skills.manipulation.opening.geometry import grasp_geometry
from himos_skills.manipulation.opening.grasp import Grasp
from himos_skills.manipulation.opening.parameters import FOLLOW_MODES, OpeningConfig, OpeningFailure, OpeningSteps, Reason
from himos_skills.manipulation.opening.placement import BasePlacement
from himos_skills.manipulation.opening.push import PushPull
from himos_skills.manipulation.opening.rehearsal import Rehearsal
from himos_skills.manipulation.opening.release import Release
from himos_skills.manipulation.opening.session import Increment, OpeningSession
from himos_skills.sim.objects import Articulated, DoorBody
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import World

REPOSITION_RESTARTS = 32  # random IK seeds per base pose (12 left a room door to the luck of the seed: most poses got no collision-free solution)
REHEARSALS = 34  # kinematic rehearsals of the whole opening (one per collision-free pre-grasp solution) at most
# per base pose: the first pose's 24 IK restarts used to spend the whole budget, and base
# poses that put the handle where the arm can follow it (TIAGo beside a cabinet's hinge
# side) were never rehearsed
REHEARSALS_PER_POSE = 2
# ... except where navigation left the robot: a pushed room door needs depth there (which of
# many IK solutions keeps the elbow off the wall beside the doorway), a cabinet breadth
REHEARSALS_AT_START = 10

# a chosen base pose, the arm's path to the pre-grasp pose from the tuck, and the rehearsed push
Choice = tuple[BasePose, np.ndarray, list[Increment]]


class PhysicalOpening:
    """One physical opening of a door, cabinet or drawer from where the robot stands."""

    def __init__(self, world: World, body: Articulated, config: OpeningConfig, rng: np.random.Generator) -> None:
        self.session = session = OpeningSession(world, body, config, rng)
        self.placement = BasePlacement(session)
        self.rehearsal = Rehearsal(session)
        self.grasp = Grasp(session)
        self.push = PushPull(session)
        self.release = Release(session)

    def choose(self, pre: np.ndarray, grasp: np.ndarray, normal: np.ndarray) -> Choice | Reason:
        """Phase 1: the first base pose (start, then the candidates) with a rehearsed opening and an arm path to it.

        Each pose gets IK restarts for the pre-grasp pose; each collision-free solution is
        rehearsed (both follow modes) until one works and OMPL finds an arm path to it, within
        ``REHEARSALS`` rehearsals in all. The base is put back where it was.
        """
        s = self.session
        start = s.base()
        why = "no collision-free arm configuration in front of the handle"
        failure = OpeningFailure.IK_FAILURE
        budget = [REHEARSALS]
        goal, _ = s.goal_and_increment()
        travel = goal - s.body.joint_position
        arc = [pre, s.joint.move_point(grasp, travel / 2), s.joint.move_point(grasp, travel)]
        pulled_door = isinstance(s.body, DoorBody) and float((arc[-1][:2] - arc[0][:2]) @ (start.xy - arc[0][:2])) > 0.0
        pull = self.placement.pull_candidates(grasp, normal) if pulled_door else None
        try:
            for i, pose in enumerate([start, *self.placement.candidates(pre, arc, pull)]):
                if budget[0] <= 0:
                    break
                if i > 0 and not s.try_base(pose):
                    continue
                rehearsed: list[Reason] = []
                plans: list[tuple[np.ndarray, list[Increment]]] = []

                def accept(q: np.ndarray) -> bool:
                    if budget[0] <= 0 or len(rehearsed) >= (REHEARSALS_AT_START if i == 0 else REHEARSALS_PER_POSE) or not s.checker.valid(q):
                        return False
                    budget[0] -= 1
                    for mode in FOLLOW_MODES:
                        self.rehearsal.follow_mode = mode
                        outcome = self.rehearsal.rehearse(q, pre, grasp, normal)
                        if outcome is None:
                            break
                    if outcome is None:  # it works from there: is there an arm path to it?
                        s.restore()
                        plan = plan_arm_motion(s.checker, s.q(), q, s.config.plan_time, s.config.plan_checks)
                        if plan.found:
                            plans.append((plan.path, list(self.rehearsal.increments)))
                            return True
                        outcome = (OpeningFailure.NO_PLAN, f"no arm path to the pre-grasp pose ({plan.status})")
                    rehearsed.append(outcome)
                    return False

                restarts = s.config.ik_restarts if i == 0 else REPOSITION_RESTARTS
                solution = s.kinematics.solve_with_restarts(s.q(), pre, -normal, pose, s.rng, restarts, accept=accept)
                s.restore()  # accept() left its last test configuration set
                if solution.success and plans:
                    return pose, plans[-1][0], plans[-1][1]
                if rehearsed:
                    failure, why = rehearsed[-1][0], rehearsed[-1][1]
                    if failure != OpeningFailure.NO_PLAN:
                        why = f"no rehearsal of the opening succeeded ({why})"
            return failure, why
        finally:
            s.world.robot.set_pose(start)
            s.restore()

    def run(self) -> OpeningSteps:
        s = self.session
        grasp, normal = grasp_geometry(s.world, s.body, s.joint)
        pre = grasp + normal * s.config.pregrasp_distance
        s.start = start = s.base()
        chosen = self.choose(pre, grasp, normal)
        if isinstance(chosen[0], OpeningFailure):
            return s.result(*chosen)  # type: ignore[arg-type]
        goal, path, s.motion = chosen  # type: ignore[misc]
        # 2. the base to the chosen pose, the arm along its path to the pre-grasp pose
        if goal != start:
            moved = yield from s.drive_base(goal)
            if not moved:
                return s.result(OpeningFailure.COLLISION, "the base could not move to where the arm reaches the handle")
        for q in interpolate(path)[1:]:
            s.execute(q)
            yield from s.tick()
        # 3. straight in to the handle and grasp it
        failed = yield from self.grasp.approach(pre, grasp, normal)
        if failed is not None:
            return (yield from self.release.fail_and_retract(*failed))
        self.grasp.attach()
        # 4. the push is rehearsed again from the grasp as it really is: the base's drive and the
        # approach can nudge the object (a cabinet door a few degrees), and the replay of a
        # push rehearsed from a different handle position drags it the wrong way
        # (if that rehearsal fails, the one from the plan is replayed all the same)
        if self.rehearsal.rehearse(None, pre, grasp, normal) is None:
            s.motion = list(self.rehearsal.increments)
        self.grasp.free_the_moving_part()
        yield from s.tick()
        failed = yield from self.push.run()
        self.release.release()
        if failed is not None and not s.body.is_open:
            return (yield from self.release.fail_and_retract(*failed))
        # 5. back off and go back to the rest configuration
        retracted = yield from self.release.retract()
        if retracted is not None:
            return s.result(*retracted)
        yield from self.release.return_to_start()
        if not s.body.is_open:
            return s.result(OpeningFailure.JOINT_LIMIT, f"the object stopped at {s.body.joint_position:.2f}, short of {s.body.open_threshold:.2f}")
        return s.result(None, f"opened to {s.body.joint_position:.2f}")
