"""Collision-free arm motions: OMPL RRTConnect (BiRRT, paper supplementary) over torso + arm.

The state space is the 8 joints of :class:`ArmKinematics` with their URDF limits. A state
is valid when, with those joints set in PyBullet, no moving robot link comes within
``WORLD_MARGIN`` of an obstacle and no arm link touches a non-adjacent robot link. Motions
are checked at ``CHECK_RESOLUTION`` of the space's extent (design.md section 6: coarser
checks let the executed path clip through thin panels). Queries use ``getClosestPoints``
between link pairs whose bounding boxes overlap, which keeps one check near a millisecond.
A query whose straight joint-space segment is free takes that segment, checked at
``CHECK_RESOLUTION`` (RRTConnect's shortcutting ended on it anyway); the others go to
RRTConnect. The searches and the fine-resolution checks run on a coal mirror of this checker
(``coal_checker.CoalMirror``, ten times cheaper a check); PyBullet's own checks decide the
start, the goal and a path's states at the search resolution (``CollisionChecker.mirrored``).
"""

from __future__ import annotations

import itertools
import time
import zlib
from collections.abc import Callable, Collection, Iterable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pybullet as p

from himos_skills.manipulation.coal_checker import CoalMirror, RobotGeometry
from himos_skills.manipulation.kinematics import ArmKinematics
from himos_skills.sim.world import World

CHECK_RESOLUTION = 0.002  # of the space's maximum extent, per motion check (design.md section 6)
# the search itself checks motions at a 5x coarser resolution (5x fewer checks); the final
# path is then re-checked at CHECK_RESOLUTION, its clipped segments re-planned at it, and only
# where that fails the whole search repeated at it
SEARCH_RESOLUTION = 0.01
PLAN_TIME_LIMIT = 60.0  # s of wall clock for RRTConnect: a safety cap only, the check budget decides
# The search is budgeted in validity checks, not seconds: a 1 s limit found plans on an idle
# machine and timed out beside a training job (2 shared cores), so the same seed succeeded or
# failed with the load. ~1800 (TIAGo) to ~2500 (TIAGo Pro) checks take one CPU second.
PLAN_CHECK_BUDGET = 3000
# Path shortcutting, budgeted in validity checks as the search is (a time limit made the same
# seed simplify differently beside a training job); the time limit is a safety cap only.
SIMPLIFY_CHECK_BUDGET = 800
SIMPLIFY_TIME_LIMIT = 5.0
# A coarse path that clips an obstacle at the fine resolution is mostly free: its clipped
# segments are re-planned alone at the fine resolution and spliced in, each within this share
# of the budget, before the whole search is repeated at it. TIAGo Pro's plans in the two-room
# benchmark clipped in 9 of 13 queries, and the fine search took 3,000-7,300 of their
# 4,100-10,700 checks (docs/benchmarks.md, "Where a TIAGo Pro opening's wall time goes")
REPAIR_BUDGET_SHARE = 0.25
REPAIR_SIMPLIFY_CHECKS = 200  # shortcutting checks per re-planned segment
WORLD_MARGIN = 0.005  # m: a robot link closer than this to an obstacle collides (as the base check)
SELF_MARGIN = 0.0  # m: robot links collide with each other only when they interpenetrate
# PyBullet's getClosestPoints within one body returns nothing at a distance of 0 for two boxes,
# however deep they interpenetrate (TIAGo's hand padding 11 mm into its torso column passed,
# 143 of 1331 self-contacts of 400 random states; meshes were found): self pairs are queried
# this far out and decided by the distances returned
SELF_QUERY_DISTANCE = 1e-4  # m
REST_CONTACT_MARGIN = 0.001  # m: pairs this close in the rest configuration are never checked (the tuck)
ADJACENCY_HOPS = 2  # links this close in the kinematic tree overlap at their joints by design
PADDING_MARKER = "safety"  # robot links with this in their name are padding volumes (TIAGo's hand_safety_box), no real geometry
# an obstacle whose bounding box overlaps more robot links' than this is queried against the whole
# robot at once (one call, pruned in C++: ~40-110 us) instead of link by link (~7 us a call); a
# wall body's box spans the whole room and overlaps every link
PER_LINK_QUERIES = 6
EXECUTION_STEP = 0.12  # rad (or m) at most per joint per low-level step of execution (~1.2 rad/s at 10 Hz)
# A start that already touches something (an arm left out after an opening: its elbow against
# the other arm, its fingers against the cabinet it opened) is first moved out of the touch
# (leave_contact): steps to random configurations within these joint radii (rad, or m for the
# torso), nearest radius first, each touching less deep, none touching anything new or deeper
LEAVE_CONTACT_RADII = (0.05, 0.1, 0.2)
LEAVE_CONTACT_SAMPLES = 16  # per radius and step
LEAVE_CONTACT_STEPS = 12
LEAVE_CONTACT_DEPTH = 0.001  # m a touch may deepen on the way out (the engines' noise), no more

