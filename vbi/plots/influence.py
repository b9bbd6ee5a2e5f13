"""The figure of ``vbi influence --plot``: an influence line along the bridge."""

from __future__ import annotations

import os

import numpy as np

__all__ = ["plot_influence"]


def plot_influence(line: dict, path: str | os.PathLike) -> None:
    """Draw the influence line ``line`` (from :func:`vbi.commands.influence.compute`) to
    ``path`` (format from its suffix), atomically."""
    from pathlib import Path

    from vbi.io.atomic import atomic_path
    from vbi.plots import new_figure

    fig, (ax,) = new_figure(1)
    x, v = np.asarray(line["x_m"]), np.asarray(line["values"])
    ax.plot(x, v, color="C0")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.axvline(line["at_m"], color="0.5", ls=":", lw=1)
    ax.set_xlim(x[0], x[-1])
    ax.set_xlabel("position of the unit downward force (m)")
    ax.set_ylabel(f"{line['quantity']} ({line['units']})")
    fig.suptitle(f"{line['bridge']}: influence line of the {line['description']} at "
                 f"x = {line['at_m']:g} m")  # fmt: skip
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format=target.suffix.lstrip(".").lower() or "png")
