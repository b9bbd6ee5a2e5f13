"""Cost of the force recovery and envelopes in the reducer (issue 12), per run.

The study of ``benchmarks/batch.py`` (5-axle truck on ss-25m, 40 elements, dt = 1 ms, ISO B
roads), a sample of runs in lockstep groups with summaries kept: the CPU time of the march and
of each part of the reducer (building the wheel-force tables, the per-chunk products, the exact
static reference and the static envelope). Then one solo crossing (``vbi.simulate`` of
``cases/5-axle-continuous-iso-b.yaml``, histories and dynamic envelopes). CPU seconds
(``time.process_time``), the best of ``--repeat``.

    python benchmarks/forces.py [--sample 100] [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import batch as study_benchmark

import vbi
import vbi.reduce as reduce_module
from vbi.batch import load_study

PARTS = {
    "tables": (reduce_module.SensorOperators, "load_table"),
    "chunks": (reduce_module.Reducer, "__call__"),
    "static": (reduce_module.Reducer, "_static_dofs"),
    "envelope": (reduce_module.Reducer, "envelope"),
    "results": (reduce_module.Reducer, "results"),
}


def _instrument(totals: dict[str, float]) -> None:
    for name, (cls, attr) in PARTS.items():
        func = getattr(cls, attr)

        def timed(*a, _f=func, _n=name, **k):
            t = time.process_time()
            try:
                return _f(*a, **k)
            finally:
                totals[_n] = totals.get(_n, 0.0) + time.process_time() - t

        setattr(cls, attr, timed)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sample", type=int, default=100)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    totals: dict[str, float] = {}
    _instrument(totals)
    best: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        sample = load_study(str(study_benchmark._sample_study(d, args.sample)))
        study_benchmark._run(sample, d / "warm.h5", jobs=1)
        for _ in range(args.repeat):
            totals.clear()
            t = time.process_time()
            _, steps, _ = study_benchmark._run(sample, d / "l.h5", jobs=1)
            totals["study"] = time.process_time() - t
            if not best or totals["study"] < best["study"]:
                best = dict(totals)
    case = vbi.load_case(str(Path(__file__).parent.parent / "cases/5-axle-continuous-iso-b.yaml"))
    solo = []
    for _ in range(args.repeat):
        t = time.process_time()
        vbi.simulate(case)
        solo.append(time.process_time() - t)
    n = args.sample
    data = {
        "runs": n,
        "run_steps": steps,
        "study_cpu_s": best["study"],
        "run_steps_per_cpu_s": steps / best["study"],
        "per_run_ms": {k: 1e3 * v / n for k, v in best.items() if k != "study"},
        "solo_5_axle_continuous_cpu_s": min(solo),
    }
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        print(f"{n} runs, {steps} run-steps: {data['run_steps_per_cpu_s']:.0f} run-steps per CPU s")
        for k, v in data["per_run_ms"].items():
            print(f"  reducer {k:9s} {v:6.2f} ms per run")
        print(f"solo 5-axle-continuous-iso-b: {data['solo_5_axle_continuous_cpu_s']:.3f} CPU s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
