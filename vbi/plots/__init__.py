"""Figures of results files, drawn with matplotlib's Agg canvas (the ``plot`` extra).

A results file says what it holds in its root ``kind`` attribute; :data:`PLOTTERS` maps
each kind to the module that draws it, so that ``vbi plot FILE`` serves crossings
(``kind = "crossing"``, :mod:`vbi.plots.crossing`) and any other kind registered here
(batch studies). A plotter module provides::

    FIGURES: dict[str, str]                      # figure name -> one-line description
    figures(path, what) -> dict[str, Figure]     # the requested figures of the file
                                                 # (what=None: every one with something
                                                 # to show)

matplotlib is imported only when a figure is drawn; figures are made without pyplot, so
drawing never changes the interactive backend of the calling program.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from vbi.errors import InputError, Problem, UsageError

__all__ = ["FIGSIZE", "PLOTTERS", "new_figure", "plot_file", "plotter", "require_matplotlib"]

#: File kind -> plotter module.
PLOTTERS: dict[str, str] = {"crossing": "vbi.plots.crossing", "study": "vbi.plots.study"}

#: Size of every figure: inches and dots per inch (1000 x 600 pixels).
FIGSIZE = (10.0, 6.0)
DPI = 100


def require_matplotlib() -> ModuleType:
    """matplotlib, or an InputError that names the ``plot`` extra."""
    try:
        import matplotlib
    except ImportError:
        raise InputError(
            Problem(
                "matplotlib",
                (),
                "not installed; plots need the plot extra: pip install 'vbi-sim[plot]'",
            )
        ) from None
    return matplotlib


def new_figure(rows: int = 1, sharex: bool = False, cols: int = 1) -> tuple[Any, list[Any]]:
    """A :class:`matplotlib.figure.Figure` on an Agg canvas with ``rows`` x ``cols`` axes
    (listed row by row)."""
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=False).ravel()
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return fig, list(axes)


def plotter(path: str | os.PathLike) -> ModuleType:
    """The plotter module for the kind of the file at ``path``."""
    from vbi.io.hdf5 import file_kind

    kind = file_kind(path)
    if kind not in PLOTTERS:
        raise InputError(
            Problem(
                str(path),
                (),
                f"no plots for files of kind {kind!r}; known kinds: {', '.join(PLOTTERS)}",
            )
        )
    return importlib.import_module(PLOTTERS[kind])


def _targets(path: Path, names: Sequence[str], out: Path | None) -> list[Path]:
    if out is None:
        return [path.with_name(f"{path.stem}-{n}.png") for n in names]
    if len(names) == 1:
        return [out]
    return [out.with_name(f"{out.stem}-{n}{out.suffix or '.png'}") for n in names]


def plot_file(
    path: str | os.PathLike,
    out: str | os.PathLike | None = None,
    what: Sequence[str] | None = None,
) -> list[Path]:
    """Draw the figures of a results file and save them, one file per figure.

    Parameters
    ----------
    path : path
        A vbi HDF5 file (a crossing, or any kind in :data:`PLOTTERS`).
    out : path, optional
        With one figure, the file to write (format from its suffix: png, svg, pdf);
        with several, ``OUT-STEM-<name>.SUFFIX`` beside it; missing directories are
        created. Default: ``<stem>-<name>.png`` next to the results file.
    what : sequence of str, optional
        Figure names (default: every figure of the kind).

    Returns
    -------
    list of pathlib.Path
        The files written, in the order of ``what``.
    """
    from vbi.io.atomic import atomic_path

    require_matplotlib()
    module = plotter(path)
    names = list(what) if what else list(module.FIGURES)
    unknown = [n for n in names if n not in module.FIGURES]
    if unknown:
        raise UsageError(
            Problem(
                "--what",
                (),
                f"unknown figure {unknown[0]!r}; expected one of: {', '.join(module.FIGURES)}",
            )
        )
    names = list(dict.fromkeys(names))
    _check_formats(_targets(Path(path), names, _path(out)))
    # without --what, each plotter draws the figures that have something to show
    figures = module.figures(path, names if what else None)
    names = list(figures)
    targets = _targets(Path(path), names, _path(out))
    written = []
    for name, target in zip(names, targets, strict=True):
        target.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(target) as tmp:
            figures[name].savefig(tmp, format=target.suffix.lstrip(".").lower())
        written.append(target)
    return written


def _check_formats(targets: Sequence[Path]) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    known = FigureCanvasAgg.get_supported_filetypes()
    for target in targets:
        if target.suffix.lstrip(".").lower() not in known:
            raise InputError(
                Problem(
                    "-o",
                    (),
                    f"cannot write figures as {target.suffix or 'files without a suffix'} "
                    f"({target}); use one of: {', '.join('.' + k for k in sorted(known))}",
                )
            )


def _path(out: str | os.PathLike | None) -> Path | None:
    return None if out is None else Path(out)
