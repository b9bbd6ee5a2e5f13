"""Figures of a study file (``kind = "study"``): DAF against the swept parameter, histograms.

The swept parameter on the x axis is the first numeric grid key (a key with "speed" in it
first); every combination of the other grid keys and every sensor is one line: the median
DAF per grid point, its 5-95 % percentile range, and the maximum as crosses. With a few lines
the range is a shaded band; with more, bars beside each median (shifted a little apart), so
that the ranges stay readable. A study whose grid keys are all categorical (vehicle models,
bridges, road classes) plots the same statistics per category; a study without a grid plots
each run against its first numeric drawn key. Keys are named in words on the axes
(``vehicles[0].speed`` -> "vehicle 1 speed (m/s)").
"""

from __future__ import annotations

import os
import re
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

_LABEL = {
    "deflection": "DAF of the deflection",
    "moment": "DAF of the bending moment",
    "shear": "DAF of the shear force",
}


def _numeric(table: StudyTable, key: str) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in table.values[key])


def _x_key(table: StudyTable, keys: Sequence[str]) -> str | None:
    numeric = [k for k in keys if _numeric(table, k)]
    speed = [k for k in numeric if "speed" in k]
    return (speed or numeric or [None])[0]


#: Units of the case keys a study commonly varies (the last part of the key).
_UNITS = {"speed": "m/s", "start": "m", "acceleration": "m/s²", "gravity": "m/s²", "dt": "s",
          "free_vibration": "s", "length": "m", "height": "m", "window": "m"}  # fmt: skip
#: Bands drawn as shaded areas up to this many lines per axis; bars beyond.
MAX_BANDS = 3


def _axis_label(key: str) -> str:
    """A case key in words with its unit: ``vehicles[0].speed`` -> vehicle 1 speed (m/s)."""
    words = re.sub(r"vehicles\[(\d+)\]", lambda m: f"vehicle {int(m.group(1)) + 1}", key)
    words = re.sub(r"\[(\d+)\]", lambda m: f" {int(m.group(1)) + 1}", words)
    words = words.replace(".", " ").replace("_", " ")
    unit = _UNITS.get(key.rsplit(".", 1)[-1])
    return f"{words} ({unit})" if unit else words


def _describe(values: dict[str, Any]) -> str:
    return ", ".join(f"{_axis_label(k).split(' (')[0]} {v}" for k, v in values.items())


def _lines(stats: list[dict], quantity: str, x_key: str | None) -> dict[str, list[dict]]:
    """Statistics of ``quantity`` grouped into lines: one per sensor and combination of the
    grid keys other than ``x_key``."""
    lines: dict[str, list[dict]] = {}
    for s in stats:
        if s["quantity"] != quantity:
            continue
        rest = {k: v for k, v in s["point"].items() if k != x_key}
        label = ", ".join(filter(None, [s["sensor"], _describe(rest)]))
        lines.setdefault(label, []).append(s)
    return dict(list(lines.items())[:MAX_LINES])


def _draw_daf(table: StudyTable, fig, axes) -> None:
    x_key = _x_key(table, table.grid_keys)
    if x_key is None and table.grid_keys:
        _draw_categories(table, fig, axes)
        return
    if x_key is None:
        _draw_scatter(table, fig, axes)
        return
    stats = daf_statistics(table)
    for ax, quantity in zip(axes, QUANTITIES, strict=True):
        lines = _lines(stats, quantity, x_key)
        xs = sorted({s["point"][x_key] for points in lines.values() for s in points})
        step = float(np.min(np.diff(xs))) if len(xs) > 1 else 1.0
        bars = len(lines) > MAX_BANDS
        for k, (label, points) in enumerate(lines.items()):
            points.sort(key=lambda s: s["point"][x_key])
            x = np.array([s["point"][x_key] for s in points], float)
            if bars:  # dodge the lines apart within 40 % of the grid step
                x = x + step * 0.4 * ((k + 0.5) / len(lines) - 0.5)
            p50 = np.array([s["p50"] for s in points])
            lo, hi = np.array([s["p5"] for s in points]), np.array([s["p95"] for s in points])
            (line,) = ax.plot(x, p50, "o-", ms=3, lw=1.2, label=label)
            c = line.get_color()
            if bars:
                ax.errorbar(x, p50, yerr=[p50 - lo, hi - p50], fmt="none", ecolor=c, lw=1,
                            capsize=2)  # fmt: skip
            else:
                ax.fill_between(x, lo, hi, color=c, alpha=0.18, lw=0)
            ax.plot(x, [s["max"] for s in points], "x", color=c, ms=4)
        ax.set_ylabel(_LABEL[quantity])
        if quantity == "deflection":
            _study_legend(ax, list(lines), bars)
    axes[-1].set_xlabel(_axis_label(x_key))
    fig.suptitle(f"{table.name}: DAF against {_axis_label(x_key).split(' (')[0]}")


