"""Throughput of ``vbi batch`` (issues #8, #15): run-steps per second, serial, lockstep, pool.

The study: ``--runs`` crossings (default 10,000) of the planar 5-axle articulated truck over
``ss-25m`` (40 elements, dt = 1 ms) at 50 speeds from 10 to 35 m/s, ``runs / 50`` ISO 8608
class B roads each (every run its own seed), the front axle starting 13 m before the bridge
(the whole truck on the approach), summaries kept. Issue 15's targets: the 10,000 crossings in
<= 60 s (>= 420,000 run-steps/s) on 2 cores, the whole process tree's peak memory <= 1 GB.
Modes:

* ``serial``: one process, every run marched alone (a sample of runs);
* ``lockstep``: one process, runs marched in lockstep groups (a sample of runs);
* ``pool``: the whole study, lockstep groups on a process pool of ``-j`` workers (``vbi
  batch``'s default);
* ``vbi run``: separate ``vbi run`` processes for a sample of runs, extrapolated to the
  study (process start, imports, YAML and the run, each time).

A run-step is one time step of one crossing. Peak memory is the largest resident set (VmHWM)
of the parent and of any worker process; the tree's peak is bounded by the parent's plus the
workers' peaks. The load average of the machine is printed beside each figure (on a busy
machine the figures are lower bounds of what vbi does).

    .venv/bin/python benchmarks/batch.py [-j 2] [--runs 10000] [--sample 100] [--processes 20]
        [--only pool] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import h5py

from vbi.batch import load_study, run_study
from vbi.commands._common import format_table

STUDY = """\
name: bench
base:
  name: bench
  bridge: ss-25m
  vehicles: [{model: 5-axle-articulated, speed: 20.0, start: -13.0}]
  road: {profile: iso8608, class: B}
  solver: {coupling: lagrange, dt: 1.0e-3}
sweep:
  vehicles[0].speed: {from: 10, to: 35, num: 50}
repeats: REPEATS
seed: 2026
"""

#: Issue 15's targets for the 10,000-crossing study on 2 cores.
TARGET_RUN_STEPS_PER_S = 420_000
TARGET_TREE_MIB = 1024


def _descendants(pid: int) -> list[int]:
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry))
    out, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


def _hwm(pid: int) -> int:
    """Peak resident set of a process (bytes), 0 if gone."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


class PeakMemory:
    """Polls the peak resident set of this process's descendants while running."""

    def __init__(self) -> None:
        self.peak: dict[int, int] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._poll, daemon=True)

    def _poll(self) -> None:
        while not self._stop.wait(0.2):
            for pid in _descendants(os.getpid()):
                self.peak[pid] = max(self.peak.get(pid, 0), _hwm(pid))

    def __enter__(self) -> PeakMemory:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()

    @property
    def worker_bytes(self) -> int:
        return max(self.peak.values(), default=0)


def _run(study, out: Path, **options) -> tuple[float, int, int]:
    """Wall time (s), run-steps and failures of a batch into ``out``."""
    start = time.perf_counter()
    report = run_study(study, out, overwrite=True, **options)
    wall = time.perf_counter() - start
    with h5py.File(out, "r") as f:
        steps = int(f["runs/steps"][()].sum())
    return wall, steps, report.failed


