"""The paper's evaluation protocol: which episodes, run where, written so a killed run resumes.

A plan names every episode up front (split x apartment x k x seed x episode index), so the
set of episodes never depends on how many workers ran or how often a run was interrupted.
Each finished episode is one JSON line in ``episodes.jsonl``, flushed and fsynced before the
next one is written: a kill loses at most the episodes still running, and the next run
skips every key already in the file (repairing what a kill or an editor can leave: a cut
last line, a last line without its newline). ``plan.json`` pins the settings and the
apartments' contents, so results made under one plan are never mixed with another's.
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import hashlib
import json
import logging
import multiprocessing
import multiprocessing.connection
import os
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Literal

from himos_skills.errors import HimosError
from himos_skills.io.output_folder import prepare_output_folder
from himos_skills.evaluation.episode import EpisodeSpec, Scene, WorldCache, resolve_scene, run_episode
from himos_skills.evaluation.episode import scene_split as scene_split  # re-exported: where callers looked for it
from himos_skills.evaluation.protocols import PAPER_EPISODES, PAPER_SEEDS
from himos_skills.evaluation.summary import EPISODES_FILE, PAPER_KS, SPLIT_ORDER, Summary, read_episodes, summarize
from himos_skills.sim.apartment import CUSTOM_SPLIT, SPLITS, list_apartments
from himos_skills.sim.episode import LAYOUT_VERSION
from himos_skills.task.config import ACCOUNTINGS, Accounting
from himos_skills.tree.skill_tree import SkillTree

log = logging.getLogger(__name__)

# The most episodes one plan may hold: 15 times the full protocol (6750), over a day of one
# core at 1-15 s an episode. The plan lists every episode up front, so a typo like
# --episodes 1000000000 must be refused before it is built, not die building it.
MAX_PLAN_EPISODES = 100_000
PLAN_FILE = "plan.json"
LOCK_FILE = ".lock"
# bump when plan.json's meaning changes. 2: layout seeds come from the apartments' content,
# not their names (format 1 folders hold other layouts), and the contents are pinned
PLAN_FORMAT = 2
PLAN_SPLITS: tuple[str, ...] = (*SPLITS, CUSTOM_SPLIT)  # "custom": files that declare no split
RAY_PIN = "ray==2.60.0"
POOL_STOP_TIMEOUT_S = 10.0  # seconds to wait for a terminated worker process to exit
Backend = Literal["processes", "ray"]
TreeFactory = Callable[[], SkillTree]


def _tree_digest(tree: str) -> str | None:
    """The tree file's sha256: a resumed run must use the very same tree, wherever it lies."""
    path = Path(tree)
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None


def _repeated(values: Sequence[Any]) -> list[Any]:
    return sorted({v for v in values if list(values).count(v) > 1}, key=str)


