"""Files and faults: a full disk, two writers, Ctrl-C and SIGKILL during a write, outputs that
escape, corrupted data, a study whose inputs changed, the Dask scheduler address.

Every fault is made for real where that is cheap (a signal to a writer slowed by
``VBI_TEST_SLOW_WRITE``, a second writer holding the lock, bytes flipped in a data chunk, a
2 MB tmpfs when the tests run as root) and injected otherwise (``ENOSPC`` from the free-space
query or from the write itself).
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections import namedtuple
from pathlib import Path

import h5py
import numpy as np
import pytest

from vbi.batch import load_study, read_table, run_study
from vbi.batch.executors import TLSFiles, check_scheduler, parse_scheduler
from vbi.batch.journal import journal_path
from vbi.cli import main
from vbi.errors import InputError
from vbi.io import atomic
from vbi.io.atomic import SLOW_WRITE_ENV, stale_temporaries
from vbi.io.hdf5 import load_results
from vbi.io.lock import lock_path, output_lock

ROOT = Path(__file__).resolve().parent.parent

BRIDGE = """\
name: short-10m
spans: [10.0]
supports: [pinned, pinned]
elements_per_span: 4
section: {E: 3.5e10, I: 0.3, mass_per_length: 12000.0}
damping: {ratio: 0.02, modes: [1, 2]}
"""

CASE = """\
name: tiny
bridge: bridge.yaml
vehicles: [{model: quarter-car, speed: 20.0, start: -1.0}]
solver: {dt: 0.005}
"""

STUDY = """\
name: tiny-study
base: case.yaml
sweep:
  vehicles[0].speed: [15.0, 20.0, 25.0, 30.0]
seed: 5
"""


def write_inputs(d: Path) -> Path:
    (d / "bridge.yaml").write_text(BRIDGE)
    (d / "case.yaml").write_text(CASE)
    (d / "study.yaml").write_text(STUDY)
    return d / "case.yaml"


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A directory with the inputs and one results file ``out.h5`` written by ``vbi run``."""
    d = tmp_path_factory.mktemp("faults")
    case = write_inputs(d)
    assert main(["run", str(case), "-o", str(d / "out.h5")]) == 0
    return d


@pytest.fixture
def work(made, tmp_path):
    """A fresh copy of the inputs and of ``out.h5``."""
    for name in ("bridge.yaml", "case.yaml", "study.yaml", "out.h5"):
        shutil.copy(made / name, tmp_path / name)
    return tmp_path


def temporaries(d: Path) -> list[str]:
    return sorted(p.name for p in d.iterdir() if ".tmp" in p.name)


def vbi(*args: str, env: dict | None = None) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "vbi", *args],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT), **(env or {})},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for_temporary(d: Path, proc: subprocess.Popen | None = None, timeout: float = 60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if temporaries(d):
            return
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"the writer ended first: {proc.communicate()}")
        time.sleep(0.01)
    pytest.fail("no temporary file appeared")


Usage = namedtuple("Usage", "total used free")


# --------------------------------------------------------------------------- a full disk


