"""The paper's evaluation protocol: which episodes, run where, written so a killed run resumes.

A plan names every episode up front (split x k x apartment x seed x episode index), so the
set of episodes never depends on how many workers ran or how often a run was interrupted.
Each finished episode is one JSON line in ``episodes.jsonl``, flushed and fsynced before the
next one is written: a kill loses at most the episodes still running, and the next run
skips every key already in the file. ``plan.json`` pins the settings, so results made
under one plan are never mixed with another's.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Literal

from himos_skills.errors import HimosError
from himos_skills.evaluation.episode import EpisodeSpec, WorldCache, run_episode
from himos_skills.evaluation.summary import EPISODES_FILE, PAPER_KS, SPLIT_ORDER, Summary, read_episodes, summarize
from himos_skills.sim.apartment import SPLITS, list_apartments
from himos_skills.tree.skill_tree import SkillTree

EPISODES_PER_APARTMENT = 25  # per apartment per k (paper Sec. V)
TRAINING_SEEDS: tuple[int, ...] = (0, 1, 2)  # the paper averages over 3 training seeds
PLAN_FILE = "plan.json"
LOCK_FILE = ".lock"
PLAN_FORMAT = 1  # bump when plan.json's meaning changes
RAY_PIN = "ray==2.60.0"
Backend = Literal["processes", "ray"]
TreeFactory = Callable[[], SkillTree]


def scene_split(scene: str) -> str:
    """The split a shipped apartment belongs to, from its name (``seen_03`` -> ``seen``)."""
    stem = Path(scene).stem
    for split in SPLITS:
        if stem.startswith(f"{split}_"):
            return split
    return "custom"


def _tree_digest(tree: str) -> str | None:
    """The tree file's sha256: a resumed run must use the very same tree, wherever it lies."""
    path = Path(tree)
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None


@dataclass(frozen=True)
class EvaluationPlan:
    """Every setting that decides which episodes an evaluation runs.

    ``seeds`` are the paper's training seeds: for a learned tree, one checkpoint per seed
    would be evaluated; for rule-based trees they are repetitions with other layouts (the
    seed enters each episode's layout seed). ``scenes`` overrides the shipped apartments of
    each split; a scene's split comes from its name.
    """

    tree: str
    splits: tuple[str, ...] = SPLIT_ORDER
    ks: tuple[int, ...] = PAPER_KS
    episodes: int = EPISODES_PER_APARTMENT
    seeds: tuple[int, ...] = TRAINING_SEEDS
    robot: str = "tiago"
    scenes: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        problems = []
        unknown = [s for s in self.splits if s not in SPLITS]
        if unknown or not self.splits:
            problems.append(f"splits must be among {', '.join(SPLITS)} (got {', '.join(self.splits) or 'none'})")
        bad_k = [k for k in self.ks if k not in PAPER_KS]
        if bad_k or not self.ks:
            problems.append(f"k must be in 1..{PAPER_KS[-1]} (got {', '.join(map(str, self.ks)) or 'none'})")
        if self.episodes < 1:
            problems.append(f"episodes per apartment must be at least 1 (got {self.episodes})")
        if not self.seeds:
            problems.append("at least one seed is needed")
        if self.scenes is not None:
            stray = [s for s in self.scenes if scene_split(s) not in self.splits]
            if stray:
                problems.append(f"scenes {', '.join(stray)} belong to no evaluated split ({', '.join(self.splits)}); shipped names start with seen_, unseen_ or validation_")
        if problems:
            raise HimosError("evaluation plan: " + "; ".join(problems))

    def scenes_of(self, split: str) -> list[str]:
        if self.scenes is not None:
            return [s for s in self.scenes if scene_split(s) == split]
        return list_apartments(split=split)

    def specs(self) -> list[EpisodeSpec]:
        """Every episode, scene-major: a worker then mostly needs one world at a time."""
        return [
            EpisodeSpec(self.tree, split, scene, k, episode, seed, self.robot)
            for split in self.splits
            for scene in self.scenes_of(split)
            for k in self.ks
            for seed in self.seeds
            for episode in range(self.episodes)
        ]

    def to_json(self) -> dict[str, Any]:
        return {
            "format": PLAN_FORMAT,
            "tree": self.tree,
            "tree_sha256": _tree_digest(self.tree),
            "splits": list(self.splits),
            "ks": list(self.ks),
            "episodes": self.episodes,
            "seeds": list(self.seeds),
            "robot": self.robot,
            "scenes": {split: self.scenes_of(split) for split in self.splits},
        }

    @staticmethod
    def differences(saved: dict[str, Any], current: dict[str, Any]) -> list[str]:
        """What differs between two plan.json documents, in words (empty if they agree).

        The tree is compared by name and content, not by its absolute path, so an
        evaluation folder survives moving the checkout.
        """
        out = []
        if Path(saved.get("tree", "")).name != Path(current["tree"]).name:
            out.append(f"tree: {saved.get('tree')} -> {current['tree']}")
        elif saved.get("tree_sha256") != current["tree_sha256"]:
            out.append(f"tree: the content of {current['tree']} changed since the folder was started")
        for key in ("format", "splits", "ks", "episodes", "seeds", "robot", "scenes"):
            if saved.get(key) != current[key]:
                out.append(f"{key}: {saved.get(key)} -> {current[key]}")
        return out


