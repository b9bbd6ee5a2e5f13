"""The study results file: a table of runs in HDF5, appended to as runs complete.

Layout (``kind = "study"``; every dataset has a ``units`` attribute)::

    /                    attrs: kind, format, format_version, vbi_version, created,
                         study_name, study_digest (SHA-256 of the normalised study), seed
                         (the study seed, decimal), n_runs, keep, parameters (JSON list)
    /study               the study as YAML; /study_normalised: what the digest is of (JSON)
    /runs                one row per completed run, in completion order; attrs: rows
      index, status (0 ok, 1 failed), error, seed_spawn_key, road_seed, steps, wall_s,
      lockstep, lift_off, warnings, summary (JSON of vbi run --json), history_file
      parameters/<key>   the swept and drawn values (float, or JSON text)
      sensors/<name>/    deflection_daf, deflection_dynamic, deflection_static, moment_daf,
                         moment_dynamic, moment_static, shear_daf, shear_dynamic,
                         shear_static, acceleration_max
      contact/           min, max (N, over every wheel on the bridge), min_ratio, max_ratio
                         (over wheels, of the force over its static load)
    /sensor_histories/<index>/   with --keep sensors: time, the sensor quantities, forces

With ``--keep histories`` every run is also a full crossing file ``<stem>.runs/run-<i>.h5``
beside the study file (:func:`vbi.io.hdf5.write_results`; ``history_file`` names it).

Only the parent process writes, and a kill of it at any moment (SIGKILL, SIGTERM, SIGINT,
a power cut) loses no completed run and never leaves a file that ``--resume`` cannot open.
HDF5 alone is not crash-safe (a writer cut short may leave the global heap of its strings or
a chunk index half written), so every completed run is written twice:

1. as a JSON line appended to the write-ahead journal ``<name>.journal`` beside the study
   file and fsynced (:mod:`vbi.batch.journal`): from then on the run counts as completed;
2. into the HDF5 table: rows written, then ``/runs.attrs["rows"]`` raised, then a flush (so
   that readers of a running study see whole rows only).

A clean close (the batch ended, failed or was interrupted with Ctrl-C between writes)
journals ``{"closed": rows}``; reopening for writing journals ``{"opened": rows}`` first.
On ``--resume`` the HDF5 file is trusted only if the journal's last event is a clean close
at its row count and every row reads back; otherwise (the writer was killed, the file does
not open or read, or lags the journal) the table is rebuilt from the journal into a new file
that atomically replaces the damaged one. A journal line cut short by the kill is dropped,
so every run is either in the rebuilt table, exactly once, or computed again. A study file
without a journal (written by an older vbi) is journalled from its rows on resume. When the
study is complete and closed cleanly the journal is deleted: a finished study is one file.
"""

from __future__ import annotations

import base64
import datetime as _dt
import io
import json
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from vbi.batch.journal import Journal, JournalScan, header_of, journal_path, read_rows, scan
from vbi.batch.worker import Outcome
from vbi.errors import InputError, Problem
from vbi.io.atomic import (
    InterruptGuard,
    atomic_path,
    ensure_space,
    fsync_path,
    stale_temporaries,
)
from vbi.io.h5util import dataset, stamp, string_dataset, to_json
from vbi.io.reader import damaged_file_errors

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "KIND",
    "StudyStore",
    "history_dir",
    "journal_path",
    "sensor_columns",
]

FORMAT = "vbi.study"
FORMAT_VERSION = 1
KIND = "study"

OK, FAILED = 0, 1

#: Per-run columns: name -> (dtype, units, description).
_COLUMNS: dict[str, tuple[Any, str, str]] = {
    "index": (np.int64, "1", "run index in the study"),
    "status": (np.uint8, "1", "0 ok, 1 failed"),
    "error": ("str", "", "why the run failed (empty if it succeeded)"),
    "seed_spawn_key": (np.int64, "1", "spawn key of the run's seed under the study seed"),
    "road_seed": ("str", "", "entropy of the run's road (decimal; vbi run --set road.seed=)"),
    "steps": (np.int64, "1", "time steps"),
    "wall_s": (np.float64, "s", "wall time, a share of a lockstep march included"),
    "lockstep": (np.int64, "1", "runs marched together with this one (1: alone)"),
    "lift_off": (np.uint8, "1", "1 if a wheel lost contact"),
    "warnings": ("str", "", "warnings of the run, one per line"),
    "summary": ("str", "", "JSON of vbi run --json"),
    "history_file": ("str", "", "full crossing file of the run (--keep histories)"),
}