@dataclass(frozen=True)
class EvaluationPlan:
    """Every setting that decides which episodes an evaluation runs.

    The defaults are the paper's protocol (:mod:`himos_skills.evaluation.protocols`).
    ``seeds`` are evaluation seeds, by default the authors' 22, 42 and 64: each enters every
    episode's layout seed, so each is a repetition with other layouts (the same tree and
    weights; a learned tree trained with several seeds is one tree per checkpoint). ``scenes`` (shipped names or apartment files)
    replaces the shipped apartments of each split; each is grouped by the split its file
    declares (``custom`` if none), and each group must be among ``splits``. At most
    ``MAX_PLAN_EPISODES`` episodes.
    """

    tree: str
    splits: tuple[str, ...] = SPLIT_ORDER
    ks: tuple[int, ...] = PAPER_KS
    episodes: int = PAPER_EPISODES  # per apartment per k (paper Sec. V)
    seeds: tuple[int, ...] = PAPER_SEEDS
    robot: str = "tiago"
    scenes: tuple[str, ...] | None = None
    accounting: str | None = None  # strict or paper (docs/task.md); None: the tree file's accounting: key

    def __post_init__(self) -> None:
        problems = []
        if self.accounting is not None and self.accounting not in ACCOUNTINGS:
            problems.append(f"accounting must be one of {', '.join(ACCOUNTINGS)} (got '{self.accounting}')")
        unknown = [s for s in self.splits if s not in PLAN_SPLITS]
        if unknown or not self.splits:
            problems.append(f"splits must be among {', '.join(PLAN_SPLITS)} (got {', '.join(self.splits) or 'none'})")
        bad_k = [k for k in self.ks if k not in PAPER_KS]
        if bad_k or not self.ks:
            problems.append(f"k must be in 1..{PAPER_KS[-1]} (got {', '.join(map(str, self.ks)) or 'none'})")
        if self.episodes < 1:
            problems.append(f"episodes per apartment must be at least 1 (got {self.episodes})")
        if not self.seeds:
            problems.append("at least one seed is needed")
        negative = [s for s in self.seeds if s < 0]
        if negative:
            problems.append(f"seeds are non-negative integers (got {', '.join(map(str, negative))})")
        for name, values in (("splits", self.splits), ("k", self.ks), ("seeds", self.seeds), ("scenes", self.scenes or ())):
            if _repeated(values):
                problems.append(f"{name} repeat {', '.join(map(str, _repeated(values)))}: each may appear once")
        apartments = len(self.scenes) if self.scenes is not None else sum(len(list_apartments(split=s)) for s in self.splits if s in SPLITS)
        size = apartments * len(self.ks) * len(self.seeds) * max(self.episodes, 0)
        if size > MAX_PLAN_EPISODES:
            problems.append(
                f"{size:,} episodes ({apartments} apartments x {len(self.ks)} k x {len(self.seeds)} seeds x {self.episodes:,} episodes) "
                f"exceed the plan limit of {MAX_PLAN_EPISODES:,} (the full protocol is 6,750); split the work over several --out folders"
            )
        if problems:
            raise HimosError("evaluation plan: " + "; ".join(problems))
        self._check_scenes()

    @functools.cached_property
    def _groups(self) -> dict[str, list[Scene]]:
        """The apartments of each evaluated split, loaded and validated (a bad file fails here)."""
        if self.scenes is None:
            return {split: [resolve_scene(name) for name in list_apartments(split=split)] for split in self.splits}
        groups: dict[str, list[Scene]] = {split: [] for split in self.splits}
        for scene in map(resolve_scene, self.scenes):
            groups.setdefault(scene.split, []).append(scene)
        return groups

    def _check_scenes(self) -> None:
        if self.scenes is None:
            empty = [s for s in self.splits if not self._groups[s]]
            if empty:
                raise HimosError(f"evaluation plan: no shipped apartments in split {', '.join(empty)}; name apartment files with --scenes")
            return
        stray = {split: [s.location for s in scenes] for split, scenes in self._groups.items() if split not in self.splits}
        if stray:
            listed = "; ".join(f"{', '.join(names)} (split {split})" for split, names in stray.items())
            raise HimosError(f"evaluation plan: scenes {listed} belong to no evaluated split ({', '.join(self.splits)}); a scene's split is the one its file declares (split:), custom if none")
        by_name: dict[str, list[str]] = {}
        for scenes in self._groups.values():
            for scene in scenes:
                by_name.setdefault(scene.name, []).append(scene.location)
        clashes = {name: places for name, places in by_name.items() if len(places) > 1}
        if clashes:
            listed = "; ".join(f"'{name}' ({', '.join(places)})" for name, places in clashes.items())
            raise HimosError(f"evaluation plan: episode keys are named after the apartments' name:, and several scenes share one: {listed}; give each apartment its own name")

    @functools.cached_property
    def effective_accounting(self) -> Accounting:
        """How the episodes count steps: the plan's accounting, else the tree file's (strict without a file)."""
        if self.accounting is not None:
            return self.accounting  # type: ignore[return-value]
        if not Path(self.tree).is_file():
            return "strict"
        from himos_skills.tree.loader import check_tree

        return check_tree(self.tree).accounting  # type: ignore[return-value]

    def scenes_of(self, split: str) -> list[Scene]:
        """The apartments of one split, in the order given (shipped ones by name)."""
        return list(self._groups.get(split, []))

    @property
    def size(self) -> int:
        """How many episodes the plan holds."""
        return sum(len(self.scenes_of(s)) for s in self.splits) * len(self.ks) * len(self.seeds) * self.episodes

    def specs(self) -> list[EpisodeSpec]:
        """Every episode, scene-major: a worker then mostly needs one world at a time."""
        return [
            EpisodeSpec.of(self.tree, scene, k, episode, seed, self.robot, self.effective_accounting)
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
            "accounting": self.effective_accounting,  # how the episodes count steps (docs/task.md)
            "layouts": LAYOUT_VERSION,  # the episode sampler's version: which layouts the keys name
            "scenes": {split: [s.name for s in self.scenes_of(split)] for split in self.splits},
            "apartments": {s.name: s.digest for split in self.splits for s in self.scenes_of(split)},  # their content (episode_layout_seed)
        }

    @staticmethod
    def differences(saved: dict[str, Any], current: dict[str, Any]) -> list[str]:
        """What differs between two plan.json documents, in words (empty if they agree).

        The tree is compared by name and content, the apartments by content, neither by
        path, so an evaluation folder survives moving the checkout or the apartment files.
        """
        if saved.get("format") != current["format"]:
            return [f"format: {saved.get('format')} -> {current['format']} (the folder was made by another version of himos, whose episodes differ)"]
        out = []
        if Path(str(saved.get("tree", ""))).name != Path(current["tree"]).name:
            out.append(f"tree: {saved.get('tree')} -> {current['tree']}")
        elif saved.get("tree_sha256") != current["tree_sha256"]:
            out.append(f"tree: the content of {current['tree']} changed since the folder was started")
        for key in ("splits", "ks", "episodes", "seeds", "robot", "scenes"):
            if saved.get(key) != current[key]:
                out.append(f"{key}: {saved.get(key)} -> {current[key]}")
        if saved.get("accounting", "strict") != current["accounting"]:
            out.append(f"accounting: {saved.get('accounting', 'strict')} -> {current['accounting']} (its episodes counted steps the other way; docs/task.md)")
        if saved.get("layouts", 1) != current["layouts"]:
            out.append(
                f"layouts: episode sampler version {saved.get('layouts', 1)} -> {current['layouts']} (some keys now name other "
                "layouts; benchmarks/carry_over_records.py copies the episodes whose layouts did not change into a new folder)"
            )
        before = saved.get("apartments") or {}
        changed = [name for name, digest in current["apartments"].items() if name in before and before[name] != digest]
        if changed:
            out.append(f"apartments: the content of {', '.join(changed)} changed since the folder was started")
        return out


