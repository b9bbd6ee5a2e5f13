"""Coupling methods agree, limits are reproduced, the Lagrange method factors once (#5)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse.linalg
from crossing import SS25, make_case, moving_force
from scipy.integrate import solve_ivp
from scipy.linalg import lapack

import vbi.bridge.solvers
from vbi.simulate import prepare, simulate

ISO_B = {"profile": "iso8608", "class": "B", "seed": 11}
CONTINUOUS = {
    "spans": [30.0, 40.0, 30.0],
    "supports": ["pinned", "pinned", "pinned", "pinned"],
    "elements_per_span": 16,
    "section": {"E": 3.5e10, "I": 3.0, "mass_per_length": 20000.0},
    "damping": {"ratio": 0.02},
}


def rel_diff(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def test_lagrange_and_iterative_agree_within_tolerance_on_rough_road():
    case = make_case(
        vehicles=[{"model": "5-axle-articulated", "speed": 22.0, "start": -14.0}],
        road=ISO_B,
        solver={"dt": 1e-3, "tolerance": 1e-9},
    )
    lag = simulate(case, coupling="lagrange")
    it = simulate(case, coupling="iterative")
    assert rel_diff(it.sensor("midspan").deflection, lag.sensor("midspan").deflection) < 1e-7
    assert rel_diff(it.contact_force, lag.contact_force) < 1e-7
    assert it.iterations is not None and it.iterations.max() >= 2
    assert lag.iterations is None


def test_lagrange_and_coupled_agree_to_solver_precision_3d_continuous():
    case = make_case(
        bridge=CONTINUOUS,
        vehicles=[{"model": "5-axle-articulated-3d", "speed": 25.0, "start": -15.0}],
        road=ISO_B,
        solver={"dt": 4e-3},
        output={"sensors": [{"name": "mid2", "x": 50.0}, {"name": "pier", "x": 30.0}]},
    )
    lag = simulate(case, coupling="lagrange")
    cpl = simulate(case, coupling="coupled")
    assert rel_diff(cpl.sensor("mid2").deflection, lag.sensor("mid2").deflection) < 1e-8
    for name in ("mid2", "pier"):
        assert rel_diff(cpl.sensor(name).moment, lag.sensor(name).moment) < 1e-8
    assert rel_diff(cpl.contact_force, lag.contact_force) < 1e-8
    assert cpl.factorizations == cpl.steps  # re-factored every step
    assert lag.factorizations == 2


def test_lagrange_factors_once_whatever_the_number_of_steps(monkeypatch):
    counts = {"n": 0}

    def counting(fn):
        def wrapper(*args, **kwargs):
            counts["n"] += 1
            return fn(*args, **kwargs)

        return wrapper

    # the numpy/LAPACK path (the compiled one adds the partitioned factor: tests/test_banded_step)
    monkeypatch.setenv("VBI_JIT", "0")
    # every factorisation the coupling modules can reach goes through these
    monkeypatch.setattr(scipy.linalg, "cho_factor", counting(scipy.linalg.cho_factor))
    monkeypatch.setattr(lapack, "dpbtrf", counting(lapack.dpbtrf))
    monkeypatch.setattr(scipy.sparse.linalg, "splu", counting(scipy.sparse.linalg.splu))
    for dt, elements in [(4e-3, 10), (1e-3, 10), (2e-3, 250)]:  # 250 elements: banded path
        prep = prepare(
            make_case(
                bridge=dict(SS25, elements_per_span=elements),
                vehicles=[{"model": "2-axle-rigid", "speed": 20.0, "start": -5.0}],
                solver={"dt": dt},
            )
        )
        from vbi.coupling import march

        counts["n"] = 0
        result = march(prep.system, "lagrange")
        assert counts["n"] == 2, (dt, elements)  # the bridge and the vehicles, once each
        assert result.factorizations == 2
    assert result.stats["bridge_solver"] == "banded"


def test_banded_and_dense_bridge_solvers_agree(monkeypatch):
    case = make_case(
        vehicles=[{"model": "3-axle-rigid", "speed": 20.0, "start": -8.0}],
        road=ISO_B,
        solver={"dt": 2e-3},
    )
    dense = simulate(case)
    monkeypatch.setattr(vbi.bridge.solvers, "DENSE_LIMIT", 0)
    banded = simulate(case)
    assert banded.info["march_bridge_solver"] == "banded"
    assert rel_diff(banded.contact_force, dense.contact_force) < 1e-10
    assert rel_diff(banded.sensor("midspan").deflection, dense.sensor("midspan").deflection) < 1e-10


def test_stiff_heavy_bridge_gives_the_rigid_road_contact_forces():
    """Against an independent integration of the vehicle alone on the rigid road."""
    stiff = dict(SS25, section={"E": 3.5e16, "I": 1.3901, "mass_per_length": 1.8358e6})
    road = {"profile": "harmonic", "amplitude": 0.003, "wavelength": 4.0}
    v, start = 15.0, -10.0
    case = make_case(
        bridge=stiff,
        vehicles=[{"model": "2-axle-rigid", "speed": v, "start": start}],
        road=road,
        solver={"dt": 2.5e-4},
    )
    res = simulate(case)
    prep = prepare(case)
    veh = prep.vehicles[0]
    G, kt, ct = np.asarray(veh.wheel_map), np.asarray(veh.tyre_k), np.asarray(veh.tyre_c)
    offsets = np.asarray(veh.wheel_offset)
    lam_amp, k_wave = 0.003, 2 * np.pi / 4.0
    M, C, K = np.asarray(veh.M), np.asarray(veh.C), np.asarray(veh.K)
    fg = np.asarray(veh.gravity_load(9.81))
    Minv = np.linalg.inv(M)

    def road_at(t):
        x = start + v * t - offsets
        return lam_amp * np.sin(k_wave * x), lam_amp * k_wave * v * np.cos(k_wave * x)

    def rhs(t, y):
        n = len(fg)
        z, zd = y[:n], y[n:]
        r, rd = road_at(t)
        f = fg + G.T @ (kt * r + ct * rd)
        return np.concatenate([zd, Minv @ (f - C @ zd - K @ z)])

    r0, _ = road_at(0.0)
    z0 = np.linalg.solve(K, fg + G.T @ (kt * r0))
    sol = solve_ivp(
        rhs,
        (0, res.t[-1]),
        np.concatenate([z0, np.zeros(len(z0))]),
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
        t_eval=res.t,
    )
    n = len(fg)
    z, zd = sol.y[:n].T, sol.y[n:].T
    r, rd = road_at(res.t[:, None])
    lam = kt * (r - z @ G.T) + ct * (rd - zd @ G.T)
    dyn = lam - veh.static_wheel_loads(9.81)
    # Newmark (Δt = 0.25 ms, wheel hop ~ 10 Hz) against a tight Runge–Kutta: 1 % of the
    # dynamic force amplitude, while the bridge moves by ~1e-9 m
    assert np.abs(res.contact_force - lam).max() < 1e-2 * np.abs(dyn).max()


@pytest.mark.parametrize("model", ["2-axle-rigid", "quarter-car"])
def test_crawling_vehicle_gives_daf_one(model):
    dafs = []
    for v in (2.0, 0.5):
        res = simulate(
            make_case(
                bridge="ss-25m",
                vehicles=[{"model": model, "speed": v, "start": -8.0}],
                solver={"dt": 4e-3},
            )
        )
        dafs.append(res.summary()["sensors"]["midspan"]["deflection"]["daf"])
    assert abs(dafs[1] - 1) < 5e-3
    assert abs(dafs[1] - 1) < abs(dafs[0] - 1)


def test_massless_vehicle_on_smooth_road_gives_the_moving_force_result():
    """A sprung mass of 1 g whose weight is 100 kN (gravity scaled) is a moving force."""
    m, weight = 1e-3, 1e5
    v = 20.0
    sprung = {"kind": "sprung-mass", "mass": m, "spring": {"k": 1.0e6, "c": 0.0}}
    res = simulate(
        make_case(
            vehicles=[{"model": sprung, "speed": v, "start": 0.0}],
            gravity=weight / m,
            solver={"dt": 1e-3},
        )
    )
    ref = simulate(
        make_case(
            vehicles=[{"model": moving_force(weight), "speed": v, "start": 0.0}],
            solver={"dt": 1e-3},
        )
    )
    assert rel_diff(res.sensor("midspan").deflection, ref.sensor("midspan").deflection) < 1e-5
    on = res.wheel_on_bridge[:, 0]
    assert np.abs(res.contact_force[on, 0] / weight - 1).max() < 1e-5


def test_two_trucks_meeting_equal_superposition_of_moving_forces_when_massless():
    """Vehicles in both directions: forces enter the bridge from both ends."""
    res = simulate(
        make_case(
            vehicles=[
                {"model": moving_force(1e5), "speed": 20.0, "start": 0.0},
                {"model": moving_force(5e4), "speed": 15.0, "start": 25.0, "direction": -1},
            ],
            solver={"dt": 1e-3},
        )
    )
    a = simulate(
        make_case(
            vehicles=[{"model": moving_force(1e5), "speed": 20.0, "start": 0.0}],
            solver={"dt": 1e-3, "free_vibration": 25 / 15 - 25 / 20},
        )
    )
    b = simulate(
        make_case(
            vehicles=[{"model": moving_force(5e4), "speed": 15.0, "start": 25.0, "direction": -1}],
            solver={"dt": 1e-3},
        )
    )
    n = min(len(res.t), len(a.t), len(b.t))
    total = a.sensor("midspan").deflection[:n] + b.sensor("midspan").deflection[:n]
    assert rel_diff(res.sensor("midspan").deflection[:n], total) < 1e-10
