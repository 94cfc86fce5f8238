"""The skill context: everything a skill runs on, and the one place a low-level step happens.

A context lives for one episode. It owns the semantic map, the instance registry, the task
bookkeeping and the reward ledger of the skill that is running. Skills never call PyBullet
to move: they call :meth:`SkillContext.drive`, :meth:`teleport` or :meth:`wait`, and each
of these is exactly one low-level step: the world moves, the camera renders, the map and
instance registry update, targets seen and approached are marked found (whichever skill is
running), and the step's rewards go to the running skill's ledger.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from himos_skills.mapping.config import MapConfig, waypoint_takes_frame
from himos_skills.mapping.disk_cells import disk_cells
from himos_skills.mapping.encoding import colour_table, egocentric_crop, encode_rgb, encoded_crop
from himos_skills.mapping.frontiers import DEFAULT_STRATEGY, FrontierCluster, Strategy, choose_frontier, frontier_clusters, goal_cell, project_to_circle
from himos_skills.mapping.morphology import close_square
from himos_skills.mapping.instances import InstanceRegistry, MappedInstance
from himos_skills.mapping.semantic_map import SemanticMap
from himos_skills.planning.grid_planner import disk_minimum
from himos_skills.sim.episode import EpisodeLayout
from himos_skills.sim.robot import BasePose
from himos_skills.sim.semantics import SemanticClass
from himos_skills.sim.world import BaseStep, World
from himos_skills.skills.outcome import RewardComponent, SkillOutcome, Status
from himos_skills.skills.traversability import TraversabilityCache
from himos_skills.task.config import TaskConfig
from himos_skills.task.search_task import SearchTask, TickKind

Mode = Literal["train", "eval"]
FrontierStrategy = Strategy  # largest (the authors' code), nearest (the paper's text), geometric_utility (the ablation)
StepMethod = Literal["drive", "teleport", "wait"]  # the three ways a low-level step is made
COARSE_HALF_EXTENT = MapConfig().coarse_size * MapConfig().coarse_resolution / 2  # 7.4 m
FRONTIER_CIRCLE_MARGIN = 0.3  # m inside the coarse map's edge where far frontiers are drawn
FRONTIER_VISITED_RADIUS = 0.5  # m around a visited frontier goal where no frontier is chosen again
FRONTIER_REACH = 0.5  # m: a frontier counts as reachable if the robot can stand this close to it
# m: the frontier skill stops this far from the point and looks at it: TIAGo's camera first
# sees the floor about 0.8 m ahead of the base, so stopping closer would see nothing new
FRONTIER_STANDOFF = 1.0
HOLE_SQUARE = 3  # the pinhole closing's square, cells a side
HOLE_CLOSING_ITERATIONS = 2  # closes unobserved pinholes up to ~4 cells (13 cm) inside free floor


@dataclass
class Frontier:
    """The frontier point the global exploration would go to next (drawn on the map)."""

    point: tuple[float, float]  # where navigation goes
    drawn: tuple[float, float]  # where it is drawn (projected onto the circle when far)
    projected: bool
    size: int


@dataclass
class _Ledger:
    outcome: SkillOutcome
    start_steps: int
    start_path: float
    start_ticks: int


@dataclass
class SkillContext:
    """One episode's state shared by all skills."""

    world: World
    layout: EpisodeLayout
    task: SearchTask
    semantic_map: SemanticMap
    registry: InstanceRegistry
    rng: np.random.Generator
    mode: Mode = "train"
    map_config: MapConfig = MapConfig()
    frontier_strategy: FrontierStrategy = DEFAULT_STRATEGY
    on_step: list[Callable[["SkillContext"], None]] = field(default_factory=list)
    frontier: Frontier | None = None
    last_action: np.ndarray = field(default_factory=lambda: np.zeros(2, dtype=np.float32))
    last_command: np.ndarray = field(default_factory=lambda: np.zeros(2, dtype=np.float32))
    recent_collisions: list[bool] = field(default_factory=list)
    traversability: TraversabilityCache | None = None
    navigation_goal: tuple[tuple[float, float], float] | None = None  # (xy, tolerance) of the last navigation
    visited_frontiers: list[tuple[float, float]] = field(default_factory=list)  # goals already driven to
    failed_frontiers: list[tuple[float, float]] = field(default_factory=list)  # goals a move to failed once (FrontierExploration)
    last_step: StepMethod | None = None  # how the last low-level step was made (pictures draw teleported paths dashed)
    _ledger: _Ledger | None = None
    _observation_due: bool = False  # interaction ticks went by unobserved (paper accounting): see _after_step
    _frontier_stamp: tuple[int, int] = (-1, -1)

    # ----------------------------------------------------------------- creation
    @classmethod
    def start(
        cls,
        world: World,
        layout: EpisodeLayout,
        mode: Mode = "train",
        seed: int = 0,
        task_config: TaskConfig = TaskConfig(),
        map_config: MapConfig = MapConfig(),
        frontier_strategy: FrontierStrategy = DEFAULT_STRATEGY,
        doors_open: bool = False,
    ) -> "SkillContext":
        """Apply a layout to the world and take the first observation.

        ``doors_open`` opens every unlocked door first: the local explorer's pretraining task
        (paper Sec. IV-B) has open doors.
        """
        world.apply_layout(layout)
        if doors_open:
            for door in world.doors:
                world.set_open(door)
        rng = np.random.default_rng(seed)
        task = SearchTask.start(world, layout.shortest_path, task_config, training=mode == "train")
        semantic_map = SemanticMap(world.apartment.bounds, world.camera.intrinsics(), map_config)
        semantic_map.set_priority_labels([t.label for t in task.targets])
        registry = InstanceRegistry(world, rng, map_config)
        ctx = cls(world, layout, task, semantic_map, registry, rng, mode, map_config, frontier_strategy)
        ctx.traversability = TraversabilityCache(world)
        n = world.robot.spec.action_dim
        ctx.last_action = np.zeros(n, dtype=np.float32)
        ctx.last_command = np.zeros(n, dtype=np.float32)
        ctx._observe()
        ctx.task.check_found()
        return ctx

    # ----------------------------------------------------------------- queries
    @property
    def steps(self) -> int:
        return self.task.steps

    @property
    def steps_left(self) -> int:
        return max(0, self.task.max_steps - self.task.steps)

    @property
    def done(self) -> bool:
        return self.task.success or self.steps_left == 0

    @property
    def pose(self) -> BasePose:
        return self.world.robot.pose

    def found_labels(self) -> set[int]:
        return {t.label for t in self.task.targets if t.found}

    def instance(self, slot: int) -> MappedInstance | None:
        return self.registry.in_slot(slot)

    def target_found(self, mapped: MappedInstance) -> bool:
        return mapped.label in self.found_labels()

    @property
    def running_skill(self) -> str | None:
        """The skill whose ledger is open (between ``begin`` and ``end``), else None."""
        return self._ledger.outcome.skill if self._ledger is not None else None

    # ----------------------------------------------------------------- ledger
    def begin(self, skill: str, arguments: dict[str, Any]) -> None:
        outcome = SkillOutcome(skill=skill, arguments=dict(arguments), status=Status.SUCCESS)
        self._ledger = _Ledger(outcome, self.task.steps, self.task.path_length, self.task.ticks)

    def end(self) -> SkillOutcome:
        assert self._ledger is not None, "end() without begin()"
        self.catch_up_observation()  # the next decision reads the map as the skill left it
        ledger, self._ledger = self._ledger, None
        ledger.outcome.duration = self.task.steps - ledger.start_steps
        ledger.outcome.ticks = self.task.ticks - ledger.start_ticks
        ledger.outcome.path_length = self.task.path_length - ledger.start_path
        return ledger.outcome

    def note(self, **details: Any) -> None:
        """Note facts about the running call (JSON values) in its outcome's ``details``."""
        if self._ledger is not None:
            self._ledger.outcome.details.update(details)

    def noted(self, key: str) -> Any:
        """What the running call noted under ``key`` so far (None if nothing, or no call runs)."""
        return self._ledger.outcome.details.get(key) if self._ledger is not None else None

    def reward(self, component: RewardComponent, value: float) -> None:
        if self._ledger is not None:
            self._ledger.outcome.rewards[component] += value

    # ----------------------------------------------------------------- steps
    def drive(self, command: np.ndarray, kind: TickKind = "step", fallbacks: Sequence[np.ndarray] = ()) -> BaseStep:
        """One low-level step of a base velocity command in [-1, 1]; returns a ``BaseStep``:
        ``moved`` (metres) and ``collided`` (the move was not taken; the collision penalty is
        booked). ``kind="drive"``: a tick of navigation driving a planned path, which ``paper``
        accounting counts by waypoints (:meth:`count_waypoint`) instead. ``fallbacks``: commands
        taken instead where ``command`` would collide (:meth:`World.move_base`)."""
        command = np.clip(np.asarray(command, dtype=np.float32), -1.0, 1.0)
        alternatives = [np.clip(np.asarray(c, dtype=np.float32), -1.0, 1.0) for c in fallbacks]
        result = self.world.move_base(command, alternatives)
        if result.collided:
            self.reward(RewardComponent.COLLISION, self.task.config.reward_collision)
        else:
            command = result.command if result.command is not None else command
        self.last_action = command
        self.last_command = np.zeros_like(command) if result.collided else command
        self.last_step = "drive"
        self._after_step(result.moved, result.collided, kind)
        return result

    def teleport(self, pose: BasePose, waypoint: int | None = None) -> bool:
        """One low-level step that sets the base pose (training-mode navigation); False if
        blocked (no step is taken then).

        ``waypoint``: the index of a waypoint on the way of a teleported navigation. The
        map's ``frames`` say whether it takes a frame: ``every_step`` at each, ``sparse`` at
        every ``SPARSE_WAYPOINT_FRAMES``-th, ``per_action`` (the authors' navigation, which
        renders nothing on the way) at none; one without draws only the robot's trace, and
        the frame is taken where the navigation ends (:meth:`catch_up_observation`).
        """
        before = self.world.robot.pose
        if not self.world.teleport_base(pose):
            return False
        self.last_step = "teleport"
        self._after_step(math.hypot(pose.x - before.x, pose.y - before.y), False, waypoint=waypoint)
        return True

    def wait(self, moved: float = 0.0, kind: TickKind = "step") -> None:
        """One low-level step in which the base is not commanded: an arm motion, a magic opening, a pause.

        ``moved``: metres the base was moved kinematically in it (a physical opening follows
        the door with the base); they count in the episode's path length, hence its SPL.
        ``kind="interaction"``: a tick of an interaction, which ``paper`` accounting does not
        count against the episode's steps (:class:`~himos_skills.task.config.TaskConfig`).
        """
        self.last_step = "wait"
        self._after_step(moved, False, kind)

    def count_waypoint(self) -> None:
        """A driven navigation reached one of its waypoints (one step under ``paper`` accounting)."""
        self.task.count_waypoint()

    def _after_step(self, moved: float, collided: bool, kind: TickKind = "step", waypoint: int | None = None) -> None:
        self.world.step_physics()
        self.recent_collisions = (self.recent_collisions + [collided])[-10:]
        frames = self.map_config.frames
        if waypoint is not None and not waypoint_takes_frame(frames, waypoint):  # the trace on the way, the frame later
            self._observation_due = True
            pose = self.world.robot.pose
            self.semantic_map.add_trace(pose.x, pose.y, self.world.robot.spec.base_radius)
        elif kind == "interaction" and (frames != "every_step" or not self.task.counts_every_tick):
            # paper accounting (or frames other than every_step): an interaction's ticks are
            # not steps, and the camera is integrated at steps (as the authors' env.py
            # observes after an action, not while its arm moves); the frame is taken once the
            # interaction is over (catch_up_observation). Rendering and integrating every arm
            # tick was about 16 ms a tick: over half of a door opening's wall time.
            self._observation_due = True
        else:
            self._observation_due = False
            self._observe()
        for status in self.task.update(moved, collided, kind):
            self._credit_found(status.category)
        for hook in self.on_step:
            hook(self)

    def _credit_found(self, category: str) -> None:
        self.reward(RewardComponent.TARGET_FOUND, self.task.config.reward_found)
        if self._ledger is not None:
            self._ledger.outcome.found.append(category)

    def catch_up_observation(self) -> None:
        """Take the frame that interaction ticks (paper accounting) or teleported waypoints
        (``frames`` other than ``every_step``) left out, without a tick.

        Called when a motion ends (:func:`~himos_skills.skills.motion.play_motion`) and when a
        skill ends, so what follows (a navigation planned past the door just opened, the next
        decision) sees what the robot sees now. Targets the frame shows count as seen, and
        those within reach are found now, credited to the running skill, as a tick's frame
        finds them in its tick: left to the next tick, a target in a container just opened
        went unfound where the next skill moved away at once or took no tick at all (an
        instance navigation already there), and the container counted as searched.
        """
        if self._observation_due:
            self._observation_due = False
            self._observe()
            for status in self.task.check_found():
                self._credit_found(status.category)

    def _observe(self) -> None:
        frame, labels = self.world.render()
        self.semantic_map.integrate(frame, labels)
        pose = self.world.robot.pose
        self.semantic_map.add_trace(pose.x, pose.y, self.world.robot.spec.base_radius)
        counts = self.semantic_map.label_counts()  # once per step: the registry and the seen rule share it
        self.registry.update(self.semantic_map, self.task.steps, counts)
        for t, body in zip(self.task.targets, self.world.targets):
            if not t.seen and counts[t.label] >= self.map_config.seen_min_cells(in_container=body.container is not None):
                t.seen = True
                self.registry.reoffer(t.label)  # if navigation had given it up as unseen

    def mark_searched(self, mapped: MappedInstance) -> None:
        mapped.searched = True

    def prepare_decision(self) -> None:
        """What changes between high-level decisions and only there: done instances give their
        slot to waiting ones, and the frontier is drawn on the map (paper Sec. IV-B). The env
        and the tree's selector node both call this before building a decision's mask."""
        self.registry.recycle(self.found_labels())
        self.update_frontier()

    # ----------------------------------------------------------------- frontier
    def update_frontier(self) -> Frontier | None:
        """Compute (once per step count) the frontier point the global exploration would take."""
        stamp = (self.task.steps, len(self.visited_frontiers))
        if self._frontier_stamp == stamp:
            return self.frontier
        self._frontier_stamp = stamp
        self.frontier = self.frontier_point(self.frontier_strategy)
        return self.frontier

    def frontier_point(self, strategy: FrontierStrategy, min_distance: float = 0.0, turn_cost: float = 0.0) -> Frontier | None:
        """The frontier point ``strategy`` chooses on the map as it stands, without drawing it.

        :meth:`update_frontier` draws the tree's choice; a teacher that wants another
        strategy's point (the local explorer's expert takes the nearest) asks here and
        leaves the map the policy sees as it is. ``min_distance``: geodesic metres under
        which a cluster is not taken (0: a frontier at the robot's feet is explored by turning
        to look at it, as the frontier skill does). ``turn_cost``: metres added per radian
        the robot must turn to face a cluster (``nearest`` only; :func:`choose_frontier`).
        """
        free, occupied, unknown = self.semantic_map.occupancy()
        # Far floor is sampled more sparsely than 3.3 cm cells: close those pinholes first,
        # or every hole inside explored floor would count as a frontier.
        free = close_square(free, HOLE_SQUARE, HOLE_CLOSING_ITERATIONS) & ~occupied
        unknown = ~(free | occupied) & ~self._visited_frontier_mask()
        clusters = frontier_clusters(free, occupied, unknown)
        r, c = self.semantic_map.world_to_cell(self.pose.x, self.pose.y)
        reach = self._reachability_on_map(clusters)
        chosen = choose_frontier(
            clusters,
            (int(r), int(c)),
            strategy,
            distance_field=reach,
            resolution=self.semantic_map.resolution,
            min_distance=min_distance,
            turn_cost=(self.pose.yaw, turn_cost) if turn_cost > 0 else None,
        )
        if chosen is None:
            return None
        point = goal_cell(chosen, strategy)
        if not np.isfinite(reach[point]):  # go to the cluster's nearest reachable cell instead
            distances = reach[chosen.cells[:, 0], chosen.cells[:, 1]]
            point = tuple(int(v) for v in chosen.cells[int(np.argmin(distances))])
        x, y = self.semantic_map.cell_to_world(*point)
        drawn, projected = project_to_circle((self.pose.x, self.pose.y), (float(x), float(y)), COARSE_HALF_EXTENT - FRONTIER_CIRCLE_MARGIN)
        return Frontier(point=(float(x), float(y)), drawn=drawn, projected=projected, size=chosen.size)

    def _visited_frontier_mask(self) -> np.ndarray:
        """Cells around frontier goals the robot already went to and looked at.

        What is still unknown there cannot be seen (a blind spot beside furniture, say);
        treating it as a frontier again would send the robot back forever, so those cells
        take no part in frontiers (the rest of a long frontier stays).
        """
        mask = np.zeros(self.semantic_map.shape, dtype=bool)
        radius = FRONTIER_VISITED_RADIUS / self.semantic_map.resolution
        for x, y in self.visited_frontiers:
            r, c = self.semantic_map.world_to_cell(x, y)
            rr, cc = disk_cells(int(r), int(c), radius, mask.shape)
            mask[rr, cc] = True
        return mask

    def _reachability_on_map(self, clusters: list[FrontierCluster]) -> np.ndarray:
        """Geodesic metres from the robot to the clusters' cells, on the navigation grid (inf elsewhere).

        Frontier cells lie at the edge of the known floor, often closer to an obstacle than
        the robot may stand, so each cell takes the distance of the nearest reachable
        navigation cell within ``FRONTIER_REACH`` (a minimum filter); frontiers that cannot
        be reached at all (behind a closed door) read infinite and are never chosen. Only
        the frontier cells are looked up (the choice reads nothing else), and with no
        cluster nothing is computed: mapping every cell of the map took a third of the
        frontier update (issue #20).
        """
        result = np.full(self.semantic_map.shape, np.inf)
        if not clusters:
            return result
        assert self.traversability is not None
        traversable, grid = self.traversability.get()
        field = self.traversability.cost_field((self.pose.x, self.pose.y)).distances
        radius = int(round(FRONTIER_REACH / grid.resolution))
        field = disk_minimum(field, radius)  # round, as the planner's tolerance
        cells = np.concatenate([cluster.cells for cluster in clusters])
        rows, cols = cells[:, 0], cells[:, 1]
        x, y = self.semantic_map.cell_to_world(rows, cols)
        nav_rows, nav_cols = grid.world_to_cell(x, y)
        inside = (nav_rows >= 0) & (nav_rows < field.shape[0]) & (nav_cols >= 0) & (nav_cols < field.shape[1])
        result[rows[inside], cols[inside]] = field[nav_rows[inside], nav_cols[inside]] + FRONTIER_REACH / 2
        return result

    # ----------------------------------------------------------------- pictures
    def map_rgb(self, hidden_instances: bool = False, frontier: bool = True, robot: bool = False) -> np.ndarray:
        table = self.colour_table(hidden_instances)
        f = self.frontier if frontier else None
        return encode_rgb(
            self.semantic_map,
            table,
            frontier=f.drawn if f else None,
            frontier_projected=bool(f and f.projected),
            robot=(self.pose.x, self.pose.y) if robot else None,
        )

    def colour_table(self, hidden_instances: bool = False) -> np.ndarray:
        """The label-to-colour table of the map as it stands (``hidden_instances``: the local policy's)."""
        return colour_table(self.registry, self.found_labels(), hidden_instances)

    def coarse_map(self, hidden_instances: bool = False, image: np.ndarray | None = None, table: np.ndarray | None = None) -> np.ndarray:
        """The coarse egocentric crop (224x224 at 6.6 cm); pass ``image`` to crop an encoded map,
        or ``table`` (:meth:`colour_table`) to share one between crops."""
        return self._crop(self.map_config.coarse_size, self.map_config.coarse_resolution, hidden_instances, image, table)

    def fine_map(self, hidden_instances: bool = False, image: np.ndarray | None = None, table: np.ndarray | None = None) -> np.ndarray:
        """The fine egocentric crop (84x84 at 3.3 cm)."""
        return self._crop(self.map_config.fine_size, self.map_config.fine_resolution, hidden_instances, image, table)

    def _crop(self, size: int, resolution: float, hidden_instances: bool, image: np.ndarray | None, table: np.ndarray | None) -> np.ndarray:
        pose = (self.pose.x, self.pose.y, self.pose.yaw)
        if image is not None:
            return egocentric_crop(image, self.semantic_map, pose, size, resolution)
        f = self.frontier
        table = self.colour_table(hidden_instances) if table is None else table
        return encoded_crop(self.semantic_map, table, pose, size, resolution, frontier=f.drawn if f else None, frontier_projected=bool(f and f.projected))

    def kind_of_slot(self, slot: int) -> SemanticClass | None:
        mapped = self.instance(slot)
        return mapped.kind if mapped else None
