"""Figures of one crossing: deflection, moment, contact forces, envelope, road, vehicle.

Each ``draw_<name>(results, fig, axes)`` fills axes made by :func:`vbi.plots.new_figure`;
:func:`figures` reads the results file once and draws the requested ones. Units on the
axes: deflections and road heights in mm, moments in kN m, forces in kN, positions in m,
times in s, accelerations in m/s² or rad/s².
"""

from __future__ import annotations

import math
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
}

#: A wheel (unsprung) DOF of the general vehicle: y_1, y_2L, y_3R, ...
_WHEEL_DOF = re.compile(r"^y_(\d+)([LR]?)$")
#: A body DOF of the general vehicle: y_T, theta_S, beta_T, ...
_BODY_DOF = re.compile(r"^(y|theta|beta)_([TS])$")
_MOTION = {"y": "bounce", "theta": "pitch", "beta": "roll"}
_BODY = {"T": "tractor", "S": "trailer"}

#: Where every legend goes: outside the axes, to their right (never over the data).
LEGEND = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "fontsize": "small",
          "borderaxespad": 0.0}  # fmt: skip


def _title(fig, r: Results, what: str) -> None:
    fig.suptitle(f"{r.case_name}: {what}")


def _bridge_extent(ax, r: Results) -> None:
    """Shade the bridge [0, L] on an axis of positions x."""
    ax.axvspan(r.node_x[0], r.node_x[-1], color="0.93", zorder=0, label="bridge")


def _on_bridge_times(ax, r: Results, label: bool = True) -> None:
    """Shade the times during which a wheel is on the bridge, on an axis of times t."""
    on = np.flatnonzero(np.asarray(r.wheel_on_bridge).any(axis=1))
    if on.size:
        ax.axvspan(r.t[on[0]], r.t[on[-1]], color="0.93", zorder=0,
                   label="wheels on the bridge" if label else None)  # fmt: skip


def _legend(ax, loc: str | None = None) -> None:
    """The legend of ``ax`` beside it, outside the data (``loc`` is kept for callers)."""
    if ax.get_legend_handles_labels()[1]:
        ax.legend(**LEGEND)


def _style_keys(ax) -> None:
    """Legend entries for the line styles: solid dynamic, dashed static."""
    ax.plot([], [], color="0.2", label="dynamic")
    ax.plot([], [], color="0.2", ls="--", label="static")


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
        c = f"C{k % 10}"
        for ax, x in ((top, r.t), (bottom, front)):
            ax.plot(x, 1e3 * s.deflection, color=c, label=f"{s.name} (x = {s.x:g} m)")
            ax.plot(x, 1e3 * s.deflection_static, color=c, ls="--")
    _style_keys(top)
    top.set_xlabel("time (s)")
    bottom.set_xlabel("position of the front axle of vehicle 1 (m)")
    _on_bridge_times(top, r)
    _bridge_extent(bottom, r)
    for ax in axes:
        ax.set_ylabel("deflection (mm)")
    _legend(top)
    _legend(bottom)


def draw_moment(r: Results, fig, axes) -> None:
    _title(fig, r, "bending moment at the sensors (sagging positive)")
    (ax,) = axes
    for k, s in enumerate(_sensors_with(r, "moment_static")):
        c = f"C{k % 10}"
        ax.plot(r.t, 1e-3 * s.moment, color=c, label=f"{s.name} (x = {s.x:g} m)")
        ax.plot(r.t, 1e-3 * s.moment_static, color=c, ls="--")
    _style_keys(ax)
    _on_bridge_times(ax, r)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("bending moment (kN m)")
    _legend(ax)


#: Panels of the contact figure: one per axle up to this many, else one per vehicle.
MAX_AXLE_PANELS = 6


def _contact_groups(r: Results) -> list[tuple[str, list[int]]]:
    """(panel title, wheel indices) of the contact figure's panels."""
    axles = sorted({(w.vehicle, w.axle) for w in r.wheels})
    by = axles if len(axles) <= MAX_AXLE_PANELS else sorted({v for v, _ in axles})
    if len(by) > MAX_AXLE_PANELS:
        return [("every wheel", list(range(len(r.wheels))))]
    groups = []
    for key in by:
        if isinstance(key, tuple):
            wheels = [i for i, w in enumerate(r.wheels) if (w.vehicle, w.axle) == key]
            groups.append((f"vehicle {key[0] + 1}, axle {key[1] + 1}", wheels))
        else:
            wheels = [i for i, w in enumerate(r.wheels) if w.vehicle == key]
            groups.append((f"vehicle {key + 1}", wheels))
    return groups


