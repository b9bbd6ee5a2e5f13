"""The HDF5 results file: round trip, units and labels, re-run of the embedded case, atomicity."""

from __future__ import annotations

import dataclasses
import json
import os

import h5py
import numpy as np
import pytest

import vbi
from vbi.case import load_case
from vbi.cli import main
from vbi.errors import InputError
from vbi.io import hdf5
from vbi.io.atomic import atomic_path
from vbi.io.hdf5 import FILE_KEYS, load_embedded_case, load_results, write_results
from vbi.results import LiftOff, Results
from vbi.simulate import simulate

BRIDGE = """\
name: short-10m
spans: [10.0]
supports: [pinned, pinned]
elements_per_span: 8
section: {E: 3.5e10, I: 0.3, mass_per_length: 12000.0}
damping: {ratio: 0.02, modes: [1, 2]}
"""

# A 3D vehicle (wheel sides), a seeded random road (a recorded seed), two sensors, and
# output decimation: every part of the layout is exercised by one short run.
CASE = """\
name: io-test
bridge: bridges/short-10m.yaml     # relative to this file: exercises case_dir
vehicles: [{model: 5-axle-articulated-3d, speed: 20.0, start: -1.0}]
road: {profile: iso8608, class: C, seed: 11}
solver: {dt: 0.002}
output:
  sensors: [{name: midspan, x: 5.0}, {name: quarter, x: 2.5}]
  every: 3
"""


def write_case(directory, text=CASE):
    (directory / "bridges").mkdir(exist_ok=True)
    (directory / "bridges" / "short-10m.yaml").write_text(BRIDGE)
    path = directory / "case.yaml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def crossing(tmp_path_factory):
    """(case, results, results file) of one short crossing."""
    directory = tmp_path_factory.mktemp("crossing")
    case = load_case(str(write_case(directory)))
    results = simulate(case)
    out = write_results(results, directory / "out.h5", case=case)
    return case, results, out


def assert_same(a: Results, b: Results, *, rtol: float = 0.0, skip=("info",)) -> None:
    """Every field of two Results equal (arrays to ``rtol``; 0 = bit for bit)."""
    for field in dataclasses.fields(Results):
        if field.name in skip:
            continue
        x, y = getattr(a, field.name), getattr(b, field.name)
        assert_value(x, y, rtol, field.name)


def assert_value(x, y, rtol, where):
    if dataclasses.is_dataclass(x):
        assert type(x) is type(y), where
        for f in dataclasses.fields(x):
            assert_value(getattr(x, f.name), getattr(y, f.name), rtol, f"{where}.{f.name}")
    elif isinstance(x, dict):
        assert isinstance(y, dict) and list(x) == list(y), where
        for k in x:
            assert_value(x[k], y[k], rtol, f"{where}[{k!r}]")
    elif isinstance(x, tuple | list):
        assert isinstance(y, tuple), f"{where}: {type(y)}"
        assert len(x) == len(y), where
        for i, (u, v) in enumerate(zip(x, y, strict=True)):
            assert_value(u, v, rtol, f"{where}[{i}]")
    elif isinstance(x, np.ndarray):
        assert isinstance(y, np.ndarray), where
        assert x.shape == y.shape and x.dtype.kind == y.dtype.kind, where
        if rtol:
            np.testing.assert_allclose(y, x, rtol=rtol, atol=0, err_msg=where)
        else:
            np.testing.assert_array_equal(y, x, err_msg=where)
    elif isinstance(x, float) and np.isnan(x):
        assert isinstance(y, float) and np.isnan(y), f"{where}: {x!r} != {y!r}"
    else:
        assert x == y, f"{where}: {x!r} != {y!r}"


# --------------------------------------------------------------------------- round trip


def test_every_field_reads_back_bit_for_bit(crossing):
    _, results, out = crossing
    back = vbi.load_results(out)
    assert_same(results, back)
    assert {w.side for w in back.wheels} == {"left", "right"}  # a 3D vehicle
    stored = {k: v for k, v in back.info.items() if k not in FILE_KEYS}
    assert stored == json.loads(json.dumps(results.info))
    assert back.summary() == results.summary()


