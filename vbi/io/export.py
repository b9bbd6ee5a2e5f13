"""Exports of a crossing for other tools: XDMF and VTU time series (ParaView), CSV tables.

The bridge is its model's export mesh (``Results.mesh_points``, ``mesh_cells``; a beam: node i
at (x_i, 0, 0) m, line cells (i, i+1)); z is up. Point data
at every output time: ``deflection`` (m, positive up) and ``displacement`` = (0, 0, w) (m,
for ParaView's *Warp By Vector*).

meshio's XDMF time-series writer (5.3) has two known problems, worked around here:

- it creates its HDF5 data file in the *working directory* (named after the XDMF file's
  stem) while the XDMF refers to it relative to the XDMF file's directory — a broken link
  whenever the two differ, and an overwritten ``OUT.h5`` results file when exporting to
  ``OUT.xdmf``. Here the data file is ``<name>.xdmf.h5`` beside the XDMF file;
- it writes single-block ``line`` cells as a ``Polyline`` topology without
  ``NodesPerElement``, which the XDMF model requires for polylines. Here
  ``NodesPerElement="2"`` is added;
- it writes the mesh as a grid of its own beside the temporal collection (the steps
  ``xi:include`` it), so that ParaView shows a second, static copy of the bridge. Here every
  step carries its Geometry and Topology (referring to the same heavy data) and the separate
  grid is dropped; meshio's reader still reads the file.

Every file is written atomically (see :mod:`vbi.io.atomic`); the XDMF data file is built in
memory and written after a free-space check (HDF5 handles a full disk badly). Every file says
that vbi wrote it (:data:`MARK` in the XML files, ``format = "vbi.xdmf-data"`` on the data
file, the header row of the CSV tables), so that :func:`check_targets` can refuse to replace
a file that vbi did not write.
"""

from __future__ import annotations

import copy
import csv
import io
import os
import re
import shutil
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from vbi.errors import InputError, Problem
from vbi.io.atomic import InterruptGuard, atomic_path, write_bytes
from vbi.io.layout import SENSOR_QUANTITIES
from vbi.results import Results

__all__ = [
    "MARK",
    "bridge_mesh",
    "check_targets",
    "envelope_table",
    "point_data",
    "write_csv",
    "write_vtu",
    "write_xdmf",
]


#: The comment at the top of the XML files that vbi writes (XDMF, PVD).
MARK = " written by vbi export "

_STEP = re.compile(r"step-\d{6}\.vtu")


def xdmf_data_path(path: Path) -> Path:
    """The heavy-data file of the XDMF file ``path``: ``<name>.h5`` beside it."""
    return path.with_name(path.name + ".h5")


def vtu_folder(path: Path) -> Path:
    """The folder of step files of the PVD collection ``path``: ``<stem>_vtu`` beside it."""
    return path.with_name(f"{path.stem}_vtu")


def _written_by_vbi(path: Path) -> bool:
    """Whether the existing file or folder ``path`` is an export that vbi wrote."""
    if path.is_dir():
        return all(_STEP.fullmatch(p.name) for p in path.iterdir())
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError:
        return False
    if path.suffix == ".h5":
        from vbi.io.outputs import vbi_format

        return vbi_format(path) == "vbi.xdmf-data"
    if path.suffix == ".csv":
        return head.startswith((b"time [s],", b"x [m],"))
    return MARK.encode() in head


def check_targets(
    xdmf: str | None, vtu: str | None, csv_dir: str | None, overwrite: bool
) -> list[tuple[str, Path]]:
    """Every file an export will write, as (flag, path); refuses (an :class:`InputError`)
    to replace a file or folder that vbi did not write, unless ``overwrite``."""
    targets: list[tuple[str, Path]] = []
    if xdmf:
        targets += [("--xdmf", Path(xdmf)), ("--xdmf", xdmf_data_path(Path(xdmf)))]
    if vtu:
        targets += [("--vtu", Path(vtu)), ("--vtu", vtu_folder(Path(vtu)))]
    if csv_dir:
        targets += [("--csv", Path(csv_dir) / n) for n in CSV_FILES]
    if not overwrite:
        for flag, p in targets:
            if (p.exists() or p.is_symlink()) and not _written_by_vbi(p):
                raise InputError(
                    Problem(
                        flag,
                        (),
                        f"{p} exists and is not an export vbi wrote; refusing to replace it "
                        "(give --overwrite to replace it)",
                    )
                )
    return targets


