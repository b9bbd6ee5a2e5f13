"""Figures of one crossing: deflection, moment, contact forces, envelope, road, vehicle.

Each ``draw_<name>(results, fig, axes)`` fills axes made by :func:`vbi.plots.new_figure`;
:func:`figures` reads the results file once and draws the requested ones. Units on the
axes: deflections and road heights in mm, moments in kN m, forces in kN, positions in m,
times in s, accelerations in m/s² or rad/s².
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from vbi.io.layout import dof_unit
from vbi.results import Results

__all__ = ["FIGURES", "draw", "figures"]

#: Figure name -> what it shows (the ``--what`` choices, in default order).
FIGURES: dict[str, str] = {
    "deflection": "deflection at the sensors, dynamic and static, against time and front axle",
    "moment": "bending moment at the sensors, dynamic and static, against time",
    "contact": "contact force of every wheel against time, with its static value",
    "envelope": "envelopes of deflection, moment and shear along the bridge, dynamic and static",
    "road": "road profile under the wheels",
    "vehicle": "vehicle body accelerations against time",
    "deck": "the bridge's deflection at the time of its extreme: a map over a deck (plan), "
    "the deflected line of a beam",
}

#: A wheel (unsprung) DOF of the general vehicle: y_1, y_2L, y_3R, ...
_WHEEL_DOF = re.compile(r"^y_\d+[LR]?$")


def _title(fig, r: Results, what: str) -> None:
    fig.suptitle(f"{r.case_name}: {what}")


def _bridge_extent(ax, r: Results) -> None:
    """Shade the bridge [0, L] on an axis of positions x."""
    ax.axvspan(r.node_x[0], r.node_x[-1], color="0.93", zorder=0, label="bridge")


def _on_bridge_times(ax, r: Results) -> None:
    """Shade the times during which a wheel is on the bridge, on an axis of times t."""
    on = np.flatnonzero(np.asarray(r.wheel_on_bridge).any(axis=1))
    if on.size:
        ax.axvspan(r.t[on[0]], r.t[on[-1]], color="0.93", zorder=0, label="wheels on the bridge")


def _legend(ax, loc: str) -> None:
    """A legend at ``loc``, or beside the axes when it would hide too much of them."""
    if len(ax.get_legend_handles_labels()[0]) > 6:
        ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize="small")
    else:
        ax.legend(loc=loc, fontsize="small")


def _sensors_with(r: Results, static: str) -> list:
    """Sensors whose static history of ``static`` is not identically zero."""
    return [s for s in r.sensors if np.any(getattr(s, static))] or list(r.sensors)


def _front_axle(r: Results) -> int:
    """Index of the lead vehicle's front wheel."""
    lead = [i for i, w in enumerate(r.wheels) if w.vehicle == 0 and w.axle == 0]
    return lead[0] if lead else 0


def draw_deflection(r: Results, fig, axes) -> None:
    _title(fig, r, "deflection at the sensors")
    front = r.wheel_x[:, _front_axle(r)]
    top, bottom = axes
    for k, s in enumerate(_sensors_with(r, "deflection_static")):
        c = f"C{k}"
        for ax, x in ((top, r.t), (bottom, front)):
            ax.plot(x, 1e3 * s.deflection, color=c, label=f"{s.name} (x = {s.x:g} m) dynamic")
            ax.plot(x, 1e3 * s.deflection_static, color=c, ls="--", label=f"{s.name} static")
    top.set_xlabel("time t [s]")
    bottom.set_xlabel("front axle position x [m]")
    _on_bridge_times(top, r)
    _bridge_extent(bottom, r)
    for ax in axes:
        ax.set_ylabel("deflection [mm]")
        _legend(ax, "lower right")


def draw_moment(r: Results, fig, axes) -> None:
    _title(fig, r, "bending moment at the sensors (sagging positive)")
    (ax,) = axes
    for k, s in enumerate(_sensors_with(r, "moment_static")):
        ax.plot(r.t, 1e-3 * s.moment, color=f"C{k}", label=f"{s.name} (x = {s.x:g} m) dynamic")
        ax.plot(r.t, 1e-3 * s.moment_static, color=f"C{k}", ls="--", label=f"{s.name} static")
    _on_bridge_times(ax, r)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("bending moment [kN m]")
    _legend(ax, "upper right")