# --------------------------------------------------------------------------- workers
@dataclass
class _Worker:
    """What one process keeps across its episodes: the loaded tree and its worlds."""

    tree: SkillTree
    worlds: WorldCache = field(default_factory=WorldCache)
    scene: str | None = None

    def run(self, spec: EpisodeSpec) -> dict[str, Any]:
        if self.scene is not None and spec.location != self.scene:
            self.worlds.close()  # plans are scene-major: holding one world at a time bounds memory
        self.scene = spec.location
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


def exit_with_parent() -> None:
    """End this (spawned) process as soon as its parent is gone, however it went.

    A parent killed by SIGTERM or SIGKILL runs no cleanup, and a pool worker would go on with
    its episode, and wait for more, for as long as it lives (seen: two workers still busy
    after their ``himos eval`` was terminated). A daemon thread waits on the parent's
    sentinel and exits the process when it fires.
    """
    parent = multiprocessing.parent_process()
    if parent is None:
        return

    def watch() -> None:
        multiprocessing.connection.wait([parent.sentinel])
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _init_pool_worker(tree: str, factory: TreeFactory | None) -> None:
    """A pool worker ignores Ctrl-C: the parent stops the pool, so a terminal's SIGINT to the
    whole process group does not leave workers running (or tracing back) on their own. It
    exits when the parent dies (:func:`exit_with_parent`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    exit_with_parent()
    _init_worker(tree, factory)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Stop now: queued episodes cancelled, running ones killed (their results would be dropped).

    ``shutdown`` alone waits for the episodes already handed to workers, which is a minute
    of waiting after a Ctrl-C; Python 3.11 has no public way to kill a pool's workers.
    """
    pool.shutdown(wait=False, cancel_futures=True)
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(POOL_STOP_TIMEOUT_S)


def _run_processes(specs: Sequence[EpisodeSpec], plan: EvaluationPlan, workers: int, factory: TreeFactory | None) -> Iterator[dict[str, Any]]:
    """Results in completion order from a spawn-context pool (fork would share PyBullet/torch state)."""
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_init_pool_worker, initargs=(plan.tree, factory))
    done_all = False
    try:
        pending: dict[Future, EpisodeSpec] = {pool.submit(_episode_task, spec, factory): spec for spec in specs}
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
        done_all = True
    finally:
        if done_all:
            pool.shutdown(wait=True)
        else:  # Ctrl-C, an error, or the consumer stopped reading
            _stop_pool(pool)


def _with_absolute_paths(spec: EpisodeSpec) -> EpisodeSpec:
    """The spec with its tree and apartment files named by absolute path (a Ray worker may run
    in another directory or on another node); the key does not change."""
    tree = str(Path(spec.tree).resolve()) if Path(spec.tree).is_file() else spec.tree
    source = str(Path(spec.source).resolve()) if spec.source and Path(spec.source).is_file() else spec.source
    return dataclasses.replace(spec, tree=tree, source=source)


def _import_ray() -> Any:
    try:
        import ray
    except ImportError as exc:
        raise HimosError(f"the ray backend needs Ray, an optional dependency: pip install {RAY_PIN}") from exc
    return ray