try:  # OMPL's console logging drowns test output; warnings and errors still show
    from ompl import util as _ompl_util

    _ompl_util.setLogLevel(_ompl_util.LOG_WARN)
except ImportError:  # pragma: no cover - OMPL is a dependency, but keep kinematics importable
    pass

_planner_seed: int | None = None  # the seed OMPL's random numbers were started with in this process


def seed_planner(seed: int) -> bool:
    """Seed OMPL's random numbers, if no plan has drawn any in this process yet.

    OMPL has one seed per process, fixed when its first random number generator is made
    (RRTConnect's sampler, at the first plan); every later generator takes the next seed of
    that stream. So seeding before the first plan makes the process's sequence of plans
    replay exactly (``himos run`` seeds it with the episode's seed); later calls cannot reseed
    and return False (an evaluation worker's later episodes continue the stream).
    """
    global _planner_seed
    if _planner_seed is not None:
        return _planner_seed == seed
    from ompl import util as ou

    ou.RNG.setSeed(int(seed) % (1 << 31) + 1)  # OMPL reserves 0 for "not set"
    _planner_seed = seed
    return True


def mark_planner_started() -> None:
    """The first plan of a process starts OMPL's stream: an unseeded one gets a time-based seed (the arm's plans and the base's escapes, ``planning.base_escape``, share it)."""
    global _planner_seed
    if _planner_seed is None:
        _planner_seed = -1


def _ancestry(link: int, parents: dict[int, int]) -> list[int]:
    """A link followed by its ancestors up to the base (-1)."""
    out = [link]
    while link >= 0:
        link = parents[link]
        out.append(link)
    return out


class ValidityCheck(Protocol):
    """What a search needs of its states: the checker, or its coal mirror."""

    kinematics: ArmKinematics
    checks: int

    def valid(self, q: np.ndarray) -> bool: ...