#: Per-sensor columns: name -> (path in the run summary, units, description).
_SENSOR: dict[str, tuple[tuple[str, str], str, str]] = {
    "deflection_daf": (("deflection", "daf"), "1", "DAF of the deflection"),
    "deflection_dynamic": (("deflection", "dynamic_extreme_m"), "m", "dynamic extreme"),
    "deflection_static": (("deflection", "static_extreme_m"), "m", "static extreme"),
    "moment_daf": (("moment", "daf"), "1", "DAF of the bending moment"),
    "moment_dynamic": (("moment", "dynamic_extreme_nm"), "N m", "dynamic extreme"),
    "moment_static": (("moment", "static_extreme_nm"), "N m", "static extreme"),
    "shear_daf": (("shear", "daf"), "1", "DAF of the shear force"),
    "shear_dynamic": (("shear", "dynamic_extreme_n"), "N", "dynamic extreme"),
    "shear_static": (("shear", "static_extreme_n"), "N", "static extreme"),
    "acceleration_max": (("acceleration", "max_abs_m_s2"), "m/s^2", "max |acceleration|"),
}

_CONTACT = {
    "min": ("N", "least contact force of any wheel on the bridge (compression +)"),
    "max": ("N", "largest contact force of any wheel on the bridge"),
    "min_ratio": ("1", "least contact force over its static load, over the wheels"),
    "max_ratio": ("1", "largest contact force over its static load, over the wheels"),
}


def sensor_columns() -> list[str]:
    """The per-sensor column names."""
    return list(_SENSOR)


def history_dir(path: Path) -> Path:
    """Directory of the full crossing files of a study file (``--keep histories``)."""
    return path.with_name(f"{path.stem}.runs")


def _h5name(text: str) -> str:
    return text.replace("/", "%2F") if text not in (".", "..") else f"%{text}"


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _text(value: Any) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def _column(group: h5py.Group, name: str, dtype: Any, units: str, description: str, rows: int):
    kind = h5py.string_dtype("utf-8") if dtype == "str" else dtype
    fill = {"fillvalue": np.nan} if dtype is np.float64 else {}
    if dtype != "str":  # a checksum per chunk (HDF5 filters no variable-length data)
        fill["fletcher32"] = True
    ds = group.create_dataset(
        name, shape=(rows,), maxshape=(None,), chunks=(1024,), dtype=kind, **fill
    )
    ds.attrs["units"] = units
    ds.attrs["description"] = description
    return ds


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def _write_empty(target: Path, study, keep: str, entropy: int, numeric: dict, created: str):
    """A study file of no rows at ``target`` (the header, the empty table)."""
    from vbi.config import dump_yaml

    with h5py.File(target, "w", track_order=True) as f:
        a = f.attrs
        stamp(a, KIND, FORMAT, FORMAT_VERSION)
        a.modify("created", created)
        a["study_name"] = study.name
        a["study_source"] = study.document.source
        a["study_digest"] = study.digest
        a["seed"] = str(int(entropy))
        a["n_runs"] = study.n_runs
        a["keep"] = keep
        a["parameters"] = json.dumps(study.parameters)
        a["grid_keys"] = json.dumps(study.grid_keys)
        a["inputs"] = json.dumps(study.inputs)
        string_dataset(f, "study", dump_yaml(study.document.data), description="the study")
        string_dataset(f, "study_normalised", to_json(study.normalised), description="hashed form")
        runs = f.create_group("runs")
        runs.attrs["rows"] = 0
        for name, (dtype, units, text) in _COLUMNS.items():
            _column(runs, name, dtype, units, text, 0)
        params = runs.create_group("parameters", track_order=True)
        for key in study.parameters:
            kind = np.float64 if numeric.get(key) else "str"
            ds = _column(params, _h5name(key), kind, "", f"value of {key}", 0)
            ds.attrs["key"] = key
            ds.attrs["encoding"] = "number" if numeric.get(key) else "json"
        runs.create_group("sensors", track_order=True)
        contact = runs.create_group("contact")
        for name, (units, text) in _CONTACT.items():
            _column(contact, name, np.float64, units, text, 0)
        if keep == "sensors":
            f.create_group("sensor_histories")


