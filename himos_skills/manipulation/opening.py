"""Physical opening (paper supplementary, "Motion planning"): plan, grasp, push or pull, release.

1. The grasp point is on the handle's side facing the robot, the approach from the handle's
   outward normal; the pre-grasp pose is ``pregrasp_distance`` out along it.
2. An OMPL RRTConnect plan takes the torso and arm there from where they are (the tuck);
   the path is executed waypoint by waypoint, one low-level step each.
3. The gripper moves straight in to the grasp point (IK steps) and the handle is attached to
   it by a point-to-point constraint: physics then drags the door or drawer, against the
   hold torque that keeps it shut, wherever the gripper goes.
4. The gripper follows the object's own motion, read from its joint in PyBullet: an arc
   around the hinge axis (doors, cabinets) or a line along the slide (drawers), in small
   increments each solved by pinocchio IK. When the arm cannot follow (IK fails or the
   reach is exceeded) the kinematic base moves a little in the direction the arm needs
   (forward or back for the differential TIAGo, any direction for the omnidirectional
   TIAGo Pro), collision-checked, and the increment is tried again.
5. Release, back off along the approach axis, plan back to the rest configuration.

Whether the object opened is read from its joint at the end, never assumed. Failures carry
a typed :class:`OpeningFailure`. The routine is a generator: it yields after every low-level
step (the distance the base moved in it), and whoever drives it advances the world by one
control step per yield (:func:`step_world`, or the skill's ``ctx.wait()``).
"""

from __future__ import annotations

import enum
import itertools
import math
from collections.abc import Callable, Generator
from dataclasses import dataclass

import numpy as np
import pybullet as p

from himos_skills.manipulation.arm_planner import PLAN_CHECK_BUDGET, PLAN_TIME_LIMIT, CollisionChecker, interpolate, plan_arm_motion
from himos_skills.manipulation.kinematics import ArmKinematics, IKResult
from himos_skills.manipulation.tuck import arm_is_tucked, hold_arm
from himos_skills.sim.objects import Articulated, DoorBody
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import World

HANDLE_INSET = 0.015  # m inside the handle's outer face where the grasp point lies
LEVER_MIN_LENGTH = 0.06  # m: a hinged part's handle longer than this horizontally is a lever
LEVER_END_INSET = 0.02  # m from the lever's hinge-side end where it is grasped
APPROACH_STEP = 0.01  # m per IK solve on the straight approach to the handle
APPROACH_STEPS_PER_TICK = 3  # IK solves per low-level step on the approach (3 cm per 0.1 s)
COMFORT_REACH = 0.55  # m, horizontal shoulder-to-grasp distance the base moves towards
MAX_REACH = 0.80  # m, horizontal shoulder-to-grasp distance beyond which the base must follow
JOINT_LIMIT_MARGIN = 0.02  # rad or m below the object's upper joint limit where the push stops
SETTLE_TICKS = 2
GOAL_TOLERANCE = 0.5  # of an increment: the object lags the gripper a little, this close is there
REPOSITION_BACK = 0.4  # m the base may back off along its heading to reach the pre-grasp pose
REPOSITION_FORWARD = 0.2  # m it may drive forward for it
REPOSITION_TURNS = (0.0, -0.25, 0.25, -0.5, 0.5)  # rad it may turn on the spot for it
REPOSITION_TURN_COST = 0.6  # m of travel one radian of turning counts as when ranking base poses
REPOSITION_MIN_REACH, REPOSITION_MAX_REACH = 0.35, 0.75  # m shoulder-to-pre-grasp distances worth trying
FOLLOW_GAIN = 1.0  # of the handle's motion per increment that the base follows
IK_CENTRING = 0.02  # rad per IK iteration towards mid-range, in the null space, while following the handle
SWEET_REACH = 0.6  # m straight ahead of the shoulder where both arms reach a handle most easily
REPOSITION_SPOT_WEIGHT = 1.0  # m of travel that one metre between the point and that spot counts as
# base poses tried at most: with 20, TIAGo pushed a room door from the pose navigation
# delivers (its hand at the fingers' rest, as every episode now starts) only where the IK seeds
# were lucky; 40 found a pose for those seeds too (a failing attempt takes ~10 s instead of ~3)
REPOSITION_CANDIDATES = 40
REPOSITION_LATERAL = (0.0, -0.1, 0.1, -0.2, 0.2, -0.3, 0.3, -0.4, 0.4, -0.5, 0.5)  # m sideways (the differential base turns, drives and turns back)
ARC_TRAVEL_WEIGHT = 0.3  # of the travel in the ranking by the handle's arc: where the whole arc is comfortable is worth a longer move
HINGE_SIDESTEP = 0.3  # m towards a hinged part's hinge that the hinge ranking prefers (see reposition_candidates)
HINGE_FORWARD = 0.1  # m forward along the heading that it prefers with it
# A room door that swings towards the robot: navigation leaves it 1.35 m from the doorway,
# clear of the leaf's sweep and out of the arm's reach. A grid of base poses in front of the
# doorway, rehearsed (docs/dev/physical_door_opening.md, third round), showed that both robots
# pull the leaf open from 0.65-0.95 m in front of the handle and 0.2-0.6 m towards the hinge,
# the base backing away round the hinge as the leaf comes (the "turn" follow mode); TIAGo
# best when also turned a little away from the hinge. Those poses are anchored on the handle:
PULL_STANDOFFS = (0.8, 0.7, 0.9)  # m from the grasp point out along the handle's normal, in order of preference
PULL_HINGE_OFFSETS = (0.4, 0.3, 0.5, 0.2)  # m from the grasp point towards the hinge
PULL_TURNS = (0.0, 0.35, -0.35)  # rad the base's heading turns away from the hinge (from facing the leaf)
SIDESTEP_COST = 0.15  # m of travel that the differential base's turn-drive-turn manoeuvre counts as, besides its length
REPOSITION_RESTARTS = 32  # random IK seeds per base pose (12 left a room door to the luck of the seed: most poses got no collision-free solution)
REHEARSALS = 34  # kinematic rehearsals of the whole opening (one per collision-free pre-grasp solution) at most
# per base pose: the first pose's 24 IK restarts used to spend the whole budget, and base
# poses that put the handle where the arm can follow it (TIAGo beside a cabinet's hinge
# side) were never rehearsed
REHEARSALS_PER_POSE = 2
# ... except where navigation left the robot: a pushed room door needs depth there (which of
# many IK solutions keeps the elbow off the wall beside the doorway), a cabinet breadth
REHEARSALS_AT_START = 10
STALL_TICKS = 8  # low-level steps without progress after which the push stops
BEHIND_INCREMENTS = 1.5  # increments the object may lag the replayed gripper before the replay waits for it
FOLLOW_MODES = ("straight", "turn")  # how the base follows the handle, rehearsed in this order (see follow_moves)
MAX_FOLLOW_TURN = 0.2  # rad the base may turn per increment when it turns with the handle
RETRACT_TRIES = 6  # plans back to the tuck (from the second on a double check budget), the base stepping away between them
ESCAPE_TURN = 0.15  # rad the base turns between retract plans where it cannot back off (see escape_moves)


