"""Peak memory of a long crossing (issue 17): what a run holds, and the size of its file.

Run by hand (not part of the test command)::

    python benchmarks/memory.py                     # the issue's case, output.every = 100
    python benchmarks/memory.py --every 1 10 100    # file size against output.every
    python benchmarks/memory.py --quick             # a shorter crossing (same bridge)

The case: the 3D 5-axle articulated truck of the vehicle library (10 wheels) crossing a
100 m simply supported beam (the section of ``ss-25m``) of 0.25 m elements (400 elements,
800 DOFs), on an ISO 8608 class A road, at the default time step (chosen from the stability
limit: 2 ms), at 1.12 m/s (a crawl, as in the issue) from 15 m before the bridge:
~57,000 steps. Each run is a separate
``vbi run CASE -o OUT.h5`` process; its peak resident set comes from
``resource.getrusage(RUSAGE_CHILDREN).ru_maxrss`` (each run in its own helper process, so
that the figure is that run's alone), with the file's size.

Measured (December 2026, 2 cores shared with other work; 56,746 steps):

======  =====================  ==========================  =========
every   peak RSS before (MiB)  after: streamed march (MiB)  file (MB)
======  =====================  ==========================  =========
100     2402                   359                          33.4
10      2417                   385                          66.3
1       2572                   1141                         375.1
======  =====================  ==========================  =========

Before, the march held its whole state (56,747 × 3 × 815 floats, 1.1 GB) and the static
reference its whole DOF history and envelope values; after, the march streams into the
reducer (a window of 513 steps) and the static reference is solved in blocks. What remains
is what the results keep (the bridge's DOFs and deflections every ``every`` steps; sensors,
wheels and vehicles at every step), the contact history built before the march
(n_t × n_wheels × 4 weights, ~75 MiB here) and the interpreter with its libraries (~77 MiB).
The file's size scales with ``every`` down to its per-step part (~30 MB here).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CASE = {
    "name": "memory-100m",
    "description": "3D 5-axle truck on a 100 m simply supported beam, 0.25 m elements",
    "bridge": {
        "spans": [100.0],
        "supports": ["pinned", "pinned"],
        "elements_per_span": 400,
        "section": {"E": 3.5e10, "I": 1.3901, "mass_per_length": 18358.0},
        "damping": {"ratio": 0.03, "modes": [1, 2]},
    },
    "vehicles": [{"model": "5-axle-articulated-3d", "speed": 1.12, "start": -15.0}],
    "road": {"profile": "iso8608", "class": "A", "seed": 3},
    "output": {"every": 100},
}

#: Measures one run in a fresh process: its own children's peak RSS only.
_CHILD = """
import resource, subprocess, sys, time
t0 = time.perf_counter()
subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL)
wall = time.perf_counter() - t0
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, wall)
"""


def run(case: dict, directory: Path, tag: str) -> dict:
    """Write ``case``, run ``vbi run`` on it; peak RSS (MiB), wall (s), file size (MB)."""
    path = directory / f"{tag}.yaml"
    path.write_text(json.dumps(case, indent=1))  # JSON is YAML
    out = directory / f"{tag}.h5"
    cmd = [sys.executable, "-m", "vbi", "run", str(path), "-o", str(out)]
    done = subprocess.run(
        [sys.executable, "-c", _CHILD, *cmd], check=True, capture_output=True, text=True
    )
    rss_kib, wall = done.stdout.split()
    return {
        "every": case["output"]["every"],
        "peak_rss_mib": int(rss_kib) / 1024,
        "wall_s": float(wall),
        "file_mb": out.stat().st_size / 1e6,
    }


def steps(case: dict) -> int:
    from vbi.case import case_from_document
    from vbi.config import Document
    from vbi.prepare import plan

    return int(len(plan(case_from_document(Document(case, "<memory>"))).t) - 1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--every", type=int, nargs="+", default=[100])
    parser.add_argument("--quick", action="store_true", help="5.6 m/s: ~11,000 steps")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    case = json.loads(json.dumps(CASE))
    if args.quick:
        case["vehicles"][0]["speed"] = 5.6
    n = steps(case)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for every in args.every:
            case["output"]["every"] = every
            rows.append(run(case, Path(tmp), f"every{every}"))
    if args.json:
        print(json.dumps({"steps": n, "runs": rows}))
        return
    print(
        f"memory benchmark: {n} steps, 3D 5-axle truck, 100 m beam of 400 elements "
        f"({time.strftime('%Y-%m-%d')}, {os.cpu_count()} cpus)"
    )
    print(" every  peak RSS (MiB)  wall (s)  file (MB)")
    for r in rows:
        print(
            f"{r['every']:6d}  {r['peak_rss_mib']:14.0f}  {r['wall_s']:8.1f}  {r['file_mb']:9.1f}"
        )


if __name__ == "__main__":
    main()