class StudyStore:
    """An open study file and its journal, appended to by :meth:`append`.

    Use :meth:`create` for a new file and :meth:`resume` to complete one.
    """

    def __init__(self, path: Path, file: h5py.File, journal: Journal):
        self.path = path
        self.file = file
        self.journal = journal
        a = file.attrs
        self.entropy = int(_text(a["seed"]))
        self.keep = _text(a["keep"])
        self.n_runs = int(a["n_runs"])
        self.parameters: list[str] = json.loads(_text(a["parameters"]))
        params = file["runs/parameters"]
        self.numeric = {
            key: _text(params[_h5name(key)].attrs["encoding"]) == "number"
            for key in self.parameters
        }
        self.rows = int(file["runs"].attrs["rows"])
        self.done: set[int] = set(file["runs/index"][: self.rows].tolist())
        self.journalled: set[int] = set(self.done)  # done, or safe in the journal
        self._dirty = False  # an HDF5 write begun and not finished
        self._tables: list[h5py.Dataset] | None = None  # the row table's datasets, kept
        self._clean_histories = True  # stale temporaries in the histories folder not yet removed

    # ------------------------------------------------------------------ opening

    @classmethod
    def create(cls, path: Path, study, keep: str, entropy: int, numeric: dict) -> StudyStore:
        """A new study file at ``path`` and its journal (both replaced atomically)."""
        created = _now()
        header = header_of(study.digest, entropy, keep, numeric, created, study.inputs)
        ensure_space(path.parent, 0, path)
        with atomic_path(path) as tmp:
            _write_empty(tmp, study, keep, entropy, numeric, created)
            # the journal first: a kill before the rename leaves a journal of no rows
            Journal.create(journal_path(path), header, opened=0).close()
        return cls(path, _open(path, "r+"), Journal(journal_path(path)))

    @classmethod
    def resume(cls, path: Path, study, keep: str | None) -> StudyStore:
        """Reopen ``path`` to complete it; it must come from the same (normalised) study.

        The file is repaired first: rebuilt from its journal if its writer did not close it
        cleanly or it does not read (see the module docstring).
        """
        if not path.is_file():
            raise InputError(Problem(str(path), (), "file not found"))
        jpath = journal_path(path)
        journal = scan(jpath)
        try:
            with damaged_file_errors(path, "study results file"):
                attrs, rows = _check_readable(path)
        except InputError:
            if journal is None:
                raise
            attrs, rows = None, None
        if attrs is not None:
            _check_identity(path, study, keep, attrs)
            same = journal is not None and _same_study(journal.header, attrs)
            if same and journal.closed == rows == len(journal.indices):
                return cls._reopen(path, Journal(jpath), rows)
            if not same:  # no journal (an older vbi), or another file's: journal the rows
                with damaged_file_errors(path, "study results file"):
                    return cls._journal_rows(path, attrs)
        else:
            _check_journal_identity(path, study, keep, journal.header)
        ensure_space(path.parent, 2 * jpath.stat().st_size, path)
        _rebuild(path, study, journal)
        return cls(path, _open(path, "r+"), Journal(jpath))

    @classmethod
    def _reopen(cls, path: Path, journal: Journal, rows: int) -> StudyStore:
        journal.write([{"opened": rows}])
        f = _open(path, "r+")
        try:
            _repair(f)
            return cls(path, f, journal)
        except BaseException:
            f.close()
            journal.close()
            raise

    @classmethod
    def _journal_rows(cls, path: Path, attrs: dict) -> StudyStore:
        with h5py.File(path, "r") as f:
            rows = int(f["runs"].attrs["rows"])
            numeric = {
                _text(ds.attrs["key"]): _text(ds.attrs["encoding"]) == "number"
                for ds in f["runs/parameters"].values()
            }
            header = header_of(
                _text(attrs["study_digest"]),
                int(_text(attrs["seed"])),
                _text(attrs["keep"]),
                numeric,
                _text(attrs.get("created", "")),
                json.loads(_text(attrs.get("inputs", "{}"))),
            )
            journal = Journal.create(journal_path(path), header, _read_back(f, rows))
        return cls._reopen(path, journal, rows)

    # ------------------------------------------------------------------ writing

    def append(self, outcomes: Sequence[Outcome], values: dict[int, dict]) -> None:
        """Journal the rows of ``outcomes`` (runs already stored are skipped), then write
        them to the HDF5 table and flush."""
        fresh = [o for o in outcomes if o.index not in self.done]
        if not fresh:
            return
        records = [self._record(o, values[o.index]) for o in fresh]
        with InterruptGuard():  # Ctrl-C waits for the rows to be written, then stops the batch
            self._dirty = True  # until the HDF5 rows are in: a failure leaves them to the journal
            size = self.journal.write({"row": _encode(r)} for r in records)
            self.journalled.update(o.index for o in fresh)
            if self._tables is None:  # (walking the file's tree costs ~10 ms a batch)
                self._tables = _datasets(self.file["runs"])
            # HDF5 may crash on a full disk: check first (the rows are safe in the journal)
            ensure_space(self.path.parent, 4 * size + (16 << 10) * len(self._tables), self.path)
            if _new_sensors(self.file["runs/sensors"], records):
                self._tables = None  # new sensor columns: _write_rows makes them
            self.rows = _write_rows(self.file, records, self.rows, self.keep, self._tables)
            self._dirty = False
            self.done.update(o.index for o in fresh)

    def _record(self, o: Outcome, values: dict) -> dict:
        """The table row of a run (plain data; sensor histories as arrays)."""
        s = o.summary or {}
        row: dict[str, Any] = {
            "index": o.index,
            "status": OK if o.ok else FAILED,
            "error": o.error or "",
            "seed_spawn_key": o.index,
            "road_seed": "" if o.road_seed is None else str(o.road_seed),
            "steps": int(o.steps),
            "wall_s": float(o.wall_s),
            "lockstep": int(o.lockstep),
            "lift_off": int(bool(s.get("lift_off"))),
            "warnings": "\n".join(s.get("warnings", [])),
            "summary": to_json(s) if o.ok else "",
            "history_file": self._history(o),
            "contact": dict(zip(_CONTACT, _wheel_extremes(o.summary), strict=True)),
            "parameters": {
                key: float(values[key]) if self.numeric[key] else json.dumps(values[key])
                for key in self.parameters
            },
            "sensors": {
                name: {col: _sensor_value(o, name, where) for col, (where, _, _) in _SENSOR.items()}
                for name in s.get("sensors", {})
            },
        }
        if self.keep == "sensors" and o.sensors is not None:
            row["sensor_history"] = dict(o.sensors)
        return row

    def _history(self, o: Outcome) -> str:
        if self.keep != "histories" or o.results is None:
            return ""
        from vbi.io.hdf5 import write_results

        directory = history_dir(self.path)
        directory.mkdir(exist_ok=True)
        target = directory / f"run-{o.index}.h5"
        if self._clean_histories:
            stale_temporaries(target, every_name=True)
            self._clean_histories = False
        write_results(o.results, target)
        return os.path.relpath(target, self.path.parent)

    def close(self) -> None:
        """Close the file; journal a clean close, or delete the journal once complete."""
        clean = not self._dirty
        if self.file.id.valid:
            self.file.flush()
            self.file.close()
        else:
            clean = False
        if not clean:
            self.journal.close()
            return
        fsync_path(self.path)
        if self.rows >= self.n_runs:
            self.journal.remove()
        else:
            self.journal.write([{"closed": self.rows}])
            self.journal.close()


