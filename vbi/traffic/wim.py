"""Weigh-in-motion records: read a WIM table, replay it as a stream, or fit a fleet to it.

The table is CSV with a header row, one truck a row, lines starting with ``#`` ignored
(the layout of common WIM exports, with the units in the column names)::

    time_s,lane,speed_kmh,n_axles,w1_kg,w2_kg,w3_kg,s1_m,s2_m
    12.40,eastbound,82.1,2,5210,9870,,5.12,
    47.95,westbound,78.4,3,6120,8010,7930,4.31,1.36

- ``time_s`` (seconds from the record's start) or ``timestamp`` (ISO 8601; seconds from
  midnight of the first row's day);
- ``lane``: a lane name of the traffic file, or its number (1 = the first lane);
- ``speed_kmh``; ``n_axles``; the axle loads ``w1_kg`` … (kg, front to rear) and spacings
  ``s1_m`` … (m, ``s1`` between axles 1 and 2); cells past the truck's axles are empty;
- optionally ``class``: a fleet class name (default: the first class with ``n_axles``).

Replayed, every truck keeps its time, lane, speed, spacings and gross weight exactly; its
vehicle is its class's parent scaled to those loads and spacings (:mod:`vbi.traffic.fleet`).
Fitted (:func:`fit_fleet`), the table gives per lane the flow (by hour of the day when it
spans whole days), per class the share, normal fits of speed, gross weight and spacings
truncated to the observed ranges, and the Dirichlet of the axle-load shares by moments
(Minka 2000: the concentration from the shares' mean and variance summed over the axles).
"""

from __future__ import annotations

import csv
import datetime as _dt
import hashlib
import math
from dataclasses import dataclass

import numpy as np

from vbi.errors import InputError, Problem
from vbi.limits import read_input_bytes
from vbi.traffic.stream import DAY, Stream, replay

__all__ = ["WimTable", "fit_fleet", "read_wim", "replay_stream", "wim_table"]

G = 9.81


@dataclass(frozen=True)
class WimTable:
    """A WIM record: one entry per truck (rows in file order)."""

    time: np.ndarray  # s
    lane: np.ndarray  # lane index
    speed: np.ndarray  # m/s
    cls: np.ndarray  # class index
    axle_loads: np.ndarray  # N, NaN-padded
    spacings: np.ndarray  # m, NaN-padded
    digest: str

    @property
    def gross_weight(self) -> np.ndarray:
        return np.nansum(self.axle_loads, axis=1)


def _number(cell: str, where: str) -> float:
    try:
        value = float(cell)
    except ValueError:
        raise ValueError(f"{where}: expected a number, got {cell!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{where}: expected a finite number, got {cell!r}")
    return value


def read_wim(path: str, lanes: list[str], classes: list[tuple[str, int]]) -> WimTable:
    """Read the WIM table at ``path``; ``lanes`` the lane names, ``classes`` (name, axles)."""
    raw = read_input_bytes(path, "WIM table")
    text = raw.decode("utf-8-sig")
    lines = [line for line in text.splitlines() if not line.startswith("#")]
    rows = list(csv.DictReader(lines))
    if not rows:
        raise InputError(Problem(path, (), "no trucks (a header row and one row per truck)"))
    header = rows[0].keys()
    need = {"lane", "speed_kmh", "n_axles"}
    missing = need - set(header)
    if missing or not ({"time_s", "timestamp"} & set(header)):
        raise InputError(
            Problem(path, (), "missing columns: " + ", ".join(sorted(missing) or ["time_s"]))
        )
    max_axles = 1
    while f"w{max_axles + 1}_kg" in header:
        max_axles += 1
    n = len(rows)
    time = np.zeros(n)
    lane = np.zeros(n, int)
    speed = np.zeros(n)
    cls = np.zeros(n, int)
    loads = np.full((n, max_axles), np.nan)
    spacings = np.full((n, max(max_axles - 1, 0)), np.nan)
    origin = None
    for r, row in enumerate(rows):
        where = f"{path}: truck {r + 1}"
        try:
            if "time_s" in row and row["time_s"] not in (None, ""):
                time[r] = _number(row["time_s"], f"{where}, time_s")
            else:
                stamp = _dt.datetime.fromisoformat(row["timestamp"])
                if origin is None:
                    origin = stamp.replace(hour=0, minute=0, second=0, microsecond=0)
                time[r] = (stamp - origin).total_seconds()
            name = row["lane"].strip()
            if name in lanes:
                lane[r] = lanes.index(name)
            elif name.isdigit() and 1 <= int(name) <= len(lanes):
                lane[r] = int(name) - 1
            else:
                raise ValueError(f"{where}, lane: {name!r} is none of {', '.join(lanes)}")
            speed[r] = _number(row["speed_kmh"], f"{where}, speed_kmh") / 3.6
            k = int(_number(row["n_axles"], f"{where}, n_axles"))
            if not 1 <= k <= max_axles:
                raise ValueError(f"{where}, n_axles: {k} outside 1..{max_axles}")
            for a in range(k):
                loads[r, a] = _number(row[f"w{a + 1}_kg"], f"{where}, w{a + 1}_kg") * G
            for a in range(k - 1):
                spacings[r, a] = _number(row[f"s{a + 1}_m"], f"{where}, s{a + 1}_m")
            wanted = (row.get("class") or "").strip()
            match = [i for i, (c, m) in enumerate(classes) if (c == wanted if wanted else m == k)]
            if not match:
                raise ValueError(
                    f"{where}: no fleet class "
                    + (f"named {wanted!r}" if wanted else f"with {k} axles")
                )
            cls[r] = match[0]
            if classes[cls[r]][1] != k:
                raise ValueError(f"{where}: class {wanted!r} has {classes[cls[r]][1]} axles")
        except (ValueError, KeyError, TypeError) as exc:
            raise InputError(Problem(path, (), str(exc))) from None
    if np.any(time < 0) or np.any(speed <= 0) or np.any(loads[~np.isnan(loads)] <= 0):
        raise InputError(Problem(path, (), "times must be >= 0 s, speeds and loads > 0"))
    if spacings.size and np.any(spacings[~np.isnan(spacings)] <= 0):
        raise InputError(Problem(path, (), "axle spacings must be > 0 m"))
    digest = hashlib.sha256(raw).hexdigest()
    return WimTable(time, lane, speed, cls, loads, spacings, digest)


