"""Run a study: expand it, send batches of runs to an executor, append results as they come.

Only this (parent) process writes the results file. Runs go to workers as plain data in
batches; runs that share bridge, vehicles and time step are batched together (and sorted by
speed, so that a batch's runs last about as long) for lockstep marching. Each completed batch
is appended and flushed at once. ``resume`` computes only the runs that the file does not hold;
a run that raised is recorded with its message (and not re-run); a batch lost with its worker
is left for the next resume.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, wait
from dataclasses import dataclass
from pathlib import Path

from vbi.batch.executors import TLSFiles, check_scheduler, open_pool
from vbi.batch.seeds import fresh_entropy
from vbi.batch.store import StudyStore, stale_files
from vbi.batch.study import Study
from vbi.batch.worker import KEEP, MAX_GROUP, Outcome, RunTask, road_group_limit, run_batch
from vbi.errors import InputError, Problem
from vbi.io.lock import output_lock

__all__ = ["StudyReport", "run_study"]

#: Keys of a case that lockstep runs may differ in (the rest must be equal).
_FREE_VEHICLE_KEYS = ("speed", "start", "direction", "acceleration")


@dataclass(frozen=True)
class StudyReport:
    """How a batch went.

    Attributes
    ----------
    path : pathlib.Path
    n_runs : int
        Runs in the study.
    before : int
        Runs the file held already (resume).
    computed, failed : int
        Runs computed now, and of them those that failed.
    not_computed : int
        Runs still missing (interrupted, or lost with a worker).
    interrupted : bool
    lost : tuple of str
        Why batches were lost (worker failures).
    wall_s : float
    workers : str
    error : str
        Why the batch stopped before its end (a full disk, a write error); empty if it did
        not. The runs completed before are kept (``--resume`` completes the study).
    notes : tuple of str
        Temporary files of other writers found beside the output and kept.
    """

    path: Path
    n_runs: int
    before: int
    computed: int
    failed: int
    not_computed: int
    interrupted: bool
    lost: tuple[str, ...]
    wall_s: float
    workers: str
    error: str = ""
    notes: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return (
            self.failed == 0 and self.not_computed == 0 and not self.interrupted and not self.error
        )


def _group_key(data: dict, motions: bool = False) -> str:
    """Equal for runs that may march in lockstep (the worker checks the built systems); with
    ``motions``, equal only for runs that differ in their road alone (one wheel geometry: the
    worker marches them with shared per-step operators, :mod:`vbi.coupling.lockstep_roads`).
    """
    rest = {k: v for k, v in data.items() if k not in ("name", "description", "road")}
    if not motions and isinstance(rest.get("vehicles"), list):
        rest["vehicles"] = [
            {k: v for k, v in veh.items() if k not in _FREE_VEHICLE_KEYS}
            if isinstance(veh, dict)
            else veh
            for veh in rest["vehicles"]
        ]
    return json.dumps(rest, sort_keys=True, default=str)


def _speed(data: dict) -> float:
    try:
        return float(data["vehicles"][0]["speed"])
    except (KeyError, IndexError, TypeError, ValueError):
        return 0.0


def _open_store(study: Study, out: Path, resume: bool, keep: str | None, overwrite: bool):
    if out.exists() and resume:
        return StudyStore.resume(out, study, keep)
    if out.exists() and not overwrite:
        raise InputError(
            Problem(
                str(out),
                (),
                "exists; use --resume to complete it, or --overwrite to start again",
            )
        )
    keep = keep or "summary"
    if keep not in KEEP:
        raise InputError(Problem("--keep", (), f"expected one of {', '.join(KEEP)}, got {keep!r}"))
    entropy = study.seed if study.seed is not None else fresh_entropy()
    return StudyStore.create(out, study, keep, entropy, study.numeric_parameters())


#: Runs whose cases are expanded and grouped at a time: the parent holds the cases of at
#: most this many runs (a study of a million runs is never expanded at once), and the
#: workers start while the parent expands the next runs.
CASE_CHUNK = 1024


def _chunks(study, store: StudyStore, pending: list[int], size: int, road_size: int):
    """:func:`_batches` of successive chunks of :data:`CASE_CHUNK` pending runs."""
    for lo in range(0, len(pending), CASE_CHUNK):
        yield _batches(study, store, pending[lo : lo + CASE_CHUNK], size, road_size)


#: Fewest runs of one wheel geometry that get batches of their own.
_MIN_ROAD_GROUP = 4


def _batches(study: Study, store: StudyStore, pending: list[int], size: int, road_size: int):
    """Tasks grouped for lockstep, sorted by speed within a group, cut into batches; and
    the runs whose case could not even be expanded (failed outcomes).

    Runs that differ only in their road (a study's repeats at one speed) go to batches of
    their own of up to ``road_size`` runs (when there are at least :data:`_MIN_ROAD_GROUP`);
    the others to batches of ``size``.
    """
    cache: dict = {}
    groups: dict[str, list[RunTask]] = {}
    failed = []
    path = str(study.base.path) if study.base.path is not None else None
    for i in pending:
        try:
            data = study.case_data(i, store.entropy, cache)
        except InputError as exc:
            failed.append(Outcome(i, "; ".join(str(p) for p in exc.problems)))
            continue
        task = RunTask(i, data, study.base.source, path, store.entropy, study.expand)
        groups.setdefault(_group_key(data), []).append(task)
    batches, rest = [], []
    for tasks in groups.values():
        tasks.sort(key=lambda t: (-_speed(t.case), t.index))
        if road_size > size:
            same: dict[str, list[RunTask]] = {}
            for t in tasks:
                same.setdefault(_group_key(t.case, motions=True), []).append(t)
            tasks = []
            for members in same.values():
                if len(members) < _MIN_ROAD_GROUP:
                    tasks.extend(members)
                    continue
                n_batches = math.ceil(len(members) / road_size)
                step = math.ceil(len(members) / n_batches)
                batches.extend(members[k : k + step] for k in range(0, len(members), step))
        full = len(tasks) - len(tasks) % size
        batches.extend(tasks[k : k + size] for k in range(0, full, size))
        rest.extend(tasks[full:])
    # the remainders of the groups (and groups of one: runs that share nothing, such as
    # the events of a traffic stream) share batches
    batches.extend(rest[k : k + size] for k in range(0, len(rest), size))
    return batches, failed


def run_study(
    study: Study,
    out: str | Path,
    *,
    jobs: int | None = None,
    scheduler: str = "local",
    resume: bool = False,
    keep: str | None = None,
    batch_size: int | None = None,
    lockstep: bool = True,
    overwrite: bool = False,
    progress: Callable[[int, int], None] | None = None,
    on_start: Callable[[int, int, str], None] | None = None,
    tls: TLSFiles | None = None,
) -> StudyReport:
    """Run (or complete, with ``resume``) ``study`` into the study file ``out``.

    Parameters
    ----------
    jobs : int, optional
        Workers (default: all cores; ignored for ``dask://``).
    scheduler : str
        ``local``, ``dask-local``, ``dask://HOST:PORT`` or ``dask+tls://HOST:PORT``.
    tls : TLSFiles, optional
        CA, certificate and key for ``dask+tls://``.
    keep : str, optional
        ``summary`` (default), ``sensors`` or ``histories``; on resume, the file's.
    batch_size : int, optional
        Runs per batch sent to a worker (default: up to 32, at least 4 batches per worker).
    lockstep : bool
        March compatible runs of a batch together.
    progress : callable, optional
        ``progress(runs_done, runs_failed)`` after every batch (increments).
    on_start : callable, optional
        ``on_start(pending, already_done, workers)`` once the pool is up.
    """
    out = Path(out)
    check_scheduler(scheduler, jobs, tls)  # before the file is created: a typo costs nothing
    with output_lock(out):  # one writer per study file
        notes = tuple(stale_files(out))
        return _run_locked(study, out, dict(locals()), notes)


def _run_locked(study: Study, out: Path, options: dict, notes: tuple[str, ...]) -> StudyReport:
    """:func:`run_study` once the output's lock is held (``options``: its arguments)."""
    jobs, scheduler, tls = options["jobs"], options["scheduler"], options["tls"]
    resume, keep, overwrite = options["resume"], options["keep"], options["overwrite"]
    batch_size, lockstep = options["batch_size"], options["lockstep"]
    progress, on_start = options["progress"], options["on_start"]
    start = time.perf_counter()
    try:
        store = _open_store(study, out, resume, keep, overwrite)
    except OSError as exc:
        raise InputError(
            Problem(str(out), (), f"cannot write the study file: {exc.strerror or exc}")
        ) from None
    before = len(store.done)
    computed = failed = 0
    lost: list[str] = []
    interrupted = False
    description = ""
    error = ""
    try:
        pending = [i for i in range(study.n_runs) if i not in store.done]
        with open_pool(scheduler, jobs, tls) as pool:
            description = pool.description
            share = math.ceil(len(pending) / (4 * pool.workers))  # 4 batches a worker
            size = batch_size or max(1, min(MAX_GROUP, share))
            road_size = batch_size or max(1, min(road_group_limit(), share))
            if on_start is not None:
                on_start(len(pending), before, description)

            def record(outcomes: list[Outcome]) -> None:
                nonlocal computed, failed
                try:
                    store.append(
                        outcomes, {o.index: study.values(o.index, store.entropy) for o in outcomes}
                    )
                except OSError:  # a full disk: runs already journalled count as computed
                    kept = [o for o in outcomes if o.index in store.journalled]
                    computed += len(kept)
                    failed += sum(not o.ok for o in kept)
                    raise
                bad = sum(not o.ok for o in outcomes)
                computed += len(outcomes)
                failed += bad
                if progress is not None:
                    progress(len(outcomes), bad)

            chunks = _chunks(study, store, pending, size, road_size)
            queue: list = []

            def next_batch():
                while not queue:
                    chunk = next(chunks, None)
                    if chunk is None:
                        return None
                    batches, failed_now = chunk
                    if failed_now:
                        record(failed_now)
                    queue.extend(reversed(batches))
                return queue.pop()

            inflight: dict = {}
            window = 2 * pool.workers
            broken = False

            def fill() -> None:
                while not broken and len(inflight) < window:
                    batch = next_batch()
                    if batch is None:
                        return
                    fut = pool.executor.submit(run_batch, batch, store.keep, lockstep)
                    inflight[fut] = batch

            fill()
            while inflight:
                done, _ = wait(list(inflight), return_when=FIRST_COMPLETED)
                for fut in done:
                    batch = inflight.pop(fut)
                    try:
                        outcomes = fut.result()
                    except BrokenExecutor as exc:
                        broken = True
                        lost.append(f"{type(exc).__name__}: {exc}")
                        continue
                    except Exception as exc:  # a worker lost (Dask), a transport error
                        lost.append(f"{len(batch)} runs: {type(exc).__name__}: {exc}")
                        continue
                    record(outcomes)
                fill()
    except KeyboardInterrupt:
        interrupted = True
    except OSError as exc:  # the store could not write (a full disk): the journal has the rest
        error = f"{exc.filename or out}: cannot write: {exc.strerror or exc}"
    finally:
        store.close()
    return StudyReport(
        out,
        study.n_runs,
        before,
        computed,
        failed,
        study.n_runs - before - computed,
        interrupted,
        tuple(dict.fromkeys(lost)),
        time.perf_counter() - start,
        description,
        error,
        notes,
    )