def draw_contact(r: Results, fig, axes) -> None:
    _title(fig, r, "contact forces (compression positive)")
    (ax,) = axes
    axles = sorted({(w.vehicle, w.axle) for w in r.wheels})
    for i, w in enumerate(r.wheels):
        c = f"C{axles.index((w.vehicle, w.axle)) % 10}"
        ls = "-." if w.side == "right" else "-"
        ax.plot(r.t, 1e-3 * r.contact_force[:, i], color=c, ls=ls, lw=1.1, label=w.label)
        ax.axhline(1e-3 * w.static_load, color=c, ls="--", lw=0.8)
    ax.plot([], [], color="0.4", ls="--", lw=0.8, label="static load")
    _on_bridge_times(ax, r)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("contact force [kN]")
    ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize="small")


def _sensor_marks(ax, r: Results, label: bool) -> None:
    for s in r.sensors:
        ax.axvline(s.x, color="0.5", ls=":", lw=1)
        if label:
            ax.annotate(
                s.name,
                (s.x, 0.97),
                xycoords=("data", "axes fraction"),
                ha="center",
                va="top",
                fontsize="small",
                color="0.3",
                bbox={"boxstyle": "round", "fc": "white", "ec": "none", "alpha": 0.8},
            )


#: Envelope panels: key, scale, axis label.
_ENVELOPE = (("deflection", 1e3, "deflection [mm]"), ("moment", 1e-3, "moment [kN m]"),
             ("shear", 1e-3, "shear [kN]"))  # fmt: skip


def _envelope_lines(r: Results, n: int) -> list[np.ndarray]:
    """Index sets of the envelope points along each longitudinal line, sorted by x: one for a
    beam; one per distinct y (to 1 mm) for a surface deck's mesh."""
    points = np.asarray(r.mesh_points, float)
    x = np.asarray(r.envelope.x, float) if r.envelope is not None else r.node_x
    if points.shape[0] != n or not np.any(points[:, 1]):
        return [np.argsort(x, kind="stable")]
    y = np.round(points[:, 1], 3)
    return [np.flatnonzero(y == v)[np.argsort(x[y == v], kind="stable")] for v in np.unique(y)]


def draw_envelope(r: Results, fig, axes) -> None:
    _title(fig, r, "envelopes along the bridge: dynamic (band) and static (lines)")
    env = r.envelope
    for i, (ax, (key, scale, label)) in enumerate(zip(axes, _ENVELOPE, strict=True)):
        e = None if env is None else env.quantities.get(key)
        if e is not None and e.dynamic_max is not None:
            lines = _envelope_lines(r, len(env.x))
            for k, idx in enumerate(lines):
                x = env.x[idx]
                first = k == 0
                ax.fill_between(
                    x, scale * e.dynamic_min[idx], scale * e.dynamic_max[idx], color="C0",
                    alpha=0.25, label="dynamic range" if first else None,
                )  # fmt: skip
                ax.plot(x, scale * e.static_max[idx], color="C1", lw=1,
                        label="static max" if first else None)  # fmt: skip
                ax.plot(x, scale * e.static_min[idx], color="C2", lw=1,
                        label="static min" if first else None)  # fmt: skip
        elif key == "deflection" and np.size(r.node_deflection):  # a format-1 file
            w = scale * np.asarray(r.node_deflection, float)
            x = r.node_x
            ax.fill_between(x, w.min(axis=0), w.max(axis=0), color="C0", alpha=0.25,
                            label="dynamic range")  # fmt: skip
        else:
            ax.text(0.5, 0.5, f"no {key} envelope in this file", ha="center", va="center",
                    transform=ax.transAxes, color="0.4")  # fmt: skip
        _sensor_marks(ax, r, label=i == 0)
        ax.set_xlim(float(np.min(r.node_x)), float(np.max(r.node_x)))
        if i == 0:
            low_y, high_y = ax.get_ylim()
            ax.set_ylim(low_y, high_y + 0.15 * (high_y - low_y))  # room for the sensor names
        ax.set_ylabel(label)
        if ax.get_legend_handles_labels()[1]:
            _legend(ax, "lower right")
    axes[-1].set_xlabel("position along the bridge x [m]")


def draw_road(r: Results, fig, axes) -> None:
    _title(fig, r, "road profile under the wheels")
    (ax,) = axes
    _bridge_extent(ax, r)
    sides: dict[str, list[int]] = {}
    for i, w in enumerate(r.wheels):
        sides.setdefault(w.side or "all", []).append(i)
    profiles: list[tuple[list[str], np.ndarray, np.ndarray]] = []
    for side, wheels in sides.items():
        x, z = _samples(r.wheel_x[:, wheels], r.road_elevation[:, wheels])
        same = [p for p in profiles if np.array_equal(p[1], x) and np.array_equal(p[2], z)]
        if same:
            same[0][0].append(side)
        else:
            profiles.append(([side], x, z))
    for k, (names, x, z) in enumerate(profiles):
        label = " and ".join(names) + " wheels" + (" (identical)" if len(names) > 1 else "")
        ax.plot(x, 1e3 * z, color=f"C{k}", lw=1, label=label)
    ax.set_xlabel("position x [m]")
    ax.set_ylabel("road elevation [mm]")
    _legend(ax, "upper right")


