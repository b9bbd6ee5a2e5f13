"""vbi batch: parallel runs equal solo runs, seeds, failures, kill and resume, Dask (#8)."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from vbi.batch import daf_statistics, load_study, read_table, run_seed, run_study
from vbi.batch.executors import open_pool
from vbi.batch.stats import StudyTable
from vbi.case import case_from_document
from vbi.cli import main
from vbi.config import Document
from vbi.errors import InputError
from vbi.simulate import simulate

ROOT = Path(__file__).resolve().parent.parent

#: 6 speeds x 2 road classes x 4 realisations = 48 runs of the 5-axle truck on ss-25m.
STUDY = """\
name: few-dozen
base:
  name: base
  bridge: ss-25m
  vehicles: [{model: 5-axle-articulated, speed: 20.0, start: -13.0}]
  road: {profile: iso8608, class: B}
  solver: {dt: 2.0e-3}
  output: {sensors: [{name: mid, x: 12.5}, {name: quarter, x: 6.25}]}
sweep:
  vehicles[0].speed: {from: 10, to: 35, step: 5}
  road.class: [A, B]
repeats: 4
seed: 808
"""


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The study run once on 2 local worker processes, uninterrupted."""
    d = tmp_path_factory.mktemp("batch")
    (d / "study.yaml").write_text(STUDY)
    study = load_study(str(d / "study.yaml"))
    report = run_study(study, d / "ref.h5", jobs=2)
    assert report.ok and report.computed == 48
    return study, read_table(d / "ref.h5"), d


def columns(table: StudyTable) -> dict[str, np.ndarray]:
    out = {}
    for sensor, cols in table.sensors.items():
        for col, values in cols.items():
            out[f"{sensor}/{col}"] = values
    return out


def assert_same_tables(a: StudyTable, b: StudyTable) -> None:
    """Equal to round-off: 1e-10 relative, except the bridge accelerations, which the march
    itself amplifies round-off into at ~1e-9 (see test_batch_lockstep: a solo run moves that
    much when its input changes by 1e-15); 1e-7 is two orders above that. Shear extremes sit at
    the jump under a wheel, where a force's position in the element decides V(x⁺): 1e-9."""
    np.testing.assert_array_equal(a.index, b.index)
    np.testing.assert_array_equal(a.status, b.status)
    cb = columns(b)
    for key, values in columns(a).items():
        rtol = 1e-7 if key.endswith("acceleration_max") else 1e-10
        rtol = 1e-9 if "shear_" in key else rtol
        np.testing.assert_allclose(values, cb[key], rtol=rtol, err_msg=key)


def road_seeds(path) -> dict[int, str]:
    with h5py.File(path, "r") as f:
        rows = f["runs"].attrs["rows"]
        return dict(
            zip(f["runs/index"][:rows].tolist(), f["runs/road_seed"].asstr()[:rows], strict=True)
        )


def test_two_workers_equal_the_runs_one_by_one(reference):
    study, table, _ = reference
    assert sorted(table.index.tolist()) == list(range(48)) and table.ok.all()
    seeds = road_seeds(reference[2] / "ref.h5")
    for row, i in enumerate(table.index):
        data = study.case_data(int(i), 808)
        alone = simulate(case_from_document(Document(data, "<run>")), seed=run_seed(808, int(i)))
        s = alone.summary()
        assert seeds[int(i)] == str(alone.seeds["road"])
        for sensor in ("mid", "quarter"):
            for q in ("deflection", "moment"):
                # lockstep vs alone: round-off, amplified at most ~1e3 by the march
                got = table.sensors[sensor][f"{q}_daf"][row]
                assert got == pytest.approx(s["sensors"][sensor][q]["daf"], rel=1e-10)
        assert table.values["vehicles[0].speed"][row] == data["vehicles"][0]["speed"]


def test_seeds_do_not_depend_on_workers_order_or_batching(reference, tmp_path):
    study, table, d = reference
    # one worker, other batches, no lockstep: other order of completion, other grouping
    report = run_study(study, tmp_path / "serial.h5", jobs=1, batch_size=5, lockstep=False)
    assert report.ok
    assert road_seeds(tmp_path / "serial.h5") == road_seeds(d / "ref.h5")
    assert_same_tables(read_table(tmp_path / "serial.h5"), table)
    # and the road itself: run k's profile is a function of (study seed, k) alone
    from vbi.simulate import prepare

    data = study.case_data(17, 808)
    case = case_from_document(Document(data, "<run>"))
    a = prepare(case, seed=run_seed(808, 17)).road
    b = prepare(case, seed=np.random.SeedSequence(808).spawn(18)[17]).road
    x = np.linspace(-10.0, 30.0, 501)
    np.testing.assert_array_equal(a.elevation(x), b.elevation(x))
    assert str(a.seed_entropy) == road_seeds(d / "ref.h5")[17]