def test_metadata_in_info(crossing):
    case, results, out = crossing
    info = load_results(out).info
    assert info["vbi_version"] == vbi.__version__
    assert info["case_dir"] == str(case.document.base_dir)
    assert info["case_source"] == case.source
    assert info["created"].endswith("+00:00")  # ISO 8601, UTC
    assert info["format_version"] == hdf5.FORMAT_VERSION
    assert results.seeds and load_results(out).seeds == results.seeds
    # 8 elements: nodes 0 and 8 pinned (w fixed), so 9 theta + 7 w free DOFs
    dof_map = info["bridge_dof_map"]
    assert dof_map.shape == (9, 2) and dof_map.max() + 1 == results.bridge_dofs.shape[1]


def test_decimated_bridge_history(crossing):
    _, results, out = crossing
    with h5py.File(out) as f:
        assert f["bridge/deflection"].shape == (len(results.t[::3]), results.node_x.size)
        np.testing.assert_array_equal(f["output_time"][()], results.t[::3])


def test_rewriting_loaded_results_keeps_everything(crossing, tmp_path):
    out = crossing[2]
    again = write_results(load_results(out), tmp_path / "again.h5")
    first, second = load_results(out), load_results(again)
    assert_same(first, second)
    for key in ("case_dir", "case_source"):
        assert first.info[key] == second.info[key]
    np.testing.assert_array_equal(first.info["bridge_dof_map"], second.info["bridge_dof_map"])


def test_events_and_iterations_round_trip(crossing, tmp_path):
    _, results, _ = crossing
    events = (LiftOff(1, 0.25, 0.5, True), LiftOff(0, 1.0, 1.25, False))
    iterations = np.arange(results.steps) % 7 + 1
    changed = dataclasses.replace(
        results, lift_off=events, iterations=iterations, warnings=("a ü warning", "two")
    )
    back = load_results(write_results(changed, tmp_path / "events.h5"))
    assert_same(changed, back)


def test_float32_bridge_fields(crossing, tmp_path):
    _, results, _ = crossing
    back = load_results(write_results(results, tmp_path / "f32.h5", float32=True))
    assert back.bridge_dofs.dtype == np.float32 and back.node_deflection.dtype == np.float32
    np.testing.assert_array_equal(back.node_deflection, results.node_deflection.astype(np.float32))
    # the sensors, from which DAF is computed, stay in double precision
    assert_same(results, back, skip=("info", "node_deflection", "bridge_dofs"))


# --------------------------------------------------------------------------- the layout


def test_every_dataset_has_units_and_every_history_its_scales(crossing):
    _, results, out = crossing
    with h5py.File(out) as f:
        datasets = []
        f.visititems(lambda n, o: datasets.append(o) if isinstance(o, h5py.Dataset) else None)
        assert len(datasets) > 30
        for ds in datasets:
            assert "units" in ds.attrs, ds.name
            assert ds.dtype.kind in "fiub" or h5py.check_string_dtype(ds.dtype), ds.name
            text = h5py.check_string_dtype(ds.dtype)
            if text is not None:
                assert text.encoding == "utf-8" and text.length is None, ds.name
        assert f.attrs["kind"] == "crossing"
        assert f["sensors/moment"].attrs["units"] == "N m"
        assert f["wheels/contact_force"].attrs["positive"] == "compression"
        for name in ("sensors/deflection", "wheels/contact_force", "vehicles/0/acceleration"):
            ds = f[name]
            assert ds.dims[0][0].name == "/time", name
            assert ds.dims[0][0].shape == (results.t.size,)
        assert f["sensors/deflection"].dims[1][0].asstr()[()].tolist() == ["midspan", "quarter"]
        assert f["bridge/deflection"].dims[1][0].name == "/bridge/node_x"
        assert f["bridge/dofs"].dims[1][0].asstr()[:3].tolist() == ["theta[0]", "w[1]", "theta[1]"]
        assert f["vehicles/0/dof"].asstr()[()].tolist() == list(results.vehicle_dof_names[0])
        assert f["wheels/wheel"].asstr()[()].tolist() == [w.label for w in results.wheels]
        assert json.loads(f["summary"][()]) == json.loads(json.dumps(_nan_to_none(results)))
        assert f["case"].asstr()[()] == results.case_text


