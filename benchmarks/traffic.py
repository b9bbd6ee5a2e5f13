"""Cost of ``vbi traffic`` (issue #19): a simulated day of a two-lane highway on ``ss-25m``.

The example traffic (``cases/traffic/two-lane-highway.yaml``: 2,000 trucks a day, one lane
each way, five classes, ISO 8608 class A road, dt = 2 ms) over ``ss-25m`` (the full
40-element beam). Every event is a coupled (Lagrange) crossing of all its trucks; its
static twin is the reducer's static reference of the same run. Measured:

* the parent's work: the stream and the events (once), each event's recipe (the case
  without its vehicles; the workers scale the trucks' vehicles), per event;
* a sample of events run alone in this process, one BLAS thread (per-event CPU time by
  the number of trucks on the bridge, and per time step; CPU time, not wall time, so that
  a shared machine does not inflate it; the wall time is printed beside it);
* with ``--days D`` the whole stream of D days through ``run_study`` on ``-j`` workers
  (the wall time of ``vbi traffic`` without its process start);
* the extrapolation to a year on a 16-worker cluster: events a year × the mean per-event
  cost / 16, plus the parent's serial per-event work (case building, journal and table
  writes), which does not parallelise.

    python benchmarks/traffic.py [-j 2] [--sample 40] [--days 1] [--json]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from vbi.batch import run_study
from vbi.batch.worker import RunTask, run_batch
from vbi.traffic.study import load_traffic, traffic_study

ROOT = Path(__file__).resolve().parent.parent
TRAFFIC = ROOT / "cases" / "traffic" / "two-lane-highway.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-j", "--jobs", type=int, default=2)
    ap.add_argument("--sample", type=int, default=40, help="events run alone for the cost")
    ap.add_argument("--days", type=float, default=0.0, help="also run this many days")
    ap.add_argument("--bridge", default="ss-25m")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    t = time.perf_counter()
    traffic = load_traffic(TRAFFIC)
    study = traffic_study(traffic, args.bridge, 1.0)
    stream_s = time.perf_counter() - t
    n_events = study.n_runs
    sizes = study.events.sizes()

    t = time.process_time()
    for i in range(min(200, n_events)):
        study.event_case(i)
    expand_s = (time.process_time() - t) / min(200, n_events)
    rng = np.random.default_rng(0)
    pick = sorted(rng.choice(n_events, size=min(args.sample, n_events), replace=False))
    multi = [i for i in np.flatnonzero(sizes > 1)[:5] if i not in pick]
    pick = sorted(set(pick) | set(int(i) for i in multi))
    t = time.perf_counter()
    cases = {i: study.case_data(i) for i in pick}
    case_s = (time.perf_counter() - t) / len(pick)
    cost: dict[int, list[float]] = defaultdict(list)
    steps = []
    walls = []
    for i in pick:
        t, c = time.perf_counter(), time.process_time()
        (out,) = run_batch([RunTask(i, cases[i], "bench", None, study.seed, study.expand)])
        wall = time.process_time() - c  # CPU time: robust on a shared machine
        walls.append(time.perf_counter() - t)
        assert out.ok, out.error
        cost[int(sizes[i])].append(wall)
        steps.append(out.steps)
    mean_by_size = {k: float(np.mean(v)) for k, v in sorted(cost.items())}
    share = {int(k): float(np.mean(sizes == k)) for k in np.unique(sizes)}
    per_event = sum(share[k] * mean_by_size.get(k, mean_by_size[max(mean_by_size)]) for k in share)
    per_step = float(np.sum([c for v in cost.values() for c in v]) / np.sum(steps))
    day_2 = n_events * per_event / args.jobs
    year_events = 365 * n_events
    year_16 = year_events * per_event / 16 + year_events * case_s
    result = {
        "trucks_per_day": len(study.stream),
        "events_per_day": n_events,
        "events_by_trucks": {int(k): int(np.sum(sizes == k)) for k in np.unique(sizes)},
        "stream_and_events_s": stream_s,
        "parent_case_per_event_s": case_s,
        "worker_vehicle_scaling_per_event_s": expand_s,
        "event_cost_by_trucks_s": mean_by_size,
        "mean_event_cost_s": per_event,
        "mean_event_wall_s": float(np.mean(walls)),
        "cost_per_step_us": per_step * 1e6,
        "mean_steps": float(np.mean(steps)),
        "day_on_jobs_estimate_s": day_2 + n_events * case_s + stream_s,
        "year_on_16_workers_estimate_h": year_16 / 3600,
    }
    if args.days > 0:
        run = traffic_study(traffic, args.bridge, args.days)
        with tempfile.TemporaryDirectory() as d:
            t = time.perf_counter()
            report = run_study(run, Path(d) / "bench.h5", jobs=args.jobs)
            result["measured_days"] = args.days
            result["measured_events"] = run.n_runs
            result["measured_wall_s"] = time.perf_counter() - t
            result["measured_failed"] = report.failed
    if args.json:
        print(json.dumps(result, indent=2))
        return
    for key, value in result.items():
        print(f"{key:32s} {value}")


if __name__ == "__main__":
    main()