def _run_ray(specs: Sequence[EpisodeSpec], workers: int, factory: TreeFactory | None) -> Iterator[dict[str, Any]]:
    """The same episode function as Ray tasks; Ray reuses worker processes, so each keeps its tree.

    With ``RAY_ADDRESS`` set (Ray's own variable: ``auto``, or ``ray://head:10001``) the
    episodes run on that cluster, one CPU each, as many at once as it has CPUs (``workers``
    is then not a limit); otherwise a local Ray with ``workers`` CPUs is started. Episodes
    name the tree and apartment files by absolute path, so every node needs this checkout
    at the same path; results come back to this process, which alone writes the folder.
    """
    ray = _import_ray()
    if not ray.is_initialized():
        address = os.environ.get("RAY_ADDRESS")
        if address:
            ray.init(address=address)  # a cluster sizes itself: num_cpus may not be given
        else:  # "local": a Ray of its own, not the cluster this machine last `ray start`ed (its address file outlives it)
            ray.init(address="local", num_cpus=workers, include_dashboard=False)
    task = ray.remote(num_cpus=1)(_episode_task)
    pending = {task.remote(_with_absolute_paths(spec), factory): spec for spec in specs}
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
class EvaluationInterrupted(KeyboardInterrupt):
    """Ctrl-C during ``evaluate``: the finished episodes are kept (and summarised); run again to resume.

    A ``KeyboardInterrupt``, so code that stops on Ctrl-C still stops; it says what was kept.
    """

    def __init__(self, kept: int, total: int, out_dir: Path) -> None:
        self.kept, self.total, self.out_dir = kept, total, out_dir
        super().__init__(f"interrupted: {kept} of {total} episodes kept in {out_dir}; run the same command again to resume")


@contextlib.contextmanager
def _locked(out_dir: Path) -> Iterator[None]:
    """One evaluation per folder at a time: two writers would run the same episodes twice."""
    try:
        handle = open(out_dir / LOCK_FILE, "w")
    except OSError as exc:
        raise HimosError(f"--out {out_dir}: cannot write its lock file ({exc.strerror or exc}); name a folder you can write to") from exc
    with handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError as exc:
            raise HimosError(f"{out_dir} is being written by another himos eval; wait for it or use another --out") from exc
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _write_atomically(path: Path, text: str) -> None:
    """Write a whole file or nothing: a kill mid-write leaves the old file (or none), never half of one."""
    temporary = path.with_name(path.name + ".tmp")
    with open(temporary, "w") as handle:
        handle.write(text)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(temporary, path)


def _read_plan(path: Path) -> dict[str, Any] | None:
    """A folder's saved plan; None if it is unreadable (cut by a kill while an older himos wrote it)."""
    try:
        saved = json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError):
        return None
    return saved if isinstance(saved, dict) else None


def _check_plan(out_dir: Path, plan: EvaluationPlan) -> None:
    """Pin the folder to the plan, or refuse a folder made under another.

    An unreadable plan.json is rewritten when no episode depends on it yet; with episodes in
    the folder it is an error, since which plan made them can no longer be told.
    """
    current = plan.to_json()
    path = out_dir / PLAN_FILE
    episodes = out_dir / EPISODES_FILE
    has_episodes = episodes.exists() and episodes.stat().st_size > 0
    if path.exists():
        saved = _read_plan(path)
        if saved is None and has_episodes:
            raise HimosError(
                f"{path} is not a valid plan (cut off or edited), and {episodes} holds episodes: which plan made them cannot be told. "
                "Restore plan.json, or use another --out (or delete the folder) to start over."
            )
        if saved is not None:
            differences = EvaluationPlan.differences(saved, current)
            if differences:
                raise HimosError(f"{out_dir} holds an evaluation with another plan; not resuming into it. Differences: " + "; ".join(differences) + ". Use another --out or delete the folder.")
            return
        log.warning("%s was not a valid plan and no episode depends on it: writing it anew", path)
    elif has_episodes:
        raise HimosError(f"{out_dir} has {EPISODES_FILE} but no {PLAN_FILE}; cannot tell which plan made it")
    _write_atomically(path, json.dumps(current, indent=2) + "\n")