def test_statistics_per_grid_point(reference):
    _, table, _ = reference
    stats = daf_statistics(table)
    assert len(stats) == 6 * 2 * 2 * 3  # points x sensors x quantities (deflection, moment, shear)
    first = stats[0]
    assert first["point"] == {"vehicles[0].speed": 10.0, "road.class": "A"}
    rows = [
        r
        for r in range(48)
        if table.values["vehicles[0].speed"][r] == 10.0 and table.values["road.class"][r] == "A"
    ]
    x = table.sensors[first["sensor"]][f"{first['quantity']}_daf"][rows]
    assert first["n"] == 4 and first["mean"] == pytest.approx(x.mean(), rel=1e-14)


def test_statistics_of_known_numbers():
    table = StudyTable(
        "t",
        6,
        ["v"],
        ["v"],
        np.arange(6),
        np.array([0, 0, 0, 0, 0, 1]),
        [""] * 5 + ["boom"],
        {"v": [1.0] * 6},
        {
            "s": {
                "deflection_daf": np.array([1.0, 1.1, 1.2, 1.3, 1.4, np.nan]),
                "moment_daf": np.full(6, np.nan),
            }
        },
        np.zeros(6),
        np.zeros(6),
    )
    (s,) = daf_statistics(table)
    # by hand: linear interpolation between order statistics at 0.05 * 4 = 0.2 and 3.8
    assert (s["runs"], s["failed"], s["n"]) == (6, 1, 5)
    assert s["mean"] == pytest.approx(1.2) and s["std"] == pytest.approx(np.sqrt(0.025))
    assert (s["p5"], s["p50"], s["p95"], s["max"]) == pytest.approx((1.02, 1.2, 1.38, 1.4))
    assert table.failures() == [(5, "boom")]


def test_failed_run_is_recorded_and_the_exit_status_says_so(tmp_path, capsys):
    (tmp_path / "s.yaml").write_text(
        "name: f\nbase:\n  name: b\n  bridge: ss-25m\n"
        "  vehicles: [{model: 2-axle-rigid, speed: 25.0, start: -8.0}]\n"
        "  solver: {dt: 4.0e-3}\n  output: {sensors: [{name: s, x: 7.5}]}\n"
        "sweep:\n  bridge: [ss-15m, ss-25m]\n  output.sensors[0].x: [7.5, 20.0]\n"
    )
    out = tmp_path / "f.h5"
    assert main(["batch", str(tmp_path / "s.yaml"), "-o", str(out), "-j", "1"]) == 1
    text = capsys.readouterr().out
    assert "1 failed runs:" in text
    assert "1 x (runs 1): " in text and "output.sensors[0].x: must be on the bridge" in text
    table = read_table(out)
    assert table.status.tolist() == [0, 1, 0, 0]
    assert "in [0, 15] m, got 20" in table.errors[1]
    assert np.isnan(table.sensors["s"]["deflection_daf"][1])
    assert np.isfinite(table.sensors["s"]["deflection_daf"][[0, 2, 3]]).all()
    # a resume has nothing to do: failures are results, not gaps
    assert main(["batch", str(tmp_path / "s.yaml"), "-o", str(out), "--resume", "--json"]) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["computed"] == 0 and summary["failed"] == 1


def _rows(path: Path) -> int:
    try:
        with h5py.File(path, "r", locking=False) as f:
            return int(f["runs"].attrs["rows"])
    except (OSError, KeyError):
        return 0


def _group_alive(pgid: int) -> list[str]:
    """Processes of process group ``pgid`` that still run (zombies excluded)."""
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] not in ("Z", "X"):
            out.append(entry)
    return out


