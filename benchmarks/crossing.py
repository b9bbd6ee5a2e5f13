"""Speed of a crossing (issues #5, #15, #13): time per step of the Lagrange coupling.

Run by hand (not part of the test command)::

    python benchmarks/crossing.py              # the targets, then the full tables
    python benchmarks/crossing.py --targets    # the targets only (about a minute)
    python benchmarks/crossing.py --quick      # fewer sizes in the tables

Targets (issue #15 and #13, this 2-core machine, one run; every line prints the machine's
1-minute load average beside its figure, and a ratio's two numbers come from the same run):

* the 5-axle planar articulated truck over ss-25m (40 elements) at 25 m/s from 10 m before the
  bridge, dt = 1 ms (~1,890 steps), Lagrange coupling: the first march in a fresh process
  (a subprocess set up as a ``vbi`` process, BLAS single-threaded from the start: imports
  done, system prepared, nothing marched yet) <= 25 us per step and within 1.3x of a
  repeated march in that process;
* the Lagrange crossing <= 2x the same bridge under the truck's static axle loads as moving
  forces (both warm, same process);
* the same crossing on 1,000 and 2,000 elements: <= 60 and <= 120 us per step (both paths
  of the banded march: numpy/LAPACK, and the compiled kernels of the ``fast`` extra, warm:
  numba loaded; a single run below ``vbi.jit.WORK`` takes the numpy path);
* the 20-mode reduction ``{kind: modal, of: ss-25m, modes: 20}``: <= 10 us per step.

Then (the older tables) the classical coupled formulation (re-assembled and re-factored every
step) at 40 and 200 elements, the cost per step against the number of elements and of wheels.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

from vbi.case import case_from_document
from vbi.config import Document
from vbi.coupling import march
from vbi.simulate import prepare

SECTION = {"E": 3.5e10, "I": 1.3901, "mass_per_length": 18358.0}


def bridge(elements: int) -> dict:
    if elements <= 1000:
        return {
            "spans": [25.0],
            "supports": ["pinned", "pinned"],
            "elements_per_span": elements,
            "section": SECTION,
            "damping": {"ratio": 0.03},
        }
    spans = int(np.ceil(elements / 1000))
    return {
        "spans": [25.0] * spans,
        "supports": ["pinned"] * (spans + 1),
        "elements_per_span": elements // spans,
        "section": SECTION,
        "damping": {"ratio": 0.03},
    }


def rigid_truck(n_axles: int) -> dict:
    """A rigid vehicle with n axles 1.3 m apart (representative heavy-vehicle values)."""
    axles = []
    length = 1.3 * (n_axles - 1)
    for i in range(n_axles):
        axles.append(
            {
                "x": length / 2 - 1.3 * i,
                "unsprung_mass": 700.0,
                "suspension": {"k": 4.0e5, "c": 1.0e4},
                "tyre": {"k": 1.75e6, "c": 3.0e3},
            }
        )
    if n_axles == 1:
        return {"kind": "quarter-car", "tractor": {"mass": 4500.0, "axles": axles}}
    return {
        "kind": "rigid",
        "tractor": {
            "mass": 4500.0 * n_axles,
            "pitch_inertia": 4000.0 * n_axles * max(length, 1) ** 2 / 4,
            "axles": axles,
        },
    }


def case(vehicle, elements=40, dt=1e-3, speed=25.0, start=-10.0):
    data = {
        "name": "bench",
        "bridge": bridge(elements),
        "vehicles": [{"model": vehicle, "speed": speed, "start": start}],
        "road": {"profile": "iso8608", "class": "B", "seed": 1},
        "solver": {"dt": dt},
        "output": {"sensors": [{"name": "mid", "x": 12.5}]},
    }
    return case_from_document(Document(data, "<benchmark>"))


def per_step(c, method="lagrange", repeat=3, max_steps=None) -> tuple[float, int]:
    """Best wall time per step (s) of the march alone, and the number of steps."""
    prep = prepare(c)
    system = prep.system
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        march(system, method)
        best = min(best, time.perf_counter() - t0)
    return best / system.n_steps, system.n_steps


def load() -> str:
    return f"load {os.getloadavg()[0]:4.2f}"


def modal_case(modes: int):
    data = {
        "name": "bench",
        "bridge": {"kind": "modal", "of": "ss-25m", "modes": modes},
        "vehicles": [{"model": "5-axle-articulated", "speed": 25.0, "start": -10.0}],
        "road": {"profile": "iso8608", "class": "B", "seed": 1},
        "solver": {"dt": 1e-3},
    }
    return case_from_document(Document(data, "<benchmark>"))


def moving_forces_of(vehicle: str) -> dict:
    """The vehicle's static axle loads as moving forces."""
    prep = prepare(case(vehicle))
    loads = prep.vehicles[0].static_wheel_loads(9.81)
    offsets = prep.vehicles[0].wheel_offset
    return {
        "kind": "moving-force",
        "axles": [{"x": -float(o), "load": float(p)} for o, p in zip(offsets, loads, strict=True)],
    }


_COLD = """
import json, sys, time
sys.path[:0] = [{vbi_root!r}, {here!r}]  # the parent's vbi, whatever the working directory
from vbi.cli import single_threaded_blas
single_threaded_blas()  # a vbi process: its BLAS loads single-threaded (as vbi run's)
from crossing import case
from vbi.coupling import march
from vbi.simulate import prepare
system = prepare(case("5-axle-articulated")).system
t0 = time.perf_counter(); march(system, "lagrange"); cold = time.perf_counter() - t0
warm = float("inf")
for _ in range(5):
    t0 = time.perf_counter(); march(system, "lagrange"); warm = min(warm, time.perf_counter() - t0)
print(json.dumps({{"cold": cold / system.n_steps, "warm": warm / system.n_steps}}))
"""


