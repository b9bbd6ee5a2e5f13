"""Modal bridges (issue #13): µs per step, full beam vs its 10- and 20-mode reductions, and a
10,000-crossing study on the 10-mode bridge.

* Per step: the planar 5-axle articulated truck over ``ss-25m`` (40 elements, 80 DOFs) at
  25 m/s, dt = 1 ms, smooth road, one ``lagrange`` march (best of ``--repeat``), timed around
  :func:`vbi.coupling.march` only (the prepared system built once, outside the timing);
  also the whole ``simulate`` (preparation, march, reduction) per step.
* Study: 10,000 crossings of the same truck over ``{kind: modal, of: ss-25m, modes: 10}``:
  50 speeds from 10 to 35 m/s × 200 ISO 8608 class B roads, every run its own seed, the
  front axle 13 m before the bridge, summaries kept, ``vbi batch`` on ``-j`` workers
  (lockstep groups). Run-steps/s = Σ steps / wall time. ``--runs`` scales the study down.

    .venv/bin/python benchmarks/modal.py [-j 2] [--runs 10000] [--json] [--no-study]

Target (issue #13): a 20-mode Lagrange step <= 10 us; every per-step line prints the machine's
1-minute load average beside its figures.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import h5py

from vbi.batch import load_study, run_study
from vbi.commands._common import format_table
from vbi.config import Document
from vbi.coupling import march
from vbi.prepare import prepare
from vbi.simulate import simulate

BRIDGES = {
    "full (80 DOFs)": "ss-25m",
    "10 modes": {"kind": "modal", "of": "ss-25m", "modes": 10},
    "20 modes": {"kind": "modal", "of": "ss-25m", "modes": 20},
}

STUDY = """\
name: modal-{runs}
base:
  name: bench
  bridge: {{kind: modal, of: ss-25m, modes: 10}}
  vehicles: [{{model: 5-axle-articulated, speed: 20.0, start: -13.0}}]
  road: {{profile: iso8608, class: B}}
  solver: {{coupling: lagrange, dt: 1.0e-3}}
sweep:
  vehicles[0].speed: {{from: 10, to: 35, num: 50}}
repeats: {repeats}
seed: 2026
"""


def _case(bridge):
    from vbi.case import case_from_document

    data = {
        "name": "bench",
        "bridge": bridge,
        "vehicles": [{"model": "5-axle-articulated", "speed": 25.0, "start": -13.0}],
        "road": {"profile": "smooth"},
        "solver": {"coupling": "lagrange", "dt": 1.0e-3},
    }
    return case_from_document(Document(data, "<benchmark>"))


def per_step(repeat: int) -> dict:
    out = {}
    for label, bridge in BRIDGES.items():
        case = _case(bridge)
        prep = prepare(case)
        n = len(prep.contact.t) - 1
        best_march = best_run = float("inf")
        for _ in range(repeat):
            t0 = time.perf_counter()
            march(prep.system, "lagrange")
            best_march = min(best_march, time.perf_counter() - t0)
            t0 = time.perf_counter()
            simulate(case)
            best_run = min(best_run, time.perf_counter() - t0)
        out[label] = {
            "bridge_dofs": prep.bridge.ndof,
            "steps": n,
            "march_us_per_step": 1e6 * best_march / n,
            "simulate_us_per_step": 1e6 * best_run / n,
            "load_average": os.getloadavg()[0],
        }
    return out


def study(runs: int, jobs: int) -> dict:
    repeats = max(1, runs // 50)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "study.yaml"
        path.write_text(STUDY.format(runs=50 * repeats, repeats=repeats))
        s = load_study(str(path))
        out = Path(tmp) / "study.h5"
        t0 = time.perf_counter()
        report = run_study(s, out, jobs=jobs, overwrite=True)
        wall = time.perf_counter() - t0
        with h5py.File(out, "r") as f:
            steps = int(f["runs/steps"][()].sum())
    return {
        "runs": s.n_runs,
        "failed": report.failed,
        "jobs": jobs,
        "run_steps": steps,
        "wall_s": wall,
        "run_steps_per_s": steps / wall,
        "load_average": os.getloadavg()[0],
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--runs", type=int, default=10000, help="crossings of the study")
    parser.add_argument("--repeat", type=int, default=5, help="timings per bridge (best)")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--no-study", action="store_true", help="the per-step table only")
    args = parser.parse_args(argv)
    data = {"per_step": per_step(args.repeat)}
    if not args.no_study:
        data["study"] = study(args.runs, args.jobs)
    if args.json:
        print(json.dumps(data, indent=2))
        return 0
    rows = [
        [
            k,
            v["bridge_dofs"],
            v["steps"],
            v["march_us_per_step"],
            v["simulate_us_per_step"],
            v["load_average"],
        ]
        for k, v in data["per_step"].items()
    ]
    headers = ["bridge", "DOFs", "steps", "march µs/step", "simulate µs/step", "load"]
    print(format_table(headers, rows))
    t20 = data["per_step"]["20 modes"]["march_us_per_step"]
    print(f"20-mode march step: {t20:.1f} µs, target <= 10: {'ok' if t20 <= 10 else 'NOT met'}")
    if args.no_study:
        return 0
    s = data["study"]
    print(
        f"\nstudy: {s['runs']} crossings ({s['failed']} failed) on {s['jobs']} workers, "
        f"{s['run_steps']} run-steps in {s['wall_s']:.1f} s: {s['run_steps_per_s']:,.0f} "
        f"run-steps/s (targets for 10,000 on 2 cores: < 60 s, >= 450,000 run-steps/s); "
        f"load average {s['load_average']:.2f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
