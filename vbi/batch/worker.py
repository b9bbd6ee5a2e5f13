"""The worker's side of a study: run a batch of runs, return plain outcomes.

A worker receives plain data only (each run's case as a dict with its library references
inlined, its index and the study seed), never live objects, and returns one
:class:`Outcome` per run. Runs of the batch whose coupled systems share bridge, vehicles and
time step (:func:`vbi.coupling.lockstep.system_fingerprint`) are marched in lockstep; the
others, and every run of a lockstep group that fails, are marched alone. A run that raises is
an outcome with its error message; the other runs go on.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from vbi.batch.seeds import run_seed
from vbi.errors import InputError

__all__ = ["KEEP", "Outcome", "RunTask", "run_batch", "run_one"]

#: What a study keeps per run: the table row only, plus sensor histories, plus everything.
KEEP = ("summary", "sensors", "histories")

#: Upper bound of the histories a lockstep group holds at once (bytes).
MAX_GROUP_BYTES = 256 * 2**20

#: Most runs marched in one lockstep group (beyond it, cache misses outweigh the gain).
MAX_GROUP = 32

#: Most runs marched in one lockstep group of runs that differ in their road only (they
#: share every per-step operator: the cost per run and step is a share of a few products).
MAX_ROAD_GROUP = 128
#: The same with the compiled step (:mod:`vbi.coupling.lockstep_kernel`), whose cost per
#: run-step does not fall with the group's size (11.2 and 11.4 ms of CPU a run in groups of
#: 128 and 64): smaller groups keep a worker, numba's ~120 MB included, near 370 MiB.
MAX_ROAD_GROUP_COMPILED = 64


def road_group_limit() -> int:
    """:data:`MAX_ROAD_GROUP`, or :data:`MAX_ROAD_GROUP_COMPILED` where the lockstep step is
    compiled (:func:`vbi.jit.enabled`)."""
    from vbi import jit

    return MAX_ROAD_GROUP_COMPILED if jit.enabled() else MAX_ROAD_GROUP


@dataclass(frozen=True)
class RunTask:
    """One run as plain data.

    Attributes
    ----------
    index : int
        Run index in the study.
    case : dict
        The run's case (library references inlined).
    source : str
        Where the base case came from (for error messages).
    path : str or None
        The base case file, against which relative paths (road files) resolve.
    entropy : int
        The study seed; the run's road seed is its child ``index``.
    expand : str or None
        ``"module:function"`` that turns ``case`` into the run's case in the worker (a
        study whose cases are costly to build ships their recipe; None: ``case`` is the
        case).
    """

    index: int
    case: dict
    source: str
    path: str | None
    entropy: int
    expand: str | None = None


@dataclass(frozen=True)
class Outcome:
    """What a run produced (plain data and arrays only).

    Attributes
    ----------
    index : int
    error : str or None
        Why the run failed; None if it succeeded.
    summary : dict or None
        :meth:`vbi.results.Results.summary` of the run.
    road_seed : int or None
        Entropy of the run's road (re-run alone with ``--set road.seed=...``).
    steps : int
    wall_s : float
        Wall time (s): own preparation and reduction plus a 1/B share of a lockstep march.
    lockstep : int
        Number of runs it was marched with (1: alone).
    sensors : dict or None
        Sensor histories (``keep = "sensors"``).
    results : vbi.results.Results or None
        Everything (``keep = "histories"``).
    """

    index: int
    error: str | None
    summary: dict | None = None
    road_seed: int | None = None
    steps: int = 0
    wall_s: float = 0.0
    lockstep: int = 1
    sensors: dict | None = None
    results: Any = None

    @property
    def ok(self) -> bool:
        return self.error is None


def _message(exc: BaseException) -> str:
    if isinstance(exc, InputError):
        return "; ".join(str(p) for p in exc.problems)
    return f"{type(exc).__name__}: {exc}"


def _case(task: RunTask, builder=None):
    """The validated case of ``task`` (through ``builder``, which shares validated parts)."""
    if builder is None:
        from vbi.batch.cases import CaseBuilder

        builder = CaseBuilder()
    data = task.case
    if task.expand is not None:
        import importlib

        module, _, function = task.expand.partition(":")
        data = getattr(importlib.import_module(module), function)(data)
    return builder.build(data, task.source, task.path)


def _sensor_histories(results) -> dict:
    from vbi.quantities import COLUMNS as SENSOR_QUANTITIES

    out: dict[str, Any] = {
        "t": results.t,
        "name": [s.name for s in results.sensors],
        "x": np.array([s.x for s in results.sensors]),
        "contact_force": results.contact_force,
        "wheel": [w.label for w in results.wheels],
    }
    for key, *_ in SENSOR_QUANTITIES:  # those the bridge offers (a beam: no plate moments)
        if results.sensors and all(key in s.histories for s in results.sensors):
            out[key] = np.stack([s.histories[key] for s in results.sensors], axis=1)
    return out


def _outcome(task: RunTask, results, keep: str, wall: float, lockstep: int) -> Outcome:
    return Outcome(
        task.index,
        None,
        results.summary(),
        results.seeds.get("road"),
        results.steps,
        wall,
        lockstep,
        _sensor_histories(results) if keep == "sensors" else None,
        results if keep == "histories" else None,
    )


def run_one(task: RunTask, keep: str = "summary") -> Outcome:
    """Run one task alone (any coupling method), as ``vbi run`` would."""
    from vbi.simulate import simulate

    start = time.perf_counter()
    try:
        results = simulate(_case(task), seed=run_seed(task.entropy, task.index))
    except Exception as exc:  # a failed run is an outcome, not the end of the study
        return Outcome(task.index, _message(exc), wall_s=time.perf_counter() - start)
    return _outcome(task, results, keep, time.perf_counter() - start, 1)


def _solo(task: RunTask, prep, keep: str, spent: float) -> Outcome:
    from vbi.pipeline import run_prepared

    start = time.perf_counter()
    try:
        results = run_prepared(prep, "lagrange")
    except Exception as exc:
        return Outcome(task.index, _message(exc), wall_s=spent + time.perf_counter() - start)
    return _outcome(task, results, keep, spent + time.perf_counter() - start, 1)


def _run_bytes(prep, keep: str) -> int:
    """History memory of one run in a lockstep group (bytes)."""
    n_t = len(prep.contact.t)
    if keep == "histories":
        return n_t * 3 * prep.system.n * 8
    return n_t * (5 * len(prep.sensors) + prep.system.n_wheels) * 8


def _groups(items: list, keep: str, max_bytes: int, max_group: int) -> list[list]:
    """Split runs with equal shape fingerprints (bridge, time step, vehicle DOFs and wheels:
    :func:`~vbi.coupling.lockstep.shape_fingerprint`) into lockstep groups bounded in size
    and memory.

    Runs that also share their vehicles and wheel geometry (the same arrays: equal motions on
    one bridge model, :func:`vbi.contact.contact_history`) form groups of their own of up to
    :func:`road_group_limit` runs; the others (traffic events: each its own trucks) are grouped
    by length, each with its own vehicle blocks.
    """
    from vbi.coupling.lockstep import shape_fingerprint, system_fingerprint

    by_key: dict[str, list] = {}
    for item in items:
        by_key.setdefault(shape_fingerprint(item[1].system), []).append(item)
    groups = []
    for members in by_key.values():
        same: dict[tuple, list] = {}
        for item in members:
            key = (system_fingerprint(item[1].system), id(item[1].contact.w))
            same.setdefault(key, []).append(item)
        rest = []
        for shared in same.values():
            if len(shared) < 2:
                rest.extend(shared)
                continue
            groups.extend(_cut(shared, keep, max_bytes, max(max_group, road_group_limit())))
        rest.sort(key=lambda it: len(it[1].contact.t))
        groups.extend(_cut(rest, keep, max_bytes, max_group))
    return groups


def _cut(members: list, keep: str, max_bytes: int, max_group: int) -> list[list]:
    """Consecutive groups of ``members`` of at most ``max_group`` runs and ``max_bytes``."""
    groups: list[list] = []
    group: list = []
    for item in members:
        size = (len(group) + 1) * _run_bytes(item[1], keep)
        if group and (len(group) >= max_group or size > max_bytes):
            groups.append(group)
            group = []
        group.append(item)
    if group:
        groups.append(group)
    return groups


def _lockstep(group: list, keep: str) -> list[Outcome]:
    from vbi.coupling.lockstep import march_lockstep
    from vbi.reduce import MarchRecord, Reducer

    start = time.perf_counter()
    preps = [prep for _, prep, _ in group]
    try:
        reducer = Reducer(preps, histories=keep == "histories")
        work = march_lockstep(
            [p.system for p in preps],
            on_chunk=reducer,
            unilateral=[p.case.solver.contact == "unilateral" for p in preps],
        )
    except Exception:  # find the culprit: every run alone
        return [_solo(task, prep, keep, spent) for task, prep, spent in group]
    share = (time.perf_counter() - start) / len(group)
    record = MarchRecord(
        "lagrange",
        work.factorizations,
        info={"bridge_solver": "dense", "lockstep": len(group)},
    )
    out = []
    for b, (task, _, spent) in enumerate(group):
        t0 = time.perf_counter()
        try:
            results = reducer.results(b, record, share)
        except Exception as exc:
            out.append(Outcome(task.index, _message(exc), wall_s=spent + share))
            continue
        wall = spent + share + time.perf_counter() - t0
        out.append(_outcome(task, results, keep, wall, len(group)))
    return out


def run_batch(
    tasks: Sequence[RunTask],
    keep: str = "summary",
    lockstep: bool = True,
    max_bytes: int = MAX_GROUP_BYTES,
    max_group: int = MAX_GROUP,
) -> list[Outcome]:
    """Run ``tasks``; one :class:`Outcome` per task, in the order of ``tasks``.

    BLAS is limited to one thread while the batch runs (workers share the cores).

    Parameters
    ----------
    keep : str
        One of :data:`KEEP`.
    lockstep : bool
        March compatible Lagrange runs together (False: every run alone).
    max_bytes, max_group : int
        Bounds of a lockstep group: history memory (bytes) and number of runs.
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _run_batch(tasks, keep, lockstep, max_bytes, max_group)