@dataclass
class CollisionChecker:
    """Robot-vs-world and arm self-collision checks for arm configurations.

    ``ignored`` holds (robot link, body) pairs that may touch: the gripper and the handle it
    holds while pushing. ``check_base`` also checks the links that the arm joints do not
    move (the base), needed when the base itself moves.

    ``padding`` are links that only pad real ones (TIAGo's ``hand_safety_box``, an enlarged
    box around the Hey5 hand that PAL's own planners use as a margin). They are checked
    while the arm moves freely and left out (``ignore_padding``) while the hand works at a
    handle beside a jamb, where the real hand links, still checked, decide.
    """

    world: World
    kinematics: ArmKinematics
    ignored: set[tuple[int, int]] = field(default_factory=set)
    checks: int = 0
    ignore_padding: bool = False
    # the planner's searches check states on a coal mirror of this checker (coal_checker.py,
    # 6-7x cheaper a check), every path they return re-checked here
    mirrored: bool = True
    obstacle_shapes: dict = field(default_factory=dict)  # the mirror's obstacle shapes per (body, link), read once
    _robot_geometry: RobotGeometry | None = None

    def __post_init__(self) -> None:
        robot = self.world.robot
        client, body = robot.client, robot.body
        parents = {j: client.getJointInfo(body, j)[16] for j in range(client.getNumJoints(body))}
        with_shape = [link for link in range(-1, client.getNumJoints(body)) if client.getCollisionShapeData(body, link)]
        torso = robot.joints[self.kinematics.joint_names[0]]
        first_arm = robot.joints[self.kinematics.joint_names[1]]
        self.moving = [link for link in with_shape if self._below(link, torso, parents)]
        arm = {link for link in with_shape if self._below(link, first_arm, parents)}
        self.all_links = with_shape
        self.padding = {link for link in with_shape if link >= 0 and PADDING_MARKER in client.getJointInfo(body, link)[12].decode()}
        self.gripper = set(self.kinematics.descendant_links(self.kinematics.end_effector_link))
        # self-collision pairs: an arm link and any robot link not near it in the tree and
        # not already touching in the rest configuration (the tuck rests on the body)
        saved = self.kinematics.read_pybullet()
        self.kinematics.write_pybullet(self.kinematics.rest)
        pairs = []
        controlled = set(self.kinematics.pybullet_joints)
        for a, b in itertools.product(sorted(arm), with_shape):
            if b in arm and b <= a:
                continue
            if self._hops(a, b, parents) <= ADJACENCY_HOPS or not self._moves_between(a, b, parents, controlled):
                continue
            if client.getClosestPoints(body, body, REST_CONTACT_MARGIN, linkIndexA=a, linkIndexB=b):
                continue
            pairs.append((a, b))
        self.kinematics.write_pybullet(saved)
        self.self_pairs = pairs
        row = {link: i for i, link in enumerate(with_shape)}
        self._links_array = np.array(with_shape)
        self._all_rows = np.arange(len(with_shape))
        self._moving_rows = np.array([row[link] for link in self.moving])
        self._pair_rows = np.array([(row[a], row[b]) for a, b in pairs]).reshape(-1, 2)
        self._padding_rows = np.array([link in self.padding for link in with_shape])
        self._padding_pairs = np.array([a in self.padding or b in self.padding for a, b in pairs], dtype=bool)

    @staticmethod
    def _below(link: int, joint: int, parents: dict[int, int]) -> bool:
        while link >= 0:
            if link == joint:
                return True
            link = parents[link]
        return False

    @staticmethod
    def _moves_between(a: int, b: int, parents: dict[int, int], controlled: set[int]) -> bool:
        """Whether a controlled joint lies on the tree path between links a and b (else they never move relative to each other)."""

        ca, cb = _ancestry(a, parents), _ancestry(b, parents)
        common = next(x for x in ca if x in cb)
        path = ca[: ca.index(common)] + cb[: cb.index(common)]  # links whose parent joint lies between
        return any(link in controlled for link in path)

    @staticmethod
    def _hops(a: int, b: int, parents: dict[int, int]) -> int:
        ca, cb = _ancestry(a, parents), _ancestry(b, parents)
        common = next(x for x in ca if x in cb)
        return ca.index(common) + cb.index(common)

    def obstacles(self) -> set[int]:
        """Bodies the robot must not touch: walls, furniture, doors, containers, free targets."""
        w = self.world
        return {*w.walls, *w.furniture, *(d.body for d in w.doors), *(c.body for c in w.containers), *(t.body for t in w.targets if t.container is None)}

    def _aabbs(self) -> np.ndarray:
        body, cid = self.world.robot.body, self.world.client._client
        return np.array([p.getAABB(body, link, physicsClientId=cid) for link in self.all_links]).reshape(-1, 6)

    def collisions(
        self, q: np.ndarray | None = None, check_base: bool = False, first_only: bool = True, only: Collection[int] | None = None
    ) -> list[str]:
        """What the robot touches at arm configuration ``q`` (set in PyBullet): readable names.

        Bounding boxes prune first (vectorised), exact distances run only on overlapping pairs:
        link by link, or for an obstacle near many links in one query (``PER_LINK_QUERIES``).
        ``only``: check these bodies alone, and not the arm against itself: for a configuration
        checked in full before, against what has moved since (the part a rehearsal moves on, the
        object a retrace meets again: see ``Rehearsal.rehearse`` and ``Release.retrace``).
        """
        return [name for name, _ in self._touches(q, check_base, first_only, only)]

    def contacts(self, q: np.ndarray | None = None, check_base: bool = False) -> dict[str, float]:
        """Everything the robot touches at ``q``, by name, with the signed distance of its deepest point (m; negative inside)."""
        deepest: dict[str, float] = {}
        for name, distance in self._touches(q, check_base, first_only=False):
            deepest[name] = min(distance, deepest.get(name, distance))
        return deepest

    def _touches(self, q: np.ndarray | None, check_base: bool, first_only: bool, only: Collection[int] | None = None) -> list[tuple[str, float]]:
        """What :meth:`collisions` finds, each with its signed distance (m)."""
        self.checks += 1
        if q is not None:
            self.kinematics.write_pybullet(q)
        body, cid = self.world.robot.body, self.world.client._client  # raw calls: see write_pybullet
        boxes = self._aabbs()
        rows = self._all_rows if check_base else self._moving_rows
        if self.ignore_padding:
            rows = rows[~self._padding_rows[rows]]
        links = self._links_array[rows]
        lo, hi = boxes[rows, :3].min(axis=0) - WORLD_MARGIN, boxes[rows, 3:].max(axis=0) + WORLD_MARGIN
        obstacles = self.obstacles() if only is None else set(only)
        found: list[tuple[str, float]] = []
        for other, other_link in p.getOverlappingObjects(lo.tolist(), hi.tolist(), physicsClientId=cid) or []:
            if other not in obstacles:
                continue
            olo, ohi = (np.array(v) for v in p.getAABB(other, other_link, physicsClientId=cid))
            near = links[np.all(boxes[rows, :3] - WORLD_MARGIN <= ohi, axis=1) & np.all(boxes[rows, 3:] + WORLD_MARGIN >= olo, axis=1)]
            near = [int(link) for link in near if (int(link), other) not in self.ignored and not (link in self.gripper and (-1, other) in self.ignored)]
            touching: dict[int, float] = {}
            if len(near) <= PER_LINK_QUERIES:
                for link in near:
                    points = p.getClosestPoints(body, other, WORLD_MARGIN, linkIndexA=link, linkIndexB=other_link, physicsClientId=cid)
                    if points:
                        touching[link] = min(point[8] for point in points)
                        if first_only:
                            break
            else:  # one query against every robot link, pruned in C++, the contacts of the near links kept
                candidates = set(near)
                for point in p.getClosestPoints(body, other, WORLD_MARGIN, linkIndexB=other_link, physicsClientId=cid):
                    if point[3] in candidates:
                        touching[point[3]] = min(point[8], touching.get(point[3], point[8]))
            if touching:
                for link in sorted(touching):
                    found.append((f"{self.world.body_name(other)} (robot link {link})", touching[link]))
                    if first_only:
                        return found
        if only is not None:
            return found
        a, b = boxes[self._pair_rows[:, 0]], boxes[self._pair_rows[:, 1]]
        overlap = np.all(a[:, :3] <= b[:, 3:], axis=1) & np.all(b[:, :3] <= a[:, 3:], axis=1)
        if self.ignore_padding:
            overlap &= ~self._padding_pairs
        for i in np.flatnonzero(overlap):
            la, lb = self.self_pairs[i]
            points = p.getClosestPoints(body, body, SELF_QUERY_DISTANCE, linkIndexA=la, linkIndexB=lb, physicsClientId=cid)
            if points and (depth := min(point[8] for point in points)) < SELF_MARGIN:
                found.append((f"the robot itself (links {la} and {lb})", depth))
                if first_only:
                    return found
        return found

    def valid(self, q: np.ndarray) -> bool:
        return not self.collisions(q)

    def mirror(self) -> CoalMirror | None:
        """The world as it is now, mirrored in coal for a plan's searches (None if ``mirrored`` is off)."""
        return CoalMirror(self) if self.mirrored else None

    def robot_geometry(self) -> RobotGeometry:
        """The robot's side of the mirror, built at the first plan that uses it."""
        if self._robot_geometry is None:
            self._robot_geometry = RobotGeometry(self)
        return self._robot_geometry

    def ignore_gripper_contacts(self, bodies: Iterable[int]) -> None:
        """Let the gripper touch these bodies (the handle's object while grasping)."""
        for other in bodies:
            self.ignored.add((-1, other))  # -1 = any gripper link, see collisions()


