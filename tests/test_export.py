"""Exports: XDMF and VTU time series read back through meshio; CSV tables with units."""

from __future__ import annotations

import csv
import os
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest
from crossing import make_case
from meshio.xdmf import TimeSeriesReader

from vbi.cli import main
from vbi.io.export import write_csv, write_vtu, write_xdmf
from vbi.io.hdf5 import SENSOR_QUANTITIES, write_results
from vbi.simulate import simulate

SHORT = {
    "spans": [10.0],
    "supports": ["pinned", "pinned"],
    "elements_per_span": 8,
    "section": {"E": 3.5e10, "I": 0.3, "mass_per_length": 12000.0},
}


@pytest.fixture(scope="module")
def results():
    case = make_case(
        bridge=SHORT,
        vehicles=[{"model": "2-axle-rigid", "speed": 20.0, "start": -1.0}],
        solver={"dt": 0.002},
        output={"sensors": [{"name": "mid, span", "x": 5.0}], "every": 5},
    )
    return simulate(case)


def test_xdmf_reads_back_through_meshio(results, tmp_path, monkeypatch):
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    monkeypatch.chdir(cwd)  # meshio alone would put its data file here
    out = tmp_path / "view"
    out.mkdir()
    xdmf, data = write_xdmf(results, out / "bridge.xdmf")
    assert os.listdir(cwd) == []
    assert data == out / "bridge.xdmf.h5" and data.is_file()
    with TimeSeriesReader(xdmf) as reader:
        points, cells = reader.read_points_cells()
        n_nodes = results.node_x.size
        np.testing.assert_array_equal(points[:, 0], results.node_x)
        assert cells[0].type == "line" and cells[0].data.shape == (n_nodes - 1, 2)
        assert reader.num_steps == len(results.t_out) > 10
        for k in (0, reader.num_steps // 2, reader.num_steps - 1):
            t, point_data, _ = reader.read_data(k)
            assert t == results.t_out[k]
            np.testing.assert_array_equal(point_data["deflection"], results.node_deflection[k])
            np.testing.assert_array_equal(
                point_data["displacement"][:, 2], point_data["deflection"]
            )
    domain = ET.parse(xdmf).getroot().find("Domain")
    (series,) = domain.findall("Grid")  # no separate mesh grid for readers to show twice
    assert series.get("CollectionType") == "Temporal"
    steps = series.findall("Grid")
    assert len(steps) == len(results.t_out)
    for step in steps:
        topology = step.find("Topology")
        assert topology.get("TopologyType") == "Polyline"
        assert topology.get("NodesPerElement") == "2"
        assert step.find("Geometry/DataItem").text == "bridge.xdmf.h5:/data0"


def test_xdmf_next_to_the_results_file_does_not_overwrite_it(results, tmp_path):
    h5 = write_results(results, tmp_path / "run.h5")
    before = h5.read_bytes()
    write_xdmf(results, tmp_path / "run.xdmf")
    assert h5.read_bytes() == before


def test_vtu_series_reads_back_through_meshio(results, tmp_path):
    pvd, steps = write_vtu(results, tmp_path / "bridge.pvd")
    datasets = ET.parse(pvd).getroot().findall("Collection/DataSet")
    assert len(datasets) == len(steps) == len(results.t_out)
    times = [float(d.get("timestep")) for d in datasets]
    np.testing.assert_array_equal(times, results.t_out)
    for k in (0, len(steps) // 2, len(steps) - 1):
        mesh = meshio.read(tmp_path / datasets[k].get("file"))
        assert mesh.points.shape == (results.node_x.size, 3)
        assert mesh.cells[0].type == "line" and len(mesh.cells[0].data) == results.node_x.size - 1
        np.testing.assert_array_equal(mesh.point_data["deflection"], results.node_deflection[k])


def test_vtu_export_replaces_stale_steps(results, tmp_path):
    import dataclasses

    write_vtu(results, tmp_path / "b.pvd")
    fewer = dataclasses.replace(
        results, t_out=results.t_out[:3], node_deflection=results.node_deflection[:3]
    )
    _, steps = write_vtu(fewer, tmp_path / "b.pvd")
    assert sorted(os.listdir(tmp_path / "b_vtu")) == [p.name for p in steps]
    assert sorted(os.listdir(tmp_path)) == ["b.pvd", "b_vtu"]


def _read(path):
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def test_csv_tables_have_units_and_exact_values(results, tmp_path):
    sensors, wheels, envelope = write_csv(results, tmp_path / "csv")
    assert envelope.name == "envelope.csv"
    header, values = _read(sensors)
    assert header[0] == "time [s]"
    s = results.sensors[0]
    assert header[1:] == [
        f"mid, span {key.replace('_', ' ')} [{units}]"
        for key, units, _, _ in SENSOR_QUANTITIES
        if not np.isnan(s.histories[key]).all()  # no reaction off a support, no fibre strain
    ]  # a comma in a sensor name is quoted, not a new column
    np.testing.assert_array_equal(values[:, 0], results.t)
    np.testing.assert_array_equal(values[:, 4], results.sensors[0].moment)
    header, values = _read(wheels)
    n_w = len(results.wheels)
    assert len(header) == 1 + 5 * n_w
    assert header[1:6] == [
        "v1-a1 x [m]",
        "v1-a1 on bridge [1]",
        "v1-a1 contact force [N]",
        "v1-a1 static force [N]",
        "v1-a1 road elevation [m]",
    ]
    for i in range(n_w):
        np.testing.assert_array_equal(values[:, 1 + 5 * i], results.wheel_x[:, i])
        np.testing.assert_array_equal(values[:, 2 + 5 * i], results.wheel_on_bridge[:, i])
        np.testing.assert_array_equal(values[:, 3 + 5 * i], results.contact_force[:, i])
        assert np.all(values[:, 4 + 5 * i] == results.wheels[i].static_load)


def test_vbi_export_command(results, tmp_path, capsys):
    h5 = write_results(results, tmp_path / "run.h5")
    args = ["export", str(h5), "--xdmf", str(tmp_path / "x" / "run.xdmf")]
    args += ["--vtu", str(tmp_path / "v" / "run.pvd"), "--csv", str(tmp_path / "c")]
    assert main(args) == 0
    printed = capsys.readouterr().out.split()
    assert [os.path.basename(p) for p in printed] == [
        "run.xdmf",
        "run.xdmf.h5",
        "run.pvd",
        "sensors.csv",
        "wheels.csv",
        "envelope.csv",
    ]
    assert all(os.path.isfile(p) for p in printed)


def test_vbi_export_errors(results, tmp_path, capsys):
    h5 = write_results(results, tmp_path / "run.h5")
    assert main(["export", str(h5)]) == 2  # a usage error
    assert "nothing to do" in capsys.readouterr().err
    assert main(["export", str(h5), "--vtu", str(h5)]) == 1
    assert "is the results file being exported" in capsys.readouterr().err
    assert main(["export", str(tmp_path / "none.h5"), "--csv", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {tmp_path / 'none.h5'}: file not found"]
