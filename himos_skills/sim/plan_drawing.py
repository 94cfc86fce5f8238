"""Top-down plan drawings of an apartment (and optionally one episode on top of it).

The plans are how a person checks a generated or hand-written apartment, and how episode
reports show where the containers, targets and the robot's start were; they are drawn from
the file's data alone (no simulator), with matplotlib's Agg backend so they work headless.
Names come from the file and are drawn as plain text: matplotlib would parse ``$...$`` in
them as maths, and a name like ``$\frac{$`` would stop the drawing with a parser error.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol

import matplotlib

matplotlib.use("Agg")  # headless: plans are written to files, never shown in a window

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Arc, FancyArrow, Patch, Polygon, Rectangle  # noqa: E402

from himos_skills.sim.apartment import Apartment, Door  # noqa: E402

# Light fills by room kind (pastels, so walls, furniture and markers stand out on them).
ROOM_COLOURS = {
    "living_room": "#fde9c9",
    "kitchen": "#e3f1d4",
    "bedroom": "#dfe7f7",
    "bathroom": "#d6f0f0",
    "corridor": "#eeeeee",
    "office": "#f1e1f0",
    "closet": "#efe6da",
}
DEFAULT_ROOM_COLOUR = "#f5f5e8"
WALL_COLOUR = "#262626"
WALL_LINE_WIDTH = 3.0  # points; thick, as walls on architects' plans
DOOR_COLOUR = "#3a5f8a"
OPENING_COLOUR = "#7a9cc6"  # a leafless doorway: its span drawn thin and dashed
LOCKED_COLOUR = "#c62828"
FURNITURE_FACE, FURNITURE_EDGE = "#b0b0b0", "#707070"
TALL_FURNITURE_FACE = "#8c8c8c"  # items that block the camera's view are darker
LEGGED_FURNITURE_FACE = "#dcdcdc"
TALL_FURNITURE_HEIGHT = 1.5  # m; above the shipped robots' camera height, so they block sight
CONTAINER_AREA_COLOUR = "#8d6e63"
CONTAINER_FACE, CONTAINER_EDGE = "#a1724e", "#5d4037"
START_COLOUR = "#1b5e20"
START_ARROW_LENGTH = 0.6  # m
# Marker colours of target categories, cycled in order of first appearance.
TARGET_COLOURS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"]
FIGURE_INCHES_PER_METRE = 0.75
FIGURE_MIN_INCHES = 6.0
# A 50 m home (apartment.MAX_EXTENT) at 0.75 in/m; anything larger (built in code, past the
# loader's limits) is drawn smaller rather than as a picture of gigapixels.
FIGURE_MAX_INCHES = 40.0
DPI = 120


class _Container(Protocol):
    footprint: np.ndarray
    kind: str
    name: str


class _Target(Protocol):
    position: tuple[float, float]
    category: str
    hidden: bool


class Overlay(Protocol):
    """What an episode adds to a plan: its containers, targets and the robot's start pose."""

    containers: Sequence[_Container]
    targets: Sequence[_Target]
    start: tuple[float, float, float]


def _draw_rooms(apartment: Apartment, ax: Axes) -> None:
    for room in apartment.rooms:
        w, h = room.max[0] - room.min[0], room.max[1] - room.min[1]
        ax.add_patch(Rectangle(room.min, w, h, facecolor=ROOM_COLOURS.get(room.kind, DEFAULT_ROOM_COLOUR), edgecolor="none", zorder=0))
        label = f"{room.name}\n{room.area:.1f} m²"
        ax.text(room.min[0] + w / 2, room.min[1] + h / 2, label, ha="center", va="center", fontsize=7, color="#555555", zorder=1, parse_math=False)


def _draw_walls(apartment: Apartment, ax: Axes) -> None:
    for wall in apartment.walls:
        xs, ys = (wall.start[0], wall.end[0]), (wall.start[1], wall.end[1])
        ax.plot(xs, ys, color=WALL_COLOUR, linewidth=WALL_LINE_WIDTH, solid_capstyle="projecting", zorder=5)