@dataclass(frozen=True)
class ArmPlan:
    """A planned arm motion, or why there is none."""

    path: np.ndarray | None  # (n, dof) waypoints from start to goal, or None
    status: str
    seconds: float
    checks: int  # PyBullet validity checks
    mirrored_checks: int = 0  # checks on the search's coal mirror (coal_checker.py)

    @property
    def found(self) -> bool:
        return self.path is not None


def plan_arm_motion(
    checker: CollisionChecker,
    start: np.ndarray,
    goal: np.ndarray,
    time_limit: float = PLAN_TIME_LIMIT,
    max_checks: int = PLAN_CHECK_BUDGET,
) -> ArmPlan:
    """The straight segment from ``start`` to ``goal`` (joint vectors) if it is free, else RRTConnect, simplified; the PyBullet joints end at ``start``.

    Only an exact solution counts: an approximate one stops short of the handle. The search
    stops after ``max_checks`` validity checks (load-independent) or ``time_limit`` seconds.
    """

    kinematics = checker.kinematics
    began, checks_before = time.perf_counter(), checker.checks
    path, status = None, "not run"
    blocked = checker.collisions(start)
    if blocked:  # OMPL would only log "invalid start state": move out of the touch first
        way_out = leave_contact(checker, start)
        if way_out is None:
            kinematics.write_pybullet(start)
            return ArmPlan(
                path=None, status=f"the start configuration touches {blocked[0]}", seconds=time.perf_counter() - began, checks=checker.checks - checks_before
            )
        rest = plan_arm_motion(checker, way_out[-1], goal, time_limit, max_checks)
        kinematics.write_pybullet(start)
        path = None if rest.path is None else np.vstack([np.asarray(start, dtype=float)[None], *way_out[:-1], rest.path])
        status = f"{rest.status} (after {len(way_out)} steps out of touch: the start touched {blocked[0]})"
        return ArmPlan(path, status, time.perf_counter() - began, checker.checks - checks_before, rest.mirrored_checks)
    blocked = checker.collisions(goal)
    if blocked:  # OMPL would search until its budget ran out (minutes beside a training job) and say "Invalid goal"
        kinematics.write_pybullet(start)
        return ArmPlan(path=None, status=f"the goal configuration touches {blocked[0]}", seconds=time.perf_counter() - began, checks=2)
    mirror = checker.mirror()
    if mirror is not None and not (mirror.valid(start) and mirror.valid(goal)):
        mirror = None  # the two engines disagree at an end (within a millimetre of contact): search on PyBullet's
    search = mirror if mirror is not None else checker

    def done(path: np.ndarray | None, status: str) -> ArmPlan:
        kinematics.write_pybullet(start)
        mirrored = mirror.checks if mirror is not None else 0
        return ArmPlan(path=path, status=status, seconds=time.perf_counter() - began, checks=checker.checks - checks_before, mirrored_checks=mirrored)

    extent = float(np.sqrt(np.sum((kinematics.upper - kinematics.lower) ** 2)))  # OMPL's maximum extent of the space
    fine, coarse = CHECK_RESOLUTION * extent, SEARCH_RESOLUTION * extent

    def segment_free(states: ValidityCheck) -> Callable[[np.ndarray, np.ndarray], bool]:
        """What a segment searched on ``states`` must pass: PyBullet's checks at the fine
        resolution, or the mirror's at the fine one and PyBullet's at the coarse one (a second
        engine's word on every fifth state: a shape the mirror lacked would show there)."""
        if states is checker:
            return lambda a, b: segment_valid(checker, a, b, fine)
        return lambda a, b: segment_valid(states, a, b, fine) and segment_valid(checker, a, b, coarse)

    # the straight joint-space segment first: from the tuck to a pre-grasp pose and back it is
    # free in most queries (15 of 19 in the two-room benchmark), where RRTConnect and its
    # shortcutting spent 290-1200 checks to end on that same segment; checking it costs
    # 100-190, and a blocked one is usually found within a few dozen
    if segment_free(search)(start, goal):
        return done(np.array([np.asarray(start, dtype=float), np.asarray(goal, dtype=float)]), "direct: the straight segment is free")
    # coarse, then fine; on the mirror, a last fine search on PyBullet's own checks where the
    # mirror's paths still fail (the two engines differ within a millimetre or two of contact)
    searches = [(SEARCH_RESOLUTION, search), (CHECK_RESOLUTION, search)] + ([(CHECK_RESOLUTION, checker)] if search is not checker else [])
    for number, (resolution, states) in enumerate(searches):
        path, status, extent = _rrt_connect(states, start, goal, time_limit, max_checks, resolution)
        if path is None:
            break  # a finer search will not find what the coarse one missed in time
        free = segment_free(states)
        if all(free(a, b) for a, b in zip(path[:-1], path[1:])):
            break
        if number == 0:
            repaired = _repair_clipped(free, states, path, time_limit, max(1, int(max_checks * REPAIR_BUDGET_SHARE)))
            if repaired is not None:
                path, status = repaired, f"{status}; its clipped segments re-planned at the fine resolution"
                break
        path, status = None, "the coarse path clipped an obstacle at the fine resolution"
    return done(path, status)