def _contact_layout(r: Results) -> tuple[int, int]:
    n = len(_contact_groups(r))
    return (n, 1) if n <= 2 else (math.ceil(n / 2), 2)


def draw_contact(r: Results, fig, axes) -> None:
    _title(fig, r, "contact forces (compression positive)")
    groups = _contact_groups(r)
    per_axle = all(len({r.wheels[i].axle for i in g}) == 1 for _, g in groups) and len(groups) > 1
    for ax, (title, wheels) in zip(axes, groups, strict=False):
        ax.set_title(title, fontsize="medium")
        for j, i in enumerate(wheels):
            w = r.wheels[i]
            c = {"left": "C0", "right": "C3"}.get(w.side, "C0") if per_axle else f"C{j % 10}"
            label = (w.side or "wheel") if per_axle else w.name.removeprefix(f"{title}, ")
            ax.plot(r.t, 1e-3 * r.contact_force[:, i], color=c, lw=1.1, label=label)
            ax.axhline(1e-3 * w.static_load, color=c, ls="--", lw=0.8)
        _on_bridge_times(ax, r, label=False)
        ax.set_ylabel("force (kN)")
        if not per_axle:
            ax.plot([], [], color="0.4", ls="--", lw=0.8, label="static load")
            _legend(ax)
    for ax in axes[len(groups) :]:
        ax.remove()  # an odd number of panels: no empty one
    shown = axes[: len(groups)]
    for ax in shown[-2 if len(groups) > 2 else -1 :]:
        ax.set_xlabel("time (s)")
        ax.xaxis.set_tick_params(labelbottom=True)
    if per_axle:  # the same entries in every panel: one legend for the figure
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch

        sides = sorted({r.wheels[i].side or "wheel" for _, g in groups for i in g})
        handles = [
            Line2D([], [], color={"left": "C0", "right": "C3"}.get(side, "C0"), label=side)
            for side in sides
        ]
        handles += [
            Line2D([], [], color="0.4", ls="--", lw=0.8, label="static load"),
            Patch(color="0.93", label="wheels on the bridge"),
        ]
        fig.legend(handles=handles, loc="outside right upper", fontsize="small")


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
_ENVELOPE = (("deflection", 1e3, "deflection (mm)"), ("moment", 1e-3, "moment (kN m)"),
             ("shear", 1e-3, "shear (kN)"))  # fmt: skip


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
        if i == 0:
            _legend(ax)
    axes[-1].set_xlabel("position along the bridge (m)")


def draw_road(r: Results, fig, axes) -> None:
    _title(fig, r, "road profile under the wheels")
    (ax,) = axes
    _bridge_extent(ax, r)
    for k, (names, x, z) in enumerate(_road_profiles(r)):
        label = " and ".join(names) + (" wheels" if names[0] != "every" else " wheel")
        ax.plot(x, 1e3 * z, color=f"C{k}", lw=1, label=label)
    ax.set_xlabel("position x (m)")
    ax.set_ylabel("road elevation (mm)")
    _legend(ax)


def _road_profiles(r: Results) -> list[tuple[list[str], np.ndarray, np.ndarray]]:
    """(track names, x, elevation) of each distinct profile under the wheels."""
    sides: dict[str, list[int]] = {}
    for i, w in enumerate(r.wheels):
        sides.setdefault(w.side or "every", []).append(i)
    profiles: list[tuple[list[str], np.ndarray, np.ndarray]] = []
    for side, wheels in sides.items():
        x, z = _samples(r.wheel_x[:, wheels], r.road_elevation[:, wheels])
        same = [p for p in profiles if np.array_equal(p[1], x) and np.array_equal(p[2], z)]
        if same:
            same[0][0].append(side)
        else:
            profiles.append(([side], x, z))
    return profiles