def _load_finished(out_dir: Path, plan_keys: set[str]) -> dict[str, dict[str, Any]]:
    """The finished episodes by key, the file repaired to one record per line first if needed.

    Repairs: a cut-off last line is dropped (its episode runs again); a last line without
    its newline gets one (else the next record would be glued to it); records glued onto
    one line are split; a repeated key keeps its first record. Everything else wrong is an
    error naming the line (see :func:`~himos_skills.evaluation.summary.read_episodes`).
    """
    path = out_dir / EPISODES_FILE
    lines = read_episodes(path)
    finished: dict[str, dict[str, Any]] = {}
    for number, record in zip(lines.line_numbers, lines.records):
        if record["key"] not in plan_keys:
            raise HimosError(f"{path}:{number}: episode {record['key']} is not in this folder's plan")
        finished.setdefault(record["key"], record)
    repeated = len(lines.records) - len(finished)
    if lines.repairs or repeated:
        _write_atomically(path, "".join(json.dumps(record) + "\n" for record in finished.values()))
        notes = lines.repairs + ([f"dropped {repeated} repeated episode line(s)"] if repeated else [])
        log.warning("%s repaired: %s", path, "; ".join(notes))
    return finished


def _append(handle: IO[str], record: dict[str, Any]) -> None:
    handle.write(json.dumps(record) + "\n")
    handle.flush()
    os.fsync(handle.fileno())


def _summarize_folder(out_dir: Path, specs: Sequence[EpisodeSpec], tree: str) -> Summary:
    """The summary of what the episodes file holds (in plan order), written beside it."""
    order = {spec.key: index for index, spec in enumerate(specs)}
    kept: dict[str, dict[str, Any]] = {}
    for record in read_episodes(out_dir / EPISODES_FILE).records:
        if record["key"] in order:
            kept.setdefault(record["key"], record)
    summary = summarize(sorted(kept.values(), key=lambda r: order[r["key"]]), tree)
    summary.write(out_dir)
    return summary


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
    module-level function so that spawned workers can import it). Ctrl-C raises
    :class:`EvaluationInterrupted` and an error a :class:`HimosError`, each after writing the
    summary of the episodes kept and saying how many they are.
    """
    if workers < 1:
        raise HimosError(f"workers must be at least 1 (got {workers})")
    if backend not in ("processes", "ray"):
        raise HimosError(f"unknown backend '{backend}'; known: processes, ray")
    if backend == "ray":
        _import_ray()  # fail before touching the folder
    if tree_factory is None and not Path(plan.tree).is_file():
        raise HimosError(f"tree file {plan.tree} does not exist")
    prepare_output_folder(out_dir, "evaluation folder")
    specs = plan.specs()
    tree = Path(plan.tree).stem
    with _locked(out_dir):
        _check_plan(out_dir, plan)  # a refused folder is left as it is: no summary written into it
        finished = _load_finished(out_dir, {s.key for s in specs})
        todo = [s for s in specs if s.key not in finished]
        try:
            if todo:
                _run_into(out_dir, plan, todo, len(specs), finished, workers, backend, progress, tree_factory)
        except KeyboardInterrupt:
            summary = _summarize_folder(out_dir, specs, tree)
            raise EvaluationInterrupted(summary.episodes, len(specs), out_dir) from None
        except HimosError as exc:
            summary = _summarize_folder(out_dir, specs, tree)
            raise HimosError(f"{exc}\n{summary.episodes} of {len(specs)} episodes kept in {out_dir}; run the same command again to resume") from exc
        except Exception:
            summary = _summarize_folder(out_dir, specs, tree)
            log.error("%d of %d episodes kept in %s; run the same command again to resume", summary.episodes, len(specs), out_dir)
            raise
        return _summarize_folder(out_dir, specs, tree)


def _run_into(
    out_dir: Path,
    plan: EvaluationPlan,
    todo: Sequence[EpisodeSpec],
    total: int,
    finished: dict[str, dict[str, Any]],
    workers: int,
    backend: Backend,
    progress: bool,
    tree_factory: TreeFactory | None,
) -> None:
    """Run ``todo``, appending each record to the episodes file as it comes (any order)."""
    if backend == "ray":
        results = _run_ray(todo, workers, tree_factory)
    elif workers == 1:
        results = _run_inline(todo, plan, tree_factory)
    else:
        results = _run_processes(todo, plan, min(workers, len(todo)), tree_factory)
    from tqdm import tqdm

    successes = sum(bool(r["success"]) for r in finished.values())
    bar = tqdm(total=total, initial=total - len(todo), desc=f"eval {Path(plan.tree).stem}", unit="ep", disable=not progress)
    # closing(): on Ctrl-C or an error, stop the workers now, not when the generator is collected
    with bar, contextlib.closing(results), open(out_dir / EPISODES_FILE, "a") as handle:
        for record in results:
            _append(handle, record)
            finished[record["key"]] = record
            successes += bool(record["success"])
            bar.update()
            bar.set_postfix(success=f"{successes / len(finished):.0%}")
