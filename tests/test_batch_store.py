"""The study store survives a killed writer: journal, rebuild, resume (no simulation here).

A writer is killed (SIGKILL) at every kind of point of its HDF5 writes, the study file is cut
and overwritten with zeros, the journal is torn: ``StudyStore.resume`` always opens the file,
keeps every run whose append had returned, and the completed file equals, dataset by dataset,
the one an uninterrupted writer makes.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from vbi.batch import load_study, read_table
from vbi.batch.journal import journal_path, scan
from vbi.batch.store import StudyStore
from vbi.batch.worker import Outcome
from vbi.quantities import COLUMNS as SENSOR_QUANTITIES

ROOT = Path(__file__).resolve().parent.parent
TESTS = Path(__file__).resolve().parent

#: 6 speeds x 2 road classes x 4 realisations = 48 runs (only its parameters are used here).
STUDY = """\
name: store
base:
  name: base
  bridge: ss-25m
  vehicles: [{model: 5-axle-articulated, speed: 20.0, start: -13.0}]
  road: {profile: iso8608, class: B}
  solver: {dt: 2.0e-3}
sweep:
  vehicles[0].speed: {from: 10, to: 35, step: 5}
  road.class: [A, B]
repeats: 4
seed: 808
"""

NUMERIC = {"vehicles[0].speed": True, "road.class": False}


def outcome(i: int, keep: str) -> Outcome:
    """A made-up run outcome: failures, warnings, a sensor that appears late, histories."""
    if i % 11 == 5:
        return Outcome(i, f"run {i} failed: boom")
    sensor = {
        "deflection": {
            "daf": 1.0 + i / 97,
            "dynamic_extreme_m": -1e-3 * i,
            "static_extreme_m": -9e-4 * i,
        },
        "moment": {"daf": 1.0 + i / 89, "dynamic_extreme_nm": 1e5 + i, "static_extreme_nm": None},
        "acceleration": {"max_abs_m_s2": 0.1 * i / 3},
    }
    summary = {
        "sensors": {"mid": sensor} | ({"late/one": sensor} if i % 4 == 1 and i > 9 else {}),
        "wheels": [{"min_n": 1e4 + i, "max_n": 3e4 + i / 7, "static_n": 2e4}],
        "warnings": [f"warning {i}", "second"] if i % 3 == 0 else [],
        "lift_off": i % 7 == 0,
    }
    sensors = None
    if keep == "sensors":
        n = 40 + i
        sensors = {
            "t": np.linspace(0.0, 1.0, n) + i,
            "name": ["mid", "quarter"],
            "x": np.array([12.5, 6.25]),
            "contact_force": np.full((n, 3), i / 3),
            "wheel": ["1", "2", "3"],
        }
        for key, *_ in SENSOR_QUANTITIES:
            sensors[key] = np.sin(np.arange(2 * n).reshape(n, 2) * (i + 1.0) / 7)
    return Outcome(i, None, summary, 10**30 + i, 50 + i, 0.01 * i / 3, 2, sensors)


BATCHES = [list(range(k, min(48, k + 3))) for k in range(0, 48, 3)]


def append(store: StudyStore, study, indices: list[int]) -> None:
    store.append(
        [outcome(i, store.keep) for i in indices],
        {i: study.values(i, store.entropy) for i in indices},
    )


def complete(store: StudyStore, study) -> None:
    """Append the runs the store lacks, in the writer's order, and close."""
    try:
        for batch in BATCHES:
            append(store, study, [i for i in batch if i not in store.done])
    finally:
        store.close()


def content(path: Path) -> dict:
    """Every dataset of the table and the sensor histories, and the row count."""
    out: dict = {}
    with h5py.File(path, "r") as f:
        out["rows"] = int(f["runs"].attrs["rows"])
        out["attrs"] = {k: f.attrs[k] for k in f.attrs if k not in ("created",)}

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                data = obj.asstr()[()] if h5py.check_string_dtype(obj.dtype) else obj[()]
                out[name] = (data, dict(obj.attrs))

        for group in ("runs", "sensor_histories"):
            if group in f:
                f[group].visititems(lambda n, o, g=group: visit(f"{g}/{n}", o))
    return out