def _sample_study(directory: Path, sample: int) -> Path:
    """A study of ``sample`` runs spread over the same speeds (repeats fewer)."""
    repeats = max(1, sample // 50)
    path = directory / f"sample-{sample}.yaml"
    path.write_text(STUDY.replace("REPEATS", str(repeats)))
    return path


def _separate_processes(directory: Path, count: int) -> tuple[float, int]:
    """Wall time and run-steps of ``count`` separate ``vbi run`` processes."""
    case = directory / "case.yaml"
    case.write_text(
        "name: one\nbridge: ss-25m\n"
        "vehicles: [{model: 5-axle-articulated, speed: 20.0, start: -13.0}]\n"
        "road: {profile: iso8608, class: B, seed: 1}\nsolver: {dt: 1.0e-3}\n"
    )
    steps = 0
    start = time.perf_counter()
    for k in range(count):
        speed = 10.0 + 25.0 * k / max(1, count - 1)
        out = subprocess.run(
            [
                sys.executable,
                "-m",
                "vbi",
                "run",
                str(case),
                "--no-output",
                "--json",
                "--set",
                f"vehicles[0].speed={speed}",
                "--set",
                f"road.seed={k}",
            ],
            capture_output=True,
            text=True,
            check=True,
        )
        steps += json.loads(out.stdout)["steps"]
    return time.perf_counter() - start, steps


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--sample", type=int, default=100, help="runs of the 1-process modes")
    parser.add_argument("--processes", type=int, default=20, help="separate vbi run processes")
    parser.add_argument("--runs", type=int, default=10000, help="crossings of the pool study")
    parser.add_argument(
        "--only", choices=("serial", "lockstep", "pool", "vbi run"), action="append"
    )
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    modes = args.only or ["serial", "lockstep", "pool", "vbi run"]
    rows, data = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        full = load_study(str(_sample_study(d, args.runs)))
        sample = load_study(str(_sample_study(d, args.sample)))
        for mode, study, options in (
            ("serial", sample, {"jobs": 1, "lockstep": False}),
            ("lockstep", sample, {"jobs": 1}),
            ("pool", full, {"jobs": args.jobs}),
        ):
            if mode not in modes:
                continue
            with PeakMemory() as memory:
                wall, steps, failed = _run(study, d / f"{mode}.h5", **options)
            data[mode] = {
                "runs": study.n_runs,
                "run_steps": steps,
                "wall_s": wall,
                "run_steps_per_s": steps / wall,
                "s_per_crossing": wall / study.n_runs,
                "failed": failed,
                "worker_peak_mib": memory.worker_bytes / 2**20,
                "workers_peak_sum_mib": sum(memory.peak.values()) / 2**20,
                "load_average": os.getloadavg()[0],
            }
        if "vbi run" in modes:
            wall, steps = _separate_processes(d, args.processes)
            data["vbi run"] = {
                "runs": args.processes,
                "run_steps": steps,
                "wall_s": wall,
                "run_steps_per_s": steps / wall,
                "s_per_crossing": wall / args.processes,
                "failed": 0,
                "worker_peak_mib": 0.0,
                "workers_peak_sum_mib": 0.0,
                "load_average": os.getloadavg()[0],
            }
    data["parent_peak_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    if "vbi run" in data and "pool" in data:
        data["speedup_per_crossing_vs_vbi_run"] = (
            data["vbi run"]["s_per_crossing"] / data["pool"]["s_per_crossing"]
        )
    if "pool" in data:
        data["pool_study_wall_s"] = data["pool"]["wall_s"]
        data["tree_peak_mib"] = data["parent_peak_mib"] + data["pool"]["workers_peak_sum_mib"]
    if args.json:
        print(json.dumps(data, indent=2))
        return 0
    for mode in modes:
        e = data[mode]
        rows.append(
            [
                mode,
                e["runs"],
                e["run_steps"],
                e["wall_s"],
                e["run_steps_per_s"],
                e["s_per_crossing"] * 1e3,
                e["worker_peak_mib"],
                e["load_average"],
            ]
        )
    print(
        format_table(
            [
                "mode",
                "runs",
                "run-steps",
                "wall [s]",
                "run-steps/s",
                "ms/crossing",
                "worker peak [MiB]",
                "load avg",
            ],
            rows,
        )
    )
    if "pool" in data:
        p = data["pool"]
        print(
            f"\npool on {args.jobs} workers: the {p['runs']} crossings in {p['wall_s']:.1f} s, "
            f"{p['run_steps_per_s']:,.0f} run-steps/s (target >= {TARGET_RUN_STEPS_PER_S:,} "
            f"for 10,000 on 2 cores); peak memory of the tree <= {data['tree_peak_mib']:.0f} "
            f"MiB (parent {data['parent_peak_mib']:.0f} MiB; target <= {TARGET_TREE_MIB} MiB); "
            f"load average {p['load_average']:.2f}"
        )
    if "speedup_per_crossing_vs_vbi_run" in data:
        print(
            f"cost per crossing {data['speedup_per_crossing_vs_vbi_run']:.0f} x lower than "
            "separate vbi run processes"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
