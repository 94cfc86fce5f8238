"""Where selector backends and skills are found: built-ins, entry points, ``module:Class``.

Plug-ins register through the entry-point groups ``himos_skills.skills`` and
``himos_skills.selectors`` (``name = "package.module:Class"`` in their pyproject), or a tree
names a class directly as ``module:Class``. Nothing is ever resolved with ``eval``.
"""

from __future__ import annotations

import importlib
from functools import cache
from importlib.metadata import entry_points
from typing import Any

from himos_skills.errors import HimosError, UnknownNameError

SKILL_GROUP = "himos_skills.skills"
SELECTOR_GROUP = "himos_skills.selectors"


def _builtin_skills() -> dict[str, type]:
    from himos_skills.skills.builtin import BUILTIN_SKILLS

    return dict(BUILTIN_SKILLS)


def _builtin_selectors() -> dict[str, type]:
    from himos_skills.selectors.greedy import Greedy
    from himos_skills.selectors.sgolam import SGoLAM

    found: dict[str, type] = {Greedy.name: Greedy, SGoLAM.name: SGoLAM}
    try:  # the learned selector needs the trained policy's machinery
        from himos_skills.selectors.learned import LearnedSelector

        found[LearnedSelector.name] = LearnedSelector
    except ImportError:
        pass
    return found


@cache
def _plugins(group: str) -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group=group)}


def import_path(path: str) -> Any:
    """The object named by ``module:Attribute`` (imported, never evaluated)."""
    module_name, _, attribute = path.partition(":")
    if not module_name or not attribute:
        raise HimosError(f"'{path}' is not of the form module:Class")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise HimosError(f"cannot import module '{module_name}' (from '{path}'): {exc}") from None
    try:
        return getattr(module, attribute)
    except AttributeError:
        raise HimosError(f"module '{module_name}' has no '{attribute}' (from '{path}')") from None


def _resolve(what: str, name: str, builtins: dict[str, type], group: str) -> type:
    if ":" in name:
        return import_path(name)
    if name in builtins:
        return builtins[name]
    plugins = _plugins(group)
    if name in plugins:
        return plugins[name].load()
    raise UnknownNameError(what, name, [*builtins, *plugins])


def skill_class(name: str) -> type:
    """A skill class by registered name or ``module:Class``; unknown names list the known ones."""
    return _resolve("skill", name, _builtin_skills(), SKILL_GROUP)


def selector_class(name: str) -> type:
    """A selector backend class by registered name or ``module:Class``."""
    return _resolve("selector", name, _builtin_selectors(), SELECTOR_GROUP)


def known_skills() -> dict[str, type]:
    """Every registered skill: built-ins and entry-point plug-ins (loaded)."""
    found = _builtin_skills()
    for name, ep in _plugins(SKILL_GROUP).items():
        found.setdefault(name, ep.load())
    return found


def known_selectors() -> dict[str, type]:
    found = _builtin_selectors()
    for name, ep in _plugins(SELECTOR_GROUP).items():
        found.setdefault(name, ep.load())
    return found