def leave_contact(checker: CollisionChecker, start: np.ndarray) -> list[np.ndarray] | None:
    """A way out of a touch: configurations after ``start`` (which touches something), the last
    one free; None if none is found.

    A local search, as MoveIt's FixStartStateCollision jiggles a start but in steps: from where
    it is, random configurations within ``LEAVE_CONTACT_RADII`` (nearest radius first); one that
    is free and reached straight is the end, else the one that touches least deep becomes the
    next step. No step touches anything the one before did not, or anything deeper: a hand
    pressed into a table comes out of it, not through it. Seeded from nothing but the start, so
    a replayed episode leaves the same way.
    """
    kinematics = checker.kinematics
    q = np.asarray(start, dtype=float)
    touched = checker.contacts(q)
    rng = np.random.default_rng(zlib.crc32(q.round(6).tobytes()))  # not hash(): bytes hash differently per process
    fine = CHECK_RESOLUTION * float(np.sqrt(np.sum((kinematics.upper - kinematics.lower) ** 2)))

    def depth(contacts: dict[str, float]) -> float:  # how deep, summed over what it touches (a free state: 0)
        return sum(WORLD_MARGIN - distance for distance in contacts.values())

    def no_deeper(contacts: dict[str, float], than: dict[str, float]) -> bool:
        return all(name in than and distance >= than[name] - LEAVE_CONTACT_DEPTH for name, distance in contacts.items())

    def reached(a: np.ndarray, b: np.ndarray, than: dict[str, float]) -> bool:
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / fine)))
        return all(no_deeper(checker.contacts(a + (b - a) * k / n), than) for k in range(1, n))

    way: list[np.ndarray] = []
    try:
        for _ in range(LEAVE_CONTACT_STEPS):
            best, best_contacts = None, touched
            for radius in LEAVE_CONTACT_RADII:
                for _ in range(LEAVE_CONTACT_SAMPLES):
                    candidate = np.clip(q + rng.uniform(-radius, radius, len(q)), kinematics.lower, kinematics.upper)
                    contacts = checker.contacts(candidate)
                    if not no_deeper(contacts, touched):
                        continue
                    if not contacts and reached(q, candidate, touched):
                        return [*way, candidate]
                    if depth(contacts) < depth(best_contacts) - LEAVE_CONTACT_DEPTH:
                        best, best_contacts = candidate, contacts
                if best is not None:
                    break
            if best is None or not reached(q, best, touched):
                return None
            way.append(best)
            q, touched = best, best_contacts
        return None
    finally:
        kinematics.write_pybullet(np.asarray(start, dtype=float))


