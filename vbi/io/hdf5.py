"""The results file: one crossing in HDF5, written atomically, read back as :class:`Results`.

The layout is documented in ``docs/results-format.md`` (format version
:data:`FORMAT_VERSION`). In short: root attributes say what the file is (``kind =
"crossing"``), which vbi wrote it and when, with which seeds; ``/case`` is the exact case
YAML; ``/time`` and ``/output_time`` are dimension scales; ``/bridge``, ``/sensors``,
``/wheels``, ``/vehicles/<i>`` hold the labelled histories; ``/summary`` is the JSON of
``vbi run --json``. Every dataset has a ``units`` attribute.

This module writes; :mod:`vbi.io.reader` reads (its functions are re-exported here), and
:mod:`vbi.io.layout` holds what both must agree on.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from vbi.io.atomic import InterruptGuard, write_bytes
from vbi.io.h5util import dataset, stamp, string_dataset, to_json
from vbi.io.layout import (
    FILE_KEYS,
    FORMAT,
    FORMAT_VERSION,
    KIND,
    SENSOR_QUANTITIES,
    dof_unit,
    node_dof_map,
)
from vbi.io.reader import file_kind, load_embedded_case, load_results
from vbi.results import DAF_MIN_STATIC_FRACTION, Results

__all__ = [
    "FILE_KEYS",
    "FORMAT",
    "FORMAT_VERSION",
    "KIND",
    "SENSOR_QUANTITIES",
    "file_kind",
    "load_embedded_case",
    "load_results",
    "write_results",
]


# --------------------------------------------------------------------------- writing


def write_results(
    results: Results,
    path: str | os.PathLike,
    *,
    float32: bool = False,
    case: Any = None,
) -> Path:
    """Write ``results`` to the HDF5 file ``path`` atomically.

    Parameters
    ----------
    results : vbi.results.Results
    path : path
        The target file; replaced only once the new file is complete. Missing directories
        are created. The file is built in memory and written with
        :func:`vbi.io.atomic.write_bytes`: a full disk is an ``OSError`` (``ENOSPC``) before
        anything is written, and Ctrl-C during the write raises ``KeyboardInterrupt`` once the
        temporary file is removed; either way an existing ``path`` is kept. The caller takes
        the output's lock (:func:`vbi.io.lock.output_lock`) where other writers may run.
    float32 : bool
        Store the bridge field histories (``/bridge/deflection``, ``/bridge/dofs``) in single
        precision (halves the largest datasets; relative rounding 6e-8). Everything else is
        float64.
    case : vbi.case.Case, optional
        The case that produced the results: its directory, so that the embedded case can be
        re-run with its relative references. Without it the directory comes from
        ``results.info`` when the results were loaded from a file.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with InterruptGuard() as guard:
        image = io.BytesIO()
        with h5py.File(image, "w", track_order=True, libver=("v108", "v108")) as f:
            _write_root(f, results, case)
            time, time_out = _write_time(f, results)
            _write_bridge(f, results, time_out, float32)
            _write_sensors(f, results, time)
            _write_wheels(f, results, time)
            _write_vehicles(f, results, time)
            _write_events(f, results)
            _write_envelope(f, results)
        guard.check()
        write_bytes(path, image.getbuffer(), guard)
    return path


def _write_root(f: h5py.File, r: Results, case: Any) -> None:

    if case is not None:
        case_dir, case_source = str(case.document.base_dir), str(case.source)
    else:
        case_dir = str(r.info.get("case_dir") or "")
        case_source = str(r.info.get("case_source") or "")
    a = f.attrs
    stamp(a, KIND, FORMAT, FORMAT_VERSION)
    a["case_name"] = r.case_name
    a["case_source"] = case_source
    a["case_dir"] = case_dir
    a["coupling"] = r.coupling
    a["dt_s"] = float(r.dt)
    a["steps"] = int(r.steps)
    a["factorizations"] = int(r.factorizations)
    a["wall_s"] = float(r.wall_s)
    a["seeds"] = to_json(r.seeds)
    a["info"] = to_json({k: v for k, v in r.info.items() if k not in FILE_KEYS})
    string_dataset(f, "case", r.case_text, description="the case, YAML (overrides applied)")
    summary = string_dataset(f, "summary", to_json(r.summary()), description="vbi run --json")
    summary.attrs["format"] = "json"
    string_dataset(f, "warnings", list(r.warnings), description="warnings of the run")


def _write_time(f: h5py.File, r: Results) -> tuple[h5py.Dataset, h5py.Dataset]:
    time = dataset(f, "time", r.t, "s", description="time of every step")
    time.make_scale("time")
    out = dataset(f, "output_time", r.t_out, "s", description="times of the bridge fields")
    out.make_scale("output_time")
    return time, out


def _write_bridge(f, r: Results, time_out, float32: bool) -> None:
    g = f.create_group("bridge")
    node_x = dataset(g, "node_x", r.node_x, "m", description="node positions")
    node_x.make_scale("node_x")
    dataset(g, "points", r.mesh_points, "m", description="export mesh points (x, y, z), z up")
    cells = g.create_group("cells", track_order=True)
    for kind, conn in r.mesh_cells:
        dataset(cells, kind, np.asarray(conn, np.int64), "1", description="point indices")
    store = np.float32 if float32 else np.float64
    dataset(
        g,
        "deflection",
        r.node_deflection,
        "m",
        dims=(time_out, node_x),
        description="nodal deflections at the output times",
        positive="up",
        dtype=store,
    )
    dof = None
    names = list(r.bridge_dof_names)
    if names and len(names) == r.bridge_dofs.shape[1]:
        dof = string_dataset(g, "dof", names, scale="dof", description="free DOFs")
        units = list(r.bridge_dof_units) or [dof_unit(n) for n in names]
        string_dataset(g, "dof_units", units, description="unit of each DOF")
        dof_map = node_dof_map(names, r.node_x.size)
        if dof_map is not None:
            dataset(
                g, "dof_map", dof_map, "1", description="free DOF of (w, theta) per node; -1 fixed"
            )
    dataset(
        g,
        "dofs",
        r.bridge_dofs,
        "m, rad (see dof_units)",
        # both axes labelled or neither (netCDF readers refuse a mix)
        dims=(time_out, dof) if dof is not None else (),
        description="free-DOF displacements at the output times",
        positive="up, counterclockwise",
        dtype=store,
    )