def _draw_door(door: Door, ax: Axes) -> None:
    """An open leaf (perpendicular to the wall) and its swing arc; a locked door drawn shut in red."""
    if door.locked:
        ax.plot(*zip(door.hinge, door.latch, strict=True), color=LOCKED_COLOUR, linewidth=WALL_LINE_WIDTH * 0.8, zorder=6)
        cx, cy = door.center
        nx, ny = door.normal
        ax.plot(cx - 0.25 * nx, cy - 0.25 * ny, marker="X", color=LOCKED_COLOUR, markersize=7, zorder=7)
        ax.text(cx - 0.55 * nx, cy - 0.55 * ny, "locked", color=LOCKED_COLOUR, fontsize=6, ha="center", va="center", zorder=7)
        return
    nx, ny = door.normal
    leaf_end = (door.hinge[0] + door.width * nx, door.hinge[1] + door.width * ny)
    ax.plot(*zip(door.hinge, leaf_end, strict=True), color=DOOR_COLOUR, linewidth=1.5, zorder=6)
    start, end = math.degrees(door.yaw), math.degrees(math.atan2(ny, nx))
    if door.swing_sign < 0:
        start, end = end, start
    ax.add_patch(Arc(door.hinge, 2 * door.width, 2 * door.width, theta1=start, theta2=end, color=DOOR_COLOUR, linewidth=0.8, linestyle=":", zorder=6))


def _short_name(name: str, room_names: Sequence[str]) -> str:
    """A furniture label without its room's name (generated items are called ``bed_bedroom_1``)."""
    for room in sorted(room_names, key=len, reverse=True):
        if name.endswith(f"_{room}") and len(name) > len(room) + 1:
            return name[: -len(room) - 1]
    return name


def _draw_furniture(apartment: Apartment, ax: Axes) -> None:
    room_names = [r.name for r in apartment.rooms]
    for item in apartment.furniture:
        face = TALL_FURNITURE_FACE if item.size[2] >= TALL_FURNITURE_HEIGHT else FURNITURE_FACE
        if item.legs is not None:  # an open underside: drawn light and hatched, its legs dark
            ax.add_patch(Polygon(item.corners(), closed=True, facecolor=LEGGED_FURNITURE_FACE, edgecolor=FURNITURE_EDGE, hatch="///", linewidth=0.8, zorder=3))
            for leg in item.floor_footprints(0.0):
                ax.add_patch(Polygon(leg, closed=True, facecolor=FURNITURE_EDGE, edgecolor="none", zorder=3))
        else:
            ax.add_patch(Polygon(item.corners(), closed=True, facecolor=face, edgecolor=FURNITURE_EDGE, linewidth=0.8, zorder=3))
        label = _short_name(item.name, room_names)
        ax.text(*item.center, label, ha="center", va="center", fontsize=5, color="#333333", zorder=4, parse_math=False)


def _draw_container_areas(apartment: Apartment, ax: Axes) -> None:
    for area in apartment.container_areas:
        ax.plot(*zip(area.start, area.end, strict=True), color=CONTAINER_AREA_COLOUR, linewidth=1.0, linestyle="--", zorder=2)


def _draw_overlay(overlay: Any, ax: Axes) -> list[Any]:
    """Containers, targets and start of one episode; returns legend handles for what was drawn."""
    handles: list[Any] = []
    containers = list(getattr(overlay, "containers", []) or [])
    for c in containers:
        ax.add_patch(Polygon(np.asarray(c.footprint), closed=True, facecolor=CONTAINER_FACE, edgecolor=CONTAINER_EDGE, linewidth=1.0, zorder=8))
        centre = np.asarray(c.footprint).mean(axis=0)
        ax.text(centre[0], centre[1], c.kind[:1].upper(), ha="center", va="center", fontsize=6, color="white", zorder=9)
    if containers:
        handles.append(Patch(facecolor=CONTAINER_FACE, edgecolor=CONTAINER_EDGE, label="container (C cabinet, D drawer)"))
    colours: dict[str, str] = {}
    for t in getattr(overlay, "targets", []) or []:
        colour = colours.setdefault(t.category, TARGET_COLOURS[len(colours) % len(TARGET_COLOURS)])
        face = "none" if t.hidden else colour
        ax.plot(t.position[0], t.position[1], marker="o", markersize=8, markerfacecolor=face, markeredgecolor=colour, markeredgewidth=2, zorder=10)
    for category, colour in colours.items():
        handles.append(Line2D([], [], marker="o", linestyle="none", color=colour, label=f"target: {category}"))
    if colours:
        handles.append(Line2D([], [], marker="o", linestyle="none", markerfacecolor="none", markeredgecolor="black", label="hidden (in a container)"))
    start = getattr(overlay, "start", None)
    if start is not None:
        x, y, yaw = start
        dx, dy = START_ARROW_LENGTH * math.cos(yaw), START_ARROW_LENGTH * math.sin(yaw)
        ax.add_patch(FancyArrow(x, y, dx, dy, width=0.08, head_width=0.3, head_length=0.25, length_includes_head=True, color=START_COLOUR, zorder=11))
        handles.append(Line2D([], [], marker=">", linestyle="none", color=START_COLOUR, label="robot start"))
    return handles