def _run(cmd: list[str], timeout: float) -> subprocess.CompletedProcess:
    """``cmd`` in a session of its own; past ``timeout`` s the session is killed and the test
    fails with what it printed (a hang is a failure, never a stuck CI job)."""
    proc = subprocess.Popen(
        cmd,
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        stdout, stderr = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=10)
        pytest.fail(f"{' '.join(cmd)} still ran after {timeout} s:\n{stdout}\n{stderr}")
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    return subprocess.CompletedProcess(cmd, proc.returncode, stdout, stderr)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_kill_the_parent_then_resume_gives_every_run_once(reference):
    from vbi.batch.journal import journal_path, scan

    _, table, d = reference
    out = d / "killed.h5"
    cmd = [sys.executable, "-m", "vbi", "batch", str(d / "study.yaml"), "-o", str(out)]
    proc = subprocess.Popen(
        [*cmd, "-j", "2", "--batch-size", "2", "--no-progress"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while _rows(out) < 6 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert proc.poll() is None, "the batch ended before it could be killed"
        assert time.monotonic() < deadline, "the batch wrote no 6 rows in 120 s"
        os.kill(proc.pid, signal.SIGKILL)  # the parent only, mid-way
        proc.wait(timeout=10)
        # its workers (and the forkserver) see the parent gone and exit on their own
        deadline = time.monotonic() + 20
        while _group_alive(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _group_alive(proc.pid), "workers outlived their killed batch parent"
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    done = len(scan(journal_path(out)).indices)  # runs completed (journalled) before the kill
    assert 6 <= done < 48
    result = _run([*cmd, "--resume", "-j", "2", "--json"], timeout=240)
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["already_done"] == done and summary["computed"] == 48 - done
    final = read_table(out)
    assert final.index.tolist() == list(range(48))  # sorted; each exactly once
    with h5py.File(out, "r") as f:
        assert sorted(f["runs/index"][()].tolist()) == list(range(48))
    assert road_seeds(out) == road_seeds(d / "ref.h5")
    assert_same_tables(final, table)
    assert not journal_path(out).exists()  # complete: the journal is gone


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_a_batch_whose_parent_raises_leaves_no_worker_alive(reference, tmp_path, monkeypatch):
    import vbi.batch.run as batch_run

    study, _, _ = reference
    opened, original = [], batch_run.open_pool

    @contextlib.contextmanager
    def spy(*args, **kwargs):
        with original(*args, **kwargs) as pool:
            opened.append(pool.executor)
            yield pool

    monkeypatch.setattr(batch_run, "open_pool", spy)
    workers: list[int] = []

    def progress(done, failed):
        workers.extend(opened[0]._processes)  # the worker processes, busy with batches
        raise RuntimeError("the parent fails")

    with pytest.raises(RuntimeError, match="the parent fails"):
        run_study(study, tmp_path / "raises.h5", jobs=2, batch_size=2, progress=progress)
    assert len(workers) == 2
    deadline = time.monotonic() + 10
    alive = workers
    while alive and time.monotonic() < deadline:
        alive = [pid for pid in workers if _running(pid)]
        time.sleep(0.05)
    assert not alive, f"worker processes {alive} outlived the batch"
    # and the file keeps the batch that was appended
    from vbi.batch.store import StudyStore

    store = StudyStore.resume(tmp_path / "raises.h5", study, None)
    assert len(store.done) == store.rows == 2
    store.close()


def _running(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except OSError:
        return False


def test_dask_cluster_gives_the_local_result(reference):
    distributed = pytest.importorskip("distributed")
    study, table, d = reference
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        address = cluster.scheduler_address.removeprefix("tcp://")
        report = run_study(study, d / "dask.h5", scheduler=f"dask://{address}")
    assert report.ok and report.computed == 48 and "Dask scheduler" in report.workers
    assert road_seeds(d / "dask.h5") == road_seeds(d / "ref.h5")
    assert_same_tables(read_table(d / "dask.h5"), table)


def test_dask_missing_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(InputError, match=r"pip install 'vbi-sim\[dask\]'"):
        with open_pool("dask-local", 2):
            pass
    with pytest.raises(InputError, match="expected local, dask-local, dask://HOST:PORT"):
        with open_pool("dask:/nowhere", 2):
            pass


def test_refuses_to_resume_another_study_or_to_overwrite(reference, tmp_path):
    study, _, d = reference
    other = tmp_path / "other.yaml"
    other.write_text(STUDY.replace("repeats: 4", "repeats: 5"))
    with pytest.raises(InputError, match="made from a different study"):
        run_study(load_study(str(other)), d / "ref.h5", resume=True)
    with pytest.raises(InputError, match="exists; use --resume"):
        run_study(study, d / "ref.h5")


def test_keep_sensors_and_histories(tmp_path):
    from vbi.io.hdf5 import load_results

    (tmp_path / "s.yaml").write_text(
        STUDY.replace("step: 5}", "step: 25}").replace("repeats: 4", "repeats: 1")
    )
    study = load_study(str(tmp_path / "s.yaml"))
    assert study.n_runs == 4
    run_study(study, tmp_path / "s.h5", jobs=1, keep="sensors")
    run_study(study, tmp_path / "h.h5", jobs=1, keep="histories")
    for i in range(4):
        data = study.case_data(i, 808)
        alone = simulate(case_from_document(Document(data, "<run>")), seed=run_seed(808, i))
        with h5py.File(tmp_path / "s.h5", "r") as f:
            g = f[f"sensor_histories/{i}"]
            np.testing.assert_array_equal(g["time"][()], alone.t)
            np.testing.assert_allclose(
                g["deflection"][:, 0], alone.sensor("mid").deflection, rtol=1e-10
            )
            assert g["moment"].attrs["units"] == "N m"
            np.testing.assert_allclose(g["contact_force"][()], alone.contact_force, rtol=1e-10)
        with h5py.File(tmp_path / "h.h5", "r") as f:
            name = dict(
                zip(f["runs/index"][()].tolist(), f["runs/history_file"].asstr()[()], strict=True)
            )[i]
        loaded = load_results(tmp_path / name)
        np.testing.assert_allclose(
            loaded.sensor("mid").moment, alone.sensor("mid").moment, rtol=1e-10
        )
        assert loaded.seeds["road"] == alone.seeds["road"]


def test_plot_draws_daf_against_speed_with_bands_and_histograms(reference, tmp_path):
    pytest.importorskip("matplotlib")
    from vbi.plots import plot_file
    from vbi.plots.study import figures

    _, table, d = reference
    written = plot_file(d / "ref.h5", tmp_path / "fig.png")
    assert [p.name for p in written] == ["fig-daf.png", "fig-histogram.png"]
    assert all(p.stat().st_size > 10_000 for p in written)
    fig = figures(d / "ref.h5", ["daf"])["daf"]
    top = fig.axes[0]
    assert top.get_xlabel() == "" and fig.axes[-1].get_xlabel() == "vehicle 1 speed (m/s)"
    assert [ax.get_ylabel() for ax in fig.axes][2] == "DAF of the shear force"
    median = next(ln for ln in top.lines if ln.get_label() == "mid, road class A")
    stats = [
        s
        for s in daf_statistics(table)
        if s["quantity"] == "deflection"
        and s["sensor"] == "mid"
        and s["point"]["road.class"] == "A"
    ]
    # four lines: the 5-95 % ranges are bars, each line shifted by the same small offset
    shift = median.get_xdata() - [10.0, 15.0, 20.0, 25.0, 30.0, 35.0]
    assert np.ptp(shift) < 1e-12 and 0 < abs(shift[0]) <= 0.2 * 5.0
    np.testing.assert_allclose(median.get_ydata(), [s["p50"] for s in stats])
    assert len(top.collections) == 4  # one percentile range (error bars) per line


def test_a_study_file_without_shear_columns_reads_and_resumes(reference, tmp_path):
    """A study file of a vbi before the shear columns: read, summarised (deflection and
    moment only) and resumed; the resumed runs get the shear columns, the earlier rows NaN."""
    import shutil

    study, table, d = reference
    old = tmp_path / "old.h5"
    shutil.copy(d / "ref.h5", old)
    with h5py.File(old, "r+") as f:
        for g in f["runs"]["sensors"].values():
            for col in ("shear_daf", "shear_dynamic", "shear_static"):
                del g[col]
        f["runs"].attrs["rows"] = 40  # the last 8 runs not yet written
    before = read_table(old)
    assert {s["quantity"] for s in daf_statistics(before)} == {"deflection", "moment"}
    report = run_study(study, old, jobs=1, resume=True)
    assert report.ok and report.computed == 8
    after = read_table(old)
    for sensor, cols in after.sensors.items():
        shear = cols["shear_daf"]
        resumed = np.isfinite(shear)  # the table is in run order, the file in finishing order
        assert resumed.sum() == 8
        np.testing.assert_allclose(
            shear[resumed], table.sensors[sensor]["shear_daf"][resumed], rtol=1e-9
        )
        np.testing.assert_allclose(
            cols["moment_daf"], table.sensors[sensor]["moment_daf"], rtol=1e-10
        )
