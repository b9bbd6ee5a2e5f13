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
                         moment_dynamic, moment_static, acceleration_max
      contact/           min, max (N, over every wheel on the bridge), min_ratio, max_ratio
                         (over wheels, of the force over its static load)
    /sensor_histories/<index>/   with --keep sensors: time, the sensor quantities, forces

With ``--keep histories`` every run is also a full crossing file ``<stem>.runs/run-<i>.h5``
beside the study file (:func:`vbi.io.hdf5.write_results`; ``history_file`` names it).

Only the parent process writes. Rows are written, then ``/runs.attrs["rows"]`` is raised,
then the file is flushed; on reopening, anything past ``rows`` (a write cut short) is
dropped, so a killed batch loses at most the runs completed since the last flush.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from vbi.batch.worker import Outcome
from vbi.errors import InputError, Problem
from vbi.io.atomic import atomic_path
from vbi.io.h5util import dataset, stamp, string_dataset, to_json

__all__ = ["FORMAT", "FORMAT_VERSION", "KIND", "StudyStore", "history_dir", "sensor_columns"]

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
    ds = group.create_dataset(
        name, shape=(rows,), maxshape=(None,), chunks=(1024,), dtype=kind, **fill
    )
    ds.attrs["units"] = units
    ds.attrs["description"] = description
    return ds


class StudyStore:
    """An open study file, appended to by :meth:`append`.

    Use :meth:`create` for a new file and :meth:`resume` to complete one.
    """

    def __init__(self, path: Path, file: h5py.File):
        self.path = path
        self.file = file
        a = file.attrs
        self.entropy = int(_text(a["seed"]))
        self.keep = _text(a["keep"])
        self.parameters: list[str] = json.loads(_text(a["parameters"]))
        self.rows = int(file["runs"].attrs["rows"])
        self.done: set[int] = set(file["runs/index"][: self.rows].tolist())

    # ------------------------------------------------------------------ opening

    @classmethod
    def create(cls, path: Path, study, keep: str, entropy: int, numeric: dict) -> StudyStore:
        """A new study file at ``path`` (replaced atomically if it exists)."""
        from vbi.config import dump_yaml

        with atomic_path(path) as tmp, h5py.File(tmp, "w", track_order=True) as f:
            a = f.attrs
            stamp(a, KIND, FORMAT, FORMAT_VERSION)
            a["study_name"] = study.name
            a["study_source"] = study.document.source
            a["study_digest"] = study.digest
            a["seed"] = str(int(entropy))
            a["n_runs"] = study.n_runs
            a["keep"] = keep
            a["parameters"] = json.dumps(study.parameters)
            a["grid_keys"] = json.dumps(study.grid_keys)
            string_dataset(f, "study", dump_yaml(study.document.data), description="the study")
            string_dataset(
                f, "study_normalised", to_json(study.normalised), description="hashed form"
            )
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
        return cls(path, _open(path, "r+"))

    @classmethod
    def resume(cls, path: Path, study, keep: str | None) -> StudyStore:
        """Reopen ``path`` to complete it; it must come from the same (normalised) study."""
        f = _open(path, "r+")
        try:
            a = f.attrs
            if _text(a.get("kind", "")) != KIND:
                raise InputError(Problem(str(path), (), "not a study results file"))
            if _text(a["study_digest"]) != study.digest:
                raise InputError(
                    Problem(
                        str(path),
                        (),
                        f"made from a different study (digest {_text(a['study_digest'])[:12]}, "
                        f"this study {study.digest[:12]}); refusing to resume into it",
                    )
                )
            if keep is not None and keep != _text(a["keep"]):
                raise InputError(
                    Problem(
                        "--keep",
                        (),
                        f"{path} keeps {_text(a['keep'])!r}; resume it with the same --keep",
                    )
                )
            _repair(f)
        except BaseException:
            f.close()
            raise
        return cls(path, f)

    # ------------------------------------------------------------------ writing

    def append(self, outcomes: Sequence[Outcome], values: dict[int, dict]) -> None:
        """Write the rows of ``outcomes`` (runs already stored are skipped) and flush."""
        fresh = [o for o in outcomes if o.index not in self.done]
        if not fresh:
            return
        history = {o.index: self._history(o) for o in fresh}
        runs = self.file["runs"]
        lo, hi = self.rows, self.rows + len(fresh)
        for ds in _datasets(runs):
            ds.resize((hi,))
        cols = _table_columns(fresh, history)
        for name, column in cols.items():
            runs[name][lo:hi] = column
        params = runs["parameters"]
        for key in self.parameters:
            ds = params[_h5name(key)]
            number = _text(ds.attrs["encoding"]) == "number"
            ds[lo:hi] = [
                float(values[o.index][key]) if number else json.dumps(values[o.index][key])
                for o in fresh
            ]
        self._sensor_columns(runs["sensors"], fresh, lo, hi)
        if self.keep == "sensors":
            for o in fresh:
                if o.sensors is not None:
                    _write_sensor_history(self.file["sensor_histories"], o)
        runs.attrs["rows"] = hi
        self.file.flush()
        self.rows = hi
        self.done.update(o.index for o in fresh)

    def _history(self, o: Outcome) -> str:
        if self.keep != "histories" or o.results is None:
            return ""
        from vbi.io.hdf5 import write_results

        directory = history_dir(self.path)
        directory.mkdir(exist_ok=True)
        target = directory / f"run-{o.index}.h5"
        write_results(o.results, target)
        return os.path.relpath(target, self.path.parent)

    def _sensor_columns(self, group: h5py.Group, fresh: Sequence[Outcome], lo: int, hi: int):
        names = []
        for o in fresh:
            for name in (o.summary or {}).get("sensors", {}):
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
            for col, (where, _, _) in _SENSOR.items():
                g[col][lo:hi] = [_sensor_value(o, name, where) for o in fresh]

    def close(self) -> None:
        if self.file.id.valid:
            self.file.flush()
            self.file.close()


