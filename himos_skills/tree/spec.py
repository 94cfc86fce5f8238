"""The YAML tree format as data: every node kind, its keys, their types and defaults.

One table, read by two consumers: the loader validates a file against it and the JSON
Schema generator (:mod:`himos_skills.tree.schema`) writes it out, so the schema an editor
uses and the checks ``himos tree check`` runs cannot drift apart. The full reference with
examples is ``docs/trees.md``.

A node is a mapping with exactly one key, its kind::

    sequence:
      name: guarded
      children: [...]
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Literal, get_args

from pydantic import BaseModel, ConfigDict, Field

from himos_skills.mapping.config import Frames, MapConfig
from himos_skills.selectors.actions import ActionSet
from himos_skills.skills.context import Mode
from himos_skills.task.config import ACCOUNTINGS

REQUIRED: Any = object()  # sentinel: the key has no default

# what a key holds; the loader checks it and the schema generator writes it
ValueKind = Literal["string", "boolean", "integer", "mapping", "node", "nodes", "choice", "actions"]


@dataclass(frozen=True)
class Key:
    """One key of a node (or of the file's top level)."""

    name: str
    kind: ValueKind
    description: str
    default: Any = REQUIRED
    choices: tuple[str, ...] = ()  # for kind "choice"
    minimum: int | None = None  # for kind "integer"

    @property
    def required(self) -> bool:
        return self.default is REQUIRED


@dataclass(frozen=True)
class NodeKind:
    """A kind of node: its keys and what it becomes in py_trees."""

    name: str
    description: str
    keys: tuple[Key, ...]
    family: Literal["composite", "decorator", "leaf", "decision", "include"]

    def key(self, name: str) -> Key | None:
        return next((k for k in self.keys if k.name == name), None)


NAME = Key("name", "string", "node name, unique in the whole tree (default: kind or skill name + counter)", None)
CHILD = Key("child", "node", "the one decorated node")
CHILDREN = Key("children", "nodes", "the child nodes, ticked in order")
MEMORY = Key("memory", "boolean", "resume at the running child on the next tick (true) or restart from the first (false)", True)

# the four kinds of high-level action a selector node maps onto skills (ActionSet's fields)
ACTION_KINDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(ActionSet))
ACTION_ARGUMENTS: dict[str, tuple[str, ...]] = {
    "local_exploration": (),
    "frontier_exploration": (),
    "navigate": ("slot",),  # the selector calls these with the instance slot of the action
    "open": ("slot",),
}
MODES: tuple[str, ...] = get_args(Mode)
PARALLEL_POLICIES = ("success_on_all", "success_on_one")


def _decorator(name: str, description: str, *extra: Key) -> NodeKind:
    return NodeKind(name, description, (NAME, *extra, CHILD), "decorator")


