"""The mapping module's numbers, named as the paper names them (Sec. IV-A)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

# Authors' code (src/igibson/reward_functions/point_goal_REW.py, PointGoalReward.get_reward):
# a free target counts as seen once more than 20 cells of it are in the global map, i.e. 21
# or more. Their targets in containers need no count: opening the container finds them
# (src/igibson/envrionments/env.py, cabinet_action).
AUTHORS_TARGET_SEEN_MIN_CELLS = 21
# Ours until issue #18, for every target: 4 cells, what an instance needs for a slot. It stays
# the rule for targets in containers: the hidden categories are small (a mug, 5 cm in radius,
# never fills more than 13 cells; a bowl or book in an opened container fewer than 21), so
# the authors' count would never see them.
PREVIOUS_TARGET_SEEN_MIN_CELLS = 4


Frames = Literal["every_step", "sparse", "per_action"]
FRAMES: tuple[str, ...] = get_args(Frames)
SPARSE_WAYPOINT_FRAMES = 4  # frames: sparse takes a frame at every 4th waypoint (2 m), inside the camera's 0.8-5.6 m range


def waypoint_takes_frame(frames: str, waypoint: int) -> bool:
    """Whether a teleported navigation's ``waypoint``-th waypoint (from 0) takes a frame under ``frames``."""
    if frames == "every_step":
        return True
    if frames == "sparse":
        return (waypoint + 1) % SPARSE_WAYPOINT_FRAMES == 0
    return False


@dataclass(frozen=True)
class MapConfig:
    # Sec. IV-A: global map cells of 3.3 cm
    resolution: float = 0.033
    # Sec. IV-A: coarse egocentric map 224x224 at 6.6 cm (14.8 m square)
    coarse_size: int = 224
    coarse_resolution: float = 0.066
    # Sec. IV-A: fine egocentric map 84x84 at 3.3 cm (2.77 m square)
    fine_size: int = 84
    fine_resolution: float = 0.033
    # Ours: margin around the apartment's bounds covered by the global map
    margin: float = 1.0
    # Ours: a top-most point this low is floor, i.e. free space
    floor_height: float = 0.05
    # Ours: radius of the agent trace drawn into the map
    trace_radius: float = 0.1
    # Ours: mapped cells an instance needs before it counts as mapped (gets a slot)
    instance_min_cells: int = 4
    # Authors' code: mapped cells a free target needs before it counts as seen; ours: those a
    # target in a container needs once it is open (see above; a tree sets both under map:)
    target_seen_min_cells: int = AUTHORS_TARGET_SEEN_MIN_CELLS
    contained_target_seen_min_cells: int = PREVIOUS_TARGET_SEEN_MIN_CELLS
    # Sec. IV-C: at most ten instances are addressable by the high-level policy
    max_instances: int = 10
    # Ours: locked (exterior) doors are mapped instances a selector may choose to open, and
    # learns are locked by failing (given up after give_up_after tries). The authors' code
    # never offers them (env.py, load_door_material: a scene's forbidden doors get no action
    # index and no colour); False does the same: such a door is drawn as a wall, never a slot.
    offer_locked_doors: bool = True
    # When the camera's frame is integrated (docs/mapping.md, "Frames"). "every_step" (ours):
    # at every control tick but the interaction ticks that paper accounting leaves out, so
    # what a teleported navigation passes is mapped at each waypoint (0.5 m) and a magic
    # opening's door is seen swinging. "sparse" (ours): a frame at every 4th teleported
    # waypoint (2 m, inside the camera's range, so the way ahead is still seen) and where the
    # navigation arrives, none during an opening until it is over. "per_action" (the authors'): their env observes after
    # an action, a local-exploration step or a high-level action; their navigation sets the
    # base from waypoint to waypoint drawing only the robot's trace (drive_to_selected_door and
    # its siblings, src/utils/utils.py, render only in their animate mode), and an opening
    # takes no frame until it is over. Issue #20: the frames on the way were over half of an
    # evaluation's time.
    frames: Frames = "every_step"

    def seen_min_cells(self, in_container: bool) -> int:
        """Mapped cells that make a target seen: a free target's count is the authors', one in
        a container keeps ours (see ``PREVIOUS_TARGET_SEEN_MIN_CELLS`` for why)."""
        return self.contained_target_seen_min_cells if in_container else self.target_seen_min_cells