class OpeningFailure(enum.Enum):
    """Why a physical opening failed."""

    NO_PLAN = "no_plan"  # no collision-free arm path to the pre-grasp pose or back to the rest
    IK_FAILURE = "ik_failure"  # no arm configuration for the pre-grasp, the approach or an increment
    LOST_GRASP = "lost_grasp"  # the handle stayed behind the gripper (locked door, object blocked)
    COLLISION = "collision"  # the next arm or base motion would hit something
    JOINT_LIMIT = "joint_limit"  # the object or an arm joint hit its limit before the object was open


@dataclass(frozen=True)
class OpeningConfig:
    """Parameters of the physical opening (docs/manipulation.md)."""

    pregrasp_distance: float = 0.12  # m out from the grasp point along the handle's normal
    door_increment: float = 0.04  # rad of the object's joint per IK solve (doors and cabinets)
    drawer_increment: float = 0.015  # m of the drawer's slide per IK solve
    door_margin: float = 0.25  # rad past the open threshold to aim for (doors and cabinets)
    drawer_margin: float = 0.08  # m past the open threshold to aim for (drawers)
    base_step: float = 0.05  # m the base moves per correction
    base_tries: int = 4  # base corrections per increment before giving up
    grasp_force: float = 400.0  # N the grasp constraint may exert (hold torques are 5 N m; locked ones 1e5)
    lost_grasp_distance: float = 0.04  # m between gripper and handle that counts as a lost grasp
    plan_checks: int = PLAN_CHECK_BUDGET  # validity checks per RRTConnect query (the budget; load-independent)
    plan_time: float = PLAN_TIME_LIMIT  # s of wall clock per query at most (a safety cap)
    door_accept_margin: float = 0.1  # rad past the open threshold at which a push the arm cannot continue counts as done
    drawer_accept_margin: float = 0.02  # m past the open threshold, the same for a drawer
    ik_restarts: int = 40  # random IK seeds for the pre-grasp pose at the start
    max_ticks: int = 300  # low-level steps the whole opening may take


@dataclass(frozen=True)
class OpeningResult:
    """What happened: ``opened`` is read from the object's joint."""

    opened: bool
    failure: OpeningFailure | None
    message: str
    joint_position: float
    ticks: int
    base_travel: float  # m the base moved while opening
    arm_tucked: bool = True  # the arm ended in its tuck (if not, navigation tucks it before the base moves, or refuses to)


OpeningSteps = Generator[float, None, OpeningResult]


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


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


@dataclass
class _ObjectJoint:
    """The object's opening joint in the world: how a point on the moving part travels."""

    world: World
    body: Articulated

    def __post_init__(self) -> None:
        client = self.world.client
        info = client.getJointInfo(self.body.body, self.body.joint)
        self.revolute = info[2] == p.JOINT_REVOLUTE
        self.local_axis = np.array(info[13], dtype=float)
        self.upper = float(info[9])

    def frame(self) -> tuple[np.ndarray, np.ndarray]:
        state = self.world.client.getLinkState(self.body.body, self.body.joint, computeForwardKinematics=True)
        return np.array(state[4]), np.array(self.world.client.getMatrixFromQuaternion(state[5])).reshape(3, 3)

    def axis(self) -> np.ndarray:
        return self.frame()[1] @ self.local_axis

    def move_point(self, point: np.ndarray, delta: float) -> np.ndarray:
        """Where a point on the moving part goes when the joint advances by ``delta``."""
        origin, rotation = self.frame()
        axis = rotation @ self.local_axis
        if self.revolute:
            return origin + _rotation(axis, delta) @ (point - origin)
        return point + delta * axis

    def move_direction(self, direction: np.ndarray, delta: float) -> np.ndarray:
        return _rotation(self.axis(), delta) @ direction if self.revolute else direction


def _handle_frame(world: World, body: Articulated) -> tuple[np.ndarray, np.ndarray]:
    state = world.client.getLinkState(body.body, body.handle_link, computeForwardKinematics=True)
    return np.array(state[4]), np.array(world.client.getMatrixFromQuaternion(state[5])).reshape(3, 3)


def _part_frame(world: World, body: Articulated) -> tuple[np.ndarray, np.ndarray]:
    """The centre-of-mass frame of the moving part (door leaf, drawer), in which constraint pivots are given.

    The grasp constraint attaches to this link, not to the handle: PyBullet does not pass a
    constraint on a fixed-jointed child link (the handle) on to the joint that moves.
    """
    state = world.client.getLinkState(body.body, body.joint, computeForwardKinematics=True)
    return np.array(state[0]), np.array(world.client.getMatrixFromQuaternion(state[1])).reshape(3, 3)


