"""The row kernel of the Lagrange march (a bridge with a held K̂⁻¹: dense beams, modal bridges).

:func:`vbi.coupling.lagrange._march_rows` regroups the algebra of the gather kernel
(:func:`vbi.coupling.lagrange._march_loop`, the second method here): the contact operators of
64-step blocks are built together (dense contact rows times K̂⁻¹, one matrix product), the
constant loads ride on an augmented unit DOF, and a step is seven small products. Both must
give the same march — the same contact forces, lift-off steps and states — up to the
round-off of summing in another order, on every path: a dense beam and a modal bridge,
unilateral lift-off, generalised-α (the previous step's forces as a load), moving-force
wheels beside a vehicle's, and window chunks that split the blocks.
"""

from __future__ import annotations

import numpy as np
import pytest
from crossing import SS25, assert_same_march, make_case

from vbi.coupling import blas_pools, march
from vbi.coupling.lagrange import LagrangeMethod
from vbi.prepare import prepare

BUMP = {"profile": "bump", "at": 3.0, "length": 1.0, "height": 0.08}
MODAL = {"kind": "modal", "of": "ss-25m", "modes": 12}
DAMPED = {**SS25, "damping": {"ratio": 0.03}}
#: Round-off of the other summation order, relative to each quantity's largest value
#: (accelerations are second differences of displacements: their round-off is amplified).
TOL = (1e-10, 1e-10, 1e-8)


def _both(system, **options):
    out = {}
    for kernel in ("gathers", "rows"):
        try:
            LagrangeMethod.kernel = kernel
            out[kernel] = march(system, "lagrange", **options)
        finally:
            LagrangeMethod.kernel = "rows"
    return out["gathers"], out["rows"]


@pytest.mark.parametrize("bridge", [DAMPED, MODAL], ids=["dense beam", "modal"])
@pytest.mark.parametrize("newmark", ["average-acceleration", "generalized-alpha"])
def test_a_jumping_quarter_car_lifts_off_the_same_way_with_both_kernels(bridge, newmark):
    prep = prepare(
        make_case(
            bridge=bridge,
            vehicles=[{"model": "quarter-car", "speed": 30.0, "start": -2.0}],
            road=BUMP,
            solver={"dt": 1e-3, "newmark": newmark},
        )
    )
    assert prep.system.n_steps > 3 * 64  # several blocks
    gathers, rows = _both(prep.system, chunk=100)  # chunks that split the 64-step blocks
    airborne = rows.contact_force[:, 0] == 0.0
    assert airborne.sum() > 10 and not airborne[-1]  # it flew, and landed
    assert_same_march(gathers, rows, TOL)
    assert rows.stats["bridge_solver"] == ("diagonal" if bridge is MODAL else "dense")


def test_a_truck_and_a_moving_force_on_a_modal_bridge_agree_with_both_kernels():
    vehicles = [
        {"model": "5-axle-articulated", "speed": 25.0, "start": -10.0},
        {
            "model": {"kind": "moving-force", "axles": [{"x": 0.0, "load": 1.0e5}]},
            "speed": 18.0,
            "start": 30.0,
            "direction": -1,
        },
    ]
    prep = prepare(
        make_case(
            bridge=MODAL,
            vehicles=vehicles,
            road={"profile": "iso8608", "class": "B", "seed": 3},
            solver={"dt": 2e-3, "newmark": "generalized-alpha"},
        )
    )
    gathers, rows = _both(prep.system, contact="bilateral")
    assert (rows.contact_force[:, -1] == 1.0e5).all()  # the moving force is its load
    assert_same_march(gathers, rows, TOL)


@pytest.mark.parametrize("newmark", ["average-acceleration", "generalized-alpha"])
def test_the_row_kernel_streams_with_bounded_memory(newmark):
    prep = prepare(
        make_case(
            bridge=DAMPED,
            vehicles=[{"model": "quarter-car", "speed": 30.0, "start": -2.0}],
            road=BUMP,
            solver={"dt": 1e-3, "newmark": newmark},
        )
    )
    whole = march(prep.system, "lagrange")
    got = []
    streamed = march(
        prep.system,
        "lagrange",
        on_chunk=lambda lo, s, f: got.append((lo, s.copy(), f.copy())),
        chunk=50,
    )
    assert streamed.state is None and max(len(s) for _, s, _ in got) <= 51
    state = np.concatenate([s for _, s, _ in got])
    force = np.concatenate([f for _, _, f in got])
    # the same steps, bit for bit, chunked or not (the operators' blocks count from step 1)
    np.testing.assert_array_equal(state, whole.state)
    np.testing.assert_array_equal(force, whole.contact_force)


def test_the_blas_pools_are_found_once_and_left_as_they_were():
    pools = blas_pools()
    assert pools is blas_pools()
    before = [p["num_threads"] for p in pools.info()]
    prep = prepare(
        make_case(bridge=MODAL, vehicles=[{"model": "quarter-car", "speed": 20.0, "start": -1.0}])
    )
    march(prep.system, "lagrange")
    assert [p["num_threads"] for p in pools.info()] == before