def _study_legend(ax, labels: list[str], bars: bool) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Line2D([], [], color=f"C{k % 10}", marker="o", ms=3, label=lab)
               for k, lab in enumerate(labels)]  # fmt: skip
    handles.append(Line2D([], [], color="0.3", marker="o", ms=3, ls="none", label="median"))
    spread = Line2D([], [], color="0.3", marker="|", ls="none", label="5-95 %") if bars else (
        Patch(color="0.3", alpha=0.25, label="5-95 %"))  # fmt: skip
    handles += [spread, Line2D([], [], color="0.3", marker="x", ls="none", label="maximum")]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small",
              borderaxespad=0.0)  # fmt: skip


def _draw_categories(table: StudyTable, fig, axes) -> None:
    """DAF per category of the first grid key (all grid keys categorical): median, 5-95 %
    range and maximum, one marker per sensor and combination of the other keys."""
    key = table.grid_keys[0]
    stats = daf_statistics(table)
    categories = list(dict.fromkeys(str(s["point"][key]) for s in stats))
    for ax, quantity in zip(axes, QUANTITIES, strict=True):
        lines = _lines(stats, quantity, key)
        for k, points in enumerate(lines.values()):
            pos = {str(s["point"][key]): s for s in points}
            x = np.array([categories.index(c) for c in pos], float)
            x = x + 0.5 * ((k + 0.5) / len(lines) - 0.5)
            p50 = np.array([s["p50"] for s in pos.values()])
            lo = np.array([s["p5"] for s in pos.values()])
            hi = np.array([s["p95"] for s in pos.values()])
            c = f"C{k % 10}"
            ax.errorbar(x, p50, yerr=[p50 - lo, hi - p50], fmt="o", color=c, ms=4, capsize=3)
            ax.plot(x, [s["max"] for s in pos.values()], "x", color=c, ms=5)
        ax.set_xticks(range(len(categories)), categories)
        ax.set_xlim(-0.6, len(categories) - 0.4)
        ax.set_ylabel(_LABEL[quantity])
        if quantity == "deflection":
            _study_legend(ax, list(lines), True)
    axes[-1].set_xlabel(_axis_label(key))
    fig.suptitle(f"{table.name}: DAF per {_axis_label(key).split(' (')[0]}")


def _draw_scatter(table: StudyTable, fig, axes) -> None:
    x_key = _x_key(table, table.parameters)
    x = np.asarray(table.values[x_key], float) if x_key else table.index.astype(float)
    for ax, (quantity, col) in zip(axes, QUANTITIES.items(), strict=True):
        for sensor, cols in list(table.sensors.items())[:MAX_LINES]:
            ax.plot(x[table.ok], cols[col][table.ok], ".", label=sensor, ms=4)
        ax.set_ylabel(_LABEL[quantity])
    axes[-1].set_xlabel(_axis_label(x_key) if x_key else "run")
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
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
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    fig.suptitle(f"{table.name}: DAF of {int(table.ok.sum())} runs")


_DRAW = {"daf": _draw_daf, "histogram": _draw_histogram}


def figures(path: str | os.PathLike, what: Sequence[str] | None) -> dict[str, Any]:
    """The figures ``what`` (None: all) of the study file at ``path``."""
    table = read_table(path)
    out = {}
    for name in what if what is not None else FIGURES:
        fig, axes = new_figure(len(QUANTITIES))
        _DRAW[name](table, fig, axes)
        out[name] = fig
    return out
