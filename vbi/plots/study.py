"""Figures of a study file (``kind = "study"``): DAF against the swept parameter, histograms.

The swept parameter on the x axis is the first numeric grid key (a key with "speed" in it
first); every combination of the other grid keys and every sensor is one line: the median
DAF per grid point, a band from the 5 % to the 95 % percentile, and the maximum as crosses.
A study without a numeric grid key plots each run against its first numeric drawn key.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from vbi.batch.stats import QUANTITIES, StudyTable, daf_statistics, read_table
from vbi.plots import new_figure

__all__ = ["FIGURES", "figures"]

#: Figure name -> what it shows.
FIGURES: dict[str, str] = {
    "daf": "DAF against the swept parameter: median, 5-95 % band and maximum per grid point",
    "histogram": "histograms of the DAF of every successful run",
}

#: Lines drawn at most per axis (the rest would not be readable).
MAX_LINES = 12

_LABEL = {"deflection": "DAF of the deflection", "moment": "DAF of the bending moment"}


def _numeric(table: StudyTable, key: str) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in table.values[key])


def _x_key(table: StudyTable, keys: Sequence[str]) -> str | None:
    numeric = [k for k in keys if _numeric(table, k)]
    speed = [k for k in numeric if "speed" in k]
    return (speed or numeric or [None])[0]


def _axis_label(key: str) -> str:
    return f"{key} [m/s]" if key.endswith("speed") else key


def _describe(values: dict[str, Any]) -> str:
    return ", ".join(f"{k} = {v}" for k, v in values.items())


def _draw_daf(table: StudyTable, fig, axes) -> None:
    x_key = _x_key(table, table.grid_keys)
    if x_key is None:
        _draw_scatter(table, fig, axes)
        return
    stats = daf_statistics(table)
    for ax, quantity in zip(axes, QUANTITIES, strict=True):
        lines: dict[str, list[dict]] = {}
        for s in stats:
            if s["quantity"] != quantity:
                continue
            rest = {k: v for k, v in s["point"].items() if k != x_key}
            label = _describe({**rest, "sensor": s["sensor"]})
            lines.setdefault(label, []).append(s)
        for label, points in list(lines.items())[:MAX_LINES]:
            points.sort(key=lambda s: s["point"][x_key])
            x = np.array([s["point"][x_key] for s in points], float)
            (line,) = ax.plot(x, [s["p50"] for s in points], "o-", label=label, ms=3)
            ax.fill_between(
                x,
                [s["p5"] for s in points],
                [s["p95"] for s in points],
                color=line.get_color(),
                alpha=0.18,
                lw=0,
            )
            ax.plot(x, [s["max"] for s in points], "x", color=line.get_color(), ms=4)
        ax.set_ylabel(_LABEL[quantity])
    axes[-1].set_xlabel(_axis_label(x_key))
    axes[0].legend(fontsize="small", ncols=2, title="median, 5-95 % band, x maximum")
    fig.suptitle(f"{table.name}: DAF against {x_key}")


def _draw_scatter(table: StudyTable, fig, axes) -> None:
    x_key = _x_key(table, table.parameters)
    x = np.asarray(table.values[x_key], float) if x_key else table.index.astype(float)
    for ax, (quantity, col) in zip(axes, QUANTITIES.items(), strict=True):
        for sensor, cols in list(table.sensors.items())[:MAX_LINES]:
            ax.plot(x[table.ok], cols[col][table.ok], ".", label=sensor, ms=4)
        ax.set_ylabel(_LABEL[quantity])
    axes[-1].set_xlabel(_axis_label(x_key) if x_key else "run")
    axes[0].legend(fontsize="small")
    fig.suptitle(f"{table.name}: DAF of every run")


def _draw_histogram(table: StudyTable, fig, axes) -> None:
    x_key = _x_key(table, table.grid_keys)
    group_keys = [k for k in table.grid_keys if k != x_key and not _numeric(table, k)][:1]
    groups: dict[str, np.ndarray] = {}
    for row in np.flatnonzero(table.ok):
        label = _describe({k: table.values[k][row] for k in group_keys}) or "all runs"
        groups.setdefault(label, []).append(row)
    sensor = next(iter(table.sensors), None)
    for ax, (quantity, col) in zip(axes, QUANTITIES.items(), strict=True):
        if sensor is not None:
            values = table.sensors[sensor][col]
            finite = values[np.isfinite(values)]
            bins = np.histogram_bin_edges(finite, bins="auto") if finite.size else 10
            for label, rows in list(groups.items())[:MAX_LINES]:
                data = values[np.asarray(rows)]
                ax.hist(data[np.isfinite(data)], bins=bins, histtype="step", lw=1.5, label=label)
        ax.set_xlabel(_LABEL[quantity] + (f" at {sensor}" if sensor else ""))
        ax.set_ylabel("runs")
    axes[0].legend(fontsize="small")
    fig.suptitle(f"{table.name}: DAF of {int(table.ok.sum())} runs")


_DRAW = {"daf": _draw_daf, "histogram": _draw_histogram}


def figures(path: str | os.PathLike, what: Sequence[str] | None) -> dict[str, Any]:
    """The figures ``what`` (None: all) of the study file at ``path``."""
    table = read_table(path)
    out = {}
    for name in what if what is not None else FIGURES:
        fig, axes = new_figure(2)
        _DRAW[name](table, fig, axes)
        out[name] = fig
    return out