# ---------------------------------------------------------------------- rows


def _sensor_value(o: Outcome, name: str, where: tuple[str, str]) -> float:
    try:
        value = o.summary["sensors"][name][where[0]][where[1]]
    except (KeyError, TypeError):
        return np.nan
    return np.nan if value is None else float(value)


def _wheel_extremes(summary: dict | None) -> tuple[float, float, float, float]:
    """(min, max) of the wheels' contact forces (N) and of their ratios to the static loads,
    NaN entries ignored (NaN if none), in plain Python: the parent does it for every run."""
    lows, highs, low_r, high_r = [], [], [], []
    for w in (summary or {}).get("wheels", []):
        if w.get("min_n") is None:
            continue
        lows.append(float(w["min_n"]))
        highs.append(float(w["max_n"]))
        if w.get("static_n"):
            low_r.append(w["min_n"] / w["static_n"])
            high_r.append(w["max_n"] / w["static_n"])
    return _extreme(lows, min), _extreme(highs, max), _extreme(low_r, min), _extreme(high_r, max)


def _extreme(values: list, pick) -> float:
    finite = [v for v in values if v == v]  # (NaN != NaN)
    return float(pick(finite)) if finite else float("nan")


def _encode(row: dict) -> dict:
    """A row as JSON data: the arrays of its sensor histories as base64 ``.npy``."""
    if "sensor_history" not in row:
        return row
    out = dict(row)
    out["sensor_history"] = {
        key: value if isinstance(value, list) else {"npy": _npy(value)}
        for key, value in row["sensor_history"].items()
    }
    return out


