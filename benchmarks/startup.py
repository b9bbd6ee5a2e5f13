"""Start-up as a user feels it (issue 15): the whole ``vbi run`` process, and what it imports.

Run by hand (not part of the test command)::

    python benchmarks/startup.py            # 5 runs of each, best time
    python benchmarks/startup.py --repeat 9 --imports 20

The case is the issue's: the 5-axle articulated truck at 25 m/s from 10 m before ``ss-25m``
(40 elements), dt = 1 ms (1,936 steps), smooth road. Measured: the wall time of a fresh
``python -m vbi run CASE --no-output --json`` (target <= 0.5 s) and of the same run writing
its HDF5 file (target <= 0.7 s), best of ``--repeat`` runs; then the modules whose import
costs most (``python -X importtime``, cumulative, top level of vbi's own imports). The load
average of the machine is printed beside each figure: on a busy machine the figures are
upper bounds.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CASE = """\
name: startup-benchmark
bridge: ss-25m
vehicles:
  - model: 5-axle-articulated
    speed: 25.0
    start: -10.0
road: {profile: smooth}
solver: {dt: 0.001}
"""


def load() -> str:
    one, five, _ = os.getloadavg()
    return f"load {one:.2f} (1 min) {five:.2f} (5 min)"


def best_wall(cmd: list[str], repeat: int, cwd: Path) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=cwd, check=True, capture_output=True)
        best = min(best, time.perf_counter() - t0)
    return best


def import_costs(cmd: list[str], cwd: Path, top: int) -> list[tuple[float, str]]:
    """Cumulative import time (s) of the heaviest modules, from ``-X importtime``."""
    err = subprocess.run(
        [cmd[0], "-X", "importtime", *cmd[1:]], cwd=cwd, capture_output=True, text=True
    ).stderr
    rows = []
    for line in err.splitlines():
        if not line.startswith("import time:") or "cumulative" in line:
            continue
        _, _, cumulative, name = (part for part in line.replace("import time:", "|").split("|"))
        depth = (len(name) - len(name.lstrip())) // 2
        if depth <= 2:
            rows.append((int(cumulative) * 1e-6, name.strip()))
    return sorted(rows, reverse=True)[:top]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--imports", type=int, default=15, help="heaviest imports to list")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cwd = Path(tmp)
        (cwd / "case.yaml").write_text(CASE)
        run = [sys.executable, "-m", "vbi", "run", "case.yaml"]
        bare = best_wall([sys.executable, "-c", "pass"], args.repeat, cwd)
        quiet = best_wall([*run, "--no-output", "--json"], args.repeat, cwd)
        written = best_wall([*run, "--json", "-o", "out.h5"], args.repeat, cwd)
        print(f"benchmark start-up: best of {args.repeat}, {sys.executable}")
        print(f"python -c pass                        {bare:6.3f} s   {load()}")
        print(f"vbi run --no-output --json            {quiet:6.3f} s   target <= 0.5   {load()}")
        print(f"vbi run --json (HDF5 written)         {written:6.3f} s   target <= 0.7   {load()}")
        print()
        print("heaviest imports of vbi run --no-output --json (cumulative, s):")
        for seconds, name in import_costs([*run, "--no-output", "--json"], cwd, args.imports):
            print(f"  {seconds:6.3f}  {name}")


if __name__ == "__main__":
    main()