def bridge_mesh(results: Results) -> tuple[np.ndarray, list[tuple[str, np.ndarray]]]:
    """(points (n, 3) in m, meshio cell blocks) of the bridge's export mesh (a beam: its
    nodes and ``line`` cells (i, i + 1))."""
    points = np.asarray(results.mesh_points, float)
    cells = [(kind, np.asarray(conn, dtype=np.int64)) for kind, conn in results.mesh_cells]
    return points, cells


def point_data(results: Results, k: int) -> dict[str, np.ndarray]:
    """Point data at output step ``k``: deflection (m) and displacement vector (m)."""
    w = np.asarray(results.node_deflection[k], float)
    displacement = np.zeros((w.size, 3))
    displacement[:, 2] = w
    return {"deflection": w, "displacement": displacement}


# --------------------------------------------------------------------------- XDMF


def _xdmf_writer_class():
    from meshio.xdmf import TimeSeriesWriter

    class Writer(TimeSeriesWriter):
        """meshio's writer with its data file where we say and 2-node polylines."""

        def __init__(self, xml_path: Path, image: io.BytesIO, h5_name: str):
            super().__init__(xml_path)
            self._image, self._h5_name = image, h5_name

        def __enter__(self):
            import h5py

            self.h5_filename = self._h5_name  # the XDMF refers to its basename
            self.h5_file = h5py.File(self._image, "w")  # in memory, written by write_xdmf
            self.h5_file.attrs["format"] = "vbi.xdmf-data"
            return self

        def cells(self, cells, grid):
            super().cells(cells, grid)
            for topology in grid.iter("Topology"):
                if topology.get("TopologyType") == "Polyline":
                    topology.set("NodesPerElement", "2")

        def __exit__(self, *exc):
            _inline_mesh(self.domain, self.collection, self.mesh_name)
            self.xdmf_file.insert(0, ET.Comment(MARK))
            return super().__exit__(*exc)

    return Writer


def _inline_mesh(domain: ET.Element, collection: ET.Element, mesh_name: str) -> None:
    """Give every time step its own Geometry and Topology and drop the separate mesh grid.

    meshio writes the mesh as a grid of its own beside the temporal collection, which XDMF
    readers show as a second, static dataset. The copies refer to the same heavy data.
    """
    mesh = next(g for g in domain.findall("Grid") if g.get("Name") == mesh_name)
    shared = [copy.deepcopy(e) for e in mesh if e.tag in ("Geometry", "Topology")]
    for k, step in enumerate(collection.findall("Grid")):
        for include in [e for e in step if e.tag.endswith("}include")]:
            step.remove(include)
        step.set("Name", f"step {k}")
        step.set("GridType", "Uniform")
        for i, element in enumerate(shared):
            step.insert(i, copy.deepcopy(element))
    domain.remove(mesh)


def write_xdmf(results: Results, path: str | os.PathLike) -> tuple[Path, Path]:
    """Write the bridge's deflection history as an XDMF time series for ParaView.

    Parameters
    ----------
    results : vbi.results.Results
    path : path
        The ``.xdmf`` file; its heavy data goes to ``<name>.h5`` beside it (``OUT.xdmf`` ->
        ``OUT.xdmf.h5``).

    Returns
    -------
    (pathlib.Path, pathlib.Path)
        The XDMF file and its data file.
    """
    path = Path(path)
    data = xdmf_data_path(path)
    writer = _xdmf_writer_class()
    points, cells = bridge_mesh(results)
    with InterruptGuard() as guard, atomic_path(path) as xml_tmp:
        image = io.BytesIO()
        with writer(xml_tmp, image, data.name) as w:
            w.write_points_cells(points, cells)
            for k, t in enumerate(results.t_out):
                w.write_data(float(t), point_data=point_data(results, k))
        guard.check()
        write_bytes(data, image.getbuffer(), guard)  # the data renamed first, then the XDMF
    return path, data


# --------------------------------------------------------------------------- VTU + PVD


def write_vtu(results: Results, path: str | os.PathLike) -> tuple[Path, list[Path]]:
    """One ``.vtu`` file per output step and a ``.pvd`` collection that times them.

    Parameters
    ----------
    path : path
        The ``.pvd`` file; the steps go to ``<stem>_vtu/step-NNNNNN.vtu`` beside it (the
        folder is replaced as a whole, so no stale steps of an earlier export remain).

    Returns
    -------
    (pathlib.Path, list of pathlib.Path)
        The collection and the step files.
    """
    import meshio

    path = Path(path)
    folder = vtu_folder(path)
    points, cells = bridge_mesh(results)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=path.parent))
    try:
        _umask_mode(tmp)
        names = []
        for k in range(len(results.t_out)):
            name = f"step-{k:06d}.vtu"
            mesh = meshio.Mesh(points, cells, point_data=point_data(results, k))
            meshio.write(tmp / name, mesh, file_format="vtu")
            names.append(name)
        _replace_folder(tmp, folder)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    with atomic_path(path) as pvd:
        pvd.write_bytes(_pvd(results.t_out, [f"{folder.name}/{n}" for n in names]))
    return path, [folder / n for n in names]