def grasp_geometry(world: World, body: Articulated, joint: _ObjectJoint) -> tuple[np.ndarray, np.ndarray]:
    """The grasp point on the handle and the handle's outward normal on the robot's side.

    Drawers: the normal is the slide axis. Hinged parts: the normal of the plane through
    the hinge axis and the handle. Its sign faces the robot; the grasp point sits just
    inside the handle's outer face along it (a door's handle sticks out of both faces).
    """
    centre, _ = _handle_frame(world, body)
    robot_xy = world.robot.pose.xy
    if joint.revolute:
        origin, _ = joint.frame()
        radial = centre - origin
        radial[2] = 0.0
        normal = np.cross(joint.axis(), radial)
        normal[2] = 0.0
    else:
        normal = joint.axis().copy()
        normal[2] = 0.0
    normal /= np.linalg.norm(normal)
    if float(np.dot(robot_xy - centre[:2], normal[:2])) < 0:
        normal = -normal
    lo, hi = (np.array(v) for v in world.client.getAABB(body.body, body.handle_link))
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    outer = float(((corners - centre) @ normal).max())
    grasp = centre + normal * max(0.0, outer - HANDLE_INSET)
    if joint.revolute:
        # a lever handle points from the latch towards the hinge or away: grasp it near its
        # hinge-side end, as far as possible from the jamb next to the latch
        inward = -radial / np.linalg.norm(radial)
        along = (corners - centre) @ inward
        if float(along.max() - along.min()) > LEVER_MIN_LENGTH:
            grasp = grasp + inward * max(0.0, float(along.max()) - LEVER_END_INSET)
    return grasp, normal


