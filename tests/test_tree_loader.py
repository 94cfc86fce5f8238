"""Tree files: the shipped ones load, a selector swaps with one line, and every malformed file
is reported with its file, line and key, all problems at once, never a traceback."""

from __future__ import annotations

import json
import shutil
import textwrap
from pathlib import Path

import py_trees
import pytest
from py_trees.common import Status

from himos_skills.errors import InputFileError
from himos_skills.paths import TREES_DIR
from himos_skills.selectors.greedy import Greedy
from himos_skills.selectors.sgolam import SGoLAM
from himos_skills.tree.behaviours import ConditionLeaf, EpisodeDone, SelectorNode, SkillLeaf
from himos_skills.tree.decorators import StepTimeout
from himos_skills.tree.loader import load_tree, resolve_tree_path

SHIPPED = sorted(TREES_DIR.rglob("*.yaml"))

SELECTOR_NODE = """\
tree: t
root:
  selector_node:
    name: decide
    backend: greedy
    actions:
      local_exploration: {skill: local_exploration}
      frontier_exploration: {skill: frontier_exploration}
      navigate: {skill: navigate_to_instance}
      open: {skill: open_instance}
"""


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


def load_error(path: Path, **kwargs) -> InputFileError:
    with pytest.raises(InputFileError) as info:
        load_tree(path, **kwargs)
    return info.value


def assert_reported(error: InputFileError, file: Path, line: int, key: str, *words: str) -> str:
    """The error has a line naming this file, line and key, and saying these words."""
    for text in str(error).splitlines():
        if text.startswith(f"{file}:{line}:") and f"key '{key}'" in text:
            for word in words:
                assert word in text, f"'{word}' not in: {text}"
            return text
    raise AssertionError(f"no problem at {file}:{line} key '{key}' in:\n{error}")


# ----------------------------------------------------------------- shipped trees
@pytest.mark.parametrize("path", SHIPPED, ids=[str(p.relative_to(TREES_DIR)) for p in SHIPPED])
def test_every_shipped_tree_loads(path: Path) -> None:
    tree = load_tree(path)
    assert tree.source == path and tree.mode in ("eval", "train")
    assert any(isinstance(node, SelectorNode) for node in tree.root.iterate())


def test_shipped_trees_are_the_baselines_and_ablations() -> None:
    names = {p.stem for p in TREES_DIR.glob("*.yaml")}
    assert {"greedy", "sgolam", "greedy_no_frontier", "greedy_no_local", "greedy_geometric"} <= names
    no_frontier = load_tree(TREES_DIR / "greedy_no_frontier.yaml").root
    assert no_frontier.actions.frontier_exploration is None and no_frontier.actions.local_exploration is not None
    no_local = load_tree(TREES_DIR / "greedy_no_local.yaml").root
    assert no_local.actions.local_exploration is None and no_local.actions.frontier_exploration is not None
    geometric = load_tree(TREES_DIR / "greedy_geometric.yaml").root
    assert geometric.actions.frontier_exploration.config.strategy == "geometric_utility"
    assert isinstance(load_tree(TREES_DIR / "sgolam.yaml").root.backend, SGoLAM)


def test_every_shipped_tree_explores_frontiers_as_the_authors_code_does() -> None:
    """The largest cluster (issue #18), in the baselines and the learned selector's trees
    alike, so they compare with the same skills; only the ablation chooses otherwise."""
    checked = 0
    for path in sorted(TREES_DIR.glob("*.yaml")):  # the shipped trees; examples/ shows variations
        frontier = load_tree(path).root.actions.frontier_exploration
        if frontier is None:  # the no-frontier ablations
            continue
        expected = "geometric_utility" if path.stem == "greedy_geometric" else "largest"
        assert frontier.config.strategy == expected, path.name
        checked += 1
    assert checked >= 10


@pytest.mark.parametrize("name", ["greedy", "sgolam", "himos"])
def test_a_physical_tree_is_its_magic_tree_with_every_motion_physical(name: str) -> None:
    """trees/X_physical.yaml: the same selector; the base drives every path, the arm opens."""
    magic, physical = load_tree(TREES_DIR / f"{name}.yaml").root, load_tree(TREES_DIR / f"{name}_physical.yaml").root
    assert type(physical.backend) is type(magic.backend) and physical.backend.config == magic.backend.config
    actions = physical.actions
    assert actions.frontier_exploration.config.mode == "drive"
    assert actions.navigate.config.mode == "drive"
    assert actions.open.config.opening == "physical" and actions.open.config.navigation == "drive"
    assert magic.actions.open.config.opening == "magic" and magic.actions.navigate.config.mode == "teleport"
    assert load_tree(TREES_DIR / f"{name}_physical.yaml").accounting == "paper"  # the paper's test-time count