def _decode(row: dict) -> dict:
    if "sensor_history" not in row:
        return row
    out = dict(row)
    out["sensor_history"] = {
        key: np.load(io.BytesIO(base64.b64decode(value["npy"])), allow_pickle=False)
        if isinstance(value, dict)
        else value
        for key, value in row["sensor_history"].items()
    }
    return out


def _npy(value: Any) -> str:
    buffer = io.BytesIO()
    np.save(buffer, np.asarray(value), allow_pickle=False)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def _new_sensors(group: h5py.Group, records: Sequence[dict]) -> bool:
    """Whether :func:`_sensor_columns` will make columns for ``records``: a sensor, or a
    column of one, not in ``group`` yet."""
    for key in {_h5name(name) for r in records for name in r["sensors"]}:
        if key not in group or any(col not in group[key] for col in _SENSOR):
            return True
    return False


def _write_rows(
    f: h5py.File,
    records: Sequence[dict],
    lo: int,
    keep: str,
    tables: Sequence[h5py.Dataset] | None = None,
) -> int:
    """Append ``records`` to the table of ``f`` after its ``lo`` rows, raise ``rows``, flush;
    the new row count. ``tables``: the table's datasets when the caller keeps them (else
    found by walking the file)."""
    runs = f["runs"]
    hi = lo + len(records)
    for ds in _datasets(runs) if tables is None else tables:
        ds.resize((hi,))
    for name in _COLUMNS:
        runs[name][lo:hi] = [r[name] for r in records]
    for name in _CONTACT:
        runs["contact"][name][lo:hi] = [r["contact"][name] for r in records]
    params = runs["parameters"]
    for ds in params.values():
        key = _text(ds.attrs["key"])
        ds[lo:hi] = [r["parameters"][key] for r in records]
    _sensor_columns(runs["sensors"], records, lo, hi)
    if keep == "sensors":
        for r in records:
            if "sensor_history" in r:
                _write_sensor_history(f["sensor_histories"], r["index"], r["sensor_history"])
    runs.attrs["rows"] = hi
    f.flush()
    return hi


def _sensor_columns(group: h5py.Group, records: Sequence[dict], lo: int, hi: int) -> None:
    names: list[str] = []
    for r in records:
        for name in r["sensors"]:
            if name not in names:
                names.append(name)
    for name in names:
        key = _h5name(name)
        if key not in group:
            g = group.create_group(key)
            g.attrs["name"] = name
            for col, (_, units, text) in _SENSOR.items():
                _column(g, col, np.float64, units, text, hi)
        g = group[key]
        for col, (_, units, text) in _SENSOR.items():
            if col not in g:  # a study file of an earlier vbi resumed: the column from here on
                _column(g, col, np.float64, units, text, hi)
            g[col][lo:hi] = [r["sensors"].get(name, {}).get(col, np.nan) for r in records]