def _umask_mode(directory: Path) -> None:
    """Give a directory from ``mkdtemp`` (0700) the bits ``mkdir`` would: 0777 less the umask."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(directory, 0o777 & ~umask)


def _replace_folder(new: Path, folder: Path) -> None:
    """Put the folder ``new`` in the place of ``folder`` (which may exist)."""
    old = None
    if folder.exists():
        old = folder.with_name(f".{folder.name}.old-{os.getpid()}")
        folder.rename(old)
    new.rename(folder)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _pvd(times: np.ndarray, files: list[str]) -> bytes:
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    root.append(ET.Comment(MARK))
    collection = ET.SubElement(root, "Collection")
    for t, name in zip(times, files, strict=True):
        ET.SubElement(collection, "DataSet", timestep=repr(float(t)), group="", part="0", file=name)
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


# --------------------------------------------------------------------------- CSV


def _table(header: list[str], columns: list[np.ndarray]) -> str:
    """CSV text: a header row, then one row per time (shortest round-trip float text)."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(zip(*(np.asarray(c).tolist() for c in columns), strict=True))
    return out.getvalue()


def sensor_table(results: Results) -> str:
    """CSV of every sensor history: ``time [s]``, then ``<sensor> <quantity> [unit]``."""
    header, columns = ["time [s]"], [results.t]
    for s in results.sensors:
        for key, units, _, _ in SENSOR_QUANTITIES:
            values = s.histories.get(key)
            if values is None or np.isnan(values).all():
                continue  # not in a format-1 file, or undefined here (reaction off a support)
            header.append(f"{s.name} {key.replace('_', ' ')} [{units}]")
            columns.append(values)
    return _table(header, columns)


def envelope_table(results: Results) -> str | None:
    """CSV of the envelopes along the bridge: ``x [m]``, then per quantity its dynamic and
    static max and min and the DAF (nan where undefined); None without envelopes."""
    env = results.envelope
    if env is None:
        return None
    header, columns = ["x [m]"], [env.x]
    for key, e in env.quantities.items():
        parts = [("static max", e.static_max), ("static min", e.static_min)]
        if e.dynamic_max is not None:
            parts = [("dynamic max", e.dynamic_max), ("dynamic min", e.dynamic_min), *parts]
        for what, values in parts:
            header.append(f"{key} {what} [{e.units}]")
            columns.append(values)
        if e.dynamic_max is not None:
            header.append(f"{key} daf [1]")
            columns.append(e.daf())
    return _table(header, columns)


def wheel_table(results: Results) -> str:
    """CSV of every wheel: position, on-bridge flag, contact force, its static value, road."""
    header, columns = ["time [s]"], [results.t]
    n_t = results.t.size
    for i, w in enumerate(results.wheels):
        header += [
            f"{w.label} x [m]",
            f"{w.label} on bridge [1]",
            f"{w.label} contact force [N]",
            f"{w.label} static force [N]",
            f"{w.label} road elevation [m]",
        ]
        columns += [
            results.wheel_x[:, i],
            results.wheel_on_bridge[:, i].astype(int),
            results.contact_force[:, i],
            np.full(n_t, w.static_load),
            results.road_elevation[:, i],
        ]
    return _table(header, columns)


#: The tables of :func:`write_csv`.
CSV_FILES = ("sensors.csv", "wheels.csv", "envelope.csv")


def write_csv(results: Results, directory: str | os.PathLike) -> list[Path]:
    """Write ``sensors.csv``, ``wheels.csv`` and (when the file has envelopes)
    ``envelope.csv`` into ``directory`` (created if missing).

    Forces in N (compression positive), positions and deflections in m (positive up),
    moments in N m (sagging positive); the header row names every column with its unit.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in (
        ("sensors.csv", sensor_table(results)),
        ("wheels.csv", wheel_table(results)),
        ("envelope.csv", envelope_table(results)),
    ):
        if text is None:
            continue
        with atomic_path(directory / name) as tmp:
            tmp.write_text(text, encoding="utf-8")
        written.append(directory / name)
    return written