def assert_same_content(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        if key in ("rows", "attrs"):
            assert str(a[key]) == str(b[key]), key
            continue
        np.testing.assert_array_equal(a[key][0], b[key][0], err_msg=key)
        assert str(a[key][1]) == str(b[key][1]), key


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    d = tmp_path_factory.mktemp("store")
    (d / "study.yaml").write_text(STUDY)
    return load_study(str(d / "study.yaml"))


@pytest.fixture(scope="module", params=["summary", "sensors"])
def reference(request, study, tmp_path_factory):
    """The study file an uninterrupted writer makes."""
    keep = request.param
    path = tmp_path_factory.mktemp(f"ref-{keep}") / "ref.h5"
    complete(StudyStore.create(path, study, keep, 808, NUMERIC), study)
    assert not journal_path(path).exists()  # complete: one file
    return keep, content(path)


#: The child writer: counts h5py calls and kills itself (SIGKILL) at call ``KILL_AT``.
WRITER = """\
import os, signal, sys
from pathlib import Path
import h5py
sys.path.insert(0, {tests!r})
import test_batch_store as t
from vbi.batch import load_study
from vbi.batch.store import StudyStore

kill_at, count = int(sys.argv[3]), 0

def counted(fn):
    def call(*args, **kwargs):
        global count
        count += 1
        if count == kill_at:
            os.kill(os.getpid(), signal.SIGKILL)
        return fn(*args, **kwargs)
    return call

study = load_study(sys.argv[1])
store = StudyStore.create(Path(sys.argv[2]), study, sys.argv[4], 808, t.NUMERIC)
for cls, name in [(h5py.Dataset, "__setitem__"), (h5py.Dataset, "resize"),
                  (h5py.Group, "create_group"), (h5py.Group, "create_dataset"),
                  (h5py.AttributeManager, "__setitem__"), (h5py.File, "flush")]:
    setattr(cls, name, counted(getattr(cls, name)))
for batch in t.BATCHES[:10]:
    t.append(store, study, batch)
    print(" ".join(map(str, batch)), flush=True)
print("calls", count, flush=True)
os.kill(os.getpid(), signal.SIGKILL)
"""


def _write_and_kill(tmp: Path, study, keep: str, kill_at: int) -> tuple[Path, set[int], str]:
    out = tmp / f"killed-{kill_at}.h5"
    code = WRITER.format(tests=str(TESTS))
    args = [str(study.document.source), str(out), str(kill_at), keep]
    proc = subprocess.run(
        [sys.executable, "-c", code, *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    lines = proc.stdout.split("\n")
    appended = {
        int(i) for line in lines if line and not line.startswith("calls") for i in line.split()
    }
    return out, appended, proc.stdout


def test_a_writer_killed_at_any_write_loses_nothing_it_appended(study, reference, tmp_path):
    keep, ref = reference
    _, _, text = _write_and_kill(tmp_path, study, keep, 0)
    calls = int(text.split("calls")[1])
    points = sorted({1, 2, 3, calls - 1, *np.linspace(4, calls - 2, 6).astype(int).tolist()})
    for kill_at in points:
        out, appended, _ = _write_and_kill(tmp_path, study, keep, kill_at)
        store = StudyStore.resume(out, study, None)
        assert appended <= store.done, kill_at  # every append that had returned is kept
        assert len(store.done) == store.rows
        journalled = scan(journal_path(out)).indices
        assert sorted(store.done) == sorted(journalled)
        complete(store, study)
        table = read_table(out)
        assert sorted(table.index.tolist()) == list(range(48)), kill_at
        assert_same_content(content(out), ref)


def _partial(tmp: Path, study, keep: str, batches: int) -> Path:
    """A study file of the first batches whose writer never closed it (as if killed)."""
    out = tmp / "partial.h5"
    store = StudyStore.create(out, study, keep, 808, NUMERIC)
    for batch in BATCHES[:batches]:
        append(store, study, batch)
    store.file.close()  # no clean close journalled
    return out


def test_a_cut_or_zeroed_file_is_rebuilt_from_its_journal(study, reference, tmp_path):
    keep, ref = reference
    out = _partial(tmp_path, study, keep, 7)
    good = out.read_bytes()
    for k, cut in enumerate(np.linspace(0, len(good) - 1, 12).astype(int)):
        damaged = bytearray(good[:cut]) if k % 2 else bytearray(good)
        if not k % 2:
            damaged[cut : cut + 4096] = bytes(len(damaged[cut : cut + 4096]))
        out.write_bytes(bytes(damaged))
        store = StudyStore.resume(out, study, None)
        assert sorted(store.done) == list(range(21)), cut
        store.close()
        assert read_table(out).index.tolist() == list(range(21))
        out.write_bytes(good)
    complete(StudyStore.resume(out, study, None), study)
    assert_same_content(content(out), ref)


def test_a_torn_journal_line_is_dropped_and_its_run_computed_again(study, reference, tmp_path):
    keep, ref = reference
    out = _partial(tmp_path, study, keep, 4)
    journal = journal_path(out)
    text = journal.read_bytes()
    last = text.rstrip(b"\n").rfind(b"\n") + 1  # the line of run 11
    journal.write_bytes(text[: last + (len(text) - last) // 2])
    out.write_bytes(b"not HDF5 at all")
    store = StudyStore.resume(out, study, None)
    assert sorted(store.done) == list(range(11))
    complete(store, study)
    assert_same_content(content(out), ref)


def test_a_file_without_journal_is_journalled_on_resume(study, reference, tmp_path):
    keep, ref = reference
    out = _partial(tmp_path, study, keep, 5)
    store = StudyStore.resume(out, study, None)  # rebuilt (not closed cleanly); then:
    store.close()
    journal_path(out).unlink()  # as written by an older vbi
    store = StudyStore.resume(out, study, None)
    assert sorted(store.done) == list(range(15))
    assert scan(journal_path(out)).indices == store.file["runs/index"][()].tolist()
    store.file.close()  # killed: the next resume rebuilds from the journal made of the rows
    complete(StudyStore.resume(out, study, None), study)
    assert_same_content(content(out), ref)


def test_a_clean_close_is_trusted_and_a_damaged_file_without_journal_refused(study, tmp_path):
    from vbi.errors import InputError

    out = _partial(tmp_path, study, "summary", 3)
    StudyStore.resume(out, study, None).close()
    assert scan(journal_path(out)).closed == 9
    store = StudyStore.resume(out, study, None)
    assert scan(journal_path(out)).closed is None  # opened for writing: no longer clean
    store.close()
    journal_path(out).unlink()
    out.write_bytes(out.read_bytes()[:4000])
    with pytest.raises(InputError, match="the file may be damaged"):
        StudyStore.resume(out, study, None)
