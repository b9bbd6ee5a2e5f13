"""Start-up as a user feels it (issue 15): the whole ``vbi run`` process, and what it imports.

Run by hand (not part of the test command)::

    python benchmarks/startup.py            # 7 runs of each, best time
    python benchmarks/startup.py --repeat 11 --imports 20

The case is the issue's: the 5-axle articulated truck at 25 m/s from 10 m before ``ss-25m``
(40 elements), dt = 1 ms (1,936 steps), smooth road. Measured: the wall time of a fresh
``python -m vbi run CASE --no-output --json`` (target <= 0.5 s) and of the same run writing
its HDF5 file (target <= 0.7 s), best of ``--repeat`` runs, with the CPU time (user + system)
of that run beside it: on a busy machine the wall time waits for a core, the CPU time much
less. The processes run as an installed vbi does, with its byte code cached (a warm-up run
first, into a private ``PYTHONPYCACHEPREFIX``: ``PYTHONDONTWRITEBYTECODE`` would make every
run compile vbi's sources). Then the modules whose import costs most (``python -X
importtime``: cumulative at the top three levels, and their own time), and the heavy modules
that ``vbi run`` must not import (``tests/test_startup.py`` holds that). The load average of
the machine is printed beside each figure: on a busy machine the figures are upper bounds.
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

#: Modules a ``vbi run --no-output --json`` has no use for (the figure, study, export and
#: analysis stacks); printed if one is imported.
HEAVY = (
    "matplotlib",
    "dask",
    "distributed",
    "meshio",
    "tqdm",
    "h5py",
    "numpy.f2py.crackfortran",
    "numpy.testing._private.utils",
    "scipy.signal",
    "scipy.stats",
    "scipy.optimize",
    "scipy.interpolate",
    "scipy.fft",
    "scipy.special",
    "scipy.sparse.linalg",
    "vbi.batch",
    "vbi.traffic",
    "vbi.plots",
    "vbi.io.hdf5",
)


def load() -> str:
    one, five, _ = os.getloadavg()
    return f"load {one:.2f} (1 min) {five:.2f} (5 min)"


def environment(tmp: Path) -> dict[str, str]:
    """The environment of an installed vbi: byte code written (to a private cache) and read."""
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env["PYTHONPYCACHEPREFIX"] = str(tmp / "pycache")
    return env


def best_run(cmd: list[str], repeat: int, cwd: Path, env: dict) -> tuple[float, float]:
    """(wall s, CPU s) of the fastest of ``repeat`` runs of ``cmd``, after one warm-up run."""
    subprocess.run(cmd, cwd=cwd, env=env, check=True, capture_output=True)
    best = (float("inf"), float("inf"))
    for _ in range(repeat):
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        if status != 0:
            raise SystemExit(f"{' '.join(cmd)} failed (status {status})")
        best = min(best, (wall, usage.ru_utime + usage.ru_stime))
    return best


def import_rows(cmd: list[str], cwd: Path, env: dict) -> list[tuple[float, float, int, str]]:
    """(cumulative s, self s, depth, module) of every import of ``cmd`` (``-X importtime``)."""
    err = subprocess.run(
        [cmd[0], "-X", "importtime", *cmd[1:]], cwd=cwd, env=env, capture_output=True, text=True
    ).stderr
    rows = []
    for line in err.splitlines():
        if not line.startswith("import time:") or "cumulative" in line:
            continue
        own, cumulative, name = line[len("import time:") :].split("|")
        depth = (len(name) - len(name.lstrip()) - 1) // 2
        rows.append((int(cumulative) * 1e-6, int(own) * 1e-6, depth, name.strip()))
    return rows


def heavy_imported(cmd: list[str], cwd: Path, env: dict) -> list[str]:
    """The :data:`HEAVY` modules that ``cmd`` (a ``python -m vbi ...``) imports."""
    code = (
        "import runpy, sys, io, contextlib\n"
        f"sys.argv = {['vbi', *cmd[3:]]!r}\n"
        "try:\n"
        "    with contextlib.redirect_stdout(io.StringIO()):\n"
        "        runpy.run_module('vbi', run_name='__main__')\n"
        "except SystemExit:\n"
        "    pass\n"
        f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    out = subprocess.run([cmd[0], "-c", code], cwd=cwd, env=env, capture_output=True, text=True)
    return out.stdout.split()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--imports", type=int, default=15, help="heaviest imports to list")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cwd = Path(tmp)
        env = environment(cwd)
        (cwd / "case.yaml").write_text(CASE)
        run = [sys.executable, "-m", "vbi", "run", "case.yaml"]
        quiet_cmd = [*run, "--no-output", "--json"]
        rows = [
            ("python -c pass", [sys.executable, "-c", "pass"], None),
            ("python -c 'import numpy'", [sys.executable, "-c", "import numpy"], None),
            ("vbi run --no-output --json", quiet_cmd, 0.5),
            ("vbi run --json (HDF5 written)", [*run, "--json", "-o", "out.h5"], 0.7),
        ]
        print(f"benchmark start-up: best of {args.repeat}, {sys.executable}")
        print(f"{'':32s} {'wall':>7s} {'CPU':>7s}  target")
        for label, cmd, target in rows:
            wall, cpu = best_run(cmd, args.repeat, cwd, env)
            met = "" if target is None else ("met" if wall <= target else "NOT met")
            goal = "" if target is None else f"<= {target:g} s {met}"
            print(f"{label:32s} {wall:6.3f}s {cpu:6.3f}s  {goal:18s} {load()}")
        imports = import_rows(quiet_cmd, cwd, env)
        print()
        print(f"heaviest imports of vbi run --no-output --json (cumulative, s; {load()}):")
        for cumulative, _, depth, name in sorted((r for r in imports if r[2] <= 2), reverse=True)[
            : args.imports
        ]:
            print(f"  {cumulative:6.3f}  {'  ' * depth}{name}")
        total = sum(r[1] for r in imports)
        print(f"most time in a module's own code (s; all imports together {total:.3f}):")
        for _, own, _, name in sorted(imports, key=lambda r: -r[1])[: args.imports]:
            print(f"  {own:6.3f}  {name}")
        heavy = heavy_imported(quiet_cmd, cwd, env)
        print(f"heavy modules imported by vbi run --no-output --json: {', '.join(heavy) or 'none'}")


if __name__ == "__main__":
    main()