def _repair_clipped(
    segment_free: Callable[[np.ndarray, np.ndarray], bool], states: ValidityCheck, path: np.ndarray, time_limit: float, max_checks: int
) -> np.ndarray | None:
    """``path`` with each segment that ``segment_free`` refuses re-planned alone at the fine resolution (None if one cannot be).

    The waypoints are valid states (the coarse search checked them); only what lies between
    two of them was checked too coarsely. The detours are searched on ``states`` (the
    checker or its mirror).
    """
    repaired = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        if segment_free(a, b):
            repaired.append(b)
            continue
        detour, _, _ = _rrt_connect(states, a, b, time_limit, max_checks, CHECK_RESOLUTION, REPAIR_SIMPLIFY_CHECKS)
        if detour is None or not all(segment_free(c, d) for c, d in zip(detour[:-1], detour[1:])):
            return None
        repaired.extend(detour[1:])
    return np.array(repaired)


def _rrt_connect(
    checker: ValidityCheck,
    start: np.ndarray,
    goal: np.ndarray,
    time_limit: float,
    max_checks: int,
    resolution: float,
    simplify_checks: int = SIMPLIFY_CHECK_BUDGET,
) -> tuple[np.ndarray | None, str, float]:
    """One RRTConnect query; returns the simplified path (or None), the status and the space's extent."""
    from ompl import base as ob
    from ompl import geometric as og

    mark_planner_started()
    kinematics = checker.kinematics
    dof = len(start)
    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    for i in range(dof):
        bounds.setLow(i, float(kinematics.lower[i]))
        bounds.setHigh(i, float(kinematics.upper[i]))
    space.setBounds(bounds)
    space.setLongestValidSegmentFraction(resolution)
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(lambda s: checker.valid(np.array([s[i] for i in range(dof)])))
    a, b = space.allocState(), space.allocState()
    for i in range(dof):
        a[i], b[i] = float(start[i]), float(goal[i])
    setup.setStartAndGoalStates(a, b)
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    began, first_check = time.perf_counter(), checker.checks
    status = setup.solve(
        ob.PlannerTerminationCondition(lambda: checker.checks - first_check >= max_checks or time.perf_counter() - began >= time_limit)
    )
    path = None
    if status.getStatus() == ob.PlannerStatus.EXACT_SOLUTION:  # an approximate one stops short
        simplify_began, simplify_check = time.perf_counter(), checker.checks
        setup.simplifySolution(
            ob.PlannerTerminationCondition(
                lambda: checker.checks - simplify_check >= simplify_checks or time.perf_counter() - simplify_began >= SIMPLIFY_TIME_LIMIT
            )
        )
        solution = setup.getSolutionPath()
        path = np.array([[solution.getState(k)[i] for i in range(dof)] for k in range(solution.getStateCount())])
    return path, str(status), float(space.getMaximumExtent())


def interpolate(path: np.ndarray, max_step: float = EXECUTION_STEP) -> np.ndarray:
    """Waypoints for execution: no joint moves more than ``max_step`` between consecutive ones."""
    points = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(np.abs(b - a).max() / max_step)))
        points += [a + (b - a) * k / n for k in range(1, n + 1)]
    return np.array(points)


def segment_valid(checker: ValidityCheck, a: np.ndarray, b: np.ndarray, resolution: float) -> bool:
    """Whether the straight joint-space segment a-b is collision-free at the given resolution."""
    n = max(1, int(np.ceil(np.linalg.norm(b - a) / resolution)))
    return all(checker.valid(a + (b - a) * k / n) for k in range(1, n + 1))
