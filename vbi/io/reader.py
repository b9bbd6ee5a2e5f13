"""Reading results files: :func:`load_results`, :func:`file_kind`, :func:`load_embedded_case`."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from vbi.errors import InputError, Problem
from vbi.io.h5util import from_json, read_checked, read_strings
from vbi.io.layout import FORMAT_VERSION, KIND, SENSOR_QUANTITIES
from vbi.limits import check_input_file
from vbi.results import Envelope, EnvelopeQuantity, LiftOff, Results, SensorResult, WheelInfo

__all__ = ["file_kind", "load_embedded_case", "load_results"]


def _open(path: str | os.PathLike) -> h5py.File:
    p = Path(path)
    check_input_file(p, "file", size_limit=False)
    try:
        return h5py.File(p, "r")
    except OSError as exc:
        if p.stat().st_size and _hdf5_signature(p):
            raise InputError(
                Problem(str(path), (), f"damaged HDF5 file: it does not open ({exc})")
            ) from None
        raise InputError(Problem(str(path), (), "not an HDF5 file")) from None


def _hdf5_signature(p: Path) -> bool:
    """Whether ``p`` starts with the HDF5 signature (a file HDF5 wrote)."""
    try:
        with open(p, "rb") as f:
            return f.read(8) == b"\x89HDF\r\n\x1a\n"
    except OSError:
        return False


@contextlib.contextmanager
def damaged_file_errors(path: str | os.PathLike, what: str = "results file") -> Iterator[None]:
    """Turn what h5py and the decoders raise on a truncated or corrupted file (a failed
    checksum, a missing object, bytes that do not decode) into one :class:`InputError`."""
    try:
        yield
    except InputError:
        raise
    except (
        OSError,
        KeyError,
        ValueError,
        TypeError,
        IndexError,
        AttributeError,
        RuntimeError,
    ) as exc:
        reason = " ".join(str(exc).split())[:120] or type(exc).__name__
        raise InputError(
            Problem(str(path), (), f"damaged or incomplete {what}: {reason}")
        ) from None


def _text(value: Any) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def file_kind(path: str | os.PathLike) -> str:
    """The root ``kind`` attribute of a vbi HDF5 file (``"crossing"``, ``"study"``)."""
    with damaged_file_errors(path, "vbi file"), _open(path) as f:
        kind = f.attrs.get("kind")
        if kind is None:
            raise InputError(Problem(str(path), (), "not a vbi file (no 'kind' attribute)"))
        return _text(kind)


def load_results(path: str | os.PathLike) -> Results:
    """Read a results file written by :func:`write_results`.

    Returns
    -------
    vbi.results.Results
        Equal to what was written (float32 bridge fields come back as float32). ``info``
        holds the stored solver information plus the file's metadata under
        :data:`vbi.io.layout.FILE_KEYS`: ``file``, ``format_version``, ``vbi_version``,
        ``created`` (ISO 8601, UTC), ``case_dir``, ``case_source`` and, when known,
        ``bridge_dof_map``.

    Raises
    ------
    InputError
        If the file is missing, not HDF5, not a crossing, of a newer format, or incomplete.
    """
    with damaged_file_errors(path), _open(path) as f:
        kind = _text(f.attrs.get("kind", ""))
        if kind != KIND:
            what = f"a {kind!r} file" if kind else "not a vbi results file"
            raise InputError(Problem(str(path), (), f"{what}; expected kind 'crossing'"))
        version = int(f.attrs.get("format_version", 0))
        if version > FORMAT_VERSION:
            raise InputError(
                Problem(
                    str(path),
                    (),
                    f"format version {version} is newer than this vbi reads "
                    f"({FORMAT_VERSION}); upgrade vbi",
                )
            )
        try:
            with read_checked(path):
                return _read(f, Path(path))
        except KeyError as exc:
            raise InputError(Problem(str(path), (), f"incomplete results file: {exc}")) from None


def _read(f: h5py.File, path: Path) -> Results:
    a = f.attrs
    s, w, b = f["sensors"], f["wheels"], f["bridge"]
    # a bridge model that does not offer a field (a mode file without moments) has no
    # dataset for it
    stored = [q.key for q in SENSOR_QUANTITIES if q.key in s]
    sensors = tuple(
        SensorResult(name, float(s["x"][j]), {key: s[key][:, j] for key in stored})
        for j, name in enumerate(read_strings(s["sensor"]))
    )
    wheels = tuple(
        WheelInfo(int(v), int(ax), side or None, float(load))
        for v, ax, side, load in zip(
            w["vehicle"][()],
            w["axle"][()],
            read_strings(w["side"]),
            w["static_force"][()],
            strict=True,
        )
    )
    vg = f["vehicles"]
    vehicles = [vg[str(i)] for i in range(int(vg.attrs["count"]))]
    histories = tuple(
        np.stack([v["displacement"][()], v["velocity"][()], v["acceleration"][()]], axis=1)
        for v in vehicles
    )
    lo = f["lift_off"]
    n_ev = len(lo["wheel"][()])
    air = lo["airborne"][()] if "airborne" in lo else np.zeros(n_ev)
    land = lo["landing"][()] if "landing" in lo else np.full(n_ev, np.nan)
    dist = lo["distance"][()] if "distance" in lo else np.full(n_ev, np.nan)
    events = tuple(
        LiftOff(int(i), float(t0), float(t1), bool(on), bool(a), float(ld), float(d))
        for i, t0, t1, on, a, ld, d in zip(
            lo["wheel"][()],
            lo["t_start"][()],
            lo["t_end"][()],
            lo["on_bridge"][()],
            air,
            land,
            dist,
            strict=True,
        )
    )
    info = from_json(_text(a["info"]))
    info.update(
        file=str(path),
        format_version=int(a["format_version"]),
        vbi_version=_text(a["vbi_version"]),
        created=_text(a["created"]),
        case_dir=_text(a["case_dir"]),
        case_source=_text(a["case_source"]),
    )
    if "dof_map" in b:
        info["bridge_dof_map"] = b["dof_map"][()]
    node_x = b["node_x"][()]
    if "points" in b:  # the export mesh (vbi 0.1 files of format 2)
        points = b["points"][()]
        mesh_cells = tuple((kind, ds[()]) for kind, ds in b["cells"].items())
    else:  # a line mesh through the nodes
        points = np.zeros((node_x.size, 3))
        points[:, 0] = node_x
        line = np.column_stack([np.arange(node_x.size - 1), np.arange(1, node_x.size)])
        mesh_cells = (("line", line.astype(np.int64)),)
    return Results(
        case_name=_text(a["case_name"]),
        case_text=read_strings(f["case"]),
        coupling=_text(a["coupling"]),
        dt=float(a["dt_s"]),
        t=f["time"][()],
        sensors=sensors,
        wheels=wheels,
        wheel_x=w["x"][()],
        wheel_on_bridge=w["on_bridge"][()].astype(bool),
        contact_force=w["contact_force"][()],
        road_elevation=w["road_elevation"][()],
        mesh_points=points,
        mesh_cells=mesh_cells,
        node_deflection=b["deflection"][()],
        t_out=f["output_time"][()],
        bridge_dofs=b["dofs"][()],
        vehicle_dof_names=tuple(read_strings(v["dof"]) for v in vehicles),
        vehicle_dofs=histories,
        bridge_dof_names=tuple(read_strings(b["dof"])) if "dof" in b else (),
        bridge_dof_units=tuple(read_strings(b["dof_units"])) if "dof_units" in b else (),
        warnings=read_strings(f["warnings"]),
        lift_off=events,
        iterations=f["iterations"][()] if "iterations" in f else None,
        sweeps=info.get("march_sweeps"),
        factorizations=int(a["factorizations"]),
        wall_s=float(a["wall_s"]),
        seeds=from_json(_text(a["seeds"])),
        info=info,
        envelope=_envelope(f),
    )


def _envelope(f: h5py.File) -> Envelope | None:
    """The ``/envelope`` group (format 2); None in format 1 files."""
    if "envelope" not in f:
        return None
    g = f["envelope"]
    out = {}
    for key in g:
        if key == "x":
            continue
        q = g[key]

        def get(name, q=q):
            return q[name][()] if name in q else None

        out[key] = EnvelopeQuantity(
            _text(q.attrs["units"]),
            get("dynamic_max"),
            get("dynamic_min"),
            get("static_max"),
            get("static_min"),
        )
    return Envelope(g["x"][()], out)


def load_embedded_case(path: str | os.PathLike):
    """The case stored in a results file, ready for :func:`vbi.simulate.simulate`.

    Relative references in the case (bridge, vehicle or profile files) resolve against the
    directory of the original case file, recorded in the results file; errors name the
    results file.
    """
    from vbi.case import case_from_document
    from vbi.config import parse_yaml

    with damaged_file_errors(path), _open(path) as f:
        if "case" not in f:
            raise InputError(Problem(str(path), (), "no embedded case (/case)"))
        with read_checked(path):
            text = read_strings(f["case"])
        case_dir = _text(f.attrs.get("case_dir", "")) or None
        source = _text(f.attrs.get("case_source", "")) or "case.yaml"
    where = Path(case_dir) / Path(source).name if case_dir else None
    return case_from_document(parse_yaml(text, f"{path}:/case", where))