def _samples(x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The (x, elevation) samples of several wheels merged, sorted by x, repeats dropped."""
    x, z = np.ravel(x), np.ravel(z)
    order = np.argsort(x, kind="stable")
    x, keep = np.unique(x[order], return_index=True)
    return x, z[order][keep]


def dof_words(name: str) -> str:
    """A vehicle DOF in words: ``y_T`` tractor bounce, ``theta_S`` trailer pitch, ``y_2L``
    axle 2 left (axles numbered from 1, as in the DOF names)."""
    body = _BODY_DOF.match(name)
    if body:
        return f"{_BODY[body.group(2)]} {_MOTION[body.group(1)]}"
    wheel = _WHEEL_DOF.match(name)
    if wheel:
        side = {"L": " left", "R": " right"}.get(wheel.group(2), "")
        return f"axle {wheel.group(1)}{side}"
    return {"y": "bounce"}.get(name, name)


def _vehicle_panels(r: Results) -> list[tuple[str, list[tuple[int, int]]]]:
    """(axis label, [(vehicle, DOF)]) of every non-empty panel: body translations, body
    rotations, axle (unsprung) translations."""
    panels: dict[str, list[tuple[int, int]]] = {}
    for v, names in enumerate(r.vehicle_dof_names):
        for j, name in enumerate(names):
            if _WHEEL_DOF.match(name):
                key = "axle (unsprung) acceleration (m/s²)"
            elif dof_unit(name) == "rad":
                key = "body pitch, roll acceleration (rad/s²)"
            else:
                key = "body vertical acceleration (m/s²)"
            panels.setdefault(key, []).append((v, j))
    order = ("body vertical acceleration (m/s²)", "body pitch, roll acceleration (rad/s²)",
             "axle (unsprung) acceleration (m/s²)")  # fmt: skip
    return [(k, panels[k]) for k in order if k in panels]


def draw_vehicle(r: Results, fig, axes) -> None:
    _title(fig, r, "vehicle accelerations")
    several = len(r.vehicle_dof_names) > 1
    for ax, (label, dofs) in zip(axes, _vehicle_panels(r), strict=True):
        for k, (v, j) in enumerate(dofs):
            name = dof_words(r.vehicle_dof_names[v][j])
            text = f"vehicle {v + 1}: {name}" if several else name
            ax.plot(r.t, r.vehicle_dofs[v][:, 2, j], lw=1, color=f"C{k % 10}", label=text)
        _on_bridge_times(ax, r)
        ax.set_xlim(r.t[0], r.t[-1])
        ax.set_ylabel(label.replace(" acceleration", "\nacceleration"))
        _legend(ax)
    axes[-1].set_xlabel("time (s)")


def unavailable(r: Results, name: str) -> str | None:
    """Why figure ``name`` has nothing to show for ``r`` (None if it has)."""
    if name == "vehicle" and not _vehicle_panels(r):
        return "the vehicles have no degrees of freedom (moving forces)"
    if name == "road" and not np.any(np.asarray(r.road_elevation)):
        return "the road is smooth (zero elevation under every wheel)"
    return None


#: Figure name -> (layout: (rows, columns) or a function of the results, sharex, drawing).
_DRAW: dict[str, tuple[Any, bool, Callable[..., None]]] = {
    "deflection": ((2, 1), False, draw_deflection),
    "moment": ((1, 1), False, draw_moment),
    "contact": (_contact_layout, True, draw_contact),
    "envelope": ((3, 1), True, draw_envelope),
    "road": ((1, 1), False, draw_road),
    "vehicle": (lambda r: (max(1, len(_vehicle_panels(r))), 1), True, draw_vehicle),
}


def draw(results: Results, name: str) -> Any:
    """The figure ``name`` (a key of :data:`FIGURES`) of ``results``."""
    from vbi.plots import new_figure

    layout, sharex, func = _DRAW[name]
    rows, cols = layout(results) if callable(layout) else layout
    fig, axes = new_figure(rows, sharex, cols=cols)
    func(results, fig, axes)
    return fig


def figures(path: str | os.PathLike, what: Sequence[str] | None) -> dict[str, Any]:
    """The figures ``what`` of the crossing results file at ``path``; ``None``: every figure
    that has something to show (no road figure for a smooth road, no vehicle figure for
    moving forces). A figure asked for by name that has nothing to show is an error."""
    from vbi.errors import InputError, Problem
    from vbi.io.hdf5 import load_results

    results = load_results(path)
    out = {}
    for name in what if what is not None else FIGURES:
        reason = unavailable(results, name)
        if reason is None:
            out[name] = draw(results, name)
        elif what is not None:
            raise InputError(Problem(str(path), (), f"no {name} figure: {reason}"))
    return out
