"""Where selector backends, skills and conditions are found: built-ins, entry points, ``module:Class``.

Plug-ins register through the entry-point groups ``himos_skills.skills``,
``himos_skills.selectors`` and ``himos_skills.conditions`` (``name = "package.module:Object"``
in their pyproject), or a tree names a class directly as ``module:Class``. Nothing is ever
resolved with ``eval``.

A tree file is untrusted input (it may come from anyone), and importing a module runs its
code. So ``module:Class`` is resolved only inside *allowed* modules: ``himos_skills`` itself,
the top-level packages of installed plug-ins (those that declare an entry point in one of the
groups above: installing a package is the user's decision to trust it), and the prefixes the
user allows explicitly with ``himos --allow-module PREFIX`` or the environment variable
``HIMOS_ALLOWED_MODULES`` (comma-separated). ``this:Zen`` or
``tempfile:TemporaryDirectory`` in a tree is refused before anything is imported.
"""

from __future__ import annotations

import importlib
import os
import re
from functools import cache
from importlib.metadata import entry_points
from typing import Any

from himos_skills.errors import HimosError, UnknownNameError

SKILL_GROUP = "himos_skills.skills"
SELECTOR_GROUP = "himos_skills.selectors"
CONDITION_GROUP = "himos_skills.conditions"
PLUGIN_GROUPS = (SKILL_GROUP, SELECTOR_GROUP, CONDITION_GROUP)
ALLOWED_MODULES_VARIABLE = "HIMOS_ALLOWED_MODULES"  # read by spawned evaluation workers too
OWN_PACKAGE = "himos_skills"
_MODULE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*")
_ATTRIBUTE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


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


# ----------------------------------------------------------------- the allow-list
def allow_modules(prefixes: list[str] | tuple[str, ...]) -> None:
    """Allow ``module:Class`` names under these module prefixes for this process and the
    worker processes it starts (they inherit the environment variable)."""
    bad = [p for p in prefixes if not _MODULE.fullmatch(p)]
    if bad:
        raise HimosError(f"--allow-module: {', '.join(map(repr, bad))} is not a module name (expected dotted names like my_plugin or my_plugin.skills)")
    current = [p for p in os.environ.get(ALLOWED_MODULES_VARIABLE, "").split(",") if p.strip()]
    os.environ[ALLOWED_MODULES_VARIABLE] = ",".join(dict.fromkeys([*current, *prefixes]))


@cache
def _plugin_packages() -> frozenset[str]:
    """The top-level packages of installed plug-ins: where their entry points point."""
    return frozenset(ep.value.split(":")[0].split(".")[0].strip() for group in PLUGIN_GROUPS for ep in _plugins(group).values())


def allowed_prefixes() -> list[str]:
    """The module prefixes ``module:Class`` may name now, in the order they are reported."""
    explicit = [p.strip() for p in os.environ.get(ALLOWED_MODULES_VARIABLE, "").split(",") if p.strip()]
    return list(dict.fromkeys([OWN_PACKAGE, *sorted(_plugin_packages()), *explicit]))


def _is_allowed(module: str) -> bool:
    return any(module == prefix or module.startswith(prefix + ".") for prefix in allowed_prefixes())


def import_path(path: str) -> Any:
    """The class named by ``module:Class`` in an allowed module (imported, never evaluated).

    Refused before anything is imported: names that are not dotted identifiers (``..:X``,
    ``a b:C``), modules outside the allow-list; after the import: attributes that are not
    classes defined in an allowed module (a re-exported ``os`` or a function such as a
    command's ``main`` would otherwise run on instantiation).
    """
    if not isinstance(path, str):
        raise HimosError(f"expected a 'module:Class' string; got {path!r}")
    module_name, _, attribute = path.partition(":")
    if not module_name or not attribute:
        raise HimosError(f"'{path}' is not of the form module:Class")
    if module_name.startswith("."):
        raise HimosError(f"'{path}': relative module names are not allowed; write the full module path (package.module:Class)")
    if not _MODULE.fullmatch(module_name) or not _ATTRIBUTE.fullmatch(attribute):
        raise HimosError(f"'{path}' is not of the form module:Class (dotted Python identifiers, one class name)")
    if not _is_allowed(module_name):
        raise HimosError(
            f"'{path}': module '{module_name}' is not allowed; allowed: {', '.join(allowed_prefixes())}. "
            f"Install it as a plug-in (entry points), or allow it with `himos --allow-module {module_name.split('.')[0]} ...` "
            f"or {ALLOWED_MODULES_VARIABLE}={module_name.split('.')[0]}"
        )
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise HimosError(f"cannot import module '{module_name}' (from '{path}'): {exc}") from None
    try:
        obj = getattr(module, attribute)
    except AttributeError:
        raise HimosError(f"module '{module_name}' has no '{attribute}' (from '{path}')") from None
    if not isinstance(obj, type) or not _is_allowed(getattr(obj, "__module__", "") or ""):
        raise HimosError(f"'{path}' is not a class defined in an allowed module (got {type(obj).__name__} {obj!r:.60})")
    return obj


# ----------------------------------------------------------------- lookups
def _resolve(what: str, name: str, builtins: dict[str, type], group: str) -> type:
    if ":" in name:
        return import_path(name)
    if name in builtins:
        return builtins[name]
    plugins = _plugins(group)
    if name in plugins:
        return _load_entry_point(plugins[name], what)
    raise UnknownNameError(what, name, [*builtins, *plugins])


def _load_entry_point(ep: Any, what: str) -> Any:
    try:
        return ep.load()
    except Exception as exc:  # noqa: BLE001 - an installed plug-in may be broken in any way
        raise HimosError(f"the {what} plug-in '{ep.name}' ({ep.value}) cannot be loaded: {type(exc).__name__}: {exc}") from None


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
        found.setdefault(name, _load_entry_point(ep, "skill"))
    return found


def known_selectors() -> dict[str, type]:
    found = _builtin_selectors()
    for name, ep in _plugins(SELECTOR_GROUP).items():
        found.setdefault(name, _load_entry_point(ep, "selector"))
    return found


def plugin_conditions() -> dict[str, Any]:
    """Conditions registered by plug-ins (group ``himos_skills.conditions``), by entry-point
    name; each entry names a :class:`~himos_skills.skills.contract.Condition` instance."""
    from himos_skills.skills.contract import Condition

    found: dict[str, Any] = {}
    for name, ep in _plugins(CONDITION_GROUP).items():
        condition = _load_entry_point(ep, "condition")
        if not isinstance(condition, Condition):
            raise HimosError(f"the condition plug-in '{name}' ({ep.value}) is a {type(condition).__name__}, not a himos_skills Condition")
        found[name] = condition
    return found