def _run_batch(tasks, keep, lockstep, max_bytes, max_group) -> list[Outcome]:
    from vbi.batch.cases import CaseBuilder
    from vbi.coupling.lockstep import can_lockstep
    from vbi.simulate import prepare

    builder = CaseBuilder(record_text=keep == "histories")
    outcomes: dict[int, Outcome] = {}
    ready = []
    for task in tasks:
        start = time.perf_counter()
        try:
            case = _case(task, builder)
            if not lockstep or case.solver.coupling != "lagrange":
                outcomes[task.index] = run_one(task, keep)
                continue
            prep = prepare(case, seed=run_seed(task.entropy, task.index))
        except Exception as exc:
            outcomes[task.index] = Outcome(
                task.index, _message(exc), wall_s=time.perf_counter() - start
            )
            continue
        spent = time.perf_counter() - start
        if can_lockstep(prep.system):
            ready.append((task, prep, spent))
        else:
            outcomes[task.index] = _solo(task, prep, keep, spent)
    for group in _groups(ready, keep, max_bytes, max_group):
        if len(group) == 1:
            task, prep, spent = group[0]
            outcomes[task.index] = _solo(task, prep, keep, spent)
            continue
        for outcome in _lockstep(group, keep):
            outcomes[outcome.index] = outcome
    return [outcomes[t.index] for t in tasks]