NODE_KINDS: dict[str, NodeKind] = {
    kind.name: kind
    for kind in (
        NodeKind(
            "selector_node",
            "the HIMOS decision node: asks a selector backend for the next skill among the valid ones, runs it, repeats",
            (
                NAME,
                Key("backend", "string", "a registered selector name or module:Class"),
                Key("config", "mapping", "the backend's configuration keys", {}),
                Key("actions", "actions", "which skill serves each kind of high-level action; leave one out for the ablation"),
            ),
            "decision",
        ),
        NodeKind("sequence", "ticks its children in order until one does not succeed (py_trees Sequence)", (NAME, MEMORY, CHILDREN), "composite"),
        NodeKind("selector", "a fallback: ticks its children in order until one does not fail (py_trees Selector)", (NAME, MEMORY, CHILDREN), "composite"),
        NodeKind(
            "parallel",
            "ticks every child on every tick (py_trees Parallel)",
            (
                NAME,
                Key("policy", "choice", "success_on_all: succeed when all children did; success_on_one: when one did", "success_on_all", PARALLEL_POLICIES),
                Key("synchronise", "boolean", "success_on_all only: a child that succeeded is not ticked again", True),
                CHILDREN,
            ),
            "composite",
        ),
        _decorator("retry", "ticks its child again after a failure, up to num_failures failures", Key("num_failures", "integer", "failures allowed", minimum=1)),
        _decorator("repeat", "ticks its child again after a success, num_success times (-1: forever)", Key("num_success", "integer", "successes needed", minimum=-1)),
        _decorator("inverter", "swaps its child's success and failure"),
        _decorator("timeout", "fails (and stops its child) after its child ran this many low-level steps", Key("steps", "integer", "low-level steps (ticks)", minimum=1)),
        _decorator("failure_is_success", "turns its child's failure into success"),
        _decorator("success_is_failure", "turns its child's success into failure"),
        NodeKind(
            "skill",
            "runs one skill with fixed arguments: RUNNING while it steps, then SUCCESS or FAILURE",
            (
                NAME,
                Key("skill", "string", "a registered skill name or module:Class"),
                Key("config", "mapping", "the skill's configuration keys", {}),
                Key("args", "mapping", "the call arguments, bound against the skill's contract", {}),
            ),
            "leaf",
        ),
        NodeKind(
            "condition",
            "a contract condition as a check: SUCCESS if it holds now, else FAILURE (takes no step)",
            (NAME, Key("condition", "string", "a condition name (himos skills list shows them)"), Key("args", "mapping", "the condition's arguments (slot)", {})),
            "leaf",
        ),
        NodeKind("episode_done", "SUCCESS once every target is found, FAILURE when the episode is out of steps, else RUNNING", (NAME,), "leaf"),
        NodeKind(
            "include",
            "inlines the root of another tree file (path relative to this file); a string or {path, name}",
            (NAME, Key("path", "string", "the tree file, relative to the including file")),
            "include",
        ),
    )
}

class MapSettings(BaseModel):
    """The ``map:`` key of a tree file: the mapping numbers its episodes run with.

    Only what decides the task's outcome and may differ between studies is here; the map's
    geometry (resolutions, crop sizes) is the paper's and what the learned selectors were
    trained on, so it is not a tree's to change. Defaults are :class:`MapConfig`'s::

        map:
          target_seen_min_cells: 4   # ours until issue #18; default 21, the authors' (> 20)
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    target_seen_min_cells: int = Field(
        MapConfig().target_seen_min_cells, ge=1, description="mapped cells that make a free target seen (authors' code: more than 20; ours until issue #18: 4)"
    )
    contained_target_seen_min_cells: int = Field(
        MapConfig().contained_target_seen_min_cells, ge=1, description="mapped cells that make a target in an opened container seen (ours: 4)"
    )
    offer_locked_doors: bool = Field(
        MapConfig().offer_locked_doors,
        description="whether a locked (exterior) door is an instance a selector may try to open (ours) or drawn as a wall and never offered (the authors')",
    )
    frames: Frames = Field(
        MapConfig().frames,
        description="when the camera's frame is integrated: every_step (ours: every control tick, teleported waypoints included) or per_action "
        "(the authors': after each action; navigation draws only the trace on the way, an opening takes its frame when it is over)",
    )

    def map_config(self) -> MapConfig:
        return dataclasses.replace(MapConfig(), **self.model_dump())


TOP_LEVEL: tuple[Key, ...] = (
    Key("tree", "string", "the tree's name"),
    Key("mode", "choice", "eval (20 local steps per invocation, physical-ready) or train (4 local steps)", "eval", MODES),
    Key("blackboard", "mapping", "initial blackboard keys, in the tree's own namespace", {}),
    Key("map", "mapping", "the episodes' map settings: target_seen_min_cells, contained_target_seen_min_cells, offer_locked_doors, frames (docs/mapping.md)", {}),
    Key(
        "accounting",
        "choice",
        "how control ticks count against the 1000 steps: strict (every tick) or paper (the authors' evaluation: interaction ticks are not steps, "
        "driven navigation counts its waypoints; docs/task.md); himos eval --accounting overrides it",
        "strict",
        ACCOUNTINGS,
    ),
    Key("root", "node", "the root node (exactly one)"),
)
