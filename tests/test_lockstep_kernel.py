"""The compiled lockstep step (:mod:`vbi.coupling.lockstep_kernel`) against the numpy step.

A lockstep group of runs with their own wheel geometries (traffic events, a study's runs at
several speeds) marches its chunks by one compiled call where numba is installed; a step with
a wheel in tension, and those after it while a wheel flies, by the numpy step. Both paths
must give the same march up to the round-off of another summation order (the compiled step
forms the prediction as K̂_b⁻¹ (P x), the numpy step as (K̂_b⁻¹ P) x), on every branch:
per-run vehicles, runs of different lengths (padding), unilateral lift-off with landings
inside a chunk, a moving force beside a truck; and each must equal its solo march.
"""

from __future__ import annotations

import pytest
from crossing import SS25, assert_same_march, make_case

from vbi.coupling import lockstep_kernel, march
from vbi.coupling.lockstep import march_lockstep
from vbi.prepare import prepare

pytest.importorskip("numba")

BUMP = {"profile": "bump", "at": 3.0, "length": 1.0, "height": 0.08}
DAMPED = {**SS25, "damping": {"ratio": 0.03}}
#: Round-off, relative to each quantity's largest value (accelerations amplify it).
TOL = (1e-10, 1e-10, 1e-8)


def _both(systems, **options):
    """The numpy and the compiled march of a group, and how the compiled loop was left:
    the steps at which it stopped for the numpy step (a wheel in tension), per call."""
    out, stops = {}, []
    kernel = lockstep_kernel.march_runs

    def spy(j0, m, *args):
        j = kernel(j0, m, *args)
        stops.append(j < m)
        return j

    for mode in ("0", "1"):
        with pytest.MonkeyPatch.context() as mp:
            mp.setenv("VBI_JIT", mode)
            mp.setattr(lockstep_kernel, "march_runs", spy)
            out[mode] = march_lockstep(systems, **options)
    assert stops, "the compiled path was not taken"
    return out["0"], out["1"], stops


def test_jumping_quarter_cars_of_their_own_lift_off_and_land_the_same_way():
    # four cars of different masses and speeds: per-run vehicles, lengths and flights
    systems = []
    runs = [(30.0, 4500.0), (26.0, 4000.0), (22.0, 5000.0), (34.0, 4200.0)]
    for k, (speed, mass) in enumerate(runs):
        model = {
            "kind": "quarter-car",
            "tractor": {
                "mass": mass,
                "axles": [
                    {
                        "x": 0.0,
                        "unsprung_mass": 700.0,
                        "suspension": {"k": 4.0e5, "c": 1.0e4},
                        "tyre": {"k": 1.75e6, "c": 3.0e3},
                    }
                ],
            },
        }
        case = make_case(
            bridge=DAMPED,
            vehicles=[{"model": model, "speed": speed, "start": -2.0}],
            road=BUMP,
            solver={"dt": 1e-3},
        )
        systems.append(prepare(case, seed=k).system)
    assert len({len(s.contact.t) for s in systems}) == 4
    numpy_path, compiled, stops = _both(systems, chunk=48)
    assert any(stops)  # the loop stopped for a tension, and was resumed after the flight
    flights = 0
    for s, a, b in zip(systems, numpy_path, compiled, strict=True):
        airborne = b.contact_force[:, 0] == 0.0
        flights += airborne.sum() > 5 and not airborne[-1]  # flew, and landed
        assert_same_march(a, b, TOL)
        assert_same_march(march(s, "lagrange"), b, TOL)  # and each is its solo march
    assert flights >= 3


def test_a_truck_and_a_moving_force_with_their_own_roads_agree():
    vehicles = [
        {"model": "5-axle-articulated", "speed": 22.0, "start": -12.0},
        {
            "model": {"kind": "moving-force", "axles": [{"x": 0.0, "load": 1.0e5}]},
            "speed": 18.0,
            "start": 27.0,
            "direction": -1,
        },
    ]
    systems = [
        prepare(
            make_case(
                bridge=DAMPED,
                vehicles=[dict(vehicles[0], speed=v), vehicles[1]],
                road={"profile": "iso8608", "class": "B", "seed": 3},
                solver={"dt": 2e-3},
            ),
            seed=k,
        ).system
        for k, v in enumerate([20.0, 22.0, 25.0])
    ]
    numpy_path, compiled, stops = _both(systems, unilateral=False)
    assert not any(stops)  # bilateral: every chunk in one call
    for s, a, b in zip(systems, numpy_path, compiled, strict=True):
        assert (b.contact_force[:, -1] == 1.0e5).all()  # the moving force is its load
        assert_same_march(a, b, TOL)
        assert_same_march(march(s, "lagrange", contact="bilateral"), b, TOL)