def _nan_to_none(results):
    from vbi.io.h5util import _plain

    return _plain(results.summary())


# --------------------------------------------------------------------------- re-run


def test_embedded_case_reruns_to_the_same_results(crossing, tmp_path, monkeypatch):
    _, results, out = crossing
    monkeypatch.chdir(tmp_path)  # the bridge file is found through case_dir, not the cwd
    again = simulate(load_embedded_case(out))
    # Same case, same seed, same arithmetic: equal to the last bit in practice; 1e-13
    # leaves room only for a different BLAS summation order, far below any physical change.
    assert_same(results, again, rtol=1e-13, skip=("info", "wall_s"))


def test_vbi_run_writes_a_readable_file(tmp_path, capsys):
    case = write_case(tmp_path)
    out = tmp_path / "cli.h5"
    assert main(["run", str(case), "-o", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    back = load_results(out)
    assert json.loads(json.dumps(_nan_to_none(back)))["sensors"] == summary["sensors"]


# --------------------------------------------------------------------------- atomicity


def _fail_midway(monkeypatch, exc: BaseException):
    """Make the writer fail after the root, time and bridge have been written."""

    def boom(*args, **kwargs):
        raise exc

    monkeypatch.setattr(hdf5, "_write_wheels", boom)


@pytest.mark.parametrize("exc", [RuntimeError("disk full"), KeyboardInterrupt()])
def test_interrupted_write_leaves_no_file(crossing, tmp_path, monkeypatch, exc):
    _, results, _ = crossing
    _fail_midway(monkeypatch, exc)
    with pytest.raises(type(exc)):
        write_results(results, tmp_path / "new.h5")
    assert os.listdir(tmp_path) == []  # neither the target nor a temporary file


def test_interrupted_write_keeps_the_existing_file(crossing, tmp_path, monkeypatch):
    _, results, _ = crossing
    target = write_results(results, tmp_path / "keep.h5")
    os.chmod(target, 0o640)
    before = target.read_bytes()
    _fail_midway(monkeypatch, RuntimeError("disk full"))
    with pytest.raises(RuntimeError):
        write_results(dataclasses.replace(results, case_name="other"), target)
    assert target.read_bytes() == before
    assert os.listdir(tmp_path) == ["keep.h5"]
    monkeypatch.undo()
    write_results(dataclasses.replace(results, case_name="other"), target)
    assert load_results(target).case_name == "other"
    assert target.stat().st_mode & 0o777 == 0o640  # replacing keeps the permission bits


def test_atomic_path_errors_name_the_target(tmp_path):
    with pytest.raises(FileNotFoundError) as info, atomic_path(tmp_path / "no" / "x.h5"):
        pass
    assert info.value.filename == str(tmp_path / "no")


def test_atomic_path_requires_the_file_to_be_written(tmp_path):
    with pytest.raises(FileNotFoundError), atomic_path(tmp_path / "x.txt"):
        pass
    assert os.listdir(tmp_path) == []
    with atomic_path(tmp_path / "x.txt") as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".txt"
        tmp.write_text("done")
    assert (tmp_path / "x.txt").read_text() == "done"


# --------------------------------------------------------------------------- bad files


def test_unreadable_files_are_input_errors(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        load_results(tmp_path / "missing.h5")
    (tmp_path / "text.h5").write_text("not hdf5")
    with pytest.raises(InputError, match="not an HDF5 file"):
        load_results(tmp_path / "text.h5")
    with h5py.File(tmp_path / "study.h5", "w") as f:
        f.attrs["kind"] = "study"
    with pytest.raises(InputError, match="a 'study' file; expected kind 'crossing'"):
        load_results(tmp_path / "study.h5")
    with h5py.File(tmp_path / "future.h5", "w") as f:
        f.attrs["kind"] = "crossing"
        f.attrs["format_version"] = 99
    with pytest.raises(InputError, match="upgrade vbi"):
        load_results(tmp_path / "future.h5")
    with h5py.File(tmp_path / "partial.h5", "w") as f:
        f.attrs["kind"] = "crossing"
        f.attrs["format_version"] = 1
    with pytest.raises(InputError, match="incomplete results file"):
        load_results(tmp_path / "partial.h5")