def test_shipped_tree_by_name() -> None:
    assert resolve_tree_path("greedy") == TREES_DIR / "greedy.yaml"
    assert resolve_tree_path("somewhere/else.yaml") == Path("somewhere/else.yaml")


def test_swapping_the_backend_is_one_line(tmp_path: Path) -> None:
    text = (TREES_DIR / "greedy.yaml").read_text()
    assert text.count("backend: greedy") == 1
    copy = write(tmp_path, "mine.yaml", text.replace("backend: greedy", "backend: sgolam"))
    root = load_tree(copy).root
    assert isinstance(root, SelectorNode) and isinstance(root.backend, SGoLAM)
    assert root.backend.config.retries == 2  # greedy's config key is one sgolam has too


def test_backend_override_and_dotted_overrides() -> None:
    path = TREES_DIR / "greedy.yaml"
    assert isinstance(load_tree(path, backend="sgolam").root.backend, SGoLAM)
    tree = load_tree(path, {"root.selector_node.backend": "sgolam", "root.selector_node.config": {"door_radius": 1.0}})
    assert tree.root.backend.config.door_radius == 1.0
    assert load_tree(path, {"root.selector_node.config.retries": 0}).root.backend.config.retries == 0
    # the backend override reaches selector nodes in included files too
    guarded = load_tree(TREES_DIR / "examples" / "guarded.yaml", backend="sgolam")
    assert [type(n.backend) for n in guarded.root.iterate() if isinstance(n, SelectorNode)] == [SGoLAM, SGoLAM]


def test_override_of_a_missing_path_is_reported() -> None:
    error = load_error(TREES_DIR / "greedy.yaml", overrides={"root.selector_node.backend.x": 1})
    assert "override 'root.selector_node.backend.x'" in str(error)


# ----------------------------------------------------------------- the format
def test_composites_decorators_and_leaves_build_real_py_trees(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        "all.yaml",
        """\
        tree: all
        mode: train
        blackboard: {note: hi}
        root:
          sequence:
            children:
              - selector:
                  memory: false
                  children:
                    - condition: {condition: instance_open, args: {slot: 2}}
                    - inverter: {child: {condition: {condition: frontier_exists}}}
              - parallel:
                  policy: success_on_one
                  children:
                    - episode_done:
                    - skill: {skill: navigate_to_instance, args: {slot: 3}, config: {mode: drive}}
              - retry: {num_failures: 3, child: {skill: {skill: local_exploration}}}
              - repeat: {num_success: 2, child: {failure_is_success: {child: {skill: {skill: frontier_exploration}}}}}
              - timeout: {name: budget, steps: 50, child: {success_is_failure: {child: {episode_done: {}}}}}
        """,
    )
    tree = load_tree(path)
    assert tree.mode == "train" and tree.blackboard == {"note": "hi"}
    root = tree.root
    assert isinstance(root, py_trees.composites.Sequence) and root.memory is True  # the default
    selector, parallel, retry, repeat, timeout = root.children
    assert isinstance(selector, py_trees.composites.Selector) and selector.memory is False
    assert isinstance(parallel.policy, py_trees.common.ParallelPolicy.SuccessOnOne)
    assert isinstance(retry, py_trees.decorators.Retry) and retry.num_failures == 3
    assert isinstance(repeat, py_trees.decorators.Repeat) and repeat.num_success == 2
    assert isinstance(timeout, StepTimeout) and timeout.steps == 50 and timeout.name == "budget"
    leaf = parallel.children[1]
    assert isinstance(leaf, SkillLeaf) and leaf.arguments == {"slot": 3} and leaf.skill.config.mode == "drive"
    assert isinstance(parallel.children[0], EpisodeDone)
    condition = selector.children[0]
    assert isinstance(condition, ConditionLeaf) and condition.condition.name == "instance_open"
    names = [n.name for n in root.iterate()]
    assert len(names) == len(set(names))
    assert "sequence_1" in names and "navigate_to_instance_1" in names and "instance_open_1" in names