def _write_sensor_history(group: h5py.Group, index: int, h: dict) -> None:
    from vbi.quantities import COLUMNS as SENSOR_QUANTITIES

    name = str(index)
    if name in group:
        del group[name]
    g = group.create_group(name)
    time = dataset(g, "time", h["t"], "s", description="time of every step")
    time.make_scale("time")
    label = string_dataset(g, "sensor", h["name"], scale="sensor")
    dataset(g, "x", h["x"], "m", dims=(label,), description="sensor positions")
    for key, units, positive, text in SENSOR_QUANTITIES:
        if key in h:  # the quantities the bridge offers
            dataset(g, key, h[key], units, dims=(time, label), description=text, positive=positive)
    wheel = string_dataset(g, "wheel", h["wheel"], scale="wheel")
    dataset(
        g,
        "contact_force",
        h["contact_force"],
        "N",
        dims=(time, wheel),
        description="total contact force",
        positive="compression",
    )


def _read_back(f: h5py.File, rows: int) -> Iterable[dict]:
    """The first ``rows`` rows of a study file as journal rows (JSON data)."""
    runs = f["runs"]

    def column(ds: h5py.Dataset) -> list:
        if h5py.check_string_dtype(ds.dtype) is not None:
            return list(ds.asstr()[:rows])
        return ds[:rows].tolist()

    cols = {name: column(runs[name]) for name in _COLUMNS}
    contact = {name: column(runs["contact"][name]) for name in _CONTACT}
    params = {_text(ds.attrs["key"]): column(ds) for ds in runs["parameters"].values()}
    sensors = {
        _text(g.attrs["name"]): {
            col: column(g[col]) if col in g else [np.nan] * rows for col in _SENSOR
        }
        for g in runs["sensors"].values()
    }
    histories = f.get("sensor_histories")
    for k in range(rows):
        row: dict[str, Any] = {name: cols[name][k] for name in _COLUMNS}
        row["contact"] = {name: contact[name][k] for name in _CONTACT}
        row["parameters"] = {key: values[k] for key, values in params.items()}
        row["sensors"] = {
            name: {col: values[k] for col, values in cs.items()} for name, cs in sensors.items()
        }
        if histories is not None and str(row["index"]) in histories:
            row["sensor_history"] = _read_history(histories[str(row["index"])])
        yield _encode(row)


def _read_history(g: h5py.Group) -> dict:
    from vbi.quantities import COLUMNS as SENSOR_QUANTITIES

    h: dict[str, Any] = {
        "t": g["time"][()],
        "name": list(g["sensor"].asstr()[()]),
        "x": g["x"][()],
        "contact_force": g["contact_force"][()],
        "wheel": list(g["wheel"].asstr()[()]),
    }
    for key, *_ in SENSOR_QUANTITIES:
        if key in g:  # the quantities the run's bridge offered
            h[key] = g[key][()]
    return h


def _datasets(group: h5py.Group) -> list[h5py.Dataset]:
    out: list[h5py.Dataset] = []
    group.visititems(lambda _, obj: out.append(obj) if isinstance(obj, h5py.Dataset) else None)
    return out


# ---------------------------------------------------------------------- repair


def _check_readable(path: Path) -> tuple[dict, int]:
    """The root attributes and row count of a study file whose every row reads back.

    Raises
    ------
    InputError
        If the file does not open as HDF5, is not a study file, or does not read.
    """
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise InputError(
            Problem(str(path), (), f"cannot open as HDF5 ({exc}); the file may be damaged")
        ) from None
    with f:
        attrs = {k: f.attrs[k] for k in f.attrs}
        if _text(attrs.get("kind", "")) != KIND:
            raise InputError(Problem(str(path), (), "not a study results file"))
        try:
            runs = f["runs"]
            rows = int(runs.attrs["rows"])
            for ds in _datasets(runs):
                ds[: min(rows, ds.shape[0])]
                if ds.shape[0] < rows:
                    raise ValueError(f"{ds.name} holds {ds.shape[0]} of {rows} rows")
            if "sensor_histories" in f:
                list(f["sensor_histories"])
        except (OSError, KeyError, ValueError, RuntimeError, TypeError) as exc:
            raise InputError(
                Problem(str(path), (), f"cannot read its rows ({exc}); the file may be damaged")
            ) from None
    return attrs, rows