# --------------------------------------------------------------------------- workers
@dataclass
class _Worker:
    """What one process keeps across its episodes: the loaded tree and its worlds."""

    tree: SkillTree
    worlds: WorldCache = field(default_factory=WorldCache)
    scene: str | None = None

    def run(self, spec: EpisodeSpec) -> dict[str, Any]:
        if self.scene is not None and spec.scene != self.scene:
            self.worlds.close()  # plans are scene-major: holding one world at a time bounds memory
        self.scene = spec.scene
        return run_episode(spec, tree=self.tree, worlds=self.worlds).to_json()


_WORKER: _Worker | None = None
_WORKER_SOURCE: tuple[str, TreeFactory | None] | None = None


def _build_tree(tree: str, factory: TreeFactory | None) -> SkillTree:
    if factory is not None:
        return factory()
    from himos_skills.tree.loader import load_tree

    return load_tree(Path(tree))


def _init_worker(tree: str, factory: TreeFactory | None) -> None:
    """Process-pool initializer: load the tree once per process, not once per episode."""
    global _WORKER, _WORKER_SOURCE
    _WORKER = _Worker(_build_tree(tree, factory))
    _WORKER_SOURCE = (tree, factory)


def _episode_task(spec: EpisodeSpec, factory: TreeFactory | None = None) -> dict[str, Any]:
    """The one episode function every backend runs; builds the worker lazily (Ray has no initializer)."""
    if _WORKER is None or _WORKER_SOURCE != (spec.tree, factory):
        _init_worker(spec.tree, factory)
    assert _WORKER is not None
    return _WORKER.run(spec)


def _run_inline(specs: Sequence[EpisodeSpec], plan: EvaluationPlan, factory: TreeFactory | None) -> Iterator[dict[str, Any]]:
    worker = _Worker(_build_tree(plan.tree, factory))
    try:
        for spec in specs:
            yield worker.run(spec)
    finally:
        worker.worlds.close()


def _run_processes(specs: Sequence[EpisodeSpec], plan: EvaluationPlan, workers: int, factory: TreeFactory | None) -> Iterator[dict[str, Any]]:
    """Results in completion order from a spawn-context pool (fork would share PyBullet/torch state)."""
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_init_worker, initargs=(plan.tree, factory)) as pool:
        pending: dict[Future, EpisodeSpec] = {pool.submit(_episode_task, spec, factory): spec for spec in specs}
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    spec = pending.pop(future)
                    try:
                        yield future.result()
                    except HimosError:
                        raise
                    except Exception as exc:
                        raise HimosError(f"episode {spec.key} failed in a worker: {type(exc).__name__}: {exc}") from exc
        finally:
            for future in pending:
                future.cancel()


def _import_ray() -> Any:
    try:
        import ray
    except ImportError as exc:
        raise HimosError(f"the ray backend needs Ray, an optional dependency: pip install {RAY_PIN}") from exc
    return ray


def _run_ray(specs: Sequence[EpisodeSpec], workers: int, factory: TreeFactory | None) -> Iterator[dict[str, Any]]:
    """The same episode function as Ray tasks; Ray reuses worker processes, so each keeps its tree."""
    ray = _import_ray()
    if not ray.is_initialized():
        ray.init(num_cpus=workers, include_dashboard=False)
    task = ray.remote(num_cpus=1)(_episode_task)
    pending = {task.remote(spec, factory): spec for spec in specs}
    try:
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                spec = pending.pop(ref)
                try:
                    yield ray.get(ref)
                except Exception as exc:
                    raise HimosError(f"episode {spec.key} failed in a Ray task: {exc}") from exc
    finally:
        for ref in pending:
            ray.cancel(ref)


