"""``vbi plot FILE [-o FIG.png] [--what NAME ...]``: figures of a results file."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    from vbi.plots.crossing import FIGURES

    names = "; ".join(f"{k}: {v}" for k, v in FIGURES.items())
    # (the study figures' module imports the batch engine: named here, not imported)
    study = "daf: DAF against the swept parameter with 5-95 % bands; histogram: DAF histograms"
    p = sub.add_parser(
        "plot",
        help="figures of a results file (needs the plot extra)",
        description="Draw the figures of a results file (HDF5 from vbi run or vbi batch). "
        "Without -o, one PNG per figure next to the file, named FILE-STEM-NAME.png. Figures "
        f"of a crossing: {names}. Figures of a study: {study}. Needs matplotlib: "
        "pip install 'vbi-sim[plot]'.",
    )
    p.add_argument("file", metavar="FILE", help="results file of a crossing or a study (HDF5)")
    p.add_argument(
        "-o",
        "--output",
        metavar="FIG.png",
        help="the figure file (format from the suffix: png, svg, pdf); with several "
        "figures, FIG-NAME.png for each",
    )
    p.add_argument(
        "--what",
        nargs="+",
        metavar="NAME",
        help="figures to draw (default: all)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from vbi.errors import InputError, Problem
    from vbi.plots import plot_file

    try:
        written = plot_file(args.file, args.output, args.what)
    except OSError as exc:
        raise InputError(Problem(exc.filename or args.file, (), exc.strerror or str(exc))) from None
    for path in written:
        print(path)
    return 0