def _legend_handles(apartment: Apartment) -> list[Any]:
    handles: list[Any] = [
        Line2D([], [], color=WALL_COLOUR, linewidth=WALL_LINE_WIDTH, label="wall"),
        Line2D([], [], color=DOOR_COLOUR, linewidth=1.5, label="interior door (swing)"),
        Patch(facecolor=FURNITURE_FACE, edgecolor=FURNITURE_EDGE, label="furniture"),
        Patch(facecolor=TALL_FURNITURE_FACE, edgecolor=FURNITURE_EDGE, label=f"furniture ≥ {TALL_FURNITURE_HEIGHT} m (blocks sight)"),
        Line2D([], [], color=CONTAINER_AREA_COLOUR, linestyle="--", label="container area"),
    ]
    if apartment.openings:
        handles.insert(2, Line2D([], [], color=OPENING_COLOUR, linestyle=(0, (2, 2)), label="opening (no door)"))
    if any(f.legs is not None for f in apartment.furniture):
        handles.insert(-1, Patch(facecolor=LEGGED_FURNITURE_FACE, edgecolor=FURNITURE_EDGE, hatch="///", label="furniture on legs (open below)"))
    if any(d.locked for d in apartment.doors):
        handles.insert(2, Line2D([], [], color=LOCKED_COLOUR, linewidth=WALL_LINE_WIDTH * 0.8, marker="X", label="locked exterior door"))
    return handles


def draw_plan(apartment: Apartment, ax: Axes, overlay: Any = None) -> None:
    """Draw the plan (and an episode's overlay, if given) into ``ax``, with a legend."""
    _draw_rooms(apartment, ax)
    _draw_container_areas(apartment, ax)
    _draw_furniture(apartment, ax)
    _draw_walls(apartment, ax)
    for door in apartment.doors:
        _draw_door(door, ax)
    for opening in apartment.openings:
        ax.plot(*zip(opening.start, opening.end, strict=True), color=OPENING_COLOUR, linewidth=1.0, linestyle=(0, (2, 2)), zorder=6)
    handles = _legend_handles(apartment)
    if overlay is not None:
        handles += _draw_overlay(overlay, ax)
    (x0, y0), (x1, y1) = apartment.bounds
    pad = 0.6  # m of margin, room for the "locked" labels outside the outer wall
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)


def save_plan_png(apartment: Apartment, path: Path | str, overlay: Any = None, title: str | None = None) -> Path:
    """Draw the plan into a PNG file (folders created as needed) and return its path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    (x0, y0), (x1, y1) = apartment.bounds
    width = min(max(FIGURE_MIN_INCHES, (x1 - x0) * FIGURE_INCHES_PER_METRE), FIGURE_MAX_INCHES) + 3.0  # + the legend's column
    height = min(max(FIGURE_MIN_INCHES * 0.7, (y1 - y0) * FIGURE_INCHES_PER_METRE + 1.0), FIGURE_MAX_INCHES)
    fig, ax = plt.subplots(figsize=(width, height))
    try:
        draw_plan(apartment, ax, overlay)
        ax.set_title(title or f"{apartment.name} ({apartment.split}, {len(apartment.rooms)} rooms, {apartment.floor_area:.0f} m²)", parse_math=False)
        fig.tight_layout()
        fig.savefig(path, dpi=DPI)
    finally:
        plt.close(fig)
    return path