def _check_inputs(path: Path, study, stored: dict) -> None:
    """Refuse to resume when a file the study reads changed since ``path`` was begun."""
    base = study.document.base_dir
    for name, digest in stored.items():
        now = study.inputs.get(name)
        if now == digest:
            continue
        where = os.path.normpath(base / name)
        what = "is no longer read by the study" if now is None else "changed"
        raise InputError(
            Problem(
                where,
                (),
                f"{what} since {path} was begun (SHA-256 {digest[:12]} then, "
                f"{(now or 'none')[:12]} now); the remaining runs would mix inputs. Restore "
                "it, or start again with --overwrite",
            )
        )
    for name in study.inputs:
        if name not in stored:
            raise InputError(
                Problem(
                    os.path.normpath(base / name),
                    (),
                    f"is read by the study but was not when {path} was begun; refusing to "
                    "resume (start again with --overwrite)",
                )
            )


def _check_identity(path: Path, study, keep: str | None, attrs: dict) -> None:
    if _text(attrs["study_digest"]) != study.digest:
        raise InputError(
            Problem(
                str(path),
                (),
                f"made from a different study (digest {_text(attrs['study_digest'])[:12]}, "
                f"this study {study.digest[:12]}); refusing to resume into it",
            )
        )
    if "inputs" in attrs:  # (study files of vbi 0.1 did not record their inputs)
        inputs = attrs["inputs"]
        _check_inputs(
            path, study, inputs if isinstance(inputs, dict) else json.loads(_text(inputs))
        )
    if keep is not None and keep != _text(attrs["keep"]):
        raise InputError(
            Problem(
                "--keep",
                (),
                f"{path} keeps {_text(attrs['keep'])!r}; resume it with the same --keep",
            )
        )


def _check_journal_identity(path: Path, study, keep: str | None, header: dict) -> None:
    _check_identity(path, study, keep, {"study_digest": header["study_digest"], **header})


def _same_study(header: dict, attrs: dict) -> bool:
    return (
        header.get("study_digest") == _text(attrs["study_digest"])
        and header.get("seed") == _text(attrs["seed"])
        and header.get("keep") == _text(attrs["keep"])
    )


def _rebuild(path: Path, study, journal: JournalScan) -> None:
    """Write the study file anew from its journal and rename it over ``path``."""
    h = journal.header
    keep = h["keep"]
    with atomic_path(path) as tmp:
        _write_empty(tmp, study, keep, int(h["seed"]), h["numeric"], h["created"])
        with h5py.File(tmp, "r+") as f:
            rows, chunk = 0, []
            for row in read_rows(journal_path(path)):
                chunk.append(_decode(row))
                if len(chunk) == 256:
                    rows = _write_rows(f, chunk, rows, keep)
                    chunk = []
            if chunk:
                _write_rows(f, chunk, rows, keep)


def stale_files(path: Path) -> list[str]:
    """Remove the temporary files that killed writers left beside the study file ``path``
    (its own, its journal's, its run files'); one line for each one kept because its writer
    may still run."""
    kept = stale_temporaries(path) + stale_temporaries(journal_path(path))
    if history_dir(path).is_dir():
        kept += stale_temporaries(history_dir(path) / "run.h5", every_name=True)
    return kept


def _repair(f: h5py.File) -> None:
    """Drop what lies past the committed rows (a write cut short)."""
    runs = f["runs"]
    rows = int(runs.attrs["rows"])
    for ds in _datasets(runs):
        if ds.shape[0] != rows:
            ds.resize((rows,))
    if "sensor_histories" in f:
        done = {str(i) for i in runs["index"][:rows].tolist()}
        for name in list(f["sensor_histories"]):
            if name not in done:
                del f["sensor_histories"][name]
    f.flush()


def _open(path: Path, mode: str) -> h5py.File:
    if not path.is_file():
        raise InputError(Problem(str(path), (), "file not found"))
    try:
        return h5py.File(path, mode)
    except OSError as exc:
        raise InputError(
            Problem(str(path), (), f"cannot open as HDF5 ({exc}); the file may be damaged")
        ) from None