def _sensor_value(o: Outcome, name: str, where: tuple[str, str]) -> float:
    try:
        value = o.summary["sensors"][name][where[0]][where[1]]
    except (KeyError, TypeError):
        return np.nan
    return np.nan if value is None else float(value)


def _wheel_extremes(summary: dict | None) -> tuple[float, float, float, float]:
    lo = hi = lo_r = hi_r = np.nan
    for w in (summary or {}).get("wheels", []):
        if w.get("min_n") is None:
            continue
        lo, hi = np.nanmin([lo, w["min_n"]]), np.nanmax([hi, w["max_n"]])
        if w.get("static_n"):
            lo_r = np.nanmin([lo_r, w["min_n"] / w["static_n"]])
            hi_r = np.nanmax([hi_r, w["max_n"] / w["static_n"]])
    return float(lo), float(hi), float(lo_r), float(hi_r)


def _table_columns(fresh: Sequence[Outcome], history: dict[int, str]) -> dict[str, list]:
    cols: dict[str, list] = {name: [] for name in _COLUMNS}
    cols.update({f"contact/{k}": [] for k in _CONTACT})
    for o in fresh:
        s = o.summary or {}
        cols["index"].append(o.index)
        cols["status"].append(OK if o.ok else FAILED)
        cols["error"].append(o.error or "")
        cols["seed_spawn_key"].append(o.index)
        cols["road_seed"].append("" if o.road_seed is None else str(o.road_seed))
        cols["steps"].append(o.steps)
        cols["wall_s"].append(o.wall_s)
        cols["lockstep"].append(o.lockstep)
        cols["lift_off"].append(int(bool(s.get("lift_off"))))
        cols["warnings"].append("\n".join(s.get("warnings", [])))
        cols["summary"].append(to_json(s) if o.ok else "")
        cols["history_file"].append(history.get(o.index, ""))
        for k, v in zip(_CONTACT, _wheel_extremes(o.summary), strict=True):
            cols[f"contact/{k}"].append(v)
    return cols


def _write_sensor_history(group: h5py.Group, o: Outcome) -> None:
    from vbi.quantities import COLUMNS as SENSOR_QUANTITIES

    h = o.sensors
    name = str(o.index)
    if name in group:
        del group[name]
    g = group.create_group(name)
    time = dataset(g, "time", h["t"], "s", description="time of every step")
    time.make_scale("time")
    label = string_dataset(g, "sensor", h["name"], scale="sensor")
    dataset(g, "x", h["x"], "m", dims=(label,), description="sensor positions")
    for key, units, positive, text in SENSOR_QUANTITIES:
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


def _datasets(group: h5py.Group) -> list[h5py.Dataset]:
    out: list[h5py.Dataset] = []
    group.visititems(lambda _, obj: out.append(obj) if isinstance(obj, h5py.Dataset) else None)
    return out


def _repair(f: h5py.File) -> None:
    """Drop what lies past the committed rows (a write cut short by a kill)."""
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
