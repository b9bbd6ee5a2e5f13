"""Study files: a base case plus a grid and random draws over any case keys → runs.

A study is YAML::

    name: daf-speed
    base: ../2-axle-truck-ss-25m.yaml     # a case file (relative to this file) or inline
    sweep:                                 # Cartesian grid, last key fastest
      vehicles[0].speed: {from: 10, to: 30, step: 5}     # m/s; or {from, to, num}
      road.class: [A, B]
      bridge: [ss-15m, ss-25m]
    random:                                # draws shared by every grid point
      draws: 10
      keys:
        vehicles[0].start: {distribution: uniform, low: -20, high: -10}
    repeats: 20                            # road realisations per (grid point, draw)
    seed: 2026                             # the study seed (fresh and recorded if absent)

Run ``i`` is grid point ``g``, draw ``d`` and repeat ``r`` with ``i = (g N + d) R + r``; its
case is the base with the grid values and the draw's values set (in the order written, a
key inside a library bridge or vehicle inlining it first), its road seeded by the study
seed's child ``i`` (:mod:`vbi.batch.seeds`). The base must be a valid case on its own, and
every grid value is checked alone against it; a combination that is invalid only together is
a failed run, recorded, not an error of the study.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import Field, model_validator

from vbi.batch.seeds import draw_generator
from vbi.config import (
    Document,
    load_document,
    parse_key_path,
    read_yaml,
    set_key,
    validate,
)
from vbi.errors import InputError, Problem, excerpt, format_path
from vbi.input.distributions import Choice, StudyDistribution
from vbi.limits import over_limit, path_problem
from vbi.spec import Finite, Positive, PositiveInt, Spec, bad

__all__ = ["FORMAT", "Study", "StudyFileSpec", "check_document", "load_study", "study_from"]

#: Version of the normalised form that the study hash is taken of.
FORMAT = 1

KeyPath = tuple[str | int, ...]


class RangeSpec(Spec):
    """``{from, to, step}`` (both ends included when the step lands on ``to``) or
    ``{from, to, num}`` (evenly spaced, ends included)."""

    start: Finite() = Field(alias="from")
    to: Finite()
    step: Positive() | None = None
    num: PositiveInt | None = None

    @model_validator(mode="after")
    def _one_of(self) -> RangeSpec:
        if (self.step is None) == (self.num is None):
            raise bad("give exactly one of 'step' and 'num'")
        if self.to < self.start:
            raise bad("'to' ({to}) is below 'from' ({start})", to=self.to, start=self.start)
        return self

    def count(self) -> float:
        """How many values :meth:`values` gives (a float: it may be astronomically large)."""
        if self.num is not None:
            return float(self.num)
        steps = (self.to - self.start) / self.step * (1 + 1e-12) + 1e-9
        return math.floor(steps) + 1.0 if math.isfinite(steps) else math.inf

    def values(self) -> list[float]:
        if self.num is not None:
            if self.num == 1:
                return [self.start]
            return [float(v) for v in np.linspace(self.start, self.to, self.num)]
        count = math.floor((self.to - self.start) / self.step * (1 + 1e-12) + 1e-9) + 1
        return [float(self.start + k * self.step) for k in range(count)]


Distribution = StudyDistribution


class RandomSpec(Spec):
    """``draws`` samples of ``keys`` (key path → distribution).

    Attributes
    ----------
    draws : int
        Samples drawn, shared by every grid point.
    keys : mapping
        Case key path (vehicles[0].start) -> its distribution (uniform, normal, lognormal,
        choice).
    """

    draws: PositiveInt
    keys: Annotated[dict[str, Distribution], Field(min_length=1)]


class StudyFileSpec(Spec):
    """The top level of a study file.

    Attributes
    ----------
    name : str
        The study's name.
    description : str
        Free text.
    base : str or mapping
        The base case: a path to a case file (relative to the study file), or inline.
    sweep : mapping
        Case key path -> a list of values, {from, to, step} or {from, to, num}: the grid,
        the last key fastest.
    random : RandomSpec
        Random draws of case keys, shared by every grid point.
    repeats : int
        Road realisations per grid point and draw (each run's road seeded apart).
    seed : int
        The study's seed; unset: drawn and recorded in the results file.
    """

    name: Annotated[str, Field(min_length=1)]
    description: str = ""
    base: str | dict[str, Any]
    sweep: dict[str, Any] = Field(default_factory=dict)
    random: RandomSpec | None = None
    repeats: PositiveInt = 1
    seed: Annotated[int, Field(strict=True, ge=0)] | None = None


@dataclass(frozen=True)
class Study:
    """A validated study: the base case and what varies from run to run.

    Attributes
    ----------
    name, description : str
    document : Document
        The study file.
    base : Document
        The base case (its own file, or the ``base`` mapping of the study file).
    sweep : tuple of (str, tuple, tuple)
        Per grid key: as written, as a key path, its values.
    random : RandomSpec or None
    repeats : int
    seed : int or None
        The study seed; None draws one when the results file is created.
    normalised : dict
        What defines the runs (base, grid values, draws, repeats, seed), for the hash.
    digest : str
        SHA-256 of the normalised study (hex).
    inputs : dict
        Every file the study reads besides the study file itself (base case, bridge, vehicle,
        road, mode and CSV files): its path relative to the study file's directory -> the
        SHA-256 of its content. A resume refuses a study whose inputs changed.
    """

    name: str
    description: str
    document: Document
    base: Document
    sweep: tuple[tuple[str, KeyPath, tuple[Any, ...]], ...]
    random: RandomSpec | None
    repeats: int
    seed: int | None
    normalised: dict
    digest: str
    inputs: dict[str, str] = dataclasses.field(default_factory=dict)

    #: A study file's ``case_data`` is the case itself (see :class:`vbi.batch.RunTask`).
    expand = None

    @property
    def n_grid(self) -> int:
        return math.prod(len(v) for _, _, v in self.sweep)

    @property
    def n_draws(self) -> int:
        return self.random.draws if self.random is not None else 1

    @property
    def n_runs(self) -> int:
        return self.n_grid * self.n_draws * self.repeats

    @property
    def grid_keys(self) -> list[str]:
        return [k for k, _, _ in self.sweep]

    @property
    def random_keys(self) -> list[str]:
        return list(self.random.keys) if self.random is not None else []

    @property
    def parameters(self) -> list[str]:
        """Every key that varies: grid keys, then drawn keys."""
        return self.grid_keys + [k for k in self.random_keys if k not in self.grid_keys]

    def point(self, index: int) -> tuple[int, int, int]:
        """(grid point, draw, repeat) of run ``index``."""
        if not 0 <= index < self.n_runs:
            raise IndexError(f"run index {index} outside [0, {self.n_runs})")
        gd, r = divmod(index, self.repeats)
        g, d = divmod(gd, self.n_draws)
        return g, d, r

    def grid_values(self, g: int) -> dict[str, Any]:
        """The values of grid point ``g`` (the last key varies fastest)."""
        out = {}
        for key, _, values in reversed(self.sweep):
            g, j = divmod(g, len(values))
            out[key] = values[j]
        return {key: out[key] for key in self.grid_keys}

    def draw_values(self, d: int, entropy: int) -> dict[str, Any]:
        if self.random is None:
            return {}
        rng = draw_generator(entropy, d)
        return {key: dist.draw(rng) for key, dist in self.random.keys.items()}

    def numeric_parameters(self) -> dict[str, bool]:
        """Per parameter: whether every value it takes is a number (stored as float)."""

        def number(v: Any) -> bool:
            return isinstance(v, int | float) and not isinstance(v, bool)

        out = {key: all(number(v) for v in values) for key, _, values in self.sweep}
        if self.random is not None:
            for key, dist in self.random.keys.items():
                num = not isinstance(dist, Choice) or all(number(v) for v in dist.values)
                out[key] = out.get(key, True) and num
        return out

    def values(self, index: int, entropy: int) -> dict[str, Any]:
        """The swept and drawn values of run ``index`` (key as written → value)."""
        g, d, _ = self.point(index)
        return {**self.grid_values(g), **self.draw_values(d, entropy)}

    def case_data(self, index: int, entropy: int, cache: dict | None = None) -> dict:
        """The case of run ``index`` as plain data, library bridges and vehicles inlined."""
        values = self.values(index, entropy)
        paths = {key: parse_key_path(key) for key in values}
        data = json.loads(json.dumps(self.base.data))
        if any(_into_model(p) for p in paths.values()):  # a key inside a library model
            data = _inline(self.base, data, cache)
            for key, value in values.items():
                data = set_key(data, paths[key], value, self.base.source)
                data = _inline(self.base, data, cache)
        else:  # the keys first, on the small case; its models inlined once
            for key, value in values.items():
                data = set_key(data, paths[key], value, self.base.source)
            data = _inline(self.base, data, cache)
        data["name"] = f"{self.name}-{index}"
        return data


def _into_model(path: KeyPath) -> bool:
    """Whether a key path reaches inside the bridge or a vehicle model (set after inlining)."""
    if path[:1] == ("bridge",):
        return len(path) > 1
    return len(path) > 3 and path[0] == "vehicles" and path[2] == "model"


def _inline(base: Document, data: dict, cache: dict | None) -> dict:
    """``data`` with bridge and vehicle references (library names, paths) replaced by the
    referenced files' data, so that runs need no file reading."""
    refs: list[tuple[KeyPath, str]] = [(("bridge",), "bridge")]
    if isinstance(data.get("vehicles"), list):
        refs += [(("vehicles", i, "model"), "vehicle") for i in range(len(data["vehicles"]))]
    for path, kind in refs:
        node = data
        try:
            for part in path[:-1]:
                node = node[part]
            ref = node[path[-1]]
        except (KeyError, IndexError, TypeError):
            continue
        if isinstance(ref, str):
            key = (kind, ref)
            if cache is None or key not in cache:
                loaded = load_document(ref, kind, base, path).data
                if cache is None:
                    node[path[-1]] = loaded
                    continue
                cache[key] = loaded
            node[path[-1]] = json.loads(json.dumps(cache[key]))
    return data


# --------------------------------------------------------------------------- validation


def _base_document(doc: Document, ref: str | dict) -> Document:
    if isinstance(ref, str):
        bad_name = path_problem(ref)
        if bad_name is not None:
            raise doc.error(("base",), f"not a case file name: {bad_name}")
        p = Path(ref).expanduser()
        if not p.is_absolute():
            p = doc.base_dir / p
        if not p.is_file():
            raise doc.error(("base",), f"no case file {excerpt(ref)} (relative to the study file)")
        base = read_yaml(p)
        if not isinstance(base.data, dict):
            raise base.error((), "expected a case: a mapping with name, bridge, vehicles, ...")
        return base
    return doc.sub("base")


def _sweep_values(doc: Document, key: str, raw: Any) -> tuple[Any, ...]:
    if isinstance(raw, list):
        if not raw:
            raise doc.error(("sweep", key), "expected at least one value")
        return tuple(raw)
    if isinstance(raw, Mapping):
        spec = validate(RangeSpec, doc.sub("sweep", key))
        too_many = over_limit("study_runs", spec.count())
        if too_many:  # refused before the values are made
            raise doc.error(
                ("sweep", key), f"a range of {too_many}; use a larger step or a smaller num"
            )
        return tuple(spec.values())
    raise doc.error(
        ("sweep", key),
        "expected a list of values, {from, to, step} or {from, to, num}, got " + excerpt(raw),
    )


def _key_path(doc: Document, at: KeyPath, key: str) -> KeyPath:
    try:
        path = parse_key_path(key)
    except ValueError as exc:
        raise doc.error(at, str(exc)) from None
    if path[:2] == ("road", "seed"):
        raise doc.error(
            at,
            "road seeds come from the study 'seed' and the run index; use 'repeats' for "
            "more road realisations",
        )
    if path[0] == "name":
        raise doc.error(at, "the run names are set by the study")
    return path


def _check_value(
    doc: Document, base: Document, at: KeyPath, path: KeyPath, value: Any, cache: dict
) -> None:
    """The base case with one value set must be valid (alone, without the other keys).

    The values share their validated bridge and vehicles (a sweep of 50 speeds validated the
    same modal bridge 50 times: its modes each time)."""
    from vbi.batch.cases import CaseBuilder

    builder = cache.setdefault(CaseBuilder, CaseBuilder(record_text=False))
    try:
        data = set_key(_inline(base, json.loads(json.dumps(base.data)), cache), path, value)
        data = _inline(base, data, cache)
        builder.build(data, base.source, str(base.path) if base.path else None)
    except InputError as exc:
        raise InputError(
            doc.problem(
                at,
                f"{json.dumps(value)} makes an invalid case: "
                + (f"{format_path(_relative(base, p.path))}: " if p.path else "")
                + p.message,
            )
            for p in exc.problems
        ) from None


def _relative(base: Document, path: KeyPath) -> KeyPath:
    """A case key path, without the ``base`` prefix of an inline base."""
    n = len(base.prefix)
    return tuple(path[n:]) if tuple(path[:n]) == base.prefix else tuple(path)


def _representative(dist: Any) -> Any:
    """The values a random key is checked with: a choice's values, a number's mean (of the
    truncated law: inside [low, high])."""
    if isinstance(dist, Choice):
        return dist.values
    return [dist.marginal().mean()]


#: Draws :func:`_check_draws` makes of every distribution, with a fixed generator.
TRIAL_DRAWS = 200


def _check_draws(doc: Document, at: KeyPath, dist: Any) -> None:
    """Draw from ``dist`` as a batch will (:data:`TRIAL_DRAWS` times): a sampler that fails or
    gives a non-finite number is an error of the study, not of its runs."""
    rng = np.random.default_rng(0)
    try:
        with np.errstate(all="ignore"):
            values = [dist.draw(rng) for _ in range(TRIAL_DRAWS)]
    except (ValueError, ArithmeticError) as exc:
        raise doc.error(at, f"cannot draw from this distribution: {exc}") from None
    numbers = [v for v in values if isinstance(v, float)]
    if not all(math.isfinite(v) for v in numbers):
        raise doc.error(at, "the distribution draws non-finite numbers (beyond double precision)")


def _check_run_count(doc: Document, top: StudyFileSpec) -> None:
    """Refuse a study of more runs than ``study_runs`` (:mod:`vbi.limits`), from the counts
    alone, before any value, case or results row is made."""
    counts: list[tuple[KeyPath, float, str]] = []
    for key, raw in top.sweep.items():
        if isinstance(raw, list):
            counts.append((("sweep", key), float(len(raw)), "fewer values"))
        elif isinstance(raw, Mapping):
            try:
                n = validate(RangeSpec, doc.sub("sweep", key)).count()
            except InputError:
                continue  # reported with the sweep
            counts.append((("sweep", key), n, "a larger step or a smaller num"))
    if top.random is not None:
        counts.append((("random", "draws"), float(top.random.draws), "fewer draws"))
    counts.append((("repeats",), float(top.repeats), "fewer repeats"))
    total = math.prod(n for _, n, _ in counts)
    too_many = over_limit("study_runs", total)
    if too_many:
        at, _, advice = max(counts, key=lambda c: c[1])
        raise doc.error(at, f"the study asks for {too_many}; use {advice}")


def study_from(doc: Document) -> Study:
    """Validate a study document (and its base case); every problem is reported."""
    from vbi.limits import recording_inputs

    with recording_inputs() as read:
        study = _study_from(doc)
    return dataclasses.replace(study, inputs=input_digests(doc, read))


def input_digests(doc: Document, paths: list[Path]) -> dict[str, str]:
    """SHA-256 of each file in ``paths`` but the study file ``doc`` itself, keyed by its path
    relative to the study file's directory."""
    own = doc.path.resolve() if doc.path is not None else None
    out = {}
    for p in paths:
        if p == own:
            continue
        try:
            digest = hashlib.sha256(p.read_bytes()).hexdigest()
        except OSError as exc:
            raise InputError(Problem(str(p), (), f"cannot read: {exc.strerror}")) from None
        out[os.path.relpath(p, doc.base_dir.resolve())] = digest
    return out


def _study_from(doc: Document) -> Study:
    from vbi.checks import case_from_document

    problems: list[Problem] = []
    top = None
    try:
        top = validate(StudyFileSpec, doc)
        _check_run_count(doc, top)
    except InputError as exc:
        problems.extend(exc.problems)
    # the base case is checked whatever the other keys' faults: both in one report
    ref = top.base if top is not None else doc.data.get("base")
    base = None
    if isinstance(ref, str | dict):
        try:
            base = _base_document(doc, ref)
            case_from_document(base)
        except InputError as exc:
            problems.extend(exc.problems)
    if problems or top is None or base is None:
        raise InputError(problems)
    cache: dict = {}
    sweep = []
    for key, raw in top.sweep.items():
        try:
            path = _key_path(doc, ("sweep", key), key)
            values = _sweep_values(doc, key, raw)
            for i, value in enumerate(values):
                at = ("sweep", key, i) if isinstance(raw, list) else ("sweep", key)
                _check_value(doc, base, at, path, value, cache)
            sweep.append((key, path, values))
        except InputError as exc:
            problems.extend(exc.problems)
    if top.random is not None:
        for key, dist in top.random.keys.items():
            at = ("random", "keys", key)
            try:
                path = _key_path(doc, at, key)
                _check_draws(doc, at, dist)
                for value in _representative(dist):
                    _check_value(doc, base, at, path, value, cache)
            except InputError as exc:
                problems.extend(exc.problems)
    if problems:
        raise InputError(problems)
    normalised = {
        "format": FORMAT,
        "base": base.data,
        "sweep": {k: list(v) for k, _, v in sweep},
        "random": top.random.model_dump(by_alias=True) if top.random is not None else None,
        # random keys are drawn by inversion (vbi.distributions) since traffic and studies
        # share one distribution module: a study file of rejection draws is not resumed
        **({"sampling": "inversion"} if top.random is not None else {}),
        "repeats": top.repeats,
        "seed": top.seed,
    }
    text = json.dumps(normalised, sort_keys=True, separators=(",", ":"))
    return Study(
        top.name,
        top.description,
        doc,
        base,
        tuple(sweep),
        top.random,
        top.repeats,
        top.seed,
        normalised,
        hashlib.sha256(text.encode()).hexdigest(),
    )


def load_study(path: str) -> Study:
    """Read and validate the study file at ``path``."""
    doc = read_yaml(path)
    if not isinstance(doc.data, dict):
        raise doc.error((), "expected a study: a mapping with name, base, sweep or random")
    return study_from(doc)


def check_document(doc: Document) -> Study:
    """``vbi validate`` for study files."""
    return study_from(doc)


def grid_points(study: Study) -> list[dict[str, Any]]:
    """The grid points' values, in run order."""
    keys = study.grid_keys
    return [
        dict(zip(keys, combo, strict=True))
        for combo in itertools.product(*(v for _, _, v in study.sweep))
    ]
