"""Dynamic internal forces: mesh convergence of the moment and shear DAF, the static
reference equal to exact statics, and mirror symmetry of a symmetric crossing.

Rate: the semi-discrete Hermite model's natural frequencies and nodal mode values converge
as O(h⁴), and the end-force recovery is exact equilibrium of the finite-element solution (it
adds no error of its own: under static loads it is exact), so the dynamic moment at a node
converges as O(h⁴) too. The observed rate of the moment DAF is asserted to be at least 3
(observed 4.5 from 5 to 20 elements), the RMS of the dynamic moment history at ≥ 3 (observed
3.3–3.5) and of the shear at ≥ 2.2 (observed 2.5–2.6); the 40-element DAF is within 0.1 %
(observed < 3e-6 relative) of the mesh-converged one on a simply supported and a three-span
bridge.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from crossing import SS25, make_case

import vbi

SS25_DAMPED = {**SS25, "damping": {"ratio": 0.03, "modes": [1, 2]}}
THREE_SPAN = {
    "spans": [30.0, 40.0, 30.0],
    "supports": ["pinned"] * 4,
    "elements_per_span": 40,
    "section": {"E": 3.5e10, "I": 3.2, "mass_per_length": 22000.0},
    "damping": {"ratio": 0.02, "modes": [1, 3]},
}


def crossing(bridge, n, sensors, vehicle="2-axle-rigid", direction=1, start=-20.0, dt=1e-3):
    b = copy.deepcopy(bridge)
    b["elements_per_span"] = n
    case = make_case(
        bridge=b,
        vehicles=[{"model": vehicle, "speed": 22.2, "start": start, "direction": direction}],
        solver={"dt": dt},
        output={"sensors": [{"name": k, "x": x} for k, x in sensors.items()]},
    )
    return vbi.simulate(case)


def dafs(results, sensor):
    s = results.summary()["sensors"][sensor]
    return s["moment"]["daf"], s["shear"]["daf"]


def test_moment_daf_converges_at_h4_and_40_elements_are_within_0_1_percent():
    ns = [5, 10, 20, 40]
    runs = {n: dafs(crossing(SS25_DAMPED, n, {"midspan": 12.5}), "midspan") for n in [*ns, 160]}
    ref = runs[160]
    err_m = np.array([abs(runs[n][0] / ref[0] - 1) for n in ns])
    rate = -np.polyfit(np.log(ns[:3]), np.log(err_m[:3]), 1)[0]
    assert rate >= 3.0, (rate, err_m)
    assert err_m[-1] < 1e-3
    err_v = abs(runs[40][1] / ref[1] - 1)
    assert err_v < 1e-3


def test_dynamic_moment_and_shear_histories_converge():
    # the dynamic part (response minus its exact static reference) at two sensors, RMS over the
    # crossing, against 128 elements: observed rates 3.3-3.5 (moment) and 2.5-2.6 (shear); the
    # shear's is lower (its history carries the jumps of V as each axle passes the sensor)
    ns = [4, 8, 16, 32]
    sensors = {"midspan": 12.5, "q": 7.0}
    runs = {n: crossing(SS25_DAMPED, n, sensors, dt=2e-3) for n in [*ns, 128]}
    for key, least in (("moment", 3.0), ("shear", 2.2)):
        for name in sensors:
            ref = runs[128].sensor(name)
            b = getattr(ref, key) - getattr(ref, f"{key}_static")
            err = []
            for n in ns:
                s = runs[n].sensor(name)
                a = getattr(s, key) - getattr(s, f"{key}_static")
                err.append(np.sqrt(np.mean((a - b) ** 2)) / np.max(np.abs(getattr(ref, key))))
            rate = -np.polyfit(np.log(ns), np.log(err), 1)[0]
            assert rate >= least, (key, name, rate, err)


def test_three_span_moment_daf_at_40_elements_within_0_1_percent():
    sensors = {"span2-mid": 50.0, "pier1": 30.0}
    coarse = crossing(THREE_SPAN, 40, sensors, vehicle="5-axle-articulated", start=-25.0, dt=2e-3)
    fine = crossing(THREE_SPAN, 160, sensors, vehicle="5-axle-articulated", start=-25.0, dt=2e-3)
    for name in sensors:
        for a, b in zip(dafs(coarse, name), dafs(fine, name), strict=True):
            assert a == pytest.approx(b, rel=1e-3)


def test_static_reference_is_exact_statics_whatever_the_mesh():
    # the static moment at midspan under a 2-axle truck, against the simple-span closed form
    # at every step: independent of the mesh (4 elements vs 40) to round-off
    res = {n: crossing(SS25_DAMPED, n, {"midspan": 12.5, "q": 7.3}) for n in (4, 40)}
    r = res[4]
    L = 25.0
    loads = np.array([w.static_load for w in r.wheels])
    for name, x in (("midspan", 12.5), ("q", 7.3)):
        xw = r.wheel_x
        on = r.wheel_on_bridge
        # influence line of the moment at x for a unit downward load at a: b(a) x / L ... etc.
        il = np.where(xw <= x, xw * (L - x) / L, x * (L - xw) / L)
        want = (np.where(on, il, 0.0) * loads).sum(axis=1)
        for n, rr in res.items():
            got = rr.sensor(name).moment_static
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * want.max(), err_msg=str(n))


@pytest.mark.parametrize("bridge", ["ss-25m", "30-40-30m"])
def test_a_symmetric_crossing_driven_both_ways_is_mirror_identical(bridge):
    if bridge == "ss-25m":
        spec, n, L = SS25_DAMPED, 20, 25.0
        sensors = {"a": 7.5, "b": 12.5, "c": 17.5}
        pairs = (("a", "c"), ("b", "b"), ("c", "a"))
    else:
        spec, n, L = THREE_SPAN, 12, 100.0
        sensors = {"s1": 15.0, "p1": 30.0, "m": 50.0, "p2": 70.0, "s3": 85.0}
        pairs = (("s1", "s3"), ("p1", "p2"), ("m", "m"), ("p2", "p1"), ("s3", "s1"))
    fwd = crossing(spec, n, sensors, start=-5.0, dt=2e-3)
    back = crossing(spec, n, sensors, start=L + 5.0, direction=-1, dt=2e-3)
    for here, there in pairs:
        s, m = fwd.sensor(here), back.sensor(there)
        for key, sign in (("deflection", 1), ("moment", 1), ("shear", -1), ("reaction", 1)):
            if key == "shear" and here.startswith("p"):
                continue  # V jumps at a support: V(x+) mirrors to -V(x-), not to -V(x+)
            for k in (key, f"{key}_static"):
                a, b = getattr(s, k), sign * getattr(m, k)
                if np.isnan(a).all():
                    assert np.isnan(b).all()
                    continue
                scale = np.max(np.abs(a))
                np.testing.assert_allclose(a, b, rtol=0, atol=1e-10 * scale, err_msg=k)
