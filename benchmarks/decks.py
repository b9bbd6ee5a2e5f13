"""Speed of deck crossings (issue 14): the 3D 5-axle truck over plate and grillage decks.

Run by hand (not part of the test command)::

    python benchmarks/decks.py            # the table and the target
    python benchmarks/decks.py --quick    # smaller decks only

The 3D 5-axle articulated truck (10 wheels) crosses a simply supported 20 m, 10 m wide
two-lane slab deck (a BFS plate, 4 DOFs per node) in lane 1 at 20 m/s, dt chosen to give
2,000 steps over the crossing, Lagrange coupling (K̂ factored once: banded Cholesky, the
deck rule of ``vbi.bridge.solvers.deck_solver``); the same deck reduced to its 40 lowest modes
(``kind: modal``, diagonal K̂); and four-girder grillages. Reported: DOFs, the solver
strategy, the CPU time (``time.process_time``: the figure that a shared machine does not
distort; the march runs on one BLAS thread) to prepare (models, contact history) and to march
(factorisation included), µs per step, and the wall time. Target: the 4,000-DOF plate
crossing of 2,000 steps in under 10 s (prepare + march).
"""

from __future__ import annotations

import argparse
import time

from vbi.case import case_from_document
from vbi.config import Document
from vbi.coupling import march
from vbi.simulate import prepare

L, B, SPEED = 20.0, 10.0, 20.0
TRUCK = "5-axle-articulated-3d"
LANES = [{"centre": -2.0, "width": 3.5}, {"centre": 2.0, "width": 3.5}]


def plate(nx: int, ny: int) -> dict:
    return {
        "kind": "plate",
        "spans": [L],
        "width": B,
        "supports": ["simple", "simple"],
        "sides": "free",
        "elements_per_span": nx,
        "elements_across": ny,
        "section": {"E": 3.5e10, "thickness": 0.8, "poisson": 0.2, "density": 2500},
        "lanes": LANES,
        "damping": {"ratio": 0.02},
    }


def grillage(nx: int) -> dict:
    girder = {"E": 2.1e11, "I": 0.02, "G": 8.1e10, "J": 2e-4, "mass_per_length": 2000}
    return {
        "kind": "grillage",
        "spans": [L],
        "supports": ["pinned", "pinned"],
        "elements_per_span": nx,
        "girders": [dict(girder, y=y, torsion_mass=1000) for y in (-3.75, -1.25, 1.25, 3.75)],
        "slab": {"E": 3.5e10, "G": 1.46e10, "I": 8.87e-4, "J": 1.77e-3},
        "deck": {"y_min": -5.0, "y_max": 5.0},
        "lanes": LANES,
        "damping": {"ratio": 0.02},
    }


def _truck_length() -> float:
    from vbi.input import load_vehicle
    from vbi.vehicle import build_vehicles

    return max(float(max(m.wheel_offset)) for m in build_vehicles(load_vehicle(TRUCK)))


def case(bridge: dict, steps: int = 2000):
    start = -1.0
    distance = L - start + _truck_length()  # until the last axle leaves the deck
    data = {
        "name": "bench",
        "bridge": bridge,
        "vehicles": [{"model": "5-axle-articulated-3d", "speed": SPEED, "start": start, "lane": 1}],
        "road": {"profile": "smooth"},
        "solver": {"dt": distance / SPEED / steps},
        "output": {"sensors": [{"name": "mid", "x": L / 2, "y": -2.0}]},
    }
    return case_from_document(Document(data, "<bench>"))


def run(label: str, bridge: dict) -> dict:
    c0, t0 = time.process_time(), time.perf_counter()
    prep = prepare(case(bridge))
    c1 = time.process_time()
    res = march(prep.system, "lagrange")
    c2, t2 = time.process_time(), time.perf_counter()
    n_steps = len(res.t) - 1
    row = {
        "deck": label,
        "dofs": prep.bridge.ndof,
        "solver": res.stats.get("bridge_solver", "?"),
        "steps": n_steps,
        "prepare_s": c1 - c0,
        "march_s": c2 - c1,
        "us_per_step": (c2 - c1) / n_steps * 1e6,
        "wall_s": t2 - t0,
        "factorizations": res.factorizations,
    }
    print(
        f"{row['deck']:<28} {row['dofs']:>6} {row['solver']:>9} {row['steps']:>6} "
        f"{row['prepare_s']:>9.2f} {row['march_s']:>8.2f} {row['us_per_step']:>10.0f} "
        f"{row['factorizations']:>4} {row['wall_s']:>7.1f}",
        flush=True,
    )
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    print(
        f"{'deck':<28} {'DOFs':>6} {'solver':>9} {'steps':>6} {'prepare s':>9} "
        f"{'march s':>8} {'us/step':>10} {'fact':>4} {'wall s':>7}"
    )
    sizes = [(10, 4), (20, 8)] if args.quick else [(10, 4), (20, 8), (30, 12), (40, 20), (50, 18)]
    rows = [run(f"plate {nx}x{ny}", plate(nx, ny)) for nx, ny in sizes]
    for nx in [20] if args.quick else [20, 40, 80]:
        rows.append(run(f"grillage 4 girders x {nx}", grillage(nx)))
    nx, ny = sizes[-1]
    modal = {"kind": "modal", "of": plate(nx, ny), "modes": 40}
    rows.append(run(f"plate {nx}x{ny}, 40 modes", modal))
    if not args.quick:
        big = next(r for r in rows if r["deck"] == "plate 50x18")
        total = big["prepare_s"] + big["march_s"]
        verdict = "met" if total < 10 else "NOT met"
        print(
            f"\ntarget: {big['dofs']}-DOF plate, {big['steps']} steps in {total:.1f} s "
            f"(< 10 s): {verdict}"
        )


if __name__ == "__main__":
    main()
