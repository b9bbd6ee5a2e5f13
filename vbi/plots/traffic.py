"""Figures of a traffic run (``vbi traffic --plot PREFIX``): event DAF against the static
effect, and the block maxima on Gumbel probability paper with the fitted distributions.

Gumbel paper: the reduced variate −ln(−ln p) on the x axis, with p = i / (n + 1) the
plotting position of the i-th smallest of n maxima (Gumbel 1958); a Gumbel distribution is
a straight line there, a GEV a curve. The characteristic value's reduced variate is marked.
"""

from __future__ import annotations

import numpy as np

from vbi.batch.stats import StudyTable
from vbi.plots import new_figure
from vbi.plots.crossing import LEGEND
from vbi.traffic.extremes import Fit
from vbi.traffic.lifetime import event_effects

__all__ = ["traffic_figures"]

_UNIT = {"moment": ("MN m", 1e-6), "deflection": ("mm", 1e3)}


def _daf_figure(table: StudyTable, sensor: str, effect: str):
    fig, (ax,) = new_figure(1)
    unit, scale = _UNIT[effect]
    static, dynamic = event_effects(table, sensor, effect)
    n = np.asarray(table.values["n_trucks"], float)
    ok = ~np.isnan(static) & (static > 0)
    for k in sorted({int(v) for v in n[ok]}):
        pick = ok & (n == k)
        label = f"{k} truck" + ("s" if k > 1 else "")
        ax.scatter(static[pick] * scale, dynamic[pick] / static[pick], s=6, label=label)
    ax.axhline(1.0, color="0.5", lw=0.8)
    ax.set_xlabel(f"static {effect} at {sensor} ({unit})")
    ax.set_ylabel("event DAF")
    ax.legend(**LEGEND)
    return fig


def _paper_figure(entry: dict, effect: str):
    fig, (ax,) = new_figure(1)
    unit, scale = _UNIT[effect]
    per_year = entry["days_per_year"] * 24.0 / entry["block_hours"]
    y_char = -np.log(-np.log(1.0 - 1.0 / (entry["return_period_years"] * per_year)))
    for key, label in (("static", "static"), ("dynamic", "dynamic")):
        x = np.sort(np.asarray(entry[f"block_max_{key}"], float))
        x = x[~np.isnan(x)]
        p = np.arange(1, len(x) + 1) / (len(x) + 1)
        (line,) = ax.plot(-np.log(-np.log(p)), x * scale, "o", ms=3, label=f"{label} maxima")
        fit = entry[f"{key}_fit"]
        f = Fit(fit["distribution"], tuple(fit["params"]), len(x))
        y = np.linspace(-np.log(-np.log(p[0])), y_char, 200)
        ax.plot(y, f.ppf(np.exp(-np.exp(-y))) * scale, color=line.get_color(), lw=1)
    ax.axvline(y_char, color="0.5", lw=0.8, ls="--")
    ax.set_xlabel(
        f"Gumbel reduced variate -ln(-ln p); dashed: {entry['return_period_years']:g} years"
    )
    ax.set_ylabel(f"block maximum {effect} at {entry['sensor']} ({unit})")
    ax.set_title(
        f"assessment DAF {entry['assessment_daf']:.3f} "
        f"({100 * entry['confidence']:g} %: {entry['ci'][0]:.3f} to {entry['ci'][1]:.3f})"
    )
    ax.legend(**LEGEND)
    return fig


def traffic_figures(table: StudyTable, statistics: list[dict]) -> dict:
    """Figure name -> figure: ``daf-<sensor>-<effect>`` and ``maxima-<sensor>-<effect>``
    (the latter where the maxima were fitted)."""
    out = {}
    for entry in statistics:
        sensor, effect = entry["sensor"], entry["effect"]
        out[f"daf-{sensor}-{effect}"] = _daf_figure(table, sensor, effect)
        if entry.get("assessment_daf") is not None:
            out[f"maxima-{sensor}-{effect}"] = _paper_figure(entry, effect)
    return out
