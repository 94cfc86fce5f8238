"""The state one physical opening's phases share: the robot's arm and base, the object, the clock.

Every phase (placement, rehearsal, grasp, push, release) works on one :class:`OpeningSession`:
the arm is kinematic and held where :meth:`OpeningSession.execute` put it, the base moves
only through collision-checked :meth:`OpeningSession.try_base`, and each low-level step is
one :meth:`OpeningSession.tick`, which yields to whoever drives the opening (the skill's
``ctx.wait()`` or :func:`~himos_skills.manipulation.opening.step_world`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator, Sequence

import numpy as np

from himos_skills.manipulation.arm_planner import CollisionChecker
from himos_skills.manipulation.kinematics import ArmKinematics, IKResult
from himos_skills.manipulation.opening.geometry import ObjectJoint, part_frame
from himos_skills.manipulation.opening.parameters import GOAL_TOLERANCE, OpeningConfig, OpeningFailure, OpeningResult
from himos_skills.planning.base_escape import plan_escape
from himos_skills.planning.turning_spots import TurningSpots
from himos_skills.manipulation.tuck import arm_is_tucked, hold_arm
from himos_skills.sim.objects import Articulated, DoorBody
from himos_skills.sim.robot import BasePose
from himos_skills.sim.robots import Arm
from himos_skills.sim.world import World

JOINT_LIMIT_MARGIN = 0.02  # rad or m below the object's upper joint limit where the push stops
IK_CENTRING = 0.02  # rad per IK iteration towards mid-range, in the null space, while following the handle
DRIVE_TURN_STEP = 0.1  # rad the base turns at most per step of a kinematic base move

# the way round to a base pose when the straight drive there is blocked: the poses between the
# base and the goal along a planned path (the skill plans it on its traversability map), or
# None where there is none
Route = Callable[[BasePose, BasePose], "list[BasePose] | None"]

# one increment of a rehearsed or replayed push: the base pose, the arm configuration and
# where the object's joint is then
Increment = tuple[BasePose, np.ndarray, float]


class OpeningSession:
    """One opening's shared state (see the module docstring)."""

    def __init__(
        self,
        world: World,
        body: Articulated,
        config: OpeningConfig,
        rng: np.random.Generator,
        aim: float | None = None,
        push: bool = False,
        route: Route | None = None,
    ) -> None:
        self.world, self.body, self.config, self.rng = world, body, config, rng
        self.route = route  # the way round where a straight drive is blocked (see legs_to)
        self.aim = aim  # where the caller wants the joint at least, if the arm gets it there (see goal_and_increment)
        self.push = push  # grasp a hinged part on the face its handle moves away from (geometry.grasp_geometry)
        self.ajar: float | None = None  # where a pull stops that only sets a room door ajar (routine.PULL_AJAR), once no pose pulls it open
        self.probing: tuple[OpeningFailure, str] | None = None  # no pose opens the door: its failure, while the door is moved a little to feel its lock (routine.LOCK_PROBE)
        self.kinematics = ArmKinematics(world.robot)  # the first arm; use_arm turns to another
        self._arms: dict[str, ArmKinematics] = {self.kinematics.end_effector_link: self.kinematics}  # by end-effector link
        self.hold_posture()  # before the checker reads which robot links touch in the tuck
        self.checker = CollisionChecker(world, self.kinematics, mirrored=config.mirrored_search)
        self.joint = ObjectJoint(world, body)
        # the omnidirectional base's side-on push poses and turning spots, where asked for (OpeningConfig.corridor_moves)
        self.corridor_moves = config.corridor_moves and world.robot.spec.drive != "differential"
        self.turning = TurningSpots(self.stands_free)  # where that base turns on its way (legs_to)
        # the omnidirectional base's SE(2)-planned way to poses no straight, turned or routed drive reaches (OpeningConfig.planned_approaches)
        self.planned_approaches = config.planned_approaches and world.robot.spec.drive != "differential"
        self.planned_back = False  # the way to the chosen pose was planned so: the way back may be too (Release.return_to_start)
        self._planned: dict[tuple[BasePose, tuple[BasePose, ...]], list[BasePose] | None] = {}  # planned_legs' searches, by start and goals (the arms are tucked in each)
        self.turns_back = False  # the way to the chosen pose turned on a spot: the way back may too (Release.return_to_start)
        self.constraint: int | None = None  # the grasp (a point-to-point constraint), while held
        self.handle_point_local = np.zeros(3)  # the grasped point in the moving part's frame
        self.ticks = 0
        self.base_travel = 0.0
        # every arm configuration executed since the arm left its tuck, with the base pose it
        # was executed at: the way back when no planned path to the tuck is found (Release.retrace)
        self.trail: list[tuple[BasePose, np.ndarray]] = []
        self.q_exec = self.kinematics.read_pybullet()
        self.execute(self.q_exec)
        self.normal_joint = body.joint_position  # where the object's joint was when the handle's normal was taken
        self.motion: list[Increment] = []  # the rehearsed push that is executed
        self.start = world.robot.pose  # where navigation left the robot (the base returns there afterwards)

    # ----------------------------------------------------------------- outcome and clock
    def result(self, failure: OpeningFailure | None, message: str, ajar: bool = False) -> OpeningResult:
        return OpeningResult(
            opened=self.body.is_open and failure is None,
            failure=failure,
            message=message,
            joint_position=self.body.joint_position,
            ticks=self.ticks,
            base_travel=self.base_travel,
            arm_tucked=arm_is_tucked(self.world.robot),
            ajar=ajar,
            planned_approach=self.planned_back,
            lock_probe=self.probing is not None,
            arm="" if self.kinematics.arm == self.world.robot.spec.arms[0] else self.kinematics.end_effector_link,
        )

    def tick(self, moved: float = 0.0) -> Generator[float, None, None]:
        """One low-level step (yields the base distance moved in it)."""
        self.ticks += 1
        self.base_travel += moved
        self.restore()
        yield moved
        self.restore()  # the arm is kinematic: whatever physics did to it is undone

    @property
    def out_of_time(self) -> bool:
        return self.ticks >= self.config.max_ticks

    # ----------------------------------------------------------------- arm
    def q(self) -> np.ndarray:
        """The executed arm configuration (collision checks set others in PyBullet and restore this)."""
        return self.q_exec.copy()

    def execute(self, q: np.ndarray) -> None:
        """Set the arm kinematically and hold it there with stiff position motors.

        The robot's multibody is simulated too: without motors holding them, the arm
        joints would sag under gravity during every physics step.
        """
        self.q_exec = np.asarray(q, dtype=float).copy()
        self.trail.append((self.base(), self.q_exec))
        hold_arm(self.world, self.kinematics, self.q_exec)

    def restore(self) -> None:
        self.kinematics.write_pybullet(self.q_exec)

    def use_arm(self, arm: Arm) -> None:
        """Open with ``arm`` from here on, every other arm held in its tuck (the arms are swapped only while tucked).

        A robot with two arms (TIAGo Pro) opens with the first; where no pose lets it, the
        handle's arc may suit the other: a pulled door whose handle sweeps across the chest
        takes the right forearm into the folded left arm (docs/manipulation.md, "Either arm").
        """
        if arm == self.kinematics.arm:
            return
        if arm.end_effector_link not in self._arms:
            self._arms[arm.end_effector_link] = ArmKinematics(self.world.robot, arm)
        self.kinematics = self._arms[arm.end_effector_link]
        self.hold_posture()
        self.checker = CollisionChecker(self.world, self.kinematics, mirrored=self.config.mirrored_search)
        self.q_exec = self.kinematics.read_pybullet()
        self.execute(self.q_exec)

    def hold_posture(self) -> None:
        """Put every other robot joint (head, fingers, TIAGo Pro's second arm) where the arm model locks it, and hold it there.

        The robot's multibody is simulated: unheld, those joints sag in every physics step and
        drift from one opening to the next (the Hey5 fingers fold into the handle, the
        checker's geometry no longer matches pinocchio's locked model). Wheels are left alone.
        """
        self.world.robot.hold_at_rest(skip=frozenset(self.kinematics.pybullet_joints), reset=True)

    def ik(self, point: np.ndarray, axis: np.ndarray, require_axis: bool) -> IKResult:
        return self.kinematics.solve(
            self.q(), point, axis, self.base(), axis_weight=0.5 if require_axis else 0.15, require_axis=require_axis, centring=IK_CENTRING
        )

    # ----------------------------------------------------------------- base
    def base(self) -> BasePose:
        return self.world.robot.pose

    def try_base(self, pose: BasePose) -> bool:
        """Move the base kinematically if the whole robot stays collision-free there."""
        before = self.base()
        self.world.robot.set_pose(pose)
        self.restore()
        if self.checker.collisions(check_base=True):
            self.world.robot.set_pose(before)
            return False
        return True

    def stands_free(self, pose: BasePose) -> bool:
        """Whether the robot, arm as it is, stands collision-free at ``pose`` (the base is put back)."""
        before = self.base()
        free = self.try_base(pose)
        self.world.robot.set_pose(before)
        self.restore()
        return free

    def drive_base(self, goal: BasePose, via: tuple[BasePose, ...] = ()) -> Generator[float, None, bool]:
        """Move the base to ``goal`` (through the poses ``via`` first) in steps of at most ``base_step`` (and turns of 0.1 rad), each collision-checked.

        The differential base cannot step sideways: a goal off its heading is reached by
        turning towards it (forwards or backwards, whichever turns less), driving straight and
        turning to the goal's heading. The omnidirectional one moves straight there.
        """
        for leg in (*via, goal):
            moved = yield from self._drive_leg(leg)
            if not moved:
                return False
        return True

    def _drive_leg(self, goal: BasePose) -> Generator[float, None, bool]:
        start = self.base()
        offset = goal.xy - start.xy
        heading = np.array([math.cos(start.yaw), math.sin(start.yaw)])
        sideways = abs(float(offset[0] * heading[1] - offset[1] * heading[0]))
        if self.world.robot.spec.drive == "differential" and sideways > 0.01:
            bearing = math.atan2(float(offset[1]), float(offset[0]))
            if abs(math.remainder(bearing - start.yaw, math.tau)) > math.pi / 2:
                bearing += math.pi  # back up to it
            yaw = start.yaw + math.remainder(bearing - start.yaw, math.tau)
            for waypoint in (BasePose(start.x, start.y, yaw), BasePose(goal.x, goal.y, yaw), goal):
                moved = yield from self._drive_straight(waypoint)
                if not moved:
                    return False
            return True
        return (yield from self._drive_straight(goal))

    def legs_to(self, goal: BasePose, may_turn: bool = False) -> tuple[BasePose, ...] | None:
        """The poses :meth:`drive_base` passes on its way to ``goal``: none (straight there), else a turn on the spot where there is room (``may_turn``, an omnidirectional base with ``OpeningConfig.corridor_moves``, :mod:`himos_skills.planning.turning_spots`), else those of the route; None if none gets there.

        Checked with :meth:`can_drive_via`. A handle-anchored pose for a pulled door in a small
        bathroom lay behind the washbasin from where navigation left the robot (it had
        snapped the approach point 0.6 m away from the furniture it fell on): no straight
        drive got to any of them, a planned one does. In a 1 m corridor TIAGo Pro could turn
        to face a door only at a spot near the corridor's middle, not on the straight way.
        Only room doors' poses turn (the caller says so with ``may_turn``): offered for
        cabinets too, turning spots took Pro to a cabinet pose from which its arm found no way
        back to the tuck (two stalled episodes in 84).
        """
        if self.can_drive_via(goal, ()):
            return ()
        if may_turn and self.corridor_moves:  # turn where there is room, then on (see planning.turning_spots)
            turn = self.turning.via(self.base(), goal)
            if turn is not None and self.can_drive_via(goal, turn):
                return turn
        if self.route is None:
            return None
        via = self.route(self.base(), goal)
        if via is None or not self.can_drive_via(goal, tuple(via)):
            return None
        return tuple(via)

    def planned_legs(self, goals: Sequence[BasePose]) -> tuple[BasePose, tuple[BasePose, ...]] | None:
        """For an omnidirectional base (``planned_approaches``): an SE(2) path to one of ``goals``, the goal it reaches and the poses on the way; None where none is found.

        :meth:`legs_to` drives straight, turns on a spot, or follows the traversability map's
        route leg by leg, each leg facing the way it goes; none of those gets TIAGo Pro's long
        base past a drawer it had opened beside a bedroom door (unseen_06: every one of the 57
        poses from which the door could be pulled was out of reach, so the door was given up
        three times and the episode lost), where a path that turns and translates together does.
        :func:`~himos_skills.planning.base_escape.plan_escape` searches that with OMPL's
        RRTConnect on this session's own check (the robot, arm as it is), budgeted in checks.
        The path is checked again as :meth:`drive_base` would drive it; the base is put back.
        A search is made once per start and goals: the other arms' choices and the pull only
        ajar ask the same again (a locked door's six searches cost 25-43 s of wall time).
        """
        if not self.planned_approaches or not goals:
            return None
        start = self.base()
        key = (start, tuple(goals))
        if key not in self._planned:  # the other arm's search, and the pull only ajar, ask again from the same pose
            self._planned[key] = plan_escape(self.stands_free, start, goals)  # stands_free puts the base back after each check
        path = self._planned[key]
        if path is None:
            return None
        end = path[-1]
        goal = min(goals, key=lambda g: float(np.linalg.norm(g.xy - end.xy)) + abs(math.remainder(g.yaw - end.yaw, math.tau)))
        legs = tuple(path[:-1])
        if not self.can_drive_via(goal, legs):
            return None
        return goal, legs

    def can_drive_to(self, goal: BasePose) -> bool:
        """Whether the base can drive from where it is to ``goal``, straight or along the route (see :meth:`legs_to`)."""
        return self.legs_to(goal) is not None

    def can_drive_via(self, goal: BasePose, via: tuple[BasePose, ...]) -> bool:
        """Whether :meth:`drive_base` would get the base from where it is to ``goal`` through ``via``: the same checked steps, played kinematically.

        A pose that is free may still lie past something the straight steps there meet (a
        pulled door's handle-anchored pose behind a bed's corner: the base stopped halfway and
        the opening failed after its rehearsal passed). The base, the clock and the travel are
        put back.
        """
        start, ticks, travel = self.base(), self.ticks, self.base_travel
        steps = self.drive_base(goal, via)
        try:
            while True:
                next(steps)
        except StopIteration as stop:
            return bool(stop.value)
        finally:
            steps.close()
            self.world.robot.set_pose(start)
            self.restore()
            self.ticks, self.base_travel = ticks, travel

    def _drive_straight(self, goal: BasePose) -> Generator[float, None, bool]:
        """Interpolate the base pose from where it is to ``goal``, each step collision-checked."""
        start = self.base()
        distance = float(np.linalg.norm(goal.xy - start.xy))
        n = max(1, int(math.ceil(max(distance / self.config.base_step, abs(goal.yaw - start.yaw) / DRIVE_TURN_STEP))))
        for k in range(1, n + 1):
            before = self.base()
            f = k / n
            pose = BasePose(start.x + (goal.x - start.x) * f, start.y + (goal.y - start.y) * f, start.yaw + (goal.yaw - start.yaw) * f)
            if not self.try_base(pose):
                return False
            yield from self.tick(float(np.linalg.norm(self.base().xy - before.xy)))
        return True

    # ----------------------------------------------------------------- object
    def handle_point(self) -> np.ndarray:
        """Where the grasped point of the handle is now (it moves with the object)."""
        centre, rotation = part_frame(self.world, self.body)
        return centre + rotation @ self.handle_point_local

    def goal_and_increment(self) -> tuple[float, float]:
        """Where the push aims and its step per increment.

        The aim is past the open threshold, or the caller's ``aim`` where that is further (a
        room door open enough for the navigation planner to pass its doorway), short of the
        joint's limit. Where the arm cannot follow that far, :meth:`accept_position` decides.
        A pull that only sets the door ajar aims at ``ajar`` and no further.
        """
        config = self.config
        margin, increment = (config.door_margin, config.door_increment) if self.joint.revolute else (config.drawer_margin, config.drawer_increment)
        if self.ajar is not None:
            return self.ajar, increment
        goal = max(self.body.open_threshold + margin, self.aim if self.aim is not None else -math.inf)
        return min(goal, self.joint.upper - JOINT_LIMIT_MARGIN), increment

    def accept_position(self) -> float:
        """The joint position past which a push that the arm cannot continue still counts as done.

        The push aims ``door_margin`` past the open threshold; where the arm runs out of reach
        or into a joint limit short of that aim but well past the threshold (a room door at
        1.28 of 1.35 rad), the rehearsal passes and the execution stops there.
        """
        if self.ajar is not None:
            return self.ajar - GOAL_TOLERANCE * self.config.door_increment
        margin = self.config.door_accept_margin if self.joint.revolute else self.config.drawer_accept_margin
        return self.body.open_threshold + margin

    def set_leaf_wall_contacts(self, enabled: bool) -> None:
        """Switch contacts between a room door's leaf and the walls off while it is pushed (and on again).

        The door model hinges on the wall's centre line (sim/objects/door.urdf.in), so the
        leaf's hinge-side edge sweeps through the end of the wall it hangs on: at 0.46 rad its
        corner meets that wall end and no force opens it further. The magic opening and the
        world's own checks already treat a leaf against its jambs as by construction; the
        physical opening does the same, and leaves them off after the push if the open leaf
        still overlaps a wall end (on again, they would slam it shut). Cabinet doors hinge on
        their carcass and keep every contact.
        """
        if not isinstance(self.body, DoorBody):
            return
        client = self.world.client
        if enabled and any(client.getClosestPoints(wall, self.body.body, 0.0) for wall in self.world.walls):
            return  # the open leaf overlaps a wall end: contacts now would slam it back shut
        for wall in self.world.walls:
            for part in range(-1, client.getNumJoints(self.body.body)):
                client.setCollisionFilterPair(wall, self.body.body, -1, part, int(enabled))

    def contacts_off_with_object(self) -> None:
        """Keep physics contacts between the robot and the object off, explicitly, for the whole opening and after.

        The world gives the robot no physics contacts at all (``sim.robot``: the base is
        kinematic and collisions are queried); the arm is kinematic too, so a hand overlapping
        the handle by a millimetre would push on the object with whatever impulse the solver
        finds. Only the grasp constraint moves the object; the collision checker keeps the
        robot clear of it. Earlier versions switched these pairs "on again" once the arm was
        tucked, which turned on contacts the world never had: the base driving back past an
        open room door then knocked it from 1.35 to 0.69 rad, and the pairs stayed on for
        the next attempt with the pooled object (the hand pushing a cabinet door past its stop
        on the way in was one).
        """
        client, robot, body = self.world.client, self.world.robot.body, self.body.body
        for link in self.checker.all_links:
            for part in range(-1, client.getNumJoints(body)):
                client.setCollisionFilterPair(robot, body, link, part, 0)