def test_full_disk_keeps_the_summary_and_the_old_file(work, capsys, monkeypatch):
    old = (work / "out.h5").read_bytes()
    monkeypatch.setattr(shutil, "disk_usage", lambda p: Usage(1 << 30, 1 << 30, 50_000))
    assert main(["run", str(work / "case.yaml"), "-o", str(work / "out.h5")]) == 1
    out, err = capsys.readouterr()
    assert "DAF defl" in out  # the summary is printed
    assert err.count("\n") == 1 and "No space left on device" in err
    assert (work / "out.h5").read_bytes() == old and temporaries(work) == []
    # export: one line, no file
    assert main(["export", str(work / "out.h5"), "--xdmf", str(work / "o.xdmf")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "No space left" in err
    assert not (work / "o.xdmf").exists() and temporaries(work) == []


def test_enospc_from_the_write_itself_removes_the_temporary(work, capsys, monkeypatch):
    old = (work / "out.h5").read_bytes()
    real_open = open

    class Full:
        def __init__(self, f):
            self.f = f

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

        def write(self, data):
            self.f.write(bytes(data[:10]))
            raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(atomic, "open", lambda p, m: Full(real_open(p, m)), raising=False)
    assert main(["run", str(work / "case.yaml"), "-o", str(work / "out.h5"), "--json"]) == 1
    out, err = capsys.readouterr()
    assert json.loads(out)["output_file"] is None
    assert "No space left on device" in err.splitlines()[-1]
    assert (work / "out.h5").read_bytes() == old and temporaries(work) == []


def test_full_disk_stops_a_batch_cleanly_and_resume_completes_it(work, capsys, monkeypatch):
    calls = []

    def usage(path):  # room for the empty file and the first run, then none
        calls.append(path)
        return Usage(1 << 30, 1 << 30, (1 << 30) if len(calls) <= 2 else 1000)

    monkeypatch.setattr(shutil, "disk_usage", usage)
    study, out = str(work / "study.yaml"), work / "s.h5"
    args = ["batch", study, "-o", str(out), "-j", "1", "--batch-size", "1"]
    assert main(args) == 1
    text, err = capsys.readouterr()
    assert "study tiny-study" in text  # the summary of what was stored
    assert "No space left on device" in err and "--resume" in err
    assert "Traceback" not in err
    assert read_table(out).index.size == 1  # the HDF5 table, consistent
    monkeypatch.setattr(shutil, "disk_usage", lambda p: Usage(1 << 30, 0, 1 << 30))
    assert main([*args, "--resume", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["already_done"] + summary["computed"] == 4
    assert sorted(read_table(out).index.tolist()) == [0, 1, 2, 3]


@pytest.fixture
def tmpfs(tmp_path):
    """A 2 MB tmpfs (only as root; skipped otherwise)."""
    if os.geteuid() != 0 or not shutil.which("mount"):
        pytest.skip("mounting a tmpfs needs root")
    d = tmp_path / "small"
    d.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(d)], check=False)
    if r.returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    try:
        yield d
    finally:
        subprocess.run(["umount", "-l", str(d)], check=False)


def test_a_real_full_disk(work, tmpfs, capsys):
    for name in ("bridge.yaml", "case.yaml", "study.yaml", "out.h5"):
        shutil.copy(work / name, tmpfs / name)
    fill = tmpfs / "fill"
    fill.write_bytes(b"\0" * (shutil.disk_usage(tmpfs).free - 60_000))
    old = (tmpfs / "out.h5").read_bytes()
    assert main(["run", str(tmpfs / "case.yaml"), "-o", str(tmpfs / "out.h5")]) == 1
    assert "No space left" in capsys.readouterr().err
    assert (tmpfs / "out.h5").read_bytes() == old
    assert main(["export", str(tmpfs / "out.h5"), "--xdmf", str(tmpfs / "o.xdmf")]) == 1
    assert "No space left" in capsys.readouterr().err
    # a batch that runs out of room after its file was created: stops, resumable
    fill.unlink()
    fill.write_bytes(b"\0" * (shutil.disk_usage(tmpfs).free - 1_200_000))
    study, out = str(tmpfs / "study.yaml"), tmpfs / "s.h5"
    assert main(["batch", study, "-o", str(out), "-j", "1", "--batch-size", "1"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and "No space left" in err and "--resume" in err
    assert read_table(out).index.size == 0 and journal_path(out).is_file()
    fill.unlink()
    assert main(["batch", study, "-o", str(out), "-j", "1", "--resume"]) == 0
    assert sorted(read_table(out).index.tolist()) == [0, 1, 2, 3]
    assert load_results(tmpfs / "out.h5").steps > 0


# --------------------------------------------------------------------------- two writers


def test_a_second_writer_is_refused_naming_the_holder(work, capsys):
    out = work / "s.h5"
    study = str(work / "study.yaml")
    with output_lock(out):
        holder = json.loads(lock_path(out).read_text())
        assert holder["pid"] == os.getpid()
        for args in (
            ["batch", study, "-o", str(out), "-j", "1"],
            ["batch", study, "-o", str(out), "-j", "1", "--overwrite"],
            ["run", str(work / "case.yaml"), "-o", str(out)],
        ):
            assert main(args) == 1
            err = capsys.readouterr().err
            assert f"is being written by vbi (pid {os.getpid()} on " in err
    assert not out.exists() and not lock_path(out).exists()
    with output_lock(work / "o.xdmf"):
        assert main(["export", str(work / "out.h5"), "--xdmf", str(work / "o.xdmf")]) == 1
        assert "is being written by vbi" in capsys.readouterr().err


def test_a_lock_of_a_dead_writer_is_taken_over(work):
    out = work / "out.h5"
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        text=True,
        capture_output=True,
        check=True,
    )
    holder = {"host": "here", "pid": int(dead.stdout), "since": "then", "command": "vbi run"}
    lock_path(out).write_text(json.dumps(holder))  # left by a SIGKILL: no flock held
    with output_lock(out):
        assert json.loads(lock_path(out).read_text())["pid"] == os.getpid()


def test_two_batches_at_once_one_refused(work):
    study = str(work / "study.yaml")
    out = str(work / "s.h5")
    env = {SLOW_WRITE_ENV: "0"}
    procs = [vbi("batch", study, "-o", out, "-j", "1", env=env) for _ in range(2)]
    results = [p.communicate(timeout=120) for p in procs]
    codes = sorted(p.returncode for p in procs)
    assert codes == [0, 1], results
    loser = next(r for p, r in zip(procs, results, strict=True) if p.returncode == 1)
    assert "is being written by vbi" in loser[1] or "exists; use --resume" in loser[1]
    assert sorted(read_table(out).index.tolist()) == [0, 1, 2, 3]


# --------------------------------------------------------------------------- interrupts


def test_ctrl_c_during_the_write_keeps_the_old_file(work, capsys, monkeypatch):
    old = (work / "out.h5").read_bytes()
    monkeypatch.setenv(SLOW_WRITE_ENV, "0.3")

    def interrupt():
        wait_for_temporary(work)
        os.kill(os.getpid(), signal.SIGINT)

    thread = threading.Thread(target=interrupt)
    thread.start()
    code = main(["run", str(work / "case.yaml"), "-o", str(work / "out.h5")])
    thread.join()
    assert code == 130 and "interrupted" in capsys.readouterr().err
    assert (work / "out.h5").read_bytes() == old and temporaries(work) == []


def test_sigkill_during_the_write_leaves_a_temporary_the_next_writer_removes(work, capsys):
    proc = vbi(
        "run", str(work / "case.yaml"), "-o", str(work / "out.h5"), env={SLOW_WRITE_ENV: "30"}
    )
    wait_for_temporary(work, proc)
    proc.kill()
    proc.communicate()
    [left] = temporaries(work)
    assert f"-{proc.pid}." in left  # the writer's pid is in the name
    load_results(work / "out.h5")  # the old file is whole
    # a live writer's temporary is reported, not removed
    alive = work / f".out.h5.{atomic._host()}-{os.getpid()}.0a0b.tmp.h5"
    alive.write_bytes(b"x")
    assert main(["run", str(work / "case.yaml"), "-o", str(work / "out.h5")]) == 0
    assert "may still run; not removed" in capsys.readouterr().err
    assert temporaries(work) == [alive.name]
    alive.unlink()
    assert stale_temporaries(work / "out.h5") == []


# --------------------------------------------------------------------------- where outputs go


def test_outputs_named_in_a_case_stay_in_its_directory(work, capsys):
    victim = work / "victim.txt"
    victim.write_text("keep me")
    sub = work / "sub"
    sub.mkdir()
    shutil.copy(work / "bridge.yaml", sub)
    for file in ("../victim.txt", str(victim), "../../x.h5"):
        (sub / "case.yaml").write_text(CASE + f"output: {{file: '{file}'}}\n")
        assert main(["run", str(sub / "case.yaml")]) == 1
        err = capsys.readouterr().err
        assert "output.file" in err and ("leaves the case" in err or "absolute" in err)
    assert victim.read_text() == "keep me"


def test_no_command_overwrites_its_inputs_or_a_foreign_file(work, capsys):
    case = str(work / "case.yaml")
    for target in ("case.yaml", "bridge.yaml"):
        assert main(["run", case, "-o", str(work / target)]) == 1
        assert "is an input of this command" in capsys.readouterr().err
    assert (work / "case.yaml").read_text() == CASE
    # every command: what it read it does not write (vbi.cli records the inputs)
    bridge = str(work / "bridge.yaml")
    assert main(["influence", bridge, "--quantity", "moment", "--at", "5", "--csv", bridge]) == 1
    assert "is an input of this command" in capsys.readouterr().err
    assert (work / "bridge.yaml").read_text() == BRIDGE
    foreign = work / "notes.h5"
    foreign.write_text("mine")
    assert main(["run", case, "-o", str(foreign)]) == 1
    assert "not a file vbi wrote" in capsys.readouterr().err
    with h5py.File(work / "other.h5", "w") as f:  # HDF5, but not vbi's
        f["x"] = 1
    assert main(["run", case, "-o", str(work / "other.h5")]) == 1
    capsys.readouterr()
    assert main(["export", str(work / "out.h5"), "--csv", str(work)]) == 0
    (work / "wheels.csv").write_text("my own table\n")
    assert main(["export", str(work / "out.h5"), "--csv", str(work)]) == 1
    assert "not an export vbi wrote" in capsys.readouterr().err
    assert main(["run", case, "-o", str(foreign), "--overwrite"]) == 0
    assert load_results(foreign).steps > 0


# --------------------------------------------------------------------------- corruption


def _flip_chunk(path: Path, dataset: str) -> None:
    with h5py.File(path, "r") as f:
        ds = f[dataset]
        assert ds.fletcher32
        chunk = ds.id.get_chunk_info(0)
    with open(path, "r+b") as f:
        f.seek(chunk.byte_offset + chunk.size // 2)
        byte = f.read(1)
        f.seek(-1, os.SEEK_CUR)
        f.write(bytes([byte[0] ^ 0x5A]))


def test_corrupted_results_are_one_clean_error(work, capsys):
    for dataset in ("wheels/contact_force", "bridge/deflection", "time"):
        bad = work / f"bad-{dataset.replace('/', '-')}.h5"
        shutil.copy(work / "out.h5", bad)
        _flip_chunk(bad, dataset)
        with pytest.raises(InputError, match="damaged file"):
            load_results(bad)
        assert main(["export", str(bad), "--csv", str(work / "csv")]) == 1
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "damaged file" in err


def test_corrupted_text_is_detected(work):
    bad = work / "bad-text.h5"
    data = bytearray((work / "out.h5").read_bytes())
    at = data.find(b"quarter-car")  # the embedded case, in the global heap
    assert at > 0
    data[at] ^= 0x01
    bad.write_bytes(bytes(data))
    with pytest.raises(InputError, match="does not match its checksum"):
        load_results(bad)


def test_corrupted_study_rows_are_one_clean_error(work, capsys):
    out = work / "s.h5"
    assert main(["batch", str(work / "study.yaml"), "-o", str(out), "-j", "1"]) == 0
    capsys.readouterr()
    _flip_chunk(out, "runs/wall_s")
    with pytest.raises(InputError, match="damaged file"):
        read_table(out)
    assert main(["batch", str(work / "study.yaml"), "-o", str(out), "--resume"]) == 1
    err = capsys.readouterr().err
    assert "damaged" in err and "Traceback" not in err


# --------------------------------------------------------------------------- changed inputs


def test_resume_refuses_a_study_whose_bridge_file_changed(work, capsys):
    study = load_study(str(work / "study.yaml"))
    assert set(study.inputs) == {"case.yaml", "bridge.yaml", "../" * 0 + _library_vehicle(study)}
    out = work / "s.h5"

    def stop(done, failed):
        raise KeyboardInterrupt

    report = run_study(study, out, jobs=1, batch_size=1, progress=stop)
    assert report.interrupted and report.computed == 1
    (work / "bridge.yaml").write_text(BRIDGE.replace("3.5e10", "1.75e10"))  # E halved
    args = ["batch", str(work / "study.yaml"), "-o", str(out), "--resume", "-j", "1"]
    assert main(args) == 1
    err = capsys.readouterr().err
    assert "bridge.yaml: changed since" in err and "mix inputs" in err
    # the same when the HDF5 file is gone and the journal decides
    out.write_bytes(b"")
    assert journal_path(out).is_file()
    assert main(args) == 1
    assert "bridge.yaml: changed since" in capsys.readouterr().err
    (work / "bridge.yaml").write_text(BRIDGE)
    assert main(args) == 0
    assert sorted(read_table(out).index.tolist()) == [0, 1, 2, 3]


def _library_vehicle(study) -> str:
    [name] = [k for k in study.inputs if k.endswith("quarter-car.yaml")]
    return name


# --------------------------------------------------------------------------- Dask


def test_the_scheduler_address_is_checked_in_full():
    assert parse_scheduler("dask://10.0.0.2:8786") == ("dask", "tcp://10.0.0.2:8786")
    assert parse_scheduler("dask+tls://sched.lan:8786") == ("dask", "tls://sched.lan:8786")
    assert parse_scheduler("dask://[::1]:8786") == ("dask", "tcp://[::1]:8786")
    for bad in (
        "dask://h:0",
        "dask://h:65536",
        "dask://h:80/x",
        "dask://a b:1",
        "dask://:1",
        "dask://[zz]:1",
        "tcp://h:1",
        "dask://h",
    ):
        with pytest.raises(InputError, match="--scheduler"):
            parse_scheduler(bad)
    pytest.importorskip("distributed")
    with pytest.raises(InputError, match="plain TCP"):
        check_scheduler("dask://h:1", None, TLSFiles(ca_file="ca.pem"))
    with pytest.raises(InputError, match="file not found"):
        check_scheduler("dask+tls://h:1", None, TLSFiles(ca_file="no-such-ca.pem"))
    with pytest.raises(InputError, match="dask\\+tls"):
        check_scheduler("local", None, TLSFiles(cert="c.pem"))


def test_checksums_cost_little_space(made):
    """Chunked, checksummed datasets: the file stays within 2x of its raw data."""
    with h5py.File(made / "out.h5") as f:
        raw = []
        f.visititems(lambda n, o: raw.append(o.nbytes) if isinstance(o, h5py.Dataset) else None)
    assert (made / "out.h5").stat().st_size < 2 * sum(raw) + 200_000
    assert np.isfinite(load_results(made / "out.h5").t).all()