def test_step_timeout_counts_ticks_and_stops_its_child() -> None:
    child = py_trees.behaviours.Running(name="forever")
    timeout = StepTimeout("t", child, steps=3)
    statuses = []
    for _ in range(3):
        timeout.tick_once()
        statuses.append(timeout.status)
    assert statuses == [Status.RUNNING, Status.RUNNING, Status.FAILURE]
    assert child.status == Status.INVALID
    timeout.tick_once()  # entered afresh: the count restarts
    assert timeout.status == Status.RUNNING and timeout.ticks == 1
    quick = StepTimeout("q", py_trees.behaviours.Success(name="done"), steps=1)
    quick.tick_once()
    assert quick.status == Status.SUCCESS


def test_include_inlines_the_root_and_may_rename_it(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    write(tmp_path / "sub", "inner.yaml", SELECTOR_NODE.replace("tree: t", "tree: inner\nblackboard: {a: 1, b: 1}"))
    outer = write(
        tmp_path,
        "outer.yaml",
        """\
        tree: outer
        blackboard: {b: 2}
        root:
          sequence:
            children:
              - include: sub/inner.yaml
              - include: {path: sub/inner.yaml, name: again}
        """,
    )
    tree = load_tree(outer)
    first, second = tree.root.children
    assert isinstance(first, SelectorNode) and first.name == "decide" and isinstance(first.backend, Greedy)
    assert second.name == "again" and first.seed_offset != second.seed_offset
    assert tree.blackboard == {"a": 1, "b": 2}  # the including file wins


def test_trees_in_one_process_have_their_own_blackboards(tmp_path: Path) -> None:
    one = write(tmp_path, "one.yaml", SELECTOR_NODE.replace("tree: t", "tree: same\nblackboard: {note: one}"))
    two = write(tmp_path, "two.yaml", SELECTOR_NODE.replace("tree: t", "tree: same\nblackboard: {note: two}"))
    a, b, a_again = load_tree(one), load_tree(two), load_tree(one)
    assert len({a.runtime.namespace, b.runtime.namespace, a_again.runtime.namespace}) == 3
    for tree in (a, b, a_again):
        tree.runtime.set_initial(tree.blackboard)
    assert a.runtime.blackboard.get("note") == "one" and b.runtime.blackboard.get("note") == "two"
    a.runtime.blackboard.set("note", "changed")
    assert b.runtime.blackboard.get("note") == "two" and a_again.runtime.blackboard.get("note") == "one"
    assert a.root is not a_again.root and a.root.actions.navigate is not a_again.root.actions.navigate


# ----------------------------------------------------------------- malformed files
def test_unknown_node_kind_lists_the_known_ones(tmp_path: Path) -> None:
    path = write(tmp_path, "bad.yaml", "tree: t\nroot:\n  sequence:\n    children:\n      - seqence: {children: []}\n")
    text = assert_reported(load_error(path), path, 5, "root.sequence.children.0.seqence", "unknown node kind 'seqence'")
    assert "sequence" in text and "selector_node" in text and "include" in text


def test_unknown_skill_and_selector_list_the_known_ones(tmp_path: Path) -> None:
    text = SELECTOR_NODE.replace("backend: greedy", "backend: gredy").replace("{skill: navigate_to_instance}", "{skill: navigate_to}")
    path = write(tmp_path, "bad.yaml", text)
    error = load_error(path)
    assert_reported(error, path, 5, "root.selector_node.backend", "unknown selector 'gredy'", "greedy", "sgolam")
    assert_reported(error, path, 9, "root.selector_node.actions.navigate.skill", "unknown skill 'navigate_to'", "navigate_to_instance")
    leaf = write(tmp_path, "leaf.yaml", "tree: t\nroot:\n  skill:\n    skill: nope\n")
    assert_reported(load_error(leaf), leaf, 4, "root.skill.skill", "unknown skill 'nope'", "open_instance")
    mod = write(tmp_path, "mod.yaml", "tree: t\nroot:\n  skill:\n    skill: himos_skills.no_such_module:Skill\n")
    assert_reported(load_error(mod), mod, 4, "root.skill.skill", "cannot import module 'himos_skills.no_such_module'")
    not_a_skill = write(tmp_path, "class.yaml", "tree: t\nroot:\n  skill:\n    skill: himos_skills.sim.apartment:Apartment\n")
    assert_reported(load_error(not_a_skill), not_a_skill, 4, "root.skill.skill", "not a Skill subclass")


def test_the_map_key_sets_the_seen_rule_and_the_default_is_the_authors(tmp_path: Path) -> None:
    from himos_skills.mapping.config import AUTHORS_TARGET_SEEN_MIN_CELLS, PREVIOUS_TARGET_SEEN_MIN_CELLS

    assert load_tree(write(tmp_path, "plain.yaml", SELECTOR_NODE)).map_config.target_seen_min_cells == AUTHORS_TARGET_SEEN_MIN_CELLS == 21
    old = load_tree(write(tmp_path, "old.yaml", SELECTOR_NODE + "map: {target_seen_min_cells: 4}\n"))
    assert old.map_config.target_seen_min_cells == PREVIOUS_TARGET_SEEN_MIN_CELLS
    assert old.map_config.contained_target_seen_min_cells == PREVIOUS_TARGET_SEEN_MIN_CELLS  # untouched keys keep their defaults
    # an included file's settings apply, the including file's win key by key
    write(tmp_path, "inner.yaml", SELECTOR_NODE + "map: {target_seen_min_cells: 8, contained_target_seen_min_cells: 2}\n")
    outer = load_tree(write(tmp_path, "outer.yaml", "tree: o\nmap:\n  target_seen_min_cells: 30\nroot:\n  include: inner.yaml\n"))
    assert (outer.map_config.target_seen_min_cells, outer.map_config.contained_target_seen_min_cells) == (30, 2)


def test_bad_map_settings_are_reported_at_their_line(tmp_path: Path) -> None:
    zero = write(tmp_path, "zero.yaml", "tree: t\nmap:\n  target_seen_min_cells: 0\n" + SELECTOR_NODE.split("\n", 1)[1])
    assert_reported(load_error(zero), zero, 3, "map.target_seen_min_cells", "greater than or equal to 1", "0")
    typo = write(tmp_path, "typo.yaml", "tree: t\nmap:\n  seen_cells: 4\n" + SELECTOR_NODE.split("\n", 1)[1])
    assert_reported(load_error(typo), typo, 3, "map.seen_cells", "not a configuration key", "target_seen_min_cells")
    words = write(tmp_path, "words.yaml", "tree: t\nmap:\n  target_seen_min_cells: many\n" + SELECTOR_NODE.split("\n", 1)[1])
    assert_reported(load_error(words), words, 3, "map.target_seen_min_cells", "valid integer", "many")
    scalar = write(tmp_path, "scalar.yaml", "tree: t\nmap: 4\n" + SELECTOR_NODE.split("\n", 1)[1])
    assert_reported(load_error(scalar), scalar, 2, "map", "must be a mapping")


def test_skill_config_keys_unknown_mistyped_and_missing(tmp_path: Path) -> None:
    text = SELECTOR_NODE.replace("{skill: frontier_exploration}", "{skill: frontier_exploration, strategy: farthest, max_step: 3}").replace(
        "{skill: open_instance}", "{skill: open_instance, steps: many}"
    )
    path = write(tmp_path, "bad.yaml", text)
    error = load_error(path)
    assert_reported(error, path, 8, "root.selector_node.actions.frontier_exploration.strategy", "'largest', 'nearest' or 'geometric_utility'", "farthest")
    assert_reported(error, path, 8, "root.selector_node.actions.frontier_exploration.max_step", "not a configuration key", "max_steps")
    assert_reported(error, path, 10, "root.selector_node.actions.open.steps", "valid integer", "many")
    leaf = write(tmp_path, "leaf.yaml", "tree: t\nroot:\n  skill:\n    skill: navigate_to_instance\n    config:\n      mode: fly\n    args: {slot: 1}\n")
    assert_reported(load_error(leaf), leaf, 6, "root.skill.config.mode", "'teleport' or 'drive'", "fly")
    backend = write(tmp_path, "backend.yaml", SELECTOR_NODE.replace("backend: greedy", "backend: greedy\n    config: {retries: -1, radius: 2}"))
    error = load_error(backend)
    assert_reported(error, backend, 6, "root.selector_node.config.retries", "greater than or equal to 0")
    assert_reported(error, backend, 6, "root.selector_node.config.radius", "not a configuration key of selector 'greedy'")


def test_missing_required_config_key_of_a_plugin_skill(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    write(
        tmp_path,
        "strict_plugin.py",
        """\
        from himos_skills.skills.skill import Skill, SkillConfig

        class Strict(Skill):
            name = "strict"
            class Config(SkillConfig):
                speed: float
        """,
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("HIMOS_ALLOWED_MODULES", "strict_plugin")  # a module of the user's own, allowed explicitly
    path = write(tmp_path, "bad.yaml", "tree: t\nroot:\n  skill:\n    skill: strict_plugin:Strict\n    config: {}\n")
    assert_reported(load_error(path), path, 5, "root.skill.config.speed", "is required by skill 'strict'", "float")
    good = write(tmp_path, "good.yaml", "tree: t\nroot:\n  skill:\n    skill: strict_plugin:Strict\n    config: {speed: 2}\n")
    assert load_tree(good).root.skill.config.speed == 2.0


def test_bad_arguments_are_checked_against_the_contract(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        "bad.yaml",
        """\
        tree: t
        root:
          sequence:
            children:
              - skill: {skill: navigate_to_instance, args: {slot: 12}}
              - skill: {skill: open_instance, args: {slot: two}}
              - skill: {skill: open_instance}
              - skill: {skill: local_exploration, args: {slot: 1}}
              - condition: {condition: instance_mapped}
        """,
    )
    error = load_error(path)
    assert_reported(error, path, 5, "root.sequence.children.0.skill.args.slot", "within [0, 9]", "12")
    assert_reported(error, path, 6, "root.sequence.children.1.skill.args.slot", "must be int", "two")
    assert_reported(error, path, 7, "root.sequence.children.2.skill.args.slot", "required argument of skill 'open_instance'")
    assert_reported(error, path, 8, "root.sequence.children.3.skill.args.slot", "not an argument of skill 'local_exploration'")
    assert_reported(error, path, 9, "root.sequence.children.4.condition.args.slot", "required argument of condition 'instance_mapped'")
    assert len(error.problems) == 5  # all of them, not just the first


def test_unknown_condition(tmp_path: Path) -> None:
    path = write(tmp_path, "bad.yaml", "tree: t\nroot:\n  condition:\n    condition: door_open\n")
    assert_reported(load_error(path), path, 4, "root.condition.condition", "unknown condition 'door_open'", "instance_open", "frontier_exists")


def test_missing_child_and_children(tmp_path: Path) -> None:
    path = write(tmp_path, "bad.yaml", "tree: t\nroot:\n  sequence:\n    children:\n      - retry: {num_failures: 2}\n      - selector: {name: empty}\n      - parallel: {children: []}\n")
    error = load_error(path)
    assert_reported(error, path, 5, "root.sequence.children.0.retry.child", "is required")
    assert_reported(error, path, 6, "root.sequence.children.1.selector.children", "is required")
    assert_reported(error, path, 7, "root.sequence.children.2.parallel.children", "at least one child")


def test_node_shape_and_key_types(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        "bad.yaml",
        """\
        tree: t
        root:
          sequence:
            memory: yes please
            colour: red
            children:
              - {inverter: {child: {episode_done: {}}}, retry: {num_failures: 1}}
              - timeout: {steps: 0, child: {episode_done: {}}}
              - just a string
        """,
    )
    error = load_error(path)
    assert_reported(error, path, 4, "root.sequence.memory", "true or false")
    assert_reported(error, path, 5, "root.sequence.colour", "not a key of a sequence node", "memory, children")
    assert_reported(error, path, 7, "root.sequence.children.0", "exactly one key")
    assert_reported(error, path, 8, "root.sequence.children.1.timeout.steps", "at least 1")
    assert_reported(error, path, 9, "root.sequence.children.2", "must be a node")
    top = write(tmp_path, "top.yaml", "name: t\nroot:\n  episode_done:\n")
    error = load_error(top)
    assert_reported(error, top, 1, "name", "not a key of a tree file")
    assert "key 'tree' is required" in str(error)


def test_selector_node_without_actions_and_with_an_unknown_action(tmp_path: Path) -> None:
    path = write(tmp_path, "none.yaml", "tree: t\nroot:\n  selector_node:\n    backend: greedy\n    actions:\n      navigate: ~\n")
    assert_reported(load_error(path), path, 5, "root.selector_node.actions", "at least one action", "local_exploration")
    other = write(tmp_path, "other.yaml", SELECTOR_NODE.replace("      open:", "      close: {skill: open_instance}\n      open:"))
    assert_reported(load_error(other), other, 10, "root.selector_node.actions.close", "not a kind of high-level action", "navigate, open")
    wrong = write(tmp_path, "wrong.yaml", SELECTOR_NODE.replace("navigate: {skill: navigate_to_instance}", "navigate: {skill: local_exploration}"))
    assert_reported(load_error(wrong), wrong, 9, "root.selector_node.actions.navigate", "cannot serve 'navigate'", "slot")


def test_bad_include_path_shows_the_resolved_path(tmp_path: Path) -> None:
    path = write(tmp_path, "outer.yaml", "tree: t\nroot:\n  include: parts/missing.yaml\n")
    text = assert_reported(load_error(path), path, 3, "root.include", "file not found")
    assert str((tmp_path / "parts" / "missing.yaml").resolve()) in text


def test_include_cycle_shows_the_chain(tmp_path: Path) -> None:
    a = write(tmp_path, "a.yaml", "tree: a\nroot:\n  include: b.yaml\n")
    b = write(tmp_path, "b.yaml", "tree: b\nroot:\n  sequence:\n    children:\n      - include: {path: a.yaml}\n")
    text = assert_reported(load_error(a), b, 5, "root.sequence.children.0.include.path", "include cycle")
    assert text.index("a.yaml ->") < text.index("b.yaml ->") < text.rindex("a.yaml")
    self_loop = write(tmp_path, "self.yaml", "tree: s\nroot:\n  include: self.yaml\n")
    assert "include cycle" in str(load_error(self_loop))


def test_errors_in_an_included_file_name_that_file(tmp_path: Path) -> None:
    inner = write(tmp_path, "inner.yaml", SELECTOR_NODE.replace("{skill: open_instance}", "{skill: open_instance, opening: telekinesis}"))
    outer = write(tmp_path, "outer.yaml", "tree: outer\nroot:\n  sequence:\n    children:\n      - include: inner.yaml\n      - bogus: {}\n")
    error = load_error(outer)
    assert_reported(error, inner, 10, "root.selector_node.actions.open.opening", "'magic'", "telekinesis")
    assert_reported(error, outer, 6, "root.sequence.children.1.bogus", "unknown node kind")
    broken = write(tmp_path, "broken.yaml", "tree: [unclosed\n")
    user = write(tmp_path, "user.yaml", "tree: u\nroot:\n  include: broken.yaml\n")
    assert f"{broken}:" in str(load_error(user)) and "not valid YAML" in str(load_error(user))


def test_duplicate_names_across_included_files(tmp_path: Path) -> None:
    write(tmp_path, "inner.yaml", SELECTOR_NODE)
    path = write(tmp_path, "outer.yaml", "tree: o\nroot:\n  sequence:\n    name: decide\n    children:\n      - include: inner.yaml\n      - episode_done: {name: decide}\n")
    error = load_error(path)
    assert_reported(error, tmp_path / "inner.yaml", 4, "root.selector_node.name", "'decide' is already used", f"{path}:4")
    assert_reported(error, path, 7, "root.sequence.children.1.episode_done.name", "'decide' is already used")
    renamed = write(tmp_path, "renamed.yaml", "tree: o\nroot:\n  sequence:\n    name: decide\n    children:\n      - include: {path: inner.yaml, name: inner_decide}\n")
    assert {n.name for n in load_tree(renamed).root.iterate()} == {"decide", "inner_decide"}


def test_a_copied_shipped_tree_still_resolves_its_includes(tmp_path: Path) -> None:
    (tmp_path / "examples").mkdir()
    for name in ("greedy.yaml", "sgolam.yaml"):
        shutil.copy(TREES_DIR / name, tmp_path / name)
    shutil.copy(TREES_DIR / "examples" / "guarded.yaml", tmp_path / "examples" / "guarded.yaml")
    assert load_tree(tmp_path / "examples" / "guarded.yaml").name == "guarded"


@pytest.mark.parametrize("ablation,action", [("no_frontier", "frontier_exploration"), ("no_local", "local_exploration")])
def test_a_himos_ablation_tree_is_the_himos_tree_less_one_action_with_its_own_selector(ablation: str, action: str) -> None:
    """trees/himos_no_X.yaml: the action left out, the other skills as in himos.yaml, and the
    policy the one trained for that ablation (its card says so)."""
    himos, ablated = load_tree(TREES_DIR / "himos.yaml").root, load_tree(TREES_DIR / f"himos_{ablation}.yaml").root
    assert getattr(ablated.actions, action) is None and getattr(himos.actions, action) is not None
    for name in ("local_exploration", "frontier_exploration", "navigate", "open"):
        if name != action:
            assert getattr(ablated.actions, name).config == getattr(himos.actions, name).config, name
    assert type(ablated.backend) is type(himos.backend)
    assert ablated.backend.config.model_copy(update={"policy": himos.backend.config.policy}) == himos.backend.config
    card = json.loads((Path(ablated.backend.path).parent / "card.json").read_text())
    assert card["config"]["ablation"][ablation] is True


def test_the_himos_no_masking_tree_is_the_himos_tree_offering_every_action() -> None:
    """trees/himos_no_masking.yaml: the same skills, the backend unmasked and sampling, and the
    policy the one trained without masking (its card says so)."""
    himos, ablated = load_tree(TREES_DIR / "himos.yaml").root, load_tree(TREES_DIR / "himos_no_masking.yaml").root
    for name in ("local_exploration", "frontier_exploration", "navigate", "open"):
        assert getattr(ablated.actions, name).config == getattr(himos.actions, name).config, name
    assert himos.backend.config.masking is True and ablated.backend.config.masking is False
    assert ablated.backend.chooses_invalid and not himos.backend.chooses_invalid
    assert not ablated.backend.config.deterministic  # argmax cycles through invalid choices (docs/results.md)
    same = {"policy": himos.backend.config.policy, "masking": True, "deterministic": True}
    assert ablated.backend.config.model_copy(update=same) == himos.backend.config
    card = json.loads((Path(ablated.backend.path).parent / "card.json").read_text())
    assert card["config"]["ablation"]["masking"] is False


def test_the_himos_tree_runs_the_dagger_selector() -> None:
    """trees/himos.yaml (the main job's): the selector trained with instance features,
    SGoLAM+'s mask and two DAgger rounds (its card says so), given the features; chosen on
    the validation split."""
    himos = load_tree(TREES_DIR / "himos.yaml").root
    assert himos.backend.observation.instance_features
    config = json.loads((Path(himos.backend.path).parent / "card.json").read_text())["config"]
    assert config["env"]["instance_features"] is True and config["imitation"]["teacher_mask"] is True
    assert config["imitation"]["teacher"] == "sgolam" and config["imitation"]["dagger_rounds"] == 2


@pytest.mark.parametrize(
    "variant,features,teacher,dagger_rounds", [("himos_greedy_warm", False, "greedy", 0), ("himos_features", True, "sgolam", 0)]
)
def test_a_himos_variant_tree_is_the_himos_tree_with_another_selector(variant: str, features: bool, teacher: str, dagger_rounds: int) -> None:
    """trees/himos_greedy_warm.yaml and trees/himos_features.yaml: the same skills and backend
    settings as trees/himos.yaml, another trained selector (its card says which)."""
    himos, other = load_tree(TREES_DIR / "himos.yaml").root, load_tree(TREES_DIR / f"{variant}.yaml").root
    for name in ("local_exploration", "frontier_exploration", "navigate", "open"):
        assert getattr(other.actions, name).config == getattr(himos.actions, name).config, name
    assert other.backend.config.model_copy(update={"policy": himos.backend.config.policy}) == himos.backend.config
    assert other.backend.path != himos.backend.path
    assert other.backend.observation.instance_features is features
    imitation = json.loads((Path(other.backend.path).parent / "card.json").read_text())["config"]["imitation"]
    assert imitation["teacher"] == teacher and imitation.get("dagger_rounds", 0) == dagger_rounds


def test_the_himos_learned_local_tree_is_the_himos_tree_with_the_shipped_local_policy() -> None:
    """trees/himos_learned_local.yaml: the main tree's selector and skills, but the local
    exploration skill runs the learned policy of policies/local_exploration/ (which loads)."""
    himos, other = load_tree(TREES_DIR / "himos.yaml").root, load_tree(TREES_DIR / "himos_learned_local.yaml").root
    assert other.backend.config == himos.backend.config
    for name in ("frontier_exploration", "navigate", "open"):
        assert getattr(other.actions, name).config == getattr(himos.actions, name).config, name
    local = other.actions.local_exploration.config
    assert local.policy == "policies/local_exploration/policy.zip" and local.policy != himos.actions.local_exploration.config.policy
    assert local.model_copy(update={"policy": himos.actions.local_exploration.config.policy}) == himos.actions.local_exploration.config
