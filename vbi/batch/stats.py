"""Statistics of a study: DAF per grid point (mean, standard deviation, percentiles, maximum).

A grid point pools its draws and road realisations. Percentiles are numpy's linear
interpolation between order statistics (``np.percentile`` default); the standard deviation
is the sample one (``ddof = 1``; NaN with a single run). Failed runs are left out and counted.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from vbi.errors import InputError, Problem
from vbi.io.h5util import read_checked
from vbi.io.reader import damaged_file_errors
from vbi.limits import check_input_file

__all__ = ["PERCENTILES", "QUANTITIES", "StudyTable", "daf_statistics", "read_table"]

#: Percentiles reported (%).
PERCENTILES = (5.0, 50.0, 95.0)

#: DAF columns of each sensor: quantity name -> column.
QUANTITIES = {"deflection": "deflection_daf", "moment": "moment_daf", "shear": "shear_daf"}


def _text(value: Any) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


@dataclass(frozen=True)
class StudyTable:
    """The run table of a study file, rows sorted by run index.

    Attributes
    ----------
    name : str
    n_runs : int
        Runs in the study (the table may hold fewer, if it is incomplete).
    grid_keys, parameters : list of str
    index, status : ndarray
    errors : list of str
    values : dict
        Parameter key -> list of values (numbers or decoded JSON), one per row.
    sensors : dict
        Sensor name -> column name -> ndarray.
    wall_s, steps : ndarray
    """

    name: str
    n_runs: int
    grid_keys: list[str]
    parameters: list[str]
    index: np.ndarray
    status: np.ndarray
    errors: list[str]
    values: dict[str, list]
    sensors: dict[str, dict[str, np.ndarray]]
    wall_s: np.ndarray
    steps: np.ndarray

    @property
    def ok(self) -> np.ndarray:
        return self.status == 0

    def failures(self) -> list[tuple[int, str]]:
        return [
            (int(i), e)
            for i, e, s in zip(self.index, self.errors, self.status, strict=True)
            if s != 0
        ]


def read_table(path: str | os.PathLike) -> StudyTable:
    """Read the run table of a study file."""
    p = Path(path)
    check_input_file(p, "file", size_limit=False)
    try:
        f = h5py.File(p, "r")
    except OSError:
        raise InputError(Problem(str(path), (), "not an HDF5 file")) from None
    with damaged_file_errors(path, "study results file"), f:
        if _text(f.attrs.get("kind", "")) != "study":
            raise InputError(Problem(str(path), (), "not a study results file"))
        if "runs" not in f or "parameters" not in f.attrs:
            raise InputError(Problem(str(path), (), "incomplete study file (no run table)"))
        with read_checked(path):
            return _table(f)


def _table(f: h5py.File) -> StudyTable:
    runs = f["runs"]
    rows = int(runs.attrs["rows"])
    index = runs["index"][:rows]
    order = np.argsort(index, kind="stable")
    values = {}
    for key in json.loads(_text(f.attrs["parameters"])):
        ds = next(d for d in runs["parameters"].values() if _text(d.attrs["key"]) == key)
        raw = ds[:rows]
        if _text(ds.attrs["encoding"]) == "number":
            values[key] = [float(v) for v in raw[order]]
        else:
            values[key] = [json.loads(_text(v)) for v in raw[order]]
    sensors = {
        _text(g.attrs["name"]): {c: g[c][:rows][order] for c in g} for g in runs["sensors"].values()
    }
    return StudyTable(
        _text(f.attrs["study_name"]),
        int(f.attrs["n_runs"]),
        json.loads(_text(f.attrs["grid_keys"])),
        json.loads(_text(f.attrs["parameters"])),
        index[order],
        runs["status"][:rows][order],
        [_text(e) for e in runs["error"][:rows][order]],
        values,
        sensors,
        runs["wall_s"][:rows][order],
        runs["steps"][:rows][order],
    )


def _describe(x: np.ndarray) -> dict[str, float]:
    x = x[np.isfinite(x)]
    if not x.size:
        return {
            "n": 0,
            "mean": np.nan,
            "std": np.nan,
            "p5": np.nan,
            "p50": np.nan,
            "p95": np.nan,
            "max": np.nan,
        }
    p = np.percentile(x, PERCENTILES)
    return {
        "n": int(x.size),
        "mean": float(x.mean()),
        "std": float(x.std(ddof=1)) if x.size > 1 else np.nan,
        "p5": float(p[0]),
        "p50": float(p[1]),
        "p95": float(p[2]),
        "max": float(x.max()),
    }


def _key(value: Any) -> str:
    return json.dumps(value, sort_keys=True)


def daf_statistics(table: StudyTable) -> list[dict[str, Any]]:
    """Per grid point, sensor and quantity: the DAF statistics of its successful runs.

    Returns
    -------
    list of dict
        ``{"point": {key: value}, "sensor", "quantity", "runs", "failed", "n", "mean",
        "std", "p5", "p50", "p95", "max"}``, grid points in order of first appearance.
    """
    points: dict[str, dict] = {}
    member: dict[str, list[int]] = {}
    for row in range(table.index.size):
        point = {k: table.values[k][row] for k in table.grid_keys}
        key = _key(point)
        points.setdefault(key, point)
        member.setdefault(key, []).append(row)
    out = []
    for key, rows in member.items():
        rows_a = np.asarray(rows)
        ok = table.ok[rows_a]
        for sensor, cols in table.sensors.items():
            for quantity, col in QUANTITIES.items():
                if col not in cols:  # a study file of an earlier vbi (no shear columns)
                    continue
                x = cols[col][rows_a][ok]
                if not np.isfinite(x).any():
                    continue
                out.append(
                    {
                        "point": points[key],
                        "sensor": sensor,
                        "quantity": quantity,
                        "runs": int(rows_a.size),
                        "failed": int((~ok).sum()),
                        **_describe(x),
                    }
                )
    return out
