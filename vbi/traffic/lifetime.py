"""Lifetime statistics of a traffic results file: per sensor and load effect, the events'
static and dynamic extremes, their daily maxima, the extreme-value fits and the assessment
DAF (:mod:`vbi.traffic.extremes`).

Blocks are whole days of the stream by default (day ``d`` holds the events whose first
truck arrives in [d, d + 1) days), or ``block_hours`` long; the fraction of a block left
over at the end of the stream is not a block, and a block without events (or whose events
all failed) is left out and counted.
"""

from __future__ import annotations

import math

import numpy as np

from vbi.batch.stats import StudyTable
from vbi.traffic.extremes import assessment_daf, block_maxima

__all__ = ["BOOTSTRAP_STREAM", "LOAD_EFFECTS", "event_effects", "lifetime_statistics"]

#: Load effects: name -> (static column, dynamic column) of the study table.
LOAD_EFFECTS = {
    "moment": ("moment_static", "moment_dynamic"),
    "deflection": ("deflection_static", "deflection_dynamic"),
}

#: Second entropy word of the bootstrap's generator.
BOOTSTRAP_STREAM = 0xB007_57A9


def event_effects(table: StudyTable, sensor: str, effect: str) -> tuple[np.ndarray, np.ndarray]:
    """Per row: static and dynamic extremes in the sense of the static extreme (magnitudes
    of the static extreme, the dynamic one with the same sign convention); NaN for failed
    events."""
    s_col, d_col = LOAD_EFFECTS[effect]
    static = np.asarray(table.sensors[sensor][s_col], float)
    dynamic = np.asarray(table.sensors[sensor][d_col], float)
    sign = np.where(static < 0, -1.0, 1.0)
    ok = table.ok
    return np.where(ok, sign * static, np.nan), np.where(ok, sign * dynamic, np.nan)


def lifetime_statistics(
    table: StudyTable,
    days: float,
    *,
    distribution: str = "gumbel",
    return_period_years: float = 1000.0,
    days_per_year: float = 250.0,
    block_hours: float = 24.0,
    bootstrap: int = 500,
    confidence: float = 0.95,
    entropy: int = 0,
) -> list[dict]:
    """Per sensor and load effect: the block maxima and the assessment DAF.

    Blocks are ``block_hours`` long (a day by default); a year has ``days_per_year`` days of
    traffic, so ``days_per_year · 24 / block_hours`` blocks.
    """
    block = np.floor(np.asarray(table.values["t_s"], float) / (3600.0 * block_hours))
    block = block.astype(int)
    n_blocks = math.floor(days * 24.0 / block_hours + 1e-9)
    per_year = days_per_year * 24.0 / block_hours
    out = []
    for k, sensor in enumerate(table.sensors):
        for j, effect in enumerate(LOAD_EFFECTS):
            static, dynamic = event_effects(table, sensor, effect)
            entry = {
                "sensor": sensor,
                "effect": effect,
                "events": int(np.sum(~np.isnan(static))),
                "max_static": float(np.nanmax(static)) if np.any(~np.isnan(static)) else None,
                "max_dynamic": float(np.nanmax(dynamic)) if np.any(~np.isnan(dynamic)) else None,
                "blocks": n_blocks,
            }
            ms = block_maxima(static, block, n_blocks)
            md = block_maxima(dynamic, block, n_blocks)
            entry["empty_blocks"] = int(np.sum(np.isnan(ms)))
            entry["block_max_static"] = ms.tolist()
            entry["block_max_dynamic"] = md.tolist()
            seed = np.random.SeedSequence((int(entropy), BOOTSTRAP_STREAM), spawn_key=(k, j))
            try:
                entry.update(
                    assessment_daf(
                        ms,
                        md,
                        distribution,
                        return_period_years,
                        per_year,
                        bootstrap,
                        confidence,
                        seed,
                    )
                )
                entry["fitted_blocks"] = entry["blocks"]
                entry["blocks"] = n_blocks
            except ValueError as exc:
                entry["assessment_daf"] = None
                entry["why_not"] = str(exc)
            entry["return_period_years"] = return_period_years
            entry["days_per_year"] = days_per_year
            entry["block_hours"] = block_hours
            out.append(entry)
    return out
