"""Run one case with several coupling methods and measure how far apart they land.

The case is prepared once (bridge, vehicles, road, wheel histories, the coupled system), so
every method marches exactly the same discrete problem; each runs through
:func:`vbi.pipeline.run_prepared` (its march timed alone). Against the reference method
(default ``lagrange``) each method gets

* ``deflection``: max over the sensors whose reference deflection is not identically zero of
  max_t |w(t) − w_ref(t)| / max_t |w_ref(t)| (with the default sensors of a one-span bridge,
  the midspan deflection);
* ``contact_force``: max over wheels and times of |λ − λ_ref| / max |λ_ref| (the reference's
  peak over every wheel).

Iterations are reported per step (``{"mean", "max"}``) for per-step iterative methods, as
``{"sweeps": n}`` for whole-history iteration, and as None for direct methods.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vbi.case import Case
from vbi.coupling import METHODS
from vbi.errors import InputError, Problem, RunError, UsageError
from vbi.results import Results

__all__ = [
    "Comparison",
    "MethodRun",
    "compare",
    "iteration_summary",
    "markdown_report",
    "max_rel_diff",
    "parse_methods",
    "summary_table",
]


@dataclass(frozen=True)
class MethodRun:
    """One method's run of the compared case.

    Attributes
    ----------
    name : str
        Coupling method.
    results : Results
    wall_s : float
        Wall time of the march (s).
    factorizations : int
    iterations : dict or None
        ``{"mean", "max"}`` per step, ``{"sweeps": n}``, or None.
    max_rel_diff : dict
        ``{"deflection", "contact_force"}`` relative to the reference (dimensionless).
    """

    name: str
    results: Results
    wall_s: float
    factorizations: int
    iterations: dict | None
    max_rel_diff: dict[str, float]

    def to_dict(self) -> dict[str, Any]:
        """The entry of this method in ``vbi compare --json``."""
        return {
            "summary": self.results.summary(),
            "max_rel_diff": dict(self.max_rel_diff),
            "wall_s": self.wall_s,
            "factorizations": self.factorizations,
            "iterations": self.iterations,
        }


@dataclass(frozen=True)
class Comparison:
    """Every method's run of one case, and the reference they are measured against."""

    case_name: str
    reference: str
    dt: float
    steps: int
    runs: dict[str, MethodRun]
    skipped: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The object printed by ``vbi compare --json``."""
        return {
            "case": self.case_name,
            "dt_s": self.dt,
            "steps": self.steps,
            "reference": self.reference,
            "methods": {name: run.to_dict() for name, run in self.runs.items()},
            "skipped": dict(self.skipped),
        }


def parse_methods(text: str | Sequence[str] | None, option: str = "--methods") -> tuple[str, ...]:
    """Method names from ``"a,b,c"`` (or a sequence); None means every registered method.

    Raises
    ------
    UsageError
        (an InputError) On an empty list or an unknown name (the message lists the known methods).
    """
    if text is None:
        return tuple(METHODS)
    names = text.split(",") if isinstance(text, str) else list(text)
    names = [n.strip() for n in names if n.strip()]
    if not names:
        raise UsageError(Problem(option, (), f"no method given; known: {', '.join(METHODS)}"))
    for name in names:
        if name not in METHODS:
            raise UsageError(
                Problem(
                    option,
                    (),
                    f"unknown coupling method {name!r}; known: {', '.join(METHODS)}",
                )
            )
    return tuple(dict.fromkeys(names))


def iteration_summary(results: Results) -> dict | None:
    """Iterations of a run: per step ``{"mean", "max"}``, ``{"sweeps": n}`` or None."""
    if results.iterations is not None and len(results.iterations):
        its = results.iterations
        return {"mean": float(np.mean(its)), "max": int(np.max(its))}
    if results.sweeps is not None:
        return {"sweeps": int(results.sweeps)}
    return None


def _rel(a: np.ndarray, ref: np.ndarray) -> float:
    peak = float(np.nanmax(np.abs(ref), initial=0.0))
    if peak == 0.0:
        return float("nan")
    return float(np.nanmax(np.abs(np.asarray(a) - ref), initial=0.0)) / peak


def max_rel_diff(results: Results, reference: Results) -> dict[str, float]:
    """Largest differences of deflection and contact-force histories, relative to the reference.

    Returns
    -------
    dict
        ``deflection``: max over sensors (with a non-zero reference deflection) of the largest
        difference divided by the reference's peak |deflection| there; ``contact_force``: the
        largest difference over every wheel divided by the reference's peak |force|.
        Dimensionless; NaN when there is nothing to compare.
    """
    diffs = [
        _rel(s.deflection, r.deflection)
        for s, r in zip(results.sensors, reference.sensors, strict=True)
        if np.any(r.deflection)
    ]
    return {
        "deflection": max(diffs) if diffs else float("nan"),
        "contact_force": _rel(results.contact_force, reference.contact_force),
    }


def compare(
    case: Case,
    methods: Sequence[str] | None = None,
    reference: str = "lagrange",
    *,
    progress: Callable[[str], Callable[[int, int], None] | None] | None = None,
) -> Comparison:
    """Run ``case`` with every method and measure each against ``reference``.

    Parameters
    ----------
    case : Case
    methods : sequence of str, optional
        Coupling methods; default every registered method. The reference is run (and
        reported, first) even if not listed; the others follow in the order given.
    reference : str
        The method the others are measured against.
    progress : callable, optional
        ``progress(method)`` returns the ``progress(done, total)`` callback of that method's
        march (or None).

    Raises
    ------
    InputError
        An unknown method, or one that cannot run the case.
    RunError
        A method that did not converge (with ``solver.on_nonconvergence: fail``).

    With the default list, a method that cannot run the case or does not converge is left
    out and named, with the reason, in :attr:`Comparison.skipped`; a method asked for by
    name, or the reference, raises.
    """
    from vbi.coupling import options_from
    from vbi.pipeline import run_prepared
    from vbi.prepare import prepare

    explicit = methods is not None
    names = list(parse_methods(methods))
    (reference,) = parse_methods([reference], "--reference")
    if reference in names:
        names.remove(reference)
    names.insert(0, reference)
    prep = prepare(case)
    runs: dict[str, MethodRun] = {}
    skipped: dict[str, str] = {}
    ref_results = None
    for name in names:
        callback = progress(name) if progress is not None else None
        try:
            results = run_prepared(prep, name, options_from(name, case.solver), progress=callback)
        except (InputError, RunError) as exc:  # the method's own reason is the cause
            reason = str(exc.__cause__ or exc)
            if not (explicit or name == reference):
                skipped[name] = reason
                continue
            if isinstance(exc, RunError):
                raise
            raise InputError(Problem("--methods", (), f"{name}: {reason}")) from None
        if name == reference:
            ref_results = results
        runs[name] = MethodRun(
            name,
            results,
            results.wall_s,
            int(results.factorizations),
            iteration_summary(results),
            max_rel_diff(results, ref_results),
        )
    return Comparison(case.name, reference, prep.dt, prep.system.n_steps, runs, skipped)


def _text(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, float | np.floating) else str(value)


def _iterations_text(it: dict | None) -> str:
    if it is None:
        return "-"
    if "sweeps" in it:
        return f"{it['sweeps']} sweeps"
    return f"{it['mean']:.3g} / {it['max']}"


def summary_table(comparison: Comparison) -> tuple[list[str], list[list[Any]]]:
    """Header and rows of the comparison table (one row per method).

    Columns: deflection DAF per sensor, contact-force extremes on the bridge (kN), largest
    relative differences to the reference, iterations (mean / max per step, or sweeps),
    factorisations, wall time (s) and time per step (µs).
    """
    first = next(iter(comparison.runs.values())).results
    sensors = [s.name for s in first.sensors]
    header = [
        "method",
        *(f"DAF {n}" for n in sensors),
        "F min [kN]",
        "F max [kN]",
        "max diff defl",
        "max diff force",
        "iterations",
        "factorizations",
        "wall [s]",
        "per step [us]",
    ]
    rows = []
    for name, run in comparison.runs.items():
        summary = run.results.summary()
        wheels = summary["wheels"]
        lows = [w["min_n"] for w in wheels if w["min_n"] is not None]
        highs = [w["max_n"] for w in wheels if w["max_n"] is not None]
        rows.append(
            [
                name,
                *(summary["sensors"][n]["deflection"]["daf"] for n in sensors),
                min(lows) / 1e3 if lows else "-",
                max(highs) / 1e3 if highs else "-",
                f"{run.max_rel_diff['deflection']:.2e}",
                f"{run.max_rel_diff['contact_force']:.2e}",
                _iterations_text(run.iterations),
                run.factorizations,
                run.wall_s,
                run.wall_s / max(comparison.steps, 1) * 1e6,
            ]
        )
    return header, rows


def markdown_report(comparison: Comparison, figure: str | None = None) -> str:
    """The comparison as Markdown: the table, notes on the columns, and the overlay figure.

    ``figure`` is the path of the overlay figure relative to the report (omitted if None).
    """
    header, rows = summary_table(comparison)
    lines = [
        f"# Coupling methods compared: {comparison.case_name}",
        "",
        f"{comparison.steps} steps of {comparison.dt:g} s; reference method "
        f"`{comparison.reference}`.",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ]
    lines += ["| " + " | ".join(_text(v) for v in row) + " |" for row in rows]
    lines += [
        "",
        "DAF: dynamic over static extreme of the deflection at each sensor. F min/max: contact-"
        "force extremes over every wheel while on the bridge. Max diff: largest difference of "
        "the deflection histories at the sensors and of the contact-force histories, relative "
        f"to the peak of `{comparison.reference}`. Iterations: mean / max per step, or "
        "whole-history sweeps.",
    ]
    for name, reason in comparison.skipped.items():
        lines += ["", f"`{name}` was not run: {reason}"]
    if figure is not None:
        lines += ["", f"![midspan deflection and contact forces of every method]({figure})"]
    return "\n".join(lines) + "\n"