class _Opening:
    """State of one physical opening (see the module docstring for the phases)."""

    def __init__(self, world: World, body: Articulated, config: OpeningConfig, rng: np.random.Generator) -> None:
        self.world, self.body, self.config, self.rng = world, body, config, rng
        self.kinematics = ArmKinematics(world.robot)
        self.hold_posture()  # before the checker reads which robot links touch in the tuck
        self.checker = CollisionChecker(world, self.kinematics)
        self.joint = _ObjectJoint(world, body)
        self.constraint: int | None = None
        self.handle_point_local = np.zeros(3)
        self.ticks = 0
        self.base_travel = 0.0
        self.q_exec = self.kinematics.read_pybullet()
        self.execute(self.q_exec)
        self.follow_mode = FOLLOW_MODES[0]
        self.normal_joint = body.joint_position  # where the object's joint was when the handle's normal was taken
        # the last rehearsal's push: (base pose, arm configuration, object position) per increment
        self.rehearsal: list[tuple[BasePose, np.ndarray, float]] = []
        self.motion: list[tuple[BasePose, np.ndarray, float]] = []  # the rehearsal that is executed
        self.start = world.robot.pose  # where navigation left the robot (the base returns there afterwards)

    # ----------------------------------------------------------------- helpers
    def result(self, failure: OpeningFailure | None, message: str) -> OpeningResult:
        return OpeningResult(
            opened=self.body.is_open and failure is None,
            failure=failure,
            message=message,
            joint_position=self.body.joint_position,
            ticks=self.ticks,
            base_travel=self.base_travel,
            arm_tucked=arm_is_tucked(self.world.robot),
        )

    def tick(self, moved: float = 0.0) -> Generator[float, None, None]:
        self.ticks += 1
        self.base_travel += moved
        self.restore()
        yield moved
        self.restore()  # the arm is kinematic: whatever physics did to it is undone

    @property
    def out_of_time(self) -> bool:
        return self.ticks >= self.config.max_ticks

    def q(self) -> np.ndarray:
        """The executed arm configuration (collision checks set others in PyBullet and restore this)."""
        return self.q_exec.copy()

    def execute(self, q: np.ndarray) -> None:
        """Set the arm kinematically and hold it there with stiff position motors.

        The robot's multibody is simulated too: without motors holding them, the arm
        joints would sag under gravity during every physics step.
        """
        self.q_exec = np.asarray(q, dtype=float).copy()
        hold_arm(self.world, self.kinematics, self.q_exec)

    def restore(self) -> None:
        self.kinematics.write_pybullet(self.q_exec)

    def hold_posture(self) -> None:
        """Put every other robot joint (head, fingers, TIAGo Pro's second arm) where the arm model locks it, and hold it there.

        The robot's multibody is simulated: unheld, those joints sag in every physics step and
        drift from one opening to the next (the Hey5 fingers fold into the handle, the
        checker's geometry no longer matches pinocchio's locked model). Wheels are left alone.
        """
        self.world.robot.hold_at_rest(skip=frozenset(self.kinematics.pybullet_joints), reset=True)

    def base(self) -> BasePose:
        return self.world.robot.pose

    def ik(self, point: np.ndarray, axis: np.ndarray, require_axis: bool) -> IKResult:
        return self.kinematics.solve(
            self.q(), point, axis, self.base(), axis_weight=0.5 if require_axis else 0.15, require_axis=require_axis, centring=IK_CENTRING
        )

    def base_correction(self, point: np.ndarray) -> BasePose | None:
        """A base pose ``base_step`` closer to a comfortable reach of ``point`` (None if no move helps)."""
        pose = self.base()
        shoulder = self.kinematics.shoulder(pose)
        offset = point[:2] - shoulder[:2]
        distance = float(np.linalg.norm(offset))
        if distance < 1e-6:
            return None
        move = offset / distance * (distance - COMFORT_REACH)
        if self.world.robot.spec.drive == "differential":
            heading = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
            move = heading * float(move @ heading)
        length = float(np.linalg.norm(move))
        if length < 1e-3:
            return None
        move *= min(1.0, self.config.base_step / length)
        return BasePose(pose.x + float(move[0]), pose.y + float(move[1]), pose.yaw)

    def follow_move(self, displacement: np.ndarray) -> BasePose | None:
        """The base pose that moves with the handle by ``displacement`` (along the heading only for a differential base).

        Keeping pace with the handle keeps the arm near the configuration it grasped with,
        so the warm-started IK of the next increment stays close and clear of the jambs.
        """
        pose = self.base()
        move = np.asarray(displacement[:2], dtype=float) * FOLLOW_GAIN
        if self.world.robot.spec.drive == "differential":
            heading = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
            move = heading * float(move @ heading)
        if float(np.linalg.norm(move)) < 1e-4:
            return None
        return BasePose(pose.x + float(move[0]), pose.y + float(move[1]), pose.yaw)

    def turning_move(self, handle: np.ndarray, target: np.ndarray, delta: float) -> BasePose | None:
        """The base pose that carries the handle with it: the handle keeps its place in the robot's frame.

        The handle of a hinged part swings around the hinge; followed along the heading only,
        it ends up beside the robot, where TIAGo's shoulder meets its torso column (cabinets)
        or its elbow the wall beside a doorway. Turning with the arc keeps it in front.
        The omnidirectional base turns by the part's own rotation and translates so the
        handle stays put; the differential one turns on the spot and then drives along its
        new heading (two unknowns, two equations: distance and bearing of the target).
        None if no such move exists or it turns more than ``MAX_FOLLOW_TURN``.
        """
        pose = self.base()
        heading = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
        side = np.array([-heading[1], heading[0]])
        offset = handle[:2] - pose.xy
        local = np.array([float(offset @ heading), float(offset @ side)])  # the handle in the robot's frame
        if self.world.robot.spec.drive == "differential":
            to_target = target[:2] - pose.xy
            distance_sq = float(to_target @ to_target)
            if distance_sq < local[1] ** 2:
                return None
            root = math.sqrt(distance_sq - local[1] ** 2)
            drive = min((-local[0] + root, -local[0] - root), key=abs)
            yaw = math.atan2(to_target[1], to_target[0]) - math.atan2(local[1], drive + local[0])
            new_heading = np.array([math.cos(yaw), math.sin(yaw)])
            xy = pose.xy + drive * new_heading
        else:
            turn = delta * float(np.sign(self.joint.axis()[2])) if self.joint.revolute else 0.0
            yaw = pose.yaw + turn
            c, s = math.cos(yaw), math.sin(yaw)
            xy = target[:2] - np.array([c * local[0] - s * local[1], s * local[0] + c * local[1]])
        turn = math.remainder(yaw - pose.yaw, math.tau)
        if abs(turn) > MAX_FOLLOW_TURN:
            return None
        return BasePose(float(xy[0]), float(xy[1]), pose.yaw + turn)

    def try_base(self, pose: BasePose) -> bool:
        """Move the base kinematically if the whole robot stays collision-free there."""
        before = self.base()
        self.world.robot.set_pose(pose)
        self.restore()
        if self.checker.collisions(check_base=True):
            self.world.robot.set_pose(before)
            return False
        return True

    def pull_candidates(self, grasp: np.ndarray, normal: np.ndarray) -> list[BasePose]:
        """Base poses anchored on the handle from which a room door that swings towards the robot can be pulled open.

        Navigation stops 1.35 m from the doorway on the swing side, where the arm cannot
        reach the handle and the usual base moves (at most 0.2 m forward) do not bring it
        there. From ``PULL_STANDOFFS`` in front of the handle and ``PULL_HINGE_OFFSETS``
        towards the hinge the base starts inside the leaf's sweep, which the rehearsal checks:
        it backs away around the hinge while the leaf comes. Ordered by preference, standoff
        first varying slowest; poses in collision are left to the caller's check.
        """
        origin, _ = self.joint.frame()
        towards_hinge = origin[:2] - grasp[:2]
        towards_hinge -= normal[:2] * float(towards_hinge @ normal[:2])  # along the closed leaf's face
        towards_hinge /= max(1e-9, float(np.linalg.norm(towards_hinge)))
        facing = math.atan2(-normal[1], -normal[0])
        # +1 where turning the heading counter-clockwise turns it towards the hinge
        hinge_turn = float(np.sign(-normal[0] * towards_hinge[1] + normal[1] * towards_hinge[0]))
        candidates = []
        for standoff, offset, turn in itertools.product(PULL_STANDOFFS, PULL_HINGE_OFFSETS, PULL_TURNS):
            xy = grasp[:2] + standoff * normal[:2] + offset * towards_hinge
            candidates.append(BasePose(float(xy[0]), float(xy[1]), facing - hinge_turn * turn))
        return candidates

    def reposition_candidates(self, point: np.ndarray, arc: list[np.ndarray], pull: list[BasePose] | None = None) -> list[BasePose]:
        """Base poses near the current one from which ``point`` lies in a comfortable reach, nearest first.

        The differential TIAGo drives along its heading, turns on the spot, and steps
        sideways by turning, driving and turning back; the omnidirectional TIAGo Pro steps
        sideways directly. A handle well to the side of the arm, or too close to the shoulder
        for the gripper to point at it, needs such a move. Up to three rankings are
        interleaved: for a hinged part that is pulled by a sidestep of about ``HINGE_SIDESTEP`` towards the
        hinge and ``HINGE_FORWARD`` ahead, by the pre-grasp point alone, and by the whole
        ``arc`` the handle will travel (pre-grasp, mid-way, open). A cabinet door's handle swings towards the
        robot's side, where TIAGo's shoulder meets its torso column; TIAGo follows it only
        from a pose 0.1-0.5 m towards the hinge (a grid of base poses, rehearsed: see
        docs/dev/physical_door_opening.md), which neither reach-based ranking ever reaches.
        """
        pose = self.base()
        heading = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
        side = np.array([-heading[1], heading[0]])
        differential = self.world.robot.spec.drive == "differential"
        hinge_side = 0.0
        pulled = float((arc[-1][:2] - arc[0][:2]) @ (pose.xy - arc[0][:2])) > 0.0  # the handle comes towards the robot
        if self.joint.revolute and pulled:
            origin, _ = self.joint.frame()
            hinge_side = float(np.sign((origin[:2] - pose.xy) @ side))
        scored = []
        for along in np.arange(-REPOSITION_BACK, REPOSITION_FORWARD + 1e-9, self.config.base_step):
            for across in REPOSITION_LATERAL:
                for turn in REPOSITION_TURNS:
                    if abs(along) < 1e-9 and across == 0.0 and turn == 0.0:
                        continue
                    xy = pose.xy + along * heading + across * side
                    candidate = BasePose(float(xy[0]), float(xy[1]), pose.yaw + turn)
                    shoulder = self.kinematics.shoulder(candidate)[:2]
                    reach = float(np.linalg.norm(point[:2] - shoulder))
                    if not REPOSITION_MIN_REACH <= reach <= REPOSITION_MAX_REACH:
                        continue
                    # the arm reaches best straight ahead of its shoulder: rank by how far the
                    # point lies from there, plus what the move costs
                    ahead = np.array([math.cos(candidate.yaw), math.sin(candidate.yaw)])
                    spot = shoulder + SWEET_REACH * ahead
                    off_spot = float(np.linalg.norm(point[:2] - spot))
                    off_arc = float(np.mean([np.linalg.norm(a[:2] - spot) for a in arc]))
                    travel = abs(along) + abs(across) + REPOSITION_TURN_COST * abs(turn) + (SIDESTEP_COST if differential and across else 0.0)
                    sidestep = (
                        abs(across * hinge_side - HINGE_SIDESTEP) + abs(along - HINGE_FORWARD) + REPOSITION_TURN_COST * abs(turn) if across * hinge_side > 0 else math.inf
                    )
                    scored.append((travel + REPOSITION_SPOT_WEIGHT * off_spot, ARC_TRAVEL_WEIGHT * travel + REPOSITION_SPOT_WEIGHT * off_arc, sidestep, candidate))
        by_point = [c for *_, c in sorted(scored, key=lambda item: item[0])]
        by_arc = [c for *_, c in sorted(scored, key=lambda item: item[1])]
        by_hinge = [c for *_, s, c in sorted(scored, key=lambda item: item[2]) if s < math.inf]
        chosen: list[BasePose] = []
        # a pulled hinged part's hinge-side poses first: from the pose navigation delivers, the
        # reach-based rankings' best poses fail the same way the start pose did (a pushed room
        # door has no hinge ranking: its base has to follow it through the doorway instead)
        # a room door pulled towards the robot: the handle-anchored poses (``pull``) stand in
        # for the hinge ranking, which steps sideways from where navigation left the robot
        for ranks in itertools.zip_longest(pull or by_hinge, by_point, by_arc):
            for candidate in ranks:
                if candidate is None:
                    continue
                if candidate not in chosen and len(chosen) < REPOSITION_CANDIDATES:
                    chosen.append(candidate)
        return chosen

    def drive_base(self, goal: BasePose) -> Generator[float, None, bool]:
        """Move the base to ``goal`` in steps of at most ``base_step`` (and turns of 0.1 rad), each collision-checked.

        The differential base cannot step sideways: a goal off its heading is reached by
        turning towards it (forwards or backwards, whichever turns less), driving straight and
        turning to the goal's heading. The omnidirectional one moves straight there.
        """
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

    def _drive_straight(self, goal: BasePose) -> Generator[float, None, bool]:
        """Interpolate the base pose from where it is to ``goal``, each step collision-checked."""
        start = self.base()
        distance = float(np.linalg.norm(goal.xy - start.xy))
        n = max(1, int(math.ceil(max(distance / self.config.base_step, abs(goal.yaw - start.yaw) / 0.1))))
        for k in range(1, n + 1):
            before = self.base()
            f = k / n
            pose = BasePose(start.x + (goal.x - start.x) * f, start.y + (goal.y - start.y) * f, start.yaw + (goal.yaw - start.yaw) * f)
            if not self.try_base(pose):
                return False
            yield from self.tick(float(np.linalg.norm(self.base().xy - before.xy)))
        return True

    def handle_point(self) -> np.ndarray:
        """Where the grasped point of the handle is now (it moves with the object)."""
        centre, rotation = _part_frame(self.world, self.body)
        return centre + rotation @ self.handle_point_local

    # ----------------------------------------------------------------- phases
    def run(self) -> OpeningSteps:
        grasp, normal = grasp_geometry(self.world, self.body, self.joint)
        pre = grasp + normal * self.config.pregrasp_distance
        # 1. a base pose and an arm configuration at the pre-grasp pose from which the whole
        # opening works when rehearsed kinematically, and an arm path there
        start = self.start = self.base()
        chosen: tuple[BasePose, np.ndarray] | None = None
        why = "no collision-free arm configuration in front of the handle"
        failure = OpeningFailure.IK_FAILURE
        budget = [REHEARSALS]
        goal, _ = self.goal_and_increment()
        travel = goal - self.body.joint_position
        arc = [pre, self.joint.move_point(grasp, travel / 2), self.joint.move_point(grasp, travel)]
        pulled_door = isinstance(self.body, DoorBody) and float((arc[-1][:2] - arc[0][:2]) @ (start.xy - arc[0][:2])) > 0.0
        pull = self.pull_candidates(grasp, normal) if pulled_door else None
        for i, pose in enumerate([start, *self.reposition_candidates(pre, arc, pull)]):
            if budget[0] <= 0:
                break
            if i > 0 and not self.try_base(pose):
                continue
            rehearsed: list[tuple[OpeningFailure, str]] = []

            def accept(q: np.ndarray) -> bool:
                if budget[0] <= 0 or len(rehearsed) >= (REHEARSALS_AT_START if i == 0 else REHEARSALS_PER_POSE) or not self.checker.valid(q):
                    return False
                budget[0] -= 1
                for mode in FOLLOW_MODES:
                    self.follow_mode = mode
                    outcome = self.rehearse(q, pre, grasp, normal)
                    if outcome is None:
                        break
                if outcome is None:  # it works from there: is there an arm path to it?
                    self.restore()
                    plan = plan_arm_motion(self.checker, self.q(), q, self.config.plan_time, self.config.plan_checks)
                    if plan.found:
                        plans.append((plan.path, list(self.rehearsal)))
                        return True
                    outcome = (OpeningFailure.NO_PLAN, f"no arm path to the pre-grasp pose ({plan.status})")
                rehearsed.append(outcome)
                return False

            plans: list[tuple[np.ndarray, list[tuple[BasePose, np.ndarray, float]]]] = []
            restarts = self.config.ik_restarts if i == 0 else REPOSITION_RESTARTS
            solution = self.kinematics.solve_with_restarts(self.q(), pre, -normal, pose, self.rng, restarts, accept=accept)
            self.restore()  # accept() left its last test configuration set
            if solution.success and plans:
                chosen = (pose, plans[-1][0])
                self.motion = plans[-1][1]
                break
            if rehearsed:
                failure, why = rehearsed[-1][0], rehearsed[-1][1]
                if failure != OpeningFailure.NO_PLAN:
                    why = f"no rehearsal of the opening succeeded ({why})"
        self.world.robot.set_pose(start)
        self.restore()
        if chosen is None:
            return self.result(failure, why)
        goal, path = chosen
        if goal != start:
            moved = yield from self.drive_base(goal)
            if not moved:
                return self.result(OpeningFailure.COLLISION, "the base could not move to where the arm reaches the handle")
        # 2. execute the arm path there
        for q in interpolate(path)[1:]:
            self.execute(q)
            yield from self.tick()
        # 3. straight in to the handle, the gripper allowed to touch the object; from here on
        # the hand works beside a jamb, where only its real links are checked (not its padding)
        self.checker.ignore_gripper_contacts([self.body.body])
        self.checker.ignore_padding = True
        # the kinematic hand would push a cabinet door up to 0.12 rad in past its stop on the
        # way in; grasped there, the replayed push no longer matched the rehearsed handle
        self.contacts_off_with_object()
        n = max(1, int(math.ceil(self.config.pregrasp_distance / APPROACH_STEP)))
        for k in range(1, n + 1):
            point = pre + (grasp - pre) * k / n
            solution = self.ik(point, -normal, require_axis=True)
            if not solution.success:
                return (yield from self.fail_and_retract(OpeningFailure.IK_FAILURE, f"the straight approach to the handle left the arm's reach {k * APPROACH_STEP:.2f} m in"))
            hit = self.checker.collisions(solution.q)
            if hit:
                self.restore()
                return (yield from self.fail_and_retract(OpeningFailure.COLLISION, f"the approach to the handle would hit {hit[0]}"))
            self.execute(solution.q)
            if k % APPROACH_STEPS_PER_TICK == 0 or k == n:
                yield from self.tick()
        # 4. grasp: the handle is attached to the gripper's grasp point
        point, _ = self.kinematics.forward(self.q(), self.base())
        centre, rotation = _part_frame(self.world, self.body)
        self.handle_point_local = rotation.T @ (point - centre)
        self.constraint = self.world.client.createConstraint(
            self.body.body, self.body.joint, -1, -1, p.JOINT_POINT2POINT, [0, 0, 0], self.handle_point_local.tolist(), point.tolist()
        )
        self.world.client.changeConstraint(self.constraint, point.tolist(), maxForce=self.config.grasp_force)
        # the push is rehearsed again from the grasp as it really is: the base's drive and the
        # approach can nudge the object (a cabinet door a few degrees), and the replay of a
        # push rehearsed from a different handle position drags it the wrong way
        # (if that rehearsal fails, the one from the plan is replayed all the same)
        planned = self.motion
        self.motion = list(self.rehearsal) if self.rehearse(None, pre, grasp, normal) is None else planned
        self.set_leaf_wall_contacts(False)
        # the cabinet template's door reaches down to z = 0 and rests on the floor box, whose
        # contact friction would hold it shut against any pull: the moving part skips the floor
        self.world.client.setCollisionFilterPair(self.world.floor, self.body.body, -1, self.body.joint, 0)
        yield from self.tick()
        # 5. push or pull along the object's own motion
        failure = yield from self.push()
        self.release()
        if failure is not None and not self.body.is_open:
            return (yield from self.fail_and_retract(*failure))
        # 6. back off and go back to the rest configuration
        retracted = yield from self.retract()
        if retracted is not None:
            return self.result(*retracted)
        yield from self.return_to_start()
        if not self.body.is_open:
            return self.result(OpeningFailure.JOINT_LIMIT, f"the object stopped at {self.body.joint_position:.2f}, short of {self.body.open_threshold:.2f}")
        return self.result(None, f"opened to {self.body.joint_position:.2f}")

    def accept_position(self) -> float:
        """The joint position past which a push that the arm cannot continue still counts as done.

        The push aims ``door_margin`` past the open threshold; where the arm runs out of reach
        or into a joint limit short of that aim but well past the threshold (a room door at
        1.28 of 1.35 rad), the rehearsal passes and the execution stops there.
        """
        margin = self.config.door_accept_margin if self.joint.revolute else self.config.drawer_accept_margin
        return self.body.open_threshold + margin

    def goal_and_increment(self) -> tuple[float, float]:
        config = self.config
        margin, increment = (config.door_margin, config.door_increment) if self.joint.revolute else (config.drawer_margin, config.drawer_increment)
        return min(self.body.open_threshold + margin, self.joint.upper - JOINT_LIMIT_MARGIN), increment

    def reach_check(self, target: np.ndarray, wanted: np.ndarray, position: float) -> tuple[IKResult | None, tuple[OpeningFailure, str]]:
        """The arm's solution for the next handle point from where the base is now, if reachable and collision-free."""
        reach = float(np.linalg.norm(target[:2] - self.kinematics.shoulder(self.base())[:2]))
        candidate = self.ik(target, wanted, require_axis=False)
        if candidate.success and reach <= MAX_REACH:
            hit = self.checker.collisions(candidate.q)
            self.restore()
            if not hit:
                return candidate, (OpeningFailure.IK_FAILURE, "")
            return None, (OpeningFailure.COLLISION, f"pushing on at {position:.2f} would hit {hit[0]}")
        if candidate.success:
            return None, (OpeningFailure.IK_FAILURE, f"the handle at {position:.2f} is {reach:.2f} m from the shoulder, beyond the arm's {MAX_REACH:.2f} m")
        return None, (
            OpeningFailure.JOINT_LIMIT if candidate.at_limit else OpeningFailure.IK_FAILURE,
            f"the arm cannot follow the handle at {position:.2f} ({candidate.position_error:.3f} m off{', an arm joint at its limit' if candidate.at_limit else ''})",
        )

    def follow(
        self, handle: np.ndarray, target: np.ndarray, wanted: np.ndarray, position: float, delta: float
    ) -> tuple[IKResult | None, float, tuple[OpeningFailure, str]]:
        """One increment, kinematically: the base keeps pace with the handle, the arm reaches its next point.

        In the "turn" follow mode the base first tries to carry the handle along with it
        (:meth:`turning_move`), so the arm keeps its grasping configuration; otherwise, and if
        that fails, it keeps pace along its heading (or sideways too for TIAGo Pro) and makes
        small corrections. Returns the arm solution (None if there is none), the base distance
        moved and the failure if there is none. The base stays where it moved to; the arm is
        not executed.
        """
        config = self.config
        moved = 0.0
        before = self.base()
        if self.follow_mode == "turn":
            turned = self.turning_move(handle, target, delta)
            if turned is not None and self.try_base(turned):
                candidate, _ = self.reach_check(target, wanted, position)
                if candidate is not None:
                    return candidate, float(np.linalg.norm(self.base().xy - before.xy)), (OpeningFailure.IK_FAILURE, "")
                self.world.robot.set_pose(before)
                self.restore()
        failure = (OpeningFailure.IK_FAILURE, "")
        follow = self.follow_move(target - handle)
        if follow is not None and self.try_base(follow):
            moved += float(np.linalg.norm(self.base().xy - before.xy))
        for _ in range(config.base_tries + 1):
            candidate, failure = self.reach_check(target, wanted, position)
            if candidate is not None:
                return candidate, moved, failure
            correction = self.base_correction(target)
            before = self.base()
            if correction is None or not self.try_base(correction):
                break
            moved += float(np.linalg.norm(self.base().xy - before.xy))
        return None, moved, failure

    def rehearse(
        self, q_pre: np.ndarray | None, pre: np.ndarray, grasp: np.ndarray, normal: np.ndarray
    ) -> tuple[OpeningFailure, str] | None:
        """Play the approach and the whole push or pull through kinematically, the object's joint set, not simulated.

        Which IK solution the pre-grasp gets (elbow up or down, wrist turned) decides whether
        the arm can follow the handle over the whole arc or runs into a joint limit or a jamb
        halfway; trying it first costs a few hundred IK solves and no physics. Everything is
        put back as it was. Returns None if it worked, else the failure; the increments it
        went through are left in ``rehearsal`` for :meth:`push` to replay. With ``q_pre``
        None the approach is skipped: the push is rehearsed from the grasp as it really is.
        """
        self.rehearsal = []
        saved_q, saved_base, saved_joint = self.q_exec.copy(), self.base(), self.body.joint_position
        saved_ignored, saved_padding = set(self.checker.ignored), self.checker.ignore_padding
        self.checker.ignore_gripper_contacts([self.body.body])
        self.checker.ignore_padding = True
        try:
            n = max(1, int(math.ceil(self.config.pregrasp_distance / APPROACH_STEP))) if q_pre is not None else 0
            if q_pre is not None:
                self.q_exec = np.asarray(q_pre, dtype=float).copy()
            for k in range(1, n + 1):
                solution = self.ik(pre + (grasp - pre) * k / n, -normal, require_axis=True)
                if not solution.success:
                    return (OpeningFailure.IK_FAILURE, "the straight approach left the arm's reach")
                hit = self.checker.collisions(solution.q)
                if hit:
                    return (OpeningFailure.COLLISION, f"the approach would hit {hit[0]}")
                self.q_exec = solution.q
            point, _ = self.kinematics.forward(self.q_exec, self.base())
            centre, rotation = _part_frame(self.world, self.body)
            local = rotation.T @ (point - centre)
            goal, increment = self.goal_and_increment()
            position = saved_joint
            while position < goal - GOAL_TOLERANCE * increment:
                delta = min(increment, goal - position)
                centre, rotation = _part_frame(self.world, self.body)
                handle = centre + rotation @ local
                target = self.joint.move_point(handle, delta)
                wanted = self.joint.move_direction(-normal, position - self.normal_joint + delta)
                solution, _, failure = self.follow(handle, target, wanted, position, delta)
                if solution is None:
                    # the execution stops there too and counts an open object as opened
                    return None if position >= self.accept_position() else failure
                self.q_exec = solution.q
                position += delta
                self.rehearsal.append((self.base(), solution.q.copy(), position))
                self.body.set_joint_position(position)
            return None
        finally:
            self.body.set_joint_position(saved_joint)
            self.world.robot.set_pose(saved_base)
            self.q_exec = saved_q
            self.restore()
            self.checker.ignored, self.checker.ignore_padding = saved_ignored, saved_padding

    def push(self) -> Generator[float, None, tuple[OpeningFailure, str] | None]:
        """Replay the rehearsed push or pull: the base and arm go where the rehearsal put them, one increment per step.

        The grasp constraint drags the object along the gripper's path. Following the
        simulated handle instead (it lags the gripper by millimetres) solved a slightly
        different IK problem than the rehearsal at every increment and failed where the
        rehearsal had passed; the replay is the motion that was checked. When the object
        falls more than an increment behind, the replay waits for it.
        """
        body, config = self.body, self.config
        _, increment = self.goal_and_increment()
        stalled = 0
        step = 0
        while step < len(self.motion):
            if self.out_of_time:
                return (OpeningFailure.JOINT_LIMIT, "the opening ran out of steps")
            handle = self.handle_point()
            gripper, _ = self.kinematics.forward(self.q(), self.base())
            if float(np.linalg.norm(handle - gripper)) > config.lost_grasp_distance:
                return (OpeningFailure.LOST_GRASP, f"the handle is {np.linalg.norm(handle - gripper):.2f} m from the gripper (the object at {body.joint_position:.2f} did not follow)")
            pose, q, position = self.motion[step]
            behind = step > 0 and body.joint_position < self.motion[step - 1][2] - BEHIND_INCREMENTS * increment
            if behind:
                stalled += 1
                if stalled >= STALL_TICKS:
                    if body.is_open:
                        break  # open already: stop pushing against whatever holds it
                    return (OpeningFailure.LOST_GRASP, f"the object stopped following the gripper at {body.joint_position:.2f}")
                yield from self.tick()
                continue
            stalled = 0
            before = self.base()
            self.world.robot.set_pose(pose)  # collision-checked in the rehearsal
            self.execute(q)
            point, _ = self.kinematics.forward(q, pose)
            self.world.client.changeConstraint(self.constraint, point.tolist(), maxForce=config.grasp_force)
            yield from self.tick(float(np.linalg.norm(pose.xy - before.xy)))
            step += 1
        for _ in range(STALL_TICKS):  # the object catches up with the gripper's last point
            if not self.motion or body.joint_position >= self.motion[-1][2] - GOAL_TOLERANCE * increment:
                break
            yield from self.tick()
        for _ in range(SETTLE_TICKS):
            yield from self.tick()
        return None

    def release(self) -> None:
        if self.constraint is not None:
            self.world.client.removeConstraint(self.constraint)
            self.constraint = None
            self.set_leaf_wall_contacts(True)
        self.body.hold()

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

    def retract(self) -> Generator[float, None, tuple[OpeningFailure, str] | None]:
        """Back off along the gripper's approach axis, then plan to the rest configuration."""
        _, axis = self.kinematics.forward(self.q(), self.base())
        start, _ = self.kinematics.forward(self.q(), self.base())
        n = max(1, int(math.ceil(self.config.pregrasp_distance / APPROACH_STEP)))
        for k in range(1, n + 1):
            solution = self.ik(start - axis * self.config.pregrasp_distance * k / n, axis, require_axis=False)
            if not solution.success or self.checker.collisions(solution.q):
                self.restore()
                break
            self.execute(solution.q)
            if k % APPROACH_STEPS_PER_TICK == 0 or k == n:
                yield from self.tick()
        self.checker.ignored.clear()
        if self.checker.collisions(self.q()):
            # the hand could not back off all the way and still touches the handle: OMPL
            # would reject the start as invalid, so the gripper may touch the object on the way
            self.checker.ignore_gripper_contacts([self.body.body])
        self.restore()
        # contacts with the object stay off (contacts_off_with_object): the kinematic arm
        # sweeping past an open cabinet door on its way back, with contacts on, pushed it from
        # 1.22 to 1.08 rad (closed again by the threshold)
        status = "not planned"
        for attempt in range(1, RETRACT_TRIES + 1):
            # from inside a doorway or beside an open cabinet door the way back is narrow: each
            # try after the first gets a double budget, and the base backs off a step before the next
            plan = plan_arm_motion(self.checker, self.q(), self.kinematics.rest, self.config.plan_time, self.config.plan_checks * min(attempt, 2))
            if plan.found:
                for q in interpolate(plan.path)[1:]:
                    self.execute(q)
                    yield from self.tick()
                return None
            status = plan.status
            before = self.base()  # step away from the object and try again (the tuck may touch an open door)
            if any(self.try_base(pose) for pose in self.escape_moves()):
                yield from self.tick(float(np.linalg.norm(self.base().xy - before.xy)))
        return (OpeningFailure.NO_PLAN, f"no arm path back to the rest configuration (object at {self.body.joint_position:.2f}; {status})")

    def escape_moves(self) -> list[BasePose]:
        """Base moves that may free the way back to the tuck, in order: a step back, then turns and (omnidirectional) sidesteps.

        Backing off alone stays blocked where a wall or furniture stands behind the robot;
        a turn swings the arm's side away from an open leaf.
        """
        pose, step = self.base(), self.config.base_step
        heading = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
        side = np.array([-heading[1], heading[0]])
        back = pose.xy - step * heading
        moves = [BasePose(float(back[0]), float(back[1]), pose.yaw)]
        moves += [BasePose(pose.x, pose.y, pose.yaw + turn) for turn in (ESCAPE_TURN, -ESCAPE_TURN)]
        if self.world.robot.spec.drive != "differential":
            moves += [BasePose(float(x), float(y), pose.yaw) for x, y in (pose.xy + sign * step * side for sign in (1.0, -1.0))]
        return moves

    def fail_and_retract(self, failure: OpeningFailure, message: str) -> OpeningSteps:
        """Report a failure after bringing the arm back (a robot must not drive off with it out)."""
        self.release()
        retracted = yield from self.retract()
        if retracted is None:
            yield from self.return_to_start()
        suffix = "" if retracted is None else "; " + retracted[1]
        return self.result(failure, message + suffix)

    def return_to_start(self) -> Generator[float, None, None]:
        """Drive the base, arm tucked, back to where navigation left it (in checked steps; it stops where blocked).

        A push leaves the robot in the doorway beside the open leaf, turned towards the
        jamb; driving on from there, TIAGo's base met the jamb at every try and the episode
        stalled (seen_01, seed 1). Navigation chose the pose it started from as free.
        """
        pose = self.base()
        turn = math.remainder(self.start.yaw - pose.yaw, math.tau)  # the short way round
        if float(np.linalg.norm(pose.xy - self.start.xy)) > 1e-3 or abs(turn) > 1e-3:
            yield from self.drive_base(BasePose(self.start.x, self.start.y, pose.yaw + turn))


def open_physically(
    world: World, body: Articulated, config: OpeningConfig = OpeningConfig(), rng: np.random.Generator | None = None
) -> OpeningSteps:
    """The physical opening of a door, cabinet or drawer from where the robot stands (a generator).

    Yields after every low-level step (the base distance moved in it); the caller advances
    the world once per yield. Returns an :class:`OpeningResult` read from the object's joint.
    """
    return _Opening(world, body, config, rng if rng is not None else np.random.default_rng(0)).run()