def _samples(x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The (x, elevation) samples of several wheels merged, sorted by x, repeats dropped."""
    x, z = np.ravel(x), np.ravel(z)
    order = np.argsort(x, kind="stable")
    x, keep = np.unique(x[order], return_index=True)
    return x, z[order][keep]


def draw_vehicle(r: Results, fig, axes) -> None:
    _title(fig, r, "vehicle body accelerations")
    lines, rotations = axes
    for v, (names, history) in enumerate(zip(r.vehicle_dof_names, r.vehicle_dofs, strict=True)):
        for j, name in enumerate(names):
            if _WHEEL_DOF.match(name):
                continue
            ax = rotations if dof_unit(name) == "rad" else lines
            ax.plot(r.t, history[:, 2, j], lw=1, label=f"vehicle {v}: {name}")
    lines.set_ylabel("vertical [m/s²]")
    rotations.set_ylabel("pitch, roll [rad/s²]")
    rotations.set_xlabel("time t [s]")
    no_dofs = not any(len(names) for names in r.vehicle_dof_names)
    for ax, what in ((lines, "vertical"), (rotations, "pitch or roll")):
        _on_bridge_times(ax, r)
        ax.set_xlim(r.t[0], r.t[-1])
        if ax.lines:
            _legend(ax, "upper right")
        else:
            text = "moving forces have no DOFs" if no_dofs else f"no {what} body DOF"
            ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.4")


def draw_deck(r: Results, fig, axes) -> None:
    """The bridge's deflection (mm) at the output time of its largest deflection anywhere: a
    map over a deck's surface cells (plan view), the deflected line of a beam."""
    ax = axes[0]
    w = np.asarray(r.node_deflection, float)
    if w.size == 0:
        _title(fig, r, "deflection at the time of the extreme")
        ax.text(0.5, 0.5, "no bridge history in this file", ha="center", va="center",
                transform=ax.transAxes, color="0.4")  # fmt: skip
        return
    flat = int(np.argmax(np.abs(w)))
    k, peak = int(np.unravel_index(flat, w.shape)[0]), float(w.flat[flat])
    title = f"deflection at t = {r.t_out[k]:.3f} s (largest {1e3 * peak:.3g} mm)"
    cells = [np.asarray(c) for kind, c in (r.mesh_cells or ()) if kind == "quad"]
    p = np.asarray(r.mesh_points, float)
    if not cells:  # a line model: the deflected line
        order = np.argsort(p[:, 0])
        ax.plot(p[order, 0], 1e3 * w[k][order], color="C0")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("deflection [mm], up")
        _title(fig, r, title)
        return
    ax.grid(False)
    quads = np.concatenate(cells)
    triangles = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    shade = ax.tripcolor(p[:, 0], p[:, 1], triangles, 1e3 * w[k], shading="gouraud")
    fig.colorbar(shade, ax=ax, label="deflection [mm], up")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m], left")
    _title(fig, r, "deck " + title)


#: Figure name -> (number of stacked axes, whether they share x, drawing function).
_DRAW: dict[str, tuple[int, bool, Callable[..., None]]] = {
    "deflection": (2, False, draw_deflection),
    "moment": (1, False, draw_moment),
    "contact": (1, False, draw_contact),
    "envelope": (3, True, draw_envelope),
    "road": (1, False, draw_road),
    "vehicle": (2, True, draw_vehicle),
    "deck": (1, False, draw_deck),
}


def draw(results: Results, name: str) -> Any:
    """The figure ``name`` (a key of :data:`FIGURES`) of ``results``."""
    from vbi.plots import new_figure

    rows, sharex, func = _DRAW[name]
    fig, axes = new_figure(rows, sharex)
    func(results, fig, axes)
    return fig


def figures(path: str | os.PathLike, what: Sequence[str]) -> dict[str, Any]:
    """The figures ``what`` of the crossing results file at ``path``."""
    from vbi.io.hdf5 import load_results

    results = load_results(path)
    return {name: draw(results, name) for name in what}