def wim_table(traffic, path: str | None = None) -> WimTable:
    """The WIM table at ``path`` (else the traffic file's ``wim``, relative to it), read
    against the traffic file's lanes and classes."""
    from pathlib import Path

    spec = traffic.spec
    if path is None:  # the traffic file's, relative to it
        p = Path(spec.wim).expanduser()
        if not p.is_absolute():
            p = traffic.document.base_dir / p
        path = str(p)
    return read_wim(
        path,
        [lane.name for lane in spec.lanes],
        [(c.name, m.n_axles) for c, m in zip(spec.fleet, traffic.classes, strict=True)],
    )


def replay_stream(
    traffic, days: float | None, path: str | None = None
) -> tuple[Stream, str, float]:
    """The stream of a WIM table (``path``, else the traffic file's ``wim``): (stream, table
    digest, whole days it spans). With ``days``, only the trucks of the first ``days`` days.
    """
    t = wim_table(traffic, path)
    span = max(1.0, math.ceil(float(np.max(t.time)) / DAY + 1e-12)) if len(t.time) else 1.0
    duration = (days if days is not None else span) * DAY
    keep = t.time < duration
    width = max(m.n_axles for m in traffic.classes)
    loads = np.full((len(t.time), width), np.nan)
    spac = np.full((len(t.time), width - 1), np.nan)
    loads[:, : min(width, t.axle_loads.shape[1])] = t.axle_loads[:, :width]
    spac[:, : min(width - 1, t.spacings.shape[1])] = t.spacings[:, : width - 1]
    stream = replay(
        t.time[keep],
        t.lane[keep],
        t.cls[keep],
        t.speed[keep],
        t.gross_weight[keep],
        loads[keep],
        spac[keep],
        duration,
    )
    return stream, t.digest, span


def _normal(x: np.ndarray) -> dict:
    x = x[~np.isnan(x)]
    std = float(np.std(x, ddof=1)) if len(x) > 1 else 0.0
    if std <= 1e-9 * max(abs(float(np.mean(x))), 1.0):
        return {"distribution": "fixed", "value": float(np.mean(x))}
    lo, hi = float(np.min(x)), float(np.max(x))
    return {"distribution": "normal", "mean": float(np.mean(x)), "std": std, "low": lo, "high": hi}


def fit_fleet(table: WimTable, lane_names: list[str], classes: list[tuple[str, str, int]]) -> dict:
    """Lanes and fleet of a traffic file fitted to ``table``.

    ``classes``: (name, model, axles) of the classes to fit (each needs trucks in the table).
    The flows are trucks per hour over the record's span (from 0 s to its last truck,
    rounded up to whole hours); a record of one whole day or more gives each lane its 24
    hourly flows instead (the mean count of each hour of the day over the record's whole
    days), when every lane has trucks in them.
    """
    hours = max(1.0, math.ceil(float(np.max(table.time)) / 3600.0))
    lanes = [
        {"name": name, "flow": float(np.sum(table.lane == j)) / hours}
        for j, name in enumerate(lane_names)
    ]
    days = math.floor(float(np.max(table.time)) / DAY)
    if days >= 1:
        whole = table.time < days * DAY
        hour = (np.floor(table.time[whole] / 3600.0) % 24).astype(int)
        hourly = [
            np.bincount(hour[table.lane[whole] == j], minlength=24) / days
            for j in range(len(lane_names))
        ]
        if all(h.sum() > 0 for h in hourly):
            for lane, h in zip(lanes, hourly, strict=True):
                lane["flow"] = [float(v) for v in h]
    fleet = []
    for k, (name, model, n) in enumerate(classes):
        rows = table.cls == k
        if not np.any(rows):
            continue
        loads = table.axle_loads[rows, :n]
        shares = loads / loads.sum(axis=1, keepdims=True)
        mean = shares.mean(axis=0)
        var = shares.var(axis=0, ddof=1) if len(shares) > 1 else np.zeros(n)
        entry = {
            "name": name,
            "model": model,
            "share": float(np.mean(rows)),
            "gross_weight": _normal(loads.sum(axis=1)),
            "axle_shares": {"mean": mean.tolist()},
            "speed": _normal(table.speed[rows]),
        }
        if n > 1 and np.sum(var) > 0:
            entry["axle_shares"]["concentration"] = float(
                max(np.sum(mean * (1 - mean)) / np.sum(var) - 1.0, 1.0)
            )
        if n > 1:
            entry["spacings"] = [_normal(table.spacings[rows, i]) for i in range(n - 1)]
        fleet.append(entry)
    return {"lanes": lanes, "fleet": fleet}