# --------------------------------------------------------------------------- the folder
@contextlib.contextmanager
def _locked(out_dir: Path) -> Iterator[None]:
    """One evaluation per folder at a time: two writers would run the same episodes twice."""
    with open(out_dir / LOCK_FILE, "w") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError as exc:
            raise HimosError(f"{out_dir} is being written by another himos eval; wait for it or use another --out") from exc
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _check_plan(out_dir: Path, plan: EvaluationPlan) -> None:
    current = plan.to_json()
    path = out_dir / PLAN_FILE
    if path.exists():
        saved = json.loads(path.read_text())
        differences = EvaluationPlan.differences(saved, current)
        if differences:
            raise HimosError(f"{out_dir} holds an evaluation with another plan; not resuming into it. Differences: " + "; ".join(differences) + ". Use another --out or delete the folder.")
        return
    if (out_dir / EPISODES_FILE).exists():
        raise HimosError(f"{out_dir} has {EPISODES_FILE} but no {PLAN_FILE}; cannot tell which plan made it")
    path.write_text(json.dumps(current, indent=2) + "\n")


def _load_finished(out_dir: Path, plan_keys: set[str]) -> dict[str, dict[str, Any]]:
    """The finished episodes by key; rewrites the file if its last line was cut off or keys repeat."""
    path = out_dir / EPISODES_FILE
    records, truncated = read_episodes(path)
    finished: dict[str, dict[str, Any]] = {}
    for record in records:
        if record["key"] not in plan_keys:
            raise HimosError(f"{path}: episode {record['key']} is not in this folder's plan")
        finished.setdefault(record["key"], record)
    if truncated or len(finished) != len(records):
        temporary = path.with_suffix(".jsonl.tmp")
        with open(temporary, "w") as handle:
            for record in finished.values():
                handle.write(json.dumps(record) + "\n")
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    return finished


def _append(handle: IO[str], record: dict[str, Any]) -> None:
    handle.write(json.dumps(record) + "\n")
    handle.flush()
    os.fsync(handle.fileno())


def evaluate(
    plan: EvaluationPlan,
    out_dir: Path,
    workers: int = 1,
    backend: Backend = "processes",
    progress: bool = True,
    tree_factory: TreeFactory | None = None,
) -> Summary:
    """Run the plan's missing episodes into ``out_dir`` and return (and write) the summary.

    ``workers=1`` with the process backend runs in this process (simplest to debug).
    ``tree_factory`` builds the tree instead of loading ``plan.tree`` (it must be a
    module-level function so that spawned workers can import it).
    """
    if workers < 1:
        raise HimosError(f"workers must be at least 1 (got {workers})")
    if backend not in ("processes", "ray"):
        raise HimosError(f"unknown backend '{backend}'; known: processes, ray")
    if backend == "ray":
        _import_ray()  # fail before touching the folder
    if tree_factory is None and not Path(plan.tree).is_file():
        raise HimosError(f"tree file {plan.tree} does not exist")
    out_dir.mkdir(parents=True, exist_ok=True)
    specs = plan.specs()
    with _locked(out_dir):
        _check_plan(out_dir, plan)
        finished = _load_finished(out_dir, {s.key for s in specs})
        todo = [s for s in specs if s.key not in finished]
        if todo:
            if backend == "ray":
                results = _run_ray(todo, workers, tree_factory)
            elif workers == 1:
                results = _run_inline(todo, plan, tree_factory)
            else:
                results = _run_processes(todo, plan, min(workers, len(todo)), tree_factory)
            from tqdm import tqdm

            bar = tqdm(total=len(specs), initial=len(specs) - len(todo), desc=f"eval {Path(plan.tree).stem}", unit="ep", disable=not progress)
            successes = sum(bool(r["success"]) for r in finished.values())
            with open(out_dir / EPISODES_FILE, "a") as handle:
                for record in results:
                    _append(handle, record)
                    finished[record["key"]] = record
                    successes += bool(record["success"])
                    bar.update()
                    bar.set_postfix(success=f"{successes / len(finished):.0%}")
            bar.close()
        ordered = [finished[s.key] for s in specs if s.key in finished]
        summary = summarize(ordered, Path(plan.tree).stem)
        summary.write(out_dir)
    return summary
