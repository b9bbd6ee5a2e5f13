"""``vbi compare CASE``: run a case with several coupling methods, report costs and differences.

Prints a table (or ``--json`` one object), writes a Markdown report (``-o``) and an overlay
figure of the midspan deflection and the contact forces of every method (``--plot``; with
``-o`` the figure goes beside the report). Figures need matplotlib (the ``plot`` extra); it is
imported only when a figure is drawn.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

from vbi.commands._common import format_table, print_json
from vbi.errors import InputError, Problem


def register(sub: argparse._SubParsersAction) -> None:
    from vbi.coupling import METHODS

    p = sub.add_parser(
        "compare",
        help="run a case with several coupling methods and compare them",
        description="Run a bridge-crossing case with every coupling method (or those of "
        "--methods) on the same discretisation and report, per method: deflection DAF per "
        "sensor, contact-force extremes, the largest differences of the deflection and "
        "contact-force histories relative to the reference method, iterations, "
        f"factorisations and wall time. Methods: {', '.join(METHODS)}.",
    )
    p.add_argument("case", metavar="CASE", help="case file (YAML)")
    p.add_argument(
        "--methods", metavar="A,B,...", help="comma-separated coupling methods (default: all)"
    )
    p.add_argument(
        "--reference",
        default="lagrange",
        metavar="METHOD",
        help="the method the others are measured against (default: lagrange)",
    )
    p.add_argument("--json", action="store_true", help="print the comparison as one JSON object")
    p.add_argument("-o", "--output", metavar="REPORT.md", help="write a Markdown report")
    p.add_argument(
        "--plot", metavar="FIG.png", help="overlay figure of deflection and contact forces"
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a case key, e.g. --set solver.dt=0.002 (repeatable)",
    )
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bars on stderr (default: when stderr is a terminal)",
    )
    p.set_defaults(func=run)


def _matplotlib():
    try:
        import matplotlib
    except ImportError:
        raise InputError(
            Problem(
                "--plot",
                (),
                "matplotlib is not installed; figures need the plot extra: "
                "pip install 'vbi-sim[plot]'",
            )
        ) from None
    return matplotlib


def _check_figure_path(path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    known = FigureCanvasAgg.get_supported_filetypes()
    if path.suffix.lstrip(".").lower() not in known:
        raise InputError(
            Problem(
                "--plot",
                (),
                f"cannot write figures as {path.suffix or 'files without a suffix'} ({path}); "
                f"use one of: {', '.join('.' + k for k in sorted(known))}",
            )
        )


def overlay_figure(comparison):
    """A matplotlib Figure (Agg canvas) overlaying every method's histories.

    Rows: the deflection (mm) at the first sensor with a non-zero static deflection (the
    midspan by default); every wheel's contact force (kN), in the colour of its method; and
    the differences to the reference, |Δw| and |Δλ| over the reference's peak, on a log scale.
    """
    _matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 8.0), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    top, middle, bottom = fig.subplots(3, 1, sharex=True)
    ref = comparison.runs[comparison.reference].results
    sensor = next((s for s in ref.sensors if np.any(s.deflection_static)), ref.sensors[0])
    w_ref = ref.sensor(sensor.name).deflection
    w_peak = max(float(np.abs(w_ref).max()), 1e-300)
    f_peak = max(float(np.nanmax(np.abs(ref.contact_force))), 1e-300)
    tiny = 1e-17  # below double precision: where a difference is exactly zero
    for k, (name, run) in enumerate(comparison.runs.items()):
        r = run.results
        style = {"color": f"C{k}", "lw": 1.0, "ls": "-" if k == 0 else "--"}
        w = r.sensor(sensor.name).deflection
        top.plot(r.t, 1e3 * w, label=name, **style)
        for i in range(r.contact_force.shape[1]):
            middle.plot(r.t, r.contact_force[:, i] / 1e3, label=name if i == 0 else None, **style)
        if name != comparison.reference:
            dw = np.abs(w - w_ref) / w_peak
            df = np.nanmax(np.abs(r.contact_force - ref.contact_force), axis=1) / f_peak
            bottom.semilogy(r.t, np.maximum(dw, tiny), color=f"C{k}", lw=1.0, label=f"{name} w")
            bottom.semilogy(
                r.t, np.maximum(df, tiny), color=f"C{k}", lw=0.8, ls=":", label=f"{name} force"
            )
    top.set_ylabel(f"deflection at {sensor.name} (mm)")
    middle.set_ylabel("contact force (kN)")
    bottom.set_ylabel(f"difference / peak of\n{comparison.reference} (relative)")
    bottom.set_xlabel("time (s)")
    for ax in (top, middle, bottom):
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:  # beside the axes, never over the histories
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    fig.suptitle(f"{comparison.case_name}: coupling methods (reference {comparison.reference})")
    return fig


def _save_figure(comparison, path: Path) -> None:
    from vbi.io.atomic import atomic_path

    fig = overlay_figure(comparison)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".").lower())


def _write_report(comparison, out: Path, figure: Path | None) -> tuple[Path | None, list[str]]:
    """Write the Markdown report (and, without ``figure``, its own figure beside it).

    Returns the figure linked from the report (None if matplotlib is missing) and warnings.
    """
    from vbi.compare import markdown_report
    from vbi.io.atomic import atomic_path

    warnings = []
    if figure is None:
        try:
            _matplotlib()
            figure = out.with_name(f"{out.stem}-overlay.png")
            _save_figure(comparison, figure)
        except InputError:
            warnings.append("report without figure: matplotlib is not installed (plot extra)")
    link = None if figure is None else Path(os.path.relpath(figure, out.parent)).as_posix()
    with atomic_path(out) as tmp:
        Path(tmp).write_text(markdown_report(comparison, link), encoding="utf-8")
    return figure, warnings


def _print_table(comparison) -> None:
    from vbi.compare import summary_table

    print(
        f"case {comparison.case_name}: {comparison.steps} steps of {comparison.dt:g} s, "
        f"reference {comparison.reference}"
    )
    print(format_table(*summary_table(comparison)))


def run(args: argparse.Namespace) -> int:
    from vbi.checks import load_case
    from vbi.commands.run import progress_bar
    from vbi.compare import compare, parse_methods

    methods = None if args.methods is None else parse_methods(args.methods)
    parse_methods([args.reference], "--reference")
    figure = Path(args.plot) if args.plot else None
    if figure is not None:
        _matplotlib()
        _check_figure_path(figure)
    case = load_case(args.case, args.overrides)
    closers = []

    def progress(name: str):
        update, close = progress_bar(args.progress)
        closers.append(close)
        return update

    try:
        comparison = compare(case, methods, args.reference, progress=progress)
    finally:
        for close in closers:
            close()
    if figure is not None:
        _save_figure(comparison, figure)
    notes = [f"{name} not run: {why}" for name, why in comparison.skipped.items()]
    if args.output:
        figure, more = _write_report(comparison, Path(args.output), figure)
        notes += more
    for name, r in comparison.runs.items():
        notes += [f"{name}: {w}" for w in r.results.warnings]
    if args.json:
        for note in notes:
            print(f"warning: {note}", file=sys.stderr)
        print_json(comparison.to_dict())
        return 0
    _print_table(comparison)
    for note in notes:
        print(f"warning: {note}")
    if args.output:
        print(f"\nreport: {args.output}")
    if figure is not None:
        print(f"figure: {figure}")
    return 0
