"""Speed of a crossing (issue #5): time per step of the Lagrange coupling and its baselines.

Run by hand (not part of the test command)::

    python benchmarks/crossing.py            # full table
    python benchmarks/crossing.py --quick    # fewer sizes

(a) the 5-axle planar articulated truck crossing ss-25m (40 elements) at 25 m/s from 10 m
    before the bridge, dt = 1 ms (~1,940 steps), Lagrange coupling;
(b) the same bridge under the truck's static axle loads as moving forces;
(c) the same crossing with the classical coupled formulation (re-assembled and re-factored
    every step), at 40 and 200 elements.
Targets: (a) <= 40 us per step; (a)/(b) <= 2; (c)/(a) >= 10 at 200 elements.
Then the cost per step against the number of elements and of wheels.
"""

from __future__ import annotations

import argparse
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()

    truck = "5-axle-articulated"
    per_step(case(truck), repeat=1)  # warm-up: imports, caches, first-touch memory
    a, steps = per_step(case(truck), repeat=5)
    prep = prepare(case(truck))
    loads = prep.vehicles[0].static_wheel_loads(9.81)
    offsets = prep.vehicles[0].wheel_offset
    mf = {
        "kind": "moving-force",
        "axles": [{"x": -float(o), "load": float(p)} for o, p in zip(offsets, loads, strict=True)],
    }
    b, _ = per_step(case(mf), repeat=5)
    c40, _ = per_step(case(truck), "coupled", repeat=1)
    a200, _ = per_step(case(truck, elements=200))
    c200, _ = per_step(case(truck, elements=200), "coupled", repeat=1)
    print(f"benchmark crossing: {steps} steps, dt = 1 ms, 5-axle planar truck, ss-25m")
    print(f"(a) lagrange, 40 elements           {a * 1e6:8.1f} us/step   target <= 40")
    print(
        f"(b) moving forces, 40 elements      {b * 1e6:8.1f} us/step   (a)/(b) = {a / b:.2f}"
        "   target <= 2"
    )
    print(f"(c) coupled (re-factor), 40 el.     {c40 * 1e6:8.1f} us/step   (c)/(a) = {c40 / a:.1f}")
    print(f"    lagrange, 200 elements          {a200 * 1e6:8.1f} us/step")
    print(
        f"(c) coupled (re-factor), 200 el.    {c200 * 1e6:8.1f} us/step   (c)/(a) = "
        f"{c200 / a200:.1f}   target >= 10"
    )
    print()
    sizes = [10, 40, 200, 1000] if args.quick else [10, 20, 40, 100, 200, 400, 500, 1000, 2000]
    print("elements  bridge DOFs  solver   us/step (lagrange, 5-axle truck)")
    for n in sizes:
        c = case(truck, elements=n, dt=1e-3)
        prep = prepare(c)
        t, _ = per_step(c, repeat=1 if n > 400 else 3)
        from vbi.bridge.solvers import DENSE_LIMIT

        kind = "dense" if prep.system.nb <= DENSE_LIMIT else "banded"
        print(f"{n:8d}  {prep.system.nb:11d}  {kind:7s}  {t * 1e6:10.1f}")
    print()
    print("wheels  us/step (lagrange, rigid truck with n axles, 40 elements)")
    for n in [1, 5, 20] if args.quick else [1, 2, 3, 5, 8, 10, 15, 20]:
        t, _ = per_step(case(rigid_truck(n), start=-1.3 * (n - 1) - 1.0))
        print(f"{n:6d}  {t * 1e6:8.1f}")


if __name__ == "__main__":
    main()