def cold_and_warm(processes: int = 3) -> tuple[float, float]:
    """Per step (s) of the first march in a fresh process and the best repeated march there;
    the process with the fastest first march of ``processes``."""
    import vbi

    code = _COLD.format(
        vbi_root=os.path.dirname(os.path.dirname(os.path.abspath(vbi.__file__))),
        here=os.path.dirname(os.path.abspath(__file__)),
    )
    best = None
    for _ in range(processes):
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        ).stdout
        got = json.loads(out.strip().splitlines()[-1])
        if best is None or got["cold"] < best["cold"]:
            best = got
    return best["cold"], best["warm"]


def targets() -> None:
    truck = "5-axle-articulated"
    print("targets (issues #15, #13): us per step of the march, best of several")
    cold, warm = cold_and_warm()
    print(
        f"  40 elements, first march in a process {cold * 1e6:7.1f}   target <= 25   "
        f"{'ok ' if cold <= 25e-6 else 'NOT'}   {load()}"
    )
    print(
        f"  40 elements, repeated march           {warm * 1e6:7.1f}                      {load()}"
    )
    print(
        f"  first / repeated                      {cold / warm:7.2f}   target <= 1.3  "
        f"{'ok ' if cold <= 1.3 * warm else 'NOT'}   {load()}"
    )
    a, _ = per_step(case(truck), repeat=5)
    b, _ = per_step(case(moving_forces_of(truck)), repeat=5)
    print(f"  lagrange, 40 elements                 {a * 1e6:7.1f}                      {load()}")
    print(f"  moving forces, 40 elements            {b * 1e6:7.1f}                      {load()}")
    print(
        f"  lagrange / moving forces              {a / b:7.2f}   target <= 2    "
        f"{'ok ' if a <= 2 * b else 'NOT'}   {load()}"
    )
    from vbi import jit

    paths = [("numpy", "0")] + ([("compiled", "1")] if jit.available() else [])
    for elements, target in ((1000, 60.0), (2000, 120.0)):
        c = case(truck, elements=elements)
        for label, mode in paths:
            os.environ["VBI_JIT"] = mode
            t, _ = per_step(c, repeat=3)
            print(
                f"  {elements:5d} elements, {label:8s}              {t * 1e6:7.1f}   target <= "
                f"{target:<4.0f} {'ok ' if t * 1e6 <= target else 'NOT'}   {load()}"
            )
    os.environ.pop("VBI_JIT", None)
    if not jit.available():
        print("  (numba not installed: pip install -e '.[fast]' for the compiled path)")
    t, _ = per_step(modal_case(20), repeat=5)
    print(
        f"  20 modes of ss-25m                    {t * 1e6:7.1f}   target <= 10   "
        f"{'ok ' if t <= 10e-6 else 'NOT'}   {load()}"
    )
    print()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--targets", action="store_true", help="the targets only")
    args = parser.parse_args()

    targets()
    if args.targets:
        return
    truck = "5-axle-articulated"
    a, steps = per_step(case(truck), repeat=5)
    b, _ = per_step(case(moving_forces_of(truck)), repeat=5)
    c40, _ = per_step(case(truck), "coupled", repeat=1)
    a200, _ = per_step(case(truck, elements=200))
    c200, _ = per_step(case(truck, elements=200), "coupled", repeat=1)
    print(f"benchmark crossing: {steps} steps, dt = 1 ms, 5-axle planar truck, ss-25m")
    print(f"(a) lagrange, 40 elements           {a * 1e6:8.1f} us/step   target <= 40   {load()}")
    print(
        f"(b) moving forces, 40 elements      {b * 1e6:8.1f} us/step   (a)/(b) = {a / b:.2f}"
        f"   target <= 2   {load()}"
    )
    print(
        f"(c) coupled (re-factor), 40 el.     {c40 * 1e6:8.1f} us/step   (c)/(a) = {c40 / a:.1f}"
        f"   {load()}"
    )
    print(f"    lagrange, 200 elements          {a200 * 1e6:8.1f} us/step   {load()}")
    print(
        f"(c) coupled (re-factor), 200 el.    {c200 * 1e6:8.1f} us/step   (c)/(a) = "
        f"{c200 / a200:.1f}   target >= 10   {load()}"
    )
    print()
    from vbi.bridge.solvers import DENSE_LIMIT

    sizes = [10, 40, 200, 1000] if args.quick else [10, 20, 40, 100, 200, 400, 500, 1000, 2000]
    print("elements  bridge DOFs  solver   us/step (lagrange, 5-axle truck)")
    for n in sizes:
        c = case(truck, elements=n, dt=1e-3)
        prep = prepare(c)
        t, _ = per_step(c, repeat=1 if n > 400 else 3)
        kind = "dense" if prep.system.nb <= DENSE_LIMIT else "banded"
        print(f"{n:8d}  {prep.system.nb:11d}  {kind:7s}  {t * 1e6:10.1f}   {load()}")
    print()
    print("wheels  us/step (lagrange, rigid truck with n axles, 40 elements)")
    for n in [1, 5, 20] if args.quick else [1, 2, 3, 5, 8, 10, 15, 20]:
        t, _ = per_step(case(rigid_truck(n), start=-1.3 * (n - 1) - 1.0))
        print(f"{n:6d}  {t * 1e6:8.1f}   {load()}")


if __name__ == "__main__":
    main()