def _write_sensors(f, r: Results, time) -> None:
    g = f.create_group("sensors")
    name = string_dataset(g, "sensor", [s.name for s in r.sensors], scale="sensor")
    dataset(g, "x", [s.x for s in r.sensors], "m", dims=(name,), description="sensor positions")
    n_t = r.t.size
    for key, units, positive, text in SENSOR_QUANTITIES:
        if r.sensors and key not in r.sensors[0].histories:  # a field the model lacks
            continue
        values = np.stack([s.histories[key] for s in r.sensors], axis=1) if r.sensors else []
        values = np.asarray(values, float).reshape(n_t, len(r.sensors))
        dataset(g, key, values, units, dims=(time, name), description=text, positive=positive)


def _write_wheels(f, r: Results, time) -> None:
    g = f.create_group("wheels")
    ws = r.wheels
    label = string_dataset(g, "wheel", [w.label for w in ws], scale="wheel")
    dataset(g, "vehicle", [w.vehicle for w in ws], "1", dims=(label,), dtype=np.int64)
    dataset(g, "axle", [w.axle for w in ws], "1", dims=(label,), dtype=np.int64)
    string_dataset(g, "side", [w.side or "" for w in ws], description="left, right or empty")
    dataset(
        g,
        "static_force",
        [w.static_load for w in ws],
        "N",
        dims=(label,),
        description="static wheel load",
        positive="compression",
    )
    dims = (time, label)
    dataset(g, "x", r.wheel_x, "m", dims=dims, description="wheel positions")
    dataset(
        g,
        "on_bridge",
        r.wheel_on_bridge,
        "1",
        dims=dims,
        description="1 while the wheel is on the bridge",
        dtype=np.uint8,
    )
    dataset(
        g,
        "contact_force",
        r.contact_force,
        "N",
        dims=dims,
        description="total contact force",
        positive="compression",
    )
    dataset(g, "road_elevation", r.road_elevation, "m", dims=dims, positive="up")


def _write_vehicles(f, r: Results, time) -> None:
    g = f.create_group("vehicles", track_order=True)
    g.attrs["count"] = len(r.vehicle_dofs)
    what = (("displacement", ""), ("velocity", "/s"), ("acceleration", "/s^2"))
    for i, (names, history) in enumerate(zip(r.vehicle_dof_names, r.vehicle_dofs, strict=True)):
        v = g.create_group(str(i))
        dof = string_dataset(v, "dof", list(names), scale="dof")
        units = [dof_unit(n) for n in names]
        string_dataset(v, "dof_units", units, description="unit of each displacement DOF")
        for k, (key, per) in enumerate(what):
            dataset(
                v,
                key,
                np.asarray(history)[:, k, :],
                f"m{per}, rad{per} (see dof_units)",
                dims=(time, dof),
                positive="up, counterclockwise",
            )


def _write_events(f, r: Results) -> None:
    g = f.create_group("lift_off")
    ev = r.lift_off
    dataset(g, "wheel", [e.wheel for e in ev], "1", dtype=np.int64, description="wheel index")
    dataset(g, "t_start", [e.t_start for e in ev], "s", dtype=np.float64)
    dataset(g, "t_end", [e.t_end for e in ev], "s", dtype=np.float64)
    dataset(g, "on_bridge", [e.on_bridge for e in ev], "1", dtype=np.uint8)
    dataset(
        g,
        "airborne",
        [e.airborne for e in ev],
        "1",
        dtype=np.uint8,
        description="1: unilateral contact, the wheel flew (zero force)",
    )
    dataset(
        g,
        "landing",
        [e.landing for e in ev],
        "s",
        dtype=np.float64,
        description="first time in contact again (NaN: airborne at the end)",
    )
    dataset(
        g,
        "distance",
        [e.distance for e in ev],
        "m",
        dtype=np.float64,
        description="distance travelled airborne",
    )
    if r.iterations is not None:
        dataset(f, "iterations", r.iterations, "1", dtype=np.int64, description="per step")


def _write_envelope(f, r: Results) -> None:
    env = r.envelope
    if env is None:
        return
    g = f.create_group("envelope", track_order=True)
    g.attrs["daf_min_static_fraction"] = DAF_MIN_STATIC_FRACTION
    x = dataset(g, "x", env.x, "m", description="positions along the bridge (mesh nodes)")
    x.make_scale("envelope_x")
    for key, e in env.quantities.items():
        q = g.create_group(key)
        q.attrs["units"] = e.units
        q.attrs["static_reference"] = e.reference
        for name, values, text in (
            ("dynamic_max", e.dynamic_max, "largest dynamic value over time"),
            ("dynamic_min", e.dynamic_min, "smallest dynamic value over time"),
            ("static_max", e.static_max, "largest quasi-static value over time"),
            ("static_min", e.static_min, "smallest quasi-static value over time"),
        ):
            if values is not None:
                dataset(q, name, values, e.units, dims=(x,), description=text)
        if e.dynamic_max is not None:
            dataset(q, "daf", e.daf(), "1", dims=(x,), description="DAF; NaN where undefined")
